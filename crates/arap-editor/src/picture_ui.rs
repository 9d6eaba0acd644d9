//! The editor's picture controls: the meshing job (started through
//! [`Platform::mesh_picture`], with a progress bar and Cancel), the density
//! slider of picture documents, and the PNG export button.

use eframe::egui::{self, ColorImage, Rect};
use web_time::Instant;

use crate::document::Document;
use crate::input::{InputFile, base_name};
use crate::keys;
use crate::mask::MaskSettings;
use crate::model::{Model, model_from_picture};
use crate::picture::{DENSITY_RANGE, MeshedPicture, stage_label};
use crate::platform::{Cancel, Messenger, PictureRequest, Platform};

/// Why a picture is being meshed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// A picture just dropped or opened: it becomes the document.
    Open,
    /// The open picture at another density: the pins move onto the new mesh.
    Remesh,
    /// The open picture with other silhouette settings (a correction, or
    /// its undo): as [`Purpose::Remesh`], with the texture cut out anew.
    Recut,
    /// A picture document opened from a scene (its mesh is the scene's):
    /// only its textures are taken, cut out off the UI thread.
    Retexture,
}

/// A picture job's result, by its purpose (returned once per job and
/// matched at once, never stored: its size does not matter).
#[allow(clippy::large_enum_variant)]
pub(crate) enum Finished {
    /// The document to open ([`Purpose::Open`]) or to remesh into.
    Model(Purpose, Result<Model, String>),
    /// The textures of the open picture, for [`Purpose::Retexture`]: the
    /// picture file they are for, the texture, the picture as it is when
    /// that differs.
    Textures(InputFile, Result<(ColorImage, Option<ColorImage>), String>),
}

/// What the user asked for in the picture controls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Action {
    Remesh(u32),
    ExportPng,
}

struct Running {
    id: u64,
    name: String,
    file: InputFile,
    density: u32,
    mask: MaskSettings,
    purpose: Purpose,
    fraction: f32,
    started: Instant,
    cancel: Cancel,
}

/// The picture job (at most one at a time) and the slider's state.
#[derive(Default)]
pub(crate) struct PictureUi {
    next_id: u64,
    running: Option<Running>,
    /// The density under the slider while it is dragged.
    editing: Option<u32>,
    /// How long the last meshing took, from request to result (ms).
    pub last_mesh_ms: Option<f64>,
}

impl PictureUi {
    /// Meshes `file` at `density` with the silhouette settings `mask` on a
    /// worker, cancelling any meshing under way, with the textures unless
    /// it is a [`Purpose::Remesh`] (the document keeps its own).
    pub fn start(
        &mut self,
        platform: &dyn Platform,
        messenger: &Messenger,
        file: InputFile,
        density: u32,
        mask: MaskSettings,
        purpose: Purpose,
    ) {
        let texture = purpose != Purpose::Remesh;
        self.cancel();
        self.next_id += 1;
        let id = self.next_id;
        let request = PictureRequest { id, file: file.clone(), density, mask: mask.clone(), texture };
        let cancel = platform.mesh_picture(request, messenger.clone());
        let name = base_name(&file.name).to_string();
        self.running =
            Some(Running { id, name, file, density, mask, purpose, fraction: 0.0, started: Instant::now(), cancel });
    }

    /// Stops the meshing under way, if any.
    pub fn cancel(&mut self) {
        if let Some(running) = self.running.take() {
            running.cancel.cancel();
        }
    }

    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    pub fn progress(&mut self, id: u64, fraction: f32) {
        if let Some(running) = self.running.as_mut().filter(|r| r.id == id) {
            running.fraction = running.fraction.max(fraction);
        }
    }

    /// The label and fraction of the meshing under way.
    pub fn status(&self) -> Option<(String, f32)> {
        let r = self.running.as_ref()?;
        let verb = match r.purpose {
            Purpose::Open => "Meshing",
            Purpose::Remesh | Purpose::Recut => "Remeshing",
            Purpose::Retexture => return Some((format!("Preparing the texture of {}", r.name), r.fraction)),
        };
        let label = format!("{verb} {} at density {}: {}", r.name, r.density, stage_label(r.fraction));
        Some((label, r.fraction))
    }

    /// The document model for the result of meshing `id` (`None` for a
    /// result nobody waits for any more): the solver's precomputation runs
    /// here.
    pub fn finish(&mut self, id: u64, result: Result<Box<MeshedPicture>, String>) -> Option<Finished> {
        let running = self.running.take_if(|r| r.id == id)?;
        self.last_mesh_ms = Some(running.started.elapsed().as_secs_f64() * 1e3);
        if running.purpose == Purpose::Retexture {
            let textures = result.and_then(|meshed| {
                let texture = meshed.texture.ok_or_else(|| format!("{}: no texture came back", running.name))?;
                Ok((texture, meshed.picture_texture))
            });
            return Some(Finished::Textures(running.file, textures));
        }
        let model = result.and_then(|meshed| model_from_picture(running.file, running.density, running.mask, *meshed));
        Some(Finished::Model(running.purpose, model))
    }

    /// The density shown: the one being dragged or meshed, else the document's.
    pub fn shown_density(&self, doc: &Document) -> Option<u32> {
        let current = doc.picture.as_ref()?.density;
        Some(self.editing.or_else(|| self.running.as_ref().map(|r| r.density)).unwrap_or(current))
    }

    /// The toolbar controls for a picture document: a density slider
    /// (remeshing when released, not while dragged) and Export PNG.
    /// `mac`: name macOS's keys in the tooltips.
    pub fn toolbar(&mut self, ui: &mut egui::Ui, doc: Option<&Document>, mac: bool) -> Option<Action> {
        let doc = doc?;
        let current = doc.picture.as_ref()?.density;
        let mut density = self.shown_density(doc).unwrap_or(current);
        let mut action = None;
        ui.separator();
        let key = |action| keys::binding(action).map(|b| keys::keys_label(b, mac)).unwrap_or_default();
        let hint = format!(
            "About this many triangle edges across the picture: remeshes when released, keeping the pins ({} / {})",
            key(keys::Action::DensityDown),
            key(keys::Action::DensityUp)
        );
        let response = ui
            .add(egui::Slider::new(&mut density, DENSITY_RANGE).logarithmic(true).text("density"))
            .on_hover_text(hint);
        if response.dragged() {
            self.editing = Some(density);
        } else if response.drag_stopped() || response.changed() {
            self.editing = None;
            let target = self.running.as_ref().map_or(current, |r| r.density);
            if density != target {
                action = Some(Action::Remesh(density));
            }
        }
        action
    }

    /// The next density for the `[` (`up == false`) and `]` keys: a step of
    /// about 25%.
    pub fn stepped_density(&self, doc: &Document, up: bool) -> Option<u32> {
        let d = self.shown_density(doc)?;
        let next = if up { (d + 1).max(d * 5 / 4) } else { (d - 1).min(d * 4 / 5) };
        Some(next.clamp(*DENSITY_RANGE.start(), *DENSITY_RANGE.end()))
    }

    /// The progress box over the canvas, with Cancel, while a meshing runs.
    pub fn overlay(&mut self, ctx: &egui::Context, canvas: Rect) {
        let Some((label, fraction)) = self.status() else { return };
        // A quick remesh (a mask correction, a density step) shows no box,
        // nor does a scene's texture (the document is usable meanwhile):
        // the canvas stays usable and the status bar says what runs.
        let quick = self.running.as_ref().is_some_and(|r| {
            r.purpose == Purpose::Retexture
                || (r.purpose != Purpose::Open && r.started.elapsed() < std::time::Duration::from_millis(400))
        });
        if quick {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
            return;
        }
        if crate::progress_box::show(
            ctx,
            "picture-progress",
            canvas,
            crate::progress_box::Place::Middle,
            label,
            fraction,
        ) {
            self.cancel();
        }
    }
}
