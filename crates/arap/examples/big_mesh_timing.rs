//! Times what `arap deform` does on a big disk, natively: `Deformer::new`,
//! a first `set_pins` (six position pins) and one solve, and prints the
//! process's peak resident memory (`VmHWM` of `/proc/self/status`, Linux)
//! after each (`docs/performance.md`, "Big meshes").
//!
//! `cargo run --release -p arap --example big_mesh_timing [-- --size 1m]`
//! (`--size` 100k, the default, or 1m; one size per run, so that the peak
//! memory is that size's). `--stages` also prints when each stage of the
//! set-up ended (`Deformer::new_with_progress`'s fractions), in seconds.

use std::time::Instant;

use arap::{DVec2, DeformOptions, Deformer, Handle, Pin, PinTarget, shapes};

fn seconds(start: Instant) -> f64 {
    start.elapsed().as_secs_f64()
}

/// Peak resident memory of this process so far, in gigabytes (0 where
/// `/proc` is missing).
fn peak_gb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kilobytes = status
        .lines()
        .find_map(|line| line.strip_prefix("VmHWM:"))
        .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .unwrap_or(0.0);
    kilobytes / 1e6
}

fn main() -> Result<(), arap::Error> {
    let args: Vec<String> = std::env::args().collect();
    let size = args.windows(2).find(|w| w[0] == "--size").map_or("100k", |w| w[1].as_str());
    let rings = match size {
        "10k" => 57,
        "100k" => 182,
        "1m" | "1M" => 577,
        other => {
            eprintln!("unknown --size {other:?} (use 10k, 100k or 1m)");
            std::process::exit(2);
        }
    };
    let mesh = shapes::disk(1.0, rings)?;
    let pins: Vec<Pin> = (0..6)
        .map(|k| {
            let angle = f64::from(k) * std::f64::consts::TAU / 6.0;
            Pin::position(Handle::Vertex(mesh.nearest_vertex(0.9 * DVec2::from_angle(angle))))
        })
        .collect();
    let mut targets: Vec<PinTarget> =
        pins.iter().map(|p| p.handle.position(&mesh, mesh.positions()).map(PinTarget::at)).collect::<Result<_, _>>()?;
    targets[0].position += DVec2::new(0.1, 0.05);
    let vertices = mesh.vertex_count();
    let mesh_gb = peak_gb();

    let stages = args.iter().any(|a| a == "--stages");
    let start = Instant::now();
    let mut ends = Vec::new();
    let mut deformer = Deformer::new_with_progress(mesh, DeformOptions::default(), &mut |fraction| {
        if stages {
            ends.push(format!("{fraction:.2} at {:.2} s", seconds(start)));
        }
        true
    })?;
    if stages {
        println!("stages ended: {}", ends.join(", "));
    }
    let (new_s, new_gb) = (seconds(start), peak_gb());
    let start = Instant::now();
    deformer.set_pins(&pins)?;
    let (pins_s, pins_gb) = (seconds(start), peak_gb());
    let start = Instant::now();
    let mut out = Vec::new();
    deformer.solve_pins_into(&targets, &mut out)?;
    let (solve_s, solve_gb) = (seconds(start), peak_gb());
    println!(
        "{size:>5}: {vertices} vertices; mesh {mesh_gb:.2} GB; Deformer::new {new_s:.2} s (peak {new_gb:.2} GB), \
         set_pins {pins_s:.3} s (peak {pins_gb:.2} GB), solve {solve_s:.3} s (peak {solve_gb:.2} GB); \
         total {:.2} s",
        new_s + pins_s + solve_s
    );
    Ok(())
}
