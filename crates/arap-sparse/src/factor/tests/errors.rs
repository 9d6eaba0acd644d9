//! Errors: every failure names its kind and the original index, and the
//! factor recovers on the next successful refactorisation.

use super::*;

#[test]
fn negative_diagonal_entry_is_reported_with_its_original_index() {
    let n = 9;
    for bad in [0, 4, 8] {
        let t: Vec<_> = (0..n).map(|i| (i, i, if i == bad { -1.0 } else { 1.0 + i as f64 })).collect();
        let a = symmetric(n, &t, false);
        for ordering in ORDERINGS {
            let err = CholeskyFactor::factor(&a, ordering).expect_err("indefinite");
            assert_eq!(err, CholeskyError::NonPositivePivot { index: bad });
        }
    }
}

#[test]
fn indefinite_block_fails_at_its_later_pivot() {
    // An SPD grid block plus the indefinite 2x2 block [[1, 2], [2, 1]]
    // on unknowns 40 and 3 (interleaved with the grid). Whichever of the
    // two is eliminated second has pivot 1 - 4 < 0.
    let grid = grid_laplacian(6, 7, 0.5); // unknowns 0..42
    let mut t: Vec<_> = grid
        .triplet_iter()
        .filter(|&(i, j, _)| i >= j)
        .map(|(i, j, &v)| {
            let map = |k: usize| if k >= 3 { k + 1 } else { k };
            (map(i).max(map(j)), map(i).min(map(j)), v)
        })
        .collect();
    // Unknown 3 is free now; move 40 -> 43 so both block unknowns are
    // isolated from the grid.
    let remap = |k: usize| if k == 40 { 43 } else { k };
    t = t.into_iter().map(|(i, j, v)| (remap(i).max(remap(j)), remap(i).min(remap(j)), v)).collect();
    t.push((3, 3, 1.0));
    t.push((40, 40, 1.0));
    t.push((40, 3, 2.0));
    let a = symmetric(44, &t, true);
    for ordering in ORDERINGS {
        let symbolic = SymbolicCholesky::new(&a, ordering).expect("square");
        let later = if symbolic.inverse_permutation()[3] > symbolic.inverse_permutation()[40] { 3 } else { 40 };
        let err = CholeskyFactor::new(symbolic, &a).expect_err("indefinite");
        assert_eq!(err, CholeskyError::NonPositivePivot { index: later });
    }
}

#[test]
fn missing_diagonal_is_a_zero_pivot() {
    let a = symmetric(3, &[(0, 0, 1.0), (2, 2, 1.0), (2, 1, 0.0)], false);
    for ordering in ORDERINGS {
        let err = CholeskyFactor::factor(&a, ordering).expect_err("singular");
        assert_eq!(err, CholeskyError::NonPositivePivot { index: 1 });
    }
}

#[test]
fn not_square_and_wrong_dimension() {
    let a = CscMatrix::<f64>::zeros(2, 3);
    assert_eq!(
        CholeskyFactor::factor(&a, Ordering::Amd).expect_err("not square"),
        CholeskyError::NotSquare { rows: 2, cols: 3 }
    );
    let mut factor = CholeskyFactor::factor(&grid_laplacian(3, 3, 1.0), Ordering::Amd).expect("SPD");
    assert_eq!(factor.refactor(&a).expect_err("not square"), CholeskyError::NotSquare { rows: 2, cols: 3 });
    assert_eq!(
        factor.refactor(&grid_laplacian(3, 4, 1.0)).expect_err("12 x 12"),
        CholeskyError::DimensionMismatch { expected: 9, found: 12 }
    );
}

#[test]
fn non_finite_entries_are_rejected() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let lower = [(0, 0, 4.0), (1, 1, 4.0), (2, 2, 4.0), (2, 1, bad)];
        let a = symmetric(3, &lower, true);
        for ordering in ORDERINGS {
            let err = CholeskyFactor::factor(&a, ordering).expect_err("NaN");
            assert_eq!(err, CholeskyError::NonFinite { row: 2, col: 1 });
        }
    }
    // A NaN in the (ignored) upper triangle does not matter.
    let a = from_triplets(2, &[(0, 0, 2.0), (1, 1, 2.0), (0, 1, f64::NAN), (1, 0, 1.0)]);
    let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("upper part is ignored");
    let x = factor.solve(&[3.0, 3.0], 1);
    assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] - 1.0).abs() < 1e-14);
    // NaN on refactor, on the fast path.
    let a = grid_laplacian(4, 4, 1.0);
    let mut factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
    let mut b = a.clone();
    let pos = b.triplet_iter().position(|(i, j, _)| (i, j) == (5, 5)).expect("diagonal entry");
    b.values_mut()[pos] = f64::NAN;
    assert_eq!(factor.refactor(&b).expect_err("NaN"), CholeskyError::NonFinite { row: 5, col: 5 });
}

#[test]
fn refactor_with_an_entry_outside_the_pattern() {
    let lower = [(0, 0, 4.0), (1, 1, 4.0), (2, 2, 4.0), (3, 3, 4.0), (1, 0, 1.0)];
    let a = symmetric(4, &lower, true);
    for ordering in ORDERINGS {
        let mut factor = CholeskyFactor::factor(&a, ordering).expect("SPD");
        let mut more = lower.to_vec();
        more.push((3, 2, 1.0));
        let err = factor.refactor(&symmetric(4, &more, true)).expect_err("(3, 2) was not analysed");
        assert_eq!(err, CholeskyError::PatternMismatch { row: 3, col: 2 });
        // Only given in the upper triangle: ignored, so it is fine.
        let upper_only =
            from_triplets(4, &[(0, 0, 4.0), (1, 1, 4.0), (2, 2, 4.0), (3, 3, 4.0), (1, 0, 1.0), (2, 3, 9.0)]);
        factor.refactor(&upper_only).expect("upper entries are ignored");
        // And the factor works again after the failure.
        let x = factor.solve(&[5.0, 5.0, 4.0, 4.0], 1);
        for v in x {
            assert!((v - 1.0).abs() < 1e-14);
        }
    }
}

#[test]
#[should_panic(expected = "last factorisation failed")]
fn solving_after_a_failed_refactor_panics() {
    let a = grid_laplacian(3, 3, 1.0);
    let mut factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
    let _ = factor.refactor(&grid_laplacian(3, 3, -10.0));
    let _ = factor.solve(&[0.0; 9], 1);
}

#[test]
fn supernodal_reports_failing_pivots_in_the_original_numbering() {
    let n = 9;
    for bad in [0, 4, 8] {
        let t: Vec<_> = (0..n).map(|i| (i, i, if i == bad { -1.0 } else { 1.0 + i as f64 })).collect();
        let a = symmetric(n, &t, false);
        let symbolic = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
        let err = CholeskyFactor::with_kind(symbolic, &a, FactorKind::Supernodal).expect_err("indefinite");
        assert_eq!(err, CholeskyError::NonPositivePivot { index: bad });
    }
    // A grid made indefinite at one vertex: the supernodal and the
    // simplicial factorisation fail at the same pivot.
    let mut lower = grid_laplacian_lower(12, 11, 0.1);
    for (i, j, v) in &mut lower {
        if *i == 57 && *j == 57 {
            *v = -3.0;
        }
    }
    let a = symmetric(132, &lower, true);
    for ordering in ORDERINGS {
        let symbolic = Arc::new(SymbolicCholesky::new(&a, ordering).expect("square"));
        let e1 = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Supernodal).expect_err("indefinite");
        let e2 = CholeskyFactor::with_kind(symbolic, &a, FactorKind::Simplicial).expect_err("indefinite");
        assert_eq!(e1, e2);
    }
    // After a failure the supernodal factor recovers on refactor.
    let good = grid_laplacian(12, 11, 0.1);
    let symbolic = SymbolicCholesky::new(&good, Ordering::Amd).expect("square");
    let mut f = CholeskyFactor::with_kind(symbolic, &good, FactorKind::Supernodal).expect("SPD");
    assert!(f.refactor(&a).is_err());
    f.refactor(&good).expect("SPD again");
    let x = f.solve(&vec![1.0; 132], 1);
    assert!(relative_residual(&good, &x, &vec![1.0; 132]) < 1e-14);
}

#[test]
#[should_panic(expected = "right-hand side has length 8")]
fn wrong_rhs_length_panics() {
    let a = grid_laplacian(3, 3, 1.0);
    let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
    let _ = factor.solve(&[0.0; 8], 1);
}

#[test]
fn an_indefinite_complex_matrix_names_its_pivot() {
    let (a, _) = complex_grid(5, 4, 1);
    let mut lower: Vec<_> = a.triplet_iter().map(|(i, j, &v)| (i, j, v)).collect();
    let target = 7;
    for (i, j, v) in &mut lower {
        if (*i, *j) == (target, target) {
            *v = Complex::new(-1.0, 0.0);
        }
    }
    let bad = symmetric(a.ncols(), &lower, false);
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        let symbolic = SymbolicCholesky::new(&bad, Ordering::Natural).expect("square");
        match CholeskyFactor::with_kind(symbolic, &bad, kind) {
            Err(CholeskyError::NonPositivePivot { index }) => assert!(index <= target, "pivot {index}"),
            other => panic!("expected a pivot error, got {other:?}"),
        }
    }
    // A NaN in the imaginary part is caught too.
    let mut lower: Vec<_> = a.triplet_iter().map(|(i, j, &v)| (i, j, v)).collect();
    let (i, j, _) = *lower.iter().find(|(i, j, _)| i > j).expect("an off-diagonal entry");
    for entry in &mut lower {
        if (entry.0, entry.1) == (i, j) {
            entry.2 = Complex::new(1.0, f64::NAN);
        }
    }
    let err = CholeskyFactor::factor(&symmetric(a.ncols(), &lower, false), Ordering::Amd).expect_err("NaN");
    assert_eq!(err, CholeskyError::NonFinite { row: i, col: j });
}
