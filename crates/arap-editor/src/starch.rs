//! The starch brush: painting and erasing the per-vertex stiffness field
//! that [`arap::Deformer::set_stiffness`] takes, and carrying a field over
//! to a new mesh of the same picture.
//!
//! A dab at a point with radius `r` adds `amount · b(d / r)` at a vertex at
//! distance `d` (painting keeps the larger of that and the old value, so
//! going over a stroke again does not pile up past the amount), and erasing
//! scales the old value by `1 - b(d / r)`. `b(t) = (1 - t²)²` for `t < 1`,
//! else 0: smooth at the centre and at the rim (After Effects' starch has a
//! hard edge, ours fades).

use glam::DVec2;

/// Brush settings (radius in screen points, as Photoshop's brushes are).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Brush {
    /// Radius in screen points.
    pub radius: f32,
    /// The stiffness painted at the centre, in `[0, 1]`.
    pub amount: f64,
    /// Erase instead of paint.
    pub erase: bool,
}

impl Default for Brush {
    fn default() -> Self {
        Self { radius: 40.0, amount: 0.8, erase: false }
    }
}

/// The brush's falloff `b(t)`.
fn bump(t: f64) -> f64 {
    if t < 1.0 { (1.0 - t * t).powi(2) } else { 0.0 }
}

/// Applies one dab of `brush` centred at `centre` (mesh units) with the
/// radius `radius` (mesh units) to `field`, where `positions` are the
/// vertices as shown. Returns whether a value changed.
pub(crate) fn dab(field: &mut [f64], positions: &[DVec2], centre: DVec2, radius: f64, brush: &Brush) -> bool {
    if !(radius > 0.0 && radius.is_finite() && centre.is_finite()) {
        return false;
    }
    let amount = brush.amount.clamp(0.0, 1.0);
    let mut changed = false;
    for (value, p) in field.iter_mut().zip(positions) {
        let d2 = p.distance_squared(centre);
        if d2 >= radius * radius {
            continue;
        }
        let b = bump(d2.sqrt() / radius);
        let new = if brush.erase { *value * (1.0 - b) } else { value.max(amount * b) };
        let new = new.clamp(0.0, 1.0);
        if new != *value {
            *value = new;
            changed = true;
        }
    }
    changed
}

/// For each point of `to`, the index of the nearest point of `from` (0 when
/// `from` is empty), through a uniform grid of about one point per cell.
pub(crate) fn nearest_vertices(from: &[DVec2], to: &[DVec2]) -> Vec<u32> {
    let Some((lo, hi)) = crate::geometry::bounds(from.iter().copied()) else { return vec![0; to.len()] };
    let side = (from.len() as f64).sqrt().ceil().max(1.0);
    let size = (hi - lo).max(DVec2::splat(1e-12));
    let cells = side as usize;
    let cell_of = |p: DVec2| {
        let c = ((p - lo) / size * side).floor();
        let clamp = |x: f64| (x.max(0.0) as usize).min(cells - 1);
        (clamp(c.x), clamp(c.y))
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); cells * cells];
    for (i, &p) in from.iter().enumerate() {
        let (x, y) = cell_of(p);
        grid[y * cells + x].push(i as u32);
    }
    let cell_size = (size.x / side).min(size.y / side);
    to.iter()
        .map(|&p| {
            let (cx, cy) = cell_of(p);
            let mut best: Option<(u32, f64)> = None;
            // Grow the ring of cells searched until the best point found is
            // closer than any point in a cell outside it can be.
            for ring in 0..=cells {
                for y in cy.saturating_sub(ring)..=(cy + ring).min(cells - 1) {
                    for x in cx.saturating_sub(ring)..=(cx + ring).min(cells - 1) {
                        if x.abs_diff(cx) != ring && y.abs_diff(cy) != ring {
                            continue;
                        }
                        for &i in &grid[y * cells + x] {
                            let d = from[i as usize].distance_squared(p);
                            if best.is_none_or(|(_, bd)| d < bd) {
                                best = Some((i, d));
                            }
                        }
                    }
                }
                if let Some((_, d)) = best
                    && d.sqrt() <= ring as f64 * cell_size
                {
                    break;
                }
            }
            best.map_or(0, |(i, _)| i)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn painting_fades_to_the_rim_and_erasing_takes_it_back() {
        let positions: Vec<DVec2> = (0..=10).map(|i| DVec2::new(f64::from(i) * 0.1, 0.0)).collect();
        let mut field = vec![0.0; positions.len()];
        let brush = Brush { radius: 1.0, amount: 0.6, erase: false };
        assert!(dab(&mut field, &positions, DVec2::ZERO, 0.5, &brush));
        assert!((field[0] - 0.6).abs() < 1e-12, "the amount at the centre");
        assert!(field[1] < 0.6 && field[1] > field[2] && field[4] > 0.0 && field[5] == 0.0);
        // Again: no pile-up.
        let once = field.clone();
        assert!(!dab(&mut field, &positions, DVec2::ZERO, 0.5, &brush));
        assert_eq!(field, once);
        let eraser = Brush { erase: true, ..brush };
        dab(&mut field, &positions, DVec2::ZERO, 0.5, &eraser);
        assert_eq!(field[0], 0.0);
        assert!(field[2] < once[2]);
        assert!(!dab(&mut field, &positions, DVec2::ZERO, f64::NAN, &brush));
    }

    #[test]
    fn nearest_vertices_match_a_brute_force_search() {
        let from: Vec<DVec2> =
            (0..200).map(|i| DVec2::new((f64::from(i) * 0.37).sin() * 3.0, (f64::from(i) * 0.11).cos())).collect();
        let to: Vec<DVec2> =
            (0..50).map(|i| DVec2::new(f64::from(i) * 0.13 - 3.5, 0.5 - f64::from(i) * 0.03)).collect();
        let fast = nearest_vertices(&from, &to);
        for (p, &i) in to.iter().zip(&fast) {
            let best = from.iter().map(|q| q.distance(*p)).fold(f64::INFINITY, f64::min);
            assert!((from[i as usize].distance(*p) - best).abs() < 1e-12);
        }
        assert_eq!(nearest_vertices(&[], &to), vec![0; 50]);
    }
}
