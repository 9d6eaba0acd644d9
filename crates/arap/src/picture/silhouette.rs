//! The silhouette of a picture: which of its pixels are the character,
//! found from its alpha or by removing its background, and corrected by
//! hand (threshold, brush, cut).
//!
//! A [`Silhouette`] keeps what finding it cost (the mean alpha of every
//! cell, or every cell's difference from the background), so a new
//! threshold is a cheap recomputation, and the list of corrections, which
//! are replayed on top of whatever the threshold gives.

use image::{DynamicImage, RgbaImage};

use super::background::{self, Analysis};
use super::edit::{self, MaskEdit};
use super::grid::{self, Grid, Pixels};
use super::mask::Mask;
use super::removal::{self, Sizes};
use crate::Error;

/// What to do with an opaque picture's background.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Background {
    /// Find the character on the plain or paper background and keep only it
    /// (see the [module docs](super#background-removal)).
    Remove,
    /// Keep the whole picture.
    Keep,
    /// The default: remove the background when the picture's border is a
    /// near-uniform background and something is found on it, keep the whole
    /// picture otherwise.
    #[default]
    Auto,
}

impl std::str::FromStr for Background {
    type Err = Error;

    /// `"remove"`, `"keep"` or `"auto"`.
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "remove" => Ok(Self::Remove),
            "keep" => Ok(Self::Keep),
            "auto" => Ok(Self::Auto),
            other => Err(Error::BadOption {
                option: "background",
                message: format!("{other:?} is not one of remove, keep, auto"),
            }),
        }
    }
}

/// Where a silhouette came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SilhouetteSource {
    /// The picture's alpha: it has transparent pixels.
    Alpha,
    /// The picture is opaque and its background was removed.
    RemovedBackground,
    /// The whole picture.
    WholePicture,
}

/// How a picture's silhouette is found. Every field has a documented
/// default ([`SilhouetteOptions::default`]).
///
/// Sizes are fractions of the picture's longer side (or of its area), so
/// that a drawing gives the same silhouette whether it was photographed at
/// 1000 or 4000 pixels.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SilhouetteOptions {
    /// What to do with an opaque picture's background. A picture with
    /// transparent pixels always uses its alpha, except with
    /// [`Background::Keep`]. Default [`Background::Auto`].
    pub background: Background,
    /// How different from the background a pixel must be to be part of the
    /// drawing, from 0 to 1 (the largest relative difference of its red,
    /// green and blue from the paper's under the same light), or `None` for
    /// the automatic threshold (Otsu's, above the paper's noise). For a
    /// picture with alpha it is the alpha threshold instead (see
    /// [`Self::alpha_threshold`]). Default `None`.
    pub threshold: Option<f32>,
    /// A pixel of a picture with alpha is inside when its alpha is at least
    /// this (of 255). Default 128, i.e. alpha > 0.5.
    pub alpha_threshold: u8,
    /// The thinnest a removed-background part may be: thinner strokes are
    /// inflated to this thickness, so they can be meshed and dragged.
    /// Default 0.008 (8 pixels on a 1000-pixel picture).
    pub min_thickness: f64,
    /// Gaps in strokes narrower than this are bridged before the paper
    /// enclosed by outlines is filled. Default 0.003 (3 pixels on a
    /// 1000-pixel picture).
    pub close_gaps: f64,
    /// Marks smaller than this fraction of the picture's area are specks
    /// and dropped. Default 0.00003 (30 pixels on a 1000 x 1000 picture).
    pub min_speck: f64,
}

impl Default for SilhouetteOptions {
    fn default() -> Self {
        Self {
            background: Background::Auto,
            threshold: None,
            alpha_threshold: 128,
            min_thickness: 0.008,
            close_gaps: 0.003,
            min_speck: 0.000_03,
        }
    }
}

impl SilhouetteOptions {
    /// Sets [`Self::background`].
    #[must_use]
    pub fn with_background(mut self, background: Background) -> Self {
        self.background = background;
        self
    }

    /// Sets [`Self::threshold`].
    #[must_use]
    pub fn with_threshold(mut self, threshold: Option<f32>) -> Self {
        self.threshold = threshold;
        self
    }

    /// Sets [`Self::alpha_threshold`].
    #[must_use]
    pub fn with_alpha_threshold(mut self, alpha_threshold: u8) -> Self {
        self.alpha_threshold = alpha_threshold;
        self
    }

    /// Sets [`Self::min_thickness`].
    #[must_use]
    pub fn with_min_thickness(mut self, min_thickness: f64) -> Self {
        self.min_thickness = min_thickness;
        self
    }

    /// Sets [`Self::close_gaps`].
    #[must_use]
    pub fn with_close_gaps(mut self, close_gaps: f64) -> Self {
        self.close_gaps = close_gaps;
        self
    }

    /// Sets [`Self::min_speck`].
    #[must_use]
    pub fn with_min_speck(mut self, min_speck: f64) -> Self {
        self.min_speck = min_speck;
        self
    }

    /// Checks every option's range.
    ///
    /// # Errors
    /// [`Error::BadOption`] naming the first option out of range.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |option: &'static str, message: String| Err(Error::BadOption { option, message });
        if let Some(t) = self.threshold {
            check_threshold(t)?;
        }
        for (option, value) in
            [("min_thickness", self.min_thickness), ("close_gaps", self.close_gaps), ("min_speck", self.min_speck)]
        {
            if !(0.0..=0.25).contains(&value) {
                return bad(option, format!("{value} is not between 0 and 0.25 (a fraction of the picture)"));
            }
        }
        Ok(())
    }

    /// The sizes of the removal's steps in cells of `grid`.
    fn sizes(&self, grid: &Grid) -> Sizes {
        let longer = f64::from(grid.width.max(grid.height));
        let b = grid.block_f64();
        Sizes {
            speck_cells: self.min_speck * f64::from(grid.width) * f64::from(grid.height) / (b * b),
            gap_radius: 0.5 * self.close_gaps * longer / b,
            thickness_radius: 0.5 * self.min_thickness * longer / b,
        }
    }
}

fn check_threshold(t: f32) -> Result<(), Error> {
    if !(0.0..=1.0).contains(&t) {
        return Err(Error::BadOption { option: "threshold", message: format!("{t} is not between 0 and 1") });
    }
    Ok(())
}

/// An automatic removal is taken when the silhouette covers between this
/// and [`AUTO_MAX_COVER`] of the picture.
const AUTO_MIN_COVER: f64 = 0.0005;
const AUTO_MAX_COVER: f64 = 0.9;

/// A picture's silhouette, with what is needed to change its threshold
/// cheaply and the corrections made to it.
///
/// ```
/// use arap::DVec2;
/// use arap::picture::{Background, MaskEdit, Silhouette, SilhouetteOptions, SilhouetteSource};
///
/// // Dark ink on white paper: two discs that touch.
/// let (w, h) = (120u32, 80u32);
/// let rgba = image::RgbaImage::from_fn(w, h, |x, y| {
///     let (x, y) = (x as f64 + 0.5, y as f64 + 0.5);
///     let ink = (x - 40.0).hypot(y - 40.0) < 20.0 || (x - 80.0).hypot(y - 40.0) < 20.0;
///     if ink { image::Rgba([20, 20, 30, 255]) } else { image::Rgba([240, 236, 228, 255]) }
/// });
/// let options = SilhouetteOptions::default();
/// let mut silhouette = Silhouette::from_rgba(w, h, rgba.as_raw(), &options, &mut |_| true)?;
/// assert_eq!(silhouette.source(), SilhouetteSource::RemovedBackground);
/// assert_eq!(silhouette.part_count(), 1);
/// // A vertical cut where they touch (mesh coordinates: y up).
/// silhouette.edit(MaskEdit::Cut { points: vec![DVec2::new(60.0, 0.0), DVec2::new(60.0, 80.0)], width: 2.0 })?;
/// assert_eq!(silhouette.part_count(), 2);
/// # Ok::<(), arap::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Silhouette {
    options: SilhouetteOptions,
    grid: Grid,
    /// Mean alpha per cell, for a picture with transparency.
    alpha: Option<Vec<u8>>,
    /// The background analysis, for an opaque picture.
    analysis: Option<Analysis>,
    /// What [`Background::Auto`] chose for an opaque picture.
    automatic_source: SilhouetteSource,
    source: SilhouetteSource,
    edits: Vec<MaskEdit>,
    /// The silhouette before the corrections.
    base: Vec<bool>,
    /// For a removed background, `base` without the inflation of thin
    /// parts (what was drawn); empty otherwise.
    drawn: Vec<bool>,
    mask: Mask,
}

impl Silhouette {
    /// Finds the silhouette of an RGBA picture (`width × height` pixels,
    /// row-major from the top row, 4 bytes per pixel, straight alpha).
    ///
    /// `progress` gets the fraction done (0 to 1) and returns `false` to cancel.
    ///
    /// # Errors
    /// [`Error::Image`] when `rgba` does not hold `4 × width × height` bytes
    /// or the size is 0; [`Error::PictureTooLarge`] above
    /// [`MAX_PICTURE_PIXELS`](super::MAX_PICTURE_PIXELS);
    /// [`Error::BadOption`] for options out of range; [`Error::Cancelled`].
    pub fn from_rgba(
        width: u32,
        height: u32,
        rgba: &[u8],
        options: &SilhouetteOptions,
        progress: &mut dyn FnMut(f32) -> bool,
    ) -> Result<Self, Error> {
        super::check_size(width, height)?;
        Self::find(Grid::new(width, height), Pixels::Rgba(rgba), options, progress)
    }

    /// Finds the silhouette of a decoded picture (see
    /// [`decode_picture`](super::decode_picture)), reading 8-bit RGB, RGBA,
    /// grey and grey + alpha pictures as they are (other layouts through RGBA).
    ///
    /// # Errors
    /// As [`Silhouette::from_rgba`].
    pub fn from_image(
        image: &DynamicImage,
        options: &SilhouetteOptions,
        progress: &mut dyn FnMut(f32) -> bool,
    ) -> Result<Self, Error> {
        let (width, height) = (image.width(), image.height());
        super::check_size(width, height)?;
        let grid = Grid::new(width, height);
        match image {
            DynamicImage::ImageRgba8(p) => Self::find(grid, Pixels::Rgba(p.as_raw()), options, progress),
            DynamicImage::ImageRgb8(p) => Self::find(grid, Pixels::Rgb(p.as_raw()), options, progress),
            DynamicImage::ImageLumaA8(p) => Self::find(grid, Pixels::LumaAlpha(p.as_raw()), options, progress),
            DynamicImage::ImageLuma8(p) => Self::find(grid, Pixels::Luma(p.as_raw()), options, progress),
            other if other.color().has_alpha() => {
                Self::find(grid, Pixels::Rgba(other.to_rgba8().as_raw()), options, progress)
            }
            other => Self::find(grid, Pixels::Rgb(other.to_rgb8().as_raw()), options, progress),
        }
    }

    fn find(
        grid: Grid,
        pixels: Pixels<'_>,
        options: &SilhouetteOptions,
        progress: &mut dyn FnMut(f32) -> bool,
    ) -> Result<Self, Error> {
        options.validate()?;
        let means = grid::cell_means(&grid, pixels, &mut super::stage(progress, 0.0, 0.4))?;
        let alpha_threshold = options.alpha_threshold;
        let transparent = means.alpha.iter().any(|&a| a < alpha_threshold);
        let (alpha, analysis) = if transparent {
            (Some(means.alpha), None)
        } else {
            drop(means.alpha);
            (None, Some(background::analyse(&grid, &means.colour, &mut super::stage(progress, 0.4, 0.7))?))
        };
        let mut silhouette = Self {
            options: options.clone(),
            grid,
            alpha,
            analysis,
            automatic_source: SilhouetteSource::WholePicture,
            source: SilhouetteSource::WholePicture,
            edits: Vec::new(),
            base: Vec::new(),
            drawn: Vec::new(),
            mask: Mask { grid, cells: Vec::new() },
        };
        if silhouette.alpha.is_some() {
            silhouette.automatic_source = SilhouetteSource::Alpha;
        } else if silhouette.analysis.as_ref().is_some_and(|a| a.uniform_border && a.distinct) {
            // Take the removal only if it finds something sensible.
            let (removed, _) = silhouette.removed_background();
            let cover = removed.iter().filter(|&&c| c).count() as f64 / grid.len() as f64;
            if (AUTO_MIN_COVER..=AUTO_MAX_COVER).contains(&cover) {
                silhouette.automatic_source = SilhouetteSource::RemovedBackground;
            }
        }
        if !progress(0.9) {
            return Err(Error::Cancelled);
        }
        silhouette.source = silhouette.source_for(options.background);
        silhouette.rebuild();
        progress(1.0);
        Ok(silhouette)
    }

    /// The source a choice of background gives for this picture.
    fn source_for(&self, background: Background) -> SilhouetteSource {
        match background {
            Background::Keep => SilhouetteSource::WholePicture,
            Background::Auto => self.automatic_source,
            Background::Remove if self.alpha.is_some() => SilhouetteSource::Alpha,
            Background::Remove => SilhouetteSource::RemovedBackground,
        }
    }

    /// The background-removed silhouette at the current threshold, and
    /// the same without the inflation of thin parts.
    fn removed_background(&self) -> (Vec<bool>, Vec<bool>) {
        let nothing = || (vec![false; self.grid.len()], vec![false; self.grid.len()]);
        let Some(analysis) = &self.analysis else { return nothing() };
        let level = match self.options.threshold {
            Some(t) => (t * 255.0).round() as u8,
            // Nothing stands out of the paper: the automatic threshold finds nothing.
            None if !analysis.distinct => return nothing(),
            None => analysis.automatic_threshold,
        };
        removal::silhouette(&self.grid, &analysis.levels, level, &self.options.sizes(&self.grid))
    }

    /// Recomputes the silhouette before corrections, then replays them.
    fn rebuild(&mut self) {
        self.drawn = Vec::new();
        self.base = match (self.source, &self.alpha) {
            (SilhouetteSource::Alpha, Some(alpha)) => {
                let t = match self.options.threshold {
                    Some(t) => (t * 255.0).round() as u8,
                    None => self.options.alpha_threshold,
                };
                // An alpha threshold of 0 would take fully transparent pixels.
                let t = t.max(1);
                alpha.iter().map(|&a| a >= t).collect()
            }
            (SilhouetteSource::RemovedBackground, _) => {
                let (inside, drawn) = self.removed_background();
                self.drawn = drawn;
                inside
            }
            _ => vec![true; self.grid.len()],
        };
        self.replay();
    }

    /// The mask: the base silhouette with every correction applied in order.
    fn replay(&mut self) {
        let mut cells: Vec<u8> = self.base.iter().map(|&b| if b { Mask::INSIDE } else { 0 }).collect();
        for e in &self.edits {
            apply(&self.grid, &mut cells, e);
        }
        self.mask = Mask { grid: self.grid, cells };
    }

    /// The picture's width in pixels.
    pub fn width(&self) -> u32 {
        self.grid.width
    }

    /// The picture's height in pixels.
    pub fn height(&self) -> u32 {
        self.grid.height
    }

    /// The options it was found with (and the threshold and background
    /// since set).
    pub fn options(&self) -> &SilhouetteOptions {
        &self.options
    }

    /// Where the silhouette comes from.
    pub fn source(&self) -> SilhouetteSource {
        self.source
    }

    /// Whether the background of this picture can be removed (it is opaque).
    pub fn can_remove_background(&self) -> bool {
        self.analysis.is_some()
    }

    /// The threshold in use, from 0 to 1: the alpha threshold (of 1) for
    /// [`SilhouetteSource::Alpha`], the difference from the background for
    /// [`SilhouetteSource::RemovedBackground`], none for the whole picture.
    pub fn threshold(&self) -> Option<f32> {
        match self.source {
            SilhouetteSource::WholePicture => None,
            _ => Some(self.options.threshold.unwrap_or_else(|| self.automatic_threshold().unwrap_or(0.5))),
        }
    }

    /// The automatic threshold of the current source (where a threshold
    /// slider starts).
    pub fn automatic_threshold(&self) -> Option<f32> {
        match self.source {
            SilhouetteSource::Alpha => Some(f32::from(self.options.alpha_threshold) / 255.0),
            SilhouetteSource::RemovedBackground => {
                self.analysis.as_ref().map(|a| f32::from(a.automatic_threshold) / 255.0)
            }
            SilhouetteSource::WholePicture => None,
        }
    }

    /// Sets the threshold (`None`: automatic) and recomputes the silhouette,
    /// keeping the corrections. Cheap: the analysis of the picture is kept.
    ///
    /// # Errors
    /// [`Error::BadOption`] for a threshold outside [0, 1] (nothing changes).
    pub fn set_threshold(&mut self, threshold: Option<f32>) -> Result<(), Error> {
        if let Some(t) = threshold {
            check_threshold(t)?;
        }
        self.options.threshold = threshold;
        if self.source != SilhouetteSource::WholePicture {
            self.rebuild();
        }
        Ok(())
    }

    /// Chooses again what to do with the background, keeping the corrections.
    pub fn set_background(&mut self, background: Background) {
        self.options.background = background;
        let source = self.source_for(background);
        if source != self.source {
            self.source = source;
            self.rebuild();
        }
    }

    /// Applies a correction (on top of the earlier ones).
    ///
    /// # Errors
    /// [`Error::BadOption`] for a stroke without points, with a point that
    /// is not finite, or a size that is not positive (nothing changes).
    pub fn edit(&mut self, edit: MaskEdit) -> Result<(), Error> {
        edit.validate()?;
        apply(&self.grid, &mut self.mask.cells, &edit);
        self.edits.push(edit);
        Ok(())
    }

    /// The corrections, in the order they were made.
    pub fn edits(&self) -> &[MaskEdit] {
        &self.edits
    }

    /// Takes back the last correction.
    pub fn undo_edit(&mut self) -> Option<MaskEdit> {
        let last = self.edits.pop();
        if last.is_some() {
            self.replay();
        }
        last
    }

    /// Replaces the corrections (to restore saved ones, or for undo/redo).
    ///
    /// # Errors
    /// As [`Silhouette::edit`], for the first bad one (nothing changes).
    pub fn set_edits(&mut self, edits: Vec<MaskEdit>) -> Result<(), Error> {
        edits.iter().try_for_each(MaskEdit::validate)?;
        self.edits = edits;
        self.replay();
        Ok(())
    }

    /// The silhouette with its corrections, on the picture's grid.
    pub fn mask(&self) -> &Mask {
        &self.mask
    }

    /// The picture cut out of its removed background, as an RGBA picture
    /// with straight alpha of `picture`'s size (see `cut_out.rs`): opaque
    /// where the silhouette is drawn, transparent on the paper, and along
    /// the outline each pixel's cover of the drawing and its colour without
    /// the paper's, so the mesh's edge shows no paper fringe. `picture` is
    /// the picture this silhouette was found in, at its size or scaled (a
    /// texture); its own alpha is not read.
    ///
    /// `None` unless the source is [`SilhouetteSource::RemovedBackground`]:
    /// a picture with transparency or kept whole is its own texture.
    pub fn cut_out(&self, picture: &RgbaImage) -> Option<RgbaImage> {
        let analysis = self.analysis.as_ref().filter(|_| self.source == SilhouetteSource::RemovedBackground)?;
        let grid = self.grid;
        let (w, h) = picture.dimensions();
        // The cell under each of the image's columns and rows (at its centre).
        let cell = |i: u32, n: u32, side: u32, cells: usize| {
            let pixel = ((f64::from(i) + 0.5) * f64::from(side) / f64::from(n)) as u32;
            ((pixel / grid.block) as usize).min(cells - 1)
        };
        let columns: Vec<usize> = (0..w).map(|x| cell(x, w, grid.width, grid.columns)).collect();
        let rows: Vec<usize> = (0..h).map(|y| cell(y, h, grid.height, grid.rows)).collect();
        // Drawn, or added by hand (inside, though not in the silhouette
        // before the corrections); inflated paper is not.
        let opaque = |i: usize| {
            self.mask.cells[i] == Mask::INSIDE && (self.drawn.get(i).copied().unwrap_or(true) || !self.base[i])
        };
        Some(super::cut_out::cut_out(
            picture,
            |x, y| opaque(rows[y as usize] * grid.columns + columns[x as usize]),
            |x, y| analysis.paper.at(columns[x as usize], rows[y as usize]),
        ))
    }

    /// How many separate parts the silhouette has (8-connected cells).
    pub fn part_count(&self) -> usize {
        self.mask.part_count()
    }
}

/// Applies one correction to mask cells.
fn apply(grid: &Grid, cells: &mut [u8], e: &MaskEdit) {
    match e {
        MaskEdit::Add { points, radius } => edit::rasterise(grid, points, *radius, |i| cells[i] = Mask::INSIDE),
        MaskEdit::Remove { points, radius } => edit::rasterise(grid, points, *radius, |i| cells[i] = 0),
        MaskEdit::Cut { points, width } => {
            // At least a cell either side of the line, so nothing crosses it.
            let radius = (0.5 * width).max(grid.block_f64());
            edit::rasterise(grid, points, radius, |i| cells[i] = Mask::CUT);
        }
    }
}
