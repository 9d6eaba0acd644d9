//! Simplifying outlines to a tolerance while keeping them simple.
//!
//! Traced outlines of a pixel mask are staircases: their points sit on a
//! half-pixel lattice and wobble by up to half a pixel around the shape's
//! edge. Douglas–Peucker at a tolerance near that wobble keeps most of the
//! steps, and the triangulation then crowds tiny triangles along them. So
//! the outlines are first smoothed with Taubin's λ|μ filter ("A signal
//! processing approach to fair surface design", 1995): alternately
//!
//! ```text
//! p_i += λ·((p_{i−1} + p_{i+1})/2 − p_i)   with λ = 0.5, then with μ = −0.53,
//! ```
//!
//! which damps the step-sized wiggles (a period of 2 or 3 points loses 75 %
//! or more per pass) without the shrinking of plain Laplacian smoothing.
//! Points on the picture's border stay where they are, so that the mesh
//! still reaches the border and its corners.
//!
//! Each ring is simplified with Douglas–Peucker: a span of the ring is
//! replaced by its chord when every point of the span is within `tolerance`
//! of it, otherwise it is split at the farthest point and both halves are
//! treated alike. A closed ring starts from two anchors: its first point and
//! the point farthest from it.
//!
//! Douglas–Peucker alone can make a ring cross itself or a neighbouring ring
//! where features are thinner than the tolerance. So all simplified segments
//! of all rings are then checked against each other (bucketed on a uniform
//! grid), and every segment that touches a segment other than its two
//! neighbours gets back the original point farthest from it; this repeats
//! until nothing touches. It terminates because the unsimplified rings do
//! not touch (marching squares), and each round adds points.
//!
//! Rings enclosing less than `min_area` square pixels (specks, tiny holes)
//! are dropped first. A hole lies inside its outer ring and so is smaller,
//! and dropping a tiny outer ring drops its (tinier) holes with it, so the
//! even-odd nesting of what remains stays right.

use std::collections::HashMap;

use glam::DVec2;

use super::outline::{Ring, twice_signed_area};

/// Rounds of intersection repair before giving up on simplification (the
/// rings are then returned unsimplified, which is always valid).
const MAX_REPAIR_ROUNDS: usize = 200;

/// Smoothing passes (each a λ and a μ step).
const SMOOTHING_PASSES: usize = 10;

/// Smooths rings (see the module docs), moving no point more than `limit`
/// and leaving points on the border of `[0, width] × [0, height]` (within
/// `1e-6` of a pixel) in place.
pub(crate) fn smooth(rings: &mut [Ring], width: f64, height: f64, limit: f64) {
    let on_border = |p: DVec2| {
        let eps = 1e-6 * width.max(height).max(1.0);
        p.x.abs() <= eps || p.y.abs() <= eps || (p.x - width).abs() <= eps || (p.y - height).abs() <= eps
    };
    let mut next = Vec::new();
    for ring in rings.iter_mut() {
        let n = ring.len();
        if n < 5 {
            continue;
        }
        let pinned: Vec<bool> = ring.iter().map(|&p| on_border(p)).collect();
        let original = ring.clone();
        for _ in 0..SMOOTHING_PASSES {
            for factor in [0.5, -0.53] {
                next.clear();
                next.extend((0..n).map(|i| {
                    let p = ring[i];
                    if pinned[i] {
                        return p;
                    }
                    let mean = 0.5 * (ring[(i + n - 1) % n] + ring[(i + 1) % n]);
                    p + factor * (mean - p)
                }));
                ring.copy_from_slice(&next);
            }
        }
        for (p, o) in ring.iter_mut().zip(&original) {
            let moved = *p - *o;
            if moved.length() > limit {
                *p = *o + moved * (limit / moved.length());
            }
        }
    }
}

/// How far a simplified outline may stray from the traced one: inwards
/// (into the region) and outwards, in pixels.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tolerance {
    pub inward: f64,
    pub outward: f64,
}

/// Drops rings below `min_area` and simplifies the others to `tolerance`,
/// keeping every point on a corner of the picture `[0, frame.x] × [0,
/// frame.y]` (so an outline along the picture's edge keeps its corners).
/// Returns rings of at least 3 points that neither cross nor touch.
pub(crate) fn simplify(rings: Vec<Ring>, tolerance: Tolerance, min_area: f64, frame: DVec2) -> Vec<Ring> {
    let rings: Vec<Ring> = rings.into_iter().filter(|r| 0.5 * twice_signed_area(r).abs() >= min_area).collect();
    if tolerance.inward <= 0.0 && tolerance.outward <= 0.0 {
        return rings;
    }
    // For each ring, the indices of the points kept, in order.
    let corner = |p: DVec2| (p.x == 0.0 || p.x == frame.x) && (p.y == 0.0 || p.y == frame.y);
    let mut kept: Vec<Vec<usize>> = rings.iter().map(|r| douglas_peucker_closed(r, tolerance, corner)).collect();
    for _ in 0..MAX_REPAIR_ROUNDS {
        let bad = touching_segments(&rings, &kept);
        if bad.is_empty() {
            return rings.iter().zip(&kept).map(|(r, k)| k.iter().map(|&i| r[i]).collect()).collect();
        }
        let mut progress = false;
        // Split from the back so that earlier positions stay valid.
        let mut bad = bad;
        bad.sort_unstable();
        bad.dedup();
        for &(ring, segment) in bad.iter().rev() {
            if let Some(split) = farthest_in_span(&rings[ring], &kept[ring], segment) {
                kept[ring].insert(segment + 1, split);
                progress = true;
            }
        }
        if !progress {
            break;
        }
    }
    rings
}

/// Indices of the points Douglas–Peucker keeps on a closed ring (at least 3
/// when the ring has 3), with the points where `fixed` holds among them.
fn douglas_peucker_closed(ring: &[DVec2], tolerance: Tolerance, fixed: impl Fn(DVec2) -> bool) -> Vec<usize> {
    let n = ring.len();
    if n <= 3 {
        return (0..n).collect();
    }
    let far = (1..n).max_by(|&a, &b| ring[a].distance_squared(ring[0]).total_cmp(&ring[b].distance_squared(ring[0])));
    let far = far.unwrap_or(n / 2);
    let mut keep: Vec<bool> = ring.iter().map(|&p| fixed(p)).collect();
    keep[0] = true;
    keep[far] = true;
    let anchors: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
    for (k, &a) in anchors.iter().enumerate() {
        let b = anchors.get(k + 1).copied().unwrap_or(n);
        douglas_peucker(ring, a, b, tolerance, &mut keep);
    }
    let mut kept: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
    // Two anchors make a degenerate ring; add the point farthest from their chord.
    if kept.len() < 3 {
        let (a, b) = (ring[0], ring[far]);
        if let Some(extra) = (1..n)
            .filter(|&i| i != far)
            .max_by(|&i, &j| distance_to_segment(ring[i], a, b).total_cmp(&distance_to_segment(ring[j], a, b)))
        {
            kept.push(extra);
            kept.sort_unstable();
        }
    }
    kept
}

/// Marks the points to keep strictly between `first` and `last` (an index of
/// `n` means point 0 again). Iterative, so long rings cannot overflow the stack.
///
/// A chord may pass a point at most `tolerance.outward` on the outside of
/// the region (the right of the ring's direction on screen, y down) and
/// `tolerance.inward` on the inside; the point that exceeds its side's
/// tolerance by the largest factor splits the span.
fn douglas_peucker(ring: &[DVec2], first: usize, last: usize, tolerance: Tolerance, keep: &mut [bool]) {
    let n = ring.len();
    let (inward, outward) = (tolerance.inward.max(1e-9), tolerance.outward.max(1e-9));
    let mut stack = vec![(first, last)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (pa, pb) = (ring[a], ring[b % n]);
        // Outside is the right of the chord on screen: (−d.y, d.x) for y down.
        let across = (pb - pa).perp().normalize_or_zero();
        let (mut worst, mut at) = (-1.0, a);
        for i in a + 1..b {
            let d = distance_to_segment(ring[i], pa, pb);
            // The chord lies outside a point that is inside the region relative to it.
            let chord_outside = (ring[i] - pa).dot(across) < 0.0;
            let excess = d / if chord_outside { outward } else { inward };
            if excess > worst {
                worst = excess;
                at = i;
            }
        }
        if worst > 1.0 {
            keep[at] = true;
            stack.push((a, at));
            stack.push((at, b));
        }
    }
}

/// The original point farthest from simplified segment `segment` of a ring,
/// if the segment skips any.
fn farthest_in_span(ring: &[DVec2], kept: &[usize], segment: usize) -> Option<usize> {
    let n = ring.len();
    let a = kept[segment];
    let b = kept[(segment + 1) % kept.len()];
    let span = (b + n - a) % n;
    let span = if span == 0 { n } else { span };
    (1..span).map(|k| (a + k) % n).max_by(|&i, &j| {
        distance_to_segment(ring[i], ring[a], ring[b]).total_cmp(&distance_to_segment(ring[j], ring[a], ring[b]))
    })
}

/// `(ring, segment)` for every simplified segment that touches another one
/// (other than its neighbours sharing an end point, unless they fold back).
fn touching_segments(rings: &[Ring], kept: &[Vec<usize>]) -> Vec<(usize, usize)> {
    let segments: Vec<(usize, usize, DVec2, DVec2)> = rings
        .iter()
        .zip(kept)
        .enumerate()
        .flat_map(|(r, (ring, k))| (0..k.len()).map(move |s| (r, s, ring[k[s]], ring[k[(s + 1) % k.len()]])))
        .collect();
    if segments.is_empty() {
        return Vec::new();
    }
    let total: f64 = segments.iter().map(|&(_, _, a, b)| a.distance(b)).sum();
    let cell = (2.0 * total / segments.len() as f64).max(1.0);
    let key = |p: DVec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (index, &(_, _, a, b)) in segments.iter().enumerate() {
        let (lo, hi) = (key(a.min(b)), key(a.max(b)));
        for x in lo.0..=hi.0 {
            for y in lo.1..=hi.1 {
                buckets.entry((x, y)).or_default().push(index);
            }
        }
    }
    let mut bad = Vec::new();
    for list in buckets.values() {
        for (k, &s) in list.iter().enumerate() {
            for &t in &list[k + 1..] {
                let (rs, ss, a, b) = segments[s];
                let (rt, st, c, d) = segments[t];
                let len = kept[rs].len();
                let neighbours = rs == rt && ((ss + 1) % len == st || (st + 1) % len == ss);
                let touch = if neighbours {
                    // They share an end point; they conflict only when they fold back onto each other.
                    let (shared, p, q) = if (ss + 1) % len == st { (b, a, d) } else { (a, b, c) };
                    folds_back(shared, p, q)
                } else {
                    segments_touch(a, b, c, d)
                };
                if touch {
                    bad.push((rs, ss));
                    bad.push((rt, st));
                }
            }
        }
    }
    bad
}

/// Whether the segments `shared → p` and `shared → q` overlap (collinear,
/// same direction).
fn folds_back(shared: DVec2, p: DVec2, q: DVec2) -> bool {
    let (u, v) = (p - shared, q - shared);
    u.perp_dot(v) == 0.0 && u.dot(v) > 0.0
}

/// Whether the closed segments `ab` and `cd` have a point in common.
fn segments_touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let orient = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    if o1 * o2 > 0.0 || o3 * o4 > 0.0 {
        return false;
    }
    // Proper or touching crossing; when all four are collinear, compare extents.
    if o1 == 0.0 && o2 == 0.0 {
        let (lo1, hi1) = (a.min(b), a.max(b));
        let (lo2, hi2) = (c.min(d), c.max(d));
        return lo1.x <= hi2.x && lo2.x <= hi1.x && lo1.y <= hi2.y && lo2.y <= hi1.y;
    }
    true
}

/// Distance from `p` to the segment `ab`.
pub(crate) fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + t * ab)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(centre: DVec2, radius: f64, n: usize) -> Ring {
        (0..n).map(|k| centre + radius * DVec2::from_angle(std::f64::consts::TAU * k as f64 / n as f64)).collect()
    }

    #[test]
    fn a_circle_keeps_within_tolerance() {
        let ring = circle(DVec2::ZERO, 100.0, 1000);
        let out = simplify(vec![ring.clone()], Tolerance { inward: 0.5, outward: 0.5 }, 1.0, DVec2::splat(1e3));
        assert_eq!(out.len(), 1);
        assert!(out[0].len() < 100 && out[0].len() > 10, "{}", out[0].len());
        let n = out[0].len();
        for p in &ring {
            let d = (0..n).map(|k| distance_to_segment(*p, out[0][k], out[0][(k + 1) % n])).fold(f64::MAX, f64::min);
            assert!(d <= 0.5 + 1e-9, "{d}");
        }
    }

    #[test]
    fn specks_are_dropped_and_close_rings_do_not_touch() {
        let speck = circle(DVec2::new(500.0, 0.0), 1.0, 20);
        // Two wavy rings 1.3 apart: their 2 px chords may cross unless repaired.
        let wavy = |offset: f64| -> Ring {
            let mut r: Ring = (0..=200).map(|k| DVec2::new(k as f64, offset + (k as f64 * 0.7).sin())).collect();
            r.extend((0..=200).rev().map(|k| DVec2::new(k as f64, offset + 50.0 * offset.signum())));
            r
        };
        let rings = vec![wavy(0.65), wavy(-0.65), speck];
        let out = simplify(rings, Tolerance { inward: 2.0, outward: 2.0 }, 10.0, DVec2::splat(1e3));
        assert_eq!(out.len(), 2);
        assert!(touching_segments(&out, &out.iter().map(|r| (0..r.len()).collect()).collect::<Vec<_>>()).is_empty());
    }
}
