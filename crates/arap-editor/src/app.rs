//! The eframe app: its state and the order of work in a frame. Each part
//! of the frame is a file of `app/`:
//!
//! - `intake.rs`: messages from the platform, files opened or dropped, finished jobs;
//! - `jobs.rs`: work longer than a frame (a thread natively, a later frame on the web);
//! - `commands.rs`: the actions of the key table (`keys.rs`), from keys or buttons;
//! - `gestures.rs`: pointer and touch input on the canvas;
//! - `paint.rs`: drawing the canvas;
//! - `panels.rs`: the toolbar and the status bar; `help.rs`: the list of controls;
//! - `animation.rs`, `timeline_panel.rs`, `export_ui.rs`, `scenes.rs`: key frames,
//!   playback and recording, their panel, the animation export, scene files and the autosave;
//! - `refactoring.rs`: the starch refactorisation under way off the UI thread;
//! - `automation.rs`: the snapshot behind `globalThis.arapState()`.

use std::sync::Arc;

use eframe::egui::{self, Color32, Rect, Sense, TextureHandle};

use crate::document::Document;
use crate::geometry;
use crate::input::InputFile;
use crate::picture_ui::PictureUi;
use crate::platform::{Messenger, Platform};
use crate::state::SharedState;
use crate::view::View;

mod animation;
mod automation;
mod commands;
mod export_ui;
mod gestures;
mod help;
mod intake;
mod jobs;
mod mask_ui;
mod paint;
mod panels;
mod pins_ui;
mod refactoring;
mod scenes;
mod timeline_panel;

use gestures::{Gesture, Tool};
use jobs::Jobs;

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

/// Meshes with at least this many vertices show "Factorising..." for a frame
/// before factorising.
const BIG_MESH: usize = 30_000;
/// A factorisation that took longer than this (ms) shows "Factorising..."
/// for a frame before the next one.
const SLOW_FACTOR_MS: f64 = 40.0;
/// The canvas background.
const CANVAS_COLOUR: Color32 = Color32::from_rgb(44, 47, 54);

/// The arap editor.
pub struct App {
    platform: Box<dyn Platform>,
    state: Option<SharedState>,
    messenger: Messenger,
    doc: Option<Document>,
    texture: Option<TextureHandle>,
    /// The texture as decoded (for exports and scenes).
    texture_image: Option<Arc<egui::ColorImage>>,
    /// A picture document's picture as it is, when `texture` is cut out of
    /// it: the mask tool shows it, uploaded when that tool first draws (a
    /// photo's texture is up to 50 MB: no need to stall the opening).
    picture_image: Option<Arc<egui::ColorImage>>,
    picture_texture: Option<TextureHandle>,
    view: View,
    needs_fit: bool,
    /// The view of the last fit, while the user has not panned or zoomed
    /// since (a resized window then fits again).
    fitted: Option<View>,
    gesture: Gesture,
    /// What the mouse is over (nothing for touch input).
    hover: crate::pick::Hover,
    /// The last pointer input came from a touch screen (no hover marks).
    touch_input: bool,
    /// The keyboard modifiers held this frame (Shift scales a turning pin).
    modifiers: egui::Modifiers,
    /// The pin the context menu was opened on, if any.
    context_pin: Option<usize>,
    /// The kind of the pins added next.
    new_pin_kind: arap::PinKind,
    /// Colour triangles by their distortion.
    show_distortion: bool,
    /// What the primary button does on the canvas.
    tool: Tool,
    /// The starch brush's settings.
    brush: crate::starch::Brush,
    /// The mask tool's settings and overlay.
    mask_ui: mask_ui::MaskUi,
    /// Where the brush outline is drawn (the mouse, with the starch tool).
    brush_at: Option<egui::Pos2>,
    show_wireframe: bool,
    show_texture: bool,
    show_pins: bool,
    /// The list of controls is shown.
    show_help: bool,
    error: Option<String>,
    info: Option<(String, f64)>,
    jobs: Jobs,
    companions: Vec<InputFile>,
    frames: u64,
    /// How many meshes have been opened (versions the published rest mesh).
    loads: u64,
    /// Set on the frame that shows "Factorising..." before doing it.
    factorise_next_frame: bool,
    /// Drops and picks being read by the platform (see
    /// [`crate::platform::Message::ReadingFiles`]).
    files_reading: usize,
    /// This frame solved without factorising (a drag frame): the next
    /// frame's measure of it is [`App::drag_frame_ms`].
    solved_drag: bool,
    /// The editor's time for the last drag frame, in milliseconds: eframe's
    /// measure of the whole frame (logic, tessellation, drawing calls).
    drag_frame_ms: Option<f64>,
    /// The mesh's fill on the GPU, when eframe paints with GL.
    gl_fill: Option<crate::gl_fill::GlFill>,
    /// The open mesh's fill layout, for the document of [`App::loads`].
    fill_layout: Option<(u64, Arc<crate::gl_fill::FillLayout>)>,
    /// The starch tint on the GPU (a second program and buffers), with the
    /// flat layout it draws while the starch tool is on.
    gl_tint: Option<crate::gl_fill::GlFill>,
    tint_layout: Option<(u64, Arc<crate::gl_fill::FillLayout>)>,
    canvas: Rect,
    pictures: PictureUi,
    /// A big OBJ being prepared on the web's worker.
    meshes: crate::mesh_prep::MeshPrep,
    /// A new starch field being refactored off the UI thread.
    refactors: refactoring::Refactoring,
    /// The first-visit hint is shown until the first press on the canvas or load.
    welcome: bool,
    /// The next picture opened gets starting pins (the card's "Try a drawing").
    pin_next_picture: bool,
    /// Pins for the next mesh opened (after a restart).
    restore: Option<crate::Restore>,
    /// Key frames, playback and recording.
    anim: animation::Animator,
    /// What a press on the timeline's track is dragging.
    track_drag: Option<timeline_panel::TrackDrag>,
    exporter: export_ui::Exporter,
    scenes: scenes::SceneFiles,
    /// Where the panels were this frame (and whether the layout is compact).
    layout: crate::layout::Layout,
    /// The timeline panel shown or hidden by the user (`None`: open unless
    /// the layout is compact).
    timeline_open: Option<bool>,
    /// Where to write the layout (`ARAP_LAYOUT_REPORT`, native only), and what
    /// was last written there.
    layout_report: Option<(std::path::PathBuf, String)>,
}

impl std::fmt::Debug for App {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("App").field("frames", &self.frames).finish_non_exhaustive()
    }
}

impl App {
    /// The app on the default character (`assets/character.png`, pinned).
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
            texture_image: None,
            picture_image: None,
            picture_texture: None,
            view: View::default(),
            needs_fit: true,
            fitted: None,
            gesture: Gesture::Idle,
            hover: crate::pick::Hover::Nothing,
            touch_input: false,
            modifiers: egui::Modifiers::NONE,
            context_pin: None,
            new_pin_kind: arap::PinKind::Position,
            show_distortion: false,
            tool: Tool::Pins,
            brush: crate::starch::Brush::default(),
            mask_ui: mask_ui::MaskUi::default(),
            brush_at: None,
            show_wireframe: true,
            show_texture: true,
            show_pins: true,
            show_help: false,
            error: None,
            info: None,
            jobs: Jobs::new(),
            companions: Vec::new(),
            frames: 0,
            loads: 0,
            factorise_next_frame: false,
            files_reading: 0,
            solved_drag: false,
            drag_frame_ms: None,
            gl_fill: cc.gl.is_some().then(crate::gl_fill::GlFill::default),
            fill_layout: None,
            gl_tint: cc.gl.is_some().then(crate::gl_fill::GlFill::default),
            tint_layout: None,
            canvas: Rect::NOTHING,
            pictures: PictureUi::default(),
            meshes: crate::mesh_prep::MeshPrep::default(),
            refactors: refactoring::Refactoring::default(),
            welcome: true,
            pin_next_picture: false,
            restore: None,
            anim: animation::Animator::default(),
            track_drag: None,
            exporter: export_ui::Exporter::default(),
            scenes: scenes::SceneFiles::default(),
            layout: crate::layout::Layout::default(),
            timeline_open: None,
            layout_report: layout_report_path().map(|path| (path, String::new())),
        };
        // A textured character with its feet and a hand pinned, so that the
        // first drag already poses it; the plain figure should that fail.
        match crate::model::default_character().or_else(|_| crate::model::default_model()) {
            Ok(model) => {
                app.open_model(&ctx, model);
                if let Some(doc) = &mut app.doc {
                    for (handle, target) in crate::model::starting_pins(doc.rest()) {
                        doc.add_pin(handle, target);
                    }
                }
            }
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

    /// Factorises and solves when the pins changed. A slow factorisation
    /// waits a frame, so that "Factorising..." is on screen while it runs.
    fn solve(&mut self, ctx: &egui::Context) {
        let Some(doc) = &mut self.doc else { return };
        if !doc.needs_update() {
            self.factorise_next_frame = false;
            return;
        }
        let slow = doc.mesh().vertex_count() >= BIG_MESH || doc.factor_ms.is_some_and(|ms| ms > SLOW_FACTOR_MS);
        if doc.needs_factorisation() && slow && !self.factorise_next_frame {
            self.factorise_next_frame = true;
            ctx.request_repaint();
            return;
        }
        self.factorise_next_frame = false;
        let factorises = doc.needs_factorisation();
        match doc.update() {
            Ok(()) => self.solved_drag = !factorises,
            Err(e) => self.error = Some(format!("solver: {e}")),
        }
        if doc.refining() {
            // The rigid iterations go on over the next frames.
            ctx.request_repaint();
        }
    }

    /// Has a new starch field refactored off the UI thread (see
    /// `refactor.rs`), cancelling the refactorisation of an earlier one.
    fn request_refactor(&mut self) {
        let Some(doc) = &mut self.doc else { return };
        let Some(field) = doc.take_refactor_request() else { return };
        if let Err(e) = crate::refactor::check_room(doc.solver_size(), self.platform.memory_limit()) {
            doc.refactor_failed();
            self.error = Some(e);
            return;
        }
        self.refactors.start(&*self.platform, &self.messenger, doc.mesh().clone(), field.to_vec());
    }

    fn fit(&mut self) {
        if let Some(doc) = &self.doc {
            // The mask tool shows the picture's frame at rest.
            let frame = doc
                .picture
                .as_ref()
                .filter(|_| self.tool == Tool::Mask)
                .map(|p| (glam::DVec2::ZERO, glam::DVec2::new(f64::from(p.width), f64::from(p.height))));
            let points = doc.positions.iter().copied().chain((0..doc.pins.len()).filter_map(|i| doc.pin_point(i)));
            if let Some((lo, hi)) = frame.or_else(|| geometry::bounds(points)) {
                // Keep the figure clear of the first-visit card.
                let mut area = self.canvas;
                if self.welcome && area.height() > 3.0 * crate::welcome::BAND {
                    area.max.y -= crate::welcome::BAND;
                }
                self.view = View::fit_within(lo, hi, self.canvas, area);
                self.fitted = Some(self.view);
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

    /// The screen bounds of the shown mesh.
    fn mesh_screen_bounds(&self) -> Option<Rect> {
        let doc = self.doc.as_ref()?;
        let (lo, hi) = geometry::bounds(doc.positions.iter().copied())?;
        let (a, b) = (self.view.to_screen(self.canvas, lo), self.view.to_screen(self.canvas, hi));
        Some(Rect::from_two_pos(a, b))
    }

    /// Publishes the layout to the automation snapshot, and writes it to the
    /// `ARAP_LAYOUT_REPORT` file when it changed.
    fn report_layout(&mut self) {
        if let Some(state) = &self.state {
            state.lock().unwrap_or_else(std::sync::PoisonError::into_inner).layout.clone_from(&self.layout);
        }
        if let Some((path, last)) = &mut self.layout_report {
            let json = self.layout.to_json([0.0, 0.0]);
            if *last != json {
                if let Err(e) = std::fs::write(&*path, &json) {
                    self.error = Some(format!("layout report {}: {e}", path.display()));
                    self.layout_report = None;
                } else {
                    *last = json;
                }
            }
        }
    }

    /// Whether shortcuts and tooltips should name macOS's keys.
    fn mac(ctx: &egui::Context) -> bool {
        ctx.os() == egui::os::OperatingSystem::Mac
    }
}

/// The file named by `ARAP_LAYOUT_REPORT` (desktop only: tests read the
/// panels' rectangles from it, as the web page's `arapLayout()` serves them).
fn layout_report_path() -> Option<std::path::PathBuf> {
    if cfg!(target_arch = "wasm32") {
        return None;
    }
    std::env::var_os("ARAP_LAYOUT_REPORT").filter(|p| !p.is_empty()).map(std::path::PathBuf::from)
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        let frame_ms = frame.info().cpu_usage.map(|s| f64::from(s) * 1e3);
        // eframe measures a frame once it is drawn: this is the last one's.
        if std::mem::take(&mut self.solved_drag) {
            self.drag_frame_ms = frame_ms.or(self.drag_frame_ms);
        }
        for message in self.messenger.drain() {
            self.receive(&ctx, message);
        }
        for output in self.jobs.poll(self.frames, &ctx) {
            self.finish_job(&ctx, output);
        }
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        if !dropped.is_empty() {
            self.files_reading += 1;
            self.platform.read_dropped_files(dropped, self.messenger.clone());
        }
        self.shortcuts(&ctx);
        self.remesh_for_mask();

        self.layout.clear();
        let window = ui.max_rect();
        self.layout.window = Some(window);
        self.layout.compact = crate::layout::is_compact(window.size());
        let toolbar = egui::Panel::top("toolbar").show(ui, |ui| self.toolbar(ui));
        self.layout.panels.push(("toolbar", toolbar.response.rect));
        let status = egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        self.layout.panels.push(("status", status.response.rect));
        if self.timeline_shown() {
            let timeline = egui::Panel::bottom("timeline").show(ui, |ui| self.timeline_panel(ui));
            self.layout.panels.push(("timeline", timeline.response.rect));
        }
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let rect = ui.max_rect();
            let response = ui.allocate_rect(rect, Sense::click_and_drag());
            if rect.size() != self.canvas.size() && self.fitted == Some(self.view) {
                self.needs_fit = true;
            }
            self.canvas = rect;
            self.layout.panels.push(("canvas", rect));
            if self.needs_fit && rect.width() > 1.0 && rect.height() > 1.0 {
                self.fit();
                self.needs_fit = false;
            }
            self.canvas_input(ui, &response);
            response.context_menu(|ui| self.pin_menu(ui));
            self.animation_frame(&ctx);
            self.request_refactor();
            self.solve(&ctx);
            self.prepare_fill_layout();
            self.paint(ui);
            if self.tool == Tool::Mask {
                self.paint_mask(&ctx, &ui.painter_at(self.canvas));
            }
            self.layout.mesh = self.mesh_screen_bounds();
            self.layout.fill =
                self.gl_fill.as_ref().map_or_else(|| "egui".to_string(), crate::gl_fill::GlFill::describe);
            if self.welcome && !self.pictures.is_running() && !self.meshes.is_running() {
                let has_pins = self.doc.as_ref().is_some_and(|d| !d.pins.is_empty());
                let (choice, card) =
                    crate::welcome::show(ui, self.canvas, self.layout.compact, has_pins, Self::mac(&ctx));
                self.layout.overlays.push(("welcome", card.rect));
                if card.try_drawing.is_finite() {
                    self.layout.overlays.push(("try-drawing", card.try_drawing));
                }
                match choice {
                    crate::welcome::Choice::Open => {
                        self.welcome = false;
                        self.open_dialog();
                    }
                    crate::welcome::Choice::TryDrawing => {
                        self.welcome = false;
                        self.pin_next_picture = true;
                        self.messenger.send(crate::platform::Message::Files(vec![crate::model::drawing_file()]));
                    }
                    crate::welcome::Choice::Dismiss => self.welcome = false,
                    crate::welcome::Choice::None => {}
                }
            }
        });
        if let Some(rect) = self.starch_box(&ctx) {
            self.layout.overlays.push(("starch", rect));
        }
        if let Some(rect) = self.mask_box(&ctx) {
            self.layout.overlays.push(("mask", rect));
        }
        self.pictures.overlay(&ctx, self.canvas);
        self.meshes.overlay(&ctx, self.canvas);
        self.meshes.read_ahead();
        if self.doc.as_ref().is_some_and(Document::starch_pending) && !self.meshes.is_running() {
            let label = "Applying the starch: the pose keeps the previous starch until then";
            crate::progress_box::note(&ctx, "starch-progress", self.canvas, label);
        }
        if let Some(rect) = help::window(&ctx, &mut self.show_help, Self::mac(&ctx)) {
            self.layout.overlays.push(("help", rect));
        }
        self.report_layout();
        self.publish(frame_ms);
        self.publish_animation();
        if self.jobs.running > 0 || self.info.is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
    }

    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        CANVAS_COLOUR.to_normalized_gamma_f32()
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
