//! The canvas camera: mesh coordinates (y up) to screen points (y down).

use eframe::egui::{Pos2, Rect, Vec2, pos2};
use glam::DVec2;

/// Pan and zoom of the canvas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct View {
    /// The mesh point shown at the centre of the canvas.
    pub center: DVec2,
    /// Screen points per mesh unit.
    pub scale: f64,
}

impl Default for View {
    fn default() -> Self {
        Self { center: DVec2::ZERO, scale: 100.0 }
    }
}

/// The smallest and largest zoom, relative to a fit of the mesh.
const ZOOM_RANGE: (f64, f64) = (1e-3, 1e4);

impl View {
    /// A view showing the box `(lo, hi)` whole in `rect`, with a margin.
    pub fn fit(lo: DVec2, hi: DVec2, rect: Rect) -> Self {
        let size = (hi - lo).max(DVec2::splat(1e-12));
        let avail = DVec2::new(f64::from(rect.width()), f64::from(rect.height())).max(DVec2::ONE);
        let scale = (avail.x / size.x).min(avail.y / size.y) * 0.85;
        Self { center: (lo + hi) * 0.5, scale: if scale.is_finite() && scale > 0.0 { scale } else { 1.0 } }
    }

    /// A view of a canvas `canvas` showing the box `(lo, hi)` whole, with a
    /// margin, in the part `area` of the canvas.
    pub fn fit_within(lo: DVec2, hi: DVec2, canvas: Rect, area: Rect) -> Self {
        let fitted = Self::fit(lo, hi, area);
        // The canvas centre shows `center`; move it so that the box's centre
        // lands on the area's centre (screen y is down, mesh y up).
        let shift = area.center() - canvas.center();
        let center = fitted.center - DVec2::new(f64::from(shift.x), -f64::from(shift.y)) / fitted.scale;
        Self { center, ..fitted }
    }

    /// Where the mesh point `p` is on screen, for a canvas `rect`.
    pub fn to_screen(self, rect: Rect, p: DVec2) -> Pos2 {
        let c = rect.center();
        let d = (p - self.center) * self.scale;
        pos2(c.x + d.x as f32, c.y - d.y as f32)
    }

    /// The mesh point under the screen point `s`.
    pub fn to_mesh(self, rect: Rect, s: Pos2) -> DVec2 {
        let c = rect.center();
        self.center + DVec2::new(f64::from(s.x - c.x), f64::from(c.y - s.y)) / self.scale
    }

    /// A screen displacement as a mesh displacement.
    pub fn delta_to_mesh(self, d: Vec2) -> DVec2 {
        DVec2::new(f64::from(d.x), -f64::from(d.y)) / self.scale
    }

    /// Moves the picture by the screen displacement `d`.
    pub fn pan(&mut self, d: Vec2) {
        self.center -= self.delta_to_mesh(d);
    }

    /// Zooms by `factor` keeping the point under the screen point `anchor`
    /// fixed. `fit_scale` (the scale of a fit-to-view) bounds the zoom.
    pub fn zoom(&mut self, rect: Rect, anchor: Pos2, factor: f64, fit_scale: f64) {
        if !factor.is_finite() || factor <= 0.0 {
            return;
        }
        let before = self.to_mesh(rect, anchor);
        let base = if fit_scale.is_finite() && fit_scale > 0.0 { fit_scale } else { self.scale };
        self.scale = (self.scale * factor).clamp(base * ZOOM_RANGE.0, base * ZOOM_RANGE.1);
        let after = self.to_mesh(rect, anchor);
        self.center += before - after;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_zoom_anchor() {
        let rect = Rect::from_min_size(pos2(10.0, 20.0), Vec2::new(400.0, 300.0));
        let mut v = View::fit(DVec2::new(-1.0, -2.0), DVec2::new(3.0, 1.0), rect);
        let p = DVec2::new(0.5, 0.25);
        let s = v.to_screen(rect, p);
        assert!(v.to_mesh(rect, s).distance(p) < 1e-5);
        let anchor = pos2(100.0, 100.0);
        let m = v.to_mesh(rect, anchor);
        v.zoom(rect, anchor, 2.0, v.scale);
        assert!(v.to_mesh(rect, anchor).distance(m) < 1e-5);
        // y is up in the mesh, down on screen.
        assert!(v.to_screen(rect, DVec2::new(0.0, 1.0)).y < v.to_screen(rect, DVec2::ZERO).y);
    }
}
