//! Repairs for meshes as they come out of other tools.
//!
//! Many exporters write "triangle soup": every triangle with its own copies
//! of its corners, so that the mesh falls apart into single triangles that
//! the deformer would move independently. [`weld`] merges such copies.
//!
//! Only coincident vertices of *different* connected components are merged.
//! Coincident vertices inside one component are kept apart on purpose: that is
//! how a mesh models a cut (a slit mouth, a seam) whose sides touch at rest.

use std::collections::HashMap;

use glam::DVec2;

use crate::{Error, Handle, Mesh};

/// A mesh whose coincident vertices were welded, with the map back to the
/// vertices as given.
#[derive(Debug, Clone)]
pub struct Welded {
    /// The welded mesh; its triangles are the given ones, in the same order.
    pub mesh: Mesh,
    /// For each given vertex, its vertex in `mesh`.
    pub original_to_welded: Vec<u32>,
    /// How many given vertices were merged into another one.
    pub merged: usize,
}

impl Welded {
    /// A mesh left as it is: every vertex maps to itself.
    pub fn identity(mesh: Mesh) -> Self {
        Self { original_to_welded: (0..mesh.vertex_count() as u32).collect(), mesh, merged: 0 }
    }

    /// Positions for the vertices as given, from positions of the welded mesh
    /// (welded copies all get the position of their merged vertex).
    ///
    /// # Panics
    /// If `welded_positions` is shorter than the welded mesh's vertex count.
    pub fn expand(&self, welded_positions: &[DVec2]) -> Vec<DVec2> {
        self.original_to_welded.iter().map(|&w| welded_positions[w as usize]).collect()
    }

    /// The same handle for the welded mesh (vertex indices mapped; triangle
    /// indices are unchanged). An out-of-range vertex stays out of range, so
    /// that [`crate::Deformer::set_handles`] reports it.
    pub fn map_handle(&self, handle: Handle) -> Handle {
        match handle {
            Handle::Vertex(v) => match self.original_to_welded.get(v as usize) {
                Some(&w) => Handle::Vertex(w),
                None => Handle::Vertex(v.max(self.mesh.vertex_count() as u32)),
            },
            point => point,
        }
    }
}

/// Welds coincident vertices (bit-identical coordinates) that belong to
/// different connected components, then validates the result as [`Mesh::new`] does.
///
/// # Errors
/// As [`Mesh::new`], for the given mesh or for the welded one (welding can,
/// rarely, make an edge shared by three triangles).
pub fn weld(positions: Vec<DVec2>, triangles: Vec<[u32; 3]>) -> Result<Welded, Error> {
    // Validating first gives errors in terms of the given vertices, and the
    // components of the given mesh.
    let given = Mesh::new(positions, triangles)?;
    let component = given.topology().component_of_vertex();
    let n = given.vertex_count();

    // Group vertices by exact position (+0.0 and -0.0 are the same place).
    let key = |p: DVec2| ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
    let mut groups: HashMap<(u64, u64), Vec<u32>> = HashMap::new();
    for (v, &p) in given.positions().iter().enumerate() {
        groups.entry(key(p)).or_default().push(v as u32);
    }

    // Within a group, a vertex merges into the first kept vertex of another
    // component; vertices of the same component stay apart.
    let mut target: Vec<u32> = (0..n as u32).collect();
    let mut merged = 0;
    for members in groups.values().filter(|m| m.len() > 1) {
        let mut kept: Vec<u32> = Vec::new();
        for &v in members {
            match kept.iter().find(|&&u| component[u as usize] != component[v as usize]) {
                Some(&u) => {
                    target[v as usize] = u;
                    merged += 1;
                }
                None => kept.push(v),
            }
        }
    }
    if merged == 0 {
        return Ok(Welded::identity(given));
    }

    // Renumber the kept vertices in their given order.
    let mut new_index = vec![u32::MAX; n];
    let mut positions = Vec::with_capacity(n - merged);
    for v in 0..n {
        if target[v] == v as u32 {
            new_index[v] = positions.len() as u32;
            positions.push(given.positions()[v]);
        }
    }
    let original_to_welded: Vec<u32> = (0..n).map(|v| new_index[target[v] as usize]).collect();
    let triangles = given.triangles().iter().map(|t| t.map(|v| original_to_welded[v as usize])).collect();
    let mesh = Mesh::new(positions, triangles)?;
    Ok(Welded { mesh, original_to_welded, merged })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    /// The bar as triangle soup: three fresh vertices per triangle.
    fn soup(mesh: &Mesh) -> (Vec<DVec2>, Vec<[u32; 3]>) {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for t in mesh.triangles() {
            let base = positions.len() as u32;
            positions.extend(t.iter().map(|&v| mesh.positions()[v as usize]));
            triangles.push([base, base + 1, base + 2]);
        }
        (positions, triangles)
    }

    #[test]
    fn triangle_soup_welds_back_into_one_piece() {
        let bar = shapes::bar(2.0, 1.0, 4, 2).unwrap();
        let (positions, triangles) = soup(&bar);
        let unwelded = Mesh::new(positions.clone(), triangles.clone()).unwrap();
        assert_eq!(unwelded.topology().component_count(), bar.triangle_count());
        let welded = weld(positions, triangles).unwrap();
        assert_eq!(welded.mesh.vertex_count(), bar.vertex_count());
        assert_eq!(welded.mesh.topology().component_count(), 1);
        assert_eq!(welded.merged, 3 * bar.triangle_count() - bar.vertex_count());
        // Expanding gives every copy its vertex's position.
        let expanded = welded.expand(welded.mesh.positions());
        assert_eq!(expanded, unwelded.positions());
    }

    #[test]
    fn a_cut_inside_one_component_stays_open() {
        // A square fan around the centre with a slit along the positive x axis:
        // vertices 1 and 5 coincide but belong to the same component.
        let p = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(-1.0, 0.0),
            DVec2::new(0.0, -1.0),
            DVec2::new(1.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]];
        let welded = weld(p, t).unwrap();
        assert_eq!(welded.merged, 0);
        assert_eq!(welded.mesh.vertex_count(), 6);
    }

    #[test]
    fn handles_map_to_welded_vertices() {
        let bar = shapes::bar(2.0, 1.0, 2, 1).unwrap();
        let (positions, triangles) = soup(&bar);
        let welded = weld(positions, triangles).unwrap();
        for v in 0..welded.original_to_welded.len() as u32 {
            let Handle::Vertex(w) = welded.map_handle(Handle::Vertex(v)) else { unreachable!() };
            assert_eq!(welded.mesh.positions()[w as usize], welded.expand(welded.mesh.positions())[v as usize]);
        }
        assert_eq!(welded.map_handle(Handle::Vertex(1000)), Handle::Vertex(1000));
    }
}
