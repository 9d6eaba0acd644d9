use super::*;
use crate::Handle;
use crate::animation::KeyFrame;

const H: f64 = 1.0 / FOLLOW_RATE;

/// `y'' + 2ζω y' + ω² y = ω² u(t)` by classical RK4 with `steps` steps per
/// second: the independent reference for the exact grid steps.
fn rk4(damping: f64, frequency: f64, end: f64, steps_per_second: usize, u: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let omega = std::f64::consts::TAU * frequency;
    let f = |t: f64, y: f64, v: f64| (v, omega * omega * (u(t) - y) - 2.0 * damping * omega * v);
    let dt = 1.0 / steps_per_second as f64;
    let (mut y, mut v) = (0.0, 0.0);
    let mut out = vec![(0.0, 0.0)];
    for n in 0..(end * steps_per_second as f64).round() as usize {
        let t = n as f64 * dt;
        let k1 = f(t, y, v);
        let k2 = f(t + dt / 2.0, y + dt / 2.0 * k1.0, v + dt / 2.0 * k1.1);
        let k3 = f(t + dt / 2.0, y + dt / 2.0 * k2.0, v + dt / 2.0 * k2.1);
        let k4 = f(t + dt, y + dt * k3.0, v + dt * k3.1);
        y += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        v += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        out.push((y, v));
    }
    out
}

#[test]
fn grid_steps_match_closed_form_step_responses() {
    // A unit step at t = 0: u_0 = u_1 = ... = 1 from the first step on is a
    // step at t = 0 only if u_0 = 1 too, which the first-order hold then takes
    // as constant.
    for (damping, frequency) in [(1.0, 2.0), (0.3, 5.0), (2.5, 1.0), (0.05, 20.0)] {
        let stepper = Stepper::new(damping, frequency);
        let omega = std::f64::consts::TAU * frequency;
        let one = DVec2::ONE;
        let (mut y, mut v) = (DVec2::ZERO, DVec2::ZERO);
        for n in 1..=480 {
            [y, v] = stepper.step(y, v, one, one);
            let t = n as f64 * H;
            let want = if damping == 1.0 {
                1.0 - (1.0 + omega * t) * (-omega * t).exp()
            } else if damping < 1.0 {
                let wd = omega * (1.0 - damping * damping).sqrt();
                1.0 - (-damping * omega * t).exp()
                    * ((wd * t).cos() + damping / (1.0 - damping * damping).sqrt() * (wd * t).sin())
            } else {
                let root = (damping * damping - 1.0).sqrt();
                let (r1, r2) = (-omega * (damping - root), -omega * (damping + root));
                1.0 + (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r1 - r2)
            };
            assert!((y.x - want).abs() < 1e-11, "ζ {damping}, ν {frequency}, t {t}: {} vs {want}", y.x);
            assert_eq!(y.x, y.y);
        }
    }
}

#[test]
fn grid_steps_are_exact_for_ramps_and_match_rk4_for_curves() {
    let (damping, frequency) = (0.4, 3.0);
    let stepper = Stepper::new(damping, frequency);
    // A ramp is linear over every step: the grid steps are exact.
    let ramp = rk4(damping, frequency, 2.0, 240 * 64, |t| 2.0 * t);
    let (mut y, mut v) = (DVec2::ZERO, DVec2::ZERO);
    for n in 1..=480 {
        let (u0, u1) = ((n - 1) as f64 * H * 2.0, n as f64 * H * 2.0);
        [y, v] = stepper.step(y, v, DVec2::splat(u0), DVec2::splat(u1));
        let (want_y, want_v) = ramp[n * 64];
        assert!((y.x - want_y).abs() < 1e-10 && (v.x - want_v).abs() < 1e-8, "n {n}: {} vs {want_y}", y.x);
    }
    // A curve is only sampled at the grid points: second-order accurate.
    let u = |t: f64| (5.0 * t).sin();
    let curve = rk4(damping, frequency, 2.0, 240 * 64, u);
    let (mut y, mut v) = (DVec2::ZERO, DVec2::ZERO);
    for n in 1..=480 {
        [y, v] = stepper.step(y, v, DVec2::splat(u((n - 1) as f64 * H)), DVec2::splat(u(n as f64 * H)));
        assert!((y.x - curve[n * 64].0).abs() < 1e-4, "n {n}: {} vs {}", y.x, curve[n * 64].0);
    }
}

/// Handle 0 (the leader) moves from (0, 0) to (1, 0) in a straight line
/// between t = 0 and 0.5 s, then holds until `end`; handle 1 is keyed still at (5, 5).
fn leader_and_follower(end: f64) -> Animation {
    let keys = vec![
        KeyFrame::new(0.0, vec![DVec2::ZERO, DVec2::splat(5.0)]),
        KeyFrame::new(0.5, vec![DVec2::X, DVec2::splat(5.0)]),
        KeyFrame::new(end, vec![DVec2::X, DVec2::splat(5.0)]),
    ];
    Animation::new(vec![Handle::Vertex(0), Handle::Vertex(1)], keys).unwrap()
}

fn offset(animation: &Animation, handle: usize, time: f64) -> DVec2 {
    let (mut all, mut keyed) = (Vec::new(), Vec::new());
    animation.targets_at(time, Interpolation::Linear, &mut all);
    animation.keyed_targets_at(time, Interpolation::Linear, &mut keyed);
    all[handle] - keyed[handle]
}

#[test]
fn a_follower_starts_after_its_delay_and_matches_an_independent_simulation() {
    let (delay, damping, frequency) = (0.25, 0.7, 2.0);
    let follow = Follow::new(1, 0).with_delay(delay).with_damping(damping).with_frequency(frequency);
    let animation = leader_and_follower(4.0).with_follow(vec![follow]).unwrap();
    // Still until the delay has passed (the step that straddles it excepted), moving after.
    for k in 0..=58 {
        let t = f64::from(k) * H;
        assert_eq!(offset(&animation, 1, t), DVec2::ZERO, "moved at {t} s, before the delay");
    }
    assert!(offset(&animation, 1, delay + 2.0 * H).x > 1e-6);
    assert_eq!(offset(&animation, 0, 1.0), DVec2::ZERO, "the leader follows nothing");
    // RK4 on the delayed leader path itself, 64 steps per grid step.
    let reference = rk4(damping, frequency, 4.0, 240 * 64, |t| ((t - delay) / 0.5).clamp(0.0, 1.0));
    for k in 0..=120 {
        let t = f64::from(k) / 30.0;
        let got = offset(&animation, 1, t);
        let want = reference[(t * 240.0 * 64.0).round() as usize].0;
        assert!((got.x - want).abs() < 2e-4 && got.y == 0.0, "t {t}: {} vs {want}", got.x);
    }
}

#[test]
fn a_follower_settles_on_its_leaders_displacement() {
    for damping in [0.2, 1.0, 3.0] {
        let follow = Follow::new(1, 0).with_delay(0.2).with_damping(damping).with_frequency(2.0);
        let animation = leader_and_follower(10.0).with_follow(vec![follow]).unwrap();
        let mut targets = Vec::new();
        animation.targets_at(10.0, Interpolation::Linear, &mut targets);
        // Time constant 1/(ζω) below critical damping, ≈ 2ζ/ω above: 9 s is many of them.
        let settled = targets[1] - DVec2::splat(5.0);
        assert!(settled.distance(DVec2::X) < 1e-3, "ζ {damping}: offset {settled} at the end");
        // Underdamped overshoots; critically and overdamped do not. (Not by
        // much here: a half-second ramp is one period of the 2 Hz spring,
        // which leaves little swing.)
        let peak = (0..2400).map(|k| offset(&animation, 1, f64::from(k) * H).x).fold(f64::MIN, f64::max);
        if damping < 1.0 {
            assert!(peak > 1.05, "ζ {damping}: peak {peak}");
        } else {
            assert!(peak <= 1.0 + 1e-9, "ζ {damping}: peak {peak}");
        }
    }
}

#[test]
fn the_velocity_cross_correlation_peaks_at_the_delay() {
    // A smooth back-and-forth leader and a stiff, critically damped follower
    // (its own lag 2/ω ≈ 0.016 s): the lag is the set delay.
    let keys: Vec<KeyFrame> = (0..=8)
        .map(|k| {
            KeyFrame::new(f64::from(k) * 0.25, vec![DVec2::new(if k % 2 == 1 { 1.0 } else { 0.0 }, 0.0), DVec2::ZERO])
        })
        .collect();
    let animation = Animation::new(vec![Handle::Vertex(0), Handle::Vertex(1)], keys).unwrap();
    let delay = 0.3;
    let animation = animation
        .with_follow(vec![Follow::new(1, 0).with_delay(delay).with_damping(1.0).with_frequency(20.0)])
        .unwrap();
    let dt = 1.0 / 1000.0;
    let mut targets = Vec::new();
    let (mut leader, mut follower) = (Vec::new(), Vec::new());
    for k in 0..=2000 {
        animation.targets_at(f64::from(k) * dt, Interpolation::CatmullRom, &mut targets);
        leader.push(targets[0].x);
        follower.push(targets[1].x);
    }
    let velocity = |x: &[f64]| x.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>();
    let (vl, vf) = (velocity(&leader), velocity(&follower));
    let correlation = |lag: usize| vl.iter().zip(&vf[lag..]).map(|(a, b)| a * b).sum::<f64>();
    let best = (0..600).max_by(|&a, &b| correlation(a).total_cmp(&correlation(b))).unwrap();
    let lag = best as f64 * dt;
    assert!((lag - delay).abs() < 0.025, "peak at {lag} s for a delay of {delay} s");
}

#[test]
fn chains_ripple_and_scrubbing_equals_playing() {
    // 0 leads 1, 1 leads 2: handle 2 starts after both delays.
    let keys = vec![
        KeyFrame::new(0.0, vec![DVec2::ZERO; 3]),
        KeyFrame::new(0.5, vec![DVec2::Y, DVec2::ZERO, DVec2::ZERO]),
        KeyFrame::new(6.0, vec![DVec2::Y, DVec2::ZERO, DVec2::ZERO]),
    ];
    let handles = vec![Handle::Vertex(0), Handle::Vertex(1), Handle::Vertex(2)];
    let follow = vec![Follow::new(2, 1).with_delay(0.3), Follow::new(1, 0).with_delay(0.2)];
    let animation = Animation::new(handles, keys).unwrap().with_follow(follow).unwrap();
    let moved = |handle: usize| {
        (0..1200).map(|k| f64::from(k) * H).find(|&t| offset(&animation, handle, t) != DVec2::ZERO).unwrap()
    };
    assert!((moved(1) - 0.2).abs() <= H, "handle 1 moves at {}", moved(1));
    assert!((moved(2) - 0.5).abs() <= 2.0 * H, "handle 2 moves at {}", moved(2));
    let mut end = Vec::new();
    animation.targets_at(6.0, Interpolation::Linear, &mut end);
    assert!(end[2].distance(DVec2::Y) < 1e-3 && end[1].distance(DVec2::Y) < 1e-3, "{end:?}");

    // Any order of evaluation gives the same poses, equal to a fresh copy's.
    let times = [3.3, 0.1, 5.9, 0.45, 2.0, 0.45];
    let fresh = |t: f64| {
        let mut out = Vec::new();
        animation.clone().with_follow(animation.follow().to_vec()).unwrap().targets_at(
            t,
            Interpolation::Linear,
            &mut out,
        );
        out
    };
    for t in times {
        let mut out = Vec::new();
        animation.targets_at(t, Interpolation::Linear, &mut out);
        assert_eq!(out, fresh(t), "at {t} s");
    }
}

#[test]
fn no_follow_entries_leave_the_keyed_paths() {
    let animation = leader_and_follower(2.0);
    let same = animation.clone().with_follow(Vec::new()).unwrap();
    assert_eq!(same, animation);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for k in 0..50 {
        let t = f64::from(k) * 0.05 - 0.2;
        for interpolation in [Interpolation::Linear, Interpolation::CatmullRom] {
            same.targets_at(t, interpolation, &mut a);
            animation.keyed_targets_at(t, interpolation, &mut b);
            assert_eq!(a, b);
        }
    }
}

#[test]
fn bad_follow_lists_are_refused_in_one_line() {
    let keys =
        |count: usize| vec![KeyFrame::new(0.0, vec![DVec2::ZERO; count]), KeyFrame::new(1.0, vec![DVec2::ONE; count])];
    let animation = Animation::new((0..4).map(Handle::Vertex).collect(), keys(4)).unwrap();
    let err = |follow: Vec<Follow>| animation.clone().with_follow(follow).unwrap_err().to_string();
    let cases: Vec<(Vec<Follow>, &str)> = vec![
        (vec![Follow::new(4, 0)], "handle 4 does not exist"),
        (vec![Follow::new(0, 9)], "leader 9 does not exist"),
        (vec![Follow::new(2, 2)], "cannot follow itself"),
        (vec![Follow::new(1, 0), Follow::new(1, 2)], "already follows handle 0"),
        (vec![Follow::new(1, 0), Follow::new(2, 1), Follow::new(0, 2)], "circle"),
        (vec![Follow::new(3, 0), Follow::new(1, 2), Follow::new(2, 1)], "handles 1 -> 2 -> 1"),
        (vec![Follow::new(1, 0).with_delay(f64::NAN)], "delay NaN"),
        (vec![Follow::new(1, 0).with_delay(-0.1)], "delay -0.1"),
        (vec![Follow::new(1, 0).with_delay(200.0)], "between 0 and 60 seconds"),
        (vec![Follow::new(1, 0).with_damping(0.0)], "damping 0"),
        (vec![Follow::new(1, 0).with_damping(f64::INFINITY)], "damping inf"),
        (vec![Follow::new(1, 0).with_frequency(f64::NAN)], "frequency NaN"),
        (vec![Follow::new(1, 0).with_frequency(25.0)], "frequency 25"),
    ];
    for (follow, want) in cases {
        let message = err(follow.clone());
        assert!(message.contains(want) && !message.contains('\n'), "{follow:?}: {message}");
    }
    // A long animation with several followers is refused before it is integrated.
    let long = Animation::new(
        (0..3).map(Handle::Vertex).collect(),
        vec![KeyFrame::new(0.0, vec![DVec2::ZERO; 3]), KeyFrame::new(10_000.0, vec![DVec2::ONE; 3])],
    )
    .unwrap();
    let too_many = long.with_follow(vec![Follow::new(1, 0), Follow::new(2, 0)]);
    assert!(matches!(too_many, Err(Error::TooLarge { .. })), "{too_many:?}");
}
