//! Times the export of an animation as an animated GIF: 100 frames of a
//! 10k-vertex textured mesh drawn at 512 x 512, the same steps as the
//! editor's export and `arap animate --gif` (solve, draw, encode).
//!
//! `cargo run --release -p arap --features image --example gif_export_timing`

use std::time::{Duration, Instant};

use arap::animation::{Animation, Interpolation, KeyFrame};
use arap::picture::{GifWriter, TexturedMesh, View, render_textured};
use arap::{DVec2, DeformOptions, Deformer};

#[path = "support/sheet.rs"]
mod sheet;
use sheet::Sheet;

fn main() -> Result<(), arap::Error> {
    let sheet = Sheet::new()?;
    let (lo, hi) = sheet.mesh.bounds();
    let textured = TexturedMesh::new(sheet.mesh.vertex_count(), sheet.mesh.triangles(), &sheet.texcoords, None)?;
    let (texture, handles, lift) = (&sheet.texture, sheet.handles.clone(), |k| sheet.lift(k));
    let fps = 25.0;
    let keys = vec![KeyFrame::new(0.0, lift(0.0)), KeyFrame::new(2.0, lift(1.0)), KeyFrame::new(99.0 / fps, lift(0.2))];
    let animation = Animation::new(handles.clone(), keys)?;
    let times = animation.frame_times(fps)?;
    assert_eq!(times.len(), 100);

    let start = Instant::now();
    let mut deformer = Deformer::new(sheet.mesh.clone(), DeformOptions::default())?;
    deformer.set_handles(&handles)?;
    let setup = start.elapsed();
    let view = View::fit(lo - DVec2::splat(4.0), hi + DVec2::splat(4.0), 512, 512);
    let mut gif = GifWriter::new(Vec::new(), fps)?;
    let (mut solve, mut draw, mut encode) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let (mut targets, mut positions) = (Vec::new(), Vec::new());
    for &t in &times {
        let t0 = Instant::now();
        animation.targets_at(t, Interpolation::CatmullRom, &mut targets);
        deformer.solve_into(&targets, &mut positions)?;
        let t1 = Instant::now();
        let frame = render_textured(&textured, &positions, texture, 512, 512, &view)?;
        let t2 = Instant::now();
        gif.add_frame(frame)?;
        let t3 = Instant::now();
        solve += t1 - t0;
        draw += t2 - t1;
        encode += t3 - t2;
    }
    let bytes = gif.finish()?;
    let total = start.elapsed();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "100 frames, 10206 vertices, 512x512 GIF ({} KB): total {:.2} s = setup {:.0} ms + solve {:.0} ms + draw {:.0} ms + GIF encode {:.0} ms ({:.1} ms per frame)",
        bytes.len() / 1024,
        total.as_secs_f64(),
        ms(setup),
        ms(solve),
        ms(draw),
        ms(encode),
        ms(total - setup) / 100.0
    );
    Ok(())
}
