//! The handle system: everything that depends on the handle set.
//!
//! [`Deformer::set_handles`](super::Deformer::set_handles) turns the user's
//! handles into
//! - one entry per handle point on the solver mesh (a handle on a split
//!   bow-tie vertex pins each of its copies, see `bowtie.rs`);
//! - merged handle points: of several handles on the same rest point of a
//!   component, the last one in the list wins, so no two point terms
//!   coincide (which would make the capacitance matrix singular);
//! - a role per vertex from the distinct pin points of its component:
//!   none, rest pose; one (with at most its own rotation), a rigid motion
//!   that follows the pin; more, the two-step solve. A component whose pins
//!   are all bend pins keeps the last one's point at rest;
//! - the rotation terms of turning pins (`rotation_terms.rs`);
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
use super::rotation_terms::{RingTerm, ring_edges, ring_owners, ring_terms};
use crate::handle::Weights;
use crate::{Error, Handle, Pin, PinKind};

/// Handles whose rest points are closer than this fraction of the mesh's
/// bounding-box diagonal are the same point: the last of them wins.
const SAME_POINT: f64 = 1e-9;

/// What happens to a vertex for the current handle set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum VertexRole {
    /// Its component has no handle: it stays at rest.
    Rest,
    /// Its component has one distinct pin point and at most that pin's
    /// rotation: it follows pin number `.0` (in the user's list) rigidly,
    /// turning and scaling with it about its point.
    Follow(u32),
    /// Solved by the two steps.
    Solved,
}

/// A handle's identity for the cache of base solves (`Ring*`: a turning
/// pin's ring term, `Point*`: a position term).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum TermKey {
    Vertex(u32),
    Point(u32, [u64; 3]),
    RingVertex(u32),
    RingPoint(u32, [u64; 3]),
}

impl TermKey {
    fn position(handle: Handle) -> Self {
        match handle {
            Handle::Vertex(v) => Self::Vertex(v),
            Handle::Point { triangle, bary } => Self::Point(triangle, bary.map(f64::to_bits)),
        }
    }

    fn ring(handle: Handle) -> Self {
        match handle {
            Handle::Vertex(v) => Self::RingVertex(v),
            Handle::Point { triangle, bary } => Self::RingPoint(triangle, bary.map(f64::to_bits)),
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

/// A position term of a solved component.
#[derive(Debug, Clone, Copy)]
pub(super) struct SolvedPoint {
    /// The pin (user index) whose target it takes.
    pub(super) source: usize,
    pub(super) term: PointTerm,
    /// True for the point of the last bend pin of a component without
    /// position pins: it holds its rest position.
    pub(super) at_rest: bool,
}

/// A rotation term of a solved component.
#[derive(Debug, Clone)]
pub(super) struct SolvedRing {
    /// The pin (user index) whose rotation and scale it takes.
    pub(super) source: usize,
    pub(super) term: RingTerm,
}

/// A spoke of a turning pin in a solved component: a step-2 term
/// `w |(z_j - z_i) - λ e|²` (see `rotation_terms.rs`).
#[derive(Debug, Clone, Copy)]
pub(super) struct SolvedSpoke {
    /// Index into `rings`.
    pub(super) ring: u32,
    /// `w (z_j - z_i)` as a point term.
    pub(super) term: PointTerm,
    /// The rest edge `e`.
    pub(super) rest_edge: DVec2,
}

/// Everything that depends on the handle set.
#[derive(Debug)]
pub(super) struct HandleSystem {
    pub(super) roles: Vec<VertexRole>,
    /// Rest positions (centred) of the handles, in the user's order.
    pub(super) rest_points: Vec<DVec2>,
    /// The kinds of the pins, in the user's order.
    pub(super) kinds: Vec<PinKind>,
    /// The position terms of solved components after merging.
    pub(super) solved: Vec<SolvedPoint>,
    /// The rotation terms of solved components after merging.
    pub(super) rings: Vec<SolvedRing>,
    /// The spokes of the rings, held in step 2.
    pub(super) spokes: Vec<SolvedSpoke>,
    /// Per unknown, the ring (index into `rings`) that sets its rotation, if any.
    pub(super) ring_owner: Vec<Option<u32>>,
    /// `(edge, ring)`: the edges (stored order) inside a ring, which step 2
    /// turns by that ring's pin.
    pub(super) ring_edges: Vec<(u32, u32)>,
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
            kinds: Vec::new(),
            solved: Vec::new(),
            rings: Vec::new(),
            spokes: Vec::new(),
            ring_owner: Vec::new(),
            ring_edges: Vec::new(),
            method: Method::Nothing,
            copy_outputs: Vec::new(),
        }
    }
}

/// What the pins of one component hold, after merging.
#[derive(Debug, Clone, Copy, Default)]
struct ComponentPins {
    /// Distinct position points, and the last pin holding one.
    positions: u32,
    last_position: u32,
    /// Turning pins, and the last bend pin.
    rotations: u32,
    last_bend: Option<u32>,
}

impl ComponentPins {
    /// The role of the component's vertices; `kinds` by user index.
    fn role(&self, kinds: &[PinKind]) -> VertexRole {
        match (self.positions, self.rotations) {
            (0, 0) => VertexRole::Rest,
            // Only bend pins: the last one holds its rest point.
            (0, 1) | (1, 0) => VertexRole::Follow(self.last_bend.unwrap_or(self.last_position)),
            (1, 1) if kinds[self.last_position as usize] == PinKind::Advanced => VertexRole::Follow(self.last_position),
            _ => VertexRole::Solved,
        }
    }
}

impl Deformer {
    /// The handles on the solver mesh: each user pin, plus one per copy
    /// of a split vertex it sits on. `(user index, pin, weights)`.
    fn solver_handles(&self, pins: &[Pin]) -> Result<Vec<(usize, Pin, Weights)>, Error> {
        let mut expanded = Vec::with_capacity(pins.len());
        for (i, &pin) in pins.iter().enumerate() {
            expanded.push((i, pin, pin.handle.weights(Some(i), &self.solver_mesh)?));
            if let Handle::Vertex(v) = pin.handle {
                let start = self.copies.partition_point(|&(original, _)| original < v);
                for &(_, copy) in self.copies[start..].iter().take_while(|&&(original, _)| original == v) {
                    let h = Handle::Vertex(copy);
                    expanded.push((i, Pin { handle: h, kind: pin.kind }, h.weights(Some(i), &self.solver_mesh)?));
                }
            }
        }
        Ok(expanded)
    }

    /// Builds the handle system of `pins` (already validated against the mesh).
    pub(super) fn build_system(&mut self, pins: &[Pin]) -> Result<HandleSystem, Error> {
        let expanded = self.solver_handles(pins)?;
        let kinds: Vec<PinKind> = pins.iter().map(|p| p.kind).collect();
        let topology = self.solver_mesh.topology();
        let component_of = topology.component_of_vertex();
        let component = |w: &Weights| component_of[w.vertices[0] as usize];
        // Merge handles on the same rest point of the same component; the last one wins.
        let points: Vec<(u32, DVec2)> = expanded.iter().map(|(_, _, w)| (component(w), w.apply(&self.rest))).collect();
        // Each user handle's own entry comes first among those of its source
        // (copies of a split vertex follow it, at the same point).
        let mut rest_points = vec![DVec2::ZERO; pins.len()];
        for (e, (source, _, _)) in expanded.iter().enumerate().rev() {
            rest_points[*source] = points[e].1;
        }
        let winners = merge_coincident(&points, SAME_POINT * self.mesh.diagonal().max(f64::MIN_POSITIVE));

        let mut per_component = vec![ComponentPins::default(); topology.component_count()];
        for &e in &winners {
            let (source, pin, w) = &expanded[e];
            let c = &mut per_component[component(w) as usize];
            if pin.kind.holds_position() {
                c.positions += 1;
                c.last_position = *source as u32;
            }
            if pin.kind.holds_rotation() {
                c.rotations += 1;
            }
            if pin.kind == PinKind::Bend {
                c.last_bend = Some(*source as u32);
            }
        }
        let component_roles: Vec<VertexRole> = per_component.iter().map(|c| c.role(&kinds)).collect();
        let solved_component = |c: u32| component_roles[c as usize] == VertexRole::Solved;
        let roles: Vec<VertexRole> =
            (0..self.solver_mesh.vertex_count()).map(|v| component_roles[component_of[v] as usize]).collect();
        // A split vertex shows the most constrained of its copies.
        let rank = |role: VertexRole| match role {
            VertexRole::Rest => 0,
            VertexRole::Follow(_) => 1,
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
        let point_term = |wt: &Weights| PointTerm {
            vertices: wt.vertices.map(|v| self.solvable_index[v as usize]),
            bary: wt.bary,
            len: wt.len,
            coefficient: w,
        };
        let mut solved: Vec<(SolvedPoint, TermKey)> = Vec::new();
        let mut turning: Vec<(usize, Weights, TermKey)> = Vec::new();
        for &e in &winners {
            let (source, pin, wt) = &expanded[e];
            let c = component(wt);
            if !solved_component(c) {
                continue;
            }
            let pins_of = &per_component[c as usize];
            let at_rest = pins_of.positions == 0 && pins_of.last_bend == Some(*source as u32);
            if pin.kind.holds_position() || at_rest {
                let point = SolvedPoint { source: *source, term: point_term(wt), at_rest };
                solved.push((point, TermKey::position(pin.handle)));
            }
            if pin.kind.holds_rotation() {
                turning.push((*source, *wt, TermKey::ring(pin.handle)));
            }
        }
        let weights: Vec<Weights> = turning.iter().map(|(_, wt, _)| *wt).collect();
        let ring_list = ring_terms(&self.solver_mesh, &self.rest, &self.solvable_index, &weights, w);
        let ring_unknowns: Vec<Vec<u32>> = ring_list.iter().map(|r| r.unknowns.clone()).collect();
        let ring_owner = ring_owners(&ring_unknowns, self.solvable_vertices.len());
        let ring_edges = ring_edges(&self.local_edges, &ring_owner);
        let mut spokes = Vec::new();
        for (r, ring) in ring_list.iter().enumerate() {
            for &[i, j] in &ring.spokes {
                let term = PointTerm { vertices: [i, j, 0], bary: [-1.0, 1.0, 0.0], len: 2, coefficient: w };
                let rest_edge = self.rest_unknowns[j as usize] - self.rest_unknowns[i as usize];
                spokes.push(SolvedSpoke { ring: r as u32, term, rest_edge });
            }
        }
        let rings: Vec<(SolvedRing, TermKey)> = turning
            .iter()
            .zip(ring_list)
            .map(|((source, _, key), ring)| (SolvedRing { source: *source, term: ring.term }, *key))
            .collect();

        let method = if solved.is_empty() {
            Method::Nothing
        } else {
            let low_rank = if solved.len() + rings.len() <= self.options.max_low_rank_handles {
                self.low_rank_method(&solved, &rings, &spokes, &solved_component)
            } else {
                None
            };
            match low_rank {
                Some(method) => method,
                None => self.direct_method(&solved, &rings, &spokes, &solved_component)?,
            }
        };
        let solved = solved.into_iter().map(|(point, _)| point).collect();
        let rings = rings.into_iter().map(|(ring, _)| ring).collect();
        Ok(HandleSystem {
            roles,
            rest_points,
            kinds,
            solved,
            rings,
            spokes,
            ring_owner,
            ring_edges,
            method,
            copy_outputs,
        })
    }

    /// The Woodbury form: handle terms added to, and the anchors of solved
    /// components removed from, the base factorisations. `None` when the
    /// capacitance matrix is singular. Step 1's columns are the position
    /// terms, then the rings, then the removed anchors; step 2's the
    /// position terms, then the spokes, then the removed anchors.
    fn low_rank_method(
        &mut self,
        solved: &[(SolvedPoint, TermKey)],
        rings: &[(SolvedRing, TermKey)],
        spokes: &[SolvedSpoke],
        solved_component: &impl Fn(u32) -> bool,
    ) -> Option<Method> {
        let n = self.solvable_vertices.len();
        let keys: Vec<TermKey> = solved.iter().map(|(_, k)| *k).chain(rings.iter().map(|(_, k)| *k)).collect();
        self.cache.retain(|key, _| keys.contains(key));
        for (point, key) in solved {
            if !self.cache.contains_key(key) {
                let columns = TermColumns::new(&self.base1, &self.base2, &point.term, n, &mut self.work.factor);
                self.cache.insert(*key, columns);
            }
        }
        for (ring, key) in rings {
            if !self.cache.contains_key(key) {
                let columns = TermColumns::ring(&self.base1, &ring.term, n, &mut self.work.factor);
                self.cache.insert(*key, columns);
            }
        }

        let removed: Vec<&Anchor> = self.anchors.iter().filter(|a| solved_component(a.component)).collect();
        let points = solved
            .iter()
            .map(|(point, key)| (&point.term, 1.0, &self.cache[key]))
            .chain(removed.iter().map(|a| (&a.term, -1.0, &a.columns)));

        let m1 = solved.len() + rings.len() + removed.len();
        let m2 = solved.len() + spokes.len() + removed.len();
        let (mut y1, mut u1, mut s1) = (Vec::with_capacity(2 * n * m1), Vec::new(), Vec::new());
        let (mut y2, mut u2, mut s2) = (Vec::with_capacity(n * m2), Vec::new(), Vec::new());
        // Step 1: each point term as its pair (u, J u), with the rings' pairs
        // between the added points and the removed anchors.
        let added = points.clone().take(solved.len());
        let anchors = points.clone().skip(solved.len());
        let ring_columns = rings.iter().map(|(ring, key)| (ring.term.columns(), &self.cache[key].y1));
        for (term, sign, columns) in added {
            y1.extend_from_slice(&columns.y1);
            for axis in 0..2 {
                u1.push(term.entries().map(|(v, value)| (2 * v + axis, value)).collect());
                s1.push(sign);
            }
        }
        for (pair, y) in ring_columns {
            y1.extend_from_slice(y);
            u1.extend(pair);
            s1.extend([1.0, 1.0]);
        }
        for (term, sign, columns) in anchors {
            y1.extend_from_slice(&columns.y1);
            for axis in 0..2 {
                u1.push(term.entries().map(|(v, value)| (2 * v + axis, value)).collect());
                s1.push(sign);
            }
        }
        let spoke_columns: Vec<TermColumns> = spokes
            .iter()
            .map(|spoke| TermColumns::step2_only(&self.base2, &spoke.term, n, &mut self.work.factor))
            .collect();
        let step2_terms = points
            .clone()
            .take(solved.len())
            .chain(spokes.iter().zip(&spoke_columns).map(|(spoke, columns)| (&spoke.term, 1.0, columns)))
            .chain(points.skip(solved.len()));
        for (term, sign, columns) in step2_terms {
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
        solved: &[(SolvedPoint, TermKey)],
        rings: &[(SolvedRing, TermKey)],
        spokes: &[SolvedSpoke],
        solved_component: &impl Fn(u32) -> bool,
    ) -> Result<Method, Error> {
        let n = self.solvable_vertices.len();
        let terms: Vec<PointTerm> = solved
            .iter()
            .map(|(p, _)| p.term)
            .chain(self.anchors.iter().filter(|a| !solved_component(a.component)).map(|a| a.term))
            .collect();
        let ring_terms: Vec<RingTerm> = rings.iter().map(|(r, _)| r.term.clone()).collect();
        let edges = || self.edges();
        // The base factors' orderings (see `factor::factor_like`).
        let step1 = Step1Factor::like(
            &similarity_matrix_complex(n, edges(), &terms, &ring_terms),
            &self.base1,
            &self.options,
            self.threads,
        )?;
        let step2_terms: Vec<PointTerm> = terms.iter().copied().chain(spokes.iter().map(|s| s.term)).collect();
        let step2 =
            Step2Factor::like(&scale_matrix(n, edges(), &step2_terms), &self.base2, &self.options, self.threads)?;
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
