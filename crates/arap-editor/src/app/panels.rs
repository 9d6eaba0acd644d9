//! The toolbar (files, undo, view, the picture controls, help) and the
//! status bar (what is running, the mesh's numbers, notes and errors).

use eframe::egui::{self, Color32};

use super::App;
use crate::input::base_name;
use crate::keys::{Action, tooltip};

impl App {
    pub(super) fn toolbar(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let mac = Self::mac(&ctx);
        ui.horizontal_wrapped(|ui| {
            ui.strong("arap");
            ui.separator();
            if ui.button("Open...").on_hover_text(tooltip(Action::Open, mac)).clicked() {
                self.perform(&ctx, Action::Open);
            }
            let has_doc = self.doc.is_some();
            if ui
                .add_enabled(has_doc, egui::Button::new("Export OBJ"))
                .on_hover_text(tooltip(Action::ExportObj, mac))
                .clicked()
            {
                self.perform(&ctx, Action::ExportObj);
            }
            if let Some(action) = self.pictures.toolbar(ui, self.doc.as_ref(), mac) {
                self.picture_action(&ctx, action);
            }
            ui.separator();
            let (can_undo, can_redo, has_pins) =
                self.doc.as_ref().map_or((false, false, false), |d| (d.can_undo(), d.can_redo(), !d.pins.is_empty()));
            if ui.add_enabled(can_undo, egui::Button::new("Undo")).on_hover_text(tooltip(Action::Undo, mac)).clicked() {
                self.perform(&ctx, Action::Undo);
            }
            if ui.add_enabled(can_redo, egui::Button::new("Redo")).on_hover_text(tooltip(Action::Redo, mac)).clicked() {
                self.perform(&ctx, Action::Redo);
            }
            if ui
                .add_enabled(has_pins, egui::Button::new("Reset pose"))
                .on_hover_text("Move every pin back to its rest position")
                .clicked()
                && let Some(doc) = &mut self.doc
            {
                doc.reset_pose();
            }
            if ui.add_enabled(has_pins, egui::Button::new("Clear pins")).clicked()
                && let Some(doc) = &mut self.doc
            {
                doc.clear_pins();
            }
            ui.separator();
            if ui.button("Fit").on_hover_text(tooltip(Action::Fit, mac)).clicked() {
                self.perform(&ctx, Action::Fit);
            }
            ui.checkbox(&mut self.show_wireframe, "Wireframe").on_hover_text(tooltip(Action::ToggleWireframe, mac));
            let has_texture = self.texture.is_some();
            ui.add_enabled(has_texture, egui::Checkbox::new(&mut self.show_texture, "Texture"));
            ui.checkbox(&mut self.show_pins, "Pins");
            ui.separator();
            if ui.selectable_label(self.show_help, "?").on_hover_text(tooltip(Action::ToggleHelp, mac)).clicked() {
                self.perform(&ctx, Action::ToggleHelp);
            }
        });
    }

    pub(super) fn status_bar(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        ui.horizontal_wrapped(|ui| {
            if let Some(label) = &self.jobs.label {
                ui.add(egui::Spinner::new());
                ui.label(label);
                ui.separator();
            } else if self.factorise_next_frame {
                ui.add(egui::Spinner::new());
                ui.label("Factorising...");
                ui.separator();
            }
            if let Some(doc) = &self.doc {
                ui.label(base_name(&doc.name));
                ui.separator();
                ui.label(format!("{} vertices", doc.mesh().vertex_count()));
                ui.label(format!("{} triangles", doc.mesh().triangle_count()));
                ui.label(format!("{} pins ({} selected)", doc.pins.len(), doc.selected.len()));
                ui.separator();
                match doc.solve_ms {
                    Some(ms) => ui.label(format!("solve {ms:.2} ms")),
                    None => ui.label("solve -"),
                };
                if let Some(ms) = doc.factor_ms {
                    ui.label(format!("factorise {ms:.1} ms"));
                }
                ui.label(format!("load {:.0} ms", doc.prepare_ms));
            }
            if let Some((text, since)) = &self.info {
                if now - since < 6.0 {
                    ui.separator();
                    ui.label(text);
                } else {
                    self.info = None;
                }
            }
            if let Some(e) = &self.error {
                ui.separator();
                ui.colored_label(Color32::from_rgb(255, 110, 100), format!("Error: {e}"));
                if ui.small_button("x").on_hover_text("Dismiss").clicked() {
                    self.error = None;
                }
            }
        });
    }
}
