//! Pictures: a triangle mesh of a picture's opaque region, and textured
//! rendering of a (deformed) mesh. Needs the `image` feature.
//!
//! # From a picture to a mesh
//! 1. The *opaque mask*: pixels with alpha > 0.5 (alpha ≥
//!    [`PictureMeshOptions::alpha_threshold`] of 255); every pixel when the
//!    picture has no alpha channel. Pictures longer than
//!    [`MAX_GRID_SIDE`] pixels are reduced to cells of a whole number of
//!    pixels first, so time and memory stay bounded (the mesh never needs
//!    that much detail).
//! 2. The mask is dilated by [`PictureMeshOptions::margin_px`] (a distance
//!    transform), clipped to the picture's rectangle, and its outlines are
//!    traced with marching squares: outer boundaries, holes and separate
//!    parts.
//! 3. The outlines are simplified to [`PictureMeshOptions::simplify_px`],
//!    keeping them free of crossings; specks and holes smaller than
//!    [`PictureMeshOptions::min_area_px`] are dropped.
//! 4. A constrained Delaunay triangulation of the outlines (`spade`) is
//!    refined to a minimum angle and a triangle size set by
//!    [`PictureMeshOptions::density`], and only the triangles inside the
//!    region are kept.
//!
//! # Coordinates
//! Mesh vertices are in pixel units with y up and the origin at the
//! picture's bottom-left corner: vertex `(x, y)` is at pixel column `x`, row
//! `height − y` (rows counted from the top, pixel `(c, r)` covering
//! `[c, c+1] × [r, r+1]`). The whole mesh lies in `[0, width] × [0, height]`.
//! Texture coordinates are `u = x / width`, `v = y / height`: u right, v up,
//! both in [0, 1], as OBJ `vt` lines have them. So the rest mesh drawn with
//! [`View::picture`] lies exactly on the picture.
//!
//! Textures whose rows run top to bottom with v pointing down (egui, most
//! GPU APIs) take `(u, 1 − v)`.
//!
//! # Example
//! ```
//! use arap::picture::{self, PictureMeshOptions, TexturedMesh, View};
//!
//! // A 64 x 48 picture: an opaque disc on a transparent background.
//! let (w, h) = (64u32, 48u32);
//! let texture = image::RgbaImage::from_fn(w, h, |x, y| {
//!     let inside = (x as f64 - 32.0).hypot(y as f64 - 24.0) < 20.0;
//!     image::Rgba([200, 80, 40, if inside { 255 } else { 0 }])
//! });
//! // Mesh it (on a worker thread for big pictures: the callback gets the
//! // progress and returns false to cancel).
//! let options = PictureMeshOptions::default().with_density(20);
//! let meshed = picture::mesh_from_rgba(w, h, texture.as_raw(), &options, &mut |_done| true)?;
//! // Draw frames: prepare once, then draw the deformed positions.
//! let textured = TexturedMesh::from_picture(&meshed);
//! let frame = picture::render_textured(&textured, meshed.mesh.positions(), &texture, w, h, &View::picture(w, h))?;
//! assert_eq!(frame.get_pixel(32, 24), texture.get_pixel(32, 24));
//! # Ok::<(), arap::Error>(())
//! ```
//!
//! # The `image` crate
//! Pictures cross this module's API as the [`image`] crate's [`RgbaImage`]
//! (8-bit RGBA, rows from the top), re-exported here so that callers use
//! the version this crate was built with.
//!
//! # Big pictures
//! The pixel count is checked from the file's header before the pixels are
//! decoded ([`MAX_PICTURE_PIXELS`]). Meshing reports its progress to a
//! callback, which can cancel it ([`mesh_from_rgba`]).

pub mod frames;
mod mask;
mod outline;
mod render;
mod simplify;
mod triangulate;

use std::io::Cursor;

use glam::DVec2;
use image::{DynamicImage, ImageDecoder, ImageReader};

pub use frames::{GifWriter, encode_png};
pub use image;
pub use image::RgbaImage;
pub use mask::MAX_GRID_SIDE;
pub use render::{TexturedMesh, View, render_textured};

use crate::{Error, Mesh};

/// The most pixels a picture may have (100 megapixels: 400 MB as RGBA).
/// Checked from the header, before the pixels are decoded.
pub const MAX_PICTURE_PIXELS: u64 = 100_000_000;

/// The largest accepted [`PictureMeshOptions::density`] (about 600 000
/// triangles for a fully opaque square picture, meshed in seconds).
pub const MAX_DENSITY: u32 = 500;

/// How a picture is meshed. Every field has a documented default
/// ([`PictureMeshOptions::default`]); change them with the `with_*` setters
/// (the struct may gain options in later versions):
///
/// ```
/// use arap::picture::PictureMeshOptions;
///
/// let options = PictureMeshOptions::default().with_density(80).with_margin_px(2.0);
/// assert_eq!((options.density, options.margin_px), (80, 2.0));
/// assert!(options.validate().is_ok());
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PictureMeshOptions {
    /// About this many triangle edges across the picture's longer side: the
    /// target edge length is `longer side / density` pixels (but at least 1
    /// pixel). Between 1 and [`MAX_DENSITY`]. Default 40.
    pub density: u32,
    /// How far the mesh reaches beyond the opaque mask, in pixels, so that it
    /// covers the anti-aliased edge. Between 0 and 10 000; default 1.0.
    /// Pictures reduced before tracing (see [`MAX_GRID_SIDE`]) get at least
    /// half a cell more.
    pub margin_px: f64,
    /// The largest distance, in pixels, between the (smoothed) traced outline
    /// and its simplified polygon. Between 0 and 10 000; default 0.5.
    /// Pictures reduced before tracing use at least half a cell.
    pub simplify_px: f64,
    /// Parts and holes enclosing fewer square pixels than this are dropped
    /// (but never the largest part, so a tiny picture still gets a mesh).
    /// Between 0 and 10 000; default 16.0.
    pub min_area_px: f64,
    /// A pixel is opaque when its alpha is at least this (of 255). Default
    /// 128, i.e. alpha > 0.5.
    pub alpha_threshold: u8,
    /// The smallest angle, in degrees, that refinement aims for: between 0
    /// and 33 (beyond that refinement may not terminate). Default 28.
    pub min_angle_deg: f64,
}

impl Default for PictureMeshOptions {
    fn default() -> Self {
        Self {
            density: 40,
            margin_px: 1.0,
            simplify_px: 0.5,
            min_area_px: 16.0,
            alpha_threshold: 128,
            min_angle_deg: 28.0,
        }
    }
}

impl PictureMeshOptions {
    /// Sets [`PictureMeshOptions::density`].
    #[must_use]
    pub fn with_density(mut self, density: u32) -> Self {
        self.density = density;
        self
    }

    /// Sets [`PictureMeshOptions::margin_px`].
    #[must_use]
    pub fn with_margin_px(mut self, margin_px: f64) -> Self {
        self.margin_px = margin_px;
        self
    }

    /// Sets [`PictureMeshOptions::simplify_px`].
    #[must_use]
    pub fn with_simplify_px(mut self, simplify_px: f64) -> Self {
        self.simplify_px = simplify_px;
        self
    }

    /// Sets [`PictureMeshOptions::min_area_px`].
    #[must_use]
    pub fn with_min_area_px(mut self, min_area_px: f64) -> Self {
        self.min_area_px = min_area_px;
        self
    }

    /// Sets [`PictureMeshOptions::alpha_threshold`].
    #[must_use]
    pub fn with_alpha_threshold(mut self, alpha_threshold: u8) -> Self {
        self.alpha_threshold = alpha_threshold;
        self
    }

    /// Sets [`PictureMeshOptions::min_angle_deg`].
    #[must_use]
    pub fn with_min_angle_deg(mut self, min_angle_deg: f64) -> Self {
        self.min_angle_deg = min_angle_deg;
        self
    }

    /// Checks that every option is in its range (the meshing functions do
    /// it too).
    ///
    /// # Errors
    /// [`Error::BadOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |option: &'static str, message: String| Err(Error::BadOption { option, message });
        if !(1..=MAX_DENSITY).contains(&self.density) {
            return bad("density", format!("{} is not between 1 and {MAX_DENSITY}", self.density));
        }
        for (option, value) in
            [("margin_px", self.margin_px), ("simplify_px", self.simplify_px), ("min_area_px", self.min_area_px)]
        {
            if !(0.0..=1e4).contains(&value) {
                return bad(option, format!("{value} is not between 0 and 10000 pixels"));
            }
        }
        if !(0.0..=33.0).contains(&self.min_angle_deg) {
            return bad("min_angle_deg", format!("{} is not between 0 and 33 degrees", self.min_angle_deg));
        }
        Ok(())
    }
}

/// A mesh of a picture's opaque region (see the [module docs](self) for the
/// coordinates).
#[derive(Debug, Clone)]
pub struct PictureMesh {
    /// The mesh, in pixel units, y up, origin at the picture's bottom-left corner.
    pub mesh: Mesh,
    /// One texture coordinate per vertex: `(x / width, y / height)`.
    pub texcoords: Vec<DVec2>,
    /// The picture's width in pixels.
    pub width: u32,
    /// The picture's height in pixels.
    pub height: u32,
}

/// Decodes a picture (PNG, JPEG or GIF, recognised from its content; the
/// first frame of an animation) to RGBA.
///
/// # Errors
/// [`Error::PictureTooLarge`] above [`MAX_PICTURE_PIXELS`] (from the header, before
/// decoding the pixels); [`Error::Image`] for a file that is not a picture,
/// is corrupt or is truncated.
pub fn decode_image(bytes: &[u8]) -> Result<RgbaImage, Error> {
    Ok(decode(bytes)?.into_rgba8())
}

/// Meshes the opaque region of a picture file (see [`decode_image`] for the
/// formats read). The same as [`mesh_from_image_bytes`] without progress.
///
/// # Errors
/// As [`mesh_from_image_bytes`].
pub fn mesh_from_png_bytes(bytes: &[u8], options: &PictureMeshOptions) -> Result<PictureMesh, Error> {
    mesh_from_image_bytes(bytes, options, &mut |_| true)
}

/// Meshes the opaque region of a picture file, reporting progress.
///
/// The pixels are not converted to RGBA (so a big picture costs its decoded
/// size once). `progress` is as for [`mesh_from_rgba`] and covers the
/// meshing only, not the decoding.
///
/// # Errors
/// As [`decode_image`] for the file, then as [`mesh_from_rgba`].
pub fn mesh_from_image_bytes(
    bytes: &[u8],
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<PictureMesh, Error> {
    options.validate()?;
    let picture = decode(bytes)?;
    let (width, height) = (picture.width(), picture.height());
    let t = options.alpha_threshold;
    match &picture {
        DynamicImage::ImageRgba8(p) => {
            mesh_with_rows(width, height, options, progress, alpha_rows(p.as_raw(), width, 4, |a: u8| a >= t))
        }
        DynamicImage::ImageLumaA8(p) => {
            mesh_with_rows(width, height, options, progress, alpha_rows(p.as_raw(), width, 2, |a: u8| a >= t))
        }
        DynamicImage::ImageRgba16(p) => mesh_with_rows(
            width,
            height,
            options,
            progress,
            alpha_rows(p.as_raw(), width, 4, |a: u16| wide_opaque(a, t)),
        ),
        DynamicImage::ImageLumaA16(p) => mesh_with_rows(
            width,
            height,
            options,
            progress,
            alpha_rows(p.as_raw(), width, 2, |a: u16| wide_opaque(a, t)),
        ),
        DynamicImage::ImageRgba32F(p) => mesh_with_rows(
            width,
            height,
            options,
            progress,
            alpha_rows(p.as_raw(), width, 4, |a: f32| 255.0 * a >= f32::from(t)),
        ),
        other if !other.color().has_alpha() => {
            mesh_with_rows(width, height, options, progress, |_, out: &mut [u8]| out.fill(1))
        }
        // Any other layout with alpha: through RGBA.
        other => {
            let rgba = other.to_rgba8();
            mesh_with_rows(width, height, options, progress, alpha_rows(rgba.as_raw(), width, 4, |a: u8| a >= t))
        }
    }
}

/// Meshes the opaque region of an RGBA picture (`width × height` pixels,
/// row-major from the top row, 4 bytes per pixel, straight alpha).
///
/// `progress` is called now and then with the fraction done (0 to 1);
/// returning `false` stops the work with [`Error::Cancelled`]. It is called
/// between stages and every few rows of the raster stages (at most tens of
/// milliseconds apart for the biggest pictures); the final refinement of the
/// triangulation is one step, bounded by the size of the mesh.
///
/// # Errors
/// [`Error::Image`] when `rgba` does not hold `4 × width × height` bytes or
/// the size is 0; [`Error::PictureTooLarge`] above [`MAX_PICTURE_PIXELS`];
/// [`Error::BadOption`] for options out of range; [`Error::EmptyPicture`]
/// when no pixel is opaque; [`Error::Cancelled`].
pub fn mesh_from_rgba(
    width: u32,
    height: u32,
    rgba: &[u8],
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<PictureMesh, Error> {
    options.validate()?;
    check_size(width, height)?;
    let expected = 4 * u64::from(width) * u64::from(height);
    if rgba.len() as u64 != expected {
        return Err(Error::Image {
            message: format!("{} bytes of RGBA for {width} x {height} pixels ({expected} expected)", rgba.len()),
        });
    }
    let t = options.alpha_threshold;
    mesh_with_rows(width, height, options, progress, alpha_rows(rgba, width, 4, |a: u8| a >= t))
}

/// Whether a 16-bit alpha is at least `threshold / 255`.
fn wide_opaque(alpha: u16, threshold: u8) -> bool {
    u32::from(alpha) * 255 >= u32::from(threshold) * 65535
}

/// A row reader for interleaved samples with alpha last in each pixel.
fn alpha_rows<T: Copy>(
    samples: &[T],
    width: u32,
    channels: usize,
    opaque: impl Fn(T) -> bool,
) -> impl FnMut(u32, &mut [u8]) {
    let stride = width as usize * channels;
    move |y, out| {
        let row = &samples[y as usize * stride..(y as usize + 1) * stride];
        for (o, pixel) in out.iter_mut().zip(row.chunks_exact(channels)) {
            *o = u8::from(opaque(pixel[channels - 1]));
        }
    }
}

/// Maps `progress` of a stage onto `[from, to]` of the whole.
fn stage(progress: &mut dyn FnMut(f32) -> bool, from: f32, to: f32) -> impl FnMut(f32) -> bool {
    move |f| progress(from + (to - from) * f.clamp(0.0, 1.0))
}

fn check_size(width: u32, height: u32) -> Result<(), Error> {
    let pixels = u64::from(width) * u64::from(height);
    if pixels == 0 {
        return Err(Error::Image { message: format!("the picture is empty ({width} x {height} pixels)") });
    }
    if pixels > MAX_PICTURE_PIXELS {
        return Err(Error::PictureTooLarge { width, height, limit: MAX_PICTURE_PIXELS });
    }
    Ok(())
}

fn decode(bytes: &[u8]) -> Result<DynamicImage, Error> {
    let image_error = |message: String| Error::Image { message };
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| image_error(format!("cannot read the picture: {e}")))?;
    if reader.format().is_none() {
        return Err(image_error("not a PNG, JPEG or GIF picture (unrecognised content)".into()));
    }
    let decoder = reader.into_decoder().map_err(|e| image_error(describe(&e)))?;
    let (width, height) = decoder.dimensions();
    check_size(width, height)?;
    DynamicImage::from_decoder(decoder).map_err(|e| image_error(describe(&e)))
}

/// Words for a decoding failure.
fn describe(error: &image::ImageError) -> String {
    use image::ImageError;
    match error {
        ImageError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            "the picture is truncated (the file ends before its pixels do)".into()
        }
        ImageError::Decoding(e) => format!("the picture is corrupt: {e}"),
        ImageError::Limits(e) => format!("the picture is too large to decode: {e}"),
        ImageError::Unsupported(e) => format!("unsupported picture: {e}"),
        other => format!("cannot decode the picture: {other}"),
    }
}

/// The pipeline of the module docs, with a row reader for the opaque mask.
fn mesh_with_rows(
    width: u32,
    height: u32,
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
    mut row_opaque: impl FnMut(u32, &mut [u8]),
) -> Result<PictureMesh, Error> {
    let block = mask::block_size(width, height);
    let mut any_opaque = false;
    let rows = |y: u32, out: &mut [u8]| {
        row_opaque(y, out);
        any_opaque |= out.contains(&1);
    };
    let (columns, rows_count, cells) = mask::opaque_cells(width, height, block, rows, &mut stage(progress, 0.0, 0.3))?;
    if !any_opaque {
        return Err(Error::EmptyPicture);
    }
    // A reduced mask is up to half a cell off; the margin makes up for it.
    let margin = options.margin_px + if block > 1 { 0.5 * f64::from(block) } else { 0.0 };
    let field = mask::margin_field(
        width,
        height,
        block,
        (columns, rows_count, &cells),
        margin,
        &mut stage(progress, 0.3, 0.5),
    )?;
    drop(cells);
    let mut rings = outline::trace(&field, &mut stage(progress, 0.5, 0.6))?;
    drop(field);
    let (w, h) = (f64::from(width), f64::from(height));
    outline::clamp_to_picture(&mut rings, w, h);

    let largest = rings.iter().map(|r| 0.5 * outline::twice_signed_area(r).abs()).fold(0.0, f64::max);
    let min_area = options.min_area_px.min(0.5 * largest);
    let rings = simplify::simplify(rings, 0.0, min_area);
    let mut smoothed = rings.clone();
    simplify::smooth(&mut smoothed, w, h);
    // A reduced mask is only good to about half a cell: simplify to that.
    let tolerance = if block > 1 { options.simplify_px.max(0.5 * f64::from(block)) } else { options.simplify_px };
    let simplified = simplify::simplify(smoothed, tolerance, min_area);
    if !progress(0.65) {
        return Err(Error::Cancelled);
    }
    // Pixels, y down -> mesh coordinates, y up.
    let flip = |rings: Vec<Vec<DVec2>>| -> Vec<Vec<DVec2>> {
        rings.into_iter().map(|r| r.into_iter().map(|p| DVec2::new(p.x, h - p.y)).collect()).collect()
    };
    let (rings, simplified) = (flip(rings), flip(simplified));

    let longer = f64::from(width.max(height));
    let edge_length = (longer / f64::from(options.density)).max(1.0);
    let area: f64 = simplified.iter().map(|r| 0.5 * outline::twice_signed_area(r)).sum::<f64>().abs();
    let boundary: usize = simplified.iter().map(Vec::len).sum();
    // Refined triangles average about half the largest area; allow plenty more.
    let expected = area / (3f64.sqrt() / 8.0 * edge_length * edge_length);
    let max_vertices = (4.0 * expected) as usize + 4 * boundary + 1000;
    let angle = options.min_angle_deg;
    // The simplified outlines do not cross by construction; should spade
    // still find a conflict, the traced ones (which cannot cross) are used.
    let (positions, triangles) = triangulate::triangulate(&simplified, edge_length, angle, max_vertices)
        .or_else(|_| triangulate::triangulate(&rings, edge_length, angle, max_vertices))?;
    if triangles.is_empty() {
        return Err(Error::Image { message: "the opaque region is too small or too thin to mesh".into() });
    }
    if !progress(0.95) {
        return Err(Error::Cancelled);
    }

    let positions: Vec<DVec2> =
        positions.into_iter().map(|p| DVec2::new(p.x.clamp(0.0, w), p.y.clamp(0.0, h))).collect();
    let texcoords = positions.iter().map(|p| DVec2::new(p.x / w, p.y / h)).collect();
    let mesh = Mesh::new(positions, triangles)?;
    progress(1.0);
    Ok(PictureMesh { mesh, texcoords, width, height })
}
