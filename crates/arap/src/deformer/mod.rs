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
//! of handles. [`Deformer::new`] factors a base version of each once per
//! mesh; [`Deformer::set_handles`] expresses the handle set as a low-rank
//! change of the bases (see `low_rank.rs`), so adding or removing a pin costs a
//! few substitutions, not a factorisation; [`Deformer::solve`] runs step 1 as a
//! dense product and step 2 as one substitution plus the low-rank correction.
//! Beyond [`DeformOptions::max_low_rank_handles`] handles, the matrices for
//! the handle set are factored directly instead.
//!
//! Step 1 is complex-linear (with `z = x + i y`, every residual is a complex
//! multiple of the unknowns, see `fit.rs`), so its matrix is assembled and
//! factored as a complex Hermitian `n x n` matrix
//! ([`CholeskyFactor<Complex<f64>>`]): half the entries and half the work of the real
//! `2n x 2n` form, whose vectors have the same interleaved `(x, y)` layout.
//!
//! The problem is solved in coordinates centred on the mesh's bounding box,
//! so that a mesh far from the origin loses no digits.

use std::collections::HashMap;

use glam::DVec2;
use nalgebra::Complex;
use nalgebra_sparse::CscMatrix;

use crate::fit::{EdgeFit, FrameFit};
use crate::handle::Weights;
use crate::sparse::{CholeskyFactor, FactorKind, Ordering, SymbolicCholesky};
use crate::{Error, Handle, Mesh};

mod assembly;
mod bowtie;
mod edge_parts;
mod low_rank;

use assembly::{PointTerm, scale_matrix, similarity_matrix, similarity_matrix_complex};
use edge_parts::{EdgeParts, split_edges};
use low_rank::LowRank;

/// The most handles [`Deformer::set_handles`] accepts.
pub const MAX_HANDLES: usize = 100_000;

/// Handles whose rest points are closer than this fraction of the mesh's
/// bounding-box diagonal are the same point: the last of them wins.
const SAME_POINT: f64 = 1e-9;

/// Weight of the base factorisation's anchor points (like one edge).
const ANCHOR_WEIGHT: f64 = 1.0;

/// Marks a vertex used by no triangle (it has no unknowns).
const NOT_SOLVABLE: u32 = u32::MAX;

/// Options of a [`Deformer`].
#[derive(Debug, Clone, PartialEq)]
pub struct DeformOptions {
    /// The weight `w` of the soft handle constraints. Default: 1000, the
    /// reference of Igarashi & Igarashi. Larger values pin handles more
    /// exactly (the error shrinks like `1/w²`) at some cost in conditioning.
    pub handle_weight: f64,
    /// Fill-reducing ordering of the sparse factorisations. Default:
    /// [`Ordering::Amd`], which the deformer takes as "the best ordering it
    /// has": minimum degree for step 2, and a geometric nested dissection of
    /// the rest positions ([`nested_dissection`](crate::sparse::nested_dissection))
    /// for step 1, whose wide stencil it suits far better. Any other value is
    /// used as given for both steps; [`Ordering::Natural`] is only for testing.
    pub ordering: Ordering,
    /// Up to this many (distinct) handles, pin changes are low-rank updates
    /// of the per-mesh factorisations: one substitution per new handle, and
    /// per-frame work that grows with the handle count. Above it, each handle
    /// set is factored directly. Default: 48. `0` always factors directly.
    pub max_low_rank_handles: usize,
    /// Threads a frame may use: `0` (the default) for what the platform
    /// offers (1 on `wasm32`) up to 4, or a count up to 8. Only large meshes
    /// are shared out (from some 20 000 vertices: below that, starting
    /// threads costs more than it saves), and a frame starts its threads
    /// four times, so beyond the memory bandwidth of a few cores more only
    /// add start-up time. Results agree with one thread's to rounding.
    pub threads: usize,
}

impl Default for DeformOptions {
    fn default() -> Self {
        Self { handle_weight: 1000.0, ordering: Ordering::Amd, max_low_rank_handles: 48, threads: 0 }
    }
}

/// Most threads "automatic" picks (see [`DeformOptions::threads`]).
const MAX_AUTOMATIC_THREADS: usize = 4;

/// What happens to a vertex for the current handle set.
#[derive(Debug, Clone, Copy, PartialEq)]
enum VertexRole {
    /// Its component has no handle: it stays at rest.
    Rest,
    /// Its component has one distinct handle point: it translates with
    /// handle number `.0` (in the user's list).
    Translate(u32),
    /// Solved by the two steps.
    Solved,
}

/// Base solves for one point term: `B₁⁻¹ u_x` (`B₁⁻¹ u_y` is `J` of it, see
/// `low_rank.rs`) and `B₂⁻¹ u`.
#[derive(Debug, Clone)]
struct TermColumns {
    /// One column of length `2n`.
    y1: Vec<f64>,
    /// One column of length `n`.
    y2: Vec<f64>,
}

/// A handle's identity for the column cache.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum TermKey {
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

/// Two far-apart unit-weight points per component that make the base
/// matrices positive definite.
#[derive(Debug)]
struct Anchor {
    component: u32,
    term: PointTerm,
    columns: TermColumns,
}

/// How the current handle set is solved.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)] // one per deformer: boxing would only add indirection
enum Method {
    /// No component has two handles: nothing to solve.
    Nothing,
    /// Low-rank corrections of the base factorisations.
    LowRank { step1: LowRank, step2: LowRank },
    /// Factorisations of the handle set's own matrices.
    Direct { step1: CholeskyFactor<Complex<f64>>, step2: CholeskyFactor },
}

/// Everything that depends on the handle set.
#[derive(Debug)]
struct HandleSystem {
    roles: Vec<VertexRole>,
    /// Rest positions (centred) of the handles, in the user's order.
    rest_points: Vec<DVec2>,
    /// The handles of solved components after merging: (user index, term with `w`).
    solved: Vec<(usize, PointTerm)>,
    method: Method,
    /// Split vertices whose output comes from a copy: `(vertex, copy)`.
    copy_outputs: Vec<(u32, u32)>,
}

/// Reusable per-frame buffers, so that a frame allocates nothing.
#[derive(Debug, Default)]
struct Workspace {
    g: Vec<f64>,
    step1: Vec<f64>,
    rhs2: Vec<f64>,
    scratch: Vec<f64>,
    complex_scratch: Vec<Complex<f64>>,
}

/// An as-rigid-as-possible deformer for one mesh.
///
/// Use it like libigl's `arap_precomputation` / `arap_solve`:
/// [`Deformer::new`] precomputes what depends on the mesh (the edge fits and
/// the base factorisations), [`Deformer::set_handles`] prepares a handle set
/// (cheap: no factorisation up to [`DeformOptions::max_low_rank_handles`]
/// handles), and [`Deformer::solve`] (or [`Deformer::solve_into`]) runs per
/// frame with the handles' target positions.
///
/// Defined behaviour for any handle set, per connected component:
/// no handle — the component keeps its rest pose; one distinct handle point —
/// it translates rigidly with it; two or more — the two-step solve.
/// Handles on the same point (the same vertex, or barycentric points within
/// `1e-9` of the mesh diagonal) are merged: the last one in the list wins.
#[derive(Debug)]
pub struct Deformer {
    mesh: Mesh,
    /// The mesh solved on: `mesh` with bow-tie vertices split (see
    /// `bowtie.rs`); its first vertices are `mesh`'s.
    solver_mesh: Mesh,
    /// `(vertex of mesh, its copy in solver_mesh)` for split vertices.
    copies: Vec<(u32, u32)>,
    options: DeformOptions,
    /// Centre of the bounding box; everything inside is relative to it.
    origin: DVec2,
    rest: Vec<DVec2>,
    /// Per edge: its fit (for the matrices) and the compact form a frame reads.
    fits: Vec<EdgeFit>,
    frame_fits: Vec<FrameFit>,
    /// Rest positions (centred) by unknown index, for the frame fits.
    rest_unknowns: Vec<DVec2>,
    /// Per vertex: its index among the unknowns, or [`NOT_SOLVABLE`].
    solvable_index: Vec<u32>,
    solvable_vertices: Vec<u32>,
    /// Per edge: its neighbours' unknown indices.
    local_edges: Vec<[u32; 4]>,
    /// Threads a frame uses, and how its edges are shared out to them
    /// (`fits` and `local_edges` are stored in that order).
    threads: usize,
    edge_parts: Option<EdgeParts>,
    anchors: Vec<Anchor>,
    /// Step 1 is complex-linear: its base is factored as a Hermitian matrix.
    base1: CholeskyFactor<Complex<f64>>,
    base2: CholeskyFactor,
    cache: HashMap<TermKey, TermColumns>,
    handles: Vec<Handle>,
    system: HandleSystem,
    work: Workspace,
}

impl Deformer {
    /// Precomputes everything that depends on the mesh only: the per-edge
    /// similarity fits and the factorisations of the two base matrices. This
    /// is the expensive call (about a second per 100k vertices); no handles
    /// are set, so until [`Deformer::set_handles`] solving returns the rest pose.
    ///
    /// # Errors
    /// [`Error::Parse`] for a non-positive or non-finite
    /// [`DeformOptions::handle_weight`]; [`Error::Factorization`] if a
    /// factorisation fails (a bug, reported instead of panicking).
    pub fn new(mesh: Mesh, options: DeformOptions) -> Result<Self, Error> {
        if !(options.handle_weight.is_finite() && options.handle_weight > 0.0) {
            return Err(Error::Parse {
                format: "deform options",
                line: None,
                message: format!("handle_weight must be positive and finite, not {}", options.handle_weight),
            });
        }
        let (solver_mesh, copies) = match bowtie::split_bowties(&mesh)? {
            Some(split) => (split.mesh, split.copies),
            None => (mesh.clone(), Vec::new()),
        };
        let (min, max) = mesh.bounds();
        let origin = (min + max) * 0.5;
        let rest: Vec<DVec2> = solver_mesh.positions().iter().map(|p| *p - origin).collect();
        let topology = solver_mesh.topology();
        let mut fits: Vec<EdgeFit> = topology.edges().iter().map(|edge| EdgeFit::new(edge, &rest)).collect();

        let mut solvable_index = vec![NOT_SOLVABLE; solver_mesh.vertex_count()];
        for &v in solver_mesh.triangles().iter().flatten() {
            solvable_index[v as usize] = 0;
        }
        let mut solvable_vertices = Vec::new();
        for (v, index) in solvable_index.iter_mut().enumerate() {
            if *index == 0 {
                *index = solvable_vertices.len() as u32;
                solvable_vertices.push(v as u32);
            }
        }
        let mut local_edges: Vec<[u32; 4]> = topology
            .edges()
            .iter()
            // A boundary edge's missing fourth neighbour becomes unknown 0,
            // which its frame fit weights by 0 (see `FrameFit`).
            .map(|e| e.neighbours.map(|v| solvable_index.get(v as usize).copied().unwrap_or(0)))
            .collect();

        let n = solvable_vertices.len();
        let threads = if options.threads == 0 {
            crate::threads::available(MAX_AUTOMATIC_THREADS)
        } else {
            options.threads.min(crate::threads::MAX_THREADS)
        };
        let ends: Vec<[u32; 2]> = local_edges.iter().map(|l| [l[0], l[1]]).collect();
        let edge_parts = split_edges(&ends, n, threads).map(|(order, parts)| {
            fits = order.iter().map(|&e| fits[e]).collect();
            local_edges = order.iter().map(|&e| local_edges[e]).collect();
            parts
        });

        let frame_fits: Vec<FrameFit> = fits.iter().map(FrameFit::new).collect();
        let rest_unknowns: Vec<DVec2> = solvable_vertices.iter().map(|&v| rest[v as usize]).collect();

        let anchor_terms = choose_anchors(&solver_mesh, &rest, &solvable_index);
        let terms: Vec<PointTerm> = anchor_terms.iter().map(|(_, t)| *t).collect();
        let edges = || fits.iter().zip(local_edges.iter());
        let coords: Vec<[f64; 2]> = solvable_vertices.iter().map(|&v| rest[v as usize].to_array()).collect();
        let mut base1 = factor_step1(&similarity_matrix_complex(n, edges(), &terms), options.ordering, &coords)?;
        let mut base2 = factor_step2(&scale_matrix(n, edges(), &terms), options.ordering)?;
        base1.set_threads(threads);
        base2.set_threads(threads);
        let mut work = Workspace::default();
        let anchors = anchor_terms
            .into_iter()
            .map(|(component, term)| Anchor {
                component,
                term,
                columns: base_columns(&base1, &base2, &term, n, &mut work),
            })
            .collect();

        let system = HandleSystem {
            roles: vec![VertexRole::Rest; solver_mesh.vertex_count()],
            rest_points: Vec::new(),
            solved: Vec::new(),
            method: Method::Nothing,
            copy_outputs: Vec::new(),
        };
        Ok(Self {
            mesh,
            solver_mesh,
            copies,
            options,
            origin,
            rest,
            fits,
            frame_fits,
            rest_unknowns,
            solvable_index,
            solvable_vertices,
            local_edges,
            threads,
            edge_parts,
            anchors,
            base1,
            base2,
            cache: HashMap::new(),
            handles: Vec::new(),
            system,
            work,
        })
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

    /// The two base matrices (step 1, step 2; lower triangles) that
    /// [`Deformer::new`] factors, for benchmarks and tests.
    #[doc(hidden)]
    pub fn debug_matrices(&self) -> (CscMatrix<f64>, CscMatrix<f64>) {
        let terms: Vec<PointTerm> = self.anchors.iter().map(|a| a.term).collect();
        let n = self.solvable_vertices.len();
        let edges = || self.fits.iter().zip(self.local_edges.iter());
        (similarity_matrix(n, edges(), &terms), scale_matrix(n, edges(), &terms))
    }

    /// How a frame is shared out: the threads of the edge fits, of the
    /// step-1 base solves and of the step-2 base solves (1 = not shared), for tests.
    #[doc(hidden)]
    pub fn debug_threads(&self) -> [usize; 3] {
        [self.edge_parts.as_ref().map_or(1, EdgeParts::parts), self.base1.threads(), self.base2.threads()]
    }

    /// The step-1 base matrix as [`Deformer::new`] factors it: complex
    /// Hermitian, `n x n` (lower triangle), for benchmarks and tests.
    #[doc(hidden)]
    pub fn debug_similarity_complex(&self) -> CscMatrix<Complex<f64>> {
        let terms: Vec<PointTerm> = self.anchors.iter().map(|a| a.term).collect();
        let edges = self.fits.iter().zip(self.local_edges.iter());
        similarity_matrix_complex(self.solvable_vertices.len(), edges, &terms)
    }

    /// True when the current handle set is solved by low-rank updates of the
    /// per-mesh factorisations rather than by its own factorisation.
    pub fn uses_low_rank_updates(&self) -> bool {
        matches!(self.system.method, Method::LowRank { .. })
    }

    /// Sets the handles (pins). Call it when pins are added or removed, not
    /// when they move. Up to [`DeformOptions::max_low_rank_handles`] handles,
    /// each handle not in the previous set costs one substitution with each
    /// base factor; above, the handle set's matrices are factored.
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
        // Validate against the mesh as given, so that errors use its numbering.
        for (i, handle) in handles.iter().enumerate() {
            handle.validate(i, &self.mesh)?;
        }
        let system = self.build_system(handles)?;
        self.system = system;
        self.handles = handles.to_vec();
        Ok(())
    }

    /// The handles on the solver mesh: each user handle, plus one per copy
    /// of a split vertex it sits on. `(user index, handle, weights)`.
    fn solver_handles(&self, handles: &[Handle]) -> Result<Vec<(usize, Handle, Weights)>, Error> {
        let mut expanded = Vec::with_capacity(handles.len());
        for (i, &handle) in handles.iter().enumerate() {
            expanded.push((i, handle, handle.weights(i, &self.solver_mesh)?));
            if let Handle::Vertex(v) = handle {
                let start = self.copies.partition_point(|&(original, _)| original < v);
                for &(_, copy) in self.copies[start..].iter().take_while(|&&(original, _)| original == v) {
                    let h = Handle::Vertex(copy);
                    expanded.push((i, h, h.weights(i, &self.solver_mesh)?));
                }
            }
        }
        Ok(expanded)
    }

    fn build_system(&mut self, handles: &[Handle]) -> Result<HandleSystem, Error> {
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
    /// components removed from, the base factorisations.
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
                let columns = base_columns(&self.base1, &self.base2, term, n, &mut self.work);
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
        let coords: Vec<[f64; 2]> = self.solvable_vertices.iter().map(|&v| self.rest[v as usize].to_array()).collect();
        let mut step1 = factor_step1(&similarity_matrix_complex(n, edges(), &terms), self.options.ordering, &coords)?;
        let mut step2 = factor_step2(&scale_matrix(n, edges(), &terms), self.options.ordering)?;
        step1.set_threads(self.threads);
        step2.set_threads(self.threads);
        Ok(Method::Direct { step1, step2 })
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
        let origin = self.origin;
        let system = &self.system;
        let positions = self.solver_mesh.positions();

        out.clear();
        out.extend(system.roles.iter().zip(positions).map(|(role, &p)| match *role {
            VertexRole::Rest | VertexRole::Solved => p,
            VertexRole::Translate(h) => p + (targets[h as usize] - origin) - system.rest_points[h as usize],
        }));
        if !matches!(system.method, Method::Nothing) {
            self.solve_two_steps(targets, out, adjust_scale);
        }
        // Back to the mesh as given: split vertices show their chosen copy.
        for &(original, copy) in &self.system.copy_outputs {
            out[original as usize] = out[copy as usize];
        }
        out.truncate(self.mesh.vertex_count());
        Ok(())
    }

    /// Overwrites the solved vertices of `out` (solver-mesh numbering).
    fn solve_two_steps(&mut self, targets: &[DVec2], out: &mut [DVec2], adjust_scale: bool) {
        let origin = self.origin;
        let system = &mut self.system;
        let work = &mut self.work;
        let n = self.solvable_vertices.len();
        let w = self.options.handle_weight;

        // Step 1: the right-hand side is w² Σ β C, i.e. U g with g = w C.
        // (Each branch sets every entry: no zeroing here.)
        work.step1.resize(2 * n, 0.0);
        match &mut system.method {
            Method::Nothing => {}
            Method::LowRank { step1, .. } => {
                work.g.clear();
                work.g.resize(step1.columns(), 0.0);
                for (j, (h, _)) in system.solved.iter().enumerate() {
                    let target = targets[*h] - origin;
                    work.g[2 * j] = w * target.x;
                    work.g[2 * j + 1] = w * target.y;
                }
                step1.solve_columns(&work.g, &mut work.step1, self.threads);
            }
            Method::Direct { step1, .. } => {
                work.step1.fill(0.0);
                for (h, term) in &system.solved {
                    let target = targets[*h] - origin;
                    for (a, u) in term.entries() {
                        work.step1[2 * a] += w * u * target.x;
                        work.step1[2 * a + 1] += w * u * target.y;
                    }
                }
                step1.solve_in_place(as_complex(&mut work.step1), 1, &mut work.complex_scratch);
            }
        }
        let step1_result = &work.step1;

        if !adjust_scale {
            for (a, &v) in self.solvable_vertices.iter().enumerate() {
                if system.roles[v as usize] == VertexRole::Solved {
                    out[v as usize] = DVec2::new(step1_result[2 * a], step1_result[2 * a + 1]) + origin;
                }
            }
            return;
        }

        // Step 2: rotate each rest edge by its normalised step-1 fit.
        work.rhs2.clear();
        work.rhs2.resize(2 * n, 0.0);
        let (rhs_x, rhs_y) = work.rhs2.split_at_mut(n);
        let (fits, local, rest) = (&self.frame_fits, &self.local_edges, &self.rest_unknowns);
        match &self.edge_parts {
            None => add_rotated_edges(fits, local, rest, step1_result, rhs_x, rhs_y, 0),
            Some(parts) => {
                // Each part's rows are its own: cut both halves at the bounds.
                let mut chunks = Vec::with_capacity(parts.parts());
                let (mut rest_x, mut rest_y) = (&mut *rhs_x, &mut *rhs_y);
                for p in 0..parts.parts() {
                    let len = parts.bounds[p + 1] - parts.bounds[p];
                    let (x, tail_x) = rest_x.split_at_mut(len);
                    let (y, tail_y) = rest_y.split_at_mut(len);
                    (rest_x, rest_y) = (tail_x, tail_y);
                    chunks.push((x, y));
                }
                crate::threads::run_parts(chunks, |p, (x, y)| {
                    let edges = parts.part(p);
                    let first = parts.bounds[p];
                    add_rotated_edges(&fits[edges.clone()], &local[edges], rest, step1_result, x, y, first);
                });
                let crossing = parts.crossing(fits.len());
                add_rotated_edges(&fits[crossing.clone()], &local[crossing], rest, step1_result, rhs_x, rhs_y, 0);
            }
        }
        match &mut system.method {
            Method::Nothing => {}
            Method::LowRank { step2, .. } => {
                // The handle terms enter as U g, g = w C (x and y columns).
                let m = step2.columns();
                work.g.clear();
                work.g.resize(2 * m, 0.0);
                for (j, (h, _)) in system.solved.iter().enumerate() {
                    let target = targets[*h] - origin;
                    work.g[j] = w * target.x;
                    work.g[m + j] = w * target.y;
                }
                self.base2.solve_in_place(&mut work.rhs2, 2, &mut work.scratch);
                step2.solve_two(&mut work.rhs2, &work.g, self.threads);
            }
            Method::Direct { step2, .. } => {
                for (h, term) in &system.solved {
                    let target = targets[*h] - origin;
                    for (a, u) in term.entries() {
                        rhs_x[a] += w * u * target.x;
                        rhs_y[a] += w * u * target.y;
                    }
                }
                step2.solve_in_place(&mut work.rhs2, 2, &mut work.scratch);
            }
        }
        for (a, &v) in self.solvable_vertices.iter().enumerate() {
            if system.roles[v as usize] == VertexRole::Solved {
                out[v as usize] = DVec2::new(work.rhs2[a], work.rhs2[n + a]) + origin;
            }
        }
    }
}

/// Step 2's edge terms: rotates each rest edge by its normalised step-1
/// fit and adds it to the right-hand side at its end `j`, subtracting it at
/// its start `i`. `rest` holds the rest positions by unknown; `rhs_x` and
/// `rhs_y` hold the rows from `first` on (every edge's ends must lie among them).
fn add_rotated_edges(
    fits: &[FrameFit],
    local: &[[u32; 4]],
    rest: &[DVec2],
    step1: &[f64],
    rhs_x: &mut [f64],
    rhs_y: &mut [f64],
    first: usize,
) {
    for (fit, local) in fits.iter().zip(local) {
        let (c, s, e) = fit.similarity(
            |k| rest[local[k] as usize],
            |k| {
                let a = local[k] as usize;
                DVec2::new(step1[2 * a], step1[2 * a + 1])
            },
        );
        let norm = (c * c + s * s).sqrt();
        // A collapsed neighbourhood has no rotation; keep the rest edge.
        let (c, s) = if norm > 0.0 {
            let inverse = 1.0 / norm;
            (c * inverse, s * inverse)
        } else {
            (1.0, 0.0)
        };
        let rotated = DVec2::new(c * e.x + s * e.y, -s * e.x + c * e.y);
        let (i, j) = (local[0] as usize - first, local[1] as usize - first);
        rhs_x[j] += rotated.x;
        rhs_y[j] += rotated.y;
        rhs_x[i] -= rotated.x;
        rhs_y[i] -= rotated.y;
    }
}

/// Factors a step-1 matrix (complex Hermitian).
/// Its stencil is wide (every edge couples its four neighbourhood
/// vertices), where a geometric nested dissection of the vertices gives far
/// less fill than minimum degree (0.69 of AMD's at 100k vertices, see
/// `benches/solver.rs`). Other orderings are used as asked.
fn factor_step1(
    a: &CscMatrix<Complex<f64>>,
    ordering: Ordering,
    coords: &[[f64; 2]],
) -> Result<CholeskyFactor<Complex<f64>>, Error> {
    let permutation = match ordering {
        Ordering::Amd => crate::sparse::nested_dissection(a, coords, 1),
        other => other.permutation(a),
    };
    let symbolic = SymbolicCholesky::with_permutation(a, &permutation)?;
    Ok(CholeskyFactor::with_kind(symbolic, a, FactorKind::Supernodal)?)
}

/// Factors a step-2 matrix (the mesh Laplacian plus point terms) with the
/// ordering asked for. For [`Ordering::Amd`] that stays minimum degree:
/// nested dissection gives a little less fill on it (0.986 of AMD's at 100k
/// vertices), but took longer to compute (about 0.5 s more in `Deformer::new`
/// at 100k) and its two-thread drag frames were slower in `benches/solver.rs`
/// (medians 18.0 against 14.3 ms, three runs each).
fn factor_step2(a: &CscMatrix<f64>, ordering: Ordering) -> Result<CholeskyFactor, Error> {
    Ok(CholeskyFactor::factor(a, ordering)?)
}

/// Step 1's interleaved `(x, y)` reals as the complex unknowns `x + i y`
/// of its factor, in place (`Complex<f64>` is two `f64`s, `repr(C)`).
fn as_complex(interleaved: &mut [f64]) -> &mut [Complex<f64>] {
    bytemuck::cast_slice_mut(interleaved)
}

/// One base solve per step for a point term.
fn base_columns(
    base1: &CholeskyFactor<Complex<f64>>,
    base2: &CholeskyFactor,
    term: &PointTerm,
    n: usize,
    work: &mut Workspace,
) -> TermColumns {
    let mut y1 = vec![0.0; 2 * n];
    let mut y2 = vec![0.0; n];
    let mut rows = Vec::with_capacity(3);
    for (v, u) in term.entries() {
        // Real parts: u_x, interleaved as the complex unknowns.
        y1[2 * v] += u;
        y2[v] += u;
        rows.push(v);
    }
    // The columns are point constraints: a few non-zeros.
    base1.solve_sparse_in_place(as_complex(&mut y1), &rows, &mut work.complex_scratch);
    base2.solve_sparse_in_place(&mut y2, &rows, &mut work.scratch);
    TermColumns { y1, y2 }
}

/// Two anchors per component with triangles: a vertex at one end of the
/// component and the vertex farthest from it, so that they are far apart
/// and pin rotation and scale as well as translation.
fn choose_anchors(mesh: &Mesh, rest: &[DVec2], solvable_index: &[u32]) -> Vec<(u32, PointTerm)> {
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
