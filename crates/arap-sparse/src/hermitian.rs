//! Complex Hermitian positive definite factorisation, `P A Pᵀ = L Lᴴ`.
//!
//! A complex-linear least-squares problem in `n` complex unknowns (ARAP's
//! similarity step, see `deformer/low_rank.rs`) is usually solved as a real
//! one in `2n` unknowns whose `2 x 2` blocks are complex numbers
//! `[[a, -b], [b, a]]`. Its real Cholesky factor does not keep that
//! structure: each vertex pair of `L` costs four reals, against two for one
//! complex entry of the Hermitian factor, which also needs half the
//! floating-point work (a complex multiply-add is 4 real products, a real
//! `2 x 2` block product 8). So the same problem factors in about half the
//! time and memory, and every substitution streams half the bytes.
//!
//! The symbolic analysis is the real one of the `n x n` pattern; the numeric
//! factorisation and the substitutions are the supernodal kernels
//! instantiated on `Complex<f64>` (see `scalar.rs`).
//!
//! Vectors cross the API as interleaved reals `(re_0, im_0, re_1, im_1, ...)`:
//! the layout of the real problem's `(x, y)` unknowns.

use std::sync::Arc;

use nalgebra::Complex;
use nalgebra_sparse::CscMatrix;

use super::parallel::{self, TreeSplit};
use super::scalar::Scalar as _;
use super::supernodal::{self, SuperWork};
use super::symbolic::NONE;
use super::{CholeskyError, SymbolicCholesky};

/// The supernodal `L Lᴴ` factorisation of a complex Hermitian positive
/// definite matrix.
#[derive(Debug, Clone)]
pub struct HermitianFactor {
    symbolic: Arc<SymbolicCholesky>,
    /// The supernodal panels of `L`.
    values: Vec<Complex<f64>>,
    work: SuperWork<Complex<f64>>,
    /// `false` after a failed (re)factorisation.
    valid: bool,
    /// How the solves share out the tree between threads (`None`: one thread).
    split: Option<TreeSplit>,
}

impl HermitianFactor {
    /// Analyses and factors `a`, of which only the lower triangle is read
    /// (the upper one is implied by `a_ji = conj(a_ij)`), with the
    /// fill-reducing permutation `perm` (`perm[new] = old`).
    ///
    /// # Errors
    /// [`CholeskyError::NotSquare`], a bad permutation (as
    /// [`SymbolicCholesky::with_permutation`]), [`CholeskyError::NonFinite`],
    /// or [`CholeskyError::NonPositivePivot`] when `a` is not positive definite.
    pub fn with_permutation(a: &CscMatrix<Complex<f64>>, perm: &[usize]) -> Result<Self, CholeskyError> {
        let pattern = real_pattern(a)?;
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(&pattern, perm)?);
        let (n, ns) = (symbolic.n, symbolic.supernodes.len());
        // Filled by `refactor`, which fills the panels each time.
        let values = super::pages::values_buffer(symbolic.supernodes.values_len());
        let mut factor = Self { symbolic, values, work: SuperWork::new(n, ns), valid: false, split: None };
        factor.refactor(a)?;
        Ok(factor)
    }

    /// Factors new values with the pattern analysed by
    /// [`HermitianFactor::with_permutation`].
    ///
    /// # Errors
    /// [`CholeskyError::DimensionMismatch`] or [`CholeskyError::PatternMismatch`]
    /// for another pattern, [`CholeskyError::NonFinite`],
    /// [`CholeskyError::NonPositivePivot`] (original numbering).
    pub fn refactor(&mut self, a: &CscMatrix<Complex<f64>>) -> Result<(), CholeskyError> {
        self.valid = false;
        let s = &*self.symbolic;
        if a.ncols() != s.n || a.nrows() != s.n {
            return Err(CholeskyError::DimensionMismatch { expected: s.n, found: a.ncols() });
        }
        if a.col_offsets() != s.a_colptr.as_slice() || a.row_indices() != s.a_rowidx.as_slice() {
            return Err(CholeskyError::PatternMismatch { row: 0, col: 0 });
        }
        let sn = &s.supernodes;
        self.values.clear();
        self.values.resize(sn.values_len(), Complex::default());
        let (offsets, rows, values) = (a.col_offsets(), a.row_indices(), a.values());
        for j in 0..s.n {
            for idx in offsets[j]..offsets[j + 1] {
                let slot = s.a_to_c[idx];
                if slot == NONE {
                    continue;
                }
                let (i, v) = (rows[idx], values[idx]);
                if !v.is_finite() {
                    return Err(CholeskyError::NonFinite { row: i, col: j });
                }
                // The panel holds the lower triangle of C = P A Pᵀ: entry
                // (max, min) of the permuted pair, which is conj(a_ij) when
                // the permutation moved a_ij above the diagonal.
                let v = if s.iperm[i] >= s.iperm[j] { v } else { v.conj() };
                self.values[sn.c_to_panel[slot]] += v;
            }
        }
        supernodal::factorize(sn, &mut self.values, &mut self.work, &s.perm)?;
        self.valid = true;
        Ok(())
    }

    /// Number of complex unknowns.
    #[must_use]
    pub fn n(&self) -> usize {
        self.symbolic.n
    }

    /// Number of complex entries of `L`, diagonal included.
    #[must_use]
    pub fn nnz_l(&self) -> usize {
        self.symbolic.nnz_l()
    }

    /// Lets the full solves use up to `threads` threads (the default is 1);
    /// returns how many they will use. As
    /// [`CholeskyFactor::set_threads`](super::CholeskyFactor::set_threads).
    pub fn set_threads(&mut self, threads: usize) -> usize {
        self.split = TreeSplit::new(&self.symbolic.supernodes, threads);
        self.threads()
    }

    /// How many threads the full solves use.
    #[must_use]
    pub fn threads(&self) -> usize {
        self.split.as_ref().map_or(1, TreeSplit::threads)
    }

    /// Solves `A z = b` in place; `rhs` holds `b` as `2n` interleaved reals
    /// and receives `z` the same way. `scratch` is reused between calls.
    ///
    /// # Panics
    /// If `rhs.len() != 2 n`, or if the last (re)factorisation failed.
    pub fn solve_in_place(&self, rhs: &mut [f64], scratch: &mut Vec<Complex<f64>>) {
        self.solve_with(rhs, None, scratch);
    }

    /// As [`HermitianFactor::solve_in_place`] for a right-hand side that is
    /// zero except at the complex indices in `nonzeros`: the forward
    /// substitution only visits their elimination-tree paths.
    ///
    /// # Panics
    /// As [`HermitianFactor::solve_in_place`].
    pub fn solve_sparse_in_place(&self, rhs: &mut [f64], nonzeros: &[usize], scratch: &mut Vec<Complex<f64>>) {
        self.solve_with(rhs, Some(nonzeros), scratch);
    }

    fn solve_with(&self, rhs: &mut [f64], nonzeros: Option<&[usize]>, scratch: &mut Vec<Complex<f64>>) {
        let s = &*self.symbolic;
        let n = s.n;
        assert_eq!(rhs.len(), 2 * n, "right-hand side has length {} but the factor is {n} x {n} complex", rhs.len());
        assert!(self.valid, "solve with a Hermitian factor whose last factorisation failed");
        // The gathered vector, then one vector per extra thread.
        let split = self.split.as_ref().filter(|_| nonzeros.is_none());
        let extra = split.map_or(0, |split| split.threads() - 1);
        scratch.resize(n * (1 + extra), Complex::default());
        let (y, buffers) = scratch.split_at_mut(n);
        for (z, &old) in y.iter_mut().zip(&s.perm) {
            *z = Complex::new(rhs[2 * old], rhs[2 * old + 1]);
        }
        let sn = &s.supernodes;
        match (nonzeros, split) {
            (Some(nonzeros), _) => {
                let reach = supernodal::reach(sn, nonzeros.iter().map(|&i| s.iperm[i]));
                supernodal::solve_sparse(sn, &self.values, y, &reach);
            }
            (None, Some(split)) => parallel::solve(sn, &self.values, y, 1, split, buffers),
            (None, None) => supernodal::solve_one(sn, &self.values, y),
        }
        for (z, &old) in y.iter().zip(&s.perm) {
            rhs[2 * old] = z.re;
            rhs[2 * old + 1] = z.im;
        }
    }
}

/// The pattern of `a` as a real matrix of ones (for orderings and the
/// symbolic analysis, which only read patterns).
///
/// # Errors
/// None in practice: the values always match the pattern's length (reported
/// as [`CholeskyError::NotSquare`] if that ever changes).
pub fn real_pattern(a: &CscMatrix<Complex<f64>>) -> Result<CscMatrix<f64>, CholeskyError> {
    CscMatrix::try_from_pattern_and_values(a.pattern().clone(), vec![1.0; a.nnz()])
        .map_err(|_| CholeskyError::NotSquare { rows: a.nrows(), cols: a.ncols() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Ordering;
    use crate::test_util::SplitMix;
    use nalgebra::DMatrix;
    use nalgebra_sparse::CooMatrix;

    /// A Hermitian, diagonally dominant (so definite) matrix on a grid graph
    /// with random complex couplings: its lower triangle, and the dense whole.
    fn grid(nx: usize, ny: usize, seed: u64) -> (CscMatrix<Complex<f64>>, DMatrix<Complex<f64>>) {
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
                        let v = Complex::new(2.0 * rng.unit() - 1.0, 2.0 * rng.unit() - 1.0);
                        dense[(j, i)] = v;
                        dense[(i, j)] = v.conj();
                    }
                }
            }
        }
        for i in 0..n {
            let off: f64 = (0..n).map(|j| dense[(i, j)].norm()).sum();
            dense[(i, i)] = Complex::new(off + 0.1, 0.0);
        }
        let mut coo = CooMatrix::new(n, n);
        for j in 0..n {
            for i in j..n {
                if dense[(i, j)] != Complex::default() {
                    coo.push(i, j, dense[(i, j)]);
                }
            }
        }
        (CscMatrix::from(&coo), dense)
    }

    /// Solves for the right-hand side that is `value` at each `(index, value)`
    /// and zero elsewhere, sparsely and in full, and compares within `tolerance`.
    fn sparse_solve_matches_full(factor: &HermitianFactor, nonzeros: &[(usize, Complex<f64>)], tolerance: f64) {
        let mut sparse = vec![0.0; 2 * factor.n()];
        for &(i, z) in nonzeros {
            (sparse[2 * i], sparse[2 * i + 1]) = (z.re, z.im);
        }
        let (mut full, mut scratch) = (sparse.clone(), Vec::new());
        factor.solve_in_place(&mut full, &mut scratch);
        let indices: Vec<usize> = nonzeros.iter().map(|&(i, _)| i).collect();
        factor.solve_sparse_in_place(&mut sparse, &indices, &mut scratch);
        for (a, b) in sparse.iter().zip(&full) {
            assert!((a - b).abs() <= tolerance * (1.0 + b.abs()), "{a} vs {b}");
        }
    }

    #[test]
    fn solves_match_a_dense_complex_solve() {
        let (a, dense) = grid(14, 11, 3);
        let n = a.ncols();
        let pattern = CscMatrix::try_from_pattern_and_values(a.pattern().clone(), vec![1.0; a.nnz()]).unwrap();
        for ordering in [Ordering::Natural, Ordering::Amd] {
            let factor = HermitianFactor::with_permutation(&a, &ordering.permutation(&pattern)).expect("definite");
            let mut rng = SplitMix(7);
            let b: Vec<Complex<f64>> = (0..n).map(|_| Complex::new(rng.unit() - 0.5, rng.unit() - 0.5)).collect();
            let want = dense.clone().lu().solve(&nalgebra::DVector::from_vec(b.clone())).unwrap();
            let mut x: Vec<f64> = b.iter().flat_map(|z| [z.re, z.im]).collect();
            let mut scratch = Vec::new();
            factor.solve_in_place(&mut x, &mut scratch);
            let scale = want.iter().fold(0.0f64, |m, z| m.max(z.norm()));
            for (k, w) in want.iter().enumerate() {
                let got = Complex::new(x[2 * k], x[2 * k + 1]);
                assert!((got - w).norm() <= 1e-12 * scale, "{ordering:?} entry {k}: {got} vs {w}");
            }
            // A sparse right-hand side through the reach gives the same.
            sparse_solve_matches_full(&factor, &[(17, Complex::new(1.0, -0.5)), (100, Complex::new(0.0, 2.0))], 1e-14);
        }
    }

    #[test]
    fn threaded_complex_solves_match_the_one_thread_solve() {
        let (a, _) = grid(50, 40, 9);
        let n = a.ncols();
        let pattern = real_pattern(&a).expect("pattern");
        let mut factor = HermitianFactor::with_permutation(&a, &Ordering::Amd.permutation(&pattern)).expect("definite");
        assert_eq!(factor.set_threads(2), 1, "far below the size that pays for a thread");
        let mut rng = SplitMix(11);
        let b: Vec<f64> = (0..2 * n).map(|_| rng.unit() - 0.5).collect();
        let (mut want, mut scratch) = (b.clone(), Vec::new());
        factor.solve_in_place(&mut want, &mut scratch);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for parts in 2..=3 {
            factor.split = TreeSplit::with_min_values(&factor.symbolic.supernodes, parts, 0);
            assert!(factor.threads() >= 2);
            let mut x = b.clone();
            factor.solve_in_place(&mut x, &mut scratch);
            for (g, w) in x.iter().zip(&want) {
                assert!((g - w).abs() <= 1e-12 * scale, "{parts} threads: {g} vs {w}");
            }
            // The sparse solve ignores the split and still agrees.
            sparse_solve_matches_full(&factor, &[(33, Complex::new(1.0, 0.0))], 1e-12);
        }
    }

    #[test]
    fn wide_supernodes_solve_to_a_small_residual() {
        // Big enough for panels wider than the 4 x 4 tiles.
        let (a, _) = grid(60, 50, 5);
        let n = a.ncols();
        let pattern = CscMatrix::try_from_pattern_and_values(a.pattern().clone(), vec![1.0; a.nnz()]).unwrap();
        let factor = HermitianFactor::with_permutation(&a, &Ordering::Amd.permutation(&pattern)).expect("definite");
        let mut rng = SplitMix(11);
        let b: Vec<Complex<f64>> = (0..n).map(|_| Complex::new(rng.unit() - 0.5, rng.unit() - 0.5)).collect();
        let mut x: Vec<f64> = b.iter().flat_map(|z| [z.re, z.im]).collect();
        factor.solve_in_place(&mut x, &mut Vec::new());
        // A x from the lower triangle: a_ij and conj(a_ij) for i > j.
        let mut ax = vec![Complex::default(); n];
        for (i, j, &v) in a.triplet_iter() {
            let (xi, xj) = (Complex::new(x[2 * i], x[2 * i + 1]), Complex::new(x[2 * j], x[2 * j + 1]));
            ax[i] += v * xj;
            if i != j {
                ax[j] += v.conj() * xi;
            }
        }
        let residual =
            ax.iter().zip(&b).fold(0.0f64, |m, (p, q): (&Complex<f64>, &Complex<f64>)| m.max((p - q).norm()));
        assert!(residual < 1e-12, "residual {residual:e}");
    }

    #[test]
    fn an_indefinite_matrix_names_its_pivot() {
        let (a, _) = grid(5, 4, 1);
        let mut values = a.values().to_vec();
        let pattern = a.pattern().clone();
        // Make one diagonal entry negative.
        let offsets = a.col_offsets();
        let rows = a.row_indices();
        let target = 7;
        for idx in offsets[target]..offsets[target + 1] {
            if rows[idx] == target {
                values[idx] = Complex::new(-1.0, 0.0);
            }
        }
        let bad = CscMatrix::try_from_pattern_and_values(pattern, values).unwrap();
        let identity: Vec<usize> = (0..bad.ncols()).collect();
        match HermitianFactor::with_permutation(&bad, &identity) {
            Err(CholeskyError::NonPositivePivot { index }) => assert!(index <= target, "pivot {index}"),
            other => panic!("expected a pivot error, got {other:?}"),
        }
    }
}
