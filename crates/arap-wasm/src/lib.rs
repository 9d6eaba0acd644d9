//! The web side of arap: the only crate that knows `wasm-bindgen`.
//!
//! - `editor.rs` (feature `editor`): the web entry point of the editor.
//!   [`start`] (exported to JavaScript as `start(canvasId)`) runs
//!   [`arap_editor::App`] in a `<canvas>` and defines `globalThis.arapState()`
//!   (see `docs/formats.md`); it implements the editor's
//!   [`arap_editor::Platform`] with browser APIs (`<input type=file>`, dropped
//!   files, downloads, the autosave), meshes pictures in a module Web
//!   Worker (with `web/picture-worker.js`) and prepares big OBJ files in
//!   another (`web/mesh-worker.js`). `start` resolves to an [`Editor`]
//!   handle that the page polls for a panic, to show its message and restart
//!   the editor in a fresh instance with the last files (`web/index.html`).
//! - `solver.rs`: the solver's JavaScript API, the `Deformer` class and
//!   `meshPicture`, for any page or Node script. `cargo xtask pkg` builds it
//!   alone (without the `editor` feature) as an npm package.
//! - `js.rs`: error conversions both use.
//!
//! Built by `cargo xtask dist` (`cargo build --target wasm32-unknown-unknown`
//! plus wasm-bindgen); on other targets this crate is empty.

#[cfg(all(target_arch = "wasm32", feature = "editor"))]
mod editor;
#[cfg(target_arch = "wasm32")]
mod js;
#[cfg(target_arch = "wasm32")]
mod solver;

#[cfg(all(target_arch = "wasm32", feature = "editor"))]
pub use editor::{Editor, mesh_picture_job, prepare_mesh_job, refactor_job, start};
#[cfg(target_arch = "wasm32")]
pub use solver::{Deformer, PictureMesh, memory_bytes, mesh_picture};

/// Turns a Rust panic (a bug: no input should cause one) into a readable
/// console message instead of an opaque `unreachable` trap.
#[cfg(target_arch = "wasm32")]
pub(crate) fn install_panic_hook() {
    console_error_panic_hook::set_once();
}
