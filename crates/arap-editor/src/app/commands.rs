//! The actions of the key table ([`crate::keys`]): the shortcuts pressed in
//! a frame are read from the table and performed here, and the buttons that
//! do the same call [`App::perform`] too.

use eframe::egui;

use super::App;
use crate::export::ExportKind;
use crate::keys::{self, Action};
use crate::picture_ui;

impl App {
    /// Performs the shortcuts pressed this frame, each action at most once,
    /// unless a text field has the keyboard.
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let mut performed: Vec<Action> = Vec::new();
        for (action, shortcut) in keys::dispatch_order() {
            if !performed.contains(action) && ctx.input_mut(|i| i.consume_shortcut(shortcut)) {
                performed.push(*action);
                self.perform(ctx, *action);
            }
        }
    }

    /// Does what `action` does (see its description in [`keys::BINDINGS`]).
    pub(super) fn perform(&mut self, ctx: &egui::Context, action: Action) {
        match action {
            Action::Open => self.open_dialog(),
            Action::ExportObj => {
                if let Some(doc) = &self.doc {
                    self.platform.save_file(doc.export_name(), doc.export_obj().into_bytes(), self.messenger.clone());
                }
            }
            Action::SaveScene => self.save_scene(),
            Action::ExportPng => self.picture_action(ctx, picture_ui::Action::ExportPng),
            Action::Undo | Action::Redo => {
                if self.anim.recorder.is_some() {
                    // The take becomes a step first, so that undo takes it back.
                    self.toggle_record(ctx);
                }
                if let Some(doc) = &mut self.doc {
                    let done = if action == Action::Undo { doc.undo() } else { doc.redo() };
                    if done {
                        crate::key_edits::restored(doc, &mut self.anim.timeline);
                    }
                }
            }
            Action::SelectAll => {
                if let Some(doc) = &mut self.doc {
                    doc.selected = (0..doc.pins.len()).collect();
                }
            }
            Action::DeleteSelection => {
                if let Some(k) = self.anim.timeline.selected {
                    self.edit_keys(|t| t.delete_key(k));
                } else if let Some(doc) = &mut self.doc
                    && !doc.selected.is_empty()
                {
                    let selected = std::mem::take(&mut doc.selected);
                    doc.checkpoint();
                    doc.remove_pins(&selected);
                }
            }
            Action::Escape => {
                if self.pictures.is_running() {
                    self.pictures.cancel();
                } else if self.meshes.is_running() {
                    self.meshes.cancel();
                } else if let Some(doc) = &mut self.doc {
                    doc.selected.clear();
                }
            }
            Action::KindPosition => self.apply_kind(arap::PinKind::Position),
            Action::KindAdvanced => self.apply_kind(arap::PinKind::Advanced),
            Action::KindBend => self.apply_kind(arap::PinKind::Bend),
            Action::StarchTool => {
                // A mesh whose solver cannot be refactored within the
                // platform's memory is told so before anything is painted.
                let room = match &self.doc {
                    Some(doc) if self.tool != super::Tool::Starch => {
                        crate::refactor::check_room(doc.solver_size(), self.platform.memory_limit())
                    }
                    _ => Ok(()),
                };
                if let Err(e) = room {
                    self.error = Some(e);
                    return;
                }
                if self.tool == super::Tool::Mask {
                    self.needs_fit = true;
                }
                self.tool = if self.tool == super::Tool::Starch { super::Tool::Pins } else { super::Tool::Starch };
            }
            Action::MaskTool => self.toggle_mask_tool(),
            Action::ToggleDistortion => self.show_distortion = !self.show_distortion,
            Action::CycleMode => {
                if let Some(doc) = &mut self.doc {
                    doc.set_mode(super::pins_ui::next_mode(doc.mode()));
                }
            }
            Action::Fit => self.fit(),
            Action::ToggleWireframe => self.show_wireframe = !self.show_wireframe,
            Action::ToggleOnionSkins => self.anim.show_onion = !self.anim.show_onion,
            Action::ToggleHelp => self.show_help = !self.show_help,
            Action::DensityDown | Action::DensityUp => {
                let up = action == Action::DensityUp;
                if let Some(density) = self.doc.as_ref().and_then(|doc| self.pictures.stepped_density(doc, up)) {
                    self.picture_action(ctx, picture_ui::Action::Remesh(density));
                }
            }
            Action::PlayPause => self.anim.timeline.toggle_play(),
            Action::Record => self.toggle_record(ctx),
            Action::AddKey => self.add_key(),
            Action::Rewind => {
                let start = self.anim.timeline.range().map_or(0.0, |(s, _)| s);
                self.anim.timeline.set_time(start);
            }
            Action::ExportGif => self.start_export(ExportKind::Gif),
            Action::ExportGltf => self.start_export(ExportKind::Gltf),
            Action::ExportPngFrames => self.start_export(ExportKind::PngFrames),
            Action::ExportObjFrames => self.start_export(ExportKind::ObjFrames),
        }
    }
}
