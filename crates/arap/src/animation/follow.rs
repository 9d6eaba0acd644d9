//! Follow-through: a handle that trails another (hair, a tail, cloth behind
//! a moving hand).
//!
//! # The model
//! A [`Follow`] entry makes handle `f` follow handle `l` (its *leader*) with
//! a delay `τ` (seconds), a damping ratio `ζ` and a frequency `ν` (Hz,
//! `ω = 2πν`). With `p_h(t)` a handle's keyed path (the curve through its
//! keys) and `t_0` the first key's time, the targets the deformer gets are
//!
//! ```text
//! q_h(t) = p_h(t) + y_h(t)                 (y_h = 0 for a handle that follows nothing)
//! u_f(t) = q_l(t − τ) − q_l(t_0)           the leader's displacement, τ late
//! y_f'' + 2ζω·y_f' + ω²·y_f = ω²·u_f       y_f(t_0) = y_f'(t_0) = 0
//! ```
//!
//! so the follower is dragged by a damped spring towards its keyed path
//! moved by the leader's displacement: it starts to move exactly `τ` after
//! the leader, lags it further by the spring's response (about `2ζ/ω` for
//! slow motion), overshoots and swings back when `ζ < 1` (critically damped
//! at `ζ = 1`, slower without overshoot above), and once the leader stops it
//! settles on its keyed path plus the leader's whole displacement, with the
//! time constant `1/(ζω)` (`1/ω` at `ζ ≥ 1`: a few of them make it settled).
//! A leader may itself follow another handle: `u_f` uses the leader's final
//! path `q_l`, so chains (a tail of several pins) ripple. Circles are refused.
//! Before `t_0` every offset is zero (the targets hold still like the keys);
//! after the last key the keyed paths hold still and the offsets keep the
//! value they had at the last key, so to show a follower settling, end the
//! animation with a hold (a last key later than the leader's last motion).
//!
//! # Numerical integration
//! The response is integrated once, on a fixed grid `t_n = t_0 + n/240 s`
//! from the first key to the last ([`FOLLOW_RATE`]), for all followers
//! together in leader-before-follower order, and kept (offset and velocity
//! per grid point, 32 bytes). Each grid step is exact for an input that is
//! linear over the step (first-order hold): with the state `z = (y, y')`,
//!
//! ```text
//! z_{n+1} = Φ·z_n + Γ₀·u_n + Γ₁·u_{n+1},     Φ = e^{A h},   A = [[0, 1], [−ω², −2ζω]],
//! ```
//!
//! and `Φ`, `Γ₀`, `Γ₁` read from the exponential of the 4 × 4 matrix that
//! appends the input and its slope to the state (scaling and squaring with a
//! Taylor series: no separate formulas for under-, critically and over-damped
//! springs, and stable at any frequency). Between grid points, and for a
//! delayed leader's value, the offset is the cubic Hermite interpolant of the
//! two neighbouring samples' offsets and velocities.
//!
//! So the targets at time `t` are a function of `t` alone: scrubbing to `t`
//! gives the very pose that playing to it does, whatever was evaluated
//! before. The integration runs on the first [`Animation::targets_at`] call
//! for an interpolation (about 2 400 steps per follower for ten seconds) and
//! is cached in the animation; every later call costs a few interpolations.

use std::fmt;
use std::sync::OnceLock;

use glam::DVec2;

use super::{Animation, Interpolation};
use crate::{Error, Pin};

/// Grid points per second of the follow-through integration.
pub const FOLLOW_RATE: f64 = 240.0;

/// The most follow-through samples (grid points times followers) an
/// animation keeps per interpolation: 2 million are 64 MB, one follower
/// over 2.3 hours or ten over 14 minutes.
pub const MAX_FOLLOW_SAMPLES: usize = 2_000_000;

/// The longest delay accepted, in seconds (a larger number is more likely
/// milliseconds given as seconds).
pub const MAX_DELAY: f64 = 60.0;

/// The largest damping ratio accepted (10 is already a very slow creep).
pub const MAX_DAMPING: f64 = 10.0;

/// The highest spring frequency accepted, in Hz (the 240 Hz grid resolves it
/// to well under a percent).
pub const MAX_FREQUENCY: f64 = 20.0;

/// One handle following another (see the [module docs](self) for the model).
///
/// Build with [`Follow::new`] and the `with_*` setters; the values are
/// checked by [`Animation::with_follow`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Follow {
    /// The follower: an index into the animation's handles.
    pub handle: usize,
    /// The handle it follows, an index into the same list.
    pub leader: usize,
    /// How late the follower starts to move after its leader, in seconds,
    /// in `[0, MAX_DELAY]`. Default [`Follow::DEFAULT_DELAY`].
    pub delay: f64,
    /// The spring's damping ratio `ζ`, in `(0, MAX_DAMPING]`: below 1 the
    /// follower overshoots and swings back, 1 is critically damped, above 1
    /// it creeps. Default [`Follow::DEFAULT_DAMPING`].
    pub damping: f64,
    /// The spring's natural frequency in Hz, in `(0, MAX_FREQUENCY]`: how
    /// quickly the follower catches up (and swings). Default
    /// [`Follow::DEFAULT_FREQUENCY`].
    pub frequency: f64,
}

impl Follow {
    /// Default [`delay`](Self::delay): a tenth of a second.
    pub const DEFAULT_DELAY: f64 = 0.1;
    /// Default [`damping`](Self::damping): a visible swing that dies out in
    /// about two periods.
    pub const DEFAULT_DAMPING: f64 = 0.5;
    /// Default [`frequency`](Self::frequency): 2 Hz, a half-second swing.
    pub const DEFAULT_FREQUENCY: f64 = 2.0;

    /// `handle` follows `leader` with the default delay, damping and frequency.
    pub fn new(handle: usize, leader: usize) -> Self {
        Self {
            handle,
            leader,
            delay: Self::DEFAULT_DELAY,
            damping: Self::DEFAULT_DAMPING,
            frequency: Self::DEFAULT_FREQUENCY,
        }
    }

    /// Sets the delay in seconds.
    #[must_use]
    pub fn with_delay(mut self, seconds: f64) -> Self {
        self.delay = seconds;
        self
    }

    /// Sets the damping ratio.
    #[must_use]
    pub fn with_damping(mut self, ratio: f64) -> Self {
        self.damping = ratio;
        self
    }

    /// Sets the spring frequency in Hz.
    #[must_use]
    pub fn with_frequency(mut self, hertz: f64) -> Self {
        self.frequency = hertz;
        self
    }
}

/// Checks a follow list against `pins` keyed over `time_range`.
pub(super) fn validate(follow: &[Follow], pins: &[Pin], (start, end): (f64, f64)) -> Result<(), Error> {
    let bad = |entry: usize, message: String| Error::BadFollow { entry, message };
    let handle_count = pins.len();
    let mut leader_of = vec![None; handle_count];
    for (e, f) in follow.iter().enumerate() {
        for (what, index) in [("handle", f.handle), ("leader", f.leader)] {
            if index >= handle_count {
                return Err(bad(
                    e,
                    format!("{what} {index} does not exist (the key frames have {handle_count} handles)"),
                ));
            }
        }
        for (what, index) in [("follower", f.handle), ("leader", f.leader)] {
            if !pins[index].kind.holds_position() {
                return Err(bad(
                    e,
                    format!("handle {index} is a bend pin, which has no position path, so it cannot be a {what}"),
                ));
            }
        }
        if f.handle == f.leader {
            return Err(bad(e, format!("handle {} cannot follow itself", f.handle)));
        }
        if let Some((first, leader)) = leader_of[f.handle] {
            return Err(bad(
                e,
                format!("handle {} already follows handle {leader} (entry {first}); a handle has one leader", f.handle),
            ));
        }
        leader_of[f.handle] = Some((e, f.leader));
        if !(f.delay.is_finite() && (0.0..=MAX_DELAY).contains(&f.delay)) {
            return Err(bad(e, format!("delay {} is not between 0 and {MAX_DELAY} seconds", f.delay)));
        }
        if !(f.damping > 0.0 && f.damping <= MAX_DAMPING) {
            return Err(bad(e, format!("damping {} is not in (0, {MAX_DAMPING}] (1 is critically damped)", f.damping)));
        }
        if !(f.frequency > 0.0 && f.frequency <= MAX_FREQUENCY) {
            return Err(bad(e, format!("frequency {} is not in (0, {MAX_FREQUENCY}] Hz", f.frequency)));
        }
    }
    // One leader per handle: following the leaders from any handle either
    // ends at a handle that follows nothing or comes back round.
    for (e, f) in follow.iter().enumerate() {
        let mut chain = vec![f.handle];
        let mut at = f.handle;
        while let Some((_, leader)) = leader_of[at] {
            if leader == f.handle {
                chain.push(leader);
                let circle: Vec<String> = chain.iter().map(usize::to_string).collect();
                return Err(bad(e, format!("handles {} follow each other in a circle", circle.join(" -> "))));
            }
            if chain.len() > handle_count {
                // A circle that does not pass through `f.handle`; reported from one of its own entries.
                break;
            }
            chain.push(leader);
            at = leader;
        }
    }
    let samples = (grid_steps(start, end) as f64 + 1.0) * follow.len() as f64;
    if samples > MAX_FOLLOW_SAMPLES as f64 {
        return Err(Error::TooLarge {
            what: "follow-through samples (240 per second of animation per follower)",
            count: samples as usize,
            limit: MAX_FOLLOW_SAMPLES,
        });
    }
    Ok(())
}

/// Grid steps from `start` to the first grid point at or after `end`.
fn grid_steps(start: f64, end: f64) -> usize {
    // The slack keeps an end at exactly n/240 from adding a step to rounding.
    let steps = ((end - start) * FOLLOW_RATE - 1e-9).ceil().max(0.0);
    if steps < usize::MAX as f64 { steps as usize } else { usize::MAX }
}

/// The followers' offsets integrated on the grid, for one interpolation.
#[derive(Clone)]
pub(super) struct FollowTrack {
    start: f64,
    /// `(offset, velocity)` at each grid point, per entry of the follow list.
    samples: Vec<Vec<[DVec2; 2]>>,
}

impl fmt::Debug for FollowTrack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let points = self.samples.first().map_or(0, Vec::len);
        write!(f, "FollowTrack {{ followers: {}, grid points: {points} }}", self.samples.len())
    }
}

impl FollowTrack {
    /// Integrates the responses of `animation`'s followers.
    fn integrate(animation: &Animation, interpolation: Interpolation) -> Self {
        let follow = animation.follow();
        let (start, end) = animation.time_range();
        let steps = grid_steps(start, end);
        // The entry whose follower is a handle, so that a leader's offset can be found.
        let mut entry_of = vec![None; animation.handles().len()];
        for (e, f) in follow.iter().enumerate() {
            entry_of[f.handle] = Some(e);
        }
        let order = evaluation_order(follow, &entry_of);
        let steppers: Vec<Stepper> = follow.iter().map(|f| Stepper::new(f.damping, f.frequency)).collect();
        let mut track = Self {
            start,
            samples: follow
                .iter()
                .map(|_| {
                    let mut samples = Vec::with_capacity(steps + 1);
                    samples.push([DVec2::ZERO; 2]);
                    samples
                })
                .collect(),
        };
        let origins: Vec<DVec2> =
            follow.iter().map(|f| animation.keyed_target(f.leader, start, interpolation)).collect();
        // u_n of every entry (zero at t_0: the leader's displacement before it moved).
        let mut inputs = vec![DVec2::ZERO; follow.len()];
        for n in 1..=steps {
            let time = start + n as f64 / FOLLOW_RATE;
            for &e in &order {
                let f = &follow[e];
                let at = time - f.delay;
                let mut leader = animation.keyed_target(f.leader, at, interpolation);
                if let Some(le) = entry_of[f.leader] {
                    // The leader comes earlier in `order`: its samples reach `time`.
                    leader += track.offset_of(le, at);
                }
                let input = leader - origins[e];
                let [y, v] = track.samples[e][n - 1];
                let next = steppers[e].step(y, v, inputs[e], input);
                track.samples[e].push(next);
                inputs[e] = input;
            }
        }
        track
    }

    /// Entry `e`'s offset at `time` (Hermite between grid points, held outside).
    fn offset_of(&self, e: usize, time: f64) -> DVec2 {
        let samples = &self.samples[e];
        let last = samples.len() - 1;
        let x = (time - self.start) * FOLLOW_RATE;
        if !(x > 0.0) || last == 0 {
            return samples[0][0];
        }
        if x >= last as f64 {
            return samples[last][0];
        }
        let n = (x.floor() as usize).min(last - 1);
        let s = x - n as f64;
        let ([y0, v0], [y1, v1]) = (samples[n], samples[n + 1]);
        let h = 1.0 / FOLLOW_RATE;
        let (s2, s3) = (s * s, s * s * s);
        y0 * (2.0 * s3 - 3.0 * s2 + 1.0)
            + v0 * (h * (s3 - 2.0 * s2 + s))
            + y1 * (3.0 * s2 - 2.0 * s3)
            + v1 * (h * (s3 - s2))
    }

    /// Every follower's handle and its offset at `time`.
    pub(super) fn offsets<'a>(&'a self, time: f64, follow: &'a [Follow]) -> impl Iterator<Item = (usize, DVec2)> + 'a {
        follow.iter().enumerate().map(move |(e, f)| (f.handle, self.offset_of(e, time)))
    }
}

/// Follow entries with every leader's entry before its followers'.
fn evaluation_order(follow: &[Follow], entry_of: &[Option<usize>]) -> Vec<usize> {
    // Depth: how many leaders up the chain reach a handle that follows nothing
    // (finite: `validate` refused circles).
    let depth = |e: usize| {
        let mut d = 0;
        let mut at = follow[e].leader;
        while let Some(le) = entry_of[at] {
            d += 1;
            at = follow[le].leader;
        }
        d
    };
    let mut order: Vec<usize> = (0..follow.len()).collect();
    order.sort_by_key(|&e| depth(e));
    order
}

/// One exact grid step of `y'' + 2ζω y' + ω² y = ω² u` for an input linear
/// over the step: `z_{n+1} = Φ z_n + Γ₀ u_n + Γ₁ u_{n+1}` on `z = (y, y')`.
#[derive(Debug, Clone, Copy)]
struct Stepper {
    phi: [[f64; 2]; 2],
    gamma0: [f64; 2],
    gamma1: [f64; 2],
}

impl Stepper {
    fn new(damping: f64, frequency: f64) -> Self {
        let omega = std::f64::consts::TAU * frequency;
        let h = 1.0 / FOLLOW_RATE;
        // State (y, y', w, ρ) with w = u and ρ = u_{n+1} − u_n, constant over
        // the step: y' = y', y'' = −ω² y − 2ζω y' + ω² w, w' = ρ/h, ρ' = 0;
        // `m` is that system's matrix times h.
        let mut m = [[0.0; 4]; 4];
        m[0][1] = h;
        m[1][0] = -omega * omega * h;
        m[1][1] = -2.0 * damping * omega * h;
        m[1][2] = omega * omega * h;
        m[2][3] = 1.0;
        let e = exp4(&m);
        // y_{n+1} = e00 y + e01 y' + e02 u_n + e03 (u_{n+1} − u_n), and alike for y'.
        Self {
            phi: [[e[0][0], e[0][1]], [e[1][0], e[1][1]]],
            gamma0: [e[0][2] - e[0][3], e[1][2] - e[1][3]],
            gamma1: [e[0][3], e[1][3]],
        }
    }

    /// `(y, y')` one grid step later, from the input `u0` at the start of the
    /// step and `u1` at its end.
    fn step(&self, y: DVec2, v: DVec2, u0: DVec2, u1: DVec2) -> [DVec2; 2] {
        let [[a, b], [c, d]] = self.phi;
        [
            y * a + v * b + u0 * self.gamma0[0] + u1 * self.gamma1[0],
            y * c + v * d + u0 * self.gamma0[1] + u1 * self.gamma1[1],
        ]
    }
}

/// `e^M` of a 4 × 4 matrix by scaling and squaring: `(T(M/2^s))^(2^s)` with
/// `T` the Taylor series to 18 terms and `‖M/2^s‖∞ ≤ 1/2` (truncation below
/// `1e-21` relative).
fn exp4(m: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let norm = m.iter().map(|row| row.iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 && squarings < 64 {
        scale *= 0.5;
        squarings += 1;
    }
    let a = m.map(|row| row.map(|x| x * scale));
    let mut result = identity4();
    let mut term = identity4();
    for k in 1..=18 {
        term = mul4(&term, &a).map(|row| row.map(|x| x / f64::from(k)));
        for (r, t) in result.iter_mut().zip(&term) {
            for (x, y) in r.iter_mut().zip(t) {
                *x += y;
            }
        }
    }
    for _ in 0..squarings {
        result = mul4(&result, &result);
    }
    result
}

fn identity4() -> [[f64; 4]; 4] {
    let mut i = [[0.0; 4]; 4];
    for (k, row) in i.iter_mut().enumerate() {
        row[k] = 1.0;
    }
    i
}

fn mul4(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut c = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            c[i][j] = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// The followers' responses, integrated on first use for each
/// interpolation. Equal animations are equal whatever their caches hold.
#[derive(Clone, Default)]
pub(super) struct FollowCache([OnceLock<FollowTrack>; 2]);

impl FollowCache {
    /// The track of `animation` (which owns this cache) for `interpolation`.
    pub(super) fn track(&self, animation: &Animation, interpolation: Interpolation) -> &FollowTrack {
        let slot = match interpolation {
            Interpolation::Linear => &self.0[0],
            Interpolation::CatmullRom => &self.0[1],
        };
        slot.get_or_init(|| FollowTrack::integrate(animation, interpolation))
    }
}

impl PartialEq for FollowCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl fmt::Debug for FollowCache {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.0.iter().map(OnceLock::get)).finish()
    }
}

#[cfg(test)]
mod tests;
