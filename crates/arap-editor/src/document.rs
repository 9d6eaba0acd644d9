//! The open document: the mesh, its pins, the undo history and the solver.
//! The key frames live in the app's timeline; the document keeps the
//! [`KeyState`] as of the last edit, so that its undo steps restore the keys
//! with the pins (see `crate::key_edits`).

use std::collections::BTreeSet;
use std::sync::Arc;

use arap::io::obj::ObjMesh;
use arap::{DeformMode, Deformer, Handle, PinKind, PinTarget};
use eframe::egui::Pos2;
use glam::DVec2;
use web_time::Instant;

use crate::input::base_name;
use crate::mask::MaskSettings;
use crate::model::Model;
use crate::picture::PictureSource;
use crate::pin::Pin;
use crate::timeline::KeyState;

/// The most undo steps kept.
const UNDO_LIMIT: usize = 500;

/// The most memory the undo steps' starch fields may keep. Each painted
/// stroke's step holds the whole field before it (800 kB at 100k vertices):
/// 500 strokes would be 400 MB, more than a browser tab can spare beside a
/// big solver. Past it the oldest steps go.
const UNDO_STARCH_BYTES: usize = 128 << 20;

/// The solve time a rigid-mode frame aims for: the two steps plus the
/// iterations that fit; the others follow on the next frames.
const RIGID_FRAME_BUDGET_MS: f64 = 20.0;

/// How many iterations of `iteration_ms` fit in `budget_ms` (at least one,
/// so that a pose always gets closer).
fn iterations_within(budget_ms: f64, iteration_ms: f64) -> usize {
    let fit = budget_ms / iteration_ms.max(1e-6);
    if fit.is_finite() && fit >= 1.0 { fit as usize } else { 1 }
}

/// The open document.
#[derive(Debug)]
pub(crate) struct Document {
    pub name: String,
    pub obj: ObjMesh,
    deformer: Deformer,
    pub edges: Vec<[u32; 2]>,
    pub corner_uvs: Option<Vec<[Pos2; 3]>>,
    /// Current (deformed) vertex positions.
    pub positions: Vec<DVec2>,
    pub pins: Vec<Pin>,
    pub selected: BTreeSet<usize>,
    /// The starch (stiffness) of each vertex, in `[0, 1]`.
    stiffness: Arc<[f64]>,
    /// The key frames as of the last edit (the timeline's, shared).
    keys: Arc<KeyState>,
    undo: Vec<Step>,
    redo: Vec<Step>,
    handles_dirty: bool,
    targets_dirty: bool,
    /// The last factorisation failed: no solves until the pins change.
    solver_broken: bool,
    targets: Vec<PinTarget>,
    /// Duration of the last solve, in milliseconds.
    pub solve_ms: Option<f64>,
    /// Duration of the last solve that followed a pin move (no
    /// factorisation before it: what a drag frame costs), in milliseconds.
    pub drag_ms: Option<f64>,
    /// The shown pose's rigid iterations are not finished (see `solve_frame`).
    refining: bool,
    /// The measured cost of one rigid iteration, in milliseconds.
    rigid_iteration_ms: Option<f64>,
    /// Duration of the last factorisation (`set_handles`), in milliseconds.
    pub factor_ms: Option<f64>,
    /// Duration of the load and precomputation, in milliseconds.
    pub prepare_ms: f64,
    /// The picture the mesh was made from, for picture documents.
    pub picture: Option<PictureSource>,
    /// How many triangles the shown pose turns over
    /// ([`crate::distortion::inverted_count`]).
    pub inverted: usize,
    /// The silhouette settings wanted for a picture document (ahead of
    /// [`PictureSource::mask`], the mesh's, while a remesh runs).
    mask: Arc<MaskSettings>,
    /// The wanted settings changed (a correction, its undo or redo): the
    /// picture must be meshed again.
    mask_changed: bool,
    /// The mesh's outline (edges of one triangle), computed when first drawn.
    boundary: std::sync::OnceLock<Vec<[u32; 2]>>,
    /// A new starch field is refactored elsewhere (a worker or a thread,
    /// see `crate::refactor`) rather than in [`Self::set_stiffness`].
    refactor_elsewhere: bool,
    /// The solver still has an earlier starch field than [`Self::stiffness`]
    /// (its refactorisation runs elsewhere).
    solver_lags: bool,
    /// The refactorisation for the current field is still to be asked for
    /// ([`Self::take_refactor_request`]).
    refactor_wanted: bool,
}

/// What an undo step restores: the pins, the starch field (shared
/// between steps that did not paint), a picture's silhouette settings and
/// the key frames (shared between steps that did not edit them).
#[derive(Clone, Debug)]
struct Step {
    pins: Vec<Pin>,
    stiffness: Arc<[f64]>,
    mask: Arc<MaskSettings>,
    keys: Arc<KeyState>,
}

/// How many of the oldest `steps` to drop so that at most `limit` remain
/// and their starch fields hold at most `budget` bytes; the newest step is
/// always kept. Steps share a field until a stroke changes it; a field met
/// again after another one is counted again (an overestimate).
fn excess_steps(steps: &[Step], limit: usize, budget: usize) -> usize {
    let mut bytes = 0;
    let mut last: Option<&Arc<[f64]>> = None;
    for (kept, step) in steps.iter().rev().enumerate() {
        if !last.is_some_and(|field| Arc::ptr_eq(field, &step.stiffness)) {
            bytes += size_of_val(&*step.stiffness);
            last = Some(&step.stiffness);
        }
        if kept >= limit || (kept > 0 && bytes > budget) {
            return steps.len() - kept;
        }
    }
    0
}

impl Document {
    pub fn new(model: Model) -> Self {
        let positions = model.deformer.mesh().positions().to_vec();
        let stiffness: Arc<[f64]> = model.deformer.stiffness().into();
        let inverted = crate::distortion::inverted_count(&positions, model.deformer.mesh().triangles(), &positions);
        Self {
            stiffness,
            inverted,
            name: model.name,
            obj: model.obj,
            deformer: model.deformer,
            edges: model.edges,
            corner_uvs: model.corner_uvs,
            positions,
            pins: Vec::new(),
            selected: BTreeSet::new(),
            keys: Arc::default(),
            undo: Vec::new(),
            redo: Vec::new(),
            handles_dirty: false,
            targets_dirty: false,
            solver_broken: false,
            targets: Vec::new(),
            solve_ms: None,
            drag_ms: None,
            refining: false,
            rigid_iteration_ms: None,
            factor_ms: None,
            prepare_ms: model.prepare_ms,
            mask: Arc::new(model.picture.as_ref().map(|p| p.mask.clone()).unwrap_or_default()),
            picture: model.picture,
            mask_changed: false,
            boundary: std::sync::OnceLock::new(),
            refactor_elsewhere: false,
            solver_lags: false,
            refactor_wanted: false,
        }
    }

    /// Has new starch fields refactored elsewhere (`true`, for a big mesh
    /// on a platform that offers it) or in place (`false`, the default).
    pub fn set_refactor_elsewhere(&mut self, elsewhere: bool) {
        self.refactor_elsewhere = elsewhere;
    }

    /// Whether the solver still has an earlier starch field than the one
    /// shown (a refactorisation elsewhere is under way or to be asked for):
    /// the pose is solved with the earlier field meanwhile.
    pub fn starch_pending(&self) -> bool {
        self.solver_lags
    }

    /// The starch field to refactor elsewhere, once per new field (`None`
    /// when there is none to ask for): the caller refactors a copy of the
    /// solver for [`Self::mesh`] ([`crate::refactor::refactor_mesh`])
    /// and hands it back to [`Self::adopt_refactored`].
    pub fn take_refactor_request(&mut self) -> Option<Arc<[f64]>> {
        std::mem::take(&mut self.refactor_wanted).then(|| self.stiffness.clone())
    }

    /// Takes `deformer`, this mesh's solver refactored elsewhere, when it
    /// has the starch field wanted now (else it is out of date: `false`,
    /// nothing changes). Its pins are set again at the next update.
    pub fn adopt_refactored(&mut self, mut deformer: Deformer) -> bool {
        let fits = deformer.mesh().positions() == self.rest()
            && deformer.mesh().triangles() == self.triangles()
            && *deformer.stiffness() == *self.stiffness;
        if !fits {
            return false;
        }
        deformer.set_mode(self.deformer.mode());
        self.deformer = deformer;
        self.solver_lags = false;
        self.refactor_wanted = false;
        self.refining = false;
        self.rigid_iteration_ms = None;
        self.handles_changed();
        true
    }

    /// A refactorisation elsewhere failed: the field shown goes back to the
    /// solver's (the undo history keeps the steps).
    pub fn refactor_failed(&mut self) {
        if self.solver_lags || self.refactor_wanted {
            self.stiffness = self.deformer.stiffness().into();
            self.solver_lags = false;
            self.refactor_wanted = false;
        }
    }

    /// The silhouette settings wanted (a picture document's corrections).
    pub fn mask(&self) -> &MaskSettings {
        &self.mask
    }

    /// Changes the silhouette settings as one undo step (pins and starch
    /// unchanged); the app then meshes the picture again
    /// ([`Self::take_mask_change`]).
    pub fn set_mask(&mut self, mask: MaskSettings) {
        if mask == *self.mask {
            return;
        }
        let before = std::mem::replace(&mut self.mask, Arc::new(mask));
        self.push_step(Step { mask: before, ..self.current_step() });
        self.mask_changed = true;
    }

    /// Asks for the picture to be meshed again with the settings wanted
    /// (to find the silhouette of a picture restored from a scene).
    pub fn request_remesh(&mut self) {
        self.mask_changed = self.picture.is_some();
    }

    /// Whether the wanted silhouette settings changed since the last call
    /// (so the picture must be meshed again with [`Self::mask`]).
    pub fn take_mask_change(&mut self) -> bool {
        std::mem::take(&mut self.mask_changed)
    }

    /// A meshing with the wanted settings failed: go back to the mesh's
    /// settings, dropping the undo step that asked for them.
    pub fn mask_failed(&mut self) {
        let Some(current) = self.picture.as_ref().map(|p| p.mask.clone()) else { return };
        if *self.mask == current {
            return;
        }
        if self.undo.last().is_some_and(|s| *s.mask == current) {
            self.undo.pop();
        }
        self.mask = Arc::new(current);
        self.mask_changed = false;
    }

    /// The mesh's outline: the edges of one triangle.
    pub fn boundary_edges(&self) -> &[[u32; 2]] {
        self.boundary.get_or_init(|| crate::mask::boundary_edges(self.triangles()))
    }

    /// The bytes a copy of the solver takes ([`arap::Deformer::snapshot_size`]).
    pub fn solver_size(&self) -> u64 {
        self.deformer.snapshot_size() as u64
    }

    pub fn mesh(&self) -> &arap::Mesh {
        self.deformer.mesh()
    }

    pub fn rest(&self) -> &[DVec2] {
        self.deformer.mesh().positions()
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        self.deformer.mesh().triangles()
    }

    /// Records the current pins for undo; call before every edit.
    pub fn checkpoint(&mut self) {
        self.push_undo(self.pins.clone());
    }

    /// Records `pins` (a state before an edit already made) for undo.
    pub fn push_undo(&mut self, pins: Vec<Pin>) {
        let step = Step { pins, ..self.current_step() };
        self.push_step(step);
    }

    /// The state now, as an undo step would restore it.
    fn current_step(&self) -> Step {
        Step {
            pins: self.pins.clone(),
            stiffness: self.stiffness.clone(),
            mask: self.mask.clone(),
            keys: self.keys.clone(),
        }
    }

    /// The key frames as of the last edit.
    pub fn keys(&self) -> &Arc<KeyState> {
        &self.keys
    }

    /// Takes the timeline's keys after an edit that is part of another
    /// step (the keys following the pins), or of none (a scene opened).
    pub fn set_keys(&mut self, keys: Arc<KeyState>) {
        self.keys = keys;
    }

    /// Records a timeline edit from `before` to `now` as one undo step.
    pub fn push_keys_step(&mut self, before: Arc<KeyState>, now: Arc<KeyState>) {
        let step = Step { keys: before, ..self.current_step() };
        self.push_step(step);
        self.keys = now;
    }

    /// How many undo steps there are (to merge the steps of a take).
    pub fn undo_depth(&self) -> usize {
        self.undo.len()
    }

    /// Makes everything since the undo history was `depth` steps deep one
    /// step, back to the keys `keys_before` and the pins, starch and
    /// silhouette before the first of those steps (a take: its drags and
    /// keys are undone at once). No step when nothing changed.
    pub fn merge_steps_since(&mut self, depth: usize, keys_before: Arc<KeyState>) {
        let first = (depth < self.undo.len()).then(|| self.undo.drain(depth..).next()).flatten();
        let before = Step { keys: keys_before, ..first.unwrap_or_else(|| self.current_step()) };
        let now = self.current_step();
        let unchanged = before.pins == now.pins
            && Arc::ptr_eq(&before.stiffness, &now.stiffness)
            && before.mask == now.mask
            && *before.keys == *now.keys;
        if !unchanged {
            self.push_step(before);
        }
    }

    fn push_step(&mut self, step: Step) {
        self.undo.push(step);
        let excess = excess_steps(&self.undo, UNDO_LIMIT, UNDO_STARCH_BYTES);
        self.undo.drain(..excess);
        self.redo.clear();
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    pub fn undo(&mut self) -> bool {
        let Some(step) = self.undo.pop() else { return false };
        let current = self.restore(step);
        self.redo.push(current);
        true
    }

    pub fn redo(&mut self) -> bool {
        let Some(step) = self.redo.pop() else { return false };
        let current = self.restore(step);
        self.undo.push(current);
        true
    }

    /// Puts `step` in force and returns the state it replaced.
    fn restore(&mut self, step: Step) -> Step {
        let pins = std::mem::replace(&mut self.pins, step.pins);
        let stiffness = self.stiffness.clone();
        if !Arc::ptr_eq(&stiffness, &step.stiffness) {
            // Values from an earlier field of this mesh: valid.
            let _ = self.apply_stiffness(step.stiffness);
        }
        let mask = std::mem::replace(&mut self.mask, step.mask);
        if *mask != *self.mask {
            self.mask_changed = true;
        }
        let keys = std::mem::replace(&mut self.keys, step.keys);
        self.pins_replaced();
        Step { pins, stiffness, mask, keys }
    }

    /// The starch of every vertex, in `[0, 1]`.
    pub fn stiffness(&self) -> &[f64] {
        &self.stiffness
    }

    /// Sets the starch field (one value in `[0, 1]` per vertex) as one undo
    /// step. Refactors the solver, or, with [`Self::set_refactor_elsewhere`],
    /// leaves that to be asked for ([`Self::take_refactor_request`]).
    ///
    /// # Errors
    /// The solver's error for a field of the wrong length or bad values
    /// (nothing changes then).
    pub fn set_stiffness(&mut self, field: Vec<f64>) -> Result<(), arap::Error> {
        let before = self.stiffness.clone();
        self.apply_stiffness(field.into())?;
        self.push_step(Step { stiffness: before, ..self.current_step() });
        Ok(())
    }

    /// Sets the starch field of a document just opened (not an undo step).
    ///
    /// # Errors
    /// As [`Self::set_stiffness`].
    pub fn load_stiffness(&mut self, field: Vec<f64>) -> Result<(), arap::Error> {
        self.apply_stiffness(field.into())
    }

    fn apply_stiffness(&mut self, field: Arc<[f64]>) -> Result<(), arap::Error> {
        if self.refactor_elsewhere {
            self.deformer.check_stiffness(&field)?;
            // Back to the solver's own field: nothing to refactor.
            let lags = *field != *self.deformer.stiffness();
            (self.solver_lags, self.refactor_wanted) = (lags, lags);
            self.stiffness = field;
            return Ok(());
        }
        self.deformer.set_stiffness(&field)?;
        self.stiffness = field;
        (self.solver_lags, self.refactor_wanted) = (false, false);
        self.targets_changed();
        Ok(())
    }

    fn pins_replaced(&mut self) {
        self.selected.retain(|&i| i < self.pins.len());
        self.handles_changed();
    }

    /// Adds a pin (after a [`Self::checkpoint`]) and returns its index.
    pub fn add_pin(&mut self, handle: Handle, target: DVec2) -> usize {
        self.pins.push(Pin::new(handle, target));
        self.handles_changed();
        self.pins.len() - 1
    }

    /// Gives the pins at `indices` the kind `kind` (after a
    /// [`Self::checkpoint`]); returns whether any changed. A pin that
    /// becomes a bend pin keeps its target where its point is drawn now.
    pub fn set_kind(&mut self, indices: &BTreeSet<usize>, kind: PinKind) -> bool {
        let mut changed = false;
        for &i in indices {
            let point = self.pin_point(i);
            let Some(pin) = self.pins.get_mut(i) else { continue };
            if pin.kind != kind {
                if let Some(p) = point {
                    pin.target = p;
                }
                pin.kind = kind;
                changed = true;
            }
        }
        if changed {
            self.handles_changed();
        }
        changed
    }

    /// Where pin `i` is drawn: its target when it holds a position, else
    /// (a bend pin) where the solve put its point.
    pub fn pin_point(&self, i: usize) -> Option<DVec2> {
        let pin = self.pins.get(i)?;
        if pin.kind.holds_position() {
            return Some(pin.target);
        }
        let at = pin.handle.position(self.mesh(), &self.positions).ok().filter(|p| p.is_finite());
        Some(at.unwrap_or(pin.target))
    }

    /// What the solver computes (Photoshop's Mode).
    pub fn mode(&self) -> DeformMode {
        self.deformer.mode()
    }

    /// Solves in `mode` from the next update on (no factorisation).
    pub fn set_mode(&mut self, mode: DeformMode) {
        if mode != self.deformer.mode() {
            self.deformer.set_mode(mode);
            self.targets_changed();
        }
    }

    /// The name to show for the document: the picture's file for a picture
    /// (`character.png`), else the mesh's.
    pub fn display_name(&self) -> &str {
        match &self.picture {
            Some(p) => base_name(&p.file.name),
            None => base_name(&self.name),
        }
    }

    /// Whether the wireframe is on when the document opens: only when the
    /// mesh is drawn flat (an untextured mesh), where the edges are the only
    /// way to see its shape; a picture, or a textured mesh, shows its own.
    pub fn wireframe_by_default(&self, has_texture: bool) -> bool {
        self.picture.is_none() && !(has_texture && self.has_uvs())
    }

    /// Removes the pins at `indices` (after a [`Self::checkpoint`]).
    pub fn remove_pins(&mut self, indices: &BTreeSet<usize>) {
        let mut i = 0;
        self.pins.retain(|_| {
            let keep = !indices.contains(&i);
            i += 1;
            keep
        });
        self.selected.clear();
        self.handles_changed();
    }

    /// Moves every pin back to where its point is in the rest mesh (undoable).
    pub fn reset_pose(&mut self) {
        self.checkpoint();
        let rest = self.deformer.mesh().positions();
        for pin in &mut self.pins {
            if let Ok(p) = pin.handle.position(self.deformer.mesh(), rest) {
                pin.target = p;
            }
        }
        self.targets_changed();
    }

    /// Removes every pin (undoable).
    pub fn clear_pins(&mut self) {
        if !self.pins.is_empty() {
            self.checkpoint();
            self.pins.clear();
            self.selected.clear();
            self.handles_changed();
        }
    }

    /// The set of pins changed: factorise before the next solve.
    pub fn handles_changed(&mut self) {
        self.handles_dirty = true;
        self.targets_dirty = true;
        self.solver_broken = false;
    }

    /// Only targets moved: the next update solves again.
    pub fn targets_changed(&mut self) {
        self.targets_dirty = true;
    }

    /// Whether the next [`Self::update`] factorises (slow on big meshes).
    pub fn needs_factorisation(&self) -> bool {
        self.handles_dirty && !self.pins.is_empty()
    }

    /// Whether [`Self::update`] has work to do: targets moved, or the
    /// rigid iterations of the shown pose are not finished.
    pub fn needs_update(&self) -> bool {
        (self.targets_dirty || self.refining) && !self.solver_broken
    }

    /// Whether the shown pose is a rigid-mode pose still being refined.
    pub fn refining(&self) -> bool {
        self.refining && !self.solver_broken
    }

    /// Factorises if the pin set changed and solves if targets moved; else
    /// continues the rigid iterations of the shown pose.
    pub fn update(&mut self) -> Result<(), arap::Error> {
        if !self.needs_update() {
            return Ok(());
        }
        if self.targets_dirty && self.pins.is_empty() {
            // Nothing holds the mesh: it rests.
            self.targets_dirty = false;
            self.handles_dirty = false;
            self.refining = false;
            self.positions.clear();
            self.positions.extend_from_slice(self.deformer.mesh().positions());
            self.inverted = crate::distortion::inverted_count(self.rest(), self.triangles(), &self.positions);
            return Ok(());
        }
        let mut solve_start = Instant::now();
        let factorises = self.needs_factorisation();
        let mut out = std::mem::take(&mut self.positions);
        let result = if self.targets_dirty {
            self.targets_dirty = false;
            if self.handles_dirty {
                self.handles_dirty = false;
                let pins: Vec<arap::Pin> = self.pins.iter().map(Pin::solver_pin).collect();
                let factor_start = Instant::now();
                if let Err(e) = self.deformer.set_pins(&pins) {
                    self.solver_broken = true;
                    self.positions = out;
                    return Err(e);
                }
                self.factor_ms = Some(factor_start.elapsed().as_secs_f64() * 1e3);
            }
            self.targets.clear();
            self.targets.extend(self.pins.iter().map(Pin::solver_target));
            solve_start = Instant::now();
            self.solve_frame(&mut out)
        } else {
            let budget = self.rigid_iteration_ms.map_or(usize::MAX, |ms| iterations_within(RIGID_FRAME_BUDGET_MS, ms));
            self.refine_frame(budget, &mut out)
        };
        if result.is_ok() && out.len() == self.rest().len() {
            self.positions = out;
            // A bend pin goes where the solve puts it: keep its target there
            // (for the fit, the box selection, key frames and the scene).
            for pin in self.pins.iter_mut().filter(|p| !p.kind.holds_position()) {
                if let Ok(p) = pin.handle.position(self.deformer.mesh(), &self.positions)
                    && p.is_finite()
                {
                    pin.target = p;
                }
            }
        } else {
            // Keep showing the last good pose.
            self.refining = false;
            self.positions = self.deformer.mesh().positions().to_vec();
        }
        self.solve_ms = Some(solve_start.elapsed().as_secs_f64() * 1e3);
        if !factorises && result.is_ok() {
            self.drag_ms = self.solve_ms;
        }
        self.inverted = crate::distortion::inverted_count(self.rest(), self.triangles(), &self.positions);
        result
    }

    /// Solves the current targets. In rigid mode on a mesh whose iterations
    /// do not all fit in [`RIGID_FRAME_BUDGET_MS`], the frame gets the two
    /// steps and as many iterations as fit, and the next updates finish
    /// them while the targets hold still (the finished pose is exactly the
    /// one-call solve's, which exports use). Until one iteration has been
    /// timed, a frame does them all.
    fn solve_frame(&mut self, out: &mut Vec<DVec2>) -> Result<(), arap::Error> {
        self.refining = false;
        if self.deformer.mode() != DeformMode::Rigid {
            return self.deformer.solve_pins_into(&self.targets, out);
        }
        let start = Instant::now();
        self.deformer.solve_pins_partly_into(&self.targets, 0, out)?;
        let two_steps_ms = start.elapsed().as_secs_f64() * 1e3;
        let budget = self
            .rigid_iteration_ms
            .map_or(usize::MAX, |ms| iterations_within(RIGID_FRAME_BUDGET_MS - two_steps_ms, ms));
        self.refine_frame(budget, out)
    }

    /// At most `budget` more rigid iterations of the shown pose, timed.
    fn refine_frame(&mut self, budget: usize, out: &mut Vec<DVec2>) -> Result<(), arap::Error> {
        let start = Instant::now();
        let before = self.deformer.rigid_progress().iterations;
        let progress = self.deformer.refine_into(budget, out)?;
        let done = progress.iterations.saturating_sub(before);
        if done > 0 {
            self.rigid_iteration_ms = Some(start.elapsed().as_secs_f64() * 1e3 / done as f64);
        }
        self.refining = !progress.complete;
        Ok(())
    }

    /// The deformed mesh as OBJ text.
    pub fn export_obj(&self) -> String {
        arap::io::obj::write_obj(&self.obj, &self.positions)
    }

    /// The file name to suggest for an export.
    pub fn export_name(&self) -> String {
        let base = base_name(&self.name);
        let stem = base.strip_suffix(".obj").or_else(|| base.strip_suffix(".OBJ")).unwrap_or(base);
        format!("{}-deformed.obj", if stem.is_empty() { "mesh" } else { stem })
    }

    /// Takes over `old`'s pins and undo history onto this document's mesh,
    /// a new mesh of the same picture: every pin set (current, undo, redo)
    /// goes through [`crate::picture::transfer_pins`], so undo and redo keep
    /// working across a remesh (they change pins, not the density).
    pub fn adopt_pins(&mut self, old: &Document) {
        let mesh = self.deformer.mesh();
        let transfer = |pins: &[Pin]| crate::picture::transfer_pins(old.mesh(), pins, mesh);
        // The starch moves by nearest rest vertex; each field once.
        let nearest = crate::starch::nearest_vertices(old.rest(), mesh.positions());
        // (old field, the same on this mesh)
        let mut fields: Vec<[Arc<[f64]>; 2]> = Vec::new();
        let mut field = |f: &Arc<[f64]>| -> Arc<[f64]> {
            if let Some([_, new]) = fields.iter().find(|[o, _]| Arc::ptr_eq(o, f)) {
                return new.clone();
            }
            let new: Arc<[f64]> = nearest.iter().map(|&v| f.get(v as usize).copied().unwrap_or(0.0)).collect();
            fields.push([f.clone(), new.clone()]);
            new
        };
        let mut step = |s: &Step| Step {
            pins: transfer(&s.pins),
            stiffness: field(&s.stiffness),
            mask: s.mask.clone(),
            keys: s.keys.clone(),
        };
        let current = step(&old.current_step());
        let undo = old.undo.iter().map(&mut step).collect();
        let redo = old.redo.iter().map(&mut step).collect();
        (self.pins, self.undo, self.redo, self.keys) = (current.pins, undo, redo, current.keys);
        // The settings wanted may be ahead of this mesh's (a correction or
        // an undo not yet meshed): then it is meshed again.
        self.mask = current.mask;
        let meshed_with = self.picture.as_ref().map(|p| &p.mask);
        self.mask_changed = old.mask_changed || meshed_with.is_some_and(|m| *m != *self.mask);
        let _ = self.apply_stiffness(current.stiffness);
        self.deformer.set_mode(old.mode());
        self.selected.clear();
        self.handles_changed();
    }

    /// Whether the mesh has texture coordinates.
    pub fn has_uvs(&self) -> bool {
        self.corner_uvs.is_some()
    }

    /// Solves the mesh for `pins` at `targets` into `out` without changing
    /// the pose shown (for key frames and exports). When `pins` are not the
    /// document's own (kinds included), they are factorised for this call,
    /// and the document's pins are factorised again at the next [`Self::update`].
    ///
    /// # Errors
    /// The solver's error for bad pins or targets.
    pub fn solve_pose(
        &mut self,
        pins: &[arap::Pin],
        targets: &[PinTarget],
        out: &mut Vec<DVec2>,
    ) -> Result<(), arap::Error> {
        if pins.is_empty() {
            out.clear();
            out.extend_from_slice(self.rest());
            return Ok(());
        }
        let own = self.pins.len() == pins.len() && self.pins.iter().zip(pins).all(|(p, q)| p.solver_pin() == *q);
        if self.deformer.pins() != pins {
            let result = self.deformer.set_pins(pins);
            // Factorise for the pins again (or for the first time) before the
            // next solve; the shown pose stays valid until then (so that keys
            // placed over many frames do not refactorise twice a frame).
            self.handles_dirty = !(own && result.is_ok());
            result?;
        }
        if targets.len() != pins.len() {
            return Err(arap::Error::TargetCount { expected: pins.len(), got: targets.len() });
        }
        if self.refining {
            // This solve ends the shown pose's rigid frame: solve it again.
            self.targets_dirty = true;
        }
        self.deformer.solve_pins_into(targets, out)
    }
}

#[cfg(test)]
mod tests;
