//! Advanced and bend pins: the invariants of `docs/method.md` with rotated
//! pins, rigid components, and how the mesh around a turning pin turns.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::{DVec2, DeformMode, DeformOptions, Deformer, Handle, Mesh, Pin, PinKind, PinTarget, shapes};
use common::*;

const MODES: [DeformMode; 3] = [DeformMode::Distort, DeformMode::Normal, DeformMode::Rigid];

fn solve(mesh: &Mesh, options: DeformOptions, pins: &[Pin], targets: &[PinTarget]) -> Vec<DVec2> {
    let mut deformer = Deformer::new(mesh.clone(), options).unwrap();
    deformer.set_pins(pins).unwrap();
    let mut out = Vec::new();
    deformer.solve_pins_into(targets, &mut out).unwrap();
    out
}

/// The angle (radians, CCW) that takes `from` to `to`.
fn angle(from: DVec2, to: DVec2) -> f64 {
    from.perp_dot(to).atan2(from.dot(to))
}

/// Vertices sharing a triangle with `v` (not `v` itself).
fn neighbours(mesh: &Mesh, v: u32) -> Vec<u32> {
    let mut out: Vec<u32> =
        mesh.triangles().iter().filter(|t| t.contains(&v)).flatten().copied().filter(|&u| u != v).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// A position pin, an advanced pin and a bend pin spread over the mesh.
fn mixed_pins(mesh: &Mesh) -> (Vec<Pin>, Vec<PinTarget>) {
    let handles = spread_handles(mesh);
    let rest = handle_points(mesh, &handles);
    let d = mesh.diagonal();
    let kinds = [PinKind::Position, PinKind::Advanced, PinKind::Bend];
    let pins: Vec<Pin> = handles.iter().zip(kinds).map(|(&handle, kind)| Pin { handle, kind }).collect();
    let targets = [
        PinTarget::at(rest[0]),
        PinTarget::at(rest[1] + DVec2::new(0.1 * d, 0.2 * d)).with_rotation(0.6).with_scale(1.2),
        PinTarget::at(DVec2::new(f64::NAN, 0.0)).with_rotation(-0.4),
    ];
    (pins[..handles.len()].to_vec(), targets[..handles.len()].to_vec())
}

#[test]
fn turning_every_pin_and_target_by_one_angle_turns_the_result_rigidly() {
    for (name, mesh) in sample_meshes() {
        let (pins, targets) = mixed_pins(&mesh);
        let centre = DVec2::new(0.3, -0.7);
        for mode in MODES {
            for low_rank in [48, 0] {
                let options = DeformOptions::default().with_mode(mode).with_max_low_rank_handles(low_rank);
                let out = solve(&mesh, options.clone(), &pins, &targets);
                assert!(out.iter().all(|p| p.is_finite()), "{name} {mode:?}");
                for phi in [0.9f64, -2.0] {
                    let turn = |p: DVec2| centre + DVec2::from_angle(phi).rotate(p - centre);
                    let turned: Vec<PinTarget> = targets
                        .iter()
                        .map(|t| PinTarget { position: turn(t.position), rotation: t.rotation + phi, scale: t.scale })
                        .collect();
                    let got = solve(&mesh, options.clone(), &pins, &turned);
                    let want: Vec<DVec2> = out.iter().map(|&p| turn(p)).collect();
                    let error = max_distance(&got, &want);
                    assert!(error <= 1e-6 * mesh.diagonal(), "{name} {mode:?} low rank {low_rank} phi {phi}: {error}");
                }
                // The pins did something: the result is not a rigid motion of the rest.
                assert!(max_distance(&out, mesh.positions()) > 0.05 * mesh.diagonal(), "{name} {mode:?}");
            }
        }
    }
}

#[test]
fn the_low_rank_and_direct_methods_agree_with_turning_pins() {
    for (name, mesh) in sample_meshes() {
        let (pins, targets) = mixed_pins(&mesh);
        for mode in MODES {
            let low = solve(&mesh, DeformOptions::default().with_mode(mode), &pins, &targets);
            let direct =
                solve(&mesh, DeformOptions::default().with_mode(mode).with_max_low_rank_handles(0), &pins, &targets);
            let error = max_distance(&low, &direct);
            assert!(error <= 1e-7 * mesh.diagonal(), "{name} {mode:?}: {error}");
        }
    }
}

#[test]
fn a_single_advanced_pin_moves_its_component_rigidly() {
    for (name, mesh) in sample_meshes() {
        let handle = spread_handles(&mesh)[1];
        let rest = handle_points(&mesh, &[handle])[0];
        let target = PinTarget::at(rest + DVec2::new(1.0, -2.0)).with_rotation(0.8).with_scale(1.5);
        for mode in MODES {
            let out = solve(&mesh, DeformOptions::default().with_mode(mode), &[Pin::advanced(handle)], &[target]);
            let motion = |p: DVec2| target.position + DVec2::from_angle(0.8).rotate(p - rest) * 1.5;
            let want: Vec<DVec2> = mesh.positions().iter().map(|&p| motion(p)).collect();
            let error = max_distance(&out, &want);
            assert!(error <= 1e-9 * mesh.diagonal(), "{name} {mode:?}: {error}");
        }
    }
}

#[test]
fn bend_pins_alone_turn_their_component_about_the_last_one() {
    let mesh = shapes::bar(4.0, 1.0, 16, 4).unwrap();
    let handles = spread_handles(&mesh);
    let rest = handle_points(&mesh, &handles);
    // One bend pin: the bar turns rigidly about it.
    let target = PinTarget::at(DVec2::ZERO).with_rotation(0.5);
    let out = solve(&mesh, DeformOptions::default(), &[Pin::bend(handles[0])], &[target]);
    let want: Vec<DVec2> =
        mesh.positions().iter().map(|&p| rest[0] + DVec2::from_angle(0.5).rotate(p - rest[0])).collect();
    assert!(max_distance(&out, &want) <= 1e-9, "{}", max_distance(&out, &want));
    // Two: the last one stays at rest, the mesh bends between them.
    let pins = [Pin::bend(handles[0]), Pin::bend(handles[1])];
    let targets = [PinTarget::at(DVec2::ZERO).with_rotation(0.5), PinTarget::at(DVec2::ZERO).with_rotation(-0.5)];
    let out = solve(&mesh, DeformOptions::default(), &pins, &targets);
    let Handle::Vertex(last) = handles[1] else { unreachable!() };
    assert!(out[last as usize].distance(rest[1]) < 1e-5);
    assert!(out[handles_vertex(handles[0])].distance(rest[0]) > 0.1, "the first bend pin's point moves");
}

fn handles_vertex(handle: Handle) -> usize {
    match handle {
        Handle::Vertex(v) => v as usize,
        Handle::Point { .. } => unreachable!(),
    }
}

#[test]
fn an_advanced_pin_turns_the_edges_around_it_by_its_angle() {
    let mesh = shapes::bar(4.0, 1.0, 16, 4).unwrap();
    let handles = spread_handles(&mesh);
    let rest = handle_points(&mesh, &handles);
    let moving = handles_vertex(handles[1]) as u32;
    for theta in [0.25f64, 0.5, 1.0, -1.0] {
        for mode in MODES {
            let pins = [Pin::position(handles[0]), Pin::advanced(handles[1])];
            let targets = [PinTarget::at(rest[0]), PinTarget::at(rest[1] + DVec2::new(-0.5, 1.0)).with_rotation(theta)];
            let out = solve(&mesh, DeformOptions::default().with_mode(mode), &pins, &targets);
            assert!(out[moving as usize].distance(targets[1].position) < 1e-4, "{mode:?}: the pin sits on its target");
            for u in neighbours(&mesh, moving) {
                let p = mesh.positions();
                let turned = angle(p[u as usize] - p[moving as usize], out[u as usize] - out[moving as usize]);
                // Step 1 holds the ring's fitted similarity, not each edge; step 2 holds the spokes.
                let tolerance = if mode == DeformMode::Distort { 0.1 } else { 0.03 };
                assert!((turned - theta).abs() < tolerance, "{mode:?} theta {theta}: edge to {u} turned {turned}");
            }
        }
    }
}

#[test]
fn a_bend_pin_turns_its_region_and_its_position_follows() {
    let mesh = shapes::bar(4.0, 1.0, 16, 4).unwrap();
    let handles = spread_handles(&mesh);
    let rest = handle_points(&mesh, &handles);
    let bend = handles_vertex(handles[1]) as u32;
    let theta = 0.8;
    for mode in MODES {
        let pins = [Pin::position(handles[0]), Pin::bend(handles[1])];
        let targets = [PinTarget::at(rest[0]), PinTarget::at(DVec2::ZERO).with_rotation(theta)];
        let out = solve(&mesh, DeformOptions::default().with_mode(mode), &pins, &targets);
        assert!(out[bend as usize].distance(rest[1]) > 0.3, "{mode:?}: the bend pin moves with the mesh");
        for u in neighbours(&mesh, bend) {
            let p = mesh.positions();
            let turned = angle(p[u as usize] - p[bend as usize], out[u as usize] - out[bend as usize]);
            assert!((turned - theta).abs() < 0.05, "{mode:?}: edge to {u} turned {turned}");
        }
        // Turning the bend pin back to 0 gives the rest pose.
        let back = solve(&mesh, DeformOptions::default().with_mode(mode), &pins, &[targets[0], PinTarget::at(rest[1])]);
        assert!(max_distance(&back, mesh.positions()) < 1e-6, "{mode:?}");
    }
}

#[test]
fn turning_a_pin_changes_only_the_right_hand_side() {
    // The same deformer gives what a fresh one gives, frame after frame.
    let mesh = shapes::disk(1.0, 6).unwrap();
    let (pins, targets) = mixed_pins(&mesh);
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    deformer.set_pins(&pins).unwrap();
    let mut out = Vec::new();
    for turn in [0.0, 0.5, 1.5, -0.7] {
        let frame: Vec<PinTarget> = targets.iter().map(|t| t.with_rotation(t.rotation + turn)).collect();
        deformer.solve_pins_into(&frame, &mut out).unwrap();
        let fresh = solve(&mesh, DeformOptions::default(), &pins, &frame);
        assert!(max_distance(&out, &fresh) < 1e-12, "turn {turn}");
    }
}

#[test]
fn bad_pin_targets_are_errors() {
    let mesh = shapes::disk(1.0, 3).unwrap();
    let (pins, targets) = mixed_pins(&mesh);
    let mut deformer = Deformer::new(mesh, DeformOptions::default()).unwrap();
    deformer.set_pins(&pins).unwrap();
    let mut out = Vec::new();
    for (pin, bad) in
        [(1, targets[1].with_rotation(f64::NAN)), (2, targets[2].with_scale(0.0)), (1, targets[1].with_scale(-2.0))]
    {
        let mut frame = targets.clone();
        frame[pin] = bad;
        let error = deformer.solve_pins_into(&frame, &mut out).unwrap_err();
        assert!(matches!(error, arap::Error::BadPinTarget { pin: p, .. } if p == pin), "{error:?}");
    }
    let mut frame = targets.clone();
    frame[1].position.x = f64::INFINITY;
    assert!(matches!(deformer.solve_pins_into(&frame, &mut out), Err(arap::Error::NonFiniteTarget { handle: 1 })));
    // The pins still solve afterwards.
    deformer.solve_pins_into(&targets, &mut out).unwrap();
}
