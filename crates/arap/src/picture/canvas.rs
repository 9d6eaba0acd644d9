//! The canvas a picture mesh is rendered on: the picture's frame (the
//! default, so the rest pose reproduces the picture), a margin around it,
//! or grown to fit the deformed mesh so that nothing dragged beyond the
//! frame is cut off.
//!
//! The canvas is in picture pixels, one output pixel per picture pixel. The
//! frame `[0, width] × [0, height]` (mesh coordinates, y up) grows by the
//! margin on every side; with `fit` it becomes its union with the deformed
//! mesh's bounding box; then it is rounded out to whole pixels, so the
//! picture's pixels stay on output pixels and the rest pose is drawn
//! exactly as on the picture's own frame, shifted by whole pixels.

use glam::DVec2;

use super::View;
use crate::Error;

/// An axis-aligned box of mesh coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// The corner with the smallest coordinates.
    pub min: DVec2,
    /// The corner with the largest coordinates.
    pub max: DVec2,
}

impl Bounds {
    /// The bounding box of the finite points of `positions` (none: `None`).
    pub fn of(positions: &[DVec2]) -> Option<Self> {
        let mut finite = positions.iter().copied().filter(|p| p.is_finite());
        let first = finite.next()?;
        Some(finite.fold(Self { min: first, max: first }, |b, p| Self { min: b.min.min(p), max: b.max.max(p) }))
    }

    /// The smallest box containing both.
    #[must_use]
    pub fn union(self, other: Self) -> Self {
        Self { min: self.min.min(other.min), max: self.max.max(other.max) }
    }
}

/// How big a render's canvas is around the picture's frame. Every field has
/// a documented default ([`CanvasOptions::default`]: the picture's frame).
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct CanvasOptions {
    /// Grow the canvas to contain the deformed mesh too. Default `false`.
    pub fit: bool,
    /// Extra pixels around the picture's frame on every side. Default 0.
    pub margin_px: f64,
}

impl CanvasOptions {
    /// Sets [`Self::fit`].
    #[must_use]
    pub fn with_fit(mut self, fit: bool) -> Self {
        self.fit = fit;
        self
    }

    /// Sets [`Self::margin_px`].
    #[must_use]
    pub fn with_margin_px(mut self, margin_px: f64) -> Self {
        self.margin_px = margin_px;
        self
    }
}

/// The largest margin, in pixels.
pub const MAX_MARGIN_PX: f64 = 100_000.0;

/// A render's canvas: the rectangle of mesh coordinates shown and the
/// output's size in pixels (one per picture pixel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Canvas {
    /// What the output shows.
    pub view: View,
    /// The output's width in pixels.
    pub width: u32,
    /// The output's height in pixels.
    pub height: u32,
}

impl Canvas {
    /// The picture's own frame: the picture's size, [`View::picture`].
    pub fn picture(width: u32, height: u32) -> Self {
        Self { view: View::picture(width, height), width, height }
    }

    /// The canvas for a `width × height` picture (see the [module
    /// docs](self)); `deformed` is the bounding box of the deformed mesh
    /// (over every frame of an animation), used with [`CanvasOptions::fit`].
    ///
    /// # Errors
    /// [`Error::BadOption`] for a margin that is negative, not finite or
    /// above [`MAX_MARGIN_PX`]; [`Error::TooLarge`] when the canvas would
    /// have more than [`MAX_PICTURE_PIXELS`](super::MAX_PICTURE_PIXELS)
    /// pixels (a mesh dragged very far away).
    pub fn new(width: u32, height: u32, options: &CanvasOptions, deformed: Option<Bounds>) -> Result<Self, Error> {
        let margin = options.margin_px;
        if !(0.0..=MAX_MARGIN_PX).contains(&margin) {
            return Err(Error::BadOption {
                option: "margin",
                message: format!("{margin} is not between 0 and {MAX_MARGIN_PX} pixels"),
            });
        }
        let frame = Bounds { min: DVec2::ZERO, max: DVec2::new(f64::from(width), f64::from(height)) };
        let mut shown = Bounds { min: frame.min - DVec2::splat(margin), max: frame.max + DVec2::splat(margin) };
        if options.fit
            && let Some(deformed) = deformed
        {
            shown = shown.union(deformed);
        }
        let (min, max) = (shown.min.floor(), shown.max.ceil());
        let size = max - min;
        let pixels = size.x * size.y;
        if !(pixels <= super::MAX_PICTURE_PIXELS as f64) || size.x > f64::from(u32::MAX) || size.y > f64::from(u32::MAX)
        {
            let count = if pixels.is_finite() { pixels.min(usize::MAX as f64) as usize } else { usize::MAX };
            return Err(Error::TooLarge { what: "pixels", count, limit: super::MAX_PICTURE_PIXELS as usize });
        }
        Ok(Self { view: View { min, max }, width: (size.x as u32).max(1), height: (size.y as u32).max(1) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_picture_frame_and_fit_grows_to_whole_pixels() {
        let far = Bounds::of(&[DVec2::new(10.0, -3.2), DVec2::new(50.0, 130.5), DVec2::new(f64::NAN, 1e9)]);
        let default = Canvas::new(100, 80, &CanvasOptions::default(), far).unwrap();
        assert_eq!(default, Canvas::picture(100, 80));
        let fit = Canvas::new(100, 80, &CanvasOptions::default().with_fit(true), far).unwrap();
        assert_eq!(fit.view, View { min: DVec2::new(0.0, -4.0), max: DVec2::new(100.0, 131.0) });
        assert_eq!((fit.width, fit.height), (100, 135));
        let margin = Canvas::new(100, 80, &CanvasOptions::default().with_margin_px(10.0), None).unwrap();
        assert_eq!((margin.width, margin.height), (120, 100));
        assert_eq!(margin.view.min, DVec2::new(-10.0, -10.0));
    }

    #[test]
    fn bad_margins_and_huge_canvases_are_errors() {
        for margin in [-1.0, f64::NAN, f64::INFINITY, 1e6] {
            let options = CanvasOptions::default().with_margin_px(margin);
            assert!(matches!(Canvas::new(10, 10, &options, None), Err(Error::BadOption { option: "margin", .. })));
        }
        let flung = Bounds::of(&[DVec2::new(1e7, 1e7)]);
        let options = CanvasOptions::default().with_fit(true);
        assert!(matches!(Canvas::new(10, 10, &options, flung), Err(Error::TooLarge { .. })));
        assert_eq!(Bounds::of(&[DVec2::new(f64::NAN, 0.0)]), None);
    }
}
