//! Corrections to a silhouette: brush strokes that add or remove, and cut
//! lines that separate touching parts.
//!
//! A stroke is a polyline with a radius: the set of points within `radius`
//! of it (a chain of capsules). A cell is affected when its centre lies in
//! that set. Rasterisation goes row by row: the points of a horizontal line
//! within `r` of a segment `a + t·(b − a)`, `t ∈ [0, 1]`, form one interval
//! (a capsule is convex), the union of what the two end discs and the band
//! between them cut from the line:
//!
//! ```text
//! disc at a:  |x − a.x| ≤ √(r² − (y − a.y)²)
//! band:       |n·(p − a)| ≤ r  and  0 ≤ u·(p − a) ≤ |b − a|     (u along, n across)
//! ```
//!
//! A cut always reaches at least one cell from its line, so that it leaves
//! a barrier two cells thick that no 8-connected part and no traced
//! outline crosses.

use glam::DVec2;

use super::grid::Grid;
use crate::Error;

/// The most points one stroke may have.
pub const MAX_STROKE_POINTS: usize = 100_000;

/// A correction of a silhouette, in the picture's mesh coordinates (pixels,
/// y up, origin at the picture's bottom-left corner: the coordinates of its
/// meshes and pins).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum MaskEdit {
    /// A brush stroke that adds: every point within `radius` pixels of the
    /// polyline `points` (one point: a disc) becomes inside.
    Add {
        /// The stroke's path.
        points: Vec<DVec2>,
        /// The brush's radius in pixels.
        radius: f64,
    },
    /// A brush stroke that removes: every point within `radius` pixels of
    /// the polyline becomes outside.
    Remove {
        /// The stroke's path.
        points: Vec<DVec2>,
        /// The brush's radius in pixels.
        radius: f64,
    },
    /// A cut: every point within `width / 2` pixels of the polyline (and at
    /// least one grid cell) becomes outside and stays out of the mesh, even
    /// of its margin, so that parts drawn touching (legs close together)
    /// become separate parts of the mesh.
    Cut {
        /// The cut's path.
        points: Vec<DVec2>,
        /// The cut's width in pixels.
        width: f64,
    },
}

impl MaskEdit {
    /// The stroke's path and its radius in pixels.
    pub fn path(&self) -> (&[DVec2], f64) {
        match self {
            Self::Add { points, radius } | Self::Remove { points, radius } => (points, *radius),
            Self::Cut { points, width } => (points, 0.5 * width),
        }
    }

    /// Checks the stroke: 1 to [`MAX_STROKE_POINTS`] finite points and a
    /// positive finite size.
    ///
    /// # Errors
    /// [`Error::BadOption`] naming what is wrong.
    pub fn validate(&self) -> Result<(), Error> {
        let (points, radius) = self.path();
        let bad = |message: String| Err(Error::BadOption { option: "mask edit", message });
        if points.is_empty() || points.len() > MAX_STROKE_POINTS {
            return bad(format!("a stroke needs 1 to {MAX_STROKE_POINTS} points, not {}", points.len()));
        }
        if let Some(i) = points.iter().position(|p| !p.is_finite()) {
            return bad(format!("point {i} of the stroke is not finite"));
        }
        if !(radius.is_finite() && radius > 0.0 && radius <= 1e6) {
            return bad(format!("the stroke's size must be a positive number of pixels, not {}", 2.0 * radius));
        }
        Ok(())
    }
}

/// Calls `visit(cell index)` for every cell of `grid` whose centre is
/// within `radius` pixels of the polyline `points` (mesh coordinates).
pub(crate) fn rasterise(grid: &Grid, points: &[DVec2], radius: f64, mut visit: impl FnMut(usize)) {
    let b = grid.block_f64();
    let h = f64::from(grid.height);
    // Cell units, y down: cell (c, r) has its centre at (c + ½, r + ½).
    let cell = |p: DVec2| DVec2::new(p.x / b, (h - p.y) / b);
    let r = radius / b;
    let segments: Vec<(DVec2, DVec2)> = if points.len() == 1 {
        vec![(cell(points[0]), cell(points[0]))]
    } else {
        points.windows(2).map(|w| (cell(w[0]), cell(w[1]))).collect()
    };
    let (columns, rows) = (grid.columns as f64, grid.rows as f64);
    for (a, bb) in segments {
        let lo = a.min(bb) - DVec2::splat(r);
        let hi = a.max(bb) + DVec2::splat(r);
        // Rows whose centre y = row + ½ is in [lo.y, hi.y].
        let first = (lo.y - 0.5).ceil().max(0.0);
        let last = (hi.y - 0.5).floor().min(rows - 1.0);
        if first > last {
            continue;
        }
        for row in first as usize..=last as usize {
            let y = row as f64 + 0.5;
            let Some((x0, x1)) = capsule_row(a, bb, r, y) else { continue };
            let c0 = (x0 - 0.5).ceil().max(0.0);
            let c1 = (x1 - 0.5).floor().min(columns - 1.0);
            if c0 > c1 {
                continue;
            }
            for column in c0 as usize..=c1 as usize {
                visit(row * grid.columns + column);
            }
        }
    }
}

/// The x interval of the line at height `y` within `r` of the segment `ab`.
fn capsule_row(a: DVec2, b: DVec2, r: f64, y: f64) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut take = |x0: f64, x1: f64| {
        if x0 <= x1 {
            lo = lo.min(x0);
            hi = hi.max(x1);
        }
    };
    for c in [a, b] {
        let dy = y - c.y;
        if dy.abs() <= r {
            let half = (r * r - dy * dy).sqrt();
            take(c.x - half, c.x + half);
        }
    }
    let along = b - a;
    let length = along.length();
    if length > 0.0 {
        let u = along / length;
        let n = u.perp();
        // On the line p = (x, y): n·(p − a) = n.x·x + k_n, u·(p − a) = u.x·x + k_u.
        let k_n = n.y * (y - a.y) - n.x * a.x;
        let k_u = u.y * (y - a.y) - u.x * a.x;
        let interval = |slope: f64, offset: f64, min: f64, max: f64| -> Option<(f64, f64)> {
            if slope.abs() < 1e-12 {
                return (min..=max).contains(&offset).then_some((f64::NEG_INFINITY, f64::INFINITY));
            }
            let (p, q) = ((min - offset) / slope, (max - offset) / slope);
            Some((p.min(q), p.max(q)))
        };
        if let (Some(across), Some(span)) = (interval(n.x, k_n, -r, r), interval(u.x, k_u, 0.0, length)) {
            take(across.0.max(span.0), across.1.min(span.1));
        }
    }
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cells visited, by brute force: centre within `r` of the polyline.
    fn brute(grid: &Grid, points: &[DVec2], radius: f64) -> Vec<bool> {
        let b = grid.block_f64();
        let h = f64::from(grid.height);
        let mut out = vec![false; grid.len()];
        for (i, o) in out.iter_mut().enumerate() {
            let centre = DVec2::new(((i % grid.columns) as f64 + 0.5) * b, h - ((i / grid.columns) as f64 + 0.5) * b);
            let d = if points.len() == 1 {
                centre.distance(points[0])
            } else {
                points
                    .windows(2)
                    .map(|w| {
                        let ab = w[1] - w[0];
                        let t = ((centre - w[0]).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
                        centre.distance(w[0] + t * ab)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            *o = d <= radius;
        }
        out
    }

    #[test]
    fn strokes_cover_exactly_the_cells_within_their_radius() {
        let grid = Grid { width: 60, height: 40, block: 1, columns: 60, rows: 40 };
        let cases: [(Vec<DVec2>, f64); 4] = [
            (vec![DVec2::new(30.2, 20.1)], 7.3),
            (vec![DVec2::new(3.0, 5.0), DVec2::new(50.0, 33.0), DVec2::new(55.5, 2.0)], 2.6),
            (vec![DVec2::new(10.0, 10.0), DVec2::new(10.0, 35.0)], 3.0),
            (vec![DVec2::new(-5.0, 20.0), DVec2::new(70.0, 20.5)], 1.0),
        ];
        for (points, radius) in cases {
            let mut got = vec![false; grid.len()];
            rasterise(&grid, &points, radius, |i| got[i] = true);
            let expected = brute(&grid, &points, radius);
            let wrong: Vec<usize> = (0..grid.len()).filter(|&i| got[i] != expected[i]).collect();
            // Centres exactly on the edge may go either way; nothing else.
            assert!(wrong.len() <= 2, "{points:?} r {radius}: cells {wrong:?}");
        }
    }

    #[test]
    fn bad_strokes_are_refused() {
        let ok = MaskEdit::Add { points: vec![DVec2::ZERO], radius: 2.0 };
        assert!(ok.validate().is_ok());
        assert!(MaskEdit::Remove { points: vec![], radius: 2.0 }.validate().is_err());
        assert!(MaskEdit::Cut { points: vec![DVec2::new(f64::NAN, 0.0)], width: 2.0 }.validate().is_err());
        assert!(MaskEdit::Cut { points: vec![DVec2::ZERO], width: 0.0 }.validate().is_err());
        assert!(MaskEdit::Add { points: vec![DVec2::ZERO], radius: f64::INFINITY }.validate().is_err());
    }
}
