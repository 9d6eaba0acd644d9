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
use crate::{Error, Handle, Mesh, Pin, PinTarget};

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
mod progress;
mod rigid;
mod rotation_terms;
mod snapshot;
mod staged;
mod step2;

use anchors::{Anchor, choose_anchors};
use assembly::{PointTerm, scale_matrix, similarity_matrix_complex};
use edge_parts::{EdgeParts, split_edges};
use factor::{Step1Factor, Step2Factor, TermColumns, factor_bases};
use frame::Workspace;
use handle_system::{HandleSystem, Method, TermKey, VertexRole};
pub use options::{DeformMode, DeformOptions, FactorOrdering, Threads};
use progress::{Progress, Stage};
pub use rigid::RigidProgress;
pub use snapshot::{DeformerSnapshot, SNAPSHOT_VERSION, SnapshotRead};
pub use staged::{BuildStage, DeformerBuild};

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
/// it follows it rigidly; more — the two-step solve (see [`Deformer::set_pins`]).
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
    /// Per edge: its weight `1 + K s` in both steps' edge energies (see `starch.rs`).
    edge_weights: Vec<f64>,
    /// Per vertex of `mesh`: the stiffness set by [`Deformer::set_stiffness`].
    stiffness: Vec<f64>,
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
    pins: Vec<Pin>,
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
        Self::build(mesh, options, None, Progress::none())
    }

    /// [`Deformer::new`], calling `progress(fraction)` (0 to 1) as its
    /// stages end (a handful of calls: the step-1 factorisation alone is
    /// about two fifths of the time); `progress` returning `false` stops it.
    ///
    /// # Errors
    /// As [`Deformer::new`], and [`Error::Cancelled`] when `progress`
    /// returned `false`.
    pub fn new_with_progress(
        mesh: Mesh,
        options: DeformOptions,
        progress: &mut dyn FnMut(f32) -> bool,
    ) -> Result<Self, Error> {
        Self::build(mesh, options, None, Progress::to(progress))
    }

    /// [`Deformer::new_with_progress`] with the stiffness field `stiffness`
    /// in the base matrices from the start: the deformer
    /// [`Deformer::set_stiffness`] would make afterwards, bit for bit, for
    /// one factorisation of each matrix instead of two (a starched scene
    /// opened, a field refactored off the UI thread).
    ///
    /// # Errors
    /// As [`Deformer::new_with_progress`], and as [`Deformer::set_stiffness`]
    /// for a field that does not fit the mesh (checked before anything is
    /// factored).
    pub fn new_with_stiffness(
        mesh: Mesh,
        options: DeformOptions,
        stiffness: &[f64],
        progress: &mut dyn FnMut(f32) -> bool,
    ) -> Result<Self, Error> {
        crate::starch::validate_stiffness(stiffness, mesh.vertex_count())?;
        Self::build(mesh, options, Some(stiffness), Progress::to(progress))
    }

    /// [`Deformer::new`], with `stiffness` (valid) in the base matrices (a
    /// snapshot is restored by `staged.rs`, which runs the same parts one at
    /// a time).
    fn build(
        mesh: Mesh,
        options: DeformOptions,
        stiffness: Option<&[f64]>,
        mut progress: Progress<'_>,
    ) -> Result<Self, Error> {
        let mut setup = MeshSetup::new(mesh, options)?;
        if let Some(stiffness) = stiffness {
            setup.take_stiffness(stiffness);
        }
        progress.reached(Stage::Mesh)?;
        let (matrix1, matrix2) = (setup.step1_matrix(), setup.step2_matrix());
        progress.reached(Stage::Matrices)?;
        let coords = setup.rest_coordinates();
        let (base1, base2) = factor_bases(&matrix1, &matrix2, &setup.options, &coords, setup.threads, &mut progress)?;
        progress.reached(Stage::Step2Factor)?;
        drop((matrix1, matrix2));
        let deformer = setup.finish(base1, base2);
        progress.reached(Stage::Done)?;
        Ok(deformer)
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

    /// The pins set by the last successful [`Deformer::set_pins`] (or
    /// [`Deformer::set_handles`], as position pins).
    pub fn pins(&self) -> &[Pin] {
        &self.pins
    }

    /// What [`Deformer::solve`] computes ([`DeformOptions::mode`]).
    pub fn mode(&self) -> DeformMode {
        self.options.mode
    }

    /// Changes what the next solves compute. Nothing is factored: every
    /// mode uses the same factorisations.
    pub fn set_mode(&mut self, mode: DeformMode) {
        self.options.mode = mode;
        self.work.rigid.resumable = false;
    }

    /// The stiffness field (one value in `[0, 1]` per vertex; all 0 unless
    /// [`Deformer::set_stiffness`] set it).
    pub fn stiffness(&self) -> &[f64] {
        &self.stiffness
    }

    /// Whether [`Deformer::set_stiffness`] would take `stiffness`, without
    /// refactoring: for a caller that has the refactorisation done
    /// elsewhere (the web editor's worker) and must refuse a bad field now.
    ///
    /// # Errors
    /// As [`Deformer::set_stiffness`]'s checks of the field.
    pub fn check_stiffness(&self, stiffness: &[f64]) -> Result<(), Error> {
        crate::starch::validate_stiffness(stiffness, self.mesh.vertex_count())
    }

    /// Sets the stiffness ("starch") of every vertex, a value in `[0, 1]`
    /// (for example from [`starch_field`](crate::starch_field)): an edge
    /// weighs `1 + K s` in both steps' edge energies, `K =`
    /// [`STARCH_STIFFNESS`](crate::STARCH_STIFFNESS) and `s` the mean of its
    /// ends' values, so starched regions keep their shape while the rest
    /// bends. A new field refactors the base matrices (same pattern, no new
    /// ordering) and prepares the current pins again, about the cost of a
    /// pin change above [`DeformOptions::max_low_rank_handles`]; an equal
    /// field costs nothing. Dragging afterwards costs what it did.
    ///
    /// # Errors
    /// [`Error::FieldLength`] when `stiffness` does not have one value per
    /// vertex, [`Error::BadField`] for a value that is NaN or outside
    /// `[0, 1]` (the deformer is unchanged); [`Error::Factorization`] if a
    /// factorisation fails (a bug, reported instead of panicking).
    pub fn set_stiffness(&mut self, stiffness: &[f64]) -> Result<(), Error> {
        crate::starch::validate_stiffness(stiffness, self.mesh.vertex_count())?;
        if stiffness == self.stiffness.as_slice() {
            return Ok(());
        }
        self.take_stiffness(stiffness);
        self.work.rigid.resumable = false;
        self.refactor_bases()
    }

    /// Keeps a (valid) stiffness field and the edge weights it gives, with
    /// nothing refactored.
    fn take_stiffness(&mut self, stiffness: &[f64]) {
        self.edge_weights = starch_edge_weights(
            stiffness,
            self.solver_mesh.vertex_count(),
            &self.copies,
            &self.solvable_vertices,
            &self.local_edges,
        );
        self.stiffness = stiffness.to_vec();
    }

    /// The base factorisations for new edge weights, and everything made
    /// from them: the anchors' and the cached handles' base solves and the
    /// current pin set's system.
    fn refactor_bases(&mut self) -> Result<(), Error> {
        let n = self.solvable_vertices.len();
        let terms: Vec<PointTerm> = self.anchors.iter().map(|a| a.term).collect();
        let (step1, step2) =
            (similarity_matrix_complex(n, self.edges(), &terms, &[]), scale_matrix(n, self.edges(), &terms));
        self.base1.refactor(&step1)?;
        self.base2.refactor(&step2)?;
        for anchor in &mut self.anchors {
            anchor.columns = TermColumns::new(&self.base1, &self.base2, &anchor.term, n, &mut self.work.factor);
        }
        // Every cached column was a solve with the old bases.
        self.cache.clear();
        let pins = std::mem::take(&mut self.pins);
        let system = self.build_system(&pins);
        self.pins = pins;
        self.system = system?;
        Ok(())
    }

    /// The edges with their fits, neighbours and weights, for the assembly.
    fn edges(&self) -> impl Iterator<Item = assembly::LocalEdge<'_>> + Clone {
        self.fits.iter().zip(&self.local_edges).zip(&self.edge_weights).map(|((f, l), &w)| (f, l, w))
    }

    /// Sets the handles as position pins: [`Deformer::set_pins`] with
    /// [`PinKind::Position`](crate::PinKind::Position) for each.
    ///
    /// # Errors
    /// As [`Deformer::set_pins`].
    pub fn set_handles(&mut self, handles: &[Handle]) -> Result<(), Error> {
        let pins: Vec<Pin> = handles.iter().copied().map(Pin::position).collect();
        self.set_pins(&pins)
    }

    /// Sets the pins. Call it when pins are added or removed or change
    /// kind, not when they move or turn. Up to
    /// [`DeformOptions::max_low_rank_handles`] terms (a term per position
    /// and one per rotation), each term not in the previous set costs one
    /// substitution with each base factor; above, the pin set's matrices
    /// are factored.
    ///
    /// Per connected component: no pin — the component keeps its rest pose;
    /// one distinct pin point, turning only if it is that pin's (a single
    /// position, advanced or bend pin) — it follows the pin rigidly
    /// (translated to its target, turned and scaled about it; a bend pin
    /// stays at its rest point); otherwise the two-step solve. In a
    /// component whose pins are all bend pins, the last of them holds its
    /// rest point.
    ///
    /// # Errors
    /// [`Error::TooLarge`] for more than [`MAX_HANDLES`] pins;
    /// [`Error::HandleVertexOutOfRange`], [`Error::HandleTriangleOutOfRange`]
    /// or [`Error::BadBarycentric`] for a pin that does not fit the mesh;
    /// [`Error::Factorization`] if a factorisation fails (a bug, reported
    /// instead of panicking). On error the previous pin set stays in force.
    pub fn set_pins(&mut self, pins: &[Pin]) -> Result<(), Error> {
        if pins.len() > MAX_HANDLES {
            return Err(Error::TooLarge { what: "handles", count: pins.len(), limit: MAX_HANDLES });
        }
        // Validate against the mesh as given, so that errors use its numbering.
        for (i, pin) in pins.iter().enumerate() {
            pin.handle.validate(i, &self.mesh)?;
        }
        let system = self.build_system(pins)?;
        self.system = system;
        self.work.rigid.resumable = false;
        self.pins = pins.to_vec();
        self.handles = pins.iter().map(|p| p.handle).collect();
        Ok(())
    }

    /// Solves for the deformed vertex positions given one target position
    /// per pin (in the order of [`Deformer::set_pins`]), with no rotation
    /// and scale 1 for turning pins, in the [`Deformer::mode`].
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
        self.solve_mode(targets, out, self.options.mode)
    }

    /// Step 1 alone ([`DeformMode::Distort`] whatever the mode): the
    /// similarity solution, which lets parts scale as well as rotate.
    ///
    /// # Errors
    /// As [`Deformer::solve`].
    pub fn solve_similarity_into(&mut self, targets: &[DVec2], out: &mut Vec<DVec2>) -> Result<(), Error> {
        self.solve_mode(targets, out, DeformMode::Distort)
    }

    /// Solves with a full target per pin: position, rotation and scale (see
    /// [`PinTarget`]), in the [`Deformer::mode`]. Turning a pin costs what
    /// moving it does.
    ///
    /// # Errors
    /// [`Error::TargetCount`], [`Error::NonFiniteTarget`] or
    /// [`Error::BadPinTarget`] (see [`PinTarget::validate`]); `out` is
    /// unspecified on error.
    pub fn solve_pins_into(&mut self, targets: &[PinTarget], out: &mut Vec<DVec2>) -> Result<(), Error> {
        let mut buffer = std::mem::take(&mut self.work.targets);
        buffer.clear();
        buffer.extend_from_slice(targets);
        let result = self.solve_targets(&buffer, out, self.options.mode);
        self.work.targets = buffer;
        result
    }

    /// Like [`Deformer::solve_pins_into`], but in [`DeformMode::Rigid`] with
    /// at most `max_rigid_iterations` of the local-global iterations, so that
    /// a drag frame on a big mesh stays within a frame's time; the others
    /// follow with [`Deformer::refine_into`] once the targets hold still.
    /// The result is already free of new inverted triangles after any number
    /// of iterations (each one's line search keeps upright triangles
    /// upright), and the energy is lower after each. In the other modes it
    /// is `solve_pins_into` (and the progress is complete).
    ///
    /// # Errors
    /// As [`Deformer::solve_pins_into`].
    pub fn solve_pins_partly_into(
        &mut self,
        targets: &[PinTarget],
        max_rigid_iterations: usize,
        out: &mut Vec<DVec2>,
    ) -> Result<RigidProgress, Error> {
        let mut buffer = std::mem::take(&mut self.work.targets);
        buffer.clear();
        buffer.extend_from_slice(targets);
        let result = self.solve_targets_budget(&buffer, out, self.options.mode, max_rigid_iterations);
        self.work.targets = buffer;
        result.map(|()| self.rigid_progress())
    }

    /// Continues the rigid iterations of the last solve (its targets, at most
    /// `max_iterations` more) and writes the result into `out`. Once the
    /// progress is complete, `out` is exactly what [`Deformer::solve_pins_into`]
    /// gives for those targets: the iterations done in pieces are the same
    /// iterations. When there is nothing to continue (complete already, not
    /// in rigid mode, or the pins, stiffness or mode changed since the last
    /// solve) it returns a complete progress and leaves `out` alone.
    ///
    /// # Errors
    /// None today (the targets were checked by the solve that began the
    /// frame); the `Result` keeps room for it.
    pub fn refine_into(&mut self, max_iterations: usize, out: &mut Vec<DVec2>) -> Result<RigidProgress, Error> {
        let progress = self.rigid_progress();
        if progress.complete {
            return Ok(progress);
        }
        let targets = std::mem::take(&mut self.work.targets);
        self.advance_rigid(&targets, max_iterations);
        self.write_output(&targets, out);
        self.write_step2_result(out);
        self.finish_output(out);
        self.work.targets = targets;
        Ok(self.rigid_progress())
    }

    /// Where the last solve's rigid iterations stand (complete outside
    /// [`DeformMode::Rigid`]).
    pub fn rigid_progress(&self) -> RigidProgress {
        let rigid = &self.work.rigid;
        if rigid.resumable && self.options.mode == DeformMode::Rigid {
            rigid.progress
        } else {
            RigidProgress { iterations: 0, complete: true }
        }
    }

    fn solve_mode(&mut self, targets: &[DVec2], out: &mut Vec<DVec2>, mode: DeformMode) -> Result<(), Error> {
        let mut buffer = std::mem::take(&mut self.work.targets);
        buffer.clear();
        buffer.extend(targets.iter().map(|&p| PinTarget::at(p)));
        let result = self.solve_targets(&buffer, out, mode);
        self.work.targets = buffer;
        result
    }

    fn solve_targets(&mut self, targets: &[PinTarget], out: &mut Vec<DVec2>, mode: DeformMode) -> Result<(), Error> {
        self.solve_targets_budget(targets, out, mode, usize::MAX)
    }

    fn solve_targets_budget(
        &mut self,
        targets: &[PinTarget],
        out: &mut Vec<DVec2>,
        mode: DeformMode,
        rigid_budget: usize,
    ) -> Result<(), Error> {
        if targets.len() != self.pins.len() {
            return Err(Error::TargetCount { expected: self.pins.len(), got: targets.len() });
        }
        for (i, (target, pin)) in targets.iter().zip(&self.pins).enumerate() {
            target.validate(i, pin.kind)?;
        }
        self.work.rigid.resumable = false;
        self.write_output(targets, out);
        if !matches!(self.system.method, Method::Nothing) {
            self.solve_two_steps(targets, out, mode, rigid_budget);
        }
        self.finish_output(out);
        Ok(())
    }

    /// Fills `out` (solver-mesh numbering) with what needs no solve: rest
    /// vertices, and those that follow a pin rigidly.
    fn write_output(&self, targets: &[PinTarget], out: &mut Vec<DVec2>) {
        let origin = self.origin;
        let system = &self.system;
        let positions = self.solver_mesh.positions();
        out.clear();
        out.extend(system.roles.iter().zip(positions).map(|(role, &p)| match *role {
            VertexRole::Rest | VertexRole::Solved => p,
            VertexRole::Follow(h) => {
                let (h, kind) = (h as usize, system.kinds[h as usize]);
                let rest = system.rest_points[h];
                let to = if kind.holds_position() { targets[h].position - origin } else { rest };
                let lambda = if kind.holds_rotation() { targets[h].similarity() } else { DVec2::X };
                to + step2::rotate(lambda, p - origin - rest) + origin
            }
        }));
    }

    /// Back to the mesh as given: split vertices show their chosen copy.
    fn finish_output(&self, out: &mut Vec<DVec2>) {
        for &(original, copy) in &self.system.copy_outputs {
            out[original as usize] = out[copy as usize];
        }
        out.truncate(self.mesh.vertex_count());
    }
}

/// What a deformer needs from its mesh before any matrix: the bow-ties
/// split, the edge fits, the unknowns and the anchors. The first part of
/// [`Deformer::build`] (and a stage of its own in `staged.rs`).
#[derive(Debug)]
struct MeshSetup {
    mesh: Mesh,
    solver_mesh: Mesh,
    copies: Vec<(u32, u32)>,
    options: DeformOptions,
    origin: DVec2,
    rest: Vec<DVec2>,
    fits: Vec<EdgeFit>,
    frame_fits: Vec<FrameFit>,
    rest_unknowns: Vec<DVec2>,
    solvable_index: Vec<u32>,
    solvable_vertices: Vec<u32>,
    local_edges: Vec<[u32; 4]>,
    threads: usize,
    edge_parts: Option<EdgeParts>,
    /// `(component, term)` of each anchor.
    anchor_terms: Vec<(u32, PointTerm)>,
    /// One value per vertex of `mesh` (all 0 unless [`Self::take_stiffness`]).
    stiffness: Vec<f64>,
    /// `1 + K s` per edge (see [`Deformer::set_stiffness`]).
    edge_weights: Vec<f64>,
}

impl MeshSetup {
    /// # Errors
    /// [`Error::BadOption`] for options out of range; what splitting the
    /// bow-ties reports.
    fn new(mesh: Mesh, options: DeformOptions) -> Result<Self, Error> {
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
        let stiffness = vec![0.0; mesh.vertex_count()];
        let edge_weights = vec![1.0; fits.len()];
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
            anchor_terms,
            stiffness,
            edge_weights,
        })
    }

    /// Keeps a (valid) stiffness field and the edge weights it gives, for
    /// the base matrices.
    fn take_stiffness(&mut self, stiffness: &[f64]) {
        self.edge_weights = starch_edge_weights(
            stiffness,
            self.solver_mesh.vertex_count(),
            &self.copies,
            &self.solvable_vertices,
            &self.local_edges,
        );
        self.stiffness = stiffness.to_vec();
    }

    /// The edges with their fits, neighbours and weights (all 1 without a
    /// stiffness field; a snapshot's starch is in its factors' values, of
    /// which the build reads only the pattern).
    fn edges(&self) -> impl Iterator<Item = assembly::LocalEdge<'_>> + Clone {
        self.fits.iter().zip(&self.local_edges).zip(&self.edge_weights).map(|((f, l), &w)| (f, l, w))
    }

    fn terms(&self) -> Vec<PointTerm> {
        self.anchor_terms.iter().map(|(_, t)| *t).collect()
    }

    /// The base step-1 matrix (anchors as point terms).
    fn step1_matrix(&self) -> nalgebra_sparse::CscMatrix<nalgebra::Complex<f64>> {
        similarity_matrix_complex(self.solvable_vertices.len(), self.edges(), &self.terms(), &[])
    }

    /// The base step-2 matrix.
    fn step2_matrix(&self) -> nalgebra_sparse::CscMatrix<f64> {
        scale_matrix(self.solvable_vertices.len(), self.edges(), &self.terms())
    }

    /// The rest positions (centred) of the unknowns, for nested dissection.
    fn rest_coordinates(&self) -> Vec<[f64; 2]> {
        self.rest_unknowns.iter().map(|p| p.to_array()).collect()
    }

    /// The deformer with these base factors: the anchors' base solves, no
    /// pins, the stiffness of the matrices factored.
    fn finish(self, base1: Step1Factor, base2: Step2Factor) -> Deformer {
        let n = self.solvable_vertices.len();
        let mut work = Workspace::default();
        let anchors = self
            .anchor_terms
            .into_iter()
            .map(|(component, term)| Anchor {
                component,
                term,
                columns: TermColumns::new(&base1, &base2, &term, n, &mut work.factor),
            })
            .collect();
        let system = HandleSystem::empty(self.solver_mesh.vertex_count());
        Deformer {
            mesh: self.mesh,
            solver_mesh: self.solver_mesh,
            copies: self.copies,
            options: self.options,
            origin: self.origin,
            rest: self.rest,
            fits: self.fits,
            frame_fits: self.frame_fits,
            rest_unknowns: self.rest_unknowns,
            solvable_index: self.solvable_index,
            solvable_vertices: self.solvable_vertices,
            local_edges: self.local_edges,
            edge_weights: self.edge_weights,
            stiffness: self.stiffness,
            threads: self.threads,
            edge_parts: self.edge_parts,
            anchors,
            base1,
            base2,
            cache: HashMap::new(),
            handles: Vec::new(),
            pins: Vec::new(),
            system,
            work,
        }
    }
}

/// The weight `1 + K s` of each edge (`local_edges`, ends as unknowns) for
/// the stiffness field `stiffness` (one value per vertex of the original
/// mesh, valid), `s` the mean of the edge's ends' values; split bow-tie
/// copies (`copies`, `(original, copy)`) take their vertex's value.
fn starch_edge_weights(
    stiffness: &[f64],
    solver_vertices: usize,
    copies: &[(u32, u32)],
    solvable_vertices: &[u32],
    local_edges: &[[u32; 4]],
) -> Vec<f64> {
    let mut of_solver_vertex: Vec<f64> = stiffness.to_vec();
    of_solver_vertex.resize(solver_vertices, 0.0);
    for &(original, copy) in copies {
        of_solver_vertex[copy as usize] = stiffness[original as usize];
    }
    let value = |unknown: u32| of_solver_vertex[solvable_vertices[unknown as usize] as usize];
    local_edges.iter().map(|l| 1.0 + crate::STARCH_STIFFNESS * 0.5 * (value(l[0]) + value(l[1]))).collect()
}
