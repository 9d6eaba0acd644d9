//! Starch: a stiffness field makes its region keep its shape while the rest
//! bends, changes nothing when it is zero, and keeps the method's invariants.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::{DVec2, DeformMode, DeformOptions, Deformer, Handle, Mesh, StarchPin, shapes, starch_field};
use common::*;

/// A 10 x 1 bar, 40 x 4 cells, with its left end held and its right end
/// raised and turned: it bends along its whole length.
fn bent_bar() -> (Mesh, Vec<Handle>, Vec<DVec2>) {
    let mesh = shapes::bar(10.0, 1.0, 40, 4).unwrap();
    let stride = 41u32;
    let corners = [0, 4 * stride, 40, 4 * stride + 40];
    let handles: Vec<Handle> = corners.iter().map(|&v| Handle::Vertex(v)).collect();
    let p = mesh.positions();
    let turn = |q: DVec2| DVec2::from_angle(1.2).rotate(q - DVec2::new(10.0, 0.0)) + DVec2::new(7.0, 5.0);
    let targets = vec![p[corners[0] as usize], p[corners[1] as usize], turn(p[40]), turn(p[4 * 41 + 40])];
    (mesh, handles, targets)
}

/// The middle of the bar: vertices with `4 <= x <= 6`.
fn middle(mesh: &Mesh) -> Vec<bool> {
    mesh.positions().iter().map(|p| (4.0..=6.0).contains(&p.x)).collect()
}

/// RMS over the edges inside `region` of `|d - R e| / |e|`, with `R` the
/// rotation that best fits all of them (closed form: `R = Σ conj(e) d`
/// normalised): how far the region is from a rigid motion of its rest shape.
fn edge_strain(mesh: &Mesh, out: &[DVec2], region: &[bool]) -> f64 {
    let rest = mesh.positions();
    let mut edges = Vec::new();
    for t in mesh.triangles() {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if region[i] && region[j] && i < j {
                edges.push((i, j));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let mut fit = DVec2::ZERO;
    for &(i, j) in &edges {
        let (e, d) = (rest[j] - rest[i], out[j] - out[i]);
        fit += DVec2::new(e.x * d.x + e.y * d.y, e.x * d.y - e.y * d.x);
    }
    let r = fit.normalize();
    let sum: f64 = edges
        .iter()
        .map(|&(i, j)| {
            let (e, d) = (rest[j] - rest[i], out[j] - out[i]);
            ((d - r.rotate(e)).length() / e.length()).powi(2)
        })
        .sum();
    (sum / edges.len() as f64).sqrt()
}

fn solve(
    mesh: &Mesh,
    stiffness: Option<&[f64]>,
    mode: DeformMode,
    handles: &[Handle],
    targets: &[DVec2],
) -> Vec<DVec2> {
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default().with_mode(mode)).unwrap();
    if let Some(s) = stiffness {
        deformer.set_stiffness(s).unwrap();
    }
    deformer.set_handles(handles).unwrap();
    deformer.solve(targets).unwrap()
}

#[test]
fn starch_in_the_middle_of_a_bent_bar_more_than_halves_its_strain() {
    let (mesh, handles, targets) = bent_bar();
    let centre = 20 + 2 * 41; // (5, 0.5)
    let field = starch_field(&mesh, &[StarchPin { vertex: centre, amount: 1.0, extent: 2.0 }]).unwrap();
    let region = middle(&mesh);
    // Not `distort`: it lets regions scale, which this rigid-fit strain counts.
    for mode in [DeformMode::Normal, DeformMode::Rigid] {
        let plain = edge_strain(&mesh, &solve(&mesh, None, mode, &handles, &targets), &region);
        let starched = edge_strain(&mesh, &solve(&mesh, Some(&field), mode, &handles, &targets), &region);
        assert!(plain > 1e-3, "{mode:?}: the bar bends in the middle ({plain})");
        assert!(starched < 0.5 * plain, "{mode:?}: strain {starched} with starch, {plain} without");
    }
}

#[test]
fn zero_starch_gives_the_plain_result_exactly() {
    let (mesh, handles, targets) = bent_bar();
    let plain = solve(&mesh, None, DeformMode::Normal, &handles, &targets);
    let zero = vec![0.0; mesh.vertex_count()];
    assert_eq!(solve(&mesh, Some(&zero), DeformMode::Normal, &handles, &targets), plain);
    // Starch set and taken away again (refactored twice, cached solves renewed).
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    deformer.set_handles(&handles).unwrap();
    let field = starch_field(&mesh, &[StarchPin { vertex: 100, amount: 0.7, extent: 3.0 }]).unwrap();
    deformer.set_stiffness(&field).unwrap();
    let starched = deformer.solve(&targets).unwrap();
    assert!(max_distance(&starched, &plain) > 1e-3);
    deformer.set_stiffness(&zero).unwrap();
    assert_eq!(deformer.solve(&targets).unwrap(), plain);
}

#[test]
fn low_rank_and_direct_agree_with_starch_set_before_or_after_the_pins() {
    let (mesh, handles, targets) = bent_bar();
    let field = starch_field(&mesh, &[StarchPin { vertex: 60, amount: 1.0, extent: 2.5 }]).unwrap();
    let mut results = Vec::new();
    for low_rank in [48, 0] {
        for before in [true, false] {
            let options = DeformOptions::default().with_max_low_rank_handles(low_rank);
            let mut deformer = Deformer::new(mesh.clone(), options).unwrap();
            if before {
                deformer.set_stiffness(&field).unwrap();
            }
            deformer.set_handles(&handles).unwrap();
            if !before {
                deformer.solve(&targets).unwrap();
                deformer.set_stiffness(&field).unwrap();
            }
            results.push(deformer.solve(&targets).unwrap());
        }
    }
    for r in &results[1..] {
        assert!(max_distance(r, &results[0]) < 1e-9, "{}", max_distance(r, &results[0]));
    }
}

#[test]
fn invariants_hold_with_starch() {
    for (name, mesh) in sample_meshes() {
        let pins: Vec<StarchPin> = [0, mesh.vertex_count() / 2]
            .iter()
            .map(|&v| StarchPin { vertex: v as u32, amount: 0.8, extent: 0.3 * mesh.diagonal() })
            .collect();
        let field = starch_field(&mesh, &pins).unwrap();
        let handles = spread_handles(&mesh);
        let rest = handle_points(&mesh, &handles);
        for mode in [DeformMode::Normal, DeformMode::Rigid] {
            let at_rest = solve(&mesh, Some(&field), mode, &handles, &rest);
            assert!(max_distance(&at_rest, mesh.positions()) <= 1e-6 * mesh.diagonal(), "{name}: rest");
            let motion = |p: DVec2| DVec2::from_angle(0.9).rotate(p) + DVec2::new(4.0, -2.0);
            let moved: Vec<DVec2> = rest.iter().map(|&p| motion(p)).collect();
            let out = solve(&mesh, Some(&field), mode, &handles, &moved);
            let expected: Vec<DVec2> = mesh.positions().iter().map(|&p| motion(p)).collect();
            let error = max_distance(&out, &expected);
            assert!(error <= 1e-5 * mesh.diagonal(), "{name} {mode:?}: rigid motion {error}");
            // Translation: mesh and targets moved together move the result.
            let bend: Vec<DVec2> = rest
                .iter()
                .enumerate()
                .map(|(i, &p)| if i == 0 { p } else { p + DVec2::new(0.1, 0.2) * mesh.diagonal() })
                .collect();
            let shift = DVec2::new(-321.0, 55.5);
            let base = solve(&mesh, Some(&field), mode, &handles, &bend);
            let shifted_mesh = map_mesh(&mesh, |p| p + shift);
            let shifted_targets: Vec<DVec2> = bend.iter().map(|&p| p + shift).collect();
            let shifted = solve(&shifted_mesh, Some(&field), mode, &handles, &shifted_targets);
            let back: Vec<DVec2> = shifted.iter().map(|&p| p - shift).collect();
            let error = max_distance(&back, &base);
            assert!(error <= 1e-7 * mesh.diagonal(), "{name} {mode:?}: translation {error}");
        }
    }
}

#[test]
fn bad_fields_are_refused_and_change_nothing() {
    let (mesh, handles, targets) = bent_bar();
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    deformer.set_handles(&handles).unwrap();
    let before = deformer.solve(&targets).unwrap();
    let n = mesh.vertex_count();
    let mut nan = vec![0.0; n];
    nan[7] = f64::NAN;
    let mut high = vec![0.0; n];
    high[3] = 1.5;
    let mut low = vec![0.0; n];
    low[2] = -0.1;
    for (field, text) in [(vec![0.0; n - 1], "values"), (nan, "vertex 7"), (high, "vertex 3"), (low, "vertex 2")] {
        let error = deformer.set_stiffness(&field).unwrap_err().to_string();
        assert!(error.contains(text), "{error}");
    }
    assert_eq!(deformer.solve(&targets).unwrap(), before);
    assert!(deformer.stiffness().iter().all(|&s| s == 0.0));
}

#[test]
fn a_deformer_built_with_its_starch_is_the_one_starched_afterwards_bit_for_bit() {
    let mut meshes = sample_meshes();
    meshes.push(("bow-tie", bow_tie(8, 4).0));
    for (name, mesh) in meshes {
        // The field reaches the bow-tie's shared vertex 0 and its copies.
        let pins = [StarchPin { vertex: 0, amount: 0.9, extent: 0.4 * mesh.diagonal() }];
        let field = starch_field(&mesh, &pins).unwrap();
        assert!(field.iter().any(|&s| s > 0.0), "{name}: a field");
        for options in [
            DeformOptions::default(),
            DeformOptions::default().with_threads(arap::Threads::Count(std::num::NonZeroUsize::MIN)),
        ] {
            let mut afterwards = Deformer::new(mesh.clone(), options.clone()).unwrap();
            afterwards.set_stiffness(&field).unwrap();
            let mut at_once = Deformer::new_with_stiffness(mesh.clone(), options, &field, &mut |_| true).unwrap();
            assert_eq!(at_once.stiffness(), field.as_slice(), "{name}");
            // The snapshots hold the factors' values: equal bytes, equal solver.
            assert!(at_once.to_bytes() == afterwards.to_bytes(), "{name}: the snapshots differ");
            let handles = spread_handles(&mesh);
            let rest = handle_points(&mesh, &handles);
            let targets: Vec<DVec2> = rest
                .iter()
                .enumerate()
                .map(|(i, &p)| p + DVec2::new(0.07 * i as f64, -0.05) * mesh.diagonal())
                .collect();
            afterwards.set_handles(&handles).unwrap();
            at_once.set_handles(&handles).unwrap();
            assert_eq!(at_once.solve(&targets).unwrap(), afterwards.solve(&targets).unwrap(), "{name}");
        }
    }
}

#[test]
fn a_build_with_a_bad_field_is_refused_before_factoring() {
    let (mesh, _, _) = bent_bar();
    let n = mesh.vertex_count();
    let mut high = vec![0.0; n];
    high[5] = 2.0;
    for (field, text) in [(vec![0.5; n + 1], "values"), (high, "vertex 5")] {
        let mut called = false;
        let error = Deformer::new_with_stiffness(mesh.clone(), DeformOptions::default(), &field, &mut |_| {
            called = true;
            true
        })
        .unwrap_err()
        .to_string();
        assert!(error.contains(text), "{error}");
        assert!(!called, "refused before any stage");
    }
}
