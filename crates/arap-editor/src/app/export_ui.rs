//! The animation export wired to the app: its controls in the timeline
//! panel, the frames drawn as the canvas shows them, and a few frames solved
//! and written per app frame ([`crate::export`] does the work, without egui).

use arap::DVec2;
use arap::io::gltf::{GltfOptions, GltfTexture, GltfWriter};
use eframe::egui;
use web_time::Duration;

use super::App;
use super::paint::FLAT_COLOUR;
use crate::export::{DEFAULT_FRAME_SIZE, Drawing, Export, ExportKind, MAX_FRAME_SIDE, Step};
use crate::input::file_stem;
use crate::keys::{Action, tooltip};

/// Time an export may take per app frame (at least one frame is done).
const EXPORT_BUDGET: Duration = Duration::from_millis(30);

/// The export under way and the size of drawn frames.
#[derive(Debug)]
pub(super) struct Exporter {
    pub export: Option<Export>,
    /// An export asked for while a new pin was still being placed in the
    /// keys: it starts when the placement (a frame's budget at a time) is
    /// done, so that the page never waits for hundreds of key solves.
    pub queued: Option<ExportKind>,
    frame_size: [u32; 2],
}

impl Default for Exporter {
    fn default() -> Self {
        Self { export: None, queued: None, frame_size: DEFAULT_FRAME_SIZE }
    }
}

/// An egui image (premultiplied) as a straight-alpha RGBA picture.
pub(super) fn rgba_image(image: &egui::ColorImage) -> Result<image::RgbaImage, String> {
    let [w, h] = image.size;
    let raw: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_srgba_unmultiplied()).collect();
    image::RgbaImage::from_raw(w as u32, h as u32, raw).ok_or_else(|| "the texture has a bad size".into())
}

impl App {
    pub(super) fn start_export(&mut self, kind: ExportKind) {
        if self.exporter.export.is_some() {
            return;
        }
        // The export needs every key's final positions of new pins: wait
        // for their placement (see `App::place_keys`) rather than do it all
        // in this frame; and for a new starch field refactored elsewhere.
        let starch_pending = self.doc.as_ref().is_some_and(crate::document::Document::starch_pending);
        if self.anim.timeline.has_pending() || starch_pending {
            self.exporter.queued = Some(kind);
            return;
        }
        self.exporter.queued = None;
        let Some(doc) = &self.doc else { return };
        let Some(animation) = self.anim.timeline.animation().cloned() else {
            self.error = Some("add key frames first: the export runs from the first key to the last".into());
            return;
        };
        let drawing = if kind.draws() {
            match self.export_drawing() {
                Ok(d) => Some(d),
                Err(e) => {
                    self.error = Some(format!("export: {e}"));
                    return;
                }
            }
        } else {
            None
        };
        let obj = (kind == ExportKind::ObjFrames).then(|| doc.obj.clone());
        let t = &self.anim.timeline;
        let stem = file_stem(&doc.name);
        let export = if kind == ExportKind::Gltf {
            self.gltf_writer(&stem, t.fps()).and_then(|w| Export::gltf(&stem, animation, t.interpolation, t.fps(), w))
        } else {
            Export::new(kind, &stem, animation, t.interpolation, t.fps(), drawing, obj)
        };
        match export {
            Ok(export) => {
                self.anim.timeline.playing = false;
                self.exporter.export = Some(export);
            }
            Err(e) => self.error = Some(format!("export: {e}")),
        }
    }

    /// The glTF writer for the open mesh at `fps`: textured with the
    /// document's picture when it has one (whether or not the canvas shows
    /// it: a file for Blender or a game wants its texture), else in the
    /// mesh's flat colour.
    fn gltf_writer(&self, stem: &str, fps: f64) -> Result<GltfWriter, String> {
        let doc = self.doc.as_ref().ok_or("no mesh is open")?;
        // glTF colours are linear; the canvas colour is sRGB.
        let linear = |c: u8| ((f32::from(c) / 255.0 + 0.055) / 1.055).powf(2.4);
        let [r, g, b, _] = FLAT_COLOUR.map(linear);
        let name = if stem.is_empty() { "arap" } else { stem };
        let options = GltfOptions::default().with_name(name).with_base_color([r, g, b, 1.0]);
        let obj = &doc.obj;
        let writer = match &self.texture_image {
            Some(image) if !obj.texcoords.is_empty() => {
                let texture = GltfTexture::from_rgba(&rgba_image(image)?).map_err(|e| e.to_string())?;
                GltfWriter::textured(
                    &obj.mesh,
                    &obj.texcoords,
                    obj.texcoord_triangles.as_deref(),
                    texture,
                    fps,
                    &options,
                )
            }
            _ => GltfWriter::new(&obj.mesh, fps, &options),
        };
        writer.map_err(|e| e.to_string())
    }

    /// Frames show what the canvas shows, fitted to the frame size, with the
    /// texture when it is shown, else in the mesh's flat colour.
    fn export_drawing(&self) -> Result<Drawing, String> {
        let doc = self.doc.as_ref().ok_or("no mesh is open")?;
        let [w, h] = self.exporter.frame_size;
        let lo = self.view.to_mesh(self.canvas, self.canvas.left_bottom());
        let hi = self.view.to_mesh(self.canvas, self.canvas.right_top());
        let view = arap::picture::View::fit(lo.min(hi), lo.max(hi), w, h);
        let n = doc.mesh().vertex_count();
        match (&doc.corner_uvs, &self.texture_image, self.show_texture) {
            (Some(uvs), Some(image), true) => {
                // egui's texture coordinates have v down; the renderer's v is up.
                let uvs: Vec<[DVec2; 3]> =
                    uvs.iter().map(|c| c.map(|p| DVec2::new(f64::from(p.x), 1.0 - f64::from(p.y)))).collect();
                Drawing::new(n, doc.triangles(), &uvs, rgba_image(image)?, view, [w, h])
            }
            _ => Drawing::flat(n, doc.triangles(), FLAT_COLOUR, view, [w, h]),
        }
    }

    /// Solves and writes the next frames of the export under way, and saves
    /// the file when the last is written.
    pub(super) fn export_tick(&mut self, ctx: &egui::Context, now: f64) {
        let (Some(export), Some(doc)) = (&mut self.exporter.export, self.doc.as_mut()) else { return };
        let pins = export.pins().to_vec();
        let mut solve = |targets: &[arap::PinTarget], out: &mut Vec<DVec2>| {
            doc.solve_pose(&pins, targets, out).map_err(|e| e.to_string())
        };
        match export.step(EXPORT_BUDGET, &mut solve) {
            Ok(Step::Running) => ctx.request_repaint(),
            Ok(Step::Done { name, bytes, frames, seconds }) => {
                self.exporter.export = None;
                let note = format!("exported {frames} frames in {seconds:.1} s: {name}");
                self.platform.save_file(name, bytes, self.messenger.clone());
                self.info = Some((note, now));
            }
            Err(e) => {
                self.exporter.export = None;
                self.error = Some(format!("export: {e}"));
            }
        }
    }

    /// The export part of the timeline panel: a button per kind and the
    /// frame size, or the progress with Cancel.
    pub(super) fn export_controls(&mut self, ui: &mut egui::Ui, has_keys: bool) {
        let now = ui.input(|i| i.time);
        match &self.exporter.export {
            Some(export) => {
                let (done, all) = export.progress();
                let text = format!("Exporting {}: {done} / {all}", export.kind().label());
                ui.add(egui::ProgressBar::new(done as f32 / all.max(1) as f32).text(text).desired_width(220.0));
                if ui.button("Cancel").clicked() {
                    self.exporter.export = None;
                    self.info = Some(("export cancelled".into(), now));
                }
            }
            None => {
                let mac = Self::mac(ui.ctx());
                let compact = self.layout.compact;
                ui.menu_button("Export", |ui| {
                    if compact {
                        crate::layout::touch_style(ui);
                    }
                    for kind in [ExportKind::Gif, ExportKind::PngFrames, ExportKind::ObjFrames, ExportKind::Gltf] {
                        let hover = match kind {
                            ExportKind::Gif => tooltip(Action::ExportGif, mac),
                            ExportKind::Gltf => tooltip(Action::ExportGltf, mac),
                            ExportKind::PngFrames => tooltip(Action::ExportPngFrames, mac),
                            ExportKind::ObjFrames => tooltip(Action::ExportObjFrames, mac),
                        };
                        if ui.add_enabled(has_keys, egui::Button::new(kind.label())).on_hover_text(hover).clicked() {
                            self.start_export(kind);
                            ui.close();
                        }
                    }
                    ui.horizontal(|ui| {
                        ui.label("Frame size");
                        let [w, h] = &mut self.exporter.frame_size;
                        ui.add(egui::DragValue::new(w).range(1..=MAX_FRAME_SIDE)).on_hover_text("frame width (px)");
                        ui.label("x");
                        ui.add(egui::DragValue::new(h).range(1..=MAX_FRAME_SIDE)).on_hover_text("frame height (px)");
                    });
                    if !has_keys {
                        ui.weak("Add key frames to export an animation");
                    }
                });
            }
        }
    }
}
