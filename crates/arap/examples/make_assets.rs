//! Writes the bundled sample meshes and handles files in `assets/`.
//!
//! `cargo run -p arap --example make_assets [-- OUT_DIR]` (default `assets`).
//! Every file there is made by this program from `arap::shapes`.

use std::path::PathBuf;

use arap::io::handles::{HandleTarget, handles_to_json};
use arap::io::obj::{ObjMesh, write_obj};
use arap::{DVec2, Handle, Mesh, shapes};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "assets".into()));
    std::fs::create_dir_all(&dir)?;

    let write = |name: &str, mesh: &Mesh, targets: &[HandleTarget]| -> Result<(), Box<dyn std::error::Error>> {
        let obj = ObjMesh::from_mesh(mesh.clone(), None)?;
        std::fs::write(dir.join(format!("{name}.obj")), write_obj(&obj, mesh.positions()))?;
        std::fs::write(dir.join(format!("{name}.handles.json")), handles_to_json(targets) + "\n")?;
        println!("{name}: {} vertices, {} triangles", mesh.vertex_count(), mesh.triangle_count());
        Ok(())
    };
    let at = |mesh: &Mesh, point: DVec2| mesh.nearest_vertex(point);

    // The figure: feet pinned, right hand waving up.
    let figure = shapes::figure(48)?;
    let p = figure.positions();
    let (left_foot, right_foot) = (at(&figure, DVec2::new(-0.35, -0.35)), at(&figure, DVec2::new(0.35, -0.35)));
    let right_hand = at(&figure, DVec2::new(0.85, 0.85));
    let head = at(&figure, DVec2::new(0.0, 1.6));
    write(
        "figure",
        &figure,
        &[
            HandleTarget { handle: Handle::Vertex(left_foot), position: p[left_foot as usize] },
            HandleTarget { handle: Handle::Vertex(right_foot), position: p[right_foot as usize] },
            HandleTarget { handle: Handle::Vertex(head), position: p[head as usize] + DVec2::new(-0.1, 0.0) },
            HandleTarget { handle: Handle::Vertex(right_hand), position: DVec2::new(0.55, 1.55) },
        ],
    )?;

    // The annulus (a mesh with a hole): squeezed from two sides.
    let annulus = shapes::annulus(0.5, 1.0, 4, 48)?;
    let p = annulus.positions();
    let (left, right) = (at(&annulus, DVec2::new(-1.0, 0.0)), at(&annulus, DVec2::new(1.0, 0.0)));
    let top = at(&annulus, DVec2::new(0.0, 1.0));
    write(
        "annulus",
        &annulus,
        &[
            HandleTarget { handle: Handle::Vertex(left), position: p[left as usize] + DVec2::new(0.3, 0.0) },
            HandleTarget { handle: Handle::Vertex(right), position: p[right as usize] - DVec2::new(0.3, 0.0) },
            HandleTarget { handle: Handle::Vertex(top), position: p[top as usize] },
        ],
    )?;

    // The bar: left end pinned, right end lifted (a point handle in a triangle).
    let bar = shapes::bar(4.0, 1.0, 32, 8)?;
    let p = bar.positions();
    let tip = Handle::at(&bar, DVec2::new(3.9, 0.5)).ok_or("no triangle at the bar's tip")?;
    write(
        "bar",
        &bar,
        &[
            HandleTarget { handle: Handle::Vertex(0), position: p[0] },
            HandleTarget { handle: Handle::Vertex(8 * 33), position: p[8 * 33] },
            HandleTarget { handle: tip, position: DVec2::new(3.2, 2.0) },
        ],
    )?;
    Ok(())
}
