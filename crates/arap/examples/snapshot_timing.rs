//! Times a deformer's snapshot on disks of 10k and 100k vertices:
//! `Deformer::new`, `to_bytes`, `from_bytes` (median of 5) and the size,
//! with six pins set, and checks that the read deformer solves as the saved
//! one (`docs/performance.md`, "Deformer snapshots").
//!
//! `cargo run --release -p arap --example snapshot_timing [-- --size 100k]`

use std::time::Instant;

use arap::{DVec2, DeformOptions, Deformer};

#[path = "support/disks.rs"]
mod disks;
use disks::{median, ms};

fn main() -> Result<(), arap::Error> {
    for (label, mesh) in disks::disks()? {
        let six = disks::rim_handles(&mesh);
        let start = Instant::now();
        let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default())?;
        let new_ms = ms(start);
        deformer.set_handles(&six)?;
        let (mut encode, mut decode) = (Vec::new(), Vec::new());
        let mut bytes = Vec::new();
        let mut read = None;
        for _ in 0..5 {
            let start = Instant::now();
            bytes = deformer.to_bytes();
            encode.push(ms(start));
            let start = Instant::now();
            read = Some(Deformer::from_bytes(&bytes)?);
            decode.push(ms(start));
        }
        let mut read = read.ok_or(arap::Error::NoTriangles)?;
        let mut targets: Vec<DVec2> =
            six.iter().map(|h| h.position(&mesh, mesh.positions())).collect::<Result<_, _>>()?;
        targets[0] += DVec2::new(0.1, 0.05);
        let same = deformer.solve(&targets)? == read.solve(&targets)?;
        #[allow(clippy::cast_precision_loss)]
        let megabytes = bytes.len() as f64 / 1e6;
        println!(
            "{label:>5}: {} vertices, Deformer::new {new_ms:7.1} ms, to_bytes {:6.1} ms, from_bytes {:6.1} ms, \
             {megabytes:6.1} MB, same solve: {same}",
            mesh.vertex_count(),
            median(encode),
            median(decode),
        );
    }
    Ok(())
}
