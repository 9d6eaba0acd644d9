//! Binary morphology on a grid of cells: distances, dilation, erosion,
//! flood fill from the border and connected parts.
//!
//! # Distances
//! The chamfer distance transform with the 5-7-11 mask (Borgefors,
//! "Distance transformations in digital images", 1986): two raster passes,
//! the first from the top-left taking each cell's distance as the minimum
//! over its already visited neighbours of theirs plus the step's weight, 5
//! for a side step, 7 for a diagonal and 11 for a knight's move, the second
//! the same from the bottom-right. Distances are in fifths of a cell and
//! within 2 % of Euclidean, which is all that morphology with a disc of a
//! few cells needs, at a small part of the cost of the exact transform.
//!
//! A disc of radius `r` cells then gives
//!
//! ```text
//! dilate(A, r) = { p : dist(p, A) ≤ r },    erode(A, r) = { p : dist(p, ¬A) > r },
//! close(A, r)  = erode(dilate(A, r), r),    open(A, r)  = dilate(erode(A, r), r).
//! ```
//!
//! Cells outside the grid count as inside `A` for erosion (a part cut by
//! the picture's frame is not thin there) and as outside for dilation.

/// A chamfer distance unit: a side step between cell centres.
pub(crate) const UNIT: u32 = 5;

const FAR: u16 = u16::MAX;

/// The chamfer distance (in [`UNIT`]s of a cell, saturating at `u16::MAX`)
/// from each cell to the nearest cell where `source` holds.
pub(crate) fn distance(columns: usize, rows: usize, source: impl Fn(usize) -> bool) -> Vec<u16> {
    // Two cells of padding on every side (never a source), so that the
    // passes need no bounds checks.
    let stride = columns + 4;
    let mut d = vec![FAR; stride * (rows + 4)];
    for y in 0..rows {
        for x in 0..columns {
            if source(y * columns + x) {
                d[(y + 2) * stride + x + 2] = 0;
            }
        }
    }
    let s = stride as isize;
    // Offsets and weights of the neighbours visited before a cell in the forward pass.
    let forward: [(isize, u16); 8] =
        [(-1, 5), (-s - 1, 7), (-s, 5), (-s + 1, 7), (-2 * s - 1, 11), (-2 * s + 1, 11), (-s - 2, 11), (-s + 2, 11)];
    let first = 2 * stride + 2;
    let last = (rows + 1) * stride + columns + 1;
    for i in first..=last {
        let x = i % stride;
        if !(2..columns + 2).contains(&x) || d[i] == 0 {
            continue;
        }
        let mut best = d[i];
        for &(offset, weight) in &forward {
            best = best.min(d[(i as isize + offset) as usize].saturating_add(weight));
        }
        d[i] = best;
    }
    for i in (first..=last).rev() {
        let x = i % stride;
        if !(2..columns + 2).contains(&x) || d[i] == 0 {
            continue;
        }
        let mut best = d[i];
        for &(offset, weight) in &forward {
            best = best.min(d[(i as isize - offset) as usize].saturating_add(weight));
        }
        d[i] = best;
    }
    let mut out = Vec::with_capacity(columns * rows);
    for y in 0..rows {
        out.extend_from_slice(&d[(y + 2) * stride + 2..(y + 2) * stride + 2 + columns]);
    }
    out
}

/// Radius `r` cells as a chamfer distance, rounded to the nearest unit.
pub(crate) fn radius_units(r: f64) -> u16 {
    (r * f64::from(UNIT)).round().clamp(0.0, f64::from(FAR - 1)) as u16
}

/// `dilate(mask, r)` in place, for a radius of `r` [`UNIT`]s.
pub(crate) fn dilate(mask: &mut [bool], columns: usize, rows: usize, r: u16) {
    if r == 0 {
        return;
    }
    let d = distance(columns, rows, |i| mask[i]);
    for (m, &di) in mask.iter_mut().zip(&d) {
        *m = di <= r;
    }
}

/// `erode(mask, r)` in place, for a radius of `r` [`UNIT`]s (outside the
/// grid counts as inside).
pub(crate) fn erode(mask: &mut [bool], columns: usize, rows: usize, r: u16) {
    if r == 0 {
        return;
    }
    let d = distance(columns, rows, |i| !mask[i]);
    for (m, &di) in mask.iter_mut().zip(&d) {
        *m = di > r;
    }
}

/// `close(mask, r)`: bridges gaps narrower than about `2r`, fills concave
/// corners to radius `r`.
pub(crate) fn close(mask: &mut [bool], columns: usize, rows: usize, r: u16) {
    dilate(mask, columns, rows, r);
    erode(mask, columns, rows, r);
}

/// The cells reached from the grid's border through cells where
/// `passable` holds (4-connected steps).
pub(crate) fn flood_from_border(columns: usize, rows: usize, passable: &[bool]) -> Vec<bool> {
    let mut reached = vec![false; columns * rows];
    let mut stack: Vec<usize> = Vec::new();
    let visit = |i: usize, reached: &mut [bool], stack: &mut Vec<usize>| {
        if passable[i] && !reached[i] {
            reached[i] = true;
            stack.push(i);
        }
    };
    for x in 0..columns {
        visit(x, &mut reached, &mut stack);
        visit((rows - 1) * columns + x, &mut reached, &mut stack);
    }
    for y in 0..rows {
        visit(y * columns, &mut reached, &mut stack);
        visit(y * columns + columns - 1, &mut reached, &mut stack);
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % columns, i / columns);
        if x > 0 {
            visit(i - 1, &mut reached, &mut stack);
        }
        if x + 1 < columns {
            visit(i + 1, &mut reached, &mut stack);
        }
        if y > 0 {
            visit(i - columns, &mut reached, &mut stack);
        }
        if y + 1 < rows {
            visit(i + columns, &mut reached, &mut stack);
        }
    }
    reached
}

/// Connected parts of `mask` (8-connected): a label per cell (`u32::MAX`
/// outside the mask) and the cell count of each part.
pub(crate) fn parts(columns: usize, rows: usize, mask: &[bool]) -> (Vec<u32>, Vec<u32>) {
    let mut label = vec![u32::MAX; columns * rows];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..columns * rows {
        if !mask[start] || label[start] != u32::MAX {
            continue;
        }
        let id = sizes.len() as u32;
        let mut size = 0u32;
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            size += 1;
            let (x, y) = ((i % columns) as isize, (i / columns) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= columns as isize || ny >= rows as isize {
                        continue;
                    }
                    let n = ny as usize * columns + nx as usize;
                    if mask[n] && label[n] == u32::MAX {
                        label[n] = id;
                        stack.push(n);
                    }
                }
            }
        }
        sizes.push(size);
    }
    (label, sizes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chamfer_distance_is_within_two_percent_of_euclidean() {
        let (w, h) = (41, 41);
        let d = distance(w, h, |i| i == 20 * w + 20);
        for y in 0..h {
            for x in 0..w {
                let exact = ((x as f64 - 20.0).powi(2) + (y as f64 - 20.0).powi(2)).sqrt();
                let got = f64::from(d[y * w + x]) / f64::from(UNIT);
                assert!((got - exact).abs() <= 0.02 * exact + 1e-9, "({x}, {y}): {got} vs {exact}");
            }
        }
        // No source: everything far.
        assert!(distance(3, 3, |_| false).iter().all(|&v| v == FAR));
    }

    #[test]
    fn closing_bridges_a_narrow_gap_and_keeps_a_wide_one() {
        // Two bars with a 2-cell gap, and a third 8 cells further.
        let (w, h) = (40, 9);
        let mut mask = vec![false; w * h];
        for y in 2..7 {
            for x in (3..12).chain(14..22).chain(30..37) {
                mask[y * w + x] = true;
            }
        }
        close(&mut mask, w, h, radius_units(2.0));
        assert!(mask[4 * w + 12] && mask[4 * w + 13], "the 2-cell gap is bridged");
        assert!(!mask[4 * w + 26], "the 8-cell gap stays");
        let (_, sizes) = parts(w, h, &mask);
        assert_eq!(sizes.len(), 2);
    }

    #[test]
    fn flood_reaches_the_outside_but_not_an_enclosed_hole() {
        // A ring of walls with a hole in the middle.
        let (w, h) = (9, 9);
        let wall = |x: usize, y: usize| (2..7).contains(&x) && (2..7).contains(&y) && !(x == 4 && y == 4);
        let passable: Vec<bool> = (0..w * h).map(|i| !wall(i % w, i / w)).collect();
        let reached = flood_from_border(w, h, &passable);
        assert!(reached[0] && reached[w * h - 1]);
        assert!(!reached[4 * w + 4], "the enclosed hole is not reached");
    }
}
