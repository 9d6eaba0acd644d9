//! Key-frame animation of handle targets.
//!
//! An [`Animation`] is a handle set plus key frames (a time and one target
//! per handle). Between keys each target moves along a curve through the keys:
//! a cubic Hermite spline with Catmull-Rom tangents
//! `m_i = (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})` (one-sided at the ends),
//! which passes through every key with a continuous velocity, or straight
//! lines ([`Interpolation::Linear`]). Every frame is then solved by the
//! deformer, so in-between poses are as rigid as the keys.
//!
//! A handle may also *follow* another with a delay and a springy lag
//! ([`Follow`], hair or a tail trailing a moving hand): its target is its own
//! keyed path plus a damped-spring response to its leader's motion. The
//! model, its numerical integration and why scrubbing gives the same pose as
//! playing are in the [`follow`] module's docs. [`Animation::targets_at`]
//! includes it, so playback and every export do.

use glam::DVec2;

use crate::{Error, Handle};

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

/// One key frame: a time and one target per handle.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyFrame {
    /// Time in seconds.
    pub time: f64,
    /// One target per handle of the animation, in handle order.
    pub targets: Vec<DVec2>,
}

/// A handle set and its key frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    handles: Vec<Handle>,
    keys: Vec<KeyFrame>,
    follow: Vec<Follow>,
    /// The followers' responses, integrated on first use (one per interpolation).
    follow_cache: FollowCache,
}

impl Animation {
    /// Builds an animation from key frames sorted by strictly increasing time.
    ///
    /// # Errors
    /// [`Error::NoKeyFrames`]; [`Error::BadKeyFrame`] when a time is not
    /// finite or does not increase, a key has the wrong number of targets,
    /// or a target is not finite; [`Error::TooLarge`] above [`MAX_KEYFRAMES`].
    pub fn new(handles: Vec<Handle>, keys: Vec<KeyFrame>) -> Result<Self, Error> {
        if keys.is_empty() {
            return Err(Error::NoKeyFrames);
        }
        if keys.len() > MAX_KEYFRAMES {
            return Err(Error::TooLarge { what: "key frames", count: keys.len(), limit: MAX_KEYFRAMES });
        }
        for (k, key) in keys.iter().enumerate() {
            let bad = |message: String| Err(Error::BadKeyFrame { key: k, message });
            if !key.time.is_finite() {
                return bad("its time is not a finite number".into());
            }
            if k > 0 && key.time <= keys[k - 1].time {
                return bad(format!("its time {} is not after key frame {} at {}", key.time, k - 1, keys[k - 1].time));
            }
            if key.targets.len() != handles.len() {
                return bad(format!("it has {} targets for {} handles", key.targets.len(), handles.len()));
            }
            if let Some(h) = key.targets.iter().position(|t| !t.is_finite()) {
                return bad(format!("the target of handle {h} is not finite"));
            }
        }
        Ok(Self { handles, keys, follow: Vec::new(), follow_cache: FollowCache::default() })
    }

    /// The same animation with handles following others (replacing any
    /// follow list it had); an empty list turns follow-through off.
    ///
    /// # Errors
    /// [`Error::BadFollow`] when an entry names a handle that does not exist,
    /// makes a handle follow itself, gives a handle a second leader, closes a
    /// circle of followers, or has a delay, damping or frequency outside the
    /// ranges documented on [`Follow`]; [`Error::TooLarge`] when the
    /// followers' responses over the key range would need more than
    /// [`follow::MAX_FOLLOW_SAMPLES`] samples.
    pub fn with_follow(mut self, follow: Vec<Follow>) -> Result<Self, Error> {
        follow::validate(&follow, self.handles.len(), self.time_range())?;
        self.follow = follow;
        self.follow_cache = FollowCache::default();
        Ok(self)
    }

    /// Which handles follow which (empty without follow-through).
    pub fn follow(&self) -> &[Follow] {
        &self.follow
    }

    /// The handles every key frame moves.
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
            self.follow_cache.track(self, interpolation).add_offsets(time, &self.follow, out);
        }
    }

    /// The handle targets at `time` along the keyed paths alone (without
    /// follow-through), written into `out`. Before the first key and after
    /// the last the targets hold still.
    pub fn keyed_targets_at(&self, time: f64, interpolation: Interpolation, out: &mut Vec<DVec2>) {
        out.clear();
        out.extend((0..self.handles.len()).map(|handle| self.keyed_target(handle, time, interpolation)));
    }

    /// The keyed path of one handle at `time`.
    fn keyed_target(&self, handle: usize, time: f64, interpolation: Interpolation) -> DVec2 {
        let keys = &self.keys;
        let last = keys.len() - 1;
        if keys.len() == 1 || !(time > keys[0].time) {
            return keys[0].targets[handle];
        }
        if time >= keys[last].time {
            return keys[last].targets[handle];
        }
        // The segment [t_i, t_{i+1}) that contains `time`.
        let i = keys.partition_point(|k| k.time <= time) - 1;
        let (t0, t1) = (keys[i].time, keys[i + 1].time);
        let h = t1 - t0;
        let s = (time - t0) / h;
        let (p0, p1) = (keys[i].targets[handle], keys[i + 1].targets[handle]);
        match interpolation {
            Interpolation::Linear => p0.lerp(p1, s),
            Interpolation::CatmullRom => {
                // Hermite basis on s ∈ [0, 1].
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                let (m0, m1) = (self.tangent(i, handle), self.tangent(i + 1, handle));
                p0 * h00 + m0 * (h10 * h) + p1 * h01 + m1 * (h11 * h)
            }
        }
    }

    /// Catmull-Rom velocity of a handle at key `k`.
    fn tangent(&self, k: usize, handle: usize) -> DVec2 {
        let keys = &self.keys;
        let (before, after) = (k.saturating_sub(1), (k + 1).min(keys.len() - 1));
        let dt = keys[after].time - keys[before].time;
        (keys[after].targets[handle] - keys[before].targets[handle]) / dt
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
mod tests {
    use super::*;

    fn animation() -> Animation {
        let keys = vec![
            KeyFrame { time: 0.0, targets: vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0)] },
            KeyFrame { time: 0.5, targets: vec![DVec2::new(1.0, 2.0), DVec2::new(1.0, 1.0)] },
            KeyFrame { time: 2.0, targets: vec![DVec2::new(-1.0, 0.5), DVec2::new(3.0, 0.0)] },
            KeyFrame { time: 2.25, targets: vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0)] },
        ];
        Animation::new(vec![Handle::Vertex(0), Handle::Vertex(1)], keys).unwrap()
    }

    #[test]
    fn curves_pass_through_the_keys() {
        let a = animation();
        let mut out = Vec::new();
        for interpolation in [Interpolation::Linear, Interpolation::CatmullRom] {
            for key in a.keys() {
                a.targets_at(key.time, interpolation, &mut out);
                for (got, want) in out.iter().zip(&key.targets) {
                    assert!(got.distance(*want) < 1e-12, "{interpolation:?} at {}: {got} vs {want}", key.time);
                }
            }
        }
    }

    #[test]
    fn catmull_rom_is_continuous_with_continuous_velocity() {
        let a = animation();
        let (mut before, mut after, mut at) = (Vec::new(), Vec::new(), Vec::new());
        let eps = 1e-6;
        for key in &a.keys()[1..a.keys().len() - 1] {
            let t = key.time;
            a.targets_at(t, Interpolation::CatmullRom, &mut at);
            a.targets_at(t - eps, Interpolation::CatmullRom, &mut before);
            a.targets_at(t + eps, Interpolation::CatmullRom, &mut after);
            for h in 0..2 {
                let left = (at[h] - before[h]) / eps;
                let right = (after[h] - at[h]) / eps;
                assert!((left - right).length() < 1e-3 * (1.0 + left.length()), "{t}: {left} vs {right}");
                assert!(before[h].distance(at[h]) < 1e-4 && after[h].distance(at[h]) < 1e-4);
            }
        }
        // Linear has a velocity jump at the second key (the test can tell).
        a.targets_at(0.5 - eps, Interpolation::Linear, &mut before);
        a.targets_at(0.5 + eps, Interpolation::Linear, &mut after);
        a.targets_at(0.5, Interpolation::Linear, &mut at);
        assert!(((at[0] - before[0]) / eps - (after[0] - at[0]) / eps).length() > 1.0);
    }

    #[test]
    fn frames_cover_the_key_range() {
        let a = animation();
        let times = a.frame_times(4.0).unwrap();
        assert_eq!(times.len(), 10);
        assert_eq!(times[0], 0.0);
        assert!((times[9] - 2.25).abs() < 1e-12);
        assert!(matches!(a.frame_times(0.0), Err(Error::BadOption { option: "fps", .. })));
        assert!(matches!(a.frame_times(1e9), Err(Error::TooLarge { .. })));
        let mut out = Vec::new();
        a.targets_at(-5.0, Interpolation::CatmullRom, &mut out);
        assert_eq!(out, a.keys()[0].targets);
        a.targets_at(50.0, Interpolation::CatmullRom, &mut out);
        assert_eq!(out, a.keys()[3].targets);
    }

    #[test]
    fn bad_key_frames_are_refused() {
        let key = |t: f64, n: usize| KeyFrame { time: t, targets: vec![DVec2::ZERO; n] };
        let h = vec![Handle::Vertex(0)];
        assert_eq!(Animation::new(h.clone(), vec![]), Err(Error::NoKeyFrames));
        let repeated = Animation::new(h.clone(), vec![key(1.0, 1), key(1.0, 1)]).unwrap_err();
        assert!(matches!(repeated, Error::BadKeyFrame { key: 1, .. }), "{repeated:?}");
        assert!(repeated.to_string().contains("not after"));
        let count = Animation::new(h.clone(), vec![key(0.0, 2)]).unwrap_err();
        assert!(matches!(count, Error::BadKeyFrame { key: 0, .. }) && count.to_string().contains("2 targets"));
        assert!(matches!(Animation::new(h.clone(), vec![key(f64::NAN, 1)]), Err(Error::BadKeyFrame { key: 0, .. })));
        let mut nan = key(0.0, 1);
        nan.targets[0].x = f64::INFINITY;
        assert!(matches!(Animation::new(h, vec![key(-1.0, 1), nan]), Err(Error::BadKeyFrame { key: 1, .. })));
    }
}
