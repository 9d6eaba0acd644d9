//! From the difference to the background (see `background.rs`) to a
//! silhouette a person would cut out of the paper.
//!
//! 1. *Threshold*: cells at least the threshold away from the background
//!    are ink (strokes, fills).
//! 2. *Specks*: parts of ink smaller than the speck size (dust, paper
//!    fibres, JPEG noise) are dropped, but never the largest.
//! 3. *Gaps*: a closing with a disc of half the gap size bridges small gaps
//!    in the strokes (a pen lifted before the outline closed).
//! 4. *Fill*: the background is what a flood fill from the picture's border
//!    reaches through cells that are not ink; everything else is the
//!    character, so the paper enclosed by a drawn outline belongs to it.
//! 5. *Thickness*: parts thinner than the minimum thickness `2r` (a stick
//!    figure's 3-pixel lines) are inflated to it. With `D` the distance to
//!    the outside, the opening `dilate(erode(F, r), r)` keeps what a disc of
//!    radius `r` fits in; the *thin* cells are those of `F` more than a cell
//!    and a half from the opening (so that the opening's own jagged rim does
//!    not count), in pieces of at least `2r²` cells (so that the corners a
//!    disc does not reach do not count). Their ridge, the cells where `D` is
//!    a strict local maximum across some direction, is their centre line;
//!    every cell within `r − ½` of it joins the silhouette. A thin stroke
//!    thus becomes a band about `2r` cells wide around its centre line, and
//!    thick shapes keep their outline.
//!
//! Only the closing and the inflation can join parts: parts stay separate
//! when the gap between them is wider than the gap size and than what the
//! inflation adds.

use super::grid::Grid;
use super::morphology::{self, UNIT};

/// Sizes of the steps, in cells.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    /// Parts with fewer cells are specks.
    pub speck_cells: f64,
    /// The closing's radius.
    pub gap_radius: f64,
    /// Half the minimum thickness.
    pub thickness_radius: f64,
}

/// The silhouette (inside cells) of the cells whose level is at least
/// `threshold`, and the same before step 5: what was drawn (ink and the
/// paper it encloses), without the inflation of thin parts, whose added
/// cells are paper.
pub(crate) fn silhouette(grid: &Grid, levels: &[u8], threshold: u8, sizes: &Sizes) -> (Vec<bool>, Vec<bool>) {
    let (w, h) = (grid.columns, grid.rows);
    let mut ink: Vec<bool> = levels.iter().map(|&l| l >= threshold).collect();
    drop_small_parts(w, h, &mut ink, sizes.speck_cells);
    morphology::close(&mut ink, w, h, morphology::radius_units(sizes.gap_radius));
    let paper: Vec<bool> = ink.iter().map(|&i| !i).collect();
    let background = morphology::flood_from_border(w, h, &paper);
    let drawn: Vec<bool> = background.iter().map(|&b| !b).collect();
    let mut inside = drawn.clone();
    thicken(w, h, &mut inside, sizes.thickness_radius);
    (inside, drawn)
}

/// Drops the parts of `mask` with fewer than `min_cells` cells, except the largest.
pub(crate) fn drop_small_parts(w: usize, h: usize, mask: &mut [bool], min_cells: f64) {
    if min_cells <= 1.0 {
        return;
    }
    let (labels, sizes) = morphology::parts(w, h, mask);
    let largest = sizes.iter().enumerate().max_by_key(|&(_, &s)| s).map(|(i, _)| i);
    for (m, &label) in mask.iter_mut().zip(&labels) {
        if label != u32::MAX && Some(label as usize) != largest && f64::from(sizes[label as usize]) < min_cells {
            *m = false;
        }
    }
}

/// Inflates the parts of `mask` thinner than `2r` cells to that thickness
/// (step 5 of the module docs).
pub(crate) fn thicken(w: usize, h: usize, mask: &mut [bool], r: f64) {
    if r < 0.75 {
        return;
    }
    let ru = morphology::radius_units(r);
    let depth = morphology::distance(w, h, |i| !mask[i]);
    let near_opening = {
        let eroded = morphology::distance(w, h, |i| depth[i] > ru);
        // Within r of the eroded set is the opening; a cell and a half more is its rim.
        let rim = ru.saturating_add((3 * UNIT / 2) as u16);
        eroded.into_iter().map(|d| d <= rim).collect::<Vec<bool>>()
    };
    let mut thin: Vec<bool> = (0..w * h).map(|i| mask[i] && !near_opening[i]).collect();
    drop_all_small_parts(w, h, &mut thin, 2.0 * r * r);
    let at = |x: isize, y: isize, here: u16| {
        if x < 0 || y < 0 || x >= w as isize || y >= h as isize { here } else { depth[y as usize * w + x as usize] }
    };
    let mut ridge = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !thin[i] {
                continue;
            }
            let d = depth[i];
            let (xi, yi) = (x as isize, y as isize);
            ridge[i] = [(1, 0), (0, 1), (1, 1), (1, -1)].iter().any(|&(dx, dy)| {
                let (p, q) = (at(xi - dx, yi - dy, d), at(xi + dx, yi + dy, d));
                d >= p && d >= q && (d > p || d > q)
            });
        }
    }
    // Cells within r − ½ of a one-cell ridge make a band of about 2r cells.
    let band = morphology::radius_units((r - 0.5).max(0.5));
    let reach = morphology::distance(w, h, |i| ridge[i]);
    for (m, &d) in mask.iter_mut().zip(&reach) {
        *m |= d <= band;
    }
}

/// Drops every part of `mask` with fewer than `min_cells` cells.
fn drop_all_small_parts(w: usize, h: usize, mask: &mut [bool], min_cells: f64) {
    let (labels, sizes) = morphology::parts(w, h, mask);
    for (m, &label) in mask.iter_mut().zip(&labels) {
        if label != u32::MAX && f64::from(sizes[label as usize]) < min_cells {
            *m = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(w: usize, h: usize) -> Grid {
        Grid { width: w as u32, height: h as u32, block: 1, columns: w, rows: h }
    }

    fn sizes() -> Sizes {
        Sizes { speck_cells: 6.0, gap_radius: 1.0, thickness_radius: 3.0 }
    }

    #[test]
    fn an_outline_encloses_its_paper_and_a_speck_goes() {
        let (w, h) = (40, 30);
        // A 2-cell-wide square outline from (5, 5) to (25, 25), a speck at (35, 5).
        let levels: Vec<u8> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let on =
                    (5..25).contains(&x) && (5..25).contains(&y) && !((7..23).contains(&x) && (7..23).contains(&y));
                if on || (x == 35 && y == 5) { 200 } else { 3 }
            })
            .collect();
        let (inside, _) = silhouette(&grid(w, h), &levels, 100, &sizes());
        assert!(inside[15 * w + 15], "the enclosed paper is inside");
        assert!(!inside[5 * w + 35], "the speck is dropped");
        assert!(!inside[2 * w + 2] && !inside[27 * w + 27]);
        let count = inside.iter().filter(|&&i| i).count();
        assert_eq!(count, 20 * 20, "the square exactly: its corners are not rounded off or out");
    }

    #[test]
    fn a_one_cell_line_becomes_about_six_cells_thick_and_a_thick_bar_keeps_its_edges() {
        let (w, h) = (60, 40);
        let mut mask = vec![false; w * h];
        for x in 5..55 {
            mask[10 * w + x] = true; // a line
        }
        for y in 20..36 {
            for x in 5..55 {
                mask[y * w + x] = true; // a bar 16 thick
            }
        }
        let before = mask.clone();
        thicken(w, h, &mut mask, 3.0);
        // The line: 2r = 6 cells, within a cell, around row 10 at its middle.
        let column: Vec<bool> = (0..20).map(|y| mask[y * w + 30]).collect();
        let thickness = column.iter().filter(|&&c| c).count();
        assert!((5..=7).contains(&thickness), "line thickness {thickness}: {column:?}");
        assert!(column[10] && column[8] && column[12], "centred on the line: {column:?}");
        assert!(before.iter().zip(&mask).all(|(b, m)| !b || *m), "nothing is removed");
        // The bar's cells are unchanged, except within a few cells of the line's influence.
        for y in 16..40 {
            for x in 0..w {
                assert_eq!(mask[y * w + x], before[y * w + x], "bar changed at ({x}, {y})");
            }
        }
    }
}
