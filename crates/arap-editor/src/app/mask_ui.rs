//! The mask tool of picture documents: the picture shown at rest with its
//! silhouette (the outside darkened, cuts in red, the outline drawn), the
//! tool's box (background choice, threshold slider, brush add / remove and
//! its radius, cut, the part count) and its strokes. Every correction is an
//! undo step and meshes the picture again on the worker, keeping the pins
//! on their picture points (`App::remesh_for_mask`).
//!
//! Strokes are taken in the picture's coordinates (the rest mesh's: pixels,
//! y up), which is why the tool shows the picture at rest.

use std::sync::Arc;

use arap::picture::{Background, MaskEdit, SilhouetteSource};
use eframe::egui::{self, Color32, Pos2, Rect, Shape, Stroke, TextureOptions, pos2};
use glam::DVec2;

use super::gestures::{Gesture, StrokeKind};
use super::{App, Tool};
use crate::keys::{Action, tooltip};
use crate::mask::{SilhouetteInfo, THRESHOLD_RANGE};

/// The mask tool's settings and the overlay texture of the shown silhouette.
pub(super) struct MaskUi {
    pub stroke: StrokeKind,
    /// The brush's radius in screen points (a stroke converts it to pixels).
    pub radius: f32,
    /// The threshold under the slider while it is dragged.
    threshold_editing: Option<f32>,
    /// The silhouette the overlay texture shows, and the texture.
    overlay: Option<(Arc<SilhouetteInfo>, egui::TextureHandle)>,
}

impl Default for MaskUi {
    fn default() -> Self {
        Self { stroke: StrokeKind::Add, radius: 12.0, threshold_editing: None, overlay: None }
    }
}

/// The threshold slider's decimals, and the smallest step it shows.
const THRESHOLD_DECIMALS: usize = 3;
const THRESHOLD_STEP: f32 = 0.001;

/// A cut's width on screen, in points (at least a grid cell in the picture).
const CUT_POINTS: f64 = 3.0;

impl App {
    /// Switches the mask tool on or off (picture documents only). On, it
    /// fits the picture's frame in view.
    pub(super) fn toggle_mask_tool(&mut self) {
        let is_picture = self.doc.as_ref().is_some_and(|d| d.picture.is_some());
        if self.tool == Tool::Mask || !is_picture {
            self.needs_fit |= self.tool == Tool::Mask;
            self.tool = Tool::Pins;
            return;
        }
        self.tool = Tool::Mask;
        self.needs_fit = true;
        if let Some(doc) = &mut self.doc
            && doc.picture.as_ref().is_some_and(|p| p.silhouette.is_none())
        {
            // A picture restored from a scene: mesh it to find its silhouette.
            doc.request_remesh();
        }
    }

    /// Starts a stroke at the screen point `pos` (`alt`: the other of add
    /// and remove).
    pub(super) fn start_mask_stroke(&mut self, pos: Pos2, alt: bool) {
        let stroke = match (self.mask_ui.stroke, alt) {
            (StrokeKind::Add, true) => StrokeKind::Remove,
            (StrokeKind::Remove, true) => StrokeKind::Add,
            (s, _) => s,
        };
        let point = self.view.to_mesh(self.canvas, pos);
        self.gesture = Gesture::MaskStroke { stroke, points: vec![point] };
    }

    /// Extends the stroke to `pos` (points closer than a screen point to
    /// the last are skipped).
    pub(super) fn extend_mask_stroke(&mut self, pos: Pos2) {
        let point = self.view.to_mesh(self.canvas, pos);
        let min = 1.0 / self.view.scale;
        if let Gesture::MaskStroke { points, .. } = &mut self.gesture
            && points.last().is_none_or(|p| p.distance(point) >= min)
            && points.len() < arap::picture::MAX_STROKE_POINTS
        {
            points.push(point);
        }
    }

    /// Ends a stroke: one correction (and undo step), meshed again.
    pub(super) fn finish_mask_stroke(&mut self, stroke: StrokeKind, points: Vec<DVec2>) {
        let pixels_per_point = 1.0 / self.view.scale;
        let Some(doc) = &mut self.doc else { return };
        let edit = match stroke {
            StrokeKind::Add => MaskEdit::Add { points, radius: f64::from(self.mask_ui.radius) * pixels_per_point },
            StrokeKind::Remove => {
                MaskEdit::Remove { points, radius: f64::from(self.mask_ui.radius) * pixels_per_point }
            }
            StrokeKind::Cut if points.len() < 2 => return,
            StrokeKind::Cut => MaskEdit::Cut { points, width: (CUT_POINTS * pixels_per_point).max(1.0) },
        };
        if let Err(e) = edit.validate() {
            self.error = Some(format!("mask: {e}"));
            return;
        }
        let mut mask = doc.mask().clone();
        mask.edits.push(edit);
        doc.set_mask(mask);
    }

    /// The mask tool's box over the canvas's top-left corner.
    pub(super) fn mask_box(&mut self, ctx: &egui::Context) -> Option<Rect> {
        if self.tool != Tool::Mask {
            return None;
        }
        let doc = self.doc.as_ref()?;
        let picture = doc.picture.as_ref()?;
        let info = picture.silhouette.clone();
        let wanted = doc.mask().clone();
        let mac = Self::mac(ctx);
        let mut new_mask = None;
        // Where the stroke buttons are (in the layout, for tests and scripts).
        let mut buttons: Vec<(&'static str, Rect)> = Vec::new();
        let (rect, ()) = self.tool_box(ctx, "arap-mask", 560.0, |app, ui| {
            ui.horizontal_wrapped(|ui| {
                ui.strong("Mask");
                let opaque = info.as_ref().is_none_or(|i| i.can_remove_background);
                let mut background = wanted.background;
                let remove_label = if opaque { "Remove background" } else { "Use alpha" };
                ui.selectable_value(&mut background, Background::Auto, "Auto").on_hover_text(
                    "Remove a plain or paper background when the picture has one, else use the whole picture \
                         (a picture with transparency uses its alpha)",
                );
                ui.selectable_value(&mut background, Background::Remove, remove_label)
                    .on_hover_text("Keep only the drawing, found on its paper or plain background");
                ui.selectable_value(&mut background, Background::Keep, "Whole picture")
                    .on_hover_text("Mesh the picture's whole rectangle");
                if background != wanted.background {
                    new_mask = Some(crate::mask::MaskSettings { background, ..wanted.clone() });
                }
            });
            ui.horizontal_wrapped(|ui| {
                let shown = info.as_ref().and_then(|i| i.threshold);
                let automatic = info.as_ref().and_then(|i| i.automatic_threshold);
                let enabled = shown.is_some();
                let mut t = app.mask_ui.threshold_editing.or(wanted.threshold).or(shown).unwrap_or(0.5);
                let response = ui
                    .add_enabled(
                        enabled,
                        egui::Slider::new(&mut t, THRESHOLD_RANGE).text("threshold").fixed_decimals(THRESHOLD_DECIMALS),
                    )
                    .on_hover_text(
                        "How different from the paper a pixel must be to belong to the drawing (for a picture \
                             with transparency: the alpha); meshes again when released",
                    );
                if response.dragged() {
                    app.mask_ui.threshold_editing = Some(t);
                } else if response.drag_stopped() || response.changed() {
                    app.mask_ui.threshold_editing = None;
                    // The slider rounds what it shows to its decimals, and
                    // reports that rounding as a change on its first frame:
                    // only a step it can show is the user's.
                    let current = wanted.threshold.or(shown);
                    if current.is_none_or(|c| (t - c).abs() >= THRESHOLD_STEP / 2.0) {
                        new_mask = Some(crate::mask::MaskSettings { threshold: Some(t), ..wanted.clone() });
                    }
                }
                let auto_label = match automatic {
                    Some(a) => format!("Auto ({a:.3})"),
                    None => "Auto".into(),
                };
                if ui
                    .add_enabled(enabled && wanted.threshold.is_some(), egui::Button::new(auto_label))
                    .on_hover_text("Back to the automatic threshold")
                    .clicked()
                {
                    new_mask = Some(crate::mask::MaskSettings { threshold: None, ..wanted.clone() });
                }
            });
            ui.horizontal_wrapped(|ui| {
                let s = &mut app.mask_ui.stroke;
                let add = ui.selectable_value(s, StrokeKind::Add, "Add").on_hover_text("Paint the silhouette in");
                let remove = ui
                    .selectable_value(s, StrokeKind::Remove, "Remove")
                    .on_hover_text("Paint the silhouette out (or hold Alt while adding)");
                let cut = ui
                    .selectable_value(s, StrokeKind::Cut, "Cut")
                    .on_hover_text("Drag a line between parts that touch (legs drawn close together)");
                buttons.extend([("mask-add", add.rect), ("mask-remove", remove.rect), ("mask-cut", cut.rect)]);
                ui.add_enabled(
                    app.mask_ui.stroke != StrokeKind::Cut,
                    egui::Slider::new(&mut app.mask_ui.radius, 2.0..=120.0).text("radius").integer(),
                );
                if ui
                    .add_enabled(!wanted.edits.is_empty(), egui::Button::new("Clear"))
                    .on_hover_text("Remove every brush stroke and cut (undoable)")
                    .clicked()
                {
                    new_mask = Some(crate::mask::MaskSettings { edits: Vec::new(), ..wanted.clone() });
                }
                if ui.button("Done").on_hover_text(tooltip(Action::MaskTool, mac)).clicked() {
                    app.tool = Tool::Pins;
                    app.needs_fit = true;
                }
            });
            let summary = match &info {
                Some(i) => {
                    let parts = if i.parts == 1 { "1 part".to_string() } else { format!("{} parts", i.parts) };
                    let source = match i.source {
                        SilhouetteSource::Alpha => "from the picture's transparency",
                        SilhouetteSource::RemovedBackground => "background removed",
                        _ => "the whole picture",
                    };
                    format!("{parts}, {source}, {:.1} % of the picture", 100.0 * i.inside_fraction())
                }
                None => "Finding the silhouette...".into(),
            };
            let edits = match wanted.edits.len() {
                0 => String::new(),
                1 => ", 1 correction".into(),
                n => format!(", {n} corrections"),
            };
            ui.label(format!("{summary}{edits}"));
        });
        if let Some(mask) = new_mask
            && let Some(doc) = &mut self.doc
        {
            doc.set_mask(mask);
        }
        self.layout.overlays.extend(buttons);
        Some(rect)
    }

    /// Draws the mask tool's canvas: the picture at rest, the silhouette's
    /// overlay, the mesh's outline, the stroke under way and the pins'
    /// picture points.
    pub(super) fn paint_mask(&mut self, ctx: &egui::Context, painter: &egui::Painter) {
        if self.picture_texture.is_none()
            && let Some(image) = &self.picture_image
        {
            self.picture_texture = Some(ctx.load_texture("picture", image.clone(), TextureOptions::LINEAR));
        }
        let Some(doc) = &self.doc else { return };
        let Some(picture) = &doc.picture else { return };
        let (w, h) = (f64::from(picture.width), f64::from(picture.height));
        let to_screen = |p: DVec2| self.view.to_screen(self.canvas, p);
        let frame = Rect::from_two_pos(to_screen(DVec2::new(0.0, h)), to_screen(DVec2::new(w, 0.0)));
        // The whole picture, paper and all: what may be added is on it.
        if let Some(texture) = self.picture_texture.as_ref().or(self.texture.as_ref()) {
            let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
            painter.image(texture.id(), frame, uv, Color32::WHITE);
        }
        if let Some(info) = &picture.silhouette {
            let stale = self.mask_ui.overlay.as_ref().is_none_or(|(shown, _)| !Arc::ptr_eq(shown, info));
            if stale {
                let texture = ctx.load_texture("mask-overlay", info.overlay_image(), TextureOptions::NEAREST);
                self.mask_ui.overlay = Some((info.clone(), texture));
            }
            if let Some((_, texture)) = &self.mask_ui.overlay {
                // The grid's cells may reach past the picture's edge.
                let m = &info.mask;
                let block = f64::from(m.block());
                let u = (w / (m.columns() as f64 * block)) as f32;
                let v = (h / (m.rows() as f64 * block)) as f32;
                painter.image(texture.id(), frame, Rect::from_min_max(pos2(0.0, 0.0), pos2(u, v)), Color32::WHITE);
            }
        }
        let rest = doc.rest();
        let mut outline = egui::Mesh::default();
        for &[a, b] in doc.boundary_edges() {
            let (p, q) = (to_screen(rest[a as usize]), to_screen(rest[b as usize]));
            let d = q - p;
            let len = d.length();
            if len <= 1e-3 || len.is_nan() {
                continue;
            }
            let n = egui::vec2(-d.y, d.x) / len * 0.9;
            let base = outline.vertices.len() as u32;
            for v in [p + n, p - n, q - n, q + n] {
                outline.colored_vertex(v, Color32::from_rgb(80, 230, 255));
            }
            outline.add_triangle(base, base + 1, base + 2);
            outline.add_triangle(base, base + 2, base + 3);
        }
        painter.add(Shape::mesh(outline));
        for pin in &doc.pins {
            if let Ok(p) = pin.handle.position(doc.mesh(), rest) {
                let s = to_screen(p);
                painter.circle_filled(s, 4.0, Color32::from_rgb(255, 214, 10));
                painter.circle_stroke(s, 4.0, Stroke::new(1.0, Color32::BLACK));
            }
        }
        if let Gesture::MaskStroke { stroke, points } = &self.gesture {
            let screen: Vec<Pos2> = points.iter().map(|&p| to_screen(p)).collect();
            let (width, colour) = match stroke {
                StrokeKind::Add => (2.0 * self.mask_ui.radius, Color32::from_rgba_unmultiplied(90, 220, 120, 110)),
                StrokeKind::Remove => (2.0 * self.mask_ui.radius, Color32::from_rgba_unmultiplied(30, 30, 60, 150)),
                StrokeKind::Cut => (CUT_POINTS as f32, Color32::from_rgb(255, 60, 60)),
            };
            if screen.len() == 1 {
                painter.circle_filled(screen[0], 0.5 * width, colour);
            } else {
                painter.add(Shape::line(screen, Stroke::new(width, colour)));
            }
        } else if let Some(at) = self.brush_at.filter(|_| self.mask_ui.stroke != StrokeKind::Cut) {
            painter.circle_stroke(at, self.mask_ui.radius, Stroke::new(2.5, Color32::from_black_alpha(120)));
            painter.circle_stroke(at, self.mask_ui.radius, Stroke::new(1.0, Color32::WHITE));
        }
    }
}
