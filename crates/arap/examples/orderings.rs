//! Times the deformer with each `FactorOrdering` on disks of 10k and 100k
//! vertices: `Deformer::new`, a drag frame (median) and a pin change, the
//! figures behind the default ordering (`docs/performance.md`).
//!
//! `cargo run --release -p arap --example orderings [-- --size 100k]`

use std::time::Instant;

use arap::{DVec2, DeformOptions, Deformer, FactorOrdering, Handle, shapes};

fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

fn median(mut times: Vec<f64>) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() -> Result<(), arap::Error> {
    let args: Vec<String> = std::env::args().collect();
    let only: Vec<&str> = args.windows(2).filter(|w| w[0] == "--size").map(|w| w[1].as_str()).collect();
    for (rings, label) in [(57, "10k"), (182, "100k")] {
        if !only.is_empty() && !only.contains(&label) {
            continue;
        }
        let mesh = shapes::disk(1.0, rings)?;
        // Six pins around the rim and one more in the middle for the pin change.
        let six: Vec<Handle> = (0..6)
            .map(|k| {
                let angle = f64::from(k) * std::f64::consts::TAU / 6.0;
                Handle::Vertex(mesh.nearest_vertex(0.9 * DVec2::from_angle(angle)))
            })
            .collect();
        let mut seven = six.clone();
        seven.push(Handle::Vertex(mesh.nearest_vertex(DVec2::new(0.1, -0.2))));
        let rest: Vec<DVec2> = six.iter().map(|h| h.position(&mesh, mesh.positions())).collect::<Result<_, _>>()?;
        for ordering in [FactorOrdering::Automatic, FactorOrdering::MinimumDegree, FactorOrdering::NestedDissection] {
            let start = Instant::now();
            let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default().with_ordering(ordering))?;
            let new_ms = ms(start);
            deformer.set_handles(&six)?;
            let (mut out, mut targets) = (Vec::new(), rest.clone());
            let mut frames = Vec::new();
            for frame in 0..31 {
                targets[0] = rest[0] + DVec2::new(0.002, 0.001) * f64::from(frame);
                let start = Instant::now();
                deformer.solve_into(&targets, &mut out)?;
                frames.push(ms(start));
            }
            let start = Instant::now();
            deformer.set_handles(&seven)?;
            let add_ms = ms(start);
            println!(
                "{label:>5} {:>17}: Deformer::new {new_ms:7.1} ms, drag frame {:6.2} ms, pin add {add_ms:5.1} ms",
                format!("{ordering:?}"),
                median(frames)
            );
        }
    }
    Ok(())
}
