//! The animation side of the app: the timeline panel, playback, record
//! mode, the incremental export, scene save / open and the autosave. The
//! rules live in egui-free modules ([`crate::timeline`], [`crate::recorder`],
//! [`crate::export`], [`crate::scene`]); this file wires them to the app.

use std::hash::{Hash as _, Hasher as _};
use std::sync::Arc;

use arap::animation::Interpolation;
use arap::{DVec2, Handle};
use eframe::egui::{self, Align2, Color32, FontId, Key, KeyboardShortcut, Modifiers, Pos2, Rect, Sense, Stroke, vec2};
use web_time::Duration;

use super::{App, Gesture, Job, JobOutput};
use crate::document::Model;
use crate::export::{DEFAULT_FRAME_SIZE, Drawing, Export, ExportKind, MAX_FRAME_SIDE, Step};
use crate::files::InputFile;
use crate::recorder::{Recorder, Sample};
use crate::scene::{Scene, SceneView};
use crate::state::AnimationSnapshot;
use crate::timeline::{FPS_RANGE, Timeline};
use crate::view::View;

/// Seconds without changes before the scene is autosaved.
const AUTOSAVE_DELAY: f64 = 1.0;
/// Time an export may take per app frame (at least one frame is done).
const EXPORT_BUDGET: Duration = Duration::from_millis(30);
/// Screen distance (points) within which a press on the track grabs a key.
const KEY_GRAB_RADIUS: f32 = 7.0;
/// The flat colour of untextured meshes (as the canvas draws them).
const FLAT_COLOUR: [u8; 4] = [214, 178, 132, 255];

const ANIMATION_HELP: &str = "Space: play / pause; R: record on / off; K: add a key at the cursor\n\
Delete: remove the selected key (else the selected pins); Home: back to the start\n\
G: export an animated GIF; Ctrl+Shift+S: save the scene\n\
Drag on the track: scrub; drag a key: move it in time\n\
While recording, dragging pins is sampled at the frame rate into key frames\n\
A pin added after key frames exist joins every key where its point is in that key's pose;\n\
a removed pin leaves every key";

/// What a press on the track started.
#[derive(Clone, Copy, Debug)]
enum TrackDrag {
    Scrub,
    Key(usize),
}

/// Autosave bookkeeping.
#[derive(Debug, Default)]
struct Autosave {
    /// Fingerprint of the state last seen, and when it changed.
    seen: u64,
    changed_at: Option<f64>,
    /// Fingerprint of the state last saved.
    saved: u64,
    /// How many autosaves succeeded.
    count: u64,
    /// Why the last autosave failed, if it did.
    problem: Option<String>,
}

/// The app's animation state.
#[derive(Debug)]
pub(super) struct Animator {
    pub timeline: Timeline,
    recorder: Option<Recorder>,
    export: Option<Export>,
    frame_size: [u32; 2],
    /// `(timeline revision, time)` the pins were last posed for.
    posed: Option<(u64, f64)>,
    last_tick: Option<f64>,
    track_drag: Option<TrackDrag>,
    /// The texture as decoded (for exports and scenes).
    texture_image: Option<Arc<egui::ColorImage>>,
    /// The texture as PNG, for the texture it was made from.
    texture_png: Option<(usize, Arc<Vec<u8>>)>,
    /// The rest mesh as OBJ text, for the mesh (`App::loads`) it was made from.
    obj_text: Option<(u64, String)>,
    autosave: Autosave,
    scratch: Vec<DVec2>,
}

impl Default for Animator {
    fn default() -> Self {
        Self {
            timeline: Timeline::default(),
            recorder: None,
            export: None,
            frame_size: DEFAULT_FRAME_SIZE,
            posed: None,
            last_tick: None,
            track_drag: None,
            texture_image: None,
            texture_png: None,
            obj_text: None,
            autosave: Autosave::default(),
            scratch: Vec::new(),
        }
    }
}

impl Animator {
    /// A new mesh is open: its animation starts empty.
    pub fn mesh_opened(&mut self, texture: Option<&egui::ColorImage>) {
        self.timeline = Timeline::default();
        self.recorder = None;
        self.export = None;
        self.posed = None;
        self.track_drag = None;
        self.texture_image = texture.map(|t| Arc::new(t.clone()));
        self.texture_png = None;
    }

    /// The mesh got a texture.
    pub fn texture_loaded(&mut self, texture: &egui::ColorImage) {
        self.texture_image = Some(Arc::new(texture.clone()));
        self.texture_png = None;
    }

    fn store(&mut self, sample: Sample, handles: &[Handle]) -> Result<(), String> {
        if let Some(after) = sample.replaces_after {
            self.timeline.clear_between(after, sample.time);
        }
        self.timeline.add_key(sample.time, handles, &sample.targets).map(|_| ())
    }

    /// The texture as PNG bytes (encoded once per texture).
    fn texture_png(&mut self) -> Result<Option<Arc<Vec<u8>>>, String> {
        let Some(image) = &self.texture_image else { return Ok(None) };
        let id = Arc::as_ptr(image) as usize;
        if let Some((cached, png)) = &self.texture_png
            && *cached == id
        {
            return Ok(Some(png.clone()));
        }
        let png = Arc::new(arap::picture::encode_png(&rgba_image(image)?).map_err(|e| e.to_string())?);
        self.texture_png = Some((id, png.clone()));
        Ok(Some(png))
    }
}

/// An egui image (premultiplied) as a straight-alpha RGBA picture.
fn rgba_image(image: &egui::ColorImage) -> Result<image::RgbaImage, String> {
    let [w, h] = image.size;
    let raw: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_srgba_unmultiplied()).collect();
    image::RgbaImage::from_raw(w as u32, h as u32, raw).ok_or_else(|| "the texture has a bad size".into())
}

fn snap(time: f64, fps: f64) -> f64 {
    ((time * fps).round() / fps).max(0.0)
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

    /// Opens a scene file (dropped, picked or autosaved) as a job.
    pub(super) fn open_scene_file(&mut self, ctx: &egui::Context, file: InputFile) {
        let label = format!("Opening {}...", crate::files::base_name(&file.name));
        let job: Job = Box::new(move || JobOutput::Scene(crate::scene::open(&file).map(Box::new)));
        self.jobs.spawn(label, job, ctx, self.frames);
    }

    /// A scene's mesh is ready: open it with the scene's pins, keys and view.
    pub(super) fn apply_scene(&mut self, ctx: &egui::Context, model: Model, scene: Scene) {
        self.open_model(ctx, model);
        if let Some(doc) = &mut self.doc {
            doc.pins = scene.pins;
            doc.handles_changed();
        }
        self.anim.timeline = scene.timeline;
        self.anim.posed = None;
        self.show_wireframe = scene.view.wireframe;
        self.show_texture = scene.view.texture;
        self.show_pins = scene.view.pins;
        if let Some((center, scale)) = scene.view.camera {
            self.view = View { center, scale };
            self.needs_fit = false;
        }
    }

    /// The current work as a scene file.
    fn scene_json(&mut self) -> Result<String, String> {
        let texture_png = self.anim.texture_png()?;
        let doc = self.doc.as_ref().ok_or("no mesh is open")?;
        if self.anim.obj_text.as_ref().is_none_or(|(loads, _)| *loads != self.loads) {
            self.anim.obj_text = Some((self.loads, arap::io::obj::write_obj(&doc.obj, doc.rest())));
        }
        let obj = self.anim.obj_text.as_ref().map(|(_, text)| text.clone()).unwrap_or_default();
        let scene = Scene {
            mesh_name: crate::files::base_name(&doc.name).to_string(),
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
        };
        Ok(scene.to_json())
    }

    fn save_scene(&mut self) {
        match self.scene_json() {
            Ok(json) => {
                let stem = self.doc.as_ref().map_or("scene".to_string(), |d| file_stem(&d.name));
                self.platform.save_file(format!("{stem}.arap.json"), json.into_bytes(), self.messenger.clone());
            }
            Err(e) => self.error = Some(format!("cannot save the scene: {e}")),
        }
    }

    fn add_key(&mut self) {
        let Some(doc) = &self.doc else { return };
        if doc.pins.is_empty() {
            self.error = Some("pin the mesh first: a key frame holds the pins' positions".into());
            return;
        }
        let handles: Vec<Handle> = doc.pins.iter().map(|p| p.handle).collect();
        let targets: Vec<DVec2> = doc.pins.iter().map(|p| p.target).collect();
        let timeline = &mut self.anim.timeline;
        match timeline.add_key(timeline.time(), &handles, &targets) {
            // The pins are at this key already: nothing to pose.
            Ok(_) => self.anim.posed = Some((timeline.revision(), timeline.time())),
            Err(e) => self.error = Some(format!("cannot add a key frame: {e}")),
        }
    }

    fn toggle_record(&mut self, ctx: &egui::Context) {
        if let Some(mut recorder) = self.anim.recorder.take() {
            let handles: Vec<Handle> = self.anim.timeline.handles().to_vec();
            for sample in recorder.stop() {
                if let Err(e) = self.anim.store(sample, &handles) {
                    self.error = Some(format!("recording: {e}"));
                }
            }
            self.info = Some((format!("recorded {} key frames", recorder.samples()), ctx.input(|i| i.time)));
            self.anim.posed = None;
        } else {
            self.anim.timeline.playing = false;
            self.anim.recorder = Some(Recorder::new(self.anim.timeline.fps(), self.anim.timeline.time()));
        }
    }

    fn start_export(&mut self, kind: ExportKind) {
        if self.anim.export.is_some() {
            return;
        }
        let Some(doc) = &self.doc else { return };
        let Some(animation) = self.anim.timeline.animation().cloned() else {
            self.error = Some("add key frames first: the export runs from the first key to the last".into());
            return;
        };
        let drawing = if kind.draws() {
            match self.export_drawing() {
                Ok(d) => Some(d),
                Err(e) => {
                    self.error = Some(format!("export: {e}"));
                    return;
                }
            }
        } else {
            None
        };
        let obj = (kind == ExportKind::ObjFrames).then(|| doc.obj.clone());
        let t = &self.anim.timeline;
        match Export::new(kind, &file_stem(&doc.name), animation, t.interpolation, t.fps(), drawing, obj) {
            Ok(export) => {
                self.anim.timeline.playing = false;
                self.anim.export = Some(export);
            }
            Err(e) => self.error = Some(format!("export: {e}")),
        }
    }

    /// Frames show what the canvas shows, fitted to the frame size, with the
    /// texture when it is shown, else in the mesh's flat colour.
    fn export_drawing(&self) -> Result<Drawing, String> {
        let doc = self.doc.as_ref().ok_or("no mesh is open")?;
        let [w, h] = self.anim.frame_size;
        let lo = self.view.to_mesh(self.canvas, self.canvas.left_bottom());
        let hi = self.view.to_mesh(self.canvas, self.canvas.right_top());
        let view = arap::picture::View::fit(lo.min(hi), lo.max(hi), w, h);
        let n = doc.mesh().vertex_count();
        match (&doc.corner_uvs, &self.anim.texture_image, self.show_texture) {
            (Some(uvs), Some(image), true) => {
                // egui's texture coordinates have v down; the renderer's v is up.
                let uvs: Vec<[DVec2; 3]> =
                    uvs.iter().map(|c| c.map(|p| DVec2::new(f64::from(p.x), 1.0 - f64::from(p.y)))).collect();
                Drawing::new(n, doc.triangles(), &uvs, rgba_image(image)?, view, [w, h])
            }
            _ => Drawing::flat(n, doc.triangles(), FLAT_COLOUR, view, [w, h]),
        }
    }

    /// Brings the key frames in line with the pins (see [`Timeline::sync_handles`]).
    fn sync_keys(&mut self) {
        let Some(doc) = self.doc.as_mut() else { return };
        if self.anim.timeline.handles().len() == doc.pins.len()
            && self.anim.timeline.handles().iter().zip(&doc.pins).all(|(h, p)| *h == p.handle)
        {
            return;
        }
        let handles: Vec<Handle> = doc.pins.iter().map(|p| p.handle).collect();
        let current: Vec<(Handle, DVec2)> = doc.pins.iter().map(|p| (p.handle, p.target)).collect();
        let old = self.anim.timeline.handles().to_vec();
        let mut pose = Vec::new();
        let mut failure = None;
        self.anim.timeline.sync_handles(&handles, |key, handle| {
            let fallback = current.iter().find(|(h, _)| *h == handle).map_or(DVec2::ZERO, |(_, t)| *t);
            match doc.solve_pose(&old, &key.targets, &mut pose) {
                Ok(()) => handle.position(doc.mesh(), &pose).unwrap_or(fallback),
                Err(e) => {
                    failure = Some(e);
                    fallback
                }
            }
        });
        if let Some(e) = failure {
            self.error = Some(format!("the new pin's key positions: {e}"));
        }
    }

    /// Every frame, before the solve: keys follow the pins, recording,
    /// playback, posing from the timeline, the export and the autosave.
    pub(super) fn animation_frame(&mut self, ctx: &egui::Context) {
        let now = ctx.input(|i| i.time);
        // Long gaps (a hidden tab) do not jump the playback.
        let dt = self.anim.last_tick.map_or(0.0, |t| (now - t).clamp(0.0, 0.25));
        self.anim.last_tick = Some(now);
        if ctx
            .input(|i| i.pointer.primary_pressed() && i.pointer.press_origin().is_some_and(|p| self.canvas.contains(p)))
        {
            self.anim.timeline.selected = None;
        }
        self.sync_keys();
        let dragging = matches!(self.gesture, Gesture::DragPins { .. });
        let Some(doc) = self.doc.as_mut() else { return };

        if let Some(recorder) = &mut self.anim.recorder {
            let handles: Vec<Handle> = doc.pins.iter().map(|p| p.handle).collect();
            let targets: Vec<DVec2> = doc.pins.iter().map(|p| p.target).collect();
            let samples = recorder.tick(now, dragging, &targets);
            let time = recorder.time(now);
            for sample in samples {
                if let Err(e) = self.anim.store(sample, &handles) {
                    self.error = Some(format!("recording: {e}"));
                }
            }
            if let Some(t) = time {
                self.anim.timeline.set_time(t);
            }
            ctx.request_repaint();
        } else if self.anim.timeline.playing {
            self.anim.timeline.advance(dt);
            ctx.request_repaint();
        }

        // Pose the pins from the timeline when the cursor or the keys changed
        // (not under a drag or a recording: the user is posing then).
        let state = (self.anim.timeline.revision(), self.anim.timeline.time());
        if self.anim.posed != Some(state) {
            if !dragging
                && self.anim.recorder.is_none()
                && self.anim.timeline.targets_now(&mut self.anim.scratch)
                && self.anim.scratch.len() == doc.pins.len()
            {
                for (pin, target) in doc.pins.iter_mut().zip(&self.anim.scratch) {
                    pin.target = *target;
                }
                doc.targets_changed();
            }
            self.anim.posed = Some(state);
        }

        if let Some(export) = &mut self.anim.export {
            let handles = export.handles().to_vec();
            let mut solve = |targets: &[DVec2], out: &mut Vec<DVec2>| {
                doc.solve_pose(&handles, targets, out).map_err(|e| e.to_string())
            };
            match export.step(EXPORT_BUDGET, &mut solve) {
                Ok(Step::Running) => ctx.request_repaint(),
                Ok(Step::Done { name, bytes, frames, seconds }) => {
                    self.anim.export = None;
                    let note = format!("exported {frames} frames in {seconds:.1} s: {name}");
                    self.platform.save_file(name, bytes, self.messenger.clone());
                    self.info = Some((note, now));
                }
                Err(e) => {
                    self.anim.export = None;
                    self.error = Some(format!("export: {e}"));
                }
            }
        }
        self.autosave_tick(ctx, now, dragging);
    }

    /// A cheap digest of what a scene saves, to notice changes.
    fn fingerprint(&self) -> u64 {
        let mut hash = std::collections::hash_map::DefaultHasher::new();
        self.loads.hash(&mut hash);
        self.anim.timeline.revision().hash(&mut hash);
        self.anim.timeline.time().to_bits().hash(&mut hash);
        (self.show_wireframe, self.show_texture, self.show_pins).hash(&mut hash);
        (self.view.center.x.to_bits(), self.view.center.y.to_bits(), self.view.scale.to_bits()).hash(&mut hash);
        self.anim.texture_image.as_ref().map(|t| Arc::as_ptr(t) as usize).hash(&mut hash);
        if let Some(doc) = &self.doc {
            for pin in &doc.pins {
                match pin.handle {
                    Handle::Vertex(v) => v.hash(&mut hash),
                    Handle::Point { triangle, bary } => (triangle, bary.map(f64::to_bits)).hash(&mut hash),
                }
                (pin.target.x.to_bits(), pin.target.y.to_bits()).hash(&mut hash);
            }
        }
        hash.finish()
    }

    fn autosave_tick(&mut self, ctx: &egui::Context, now: f64, dragging: bool) {
        if !self.platform.autosaves()
            || self.jobs.running > 0
            || dragging
            || self.anim.timeline.playing
            || self.anim.recorder.is_some()
            || self.anim.export.is_some()
        {
            return;
        }
        let fingerprint = self.fingerprint();
        let autosave = &mut self.anim.autosave;
        if fingerprint != autosave.seen {
            autosave.seen = fingerprint;
            autosave.changed_at = Some(now);
        }
        let Some(changed_at) = autosave.changed_at else { return };
        if now - changed_at < AUTOSAVE_DELAY {
            ctx.request_repaint_after(Duration::from_millis(250));
            return;
        }
        autosave.changed_at = None;
        if fingerprint == autosave.saved {
            return;
        }
        autosave.saved = fingerprint;
        let result = self.scene_json().and_then(|json| self.platform.autosave(&json));
        let autosave = &mut self.anim.autosave;
        match result {
            Ok(()) => {
                autosave.count += 1;
                autosave.problem = None;
            }
            Err(e) => {
                if autosave.problem.as_ref() != Some(&e) {
                    self.info = Some((e.clone(), now));
                }
                autosave.problem = Some(e);
            }
        }
    }

    /// Keys of the timeline; runs before the app's own shortcuts so that
    /// Delete removes a selected key before it removes pins.
    pub(super) fn animation_shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |m: Modifiers, k: Key| ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(m, k)));
        if pressed(Modifiers::COMMAND | Modifiers::SHIFT, Key::S) {
            self.save_scene();
        }
        if pressed(Modifiers::NONE, Key::Space) {
            self.anim.timeline.toggle_play();
        }
        if pressed(Modifiers::NONE, Key::R) {
            self.toggle_record(ctx);
        }
        if pressed(Modifiers::NONE, Key::K) {
            self.add_key();
        }
        if pressed(Modifiers::NONE, Key::G) {
            self.start_export(ExportKind::Gif);
        }
        if pressed(Modifiers::NONE, Key::Home) {
            let start = self.anim.timeline.range().map_or(0.0, |(s, _)| s);
            self.anim.timeline.set_time(start);
        }
        if let Some(k) = self.anim.timeline.selected
            && (pressed(Modifiers::NONE, Key::Delete) || pressed(Modifiers::NONE, Key::Backspace))
        {
            self.anim.timeline.delete_key(k);
        }
    }

    /// The timeline panel: transport, keys, settings, export, scene.
    pub(super) fn timeline_panel(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let has_doc = self.doc.is_some();
        ui.add_space(2.0);
        ui.horizontal_wrapped(|ui| {
            let timeline = &mut self.anim.timeline;
            let has_keys = !timeline.is_empty();
            let play_label = if timeline.playing { "Pause" } else { "Play" };
            if ui.add_enabled(has_keys, egui::Button::new(play_label)).on_hover_text("Space").clicked() {
                timeline.toggle_play();
            }
            if ui.button("|<").on_hover_text("Back to the start - Home").clicked() {
                let start = timeline.range().map_or(0.0, |(s, _)| s);
                timeline.set_time(start);
            }
            let recording = self.anim.recorder.is_some();
            let label = match &self.anim.recorder {
                Some(r) if r.started() => "Stop recording",
                Some(_) => "Recording: drag a pin",
                None => "Record",
            };
            let record = egui::Button::new(label).fill(if recording {
                Color32::from_rgb(170, 30, 30)
            } else {
                ui.visuals().widgets.inactive.bg_fill
            });
            if ui
                .add_enabled(has_doc, record)
                .on_hover_text("R: while on, dragging pins is recorded as key frames")
                .clicked()
            {
                self.toggle_record(&ctx);
            }
            if ui.add_enabled(has_doc, egui::Button::new("Add key")).on_hover_text("K").clicked() {
                self.add_key();
            }
            let timeline = &mut self.anim.timeline;
            if ui
                .add_enabled(timeline.selected.is_some(), egui::Button::new("Delete key"))
                .on_hover_text("Delete")
                .clicked()
                && let Some(k) = timeline.selected
            {
                timeline.delete_key(k);
            }
            if ui.add_enabled(has_keys, egui::Button::new("Clear keys")).clicked() {
                timeline.clear();
            }
            ui.separator();
            let mut looping = timeline.looping;
            if ui.checkbox(&mut looping, "Loop").changed() {
                timeline.set_looping(looping);
            }
            let mut interpolation = timeline.interpolation;
            egui::ComboBox::from_id_salt("interpolation")
                .selected_text(match interpolation {
                    Interpolation::CatmullRom => "Catmull-Rom",
                    Interpolation::Linear => "Linear",
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut interpolation, Interpolation::CatmullRom, "Catmull-Rom");
                    ui.selectable_value(&mut interpolation, Interpolation::Linear, "Linear");
                });
            timeline.set_interpolation(interpolation);
            let mut fps = timeline.fps();
            if ui
                .add(
                    egui::DragValue::new(&mut fps)
                        .range(FPS_RANGE.0..=FPS_RANGE.1)
                        .speed(0.2)
                        .fixed_decimals(0)
                        .suffix(" fps"),
                )
                .changed()
            {
                timeline.set_fps(fps.round());
            }
            ui.label(format!("{:.2} s", timeline.time()));
            ui.label(format!("{} keys", timeline.keys().len()));
            ui.separator();

            match &self.anim.export {
                Some(export) => {
                    let (done, all) = export.progress();
                    let text = format!("Exporting {}: {done} / {all}", export.kind().label());
                    ui.add(egui::ProgressBar::new(done as f32 / all.max(1) as f32).text(text).desired_width(220.0));
                    if ui.button("Cancel").clicked() {
                        self.anim.export = None;
                        self.info = Some(("export cancelled".into(), ctx.input(|i| i.time)));
                    }
                }
                None => {
                    ui.label("Export");
                    for kind in [ExportKind::Gif, ExportKind::PngFrames, ExportKind::ObjFrames] {
                        let hover =
                            if kind == ExportKind::Gif { "G: an animated GIF" } else { "a ZIP of one file per frame" };
                        if ui.add_enabled(has_keys, egui::Button::new(kind.label())).on_hover_text(hover).clicked() {
                            self.start_export(kind);
                        }
                    }
                    let [w, h] = &mut self.anim.frame_size;
                    ui.add(egui::DragValue::new(w).range(1..=MAX_FRAME_SIDE)).on_hover_text("frame width (px)");
                    ui.label("x");
                    ui.add(egui::DragValue::new(h).range(1..=MAX_FRAME_SIDE)).on_hover_text("frame height (px)");
                }
            }
            ui.separator();
            if ui.add_enabled(has_doc, egui::Button::new("Save scene")).on_hover_text("Ctrl+Shift+S").clicked() {
                self.save_scene();
            }
            if ui.button("Open scene...").on_hover_text("Open an .arap.json scene (or drop it)").clicked() {
                self.open_dialog();
            }
            if let Some(problem) = &self.anim.autosave.problem {
                ui.colored_label(Color32::from_rgb(255, 190, 90), "not autosaved").on_hover_text(problem);
            }
            ui.label("?").on_hover_text(ANIMATION_HELP);
        });
        self.track(ui);
    }

    /// The track: a time ruler, key markers and the cursor.
    fn track(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(vec2(ui.available_width(), 34.0), Sense::click_and_drag());
        let timeline = &mut self.anim.timeline;
        let fps = timeline.fps();
        let last = timeline.range().map_or(0.0, |(_, end)| end);
        let span = (last * 1.15 + 0.5).max(timeline.time() + 0.5).max(5.0);
        let inner = rect.shrink2(vec2(10.0, 0.0));
        let x_of = |t: f64| inner.left() + (t / span) as f32 * inner.width();
        let t_of = |x: f32| f64::from((x - inner.left()) / inner.width().max(1.0)) * span;
        let key_at = |timeline: &Timeline, pos: Pos2| {
            timeline
                .keys()
                .iter()
                .enumerate()
                .map(|(k, key)| (k, (x_of(key.time) - pos.x).abs()))
                .filter(|(_, d)| *d <= KEY_GRAB_RADIUS)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| k)
        };

        if response.drag_started()
            && let Some(origin) = ui.input(|i| i.pointer.press_origin())
        {
            match key_at(timeline, origin) {
                Some(k) => {
                    timeline.selected = Some(k);
                    self.anim.track_drag = Some(TrackDrag::Key(k));
                }
                None => {
                    timeline.playing = false;
                    self.anim.track_drag = Some(TrackDrag::Scrub);
                }
            }
        }
        if response.dragged()
            && let Some(pos) = response.interact_pointer_pos()
        {
            let t = snap(t_of(pos.x), fps);
            match self.anim.track_drag {
                Some(TrackDrag::Key(k)) => {
                    let k = timeline.move_key(k, t);
                    self.anim.track_drag = Some(TrackDrag::Key(k));
                    timeline.set_time(timeline.keys()[k].time);
                }
                Some(TrackDrag::Scrub) => timeline.set_time(t),
                None => {}
            }
        }
        if response.drag_stopped() {
            self.anim.track_drag = None;
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            match key_at(timeline, pos) {
                Some(k) => {
                    timeline.selected = Some(k);
                    timeline.set_time(timeline.keys()[k].time);
                }
                None => {
                    timeline.selected = None;
                    timeline.set_time(snap(t_of(pos.x), fps));
                }
            }
        }

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 3.0, Color32::from_rgb(30, 32, 37));
        let mid = rect.center().y;
        let step = if span > 30.0 { 5.0 } else { 1.0 };
        let mut t = 0.0;
        while t <= span {
            let x = x_of(t);
            painter.line_segment(
                [Pos2::new(x, rect.top()), Pos2::new(x, rect.top() + 6.0)],
                Stroke::new(1.0, Color32::GRAY),
            );
            painter.text(
                Pos2::new(x + 2.0, rect.top() + 6.0),
                Align2::LEFT_TOP,
                format!("{t:.0}s"),
                FontId::proportional(10.0),
                Color32::GRAY,
            );
            t += step;
        }
        if let Some((start, end)) = timeline.range() {
            let band = Rect::from_x_y_ranges(x_of(start)..=x_of(end), (mid + 2.0)..=(mid + 4.0));
            painter.rect_filled(band, 0.0, Color32::from_rgb(70, 90, 120));
        }
        let key_y = mid + 6.0;
        for (k, key) in timeline.keys().iter().enumerate() {
            let c = Pos2::new(x_of(key.time), key_y);
            let r = 5.0;
            let colour = if timeline.selected == Some(k) {
                Color32::from_rgb(255, 150, 40)
            } else {
                Color32::from_rgb(255, 214, 10)
            };
            painter.add(egui::Shape::convex_polygon(
                vec![c + vec2(0.0, -r), c + vec2(r, 0.0), c + vec2(0.0, r), c + vec2(-r, 0.0)],
                colour,
                Stroke::new(1.0, Color32::BLACK),
            ));
        }
        let cursor_colour = if self.anim.recorder.is_some() { Color32::from_rgb(255, 60, 60) } else { Color32::WHITE };
        let x = x_of(timeline.time());
        painter.line_segment([Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())], Stroke::new(2.0, cursor_colour));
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
            export_progress: self.anim.export.as_ref().map(Export::progress),
            autosaves: self.anim.autosave.count,
        };
    }
}

/// A file name without its directory and `.obj` (or other) extension.
fn file_stem(name: &str) -> String {
    let base = crate::files::base_name(name);
    let stem = base.rsplit_once('.').map_or(base, |(stem, _)| stem);
    if stem.is_empty() { "mesh".into() } else { stem.to_string() }
}
