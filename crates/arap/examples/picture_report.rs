//! Prints how faithfully picture meshes follow their silhouettes, and how
//! long finding and meshing a silhouette takes.
//!
//! Run with `cargo run --release -p arap --features image --example picture_report`
//! (`-- outline` or `-- timing` for one of the two tables).
//!
//! The outline table: for the bundled pictures (`assets/*.png`) and
//! generated shapes with thin features, at densities 10, 20, 40 and 80, the
//! symmetric Hausdorff distance between the mesh boundary and the
//! silhouette's outline (pixels), its two one-sided parts, how far inside
//! the mesh's boundary the silhouette pixels it misses are (0: none
//! missed), the area IoU of the mesh against the silhouette (and that of a
//! perfect outline half a pixel out, the mesher's margin), and the triangle
//! count.
//!
//! The timing table: a generated phone photo of a drawing (JPEG) at 1000 x
//! 1000 and 4000 x 3000 pixels: decoding, finding the silhouette (background
//! removal), meshing it at density 40, a new threshold and a cut (what an
//! editor's corrections cost). The best of three runs; build with
//! `--release` for meaningful numbers.
#![allow(clippy::unwrap_used)] // a report: a failure is a bug to see

#[path = "../tests/support/mod.rs"]
mod support;

use std::path::Path;
use std::time::Instant;

use arap::DVec2;
use arap::picture::{self, MaskEdit, PictureMeshOptions, Silhouette, SilhouetteOptions};
use support::{drawings, fidelity};

fn outline_table() {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut pictures: Vec<(String, image::RgbaImage)> = Vec::new();
    let mut names: Vec<_> = std::fs::read_dir(&assets)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    names.sort();
    for path in names {
        let image = picture::decode_image(&std::fs::read(&path).unwrap()).unwrap();
        pictures.push((path.file_name().unwrap().to_string_lossy().into_owned(), image));
    }
    for shape in [drawings::star(), drawings::hand(), drawings::hair()] {
        pictures.push((format!("{} (generated)", shape.name), shape.image));
    }
    println!(
        "| picture | density | Hausdorff px | mesh→outline | outline→mesh | missed px | IoU | ideal IoU | triangles |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (name, image) in &pictures {
        let mask: Vec<bool> = image.pixels().map(|p| p[3] >= 128).collect();
        for density in [10, 20, 40, 80] {
            let options = PictureMeshOptions::default().with_density(density);
            let mesh = picture::mesh_from_rgba(image.width(), image.height(), image.as_raw(), &options, &mut |_| true)
                .unwrap();
            let f = fidelity::measure(&mask, image.width(), image.height(), &mesh);
            println!(
                "| {name} | {density} | {:.2} | {:.2} | {:.2} | {:.2} | {:.4} | {:.4} | {} |",
                f.hausdorff, f.mesh_to_outline, f.outline_to_mesh, f.missed, f.iou, f.ideal_iou, f.triangles
            );
        }
    }
}

fn timing_table() {
    println!(
        "| photo | JPEG KB | decode ms | silhouette ms | mesh ms | removal + mesh ms | new threshold ms | cut ms | triangles |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (w, h) in [(1000, 1000), (4000, 3000)] {
        let drawing = drawings::outline_figure(w, h);
        let photo = drawings::photograph(&drawing, &drawings::Sheet::default());
        let ms = |t: Instant| t.elapsed().as_secs_f64() * 1e3;
        let mut best = [f64::INFINITY; 5];
        let mut triangles = 0;
        for _ in 0..3 {
            let t = Instant::now();
            let decoded = picture::decode_picture(&photo.bytes).unwrap();
            let decode = ms(t);
            let t = Instant::now();
            let mut silhouette =
                Silhouette::from_image(&decoded, &SilhouetteOptions::default(), &mut |_| true).unwrap();
            let find = ms(t);
            let t = Instant::now();
            let mesh = picture::mesh_silhouette(&silhouette, &PictureMeshOptions::default(), &mut |_| true).unwrap();
            let meshing = ms(t);
            triangles = mesh.mesh.triangle_count();
            let t = Instant::now();
            let threshold = silhouette.threshold().unwrap_or(0.4);
            silhouette.set_threshold(Some(0.8 * threshold)).unwrap();
            let rethreshold = ms(t);
            let (fw, fh) = (f64::from(w), f64::from(h));
            let t = Instant::now();
            let cut =
                MaskEdit::Cut { points: vec![DVec2::new(0.5 * fw, 0.0), DVec2::new(0.5 * fw, 0.3 * fh)], width: 3.0 };
            silhouette.edit(cut).unwrap();
            let cutting = ms(t);
            for (b, v) in best.iter_mut().zip([decode, find, meshing, rethreshold, cutting]) {
                *b = b.min(v);
            }
        }
        println!(
            "| {w} x {h} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.1} | {triangles} |",
            photo.bytes.len() / 1024,
            best[0],
            best[1],
            best[2],
            best[1] + best[2],
            best[3],
            best[4]
        );
    }
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    if which.is_empty() || which == "outline" {
        outline_table();
    }
    if which.is_empty() || which == "timing" {
        timing_table();
    }
}
