//! Where the web editor keeps its autosaved scene: `localStorage`, under
//! one key. A write that fails (over the browser's quota) leaves the
//! previous autosave in place.

use crate::js::describe;

/// The `localStorage` key of the autosaved scene.
const AUTOSAVE_KEY: &str = "arap-editor-autosave";

fn local_storage() -> Option<web_sys::Storage> {
    web_sys::window()?.local_storage().ok().flatten()
}

/// Replaces the autosave with `scene_json`.
///
/// # Errors
/// A message for the status bar: no storage, or the scene is too big for it.
pub(super) fn store(scene_json: &str) -> Result<(), String> {
    let storage = local_storage().ok_or("this browser keeps no local storage")?;
    storage.set_item(AUTOSAVE_KEY, scene_json).map_err(|e| {
        format!(
            "the scene ({:.1} MB) is too big for the browser's storage, so it is not autosaved: use Save scene ({})",
            scene_json.len() as f64 / 1e6,
            describe(&e)
        )
    })
}

/// The autosaved scene, if there is one.
pub(super) fn load() -> Option<String> {
    local_storage()?.get_item(AUTOSAVE_KEY).ok().flatten()
}
