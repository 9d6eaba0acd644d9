//! Marching squares: every closed outline of a sampled field's positive region.
//!
//! The field (see `mask.rs`) is sampled on a grid; a sample is *inside* when
//! its value is `>= 0`. Each grid cell whose corners are not all on one side
//! holds one or two pieces of outline between crossings on its edges. A
//! crossing on the edge from sample `p` to sample `q` (values `f_p`, `f_q` of
//! opposite sides) lies at the linear estimate of the zero,
//!
//! ```text
//! t = f_p / (f_p − f_q),   point = p + t·(q − p),
//! ```
//!
//! with `t` kept in `[0.01, 0.99]` so that crossings on different edges never
//! coincide.
//!
//! Walking a cell's corners clockwise on screen (top-left, top-right,
//! bottom-right, bottom-left), a crossing is an *exit* when it goes from an
//! inside corner to an outside one, an *entry* otherwise. Each piece joins
//! an exit and an entry and runs from the entry to the exit, which puts the
//! inside on its left as seen on screen: outer outlines run counter-clockwise
//! and holes clockwise as seen (so also in mesh coordinates, y up). In the two saddle cases (opposite corners inside) the mean of
//! the four corners decides: when it is inside, the inside corners are
//! connected and each exit joins the next entry clockwise; otherwise each
//! joins the previous one. Every crossing edge is an exit of one of its two
//! cells and an entry of the other, so the pieces link into closed rings that
//! never cross: outer boundaries, holes and separate parts alike.

use glam::DVec2;

use super::mask::Field;
use crate::Error;

/// A closed polygon (the last point joins the first), in pixels, y down.
pub(crate) type Ring = Vec<DVec2>;

/// All outlines of the field's inside region.
///
/// # Errors
/// [`Error::Cancelled`] when `progress` (given the fraction of rows done)
/// returns `false`.
pub(crate) fn trace(field: &Field, progress: &mut dyn FnMut(f32) -> bool) -> Result<Vec<Ring>, Error> {
    let (nc, nr) = (field.columns, field.rows);
    if nc < 2 || nr < 2 {
        return Ok(Vec::new());
    }
    let value = |i: usize, j: usize| field.values[j * nc + i];
    // Edge ids: 2·(j·nc + i) for the edge from (i, j) to (i + 1, j),
    // 2·(j·nc + i) + 1 for the edge from (i, j) to (i, j + 1).
    let horizontal = |i: usize, j: usize| 2 * (j * nc + i) as u64;
    let vertical = |i: usize, j: usize| 2 * (j * nc + i) as u64 + 1;

    // (entry edge, exit edge) for every piece.
    let mut links: Vec<(u64, u64)> = Vec::new();
    for j in 0..nr - 1 {
        for i in 0..nc - 1 {
            // Corners clockwise on screen and the edges between them.
            let f = [value(i, j), value(i + 1, j), value(i + 1, j + 1), value(i, j + 1)];
            let inside = f.map(|v| v >= 0.0);
            if inside.iter().all(|&b| b) || inside.iter().all(|&b| !b) {
                continue;
            }
            let edges = [horizontal(i, j), vertical(i + 1, j), horizontal(i, j + 1), vertical(i, j)];
            // Side k goes from corner k to corner k + 1.
            let mut exits = [usize::MAX; 2];
            let mut entries = [usize::MAX; 2];
            let (mut ne, mut nn) = (0, 0);
            for k in 0..4 {
                let (a, b) = (inside[k], inside[(k + 1) % 4]);
                if a && !b {
                    exits[ne] = k;
                    ne += 1;
                } else if !a && b {
                    entries[nn] = k;
                    nn += 1;
                }
            }
            let connected = f.iter().map(|&v| f64::from(v)).sum::<f64>() >= 0.0;
            for &exit in &exits[..ne] {
                // The next entry clockwise (connected) or counter-clockwise (separate).
                let steps = |entry: usize| if connected { (entry + 4 - exit) % 4 } else { (exit + 4 - entry) % 4 };
                let entry = entries[..nn].iter().copied().min_by_key(|&e| steps(e)).unwrap_or(exit);
                links.push((edges[entry], edges[exit]));
            }
        }
        if j.is_multiple_of(64) && !progress(0.8 * j as f32 / nr as f32) {
            return Err(Error::Cancelled);
        }
    }
    links.sort_unstable();

    let point = |edge: u64| -> DVec2 {
        let cell = (edge / 2) as usize;
        let (i, j) = (cell % nc, cell / nc);
        let (i2, j2) = if edge.is_multiple_of(2) { (i + 1, j) } else { (i, j + 1) };
        let (fp, fq) = (f64::from(value(i, j)), f64::from(value(i2, j2)));
        let t = (fp / (fp - fq)).clamp(0.01, 0.99);
        let (p, q) = (DVec2::from(field.position(i, j)), DVec2::from(field.position(i2, j2)));
        p + t * (q - p)
    };

    let mut used = vec![false; links.len()];
    let mut rings = Vec::new();
    for start in 0..links.len() {
        if used[start] {
            continue;
        }
        let mut ring = Vec::new();
        let mut at = start;
        loop {
            used[at] = true;
            let (from, to) = links[at];
            ring.push(point(from));
            // The piece of the cell beyond `to` starts there.
            match links.binary_search_by_key(&to, |&(f, _)| f) {
                Ok(next) if !used[next] => at = next,
                // Back at the start (or, impossible by construction, a broken chain).
                _ => break,
            }
        }
        if ring.len() >= 3 {
            rings.push(ring);
        }
    }
    if !progress(1.0) {
        return Err(Error::Cancelled);
    }
    Ok(rings)
}

/// Moves the points just outside the picture's rectangle `[0, width] × [0,
/// height]` onto it, and drops the repeats this makes.
///
/// Crossings between a sample on a side of the picture (value 0) and one
/// outside it land a hundredth of a cell outside; the ones around a corner
/// sample land on both sides of the corner and become the corner itself.
pub(crate) fn clamp_to_picture(rings: &mut [Ring], width: f64, height: f64) {
    for ring in rings.iter_mut() {
        for p in ring.iter_mut() {
            *p = DVec2::new(p.x.clamp(0.0, width), p.y.clamp(0.0, height));
        }
        ring.dedup();
        while ring.len() > 1 && ring.first() == ring.last() {
            ring.pop();
        }
    }
}

/// Twice the signed area of a ring (positive when counter-clockwise in the
/// ring's own axes).
pub(crate) fn twice_signed_area(ring: &[DVec2]) -> f64 {
    let n = ring.len();
    (0..n).map(|k| ring[k].perp_dot(ring[(k + 1) % n])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::picture::mask::{Mask, margin_field};

    fn rings_of(width: u32, height: u32, opaque: &[(u32, u32)], margin: f64) -> Vec<Ring> {
        let mut cells = vec![0u8; (width * height) as usize];
        for &(x, y) in opaque {
            cells[(y * width + x) as usize] = Mask::INSIDE;
        }
        let mask = Mask::from_cells(width, height, cells).unwrap();
        let field = margin_field(&mask, margin, &mut |_| true).unwrap();
        let mut rings = trace(&field, &mut |_| true).unwrap();
        clamp_to_picture(&mut rings, f64::from(width), f64::from(height));
        rings
    }

    #[test]
    fn a_square_with_a_hole_and_a_separate_dot_give_three_rings() {
        // 3 x 3 square with its centre missing, and a dot far away.
        let mut opaque = Vec::new();
        for y in 2..7 {
            for x in 2..7 {
                if !(4..5).contains(&x) || !(4..5).contains(&y) {
                    opaque.push((x, y));
                }
            }
        }
        opaque.push((12, 4));
        let rings = rings_of(16, 9, &opaque, 0.0);
        assert_eq!(rings.len(), 3);
        // y down on screen: outer outlines are clockwise in these axes (negative), holes positive.
        let mut areas: Vec<f64> = rings.iter().map(|r| 0.5 * twice_signed_area(r)).collect();
        areas.sort_by(f64::total_cmp);
        assert!(areas[0] < -20.0 && areas[0] > -25.0, "{areas:?}"); // the 5 x 5 square, corners cut
        assert!(areas[1] < 0.0 && areas[1] > -1.0, "{areas:?}"); // the dot: a diamond of area 1/2
        assert!(areas[2] > 0.0 && areas[2] < 1.0, "{areas:?}"); // the hole
    }

    #[test]
    fn the_outline_stays_inside_the_picture() {
        let all: Vec<(u32, u32)> = (0..4).flat_map(|y| (0..4).map(move |x| (x, y))).collect();
        let rings = rings_of(4, 4, &all, 2.0);
        assert_eq!(rings.len(), 1);
        for p in &rings[0] {
            assert!(p.x >= 0.0 && p.x <= 4.0 && p.y >= 0.0 && p.y <= 4.0, "{p}");
        }
        let area = 0.5 * twice_signed_area(&rings[0]).abs();
        assert!((area - 16.0).abs() < 1e-9, "the whole picture, corners included: {area}");
    }
}
