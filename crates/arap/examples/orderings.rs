//! Times the deformer with each `FactorOrdering` on disks of 10k and 100k
//! vertices: `Deformer::new`, a drag frame (median) and a pin change, the
//! figures behind the default ordering (`docs/performance.md`).
//!
//! `cargo run --release -p arap --example orderings [-- --size 100k]`

use std::time::Instant;

use arap::{DVec2, DeformOptions, Deformer, FactorOrdering, Handle};

#[path = "support/disks.rs"]
mod disks;
use disks::{median, ms};

fn main() -> Result<(), arap::Error> {
    for (label, mesh) in disks::disks()? {
        // Six pins around the rim and one more in the middle for the pin change.
        let six = disks::rim_handles(&mesh);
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
