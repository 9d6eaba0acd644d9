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
//! Every key and mouse binding is in one table, `src/keys.rs`: the shortcuts
//! are dispatched from it, the editor lists it in its help window (`?` or
//! F1, or the toolbar's `?`), and README.md's list of controls is checked
//! against it by a test.
//!
//! Pins have the kinds of After Effects' Puppet (position, advanced, bend;
//! `pin.rs`), turned and scaled by the rotation ring of the selected pin;
//! the solver's mode (Rigid / Normal / Distort), a starch brush and a
//! distortion view complete them (README.md describes them).
//!
//! The editor opens on the bundled character (`assets/character.png`,
//! meshed at load) with its feet and a hand pinned, ready for a first drag.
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
//! Besides the fields of `docs/formats.md`, the [`Snapshot`] JSON has `"frames"`,
//! `"busy"`, `"frame_ms"`, `"welcome"` (the first-visit hint is shown),
//! `"help"` (the list of controls is shown),
//! `"picture"` (`{"width", "height", "density", "mesh_ms"}` for a picture
//! document, else `null`) and `"progress"` (`{"label", "fraction"}` while a
//! picture is meshed, else `null`), and the pins' part: `"kind"`,
//! `"rotation"` and `"scale"` in each handle, `"selected"`, `"hovered"`,
//! `"mode"`, `"inverted"` (flipped triangles), `"distortion_view"`, `"tool"`
//! and `"starch"` (see `SCENE.md`).
//!
//! `globalThis.arapStats()` ([`Snapshot::stats_json`]) is the cheap part:
//! counts, `"ready"`, `"solve_ms"`, `"frame_ms"` (the last frame, eframe's
//! measure), `"drag_frame_ms"` (the last frame that solved without
//! factorising: what a drag frame costs the editor, solve and drawing),
//! `"load_ms"`, `"progress"`, `"fill"` and `"error"` (`docs/formats.md`).
//!
//! The panels' rectangles ([`Layout`]) are served apart: `globalThis.arapLayout()`
//! on the web, and natively the file named by `ARAP_LAYOUT_REPORT`, rewritten
//! when the layout changes.

mod app;
mod distortion;
mod document;
mod export;
mod geometry;
mod gl_fill;
mod input;
mod key_edits;
mod keys;
mod layout;
pub mod mask;
mod mesh_prep;
mod model;
#[cfg(not(target_arch = "wasm32"))]
mod native;
mod onion;
mod opening;
mod pick;
mod picture;
mod picture_ui;
mod pin;
mod platform;
mod progress_box;
mod recorder;
mod refactor;
mod restore;
mod scene;
mod starch;
mod state;
mod timeline;
mod view;
mod welcome;

pub use app::{App, EditorOptions};
pub use input::InputFile;
pub use layout::Layout;
pub use model::prepare_mesh_file;
#[cfg(not(target_arch = "wasm32"))]
pub use native::NativePlatform;
pub use picture::{MeshedPicture, mesh_picture_file, stage_label};
pub use platform::{Cancel, MeshRequest, Message, Messenger, PictureRequest, Platform, RefactorRequest, SavedKind};
pub use refactor::refactor_mesh;
pub use restore::Restore;
pub use state::{MaskState, PictureState, SharedState, Snapshot};

/// The egui/eframe version the editor is built with, re-exported so the web
/// entry point uses the very same one.
pub use eframe;
