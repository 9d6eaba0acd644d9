//! The opaque mask of a picture and the field whose zero level is the
//! outline to mesh.
//!
//! # The mask
//! A pixel is opaque when its alpha is at least the threshold (128 of 255 by
//! default, i.e. alpha > 0.5). Big pictures are not traced at full
//! resolution: the mask is reduced to cells of `block × block` pixels, where
//! `block = ⌈longer side / MAX_GRID_SIDE⌉`, and a cell is opaque when at least
//! half of its pixels are. The mesh density never needs more detail than that.
//!
//! # The field
//! Samples sit at the cell centres (pixels, x right, y down, the image's
//! top-left corner at the origin; the last cell of a row or column may be
//! cut short by the picture's edge, and its sample is at the centre of what
//! remains), plus one line of samples exactly on each side of the picture
//! and one outside it, so that every outline closes and follows the
//! picture's edge exactly. With `d` the Euclidean distance (in cells) from a
//! cell to the nearest opaque cell, and `m` the margin in pixels, a cell's
//! sample is
//!
//! ```text
//! f = min( m + ½·block − block·d ,  min(x, W − x, y, H − y) )
//! ```
//!
//! The first term is positive on the opaque cells and falls off linearly
//! outside, so its zero level lies `m` pixels beyond the mask's edge (the
//! edge itself being half a cell beyond the last opaque centre); this is the
//! mask dilated by a disc of radius `m`, which covers the anti-aliased fringe
//! and rounds convex corners. The second term is the signed distance to the
//! picture's rectangle (0 on its sides, negative outside), so that the
//! outline never leaves the picture and texture coordinates stay in [0, 1].
//! The minimum of two fields is the intersection of their positive regions.
//! A sample on a side takes the first term from the cell next to it, less
//! half a cell per side it lies on.
//!
//! `d` is the exact Euclidean distance transform of Felzenszwalb &
//! Huttenlocher ("Distance transforms of sampled functions", 2012): a 1D
//! lower envelope of parabolas along every column, then along every row.

use crate::Error;

/// The longest side, in cells, of the mask that is traced. Pictures with a
/// longer side are reduced by an integer factor to at most this.
pub const MAX_GRID_SIDE: u32 = 2048;

/// Distance used for "no opaque cell" (squared cells): larger than any real one.
const FAR: f64 = 1e30;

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

/// The block size for a `width × height` picture.
pub(crate) fn block_size(width: u32, height: u32) -> u32 {
    width.max(height).div_ceil(MAX_GRID_SIDE).max(1)
}

/// Builds the opaque cells of a `width × height` picture, `block` pixels per cell.
///
/// `row_opaque(y, out)` fills `out` (one entry per pixel of row `y`) with 1 for
/// an opaque pixel and 0 otherwise. `progress` gets the fraction of rows done
/// and returns `false` to cancel.
///
/// # Errors
/// [`Error::Cancelled`] when `progress` returns `false`.
pub(crate) fn opaque_cells(
    width: u32,
    height: u32,
    block: u32,
    mut row_opaque: impl FnMut(u32, &mut [u8]),
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<(usize, usize, Vec<u8>), Error> {
    let columns = width.div_ceil(block) as usize;
    let rows = height.div_ceil(block) as usize;
    let mut cells = vec![0u8; columns * rows];
    let mut row = vec![0u8; width as usize];
    let mut counts = vec![0u32; columns];
    let b = block as usize;
    for cell_row in 0..rows {
        counts.fill(0);
        let y0 = cell_row as u32 * block;
        let y1 = (y0 + block).min(height);
        for y in y0..y1 {
            row_opaque(y, &mut row);
            for (count, chunk) in counts.iter_mut().zip(row.chunks(b)) {
                *count += chunk.iter().map(|&o| u32::from(o)).sum::<u32>();
            }
        }
        let block_rows = y1 - y0;
        for (c, &count) in counts.iter().enumerate() {
            let block_columns = (width - c as u32 * block).min(block);
            // At least half of the pixels that the cell holds.
            if 2 * u64::from(count) >= u64::from(block_columns) * u64::from(block_rows) {
                cells[cell_row * columns + c] = 1;
            }
        }
        if cell_row.is_multiple_of(16) && !progress(cell_row as f32 / rows as f32) {
            return Err(Error::Cancelled);
        }
    }
    Ok((columns, rows, cells))
}

/// The field of the module docs for the opaque `cells` (`columns × rows`,
/// row-major, at least one of each) of a `width × height` picture with
/// `block` pixels per cell.
///
/// # Errors
/// [`Error::Cancelled`] when `progress` returns `false`.
pub(crate) fn margin_field(
    width: u32,
    height: u32,
    block: u32,
    (columns, rows, cells): (usize, usize, &[u8]),
    margin: f64,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<Field, Error> {
    let b = f64::from(block);
    // Squared distances in cells: 0 on opaque cells, FAR elsewhere, then the transform.
    let mut dist: Vec<f64> = cells.iter().map(|&c| if c != 0 { 0.0 } else { FAR }).collect();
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

    let (w, h) = (f64::from(width), f64::from(height));
    let sx = axis_samples(columns, b, w);
    let sy = axis_samples(rows, b, h);
    let mut values = Vec::with_capacity(sx.len() * sy.len());
    for &(y, cy, y_side) in &sy {
        for &(x, cx, x_side) in &sx {
            let sides = f64::from(u8::from(x_side) + u8::from(y_side));
            let dilated = margin + 0.5 * b - b * dist[cy * columns + cx].sqrt() - 0.5 * b * sides;
            let inside_rectangle = x.min(w - x).min(y).min(h - y);
            // f32 is plenty: the values that matter are a few cells from zero.
            values.push(dilated.min(inside_rectangle).max(-1e6) as f32);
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
        cells[12] = 1;
        let field = margin_field(5, 5, 1, (5, 5, &cells), 1.0, &mut |_| true).unwrap();
        // Two samples before the first cell: outside, and on the side.
        let at = |x: usize, y: usize| field.values[(y + 2) * field.columns + x + 2];
        assert!(at(2, 2) > 0.0);
        assert!(at(3, 2) > 0.0, "the margin covers the neighbours");
        assert!(at(4, 2) < 0.0);
        assert!(at(4, 4) < 0.0);
    }
}
