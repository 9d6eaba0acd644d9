//! Key frames wired to the app: the timeline follows the pins, record mode
//! samples drags into keys, playback advances the time, and the pins are
//! posed from the timeline. The rules live in egui-free modules
//! ([`crate::timeline`], [`crate::recorder`]); this file runs them each frame.

use std::sync::Arc;

use arap::PinTarget;
use eframe::egui;

use super::App;
use super::gestures::Gesture;
use crate::key_edits;
use crate::onion::OnionSkins;
use crate::pin::Pin;
use crate::recorder::{Recorder, Sample};
use crate::timeline::{KeyState, Timeline};

/// Playback and recording state.
#[derive(Debug, Default)]
pub(super) struct Animator {
    pub timeline: Timeline,
    pub recorder: Option<Recorder>,
    /// `(timeline revision, time)` the pins were last posed for.
    pub posed: Option<(u64, f64)>,
    last_tick: Option<f64>,
    scratch: Vec<PinTarget>,
    /// The undo depth and the keys when the take started (a take is one step).
    take: Option<(usize, Arc<KeyState>)>,
    /// The keys when a marker drag started (the drag is one step).
    pub drag_before: Option<Arc<KeyState>>,
    /// The seconds across the track's time axis (for scripts).
    pub track_span: f64,
    /// Whether onion skins are on (off by default).
    pub show_onion: bool,
    pub onion: OnionSkins,
}

impl Animator {
    /// A new mesh is open: its animation starts empty.
    pub fn mesh_opened(&mut self) {
        self.timeline = Timeline::default();
        self.recorder = None;
        self.posed = None;
        self.take = None;
        self.drag_before = None;
        self.onion.clear();
    }

    fn store(&mut self, sample: Sample, pins: &[arap::Pin]) -> Result<(), String> {
        if let Some(after) = sample.replaces_after {
            self.timeline.clear_between(after, sample.time);
        }
        self.timeline.add_key(sample.time, pins, &sample.targets).map(|_| ())
    }
}

impl App {
    pub(super) fn add_key(&mut self) {
        let Some(doc) = &mut self.doc else { return };
        if doc.pins.is_empty() {
            self.error = Some("pin the mesh first: a key frame holds the pins' positions".into());
            return;
        }
        let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
        let targets: Vec<PinTarget> = doc.pins.iter().map(Pin::solver_target).collect();
        let timeline = &mut self.anim.timeline;
        match key_edits::edit(doc, timeline, |t| t.add_key(t.time(), &pins, &targets)) {
            // The pins are at this key already: nothing to pose.
            Ok(_) => self.anim.posed = Some((timeline.revision(), timeline.time())),
            Err(e) => self.error = Some(format!("cannot add a key frame: {e}")),
        }
    }

    pub(super) fn toggle_record(&mut self, ctx: &egui::Context) {
        if let Some(mut recorder) = self.anim.recorder.take() {
            let pins = self.anim.timeline.pins().to_vec();
            for sample in recorder.stop() {
                if let Err(e) = self.anim.store(sample, &pins) {
                    self.error = Some(format!("recording: {e}"));
                }
            }
            self.info = Some((format!("recorded {} key frames", recorder.samples()), ctx.input(|i| i.time)));
            self.anim.posed = None;
            if let (Some(doc), Some((depth, before))) = (self.doc.as_mut(), self.anim.take.take()) {
                // The take's keys and the drags that made them: one undo step.
                doc.set_keys(self.anim.timeline.key_state().clone());
                doc.merge_steps_since(depth, before);
            }
        } else {
            self.anim.timeline.playing = false;
            self.anim.take = self.doc.as_ref().map(|doc| (doc.undo_depth(), key_edits::begin(&self.anim.timeline)));
            self.anim.recorder = Some(Recorder::new(self.anim.timeline.fps(), self.anim.timeline.time()));
        }
    }

    /// Brings the key frames in line with the pins (see [`Timeline::sync_pins`]).
    fn sync_keys(&mut self) {
        let Some(doc) = self.doc.as_mut() else { return };
        if let Err(e) = key_edits::sync(doc, &mut self.anim.timeline) {
            self.error = Some(format!("the new pin's key positions: {e}"));
        }
    }

    /// Places new pins in the key poses, a frame's budget at a time, the
    /// keys nearest the cursor first (not under a drag or a take: their
    /// solves come first).
    fn place_keys(&mut self, ctx: &egui::Context, dragging: bool) {
        let Some(doc) = self.doc.as_mut() else { return };
        let timeline = &mut self.anim.timeline;
        if !timeline.has_pending() || dragging || self.anim.recorder.is_some() {
            return;
        }
        let time = timeline.time();
        if let Err(e) = key_edits::place_pending(doc, timeline, time, key_edits::PLACEMENT_BUDGET) {
            self.error = Some(format!("the new pin's key positions: {e}"));
        }
        ctx.request_repaint();
    }

    /// Every frame, before the solve: keys follow the pins, recording,
    /// playback, posing from the timeline, the export and the autosave.
    pub(super) fn animation_frame(&mut self, ctx: &egui::Context) {
        let now = ctx.input(|i| i.time);
        // Long gaps (a hidden tab) do not jump the playback.
        let dt = self.anim.last_tick.map_or(0.0, |t| (now - t).clamp(0.0, 0.25));
        self.anim.last_tick = Some(now);
        if ctx
            .input(|i| i.pointer.primary_pressed() && i.pointer.press_origin().is_some_and(|p| self.canvas.contains(p)))
        {
            self.anim.timeline.selected = None;
        }
        self.sync_keys();
        let dragging =
            matches!(self.gesture, Gesture::DragPins { .. } | Gesture::TurnPin { .. } | Gesture::PaintStarch { .. });
        self.place_keys(ctx, dragging);
        if self.anim.timeline.has_pending() {
            // A queued export waits for the placement; a take or a drag
            // pauses it, so the queue stays until the placement resumes.
        } else if let Some(kind) = self.exporter.queued.take() {
            self.start_export(kind);
        }
        let Some(doc) = self.doc.as_mut() else { return };

        if let Some(recorder) = &mut self.anim.recorder {
            let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
            let targets: Vec<PinTarget> = doc.pins.iter().map(Pin::solver_target).collect();
            let samples = recorder.tick(now, dragging, &targets);
            let time = recorder.time(now);
            for sample in samples {
                if let Err(e) = self.anim.store(sample, &pins) {
                    self.error = Some(format!("recording: {e}"));
                }
            }
            doc.set_keys(self.anim.timeline.key_state().clone());
            if let Some(t) = time {
                self.anim.timeline.set_time(t);
            }
            ctx.request_repaint();
        } else if self.anim.timeline.playing {
            self.anim.timeline.advance(dt);
            ctx.request_repaint();
        }

        // Pose the pins from the timeline when the cursor or the keys changed
        // (not under a drag or a recording: the user is posing then), from
        // keys whose new pins are placed.
        let mut state = (self.anim.timeline.revision(), self.anim.timeline.time());
        let posing = self.anim.posed != Some(state) && !dragging && self.anim.recorder.is_none();
        if posing && self.anim.timeline.has_pending() {
            let time = self.anim.timeline.time();
            if let Err(e) = key_edits::place_around(doc, &mut self.anim.timeline, time) {
                self.error = Some(format!("the new pin's key positions: {e}"));
            }
            state.0 = self.anim.timeline.revision();
        }
        if self.anim.posed != Some(state) {
            if posing
                && self.anim.timeline.targets_now(&mut self.anim.scratch)
                && self.anim.scratch.len() == doc.pins.len()
            {
                let mut moved = false;
                for (pin, target) in doc.pins.iter_mut().zip(&self.anim.scratch) {
                    // A bend pin's keyed position is only where it was drawn: the solve places it.
                    if pin.kind.holds_position() && pin.target != target.position {
                        pin.target = target.position;
                        moved = true;
                    }
                    if (pin.rotation, pin.scale) != (target.rotation, target.scale) {
                        (pin.rotation, pin.scale) = (target.rotation, target.scale);
                        moved = true;
                    }
                }
                // Keys placed far from the cursor leave the pose as it is: no solve.
                if moved {
                    doc.targets_changed();
                }
            }
            self.anim.posed = Some(state);
        }

        // Onion skins while the timeline stands (scrubbing, paused, recording).
        let on = self.anim.show_onion && !self.anim.timeline.playing;
        if let Err(e) = self.anim.onion.update(on, doc, &self.anim.timeline) {
            self.error = Some(format!("onion skins: {e}"));
        }

        self.export_tick(ctx, now);
        self.autosave_tick(ctx, now, dragging);
    }
}
