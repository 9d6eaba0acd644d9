//! What the disk timings share (`orderings`, `snapshot_timing`): the disks
//! of 10k and 100k vertices, chosen with `--size`, their six rim pins, and
//! the median of a few timings.

use std::time::Instant;

use arap::{DVec2, Handle, Mesh, shapes};

/// Milliseconds since `start`.
pub fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// The median of `times` (not empty).
pub fn median(mut times: Vec<f64>) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// The disks to time, as (label, mesh): `10k` and `100k`, or those named
/// by `--size` arguments.
pub fn disks() -> Result<Vec<(&'static str, Mesh)>, arap::Error> {
    let args: Vec<String> = std::env::args().collect();
    let only: Vec<&str> = args.windows(2).filter(|w| w[0] == "--size").map(|w| w[1].as_str()).collect();
    [(57, "10k"), (182, "100k")]
        .into_iter()
        .filter(|(_, label)| only.is_empty() || only.contains(label))
        .map(|(rings, label)| Ok((label, shapes::disk(1.0, rings)?)))
        .collect()
}

/// Six vertices around the rim of a unit disk, to pin.
pub fn rim_handles(mesh: &Mesh) -> Vec<Handle> {
    (0..6)
        .map(|k| {
            let angle = f64::from(k) * std::f64::consts::TAU / 6.0;
            Handle::Vertex(mesh.nearest_vertex(0.9 * DVec2::from_angle(angle)))
        })
        .collect()
}
