//! Pictures: a triangle mesh of a picture's silhouette, and textured
//! rendering of a (deformed) mesh. Needs the `image` feature.
//!
//! # From a picture to a mesh
//! 1. *Decoding* ([`decode_picture`]): upright (EXIF orientation) and in
//!    sRGB (ICC profile), the size checked from the header first.
//! 2. *The grid*: pictures longer than [`MAX_GRID_SIDE`] pixels are reduced
//!    to cells of a whole number of pixels, so time and memory stay bounded
//!    (the mesh never needs that much detail); smaller ones are worked on
//!    pixel by pixel.
//! 3. *The silhouette* ([`Silhouette`]): a picture with transparent pixels
//!    uses its alpha (alpha ≥ [`SilhouetteOptions::alpha_threshold`]); an
//!    opaque one has its background removed or is kept whole, as
//!    [`SilhouetteOptions::background`] says (see below). Corrections by
//!    hand ([`MaskEdit`]) are applied on top: the result is a [`Mask`].
//! 4. The mask is dilated by [`PictureMeshOptions::margin_px`] (a distance
//!    transform), clipped to the picture's rectangle, and its outlines are
//!    traced with marching squares: outer boundaries, holes and separate
//!    parts. Cut lines stay outside even of the margin.
//! 5. The outlines are smoothed and simplified to
//!    [`PictureMeshOptions::simplify_px`], a tolerance in pixels that does
//!    not depend on the density, keeping them free of crossings; specks and
//!    holes smaller than [`PictureMeshOptions::min_area_px`] are dropped.
//! 6. A constrained Delaunay triangulation of the outlines (`spade`) is
//!    refined to a minimum angle and a triangle size set by
//!    [`PictureMeshOptions::density`], and only the triangles inside the
//!    region are kept. The outline is a constraint, so fine tips keep their
//!    vertices at any density while the inside is as coarse as asked.
//!
//! # Background removal
//! For an opaque picture (a photo or scan of a drawing, a character on a
//! plain background):
//! 1. The light on the paper is estimated from tile medians, accepted as
//!    paper by a flood fill from the border that follows gradients and soft
//!    shadows, filled in under the character and interpolated smoothly;
//!    each cell's *difference* from it is the largest relative difference of
//!    its red, green and blue from the paper's under the same light (a
//!    flat-field correction, so a shadow is not ink).
//! 2. Cells at least the threshold away are ink: Otsu's threshold of the
//!    differences, but above the paper's noise (fibres, JPEG), or the
//!    [`SilhouetteOptions::threshold`] given.
//! 3. Specks are dropped ([`SilhouetteOptions::min_speck`]), gaps in strokes
//!    bridged ([`SilhouetteOptions::close_gaps`]), and the background is what
//!    a flood fill from the border reaches: everything else is the
//!    character, so the paper inside a drawn outline belongs to it.
//! 4. Parts thinner than [`SilhouetteOptions::min_thickness`] (stick-figure
//!    lines) are inflated around their centre line to that thickness, so
//!    they can be meshed and dragged; thick shapes keep their outline, and
//!    parts drawn apart stay apart.
//!
//! [`Background::Auto`] (the default) removes the background when the
//! border is a near-uniform background (one colour up to the light, little
//! noise, mostly below the threshold) and what remains covers between
//! 0.05 % and 90 % of the picture; otherwise the whole picture is kept.
//!
//! # Coordinates
//! Mesh vertices are in pixel units with y up and the origin at the
//! picture's bottom-left corner: vertex `(x, y)` is at pixel column `x`, row
//! `height − y` (rows counted from the top, pixel `(c, r)` covering
//! `[c, c+1] × [r, r+1]`). The whole mesh lies in `[0, width] × [0, height]`.
//! Texture coordinates are `u = x / width`, `v = y / height`: u right, v up,
//! both in [0, 1], as OBJ `vt` lines have them. So the rest mesh drawn with
//! [`View::picture`] lies exactly on the picture. Mask corrections use the
//! same coordinates, so a point under the pointer is the same for pins and
//! brushes.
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
//! An editor keeps the [`Silhouette`] to correct it (threshold, brush, cut)
//! and meshes it again with [`mesh_silhouette`].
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

mod background;
mod canvas;
mod cut_out;
mod decode;
mod edit;
pub mod frames;
mod grid;
mod mask;
mod morphology;
mod outline;
mod removal;
mod render;
mod silhouette;
mod simplify;
mod triangulate;

use glam::DVec2;

pub use canvas::{Bounds, Canvas, CanvasOptions, MAX_MARGIN_PX};
pub use decode::decode_picture;
pub use edit::{MAX_STROKE_POINTS, MaskEdit};
pub use frames::{GifWriter, encode_png};
pub use grid::MAX_GRID_SIDE;
pub use image;
pub use image::RgbaImage;
pub use mask::Mask;
pub use render::{TexturedMesh, View, render_textured};
pub use silhouette::{Background, Silhouette, SilhouetteOptions, SilhouetteSource};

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
/// use arap::picture::{Background, PictureMeshOptions};
///
/// let options = PictureMeshOptions::default().with_density(80).with_margin_px(2.0).with_background(Background::Remove);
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
    /// How far the mesh reaches beyond the silhouette's pixels, in pixels,
    /// so that it covers the anti-aliased edge: 0.5 reaches the centres of
    /// the pixels just outside, which the renderer's own anti-aliasing then
    /// blends. Narrow notches of the outside (narrower than about `4 ×
    /// margin_px`) get no margin, so they stay open. Between 0 and 10 000;
    /// default 0.5. Pictures
    /// reduced before tracing (see [`MAX_GRID_SIDE`]) get half a cell more.
    pub margin_px: f64,
    /// How far, in pixels, the mesh's outline may stray from the traced
    /// one to use fewer vertices, whatever the density: at most this much
    /// inwards (so the silhouette's own pixels stay covered when
    /// `simplify_px ≤ margin_px`) and 1.5 times this outwards. Between 0 and
    /// 10 000; default 0.5.
    /// Pictures reduced before tracing use at least half a cell.
    pub simplify_px: f64,
    /// Parts and holes enclosing fewer square pixels than this are dropped
    /// (but never the largest part, so a tiny picture still gets a mesh).
    /// Between 0 and 10 000; default 16.0.
    pub min_area_px: f64,
    /// The smallest angle, in degrees, that refinement aims for: between 0
    /// and 33 (beyond that refinement may not terminate). Default 28.
    pub min_angle_deg: f64,
    /// How the silhouette is found (alpha, background removal). Default
    /// [`SilhouetteOptions::default`].
    pub silhouette: SilhouetteOptions,
}

impl Default for PictureMeshOptions {
    fn default() -> Self {
        Self {
            density: 40,
            margin_px: 0.5,
            simplify_px: 0.5,
            min_area_px: 16.0,
            min_angle_deg: 28.0,
            silhouette: SilhouetteOptions::default(),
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

    /// Sets [`PictureMeshOptions::min_angle_deg`].
    #[must_use]
    pub fn with_min_angle_deg(mut self, min_angle_deg: f64) -> Self {
        self.min_angle_deg = min_angle_deg;
        self
    }

    /// Sets [`Self::silhouette`].
    #[must_use]
    pub fn with_silhouette(mut self, silhouette: SilhouetteOptions) -> Self {
        self.silhouette = silhouette;
        self
    }

    /// Sets [`SilhouetteOptions::background`] of [`Self::silhouette`].
    #[must_use]
    pub fn with_background(mut self, background: Background) -> Self {
        self.silhouette.background = background;
        self
    }

    /// Sets [`SilhouetteOptions::threshold`] of [`Self::silhouette`].
    #[must_use]
    pub fn with_threshold(mut self, threshold: Option<f32>) -> Self {
        self.silhouette.threshold = threshold;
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
        self.silhouette.validate()
    }
}

/// A mesh of a picture's silhouette (see the [module docs](self) for the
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
/// first frame of an animation) to RGBA, upright and in sRGB (see
/// [`decode_picture`]).
///
/// # Errors
/// As [`decode_picture`].
pub fn decode_image(bytes: &[u8]) -> Result<RgbaImage, Error> {
    Ok(decode_picture(bytes)?.into_rgba8())
}

/// Meshes the silhouette of a picture file (see [`decode_picture`] for the
/// formats read). The same as [`mesh_from_image_bytes`] without progress.
///
/// # Errors
/// As [`mesh_from_image_bytes`].
pub fn mesh_from_png_bytes(bytes: &[u8], options: &PictureMeshOptions) -> Result<PictureMesh, Error> {
    mesh_from_image_bytes(bytes, options, &mut |_| true)
}

/// Meshes the silhouette of a picture file, reporting progress.
///
/// The pixels are not converted to RGBA (so a big picture costs its decoded
/// size once). `progress` is as for [`mesh_from_rgba`] and covers the
/// meshing only, not the decoding.
///
/// # Errors
/// As [`decode_picture`] for the file, then as [`mesh_from_rgba`].
pub fn mesh_from_image_bytes(
    bytes: &[u8],
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<PictureMesh, Error> {
    options.validate()?;
    let picture = decode_picture(bytes)?;
    let silhouette = Silhouette::from_image(&picture, &options.silhouette, &mut stage(progress, 0.0, 0.4))?;
    drop(picture);
    mesh_silhouette(&silhouette, options, &mut stage(progress, 0.4, 1.0))
}

/// Meshes the silhouette of an RGBA picture (`width × height` pixels,
/// row-major from the top row, 4 bytes per pixel, straight alpha): its
/// opaque region, or for an opaque picture what
/// [`SilhouetteOptions::background`] says.
///
/// `progress` is called now and then with the fraction done (0 to 1);
/// returning `false` stops the work with [`Error::Cancelled`]. It is called
/// between stages and every few rows of the raster stages (at most tens of
/// milliseconds apart for the biggest pictures); the final refinement of the
/// triangulation is one step, bounded by the size of the mesh.
///
/// # Errors
/// [`Error::Image`] when `rgba` does not hold `4 × width × height` bytes or
/// the size is 0, or when nothing is found on an opaque picture's
/// background; [`Error::PictureTooLarge`] above [`MAX_PICTURE_PIXELS`];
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
    let silhouette = Silhouette::from_rgba(width, height, rgba, &options.silhouette, &mut stage(progress, 0.0, 0.4))?;
    mesh_silhouette(&silhouette, options, &mut stage(progress, 0.4, 1.0))
}

/// Meshes a silhouette (with its corrections) at the density and margins of
/// `options` (its [`PictureMeshOptions::silhouette`] is not used: the
/// silhouette is found already). `progress` is as for [`mesh_from_rgba`].
///
/// # Errors
/// [`Error::EmptyPicture`] for a picture without opaque pixels;
/// [`Error::Image`] for an empty silhouette otherwise (nothing found on the
/// background, or everything removed by hand); [`Error::BadOption`] for
/// options out of range; [`Error::Cancelled`].
pub fn mesh_silhouette(
    silhouette: &Silhouette,
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<PictureMesh, Error> {
    if silhouette.mask().inside_count() == 0 && silhouette.edits().is_empty() {
        match silhouette.source() {
            SilhouetteSource::Alpha => return Err(Error::EmptyPicture),
            SilhouetteSource::RemovedBackground => {
                return Err(Error::Image {
                    message: "nothing was found on the picture's background (try a lower threshold, or keep the \
                              whole picture)"
                        .into(),
                });
            }
            _ => {}
        }
    }
    mesh_mask(silhouette.mask(), options, progress)
}

/// Meshes a mask at the density and margins of `options`. `progress` is as
/// for [`mesh_from_rgba`].
///
/// # Errors
/// [`Error::Image`] for an empty mask or one too thin to mesh;
/// [`Error::BadOption`] for options out of range; [`Error::Cancelled`].
pub fn mesh_mask(
    mask: &Mask,
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<PictureMesh, Error> {
    options.validate()?;
    if mask.inside_count() == 0 {
        return Err(Error::Image { message: "the silhouette is empty, so there is nothing to mesh".into() });
    }
    mesh_cells(mask, options, progress)
}

/// Maps `progress` of a stage onto `[from, to]` of the whole.
pub(crate) fn stage(progress: &mut dyn FnMut(f32) -> bool, from: f32, to: f32) -> impl FnMut(f32) -> bool {
    move |f| progress(from + (to - from) * f.clamp(0.0, 1.0))
}

pub(crate) fn check_size(width: u32, height: u32) -> Result<(), Error> {
    let pixels = u64::from(width) * u64::from(height);
    if pixels == 0 {
        return Err(Error::Image { message: format!("the picture is empty ({width} x {height} pixels)") });
    }
    if pixels > MAX_PICTURE_PIXELS {
        return Err(Error::PictureTooLarge { width, height, limit: MAX_PICTURE_PIXELS });
    }
    Ok(())
}

/// The meshing steps of the module docs, for a mask with inside cells.
fn mesh_cells(
    mask: &Mask,
    options: &PictureMeshOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<PictureMesh, Error> {
    let (width, height, block) = (mask.width(), mask.height(), mask.block());
    // A reduced mask is up to half a cell off; the margin makes up for it.
    let margin = options.margin_px + if block > 1 { 0.5 * f64::from(block) } else { 0.0 };
    let field = mask::margin_field(mask, margin, &mut stage(progress, 0.0, 0.5))?;
    let mut rings = outline::trace(&field, &mut stage(progress, 0.5, 0.6))?;
    drop(field);
    let (w, h) = (f64::from(width), f64::from(height));
    outline::clamp_to_picture(&mut rings, w, h);

    let largest = rings.iter().map(|r| 0.5 * outline::twice_signed_area(r).abs()).fold(0.0, f64::max);
    let min_area = options.min_area_px.min(0.5 * largest);
    let none = simplify::Tolerance { inward: 0.0, outward: 0.0 };
    let frame = DVec2::new(w, h);
    let rings = simplify::simplify(rings, none, min_area, frame);
    // A reduced mask is only good to about half a cell: simplify to that.
    let tolerance = if block > 1 { options.simplify_px.max(0.5 * f64::from(block)) } else { options.simplify_px };
    let mut smoothed = rings.clone();
    simplify::smooth(&mut smoothed, w, h, 0.5 * tolerance);
    let tolerance = simplify::Tolerance { inward: 0.5 * tolerance, outward: tolerance };
    let simplified = simplify::simplify(smoothed, tolerance, min_area, frame);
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
