//! A picture cut out of its paper: the texture of a mesh made from a
//! picture whose background was removed.
//!
//! The mesh reaches a little beyond the silhouette (its margin, and the
//! simplified outline), and thin strokes are meshed inflated; drawn with
//! the picture as it is, the paper there would show as a light fringe
//! around the character. So the texture gets an alpha:
//!
//! - *opaque* pixels (the drawing: ink and the paper it encloses) keep
//!   their colour, alpha 1;
//! - a pixel within [`REACH`] pixels of an opaque one is taken as a blend
//!   `C = a·F + (1 − a)·P` of the nearest opaque pixel's colour `F` and the
//!   paper `P` under it (the anti-aliased or blurred edge of a stroke). Its
//!   cover `a` is the projection of `C − P` on `F − P`,
//!
//!   ```text
//!   a = ((C − P) · (F − P)) / |F − P|²,   clamped to [0, 1],
//!   ```
//!
//!   then ramped so that the paper's noise (a tenth of the contrast) stays
//!   transparent; the pixel becomes `F` with alpha `a`: the paper's colour
//!   is taken out, not just faded;
//! - every other pixel is transparent (its colour kept, so that a viewer
//!   filtering straight alpha blends nothing foreign).
//!
//! Where the drawing is as light as the paper (`|F − P|` within 4 % of
//! full scale) there is nothing to unmix and the pixel is transparent.

use image::RgbaImage;

/// How far from the drawing, in pixels, a pixel may be part of its edge.
pub(crate) const REACH: i32 = 2;

/// Covers below this fraction of the contrast are the paper's noise.
const NOISE: f32 = 0.1;

/// Contrasts `|F − P|` below this (of 255, per channel) are not unmixed.
const MIN_CONTRAST: f32 = 0.04 * 255.0;

/// `picture` with alpha from `opaque(x, y)` (a pixel of the drawing) and
/// `paper(x, y)` (the paper's colour under a pixel, channels of 255): see
/// the module docs. Straight alpha; `picture`'s own alpha is not read.
pub(crate) fn cut_out(
    picture: &RgbaImage,
    opaque: impl Fn(u32, u32) -> bool,
    paper: impl Fn(u32, u32) -> [f32; 3],
) -> RgbaImage {
    let (w, h) = picture.dimensions();
    let mut out = picture.clone();
    let n = (w as usize) * (h as usize);
    let mut solid = Vec::with_capacity(n);
    for y in 0..h {
        for x in 0..w {
            solid.push(opaque(x, y));
        }
    }
    let index = |x: u32, y: u32| y as usize * w as usize + x as usize;
    // The squared distance to the nearest opaque pixel within REACH (u8::MAX:
    // none), and that pixel's colour, splatted from the opaque pixels along
    // the outline (the only ones that can be nearest to a pixel outside).
    let mut nearest = vec![u8::MAX; n];
    let mut colour = vec![[0u8; 3]; n];
    for y in 0..h {
        for x in 0..w {
            if !solid[index(x, y)] {
                continue;
            }
            let on_outline = [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().any(|&(dx, dy)| {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                nx >= 0 && ny >= 0 && nx < i64::from(w) && ny < i64::from(h) && !solid[index(nx as u32, ny as u32)]
            });
            if !on_outline {
                continue;
            }
            let p = picture.get_pixel(x, y).0;
            for dy in -REACH..=REACH {
                for dx in -REACH..=REACH {
                    let d2 = (dx * dx + dy * dy) as u8;
                    let (nx, ny) = (i64::from(x) + i64::from(dx), i64::from(y) + i64::from(dy));
                    if i32::from(d2) > REACH * REACH || nx < 0 || ny < 0 || nx >= i64::from(w) || ny >= i64::from(h) {
                        continue;
                    }
                    let i = index(nx as u32, ny as u32);
                    if !solid[i] && d2 < nearest[i] {
                        nearest[i] = d2;
                        colour[i] = [p[0], p[1], p[2]];
                    }
                }
            }
        }
    }
    for y in 0..h {
        for x in 0..w {
            let i = index(x, y);
            let pixel = out.get_pixel_mut(x, y);
            if solid[i] {
                pixel.0[3] = u8::MAX;
                continue;
            }
            if nearest[i] == u8::MAX {
                pixel.0[3] = 0;
                continue;
            }
            let (c, f, p) = (pixel.0, colour[i], paper(x, y));
            let (mut dot, mut contrast, mut largest) = (0.0f32, 0.0f32, 0.0f32);
            for k in 0..3 {
                let along = f32::from(f[k]) - p[k];
                dot += (f32::from(c[k]) - p[k]) * along;
                contrast += along * along;
                largest = largest.max(along.abs());
            }
            let cover = if largest < MIN_CONTRAST { 0.0 } else { (dot / contrast).clamp(0.0, 1.0) };
            let alpha = ((cover - NOISE) / (1.0 - 2.0 * NOISE)).clamp(0.0, 1.0);
            pixel.0 = [f[0], f[1], f[2], (alpha * 255.0).round() as u8];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    const PAPER: [f32; 3] = [240.0, 235.0, 220.0];

    /// A `size²` picture of a disc of `ink` on PAPER, each pixel's colour the
    /// blend by its exact cover (16 × 16 samples), and that cover.
    fn disc(size: u32, radius: f64, ink: [u8; 3]) -> (RgbaImage, Vec<f32>) {
        let centre = f64::from(size) / 2.0;
        let mut covers = Vec::new();
        let picture = RgbaImage::from_fn(size, size, |x, y| {
            let mut inside = 0;
            for sy in 0..16 {
                for sx in 0..16 {
                    let px = f64::from(x) + (f64::from(sx) + 0.5) / 16.0;
                    let py = f64::from(y) + (f64::from(sy) + 0.5) / 16.0;
                    inside += usize::from(((px - centre).powi(2) + (py - centre).powi(2)).sqrt() < radius);
                }
            }
            let a = inside as f32 / 256.0;
            covers.push(a);
            let mix = |k: usize| (a * f32::from(ink[k]) + (1.0 - a) * PAPER[k]).round() as u8;
            Rgba([mix(0), mix(1), mix(2), 255])
        });
        (picture, covers)
    }

    #[test]
    fn the_edge_of_a_disc_gets_its_cover_as_alpha_and_the_inks_colour() {
        let (size, radius, ink) = (40u32, 12.3, [20u8, 30, 90]);
        let (picture, covers) = disc(size, radius, ink);
        // The drawing as a threshold at half cover would find it.
        let out = cut_out(&picture, |x, y| covers[(y * size + x) as usize] >= 0.5, |_, _| PAPER);
        let mut worst = 0.0f32;
        for y in 0..size {
            for x in 0..size {
                let cover = covers[(y * size + x) as usize];
                let p = out.get_pixel(x, y).0;
                let alpha = f32::from(p[3]) / 255.0;
                if cover >= 0.5 {
                    assert_eq!(p, picture.get_pixel(x, y).0, "opaque pixels keep their colour");
                    assert_eq!(p[3], 255);
                    continue;
                }
                // The ramp that keeps the paper's noise out moves covers by
                // at most NOISE; the nearest opaque pixel's colour is a
                // blend of at least half ink.
                worst = worst.max((alpha - cover).abs());
                if alpha > 0.0 {
                    // Composited over black, no paper shows: at most the
                    // ink's own light, and what a half-ink pixel adds.
                    for k in 0..3 {
                        let over_black = alpha * f32::from(p[k]);
                        let bound = alpha * (0.5 * f32::from(ink[k]) + 0.5 * PAPER[k]) + 1.0;
                        assert!(over_black <= bound, "pixel ({x}, {y}) channel {k}: {over_black} > {bound}");
                    }
                }
            }
        }
        assert!(worst <= 0.2, "alpha within 0.2 of the cover everywhere, worst {worst}");
        // Far from the disc, the paper is transparent.
        assert_eq!(out.get_pixel(1, 1).0[3], 0);
        assert_eq!(out.get_pixel(size / 2, 2).0[3], 0);
    }

    #[test]
    fn paper_near_the_drawing_is_transparent_and_ink_like_the_paper_is_not_unmixed() {
        // A vertical ink line at x = 10 on noisy paper: the paper around it,
        // though within REACH, gets no alpha.
        let noise = |x: u32, y: u32| ((x * 7 + y * 13) % 5) as f32 - 2.0;
        let picture = RgbaImage::from_fn(21, 9, |x, y| {
            if x == 10 {
                Rgba([10, 10, 10, 255])
            } else {
                let n = noise(x, y);
                Rgba([(PAPER[0] + n) as u8, (PAPER[1] + n) as u8, (PAPER[2] + n) as u8, 255])
            }
        });
        let out = cut_out(&picture, |x, _| x == 10, |_, _| PAPER);
        for y in 0..9 {
            assert_eq!(out.get_pixel(10, y).0, [10, 10, 10, 255]);
            for x in [8, 9, 11, 12] {
                assert_eq!(out.get_pixel(x, y).0[3], 0, "paper at ({x}, {y}) next to the line");
                assert_eq!(out.get_pixel(x, y).0[..3], [10, 10, 10], "coloured as the line, for filtering");
            }
            assert_eq!(out.get_pixel(0, y).0[3], 0);
        }
        // A drawing the paper's own colour: nothing to unmix next to it.
        let flat = RgbaImage::from_pixel(9, 9, Rgba([240, 235, 220, 255]));
        let out = cut_out(&flat, |x, _| x < 4, |_, _| PAPER);
        assert_eq!(out.get_pixel(3, 4).0[3], 255);
        assert_eq!(out.get_pixel(4, 4).0[3], 0);
    }

    #[test]
    fn empty_and_all_opaque_pictures() {
        let empty = RgbaImage::new(0, 0);
        assert_eq!(cut_out(&empty, |_, _| true, |_, _| PAPER).dimensions(), (0, 0));
        let picture = RgbaImage::from_pixel(3, 2, Rgba([1, 2, 3, 7]));
        let out = cut_out(&picture, |_, _| true, |_, _| PAPER);
        assert!(out.pixels().all(|p| p.0 == [1, 2, 3, 255]));
    }
}
