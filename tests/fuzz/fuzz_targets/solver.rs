//! Random small meshes and handles through the whole solver: errors are
//! fine, panics and non-finite output are not.
#![no_main]

use arap::{DVec2, DeformOptions, Deformer, Handle, Mesh};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let vertex_count = (data[0] % 24) as usize + 3;
    let mut bytes = data[1..].iter().copied();
    let mut next = || bytes.next().unwrap_or(0);
    let positions: Vec<DVec2> = (0..vertex_count)
        .map(|_| DVec2::new(f64::from(next() % 16), f64::from(next() % 16)) * 0.25)
        .collect();
    let triangle_count = (next() % 32) as usize + 1;
    let triangles: Vec<[u32; 3]> =
        (0..triangle_count).map(|_| [0, 0, 0].map(|_: u32| u32::from(next()) % vertex_count as u32)).collect();
    let Ok(mesh) = Mesh::new(positions, triangles) else { return };
    let handle_count = (next() % 6) as usize;
    let handles: Vec<Handle> = (0..handle_count)
        .map(|_| {
            if next() % 2 == 0 {
                Handle::Vertex(u32::from(next()) % vertex_count as u32)
            } else {
                let (a, b) = (f64::from(next()) / 255.0, f64::from(next()) / 255.0);
                let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
                Handle::Point { triangle: u32::from(next()) % mesh.triangle_count() as u32, bary: [a, b, 1.0 - a - b] }
            }
        })
        .collect();
    let low_rank = next() % 2 == 0;
    let options = DeformOptions::default().with_max_low_rank_handles(if low_rank { 48 } else { 0 });
    let mut deformer = Deformer::new(mesh.clone(), options).expect("a valid mesh always gives a deformer");
    deformer.set_handles(&handles).expect("valid handles are always accepted");
    let targets: Vec<DVec2> = handles
        .iter()
        .map(|h| h.position(&mesh, mesh.positions()).unwrap() + DVec2::new(f64::from(next() % 8), f64::from(next() % 8)))
        .collect();
    let out = deformer.solve(&targets).expect("finite targets always solve");
    assert_eq!(out.len(), mesh.vertex_count());
    assert!(out.iter().all(|p| p.is_finite()), "non-finite output");
});
