//! `DeformationReport` against independent computations: signed areas for
//! the inverted count, nalgebra's SVD for the distortion and the energy,
//! and closed forms for affine maps.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::{DVec2, DeformationReport, shapes};
use common::*;
use nalgebra::Matrix2;

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

#[test]
fn an_affine_map_has_the_closed_form_figures() {
    let mesh = shapes::disk(1.0, 4).unwrap();
    // J = [[2, 1], [0, 1]]: singular values √(3 ± √5), ratio (3 + √5) / 2, det 2.
    let out: Vec<DVec2> = mesh.positions().iter().map(|p| DVec2::new(2.0 * p.x + p.y + 5.0, p.y - 1.0)).collect();
    let report = DeformationReport::new(&mesh, &out).unwrap();
    let golden = (3.0 + 5f64.sqrt()) / 2.0;
    assert!((report.max_distortion - golden).abs() < 1e-9, "{}", report.max_distortion);
    assert_eq!(report.inverted_triangles, 0);
    assert!((report.mean_area_change - 1.0).abs() < 1e-9);
    // Energy: total area times |J - R|² with R the closest rotation (from the SVD).
    let j = Matrix2::new(2.0, 1.0, 0.0, 1.0);
    let svd = j.svd(true, true);
    let r = svd.u.unwrap() * svd.v_t.unwrap();
    assert!(r.determinant() > 0.0);
    let area: f64 = mesh
        .triangles()
        .iter()
        .map(|t| {
            let p = t.map(|v| mesh.positions()[v as usize]);
            0.5 * cross(p[1] - p[0], p[2] - p[0])
        })
        .sum();
    let want: f64 = area * (j - r).norm_squared();
    assert!((report.arap_energy - want).abs() < 1e-9 * want, "{} vs {want}", report.arap_energy);
    // A rigid motion: nothing.
    let turned: Vec<DVec2> =
        mesh.positions().iter().map(|&p| DVec2::from_angle(2.0).rotate(p) + DVec2::new(-3.0, 8.0)).collect();
    let report = DeformationReport::new(&mesh, &turned).unwrap();
    assert!((report.max_distortion - 1.0).abs() < 1e-9 && report.arap_energy < 1e-20 && report.inverted_triangles == 0);
}

#[test]
fn the_inverted_count_and_distortion_match_per_triangle_checks() {
    let mesh = shapes::bar(4.0, 1.0, 16, 4).unwrap();
    // A wave that folds some triangles over, and collapses none exactly.
    let out: Vec<DVec2> = mesh
        .positions()
        .iter()
        .map(|p| DVec2::new(p.x + 0.9 * (5.0 * p.y + 2.0 * p.x).sin(), p.y + 0.3 * p.x.cos()))
        .collect();
    let report = DeformationReport::new(&mesh, &out).unwrap();
    let mut inverted = 0;
    let mut largest = 0.0f64;
    for t in mesh.triangles() {
        let (p, q) = (t.map(|v| mesh.positions()[v as usize]), t.map(|v| out[v as usize]));
        let (before, after) = (cross(p[1] - p[0], p[2] - p[0]), cross(q[1] - q[0], q[2] - q[0]));
        if after == 0.0 || after.signum() != before.signum() {
            inverted += 1;
        }
        let e = Matrix2::new(p[1].x - p[0].x, p[2].x - p[0].x, p[1].y - p[0].y, p[2].y - p[0].y);
        let f = Matrix2::new(q[1].x - q[0].x, q[2].x - q[0].x, q[1].y - q[0].y, q[2].y - q[0].y);
        let s = (f * e.try_inverse().unwrap()).singular_values();
        largest = largest.max(s.max() / s.min());
    }
    assert!(inverted > 0 && inverted < mesh.triangle_count(), "a case with some folds: {inverted}");
    assert_eq!(report.inverted_triangles, inverted);
    assert!((report.max_distortion - largest).abs() < 1e-9 * largest, "{} vs {largest}", report.max_distortion);
}

#[test]
fn the_deformers_rigid_mode_lowers_the_reported_energy() {
    let mesh = shapes::bar(4.0, 1.0, 16, 4).unwrap();
    let handles = spread_handles(&mesh);
    let targets: Vec<DVec2> = handle_points(&mesh, &handles)
        .iter()
        .enumerate()
        .map(|(i, &p)| if i == 0 { p } else { p + DVec2::new(-0.5, 1.5 * i as f64) })
        .collect();
    let energy = |mode| {
        let options = arap::DeformOptions::default().with_mode(mode);
        let mut deformer = arap::Deformer::new(mesh.clone(), options).unwrap();
        deformer.set_handles(&handles).unwrap();
        DeformationReport::new(&mesh, &deformer.solve(&targets).unwrap()).unwrap().arap_energy
    };
    let (normal, rigid) = (energy(arap::DeformMode::Normal), energy(arap::DeformMode::Rigid));
    assert!(normal > 0.0 && rigid < normal, "rigid {rigid}, normal {normal}");
}

#[test]
fn bad_positions_are_refused() {
    let mesh = shapes::disk(1.0, 2).unwrap();
    assert!(DeformationReport::new(&mesh, &[DVec2::ZERO]).is_err());
    let mut out = mesh.positions().to_vec();
    out[1].x = f64::NAN;
    assert!(DeformationReport::new(&mesh, &out).is_err());
}
