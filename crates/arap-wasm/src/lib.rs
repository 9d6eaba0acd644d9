//! The web side of arap: the only crate that knows `wasm-bindgen`.
//!
//! For now it holds the web entry point of the editor: [`start`] (exported
//! to JavaScript as `start(canvasId)`) runs [`arap_editor::App`] in a
//! `<canvas>` with `eframe::WebRunner`, and defines
//! `globalThis.arapState()` (see `FORMATS.md`). It also implements the
//! editor's [`arap_editor::Platform`] with browser APIs: `<input type=file>`
//! to open files, reading dropped files, and downloads.
//!
//! Built by `cargo xtask dist` (`cargo build --target wasm32-unknown-unknown`
//! plus wasm-bindgen); on other targets this crate is empty.

#[cfg(target_arch = "wasm32")]
mod web;

#[cfg(target_arch = "wasm32")]
pub use web::start;
