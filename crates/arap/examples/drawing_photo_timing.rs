//! Times background removal and meshing of photos of drawings, 1000 x 1000
//! and 4000 x 3000 (a phone photo): decoding the JPEG, finding the
//! silhouette (the background analysis), meshing it at density 40, and a
//! correction (a cut, meshed again from the kept analysis), as the editor's
//! picture worker does them. The photo is made here: two dark shapes that
//! touch, on paper with a light gradient and grain, as JPEG (quality 90),
//! as the browser test `tests/browser/mask.test.mjs` makes it.
//!
//! `cargo run --release -p arap --features image --example drawing_photo_timing`

use std::time::{Duration, Instant};

use arap::DVec2;
use arap::picture::{self, MaskEdit, PictureMeshOptions, Silhouette, SilhouetteOptions};

/// The photo: paper from (246, 240, 226) at the top-left to (214, 206, 190)
/// at the bottom-right, ±6 of grain, two ellipses of 0.15 x 0.3 of the
/// picture touching at the middle.
fn photo(w: u32, h: u32) -> Vec<u8> {
    let mut seed: u32 = 12345;
    let image = image::RgbImage::from_fn(w, h, |x, y| {
        let (fx, fy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        let t = (fx / f64::from(w) + fy / f64::from(h)) / 2.0;
        let paper = [246.0 - 32.0 * t, 240.0 - 34.0 * t, 226.0 - 36.0 * t];
        let ink = [0.36, 0.64].iter().any(|cx| {
            let (dx, dy) = ((fx / f64::from(w) - cx) / 0.15, (fy / f64::from(h) - 0.5) / 0.3);
            dx * dx + dy * dy < 1.0
        });
        let base = if ink { [48.0, 40.0, 70.0] } else { paper };
        seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12345) & 0x7fff_ffff;
        let n = f64::from(seed % 13) - 6.0;
        image::Rgb(base.map(|c| (c + n).clamp(0.0, 255.0) as u8))
    });
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90).encode_image(&image).expect("JPEG encoding");
    jpeg
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), arap::Error> {
    println!(
        "| picture | JPEG | decode | silhouette | mesh (density 40) | total | a cut, meshed again | vertices | parts after the cut |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (w, h) in [(1000u32, 1000u32), (4000, 3000)] {
        let jpeg = photo(w, h);
        let options = PictureMeshOptions::default().with_density(40);
        let (mut decode, mut find, mut mesh, mut cut) = (vec![], vec![], vec![], vec![]);
        let (mut vertices, mut parts) = (0, 0);
        for _ in 0..3 {
            let t = Instant::now();
            let decoded = picture::decode_picture(&jpeg)?;
            decode.push(ms(t.elapsed()));
            let t = Instant::now();
            let mut silhouette = Silhouette::from_image(&decoded, &SilhouetteOptions::default(), &mut |_| true)?;
            find.push(ms(t.elapsed()));
            assert_eq!(silhouette.part_count(), 1, "the shapes touch");
            let t = Instant::now();
            let meshed = picture::mesh_silhouette(&silhouette, &options, &mut |_| true)?;
            mesh.push(ms(t.elapsed()));
            vertices = meshed.mesh.vertex_count();
            let x = 0.5 * f64::from(w);
            let t = Instant::now();
            silhouette.edit(MaskEdit::Cut {
                points: vec![DVec2::new(x, 0.9 * f64::from(h)), DVec2::new(x, 0.1 * f64::from(h))],
                width: 3.0,
            })?;
            picture::mesh_silhouette(&silhouette, &options, &mut |_| true)?;
            cut.push(ms(t.elapsed()));
            parts = silhouette.part_count();
        }
        let (d, f, m, c) = (median(decode), median(find), median(mesh), median(cut));
        println!(
            "| {w} x {h} | {:.2} MB | {d:.0} ms | {f:.0} ms | {m:.0} ms | {:.0} ms | {c:.0} ms | {vertices} | {parts} |",
            jpeg.len() as f64 / 1e6,
            d + f + m
        );
    }
    Ok(())
}
