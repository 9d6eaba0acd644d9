//! Quality triangulation of the region inside a set of outlines, with `spade`.
//!
//! Every outline segment becomes a constraint edge of a constrained Delaunay
//! triangulation, which is then refined (Ruppert/Chew, inside spade) until
//! every triangle's smallest angle is at least `min_angle` and its area at
//! most that of an equilateral triangle with the target edge length `h`:
//!
//! ```text
//! max area = (√3 / 4)·h²
//! ```
//!
//! Refinement may split outline segments (the outline keeps its shape) but
//! never moves them. The triangles kept are those with an odd winding number
//! (spade's even-odd flood fill across constraint edges): inside an outer
//! outline and not inside a hole. Vertices used by no kept triangle are
//! dropped, the others keep spade's order.

use std::collections::HashSet;

use glam::DVec2;
use spade::{AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation};

use crate::{Error, MAX_VERTICES};

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// A triangle counts as degenerate, and is left out, when twice its area is
/// at most this fraction of its longest edge squared (as [`crate::Mesh`] refuses).
const DEGENERATE_RATIO: f64 = 1e-10;

/// Triangulates the even-odd interior of `rings` (closed polygons that
/// neither cross nor touch), refining to `edge_length` and `min_angle_deg`,
/// adding at most `max_vertices` vertices in all.
///
/// # Errors
/// [`Error::Image`] when spade refuses a coordinate or the outlines conflict
/// (which the simplification prevents; reported rather than trusted).
pub(crate) fn triangulate(
    rings: &[Vec<DVec2>],
    edge_length: f64,
    min_angle_deg: f64,
    max_vertices: usize,
) -> Result<(Vec<DVec2>, Vec<[u32; 3]>), Error> {
    let mut vertices = Vec::new();
    let mut edges = Vec::new();
    for ring in rings {
        let first = vertices.len();
        let n = ring.len();
        vertices.extend(ring.iter().map(|p| Point2::new(p.x, p.y)));
        edges.extend((0..n).map(|k| [first + k, first + (k + 1) % n]));
    }
    let mut conflicts = 0usize;
    let mut cdt = Cdt::try_bulk_load_cdt(vertices, edges, |_| conflicts += 1)
        .map_err(|e| Error::Image { message: format!("cannot triangulate the outline: {e}") })?;
    if conflicts > 0 {
        return Err(Error::Image { message: format!("the outline crosses itself ({conflicts} conflicting edges)") });
    }

    let additional = max_vertices.min(MAX_VERTICES).saturating_sub(cdt.num_vertices());
    let parameters = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
        .with_max_allowed_area(3f64.sqrt() / 4.0 * edge_length * edge_length)
        .with_max_additional_vertices(additional);
    let result = cdt.refine(parameters);
    let outside: HashSet<_> = result.excluded_faces.into_iter().collect();

    let mut index = vec![u32::MAX; cdt.num_vertices()];
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        if outside.contains(&face.fix()) {
            continue;
        }
        let corners = face.positions().map(|p| DVec2::new(p.x, p.y));
        let [a, b, c] = corners;
        let twice_area = (b - a).perp_dot(c - a);
        let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
        if twice_area.abs() <= DEGENERATE_RATIO * longest {
            continue;
        }
        let mut tri = [0u32; 3];
        for (slot, (v, p)) in tri.iter_mut().zip(face.vertices().iter().zip(corners)) {
            let i = v.fix().index();
            if index[i] == u32::MAX {
                index[i] = positions.len() as u32;
                positions.push(p);
            }
            *slot = index[i];
        }
        triangles.push(tri);
    }
    Ok((positions, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_with_a_square_hole() {
        let square = |s: f64| vec![DVec2::new(-s, -s), DVec2::new(s, -s), DVec2::new(s, s), DVec2::new(-s, s)];
        let (positions, triangles) = triangulate(&[square(10.0), square(4.0)], 2.0, 25.0, 100_000).unwrap();
        let area: f64 = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                0.5 * (b - a).perp_dot(c - a)
            })
            .sum();
        assert!((area - (400.0 - 64.0)).abs() < 1e-6, "{area}");
        for t in &triangles {
            let centroid = t.iter().map(|&v| positions[v as usize]).sum::<DVec2>() / 3.0;
            assert!(centroid.abs().max_element() > 4.0, "a triangle in the hole at {centroid}");
        }
    }
}
