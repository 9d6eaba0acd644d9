//! Record mode: the pins' motion sampled live into dense key frames, so that
//! playback replays the performance. No egui here: the app calls
//! [`Recorder::tick`] every frame with the wall clock and the pins' targets
//! (positions, rotations and scales: turning a pin with its ring while
//! recording is recorded like a drag).
//!
//! The recording clock starts with the first drag after Record is turned
//! on, at the timeline's cursor. From then on it runs with the wall clock
//! (pauses between drags are part of the performance) and the pose is
//! sampled once per frame slot `1 / fps`: the key of slot `n` is at
//! `start + n / fps`. When the app draws slower than `fps`, the slots it
//! missed are skipped (the curve interpolates them). A pose that does not
//! change is not stored again and again: a still stretch is kept as its two
//! ends only.

use arap::PinTarget;

/// A key frame to store.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Sample {
    /// Timeline time in seconds.
    pub time: f64,
    /// The pins' targets.
    pub targets: Vec<PinTarget>,
    /// Keys strictly between this time and [`Sample::time`] are replaced
    /// (recorded over); `None` for the first sample.
    pub replaces_after: Option<f64>,
}

/// The state of one recording.
#[derive(Clone, Debug)]
pub(crate) struct Recorder {
    fps: f64,
    /// Timeline time of the first sample.
    start_time: f64,
    /// Wall-clock time of the first sample, once a drag started.
    clock_start: Option<f64>,
    last_slot: Option<u64>,
    last_targets: Vec<PinTarget>,
    last_time: Option<f64>,
    /// The latest sample of a still stretch, not stored yet.
    held: Option<(f64, Vec<PinTarget>)>,
    /// How many samples were emitted.
    samples: usize,
}

impl Recorder {
    /// A recording at `fps` samples per second starting at timeline time
    /// `start_time` (clamped to a positive rate and a time from 0).
    pub fn new(fps: f64, start_time: f64) -> Self {
        Self {
            fps: if fps.is_finite() && fps > 0.0 { fps } else { crate::timeline::DEFAULT_FPS },
            start_time: if start_time.is_finite() { start_time.max(0.0) } else { 0.0 },
            clock_start: None,
            last_slot: None,
            last_targets: Vec::new(),
            last_time: None,
            held: None,
            samples: 0,
        }
    }

    /// The timeline time at wall-clock `now`, once the clock runs.
    pub fn time(&self, now: f64) -> Option<f64> {
        self.clock_start.map(|start| self.start_time + (now - start).max(0.0))
    }

    /// Whether the clock has started (a drag happened).
    pub fn started(&self) -> bool {
        self.clock_start.is_some()
    }

    /// How many samples were emitted so far.
    pub fn samples(&self) -> usize {
        self.samples
    }

    fn emit(&mut self, time: f64, targets: Vec<PinTarget>, out: &mut Vec<Sample>) {
        out.push(Sample { time, targets, replaces_after: self.last_time });
        self.last_time = Some(time);
        self.samples += 1;
    }

    /// Called once per app frame at wall-clock `now` (seconds) with whether
    /// pins are being dragged and the pins' `targets`; returns the samples
    /// to store as key frames (none, one, or a held pose and one).
    pub fn tick(&mut self, now: f64, dragging: bool, targets: &[PinTarget]) -> Vec<Sample> {
        let mut out = Vec::new();
        if !now.is_finite() {
            return out;
        }
        let start = match self.clock_start {
            Some(start) => start,
            None if dragging => {
                self.clock_start = Some(now);
                now
            }
            None => return out,
        };
        // The slack keeps a sample due exactly at k / fps in slot k despite rounding.
        let slot = ((now - start).max(0.0) * self.fps + 1e-6).floor() as u64;
        if self.last_slot.is_some_and(|last| slot <= last) {
            return out;
        }
        let time = self.start_time + slot as f64 / self.fps;
        let still = self.last_slot.is_some() && targets == self.last_targets.as_slice();
        self.last_slot = Some(slot);
        if still {
            self.held = Some((time, targets.to_vec()));
            return out;
        }
        if let Some((held_time, held_targets)) = self.held.take() {
            self.emit(held_time, held_targets, &mut out);
        }
        self.last_targets = targets.to_vec();
        self.emit(time, targets.to_vec(), &mut out);
        out
    }

    /// Ends the recording: the end of a still stretch, if one is pending.
    pub fn stop(&mut self) -> Vec<Sample> {
        let mut out = Vec::new();
        if let Some((time, targets)) = self.held.take() {
            self.emit(time, targets, &mut out);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arap::DVec2;

    fn at(x: f64) -> Vec<PinTarget> {
        vec![PinTarget::at(DVec2::new(x, 0.0)), PinTarget::at(DVec2::new(0.0, 1.0))]
    }

    #[test]
    fn the_clock_starts_with_the_first_drag() {
        let mut r = Recorder::new(10.0, 2.0);
        assert!(r.tick(100.0, false, &at(0.0)).is_empty());
        assert_eq!(r.time(100.0), None);
        let first = r.tick(100.5, true, &at(0.0));
        assert_eq!(first, vec![Sample { time: 2.0, targets: at(0.0), replaces_after: None }]);
        assert_eq!(r.time(101.0), Some(2.5));
    }

    #[test]
    fn one_sample_per_frame_slot_at_slot_times() {
        let mut r = Recorder::new(10.0, 0.0);
        let mut keys = Vec::new();
        // 60 Hz app frames for one second, the pin moving all the time.
        for f in 0..=60 {
            let now = 50.0 + f64::from(f) / 60.0;
            keys.extend(r.tick(now, true, &at(now)));
        }
        assert_eq!(keys.len(), 11, "{:?}", keys.iter().map(|k| k.time).collect::<Vec<_>>());
        for (n, key) in keys.iter().enumerate() {
            assert!((key.time - n as f64 / 10.0).abs() < 1e-9, "slot {n} at {}", key.time);
            // The pose of the frame that opened the slot: within one app frame of the slot.
            assert!((key.targets[0].position.x - 50.0 - key.time).abs() <= 1.0 / 60.0 + 1e-9);
            if n > 0 {
                assert_eq!(key.replaces_after, Some(keys[n - 1].time));
            }
        }
        assert_eq!(r.samples(), 11);
    }

    #[test]
    fn slow_frames_skip_slots() {
        let mut r = Recorder::new(30.0, 0.0);
        let a = r.tick(0.0, true, &at(0.0));
        let b = r.tick(0.25, true, &at(1.0));
        assert_eq!(a.len() + b.len(), 2);
        // 0.25 s is in slot 7 (7/30 s): keys sit on the frame grid.
        assert!((b[0].time - 7.0 / 30.0).abs() < 1e-9, "{}", b[0].time);
        // The same slot again: nothing.
        assert!(r.tick(0.26, true, &at(2.0)).is_empty());
    }

    #[test]
    fn a_still_stretch_keeps_its_two_ends() {
        let mut r = Recorder::new(10.0, 0.0);
        let mut keys = Vec::new();
        keys.extend(r.tick(0.0, true, &at(0.0)));
        keys.extend(r.tick(0.1, true, &at(1.0)));
        // Released and still for a second (the clock runs on).
        for k in 2..12 {
            keys.extend(r.tick(f64::from(k) / 10.0, false, &at(1.0)));
        }
        assert_eq!(keys.len(), 2);
        // Moving again: the end of the still stretch, then the new pose.
        keys.extend(r.tick(1.2, true, &at(2.0)));
        let times: Vec<f64> = keys.iter().map(|k| (k.time * 10.0).round() / 10.0).collect();
        assert_eq!(times, [0.0, 0.1, 1.1, 1.2]);
        assert_eq!(keys[2].targets, at(1.0));
        // Still again, then stop: the pending end is stored.
        r.tick(1.3, false, &at(2.0));
        let last = r.stop();
        assert_eq!(last.len(), 1);
        assert!((last[0].time - 1.3).abs() < 1e-9);
        assert!(r.stop().is_empty());
    }

    #[test]
    fn bad_settings_fall_back() {
        let r = Recorder::new(f64::NAN, -4.0);
        assert_eq!(r.fps, crate::timeline::DEFAULT_FPS);
        assert_eq!(r.start_time, 0.0);
        let mut r = Recorder::new(10.0, 0.0);
        assert!(r.tick(f64::NAN, true, &at(0.0)).is_empty());
        assert!(!r.started());
    }

    #[test]
    fn a_pin_turned_while_recording_is_keyed_and_played_back_turned() {
        use arap::animation::Interpolation;
        use arap::{Handle, Pin};
        let pins = [Pin::advanced(Handle::Vertex(3)), Pin::bend(Handle::Vertex(7))];
        let mut r = Recorder::new(10.0, 0.0);
        let mut timeline = crate::timeline::Timeline::default();
        // A second of turning the advanced pin (0 -> 2 rad) while the bend pin
        // shrinks (1 -> 0.5), both through their rings: positions still.
        let pose = |u: f64| {
            vec![
                PinTarget::at(DVec2::new(1.0, 2.0)).with_rotation(2.0 * u),
                PinTarget::at(DVec2::new(3.0, 0.0)).with_scale(1.0 - 0.5 * u),
            ]
        };
        let store = |samples: Vec<Sample>, timeline: &mut crate::timeline::Timeline| {
            for s in samples {
                if let Some(after) = s.replaces_after {
                    timeline.clear_between(after, s.time);
                }
                timeline.add_key(s.time, &pins, &s.targets).unwrap();
            }
        };
        for f in 0..=60 {
            let u = f64::from(f) / 60.0;
            let samples = r.tick(u, true, &pose(u));
            store(samples, &mut timeline);
        }
        store(r.stop(), &mut timeline);
        assert_eq!(timeline.keys().len(), 11);
        timeline.set_interpolation(Interpolation::CatmullRom);
        let mut out = Vec::new();
        for key in timeline.keys() {
            // The pose of the app frame that opened the slot (u within 1/60 s of the key time).
            timeline.targets_at(key.time, &mut out);
            let u = out[0].rotation / 2.0;
            assert!((u - key.time).abs() <= 1.0 / 60.0 + 1e-9, "at {}: {:?}", key.time, out[0]);
            assert!((out[1].scale - (1.0 - 0.5 * u)).abs() < 1e-12, "the bend pin's scale at {}", key.time);
            assert_eq!(out[0].position, DVec2::new(1.0, 2.0));
        }
        // Between keys the turn is on its curve, not at a key's value.
        timeline.targets_at(0.55, &mut out);
        assert!(out[0].rotation > timeline.keys()[5].rotation(0) && out[0].rotation < timeline.keys()[6].rotation(0));
    }
}
