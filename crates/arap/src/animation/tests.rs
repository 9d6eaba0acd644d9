//! Key-frame curves: positions, rotations and scales, against closed forms.

use super::*;

fn animation() -> Animation {
    let keys = vec![
        KeyFrame::new(0.0, vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0)]),
        KeyFrame::new(0.5, vec![DVec2::new(1.0, 2.0), DVec2::new(1.0, 1.0)]),
        KeyFrame::new(2.0, vec![DVec2::new(-1.0, 0.5), DVec2::new(3.0, 0.0)]),
        KeyFrame::new(2.25, vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0)]),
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
    let key = |t: f64, n: usize| KeyFrame::new(t, vec![DVec2::ZERO; n]);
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

use std::f64::consts::PI;

use crate::{DeformMode, DeformOptions, Deformer, PinKind};

/// One advanced pin keyed at times 0, 1, 3, 4 with these rotations and scales
/// (positions still).
fn turning(rotations: [f64; 4], scales: [f64; 4]) -> Animation {
    let keys = [0.0, 1.0, 3.0, 4.0]
        .iter()
        .enumerate()
        .map(|(k, &t)| KeyFrame::new(t, vec![DVec2::ZERO]).with_turns(vec![rotations[k]], vec![scales[k]]))
        .collect();
    Animation::with_pins(vec![Pin::advanced(Handle::Vertex(0))], keys).unwrap()
}

fn turn_at(a: &Animation, time: f64, interpolation: Interpolation) -> (f64, f64) {
    let mut out = Vec::new();
    a.pin_targets_at(time, interpolation, &mut out);
    (out[0].rotation, out[0].scale)
}

#[test]
fn rotations_follow_the_catmull_rom_curve_of_the_unwrapped_angle() {
    let r = [0.0, 3.0 * PI, 1.0, -2.0];
    let a = turning(r, [1.0; 4]);
    for (k, t) in [0.0, 1.0, 3.0, 4.0].into_iter().enumerate() {
        for interpolation in [Interpolation::Linear, Interpolation::CatmullRom] {
            assert!((turn_at(&a, t, interpolation).0 - r[k]).abs() < 1e-12, "key {k}");
        }
    }
    // The middle of [1, 3] (h = 2, s = 1/2): h00 = h01 = 1/2, h10 = 1/8, h11 = -1/8,
    // tangents (r2 - r0) / 3 and (r3 - r1) / 3.
    let (m1, m2) = ((1.0 - 0.0) / 3.0, (-2.0 - 3.0 * PI) / 3.0);
    let want = 0.5 * 3.0 * PI + 0.125 * 2.0 * m1 + 0.5 * 1.0 - 0.125 * 2.0 * m2;
    let got = turn_at(&a, 2.0, Interpolation::CatmullRom).0;
    assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    // Keys 0 -> 3π turn one and a half times, not the short way (-π).
    let half = turn_at(&a, 0.5, Interpolation::Linear).0;
    assert!((half - 1.5 * PI).abs() < 1e-12, "{half}");
    // The first segment [0, 1]: one-sided tangent at key 0, (r1 - r0) / 1.
    let (m0, m1) = (3.0 * PI, (1.0 - 0.0) / 3.0);
    let want = 0.5 * 3.0 * PI + 0.125 * m0 - 0.125 * m1;
    assert!((turn_at(&a, 0.5, Interpolation::CatmullRom).0 - want).abs() < 1e-12);
}

#[test]
fn scales_follow_their_logarithm_and_stay_positive() {
    let s = [1.0, 4.0, 0.01, 100.0];
    let a = turning([0.0; 4], s);
    for (k, t) in [0.0, 1.0, 3.0, 4.0].into_iter().enumerate() {
        let got = turn_at(&a, t, Interpolation::CatmullRom).1;
        assert!((got / s[k] - 1.0).abs() < 1e-12, "key {k}: {got}");
    }
    // Straight lines are geometric: the midpoint is the geometric mean.
    let mid = turn_at(&a, 2.0, Interpolation::Linear).1;
    assert!((mid - (4.0f64 * 0.01).sqrt()).abs() < 1e-12, "{mid}");
    assert!((turn_at(&a, 0.5, Interpolation::Linear).1 - 2.0).abs() < 1e-12);
    // Catmull-Rom on ln s: the middle of [1, 3] by the closed form.
    let l = s.map(f64::ln);
    let (m1, m2) = ((l[2] - l[0]) / 3.0, (l[3] - l[1]) / 3.0);
    let want = (0.5 * l[1] + 0.25 * m1 + 0.5 * l[2] - 0.25 * m2).exp();
    assert!((turn_at(&a, 2.0, Interpolation::CatmullRom).1 / want - 1.0).abs() < 1e-12);
    // The tangents overshoot below 0.01 between keys 1 and 3: still positive.
    for n in 0..=400 {
        let scale = turn_at(&a, f64::from(n) / 100.0, Interpolation::CatmullRom).1;
        assert!(scale > 0.0 && scale.is_finite(), "{n}: {scale}");
    }
}

#[test]
fn pin_targets_carry_the_positions_of_targets_at() {
    let a = animation().with_follow(vec![Follow::new(1, 0)]).unwrap();
    let (mut targets, mut pins) = (Vec::new(), Vec::new());
    for n in 0..=30 {
        let t = f64::from(n) * 0.1 - 0.3;
        a.targets_at(t, Interpolation::CatmullRom, &mut targets);
        a.pin_targets_at(t, Interpolation::CatmullRom, &mut pins);
        assert_eq!(pins.iter().map(|p| p.position).collect::<Vec<_>>(), targets);
        assert!(pins.iter().all(|p| p.rotation == 0.0 && p.scale == 1.0));
    }
    assert_eq!(a.pins(), [Pin::position(Handle::Vertex(0)), Pin::position(Handle::Vertex(1))]);
}

#[test]
fn bad_turns_are_refused_naming_the_key_and_pin() {
    let pins = vec![Pin::position(Handle::Vertex(0)), Pin::advanced(Handle::Vertex(1))];
    let key = |t: f64, r: f64, s: f64| KeyFrame::new(t, vec![DVec2::ZERO; 2]).with_turns(vec![0.0, r], vec![1.0, s]);
    let err =
        |r: f64, s: f64| Animation::with_pins(pins.clone(), vec![key(0.0, 0.0, 1.0), key(1.0, r, s)]).unwrap_err();
    for (r, s, want) in [
        (f64::NAN, 1.0, "rotation NaN of pin 1"),
        (f64::INFINITY, 1.0, "rotation inf of pin 1"),
        (0.0, 0.0, "scale 0 of pin 1"),
        (0.0, -2.0, "scale -2 of pin 1"),
        (0.0, f64::INFINITY, "scale inf of pin 1"),
        (0.0, f64::NAN, "scale NaN of pin 1"),
    ] {
        let e = err(r, s);
        assert!(matches!(e, Error::BadKeyFrame { key: 1, .. }) && e.to_string().contains(want), "{e}");
    }
    let short = KeyFrame::new(0.0, vec![DVec2::ZERO; 2]).with_turns(vec![1.0], Vec::new());
    let e = Animation::with_pins(pins.clone(), vec![short]).unwrap_err();
    assert!(e.to_string().contains("1 rotations for 2 pins"), "{e}");
    // Explicit defaults are no turns: equal to a key without them.
    let plain = Animation::with_pins(pins.clone(), vec![KeyFrame::new(0.0, vec![DVec2::ZERO; 2])]).unwrap();
    assert_eq!(Animation::with_pins(pins, vec![key(0.0, 0.0, 1.0)]).unwrap(), plain);
}

#[test]
fn bend_pins_have_no_positions_and_cannot_follow_or_lead() {
    let pins = vec![Pin::position(Handle::Vertex(0)), Pin::bend(Handle::Vertex(1)), Pin::position(Handle::Vertex(2))];
    let keys = vec![
        KeyFrame::new(0.0, vec![DVec2::ZERO, DVec2::NAN, DVec2::ONE]),
        KeyFrame::new(1.0, vec![DVec2::X, DVec2::NAN, DVec2::ONE]).with_turns(vec![0.0, 1.0, 0.0], Vec::new()),
    ];
    let a = Animation::with_pins(pins, keys).unwrap();
    assert_eq!(a.pins()[1].kind, PinKind::Bend);
    assert!((turn_at_pin(&a, 0.5, 1).0 - 0.5).abs() < 1e-12);
    for follow in [Follow::new(1, 0), Follow::new(0, 1)] {
        let e = a.clone().with_follow(vec![follow]).unwrap_err();
        assert!(matches!(e, Error::BadFollow { entry: 0, .. }), "{e}");
        assert!(e.to_string().contains("handle 1 is a bend pin, which has no position path"), "{e}");
    }
    assert!(a.with_follow(vec![Follow::new(2, 0)]).is_ok());
    // A position pin's positions are checked.
    let keys = vec![KeyFrame::new(0.0, vec![DVec2::NAN])];
    assert!(Animation::with_pins(vec![Pin::advanced(Handle::Vertex(0))], keys).is_err());
}

fn turn_at_pin(a: &Animation, time: f64, pin: usize) -> (f64, f64) {
    let mut out = Vec::new();
    a.pin_targets_at(time, Interpolation::CatmullRom, &mut out);
    (out[pin].rotation, out[pin].scale)
}

/// METHOD's rigid-motion invariant through an animation: turning every
/// key's pins by the same angle about one point (positions turned, the angle
/// added to every rotation) turns every solved frame by that motion.
#[test]
fn turning_every_key_about_one_point_turns_every_frame() {
    let mesh = crate::shapes::bar(4.0, 1.0, 16, 4).unwrap();
    let (stride, right) = (17, 16);
    let pins = vec![
        Pin::advanced(Handle::Vertex(0)),
        Pin::bend(Handle::Vertex(2 * stride + 8)),
        Pin::position(Handle::Vertex(right)),
        Pin::position(Handle::Vertex(4 * stride + right)),
    ];
    let rest = |v: u32| mesh.positions()[v as usize];
    let keyed = |dx: f64, dy: f64, r: [f64; 2], s: [f64; 2]| {
        vec![rest(0), DVec2::NAN, rest(right) + DVec2::new(dx, dy), rest(4 * stride + right) + DVec2::new(dx, dy)]
            .into_iter()
            .zip([(r[0], s[0]), (r[1], s[1]), (0.0, 1.0), (0.0, 1.0)])
            .collect::<Vec<_>>()
    };
    let keys = [
        (0.0, keyed(0.0, 0.0, [0.0, 0.0], [1.0, 1.0])),
        (0.5, keyed(-0.5, 1.5, [0.6, -0.4], [1.2, 1.0])),
        (1.2, keyed(-1.0, 2.5, [1.0, 0.3], [0.9, 1.3])),
    ];
    let (angle, centre) = (0.7, DVec2::new(0.3, -0.2));
    let turn = DVec2::from_angle(angle);
    let about = |p: DVec2| centre + turn.rotate(p - centre);
    let build = |moved: bool| {
        let keys = keys
            .iter()
            .map(|(t, values)| {
                let targets = values.iter().map(|(p, _)| if moved && p.is_finite() { about(*p) } else { *p }).collect();
                let rotations = values.iter().map(|(_, (r, _))| if moved { r + angle } else { *r }).collect();
                let scales = values.iter().map(|(_, (_, s))| *s).collect();
                KeyFrame::new(*t, targets).with_turns(rotations, scales)
            })
            .collect();
        Animation::with_pins(pins.clone(), keys).unwrap().with_follow(vec![Follow::new(3, 2)]).unwrap()
    };
    let (plain, turned) = (build(false), build(true));
    for mode in [DeformMode::Normal, DeformMode::Rigid] {
        let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default().with_mode(mode)).unwrap();
        deformer.set_pins(&pins).unwrap();
        let (mut targets, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new());
        for interpolation in [Interpolation::Linear, Interpolation::CatmullRom] {
            for time in plain.frame_times(20.0).unwrap() {
                plain.pin_targets_at(time, interpolation, &mut targets);
                deformer.solve_pins_into(&targets, &mut a).unwrap();
                turned.pin_targets_at(time, interpolation, &mut targets);
                deformer.solve_pins_into(&targets, &mut b).unwrap();
                let error = a.iter().zip(&b).map(|(p, q)| about(*p).distance(*q)).fold(0.0, f64::max);
                assert!(error < 1e-6, "{mode:?} {interpolation:?} at {time}: {error}");
            }
        }
        // The animation does turn the mesh (the test can fail): the advanced
        // pin's neighbour moved off its rest direction at the last key.
        assert!(a[1].distance(rest(1)) > 0.05, "{:?}", a[1]);
    }
}
