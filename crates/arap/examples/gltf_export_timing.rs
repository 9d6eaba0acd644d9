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
use arap::{DeformOptions, Deformer};

#[path = "support/sheet.rs"]
mod sheet;
use sheet::Sheet;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sheet = Sheet::new()?;
    let (mesh, lift) = (&sheet.mesh, |k| sheet.lift(k));
    let handles = sheet.handles.clone();
    let fps = 25.0;
    let keys = vec![
        KeyFrame::new(0.0, lift(0.0)),
        KeyFrame::new(1.5, lift(1.0)),
        KeyFrame::new(2.5, lift(1.0)),
        KeyFrame::new(99.0 / fps, lift(0.2)),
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
    let texture = GltfTexture::from_rgba(&sheet.texture)?;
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
        let mut writer = GltfWriter::textured(mesh, &sheet.texcoords, None, texture.clone(), fps, &options)?;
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
