//! Pin changes by low-rank updates of the per-mesh factorisations must give
//! what a fresh factorisation of the handle set's own matrices gives.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::{DVec2, DeformOptions, Deformer, Handle, Mesh, shapes};
use common::*;

fn direct() -> DeformOptions {
    DeformOptions::default().with_max_low_rank_handles(0)
}

/// Two meshes side by side, so that components with 0, 1 and 2+ handles occur.
fn two_pieces() -> Mesh {
    let a = shapes::disk(1.0, 6).unwrap();
    let b = shapes::annulus(0.4, 1.0, 3, 24).unwrap();
    let mut positions: Vec<DVec2> = a.positions().to_vec();
    positions.extend(b.positions().iter().map(|p| *p + DVec2::new(3.0, 0.0)));
    let offset = a.vertex_count() as u32;
    let mut triangles = a.triangles().to_vec();
    triangles.extend(b.triangles().iter().map(|t| t.map(|v| v + offset)));
    Mesh::new(positions, triangles).unwrap()
}

#[test]
fn a_sequence_of_pin_edits_matches_fresh_factorisations() {
    let mesh = two_pieces();
    let offset = shapes::disk(1.0, 6).unwrap().vertex_count() as u32;
    let mut incremental = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    let sets: Vec<Vec<Handle>> = vec![
        vec![Handle::Vertex(3)],
        vec![Handle::Vertex(3), Handle::Vertex(100)],
        vec![Handle::Vertex(3), Handle::Vertex(100), Handle::Vertex(offset + 5)],
        vec![
            Handle::Vertex(3),
            Handle::Vertex(100),
            Handle::Vertex(offset + 5),
            Handle::Point { triangle: 300, bary: [0.1, 0.6, 0.3] },
        ],
        vec![Handle::Vertex(100), Handle::Vertex(offset + 5), Handle::Point { triangle: 300, bary: [0.1, 0.6, 0.3] }],
        vec![Handle::Vertex(offset + 5), Handle::Vertex(offset + 40), Handle::Vertex(7), Handle::Vertex(90)],
        vec![],
    ];
    let mut compared = 0;
    for handles in sets {
        incremental.set_handles(&handles).unwrap();
        assert!(incremental.uses_low_rank_updates() || handles.len() < 2);
        let mut fresh = Deformer::new(mesh.clone(), direct()).unwrap();
        fresh.set_handles(&handles).unwrap();
        let rest = handle_points(&mesh, &handles);
        for frame in 0..3 {
            let targets: Vec<DVec2> = rest
                .iter()
                .enumerate()
                .map(|(i, p)| *p + DVec2::new(0.3 * (i + frame) as f64, -0.2 * (frame * i) as f64))
                .collect();
            let a = incremental.solve(&targets).unwrap();
            let b = fresh.solve(&targets).unwrap();
            let error = max_distance(&a, &b);
            assert!(error < 1e-9 * mesh.diagonal(), "{} handles, frame {frame}: {error}", handles.len());
            compared += 1;
        }
    }
    assert_eq!(compared, 21);
}

#[test]
fn many_handles_switch_to_direct_factorisation_with_the_same_result() {
    let mesh = shapes::bar(4.0, 1.0, 24, 6).unwrap();
    let handles: Vec<Handle> = (0..60).map(|k| Handle::Vertex(k * 2)).collect();
    let rest = handle_points(&mesh, &handles);
    let targets: Vec<DVec2> = rest.iter().map(|p| *p + DVec2::new(0.0, 0.2 * (p.x * 2.0).sin())).collect();
    let mut small_limit = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    small_limit.set_handles(&handles).unwrap();
    assert!(!small_limit.uses_low_rank_updates());
    let mut large_limit = Deformer::new(mesh.clone(), DeformOptions::default().with_max_low_rank_handles(100)).unwrap();
    large_limit.set_handles(&handles).unwrap();
    assert!(large_limit.uses_low_rank_updates());
    let error = max_distance(&small_limit.solve(&targets).unwrap(), &large_limit.solve(&targets).unwrap());
    assert!(error < 1e-9 * mesh.diagonal(), "{error}");
}

#[test]
fn far_from_the_origin_the_low_rank_path_stays_exact() {
    let mesh = map_mesh(&shapes::figure(20).unwrap(), |p| p * 1e-3 + DVec2::new(1e6, -1e6));
    let handles = spread_handles(&mesh);
    let d = mesh.diagonal();
    let targets: Vec<DVec2> = handle_points(&mesh, &handles)
        .iter()
        .enumerate()
        .map(|(i, p)| *p + DVec2::new(0.2 * d * i as f64, 0.1 * d))
        .collect();
    let mut a = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    a.set_handles(&handles).unwrap();
    let mut b = Deformer::new(mesh.clone(), direct()).unwrap();
    b.set_handles(&handles).unwrap();
    let error = max_distance(&a.solve(&targets).unwrap(), &b.solve(&targets).unwrap());
    assert!(error < 1e-7 * d, "{error} vs diagonal {d}");
}

#[test]
fn a_10k_vertex_mesh_stays_on_the_low_rank_path_and_matches_direct() {
    // Handle rows of the capacitance matrix are of the order of w² B⁻¹, anchor
    // rows of 1: a pivot test that mixes the two would send big meshes (and stiff
    // handles) to the slow path.
    let mesh = shapes::disk(1.0, 57).unwrap();
    assert!(mesh.vertex_count() > 9_900);
    let handles = spread_handles(&mesh);
    let targets: Vec<DVec2> =
        handle_points(&mesh, &handles).iter().enumerate().map(|(i, p)| *p + DVec2::new(0.3 * i as f64, -0.2)).collect();
    let stiff = DeformOptions::default().with_handle_weight(1e5);
    let mut low = Deformer::new(mesh.clone(), stiff.clone()).unwrap();
    low.set_handles(&handles).unwrap();
    assert!(low.uses_low_rank_updates());
    let mut fresh = Deformer::new(mesh.clone(), stiff.with_max_low_rank_handles(0)).unwrap();
    fresh.set_handles(&handles).unwrap();
    let error = max_distance(&low.solve(&targets).unwrap(), &fresh.solve(&targets).unwrap());
    assert!(error < 1e-8 * mesh.diagonal(), "{error}");
}

#[test]
fn the_similarity_matrix_commutes_with_multiplication_by_i() {
    // Low-rank step 1 derives B⁻¹ u_y as J B⁻¹ u_x; that needs every 2x2
    // vertex block of the step-1 matrix to be a complex number [[a, -b], [b, a]].
    for mesh in [shapes::figure(8).unwrap(), two_pieces(), shapes::annulus(1.0, 2.0, 4, 24).unwrap()] {
        let deformer = Deformer::new(mesh, DeformOptions::default()).unwrap();
        let (a1, _) = deformer.debug_matrices();
        let n = a1.nrows() / 2;
        let mut blocks = std::collections::HashMap::<(usize, usize), [f64; 4]>::new();
        let mut largest = 0.0f64;
        for (row, col, &value) in a1.triplet_iter() {
            let mut put = |r: usize, c: usize| blocks.entry((r / 2, c / 2)).or_default()[2 * (r % 2) + c % 2] = value;
            put(row, col);
            put(col, row);
            largest = largest.max(value.abs());
        }
        assert!(blocks.len() > n, "blocks off the diagonal");
        for (&(i, j), &[a, b, c, d]) in &blocks {
            let tolerance = 1e-12 * largest;
            assert!((a - d).abs() <= tolerance && (b + c).abs() <= tolerance, "block ({i}, {j}): {a} {b} {c} {d}");
        }
    }
}
