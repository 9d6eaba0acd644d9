//! Key-frame animation of pins.
//!
//! An [`Animation`] is a pin set ([`Pin`]: a handle and its kind) plus key
//! frames: a time and, per pin, a target position, a rotation (radians,
//! counter-clockwise) and a scale. Between keys each value moves along a
//! curve through the keys (`animation/curve.rs`): a cubic Hermite spline with
//! Catmull-Rom tangents `m_i = (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})`
//! (one-sided at the ends), which passes through every key with a continuous
//! velocity, or straight lines ([`Interpolation::Linear`]). Every frame is
//! then solved by the deformer, so in-between poses are as rigid as the keys.
//!
//! - Positions follow the curve as they are.
//! - Rotations follow the same curve on the angle as keyed, not wrapped to
//!   `(-π, π]`: keys 0 and 3π turn one and a half times, as an animator who
//!   typed them means (a turn of more than half a revolution between two keys
//!   would otherwise go the short way round, backwards).
//! - Scales follow the curve on their logarithm, so that they stay positive
//!   whatever the tangents do, and growing to 2 then shrinking to 1 is as
//!   even as shrinking to ½ then growing back: with straight lines the scale
//!   is geometric, `s_0^(1-u) · s_1^u`.
//!
//! Position pins ignore rotation and scale; a bend pin's key positions are
//! not used (they may be NaN, and a bend pin cannot follow or lead another).
//!
//! A handle may also *follow* another with a delay and a springy lag
//! ([`Follow`], hair or a tail trailing a moving hand): its target is its own
//! keyed path plus a damped-spring response to its leader's motion. The
//! model, its numerical integration and why scrubbing gives the same pose as
//! playing are in the [`follow`] module's docs. [`Animation::targets_at`]
//! and [`Animation::pin_targets_at`] include it, so playback and every export
//! do. Rotations and scales do not follow.

use glam::DVec2;

use crate::{Error, Handle, Pin, PinTarget};

mod curve;
pub mod follow;

pub use follow::Follow;
use follow::FollowCache;

/// The most key frames an animation accepts.
pub const MAX_KEYFRAMES: usize = 100_000;

/// The most frames [`Animation::frame_times`] produces (an hour at 60 fps);
/// a longer request is refused rather than run out of memory.
pub const MAX_FRAMES: usize = 216_000;

/// How targets move between key frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Straight lines at constant speed between keys (velocity jumps at keys).
    Linear,
    /// Cubic Hermite with Catmull-Rom tangents: smooth, through every key.
    #[default]
    CatmullRom,
}

/// One key frame: a time and, per pin, a target position, a rotation and a
/// scale.
///
/// Build with [`KeyFrame::new`] (no rotation, scale 1) and
/// [`KeyFrame::with_turns`]. An empty `rotations` list means 0 for every
/// pin, an empty `scales` list 1 for every pin, so key frames of position
/// pins carry only their positions.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct KeyFrame {
    /// Time in seconds.
    pub time: f64,
    /// One target position per pin of the animation, in pin order (a bend
    /// pin's is not used).
    pub targets: Vec<DVec2>,
    /// One rotation per pin (radians, counter-clockwise, finite), or empty
    /// for none.
    pub rotations: Vec<f64>,
    /// One scale per pin (finite and above 0), or empty for 1.
    pub scales: Vec<f64>,
}

impl KeyFrame {
    /// A key at `time` with these target positions, no rotation and scale 1.
    pub fn new(time: f64, targets: Vec<DVec2>) -> Self {
        Self { time, targets, rotations: Vec::new(), scales: Vec::new() }
    }

    /// Sets the rotations and scales, one per pin (an empty list: the default
    /// for every pin).
    #[must_use]
    pub fn with_turns(mut self, rotations: Vec<f64>, scales: Vec<f64>) -> Self {
        self.rotations = rotations;
        self.scales = scales;
        self
    }

    /// Pin `pin`'s rotation (0 when the key has none).
    pub fn rotation(&self, pin: usize) -> f64 {
        self.rotations.get(pin).copied().unwrap_or(0.0)
    }

    /// Pin `pin`'s scale (1 when the key has none).
    pub fn scale(&self, pin: usize) -> f64 {
        self.scales.get(pin).copied().unwrap_or(1.0)
    }
}

/// A pin set and its key frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    pins: Vec<Pin>,
    /// The pins' handles (what [`Animation::handles`] lends).
    handles: Vec<Handle>,
    keys: Vec<KeyFrame>,
    /// Whether any key turns or scales a pin (else every frame has rotation 0, scale 1).
    turns: bool,
    follow: Vec<Follow>,
    /// The followers' responses, integrated on first use (one per interpolation).
    follow_cache: FollowCache,
}

impl Animation {
    /// Builds an animation of position pins on `handles` from key frames
    /// sorted by strictly increasing time (see [`Animation::with_pins`]).
    ///
    /// # Errors
    /// As [`Animation::with_pins`].
    pub fn new(handles: Vec<Handle>, keys: Vec<KeyFrame>) -> Result<Self, Error> {
        Self::with_pins(handles.into_iter().map(Pin::position).collect(), keys)
    }

    /// Builds an animation of `pins` (of any kind) from key frames sorted by
    /// strictly increasing time.
    ///
    /// # Errors
    /// [`Error::NoKeyFrames`]; [`Error::BadKeyFrame`] when a time is not
    /// finite or does not increase, a key has the wrong number of targets,
    /// rotations or scales, the target of a pin that holds a position is not
    /// finite, a rotation is not finite, or a scale is not finite and above
    /// 0; [`Error::TooLarge`] above [`MAX_KEYFRAMES`].
    pub fn with_pins(pins: Vec<Pin>, mut keys: Vec<KeyFrame>) -> Result<Self, Error> {
        if keys.is_empty() {
            return Err(Error::NoKeyFrames);
        }
        if keys.len() > MAX_KEYFRAMES {
            return Err(Error::TooLarge { what: "key frames", count: keys.len(), limit: MAX_KEYFRAMES });
        }
        let n = pins.len();
        for (k, key) in keys.iter().enumerate() {
            let bad = |message: String| Err(Error::BadKeyFrame { key: k, message });
            if !key.time.is_finite() {
                return bad("its time is not a finite number".into());
            }
            if k > 0 && key.time <= keys[k - 1].time {
                return bad(format!("its time {} is not after key frame {} at {}", key.time, k - 1, keys[k - 1].time));
            }
            if key.targets.len() != n {
                return bad(format!("it has {} targets for {n} handles", key.targets.len()));
            }
            for (what, count) in [("rotations", key.rotations.len()), ("scales", key.scales.len())] {
                if count != 0 && count != n {
                    return bad(format!("it has {count} {what} for {n} pins (give one per pin, or none)"));
                }
            }
            if let Some(h) = (0..n).find(|&h| pins[h].kind.holds_position() && !key.targets[h].is_finite()) {
                return bad(format!("the target of handle {h} is not finite"));
            }
            if let Some(h) = key.rotations.iter().position(|r| !r.is_finite()) {
                return bad(format!("the rotation {} of pin {h} is not a finite number of radians", key.rotations[h]));
            }
            if let Some(h) = key.scales.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
                return bad(format!("the scale {} of pin {h} must be a finite number above 0", key.scales[h]));
            }
        }
        // No rotation and scale 1 are the same as none, so equal animations compare equal.
        for key in &mut keys {
            if key.rotations.iter().all(|&r| r == 0.0) {
                key.rotations.clear();
            }
            if key.scales.iter().all(|&s| s == 1.0) {
                key.scales.clear();
            }
        }
        let turns = keys.iter().any(|key| !key.rotations.is_empty() || !key.scales.is_empty());
        let handles = pins.iter().map(|p| p.handle).collect();
        Ok(Self { pins, handles, keys, turns, follow: Vec::new(), follow_cache: FollowCache::default() })
    }

    /// The same animation with handles following others (replacing any
    /// follow list it had); an empty list turns follow-through off.
    ///
    /// # Errors
    /// [`Error::BadFollow`] when an entry names a handle that does not exist,
    /// makes a handle follow itself, gives a handle a second leader, closes a
    /// circle of followers, makes a bend pin a follower or a leader (it has
    /// no position path), or has a delay, damping or frequency outside the
    /// ranges documented on [`Follow`]; [`Error::TooLarge`] when the
    /// followers' responses over the key range would need more than
    /// [`follow::MAX_FOLLOW_SAMPLES`] samples.
    pub fn with_follow(mut self, follow: Vec<Follow>) -> Result<Self, Error> {
        follow::validate(&follow, &self.pins, self.time_range())?;
        self.follow = follow;
        self.follow_cache = FollowCache::default();
        Ok(self)
    }

    /// Which handles follow which (empty without follow-through).
    pub fn follow(&self) -> &[Follow] {
        &self.follow
    }

    /// The pins every key frame moves, with their kinds.
    pub fn pins(&self) -> &[Pin] {
        &self.pins
    }

    /// The pins' handles.
    pub fn handles(&self) -> &[Handle] {
        &self.handles
    }

    /// The key frames, by increasing time.
    pub fn keys(&self) -> &[KeyFrame] {
        &self.keys
    }

    /// Time of the first and the last key.
    pub fn time_range(&self) -> (f64, f64) {
        (self.keys[0].time, self.keys[self.keys.len() - 1].time)
    }

    /// The handle targets at `time`, written into `out` (one per handle):
    /// the keyed paths ([`keyed_targets_at`](Self::keyed_targets_at)) plus
    /// the followers' responses. Before the first key the targets hold still;
    /// after the last key the keyed paths hold still and the followers' offsets
    /// keep the value they reached at the last key (add a later key, a hold,
    /// to let them settle on screen).
    ///
    /// The result depends only on `time` (not on earlier calls), so
    /// scrubbing and playing give the same poses.
    pub fn targets_at(&self, time: f64, interpolation: Interpolation, out: &mut Vec<DVec2>) {
        self.keyed_targets_at(time, interpolation, out);
        if !self.follow.is_empty() {
            for (handle, offset) in self.follow_cache.track(self, interpolation).offsets(time, &self.follow) {
                out[handle] += offset;
            }
        }
    }

    /// Everything the solver needs at `time`, written into `out` (one per
    /// pin): the positions of [`targets_at`](Self::targets_at) (follow-through
    /// included) and the rotations and scales on their curves (see the
    /// module docs), for [`crate::Deformer::solve_pins_into`] with
    /// [`Animation::pins`].
    pub fn pin_targets_at(&self, time: f64, interpolation: Interpolation, out: &mut Vec<PinTarget>) {
        out.clear();
        out.extend((0..self.pins.len()).map(|pin| {
            let (rotation, scale) = self.keyed_turn(pin, time, interpolation);
            PinTarget { position: self.keyed_target(pin, time, interpolation), rotation, scale }
        }));
        if !self.follow.is_empty() {
            for (handle, offset) in self.follow_cache.track(self, interpolation).offsets(time, &self.follow) {
                out[handle].position += offset;
            }
        }
    }

    /// The handle targets at `time` along the keyed paths alone (without
    /// follow-through), written into `out`. Before the first key and after
    /// the last the targets hold still.
    pub fn keyed_targets_at(&self, time: f64, interpolation: Interpolation, out: &mut Vec<DVec2>) {
        out.clear();
        out.extend((0..self.pins.len()).map(|handle| self.keyed_target(handle, time, interpolation)));
    }

    /// The keyed path of one handle at `time`.
    fn keyed_target(&self, handle: usize, time: f64, interpolation: Interpolation) -> DVec2 {
        curve::value_at(&self.keys, time, interpolation, |key| key.targets[handle])
    }

    /// The rotation and scale of one pin at `time`.
    fn keyed_turn(&self, pin: usize, time: f64, interpolation: Interpolation) -> (f64, f64) {
        if !self.turns {
            return (0.0, 1.0);
        }
        let rotation = curve::value_at(&self.keys, time, interpolation, |key| key.rotation(pin));
        let log_scale = curve::value_at(&self.keys, time, interpolation, |key| key.scale(pin).ln());
        (rotation, log_scale.exp())
    }

    /// The frame times from the first key to the last at `fps` frames per
    /// second: `t_0, t_0 + 1/fps, ...`, including the last key's time when
    /// it falls on a frame.
    ///
    /// # Errors
    /// [`Error::BadOption`] for a frame rate that is not positive and finite;
    /// [`Error::TooLarge`] above [`MAX_FRAMES`] frames.
    pub fn frame_times(&self, fps: f64) -> Result<Vec<f64>, Error> {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::BadOption { option: "fps", message: format!("must be a positive number, not {fps}") });
        }
        let (start, end) = self.time_range();
        // A tiny slack so that a last key at exactly k/fps is a frame despite rounding.
        let frames = ((end - start) * fps + 1e-9).floor() + 1.0;
        if frames > MAX_FRAMES as f64 {
            return Err(Error::TooLarge { what: "frames", count: frames as usize, limit: MAX_FRAMES });
        }
        Ok((0..frames as usize).map(|k| start + k as f64 / fps).collect())
    }
}

#[cfg(test)]
mod tests;
