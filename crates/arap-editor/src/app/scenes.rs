//! Scene files wired to the app: open (dropped, picked or the autosave, as
//! a job), save, the autosave a second after each change (where the
//! platform keeps one), and their controls in the timeline panel. The file
//! format is [`crate::scene`]'s.

use std::hash::{Hash as _, Hasher as _};
use std::sync::Arc;

use arap::Handle;
use eframe::egui::{self, Color32};
use web_time::Duration;

use super::App;
use super::export_ui::rgba_image;
use super::jobs::{Job, JobOutput};
use crate::input::{InputFile, base_name, file_stem};
use crate::keys::{Action, tooltip};
use crate::model::Model;
use crate::scene::{Scene, SceneView};
use crate::view::View;

/// Seconds without changes before the scene is autosaved.
const AUTOSAVE_DELAY: f64 = 1.0;

/// Autosave bookkeeping and what a scene keeps from one save to the next.
#[derive(Debug, Default)]
pub(super) struct SceneFiles {
    /// Fingerprint of the state last seen, and when it changed.
    seen: u64,
    changed_at: Option<f64>,
    /// Fingerprint of the state last saved.
    saved: u64,
    /// How many autosaves succeeded.
    pub autosaves: u64,
    /// Why the last autosave failed, if it did.
    problem: Option<String>,
    /// The texture as PNG, for the texture (its address) it was made from.
    texture_png: Option<(usize, Arc<Vec<u8>>)>,
    /// The rest mesh as OBJ text, for the mesh (`App::loads`) it was made from.
    obj_text: Option<(u64, String)>,
}

impl SceneFiles {
    /// The texture changed: its PNG is encoded again at the next save (the
    /// new texture may even have the old one's address).
    pub fn texture_changed(&mut self) {
        self.texture_png = None;
    }
}

impl App {
    /// Restores the web autosave, if any (as a job, after the first frame).
    pub(super) fn restore_autosave(&mut self, ctx: &egui::Context) {
        if !self.platform.autosaves() {
            return;
        }
        if let Some(json) = self.platform.restore_autosave() {
            self.open_scene_file(ctx, InputFile::new("autosave.arap.json", json.into_bytes()));
        }
    }

    /// Opens a scene file (dropped, picked or autosaved) as a job: a small
    /// one at once, a big one read first, its mesh then prepared on the
    /// web's worker (see `mesh_prep.rs`).
    pub(super) fn open_scene_file(&mut self, ctx: &egui::Context, file: InputFile) {
        let name = base_name(&file.name).to_string();
        let label = format!("Opening {name}...");
        let job: Job = if file.bytes.len() < crate::mesh_prep::WORKER_MIN_BYTES {
            Box::new(move || JobOutput::Scene(crate::scene::open(&file).map(Box::new)))
        } else {
            Box::new(move || JobOutput::SceneParsed(crate::scene::parse(&file).map(|scene| Box::new((name, scene)))))
        };
        self.jobs.spawn(label, job, ctx, self.frames);
    }

    /// A scene's mesh is ready: open it with the scene's pins, keys and view.
    pub(super) fn apply_scene(&mut self, ctx: &egui::Context, model: Model, scene: Scene) {
        self.open_model(ctx, model);
        // A picture document's texture is its picture, cut out of its paper
        // as its silhouette settings say: made on the picture worker (a
        // photo's analysis takes seconds), the mesh drawn plain meanwhile.
        if self.texture.is_none()
            && let Some(doc) = &self.doc
            && doc.corner_uvs.is_some()
            && let Some(source) = doc.picture.clone()
        {
            let purpose = crate::picture_ui::Purpose::Retexture;
            self.pictures.start(&*self.platform, &self.messenger, source.file, source.density, source.mask, purpose);
        }
        if let Some(doc) = &mut self.doc {
            doc.pins = scene.pins;
            doc.set_mode(scene.mode);
            if !scene.stiffness.is_empty()
                && let Err(e) = doc.load_stiffness(scene.stiffness)
            {
                self.error = Some(format!("scene starch: {e}"));
            }
            doc.handles_changed();
        }
        self.anim.timeline = scene.timeline;
        if let Some(doc) = &mut self.doc {
            // The scene's keys as they open (not an undo step).
            doc.set_keys(self.anim.timeline.key_state().clone());
        }
        self.anim.posed = None;
        self.show_wireframe = scene.view.wireframe;
        self.show_texture = scene.view.texture;
        self.show_pins = scene.view.pins;
        if let Some((center, scale)) = scene.view.camera {
            self.view = View { center, scale };
            self.needs_fit = false;
        }
    }

    /// The texture as PNG bytes (encoded once per texture).
    fn texture_png(&mut self) -> Result<Option<Arc<Vec<u8>>>, String> {
        let Some(image) = &self.texture_image else { return Ok(None) };
        let id = Arc::as_ptr(image) as usize;
        if let Some((cached, png)) = &self.scenes.texture_png
            && *cached == id
        {
            return Ok(Some(png.clone()));
        }
        let png = Arc::new(arap::picture::encode_png(&rgba_image(image)?).map_err(|e| e.to_string())?);
        self.scenes.texture_png = Some((id, png.clone()));
        Ok(Some(png))
    }

    /// Writes the rest mesh's OBJ text for the scene if the mesh changed
    /// since it was written; whether it did.
    fn refresh_obj_text(&mut self) -> bool {
        let Some(doc) = &self.doc else { return false };
        if self.scenes.obj_text.as_ref().is_some_and(|(loads, _)| *loads == self.loads) {
            return false;
        }
        self.scenes.obj_text = Some((self.loads, arap::io::obj::write_obj(&doc.obj, doc.rest())));
        true
    }

    /// The current work as a scene file.
    fn scene_json(&mut self) -> Result<String, String> {
        if let Some(doc) = self.doc.as_mut() {
            // A scene holds the keys' final positions of new pins.
            crate::key_edits::place_all(doc, &mut self.anim.timeline).map_err(|e| e.to_string())?;
        }
        // A picture document's texture is its picture, which the scene
        // keeps as it came (encoding a 12 MP texture as PNG froze the page
        // for half a second at each autosave).
        let is_picture = self.doc.as_ref().is_some_and(|d| d.picture.is_some());
        let texture_png = if is_picture { None } else { self.texture_png()? };
        self.refresh_obj_text();
        let doc = self.doc.as_ref().ok_or("no mesh is open")?;
        let obj = self.scenes.obj_text.as_ref().map(|(_, text)| text.clone()).unwrap_or_default();
        let scene = Scene {
            mesh_name: base_name(&doc.name).to_string(),
            obj,
            texture_png: texture_png.map(|png| png.to_vec()),
            pins: doc.pins.clone(),
            timeline: self.anim.timeline.clone(),
            view: SceneView {
                wireframe: self.show_wireframe,
                texture: self.show_texture,
                pins: self.show_pins,
                camera: Some((self.view.center, self.view.scale)),
            },
            mode: doc.mode(),
            stiffness: doc.stiffness().to_vec(),
            picture: doc.picture.as_ref().map(|p| crate::scene::ScenePicture {
                name: base_name(&p.file.name).to_string(),
                bytes: p.file.bytes.to_vec(),
                width: p.width,
                height: p.height,
                density: p.density,
                mask: p.mask.clone(),
            }),
        };
        Ok(scene.to_json())
    }

    pub(super) fn save_scene(&mut self) {
        match self.scene_json() {
            Ok(json) => {
                let stem = self.doc.as_ref().map_or("scene".to_string(), |d| file_stem(&d.name));
                self.platform.save_file(format!("{stem}.arap.json"), json.into_bytes(), self.messenger.clone());
            }
            Err(e) => self.error = Some(format!("cannot save the scene: {e}")),
        }
    }

    /// A cheap digest of what a scene saves, to notice changes.
    fn fingerprint(&self) -> u64 {
        let mut hash = std::collections::hash_map::DefaultHasher::new();
        self.loads.hash(&mut hash);
        self.anim.timeline.revision().hash(&mut hash);
        self.anim.timeline.time().to_bits().hash(&mut hash);
        (self.show_wireframe, self.show_texture, self.show_pins).hash(&mut hash);
        (self.view.center.x.to_bits(), self.view.center.y.to_bits(), self.view.scale.to_bits()).hash(&mut hash);
        self.texture_image.as_ref().map(|t| Arc::as_ptr(t) as usize).hash(&mut hash);
        if let Some(doc) = &self.doc {
            for pin in &doc.pins {
                match pin.handle {
                    Handle::Vertex(v) => v.hash(&mut hash),
                    Handle::Point { triangle, bary } => (triangle, bary.map(f64::to_bits)).hash(&mut hash),
                }
                (pin.target.x.to_bits(), pin.target.y.to_bits()).hash(&mut hash);
                (pin.kind, pin.rotation.to_bits(), pin.scale.to_bits()).hash(&mut hash);
            }
            doc.mode().hash(&mut hash);
            doc.stiffness().as_ptr().hash(&mut hash);
        }
        hash.finish()
    }

    /// Autosaves once the work has not changed for [`AUTOSAVE_DELAY`]
    /// (never in the middle of a drag, a playback, a recording or an export).
    pub(super) fn autosave_tick(&mut self, ctx: &egui::Context, now: f64, dragging: bool) {
        if !self.platform.autosaves()
            || self.jobs.running > 0
            || dragging
            || self.anim.timeline.playing
            || self.anim.recorder.is_some()
            || self.anim.timeline.has_pending()
            || self.exporter.export.is_some()
        {
            return;
        }
        let fingerprint = self.fingerprint();
        let files = &mut self.scenes;
        if fingerprint != files.seen {
            files.seen = fingerprint;
            files.changed_at = Some(now);
        }
        let Some(changed_at) = files.changed_at else { return };
        if now - changed_at < AUTOSAVE_DELAY {
            ctx.request_repaint_after(Duration::from_millis(250));
            return;
        }
        if fingerprint == files.saved {
            files.changed_at = None;
            return;
        }
        // A new mesh's OBJ text takes a frame of its own, the save the next
        // (at 100k vertices in wasm each is about 0.1 s).
        if self.refresh_obj_text() {
            ctx.request_repaint();
            return;
        }
        let files = &mut self.scenes;
        files.changed_at = None;
        files.saved = fingerprint;
        let result = self.scene_json().and_then(|json| self.platform.autosave(&json));
        let files = &mut self.scenes;
        match result {
            Ok(()) => {
                files.autosaves += 1;
                files.problem = None;
            }
            Err(e) => {
                if files.problem.as_ref() != Some(&e) {
                    self.info = Some((e.clone(), now));
                }
                files.problem = Some(e);
            }
        }
    }

    /// The scene part of the timeline panel: Save scene, Open scene and a
    /// note when the autosave failed.
    pub(super) fn scene_controls(&mut self, ui: &mut egui::Ui) {
        let mac = Self::mac(ui.ctx());
        let has_doc = self.doc.is_some();
        if ui
            .add_enabled(has_doc, egui::Button::new("Save scene"))
            .on_hover_text(tooltip(Action::SaveScene, mac))
            .clicked()
        {
            self.save_scene();
        }
        if ui.button("Open scene...").on_hover_text("Open an .arap.json scene (or drop it)").clicked() {
            self.open_dialog();
        }
        if let Some(problem) = &self.scenes.problem {
            ui.colored_label(Color32::from_rgb(255, 190, 90), "not autosaved").on_hover_text(problem);
        }
    }
}
