//! The first-visit hint over the canvas: it invites the visitor to drop a
//! picture or a mesh of their own (the default figure shows behind it).

use eframe::egui::{self, Align2, Color32, Rect, RichText, vec2};

/// Draws the hint near the bottom of `canvas`; returns whether its Open
/// button was clicked.
pub(crate) fn show(ui: &egui::Ui, canvas: Rect) -> bool {
    let mut open = false;
    egui::Area::new(egui::Id::unique("welcome"))
        .order(egui::Order::Middle)
        .fixed_pos(canvas.center_bottom() - vec2(0.0, 40.0))
        .pivot(Align2::CENTER_BOTTOM)
        .show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).fill(Color32::from_black_alpha(200)).show(ui, |ui| {
                ui.vertical_centered(|ui| {
                    ui.label(RichText::new("Drop a picture or an .obj here").size(20.0).strong());
                    ui.label(
                        "A picture (PNG with transparency, JPEG, GIF) becomes a mesh of its shape: pin it and drag.",
                    );
                    ui.add_space(4.0);
                    open = ui
                        .button(RichText::new("Open a picture or mesh...").size(16.0))
                        .on_hover_text("Ctrl+O")
                        .clicked();
                    ui.add_space(2.0);
                    ui.label(RichText::new("or click the figure to try it").weak());
                });
            });
        });
    open
}
