//! Tests of nested dissection: valid permutations on odd inputs, separators
//! that separate, and less fill than minimum degree on meshes.

use super::*;
use crate::error::CholeskyError;
use crate::factor::CholeskyFactor;
use crate::ordering::Ordering;
use crate::symbolic::SymbolicCholesky;
use crate::test_util::{
    SplitMix, TestMesh, arap_like_complex, arap_like_matrices, grid_laplacian, mesh_2x2_blocks, symmetric,
};

fn is_permutation(perm: &[usize], n: usize) -> bool {
    let mut seen = vec![false; n];
    perm.len() == n && perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true))
}

fn grid_coords(nx: usize, ny: usize) -> Vec<[f64; 2]> {
    (0..nx * ny).map(|i| [(i % nx) as f64, (i / nx) as f64]).collect()
}

#[test]
fn nested_dissection_is_a_permutation_and_close_to_amd_on_a_grid() {
    let k = 200;
    let a = grid_laplacian(k, k, 1e-2);
    let perm = nested_dissection(&a, &grid_coords(k, k), 1);
    assert!(is_permutation(&perm, k * k));
    let nd = SymbolicCholesky::with_permutation(&a, &perm).expect("valid").nnz_l();
    let amd = SymbolicCholesky::new(&a, Ordering::Amd).expect("square").nnz_l();
    eprintln!("{k}x{k} grid: nnz(L) AMD = {amd}, ND = {nd}");
    // On a regular grid AMD is hard to beat; ND stays close.
    assert!(nd < amd * 6 / 5, "ND {nd} vs AMD {amd}");
    // And the factor through it solves.
    let f = CholeskyFactor::new(SymbolicCholesky::with_permutation(&a, &perm).expect("valid"), &a).expect("SPD");
    let b = vec![1.0; k * k];
    let x = f.solve(&b, 1);
    let res = crate::test_util::relative_residual(&a, &x, &b);
    assert!(res < 1e-13, "{res:e}");
}

#[test]
fn block_orderings_keep_the_blocks_together() {
    let (nx, ny) = (40, 30);
    let a = mesh_2x2_blocks(nx, ny, 1e-3);
    let n = a.ncols();
    for perm in [nested_dissection(&a, &grid_coords(nx, ny), 2), Ordering::BlockAmd { block: 2 }.permutation(&a)] {
        assert!(is_permutation(&perm, n));
        for pair in perm.chunks(2) {
            assert_eq!(pair[0] % 2, 0);
            assert_eq!(pair[1], pair[0] + 1);
        }
    }
    let amd = SymbolicCholesky::new(&a, Ordering::Amd).expect("square").nnz_l();
    let bamd = SymbolicCholesky::new(&a, Ordering::BlockAmd { block: 2 }).expect("square").nnz_l();
    let nd =
        SymbolicCholesky::with_permutation(&a, &nested_dissection(&a, &grid_coords(nx, ny), 2)).expect("valid").nnz_l();
    eprintln!("{nx}x{ny} mesh, 2x2 blocks: nnz(L) AMD = {amd}, block AMD = {bamd}, ND = {nd}");
    assert!(bamd <= amd * 11 / 10 && nd <= amd * 11 / 10);
}

#[test]
fn nested_dissection_beats_amd_on_the_step_1_pattern_of_a_disk() {
    let mesh = TestMesh::disk(1.0, 30);
    let (a1, _) = arap_like_matrices(&mesh, 1e-3, 3);
    let perm = nested_dissection(&a1, &mesh.coords, 2);
    let s = SymbolicCholesky::with_permutation(&a1, &perm).expect("valid");
    let amd = SymbolicCholesky::new(&a1, Ordering::BlockAmd { block: 2 }).expect("square").nnz_l();
    assert!(s.nnz_l() < amd, "ND {} vs block AMD {amd}", s.nnz_l());
    let f = CholeskyFactor::new(s, &a1).expect("SPD");
    let b: Vec<f64> = (0..a1.ncols()).map(|i| (i % 7) as f64 - 3.0).collect();
    let x = f.solve(&b, 1);
    let res = crate::test_util::relative_residual(&a1, &x, &b);
    assert!(res < 1e-12, "{res:e}");
}

#[test]
fn odd_sizes_degenerate_coordinates_and_small_graphs() {
    // Dimension not a multiple of the block, all coordinates equal, an
    // empty and a one-node graph: always a valid permutation.
    let mut rng = SplitMix(5);
    for n in [0usize, 1, 2, 7, 300, 1001] {
        let mut t: Vec<_> = (0..n).map(|i| (i, i, 4.0)).collect();
        for j in 0..n {
            for _ in 0..3 {
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                let i = (rng.unit() * n as f64) as usize;
                if i > j {
                    t.push((i, j, -0.5));
                }
            }
        }
        let a = symmetric(n, &t, false);
        for block in [1, 2, 3] {
            let nb = n.div_ceil(block);
            let same = vec![[1.0, 1.0]; nb];
            let random: Vec<[f64; 2]> = (0..nb).map(|_| [rng.unit(), f64::NAN]).collect();
            for coords in [same, random] {
                let perm = nested_dissection(&a, &coords, block);
                assert!(is_permutation(&perm, n), "n = {n}, block = {block}");
            }
            assert!(is_permutation(&Ordering::BlockAmd { block }.permutation(&a), n));
        }
    }
}

/// Several components, two of them with holes (annuli), in one mesh.
fn islands() -> TestMesh {
    TestMesh::union(&[
        (TestMesh::annulus(0.3, 1.0, 6, 48), [0.0, 0.0]),
        (TestMesh::disk(0.8, 12), [2.5, 0.3]),
        (TestMesh::bar(3.0, 0.5, 40, 6), [-0.5, 1.6]),
        (TestMesh::annulus(0.5, 0.7, 3, 30), [2.5, 0.3]),
    ])
}

#[test]
fn median_cuts_separate_the_halves_with_a_minimum_cover() {
    let meshes = [TestMesh::disk(1.0, 20), islands()];
    for mesh in &meshes {
        let (_, a2) = arap_like_matrices(mesh, 1e-3, 1);
        let adj = block_adjacency(a2.pattern(), 1);
        let coords = &mesh.coords;
        let mut nd = Dissection::new(&adj, coords);
        // The whole mesh, and a part of it with a straight border.
        let all: Vec<usize> = (0..adj.len()).collect();
        let half: Vec<usize> = all.iter().copied().filter(|&v| coords[v][0] < 0.6).collect();
        for part in [all, half] {
            let m = part.len();
            for degrees in [0.0, 30.0, 45.0, 90.0, 137.0, 150.0] {
                let (sin, cos) = f64::to_radians(degrees).sin_cos();
                let dir = [cos, sin];
                for mid in [m / 3, m / 2] {
                    let reach = nd.mark_inside(&part);
                    let (mut keys, mut near) = (Vec::new(), Vec::new());
                    let (separator, cut) = nd.median_cut(&part, dir, mid, reach, &mut keys, &mut near);
                    // The same cut with every vertex of the part examined.
                    let full = nd.separator(&part, cut);
                    let mut in_separator = vec![false; adj.len()];
                    for &v in &separator {
                        in_separator[v] = true;
                    }
                    let left = part.iter().filter(|&&v| !in_separator[v] && nd.before(v, cut)).count();
                    for &v in &part {
                        nd.side[v] = OUT;
                    }
                    assert_eq!(separator.len(), full.len(), "{degrees}°, mid {mid} of {m}");
                    assert_eq!(left + separator.iter().filter(|&&v| nd.before(v, cut)).count(), mid);
                    let mut member = vec![false; adj.len()];
                    for &v in &part {
                        member[v] = true;
                    }
                    for &v in &part {
                        for &u in &adj[v] {
                            if member[u] && !in_separator[u] && !in_separator[v] {
                                assert_eq!(
                                    nd.before(u, cut),
                                    nd.before(v, cut),
                                    "{degrees}°, mid {mid}: edge {u}-{v} crosses the separator"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn nested_dissection_orders_meshes_with_holes_and_components() {
    let mesh = islands();
    let (a1, a2) = arap_like_matrices(&mesh, 1e-3, 2);
    for (a, block) in [(&a2, 1), (&a1, 2)] {
        let perm = nested_dissection(a, &mesh.coords, block);
        assert!(is_permutation(&perm, a.ncols()), "block {block}");
        let s = SymbolicCholesky::with_permutation(a, &perm).expect("valid");
        let amd = SymbolicCholesky::new(a, Ordering::Amd).expect("square").nnz_l();
        assert!(s.nnz_l() < amd * 11 / 10, "block {block}: ND {} vs AMD {amd}", s.nnz_l());
        let f = CholeskyFactor::new(s, a).expect("SPD");
        let b: Vec<f64> = (0..a.ncols()).map(|i| (i % 5) as f64 - 2.0).collect();
        let x = f.solve(&b, 1);
        let res = crate::test_util::relative_residual(a, &x, &b);
        assert!(res < 1e-12, "{res:e}");
    }
}

#[test]
fn nested_dissection_beats_amd_on_the_arap_patterns_of_a_10k_disk() {
    let mesh = TestMesh::disk(1.0, 57);
    let (_, step2) = arap_like_matrices(&mesh, 1e-3, 1);
    let step1 = arap_like_complex(&mesh, 1e-3, 1);
    for (name, nd, amd) in [
        (
            "step 2",
            SymbolicCholesky::with_permutation(&step2, &nested_dissection(&step2, &mesh.coords, 1)),
            SymbolicCholesky::new(&step2, Ordering::Amd),
        ),
        (
            "step 1 (complex)",
            SymbolicCholesky::with_permutation(&step1, &nested_dissection(&step1, &mesh.coords, 1)),
            SymbolicCholesky::new(&step1, Ordering::Amd),
        ),
    ] {
        let (nd, amd) = (nd.expect("valid").nnz_l(), amd.expect("square").nnz_l());
        assert!(nd < amd, "{name}: ND {nd} vs AMD {amd}");
    }
}

#[test]
fn invalid_permutations_are_rejected() {
    let a = grid_laplacian(3, 3, 1.0);
    for perm in [vec![0, 1, 2], vec![0, 1, 2, 3, 4, 5, 6, 7, 7], vec![0, 1, 2, 3, 4, 5, 6, 7, 9]] {
        let err = SymbolicCholesky::with_permutation(&a, &perm).expect_err("invalid");
        assert_eq!(err, CholeskyError::InvalidPermutation { len: perm.len(), n: 9 });
    }
    let s = SymbolicCholesky::with_permutation(&a, &(0..9).rev().collect::<Vec<_>>()).expect("valid");
    assert_eq!(s.n(), 9);
}
