//! Draws the bundled example pictures into `assets/`:
//! `character.png` (a figure on a transparent background), `ring.png` (a
//! shape with a hole) and `two_parts.png` (two separate blobs), 512 x 512,
//! with anti-aliased edges; and `drawing.jpg`, a phone photo of an outline
//! drawing on paper (1024 x 768: off-white paper, a light gradient, a soft
//! shadow on the left, fibres, noise, JPEG), drawn by the generator the
//! background-removal tests use (`crates/arap/tests/support/drawings.rs`).
//!
//! Run with `cargo run -p arap --features image --example make_pictures`.
//!
//! Every shape is a signed distance function `d` (pixels, negative inside);
//! a pixel's alpha is `clamp(½ − d, 0, 1)` at its centre, a one-pixel ramp
//! across the edge, which is the usual anti-aliasing of a straight edge.

use std::path::Path;

use image::{Rgba, RgbaImage};

// The example takes one drawing of the test support (which allows the rest to go unused).
#[path = "../tests/support/mod.rs"]
mod support;

const SIZE: u32 = 512;

type Vec2 = [f64; 2];

fn length(v: Vec2) -> f64 {
    v[0].hypot(v[1])
}

fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn circle(p: Vec2, centre: Vec2, radius: f64) -> f64 {
    length(sub(p, centre)) - radius
}

/// A segment from `a` to `b` thickened by `radius`.
fn capsule(p: Vec2, a: Vec2, b: Vec2, radius: f64) -> f64 {
    let (pa, ba) = (sub(p, a), sub(b, a));
    let t = ((pa[0] * ba[0] + pa[1] * ba[1]) / (ba[0] * ba[0] + ba[1] * ba[1])).clamp(0.0, 1.0);
    length([pa[0] - t * ba[0], pa[1] - t * ba[1]]) - radius
}

/// An axis-aligned ellipse (approximate distance, exact on the axes; good
/// enough for a one-pixel ramp).
fn ellipse(p: Vec2, centre: Vec2, radii: Vec2) -> f64 {
    let q = sub(p, centre);
    let k = length([q[0] / radii[0], q[1] / radii[1]]);
    (k - 1.0) * radii[0].min(radii[1])
}

fn coverage(d: f64) -> f64 {
    (0.5 - d).clamp(0.0, 1.0)
}

fn mix(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

/// A hue (0 to 1) at full saturation and value.
fn hue(h: f64) -> [f64; 3] {
    let h = h.rem_euclid(1.0) * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    match h as u32 {
        0 => [1.0, x, 0.0],
        1 => [x, 1.0, 0.0],
        2 => [0.0, 1.0, x],
        3 => [0.0, x, 1.0],
        4 => [x, 0.0, 1.0],
        _ => [1.0, 0.0, x],
    }
}

/// Draws a picture from a function giving, at a pixel centre, the shape's
/// distance and colour.
fn draw(shade: impl Fn(Vec2) -> (f64, [f64; 3])) -> RgbaImage {
    RgbaImage::from_fn(SIZE, SIZE, |x, y| {
        let (d, colour) = shade([f64::from(x) + 0.5, f64::from(y) + 0.5]);
        let a = coverage(d);
        if a <= 0.0 {
            return Rgba([0, 0, 0, 0]);
        }
        let [r, g, b] = colour.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
        Rgba([r, g, b, (a * 255.0).round() as u8])
    })
}

/// A round figure waving: head, body, two arms, two legs.
fn character(p: Vec2) -> (f64, [f64; 3]) {
    let head = circle(p, [256.0, 120.0], 82.0);
    let body = ellipse(p, [256.0, 300.0], [96.0, 112.0]);
    let left_arm = capsule(p, [190.0, 255.0], [78.0, 170.0], 30.0);
    let right_arm = capsule(p, [322.0, 260.0], [436.0, 330.0], 30.0);
    let left_leg = capsule(p, [215.0, 385.0], [190.0, 470.0], 34.0);
    let right_leg = capsule(p, [297.0, 385.0], [324.0, 470.0], 34.0);
    let parts = [head, body, left_arm, right_arm, left_leg, right_leg];
    let d = parts.iter().copied().fold(f64::INFINITY, f64::min);
    // The part whose surface is nearest (inside: the one most inside).
    let part = (0..parts.len()).min_by(|&a, &b| parts[a].total_cmp(&parts[b])).unwrap_or(0);
    let mut colour = match part {
        0 => [1.0, 0.82, 0.45],
        1 => {
            // Stripes across the body, so that bending shows.
            let stripe = ((p[1] - 190.0) / 28.0).floor() as i64;
            if stripe % 2 == 0 { [0.85, 0.2, 0.25] } else { [0.2, 0.45, 0.9] }
        }
        2 | 3 => mix([0.15, 0.7, 0.35], [0.95, 0.85, 0.2], ((p[0] - 256.0).abs() - 60.0) / 130.0),
        _ => mix([0.45, 0.25, 0.7], [0.2, 0.15, 0.35], (p[1] - 380.0) / 110.0),
    };
    if part == 0 {
        // Eyes, pupils, a smile, cheeks.
        for eye in [[226.0, 105.0], [286.0, 105.0]] {
            colour = mix(colour, [1.0, 1.0, 1.0], coverage(circle(p, eye, 17.0)));
            colour = mix(colour, [0.1, 0.1, 0.15], coverage(circle(p, [eye[0] + 4.0, eye[1] + 3.0], 8.0)));
        }
        let smile = (circle(p, [256.0, 130.0], 42.0).abs() - 4.0).max(135.0 - p[1]);
        colour = mix(colour, [0.55, 0.15, 0.15], coverage(smile));
        for cheek in [[205.0, 148.0], [307.0, 148.0]] {
            colour = mix(colour, [1.0, 0.55, 0.5], 0.6 * coverage(circle(p, cheek, 12.0)));
        }
    }
    // Outline ink, two pixels wide, just inside the edge.
    colour = mix(colour, [0.12, 0.1, 0.12], coverage((d + 2.5).abs() - 1.0) * 0.9);
    (d, colour)
}

/// A ring with a rainbow around it.
fn ring(p: Vec2) -> (f64, [f64; 3]) {
    let r = length(sub(p, [256.0, 256.0]));
    let d = (r - 218.0).max(96.0 - r);
    let angle = (p[1] - 256.0).atan2(p[0] - 256.0) / std::f64::consts::TAU;
    let shade = 0.75 + 0.25 * ((r - 96.0) / 122.0);
    (d, hue(angle).map(|c| c * shade))
}

/// Two blobs, well apart: an ellipse with a checker pattern and a
/// three-lobed blob with a gradient.
fn two_parts(p: Vec2) -> (f64, [f64; 3]) {
    let left = ellipse(p, [140.0, 190.0], [105.0, 150.0]);
    let lobes = [[370.0, 300.0], [420.0, 390.0], [320.0, 400.0]]
        .iter()
        .map(|&c| circle(p, c, 72.0))
        .fold(f64::INFINITY, f64::min);
    if left < lobes {
        let checker = ((p[0] / 32.0).floor() + (p[1] / 32.0).floor()) as i64 % 2 == 0;
        (left, if checker { [0.95, 0.6, 0.1] } else { [0.1, 0.55, 0.55] })
    } else {
        (lobes, mix([0.9, 0.2, 0.6], [0.25, 0.3, 0.95], (p[1] - 230.0) / 240.0))
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    std::fs::create_dir_all(&assets)?;
    for (name, picture) in [("character", draw(character)), ("ring", draw(ring)), ("two_parts", draw(two_parts))] {
        let path = assets.join(format!("{name}.png"));
        picture.save(&path)?;
        println!("wrote {}", path.display());
    }
    let sheet = support::drawings::Sheet { noise: 2.0, jpeg_quality: Some(85), ..Default::default() };
    let photo = support::drawings::photograph(&support::drawings::bundled_drawing(), &sheet);
    let path = assets.join("drawing.jpg");
    std::fs::write(&path, &photo.bytes)?;
    println!("wrote {} ({} bytes)", path.display(), photo.bytes.len());
    Ok(())
}
