//! The open document: the mesh, its pins, the undo history and the solver.

use std::collections::BTreeSet;

use arap::io::obj::ObjMesh;
use arap::{Deformer, Handle};
use eframe::egui::Pos2;
use glam::DVec2;
use web_time::Instant;

use crate::input::base_name;
use crate::model::Model;
use crate::picture::PictureSource;
use crate::pin::Pin;

/// The most undo steps kept.
const UNDO_LIMIT: usize = 500;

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
    undo: Vec<Vec<Pin>>,
    redo: Vec<Vec<Pin>>,
    handles_dirty: bool,
    targets_dirty: bool,
    /// The last factorisation failed: no solves until the pins change.
    solver_broken: bool,
    targets: Vec<DVec2>,
    /// Duration of the last solve, in milliseconds.
    pub solve_ms: Option<f64>,
    /// Duration of the last factorisation (`set_handles`), in milliseconds.
    pub factor_ms: Option<f64>,
    /// Duration of the load and precomputation, in milliseconds.
    pub prepare_ms: f64,
    /// The picture the mesh was made from, for picture documents.
    pub picture: Option<PictureSource>,
}

impl Document {
    pub fn new(model: Model) -> Self {
        let positions = model.deformer.mesh().positions().to_vec();
        Self {
            name: model.name,
            obj: model.obj,
            deformer: model.deformer,
            edges: model.edges,
            corner_uvs: model.corner_uvs,
            positions,
            pins: Vec::new(),
            selected: BTreeSet::new(),
            undo: Vec::new(),
            redo: Vec::new(),
            handles_dirty: false,
            targets_dirty: false,
            solver_broken: false,
            targets: Vec::new(),
            solve_ms: None,
            factor_ms: None,
            prepare_ms: model.prepare_ms,
            picture: model.picture,
        }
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
        self.undo.push(pins);
        if self.undo.len() > UNDO_LIMIT {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    pub fn undo(&mut self) -> bool {
        let Some(pins) = self.undo.pop() else { return false };
        self.redo.push(std::mem::replace(&mut self.pins, pins));
        self.pins_replaced();
        true
    }

    pub fn redo(&mut self) -> bool {
        let Some(pins) = self.redo.pop() else { return false };
        self.undo.push(std::mem::replace(&mut self.pins, pins));
        self.pins_replaced();
        true
    }

    fn pins_replaced(&mut self) {
        self.selected.retain(|&i| i < self.pins.len());
        self.handles_changed();
    }

    /// Adds a pin (after a [`Self::checkpoint`]) and returns its index.
    pub fn add_pin(&mut self, handle: Handle, target: DVec2) -> usize {
        self.pins.push(Pin { handle, target });
        self.handles_changed();
        self.pins.len() - 1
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

    /// Whether [`Self::update`] has work to do.
    pub fn needs_update(&self) -> bool {
        self.targets_dirty && !self.solver_broken
    }

    /// Factorises if the pin set changed and solves if targets moved.
    pub fn update(&mut self) -> Result<(), arap::Error> {
        if !self.needs_update() {
            return Ok(());
        }
        self.targets_dirty = false;
        if self.pins.is_empty() {
            self.positions.clear();
            self.positions.extend_from_slice(self.deformer.mesh().positions());
            self.handles_dirty = false;
            return Ok(());
        }
        if self.handles_dirty {
            self.handles_dirty = false;
            let handles: Vec<Handle> = self.pins.iter().map(|p| p.handle).collect();
            let start = Instant::now();
            if let Err(e) = self.deformer.set_handles(&handles) {
                self.solver_broken = true;
                return Err(e);
            }
            self.factor_ms = Some(start.elapsed().as_secs_f64() * 1e3);
        }
        self.targets.clear();
        self.targets.extend(self.pins.iter().map(|p| p.target));
        let start = Instant::now();
        let mut out = std::mem::take(&mut self.positions);
        let result = self.deformer.solve_into(&self.targets, &mut out);
        if result.is_ok() && out.len() == self.rest().len() {
            self.positions = out;
        } else {
            // Keep showing the last good pose.
            self.positions = self.deformer.mesh().positions().to_vec();
        }
        self.solve_ms = Some(start.elapsed().as_secs_f64() * 1e3);
        result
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
        let (pins, undo, redo) = (
            transfer(&old.pins),
            old.undo.iter().map(|pins| transfer(pins)).collect(),
            old.redo.iter().map(|pins| transfer(pins)).collect(),
        );
        (self.pins, self.undo, self.redo) = (pins, undo, redo);
        self.selected.clear();
        self.handles_changed();
    }

    /// Whether the mesh has texture coordinates.
    pub fn has_uvs(&self) -> bool {
        self.corner_uvs.is_some()
    }

    /// Solves the mesh for `handles` at `targets` into `out` without
    /// changing the pose shown (for key frames and exports). Handles other
    /// than the pins' are factorised for this call, and the pins' again at
    /// the next [`Self::update`].
    ///
    /// # Errors
    /// The solver's error for bad handles or targets.
    pub fn solve_pose(
        &mut self,
        handles: &[Handle],
        targets: &[DVec2],
        out: &mut Vec<DVec2>,
    ) -> Result<(), arap::Error> {
        if handles.is_empty() {
            out.clear();
            out.extend_from_slice(self.rest());
            return Ok(());
        }
        if self.deformer.handles() != handles {
            let result = self.deformer.set_handles(handles);
            let pins_match =
                self.pins.len() == handles.len() && self.pins.iter().zip(handles).all(|(p, h)| p.handle == *h);
            // Factorise for the pins again (or for the first time) before the next solve.
            self.handles_dirty = !(pins_match && result.is_ok());
            self.targets_dirty = true;
            result?;
        }
        self.deformer.solve_into(targets, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::default_model;

    #[test]
    fn default_model_solves() {
        let model = default_model().unwrap();
        let mut doc = Document::new(model);
        let n = doc.rest().len();
        doc.checkpoint();
        doc.add_pin(Handle::Vertex(0), doc.rest()[0] + DVec2::new(0.5, 0.0));
        doc.update().unwrap();
        assert_eq!(doc.positions.len(), n);
        // One pin: a rigid translation.
        let d = doc.positions[n - 1] - doc.rest()[n - 1];
        assert!((d - DVec2::new(0.5, 0.0)).length() < 1e-6, "{d}");
        assert!(doc.undo());
        doc.update().unwrap();
        assert!(doc.pins.is_empty());
        assert!(doc.positions[0].distance(doc.rest()[0]) < 1e-12);
        assert!(doc.redo());
        assert_eq!(doc.pins.len(), 1);
    }

    #[test]
    fn posing_other_handles_leaves_the_pins_pose_alone() {
        let mut doc = Document::new(default_model().unwrap());
        let (a, b) = (doc.rest()[0], doc.rest()[50]);
        doc.add_pin(Handle::Vertex(0), a);
        doc.add_pin(Handle::Vertex(50), b + DVec2::new(0.4, 0.2));
        doc.update().unwrap();
        let shown = doc.positions.clone();
        // A key's pose with one handle only (as when a pin joins old keys).
        let mut pose = Vec::new();
        doc.solve_pose(&[Handle::Vertex(0)], &[a + DVec2::new(1.0, 0.0)], &mut pose).unwrap();
        assert!((pose[50] - doc.rest()[50] - DVec2::new(1.0, 0.0)).length() < 1e-6, "one handle: a translation");
        assert_eq!(doc.positions, shown, "the shown pose is untouched");
        // The next update factorises for the pins again and gives the same pose.
        assert!(doc.needs_update());
        doc.update().unwrap();
        assert!(doc.positions.iter().zip(&shown).all(|(p, q)| p.distance(*q) < 1e-12));
        // The pins' own handles: no refactorisation, the same solve as update.
        let targets: Vec<DVec2> = doc.pins.iter().map(|p| p.target).collect();
        let handles: Vec<Handle> = doc.pins.iter().map(|p| p.handle).collect();
        doc.solve_pose(&handles, &targets, &mut pose).unwrap();
        assert_eq!(pose, doc.positions);
        assert!(doc.solve_pose(&[Handle::Vertex(1_000_000)], &[a], &mut pose).is_err());
    }
}
