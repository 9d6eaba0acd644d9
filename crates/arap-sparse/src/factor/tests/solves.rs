//! Solves of special matrices (empty, diagonal, dense), of mesh matrices
//! with wide supernodes, of sparse right-hand sides, and of complex ones
//! against a dense LU solve.

use super::*;

#[test]
fn small_and_special_matrices() {
    // n = 0.
    let empty = CscMatrix::<f64>::zeros(0, 0);
    for ordering in ORDERINGS {
        let factor = CholeskyFactor::factor(&empty, ordering).expect("empty is SPD");
        assert_eq!((factor.n(), factor.nnz_l()), (0, 0));
        assert!(factor.solve(&[], 3).is_empty());
    }
    // n = 1.
    let one = symmetric(1, &[(0, 0, 4.0)], true);
    let factor = CholeskyFactor::factor(&one, Ordering::Amd).expect("SPD");
    assert_eq!(factor.solve(&[8.0, -2.0], 2), vec![2.0, -0.5]);
    assert_eq!(factor.values, vec![2.0]);
    // Diagonal: no fill, exact solves.
    let n = 17;
    let t: Vec<_> = (0..n).map(|i| (i, i, f64::from(1u32 << (2 * (i % 5))))).collect();
    let d = symmetric(n, &t, true);
    for ordering in ORDERINGS {
        let factor = CholeskyFactor::factor(&d, ordering).expect("SPD");
        assert_eq!(factor.nnz_l(), n);
        let x = factor.solve(&vec![16.0; n], 1);
        for (i, v) in x.iter().enumerate() {
            assert_eq!(*v, 16.0 / f64::from(1u32 << (2 * (i % 5))));
        }
    }
}

#[test]
fn dense_matrix() {
    let n = 30;
    let mut t = Vec::new();
    for j in 0..n {
        for i in j..n {
            let v = if i == j { n as f64 } else { 1.0 / (1.0 + (i + j) as f64) };
            t.push((i, j, v));
        }
    }
    let a = symmetric(n, &t, true);
    for ordering in ORDERINGS {
        let factor = CholeskyFactor::factor(&a, ordering).expect("SPD");
        assert_eq!(factor.nnz_l(), n * (n + 1) / 2);
        let b = random_rhs::<f64>(n, 3, 7);
        let x = factor.solve(&b, 3);
        let dense = dense_from_lower(&a);
        let reference = dense.cholesky().expect("SPD").solve(&DMatrix::from_column_slice(n, 3, &b));
        for (u, v) in x.iter().zip(reference.iter()) {
            assert!((u - v).abs() < 1e-13, "{u} vs {v}");
        }
    }
}

#[test]
fn supernodal_on_mesh_matrices_with_wide_supernodes() {
    // Nested dissection and the 2x2-block mesh give supernodes of tens
    // of columns: the 4 x 4 update tiles and the panel kernels all run.
    let grid = grid_laplacian(40, 35, 1e-2);
    let coords: Vec<[f64; 2]> = (0..40 * 35).map(|i| [(i % 40) as f64, (i / 40) as f64]).collect();
    let mesh = mesh_2x2_blocks(30, 25, 1e-3);
    let mesh_coords: Vec<[f64; 2]> = (0..30 * 25).map(|i| [(i % 30) as f64, (i / 30) as f64]).collect();
    let cases = [
        (grid.clone(), crate::nested_dissection(&grid, &coords, 1)),
        (mesh.clone(), crate::nested_dissection(&mesh, &mesh_coords, 2)),
        (mesh.clone(), Ordering::BlockAmd { block: 2 }.permutation(&mesh)),
    ];
    for (a, perm) in cases {
        let n = a.ncols();
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(&a, &perm).expect("valid"));
        let widest = (0..symbolic.supernodes.len())
            .map(|s| symbolic.supernodes.start[s + 1] - symbolic.supernodes.start[s])
            .max()
            .unwrap_or(0);
        assert!(widest >= 20, "widest supernode has {widest} columns");
        let sup = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Supernodal).expect("SPD");
        let simp = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Simplicial).expect("SPD");
        for nrhs in [1, 2, 3, 4, 6] {
            let b = random_rhs::<f64>(n, nrhs, 9);
            let x = sup.solve(&b, nrhs);
            assert!(distance(&x, &simp.solve(&b, nrhs)) < 1e-11);
            for r in 0..nrhs {
                let res = relative_residual(&a, &x[r * n..(r + 1) * n], &b[r * n..(r + 1) * n]);
                assert!(res < 1e-14, "nrhs {nrhs}, rhs {r}: {res:e}");
            }
        }
    }
}

/// Solves for right-hand sides that are zero except at a few indices,
/// through the reach and in full, with both kinds and both orderings.
fn sparse_solves_match_full<T: TestScalar>(a: &CscMatrix<T>) {
    let n = a.ncols();
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        for ordering in ORDERINGS {
            let symbolic = Arc::new(SymbolicCholesky::new(a, ordering).expect("square"));
            let factor = CholeskyFactor::with_kind(symbolic, a, kind).expect("definite");
            let mut scratch = Vec::new();
            let mut rng = SplitMix(3);
            for nonzeros in [vec![0], vec![n - 1], vec![n / 2, 7, n / 3], vec![]] {
                let mut b = vec![T::default(); n];
                for &i in &nonzeros {
                    b[i] = T::random(&mut rng);
                }
                let want = factor.solve(&b, 1);
                factor.solve_sparse_in_place(&mut b, &nonzeros, &mut scratch);
                let err = distance(&b, &want);
                assert!(err <= 1e-13, "{kind:?} {ordering:?} {nonzeros:?}: {err:e}");
            }
        }
    }
}

#[test]
fn a_sparse_right_hand_side_gives_the_full_solve() {
    let (grid, mesh) = (grid_laplacian_lower(40, 30, 1e-3), mesh_2x2_blocks(25, 20, 1e-3));
    sparse_solves_match_full(&symmetric(1200, &grid, true));
    sparse_solves_match_full(&mesh);
    sparse_solves_match_full(&symmetric(1200, &rotated(&grid, 1200, 5), false));
    let mesh_lower: Vec<_> = mesh.triplet_iter().filter(|(i, j, _)| i >= j).map(|(i, j, &v)| (i, j, v)).collect();
    sparse_solves_match_full(&symmetric(mesh.ncols(), &rotated(&mesh_lower, mesh.ncols(), 6), true));
}

#[test]
fn residual_on_a_grid_laplacian_plus_diagonal() {
    let a = grid_laplacian(60, 45, 1e-2);
    let n = a.ncols();
    for ordering in [Ordering::Natural, Ordering::Amd] {
        let factor = CholeskyFactor::factor(&a, ordering).expect("SPD");
        // 1..=4 use the fixed-width kernels, 5 and 6 the generic one.
        for nrhs in 1..=6 {
            let b = random_rhs::<f64>(n, nrhs, nrhs as u64);
            let x = factor.solve(&b, nrhs);
            for r in 0..nrhs {
                let res = relative_residual(&a, &x[r * n..(r + 1) * n], &b[r * n..(r + 1) * n]);
                assert!(res < 1e-14, "{ordering:?}, nrhs {nrhs}, rhs {r}: {res:e}");
            }
        }
    }
}

#[test]
fn residual_on_a_mesh_with_2x2_blocks() {
    let a = mesh_2x2_blocks(30, 22, 1e-3);
    let n = a.ncols();
    let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
    let b = random_rhs::<f64>(n, 2, 11);
    let x = factor.solve(&b, 2);
    for r in 0..2 {
        let res = relative_residual(&a, &x[r * n..(r + 1) * n], &b[r * n..(r + 1) * n]);
        assert!(res < 1e-14, "rhs {r}: {res:e}");
    }
    // The ordering keeps the factor sparse: far below the dense count.
    let natural = SymbolicCholesky::new(&a, Ordering::Natural).expect("square");
    assert!(factor.nnz_l() * 2 < natural.nnz_l());
}

#[test]
fn scratch_is_reused() {
    let a = grid_laplacian(20, 20, 0.5);
    let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
    let mut scratch = Vec::new();
    let mut rhs = random_rhs::<f64>(400, 2, 3);
    let b = rhs.clone();
    factor.solve_in_place(&mut rhs, 2, &mut scratch);
    let (ptr, cap) = (scratch.as_ptr(), scratch.capacity());
    assert_eq!(rhs, factor.solve(&b, 2));
    for _ in 0..3 {
        rhs.copy_from_slice(&b);
        factor.solve_in_place(&mut rhs, 2, &mut scratch);
        factor.solve_in_place(&mut rhs[..400], 1, &mut scratch);
    }
    assert_eq!((scratch.as_ptr(), scratch.capacity()), (ptr, cap));
}

#[test]
fn zero_right_hand_sides() {
    let a = grid_laplacian(3, 3, 1.0);
    let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
    assert!(factor.solve(&[], 0).is_empty());
}

#[test]
fn complex_solves_match_a_dense_lu_solve() {
    let (a, dense) = complex_grid(14, 11, 3);
    let n = a.ncols();
    for ordering in ORDERINGS {
        for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
            let symbolic = SymbolicCholesky::new(&a, ordering).expect("square");
            let factor = CholeskyFactor::with_kind(symbolic, &a, kind).expect("definite");
            let b = random_rhs::<Complex<f64>>(n, 2, 7);
            let want = dense.clone().lu().solve(&DMatrix::from_column_slice(n, 2, &b)).expect("invertible");
            let (mut x, mut scratch) = (b.clone(), Vec::new());
            factor.solve_in_place(&mut x, 2, &mut scratch);
            assert!(distance(&x, want.as_slice()) <= 1e-12, "{ordering:?} {kind:?}");
        }
    }
}

#[test]
fn complex_wide_supernodes_solve_to_a_small_residual() {
    // Big enough for panels wider than the 4 x 4 tiles.
    let (a, _) = complex_grid(60, 50, 5);
    let n = a.ncols();
    let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("definite");
    assert_eq!(factor.kind(), FactorKind::Supernodal);
    let b = random_rhs::<Complex<f64>>(n, 3, 11);
    let x = factor.solve(&b, 3);
    for r in 0..3 {
        let res = relative_residual(&a, &x[r * n..(r + 1) * n], &b[r * n..(r + 1) * n]);
        assert!(res < 1e-14, "rhs {r}: {res:e}");
    }
}
