//! The controls of pin kinds, the solver's mode and the starch brush: the
//! canvas's context menu, the toolbar's Pins menu, the mode in the View menu
//! and the brush's settings box.

use std::collections::BTreeSet;

use arap::{DeformMode, PinKind};
use eframe::egui::{self, RichText};

use super::{App, Tool};
use crate::keys::{Action, tooltip};
use crate::layout::touch_style;
use crate::pin::{KINDS, kind_label};

/// The key table's action that gives pins `kind`.
pub(super) fn kind_action(kind: PinKind) -> Action {
    match kind {
        PinKind::Position => Action::KindPosition,
        PinKind::Advanced => Action::KindAdvanced,
        PinKind::Bend => Action::KindBend,
    }
}

/// Every mode, in the order the View menu lists them, with what it does.
const MODES: [(DeformMode, &str, &str); 3] = [
    (DeformMode::Rigid, "Rigid", "Parts keep their shape as much as possible (a few more milliseconds a frame)"),
    (DeformMode::Normal, "Normal", "Parts turn and keep their size"),
    (DeformMode::Distort, "Distort", "Parts turn and may also grow and shrink"),
];

/// The mode after `mode` in the order Normal, Rigid, Distort.
pub(super) fn next_mode(mode: DeformMode) -> DeformMode {
    match mode {
        DeformMode::Normal => DeformMode::Rigid,
        DeformMode::Rigid => DeformMode::Distort,
        _ => DeformMode::Normal,
    }
}

/// A mode as the editor names it to people.
pub(super) fn mode_label(mode: DeformMode) -> &'static str {
    MODES.iter().find(|(m, ..)| *m == mode).map_or("Normal", |(_, label, _)| label)
}

impl App {
    /// Gives the selected pins, and the pins added from now on, the kind
    /// `kind` (one undo step when a pin changes).
    pub(super) fn apply_kind(&mut self, kind: PinKind) {
        self.new_pin_kind = kind;
        let Some(doc) = &mut self.doc else { return };
        let selected = doc.selected.clone();
        if selected.iter().any(|&i| doc.pins.get(i).is_some_and(|p| p.kind != kind)) {
            doc.checkpoint();
            doc.set_kind(&selected, kind);
        }
    }

    /// Sets the rotation of the selected pins back to 0 and their scale to 1.
    pub(super) fn reset_turn(&mut self) {
        let Some(doc) = &mut self.doc else { return };
        let turned = |p: &crate::pin::Pin| p.rotation != 0.0 || p.scale != 1.0;
        if doc.selected.iter().any(|&i| doc.pins.get(i).is_some_and(turned)) {
            doc.checkpoint();
            for &i in &doc.selected {
                if let Some(pin) = doc.pins.get_mut(i) {
                    (pin.rotation, pin.scale) = (0.0, 1.0);
                }
            }
            doc.targets_changed();
        }
    }

    /// The canvas's context menu: on a pin, its kind, reset turn and
    /// remove; elsewhere, the kind of new pins.
    pub(super) fn pin_menu(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let mac = Self::mac(&ctx);
        if self.layout.compact {
            touch_style(ui);
        }
        let Some(doc) = &self.doc else {
            ui.close();
            return;
        };
        let pin = self.context_pin.filter(|&i| i < doc.pins.len());
        let current = match pin {
            Some(i) => doc.pins[i].kind,
            None => self.new_pin_kind,
        };
        ui.label(RichText::new(if pin.is_some() { "Pin kind" } else { "New pins" }).strong());
        for kind in KINDS {
            if ui.radio(current == kind, kind_label(kind)).on_hover_text(tooltip(kind_action(kind), mac)).clicked() {
                self.perform(&ctx, kind_action(kind));
                ui.close();
            }
        }
        if let Some(i) = pin {
            ui.separator();
            if ui.button("Reset rotation and scale").clicked() {
                self.reset_turn();
                ui.close();
            }
            if ui.button("Remove pin").clicked()
                && let Some(doc) = &mut self.doc
            {
                doc.checkpoint();
                doc.remove_pins(&BTreeSet::from([i]));
                ui.close();
            }
        }
    }

    /// The toolbar's Pins menu: kinds, reset turn, reset pose, clear.
    pub(super) fn pins_menu(&mut self, ui: &mut egui::Ui, mac: bool) {
        let ctx = ui.ctx().clone();
        let compact = self.layout.compact;
        ui.menu_button("Pins", |ui| {
            if compact {
                touch_style(ui);
            }
            ui.label(RichText::new("Kind (selected and new pins)").weak());
            for kind in KINDS {
                let label = kind_label(kind);
                if ui.radio(self.new_pin_kind == kind, label).on_hover_text(tooltip(kind_action(kind), mac)).clicked() {
                    self.perform(&ctx, kind_action(kind));
                }
            }
            let any_selected = self.doc.as_ref().is_some_and(|d| !d.selected.is_empty());
            if ui.add_enabled(any_selected, egui::Button::new("Reset rotation and scale")).clicked() {
                self.reset_turn();
            }
            ui.separator();
            self.pose_buttons(ui);
        });
    }

    /// The mode choice (in the View menu).
    pub(super) fn mode_menu(&mut self, ui: &mut egui::Ui) {
        let Some(doc) = &mut self.doc else { return };
        ui.separator();
        ui.label(RichText::new("Mode").weak()).on_hover_text(tooltip(Action::CycleMode, Self::mac(ui.ctx())));
        let current = doc.mode();
        for (mode, label, what) in MODES {
            if ui.radio(current == mode, label).on_hover_text(what).clicked() {
                doc.set_mode(mode);
            }
        }
    }

    /// The starch brush's settings, over the canvas's top left while the
    /// starch tool is on; returns the box's rectangle.
    pub(super) fn starch_box(&mut self, ctx: &egui::Context) -> Option<egui::Rect> {
        if self.tool != Tool::Starch || self.doc.is_none() {
            return None;
        }
        let mac = Self::mac(ctx);
        let (rect, ()) = self.tool_box(ctx, "arap-starch", 520.0, |app, ui| {
            ui.horizontal_wrapped(|ui| {
                ui.strong("Starch");
                ui.selectable_value(&mut app.brush.erase, false, "Paint");
                ui.selectable_value(&mut app.brush.erase, true, "Erase").on_hover_text("Or hold Alt while painting");
                ui.add(egui::Slider::new(&mut app.brush.radius, 4.0..=200.0).text("radius").integer());
                ui.add(egui::Slider::new(&mut app.brush.amount, 0.05..=1.0).text("amount").fixed_decimals(2));
                let any = app.doc.as_ref().is_some_and(|d| d.stiffness().iter().any(|&s| s > 0.0));
                if ui.add_enabled(any, egui::Button::new("Clear")).clicked()
                    && let Some(doc) = &mut app.doc
                    && let Err(e) = doc.set_stiffness(vec![0.0; doc.rest().len()])
                {
                    app.error = Some(format!("starch: {e}"));
                }
                if ui.button("Done").on_hover_text(tooltip(Action::StarchTool, mac)).clicked() {
                    app.tool = Tool::Pins;
                }
            });
        });
        Some(rect)
    }
}
