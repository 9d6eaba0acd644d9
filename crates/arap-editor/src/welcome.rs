//! The first-visit card in the canvas's bottom-left corner: it invites the
//! visitor to try the bundled drawing (a photo of a drawing on paper:
//! background removed, meshed, ready to drag) or to open a picture or a mesh
//! of their own, and is small enough to
//! leave the figure in view (the first fit keeps the figure above it, see
//! [`BAND`]).

use eframe::egui::{self, Align2, Color32, Rect, RichText, vec2};

use crate::keys::{Action, tooltip};

/// The height (points) of the canvas's bottom band the card may take; the
/// first fit of the figure stays above it while the card is shown.
pub(crate) const BAND: f32 = 96.0;

/// What the visitor did with the card.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Choice {
    None,
    Open,
    /// Open the bundled `assets/drawing.jpg`.
    TryDrawing,
    Dismiss,
}

/// What the card drew: its rectangle and its "Try a drawing" button's.
pub(crate) struct Card {
    pub rect: Rect,
    pub try_drawing: Rect,
}

/// Draws the card in the bottom-left corner of `canvas` (`has_pins`: the
/// document has pins to drag; `mac`: name macOS's keys); returns what was
/// clicked and where the card is.
pub(crate) fn show(ui: &egui::Ui, canvas: Rect, compact: bool, has_pins: bool, mac: bool) -> (Choice, Card) {
    let mut choice = Choice::None;
    let mut try_drawing = Rect::NOTHING;
    let margin = 8.0;
    let response = egui::Area::new(egui::Id::unique("welcome"))
        .order(egui::Order::Middle)
        .fixed_pos(canvas.left_bottom() + vec2(margin, -margin))
        .pivot(Align2::LEFT_BOTTOM)
        .show(ui.ctx(), |ui| {
            if compact {
                crate::layout::touch_style(ui);
            }
            ui.set_max_width((canvas.width() - 2.0 * margin).min(420.0));
            egui::Frame::popup(ui.style()).fill(Color32::from_black_alpha(200)).show(ui, |ui| {
                ui.horizontal(|ui| {
                    let title = if has_pins {
                        "Drag a pin to pose the figure"
                    } else {
                        "Click the figure to pin it, then drag"
                    };
                    ui.label(RichText::new(title).strong());
                    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                        if ui.small_button("x").on_hover_text("Hide this card").clicked() {
                            choice = Choice::Dismiss;
                        }
                    });
                });
                ui.horizontal_wrapped(|ui| {
                    let button = ui.button("Try a drawing").on_hover_text(
                        "Open a photo of a drawing on paper: the paper is removed and the character meshed, \
                         ready to pin and drag (Mask corrects its silhouette)",
                    );
                    try_drawing = button.rect;
                    if button.clicked() {
                        choice = Choice::TryDrawing;
                    }
                    if ui.button("Open your own...").on_hover_text(tooltip(Action::Open, mac)).clicked() {
                        choice = Choice::Open;
                    }
                    // No-break spaces: a narrow card wraps the phrase, never
                    // ".obj" or "picture" alone onto a line.
                    ui.label(RichText::new("or drop a\u{a0}picture or an\u{a0}.obj").weak());
                });
            });
        });
    (choice, Card { rect: response.response.rect, try_drawing })
}
