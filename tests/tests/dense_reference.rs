//! The deformer against an independent dense least-squares solution of the
//! two energies of `docs/method.md`, built here from the formulas (own edge
//! enumeration, `G_k` from absolute rest coordinates, dense normal equations),
//! sharing nothing with the solver's assembly.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use std::collections::BTreeMap;

use arap::{DVec2, Handle, Mesh, shapes};
use common::*;
use nalgebra::{DMatrix, DVector};

const W: f64 = 1000.0;

/// `[i, j, opposite...]` for every undirected edge, from the triangles.
fn neighbourhoods(mesh: &Mesh) -> Vec<Vec<usize>> {
    let mut map: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for t in mesh.triangles() {
        let t = t.map(|v| v as usize);
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            map.entry((a.min(b), a.max(b))).or_default().push(c);
        }
    }
    map.into_iter().map(|((i, j), opposite)| [vec![i, j], opposite].concat()).collect()
}

/// Handle weights as (vertex, β) pairs.
fn weights(mesh: &Mesh, handle: &Handle) -> Vec<(usize, f64)> {
    match *handle {
        Handle::Vertex(v) => vec![(v as usize, 1.0)],
        Handle::Point { triangle, bary } => {
            let t = mesh.triangles()[triangle as usize];
            (0..3).map(|c| (t[c] as usize, bary[c])).collect()
        }
    }
}

/// `P_k`: the first two rows of `(GᵀG)⁻¹Gᵀ`, as a 2 x 2n matrix over all unknowns.
fn fit_rows(rest: &[DVec2], hood: &[usize], n: usize) -> DMatrix<f64> {
    let m = hood.len();
    let mut g = DMatrix::zeros(2 * m, 4);
    for (r, &v) in hood.iter().enumerate() {
        let p = rest[v];
        g.set_row(2 * r, &nalgebra::RowVector4::new(p.x, p.y, 1.0, 0.0));
        g.set_row(2 * r + 1, &nalgebra::RowVector4::new(p.y, -p.x, 0.0, 1.0));
    }
    let gt = g.transpose();
    let pinv = (&gt * &g).try_inverse().unwrap() * gt;
    let mut p = DMatrix::zeros(2, 2 * n);
    for (r, &v) in hood.iter().enumerate() {
        for row in 0..2 {
            p[(row, 2 * v)] = pinv[(row, 2 * r)];
            p[(row, 2 * v + 1)] = pinv[(row, 2 * r + 1)];
        }
    }
    p
}

/// Both steps, densely. Returns (step 1, step 2) positions.
fn dense_solve(mesh: &Mesh, handles: &[Handle], targets: &[DVec2]) -> (Vec<DVec2>, Vec<DVec2>) {
    dense_solve_turning(mesh, handles, targets, &[], &[])
}

/// The ring of a vertex: the vertices of the triangles around it.
fn ring(mesh: &Mesh, v: usize) -> Vec<usize> {
    let mut out: Vec<usize> =
        mesh.triangles().iter().filter(|t| t.contains(&(v as u32))).flatten().map(|&u| u as usize).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// As `dense_solve` with turning pins `(ring, λ)` on vertex `ring.centre`
/// (disjoint rings): in step 1 the residual `w (Σ conj(d_n) z_n / √D - √D λ)`
/// over the ring's rest points `d_n` about their mean, in step 2 the edges
/// inside a ring turned by `λ`, and the spokes from the centre held with
/// weight `w` on `λ e`. A non-empty `stiffness` (per vertex) weighs edge
/// `(i, j)`'s terms in both steps by `1 + K (s_i + s_j) / 2`.
fn dense_solve_turning(
    mesh: &Mesh,
    handles: &[Handle],
    targets: &[DVec2],
    rings: &[(usize, Vec<usize>, DVec2)],
    stiffness: &[f64],
) -> (Vec<DVec2>, Vec<DVec2>) {
    let rest = mesh.positions();
    let n = rest.len();
    let hoods = neighbourhoods(mesh);
    let omega = |i: usize, j: usize| {
        if stiffness.is_empty() { 1.0 } else { 1.0 + arap::STARCH_STIFFNESS * 0.5 * (stiffness[i] + stiffness[j]) }
    };

    // Step 1 over interleaved unknowns (x0, y0, x1, y1, ...).
    let mut a1 = DMatrix::zeros(2 * n, 2 * n);
    let mut b1 = DVector::zeros(2 * n);
    let mut fits = Vec::new();
    for hood in &hoods {
        let (i, j) = (hood[0], hood[1]);
        let e = rest[j] - rest[i];
        let p = fit_rows(rest, hood, n);
        let e_mat = DMatrix::from_row_slice(2, 2, &[e.x, e.y, e.y, -e.x]);
        let mut d = DMatrix::zeros(2, 2 * n);
        d[(0, 2 * j)] = 1.0;
        d[(0, 2 * i)] = -1.0;
        d[(1, 2 * j + 1)] = 1.0;
        d[(1, 2 * i + 1)] = -1.0;
        let h = d - &e_mat * &p;
        a1 += omega(i, j) * (h.transpose() * h);
        fits.push(p);
    }
    for (handle, target) in handles.iter().zip(targets) {
        for axis in 0..2 {
            let mut row = DVector::zeros(2 * n);
            for (v, beta) in weights(mesh, handle) {
                row[2 * v + axis] += beta;
            }
            a1 += W * W * &row * row.transpose();
            b1 += W * W * target[axis] * row;
        }
    }
    for (_, ring, lambda) in rings {
        let mean = ring.iter().map(|&v| rest[v]).sum::<DVec2>() / ring.len() as f64;
        let root = ring.iter().map(|&v| (rest[v] - mean).length_squared()).sum::<f64>().sqrt();
        // Real part: Σ (d_x x + d_y y) / √D; imaginary part: Σ (d_x y - d_y x) / √D.
        let (mut re, mut im) = (DVector::zeros(2 * n), DVector::zeros(2 * n));
        for &v in ring {
            let d = (rest[v] - mean) / root;
            re[2 * v] = d.x;
            re[2 * v + 1] = d.y;
            im[2 * v] = -d.y;
            im[2 * v + 1] = d.x;
        }
        for (row, goal) in [(re, lambda.x * root), (im, lambda.y * root)] {
            a1 += W * W * &row * row.transpose();
            b1 += W * W * goal * row;
        }
    }
    let v1 = a1.lu().solve(&b1).unwrap();
    let step1: Vec<DVec2> = (0..n).map(|v| DVec2::new(v1[2 * v], v1[2 * v + 1])).collect();

    // Step 2, x and y separately with the same matrix.
    let mut a2 = DMatrix::zeros(n, n);
    let mut b2 = [DVector::zeros(n), DVector::zeros(n)];
    for (hood, p) in hoods.iter().zip(&fits) {
        let (i, j) = (hood[0], hood[1]);
        let cs = p * &v1;
        let norm = (cs[0] * cs[0] + cs[1] * cs[1]).sqrt();
        let (c, s) = (cs[0] / norm, cs[1] / norm);
        let e = rest[j] - rest[i];
        let mut te = [c * e.x + s * e.y, -s * e.x + c * e.y];
        if let Some((_, _, l)) = rings.iter().find(|(_, r, _)| r.contains(&i) && r.contains(&j)) {
            te = [l.x * e.x - l.y * e.y, l.x * e.y + l.y * e.x];
        }
        let mut row = DVector::zeros(n);
        row[j] = 1.0;
        row[i] = -1.0;
        a2 += omega(i, j) * (&row * row.transpose());
        for axis in 0..2 {
            b2[axis] += omega(i, j) * te[axis] * &row;
        }
    }
    for (handle, target) in handles.iter().zip(targets) {
        let mut row = DVector::zeros(n);
        for (v, beta) in weights(mesh, handle) {
            row[v] += beta;
        }
        a2 += W * W * &row * row.transpose();
        for axis in 0..2 {
            b2[axis] += W * W * target[axis] * &row;
        }
    }
    for (centre, ring, l) in rings {
        for &u in ring.iter().filter(|&&u| u != *centre) {
            let e = rest[u] - rest[*centre];
            let te = [l.x * e.x - l.y * e.y, l.x * e.y + l.y * e.x];
            let mut row = DVector::zeros(n);
            row[u] = 1.0;
            row[*centre] = -1.0;
            a2 += W * W * &row * row.transpose();
            for axis in 0..2 {
                b2[axis] += W * W * te[axis] * &row;
            }
        }
    }
    let lu = a2.lu();
    let x = lu.solve(&b2[0]).unwrap();
    let y = lu.solve(&b2[1]).unwrap();
    (step1, (0..n).map(|v| DVec2::new(x[v], y[v])).collect())
}

fn check(mesh: Mesh, handles: Vec<Handle>, targets: Vec<DVec2>) {
    let (dense1, dense2) = dense_solve(&mesh, &handles, &targets);
    let mut deformer = arap::Deformer::new(mesh.clone(), arap::DeformOptions::default()).unwrap();
    deformer.set_handles(&handles).unwrap();
    let mut step1 = Vec::new();
    deformer.solve_similarity_into(&targets, &mut step1).unwrap();
    let step2 = deformer.solve(&targets).unwrap();
    let tolerance = 1e-8 * mesh.diagonal();
    let (e1, e2) = (max_distance(&step1, &dense1), max_distance(&step2, &dense2));
    assert!(e1 < tolerance && e2 < tolerance, "step 1 error {e1}, step 2 error {e2}");
    // The comparison is not vacuous: the solution is far from the rest pose.
    assert!(max_distance(&step2, mesh.positions()) > 0.1 * mesh.diagonal());
}

#[test]
fn bar_with_vertex_handles() {
    let mesh = shapes::bar(3.0, 1.0, 6, 2).unwrap();
    let p = mesh.positions();
    check(
        mesh.clone(),
        vec![Handle::Vertex(0), Handle::Vertex(6), Handle::Vertex(20)],
        vec![p[0], p[6] + DVec2::new(0.5, 1.5), p[20] + DVec2::new(-0.3, 0.2)],
    );
}

#[test]
fn annulus_with_barycentric_handles() {
    let mesh = shapes::annulus(0.5, 1.0, 2, 12).unwrap();
    let handles = vec![
        Handle::Point { triangle: 0, bary: [0.2, 0.3, 0.5] },
        Handle::Point { triangle: 13, bary: [0.6, 0.1, 0.3] },
        Handle::Vertex(30),
    ];
    let rest = handle_points(&mesh, &handles);
    let targets = vec![rest[0] + DVec2::new(0.4, 0.0), rest[1] + DVec2::new(-0.2, 0.7), rest[2]];
    check(mesh, handles, targets);
}

#[test]
fn disk_far_from_the_origin() {
    let mesh = map_mesh(&shapes::disk(1.0, 3).unwrap(), |p| p * 2.0 + DVec2::new(30.0, -20.0));
    let handles = vec![Handle::Vertex(0), Handle::Vertex(20), Handle::Vertex(25)];
    let rest = handle_points(&mesh, &handles);
    let targets = vec![rest[0], rest[1] + DVec2::new(1.0, 1.0), rest[2] + DVec2::new(0.0, -1.5)];
    check(mesh, handles, targets);
}

#[test]
fn bar_with_an_advanced_and_a_bend_pin() {
    advanced_and_bend_pins_on_a_bar(false);
}

#[test]
fn bar_with_starch_and_turning_pins() {
    advanced_and_bend_pins_on_a_bar(true);
}

#[test]
fn bar_with_starch_and_vertex_handles() {
    let mesh = shapes::bar(3.0, 1.0, 6, 2).unwrap();
    let p = mesh.positions();
    let handles = vec![Handle::Vertex(0), Handle::Vertex(6), Handle::Vertex(20)];
    let targets = vec![p[0], p[6] + DVec2::new(0.5, 1.5), p[20] + DVec2::new(-0.3, 0.2)];
    let stiffness = arap::starch_field(&mesh, &[arap::StarchPin { vertex: 10, amount: 0.9, extent: 1.2 }]).unwrap();
    assert!(stiffness.iter().filter(|&&s| s > 0.0 && s < 0.9).count() > 3, "a graded field");
    let (dense1, dense2) = dense_solve_turning(&mesh, &handles, &targets, &[], &stiffness);
    let (plain1, _) = dense_solve(&mesh, &handles, &targets);
    for low_rank in [48, 0] {
        let options = arap::DeformOptions::default().with_max_low_rank_handles(low_rank);
        let mut deformer = arap::Deformer::new(mesh.clone(), options).unwrap();
        deformer.set_handles(&handles).unwrap();
        deformer.solve(&targets).unwrap();
        // Set after the handles: the cached base solves must be renewed.
        deformer.set_stiffness(&stiffness).unwrap();
        let mut step1 = Vec::new();
        deformer.solve_similarity_into(&targets, &mut step1).unwrap();
        let step2 = deformer.solve(&targets).unwrap();
        let tolerance = 1e-8 * mesh.diagonal();
        let (e1, e2) = (max_distance(&step1, &dense1), max_distance(&step2, &dense2));
        assert!(e1 < tolerance && e2 < tolerance, "low rank {low_rank}: step 1 error {e1}, step 2 error {e2}");
    }
    // Not vacuous: starch changes the result.
    assert!(max_distance(&dense1, &plain1) > 1e-3 * mesh.diagonal());
}

fn advanced_and_bend_pins_on_a_bar(starch: bool) {
    use arap::{Pin, PinTarget};
    let mesh = shapes::bar(4.0, 1.0, 8, 2).unwrap();
    let p = mesh.positions();
    // Vertex 0 and 8 are the bottom corners, 13 is on the top row: rings apart.
    let (fixed, advanced, bend) = (0usize, 8usize, 13usize);
    let lambda = |theta: f64, scale: f64| DVec2::new(theta.cos(), theta.sin()) * scale;
    let pins = [Pin::position(Handle::Vertex(0)), Pin::advanced(Handle::Vertex(8)), Pin::bend(Handle::Vertex(13))];
    let targets = [
        PinTarget::at(p[fixed]),
        PinTarget::at(p[advanced] + DVec2::new(-0.8, 1.2)).with_rotation(0.7).with_scale(1.1),
        PinTarget::at(DVec2::ZERO).with_rotation(-0.3),
    ];
    let stiffness = if starch {
        arap::starch_field(&mesh, &[arap::StarchPin { vertex: 4, amount: 1.0, extent: 1.5 }]).unwrap()
    } else {
        Vec::new()
    };
    assert!(ring(&mesh, advanced).iter().all(|v| !ring(&mesh, bend).contains(v)), "disjoint rings");
    let rings = [(advanced, ring(&mesh, advanced), lambda(0.7, 1.1)), (bend, ring(&mesh, bend), lambda(-0.3, 1.0))];
    let (dense1, dense2) = dense_solve_turning(
        &mesh,
        &[Handle::Vertex(0), Handle::Vertex(8)],
        &[targets[0].position, targets[1].position],
        &rings,
        &stiffness,
    );
    for low_rank in [48, 0] {
        let options = arap::DeformOptions::default().with_max_low_rank_handles(low_rank);
        let mut deformer = arap::Deformer::new(mesh.clone(), options.clone()).unwrap();
        if starch {
            deformer.set_stiffness(&stiffness).unwrap();
        }
        deformer.set_pins(&pins).unwrap();
        let mut step2 = Vec::new();
        deformer.solve_pins_into(&targets, &mut step2).unwrap();
        deformer.set_mode(arap::DeformMode::Distort);
        let mut step1 = Vec::new();
        deformer.solve_pins_into(&targets, &mut step1).unwrap();
        let tolerance = 1e-8 * mesh.diagonal();
        let (e1, e2) = (max_distance(&step1, &dense1), max_distance(&step2, &dense2));
        assert!(e1 < tolerance && e2 < tolerance, "low rank {low_rank}: step 1 error {e1}, step 2 error {e2}");
    }
    assert!(max_distance(&dense2, mesh.positions()) > 0.1 * mesh.diagonal());
}
