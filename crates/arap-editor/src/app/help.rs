//! The list of controls (`?` or F1, or the toolbar's `?`), written from the
//! key table so that it cannot drift from what the keys do.

use eframe::egui::{self, RichText};

use crate::keys::{self, BINDINGS, Group, POINTER};

/// Shows the window while `open`; its close button clears `open`. Returns
/// the window's rectangle when shown. On a narrow screen the window takes the
/// screen's width and its rows wrap.
pub(super) fn window(ctx: &egui::Context, open: &mut bool, mac: bool) -> Option<egui::Rect> {
    if !*open {
        return None;
    }
    let screen = ctx.content_rect();
    let max_height = (screen.height() - 120.0).max(200.0).min(screen.height() - 16.0);
    let width = (screen.width() - 32.0).min(620.0);
    egui::Window::new("Controls")
        .id(egui::Id::unique("arap-help"))
        .open(open)
        .collapsible(false)
        .resizable(false)
        .default_width(width)
        .max_width(width)
        .max_height(max_height)
        .vscroll(true)
        .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
        .show(ctx, |ui| {
            ui.set_max_width(width);
            for group in Group::ALL {
                ui.add_space(4.0);
                ui.label(RichText::new(group.title()).strong().size(15.0));
                // Rows rather than a grid: the descriptions wrap to the
                // window's width (a grid's columns grow with their text).
                let key_width = (width * 0.32).min(180.0);
                let row = |ui: &mut egui::Ui, input: RichText, description: &str| {
                    ui.horizontal_top(|ui| {
                        ui.allocate_ui_with_layout(
                            egui::vec2(key_width, 0.0),
                            egui::Layout::left_to_right(egui::Align::Min),
                            |ui| {
                                ui.set_min_width(key_width);
                                ui.add(egui::Label::new(input).wrap());
                            },
                        );
                        ui.add(egui::Label::new(description).wrap());
                    });
                };
                for p in POINTER.iter().filter(|p| p.group == group) {
                    row(ui, RichText::new(p.input), p.description);
                }
                for b in BINDINGS.iter().filter(|b| b.group == group) {
                    row(ui, RichText::new(keys::keys_label(b, mac)).monospace(), b.description);
                }
                for note in keys::notes(group) {
                    ui.label(RichText::new(*note).weak());
                }
            }
        })
        .map(|response| response.response.rect)
}
