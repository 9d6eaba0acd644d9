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
