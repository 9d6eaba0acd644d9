//! The arap editor: an [`eframe`] app to pin and drag 2D meshes with the
//! as-rigid-as-possible solver of the [`arap`] crate, in the manner of
//! Photoshop's Puppet Warp.
//!
//! The same [`App`] runs natively (`cargo run --release -p arap-editor`) and
//! on the web (the `arap-wasm` crate starts it in a canvas with
//! `eframe::WebRunner`). Everything that differs between the two (file
//! pickers, reading dropped files, downloads) goes through the [`Platform`]
//! trait, so this crate knows nothing of `wasm-bindgen`.
//!
//! # Controls
//! - click on the mesh: add a pin there (on a vertex when the click is within
//!   a few pixels of one), and keep the button down to drag it;
//! - drag a pin: move it (and every other selected pin with it);
//! - shift-click a pin: add it to / remove it from the selection;
//!   shift-drag on empty space: box selection;
//! - Alt-click or right-click a pin: remove it;
//! - drag empty space or the middle button: pan; wheel or pinch: zoom;
//! - Ctrl+Z / Ctrl+Shift+Z (or Ctrl+Y): undo / redo; Delete: remove the
//!   selected pins; F: fit to view; W: wireframe; Ctrl+O / Ctrl+S: open /
//!   export.
//!
//! Dropping an `.obj` (with its `.mtl` and texture, if any) loads it.
//! Dropping a picture meshes its opaque region (as `arap mesh-image` does)
//! and opens it textured, except on a mesh that has texture coordinates but
//! no texture yet, which takes the picture as its texture. Meshing runs off
//! the UI thread ([`Platform::mesh_picture`]: a thread natively, a Web Worker
//! on the web) with a progress box and Cancel (or Escape). A picture document
//! has a density slider (`[` / `]`) that remeshes it when released, keeping
//! each pin on its image point and its target (and those of the undo
//! history), and Export PNG (Ctrl+E): the deformed picture at the
//! picture's size and framing, as `arap render` draws it.
//!
//! # Automation hook
//! Besides the fields of `FORMATS.md`, the [`Snapshot`] JSON has `"frames"`,
//! `"busy"`, `"frame_ms"`, `"welcome"` (the first-visit hint is shown),
//! `"picture"` (`{"width", "height", "density", "mesh_ms"}` for a picture
//! document, else `null`) and `"progress"` (`{"label", "fraction"}` while a
//! picture is meshed, else `null`).

mod app;
mod document;
mod export;
mod files;
mod geometry;
mod picture;
mod picture_ui;
mod recorder;
mod restore;
mod scene;
mod state;
mod timeline;
mod view;
mod welcome;

pub use app::{App, EditorOptions};
pub use files::{Cancel, InputFile, Message, Messenger, PictureRequest, Platform, SavedKind};
pub use picture::{MeshedPicture, mesh_picture_file, stage_label};
pub use restore::Restore;
pub use state::{PictureState, SharedState, Snapshot};

#[cfg(not(target_arch = "wasm32"))]
pub use files::NativePlatform;

/// The egui/eframe version the editor is built with, re-exported so the web
/// entry point uses the very same one.
pub use eframe;
