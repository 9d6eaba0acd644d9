//! The modes: `distort` is step 1, `normal` the two steps, `rigid` lowers
//! the as-rigid-as-possible energy from there without turning triangles over.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::{DVec2, DeformMode, DeformOptions, Deformer, Handle, Mesh, shapes};
use common::*;

/// The per-triangle ARAP energy of `out`, from its definition: area-weighted
/// squared Frobenius distance of each triangle's deformation gradient to the
/// nearest rotation (for 2 x 2: `J = [[a, b], [c, d]]`, the nearest rotation
/// is the normalised `(a + d, c - b)`).
fn triangle_energy(mesh: &Mesh, out: &[DVec2]) -> f64 {
    let p = mesh.positions();
    mesh.triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| v as usize);
            let (r1, r2) = (p[b] - p[a], p[c] - p[a]);
            let (d1, d2) = (out[b] - out[a], out[c] - out[a]);
            let det = r1.perp_dot(r2);
            // J = D R⁻¹ with R = [r1 r2], D = [d1 d2].
            let inv = [[r2.y / det, -r2.x / det], [-r1.y / det, r1.x / det]];
            let j = [
                [d1.x * inv[0][0] + d2.x * inv[1][0], d1.x * inv[0][1] + d2.x * inv[1][1]],
                [d1.y * inv[0][0] + d2.y * inv[1][0], d1.y * inv[0][1] + d2.y * inv[1][1]],
            ];
            let rotation = DVec2::new(j[0][0] + j[1][1], j[1][0] - j[0][1]).normalize_or(DVec2::X);
            let (cos, sin) = (rotation.x, rotation.y);
            let misfit =
                (j[0][0] - cos).powi(2) + (j[0][1] + sin).powi(2) + (j[1][0] - sin).powi(2) + (j[1][1] - cos).powi(2);
            0.5 * det.abs() * misfit
        })
        .sum()
}

/// Triangles whose signed area has not the sign it has at rest (or is zero).
fn inverted(mesh: &Mesh, out: &[DVec2]) -> Vec<usize> {
    let p = mesh.positions();
    let area = |q: &[DVec2], t: [u32; 3]| {
        let [a, b, c] = t.map(|v| v as usize);
        (q[b] - q[a]).perp_dot(q[c] - q[a])
    };
    (0..mesh.triangle_count())
        .filter(|&t| {
            let tri = mesh.triangles()[t];
            area(out, tri) * area(p, tri).signum() <= 0.0
        })
        .collect()
}

fn deformer(mesh: &Mesh, mode: DeformMode, handles: &[Handle]) -> Deformer {
    let mut d = Deformer::new(mesh.clone(), DeformOptions::default().with_mode(mode)).unwrap();
    d.set_handles(handles).unwrap();
    d
}

/// A bar held at its left end and bent up and over at its right end.
fn bent_bar() -> (Mesh, Vec<Handle>, Vec<DVec2>) {
    let mesh = shapes::bar(4.0, 1.0, 24, 6).unwrap();
    let handles = spread_handles(&mesh)[..2].to_vec();
    let rest = handle_points(&mesh, &handles);
    let targets = vec![rest[0], rest[0] + DVec2::new(2.0, 2.5)];
    (mesh, handles, targets)
}

#[test]
fn distort_is_step_one_and_normal_the_two_steps_exactly() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let targets: Vec<DVec2> = handle_points(&mesh, &handles)
            .iter()
            .enumerate()
            .map(|(i, &p)| p + DVec2::new(0.3, 0.2 * i as f64))
            .collect();
        let mut plain = deformer(&mesh, DeformMode::Normal, &handles);
        let mut similarity = Vec::new();
        plain.solve_similarity_into(&targets, &mut similarity).unwrap();
        let normal = plain.solve(&targets).unwrap();
        let distort = deformer(&mesh, DeformMode::Distort, &handles).solve(&targets).unwrap();
        assert_eq!(distort, similarity, "{name}");
        assert_eq!(deform(&mesh, &handles, &targets), normal, "{name}");
        assert_ne!(distort, normal, "{name}: the steps differ");
        // Switching the mode of one deformer gives the same.
        plain.set_mode(DeformMode::Distort);
        assert_eq!(plain.solve(&targets).unwrap(), distort, "{name}");
    }
}

#[test]
fn rigid_lowers_the_energy_monotonically_without_turning_triangles_over() {
    let (mesh, handles, targets) = bent_bar();
    let normal = deform(&mesh, &handles, &targets);
    let mut rigid_deformer = deformer(&mesh, DeformMode::Rigid, &handles);
    let rigid = rigid_deformer.solve(&targets).unwrap();
    let energies = rigid_deformer.debug_rigid_energies().to_vec();
    assert!(energies.len() >= 3, "{energies:?}");
    for pair in energies.windows(2) {
        assert!(pair[1] <= pair[0] * (1.0 + 1e-12), "the spoke energy rose: {energies:?}");
    }
    assert!(energies.last().unwrap() < &(0.99 * energies[0]), "{energies:?}");
    let (e_normal, e_rigid) = (triangle_energy(&mesh, &normal), triangle_energy(&mesh, &rigid));
    assert!(e_rigid < 0.9 * e_normal, "per-triangle ARAP energy: normal {e_normal}, rigid {e_rigid}");
    // The pins still hold.
    for (handle, t) in handles.iter().zip(&targets) {
        let Handle::Vertex(v) = *handle else { unreachable!() };
        assert!(rigid[v as usize].distance(*t) < 1e-3, "{}", rigid[v as usize].distance(*t));
    }
    let upright_before: Vec<usize> = inverted(&mesh, &normal);
    for t in inverted(&mesh, &rigid) {
        assert!(upright_before.contains(&t), "triangle {t} turned over by the iterations");
    }
}

#[test]
fn rigid_turns_no_triangle_over_on_a_folding_case() {
    // The right end pulled back over the bar folds it.
    let mesh = shapes::bar(4.0, 1.0, 24, 6).unwrap();
    let handles = spread_handles(&mesh)[..2].to_vec();
    let rest = handle_points(&mesh, &handles);
    let targets = vec![rest[0], rest[0] + DVec2::new(1.0, 0.3)];
    let normal = deform(&mesh, &handles, &targets);
    let rigid = deformer(&mesh, DeformMode::Rigid, &handles).solve(&targets).unwrap();
    let (before, after) = (inverted(&mesh, &normal), inverted(&mesh, &rigid));
    for t in &after {
        assert!(before.contains(t), "triangle {t} turned over by the iterations ({} before)", before.len());
    }
    assert!(triangle_energy(&mesh, &rigid) <= triangle_energy(&mesh, &normal));
}

#[test]
fn rigid_keeps_the_invariants() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let rest = handle_points(&mesh, &handles);
        let mut d = deformer(&mesh, DeformMode::Rigid, &handles);
        let out = d.solve(&rest).unwrap();
        assert!(max_distance(&out, mesh.positions()) <= 1e-6 * mesh.diagonal(), "{name}: rest");
        let motion = |p: DVec2| DVec2::from_angle(1.1).rotate(p) + DVec2::new(2.0, -3.0);
        let moved: Vec<DVec2> = rest.iter().map(|&p| motion(p)).collect();
        let out = d.solve(&moved).unwrap();
        let want: Vec<DVec2> = mesh.positions().iter().map(|&p| motion(p)).collect();
        assert!(max_distance(&out, &want) <= 1e-5 * mesh.diagonal(), "{name}: rigid motion");
        // The direct method gives the same.
        let mut direct = Deformer::new(
            mesh.clone(),
            DeformOptions::default().with_mode(DeformMode::Rigid).with_max_low_rank_handles(0),
        )
        .unwrap();
        direct.set_handles(&handles).unwrap();
        let bent: Vec<DVec2> = rest.iter().enumerate().map(|(i, &p)| p + DVec2::new(0.0, 0.3 * i as f64)).collect();
        let (a, b) = (d.solve(&bent).unwrap(), direct.solve(&bent).unwrap());
        assert!(max_distance(&a, &b) <= 1e-7 * mesh.diagonal(), "{name}: {}", max_distance(&a, &b));
    }
}

/// A rigid frame done in pieces (a drag frame's budget, then refinement)
/// ends exactly where the whole frame does, on the bar with an advanced pin
/// (a ring of fixed rotations), and with both factorisation methods.
#[test]
fn rigid_iterations_in_pieces_end_where_the_whole_frame_does() {
    let (mesh, handles, targets) = bent_bar();
    let pins = [arap::Pin::position(handles[0]), arap::Pin::advanced(handles[1])];
    let targets = [arap::PinTarget::at(targets[0]), arap::PinTarget::at(targets[1]).with_rotation(0.8)];
    for max_low_rank_handles in [0, 16] {
        let options =
            DeformOptions::default().with_mode(DeformMode::Rigid).with_max_low_rank_handles(max_low_rank_handles);
        let mut whole = Deformer::new(mesh.clone(), options.clone()).unwrap();
        whole.set_pins(&pins).unwrap();
        let mut want = Vec::new();
        whole.solve_pins_into(&targets, &mut want).unwrap();
        assert!(whole.rigid_progress().complete);
        let iterations = whole.rigid_progress().iterations;
        assert_eq!(iterations, options.rigid_iterations, "the bent bar should use every iteration");
        let energies = whole.debug_rigid_energies().to_vec();

        for pieces in [vec![0, 1, 1, 1, 1, 1, 1, 1, 1], vec![2, 3, 100], vec![7, 1]] {
            let mut d = Deformer::new(mesh.clone(), options.clone()).unwrap();
            d.set_pins(&pins).unwrap();
            let mut out = Vec::new();
            let mut progress = d.solve_pins_partly_into(&targets, pieces[0], &mut out).unwrap();
            assert_eq!(progress.iterations, pieces[0].min(iterations));
            let mut done = progress.iterations;
            let mut previous_energy = f64::INFINITY;
            for &piece in &pieces[1..] {
                assert!(!progress.complete);
                // Each piece lowers the energy and keeps the pins.
                let energy = triangle_energy(&mesh, &out);
                assert!(energy <= previous_energy * (1.0 + 1e-9), "{pieces:?}: {energy} after {previous_energy}");
                previous_energy = energy;
                progress = d.refine_into(piece, &mut out).unwrap();
                done = (done + piece).min(iterations);
                assert_eq!(progress.iterations, done, "{pieces:?}");
            }
            assert!(progress.complete, "{pieces:?}: {progress:?}");
            assert_eq!(out, want, "{pieces:?}: the pieces differ from the whole frame");
            assert_eq!(d.debug_rigid_energies(), &energies[..]);
            // Nothing more to do: the result is left alone.
            let mut untouched = vec![DVec2::ZERO; 3];
            assert!(d.refine_into(5, &mut untouched).unwrap().complete);
            assert_eq!(untouched, vec![DVec2::ZERO; 3]);
        }
    }
}

/// A budget of 0 is the two-step result; refinement has nothing to continue
/// after the pins, the stiffness or the mode change, or outside rigid mode.
#[test]
fn partial_rigid_frames_start_from_the_two_steps_and_stop_at_changes() {
    let (mesh, handles, targets) = bent_bar();
    let pin_targets: Vec<arap::PinTarget> = targets.iter().map(|&p| arap::PinTarget::at(p)).collect();
    let normal = deform(&mesh, &handles, &targets);
    let mut d = deformer(&mesh, DeformMode::Rigid, &handles);
    let mut out = Vec::new();
    let progress = d.solve_pins_partly_into(&pin_targets, 0, &mut out).unwrap();
    assert_eq!(progress, arap::RigidProgress { iterations: 0, complete: false });
    assert!(max_distance(&out, &normal) <= 1e-12 * mesh.diagonal());

    let changes: [&dyn Fn(&mut Deformer); 3] =
        [&|d| d.set_handles(&handles).unwrap(), &|d| d.set_stiffness(&vec![0.5; mesh.vertex_count()]).unwrap(), &|d| {
            d.set_mode(DeformMode::Rigid)
        }];
    for change in changes {
        d.solve_pins_partly_into(&pin_targets, 1, &mut out).unwrap();
        assert!(!d.rigid_progress().complete);
        change(&mut d);
        let before = out.clone();
        assert!(d.refine_into(3, &mut out).unwrap().complete);
        assert_eq!(out, before);
    }

    // Normal mode: the partial solve is the whole one.
    let mut n = deformer(&mesh, DeformMode::Normal, &handles);
    let progress = n.solve_pins_partly_into(&pin_targets, 0, &mut out).unwrap();
    assert!(progress.complete);
    assert_eq!(out, normal);
}
