//! Times a drag frame on a 10k-vertex disk in each mode, with plain and with
//! turning pins (`cargo run --release -p arap --example mode_timing`).
//! A quick look, not the benchmark: `cargo xtask bench` is.

use std::time::Instant;

use arap::{DVec2, DeformMode, DeformOptions, Deformer, Handle, Pin, PinTarget, shapes};

fn main() -> Result<(), arap::Error> {
    let mesh = shapes::disk(1.0, 57)?;
    let n = mesh.vertex_count();
    let p = mesh.positions().to_vec();
    let pick = |key: &dyn Fn(DVec2) -> f64| (0..n).max_by(|&a, &b| key(p[a]).total_cmp(&key(p[b]))).unwrap_or(0) as u32;
    let handles = [Handle::Vertex(pick(&|q| -q.x)), Handle::Vertex(pick(&|q| q.x)), Handle::Vertex(pick(&|q| q.y))];
    let rest: Vec<DVec2> = handles.iter().map(|h| h.position(&mesh, &p)).collect::<Result<_, _>>()?;
    let frames = 50;
    for turning in [false, true] {
        for mode in [DeformMode::Distort, DeformMode::Normal, DeformMode::Rigid] {
            let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default().with_mode(mode))?;
            let pins: Vec<Pin> = handles
                .iter()
                .enumerate()
                .map(|(i, &h)| if turning && i == 1 { Pin::advanced(h) } else { Pin::position(h) })
                .collect();
            deformer.set_pins(&pins)?;
            let mut out = Vec::new();
            let start = Instant::now();
            for f in 0..frames {
                let t = f as f64 / frames as f64;
                let targets: Vec<PinTarget> = rest
                    .iter()
                    .enumerate()
                    .map(|(i, &r)| PinTarget::at(r + DVec2::new(0.0, 0.4 * t * i as f64)).with_rotation(t))
                    .collect();
                deformer.solve_pins_into(&targets, &mut out)?;
            }
            let ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(frames);
            println!(
                "{n} vertices, {} pins: {:>7} {ms:.2} ms per frame",
                if turning { "turning" } else { "plain" },
                mode.name()
            );
        }
    }
    Ok(())
}
