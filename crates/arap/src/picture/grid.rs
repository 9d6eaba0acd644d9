//! The grid of cells a picture is analysed and traced on, and the mean
//! colour and alpha of each cell.
//!
//! Pictures up to [`MAX_GRID_SIDE`] pixels on their longer side are worked
//! on pixel by pixel (one cell per pixel). Bigger ones are reduced to cells
//! of `block × block` pixels, `block = ⌈longer side / MAX_GRID_SIDE⌉`, so that
//! time and memory stay bounded; a mesh never needs more detail than that,
//! and the outline stays within half a cell of the picture's.
//!
//! Cell `(c, r)` covers pixels `[c·block, (c+1)·block) × [r·block, (r+1)·block)`
//! (rows from the top, cut short by the picture's edge), and holds the mean
//! of their samples.

use crate::Error;

/// The longest side, in cells, of the grid a picture is analysed and traced
/// on. Pictures with a longer side are reduced by an integer factor to at
/// most this.
pub const MAX_GRID_SIDE: u32 = 2048;

/// A picture's grid of cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Grid {
    /// The picture's width in pixels.
    pub width: u32,
    /// The picture's height in pixels.
    pub height: u32,
    /// Pixels per cell side.
    pub block: u32,
    /// Cells per row.
    pub columns: usize,
    /// Rows of cells.
    pub rows: usize,
}

impl Grid {
    /// The grid of a `width × height` picture (both at least 1).
    pub fn new(width: u32, height: u32) -> Self {
        let block = width.max(height).div_ceil(MAX_GRID_SIDE).max(1);
        Self { width, height, block, columns: width.div_ceil(block) as usize, rows: height.div_ceil(block) as usize }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.columns * self.rows
    }

    /// Picture pixels per grid cell side, as a float.
    pub fn block_f64(&self) -> f64 {
        f64::from(self.block)
    }
}

/// A picture's pixels, as stored (8 bits per sample, row-major from the top row).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Pixels<'a> {
    Rgba(&'a [u8]),
    Rgb(&'a [u8]),
    LumaAlpha(&'a [u8]),
    Luma(&'a [u8]),
}

impl Pixels<'_> {
    fn channels(&self) -> usize {
        match self {
            Self::Rgba(_) => 4,
            Self::Rgb(_) => 3,
            Self::LumaAlpha(_) => 2,
            Self::Luma(_) => 1,
        }
    }

    fn samples(&self) -> &[u8] {
        match self {
            Self::Rgba(s) | Self::Rgb(s) | Self::LumaAlpha(s) | Self::Luma(s) => s,
        }
    }
}

/// The mean colour and alpha of every cell.
#[derive(Debug, Clone)]
pub(crate) struct CellMeans {
    /// Mean red, green, blue per cell (row-major).
    pub colour: Vec<[u8; 3]>,
    /// Mean alpha per cell (255 for pictures without alpha).
    pub alpha: Vec<u8>,
}

/// The means of the cells of `grid` over `pixels`.
///
/// # Errors
/// [`Error::Image`] when `pixels` does not hold the grid's picture;
/// [`Error::Cancelled`] when `progress` (given the fraction of rows done)
/// returns `false`.
pub(crate) fn cell_means(
    grid: &Grid,
    pixels: Pixels<'_>,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<CellMeans, Error> {
    let channels = pixels.channels();
    let samples = pixels.samples();
    let (w, h) = (grid.width as usize, grid.height as usize);
    if samples.len() != w * h * channels {
        return Err(Error::Image {
            message: format!(
                "{} bytes for {w} x {h} pixels of {channels} samples ({} expected)",
                samples.len(),
                w * h * channels
            ),
        });
    }
    let b = grid.block as usize;
    let mut colour = Vec::with_capacity(grid.len());
    let mut alpha = Vec::with_capacity(grid.len());
    // Sums of r, g, b, a for the cells of one row of cells.
    let mut sums = vec![[0u32; 4]; grid.columns];
    for cell_row in 0..grid.rows {
        sums.fill([0; 4]);
        let (y0, y1) = (cell_row * b, ((cell_row + 1) * b).min(h));
        for y in y0..y1 {
            let row = &samples[y * w * channels..(y + 1) * w * channels];
            for (cell, chunk) in sums.iter_mut().zip(row.chunks(b * channels)) {
                match pixels {
                    Pixels::Rgba(_) => {
                        for p in chunk.chunks_exact(4) {
                            for k in 0..4 {
                                cell[k] += u32::from(p[k]);
                            }
                        }
                    }
                    Pixels::Rgb(_) => {
                        for p in chunk.chunks_exact(3) {
                            for k in 0..3 {
                                cell[k] += u32::from(p[k]);
                            }
                            cell[3] += 255;
                        }
                    }
                    Pixels::LumaAlpha(_) => {
                        for p in chunk.chunks_exact(2) {
                            let l = u32::from(p[0]);
                            cell[0] += l;
                            cell[1] += l;
                            cell[2] += l;
                            cell[3] += u32::from(p[1]);
                        }
                    }
                    Pixels::Luma(_) => {
                        for &l in chunk {
                            let l = u32::from(l);
                            cell[0] += l;
                            cell[1] += l;
                            cell[2] += l;
                            cell[3] += 255;
                        }
                    }
                }
            }
        }
        for (c, cell) in sums.iter().enumerate() {
            let count = ((((c + 1) * b).min(w) - c * b) * (y1 - y0)) as u32;
            let mean = |k: usize| ((cell[k] + count / 2) / count) as u8;
            colour.push([mean(0), mean(1), mean(2)]);
            alpha.push(mean(3));
        }
        if cell_row.is_multiple_of(32) && !progress(cell_row as f32 / grid.rows as f32) {
            return Err(Error::Cancelled);
        }
    }
    Ok(CellMeans { colour, alpha })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_reduces_big_pictures_by_whole_blocks() {
        assert_eq!(Grid::new(4000, 3000), Grid { width: 4000, height: 3000, block: 2, columns: 2000, rows: 1500 });
        let g = Grid::new(5000, 1);
        assert_eq!((g.block, g.columns, g.rows), (3, 1667, 1));
        assert_eq!(Grid::new(1, 1).len(), 1);
    }

    #[test]
    fn cell_means_average_the_pixels_of_each_cell() {
        // 5 x 1 picture in cells of 3 pixels (forced): [0, 30, 60] and [90, 120].
        let grid = Grid { width: 5, height: 1, block: 3, columns: 2, rows: 1 };
        let rgb: Vec<u8> = (0..5).flat_map(|i| [30 * i as u8, 0, 255]).collect();
        let means = cell_means(&grid, Pixels::Rgb(&rgb), &mut |_| true).unwrap();
        assert_eq!(means.colour, vec![[30, 0, 255], [105, 0, 255]]);
        assert_eq!(means.alpha, vec![255, 255]);
        let la = [10u8, 0, 20, 255, 30, 255, 40, 255, 50, 0];
        let means = cell_means(&grid, Pixels::LumaAlpha(&la), &mut |_| true).unwrap();
        assert_eq!(means.alpha, vec![170, 128]);
        assert!(cell_means(&grid, Pixels::Rgb(&rgb[..6]), &mut |_| true).is_err());
    }
}
