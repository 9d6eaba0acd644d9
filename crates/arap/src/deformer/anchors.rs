//! The anchors: two points per component that make the base matrices definite.
//!
//! The edge energy alone does not see rigid motions (and step 1 not even
//! similarities), so its matrices are singular. The per-mesh *base*
//! matrices add two unit-weight point terms per connected component, far
//! apart, which pin translation, rotation and scale. A handle set then
//! differs from the base by its handle terms added and the anchors of its
//! solved components removed (see `low_rank.rs`).

use glam::DVec2;

use super::NOT_SOLVABLE;
use super::assembly::PointTerm;
use super::factor::TermColumns;
use crate::Mesh;

/// The weight of an anchor point: like one edge, so that removing it does
/// not subtract two nearly equal large numbers in the capacitance matrix.
const ANCHOR_WEIGHT: f64 = 1.0;

/// An anchor point of a component, with its base solves.
#[derive(Debug)]
pub(super) struct Anchor {
    pub(super) component: u32,
    pub(super) term: PointTerm,
    pub(super) columns: TermColumns,
}

/// Two anchors per component with triangles: a vertex at one end of the
/// component and the vertex farthest from it, so that they are far apart
/// and pin rotation and scale as well as translation. `(component, term)`.
pub(super) fn choose_anchors(mesh: &Mesh, rest: &[DVec2], solvable_index: &[u32]) -> Vec<(u32, PointTerm)> {
    let component_of = mesh.topology().component_of_vertex();
    let count = mesh.topology().component_count();
    let mut first: Vec<Option<u32>> = vec![None; count];
    for (v, &c) in component_of.iter().enumerate() {
        if solvable_index[v] == NOT_SOLVABLE {
            continue;
        }
        let slot = &mut first[c as usize];
        let better = slot.is_none_or(|f| {
            let (p, q) = (rest[v], rest[f as usize]);
            (p.x, p.y) < (q.x, q.y)
        });
        if better {
            *slot = Some(v as u32);
        }
    }
    let mut far: Vec<Option<(u32, f64)>> = vec![None; count];
    for (v, &c) in component_of.iter().enumerate() {
        let Some(f) = first[c as usize] else { continue };
        if solvable_index[v] == NOT_SOLVABLE || v as u32 == f {
            continue;
        }
        let d = rest[v].distance_squared(rest[f as usize]);
        if far[c as usize].is_none_or(|(_, best)| d > best) {
            far[c as usize] = Some((v as u32, d));
        }
    }
    let term = |v: u32| PointTerm {
        vertices: [solvable_index[v as usize], 0, 0],
        bary: [1.0, 0.0, 0.0],
        len: 1,
        coefficient: ANCHOR_WEIGHT,
    };
    let mut anchors = Vec::new();
    for c in 0..count {
        if let (Some(a), Some((b, _))) = (first[c], far[c]) {
            anchors.push((c as u32, term(a)));
            anchors.push((c as u32, term(b)));
        }
    }
    anchors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_far_apart_anchors_per_component_with_triangles() {
        // Two bars side by side, and a lone vertex used by no triangle.
        let bar = crate::shapes::bar(4.0, 1.0, 8, 2).expect("bar");
        let mut positions = bar.positions().to_vec();
        let mut triangles = bar.triangles().to_vec();
        let offset = positions.len() as u32;
        positions.extend(bar.positions().iter().map(|p| *p + DVec2::new(0.0, 3.0)));
        triangles.extend(bar.triangles().iter().map(|t| t.map(|v| v + offset)));
        positions.push(DVec2::new(10.0, 10.0));
        let mesh = Mesh::new(positions, triangles).expect("mesh");
        let mut solvable_index: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
        *solvable_index.last_mut().expect("a vertex") = NOT_SOLVABLE;
        let anchors = choose_anchors(&mesh, mesh.positions(), &solvable_index);
        assert_eq!(anchors.len(), 4, "two per bar, none for the lone vertex");
        for pair in anchors.chunks(2) {
            assert_eq!(pair[0].0, pair[1].0, "both anchors in one component");
            let [a, b] = [pair[0].1.vertices[0], pair[1].1.vertices[0]].map(|v| mesh.positions()[v as usize]);
            assert!(a.distance(b) > 4.0, "opposite corners of a bar: {a} {b}");
            assert!(pair.iter().all(|(_, t)| t.coefficient == ANCHOR_WEIGHT && t.len == 1));
        }
    }
}
