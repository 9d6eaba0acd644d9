//! Tests of the factor and its solves on both scalar types, against dense
//! references (nalgebra's Cholesky and LU) and against each other: the
//! property tests here, the errors in `errors.rs`, solves of special and
//! mesh matrices in `solves.rs`.

use std::sync::Arc;

use nalgebra::{Complex, DMatrix};
use nalgebra_sparse::CscMatrix;
use proptest::prelude::*;

use super::{CholeskyFactor, FactorKind};
use crate::error::CholeskyError;
use crate::ordering::Ordering;
use crate::symbolic::SymbolicCholesky;
use crate::test_util::{
    SplitMix, TestScalar, dense_from_lower, from_triplets, grid_laplacian, grid_laplacian_lower, mesh_2x2_blocks,
    phases, random_rhs, relative_residual, rotated, spd_lower, symmetric,
};

mod errors;
mod solves;

const ORDERINGS: [Ordering; 2] = [Ordering::Natural, Ordering::Amd];

/// 2-norm condition number of a symmetric (Hermitian) positive definite matrix.
fn condition<T: TestScalar>(a: &DMatrix<T>) -> f64 {
    let eig = a.clone().symmetric_eigen().eigenvalues;
    let max = eig.iter().fold(f64::MIN, |m, &v| m.max(v));
    let min = eig.iter().fold(f64::MAX, |m, &v| m.min(v));
    max / min
}

/// Compare a sparse solve with nalgebra's dense Cholesky, with a
/// forward-error tolerance proportional to the condition number.
fn check_solution<T: TestScalar>(
    a: &CscMatrix<T>,
    factor: &CholeskyFactor<T>,
    nrhs: usize,
    seed: u64,
) -> Result<(), TestCaseError> {
    let n = a.ncols();
    let dense = dense_from_lower(a);
    let b = random_rhs::<T>(n, nrhs, seed);
    let x = factor.solve(&b, nrhs);
    let reference = dense
        .clone()
        .cholesky()
        .expect("test matrix is positive definite")
        .solve(&DMatrix::from_column_slice(n, nrhs, &b));
    let tol = 1e-13 * condition(&dense).max(1.0) * (n as f64).max(10.0);
    for r in 0..nrhs {
        let xr = &x[r * n..(r + 1) * n];
        let refr = reference.column(r);
        let scale = refr.iter().fold(0.0f64, |m, v| m.max(v.modulus_f64())).max(1e-300);
        let err = xr.iter().zip(refr.iter()).fold(0.0f64, |m, (&u, &v)| m.max((u - v).modulus_f64()));
        prop_assert!(
            err <= tol * scale,
            "n = {}, rhs {}: error {:e} > {:e} (cond {:e})",
            n,
            r,
            err / scale,
            tol,
            condition(&dense)
        );
    }
    Ok(())
}

/// `A + E` with `E` a diagonally dominant perturbation of the values
/// (same pattern), hence still positive definite.
fn perturbed<T: TestScalar>(lower: &[(usize, usize, T)], n: usize, seed: u64) -> Vec<(usize, usize, T)> {
    let mut rng = SplitMix(seed);
    let mut extra = vec![0.0; n];
    let mut t: Vec<_> = lower
        .iter()
        .map(|&(i, j, v)| {
            if i == j {
                (i, j, v)
            } else {
                let e = crate::Scalar::scale(v, 0.3 * (2.0 * rng.unit() - 1.0));
                extra[i] += e.modulus_f64();
                extra[j] += e.modulus_f64();
                (i, j, v + e)
            }
        })
        .collect();
    for (i, j, v) in &mut t {
        if i == j {
            *v += T::from_re(extra[*i] + rng.unit());
        }
    }
    t
}

/// A Hermitian, diagonally dominant (so definite) matrix on a grid graph
/// with random complex couplings: its lower triangle, and the dense whole.
fn complex_grid(nx: usize, ny: usize, seed: u64) -> (CscMatrix<Complex<f64>>, DMatrix<Complex<f64>>) {
    let n = nx * ny;
    let mut rng = SplitMix(seed);
    let mut dense = DMatrix::<Complex<f64>>::zeros(n, n);
    for y in 0..ny {
        for x in 0..nx {
            let i = y * nx + x;
            for (dx, dy) in [(1, 0), (0, 1), (1, 1)] {
                let (x2, y2) = (x + dx, y + dy);
                if x2 < nx && y2 < ny {
                    let j = y2 * nx + x2;
                    let v = Complex::<f64>::random(&mut rng);
                    dense[(j, i)] = v;
                    dense[(i, j)] = v.conj();
                }
            }
        }
    }
    let mut lower = Vec::new();
    for j in 0..n {
        let off: f64 = (0..n).map(|i| dense[(i, j)].norm()).sum();
        dense[(j, j)] = Complex::new(off + 0.1, 0.0);
        lower.extend((j..n).filter(|&i| dense[(i, j)] != Complex::default()).map(|i| (i, j, dense[(i, j)])));
    }
    (symmetric(n, &lower, false), dense)
}

/// The factor of every ordering matches the dense solution.
fn solves_match_dense<T: TestScalar>(
    n: usize,
    lower: &[(usize, usize, T)],
    full: bool,
    seed: u64,
) -> Result<(), TestCaseError> {
    let a = symmetric(n, lower, full);
    for ordering in ORDERINGS {
        let factor = CholeskyFactor::factor(&a, ordering).expect("positive definite");
        for nrhs in 1..=3 {
            check_solution(&a, &factor, nrhs, seed ^ nrhs as u64)?;
        }
    }
    Ok(())
}

/// A refactorisation with new values equals a fresh factor, bit for bit.
fn refactor_is_fresh<T: TestScalar>(
    n: usize,
    lower: &[(usize, usize, T)],
    full: bool,
    seed: u64,
) -> Result<(), TestCaseError> {
    let a = symmetric(n, lower, full);
    let a2 = symmetric(n, &perturbed(lower, n, seed), full);
    for ordering in ORDERINGS {
        let mut factor = CholeskyFactor::factor(&a, ordering).expect("positive definite");
        factor.refactor(&a2).expect("still positive definite");
        let fresh = CholeskyFactor::factor(&a2, ordering).expect("positive definite");
        prop_assert_eq!(&factor.values, &fresh.values);
        let b = random_rhs::<T>(n, 2, seed);
        prop_assert_eq!(factor.solve(&b, 2), fresh.solve(&b, 2));
        check_solution(&a2, &factor, 2, seed)?;
    }
    Ok(())
}

/// A refactorisation with a sub-pattern of the analysed one: some
/// off-diagonal entries dropped (compensating on the diagonal keeps the
/// matrix definite).
fn refactor_with_fewer_entries<T: TestScalar>(
    n: usize,
    lower: &[(usize, usize, T)],
    seed: u64,
) -> Result<(), TestCaseError> {
    let mut rng = SplitMix(seed);
    let mut add = vec![0.0; n];
    let mut kept = Vec::new();
    for &(i, j, v) in lower {
        if i != j && rng.unit() < 0.5 {
            add[i] += v.modulus_f64();
            add[j] += v.modulus_f64();
        } else {
            kept.push((i, j, v));
        }
    }
    for (i, j, v) in &mut kept {
        if i == j {
            *v += T::from_re(add[*i]);
        }
    }
    let a = symmetric(n, lower, true);
    let sub = symmetric(n, &kept, false);
    for ordering in ORDERINGS {
        for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
            let symbolic = Arc::new(SymbolicCholesky::new(&a, ordering).expect("square"));
            let mut factor = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, kind).expect("positive definite");
            factor.refactor(&sub).expect("definite sub-pattern");
            check_solution(&sub, &factor, 1, seed)?;
            let direct = CholeskyFactor::with_kind(symbolic, &sub, kind).expect("definite sub-pattern");
            prop_assert_eq!(&factor.values, &direct.values);
        }
    }
    Ok(())
}

/// One property test for real and one for complex scalars, over the same
/// generic check `(n, lower, full, seed) -> Result<(), TestCaseError>`.
macro_rules! real_and_complex {
    ($real:ident, $complex:ident, $check:ident, $n_real:expr, $n_complex:expr) => {
        proptest! {
            #[test]
            fn $real((n, lower) in spd_lower::<f64>($n_real), full in any::<bool>(), seed in any::<u64>()) {
                $check(n, &lower, full, seed)?;
            }

            #[test]
            fn $complex(
                (n, lower) in spd_lower::<Complex<f64>>($n_complex),
                full in any::<bool>(),
                seed in any::<u64>(),
            ) {
                $check(n, &lower, full, seed)?;
            }
        }
    };
}

real_and_complex!(solves_match_dense_cholesky, complex_solves_match_dense_cholesky, solves_match_dense, 60, 50);
real_and_complex!(refactor_equals_a_fresh_factor, complex_refactor_equals_a_fresh_factor, refactor_is_fresh, 60, 50);
real_and_complex!(
    supernodal_matches_dense_and_simplicial,
    complex_supernodal_matches_dense_and_simplicial,
    supernodal_matches,
    70,
    50
);

proptest! {
    #[test]
    fn refactor_with_a_sub_pattern(
        (n, lower) in spd_lower::<f64>(40),
        seed in any::<u64>(),
    ) {
        refactor_with_fewer_entries(n, &lower, seed)?;
    }

    #[test]
    fn complex_refactor_with_a_sub_pattern(
        (n, lower) in spd_lower::<Complex<f64>>(40),
        seed in any::<u64>(),
    ) {
        refactor_with_fewer_entries(n, &lower, seed)?;
    }
}

#[test]
fn lower_triangle_and_full_matrix_give_identical_factors() {
    let full = grid_laplacian(9, 8, 0.1);
    let lower = full.lower_triangle();
    for ordering in ORDERINGS {
        let f = CholeskyFactor::factor(&full, ordering).expect("SPD");
        let mut g = CholeskyFactor::factor(&lower, ordering).expect("SPD");
        assert_eq!(f.values, g.values);
        // Refactoring the lower-triangle analysis with the full matrix
        // (a different stored pattern, same lower triangle) also works.
        g.refactor(&full).expect("same lower pattern");
        assert_eq!(f.values, g.values);
    }
}

/// Relative max-norm distance of two solution vectors.
fn distance<T: TestScalar>(x: &[T], y: &[T]) -> f64 {
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.modulus_f64())).max(1e-300);
    x.iter().zip(y).fold(0.0f64, |m, (&u, &v)| m.max((u - v).modulus_f64())) / scale
}

/// The supernodal factor solves as the dense reference and the simplicial
/// factor do, and refactors to a fresh factor's bits.
fn supernodal_matches<T: TestScalar>(
    n: usize,
    lower: &[(usize, usize, T)],
    full: bool,
    seed: u64,
) -> Result<(), TestCaseError> {
    let a = symmetric(n, lower, full);
    let a2 = symmetric(n, &perturbed(lower, n, seed), full);
    for ordering in ORDERINGS {
        let symbolic = Arc::new(SymbolicCholesky::new(&a, ordering).expect("square"));
        let mut sup = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Supernodal).expect("definite");
        let simp = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Simplicial).expect("definite");
        prop_assert_eq!(sup.kind(), FactorKind::Supernodal);
        prop_assert_eq!(simp.kind(), FactorKind::Simplicial);
        for nrhs in [1, 2, 5] {
            check_solution(&a, &sup, nrhs, seed ^ nrhs as u64)?;
            let b = random_rhs::<T>(n, nrhs, seed);
            let d = distance(&sup.solve(&b, nrhs), &simp.solve(&b, nrhs));
            let tol = 1e-13 * condition(&dense_from_lower(&a)).max(1.0) * (n as f64).max(10.0);
            prop_assert!(d <= tol, "supernodal vs simplicial: {:e} > {:e}", d, tol);
        }
        // Refactor with new values equals a fresh supernodal factor.
        sup.refactor(&a2).expect("still definite");
        let fresh = CholeskyFactor::with_kind(symbolic, &a2, FactorKind::Supernodal).expect("definite");
        prop_assert_eq!(&sup.values, &fresh.values);
        check_solution(&a2, &sup, 2, seed)?;
    }
    Ok(())
}

#[test]
fn factors_share_one_analysis() {
    let a = grid_laplacian(5, 5, 1.0);
    let symbolic = Arc::new(SymbolicCholesky::new(&a, Ordering::Amd).expect("square"));
    let f = CholeskyFactor::new(Arc::clone(&symbolic), &a).expect("SPD");
    let g = CholeskyFactor::new(Arc::clone(&symbolic), &a).expect("SPD");
    assert!(Arc::ptr_eq(f.symbolic(), g.symbolic()));
    assert_eq!(Arc::strong_count(&symbolic), 3);
    assert_eq!(f.n(), 25);
    assert!(format!("{f:?}").contains("nnz_l"));
}

/// Several right-hand sides at once give each one's solution bit for bit
/// (same operations in the same order), with both kinds.
fn together_equals_alone<T: TestScalar>(
    n: usize,
    lower: &[(usize, usize, T)],
    nrhs: usize,
    seed: u64,
) -> Result<(), TestCaseError> {
    let a = symmetric(n, lower, true);
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        let symbolic = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
        let factor = CholeskyFactor::with_kind(symbolic, &a, kind).expect("definite");
        let b = random_rhs::<T>(n, nrhs, seed);
        let together = factor.solve(&b, nrhs);
        for r in 0..nrhs {
            let alone = factor.solve(&b[r * n..(r + 1) * n], 1);
            prop_assert_eq!(&together[r * n..(r + 1) * n], alone.as_slice());
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn many_right_hand_sides_equal_one_at_a_time(
        (n, lower) in spd_lower::<f64>(40),
        nrhs in 1usize..8,
        seed in any::<u64>(),
    ) {
        together_equals_alone(n, &lower, nrhs, seed)?;
    }

    #[test]
    fn many_complex_right_hand_sides_equal_one_at_a_time(
        (n, lower) in spd_lower::<Complex<f64>>(40),
        nrhs in 1usize..7,
        seed in any::<u64>(),
    ) {
        together_equals_alone(n, &lower, nrhs, seed)?;
    }
}

#[test]
fn one_analysis_serves_a_real_and_a_complex_factor() {
    // The pattern is all the analysis reads, so the grid Laplacian A and its
    // rotation A' = D A Dᴴ (D diagonal unitary) share one. Then L' = D L Dᴴ:
    // entries of the same moduli, and A' z = D b is solved by z = D x.
    let (n, lower) = (30 * 20, grid_laplacian_lower(30, 20, 0.1));
    let real = symmetric(n, &lower, true);
    let complex = symmetric(n, &rotated(&lower, n, 9), true);
    let d = phases(n, 9);
    let symbolic = Arc::new(SymbolicCholesky::new(&real, Ordering::Amd).expect("square"));
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        let f = CholeskyFactor::with_kind(Arc::clone(&symbolic), &real, kind).expect("SPD");
        let g = CholeskyFactor::with_kind(Arc::clone(&symbolic), &complex, kind).expect("HPD");
        assert_eq!(f.values.len(), g.values.len());
        for (u, v) in f.values.iter().zip(&g.values) {
            assert!((u.abs() - v.norm()).abs() <= 1e-13 * u.abs().max(1.0), "{kind:?}: |{u}| vs |{v}|");
        }
        let b = random_rhs::<f64>(n, 1, 4);
        let x = f.solve(&b, 1);
        let db: Vec<Complex<f64>> = b.iter().zip(&d).map(|(&v, &p)| p * v).collect();
        let dx: Vec<Complex<f64>> = x.iter().zip(&d).map(|(&v, &p)| p * v).collect();
        assert!(distance(&g.solve(&db, 1), &dx) <= 1e-12, "{kind:?}");
    }
}

/// A factor read back from its values solves bit for bit as the original,
/// with an analysis made again from the matrix and the saved permutation
/// (what a saved deformer does); wrong counts and non-finite values are
/// refused.
#[test]
fn a_factor_from_its_values_solves_as_the_original() {
    let (n, lower) = (30 * 20, grid_laplacian_lower(30, 20, 0.1));
    let real = symmetric(n, &lower, true);
    let complex = symmetric(n, &rotated(&lower, n, 9), true);
    for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
        let f = CholeskyFactor::with_kind(SymbolicCholesky::new(&real, Ordering::Amd).expect("square"), &real, kind)
            .expect("SPD");
        let again = SymbolicCholesky::with_permutation(&real, f.symbolic().permutation()).expect("a permutation");
        // Re-analysing a post-ordered permutation keeps it.
        assert_eq!(again.permutation(), f.symbolic().permutation());
        let g = CholeskyFactor::from_values(again, kind, f.values().to_vec()).expect("its own values");
        assert_eq!(g.kind(), f.kind());
        let b = random_rhs::<f64>(n, 2, 5);
        assert_eq!(g.solve(&b, 2), f.solve(&b, 2), "{kind:?}");

        let h =
            CholeskyFactor::with_kind(SymbolicCholesky::new(&complex, Ordering::Amd).expect("square"), &complex, kind)
                .expect("HPD");
        let copy =
            CholeskyFactor::from_values(Arc::clone(h.symbolic()), kind, h.values().to_vec()).expect("its own values");
        let c = random_rhs::<Complex<f64>>(n, 1, 6);
        assert_eq!(copy.solve(&c, 1), h.solve(&c, 1), "{kind:?}");

        let values = f.values();
        let short = CholeskyFactor::from_values(Arc::clone(f.symbolic()), kind, values[1..].to_vec()).unwrap_err();
        assert_eq!(short, CholeskyError::ValueCount { expected: values.len(), found: values.len() - 1 });
        let mut bad = values.to_vec();
        bad[7] = f64::NAN;
        let nan = CholeskyFactor::from_values(Arc::clone(f.symbolic()), kind, bad).unwrap_err();
        assert_eq!(nan, CholeskyError::NonFiniteValue { index: 7 });
    }
}
