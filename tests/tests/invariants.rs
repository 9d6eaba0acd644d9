//! The invariants of the method (`docs/method.md`), on several meshes.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use arap::{DVec2, DeformOptions, Deformer, Handle, Mesh, shapes};
use common::*;

/// Targets that bend the mesh: the first handle stays, the others move.
fn bending_targets(mesh: &Mesh, handles: &[Handle]) -> Vec<DVec2> {
    let d = mesh.diagonal();
    handle_points(mesh, handles)
        .iter()
        .enumerate()
        .map(|(i, &p)| if i == 0 { p } else { p + DVec2::new(0.1 * d, 0.25 * d * i as f64) })
        .collect()
}

#[test]
fn handles_at_rest_give_the_rest_mesh() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let out = deform(&mesh, &handles, &handle_points(&mesh, &handles));
        let error = max_distance(&out, mesh.positions());
        assert!(error <= 1e-6 * mesh.diagonal(), "{name}: {error}");
    }
}

#[test]
fn a_rigid_motion_of_all_handles_moves_the_mesh_rigidly() {
    for (name, mesh) in sample_meshes() {
        for (angle, shift) in [(0.7f64, DVec2::new(3.0, -1.0)), (-2.5, DVec2::new(-10.0, 4.0)), (3.1, DVec2::ZERO)] {
            let motion = |p: DVec2| DVec2::from_angle(angle).rotate(p) + shift;
            let handles = spread_handles(&mesh);
            let targets: Vec<DVec2> = handle_points(&mesh, &handles).into_iter().map(motion).collect();
            let out = deform(&mesh, &handles, &targets);
            let expected: Vec<DVec2> = mesh.positions().iter().map(|&p| motion(p)).collect();
            let error = max_distance(&out, &expected);
            assert!(error <= 1e-5 * mesh.diagonal(), "{name} angle {angle}: {error}");
        }
    }
}

#[test]
fn translating_mesh_and_targets_translates_the_output_even_far_away() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let targets = bending_targets(&mesh, &handles);
        let out = deform(&mesh, &handles, &targets);
        for offset in [DVec2::new(1e6, -1e6), DVec2::new(-123.456, 7.0)] {
            let moved = map_mesh(&mesh, |p| p + offset);
            let moved_targets: Vec<DVec2> = targets.iter().map(|&t| t + offset).collect();
            let moved_out = deform(&moved, &handles, &moved_targets);
            let expected: Vec<DVec2> = out.iter().map(|&p| p + offset).collect();
            let error = max_distance(&moved_out, &expected);
            assert!(error <= 1e-6 * mesh.diagonal(), "{name} offset {offset}: {error}");
        }
    }
}

#[test]
fn rotating_mesh_and_targets_rotates_the_output() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let targets = bending_targets(&mesh, &handles);
        let out = deform(&mesh, &handles, &targets);
        let rotation = DVec2::from_angle(1.1);
        let rotated = map_mesh(&mesh, |p| rotation.rotate(p));
        let rotated_targets: Vec<DVec2> = targets.iter().map(|&t| rotation.rotate(t)).collect();
        let rotated_out = deform(&rotated, &handles, &rotated_targets);
        let expected: Vec<DVec2> = out.iter().map(|&p| rotation.rotate(p)).collect();
        let error = max_distance(&rotated_out, &expected);
        assert!(error <= 1e-6 * mesh.diagonal(), "{name}: {error}");
    }
}

#[test]
fn scaling_mesh_and_targets_scales_the_output_even_tiny() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let targets = bending_targets(&mesh, &handles);
        let out = deform(&mesh, &handles, &targets);
        for scale in [1e-3, 250.0] {
            let scaled = map_mesh(&mesh, |p| p * scale);
            let scaled_targets: Vec<DVec2> = targets.iter().map(|&t| t * scale).collect();
            let scaled_out = deform(&scaled, &handles, &scaled_targets);
            let expected: Vec<DVec2> = out.iter().map(|&p| p * scale).collect();
            let error = max_distance(&scaled_out, &expected);
            assert!(error <= 1e-6 * scaled.diagonal(), "{name} scale {scale}: {error}");
        }
    }
}

#[test]
fn handles_land_on_their_targets() {
    for (name, mesh) in sample_meshes() {
        let handles = spread_handles(&mesh);
        let targets = bending_targets(&mesh, &handles);
        let out = deform(&mesh, &handles, &targets);
        for (h, t) in handles.iter().zip(&targets) {
            let landed = h.position(&mesh, &out).unwrap();
            assert!(landed.distance(*t) <= 1e-4 * mesh.diagonal(), "{name}: {landed} vs {t}");
        }
        // And the mesh really deformed.
        assert!(max_distance(&out, mesh.positions()) > 0.05 * mesh.diagonal(), "{name}");
    }
}

/// Largest relative length change of the edges with both ends farther than
/// `distance` from every handle point.
fn far_edge_stretch(mesh: &Mesh, out: &[DVec2], handles: &[DVec2], distance: f64) -> f64 {
    let p = mesh.positions();
    let far = |q: DVec2| handles.iter().all(|h| h.distance(q) > distance);
    mesh.topology()
        .edges()
        .iter()
        .map(|e| e.ends().map(|v| v as usize))
        .filter(|[i, j]| far(p[*i]) && far(p[*j]))
        .map(|[i, j]| (out[i].distance(out[j]) / p[i].distance(p[j]) - 1.0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn scale_adjustment_removes_the_inflation_of_step_one() {
    // A 10 x 1 bar with two handles on its middle line, 3 apart; pulling them
    // 20% further apart makes step 1 scale the whole bar up, while step 2
    // keeps the parts beyond the handles at their rest size.
    let mesh = shapes::bar(10.0, 1.0, 40, 4).unwrap();
    let columns = 41u32;
    let handles = [Handle::Vertex(2 * columns + 14), Handle::Vertex(2 * columns + 26)];
    let rest = handle_points(&mesh, &handles);
    let centre = (rest[0] + rest[1]) * 0.5;
    let targets: Vec<DVec2> = rest.iter().map(|p| centre + (*p - centre) * 1.2).collect();
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    deformer.set_handles(&handles).unwrap();
    let mut step1 = Vec::new();
    deformer.solve_similarity_into(&targets, &mut step1).unwrap();
    let step2 = deformer.solve(&targets).unwrap();

    let similarity_stretch = far_edge_stretch(&mesh, &step1, &rest, 1.5);
    let adjusted_stretch = far_edge_stretch(&mesh, &step2, &rest, 1.5);
    assert!(similarity_stretch > 0.15, "step 1 stretch {similarity_stretch}");
    assert!(adjusted_stretch < 0.03, "step 2 stretch {adjusted_stretch}");
    // The handles still land where they were put.
    for (h, t) in handles.iter().zip(&targets) {
        assert!(h.position(&mesh, &step2).unwrap().distance(*t) < 1e-4);
    }
}

#[test]
fn components_with_zero_one_and_two_handles() {
    // Three separate bars side by side.
    let bar = shapes::bar(2.0, 1.0, 4, 2).unwrap();
    let n = bar.vertex_count() as u32;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for k in 0..3u32 {
        positions.extend(bar.positions().iter().map(|p| *p + DVec2::new(3.0 * f64::from(k), 0.0)));
        triangles.extend(bar.triangles().iter().map(|t| t.map(|v| v + k * n)));
    }
    let mesh = Mesh::new(positions, triangles).unwrap();
    assert_eq!(mesh.topology().component_count(), 3);
    // Component 0: none. Component 1: one point handle. Component 2: two.
    let handles = [
        Handle::Point { triangle: bar.triangle_count() as u32 + 3, bary: [0.2, 0.3, 0.5] },
        Handle::Vertex(2 * n),
        Handle::Vertex(2 * n + 4),
    ];
    let rest = handle_points(&mesh, &handles);
    let shift = DVec2::new(0.5, 2.0);
    let targets = [rest[0] + shift, rest[1], rest[2] + DVec2::new(0.0, 1.0)];
    let out = deform(&mesh, &handles, &targets);
    let p = mesh.positions();
    for v in 0..n as usize {
        assert_eq!(out[v], p[v], "rest component moved");
        assert!(out[v + n as usize].distance(p[v + n as usize] + shift) < 1e-12, "translated component");
    }
    let landed = handles[2].position(&mesh, &out).unwrap();
    assert!(landed.distance(targets[2]) < 1e-4);
}

#[test]
fn coincident_handles_merge_and_the_last_wins() {
    let mesh = shapes::bar(4.0, 1.0, 8, 2).unwrap();
    let corner = mesh.positions()[8];
    // Vertex 8 three times (also as a barycentric point), and vertex 0.
    let tri = mesh.triangles().iter().position(|t| t.contains(&8)).unwrap();
    let slot = mesh.triangles()[tri].iter().position(|&v| v == 8).unwrap();
    let mut bary = [0.0; 3];
    bary[slot] = 1.0;
    let handles =
        [Handle::Vertex(8), Handle::Vertex(0), Handle::Point { triangle: tri as u32, bary }, Handle::Vertex(8)];
    let winner = corner + DVec2::new(1.0, 1.0);
    let targets = [corner + DVec2::new(-5.0, 0.0), mesh.positions()[0], corner + DVec2::new(9.0, 9.0), winner];
    let out = deform(&mesh, &handles, &targets);
    let reference = deform(&mesh, &[Handle::Vertex(0), Handle::Vertex(8)], &[mesh.positions()[0], winner]);
    assert!(max_distance(&out, &reference) < 1e-9);

    // Two handles on one vertex only: a single point, so a rigid translation.
    let out = deform(&mesh, &[Handle::Vertex(8), Handle::Vertex(8)], &[corner, corner + DVec2::X]);
    let expected: Vec<DVec2> = mesh.positions().iter().map(|p| *p + DVec2::X).collect();
    assert!(max_distance(&out, &expected) < 1e-12);
}

#[test]
fn no_handles_and_bad_targets() {
    let mesh = shapes::bar(4.0, 1.0, 8, 2).unwrap();
    let mut deformer = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
    assert_eq!(deformer.solve(&[]).unwrap(), mesh.positions());
    deformer.set_handles(&[Handle::Vertex(0), Handle::Vertex(8)]).unwrap();
    assert!(matches!(deformer.solve(&[DVec2::ZERO]), Err(arap::Error::TargetCount { expected: 2, got: 1 })));
    assert!(matches!(
        deformer.solve(&[DVec2::ZERO, DVec2::new(f64::NAN, 0.0)]),
        Err(arap::Error::NonFiniteTarget { handle: 1 })
    ));
    // A bad handle set is refused and the previous one stays in force.
    assert!(matches!(
        deformer.set_handles(&[Handle::Vertex(99)]),
        Err(arap::Error::HandleVertexOutOfRange { handle: Some(0), vertex: 99, .. })
    ));
    assert!(matches!(
        deformer.set_handles(&[Handle::Point { triangle: 0, bary: [0.5, 0.6, 0.1] }]),
        Err(arap::Error::BadBarycentric { handle: Some(0), .. })
    ));
    assert!(matches!(
        deformer.set_handles(&[Handle::Point { triangle: 1000, bary: [1.0, 0.0, 0.0] }]),
        Err(arap::Error::HandleTriangleOutOfRange { handle: Some(0), triangle: 1000, .. })
    ));
    assert_eq!(deformer.handles().len(), 2);
    assert!(deformer.solve(&[DVec2::ZERO, DVec2::new(4.0, 0.0)]).is_ok());
}

#[test]
fn barycentric_handles_match_vertex_handles_at_corners_and_interpolate() {
    let mesh = shapes::disk(1.0, 5).unwrap();
    let handles = spread_handles(&mesh);
    let targets = bending_targets(&mesh, &handles);
    let as_points: Vec<Handle> = handles
        .iter()
        .map(|h| {
            let Handle::Vertex(v) = *h else { unreachable!() };
            let t = mesh.triangles().iter().position(|t| t.contains(&v)).unwrap();
            let mut bary = [0.0; 3];
            bary[mesh.triangles()[t].iter().position(|&c| c == v).unwrap()] = 1.0;
            Handle::Point { triangle: t as u32, bary }
        })
        .collect();
    let a = deform(&mesh, &handles, &targets);
    let b = deform(&mesh, &as_points, &targets);
    assert!(max_distance(&a, &b) < 1e-9);
}

#[test]
fn parts_touching_at_one_vertex_deform_separately_without_a_singular_solve() {
    // Two bars meeting corner to corner at vertex 0 of the first (a bow-tie).
    let (mesh, second) = bow_tie(4, 2);
    let n = (mesh.vertex_count() as u32).div_ceil(2); // one bar's vertices
    assert_eq!(mesh.topology().component_count(), 1);

    // Handles on the shared vertex and on the far end of each bar.
    let far_a = 2 * 5 + 4; // top-right corner of bar A (row 2, column 4)
    let handles = [Handle::Vertex(0), Handle::Vertex(far_a), Handle::Vertex(second(far_a))];
    let rest = handle_points(&mesh, &handles);
    let targets = [rest[0], rest[1] + DVec2::new(-0.5, 1.0), rest[2]];
    let out = deform(&mesh, &handles, &targets);
    assert!(out.iter().all(|p| p.is_finite()));
    for (h, t) in handles.iter().zip(&targets) {
        assert!(h.position(&mesh, &out).unwrap().distance(*t) < 1e-4);
    }
    // Bar B, pinned at rest at both ends, stays at rest; bar A bends.
    for v in 1..n {
        assert!(out[second(v) as usize].distance(mesh.positions()[second(v) as usize]) < 1e-6);
    }
    assert!(out[far_a as usize].distance(mesh.positions()[far_a as usize]) > 0.5);
}
