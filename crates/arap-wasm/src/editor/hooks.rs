//! The functions the editor defines on `globalThis` for tests and scripts:
//! `arapState()` (the editor's `Snapshot` as JSON, see `docs/formats.md`),
//! `arapLayout()` (the panels' rectangles, `arap_editor::Layout` as JSON),
//! `arapStats()` (a few numbers, cheap at any mesh size) and, on
//! pages opened with `?test-panic`, `arapDebugPanic()`.

use arap_editor::{Message, Messenger, SharedState, Snapshot};
use wasm_bindgen::prelude::*;

/// Defines `globalThis.arapState()`: the latest snapshot as JSON, with screen
/// positions in CSS pixels from the page's top-left.
pub(super) fn install_state_hook(state: &SharedState, canvas: web_sys::HtmlCanvasElement) -> Result<(), JsValue> {
    install_snapshot_hook("arapState", state, canvas, |snapshot, origin| snapshot.to_json(origin))
}

/// Defines `globalThis.arapLayout()`: where the editor's panels are, in CSS
/// pixels from the page's top-left (`arap_editor::Layout::to_json`).
pub(super) fn install_layout_hook(state: &SharedState, canvas: web_sys::HtmlCanvasElement) -> Result<(), JsValue> {
    install_snapshot_hook("arapLayout", state, canvas, |snapshot, origin| snapshot.layout.to_json(origin))
}

/// Defines `globalThis.arapStats()`: the document's numbers
/// (`Snapshot::stats_json`) and the module's memory in bytes
/// (`memory_bytes`, which only grows: a soak test watches it).
pub(super) fn install_stats_hook(state: &SharedState, canvas: web_sys::HtmlCanvasElement) -> Result<(), JsValue> {
    install_snapshot_hook("arapStats", state, canvas, |snapshot, _| {
        let mut json = snapshot.stats_json();
        if json.ends_with('}') {
            json.pop();
            json.push_str(&format!(",\"memory_bytes\":{}}}", crate::solver::memory_bytes()));
        }
        json
    })
}

/// Defines `globalThis[name]()`: `json` of the latest snapshot, given the
/// canvas's top-left in CSS pixels from the page's top-left (so that screen
/// positions read in the page's coordinates, scrolled or not).
fn install_snapshot_hook(
    name: &str,
    state: &SharedState,
    canvas: web_sys::HtmlCanvasElement,
    json: fn(&mut Snapshot, [f64; 2]) -> String,
) -> Result<(), JsValue> {
    let state = state.clone();
    let hook = Closure::<dyn Fn() -> String>::new(move || {
        let rect = canvas.get_bounding_client_rect();
        let (sx, sy) =
            web_sys::window().map_or((0.0, 0.0), |w| (w.scroll_x().unwrap_or(0.0), w.scroll_y().unwrap_or(0.0)));
        let mut snapshot = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        json(&mut snapshot, [rect.left() + sx, rect.top() + sy])
    });
    js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str(name), hook.as_ref())?;
    // The hook lives as long as the page.
    hook.forget();
    Ok(())
}

/// Defines `globalThis.arapDebugPanic()` (only with `?test-panic`): the app
/// panics in its next frame, to test the page's recovery.
pub(super) fn install_debug_panic(messenger: Messenger) {
    let trigger = Closure::<dyn Fn()>::new(move || {
        messenger.send(Message::Panic("arapDebugPanic: a test panic".into()));
    });
    let _ = js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str("arapDebugPanic"), trigger.as_ref());
    trigger.forget();
}
