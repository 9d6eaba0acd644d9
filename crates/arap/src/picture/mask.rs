//! The silhouette as cells of the picture's grid, and the field whose zero
//! level is the outline to mesh.
//!
//! # The mask
//! A [`Mask`] says for every cell of the picture's grid (one cell per pixel
//! up to [`MAX_GRID_SIDE`](super::MAX_GRID_SIDE) pixels, blocks of pixels
//! beyond) whether it is inside the silhouette, and whether it is *cut*:
//! outside, and kept outside by the mesh's margin too, so that a cut line
//! drawn between two touching parts separates their meshes.
//!
//! # The field
//! Samples sit at the cell centres (pixels, x right, y down, the image's
//! top-left corner at the origin; the last cell of a row or column may be
//! cut short by the picture's edge, and its sample is at the centre of what
//! remains), plus one line of samples exactly on each side of the picture
//! and one outside it, so that every outline closes and follows the
//! picture's edge exactly. With `d` the Euclidean distance (in cells) from a
//! cell to the nearest inside cell, and `m` the margin in pixels, a cell's
//! sample is
//!
//! ```text
//! f = min( m + ½·block − block·d ,  min(x, W − x, y, H − y) )
//! ```
//!
//! The first term is positive on the inside cells and falls off linearly
//! outside, so its zero level lies `m` pixels beyond the mask's edge (the
//! edge itself being half a cell beyond the last inside centre); this is the
//! mask dilated by a disc of radius `m`, which covers the anti-aliased fringe
//! and rounds convex corners. The second term is the signed distance to the
//! picture's rectangle (0 on its sides, negative outside), so that the
//! outline never leaves the picture and texture coordinates stay in [0, 1].
//! The minimum of two fields is the intersection of their positive regions.
//! A sample on a side takes the first term from the cell next to it, less
//! half a cell per side it lies on.
//!
//! The margin fills narrow notches of the outside, up to `m / sin(θ/2)` deep
//! at a corner of angle `θ`, which is far from the outline at a sharp notch
//! (between two fingers). So it applies only where the outside is *wide*:
//! within `r + ½·block` of the cells more than `r = 2m + ½·block` beyond the
//! mask (the opening of the outside by a disc of radius `r`), or of the
//! picture's frame. The sampled first term is
//!
//! ```text
//! max( 0.6·m + ½·block − block·d ,  min( m + ½·block − block·d ,  r + ½·block − block·e ) )
//! ```
//!
//! with `e` the (chamfer) distance in cells to the wide outside: the margin
//! where the outside is wide, and in a notch a smaller one (0.6·m, so the
//! pixels inside still are a little more than half a pixel from the outline,
//! which the renderer covers fully) that fills a notch only `0.6·m / sin(θ/2)`
//! deep and leaves a one-pixel slit open. A cut cell's sample is at most `−(m + block)`
//! whatever the margin, so the outline passes between it and its inside
//! neighbours.
//!
//! `d` is the exact Euclidean distance transform of Felzenszwalb &
//! Huttenlocher ("Distance transforms of sampled functions", 2012): a 1D
//! lower envelope of parabolas along every column, then along every row.

use glam::DVec2;

use super::grid::Grid;
use super::morphology;
use crate::Error;

/// Distance used for "no inside cell" (squared cells): larger than any real one.
const FAR: f64 = 1e30;

/// A silhouette on the cells of a picture's grid (see the [module
/// docs](self)): the mask a picture is meshed from, and what an editor
/// shows and corrects.
///
/// Cells are row-major from the top row; cell `(column, row)` covers the
/// pixels `[column·block, (column+1)·block) × [row·block, (row+1)·block)`
/// (cut short by the picture's edge), rows counted from the top. Each cell
/// is a set of flags: [`Mask::INSIDE`], [`Mask::CUT`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    pub(crate) grid: Grid,
    pub(crate) cells: Vec<u8>,
}

impl Mask {
    /// The cell is inside the silhouette.
    pub const INSIDE: u8 = 1;
    /// The cell is on a cut line: outside, and kept outside by the mesh's margin.
    pub const CUT: u8 = 2;

    /// An empty mask for a `width × height` picture.
    ///
    /// # Errors
    /// [`Error::Image`] for an empty size, [`Error::PictureTooLarge`] above
    /// [`MAX_PICTURE_PIXELS`](super::MAX_PICTURE_PIXELS).
    pub fn empty(width: u32, height: u32) -> Result<Self, Error> {
        super::check_size(width, height)?;
        let grid = Grid::new(width, height);
        Ok(Self { grid, cells: vec![0; grid.len()] })
    }

    /// A mask for a `width × height` picture from its cells (as
    /// [`Mask::cells`] gives them; the grid is the one [`Mask::empty`] makes).
    ///
    /// # Errors
    /// As [`Mask::empty`]; [`Error::Image`] when the number of cells is not
    /// the grid's or a cell has a flag other than [`Mask::INSIDE`] and [`Mask::CUT`].
    pub fn from_cells(width: u32, height: u32, cells: Vec<u8>) -> Result<Self, Error> {
        let empty = Self::empty(width, height)?;
        if cells.len() != empty.cells.len() {
            return Err(Error::Image {
                message: format!(
                    "{} mask cells for a {width} x {height} picture ({} x {} = {} expected)",
                    cells.len(),
                    empty.grid.columns,
                    empty.grid.rows,
                    empty.cells.len()
                ),
            });
        }
        if let Some(i) = cells.iter().position(|&c| c & !(Self::INSIDE | Self::CUT) != 0) {
            return Err(Error::Image { message: format!("mask cell {i} has unknown flags {:#04x}", cells[i]) });
        }
        Ok(Self { grid: empty.grid, cells })
    }

    /// The picture's width in pixels.
    pub fn width(&self) -> u32 {
        self.grid.width
    }

    /// The picture's height in pixels.
    pub fn height(&self) -> u32 {
        self.grid.height
    }

    /// Pixels per cell side (1 up to [`MAX_GRID_SIDE`](super::MAX_GRID_SIDE)
    /// pixels on the longer side).
    pub fn block(&self) -> u32 {
        self.grid.block
    }

    /// Cells per row.
    pub fn columns(&self) -> usize {
        self.grid.columns
    }

    /// Rows of cells.
    pub fn rows(&self) -> usize {
        self.grid.rows
    }

    /// The cells, row-major from the top row, each a set of flags.
    pub fn cells(&self) -> &[u8] {
        &self.cells
    }

    /// Whether cell `(column, row)` is inside (false beyond the grid).
    pub fn is_inside(&self, column: usize, row: usize) -> bool {
        column < self.grid.columns
            && row < self.grid.rows
            && self.cells[row * self.grid.columns + column] & Self::INSIDE != 0
    }

    /// The cell under a point in the picture's mesh coordinates (pixels, y
    /// up, origin at the bottom-left corner), if it is on the picture.
    pub fn cell_at(&self, point: DVec2) -> Option<(usize, usize)> {
        let (w, h) = (f64::from(self.grid.width), f64::from(self.grid.height));
        let (x, y) = (point.x, h - point.y);
        if !(x >= 0.0 && x < w && y >= 0.0 && y < h) {
            return None;
        }
        let b = self.grid.block_f64();
        Some(((x / b) as usize, (y / b) as usize))
    }

    /// Whether a point in mesh coordinates is on an inside cell.
    pub fn contains(&self, point: DVec2) -> bool {
        self.cell_at(point).is_some_and(|(c, r)| self.is_inside(c, r))
    }

    /// How many cells are inside.
    pub fn inside_count(&self) -> usize {
        self.cells.iter().filter(|&&c| c & Self::INSIDE != 0).count()
    }

    /// How many separate parts the inside cells make (8-connected).
    pub fn part_count(&self) -> usize {
        let inside: Vec<bool> = self.cells.iter().map(|&c| c & Self::INSIDE != 0).collect();
        morphology::parts(self.grid.columns, self.grid.rows, &inside).1.len()
    }
}

/// The sampled field of the module docs.
#[derive(Debug, Clone)]
pub(crate) struct Field {
    /// Samples per row.
    pub columns: usize,
    /// Rows of samples.
    pub rows: usize,
    /// Pixel x of each column of samples.
    pub xs: Vec<f64>,
    /// Pixel y (down) of each row of samples.
    pub ys: Vec<f64>,
    /// Row-major samples, row 0 at the top.
    pub values: Vec<f32>,
}

impl Field {
    /// The pixel position (x right, y down) of sample `(i, j)`.
    pub fn position(&self, i: usize, j: usize) -> [f64; 2] {
        [self.xs[i], self.ys[j]]
    }
}

/// Sample positions along one axis of `cells` cells of `block` pixels over
/// `extent` pixels, with for each the cell it takes its distance from and
/// whether it lies on a side: outside, side, cell centres, side, outside.
fn axis_samples(cells: usize, block: f64, extent: f64) -> Vec<(f64, usize, bool)> {
    let mut samples = Vec::with_capacity(cells + 4);
    samples.push((-block, 0, true));
    samples.push((0.0, 0, true));
    for c in 0..cells {
        let start = c as f64 * block;
        samples.push((0.5 * (start + (start + block).min(extent)), c, false));
    }
    samples.push((extent, cells - 1, true));
    samples.push((extent + block, cells - 1, true));
    samples
}

/// The field of the module docs for `mask`, with a margin of `margin` pixels.
///
/// # Errors
/// [`Error::Cancelled`] when `progress` returns `false`.
pub(crate) fn margin_field(mask: &Mask, margin: f64, progress: &mut dyn FnMut(f32) -> bool) -> Result<Field, Error> {
    let Grid { width, height, columns, rows, .. } = mask.grid;
    let b = mask.grid.block_f64();
    let cells = &mask.cells;
    // Squared distances in cells: 0 on inside cells, FAR elsewhere, then the transform.
    let mut dist: Vec<f64> = cells.iter().map(|&c| if c & Mask::INSIDE != 0 { 0.0 } else { FAR }).collect();
    let mut scratch = Envelope::new(columns.max(rows));
    // Columns first, a band of COLUMN_BAND at a time through contiguous
    // buffers, so that the strided reads use whole cache lines.
    const COLUMN_BAND: usize = 16;
    let mut lines = vec![0.0; COLUMN_BAND * rows];
    let mut out = vec![0.0; rows];
    for first in (0..columns).step_by(COLUMN_BAND) {
        let band = COLUMN_BAND.min(columns - first);
        for r in 0..rows {
            for k in 0..band {
                lines[k * rows + r] = dist[r * columns + first + k];
            }
        }
        for k in 0..band {
            scratch.transform(&lines[k * rows..(k + 1) * rows], &mut out);
            lines[k * rows..(k + 1) * rows].copy_from_slice(&out);
        }
        for r in 0..rows {
            for k in 0..band {
                dist[r * columns + first + k] = lines[k * rows + r];
            }
        }
        if !progress(0.5 * first as f32 / columns as f32) {
            return Err(Error::Cancelled);
        }
    }
    let mut out = vec![0.0; columns];
    for r in 0..rows {
        let row = &mut dist[r * columns..(r + 1) * columns];
        scratch.transform(row, &mut out);
        row.copy_from_slice(&out);
        if r.is_multiple_of(64) && !progress(0.5 + 0.5 * r as f32 / rows as f32) {
            return Err(Error::Cancelled);
        }
    }

    // The wide outside: cells more than `reach` pixels beyond the mask's edge
    // (its edge is half a cell beyond the inside centres), and the chamfer
    // distance to them.
    let reach = 2.0 * margin + 0.5 * b;
    let far_outside = morphology::distance(columns, rows, |i| b * dist[i].sqrt() - 0.5 * b > reach);
    let (w, h) = (f64::from(width), f64::from(height));
    let sx = axis_samples(columns, b, w);
    let sy = axis_samples(rows, b, h);
    let mut values = Vec::with_capacity(sx.len() * sy.len());
    for &(y, cy, y_side) in &sy {
        for &(x, cx, x_side) in &sx {
            let sides = f64::from(u8::from(x_side) + u8::from(y_side));
            let cell = cy * columns + cx;
            let d = b * dist[cell].sqrt();
            let notch = 0.6 * margin + 0.5 * b - d;
            let band = margin + 0.5 * b - d;
            // Beyond the picture's frame counts as wide outside too.
            let to_frame = (cx.min(columns - 1 - cx).min(cy).min(rows - 1 - cy)) as f64 + 0.5;
            let to_far = (f64::from(far_outside[cell]) / f64::from(morphology::UNIT)).min(to_frame);
            let wide = reach + 0.5 * b - b * to_far;
            let mut value = notch.max(band.min(wide)) - 0.5 * b * sides;
            if cells[cell] & Mask::CUT != 0 {
                value = value.min(-(margin + b));
            }
            let inside_rectangle = x.min(w - x).min(y).min(h - y);
            // f32 is plenty: the values that matter are a few cells from zero.
            values.push(value.min(inside_rectangle).max(-1e6) as f32);
        }
    }
    Ok(Field {
        columns: sx.len(),
        rows: sy.len(),
        xs: sx.iter().map(|s| s.0).collect(),
        ys: sy.iter().map(|s| s.0).collect(),
        values,
    })
}

/// Scratch space for the 1D squared distance transform.
struct Envelope {
    /// Positions of the parabolas of the lower envelope.
    vertices: Vec<usize>,
    /// Boundaries between them: parabola `k` is lowest on `bounds[k]..bounds[k + 1]`.
    bounds: Vec<f64>,
}

impl Envelope {
    fn new(n: usize) -> Self {
        Self { vertices: vec![0; n], bounds: vec![0.0; n + 1] }
    }

    /// `out[q] = min_p (q − p)² + f[p]` over the `p` with `f[p] < FAR`
    /// (FAR everywhere when there is none).
    ///
    /// The parabola rooted at `p` meets the one at `v` (`p > v`) at
    /// `s = ((f[p] + p²) − (f[v] + v²)) / (2p − 2v)`; the envelope keeps the
    /// parabolas in order of position, dropping any whose range becomes empty.
    fn transform(&mut self, f: &[f64], out: &mut [f64]) {
        let (v, z) = (&mut self.vertices, &mut self.bounds);
        let mut k: usize = 0;
        let mut any = false;
        for (q, &fq) in f.iter().enumerate() {
            if fq >= FAR {
                continue;
            }
            if !any {
                any = true;
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                continue;
            }
            let qf = q as f64;
            let s = loop {
                let p = v[k] as f64;
                let s = ((fq + qf * qf) - (f[v[k]] + p * p)) / (2.0 * qf - 2.0 * p);
                // z[0] is -inf, so this stops at k = 0 at the latest.
                if s <= z[k] && k > 0 {
                    k -= 1;
                } else {
                    break s;
                }
            };
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        if !any {
            out.fill(FAR);
            return;
        }
        let mut k = 0;
        for (q, o) in out.iter_mut().enumerate() {
            let qf = q as f64;
            while z[k + 1] < qf {
                k += 1;
            }
            let d = qf - v[k] as f64;
            *o = d * d + f[v[k]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_transform_matches_brute_force() {
        let f = [FAR, 0.0, FAR, FAR, FAR, 4.0, FAR, 0.0, FAR, FAR];
        let mut out = [0.0; 10];
        Envelope::new(10).transform(&f, &mut out);
        for q in 0..10 {
            let expected = (0..10)
                .filter(|&p| f[p] < FAR)
                .map(|p| (q as f64 - p as f64).powi(2) + f[p])
                .fold(f64::INFINITY, f64::min);
            assert_eq!(out[q], expected, "at {q}");
        }
        let mut none = [0.0; 3];
        Envelope::new(3).transform(&[FAR; 3], &mut none);
        assert_eq!(none, [FAR; 3]);
    }

    #[test]
    fn field_is_positive_on_opaque_pixels_and_the_margin() {
        // A 5 x 5 picture with one opaque pixel in the middle, margin 1 px.
        let mut cells = vec![0u8; 25];
        cells[12] = Mask::INSIDE;
        let field = margin_field(&Mask::from_cells(5, 5, cells).unwrap(), 1.0, &mut |_| true).unwrap();
        // Two samples before the first cell: outside, and on the side.
        let at = |x: usize, y: usize| field.values[(y + 2) * field.columns + x + 2];
        assert!(at(2, 2) > 0.0);
        assert!(at(3, 2) > 0.0, "the margin covers the neighbours");
        assert!(at(4, 2) < 0.0);
        assert!(at(4, 4) < 0.0);
    }
}
