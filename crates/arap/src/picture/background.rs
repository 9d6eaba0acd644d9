//! The background of an opaque picture: its colour under uneven light, how
//! different each cell is from it, a threshold between the two, and whether
//! the picture's border is such a background at all.
//!
//! # The light on the paper
//! A photo of a drawing is the paper's colour times a light that changes
//! slowly across the sheet (a gradient, a soft shadow at one side). The
//! grid is cut into tiles (about 48 along the longer side) and each tile's
//! per-channel *median* taken: strokes cover less than half of most tiles,
//! so the median is the paper there, lit as it is there. Tiles are accepted
//! as paper by a flood fill from the picture's border: it starts at the
//! border tiles within 15 % of the border's median colour and steps to a
//! neighbour of the same chromaticity `(r, g, b) / (r + g + b)` (within
//! 0.02) and a brightness within 20 %, so it follows a gradient or a soft
//! shadow (which dim the paper but keep its hue) but stops at a filled
//! shape or dark ink; no paper tile strays more than 0.05 in chromaticity
//! from the border's median, or is darker than 30 % of it. The
//! medians of the rejected tiles (mostly covered by the character) are
//! filled in from the accepted ones (the discrete Laplace equation, solved
//! by Gauss–Seidel sweeps), the whole tile field is smoothed with a 3 × 3
//! binomial filter, and it is interpolated bilinearly between tile centres
//! to every cell: the *background* `B`.
//!
//! # Difference from the background
//! Dividing by the light removes it (flat-field correction): a cell of mean
//! colour `c` differs from the background by
//!
//! ```text
//! d = max over r, g, b of |c_k − B_k| / max(B_k, 0.2)      (colours in [0, 1])
//! ```
//!
//! so dark ink, a coloured fill or pencil on white paper all count, in the
//! shadow as in the light; the floor keeps a dark background from
//! magnifying its noise. `d` is stored as a level `0..=255` (255: 100 % or
//! more).
//!
//! # The threshold
//! Otsu's threshold of the levels' histogram (the split maximising the
//! between-class variance), but at least the paper's noise floor: the
//! median level of the accepted tiles plus six robust standard deviations
//! (`1.4826 · MAD`), so paper fibres and JPEG noise stay background. When
//! Otsu's split is below that floor, nothing stands out of the paper (a
//! blank sheet).
//!
//! # A uniform border
//! The border is a near-uniform background when at least 75 % of its tiles
//! are accepted, their chromaticities `(r, g, b) / (r + g + b)` stay within
//! 0.05 of their median, the paper's noise is at most 12 levels (5 %), and at
//! least 90 % of the cells along the border are below the threshold.

use super::grid::Grid;
use crate::Error;

/// Tiles along the picture's longer side.
const TILES_ALONG: usize = 48;
/// The smallest tile side, in cells.
const MIN_TILE: usize = 4;
/// Colours below this (of 255) count as this much in relative differences.
const FLOOR: f32 = 0.2 * 255.0;
/// Border tiles this close to the border's median colour start the flood.
const SEED_TOLERANCE: f32 = 0.15;
/// Neighbouring paper tiles' chromaticities differ by at most this...
const STEP_CHROMA: f32 = 0.02;
/// ... and their brightness by at most this factor (a soft shadow's edge).
const STEP_LIGHT: f32 = 1.2;
/// No paper tile's chromaticity differs from the border's median by more
/// than this, nor is it darker than this fraction of it.
const GLOBAL_CHROMA: f32 = 0.05;
const GLOBAL_LIGHT: f32 = 0.3;

/// What the analysis of an opaque picture found.
#[derive(Debug, Clone)]
pub(crate) struct Analysis {
    /// Per cell, the difference from the background as a level (0..=255).
    pub levels: Vec<u8>,
    /// The threshold the method chooses, as a level.
    pub automatic_threshold: u8,
    /// Whether the picture's border is a near-uniform background (before
    /// looking at what is left inside it).
    pub uniform_border: bool,
    /// Whether something stands out of the background: Otsu's split is
    /// above the paper's noise (a blank sheet's is within it).
    pub distinct: bool,
    /// The background colour `B` of every cell.
    pub paper: PaperLight,
}

/// The background `B` of an opaque picture: the tiles' paper colours,
/// interpolated bilinearly between tile centres to every cell (see the
/// module docs).
#[derive(Debug, Clone)]
pub(crate) struct PaperLight {
    tile_columns: usize,
    /// Per tile, the smoothed paper colour (channels of 255).
    tiles: Vec<[f32; 3]>,
    /// Per column and per row of cells, the bracketing tiles and the weight
    /// of the second (see [`bracket`]).
    xs: Vec<(usize, usize, f32)>,
    ys: Vec<(usize, usize, f32)>,
}

impl PaperLight {
    /// `B` at cell `(x, y)` (rows from the top), each channel at least
    /// [`FLOOR`].
    pub fn at(&self, x: usize, y: usize) -> [f32; 3] {
        let ((xa, xb, fx), (ya, yb, fy)) = (self.xs[x], self.ys[y]);
        let c = self.tile_columns;
        let (p, q) = (self.tiles[ya * c + xa], self.tiles[ya * c + xb]);
        let (r, s) = (self.tiles[yb * c + xa], self.tiles[yb * c + xb]);
        std::array::from_fn(|k| {
            let top = p[k] + (q[k] - p[k]) * fx;
            let bottom = r[k] + (s[k] - r[k]) * fx;
            (top + (bottom - top) * fy).max(FLOOR)
        })
    }
}

/// The relative difference of two colours (see the module docs), symmetric.
fn relative_difference(a: [f32; 3], b: [f32; 3]) -> f32 {
    (0..3).map(|k| (a[k] - b[k]).abs() / a[k].max(b[k]).max(FLOOR)).fold(0.0, f32::max)
}

/// A colour's chromaticity `(r, g, b) / (r + g + b)` (dark colours count as
/// a little lighter, so that their noise does not swing it).
fn chromaticity(c: [f32; 3]) -> [f32; 3] {
    let sum = (c[0] + c[1] + c[2]).max(3.0 * FLOOR);
    c.map(|v| v / sum)
}

fn chroma_difference(a: [f32; 3], b: [f32; 3]) -> f32 {
    let (a, b) = (chromaticity(a), chromaticity(b));
    (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f32::max)
}

/// The brightness of `a` over that of `b`.
fn light_ratio(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] + a[1] + a[2]).max(1.0) / (b[0] + b[1] + b[2]).max(1.0)
}

/// Tiles over a grid: `side` cells each, `columns × rows` of them.
struct Tiles {
    side: usize,
    columns: usize,
    rows: usize,
}

impl Tiles {
    fn new(grid: &Grid) -> Self {
        let side = grid.columns.max(grid.rows).div_ceil(TILES_ALONG).max(MIN_TILE);
        Self { side, columns: grid.columns.div_ceil(side), rows: grid.rows.div_ceil(side) }
    }

    fn len(&self) -> usize {
        self.columns * self.rows
    }

    fn on_border(&self, t: usize) -> bool {
        let (x, y) = (t % self.columns, t / self.columns);
        x == 0 || y == 0 || x + 1 == self.columns || y + 1 == self.rows
    }
}

/// Per-channel medians of the cells of every tile.
fn tile_medians(grid: &Grid, tiles: &Tiles, colour: &[[u8; 3]]) -> Vec<[f32; 3]> {
    let mut medians = Vec::with_capacity(tiles.len());
    let mut histograms = vec![[[0u32; 256]; 3]; tiles.columns];
    let mut counts = vec![0u32; tiles.columns];
    for tile_row in 0..tiles.rows {
        histograms.fill([[0; 256]; 3]);
        counts.fill(0);
        for y in tile_row * tiles.side..((tile_row + 1) * tiles.side).min(grid.rows) {
            for (x, c) in colour[y * grid.columns..(y + 1) * grid.columns].iter().enumerate() {
                let t = x / tiles.side;
                for k in 0..3 {
                    histograms[t][k][c[k] as usize] += 1;
                }
                counts[t] += 1;
            }
        }
        for (h, &count) in histograms.iter().zip(&counts) {
            medians.push([0, 1, 2].map(|k| median_of(&h[k], count) as f32));
        }
    }
    medians
}

/// The median of a histogram of `count` values.
fn median_of(histogram: &[u32; 256], count: u32) -> usize {
    let half = count.div_ceil(2).max(1);
    let mut seen = 0;
    for (level, &n) in histogram.iter().enumerate() {
        seen += n;
        if seen >= half {
            return level;
        }
    }
    255
}

/// The border's median colour and the tiles accepted as paper.
fn accept_paper(tiles: &Tiles, medians: &[[f32; 3]]) -> ([f32; 3], Vec<bool>) {
    let border: Vec<usize> = (0..tiles.len()).filter(|&t| tiles.on_border(t)).collect();
    let reference = [0, 1, 2].map(|k| {
        let mut values: Vec<f32> = border.iter().map(|&t| medians[t][k]).collect();
        values.sort_by(f32::total_cmp);
        values[values.len() / 2]
    });
    let mut accepted = vec![false; tiles.len()];
    let mut stack: Vec<usize> = Vec::new();
    for &t in &border {
        if relative_difference(medians[t], reference) <= SEED_TOLERANCE {
            accepted[t] = true;
            stack.push(t);
        }
    }
    while let Some(t) = stack.pop() {
        let (x, y) = (t % tiles.columns, t / tiles.columns);
        let mut neighbours = [usize::MAX; 4];
        if x > 0 {
            neighbours[0] = t - 1;
        }
        if x + 1 < tiles.columns {
            neighbours[1] = t + 1;
        }
        if y > 0 {
            neighbours[2] = t - tiles.columns;
        }
        if y + 1 < tiles.rows {
            neighbours[3] = t + tiles.columns;
        }
        for n in neighbours {
            if n == usize::MAX || accepted[n] {
                continue;
            }
            let (here, there) = (medians[t], medians[n]);
            let step = light_ratio(there, here);
            if chroma_difference(there, here) <= STEP_CHROMA
                && (1.0 / STEP_LIGHT..=STEP_LIGHT).contains(&step)
                && chroma_difference(there, reference) <= GLOBAL_CHROMA
                && light_ratio(there, reference) >= GLOBAL_LIGHT
            {
                accepted[n] = true;
                stack.push(n);
            }
        }
    }
    (reference, accepted)
}

/// The paper's colour on every tile: accepted tiles keep their median, the
/// others are filled in (Laplace), then everything is smoothed.
fn background_tiles(tiles: &Tiles, medians: &[[f32; 3]], accepted: &[bool], reference: [f32; 3]) -> Vec<[f32; 3]> {
    let (w, h) = (tiles.columns, tiles.rows);
    let mut field: Vec<[f32; 3]> = medians.iter().zip(accepted).map(|(&m, &a)| if a { m } else { reference }).collect();
    if accepted.iter().any(|&a| a) && accepted.iter().any(|&a| !a) {
        for _ in 0..4 * (w + h) {
            let mut change = 0.0f32;
            for t in 0..w * h {
                if accepted[t] {
                    continue;
                }
                let (x, y) = (t % w, t / w);
                let mut sum = [0.0f32; 3];
                let mut n = 0.0;
                for (ok, i) in
                    [(x > 0, t.wrapping_sub(1)), (x + 1 < w, t + 1), (y > 0, t.wrapping_sub(w)), (y + 1 < h, t + w)]
                {
                    if ok {
                        for k in 0..3 {
                            sum[k] += field[i][k];
                        }
                        n += 1.0;
                    }
                }
                for k in 0..3 {
                    let v = sum[k] / n;
                    change = change.max((v - field[t][k]).abs());
                    field[t][k] = v;
                }
            }
            if change < 0.05 {
                break;
            }
        }
    }
    // 3 x 3 binomial smoothing; beyond the edges the field is continued
    // linearly (f[−1] = 2·f[0] − f[1]), so a gradient or a shadow reaching
    // the border is kept as it is.
    let get = |x: usize, y: usize| field[y * w + x];
    let at = |x: isize, y: isize| {
        let along = |v: isize, n: usize| -> (usize, usize, f32) {
            // (inside index, neighbour index, weight of the extrapolation)
            if v < 0 {
                (0, 1.min(n - 1), 1.0)
            } else if v >= n as isize {
                (n - 1, n.saturating_sub(2), 1.0)
            } else {
                (v as usize, v as usize, 0.0)
            }
        };
        let (x0, x1, ex) = along(x, w);
        let (y0, y1, ey) = along(y, h);
        let mut c = get(x0, y0);
        for k in 0..3 {
            c[k] += ex * (get(x0, y0)[k] - get(x1, y0)[k]) + ey * (get(x0, y0)[k] - get(x0, y1)[k]);
        }
        c
    };
    let mut smooth = Vec::with_capacity(w * h);
    for y in 0..h as isize {
        for x in 0..w as isize {
            let mut sum = [0.0f32; 3];
            for (dy, wy) in [(-1, 1.0), (0, 2.0), (1, 1.0)] {
                for (dx, wx) in [(-1, 1.0), (0, 2.0), (1, 1.0)] {
                    let v = at(x + dx, y + dy);
                    for k in 0..3 {
                        sum[k] += wx * wy * v[k];
                    }
                }
            }
            smooth.push(sum.map(|s| s / 16.0));
        }
    }
    smooth
}

/// For each cell along one axis: the two tiles whose centres bracket it and
/// the weight of the second. Beyond the outer centres the two outer tiles
/// are extrapolated linearly (half a tile at most), so the light keeps its
/// slope up to the picture's edge.
fn bracket(cells: usize, side: usize, tiles: usize) -> Vec<(usize, usize, f32)> {
    let centre = |t: usize| 0.5 * ((t * side) as f32 + ((t + 1) * side).min(cells) as f32) - 0.5;
    (0..cells)
        .map(|c| {
            if tiles < 2 {
                return (0, 0, 0.0);
            }
            let x = c as f32;
            let t = (c / side).min(tiles - 1);
            let (a, b) = if x < centre(t) { (t.saturating_sub(1), t) } else { (t, t + 1) };
            let (a, b) = if b >= tiles {
                (tiles - 2, tiles - 1)
            } else if a == b {
                (0, 1)
            } else {
                (a, b)
            };
            (a, b, ((x - centre(a)) / (centre(b) - centre(a))).clamp(-1.0, 2.0))
        })
        .collect()
}

/// Robust noise statistics of a level histogram: (median, 1.4826 · MAD).
fn median_and_sigma(histogram: &[u64; 256]) -> (f32, f32) {
    let total: u64 = histogram.iter().sum();
    if total == 0 {
        return (0.0, 0.0);
    }
    let quantile = |h: &[u64; 256], total: u64| {
        let half = total.div_ceil(2);
        let mut seen = 0;
        for (level, &n) in h.iter().enumerate() {
            seen += n;
            if seen >= half {
                return level;
            }
        }
        255
    };
    let median = quantile(histogram, total);
    let mut deviations = [0u64; 256];
    for (level, &n) in histogram.iter().enumerate() {
        deviations[level.abs_diff(median)] += n;
    }
    (median as f32, 1.4826 * quantile(&deviations, total) as f32)
}

/// Otsu's threshold of a histogram: the level `t` that maximises the
/// between-class variance of `< t` against `≥ t` (the middle of the levels
/// that do, when empty levels between two clusters make it a plateau).
fn otsu(histogram: &[u64; 256]) -> u8 {
    let total: f64 = histogram.iter().map(|&n| n as f64).sum();
    let sum: f64 = histogram.iter().enumerate().map(|(l, &n)| l as f64 * n as f64).sum();
    let (mut below, mut below_sum) = (0.0, 0.0);
    let mut between = [0.0f64; 256];
    for t in 1..256 {
        below += histogram[t - 1] as f64;
        below_sum += (t - 1) as f64 * histogram[t - 1] as f64;
        let above = total - below;
        if below > 0.0 && above > 0.0 {
            between[t] = below * above * (below_sum / below - (sum - below_sum) / above).powi(2);
        }
    }
    let best = between.iter().copied().fold(0.0, f64::max);
    if best <= 0.0 {
        return 128;
    }
    let near = |v: f64| v >= best * (1.0 - 1e-9);
    let first = between.iter().position(|&v| near(v)).unwrap_or(128);
    let last = between.iter().rposition(|&v| near(v)).unwrap_or(first);
    ((first + last) / 2) as u8
}

/// Analyses an opaque picture from the mean colours of its cells (see the
/// module docs).
///
/// # Errors
/// [`Error::Cancelled`] when `progress` returns `false`.
pub(crate) fn analyse(
    grid: &Grid,
    colour: &[[u8; 3]],
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<Analysis, Error> {
    let tiles = Tiles::new(grid);
    let medians = tile_medians(grid, &tiles, colour);
    let (reference, accepted) = accept_paper(&tiles, &medians);
    let background = background_tiles(&tiles, &medians, &accepted, reference);
    if !progress(0.3) {
        return Err(Error::Cancelled);
    }

    let light = PaperLight {
        tile_columns: tiles.columns,
        tiles: background,
        xs: bracket(grid.columns, tiles.side, tiles.columns),
        ys: bracket(grid.rows, tiles.side, tiles.rows),
    };
    let mut levels = Vec::with_capacity(grid.len());
    let mut all = [0u64; 256];
    let mut paper = [0u64; 256];
    for y in 0..grid.rows {
        let tile_row = y / tiles.side;
        for (x, c) in colour[y * grid.columns..(y + 1) * grid.columns].iter().enumerate() {
            let b = light.at(x, y);
            let d = (0..3).map(|k| (f32::from(c[k]) - b[k]).abs() / b[k]).fold(0.0, f32::max);
            let level = (d * 255.0).round().min(255.0) as u8;
            levels.push(level);
            all[level as usize] += 1;
            if accepted[tile_row * tiles.columns + x / tiles.side] {
                paper[level as usize] += 1;
            }
        }
        if y.is_multiple_of(64) && !progress(0.3 + 0.6 * y as f32 / grid.rows as f32) {
            return Err(Error::Cancelled);
        }
    }

    let (paper_median, sigma) = median_and_sigma(&paper);
    let noise_floor = (paper_median + 6.0 * sigma + 2.0).clamp(8.0, 200.0) as u8;
    let split = otsu(&all);
    let automatic_threshold = split.max(noise_floor);

    // The border's uniformity.
    let border_tiles: Vec<usize> = (0..tiles.len()).filter(|&t| tiles.on_border(t)).collect();
    let accepted_border: Vec<usize> = border_tiles.iter().copied().filter(|&t| accepted[t]).collect();
    let chroma_spread = if accepted_border.is_empty() {
        f32::INFINITY
    } else {
        let median_chroma = [0, 1, 2].map(|k| {
            let mut v: Vec<f32> = accepted_border.iter().map(|&t| chromaticity(medians[t])[k]).collect();
            v.sort_by(f32::total_cmp);
            v[v.len() / 2]
        });
        accepted_border
            .iter()
            .map(|&t| {
                let c = chromaticity(medians[t]);
                (0..3).map(|k| (c[k] - median_chroma[k]).abs()).fold(0.0, f32::max)
            })
            .fold(0.0, f32::max)
    };
    let band = (grid.columns.max(grid.rows) / 100).max(1);
    let (mut band_cells, mut band_background) = (0usize, 0usize);
    for y in 0..grid.rows {
        let row = &levels[y * grid.columns..(y + 1) * grid.columns];
        let whole = y < band || y + band >= grid.rows;
        for (x, &level) in row.iter().enumerate() {
            if whole || x < band || x + band >= grid.columns {
                band_cells += 1;
                band_background += usize::from(level < automatic_threshold);
            }
        }
    }
    let uniform_border = 4 * accepted_border.len() >= 3 * border_tiles.len()
        && chroma_spread <= 0.05
        && sigma <= 12.0
        && 10 * band_background >= 9 * band_cells;
    progress(1.0);
    Ok(Analysis { levels, automatic_threshold, uniform_border, distinct: split >= noise_floor, paper: light })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cell colours of a `w × h` grid from a function of the cell.
    fn grid_of(w: usize, h: usize, f: impl Fn(usize, usize) -> [u8; 3]) -> (Grid, Vec<[u8; 3]>) {
        let grid = Grid { width: w as u32, height: h as u32, block: 1, columns: w, rows: h };
        (grid, (0..w * h).map(|i| f(i % w, i / w)).collect())
    }

    #[test]
    fn a_dark_square_on_a_lit_gradient_stands_out_and_the_paper_does_not() {
        // Paper from 240 down to 150 across the sheet; a square of ink in the middle.
        let (w, h) = (300, 200);
        let paper = |x: usize| 240.0 - 90.0 * x as f64 / w as f64;
        let (grid, colour) = grid_of(w, h, |x, y| {
            let ink = (120..180).contains(&x) && (70..130).contains(&y);
            let v = if ink { 0.2 * paper(x) } else { paper(x) };
            [v as u8, v as u8, (0.9 * v) as u8]
        });
        let analysis = analyse(&grid, &colour, &mut |_| true).unwrap();
        assert!(analysis.uniform_border);
        let t = analysis.automatic_threshold;
        for y in (0..h).step_by(7) {
            for x in (0..w).step_by(7) {
                let ink = (120..180).contains(&x) && (70..130).contains(&y);
                let level = analysis.levels[y * w + x];
                assert_eq!(level >= t, ink, "({x}, {y}): level {level}, threshold {t}");
            }
        }
    }

    #[test]
    fn a_busy_border_is_not_uniform() {
        // Left half sky blue, right half grass green, noisy.
        let (grid, colour) = grid_of(240, 160, |x, y| {
            let n = ((x * 7919 + y * 104_729) % 41) as u8;
            if x < 120 { [80 + n, 130, 230] } else { [40, 140 + n, 30] }
        });
        assert!(!analyse(&grid, &colour, &mut |_| true).unwrap().uniform_border);
    }

    #[test]
    fn otsu_splits_two_clusters() {
        let mut h = [0u64; 256];
        h[10] = 900;
        h[12] = 900;
        h[200] = 50;
        let t = otsu(&h);
        assert!(t > 12 && t <= 200, "{t}");
        // Two pure levels: the middle of the gap between them.
        let mut two = [0u64; 256];
        two[0] = 500;
        two[234] = 40;
        assert_eq!(otsu(&two), 117);
        let (m, s) = median_and_sigma(&h);
        assert!((10.0..=12.0).contains(&m) && s < 5.0, "{m} {s}");
    }
}
