//! The editor's key frames: a time cursor over key frames that all move the
//! same pins, with the editing rules of the timeline panel. No egui here.
//!
//! # Pins and key frames
//! Every key frame has one target per pin, in pin order: a position, a
//! rotation and a scale (see [`arap::animation`] for how they move between
//! keys). The timeline knows the pins' kinds (a bend pin's keyed position is
//! only where it was drawn: the solve places it). When the pins change after
//! key frames exist ([`Timeline::sync_pins`]):
//! - a pin that is still there keeps its targets in every key (and takes its
//!   new kind, if the user changed it);
//! - a removed pin is removed from every key;
//! - a new pin is added to every key at the point where its handle lies in
//!   that key's pose (the mesh solved with the key's targets, before the pin
//!   existed), unturned, so adding a pin never changes what the key frames show.
//!   That pose is solved later, a few keys a frame (see [`pending`]): until
//!   then the key holds a provisional position for the pin.
//!
//! # Undo
//! The keys, their pins and the pending placements are one [`KeyState`],
//! shared (`Arc`) between the timeline and the document's undo steps, and
//! copied only when edited: an undo step that did not touch the keys costs a
//! pointer.

use std::sync::Arc;

use arap::animation::{Animation, Interpolation, KeyFrame};
use arap::{DVec2, Handle, Pin, PinTarget};

pub(crate) mod pending;

pub(crate) use pending::PendingKey;

/// The default frame rate (frames per second) of playback, recording and export.
pub(crate) const DEFAULT_FPS: f64 = 24.0;
/// The frame rates the panel accepts.
pub(crate) const FPS_RANGE: (f64, f64) = (1.0, 120.0);

/// The key frames with their pins: what an undo step of the timeline
/// restores.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct KeyState {
    pins: Vec<Pin>,
    /// Sorted by strictly increasing time.
    keys: Vec<KeyFrame>,
    /// One entry per key: the new pins still to be placed in that key's pose.
    pending: Vec<Option<PendingKey>>,
}

/// Key frames, the time cursor and the playback settings.
#[derive(Clone, Debug)]
pub(crate) struct Timeline {
    state: Arc<KeyState>,
    /// The keys as an [`Animation`], rebuilt after edits.
    animation: Option<Animation>,
    /// How targets move between keys (Catmull-Rom by default).
    pub interpolation: Interpolation,
    /// Frames per second (of playback steps, recording and export).
    fps: f64,
    /// Whether playback starts over at the end.
    pub looping: bool,
    /// The time cursor, in seconds (never negative).
    time: f64,
    /// The key selected in the panel, if any.
    pub selected: Option<usize>,
    /// Whether playback is running.
    pub playing: bool,
    /// Bumped by every change that alters what the scene saves.
    revision: u64,
}

impl Default for Timeline {
    fn default() -> Self {
        Self {
            state: Arc::default(),
            animation: None,
            interpolation: Interpolation::CatmullRom,
            fps: DEFAULT_FPS,
            looping: true,
            time: 0.0,
            selected: None,
            playing: false,
            revision: 0,
        }
    }
}

impl Timeline {
    /// A timeline with `keys` (sorted or not) for `pins`. Keys with the
    /// wrong number of targets, non-finite values, bad rotations or scales or
    /// duplicate times are refused.
    ///
    /// # Errors
    /// A readable message naming the first bad key.
    pub fn with_keys(pins: Vec<Pin>, mut keys: Vec<KeyFrame>) -> Result<Self, String> {
        keys.sort_by(|a, b| a.time.total_cmp(&b.time));
        if let Some(k) = keys.iter().position(|k| !(k.time >= 0.0) || !k.time.is_finite()) {
            return Err(format!("key frame {k} has a time that is not a number of seconds from 0"));
        }
        if !keys.is_empty() {
            Animation::with_pins(pins.clone(), keys.clone()).map_err(|e| e.to_string())?;
        }
        let pending = vec![None; keys.len()];
        let mut timeline = Self { state: Arc::new(KeyState { pins, keys, pending }), ..Self::default() };
        timeline.edited();
        Ok(timeline)
    }

    /// The pins every key frame moves, with their kinds.
    pub fn pins(&self) -> &[Pin] {
        &self.state.pins
    }

    /// The key frames by increasing time.
    pub fn keys(&self) -> &[KeyFrame] {
        &self.state.keys
    }

    pub fn is_empty(&self) -> bool {
        self.state.keys.is_empty()
    }

    /// The keys, their pins and pending placements (shared, for undo).
    pub fn key_state(&self) -> &Arc<KeyState> {
        &self.state
    }

    /// Puts back keys from an undo step (the cursor and settings stay).
    pub fn restore_keys(&mut self, state: Arc<KeyState>) {
        if !Arc::ptr_eq(&self.state, &state) {
            self.state = state;
            self.edited();
        }
    }

    /// The keys for editing (copied if an undo step shares them).
    fn state_mut(&mut self) -> &mut KeyState {
        Arc::make_mut(&mut self.state)
    }

    /// Changes whenever the keys or settings change.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Sets the frame rate, clamped to [`FPS_RANGE`] (NaN keeps the old one).
    pub fn set_fps(&mut self, fps: f64) {
        if fps.is_finite() {
            self.fps = fps.clamp(FPS_RANGE.0, FPS_RANGE.1);
            self.revision += 1;
        }
    }

    pub fn set_interpolation(&mut self, interpolation: Interpolation) {
        if self.interpolation != interpolation {
            self.interpolation = interpolation;
            self.revision += 1;
        }
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Moves the time cursor (clamped at 0).
    pub fn set_time(&mut self, time: f64) {
        if time.is_finite() {
            self.time = time.max(0.0);
        }
    }

    /// Times of the first and last key, if any.
    pub fn range(&self) -> Option<(f64, f64)> {
        Some((self.keys().first()?.time, self.keys().last()?.time))
    }

    /// Two keys closer than this (half a frame) are at the same time.
    fn tolerance(&self) -> f64 {
        0.5 / self.fps
    }

    fn edited(&mut self) {
        self.revision += 1;
        self.animation = if self.is_empty() {
            None
        } else {
            // The keys are kept valid by every edit, so this only fails on a bug;
            // then the timeline shows no animation rather than a wrong one.
            Animation::with_pins(self.state.pins.clone(), self.state.keys.clone()).ok()
        };
        if self.selected.is_some_and(|k| k >= self.keys().len()) {
            self.selected = None;
        }
    }

    /// The index of the key within half a frame of `time`, if any.
    pub fn key_near(&self, time: f64) -> Option<usize> {
        let tol = self.tolerance();
        self.keys().iter().position(|k| (k.time - time).abs() < tol)
    }

    /// Stores the pins' `targets` (positions, rotations and scales) as a key
    /// at `time` (replacing a key within half a frame of it) and returns its
    /// index. `pins` must be the timeline's (see [`Self::sync_pins`]); with
    /// no keys yet they become it.
    ///
    /// # Errors
    /// When the pins differ from the keys' or a target is not finite (or a
    /// scale not above 0).
    pub fn add_key(&mut self, time: f64, pins: &[Pin], targets: &[PinTarget]) -> Result<usize, String> {
        if !time.is_finite() || time < 0.0 {
            return Err(format!("a key frame cannot be at time {time}"));
        }
        if self.is_empty() {
            self.state_mut().pins = pins.to_vec();
        } else if self.state.pins != pins {
            return Err("the pins differ from the key frames' pins".into());
        }
        let good =
            |t: &PinTarget| t.position.is_finite() && t.rotation.is_finite() && t.scale.is_finite() && t.scale > 0.0;
        if targets.len() != pins.len() || !targets.iter().all(good) {
            return Err("a pin target is missing or not finite".into());
        }
        let near = self.key_near(time);
        let state = self.state_mut();
        let index = match near {
            Some(k) => {
                // Keep the replaced key's time, so re-keying a pose does not drift.
                state.keys[k] = key_of(state.keys[k].time, targets);
                state.pending[k] = None;
                k
            }
            None => {
                let k = state.keys.partition_point(|other| other.time < time);
                state.keys.insert(k, key_of(time, targets));
                state.pending.insert(k, None);
                k
            }
        };
        self.selected = Some(index);
        self.edited();
        Ok(index)
    }

    /// Removes the keys strictly between `after` and `before` (seconds):
    /// recording over them replaces them.
    pub fn clear_between(&mut self, after: f64, before: f64) {
        let tol = self.tolerance();
        let keep: Vec<bool> = self.keys().iter().map(|k| !(k.time > after + tol && k.time < before - tol)).collect();
        if keep.contains(&false) {
            let state = self.state_mut();
            let mut keep_key = keep.iter().copied();
            state.keys.retain(|_| keep_key.next().unwrap_or(true));
            let mut keep_pending = keep.iter().copied();
            state.pending.retain(|_| keep_pending.next().unwrap_or(true));
            self.selected = None;
            self.edited();
        }
    }

    /// Removes key `k` (no-op when out of range).
    pub fn delete_key(&mut self, k: usize) {
        if k < self.keys().len() {
            let state = self.state_mut();
            state.keys.remove(k);
            state.pending.remove(k);
            self.selected = None;
            self.edited();
        }
    }

    /// Removes every key.
    pub fn clear(&mut self) {
        if !self.is_empty() {
            let state = self.state_mut();
            state.keys.clear();
            state.pending.clear();
            self.selected = None;
            self.playing = false;
            self.edited();
        }
    }

    /// Moves key `k` to `time` (clamped at 0) and returns its new index.
    /// A move onto another key (within half a frame) is refused: the key
    /// stays where it was.
    pub fn move_key(&mut self, k: usize, time: f64) -> usize {
        if k >= self.keys().len() || !time.is_finite() {
            return k;
        }
        let time = time.max(0.0);
        let tol = self.tolerance();
        if self.keys().iter().enumerate().any(|(j, other)| j != k && (other.time - time).abs() < tol) {
            return k;
        }
        if self.keys()[k].time == time {
            return k;
        }
        let state = self.state_mut();
        let mut key = state.keys.remove(k);
        let pending = state.pending.remove(k);
        key.time = time;
        let index = state.keys.partition_point(|other| other.time < time);
        state.keys.insert(index, key);
        state.pending.insert(index, pending);
        if self.selected == Some(k) {
            self.selected = Some(index);
        }
        self.edited();
        index
    }

    /// Brings the keys in line with the current `pins`: pins kept keep
    /// their targets (and take their new kinds), removed pins leave every
    /// key, and a new pin is pending in each key: it holds `provisional(handle)`
    /// until [`Self::place_pending`] puts it where its handle lies in that
    /// key's pose (unturned, scale 1). Matching is by handle, in order, so
    /// duplicates pair up one to one.
    ///
    /// A pin removed while placements are pending would change the poses
    /// they wait for: then nothing changes and [`Sync::PlaceFirst`] asks
    /// for the pending placements to be done first.
    pub fn sync_pins(&mut self, pins: &[Pin], mut provisional: impl FnMut(Handle) -> DVec2) -> Sync {
        if self.state.pins == pins {
            return Sync::Unchanged;
        }
        let same_handles =
            self.state.pins.len() == pins.len() && self.state.pins.iter().zip(pins).all(|(a, b)| a.handle == b.handle);
        if self.is_empty() || same_handles {
            // No keys, or only kinds changed: the keys' columns stay.
            self.state_mut().pins = pins.to_vec();
            self.edited();
            return Sync::Changed;
        }
        // For each new pin, the column of an unused old pin on the same handle.
        let old_pins = &self.state.pins;
        let mut used = vec![false; old_pins.len()];
        let columns: Vec<Option<usize>> = pins
            .iter()
            .map(|p| {
                let found = (0..old_pins.len()).find(|&j| !used[j] && old_pins[j].handle == p.handle);
                if let Some(j) = found {
                    used[j] = true;
                }
                found
            })
            .collect();
        if self.has_pending() && used.contains(&false) {
            return Sync::PlaceFirst;
        }
        let fresh: Vec<usize> = (0..pins.len()).filter(|&i| columns[i].is_none()).collect();
        let provisional: Vec<DVec2> = fresh
            .iter()
            .map(|&i| Some(provisional(pins[i].handle)).filter(|p| p.is_finite()).unwrap_or(DVec2::ZERO))
            .collect();
        let reference_pins: Arc<[Pin]> = old_pins.as_slice().into();
        let state = self.state_mut();
        for (key, pending) in state.keys.iter_mut().zip(&mut state.pending) {
            let old = key.clone();
            let mut next = provisional.iter();
            let targets: Vec<PinTarget> = columns
                .iter()
                .map(|column| match column {
                    Some(j) => target_in(&old, *j),
                    None => PinTarget::at(next.next().copied().unwrap_or(DVec2::ZERO)),
                })
                .collect();
            *key = key_of(old.time, &targets);
            *pending = pending::joined(pending.take(), &reference_pins, &old, &columns, &fresh);
        }
        state.pins = pins.to_vec();
        self.edited();
        Sync::Changed
    }

    /// The pins' targets (positions, rotations, scales) at the time cursor
    /// into `out`; `false` (and `out` untouched) when there are no keys.
    pub fn targets_now(&self, out: &mut Vec<PinTarget>) -> bool {
        self.targets_at(self.time, out)
    }

    /// The pins' targets at `time` into `out`; `false` when there are no keys.
    pub fn targets_at(&self, time: f64, out: &mut Vec<PinTarget>) -> bool {
        match &self.animation {
            Some(animation) => {
                animation.pin_targets_at(time, self.interpolation, out);
                true
            }
            None => false,
        }
    }

    /// The keys as an [`Animation`] (for export), if any.
    pub fn animation(&self) -> Option<&Animation> {
        self.animation.as_ref()
    }

    /// Advances playback by `dt` seconds of wall-clock time. At the last key
    /// it starts over at the first when looping, else stops there.
    pub fn advance(&mut self, dt: f64) {
        let Some((start, end)) = self.range() else {
            self.playing = false;
            return;
        };
        if !self.playing || !(dt > 0.0) {
            return;
        }
        if self.time < start || self.time > end {
            self.time = start;
            return;
        }
        let t = self.time + dt;
        if t <= end {
            self.time = t;
        } else if self.looping && end > start {
            self.time = start + (t - end) % (end - start);
        } else {
            self.time = end;
            self.playing = false;
        }
    }

    /// Starts or pauses playback; starting at (or after) the end starts over.
    pub fn toggle_play(&mut self) {
        if self.playing {
            self.playing = false;
        } else if let Some((start, end)) = self.range() {
            if self.time >= end - 1e-9 || self.time < start {
                self.time = start;
            }
            self.playing = true;
        }
    }

    /// Replaces the loop setting, counting it as an edit.
    pub fn set_looping(&mut self, looping: bool) {
        if self.looping != looping {
            self.looping = looping;
            self.revision += 1;
        }
    }
}

/// What [`Timeline::sync_pins`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Sync {
    /// The keys' pins were the pins already.
    Unchanged,
    /// The keys follow the pins (new pins may be pending).
    Changed,
    /// Nothing changed: place the pending pins first, then sync again.
    PlaceFirst,
}

/// Pin `pin`'s target in `key`.
pub(crate) fn target_in(key: &KeyFrame, pin: usize) -> PinTarget {
    PinTarget { position: key.targets[pin], rotation: key.rotation(pin), scale: key.scale(pin) }
}

/// A key at `time` of these targets (rotations and scales left out when
/// none turns, as [`Animation`] keeps them).
fn key_of(time: f64, targets: &[PinTarget]) -> KeyFrame {
    let positions = targets.iter().map(|t| t.position).collect();
    let key = KeyFrame::new(time, positions);
    if targets.iter().all(|t| t.rotation == 0.0 && t.scale == 1.0) {
        key
    } else {
        key.with_turns(targets.iter().map(|t| t.rotation).collect(), targets.iter().map(|t| t.scale).collect())
    }
}

#[cfg(test)]
mod tests;
