//! The handle system: everything that depends on the handle set.
//!
//! [`Deformer::set_handles`](super::Deformer::set_handles) turns the user's
//! handles into
//! - one entry per handle point on the solver mesh (a handle on a split
//!   bow-tie vertex pins each of its copies, see `bowtie.rs`);
//! - merged handle points: of several handles on the same rest point of a
//!   component, the last one in the list wins, so no two point terms
//!   coincide (which would make the capacitance matrix singular);
//! - a role per vertex from the distinct handle points of its component:
//!   none, rest pose; one, a rigid translation; two or more, the two-step
//!   solve;
//! - the method of the solved components: low-rank updates of the base
//!   factorisations (up to [`DeformOptions::max_low_rank_handles`] handle
//!   points), or factorisations of the handle set's own matrices.
//!
//! [`DeformOptions::max_low_rank_handles`]: super::DeformOptions::max_low_rank_handles

use glam::DVec2;

use super::Deformer;
use super::anchors::Anchor;
use super::assembly::{PointTerm, scale_matrix, similarity_matrix_complex};
use super::factor::{Step1Factor, Step2Factor, TermColumns};
use super::low_rank::LowRank;
use crate::handle::Weights;
use crate::{Error, Handle};

/// Handles whose rest points are closer than this fraction of the mesh's
/// bounding-box diagonal are the same point: the last of them wins.
const SAME_POINT: f64 = 1e-9;

/// What happens to a vertex for the current handle set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum VertexRole {
    /// Its component has no handle: it stays at rest.
    Rest,
    /// Its component has one distinct handle point: it translates with
    /// handle number `.0` (in the user's list).
    Translate(u32),
    /// Solved by the two steps.
    Solved,
}

/// A handle's identity for the cache of base solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum TermKey {
    Vertex(u32),
    Point(u32, [u64; 3]),
}

impl From<Handle> for TermKey {
    fn from(handle: Handle) -> Self {
        match handle {
            Handle::Vertex(v) => Self::Vertex(v),
            Handle::Point { triangle, bary } => Self::Point(triangle, bary.map(f64::to_bits)),
        }
    }
}

/// How the current handle set is solved.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // one per deformer: boxing would only add indirection
pub(super) enum Method {
    /// No component has two handles: nothing to solve.
    Nothing,
    /// Low-rank corrections of the base factorisations.
    LowRank { step1: LowRank, step2: LowRank },
    /// Factorisations of the handle set's own matrices.
    Direct { step1: Step1Factor, step2: Step2Factor },
}

/// Everything that depends on the handle set.
#[derive(Debug)]
pub(super) struct HandleSystem {
    pub(super) roles: Vec<VertexRole>,
    /// Rest positions (centred) of the handles, in the user's order.
    pub(super) rest_points: Vec<DVec2>,
    /// The handles of solved components after merging: (user index, term with `w`).
    pub(super) solved: Vec<(usize, PointTerm)>,
    pub(super) method: Method,
    /// Split vertices whose output comes from a copy: `(vertex, copy)`.
    pub(super) copy_outputs: Vec<(u32, u32)>,
}

impl HandleSystem {
    /// No handles: every vertex at rest.
    pub(super) fn empty(vertex_count: usize) -> Self {
        Self {
            roles: vec![VertexRole::Rest; vertex_count],
            rest_points: Vec::new(),
            solved: Vec::new(),
            method: Method::Nothing,
            copy_outputs: Vec::new(),
        }
    }
}

impl Deformer {
    /// The handles on the solver mesh: each user handle, plus one per copy
    /// of a split vertex it sits on. `(user index, handle, weights)`.
    fn solver_handles(&self, handles: &[Handle]) -> Result<Vec<(usize, Handle, Weights)>, Error> {
        let mut expanded = Vec::with_capacity(handles.len());
        for (i, &handle) in handles.iter().enumerate() {
            expanded.push((i, handle, handle.weights(Some(i), &self.solver_mesh)?));
            if let Handle::Vertex(v) = handle {
                let start = self.copies.partition_point(|&(original, _)| original < v);
                for &(_, copy) in self.copies[start..].iter().take_while(|&&(original, _)| original == v) {
                    let h = Handle::Vertex(copy);
                    expanded.push((i, h, h.weights(Some(i), &self.solver_mesh)?));
                }
            }
        }
        Ok(expanded)
    }

    /// Builds the handle system of `handles` (already validated against the mesh).
    pub(super) fn build_system(&mut self, handles: &[Handle]) -> Result<HandleSystem, Error> {
        let expanded = self.solver_handles(handles)?;
        let topology = self.solver_mesh.topology();
        let component_of = topology.component_of_vertex();
        let component = |w: &Weights| component_of[w.vertices[0] as usize];
        // Merge handles on the same rest point of the same component; the last one wins.
        let points: Vec<(u32, DVec2)> = expanded.iter().map(|(_, _, w)| (component(w), w.apply(&self.rest))).collect();
        // Each user handle's own entry comes first among those of its source
        // (copies of a split vertex follow it, at the same point).
        let mut rest_points = vec![DVec2::ZERO; handles.len()];
        for (e, (source, _, _)) in expanded.iter().enumerate().rev() {
            rest_points[*source] = points[e].1;
        }
        let winners = merge_coincident(&points, SAME_POINT * self.mesh.diagonal().max(f64::MIN_POSITIVE));

        // Count the distinct handle points of each component.
        let mut per_component: Vec<(u32, u32)> = vec![(0, 0); topology.component_count()];
        for &e in &winners {
            let (source, _, w) = &expanded[e];
            let c = component(w) as usize;
            per_component[c].0 += 1;
            per_component[c].1 = *source as u32;
        }
        let solved_component = |c: u32| per_component[c as usize].0 >= 2;
        let roles: Vec<VertexRole> = (0..self.solver_mesh.vertex_count())
            .map(|v| {
                let (count, last) = per_component[component_of[v] as usize];
                match count {
                    0 => VertexRole::Rest,
                    1 => VertexRole::Translate(last),
                    _ => VertexRole::Solved,
                }
            })
            .collect();
        // A split vertex shows the most constrained of its copies.
        let rank = |role: VertexRole| match role {
            VertexRole::Rest => 0,
            VertexRole::Translate(_) => 1,
            VertexRole::Solved => 2,
        };
        let mut copy_outputs: Vec<(u32, u32)> = Vec::new();
        for &(original, copy) in &self.copies {
            let current = copy_outputs.iter().rev().find(|(o, _)| *o == original).map_or(original, |&(_, c)| c);
            if rank(roles[copy as usize]) > rank(roles[current as usize]) {
                copy_outputs.push((original, copy));
            }
        }

        let w = self.options.handle_weight;
        let solved: Vec<(usize, Handle, PointTerm)> = winners
            .iter()
            .map(|&e| &expanded[e])
            .filter(|(_, _, wt)| solved_component(component(wt)))
            .map(|&(source, handle, wt)| {
                let term = PointTerm {
                    vertices: wt.vertices.map(|v| self.solvable_index[v as usize]),
                    bary: wt.bary,
                    len: wt.len,
                    coefficient: w,
                };
                (source, handle, term)
            })
            .collect();

        let method = if solved.is_empty() {
            Method::Nothing
        } else {
            let low_rank = if solved.len() <= self.options.max_low_rank_handles {
                self.low_rank_method(&solved, &solved_component)
            } else {
                None
            };
            match low_rank {
                Some(method) => method,
                None => self.direct_method(&solved, &solved_component)?,
            }
        };
        let solved = solved.into_iter().map(|(source, _, term)| (source, term)).collect();
        Ok(HandleSystem { roles, rest_points, solved, method, copy_outputs })
    }

    /// The Woodbury form: handle terms added to, and the anchors of solved
    /// components removed from, the base factorisations. `None` when the
    /// capacitance matrix is singular.
    fn low_rank_method(
        &mut self,
        solved: &[(usize, Handle, PointTerm)],
        solved_component: &impl Fn(u32) -> bool,
    ) -> Option<Method> {
        let n = self.solvable_vertices.len();
        let keys: Vec<TermKey> = solved.iter().map(|(_, h, _)| TermKey::from(*h)).collect();
        self.cache.retain(|key, _| keys.contains(key));
        for ((_, _, term), key) in solved.iter().zip(&keys) {
            if !self.cache.contains_key(key) {
                let columns = TermColumns::new(&self.base1, &self.base2, term, n, &mut self.work.factor);
                self.cache.insert(*key, columns);
            }
        }

        let removed: Vec<&Anchor> = self.anchors.iter().filter(|a| solved_component(a.component)).collect();
        let terms = solved
            .iter()
            .zip(&keys)
            .map(|((_, _, term), key)| (term, 1.0, &self.cache[key]))
            .chain(removed.iter().map(|a| (&a.term, -1.0, &a.columns)));

        let m = solved.len() + removed.len();
        let (mut y1, mut u1, mut s1) = (Vec::with_capacity(2 * n * m), Vec::new(), Vec::new());
        let (mut y2, mut u2, mut s2) = (Vec::with_capacity(n * m), Vec::new(), Vec::new());
        for (term, sign, columns) in terms {
            y1.extend_from_slice(&columns.y1);
            for axis in 0..2 {
                u1.push(term.entries().map(|(v, value)| (2 * v + axis, value)).collect());
                s1.push(sign);
            }
            y2.extend_from_slice(&columns.y2);
            u2.push(term.entries().collect());
            s2.push(sign);
        }
        let step1 = LowRank::new_paired(y1, 2 * n, u1, s1)?;
        let step2 = LowRank::new(y2, n, u2, s2)?;
        Some(Method::LowRank { step1, step2 })
    }

    /// Factors the handle set's own matrices: the edge energy, the handles,
    /// and the anchors of components that are not solved (which keeps the
    /// matrices definite; those components' results are not used).
    fn direct_method(
        &self,
        solved: &[(usize, Handle, PointTerm)],
        solved_component: &impl Fn(u32) -> bool,
    ) -> Result<Method, Error> {
        let n = self.solvable_vertices.len();
        let terms: Vec<PointTerm> = solved
            .iter()
            .map(|(_, _, t)| *t)
            .chain(self.anchors.iter().filter(|a| !solved_component(a.component)).map(|a| a.term))
            .collect();
        let edges = || self.fits.iter().zip(self.local_edges.iter());
        let coords = self.rest_coordinates();
        let step1 =
            Step1Factor::new(&similarity_matrix_complex(n, edges(), &terms), &self.options, &coords, self.threads)?;
        let step2 = Step2Factor::new(&scale_matrix(n, edges(), &terms), &self.options, &coords, self.threads)?;
        Ok(Method::Direct { step1, step2 })
    }
}

/// Indices of the handles that survive merging: of each group of points of
/// the same component closer than `tolerance`, the last. In increasing order.
fn merge_coincident(points: &[(u32, DVec2)], tolerance: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_unstable_by(|&a, &b| points[a].1.x.total_cmp(&points[b].1.x));
    let mut superseded = vec![false; points.len()];
    for (rank, &a) in order.iter().enumerate() {
        for &b in &order[rank + 1..] {
            let ((ca, pa), (cb, pb)) = (points[a], points[b]);
            if pb.x - pa.x > tolerance {
                break;
            }
            if ca == cb && pa.distance(pb) <= tolerance {
                superseded[a.min(b)] = true;
            }
        }
    }
    (0..points.len()).filter(|&h| !superseded[h]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_of_coincident_points_in_one_component_wins() {
        let p = |c: u32, x: f64, y: f64| (c, DVec2::new(x, y));
        let points = [p(0, 0.0, 0.0), p(0, 1.0, 0.0), p(0, 0.0, 1e-12), p(1, 0.0, 0.0), p(0, 1.0, 0.0)];
        // 0 and 2 coincide (2 wins), 1 and 4 too (4 wins); 3 is in another component.
        assert_eq!(merge_coincident(&points, 1e-9), vec![2, 3, 4]);
        assert_eq!(merge_coincident(&points, 0.0), vec![0, 2, 3, 4]);
        assert!(merge_coincident(&[], 1.0).is_empty());
    }
}
