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
    // Corners across a shared edge are in one fan: bucket each triangle
    // side by its lower vertex (a counting sort, no hashing: this runs on
    // every mesh opened), then join the sides of a bucket that have the same
    // upper vertex. A bucket holds about six sides.
    let vertex_count = mesh.vertex_count();
    let mut starts = vec![0usize; vertex_count + 1];
    for tri in triangles {
        for s in 0..3 {
            starts[tri[s].min(tri[(s + 1) % 3]) as usize + 1] += 1;
        }
    }
    for v in 0..vertex_count {
        starts[v + 1] += starts[v];
    }
    // Each side: its upper vertex, and the corners at its lower and upper end.
    let mut sides = vec![(0u32, 0usize, 0usize); 3 * triangles.len()];
    let mut next = starts.clone();
    for (t, tri) in triangles.iter().enumerate() {
        for s in 0..3 {
            let (a, b) = (tri[s], tri[(s + 1) % 3]);
            let (low, high) =
                if a < b { (corner(t, s), corner(t, (s + 1) % 3)) } else { (corner(t, (s + 1) % 3), corner(t, s)) };
            let slot = &mut next[a.min(b) as usize];
            sides[*slot] = (a.max(b), low, high);
            *slot += 1;
        }
    }
    for v in 0..vertex_count {
        let bucket = &sides[starts[v]..starts[v + 1]];
        for (i, &(upper, low, high)) in bucket.iter().enumerate() {
            // The first earlier side with the same upper vertex: joining each
            // side to it joins them all.
            if let Some(&(_, first_low, first_high)) = bucket[..i].iter().find(|side| side.0 == upper) {
                for (x, y) in [(first_low, low), (first_high, high)] {
                    let (rx, ry) = (find(&mut parent, x), find(&mut parent, y));
                    parent[rx.max(ry)] = rx.min(ry);
                }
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
