//! Times a deformer's snapshot on disks of 10k and 100k vertices:
//! `Deformer::new`, `to_bytes`, `from_bytes` (median of 5) and the size,
//! with six pins set, and checks that the read deformer solves as the saved
//! one (`docs/performance.md`, "Deformer snapshots").
//!
//! `cargo run --release -p arap --example snapshot_timing [-- --size 100k]`

use std::time::Instant;

use arap::{DVec2, DeformOptions, Deformer, Handle, shapes};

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
        let six: Vec<Handle> = (0..6)
            .map(|k| {
                let angle = f64::from(k) * std::f64::consts::TAU / 6.0;
                Handle::Vertex(mesh.nearest_vertex(0.9 * DVec2::from_angle(angle)))
            })
            .collect();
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
