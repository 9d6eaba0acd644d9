//! The two-step deformer: precompute once per mesh, factor once per handle
//! set, then solve every frame with new handle targets.
//!
//! Step 1 (similarity) minimises, over deformed positions `v'`,
//!
//! ```text
//! Σ_k |(v'_j - v'_i) - E_k P_k v'_{N_k}|²  +  w² Σ_h |Σ β_h v' - C_h|²
//! ```
//!
//! where `E_k P_k v'_{N_k}` is the rest edge under the similarity that best
//! fits the edge's neighbourhood (see the `fit` module). This energy is zero
//! for any similarity transform of the rest mesh, so it lets parts rotate and
//! scale. Step 2 (scale adjustment) takes each edge's fitted `(c, s)` from
//! step 1, normalises it to a rotation by `1 / sqrt(c² + s²)`, and minimises
//!
//! ```text
//! Σ_k |(v''_j - v''_i) - T'_k e_k|²  +  w² Σ_h |Σ β_h v'' - C_h|²
//! ```
//!
//! for x and y separately. Both matrices depend only on the mesh and the set
//! of handles, so [`Deformer::set_handles`] factors them and
//! [`Deformer::solve`] only substitutes.
//!
//! The problem is solved in coordinates centred on the mesh's bounding box,
//! so that a mesh far from the origin loses no digits.

use glam::DVec2;
use nalgebra_sparse::{CooMatrix, CscMatrix};

use crate::fit::EdgeFit;
use crate::handle::Weights;
use crate::sparse::{CholeskyFactor, Ordering};
use crate::{Error, Handle, Mesh};

/// The most handles [`Deformer::set_handles`] accepts.
pub const MAX_HANDLES: usize = 100_000;

/// Handles whose rest points are closer than this fraction of the mesh's
/// bounding-box diagonal are the same point: the last of them wins.
const SAME_POINT: f64 = 1e-9;

/// Options of a [`Deformer`].
#[derive(Debug, Clone, PartialEq)]
pub struct DeformOptions {
    /// The weight `w` of the soft handle constraints. Default: 1000, the
    /// reference of Igarashi & Igarashi. Larger values pin handles more
    /// exactly (the error shrinks like `1/w²`) at some cost in conditioning.
    pub handle_weight: f64,
    /// Fill-reducing ordering of the sparse factorisations. Default:
    /// [`Ordering::Amd`]; [`Ordering::Natural`] is only for testing.
    pub ordering: Ordering,
}

impl Default for DeformOptions {
    fn default() -> Self {
        Self { handle_weight: 1000.0, ordering: Ordering::Amd }
    }
}

/// What happens to a vertex for the current handle set.
#[derive(Debug, Clone, Copy, PartialEq)]
enum VertexRole {
    /// Its component has no handle: it stays at rest.
    Rest,
    /// Its component has one distinct handle point: it translates with
    /// handle number `.0` (in the user's list).
    Translate(u32),
    /// Solved: index into the active unknowns.
    Active(u32),
}

/// An effective handle after merging coincident ones.
#[derive(Debug, Clone, Copy)]
struct ActiveHandle {
    /// Its index in the user's handle list (where its target comes from).
    source: usize,
    /// Its weights over active unknown indices.
    weights: Weights,
}

/// Everything that depends on the handle set.
#[derive(Debug)]
struct HandleSystem {
    roles: Vec<VertexRole>,
    /// Rest-relative positions of the vertex handle points, per user handle.
    rest_points: Vec<DVec2>,
    active_vertices: Vec<u32>,
    /// Edges inside solved components, with their neighbours' active indices.
    active_edges: Vec<(u32, [u32; 4])>,
    active_handles: Vec<ActiveHandle>,
    similarity: Option<CholeskyFactor>,
    scale: Option<CholeskyFactor>,
}

/// Reusable per-frame buffers, so that a frame allocates nothing.
#[derive(Debug, Default)]
struct Workspace {
    rhs1: Vec<f64>,
    rhs2: Vec<f64>,
    scratch: Vec<f64>,
}

/// An as-rigid-as-possible deformer for one mesh.
///
/// Use it like libigl's `arap_precomputation` / `arap_solve`:
/// [`Deformer::new`] precomputes what depends on the mesh (the edge fits),
/// [`Deformer::set_handles`] factors what depends on the handle set, and
/// [`Deformer::solve`] (or [`Deformer::solve_into`]) runs per frame with the
/// handles' target positions.
///
/// Defined behaviour for any handle set, per connected component:
/// no handle — the component keeps its rest pose; one distinct handle point —
/// it translates rigidly with it; two or more — the two-step solve.
/// Handles on the same point (the same vertex, or barycentric points within
/// `1e-9` of the mesh diagonal) are merged: the last one in the list wins.
#[derive(Debug)]
pub struct Deformer {
    mesh: Mesh,
    options: DeformOptions,
    /// Centre of the bounding box; everything inside is relative to it.
    origin: DVec2,
    rest: Vec<DVec2>,
    fits: Vec<EdgeFit>,
    handles: Vec<Handle>,
    system: HandleSystem,
    work: Workspace,
}

impl Deformer {
    /// Precomputes the per-edge similarity fits of `mesh`. No handles are set:
    /// until [`Deformer::set_handles`], solving returns the rest pose.
    ///
    /// # Errors
    /// None today for a valid [`Mesh`]; the `Result` leaves room for option checks.
    pub fn new(mesh: Mesh, options: DeformOptions) -> Result<Self, Error> {
        if !(options.handle_weight.is_finite() && options.handle_weight > 0.0) {
            return Err(Error::Parse {
                format: "deform options",
                line: None,
                message: format!("handle_weight must be positive and finite, not {}", options.handle_weight),
            });
        }
        let (min, max) = mesh.bounds();
        let origin = (min + max) * 0.5;
        let rest: Vec<DVec2> = mesh.positions().iter().map(|p| *p - origin).collect();
        let fits = mesh.topology().edges().iter().map(|edge| EdgeFit::new(edge, &rest)).collect();
        let system = HandleSystem {
            roles: vec![VertexRole::Rest; mesh.vertex_count()],
            rest_points: Vec::new(),
            active_vertices: Vec::new(),
            active_edges: Vec::new(),
            active_handles: Vec::new(),
            similarity: None,
            scale: None,
        };
        Ok(Self { mesh, options, origin, rest, fits, handles: Vec::new(), system, work: Workspace::default() })
    }

    /// The rest mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The options it was built with.
    pub fn options(&self) -> &DeformOptions {
        &self.options
    }

    /// The handles set by the last successful [`Deformer::set_handles`].
    pub fn handles(&self) -> &[Handle] {
        &self.handles
    }

    /// Sets the handles (pins) and factors the two system matrices for them.
    /// Call it when pins are added or removed, not when they move.
    ///
    /// # Errors
    /// [`Error::TooLarge`] for more than [`MAX_HANDLES`] handles;
    /// [`Error::HandleVertexOutOfRange`], [`Error::HandleTriangleOutOfRange`]
    /// or [`Error::BadBarycentric`] for a handle that does not fit the mesh;
    /// [`Error::Factorization`] if a factorisation fails (a bug, reported
    /// instead of panicking). On error the previous handle set stays in force.
    pub fn set_handles(&mut self, handles: &[Handle]) -> Result<(), Error> {
        if handles.len() > MAX_HANDLES {
            return Err(Error::TooLarge { what: "handles", count: handles.len(), limit: MAX_HANDLES });
        }
        let weights: Vec<Weights> =
            handles.iter().enumerate().map(|(i, h)| h.weights(i, &self.mesh)).collect::<Result<_, _>>()?;
        let system = self.build_system(&weights)?;
        self.system = system;
        self.handles = handles.to_vec();
        Ok(())
    }

    fn build_system(&self, weights: &[Weights]) -> Result<HandleSystem, Error> {
        let topology = self.mesh.topology();
        let component_of = topology.component_of_vertex();
        let rest_points: Vec<DVec2> = weights.iter().map(|w| w.apply(&self.rest)).collect();

        // Merge handles on the same rest point; the last one wins.
        let winners = merge_coincident(&rest_points, SAME_POINT * self.mesh.diagonal().max(f64::MIN_POSITIVE));

        // Count the distinct handle points of each component.
        let mut per_component: Vec<(u32, u32)> = vec![(0, 0); topology.component_count()];
        for &h in &winners {
            let c = component_of[weights[h].vertices[0] as usize] as usize;
            per_component[c].0 += 1;
            per_component[c].1 = h as u32;
        }

        let mut roles = vec![VertexRole::Rest; self.mesh.vertex_count()];
        let mut active_vertices = Vec::new();
        for (v, role) in roles.iter_mut().enumerate() {
            let (count, last) = per_component[component_of[v] as usize];
            *role = match count {
                0 => VertexRole::Rest,
                1 => VertexRole::Translate(last),
                _ => {
                    active_vertices.push(v as u32);
                    VertexRole::Active(active_vertices.len() as u32 - 1)
                }
            };
        }
        let active_index = |v: u32| match roles.get(v as usize).copied().unwrap_or(VertexRole::Rest) {
            VertexRole::Active(a) => Some(a),
            _ => None,
        };
        // A component is solved whole, so an edge with one active end is active.
        let active_edges: Vec<(u32, [u32; 4])> = topology
            .edges()
            .iter()
            .enumerate()
            .filter(|(_, e)| active_index(e.ends()[0]).is_some())
            .map(|(k, e)| (k as u32, e.neighbours.map(|v| active_index(v).unwrap_or(0))))
            .collect();
        let mut active_handles = Vec::new();
        for &h in &winners {
            let w = weights[h];
            if active_index(w.vertices[0]).is_none() {
                continue;
            }
            let mut local = w;
            for slot in &mut local.vertices[..w.len] {
                *slot = active_index(*slot).unwrap_or_default();
            }
            active_handles.push(ActiveHandle { source: h, weights: local });
        }

        let (similarity, scale) = if active_vertices.is_empty() {
            (None, None)
        } else {
            let n = active_vertices.len();
            let w2 = self.options.handle_weight * self.options.handle_weight;
            let edges = active_edges.iter().map(|(k, local)| (&self.fits[*k as usize], local));
            let a1 = similarity_matrix(n, edges.clone(), &active_handles, w2);
            let a2 = scale_matrix(n, edges, &active_handles, w2);
            (
                Some(CholeskyFactor::factor(&a1, self.options.ordering)?),
                Some(CholeskyFactor::factor(&a2, self.options.ordering)?),
            )
        };
        Ok(HandleSystem { roles, rest_points, active_vertices, active_edges, active_handles, similarity, scale })
    }

    /// Solves for the deformed vertex positions given one target per handle
    /// (in the order of [`Deformer::set_handles`]).
    ///
    /// # Errors
    /// [`Error::TargetCount`] or [`Error::NonFiniteTarget`].
    pub fn solve(&mut self, targets: &[DVec2]) -> Result<Vec<DVec2>, Error> {
        let mut out = Vec::new();
        self.solve_into(targets, &mut out)?;
        Ok(out)
    }

    /// Like [`Deformer::solve`], writing into `out` (resized to the vertex
    /// count) so that a per-frame call reuses its memory.
    ///
    /// # Errors
    /// As [`Deformer::solve`]; `out` is unspecified on error.
    pub fn solve_into(&mut self, targets: &[DVec2], out: &mut Vec<DVec2>) -> Result<(), Error> {
        self.solve_steps(targets, out, true)
    }

    /// Step 1 alone: the similarity solution, which lets parts scale as well
    /// as rotate. Useful to see what the scale adjustment removes.
    ///
    /// # Errors
    /// As [`Deformer::solve`].
    pub fn solve_similarity_into(&mut self, targets: &[DVec2], out: &mut Vec<DVec2>) -> Result<(), Error> {
        self.solve_steps(targets, out, false)
    }

    fn solve_steps(&mut self, targets: &[DVec2], out: &mut Vec<DVec2>, adjust_scale: bool) -> Result<(), Error> {
        if targets.len() != self.handles.len() {
            return Err(Error::TargetCount { expected: self.handles.len(), got: targets.len() });
        }
        if let Some(handle) = targets.iter().position(|t| !t.is_finite()) {
            return Err(Error::NonFiniteTarget { handle });
        }
        let system = &self.system;
        let work = &mut self.work;
        let origin = self.origin;
        let w2 = self.options.handle_weight * self.options.handle_weight;

        out.clear();
        out.resize(self.rest.len(), DVec2::ZERO);
        for (v, role) in system.roles.iter().enumerate() {
            out[v] = match *role {
                VertexRole::Rest | VertexRole::Active(_) => self.mesh.positions()[v],
                VertexRole::Translate(h) => {
                    let shift = (targets[h as usize] - origin) - system.rest_points[h as usize];
                    self.mesh.positions()[v] + shift
                }
            };
        }
        let (Some(similarity), Some(scale)) = (&system.similarity, &system.scale) else {
            return Ok(());
        };
        let n = system.active_vertices.len();

        // Step 1: only the handle rows have a right-hand side.
        work.rhs1.clear();
        work.rhs1.resize(2 * n, 0.0);
        for handle in &system.active_handles {
            let target = targets[handle.source] - origin;
            for (a, beta) in handle.weights.iter() {
                work.rhs1[2 * a as usize] += w2 * beta * target.x;
                work.rhs1[2 * a as usize + 1] += w2 * beta * target.y;
            }
        }
        similarity.solve_in_place(&mut work.rhs1, 1, &mut work.scratch);
        let step1 = &work.rhs1;

        if !adjust_scale {
            for (a, &v) in system.active_vertices.iter().enumerate() {
                out[v as usize] = DVec2::new(step1[2 * a], step1[2 * a + 1]) + origin;
            }
            return Ok(());
        }

        // Step 2: rotate each rest edge by its normalised step-1 fit.
        work.rhs2.clear();
        work.rhs2.resize(2 * n, 0.0);
        let (rhs_x, rhs_y) = work.rhs2.split_at_mut(n);
        for (k, local) in &system.active_edges {
            let fit = &self.fits[*k as usize];
            let (c, s) = fit.similarity(|n| {
                let a = local[n] as usize;
                DVec2::new(step1[2 * a], step1[2 * a + 1])
            });
            let norm = (c * c + s * s).sqrt();
            // A collapsed neighbourhood has no rotation; keep the rest edge.
            let (c, s) = if norm > 0.0 { (c / norm, s / norm) } else { (1.0, 0.0) };
            let e = fit.rest_edge;
            let rotated = DVec2::new(c * e.x + s * e.y, -s * e.x + c * e.y);
            let (i, j) = (local[0] as usize, local[1] as usize);
            rhs_x[j] += rotated.x;
            rhs_y[j] += rotated.y;
            rhs_x[i] -= rotated.x;
            rhs_y[i] -= rotated.y;
        }
        for handle in &system.active_handles {
            let target = targets[handle.source] - origin;
            for (a, beta) in handle.weights.iter() {
                rhs_x[a as usize] += w2 * beta * target.x;
                rhs_y[a as usize] += w2 * beta * target.y;
            }
        }
        scale.solve_in_place(&mut work.rhs2, 2, &mut work.scratch);
        for (a, &v) in system.active_vertices.iter().enumerate() {
            out[v as usize] = DVec2::new(work.rhs2[a], work.rhs2[n + a]) + origin;
        }
        Ok(())
    }
}

/// The step-1 matrix `Σ_k h_kᵀ h_k + w² Σ_h (β βᵀ ⊗ I₂)` over interleaved
/// unknowns `(x_0, y_0, x_1, y_1, ...)`, lower triangle only, with
/// `h_k = D_k - E_k P_k` (`D_k` picks `v'_j - v'_i`).
fn similarity_matrix<'a>(
    n: usize,
    edges: impl Iterator<Item = (&'a EdgeFit, &'a [u32; 4])>,
    handles: &[ActiveHandle],
    w2: f64,
) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(2 * n, 2 * n);
    for (fit, local) in edges {
        let mut h = fit.edge_map();
        for row in &mut h {
            for value in row.iter_mut() {
                *value = -*value;
            }
        }
        // D_k: row 0 is x_j - x_i (columns 2 and 0), row 1 is y_j - y_i (3 and 1).
        h[0][2] += 1.0;
        h[0][0] -= 1.0;
        h[1][3] += 1.0;
        h[1][1] -= 1.0;
        let width = 2 * fit.len;
        let dof = |col: usize| 2 * local[col / 2] as usize + col % 2;
        for a in 0..width {
            for b in 0..width {
                let (ra, cb) = (dof(a), dof(b));
                if ra >= cb {
                    let value = h[0][a] * h[0][b] + h[1][a] * h[1][b];
                    if value != 0.0 {
                        coo.push(ra, cb, value);
                    }
                }
            }
        }
    }
    for handle in handles {
        for (a, ba) in handle.weights.iter() {
            for (b, bb) in handle.weights.iter() {
                if a >= b {
                    for axis in 0..2 {
                        coo.push(2 * a as usize + axis, 2 * b as usize + axis, w2 * ba * bb);
                    }
                }
            }
        }
    }
    CscMatrix::from(&coo)
}

/// The step-2 matrix: the edge graph Laplacian plus `w² Σ_h β βᵀ`, lower triangle.
fn scale_matrix<'a>(
    n: usize,
    edges: impl Iterator<Item = (&'a EdgeFit, &'a [u32; 4])>,
    handles: &[ActiveHandle],
    w2: f64,
) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(n, n);
    for (_, local) in edges {
        let (i, j) = (local[0] as usize, local[1] as usize);
        coo.push(i, i, 1.0);
        coo.push(j, j, 1.0);
        coo.push(i.max(j), i.min(j), -1.0);
    }
    for handle in handles {
        for (a, ba) in handle.weights.iter() {
            for (b, bb) in handle.weights.iter() {
                if a >= b {
                    coo.push(a as usize, b as usize, w2 * ba * bb);
                }
            }
        }
    }
    CscMatrix::from(&coo)
}

/// Indices of the handles that survive merging: of each group of points
/// closer than `tolerance`, the last. Returned in increasing order.
fn merge_coincident(points: &[DVec2], tolerance: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_unstable_by(|&a, &b| points[a].x.total_cmp(&points[b].x));
    let mut superseded = vec![false; points.len()];
    for (rank, &a) in order.iter().enumerate() {
        for &b in &order[rank + 1..] {
            if points[b].x - points[a].x > tolerance {
                break;
            }
            if points[a].distance(points[b]) <= tolerance {
                superseded[a.min(b)] = true;
            }
        }
    }
    (0..points.len()).filter(|&h| !superseded[h]).collect()
}
