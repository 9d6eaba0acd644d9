//! The web side of arap: the only crate that knows `wasm-bindgen`.
//!
//! For now it holds the web entry point of the editor: [`start`] (exported
//! to JavaScript as `start(canvasId)`) runs [`arap_editor::App`] in a
//! `<canvas>` with `eframe::WebRunner`, and defines
//! `globalThis.arapState()` (see `FORMATS.md`). It also implements the
//! editor's [`arap_editor::Platform`] with browser APIs: `<input type=file>`
//! to open files, reading dropped files, and downloads; and it meshes
//! pictures in a module Web Worker (`picture_worker.rs`, with
//! `web/picture-worker.js`). `start` resolves to an `Editor` handle that the
//! page polls for a panic, to show its message and restart the editor in a
//! fresh instance with the last files (`web/index.html`).
//!
//! It also holds the solver's JavaScript API (`solver.rs`): the `Deformer`
//! class and `meshPicture`, for any page or Node script. `cargo xtask pkg`
//! builds that alone (without the `editor` feature) as an npm package.
//!
//! Built by `cargo xtask dist` (`cargo build --target wasm32-unknown-unknown`
//! plus wasm-bindgen); on other targets this crate is empty.

#[cfg(all(target_arch = "wasm32", feature = "editor"))]
mod web;

#[cfg(all(target_arch = "wasm32", feature = "editor"))]
pub use web::{Editor, start};

#[cfg(all(target_arch = "wasm32", feature = "editor"))]
mod picture_worker;

#[cfg(all(target_arch = "wasm32", feature = "editor"))]
pub use picture_worker::mesh_picture_job;

#[cfg(target_arch = "wasm32")]
mod solver;

#[cfg(target_arch = "wasm32")]
pub use solver::{Deformer, PictureMesh, memory_bytes, mesh_picture};

/// Turns a Rust panic (a bug: no input should cause one) into a readable
/// console message instead of an opaque `unreachable` trap.
#[cfg(target_arch = "wasm32")]
pub(crate) fn install_panic_hook() {
    console_error_panic_hook::set_once();
}
