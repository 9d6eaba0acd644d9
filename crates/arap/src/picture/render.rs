//! A software rasteriser for textured triangle meshes.
//!
//! Each triangle is mapped from mesh coordinates (y up) to output pixels (y
//! down, pixel `(c, r)` covering `[c, c+1] × [r, r+1]`) by the [`View`], then
//! every pixel centre `p` near it is tested with the three edge functions
//!
//! ```text
//! E_k(p) = s · (P_{k+1} − P_k) × (p − P_k),     s = sign of the triangle's area,
//! ```
//!
//! which are positive inside whatever the triangle's orientation (a folded
//! deformed triangle is drawn too). The barycentric weight of corner `k + 2`
//! is `E_k / (2·area)`, which interpolates the texture coordinates.
//!
//! Edges inside the mesh (shared by two triangles) are hard: a pixel belongs
//! to a triangle when `E_k ≥ 0`, so neighbours tile the plane without gaps
//! or seams. Edges on the mesh's boundary are anti-aliased: with
//! `d_k = E_k / |P_{k+1} − P_k|` the signed distance in pixels, the pixel's
//! coverage is `clamp(½ + d_k, 0, 1)` (the fraction of a pixel-wide box cut
//! by a straight edge, to first order), multiplied over boundary edges.
//!
//! The texture is sampled bilinearly in premultiplied alpha (so transparent
//! texels lend no colour), clamped at its edges, with texel `(i, j)` at
//! `u = (i + ½)/W`, `v = 1 − (j + ½)/H`. The sample's alpha is multiplied by
//! the coverage and composited *over* the output, which holds straight
//! (non-premultiplied) RGBA: with `a_s`, `a_d` the source and destination
//! alphas,
//!
//! ```text
//! a = a_s + a_d·(1 − a_s),   rgb = (rgb_s·a_s + rgb_d·a_d·(1 − a_s)) / a.
//! ```
//!
//! Triangles are drawn in order (painter's order): where deformed triangles
//! overlap, later ones cover earlier ones. The order is the mesh's triangle
//! order unless [`TexturedMesh::with_draw_order`] sets another (such as
//! [`draw_order`](crate::draw_order) of the overlap pins).

use glam::DVec2;
use image::RgbaImage;

use super::PictureMesh;
use crate::Error;

/// The rectangle of mesh coordinates that the output shows: `min` at the
/// output's bottom-left corner, `max` at its top-right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Mesh coordinates of the output's bottom-left corner.
    pub min: DVec2,
    /// Mesh coordinates of the output's top-right corner.
    pub max: DVec2,
}

impl View {
    /// The view that puts a picture mesh's rest pose on its picture:
    /// `[0, width] × [0, height]`.
    pub fn picture(width: u32, height: u32) -> Self {
        Self { min: DVec2::ZERO, max: DVec2::new(f64::from(width), f64::from(height)) }
    }

    /// The smallest view of the aspect ratio of a `width × height` output that
    /// contains `[min, max]`, centred on it.
    pub fn fit(min: DVec2, max: DVec2, width: u32, height: u32) -> Self {
        let size = (max - min).max(DVec2::splat(f64::MIN_POSITIVE));
        let aspect = f64::from(width.max(1)) / f64::from(height.max(1));
        let shown = if size.x / size.y > aspect {
            DVec2::new(size.x, size.x / aspect)
        } else {
            DVec2::new(size.y * aspect, size.y)
        };
        let centre = 0.5 * (min + max);
        Self { min: centre - 0.5 * shown, max: centre + 0.5 * shown }
    }
}

/// A mesh's triangles with texture coordinates per corner and its boundary
/// edges, prepared once for drawing many frames.
#[derive(Debug, Clone)]
pub struct TexturedMesh {
    vertex_count: usize,
    triangles: Vec<[u32; 3]>,
    /// Texture coordinates of each triangle's corners.
    uv: Vec<[DVec2; 3]>,
    /// Bit `k` set: edge `k` (corner `k` to `k + 1`) is on the mesh's boundary.
    boundary: Vec<u8>,
}

impl TexturedMesh {
    /// Prepares a mesh of `vertex_count` vertices for drawing. `texcoords`
    /// are per vertex when `texcoord_triangles` is `None`, otherwise
    /// `texcoord_triangles[t][k]` indexes the coordinates of corner `k` of
    /// triangle `t` (as OBJ faces `f v/vt` have them).
    ///
    /// # Errors
    /// [`Error::IndexOutOfRange`] or [`Error::TexcoordOutOfRange`] for an
    /// index out of range, [`Error::CountMismatch`] when `texcoord_triangles`
    /// does not have one entry per triangle.
    pub fn new(
        vertex_count: usize,
        triangles: &[[u32; 3]],
        texcoords: &[DVec2],
        texcoord_triangles: Option<&[[u32; 3]]>,
    ) -> Result<Self, Error> {
        let corners = texcoord_triangles.unwrap_or(triangles);
        if corners.len() != triangles.len() {
            return Err(Error::CountMismatch {
                what: "triangles of texture coordinates",
                got: corners.len(),
                per: "triangles",
                expected: triangles.len(),
            });
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= vertex_count) {
                return Err(Error::IndexOutOfRange { triangle: t, index: u64::from(v), vertex_count });
            }
        }
        let mut uv = Vec::with_capacity(triangles.len());
        for (t, c) in corners.iter().enumerate() {
            if let Some(&i) = c.iter().find(|&&i| i as usize >= texcoords.len()) {
                return Err(Error::TexcoordOutOfRange {
                    triangle: t,
                    index: u64::from(i),
                    texcoord_count: texcoords.len(),
                });
            }
            uv.push(c.map(|i| texcoords[i as usize]));
        }
        Ok(Self { vertex_count, triangles: triangles.to_vec(), uv, boundary: boundary_edges(triangles) })
    }

    /// The same mesh drawn in `order` (triangle indices, back to front; see
    /// [`draw_order`](crate::draw_order)) instead of index order.
    ///
    /// # Errors
    /// [`Error::CountMismatch`] when `order` is not a permutation of the
    /// triangle indices.
    pub fn with_draw_order(mut self, order: &[u32]) -> Result<Self, Error> {
        let count = self.triangles.len();
        let mut seen = vec![false; count];
        for &t in order {
            match seen.get_mut(t as usize) {
                Some(s) if !*s => *s = true,
                _ => {
                    return Err(Error::CountMismatch {
                        what: "draw order entries (each triangle once)",
                        got: order.len(),
                        per: "triangles",
                        expected: count,
                    });
                }
            }
        }
        if order.len() != count {
            return Err(Error::CountMismatch {
                what: "draw order entries",
                got: order.len(),
                per: "triangles",
                expected: count,
            });
        }
        self.triangles = order.iter().map(|&t| self.triangles[t as usize]).collect();
        self.uv = order.iter().map(|&t| self.uv[t as usize]).collect();
        self.boundary = order.iter().map(|&t| self.boundary[t as usize]).collect();
        Ok(self)
    }

    /// Prepares a picture mesh (per-vertex texture coordinates).
    pub fn from_picture(picture: &PictureMesh) -> Self {
        let triangles = picture.mesh.triangles();
        Self {
            vertex_count: picture.mesh.vertex_count(),
            triangles: triangles.to_vec(),
            uv: triangles.iter().map(|t| t.map(|v| picture.texcoords[v as usize])).collect(),
            boundary: boundary_edges(triangles),
        }
    }

    /// Draws the mesh with its vertices at `positions` over `out`, showing
    /// `view`, textured with `texture`.
    ///
    /// # Errors
    /// [`Error::CountMismatch`] when `positions` does not have one entry per vertex.
    pub fn draw(
        &self,
        positions: &[DVec2],
        texture: &RgbaImage,
        view: &View,
        out: &mut RgbaImage,
    ) -> Result<(), Error> {
        if positions.len() != self.vertex_count {
            return Err(Error::CountMismatch {
                what: "positions",
                got: positions.len(),
                per: "vertices",
                expected: self.vertex_count,
            });
        }
        if texture.width() == 0 || texture.height() == 0 || out.width() == 0 || out.height() == 0 {
            return Ok(());
        }
        let (w, h) = (f64::from(out.width()), f64::from(out.height()));
        let size = view.max - view.min;
        let scale = DVec2::new(w / size.x, h / size.y);
        let to_screen = |p: DVec2| DVec2::new((p.x - view.min.x) * scale.x, (view.max.y - p.y) * scale.y);
        let sampler = Sampler::new(texture);
        for (t, tri) in self.triangles.iter().enumerate() {
            let corners = tri.map(|v| to_screen(positions[v as usize]));
            draw_triangle(corners, self.uv[t], self.boundary[t], &sampler, out);
        }
        Ok(())
    }
}

/// Renders a textured mesh with its vertices at `positions` to a new
/// transparent `width × height` picture showing `view`.
///
/// # Errors
/// As [`TexturedMesh::draw`].
pub fn render_textured(
    mesh: &TexturedMesh,
    positions: &[DVec2],
    texture: &RgbaImage,
    width: u32,
    height: u32,
    view: &View,
) -> Result<RgbaImage, Error> {
    let mut out = RgbaImage::new(width, height);
    mesh.draw(positions, texture, view, &mut out)?;
    Ok(out)
}

/// Bit `k` of entry `t`: edge `k` of triangle `t` is used by no other triangle.
fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<u8> {
    let key = |a: u32, b: u32| (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
    let mut edges: Vec<(u64, u32)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(t, tri)| (0..3).map(move |k| (key(tri[k], tri[(k + 1) % 3]), (t as u32) * 3 + k as u32)))
        .collect();
    edges.sort_unstable();
    let mut boundary = vec![0u8; triangles.len()];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j].0 == edges[i].0 {
            j += 1;
        }
        if j - i == 1 {
            let (t, k) = (edges[i].1 / 3, edges[i].1 % 3);
            boundary[t as usize] |= 1 << k;
        }
        i = j;
    }
    boundary
}

/// Bilinear, premultiplied, clamped sampling of an RGBA texture.
struct Sampler<'a> {
    texels: &'a [u8],
    width: usize,
    height: usize,
}

impl<'a> Sampler<'a> {
    fn new(texture: &'a RgbaImage) -> Self {
        Self { texels: texture.as_raw(), width: texture.width() as usize, height: texture.height() as usize }
    }

    /// Premultiplied RGBA (0 to 1) at texture coordinates `(u, v)`.
    fn sample(&self, u: f64, v: f64) -> [f32; 4] {
        let x = (u * self.width as f64 - 0.5).clamp(0.0, (self.width - 1) as f64);
        let y = ((1.0 - v) * self.height as f64 - 0.5).clamp(0.0, (self.height - 1) as f64);
        // NaN coordinates clamp to NaN; `as usize` makes them 0.
        let (x0, y0) = (x as usize, y as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let (fx, fy) = (if fx.is_finite() { fx } else { 0.0 }, if fy.is_finite() { fy } else { 0.0 });
        let mut sum = [0.0f32; 4];
        for (xi, yi, weight) in
            [(x0, y0, (1.0 - fx) * (1.0 - fy)), (x1, y0, fx * (1.0 - fy)), (x0, y1, (1.0 - fx) * fy), (x1, y1, fx * fy)]
        {
            if weight == 0.0 {
                continue;
            }
            let at = 4 * (yi * self.width + xi);
            let texel = &self.texels[at..at + 4];
            let a = f32::from(texel[3]) * (weight / 255.0);
            let c = a / 255.0;
            sum[0] += f32::from(texel[0]) * c;
            sum[1] += f32::from(texel[1]) * c;
            sum[2] += f32::from(texel[2]) * c;
            sum[3] += a;
        }
        sum
    }
}

/// Draws one triangle (screen corners, texture corners, boundary bits).
fn draw_triangle(p: [DVec2; 3], uv: [DVec2; 3], boundary: u8, sampler: &Sampler<'_>, out: &mut RgbaImage) {
    let twice_area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
    if !twice_area.is_finite() || twice_area == 0.0 {
        return;
    }
    let sign = twice_area.signum();
    let (width, height) = (out.width() as usize, out.height() as usize);
    // Boundary edges reach half a pixel further.
    let grow = if boundary != 0 { 1.0 } else { 0.0 };
    let lo = p[0].min(p[1]).min(p[2]) - grow;
    let hi = p[0].max(p[1]).max(p[2]) + grow;
    // Pixel centres c + ½ in [lo, hi].
    let x0 = (lo.x - 0.5).ceil().max(0.0);
    let y0 = (lo.y - 0.5).ceil().max(0.0);
    let x1 = (hi.x - 0.5).floor().min(width as f64 - 1.0);
    let y1 = (hi.y - 0.5).floor().min(height as f64 - 1.0);
    if x0 > x1 || y0 > y1 {
        return;
    }
    let (x0, y0, x1, y1) = (x0 as usize, y0 as usize, x1 as usize, y1 as usize);

    // E_k(x, y) = a_k·x + b_k·y + c_k, positive inside.
    let mut a = [0.0; 3];
    let mut b = [0.0; 3];
    let mut c = [0.0; 3];
    let mut inverse_length = [0.0; 3];
    for k in 0..3 {
        let (from, to) = (p[k], p[(k + 1) % 3]);
        let e = to - from;
        a[k] = -sign * e.y;
        b[k] = sign * e.x;
        c[k] = sign * (e.y * from.x - e.x * from.y);
        inverse_length[k] = 1.0 / e.length();
    }
    let inverse_area = 1.0 / twice_area.abs();
    let is_boundary = [boundary & 1 != 0, boundary & 2 != 0, boundary & 4 != 0];
    let raw = out.as_mut();
    for y in y0..=y1 {
        let (px0, py) = (x0 as f64 + 0.5, y as f64 + 0.5);
        // Edge functions at the row's first pixel, then stepped by a_k per pixel.
        let mut e = [0; 3].map(|_| 0.0);
        for k in 0..3 {
            e[k] = a[k] * px0 + b[k] * py + c[k];
        }
        for x in x0..=x1 {
            let here = e;
            for k in 0..3 {
                e[k] += a[k];
            }
            let e = here;
            if (!is_boundary[0] && e[0] < 0.0) || (!is_boundary[1] && e[1] < 0.0) || (!is_boundary[2] && e[2] < 0.0) {
                continue;
            }
            let mut coverage = 1.0f64;
            for k in 0..3 {
                if is_boundary[k] {
                    coverage *= (0.5 + e[k] * inverse_length[k]).clamp(0.0, 1.0);
                }
            }
            if coverage <= 0.0 {
                continue;
            }
            // Weight of corner k + 2 is E_k / (2·area).
            let (l0, l1, l2) = (e[1] * inverse_area, e[2] * inverse_area, e[0] * inverse_area);
            let u = l0 * uv[0].x + l1 * uv[1].x + l2 * uv[2].x;
            let v = l0 * uv[0].y + l1 * uv[1].y + l2 * uv[2].y;
            let s = sampler.sample(u, v);
            let alpha = s[3] * coverage as f32;
            if alpha <= 0.0 {
                continue;
            }
            let at = 4 * (y * width + x);
            composite(&mut raw[at..at + 4], s, alpha);
        }
    }
}

/// `v` (0 to 255) rounded to a byte. (`f32::round` is a library call on
/// baseline x86-64; this is one instruction.)
fn to_byte(v: f32) -> u8 {
    (v.clamp(0.0, 255.0) + 0.5) as u8
}

/// Composites premultiplied sample `s` with alpha replaced by `alpha` (its
/// alpha times coverage) over a straight-alpha pixel.
fn composite(dst: &mut [u8], s: [f32; 4], alpha: f32) {
    // Straight colour of the sample, 0 to 255.
    let straight = [s[0] / s[3], s[1] / s[3], s[2] / s[3]].map(|c| c * 255.0);
    let da = f32::from(dst[3]) / 255.0;
    if da == 0.0 {
        for k in 0..3 {
            dst[k] = to_byte(straight[k]);
        }
        dst[3] = to_byte(alpha * 255.0);
        return;
    }
    let keep = da * (1.0 - alpha);
    let a = alpha + keep;
    for k in 0..3 {
        dst[k] = to_byte((straight[k] * alpha + f32::from(dst[k]) * keep) / a);
    }
    dst[3] = to_byte(a * 255.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_triangles_cover_earlier_ones_and_bad_positions_draw_nothing() {
        // Left half red, right half blue.
        let texture = RgbaImage::from_fn(2, 1, |x, _| {
            if x == 0 { image::Rgba([255, 0, 0, 255]) } else { image::Rgba([0, 0, 255, 255]) }
        });
        let positions = [DVec2::new(0.0, 0.0), DVec2::new(8.0, 0.0), DVec2::new(4.0, 8.0)];
        let red = [DVec2::new(0.25, 0.5); 3];
        let blue = [DVec2::new(0.75, 0.5); 3];
        let texcoords = [red, blue].concat();
        // The same triangle twice (clockwise the second time), red then blue.
        let mesh = TexturedMesh::new(3, &[[0, 1, 2], [0, 2, 1]], &texcoords, Some(&[[0, 1, 2], [3, 4, 5]])).unwrap();
        let out = render_textured(&mesh, &positions, &texture, 8, 8, &View::picture(8, 8)).unwrap();
        assert_eq!(*out.get_pixel(4, 6), image::Rgba([0, 0, 255, 255]));
        // Anti-aliased boundary: the apex row is partly covered, the corners outside empty.
        assert_eq!(out.get_pixel(0, 0)[3], 0);
        let nan = [DVec2::new(f64::NAN, 0.0), DVec2::new(1e300, -1e300), DVec2::new(4.0, 8.0)];
        let out = render_textured(&mesh, &nan, &texture, 8, 8, &View::picture(8, 8)).unwrap();
        assert!(out.pixels().all(|p| p[3] == 0));
        assert!(render_textured(&mesh, &positions[..2], &texture, 8, 8, &View::picture(8, 8)).is_err());
        assert!(TexturedMesh::new(3, &[[0, 1, 3]], &texcoords, None).is_err());
    }

    #[test]
    fn boundary_edges_of_two_triangles() {
        let b = boundary_edges(&[[0, 1, 2], [0, 2, 3]]);
        // Triangle 0: edges 01, 12 on the boundary, 20 shared; triangle 1: 02 shared, 23 and 30 boundary.
        assert_eq!(b, vec![0b011, 0b110]);
    }

    #[test]
    fn a_square_over_its_texture_reproduces_it() {
        let mut texture = RgbaImage::new(4, 4);
        for (x, y, p) in texture.enumerate_pixels_mut() {
            *p = image::Rgba([(x * 60) as u8, (y * 60) as u8, 200, 255]);
        }
        let positions = [DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0), DVec2::new(4.0, 4.0), DVec2::new(0.0, 4.0)];
        let texcoords: Vec<DVec2> = positions.iter().map(|p| *p / 4.0).collect();
        let mesh = TexturedMesh::new(4, &[[0, 1, 2], [0, 2, 3]], &texcoords, None).unwrap();
        let out = render_textured(&mesh, &positions, &texture, 4, 4, &View::picture(4, 4)).unwrap();
        assert_eq!(out, texture);
        // Twice the size: still opaque everywhere, corners keep their texels.
        let big = render_textured(&mesh, &positions, &texture, 8, 8, &View::picture(4, 4)).unwrap();
        assert!(big.pixels().all(|p| p[3] == 255));
        assert_eq!(big.get_pixel(0, 0), texture.get_pixel(0, 0));
        assert_eq!(big.get_pixel(7, 7), texture.get_pixel(3, 3));
    }
}
