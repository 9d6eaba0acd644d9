//! The curve a keyed value follows between key frames: a cubic Hermite
//! spline with Catmull-Rom tangents, or straight lines.
//!
//! With keys `(t_i, v_i)`, on the segment `[t_i, t_{i+1}]` of length `h` and
//! `s = (t - t_i) / h`:
//!
//! ```text
//! Linear:      v(t) = (1 - s)·v_i + s·v_{i+1}
//! CatmullRom:  v(t) = h00(s)·v_i + h10(s)·h·m_i + h01(s)·v_{i+1} + h11(s)·h·m_{i+1}
//!              m_i  = (v_{i+1} - v_{i-1}) / (t_{i+1} - t_{i-1})   (one-sided at the ends)
//! ```
//!
//! Both are linear in the key values, with weights that sum to 1 and
//! tangents that vanish for a constant: so a rigid motion of every key's
//! positions moves the curve by the same motion, and adding the same angle
//! to every key's rotation adds it to the curve. The same curve serves
//! positions, rotations (on the angle as given, not wrapped: keys 0 and
//! 3π turn one and a half times) and the logarithm of scales.

use std::ops::{Add, Div, Mul, Sub};

use super::{Interpolation, KeyFrame};

/// A value a curve can carry: a vector space over `f64` (here `f64` and `DVec2`).
pub(super) trait Keyed:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self> + Div<f64, Output = Self>
{
}

impl<T> Keyed for T where T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T> + Div<f64, Output = T> {}

/// The value at `time` of the curve through `value(key)` of every key
/// (sorted by increasing time, at least one). Before the first key and
/// after the last the value holds still.
pub(super) fn value_at<T: Keyed>(
    keys: &[KeyFrame],
    time: f64,
    interpolation: Interpolation,
    value: impl Fn(&KeyFrame) -> T,
) -> T {
    let last = keys.len() - 1;
    if keys.len() == 1 || !(time > keys[0].time) {
        return value(&keys[0]);
    }
    if time >= keys[last].time {
        return value(&keys[last]);
    }
    // The segment [t_i, t_{i+1}) that contains `time`.
    let i = keys.partition_point(|k| k.time <= time) - 1;
    let (t0, t1) = (keys[i].time, keys[i + 1].time);
    let h = t1 - t0;
    let s = (time - t0) / h;
    let (p0, p1) = (value(&keys[i]), value(&keys[i + 1]));
    match interpolation {
        Interpolation::Linear => p0 * (1.0 - s) + p1 * s,
        Interpolation::CatmullRom => {
            // Hermite basis on s ∈ [0, 1].
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = s3 - 2.0 * s2 + s;
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = s3 - s2;
            let tangent = |k: usize| {
                let (before, after) = (k.saturating_sub(1), (k + 1).min(last));
                (value(&keys[after]) - value(&keys[before])) / (keys[after].time - keys[before].time)
            };
            let (m0, m1) = (tangent(i), tangent(i + 1));
            p0 * h00 + m0 * (h10 * h) + p1 * h01 + m1 * (h11 * h)
        }
    }
}
