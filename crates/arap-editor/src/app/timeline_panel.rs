//! The timeline panel above the status bar: transport (play, rewind,
//! record, keys), the curve and frame rate (in the More menu in the compact
//! layout), then the Export menu, and the track below them (a time ruler, key markers to select
//! and drag, and the cursor to scrub).

use arap::animation::Interpolation;
use eframe::egui::{self, Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, vec2};

use super::App;
use crate::key_edits;
use crate::keys::{self, Action, tooltip};
use crate::timeline::{FPS_RANGE, Timeline};

/// Screen distance (points) within which a press on the track grabs a key.
const KEY_GRAB_RADIUS: f32 = 7.0;

/// A key edit asked for by a button.
#[derive(Clone, Copy, Debug)]
enum KeyEdit {
    Delete(usize),
    Clear,
}

/// What a press on the track started.
#[derive(Clone, Copy, Debug)]
pub(super) enum TrackDrag {
    Scrub,
    Key(usize),
}

fn keys_label_of(action: Action, mac: bool) -> String {
    keys::binding(action).map(|b| keys::keys_label(b, mac)).unwrap_or_default()
}

fn snap(time: f64, fps: f64) -> f64 {
    ((time * fps).round() / fps).max(0.0)
}

impl App {
    /// The timeline panel: transport, keys, settings, export, scene.
    pub(super) fn timeline_panel(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let has_doc = self.doc.is_some();
        let mac = Self::mac(&ctx);
        let compact = self.layout.compact;
        if compact {
            crate::layout::touch_style(ui);
        }
        ui.add_space(2.0);
        ui.horizontal_wrapped(|ui| {
            let timeline = &mut self.anim.timeline;
            let has_keys = !timeline.is_empty();
            let play_label = if timeline.playing { "Pause" } else { "Play" };
            if ui
                .add_enabled(has_keys, egui::Button::new(play_label))
                .on_hover_text(tooltip(Action::PlayPause, mac))
                .clicked()
            {
                timeline.toggle_play();
            }
            if ui.button("|<").on_hover_text(tooltip(Action::Rewind, mac)).clicked() {
                let start = timeline.range().map_or(0.0, |(s, _)| s);
                timeline.set_time(start);
            }
            let recording = self.anim.recorder.is_some();
            let label = match &self.anim.recorder {
                Some(r) if r.started() => "Stop recording",
                Some(_) => "Recording: drag a pin",
                None => "Record",
            };
            let record = egui::Button::new(label).fill(if recording {
                Color32::from_rgb(170, 30, 30)
            } else {
                ui.visuals().widgets.inactive.bg_fill
            });
            if ui.add_enabled(has_doc, record).on_hover_text(tooltip(Action::Record, mac)).clicked() {
                self.toggle_record(&ctx);
            }
            if ui
                .add_enabled(has_doc, egui::Button::new("Add key"))
                .on_hover_text(tooltip(Action::AddKey, mac))
                .clicked()
            {
                self.add_key();
            }
            let mut key_edit = None;
            if compact {
                let timeline = &mut self.anim.timeline;
                ui.menu_button("More", |ui| {
                    crate::layout::touch_style(ui);
                    key_edit = Self::key_buttons(ui, timeline, mac);
                    ui.separator();
                    Self::playback_settings(ui, timeline);
                });
            } else {
                key_edit = Self::key_buttons(ui, &self.anim.timeline, mac);
                ui.separator();
                Self::playback_settings(ui, &mut self.anim.timeline);
            }
            if let Some(edit) = key_edit {
                self.edit_keys(|t| match edit {
                    KeyEdit::Delete(k) => t.delete_key(k),
                    KeyEdit::Clear => t.clear(),
                });
            }
            let timeline = &self.anim.timeline;
            ui.label(format!("{:.2} s", timeline.time()));
            ui.label(format!("{} keys", timeline.keys().len()));
            let pending = timeline.pending_count();
            if pending > 0 {
                // New pins are being placed in the key poses (a frame's budget at a time).
                let done = 100 * (timeline.keys().len() - pending) / timeline.keys().len().max(1);
                ui.label(format!("placing the new pin: {done}%"))
                    .on_hover_text("The new pin joins every key where its point lies in that key's pose");
            }
            ui.separator();

            self.export_controls(ui, has_keys);
        });
        self.track(ui);
    }

    /// Delete key and Clear keys: the edit asked for, if any.
    fn key_buttons(ui: &mut egui::Ui, timeline: &Timeline, mac: bool) -> Option<KeyEdit> {
        let mut edit = None;
        if ui
            .add_enabled(timeline.selected.is_some(), egui::Button::new("Delete key"))
            .on_hover_text(keys_label_of(Action::DeleteSelection, mac))
            .clicked()
            && let Some(k) = timeline.selected
        {
            edit = Some(KeyEdit::Delete(k));
        }
        if ui.add_enabled(!timeline.is_empty(), egui::Button::new("Clear keys")).clicked() {
            edit = Some(KeyEdit::Clear);
        }
        edit
    }

    /// Runs a timeline edit as one undo step (see [`key_edits::edit`]).
    pub(super) fn edit_keys<R>(&mut self, change: impl FnOnce(&mut Timeline) -> R) -> R {
        match self.doc.as_mut() {
            Some(doc) => key_edits::edit(doc, &mut self.anim.timeline, change),
            None => change(&mut self.anim.timeline),
        }
    }

    /// Loop, interpolation and frame rate.
    fn playback_settings(ui: &mut egui::Ui, timeline: &mut Timeline) {
        let mut looping = timeline.looping;
        if ui.checkbox(&mut looping, "Loop").changed() {
            timeline.set_looping(looping);
        }
        let mut interpolation = timeline.interpolation;
        egui::ComboBox::from_id_salt("interpolation")
            .selected_text(match interpolation {
                Interpolation::CatmullRom => "Catmull-Rom",
                Interpolation::Linear => "Linear",
            })
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut interpolation, Interpolation::CatmullRom, "Catmull-Rom");
                ui.selectable_value(&mut interpolation, Interpolation::Linear, "Linear");
            });
        timeline.set_interpolation(interpolation);
        let mut fps = timeline.fps();
        if ui
            .add(
                egui::DragValue::new(&mut fps)
                    .range(FPS_RANGE.0..=FPS_RANGE.1)
                    .speed(0.2)
                    .fixed_decimals(0)
                    .suffix(" fps"),
            )
            .changed()
        {
            timeline.set_fps(fps.round());
        }
    }

    /// The track: a time ruler, key markers and the cursor.
    fn track(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(vec2(ui.available_width(), 34.0), Sense::click_and_drag());
        let timeline = &mut self.anim.timeline;
        let fps = timeline.fps();
        let last = timeline.range().map_or(0.0, |(_, end)| end);
        let span = (last * 1.15 + 0.5).max(timeline.time() + 0.5).max(5.0);
        let inner = rect.shrink2(vec2(10.0, 0.0));
        // For scripts: the time axis (0 s at its left, `track_span` at its right).
        self.layout.overlays.push(("timeline-track", inner));
        self.anim.track_span = span;
        let x_of = |t: f64| inner.left() + (t / span) as f32 * inner.width();
        let t_of = |x: f32| f64::from((x - inner.left()) / inner.width().max(1.0)) * span;
        let key_at = |timeline: &Timeline, pos: Pos2| {
            timeline
                .keys()
                .iter()
                .enumerate()
                .map(|(k, key)| (k, (x_of(key.time) - pos.x).abs()))
                .filter(|(_, d)| *d <= KEY_GRAB_RADIUS)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(k, _)| k)
        };

        if response.drag_started()
            && let Some(origin) = ui.input(|i| i.pointer.press_origin())
        {
            match key_at(timeline, origin) {
                Some(k) => {
                    timeline.selected = Some(k);
                    self.track_drag = Some(TrackDrag::Key(k));
                    // The whole drag is one undo step.
                    self.anim.drag_before = Some(key_edits::begin(timeline));
                }
                None => {
                    timeline.playing = false;
                    self.track_drag = Some(TrackDrag::Scrub);
                }
            }
        }
        if response.dragged()
            && let Some(pos) = response.interact_pointer_pos()
        {
            let t = snap(t_of(pos.x), fps);
            match self.track_drag {
                Some(TrackDrag::Key(k)) => {
                    let k = timeline.move_key(k, t);
                    self.track_drag = Some(TrackDrag::Key(k));
                    timeline.set_time(timeline.keys()[k].time);
                    if let Some(doc) = self.doc.as_mut() {
                        doc.set_keys(timeline.key_state().clone());
                    }
                }
                Some(TrackDrag::Scrub) => timeline.set_time(t),
                None => {}
            }
        }
        if response.drag_stopped() {
            self.track_drag = None;
            if let (Some(doc), Some(before)) = (self.doc.as_mut(), self.anim.drag_before.take()) {
                key_edits::commit(doc, timeline, before);
            }
        }
        if response.clicked()
            && let Some(pos) = response.interact_pointer_pos()
        {
            match key_at(timeline, pos) {
                Some(k) => {
                    timeline.selected = Some(k);
                    timeline.set_time(timeline.keys()[k].time);
                }
                None => {
                    timeline.selected = None;
                    timeline.set_time(snap(t_of(pos.x), fps));
                }
            }
        }

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 3.0, Color32::from_rgb(30, 32, 37));
        let mid = rect.center().y;
        let step = if span > 30.0 { 5.0 } else { 1.0 };
        let mut t = 0.0;
        while t <= span {
            let x = x_of(t);
            painter.line_segment(
                [Pos2::new(x, rect.top()), Pos2::new(x, rect.top() + 6.0)],
                Stroke::new(1.0, Color32::GRAY),
            );
            painter.text(
                Pos2::new(x + 2.0, rect.top() + 6.0),
                Align2::LEFT_TOP,
                format!("{t:.0}s"),
                FontId::proportional(10.0),
                Color32::GRAY,
            );
            t += step;
        }
        if let Some((start, end)) = timeline.range() {
            let band = Rect::from_x_y_ranges(x_of(start)..=x_of(end), (mid + 2.0)..=(mid + 4.0));
            painter.rect_filled(band, 0.0, Color32::from_rgb(70, 90, 120));
        }
        let key_y = mid + 6.0;
        for (k, key) in timeline.keys().iter().enumerate() {
            let c = Pos2::new(x_of(key.time), key_y);
            let r = 5.0;
            let colour = if timeline.selected == Some(k) {
                Color32::from_rgb(255, 150, 40)
            } else {
                Color32::from_rgb(255, 214, 10)
            };
            painter.add(egui::Shape::convex_polygon(
                vec![c + vec2(0.0, -r), c + vec2(r, 0.0), c + vec2(0.0, r), c + vec2(-r, 0.0)],
                colour,
                Stroke::new(1.0, Color32::BLACK),
            ));
        }
        let cursor_colour = if self.anim.recorder.is_some() { Color32::from_rgb(255, 60, 60) } else { Color32::WHITE };
        let x = x_of(timeline.time());
        painter.line_segment([Pos2::new(x, rect.top()), Pos2::new(x, rect.bottom())], Stroke::new(2.0, cursor_colour));
    }
}
