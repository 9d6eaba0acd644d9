//! The eframe app: toolbar, canvas, status bar.

use std::collections::BTreeSet;

use arap::Handle;
use eframe::egui::{
    self, Align2, Color32, CursorIcon, Event, FontId, Key, KeyboardShortcut, Modifiers, PointerButton, Pos2, Rect,
    Sense, Shape, Stroke, TextureHandle, TextureOptions, vec2,
};
use glam::DVec2;

use crate::document::{self, Document, Model, Pin};
use crate::files::{InputFile, Message, Messenger, Platform};
use crate::geometry;
use crate::picture_ui::{self, PictureUi, Purpose};
use crate::state::SharedState;
use crate::view::View;

mod animation_ui;

/// How the app is hosted.
pub struct EditorOptions {
    /// File dialogs, dropped files and downloads.
    pub platform: Box<dyn Platform>,
    /// Where to publish a [`crate::Snapshot`] every frame (the web host
    /// serves it as `globalThis.arapState()`), if anywhere.
    pub state: Option<SharedState>,
}

impl std::fmt::Debug for EditorOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EditorOptions").field("state", &self.state.is_some()).finish_non_exhaustive()
    }
}

/// Screen radius (points) within which a press grabs a pin.
const PIN_GRAB_RADIUS: f32 = 10.0;
/// Screen radius (points) within which a new pin snaps to a vertex.
const VERTEX_SNAP_RADIUS: f64 = 6.0;
/// Meshes with at least this many vertices show "Factorising..." for a frame
/// before factorising.
const BIG_MESH: usize = 30_000;
/// A factorisation that took longer than this (ms) shows "Factorising..."
/// for a frame before the next one.
const SLOW_FACTOR_MS: f64 = 40.0;
/// Companion files (`.mtl`, textures) remembered for a later `.obj`.
const COMPANION_LIMIT: usize = 16;

/// What a pointer press started.
#[derive(Debug)]
enum Gesture {
    Idle,
    /// Dragging the selected pins.
    DragPins {
        origin: Pos2,
        start: Vec<(usize, DVec2)>,
        before: Vec<Pin>,
        changed: bool,
    },
    /// Panning; a press released without moving clears the selection.
    Pan {
        last: Pos2,
        origin: Pos2,
        clears_selection: bool,
    },
    /// Rubber-band selection of pins.
    BoxSelect {
        origin: Pos2,
        current: Pos2,
    },
    /// Two or more fingers: pan and zoom until they all lift.
    Touch,
}

/// Work that may take longer than a frame.
enum JobOutput {
    Model(Result<Box<Model>, String>),
    Texture(Result<egui::ColorImage, String>),
    /// A file to save: its suggested name and contents.
    Save(String, Result<Vec<u8>, String>),
    /// A scene file's mesh, and the scene (pins, keys, view).
    Scene(Result<Box<(Model, crate::scene::Scene)>, String>),
}

type Job = Box<dyn FnOnce() -> JobOutput + Send>;

/// Runs jobs on a thread natively; on the web, runs each on a later frame
/// (after one frame showed the spinner).
struct Jobs {
    label: Option<String>,
    running: usize,
    #[cfg(not(target_arch = "wasm32"))]
    channel: (std::sync::mpsc::Sender<JobOutput>, std::sync::mpsc::Receiver<JobOutput>),
    #[cfg(target_arch = "wasm32")]
    queued: Vec<(u64, Job)>,
}

impl Jobs {
    fn new() -> Self {
        Self {
            label: None,
            running: 0,
            #[cfg(not(target_arch = "wasm32"))]
            channel: std::sync::mpsc::channel(),
            #[cfg(target_arch = "wasm32")]
            queued: Vec::new(),
        }
    }

    fn spawn(&mut self, label: String, job: Job, ctx: &egui::Context, frame: u64) {
        self.label = Some(label);
        self.running += 1;
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = frame;
            let tx = self.channel.0.clone();
            let ctx = ctx.clone();
            std::thread::spawn(move || {
                let _ = tx.send(job());
                ctx.request_repaint();
            });
        }
        #[cfg(target_arch = "wasm32")]
        {
            self.queued.push((frame, job));
            ctx.request_repaint();
        }
    }

    /// Finished jobs' outputs.
    fn poll(&mut self, frame: u64, ctx: &egui::Context) -> Vec<JobOutput> {
        #[cfg(not(target_arch = "wasm32"))]
        let done: Vec<JobOutput> = {
            let _ = (frame, ctx);
            self.channel.1.try_iter().collect()
        };
        #[cfg(target_arch = "wasm32")]
        let done: Vec<JobOutput> = {
            let (ready, waiting): (Vec<_>, Vec<_>) =
                std::mem::take(&mut self.queued).into_iter().partition(|(f, _)| *f + 1 < frame);
            self.queued = waiting;
            if !self.queued.is_empty() {
                ctx.request_repaint();
            }
            ready.into_iter().map(|(_, job)| job()).collect()
        };
        self.running = self.running.saturating_sub(done.len());
        if self.running == 0 {
            self.label = None;
        }
        done
    }
}

/// The arap editor.
pub struct App {
    platform: Box<dyn Platform>,
    state: Option<SharedState>,
    messenger: Messenger,
    doc: Option<Document>,
    texture: Option<TextureHandle>,
    view: View,
    needs_fit: bool,
    gesture: Gesture,
    show_wireframe: bool,
    show_texture: bool,
    show_pins: bool,
    error: Option<String>,
    info: Option<(String, f64)>,
    jobs: Jobs,
    companions: Vec<InputFile>,
    frames: u64,
    /// How many meshes have been opened (versions the published rest mesh).
    loads: u64,
    /// Set on the frame that shows "Factorising..." before doing it.
    factorise_next_frame: bool,
    canvas: Rect,
    pictures: PictureUi,
    /// The first-visit hint is shown until the first press on the canvas or load.
    welcome: bool,
    /// Pins for the next mesh opened (after a restart).
    restore: Option<crate::Restore>,
    /// Key frames, playback, recording, export and autosave.
    anim: animation_ui::Animator,
}

impl std::fmt::Debug for App {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("App").field("frames", &self.frames).finish_non_exhaustive()
    }
}

impl App {
    /// The app on the default figure.
    pub fn new(cc: &eframe::CreationContext<'_>, options: EditorOptions) -> Self {
        let ctx = cc.egui_ctx.clone();
        ctx.options_mut(|o| o.zoom_with_keyboard = false);
        // The canvas is dark; keep the panels dark too, whatever the system says.
        ctx.set_theme(egui::Theme::Dark);
        let mut app = Self {
            platform: options.platform,
            state: options.state,
            messenger: Messenger::new(ctx.clone()),
            doc: None,
            texture: None,
            view: View::default(),
            needs_fit: true,
            gesture: Gesture::Idle,
            show_wireframe: true,
            show_texture: true,
            show_pins: true,
            error: None,
            info: None,
            jobs: Jobs::new(),
            companions: Vec::new(),
            frames: 0,
            loads: 0,
            factorise_next_frame: false,
            canvas: Rect::NOTHING,
            pictures: PictureUi::default(),
            welcome: true,
            restore: None,
            anim: animation_ui::Animator::default(),
        };
        match document::default_model() {
            Ok(model) => app.open_model(&ctx, model),
            Err(e) => app.error = Some(format!("default figure: {e}")),
        }
        app.restore_autosave(&ctx);
        app
    }

    /// The mailbox through which files and messages reach the app (e.g. the
    /// files named on the command line).
    pub fn messenger(&self) -> Messenger {
        self.messenger.clone()
    }

    fn open_model(&mut self, ctx: &egui::Context, mut model: Model) {
        self.anim.mesh_opened(model.texture.as_ref());
        self.texture =
            model.texture.take().map(|image| ctx.load_texture("mesh-texture", image, TextureOptions::LINEAR));
        if let Some(note) = model.texture_note.take() {
            self.info = Some((note, ctx.input(|i| i.time)));
        }
        self.doc = Some(Document::new(model));
        if let (Some(restore), Some(doc)) = (self.restore.take(), self.doc.as_mut()) {
            crate::restore::apply(doc, &restore);
        }
        self.loads += 1;
        self.needs_fit = true;
        self.gesture = Gesture::Idle;
        self.error = None;
        if self.loads > 1 {
            self.welcome = false;
        }
    }

    /// Replaces a picture document by its mesh at another density, moving
    /// the pins onto it (same image points, same targets), and those of the
    /// undo history too (the remesh itself is not an undo step).
    fn remeshed(&mut self, ctx: &egui::Context, model: Model) {
        let same_picture = |doc: &Document| {
            doc.picture
                .as_ref()
                .zip(model.picture.as_ref())
                .is_some_and(|(a, b)| std::sync::Arc::ptr_eq(&a.file.bytes, &b.file.bytes))
        };
        let Some(old) = self.doc.take_if(|doc| same_picture(doc)) else { return };
        let (view, show_texture) = (self.view, self.show_texture);
        let density = model.picture.as_ref().map_or(0, |p| p.density);
        self.open_model(ctx, model);
        self.view = view;
        self.needs_fit = false;
        self.show_texture = show_texture;
        if let Some(doc) = &mut self.doc {
            doc.adopt_pins(&old);
            let note = format!("density {density}: {} vertices", doc.mesh().vertex_count());
            self.info = Some((note, ctx.input(|i| i.time)));
        }
    }

    fn picture_action(&mut self, ctx: &egui::Context, action: picture_ui::Action) {
        let Some(doc) = &self.doc else { return };
        let Some(source) = doc.picture.clone() else { return };
        match action {
            picture_ui::Action::Remesh(density) => {
                self.pictures.start(&*self.platform, &self.messenger, source.file, density, Purpose::Remesh);
            }
            picture_ui::Action::ExportPng => {
                let (mesh, obj, positions) = (doc.mesh().clone(), doc.obj.clone(), doc.positions.clone());
                let name = crate::picture::export_png_name(&source);
                let job: Job = Box::new(move || {
                    let png = crate::picture::export_png(
                        &source,
                        &mesh,
                        &obj.texcoords,
                        obj.texcoord_triangles.as_deref(),
                        &positions,
                    );
                    JobOutput::Save(name, png)
                });
                self.jobs.spawn("Rendering the PNG...".into(), job, ctx, self.frames);
            }
        }
    }

    fn receive(&mut self, ctx: &egui::Context, message: Message) {
        match message {
            Message::Error(e) => self.error = Some(e),
            Message::Info(text) => self.info = Some((text, ctx.input(|i| i.time))),
            Message::Files(files) => self.receive_files(ctx, files),
            Message::PictureProgress { id, fraction } => self.pictures.progress(id, fraction),
            Message::Picture { id, result } => match self.pictures.finish(id, result) {
                Some((Purpose::Open, Ok(model))) => self.open_model(ctx, model),
                Some((Purpose::Remesh, Ok(model))) => self.remeshed(ctx, model),
                Some((_, Err(e))) => self.error = Some(e),
                None => {}
            },
            Message::Restore(restore) => self.restore = Some(restore),
            Message::Panic(text) => panic!("{text}"),
        }
    }

    fn receive_files(&mut self, ctx: &egui::Context, files: Vec<InputFile>) {
        let mut obj = None;
        let mut scene = None;
        let mut images = Vec::new();
        for file in files {
            match file.extension().as_str() {
                "obj" => obj = obj.or(Some(file)),
                "json" => scene = scene.or(Some(file)),
                "mtl" | "png" | "jpg" | "jpeg" | "gif" => {
                    if document::is_image(&file) {
                        images.push(file.clone());
                    }
                    self.companions.retain(|c| c.base_name() != file.base_name());
                    self.companions.push(file);
                    if self.companions.len() > COMPANION_LIMIT {
                        self.companions.remove(0);
                    }
                }
                _ => {
                    self.error = Some(format!(
                        "{}: not a mesh (.obj), a picture (.png, .jpg, .gif) or a scene (.json)",
                        crate::files::base_name(&file.name)
                    ));
                }
            }
        }
        if let Some(scene) = scene {
            self.pictures.cancel();
            self.open_scene_file(ctx, scene);
        } else if let Some(obj) = obj {
            self.pictures.cancel();
            let companions = self.companions.clone();
            let label = format!("Loading {}...", crate::files::base_name(&obj.name));
            let job: Job = Box::new(move || JobOutput::Model(document::load_model(&obj, &companions).map(Box::new)));
            self.jobs.spawn(label, job, ctx, self.frames);
        } else if let Some(image) = images.pop() {
            let name = crate::files::base_name(&image.name).to_string();
            // A mesh with texture coordinates but no texture yet takes the
            // picture as its texture; otherwise the picture becomes the mesh.
            if self.doc.as_ref().is_some_and(Document::has_uvs) && self.texture.is_none() {
                let job: Job = Box::new(move || JobOutput::Texture(document::decode_image(&image)));
                self.jobs.spawn(format!("Decoding {name}..."), job, ctx, self.frames);
            } else {
                let density = self.restore.as_ref().and_then(|r| r.density).unwrap_or(crate::picture::DEFAULT_DENSITY);
                self.pictures.start(&*self.platform, &self.messenger, image, density, Purpose::Open);
            }
        }
    }

    fn finish_job(&mut self, ctx: &egui::Context, output: JobOutput) {
        match output {
            JobOutput::Model(Ok(model)) => self.open_model(ctx, *model),
            JobOutput::Model(Err(e)) | JobOutput::Texture(Err(e)) => self.error = Some(e),
            JobOutput::Scene(Ok(loaded)) => {
                let (model, scene) = *loaded;
                self.apply_scene(ctx, model, scene);
            }
            JobOutput::Scene(Err(e)) => self.error = Some(e),
            JobOutput::Texture(Ok(image)) => {
                self.anim.texture_loaded(&image);
                self.texture = Some(ctx.load_texture("mesh-texture", image, TextureOptions::LINEAR));
                self.show_texture = true;
                self.error = None;
            }
            JobOutput::Save(name, Ok(bytes)) => self.platform.save_file(name, bytes, self.messenger.clone()),
            JobOutput::Save(_, Err(e)) => self.error = Some(e),
        }
    }

    fn open_dialog(&self) {
        self.platform.open_files(self.messenger.clone());
    }

    fn export(&mut self) {
        if let Some(doc) = &self.doc {
            self.platform.save_file(doc.export_name(), doc.export_obj().into_bytes(), self.messenger.clone());
        }
    }

    fn fit(&mut self) {
        if let Some(doc) = &self.doc {
            let points = doc.positions.iter().copied().chain(doc.pins.iter().map(|p| p.target));
            if let Some((lo, hi)) = geometry::bounds(points) {
                self.view = View::fit(lo, hi, self.canvas);
            }
        }
    }

    /// The scale of a fit of the rest mesh, which bounds the zoom.
    fn fit_scale(&self) -> f64 {
        self.doc.as_ref().map_or(self.view.scale, |doc| {
            let (lo, hi) = doc.mesh().bounds();
            View::fit(lo, hi, self.canvas).scale
        })
    }

    fn undo(&mut self) {
        if let Some(doc) = &mut self.doc {
            doc.undo();
        }
    }

    fn redo(&mut self) {
        if let Some(doc) = &mut self.doc {
            doc.redo();
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let shortcut = |m: Modifiers, k: Key| KeyboardShortcut::new(m, k);
        let cmd_shift = Modifiers::COMMAND | Modifiers::SHIFT;
        let pressed = |s: KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(&s));
        if pressed(shortcut(cmd_shift, Key::Z)) || pressed(shortcut(Modifiers::COMMAND, Key::Y)) {
            self.redo();
        }
        if pressed(shortcut(Modifiers::COMMAND, Key::Z)) {
            self.undo();
        }
        if pressed(shortcut(Modifiers::COMMAND, Key::O)) {
            self.open_dialog();
        }
        // Ctrl+Shift+S is Save scene (animation_ui.rs).
        if pressed(shortcut(Modifiers::COMMAND, Key::E)) {
            self.picture_action(ctx, picture_ui::Action::ExportPng);
        }
        if pressed(shortcut(Modifiers::COMMAND, Key::S)) {
            self.export();
        }
        for (key, up) in [(Key::OpenBracket, false), (Key::CloseBracket, true)] {
            if pressed(shortcut(Modifiers::NONE, key))
                && let Some(density) = self.doc.as_ref().and_then(|doc| self.pictures.stepped_density(doc, up))
            {
                self.picture_action(ctx, picture_ui::Action::Remesh(density));
            }
        }
        if pressed(shortcut(Modifiers::COMMAND, Key::A))
            && let Some(doc) = &mut self.doc
        {
            doc.selected = (0..doc.pins.len()).collect();
        }
        if pressed(shortcut(Modifiers::NONE, Key::F)) {
            self.fit();
        }
        if pressed(shortcut(Modifiers::NONE, Key::W)) {
            self.show_wireframe = !self.show_wireframe;
        }
        if pressed(shortcut(Modifiers::NONE, Key::Escape)) {
            // Escape cancels a picture meshing under way, else clears the selection.
            if self.pictures.is_running() {
                self.pictures.cancel();
            } else if let Some(doc) = &mut self.doc {
                doc.selected.clear();
            }
        }
        if (pressed(shortcut(Modifiers::NONE, Key::Delete)) || pressed(shortcut(Modifiers::NONE, Key::Backspace)))
            && let Some(doc) = &mut self.doc
            && !doc.selected.is_empty()
        {
            let selected = std::mem::take(&mut doc.selected);
            doc.checkpoint();
            doc.remove_pins(&selected);
        }
    }

    fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("arap");
            ui.separator();
            if ui.button("Open...").on_hover_text("Open an .obj (and its texture) - Ctrl+O").clicked() {
                self.open_dialog();
            }
            let has_doc = self.doc.is_some();
            if ui
                .add_enabled(has_doc, egui::Button::new("Export OBJ"))
                .on_hover_text("Save the deformed mesh - Ctrl+S")
                .clicked()
            {
                self.export();
            }
            if let Some(action) = self.pictures.toolbar(ui, self.doc.as_ref()) {
                let ctx = ui.ctx().clone();
                self.picture_action(&ctx, action);
            }
            ui.separator();
            let (can_undo, can_redo, has_pins) =
                self.doc.as_ref().map_or((false, false, false), |d| (d.can_undo(), d.can_redo(), !d.pins.is_empty()));
            if ui.add_enabled(can_undo, egui::Button::new("Undo")).on_hover_text("Ctrl+Z").clicked() {
                self.undo();
            }
            if ui.add_enabled(can_redo, egui::Button::new("Redo")).on_hover_text("Ctrl+Shift+Z").clicked() {
                self.redo();
            }
            if ui
                .add_enabled(has_pins, egui::Button::new("Reset pose"))
                .on_hover_text("Move every pin back to its rest position")
                .clicked()
                && let Some(doc) = &mut self.doc
            {
                doc.reset_pose();
            }
            if ui.add_enabled(has_pins, egui::Button::new("Clear pins")).clicked()
                && let Some(doc) = &mut self.doc
            {
                doc.clear_pins();
            }
            ui.separator();
            if ui.button("Fit").on_hover_text("Fit to view - F").clicked() {
                self.fit();
            }
            ui.checkbox(&mut self.show_wireframe, "Wireframe").on_hover_text("W");
            let has_texture = self.texture.is_some();
            ui.add_enabled(has_texture, egui::Checkbox::new(&mut self.show_texture, "Texture"));
            ui.checkbox(&mut self.show_pins, "Pins");
            ui.separator();
            ui.label("?").on_hover_text(HELP);
        });
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        ui.horizontal_wrapped(|ui| {
            if let Some(label) = &self.jobs.label {
                ui.add(egui::Spinner::new());
                ui.label(label);
                ui.separator();
            } else if self.factorise_next_frame {
                ui.add(egui::Spinner::new());
                ui.label("Factorising...");
                ui.separator();
            }
            if let Some(doc) = &self.doc {
                ui.label(crate::files::base_name(&doc.name));
                ui.separator();
                ui.label(format!("{} vertices", doc.mesh().vertex_count()));
                ui.label(format!("{} triangles", doc.mesh().triangle_count()));
                ui.label(format!("{} pins ({} selected)", doc.pins.len(), doc.selected.len()));
                ui.separator();
                match doc.solve_ms {
                    Some(ms) => ui.label(format!("solve {ms:.2} ms")),
                    None => ui.label("solve -"),
                };
                if let Some(ms) = doc.factor_ms {
                    ui.label(format!("factorise {ms:.1} ms"));
                }
                ui.label(format!("load {:.0} ms", doc.prepare_ms));
            }
            if let Some((text, since)) = &self.info {
                if now - since < 6.0 {
                    ui.separator();
                    ui.label(text);
                } else {
                    self.info = None;
                }
            }
            if let Some(e) = &self.error {
                ui.separator();
                ui.colored_label(Color32::from_rgb(255, 110, 100), format!("Error: {e}"));
                if ui.small_button("x").on_hover_text("Dismiss").clicked() {
                    self.error = None;
                }
            }
        });
    }

    fn pin_at(&self, pos: Pos2) -> Option<usize> {
        let doc = self.doc.as_ref()?;
        let mut best: Option<(usize, f32)> = None;
        for (i, pin) in doc.pins.iter().enumerate() {
            let d = self.view.to_screen(self.canvas, pin.target).distance(pos);
            if d <= PIN_GRAB_RADIUS && best.is_none_or(|(_, bd)| d <= bd) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| i)
    }

    /// The handle for a new pin at the screen point `pos`: the nearest
    /// vertex when it is within a few pixels, else the point of the mesh
    /// there, if any.
    fn handle_at(&self, pos: Pos2) -> Option<(Handle, DVec2)> {
        let doc = self.doc.as_ref()?;
        let p = self.view.to_mesh(self.canvas, pos);
        if let Some((v, dist)) = geometry::nearest_vertex(&doc.positions, p)
            && dist * self.view.scale <= VERTEX_SNAP_RADIUS
        {
            return Some((Handle::Vertex(v), doc.positions[v as usize]));
        }
        let (triangle, bary) = geometry::locate(&doc.positions, doc.triangles(), p)?;
        Some((Handle::Point { triangle, bary }, p))
    }

    fn press(&mut self, pos: Pos2, button: PointerButton, modifiers: Modifiers) {
        self.welcome = false;
        let hit = self.pin_at(pos);
        match button {
            PointerButton::Secondary => {
                if let (Some(i), Some(doc)) = (hit, self.doc.as_mut()) {
                    doc.checkpoint();
                    doc.remove_pins(&BTreeSet::from([i]));
                }
            }
            PointerButton::Middle => {
                self.gesture = Gesture::Pan { last: pos, origin: pos, clears_selection: false };
            }
            PointerButton::Primary => {
                if modifiers.alt {
                    if let (Some(i), Some(doc)) = (hit, self.doc.as_mut()) {
                        doc.checkpoint();
                        doc.remove_pins(&BTreeSet::from([i]));
                    }
                } else if let Some(i) = hit {
                    let Some(doc) = self.doc.as_mut() else { return };
                    if modifiers.shift {
                        if !doc.selected.remove(&i) {
                            doc.selected.insert(i);
                        }
                    } else if !doc.selected.contains(&i) {
                        doc.selected = BTreeSet::from([i]);
                    }
                    if doc.selected.contains(&i) {
                        self.start_drag(pos, None);
                    }
                } else if modifiers.shift {
                    self.gesture = Gesture::BoxSelect { origin: pos, current: pos };
                } else if let Some((handle, target)) = self.handle_at(pos) {
                    let Some(doc) = self.doc.as_mut() else { return };
                    let before = doc.pins.clone();
                    let i = doc.add_pin(handle, target);
                    doc.selected = BTreeSet::from([i]);
                    self.start_drag(pos, Some(before));
                } else {
                    self.gesture = Gesture::Pan { last: pos, origin: pos, clears_selection: true };
                }
            }
            _ => {}
        }
    }

    fn start_drag(&mut self, origin: Pos2, before: Option<Vec<Pin>>) {
        let Some(doc) = &self.doc else { return };
        let start = doc.selected.iter().filter_map(|&i| Some((i, doc.pins.get(i)?.target))).collect();
        let changed = before.is_some();
        let before = before.unwrap_or_else(|| doc.pins.clone());
        self.gesture = Gesture::DragPins { origin, start, before, changed };
    }

    fn pointer_moved(&mut self, pos: Pos2) {
        match &mut self.gesture {
            Gesture::DragPins { origin, start, changed, .. } => {
                let Some(doc) = self.doc.as_mut() else { return };
                let delta = self.view.delta_to_mesh(pos - *origin);
                for &(i, target) in start.iter() {
                    if let Some(pin) = doc.pins.get_mut(i) {
                        pin.target = target + delta;
                    }
                }
                if pos != *origin {
                    *changed = true;
                }
                doc.targets_changed();
            }
            Gesture::Pan { last, origin, clears_selection } => {
                let d = pos - *last;
                *last = pos;
                if (pos - *origin).length() > 3.0 {
                    *clears_selection = false;
                }
                self.view.pan(d);
            }
            Gesture::BoxSelect { current, .. } => *current = pos,
            Gesture::Idle | Gesture::Touch => {}
        }
    }

    fn release(&mut self) {
        match std::mem::replace(&mut self.gesture, Gesture::Idle) {
            Gesture::DragPins { before, changed: true, .. } => {
                if let Some(doc) = &mut self.doc {
                    doc.push_undo(before);
                }
            }
            Gesture::Pan { clears_selection: true, .. } => {
                if let Some(doc) = &mut self.doc {
                    doc.selected.clear();
                }
            }
            Gesture::BoxSelect { origin, current } => {
                let rect = Rect::from_two_pos(origin, current);
                if let Some(doc) = &mut self.doc {
                    for (i, pin) in doc.pins.iter().enumerate() {
                        if rect.contains(self.view.to_screen(self.canvas, pin.target)) {
                            doc.selected.insert(i);
                        }
                    }
                }
            }
            _ => {}
        }
    }

    /// Cancels a pin drag (when a second finger lands).
    fn cancel_drag(&mut self) {
        if let Gesture::DragPins { before, .. } = std::mem::replace(&mut self.gesture, Gesture::Touch)
            && let Some(doc) = &mut self.doc
        {
            doc.pins = before;
            doc.selected.retain(|&i| i < doc.pins.len());
            doc.handles_changed();
        }
    }

    fn canvas_input(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let (events, multi_touch, scroll, zoom, hover) = ui.input(|i| {
            (i.events.clone(), i.multi_touch(), i.smooth_scroll_delta, i.zoom_delta(), i.pointer.hover_pos())
        });
        if let Some(touch) = multi_touch.filter(|t| t.num_touches >= 2) {
            self.cancel_drag();
            self.gesture = Gesture::Touch;
            let fit = self.fit_scale();
            self.view.zoom(self.canvas, touch.center_pos, f64::from(touch.zoom_delta), fit);
            self.view.pan(touch.translation_delta);
            return;
        }
        for event in events {
            match event {
                Event::PointerButton { pos, button, pressed: true, modifiers }
                    if matches!(self.gesture, Gesture::Idle) && self.canvas.contains(pos) && response.hovered() =>
                {
                    self.press(pos, button, modifiers);
                }
                Event::PointerButton { pressed: true, .. } => {}
                Event::PointerButton { pos, pressed: false, .. } => {
                    self.pointer_moved(pos);
                    self.release();
                }
                Event::PointerMoved(pos) => self.pointer_moved(pos),
                Event::PointerGone => self.release(),
                _ => {}
            }
        }
        if let Some(anchor) = hover.filter(|_| response.hovered()) {
            let fit = self.fit_scale();
            if scroll.y != 0.0 {
                self.view.zoom(self.canvas, anchor, (f64::from(scroll.y) * 0.0025).exp(), fit);
            }
            if zoom != 1.0 {
                self.view.zoom(self.canvas, anchor, f64::from(zoom), fit);
            }
        }
        // Cursor feedback.
        if let Some(pos) = hover.filter(|_| response.hovered()) {
            let icon = match self.gesture {
                Gesture::DragPins { .. } => CursorIcon::Grabbing,
                Gesture::Pan { .. } | Gesture::Touch => CursorIcon::Move,
                Gesture::BoxSelect { .. } => CursorIcon::Crosshair,
                Gesture::Idle if self.pin_at(pos).is_some() => CursorIcon::Grab,
                Gesture::Idle if self.handle_at(pos).is_some() => CursorIcon::Crosshair,
                Gesture::Idle => CursorIcon::Default,
            };
            ui.ctx().set_cursor_icon(icon);
        }
    }

    fn solve(&mut self, ctx: &egui::Context) {
        let Some(doc) = &mut self.doc else { return };
        if !doc.needs_update() {
            self.factorise_next_frame = false;
            return;
        }
        let slow = doc.mesh().vertex_count() >= BIG_MESH || doc.factor_ms.is_some_and(|ms| ms > SLOW_FACTOR_MS);
        if doc.needs_factorisation() && slow && !self.factorise_next_frame {
            // Show "Factorising..." for a frame first.
            self.factorise_next_frame = true;
            ctx.request_repaint();
            return;
        }
        self.factorise_next_frame = false;
        if let Err(e) = doc.update() {
            self.error = Some(format!("solver: {e}"));
        }
    }

    fn paint(&self, ui: &egui::Ui) {
        let painter = ui.painter_at(self.canvas);
        painter.rect_filled(self.canvas, 0.0, Color32::from_rgb(44, 47, 54));
        let Some(doc) = &self.doc else { return };
        let screen: Vec<Pos2> = doc.positions.iter().map(|&p| self.view.to_screen(self.canvas, p)).collect();

        // Fill.
        let textured = self.show_texture && doc.corner_uvs.is_some();
        let mut fill = match (&self.texture, textured) {
            (Some(tex), true) => egui::Mesh::with_texture(tex.id()),
            _ => egui::Mesh::default(),
        };
        match (&doc.corner_uvs, textured && self.texture.is_some()) {
            (Some(uvs), true) => {
                fill.reserve_vertices(3 * doc.triangles().len());
                fill.reserve_triangles(doc.triangles().len());
                for (tri, uv) in doc.triangles().iter().zip(uvs) {
                    let base = fill.vertices.len() as u32;
                    for k in 0..3 {
                        fill.vertices.push(egui::epaint::Vertex {
                            pos: screen[tri[k] as usize],
                            uv: uv[k],
                            color: Color32::WHITE,
                        });
                    }
                    fill.add_triangle(base, base + 1, base + 2);
                }
            }
            _ => {
                let color = Color32::from_rgb(214, 178, 132);
                fill.vertices.extend(screen.iter().map(|&pos| egui::epaint::Vertex {
                    pos,
                    uv: egui::epaint::WHITE_UV,
                    color,
                }));
                fill.indices.extend(doc.triangles().iter().flatten());
            }
        }
        painter.add(Shape::mesh(fill));

        // Wireframe: one thin quad per edge, in one mesh; skipped when the
        // edges are so short on screen that it would be a uniform wash.
        if self.show_wireframe && mean_edge_length(&screen, &doc.edges) >= 2.5 {
            let visible = self.canvas.expand(2.0);
            let color = if textured { Color32::from_white_alpha(70) } else { Color32::from_black_alpha(90) };
            let mut wire = egui::Mesh::default();
            wire.reserve_vertices(4 * doc.edges.len());
            wire.reserve_triangles(2 * doc.edges.len());
            for &[i, j] in &doc.edges {
                let (a, b) = (screen[i as usize], screen[j as usize]);
                if !visible.contains(a) && !visible.contains(b) {
                    continue;
                }
                let dir = b - a;
                let len = dir.length();
                if len.is_nan() || len <= 1e-3 {
                    continue;
                }
                let n = vec2(-dir.y, dir.x) / len * 0.5;
                let base = wire.vertices.len() as u32;
                for p in [a + n, a - n, b - n, b + n] {
                    wire.colored_vertex(p, color);
                }
                wire.add_triangle(base, base + 1, base + 2);
                wire.add_triangle(base, base + 2, base + 3);
            }
            painter.add(Shape::mesh(wire));
        }

        // Pins.
        if self.show_pins {
            for (i, pin) in doc.pins.iter().enumerate() {
                let p = self.view.to_screen(self.canvas, pin.target);
                if doc.selected.contains(&i) {
                    painter.circle_stroke(p, 10.0, Stroke::new(2.0, Color32::WHITE));
                    painter.circle(p, 6.5, Color32::from_rgb(255, 72, 56), Stroke::new(1.5, Color32::BLACK));
                } else {
                    painter.circle(p, 6.0, Color32::from_rgb(255, 214, 10), Stroke::new(1.5, Color32::BLACK));
                }
                painter.circle_filled(p, 1.5, Color32::BLACK);
            }
        }

        if let Gesture::BoxSelect { origin, current } = self.gesture {
            let rect = Rect::from_two_pos(origin, current);
            painter.rect_filled(rect, 0.0, Color32::from_rgba_unmultiplied(90, 150, 255, 40));
            painter.rect_stroke(
                rect,
                0.0,
                Stroke::new(1.0, Color32::from_rgb(120, 170, 255)),
                egui::StrokeKind::Inside,
            );
        }

        let text = Color32::from_gray(200);
        if doc.pins.is_empty() {
            painter.text(
                self.canvas.left_top() + vec2(12.0, 10.0),
                Align2::LEFT_TOP,
                "Click the figure to add pins, drag a pin to deform. Right-click or Alt-click removes a pin.\nDrop an .obj (and its texture) or a picture to open it.",
                FontId::proportional(14.0),
                text,
            );
        }
        if ui.input(|i| !i.raw.hovered_files.is_empty()) {
            painter.rect_filled(self.canvas, 0.0, Color32::from_black_alpha(160));
            painter.text(
                self.canvas.center(),
                Align2::CENTER_CENTER,
                "Drop an .obj mesh (with its .mtl and texture) or a picture",
                FontId::proportional(22.0),
                Color32::WHITE,
            );
        }
        let busy = self.jobs.label.clone().or_else(|| self.factorise_next_frame.then(|| "Factorising...".into()));
        if let Some(label) = busy {
            let centre = self.canvas.center();
            painter.rect_filled(Rect::from_center_size(centre, vec2(260.0, 56.0)), 8.0, Color32::from_black_alpha(190));
            painter.text(centre, Align2::CENTER_CENTER, label, FontId::proportional(18.0), Color32::WHITE);
        }
    }

    fn publish(&self, frame_ms: Option<f64>) {
        let Some(state) = &self.state else { return };
        let mut s = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        s.frames = self.frames;
        s.frame_ms = frame_ms;
        s.error.clone_from(&self.error);
        s.busy = self.jobs.running > 0 || self.factorise_next_frame || self.pictures.is_running();
        s.progress = self.pictures.status();
        s.picture = self.doc.as_ref().and_then(|doc| {
            let p = doc.picture.as_ref()?;
            Some(crate::state::PictureState {
                width: p.width,
                height: p.height,
                density: p.density,
                mesh_ms: self.pictures.last_mesh_ms,
            })
        });
        s.welcome = self.welcome;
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
        s.screen_vertices.clear();
        s.screen_vertices.extend(doc.positions.iter().map(|&p| {
            let q = self.view.to_screen(self.canvas, p);
            [q.x, q.y]
        }));
        s.solve_ms = doc.solve_ms;
    }
}

/// The mean screen length of (a sample of) `edges`.
fn mean_edge_length(screen: &[Pos2], edges: &[[u32; 2]]) -> f32 {
    let step = (edges.len() / 256).max(1);
    let (sum, n) = edges
        .iter()
        .step_by(step)
        .filter_map(|&[i, j]| Some(screen.get(i as usize)?.distance(*screen.get(j as usize)?)))
        .fold((0.0, 0_u32), |(s, n), d| (s + d, n + 1));
    if n == 0 { 0.0 } else { sum / n as f32 }
}

const HELP: &str = "Click on the mesh: add a pin (and drag it right away)\n\
Drag a pin: move it (with the other selected pins)\n\
Shift-click a pin: add to / remove from the selection\n\
Shift-drag on empty space: box selection\n\
Right-click or Alt-click a pin: remove it; Delete: remove the selected pins\n\
Drag empty space or middle button: pan; wheel or pinch: zoom; F: fit\n\
Ctrl+Z / Ctrl+Shift+Z: undo / redo\n\
Pictures: [ / ] lower / raise the density (remeshes, keeping the pins); Ctrl+E: export PNG; Escape: cancel meshing\n\
Drop an .obj (with its .mtl and texture) to open it; drop a picture to mesh its opaque region";

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        for message in self.messenger.drain() {
            self.receive(&ctx, message);
        }
        for output in self.jobs.poll(self.frames, &ctx) {
            self.finish_job(&ctx, output);
        }
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        if !dropped.is_empty() {
            self.platform.read_dropped_files(dropped, self.messenger.clone());
        }
        self.animation_shortcuts(&ctx);
        self.shortcuts(&ctx);

        egui::Panel::top("toolbar").show(ui, |ui| self.toolbar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::bottom("timeline").show(ui, |ui| self.timeline_panel(ui));
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let rect = ui.max_rect();
            let response = ui.allocate_rect(rect, Sense::click_and_drag());
            if rect != self.canvas {
                // Keep the same mesh point at the centre when resized.
                self.canvas = rect;
            }
            if self.needs_fit && rect.width() > 1.0 && rect.height() > 1.0 {
                self.fit();
                self.needs_fit = false;
            }
            self.canvas_input(ui, &response);
            self.animation_frame(&ctx);
            self.solve(&ctx);
            self.paint(ui);
            if self.welcome && !self.pictures.is_running() && crate::welcome::show(ui, self.canvas) {
                self.welcome = false;
                self.open_dialog();
            }
        });
        self.pictures.overlay(&ctx, self.canvas);
        self.publish(frame.info().cpu_usage.map(|s| f64::from(s) * 1e3));
        self.publish_animation();
        if self.jobs.running > 0 || self.info.is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        Color32::from_rgb(44, 47, 54).to_normalized_gamma_f32()
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
