//! Times the export of an animation as binary glTF: 100 frames of a
//! 10k-vertex mesh with a 512 x 512 PNG texture, the steps of
//! `arap animate --gltf` (solve each frame, add it, finish into bytes), with
//! repeated frames dropped and kept. The animation holds still for a second
//! in the middle (25 of its 100 frames repeat the one before).
//!
//! `cargo run --release -p arap --features gltf,image --example gltf_export_timing`

use std::time::{Duration, Instant};

use arap::animation::{Animation, Interpolation, KeyFrame};
use arap::io::gltf::{GltfOptions, GltfTexture, GltfWriter};
use arap::{DVec2, DeformOptions, Deformer, Handle, shapes};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A 12.5 x 8 sheet of 125 x 80 squares: 126 * 81 = 10 206 vertices.
    let (columns, rows) = (125u32, 80u32);
    let mesh = shapes::bar(12.5, 8.0, columns, rows)?;
    let (lo, hi) = mesh.bounds();
    let texcoords: Vec<DVec2> = mesh.positions().iter().map(|&p| (p - lo) / (hi - lo)).collect();
    // A 512 x 512 texture with detail (a checkerboard over a gradient).
    let picture = image::RgbaImage::from_fn(512, 512, |x, y| {
        let check = ((x / 32) + (y / 32)) % 2 == 0;
        let shade = if check { 255 } else { 150 };
        image::Rgba([(x / 2) as u8, (y / 2) as u8, shade, 255])
    });

    // Pin the left edge's ends; swing the right edge's ends up, hold, and back.
    let stride = columns + 1;
    let corners = [0, rows * stride, columns, rows * stride + columns];
    let handles: Vec<Handle> = corners.iter().map(|&v| Handle::Vertex(v)).collect();
    let rest: Vec<DVec2> = corners.iter().map(|&v| mesh.positions()[v as usize]).collect();
    let lift = |k: f64| {
        vec![rest[0], rest[1], rest[2] + DVec2::new(-2.0 * k, 5.0 * k), rest[3] + DVec2::new(-3.0 * k, 4.0 * k)]
    };
    let fps = 25.0;
    let keys = vec![
        KeyFrame { time: 0.0, targets: lift(0.0) },
        KeyFrame { time: 1.5, targets: lift(1.0) },
        KeyFrame { time: 2.5, targets: lift(1.0) },
        KeyFrame { time: 99.0 / fps, targets: lift(0.2) },
    ];
    let animation = Animation::new(handles.clone(), keys)?;
    let times = animation.frame_times(fps)?;
    assert_eq!(times.len(), 100);

    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default())?;
    deformer.set_handles(&handles)?;
    let (mut targets, mut frames) = (Vec::new(), Vec::new());
    let start = Instant::now();
    for &t in &times {
        animation.targets_at(t, Interpolation::Linear, &mut targets);
        frames.push(deformer.solve(&targets)?);
    }
    let solve = start.elapsed();

    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let start = Instant::now();
    let texture = GltfTexture::from_rgba(&picture)?;
    let encode = start.elapsed();
    println!(
        "100 frames of 10206 vertices, 512x512 texture ({} KB PNG, encoded in {:.0} ms); solving the frames: {:.0} ms",
        texture.bytes().len() / 1024,
        ms(encode),
        ms(solve)
    );
    for drop in [true, false] {
        let options = GltfOptions::default().with_drop_repeated_frames(drop);
        let start = Instant::now();
        let mut writer = GltfWriter::textured(&mesh, &texcoords, None, texture.clone(), fps, &options)?;
        for frame in &frames {
            writer.add_frame(frame)?;
        }
        let added = start.elapsed();
        let targets = writer.target_count();
        let glb = writer.finish()?;
        let total = start.elapsed();
        println!(
            "repeated frames {}: {targets} morph targets, {:.2} MB; add 100 frames {:.0} ms + finish {:.0} ms = {:.0} ms",
            if drop { "dropped" } else { "kept   " },
            glb.len() as f64 / 1e6,
            ms(added),
            ms(total - added),
            ms(total)
        );
    }
    Ok(())
}
