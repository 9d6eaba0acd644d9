//! Browser entry point and platform glue.

use std::sync::{Arc, Mutex};

use arap_editor::eframe;
use arap_editor::{
    App, Cancel, EditorOptions, InputFile, Message, Messenger, PictureRequest, Platform, SharedState, Snapshot,
};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

/// The running editor, as `start` returns it: the page polls it for a panic
/// (a bug) to show a message and offer a restart.
#[wasm_bindgen]
pub struct Editor {
    runner: eframe::WebRunner,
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
/// `density`: so a restart keeps the pose. Bad `pins` are ignored.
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
) -> Result<Editor, JsValue> {
    console_error_panic_hook::set_once();
    let window = web_sys::window().ok_or_else(|| js_error("no window"))?;
    let document = window.document().ok_or_else(|| js_error("no document"))?;
    let canvas = document
        .get_element_by_id(&canvas_id)
        .ok_or_else(|| js_error(&format!("no element with id {canvas_id:?}")))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| js_error(&format!("#{canvas_id} is not a <canvas>")))?;

    // Create the WebGL2 context before eframe does, without multisampling:
    // egui anti-aliases its shapes itself, and 4x MSAA makes every frame cost
    // several times more on software renderers. eframe then gets this context.
    let attributes = js_sys::Object::new();
    js_sys::Reflect::set(&attributes, &JsValue::from_str("antialias"), &JsValue::FALSE)?;
    let _ = canvas.get_context_with_context_options("webgl2", &attributes);

    let state: SharedState = Arc::new(Mutex::new(Snapshot::default()));
    install_state_hook(&state, canvas.clone())?;

    let test_panic = window.location().search().is_ok_and(|q| q.contains("test-panic"));
    let runner = eframe::WebRunner::new();
    let options = eframe::WebOptions::default();
    // A restart re-opens the last files with their pins itself: the
    // autosave (up to a second older) would only race with them.
    let platform = WebPlatform { restore_autosave: files.as_ref().is_none_or(|f| f.length() == 0) };
    runner
        .start(
            canvas,
            options,
            Box::new(move |cc| {
                let app = App::new(cc, EditorOptions { platform: Box::new(platform), state: Some(state) });
                let messenger = app.messenger();
                let pins = pins.and_then(|json| arap::io::handles::parse_handles(&json).ok()).unwrap_or_default();
                if !pins.is_empty() || density.is_some() {
                    let pins = pins.into_iter().map(|p| (p.handle, p.position)).collect();
                    messenger.send(Message::Restore(arap_editor::Restore { pins, density }));
                }
                if let Some(files) = files {
                    let files: Vec<web_sys::File> = files.iter().filter_map(|f| f.dyn_into().ok()).collect();
                    wasm_bindgen_futures::spawn_local(read_files(files, messenger.clone()));
                }
                if test_panic {
                    install_debug_panic(messenger);
                }
                Ok(Box::new(app))
            }),
        )
        .await?;
    Ok(Editor { runner })
}

/// Defines `globalThis.arapDebugPanic()` (only with `?test-panic`).
fn install_debug_panic(messenger: Messenger) {
    let trigger = Closure::<dyn Fn()>::new(move || {
        messenger.send(Message::Panic("arapDebugPanic: a test panic".into()));
    });
    let _ = js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str("arapDebugPanic"), trigger.as_ref());
    trigger.forget();
}

/// Keeps the files as `globalThis.arapLastFiles` (an array of `File`s), for
/// the page to re-open after a restart.
fn remember_files(files: &[InputFile]) {
    let list = js_sys::Array::new();
    for file in files {
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(&file.bytes[..]));
        if let Ok(f) = web_sys::File::new_with_u8_array_sequence(&parts, &file.name) {
            list.push(&f);
        }
    }
    let _ = js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str("arapLastFiles"), &list);
}

/// Reads browser `File`s and sends them as one batch.
async fn read_files(files: Vec<web_sys::File>, messenger: Messenger) {
    let mut out = Vec::with_capacity(files.len());
    for file in files {
        match JsFuture::from(file.array_buffer()).await {
            Ok(buffer) => out.push(InputFile::new(file.name(), js_sys::Uint8Array::new(&buffer).to_vec())),
            Err(e) => return messenger.send(Message::Error(format!("{}: {}", file.name(), describe(&e)))),
        }
    }
    if !out.is_empty() {
        remember_files(&out);
        messenger.send(Message::Files(out));
    }
}

fn js_error(message: &str) -> JsValue {
    js_sys::Error::new(message).into()
}

/// Defines `globalThis.arapState()`: the latest snapshot as JSON, with screen
/// positions in CSS pixels from the page's top-left.
fn install_state_hook(state: &SharedState, canvas: web_sys::HtmlCanvasElement) -> Result<(), JsValue> {
    let state = state.clone();
    let hook = Closure::<dyn Fn() -> String>::new(move || {
        let rect = canvas.get_bounding_client_rect();
        let (sx, sy) =
            web_sys::window().map_or((0.0, 0.0), |w| (w.scroll_x().unwrap_or(0.0), w.scroll_y().unwrap_or(0.0)));
        let mut snapshot = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        snapshot.to_json([rect.left() + sx, rect.top() + sy])
    });
    js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str("arapState"), hook.as_ref())?;
    // The hook lives as long as the page.
    hook.forget();
    Ok(())
}

/// The browser [`Platform`].
#[derive(Debug, Clone, Copy)]
struct WebPlatform {
    /// Whether to open the autosave at start (not on a restart).
    restore_autosave: bool,
}

impl Platform for WebPlatform {
    fn read_dropped_files(&self, files: Vec<eframe::egui::DroppedFileHandle>, messenger: Messenger) {
        wasm_bindgen_futures::spawn_local(async move {
            let mut out = Vec::with_capacity(files.len());
            for file in files {
                let name = file.path().display().to_string();
                match file.bytes_async().await {
                    Ok(bytes) => out.push(InputFile::new(name, bytes)),
                    Err(e) => return messenger.send(Message::Error(format!("{name}: {e}"))),
                }
            }
            remember_files(&out);
            messenger.send(Message::Files(out));
        });
    }

    fn open_files(&self, messenger: Messenger) {
        if let Err(e) = pick_files(messenger.clone()) {
            messenger.send(Message::Error(format!("cannot open a file picker: {}", describe(&e))));
        }
    }

    fn save_file(&self, suggested_name: String, contents: Vec<u8>, messenger: Messenger) {
        match download(&suggested_name, &contents) {
            Ok(()) => messenger.send(Message::Info(format!("downloaded {suggested_name}"))),
            Err(e) => messenger.send(Message::Error(format!("cannot download: {}", describe(&e)))),
        }
    }

    fn mesh_picture(&self, request: PictureRequest, messenger: Messenger) -> Cancel {
        crate::picture_worker::start(request, messenger)
    }

    fn autosaves(&self) -> bool {
        true
    }

    fn autosave(&self, scene_json: &str) -> Result<(), String> {
        let storage = local_storage().ok_or("this browser keeps no local storage")?;
        // A failed write (over the quota) leaves the previous autosave in place.
        storage.set_item(AUTOSAVE_KEY, scene_json).map_err(|e| {
            format!(
                "the scene ({:.1} MB) is too big for the browser's storage, so it is not autosaved: use Save scene ({})",
                scene_json.len() as f64 / 1e6,
                describe(&e)
            )
        })
    }

    fn restore_autosave(&self) -> Option<String> {
        if !self.restore_autosave {
            return None;
        }
        local_storage()?.get_item(AUTOSAVE_KEY).ok().flatten()
    }
}

/// The `localStorage` key of the autosaved scene.
const AUTOSAVE_KEY: &str = "arap-editor-autosave";

fn local_storage() -> Option<web_sys::Storage> {
    web_sys::window()?.local_storage().ok().flatten()
}

pub(crate) fn describe(value: &JsValue) -> String {
    value
        .dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .or_else(|| value.as_string())
        .unwrap_or_else(|| format!("{value:?}"))
}

/// Shows an `<input type=file multiple>` and sends the chosen files.
fn pick_files(messenger: Messenger) -> Result<(), JsValue> {
    let document = web_sys::window().and_then(|w| w.document()).ok_or_else(|| js_error("no document"))?;
    let input = document.create_element("input")?.dyn_into::<web_sys::HtmlInputElement>()?;
    input.set_type("file");
    input.set_multiple(true);
    input.set_accept(".obj,.mtl,.png,.jpg,.jpeg,.gif,.json");
    let picked = input.clone();
    let on_change = Closure::once_into_js(move || {
        let Some(list) = picked.files() else { return };
        let files: Vec<web_sys::File> = (0..list.length()).filter_map(|i| list.get(i)).collect();
        wasm_bindgen_futures::spawn_local(read_files(files, messenger));
    });
    input.set_onchange(Some(on_change.unchecked_ref()));
    input.click();
    Ok(())
}

/// Offers `contents` as a download named `name`.
fn download(name: &str, contents: &[u8]) -> Result<(), JsValue> {
    let document = web_sys::window().and_then(|w| w.document()).ok_or_else(|| js_error("no document"))?;
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(contents));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(arap_editor::SavedKind::of(name).mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob)?;
    let anchor = document.create_element("a")?.dyn_into::<web_sys::HtmlAnchorElement>()?;
    anchor.set_href(&url);
    anchor.set_download(name);
    anchor.click();
    // Free the blob once the download has started.
    let revoke = Closure::once_into_js(move || {
        let _ = web_sys::Url::revoke_object_url(&url);
    });
    web_sys::window()
        .ok_or_else(|| js_error("no window"))?
        .set_timeout_with_callback_and_timeout_and_arguments_0(revoke.unchecked_ref(), 10_000)?;
    Ok(())
}
