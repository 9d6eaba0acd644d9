//! The two-step deformer: precompute once per mesh, prepare once per handle
//! set, then solve every frame with new handle targets.
//!
//! Step 1 (similarity) minimises, over deformed positions `v'`,
//!
//! ```text
//! Σ_k |(v'_j - v'_i) - E_k P_k v'_{N_k}|²  +  w² Σ_h |Σ β_h v' - C_h|²
//! ```
//!
//! where `E_k P_k v'_{N_k}` is the rest edge under the similarity that best
//! fits the edge's neighbourhood (see `fit.rs`). This energy is zero for any
//! similarity transform of the rest mesh, so it lets parts rotate and scale.
//! Step 2 (scale adjustment) takes each edge's fitted `(c, s)` from step 1,
//! normalises it to a rotation by `1 / sqrt(c² + s²)`, and minimises
//!
//! ```text
//! Σ_k |(v''_j - v''_i) - T'_k e_k|²  +  w² Σ_h |Σ β_h v'' - C_h|²
//! ```
//!
//! for x and y separately. `docs/method.md` derives both.
//!
//! Both matrices depend only on the mesh and the set of handles, so the work
//! is split by what it depends on, one file each:
//! - the mesh ([`Deformer::new`], here): edge fits, the split of bow-tie
//!   vertices (`bowtie.rs`), the anchors (`anchors.rs`) and the
//!   factorisations of the two *base* matrices they make definite
//!   (`assembly.rs`, `factor.rs`);
//! - the handle set ([`Deformer::set_handles`], `handle_system.rs`): roles,
//!   merging, and a low-rank change of the bases (`low_rank.rs`) or, above
//!   [`DeformOptions::max_low_rank_handles`], the set's own factorisations;
//! - the targets ([`Deformer::solve`], `frame.rs`): a dense product for step
//!   1, a pass over the edges (`edge_parts.rs` shares it out to threads),
//!   and one substitution plus the low-rank correction for step 2.
//!
//! The problem is solved in coordinates centred on the mesh's bounding box,
//! so that a mesh far from the origin loses no digits.

use std::collections::HashMap;

use glam::DVec2;

use crate::fit::{EdgeFit, FrameFit};
use crate::{Error, Handle, Mesh};

mod anchors;
mod assembly;
mod bowtie;
mod edge_parts;
mod factor;
mod frame;
mod handle_system;
#[cfg(feature = "internals")]
mod internals;
mod low_rank;
mod options;

use anchors::{Anchor, choose_anchors};
use assembly::{PointTerm, scale_matrix, similarity_matrix_complex};
use edge_parts::{EdgeParts, split_edges};
use factor::{Step1Factor, Step2Factor, TermColumns};
use frame::Workspace;
use handle_system::{HandleSystem, Method, TermKey, VertexRole};
pub use options::{DeformOptions, FactorOrdering, Threads};

/// The most handles [`Deformer::set_handles`] accepts.
pub const MAX_HANDLES: usize = 100_000;

/// Marks a vertex used by no triangle (it has no unknowns).
const NOT_SOLVABLE: u32 = u32::MAX;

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
    base1: Step1Factor,
    base2: Step2Factor,
    /// Base solves of the handle points of the current set, kept while they stay pinned.
    cache: HashMap<TermKey, TermColumns>,
    handles: Vec<Handle>,
    system: HandleSystem,
    work: Workspace,
}

impl Deformer {
    /// Precomputes everything that depends on the mesh only: the per-edge
    /// similarity fits and the factorisations of the two base matrices. This
    /// is the expensive call, two sparse factorisations of the mesh's size
    /// (`docs/performance.md` has the times); no handles are set, so until
    /// [`Deformer::set_handles`] solving returns the rest pose.
    ///
    /// # Errors
    /// [`Error::BadOption`] for options out of range (see
    /// [`DeformOptions::validate`]); [`Error::Factorization`] if a
    /// factorisation fails (a bug, reported instead of panicking).
    pub fn new(mesh: Mesh, options: DeformOptions) -> Result<Self, Error> {
        options.validate()?;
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
        let threads = options.threads.resolve();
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
        let coords: Vec<[f64; 2]> = rest_unknowns.iter().map(|p| p.to_array()).collect();
        let base1 = Step1Factor::new(&similarity_matrix_complex(n, edges(), &terms), &options, &coords, threads)?;
        let base2 = Step2Factor::new(&scale_matrix(n, edges(), &terms), &options, &coords, threads)?;
        let mut work = Workspace::default();
        let anchors = anchor_terms
            .into_iter()
            .map(|(component, term)| Anchor {
                component,
                term,
                columns: TermColumns::new(&base1, &base2, &term, n, &mut work.factor),
            })
            .collect();

        let system = HandleSystem::empty(solver_mesh.vertex_count());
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

    /// True when the current handle set is solved by low-rank updates of the
    /// per-mesh factorisations rather than by its own factorisation (see
    /// [`DeformOptions::max_low_rank_handles`]).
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

    /// The rest positions (centred) of the unknowns, for nested dissection.
    fn rest_coordinates(&self) -> Vec<[f64; 2]> {
        self.rest_unknowns.iter().map(|p| p.to_array()).collect()
    }
}
