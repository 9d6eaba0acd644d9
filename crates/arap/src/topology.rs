//! Edge topology: each undirected edge with its neighbourhood, and the
//! connected components. Built once by [`Mesh::new`](crate::Mesh::new).

use crate::Error;

/// Marks the missing fourth neighbour of a boundary edge.
pub(crate) const NO_VERTEX: u32 = u32::MAX;

/// An undirected edge `k = (i, j)` with its neighbourhood
/// `N_k = [i, j, l, r]`: the two ends and the vertex opposite the edge in each
/// triangle that shares it (a boundary edge has no `r`).
///
/// Orientation: `i < j`, and the rest edge vector is `e_k = v_j - v_i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    /// `[i, j, l, r]`, `r` being [`NO_VERTEX`] on the boundary.
    pub(crate) neighbours: [u32; 4],
}

impl Edge {
    /// The two ends `[i, j]`.
    pub fn ends(&self) -> [u32; 2] {
        [self.neighbours[0], self.neighbours[1]]
    }

    /// The neighbourhood without the missing vertex of a boundary edge
    /// (3 or 4 vertices, ends first).
    pub fn neighbourhood(&self) -> &[u32] {
        if self.is_boundary() { &self.neighbours[..3] } else { &self.neighbours }
    }

    /// True when only one triangle has this edge.
    pub fn is_boundary(&self) -> bool {
        self.neighbours[3] == NO_VERTEX
    }
}

/// The edges of a mesh and its connected components ([`Mesh::topology`](crate::Mesh::topology)).
#[derive(Debug, Clone)]
pub struct Topology {
    edges: Vec<Edge>,
    component_of_vertex: Vec<u32>,
    component_count: usize,
}

impl Topology {
    /// Builds the edge list (sorted by `(i, j)`) and the components.
    ///
    /// # Errors
    /// [`Error::NonManifoldEdge`] when an edge belongs to more than two triangles.
    pub(crate) fn new(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<Self, Error> {
        // Every triangle contributes its three edges, keyed by their sorted
        // ends, with the opposite corner; sorting groups each edge's triangles.
        let mut half_edges: Vec<(u32, u32, u32)> = Vec::with_capacity(triangles.len() * 3);
        for &[a, b, c] in triangles {
            for (p, q, opposite) in [(a, b, c), (b, c, a), (c, a, b)] {
                half_edges.push((p.min(q), p.max(q), opposite));
            }
        }
        half_edges.sort_unstable();

        let mut edges = Vec::with_capacity(half_edges.len() / 2 + 1);
        let mut start = 0;
        while start < half_edges.len() {
            let (i, j, l) = half_edges[start];
            let mut end = start + 1;
            while end < half_edges.len() && half_edges[end].0 == i && half_edges[end].1 == j {
                end += 1;
            }
            let r = match end - start {
                1 => NO_VERTEX,
                2 => half_edges[start + 1].2,
                count => return Err(Error::NonManifoldEdge { vertices: [i, j], triangles: count }),
            };
            edges.push(Edge { neighbours: [i, j, l, r] });
            start = end;
        }

        let (component_of_vertex, component_count) = components(vertex_count, &edges);
        Ok(Self { edges, component_of_vertex, component_count })
    }

    /// All undirected edges, sorted by their ends.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// The connected component (`0..component_count()`) of each vertex.
    /// A vertex used by no triangle is a component of its own.
    pub fn component_of_vertex(&self) -> &[u32] {
        &self.component_of_vertex
    }

    /// Number of connected components.
    pub fn component_count(&self) -> usize {
        self.component_count
    }
}

/// Labels the connected components of the edge graph with union-find,
/// numbered in order of their smallest vertex.
fn components(vertex_count: usize, edges: &[Edge]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            // Path halving keeps the trees shallow.
            let grandparent = parent[parent[v as usize] as usize];
            parent[v as usize] = grandparent;
            v = grandparent;
        }
        v
    }
    for edge in edges {
        let [i, j] = edge.ends();
        let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
        if ri != rj {
            parent[ri.max(rj) as usize] = ri.min(rj);
        }
    }
    let mut label = vec![u32::MAX; vertex_count];
    let mut count = 0;
    for v in 0..vertex_count as u32 {
        let root = find(&mut parent, v) as usize;
        if label[root] == u32::MAX {
            label[root] = count;
            count += 1;
        }
        label[v as usize] = label[root];
    }
    (label, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_has_five_edges_one_interior() {
        let topo = Topology::new(4, &[[0, 1, 2], [0, 2, 3]]).unwrap();
        assert_eq!(topo.edges().len(), 5);
        let interior: Vec<_> = topo.edges().iter().filter(|e| !e.is_boundary()).collect();
        assert_eq!(interior.len(), 1);
        assert_eq!(interior[0].ends(), [0, 2]);
        let mut opposite = [interior[0].neighbours[2], interior[0].neighbours[3]];
        opposite.sort_unstable();
        assert_eq!(opposite, [1, 3]);
        assert_eq!(topo.component_count(), 1);
    }

    #[test]
    fn components_and_isolated_vertices() {
        let topo = Topology::new(7, &[[0, 1, 2], [3, 4, 5]]).unwrap();
        assert_eq!(topo.component_count(), 3);
        assert_eq!(topo.component_of_vertex(), &[0, 0, 0, 1, 1, 1, 2]);
    }

    #[test]
    fn bow_tie_vertex_joins_components() {
        let topo = Topology::new(5, &[[0, 1, 2], [2, 3, 4]]).unwrap();
        assert_eq!(topo.component_count(), 1);
    }
}
