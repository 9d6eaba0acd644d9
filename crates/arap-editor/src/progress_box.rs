//! The box over the canvas that shows a long job's progress, with Cancel
//! (a picture's meshing, a big mesh's preparation on the web), and the note
//! of work that cannot be cancelled (a starch field's refactorisation).

use eframe::egui::{self, Align2, Color32, Rect};

/// Where the box goes on the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Place {
    /// In the middle (nothing to do on the canvas meanwhile).
    Middle,
    /// At the top, leaving the document under it usable.
    Top,
}

/// Shows `label` with a spinner at the top of `canvas`: work under way
/// elsewhere that leaves the document usable and cannot be cancelled.
pub(crate) fn note(ctx: &egui::Context, id: &str, canvas: Rect, label: &str) {
    let at = canvas.center_top() + egui::vec2(0.0, 12.0);
    egui::Area::new(egui::Id::unique(id)).order(egui::Order::Foreground).fixed_pos(at).pivot(Align2::CENTER_TOP).show(
        ctx,
        |ui| {
            egui::Frame::popup(ui.style()).fill(Color32::from_black_alpha(200)).show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(label);
                });
            });
        },
    );
    ctx.request_repaint_after(std::time::Duration::from_millis(100));
}

/// Shows `label` and a bar at `fraction` (0 to 1) on `canvas`; true when
/// Cancel was clicked. Asks for a repaint soon, so that the bar moves.
pub(crate) fn show(ctx: &egui::Context, id: &str, canvas: Rect, place: Place, label: String, fraction: f32) -> bool {
    let mut cancel = false;
    let (at, pivot) = match place {
        Place::Middle => (canvas.center(), Align2::CENTER_CENTER),
        Place::Top => (canvas.center_top() + egui::vec2(0.0, 12.0), Align2::CENTER_TOP),
    };
    egui::Area::new(egui::Id::unique(id)).order(egui::Order::Foreground).fixed_pos(at).pivot(pivot).show(ctx, |ui| {
        egui::Frame::popup(ui.style()).fill(Color32::from_black_alpha(220)).show(ui, |ui| {
            ui.set_width(340.0_f32.min(canvas.width() - 24.0).max(160.0));
            ui.label(label);
            ui.add(egui::ProgressBar::new(fraction).show_percentage().animate(true));
            cancel = ui.button("Cancel").clicked();
        });
    });
    ctx.request_repaint_after(std::time::Duration::from_millis(100));
    cancel
}
