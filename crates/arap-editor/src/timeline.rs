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

use arap::animation::{Animation, Interpolation, KeyFrame};
use arap::{DVec2, Handle, Pin, PinTarget};

/// The default frame rate (frames per second) of playback, recording and export.
pub(crate) const DEFAULT_FPS: f64 = 24.0;
/// The frame rates the panel accepts.
pub(crate) const FPS_RANGE: (f64, f64) = (1.0, 120.0);

/// Key frames, the time cursor and the playback settings.
#[derive(Clone, Debug)]
pub(crate) struct Timeline {
    pins: Vec<Pin>,
    /// Sorted by strictly increasing time.
    keys: Vec<KeyFrame>,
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
            pins: Vec::new(),
            keys: Vec::new(),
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
        let mut timeline = Self { pins, keys, ..Self::default() };
        timeline.edited();
        Ok(timeline)
    }

    /// The pins every key frame moves, with their kinds.
    pub fn pins(&self) -> &[Pin] {
        &self.pins
    }

    /// The key frames by increasing time.
    pub fn keys(&self) -> &[KeyFrame] {
        &self.keys
    }

    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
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
        Some((self.keys.first()?.time, self.keys.last()?.time))
    }

    /// Two keys closer than this (half a frame) are at the same time.
    fn tolerance(&self) -> f64 {
        0.5 / self.fps
    }

    fn edited(&mut self) {
        self.revision += 1;
        self.animation = if self.keys.is_empty() {
            None
        } else {
            // The keys are kept valid by every edit, so this only fails on a bug;
            // then the timeline shows no animation rather than a wrong one.
            Animation::with_pins(self.pins.clone(), self.keys.clone()).ok()
        };
        if self.selected.is_some_and(|k| k >= self.keys.len()) {
            self.selected = None;
        }
    }

    /// The index of the key within half a frame of `time`, if any.
    pub fn key_near(&self, time: f64) -> Option<usize> {
        let tol = self.tolerance();
        self.keys.iter().position(|k| (k.time - time).abs() < tol)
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
        if self.keys.is_empty() {
            self.pins = pins.to_vec();
        } else if self.pins != pins {
            return Err("the pins differ from the key frames' pins".into());
        }
        let good =
            |t: &PinTarget| t.position.is_finite() && t.rotation.is_finite() && t.scale.is_finite() && t.scale > 0.0;
        if targets.len() != pins.len() || !targets.iter().all(good) {
            return Err("a pin target is missing or not finite".into());
        }
        let index = match self.key_near(time) {
            Some(k) => {
                // Keep the replaced key's time, so re-keying a pose does not drift.
                self.keys[k] = key_of(self.keys[k].time, targets);
                k
            }
            None => {
                let k = self.keys.partition_point(|other| other.time < time);
                self.keys.insert(k, key_of(time, targets));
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
        let n = self.keys.len();
        self.keys.retain(|k| !(k.time > after + tol && k.time < before - tol));
        if self.keys.len() != n {
            self.selected = None;
            self.edited();
        }
    }

    /// Removes key `k` (no-op when out of range).
    pub fn delete_key(&mut self, k: usize) {
        if k < self.keys.len() {
            self.keys.remove(k);
            self.selected = None;
            self.edited();
        }
    }

    /// Removes every key.
    pub fn clear(&mut self) {
        if !self.keys.is_empty() {
            self.keys.clear();
            self.selected = None;
            self.playing = false;
            self.edited();
        }
    }

    /// Moves key `k` to `time` (clamped at 0) and returns its new index.
    /// A move onto another key (within half a frame) is refused: the key
    /// stays where it was.
    pub fn move_key(&mut self, k: usize, time: f64) -> usize {
        if k >= self.keys.len() || !time.is_finite() {
            return k;
        }
        let time = time.max(0.0);
        let tol = self.tolerance();
        if self.keys.iter().enumerate().any(|(j, other)| j != k && (other.time - time).abs() < tol) {
            return k;
        }
        let mut key = self.keys.remove(k);
        key.time = time;
        let index = self.keys.partition_point(|other| other.time < time);
        self.keys.insert(index, key);
        if self.selected == Some(k) {
            self.selected = Some(index);
        }
        self.edited();
        index
    }

    /// Brings the keys in line with the current `pins`: pins kept keep
    /// their targets (and take their new kinds), removed pins leave every
    /// key, and a new pin gets, in each key, `position_in_key(key, handle)`:
    /// where its handle lies in that key's pose (unturned, scale 1).
    /// Matching is by handle, in order, so duplicates pair up one to one.
    /// Returns whether anything changed.
    pub fn sync_pins(&mut self, pins: &[Pin], mut position_in_key: impl FnMut(&KeyFrame, Handle) -> DVec2) -> bool {
        if self.pins == pins {
            return false;
        }
        if self.keys.is_empty()
            || (self.pins.len() == pins.len() && self.pins.iter().zip(pins).all(|(a, b)| a.handle == b.handle))
        {
            // No keys, or only kinds changed: the keys' columns stay.
            self.pins = pins.to_vec();
            self.edited();
            return true;
        }
        // For each new pin, the column of an unused old pin on the same handle.
        let mut used = vec![false; self.pins.len()];
        let columns: Vec<Option<usize>> = pins
            .iter()
            .map(|p| {
                let found = (0..self.pins.len()).find(|&j| !used[j] && self.pins[j].handle == p.handle);
                if let Some(j) = found {
                    used[j] = true;
                }
                found
            })
            .collect();
        let old_keys = self.keys.clone();
        for (key, old) in self.keys.iter_mut().zip(&old_keys) {
            let targets: Vec<PinTarget> = pins
                .iter()
                .zip(&columns)
                .map(|(pin, column)| match column {
                    Some(j) => target_in(old, *j),
                    None => {
                        let p = position_in_key(old, pin.handle);
                        PinTarget::at(if p.is_finite() { p } else { DVec2::ZERO })
                    }
                })
                .collect();
            *key = key_of(old.time, &targets);
        }
        self.pins = pins.to_vec();
        self.edited();
        true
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
mod tests {
    use super::*;

    fn h(v: u32) -> Pin {
        Pin::position(Handle::Vertex(v))
    }

    fn at(positions: &[DVec2]) -> Vec<PinTarget> {
        positions.iter().copied().map(PinTarget::at).collect()
    }

    fn p(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    fn two_keys() -> Timeline {
        let mut t = Timeline::default();
        t.add_key(0.0, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(1.0, 0.0)])).unwrap();
        t.add_key(1.0, &[h(1), h(2)], &at(&[p(0.0, 1.0), p(1.0, 2.0)])).unwrap();
        t
    }

    #[test]
    fn keys_stay_sorted_and_replace_within_half_a_frame() {
        let mut t = two_keys();
        assert_eq!(t.add_key(0.5, &[h(1), h(2)], &at(&[p(5.0, 5.0), p(6.0, 6.0)])).unwrap(), 1);
        let times: Vec<f64> = t.keys().iter().map(|k| k.time).collect();
        assert_eq!(times, [0.0, 0.5, 1.0]);
        // 0.51 s is within half a frame (1/48 s) of 0.5 s: replaced, time kept.
        assert_eq!(t.add_key(0.51, &[h(1), h(2)], &at(&[p(7.0, 7.0), p(8.0, 8.0)])).unwrap(), 1);
        assert_eq!(t.keys().len(), 3);
        assert_eq!(t.keys()[1].time, 0.5);
        assert_eq!(t.keys()[1].targets[0], p(7.0, 7.0));
        // Other pins, bad targets and times are refused.
        assert!(t.add_key(2.0, &[h(1)], &at(&[p(0.0, 0.0)])).is_err());
        assert!(t.add_key(2.0, &[h(1), h(2)], &at(&[p(f64::NAN, 0.0), p(0.0, 0.0)])).is_err());
        assert!(t.add_key(-1.0, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(0.0, 0.0)])).is_err());
        assert_eq!(t.keys().len(), 3);
    }

    #[test]
    fn moving_and_deleting_keys() {
        let mut t = two_keys();
        t.selected = Some(0);
        // Past the other key: the order follows, the selection too.
        assert_eq!(t.move_key(0, 2.0), 1);
        assert_eq!(t.selected, Some(1));
        assert_eq!(t.keys()[1].time, 2.0);
        assert_eq!(t.keys()[1].targets[0], p(0.0, 0.0));
        // Onto the other key: refused.
        assert_eq!(t.move_key(1, 1.001), 1);
        assert_eq!(t.keys()[1].time, 2.0);
        // Negative times clamp at 0.
        assert_eq!(t.move_key(1, -3.0), 0);
        assert_eq!(t.keys()[0].time, 0.0);
        t.delete_key(0);
        assert_eq!(t.keys().len(), 1);
        t.delete_key(7);
        assert_eq!(t.keys().len(), 1);
        assert_eq!(t.selected, None);
    }

    #[test]
    fn targets_follow_the_interpolation() {
        let mut t = two_keys();
        t.add_key(2.0, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(1.0, 0.0)])).unwrap();
        let mut out = Vec::new();
        t.set_time(0.5);
        t.set_interpolation(Interpolation::Linear);
        assert!(t.targets_now(&mut out));
        assert!(out[0].position.distance(p(0.0, 0.5)) < 1e-12);
        t.set_interpolation(Interpolation::CatmullRom);
        t.targets_now(&mut out);
        // Catmull-Rom overshoots the chord towards the peak at t = 1.
        assert!(out[0].position.y > 0.5, "{:?}", out[0]);
        assert!(!Timeline::default().targets_now(&mut out));
    }

    #[test]
    fn a_new_pin_joins_every_key_at_its_point_in_that_pose() {
        let mut t = two_keys();
        let before = t.keys().to_vec();
        // The "pose" of a key: here, where handle 9 lies is the first target + (0, 10).
        let changed = t.sync_pins(&[h(1), h(2), h(9)], |key, handle| {
            assert_eq!(handle, h(9).handle);
            key.targets[0] + p(0.0, 10.0)
        });
        assert!(changed);
        assert_eq!(t.pins(), [h(1), h(2), h(9)]);
        for (key, old) in t.keys().iter().zip(&before) {
            assert_eq!(key.targets[..2], old.targets[..]);
            assert_eq!(key.targets[2], old.targets[0] + p(0.0, 10.0));
        }
        // Interpolation still works with three pins.
        let mut out = Vec::new();
        t.set_time(0.5);
        t.targets_now(&mut out);
        assert_eq!(out.len(), 3);
    }

    #[test]
    fn a_removed_pin_leaves_every_key_and_order_changes_follow() {
        let mut t = two_keys();
        t.sync_pins(&[h(1), h(2), h(3)], |_, _| p(9.0, 9.0));
        // Remove the middle pin (as Delete does), no new positions asked.
        assert!(t.sync_pins(&[h(1), h(3)], |_, _| panic!("no new pin")));
        assert_eq!(t.keys()[1].targets, [p(0.0, 1.0), p(9.0, 9.0)]);
        // Undo brings it back in the middle: a new pin for the timeline.
        t.sync_pins(&[h(1), h(2), h(3)], |key, _| key.targets[0]);
        assert_eq!(t.keys()[1].targets, [p(0.0, 1.0), p(0.0, 1.0), p(9.0, 9.0)]);
        // Same handles: nothing to do.
        assert!(!t.sync_pins(&[h(1), h(2), h(3)], |_, _| panic!("unchanged")));
        // Every pin removed: keys keep their times with no targets.
        t.sync_pins(&[], |_, _| panic!("none new"));
        assert_eq!(t.keys().len(), 2);
        assert!(t.keys().iter().all(|k| k.targets.is_empty()));
    }

    #[test]
    fn duplicate_handles_pair_up_one_to_one() {
        let mut t = Timeline::default();
        t.add_key(0.0, &[h(4), h(4)], &at(&[p(1.0, 0.0), p(2.0, 0.0)])).unwrap();
        t.sync_pins(&[h(4)], |_, _| panic!("kept"));
        assert_eq!(t.keys()[0].targets, [p(1.0, 0.0)]);
        t.sync_pins(&[h(4), h(4)], |_, _| p(3.0, 0.0));
        assert_eq!(t.keys()[0].targets, [p(1.0, 0.0), p(3.0, 0.0)]);
    }

    #[test]
    fn playback_loops_or_stops() {
        let mut t = two_keys();
        t.toggle_play();
        assert!(t.playing);
        t.advance(0.25);
        assert!((t.time() - 0.25).abs() < 1e-12);
        t.advance(1.0);
        assert!((t.time() - 0.25).abs() < 1e-12, "looped: {}", t.time());
        t.set_looping(false);
        t.advance(5.0);
        assert_eq!(t.time(), 1.0);
        assert!(!t.playing);
        // Play at the end starts over.
        t.toggle_play();
        assert_eq!(t.time(), 0.0);
        let mut empty = Timeline::default();
        empty.toggle_play();
        assert!(!empty.playing);
    }

    #[test]
    fn recording_over_keys_clears_between() {
        let mut t = two_keys();
        t.add_key(0.5, &[h(1), h(2)], &at(&[p(0.0, 0.0), p(0.0, 0.0)])).unwrap();
        t.clear_between(0.0, 1.0);
        assert_eq!(t.keys().iter().map(|k| k.time).collect::<Vec<_>>(), [0.0, 1.0]);
    }

    #[test]
    fn bad_keys_are_refused_when_building() {
        let key = |time: f64, n: usize| KeyFrame::new(time, vec![DVec2::ZERO; n]);
        assert!(Timeline::with_keys(vec![h(0)], vec![key(1.0, 1), key(0.0, 1)]).is_ok());
        assert!(Timeline::with_keys(vec![h(0)], vec![key(1.0, 2)]).is_err());
        assert!(Timeline::with_keys(vec![h(0)], vec![key(1.0, 1), key(1.0, 1)]).is_err());
        assert!(Timeline::with_keys(vec![h(0)], vec![key(-1.0, 1)]).is_err());
        assert!(Timeline::with_keys(vec![h(0)], vec![key(f64::NAN, 1)]).is_err());
    }

    #[test]
    fn fps_is_clamped() {
        let mut t = Timeline::default();
        t.set_fps(1000.0);
        assert_eq!(t.fps(), FPS_RANGE.1);
        t.set_fps(f64::NAN);
        assert_eq!(t.fps(), FPS_RANGE.1);
        t.set_fps(0.0);
        assert_eq!(t.fps(), FPS_RANGE.0);
    }

    #[test]
    fn keys_carry_rotations_and_scales_and_kinds_follow_the_pins() {
        let pins = [Pin::advanced(Handle::Vertex(1)), h(2)];
        let mut t = Timeline::default();
        let turned = |r: f64, s: f64| {
            vec![PinTarget::at(p(0.0, 0.0)).with_rotation(r).with_scale(s), PinTarget::at(p(1.0, 0.0))]
        };
        t.add_key(0.0, &pins, &turned(0.0, 1.0)).unwrap();
        t.add_key(1.0, &pins, &turned(2.0, 4.0)).unwrap();
        t.set_interpolation(Interpolation::Linear);
        t.set_time(0.5);
        let mut out = Vec::new();
        assert!(t.targets_now(&mut out));
        assert!((out[0].rotation - 1.0).abs() < 1e-12 && (out[0].scale - 2.0).abs() < 1e-12, "{:?}", out[0]);
        assert!(t.add_key(2.0, &pins, &turned(f64::NAN, 1.0)).is_err());
        assert!(t.add_key(2.0, &pins, &turned(0.0, 0.0)).is_err());
        // The second pin becomes a bend pin: the same keys, the kind follows.
        let bent = [pins[0], Pin::bend(Handle::Vertex(2))];
        assert!(t.sync_pins(&bent, |_, _| panic!("no new pin")));
        assert_eq!(t.pins(), bent);
        assert_eq!(t.animation().unwrap().pins(), bent);
        assert_eq!(t.keys()[1].rotation(0), 2.0);
        // A new pin joins unturned; the turned pin keeps its turns.
        t.sync_pins(&[bent[0], bent[1], h(3)], |_, _| p(5.0, 5.0));
        let key = &t.keys()[1];
        assert_eq!((key.rotation(0), key.scale(0), key.rotation(2), key.scale(2)), (2.0, 4.0, 0.0, 1.0));
        assert_eq!(key.targets[2], p(5.0, 5.0));
    }
}
