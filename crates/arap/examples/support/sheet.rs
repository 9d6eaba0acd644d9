//! The scene both export timings use: a 10k-vertex textured sheet whose
//! right edge's corners swing up while the left edge's corners stay.

use arap::{DVec2, Handle, Mesh, shapes};

pub struct Sheet {
    pub mesh: Mesh,
    /// Texture coordinates: the sheet's bounds mapped onto the unit square.
    pub texcoords: Vec<DVec2>,
    /// A 512 x 512 texture with detail (a checkerboard over a gradient), so
    /// that the PNG and GIF encoders have real work.
    pub texture: image::RgbaImage,
    /// The four corners, pinned.
    pub handles: Vec<Handle>,
    rest: Vec<DVec2>,
}

impl Sheet {
    /// A 12.5 x 8 sheet of 125 x 80 squares: 126 * 81 = 10 206 vertices.
    pub fn new() -> Result<Self, arap::Error> {
        let (columns, rows) = (125u32, 80u32);
        let mesh = shapes::bar(12.5, 8.0, columns, rows)?;
        let (lo, hi) = mesh.bounds();
        let texcoords = mesh.positions().iter().map(|&p| (p - lo) / (hi - lo)).collect();
        let texture = image::RgbaImage::from_fn(512, 512, |x, y| {
            let check = ((x / 32) + (y / 32)) % 2 == 0;
            let shade = if check { 255 } else { 150 };
            image::Rgba([(x / 2) as u8, (y / 2) as u8, shade, 255])
        });
        let stride = columns + 1;
        let corners = [0, rows * stride, columns, rows * stride + columns];
        let handles = corners.iter().map(|&v| Handle::Vertex(v)).collect();
        let rest = corners.iter().map(|&v| mesh.positions()[v as usize]).collect();
        Ok(Self { mesh, texcoords, texture, handles, rest })
    }

    /// The corners' targets with the right edge lifted by `k` (0: at rest).
    pub fn lift(&self, k: f64) -> Vec<DVec2> {
        let r = &self.rest;
        vec![r[0], r[1], r[2] + DVec2::new(-2.0 * k, 5.0 * k), r[3] + DVec2::new(-3.0 * k, 4.0 * k)]
    }
}
