//! The editor's web entry point: [`start`] runs [`arap_editor::App`] in a
//! `<canvas>` with `eframe::WebRunner` and returns the [`Editor`] handle the
//! page polls for a panic (`web/index.html` then shows its message and
//! restarts the editor in a fresh instance with the last files).
//!
//! - `platform.rs`: the editor's [`arap_editor::Platform`] with browser APIs;
//! - `browser_files.rs`: reading `File`s, the file picker, downloads;
//! - `autosave.rs`: where the scene is autosaved;
//! - `hooks.rs`: the `globalThis` functions for tests and scripts;
//! - `picture_worker.rs`: picture meshing in a module Web Worker (both sides).

use std::sync::{Arc, Mutex};

use arap_editor::eframe;
use arap_editor::{App, EditorOptions, Message, SharedState, Snapshot};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use crate::js::js_error;

mod autosave;
mod browser_files;
mod hooks;
mod job_worker;
mod mesh_worker;
mod picture_worker;
mod platform;
mod refactor_worker;

pub use mesh_worker::prepare_mesh_job;
pub use picture_worker::mesh_picture_job;
pub use refactor_worker::refactor_job;

/// The running editor, as `start` returns it: the page polls it for a panic
/// (a bug) to show a message and offer a restart.
#[wasm_bindgen]
pub struct Editor {
    runner: eframe::WebRunner,
    /// The app's mailbox, for files the page hands over (`openFiles`).
    messenger: arap_editor::Messenger,
}

impl std::fmt::Debug for Editor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Editor").field("panicked", &self.runner.has_panicked()).finish()
    }
}

#[wasm_bindgen]
impl Editor {
    /// Whether the editor has panicked (it then stops drawing and answering).
    #[wasm_bindgen(js_name = hasPanicked)]
    pub fn has_panicked(&self) -> bool {
        self.runner.has_panicked()
    }

    /// The panic's message, if it has panicked.
    #[wasm_bindgen(js_name = panicMessage)]
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// Opens `files` (an array of `File`s) as one batch, as if they had been
    /// dropped on the canvas: the page hands over files dropped before the
    /// editor listened, or dropped beside its canvas. Entries that are not
    /// `File`s are skipped.
    #[wasm_bindgen(js_name = openFiles)]
    pub fn open_files(&self, files: &js_sys::Array) {
        let files: Vec<web_sys::File> = files.iter().filter_map(|f| f.dyn_into().ok()).collect();
        if !files.is_empty() {
            wasm_bindgen_futures::spawn_local(browser_files::read_files(files, self.messenger.clone()));
        }
    }

    /// Stops the editor and releases its canvas.
    pub fn destroy(&self) {
        self.runner.destroy();
    }
}

/// Starts the editor in the canvas with id `canvas_id`, opens `files` (an
/// optional array of `File`s, e.g. `globalThis.arapLastFiles` to re-open the
/// last files after a restart) and defines `globalThis.arapState()`.
/// Resolves once the first frame is set up.
///
/// `pins` (a handles file's JSON, `{"handles": [...]}`) are put back on the
/// first mesh opened if they fit it, and a re-opened picture is meshed at
/// `density` with the mask settings `mask` (the JSON of `arapState()`'s
/// `picture.mask_settings`): so a restart keeps the pose and a corrected
/// silhouette. Bad `pins` or `mask` are ignored.
///
/// Every batch of files the editor reads is kept in
/// `globalThis.arapLastFiles`. With `?test-panic` in the page's address,
/// `globalThis.arapDebugPanic()` makes the app panic in its next frame (to
/// test the page's recovery).
///
/// # Errors
/// A JavaScript `Error` when there is no such canvas or WebGL fails.
#[wasm_bindgen]
pub async fn start(
    canvas_id: String,
    files: Option<js_sys::Array>,
    pins: Option<String>,
    density: Option<u32>,
    mask: Option<String>,
) -> Result<Editor, JsValue> {
    crate::install_panic_hook();
    let window = web_sys::window().ok_or_else(|| js_error("no window"))?;
    let document = window.document().ok_or_else(|| js_error("no document"))?;
    let canvas = document
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| js_error(&format!("no element with id {canvas_id:?}")))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| js_error(&format!("#{canvas_id} is not a <canvas>")))?;

    // Create the WebGL2 context before eframe does, without multisampling:
    // egui anti-aliases its shapes itself, and multisampling multiplies the
    // cost of every frame on software renderers. eframe then gets this context.
    let attributes = js_sys::Object::new();
    js_sys::Reflect::set(&attributes, &JsValue::from_str("antialias"), &JsValue::FALSE)?;
    let _ = canvas.get_context_with_context_options("webgl2", &attributes);

    let state: SharedState = Arc::new(Mutex::new(Snapshot::default()));
    hooks::install_state_hook(&state, canvas.clone())?;
    hooks::install_layout_hook(&state, canvas.clone())?;
    hooks::install_stats_hook(&state, canvas.clone())?;

    let test_panic = window.location().search().is_ok_and(|q| q.contains("test-panic"));
    let runner = eframe::WebRunner::new();
    let options = eframe::WebOptions::default();
    // A restart re-opens the last files with their pins itself: the
    // autosave (up to a second older) would only race with them.
    let restore = files.as_ref().is_none_or(|f| f.length() == 0);
    let autosaved = if restore { autosave::load().await } else { None };
    let platform = platform::WebPlatform { autosaved: std::cell::RefCell::new(autosaved) };
    let started: std::rc::Rc<std::cell::RefCell<Option<arap_editor::Messenger>>> = std::rc::Rc::default();
    let started_app = std::rc::Rc::clone(&started);
    runner
        .start(
            canvas,
            options,
            Box::new(move |cc| {
                let app = App::new(cc, EditorOptions { platform: Box::new(platform), state: Some(state) });
                let messenger = app.messenger();
                *started_app.borrow_mut() = Some(messenger.clone());
                // The pins come back with their kinds, rotations and scales.
                let pins = pins
                    .and_then(|json| arap::io::handles::parse_handles_file(&json).ok())
                    .map(|file| file.pins.into_iter().zip(file.targets).collect::<Vec<_>>())
                    .unwrap_or_default();
                let mask = mask.and_then(|json| arap_editor::mask::MaskSettings::from_json(&json).ok());
                if !pins.is_empty() || density.is_some() || mask.is_some() {
                    messenger.send(Message::Restore(arap_editor::Restore { pins, density, mask }));
                }
                if let Some(files) = files {
                    let files: Vec<web_sys::File> = files.iter().filter_map(|f| f.dyn_into().ok()).collect();
                    wasm_bindgen_futures::spawn_local(browser_files::read_files(files, messenger.clone()));
                }
                if test_panic {
                    hooks::install_debug_panic(messenger);
                }
                Ok(Box::new(app))
            }),
        )
        .await?;
    let messenger = started.borrow_mut().take().ok_or_else(|| js_error("the editor did not start"))?;
    Ok(Editor { runner, messenger })
}
