//! Test matrices and dense reference computations shared by the unit
//! tests, for both scalar types.

use nalgebra::{Complex, ComplexField, DMatrix};
use nalgebra_sparse::{CooMatrix, CscMatrix};
use proptest::prelude::*;

pub(crate) use crate::bench_support::{
    SplitMix, TestMesh, arap_like_complex, arap_like_matrices, grid_laplacian, grid_laplacian_lower, mesh_2x2_blocks,
};
use crate::scalar::Scalar;

/// A scalar the tests run on: what the factor takes, and what nalgebra's
/// dense reference decompositions take.
pub(crate) trait TestScalar: Scalar + ComplexField<RealField = f64> {
    /// Uniform in `[-1, 1)` (in both parts for complex numbers).
    fn random(rng: &mut SplitMix) -> Self;
    /// The modulus as a plain `f64`.
    fn modulus_f64(self) -> f64;
}

impl TestScalar for f64 {
    fn random(rng: &mut SplitMix) -> Self {
        2.0 * rng.unit() - 1.0
    }
    fn modulus_f64(self) -> f64 {
        self.abs()
    }
}

impl TestScalar for Complex<f64> {
    fn random(rng: &mut SplitMix) -> Self {
        Complex::new(2.0 * rng.unit() - 1.0, 2.0 * rng.unit() - 1.0)
    }
    fn modulus_f64(self) -> f64 {
        self.norm()
    }
}

/// Build a CSC matrix from triplets (duplicates are summed by the COO
/// conversion).
pub(crate) fn from_triplets<T: TestScalar>(n: usize, triplets: &[(usize, usize, T)]) -> CscMatrix<T> {
    let mut coo = CooMatrix::new(n, n);
    for &(i, j, v) in triplets {
        coo.push(i, j, v);
    }
    CscMatrix::from(&coo)
}

/// Symmetric (Hermitian) matrix from its lower-triangle triplets
/// (`i >= j`), stored either in full (the upper entries conjugated) or as
/// the lower triangle only.
pub(crate) fn symmetric<T: TestScalar>(n: usize, lower: &[(usize, usize, T)], full: bool) -> CscMatrix<T> {
    let mut t = Vec::with_capacity(2 * lower.len());
    for &(i, j, v) in lower {
        assert!(i >= j);
        t.push((i, j, v));
        if full && i != j {
            t.push((j, i, Scalar::conj(v)));
        }
    }
    from_triplets(n, &t)
}

/// The dense symmetric (Hermitian) matrix whose lower triangle is stored in `a`.
pub(crate) fn dense_from_lower<T: TestScalar>(a: &CscMatrix<T>) -> DMatrix<T> {
    let n = a.ncols();
    let mut d = DMatrix::zeros(n, n);
    for (i, j, &v) in a.triplet_iter() {
        if i >= j {
            d[(i, j)] += v;
            if i != j {
                d[(j, i)] += Scalar::conj(v);
            }
        }
    }
    d
}

/// Random right-hand sides, `n x nrhs` column-major.
pub(crate) fn random_rhs<T: TestScalar>(n: usize, nrhs: usize, seed: u64) -> Vec<T> {
    let mut rng = SplitMix(seed);
    (0..n * nrhs).map(|_| T::random(&mut rng)).collect()
}

/// `n` random unit complex numbers `e^{iφ_k}`.
pub(crate) fn phases(n: usize, seed: u64) -> Vec<Complex<f64>> {
    let mut rng = SplitMix(seed);
    (0..n).map(|_| Complex::from_polar(1.0, std::f64::consts::TAU * rng.unit())).collect()
}

/// The real lower triangle rotated, `D A Dᴴ` with `D = diag(phases(n, seed))`:
/// a Hermitian matrix with the same eigenvalues and pattern but genuinely
/// complex off-diagonal entries.
pub(crate) fn rotated(lower: &[(usize, usize, f64)], n: usize, seed: u64) -> Vec<(usize, usize, Complex<f64>)> {
    let d = phases(n, seed);
    lower.iter().map(|&(i, j, v)| (i, j, if i == j { Complex::new(v, 0.0) } else { d[i] * d[j].conj() * v })).collect()
}

/// `|| A x - b ||_inf / (||A||_inf ||x||_inf + ||b||_inf)` using the lower
/// triangle of `a` as the symmetric (Hermitian) matrix.
pub(crate) fn relative_residual<T: TestScalar>(a: &CscMatrix<T>, x: &[T], b: &[T]) -> f64 {
    let n = a.ncols();
    let mut r: Vec<T> = b.iter().map(|&v| T::default() - v).collect();
    let mut row_abs = vec![0.0f64; n];
    for (i, j, &v) in a.triplet_iter() {
        if i >= j {
            r[i] += v * x[j];
            row_abs[i] += v.modulus_f64();
            if i != j {
                r[j] += Scalar::conj(v) * x[i];
                row_abs[j] += v.modulus_f64();
            }
        }
    }
    let inf = |v: &[T]| v.iter().fold(0.0f64, |m, e| m.max(e.modulus_f64()));
    let row_max = row_abs.iter().fold(0.0f64, |m, &e| m.max(e));
    inf(&r) / (row_max * inf(x) + inf(b))
}

/// Strategy: a random symmetric (Hermitian) positive definite matrix of
/// size `1..=max_n` as lower-triangle triplets. Half of the cases are
/// diagonally dominant, half are `Bᴴ B + δ I` with a sparse `B` (not
/// diagonally dominant, and with fill patterns of their own).
pub(crate) fn spd_lower<T: TestScalar>(max_n: usize) -> impl Strategy<Value = (usize, Vec<(usize, usize, T)>)> {
    (1..=max_n, 0.0f64..0.3, any::<bool>(), any::<u64>()).prop_map(|(n, density, dominant, seed)| {
        let mut rng = SplitMix(seed);
        let zero = T::default();
        let mut t = Vec::new();
        if dominant {
            let mut dense = DMatrix::<T>::zeros(n, n);
            for j in 0..n {
                for i in j + 1..n {
                    if rng.unit() < density {
                        let v = T::random(&mut rng);
                        dense[(i, j)] = v;
                        dense[(j, i)] = Scalar::conj(v);
                    }
                }
            }
            for j in 0..n {
                let row_sum: f64 = dense.column(j).iter().map(|v| v.modulus_f64()).sum();
                t.push((j, j, T::from_re(row_sum + 0.1 + rng.unit())));
                for i in j + 1..n {
                    if dense[(i, j)] != zero {
                        t.push((i, j, dense[(i, j)]));
                    }
                }
            }
        } else {
            let m = n + 2;
            let mut b = DMatrix::<T>::zeros(m, n);
            for r in 0..m {
                for c in 0..n {
                    if rng.unit() < density.max(0.02) {
                        b[(r, c)] = T::random(&mut rng);
                    }
                }
            }
            let mut g = b.adjoint() * b;
            for k in 0..n {
                g[(k, k)] += T::from_re(0.05 + rng.unit());
            }
            for j in 0..n {
                for i in j..n {
                    if i == j || g[(i, j)] != zero {
                        t.push((i, j, g[(i, j)]));
                    }
                }
            }
        }
        (n, t)
    })
}
