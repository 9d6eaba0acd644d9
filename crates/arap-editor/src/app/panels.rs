//! The toolbar (files, undo, view, the picture controls, help) and the
//! status bar (what is running, the mesh's numbers, notes and errors).
//!
//! Rarely used controls live in menus (File, View; the timeline's Export and
//! Scene) so that one row holds the toolbar from 1024 points up. In the
//! compact layout (a phone, see `layout.rs`) the controls are fingertip-sized,
//! the pose and view controls share the View menu, and the timeline is folded
//! away behind the toolbar's Timeline button.

use eframe::egui::{self, Color32};

use super::App;
use crate::keys::{Action, tooltip};
use crate::layout::touch_style;

impl App {
    pub(super) fn toolbar(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let mac = Self::mac(&ctx);
        let compact = self.layout.compact;
        if compact {
            touch_style(ui);
        }
        ui.horizontal_wrapped(|ui| {
            if !compact {
                ui.strong("arap");
                ui.separator();
            }
            let open_label = if compact { "Open" } else { "Open..." };
            if ui.button(open_label).on_hover_text(tooltip(Action::Open, mac)).clicked() {
                self.perform(&ctx, Action::Open);
            }
            self.file_menu(ui, mac);
            if !compact {
                ui.separator();
            }
            let (can_undo, can_redo) = self.doc.as_ref().map_or((false, false), |d| (d.can_undo(), d.can_redo()));
            if ui.add_enabled(can_undo, egui::Button::new("Undo")).on_hover_text(tooltip(Action::Undo, mac)).clicked() {
                self.perform(&ctx, Action::Undo);
            }
            if ui.add_enabled(can_redo, egui::Button::new("Redo")).on_hover_text(tooltip(Action::Redo, mac)).clicked() {
                self.perform(&ctx, Action::Redo);
            }
            if !compact {
                ui.separator();
            }
            self.pins_menu(ui, mac);
            if !compact {
                self.starch_toggle(ui, mac);
                self.mask_toggle(ui, mac);
                ui.separator();
            }
            ui.menu_button("View", |ui| {
                if compact {
                    touch_style(ui);
                }
                self.view_menu(ui, &ctx, mac);
                if compact {
                    ui.separator();
                    self.starch_toggle(ui, mac);
                    self.mask_toggle(ui, mac);
                    self.density_control(ui, &ctx, mac);
                }
            });
            if !compact {
                self.density_control(ui, &ctx, mac);
                ui.separator();
            }
            let label = if compact { "Keys" } else { "Timeline" };
            if ui.selectable_label(self.timeline_shown(), label).on_hover_text("Show or hide the timeline").clicked() {
                self.timeline_open = Some(!self.timeline_shown());
            }
            if ui.selectable_label(self.show_help, "?").on_hover_text(tooltip(Action::ToggleHelp, mac)).clicked() {
                self.perform(&ctx, Action::ToggleHelp);
            }
        });
    }

    /// A tool's settings box over the canvas's top-left corner (the starch
    /// brush's, the mask's): a popup frame at most `max_width` wide (less on
    /// a narrow canvas), fingertip-sized in the compact layout. Returns the
    /// box's rectangle, for the layout hook, and what `contents` returned.
    pub(super) fn tool_box<R>(
        &mut self,
        ctx: &egui::Context,
        id: &str,
        max_width: f32,
        contents: impl FnOnce(&mut Self, &mut egui::Ui) -> R,
    ) -> (egui::Rect, R) {
        let at = self.canvas.left_top() + egui::vec2(8.0, 8.0);
        let width = (self.canvas.width() - 16.0).clamp(120.0, max_width);
        let compact = self.layout.compact;
        let area = egui::Area::new(egui::Id::unique(id)).fixed_pos(at).show(ctx, |ui| {
            egui::Frame::popup(ui.style())
                .show(ui, |ui| {
                    ui.set_max_width(width);
                    if compact {
                        touch_style(ui);
                    }
                    contents(self, ui)
                })
                .inner
        });
        (area.response.rect, area.inner)
    }

    /// Whether the timeline panel is shown: as the user last chose, else
    /// open except in the compact layout.
    pub(super) fn timeline_shown(&self) -> bool {
        self.timeline_open.unwrap_or(!self.layout.compact)
    }

    /// Export OBJ and PNG, and the scene files.
    fn file_menu(&mut self, ui: &mut egui::Ui, mac: bool) {
        let ctx = ui.ctx().clone();
        let compact = self.layout.compact;
        let has_doc = self.doc.is_some();
        let is_picture = self.doc.as_ref().is_some_and(|d| d.picture.is_some());
        ui.menu_button("File", |ui| {
            if compact {
                touch_style(ui);
            }
            if ui
                .add_enabled(has_doc, egui::Button::new("Export OBJ"))
                .on_hover_text(tooltip(Action::ExportObj, mac))
                .clicked()
            {
                self.perform(&ctx, Action::ExportObj);
                ui.close();
            }
            if ui
                .add_enabled(is_picture, egui::Button::new("Export PNG"))
                .on_hover_text(tooltip(Action::ExportPng, mac))
                .clicked()
            {
                self.picture_action(&ctx, crate::picture_ui::Action::ExportPng);
                ui.close();
            }
            ui.separator();
            self.scene_controls(ui);
        });
    }

    /// The starch brush on or off.
    fn starch_toggle(&mut self, ui: &mut egui::Ui, mac: bool) {
        let on = self.tool == super::Tool::Starch;
        let enabled = self.doc.is_some();
        if ui
            .add_enabled(enabled, egui::Button::selectable(on, "Starch"))
            .on_hover_text(tooltip(Action::StarchTool, mac))
            .clicked()
        {
            self.perform(&ui.ctx().clone(), Action::StarchTool);
        }
    }

    /// The mask tool on or off (picture documents only).
    fn mask_toggle(&mut self, ui: &mut egui::Ui, mac: bool) {
        let on = self.tool == super::Tool::Mask;
        let enabled = self.doc.as_ref().is_some_and(|d| d.picture.is_some());
        if ui
            .add_enabled(enabled, egui::Button::selectable(on, "Mask"))
            .on_hover_text(tooltip(Action::MaskTool, mac))
            .clicked()
        {
            self.perform(&ui.ctx().clone(), Action::MaskTool);
        }
    }

    pub(super) fn pose_buttons(&mut self, ui: &mut egui::Ui) {
        let has_pins = self.doc.as_ref().is_some_and(|d| !d.pins.is_empty());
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
    }

    fn view_menu(&mut self, ui: &mut egui::Ui, ctx: &egui::Context, mac: bool) {
        if ui.button("Fit").on_hover_text(tooltip(Action::Fit, mac)).clicked() {
            self.perform(ctx, Action::Fit);
            ui.close();
        }
        ui.checkbox(&mut self.show_wireframe, "Wireframe").on_hover_text(tooltip(Action::ToggleWireframe, mac));
        let has_texture = self.texture.is_some();
        ui.add_enabled(has_texture, egui::Checkbox::new(&mut self.show_texture, "Texture"));
        ui.checkbox(&mut self.show_pins, "Pins");
        ui.checkbox(&mut self.show_distortion, "Distortion").on_hover_text(tooltip(Action::ToggleDistortion, mac));
        ui.checkbox(&mut self.anim.show_onion, "Onion skins").on_hover_text(tooltip(Action::ToggleOnionSkins, mac));
        self.mode_menu(ui);
    }

    /// The picture's density slider (picture documents only).
    fn density_control(&mut self, ui: &mut egui::Ui, ctx: &egui::Context, mac: bool) {
        if let Some(action) = self.pictures.toolbar(ui, self.doc.as_ref(), mac) {
            self.picture_action(ctx, action);
        }
    }

    pub(super) fn status_bar(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        let compact = self.layout.compact;
        ui.horizontal_wrapped(|ui| {
            if let Some((label, _)) = self.pictures.status().or_else(|| self.meshes.status()) {
                ui.add(egui::Spinner::new());
                ui.label(label);
                ui.separator();
            } else if let Some(label) = &self.jobs.label {
                ui.add(egui::Spinner::new());
                ui.label(label);
                ui.separator();
            } else if self.factorise_next_frame {
                ui.add(egui::Spinner::new());
                ui.label("Factorising...");
                ui.separator();
            }
            if let Some(doc) = &self.doc {
                if !compact {
                    ui.label(doc.display_name());
                    ui.separator();
                }
                ui.label(format!("{} vertices", doc.mesh().vertex_count()))
                    .on_hover_text(format!("{} triangles", doc.mesh().triangle_count()));
                let pins = match (doc.pins.len(), doc.selected.len()) {
                    (1, 0) => "1 pin".to_string(),
                    (n, 0) => format!("{n} pins"),
                    (n, s) => format!("{n} pins, {s} selected"),
                };
                ui.label(pins);
                ui.separator();
                ui.label(format!("{} mode", super::pins_ui::mode_label(doc.mode())))
                    .on_hover_text("The solver's mode (View menu): Rigid, Normal or Distort");
                let inverted = doc.inverted;
                if inverted > 0 || self.show_distortion {
                    ui.separator();
                    let text = match inverted {
                        1 => "1 flipped triangle".to_string(),
                        n => format!("{n} flipped triangles"),
                    };
                    ui.label(text).on_hover_text("Triangles turned over by the pose (View > Distortion shows them)");
                }
                ui.separator();
                ui.label(self.activity_label());
                // Only solves after a pin moved, as the tooltip says: the
                // one after a pin-set change follows a factorisation.
                if let Some(ms) = doc.drag_ms {
                    ui.separator();
                    ui.label(format!("{ms:.1} ms a frame")).on_hover_text(format!(
                        "Time to solve the pose after a pin moved; preparing the solver for these pins took {}, \
                         loading {:.0} ms",
                        doc.factor_ms.map_or("-".to_string(), |ms| format!("{ms:.1} ms")),
                        doc.prepare_ms
                    ));
                }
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

    /// What a press on the canvas does now, in plain words.
    fn activity_label(&self) -> &'static str {
        if self.tool == super::Tool::Starch {
            "Paint starch"
        } else if self.tool == super::Tool::Mask {
            match self.mask_ui.stroke {
                super::gestures::StrokeKind::Add => "Paint the silhouette in",
                super::gestures::StrokeKind::Remove => "Paint the silhouette out",
                super::gestures::StrokeKind::Cut => "Drag a cut between parts",
            }
        } else if self.anim.recorder.is_some() {
            "Recording"
        } else if self.anim.timeline.playing {
            "Playing"
        } else if self.doc.as_ref().is_some_and(|d| d.pins.is_empty()) {
            "Click to pin"
        } else {
            "Drag a pin to pose"
        }
    }
}
