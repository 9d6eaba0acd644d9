//! Vertices where parts of a mesh touch only at a point ("bow-ties").
//!
//! At such a vertex the triangles around it form several fans that share no
//! edge. The similarity step cannot couple them (each fan may turn and scale
//! about the shared point at no cost), so its matrix would be singular. The
//! deformer therefore solves on a copy of the mesh in which every extra fan
//! has its own copy of the vertex: the parts move independently, a handle on
//! the shared vertex pins all of them, and the vertex's output is taken from
//! the part that is most constrained.

use std::collections::HashMap;

use crate::{Error, Mesh};

/// The mesh with bow-tie vertices split: copies are appended after the
/// original vertices, and `copies` lists `(original, copy)` pairs.
#[derive(Debug)]
pub(crate) struct Split {
    pub mesh: Mesh,
    pub copies: Vec<(u32, u32)>,
}

/// Splits the bow-tie vertices of `mesh`, or returns `None` when there are none.
///
/// # Errors
/// As [`Mesh::new`] (a valid mesh stays valid when split).
pub(crate) fn split_bowties(mesh: &Mesh) -> Result<Option<Split>, Error> {
    let triangles = mesh.triangles();
    // Corners (triangle, slot) around the same vertex are in one fan when
    // their triangles share an edge through that vertex: union-find on corners.
    let corner = |t: usize, slot: usize| 3 * t + slot;
    let mut parent: Vec<usize> = (0..3 * triangles.len()).collect();
    fn find(parent: &mut [usize], mut c: usize) -> usize {
        while parent[c] != c {
            parent[c] = parent[parent[c]];
            c = parent[c];
        }
        c
    }
    // Each directed half-edge (a -> b) of a triangle: the corners at a and b.
    let mut by_edge: HashMap<(u32, u32), Vec<(usize, usize)>> = HashMap::with_capacity(3 * triangles.len());
    for (t, tri) in triangles.iter().enumerate() {
        for s in 0..3 {
            let (a, b) = (tri[s], tri[(s + 1) % 3]);
            let key = (a.min(b), a.max(b));
            let (ca, cb) =
                if a < b { (corner(t, s), corner(t, (s + 1) % 3)) } else { (corner(t, (s + 1) % 3), corner(t, s)) };
            by_edge.entry(key).or_default().push((ca, cb));
        }
    }
    for sharing in by_edge.values() {
        for pair in sharing.windows(2) {
            for (x, y) in [(pair[0].0, pair[1].0), (pair[0].1, pair[1].1)] {
                let (rx, ry) = (find(&mut parent, x), find(&mut parent, y));
                parent[rx.max(ry)] = rx.min(ry);
            }
        }
    }

    // The first fan of each vertex keeps the vertex; later fans get copies.
    let mut first_fan: Vec<Option<usize>> = vec![None; mesh.vertex_count()];
    let mut copy_of_fan: HashMap<usize, u32> = HashMap::new();
    let mut positions = mesh.positions().to_vec();
    let mut copies = Vec::new();
    let mut split = triangles.to_vec();
    for (t, tri) in triangles.iter().enumerate() {
        for s in 0..3 {
            let v = tri[s] as usize;
            let fan = find(&mut parent, corner(t, s));
            match first_fan[v] {
                None => first_fan[v] = Some(fan),
                Some(f) if f == fan => {}
                Some(_) => {
                    let copy = *copy_of_fan.entry(fan).or_insert_with(|| {
                        positions.push(positions[v]);
                        let copy = positions.len() as u32 - 1;
                        copies.push((v as u32, copy));
                        copy
                    });
                    split[t][s] = copy;
                }
            }
        }
    }
    if copies.is_empty() {
        return Ok(None);
    }
    Ok(Some(Split { mesh: Mesh::new(positions, split)?, copies }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn a_bow_tie_vertex_gets_one_copy_and_a_fan_none() {
        let p = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(-1.0, 0.0),
            DVec2::new(-1.0, -1.0),
        ];
        let bowtie = Mesh::new(p.clone(), vec![[0, 1, 2], [0, 3, 4]]).unwrap();
        let split = split_bowties(&bowtie).unwrap().unwrap();
        assert_eq!(split.copies, vec![(0, 5)]);
        assert_eq!(split.mesh.topology().component_count(), 2);
        // A closed fan (a disk around vertex 0) is not a bow-tie.
        let disk = crate::shapes::disk(1.0, 3).unwrap();
        assert!(split_bowties(&disk).unwrap().is_none());
    }
}
