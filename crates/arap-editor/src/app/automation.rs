//! The automation snapshot ([`crate::Snapshot`], served on the web as
//! `globalThis.arapState()`): refreshed at the end of every frame.

use arap::Handle;

use super::App;
use crate::export::Export;
use crate::pick::Hover;
use crate::state::{AnimationSnapshot, PictureState};

impl App {
    /// Publishes what the editor shows (each frame, when hosted with a [`crate::SharedState`]).
    pub(super) fn publish(&self, frame_ms: Option<f64>) {
        let Some(state) = &self.state else { return };
        let mut s = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        s.frames = self.frames;
        s.frame_ms = frame_ms;
        s.drag_frame_ms = self.drag_frame_ms;
        s.error.clone_from(&self.error);
        s.busy = self.jobs.running > 0
            || self.files_reading > 0
            || self.factorise_next_frame
            || self.pictures.is_running()
            || self.meshes.is_running()
            || self.refactors.is_running()
            || self.doc.as_ref().is_some_and(crate::document::Document::starch_pending);
        s.progress = self.pictures.status().or_else(|| self.meshes.status());
        s.picture = self.doc.as_ref().and_then(|doc| {
            let p = doc.picture.as_ref()?;
            let (w, h) = (f64::from(p.width), f64::from(p.height));
            let corner = |x, y| self.view.to_screen(self.canvas, glam::DVec2::new(x, y));
            let (top_left, bottom_right) = (corner(0.0, h), corner(w, 0.0));
            let mask = doc.mask();
            Some(PictureState {
                width: p.width,
                height: p.height,
                density: p.density,
                mask_settings: mask.clone(),
                mesh_ms: self.pictures.last_mesh_ms,
                screen_frame: [top_left.x, top_left.y, bottom_right.x, bottom_right.y],
                mask: p.silhouette.as_ref().map(|s| crate::state::MaskState {
                    source: crate::mask::source_name(s.source),
                    parts: s.parts,
                    inside: s.inside_fraction(),
                    threshold: s.threshold,
                    automatic_threshold: s.automatic_threshold,
                    background: crate::mask::background_name(mask.background),
                    edits: mask.edits.len(),
                }),
            })
        });
        s.welcome = self.welcome;
        s.help = self.show_help;
        let Some(doc) = &self.doc else { return };
        s.vertices.clone_from(&doc.positions);
        if s.mesh_version != self.loads {
            s.mesh_version = self.loads;
            s.rest.clear();
            s.rest.extend_from_slice(doc.rest());
            s.triangles.clear();
            s.triangles.extend_from_slice(doc.triangles());
        }
        s.handles.clear();
        s.handles.extend(doc.pins.iter().map(|p| (p.handle, p.target)));
        s.pin_turns.clear();
        s.pin_turns.extend(doc.pins.iter().map(|p| (p.kind, p.rotation, p.scale)));
        s.selected.clear();
        s.selected.extend(doc.selected.iter().copied());
        s.hovered = match self.hover {
            Hover::Nothing => None,
            Hover::Pin(i) => Some(("pin", i as u32)),
            Hover::Ring(i) => Some(("ring", i as u32)),
            Hover::NewPin(Handle::Vertex(v), _) => Some(("vertex", v)),
            Hover::NewPin(Handle::Point { triangle, .. }, _) => Some(("triangle", triangle)),
        };
        s.mode = doc.mode().name();
        s.load_ms = Some(doc.prepare_ms);
        s.inverted = doc.inverted;
        s.distortion_view = self.show_distortion;
        s.wireframe = self.show_wireframe;
        s.fill = self.gl_fill.as_ref().map_or_else(|| "egui".to_string(), crate::gl_fill::GlFill::describe);
        s.tint = self.gl_tint.as_ref().map_or_else(|| "egui".to_string(), crate::gl_fill::GlFill::describe);
        s.tool = match self.tool {
            super::Tool::Pins => "pins",
            super::Tool::Starch => "starch",
            super::Tool::Mask => "mask",
        };
        let field = doc.stiffness();
        s.starch = (field.iter().copied().fold(0.0, f64::max), field.iter().filter(|&&x| x > 0.0).count());
        s.screen_vertices.clear();
        s.screen_vertices.extend(doc.positions.iter().map(|&p| {
            let q = self.view.to_screen(self.canvas, p);
            [q.x, q.y]
        }));
        s.solve_ms = doc.solve_ms;
    }

    /// Publishes the animation part of the automation snapshot.
    pub(super) fn publish_animation(&self) {
        let Some(state) = &self.state else { return };
        let mut s = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        let t = &self.anim.timeline;
        s.animation = AnimationSnapshot {
            time: t.time(),
            key_times: t.keys().iter().map(|k| k.time).collect(),
            fps: t.fps(),
            playing: t.playing,
            recording: self.anim.recorder.is_some(),
            export_progress: self.exporter.export.as_ref().map(Export::progress),
            autosaves: self.scenes.autosaves,
            onion_keys: self.anim.onion.poses().iter().map(|p| p.key).collect(),
            pending_keys: t.pending_count(),
            track_span: self.anim.track_span,
        };
    }
}
