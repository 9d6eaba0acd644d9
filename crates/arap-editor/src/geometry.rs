//! Small geometric queries on the current (deformed) mesh.

use glam::DVec2;

/// The triangle of `triangles` (over `positions`) that contains `p`, with
/// the barycentric weights of `p` in it (clamped into the triangle and
/// summing to 1). Checks every triangle: fine for a click.
pub(crate) fn locate(positions: &[DVec2], triangles: &[[u32; 3]], p: DVec2) -> Option<(u32, [f64; 3])> {
    let mut best: Option<(u32, [f64; 3], f64)> = None;
    for (t, tri) in triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|i| positions.get(i as usize).copied().unwrap_or(DVec2::NAN));
        let Some(bary) = barycentric(a, b, c, p) else { continue };
        // The most negative weight says how far outside the triangle p is;
        // keep the triangle where it is least negative (inside: >= 0).
        let worst = bary[0].min(bary[1]).min(bary[2]);
        if worst >= -1e-9 {
            return Some((u32::try_from(t).ok()?, clamp_bary(bary)));
        }
        if worst > -1e-6 && best.is_none_or(|(_, _, w)| worst > w) {
            best = Some((u32::try_from(t).ok()?, bary, worst));
        }
    }
    best.map(|(t, bary, _)| (t, clamp_bary(bary)))
}

/// Barycentric weights of `p` in the triangle `(a, b, c)`, or `None` when the
/// triangle is degenerate (e.g. folded flat by the deformation).
pub(crate) fn barycentric(a: DVec2, b: DVec2, c: DVec2, p: DVec2) -> Option<[f64; 3]> {
    let det = (b - a).perp_dot(c - a);
    if !det.is_finite() || det == 0.0 {
        return None;
    }
    let wb = (p - a).perp_dot(c - a) / det;
    let wc = (b - a).perp_dot(p - a) / det;
    Some([1.0 - wb - wc, wb, wc])
}

fn clamp_bary(b: [f64; 3]) -> [f64; 3] {
    let c = b.map(|w| w.max(0.0));
    let sum = c[0] + c[1] + c[2];
    if sum > 0.0 { c.map(|w| w / sum) } else { [1.0 / 3.0; 3] }
}

/// The vertex nearest to `p` among `positions` and its distance.
pub(crate) fn nearest_vertex(positions: &[DVec2], p: DVec2) -> Option<(u32, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, q) in positions.iter().enumerate() {
        let d = q.distance_squared(p);
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    best.and_then(|(i, d)| Some((u32::try_from(i).ok()?, d.sqrt())))
}

/// The undirected edges of `triangles`, each once, `[low, high]`.
pub(crate) fn unique_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> =
        triangles.iter().flat_map(|&[a, b, c]| [[a, b], [b, c], [c, a]]).map(|[i, j]| [i.min(j), i.max(j)]).collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// The bounding box of `points`, or `None` when empty / not finite.
pub(crate) fn bounds(points: impl IntoIterator<Item = DVec2>) -> Option<(DVec2, DVec2)> {
    let mut it = points.into_iter().filter(|p| p.is_finite());
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barycentric_of_corners_and_centre() {
        let (a, b, c) = (DVec2::ZERO, DVec2::X, DVec2::Y);
        let w = barycentric(a, b, c, DVec2::new(1.0 / 3.0, 1.0 / 3.0)).unwrap();
        for x in w {
            assert!((x - 1.0 / 3.0).abs() < 1e-12);
        }
        let w = barycentric(a, b, c, b).unwrap();
        assert!((w[1] - 1.0).abs() < 1e-12 && w[0].abs() < 1e-12 && w[2].abs() < 1e-12);
        let w = barycentric(a, c, b, c).unwrap();
        assert!((w[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn locate_finds_the_containing_triangle() {
        let p = vec![DVec2::ZERO, DVec2::X, DVec2::ONE, DVec2::Y];
        let t = vec![[0, 1, 2], [0, 2, 3]];
        let (tri, w) = locate(&p, &t, DVec2::new(0.2, 0.7)).unwrap();
        assert_eq!(tri, 1);
        let q = p[0] * w[0] + p[2] * w[1] + p[3] * w[2];
        assert!(q.distance(DVec2::new(0.2, 0.7)) < 1e-12);
        assert!(locate(&p, &t, DVec2::new(2.0, 0.5)).is_none());
    }

    #[test]
    fn edges_are_unique() {
        assert_eq!(unique_edges(&[[0, 1, 2], [0, 2, 3]]).len(), 5);
    }

    #[test]
    fn nearest() {
        let p = vec![DVec2::ZERO, DVec2::X];
        assert_eq!(nearest_vertex(&p, DVec2::new(0.9, 0.0)).unwrap().0, 1);
        assert!(nearest_vertex(&[], DVec2::ZERO).is_none());
    }
}
