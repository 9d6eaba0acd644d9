//! The deformer's factorisations: every call into the sparse Cholesky is here.
//!
//! Step 1 is complex-linear (with `z = x + i y` every residual is a complex
//! multiple of the unknowns, see `fit.rs`), so its matrix is a complex
//! Hermitian `n x n` matrix, factored as `L Lᴴ`; its vectors are
//! interleaved reals `(x_0, y_0, x_1, y_1, ...)`. Step 2 is a real `n x n`
//! matrix solved for the x and y columns at once.

use arap_sparse::{CholeskyError, CholeskyFactor, FactorKind, Ordering, SymbolicCholesky, nested_dissection};
use nalgebra::Complex;
use nalgebra_sparse::CscMatrix;

use super::assembly::PointTerm;
use super::options::{DeformOptions, FactorOrdering};
use super::progress::{Progress, Stage};
use super::rotation_terms::RingTerm;
use crate::Error;

/// Refuses a factor larger than [`DeformOptions::memory_limit`] before its
/// values are allocated.
fn check_memory<T>(symbolic: &SymbolicCholesky, options: &DeformOptions) -> Result<(), Error> {
    let bytes = symbolic.factor_bytes::<T>();
    match options.memory_limit {
        Some(limit) if bytes > limit => Err(Error::OutOfMemory { bytes, limit: Some(limit) }),
        _ => Ok(()),
    }
}

/// What a saved factor holds: the ordering (the analysis is made again from
/// it and the matrix's pattern), the layout and the values of `L` (see
/// [`CholeskyFactor::from_values`]).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SavedFactor<T> {
    pub(super) permutation: Vec<usize>,
    pub(super) kind: FactorKind,
    pub(super) values: Vec<T>,
}

/// The factor of `a` (lower triangle) that `saved` describes, with no
/// factorisation: the analysis from `a`'s pattern and the saved ordering.
///
/// # Errors
/// [`Error::BadSnapshot`] when the ordering is not a post-ordered
/// permutation of `a`'s unknowns (every factor this crate saves is) or the
/// values do not fit the analysis; [`Error::OutOfMemory`] as for a new
/// factor.
fn restore<T: arap_sparse::Scalar>(
    a: &CscMatrix<T>,
    saved: SavedFactor<T>,
    options: &DeformOptions,
    threads: usize,
) -> Result<CholeskyFactor<T>, Error> {
    let bad = |message: String| Error::BadSnapshot { part: "factor", message };
    let symbolic = SymbolicCholesky::with_permutation(a, &saved.permutation).map_err(|e| bad(e.to_string()))?;
    if symbolic.permutation() != saved.permutation.as_slice() {
        return Err(bad("its ordering is not post-ordered".to_owned()));
    }
    check_memory::<T>(&symbolic, options)?;
    let mut factor = CholeskyFactor::from_values(symbolic, saved.kind, saved.values).map_err(|e| match e {
        CholeskyError::OutOfMemory { .. } => Error::from(e),
        e => bad(e.to_string()),
    })?;
    factor.set_threads(threads);
    Ok(factor)
}

/// Factors `a`, a matrix of the same unknowns as `base`, with `base`'s
/// ordering: with `base`'s whole analysis when every entry of `a` lies in
/// `base`'s pattern (a handle set's own matrix: its point terms couple the
/// vertices of a triangle, which every base matrix couples already), else
/// with a new analysis of the same permutation (a turning pin's ring term
/// couples a whole ring). A handle set's matrix differs from the base one
/// by a few terms, so the base's ordering suits it as well as a new one,
/// which would cost about a third of the factorisation again (step 1's
/// nested dissection and analysis at 100k vertices: 0.5 s of 1.7 s natively).
fn factor_like<T: arap_sparse::Scalar>(
    a: &CscMatrix<T>,
    base: &CholeskyFactor<T>,
    options: &DeformOptions,
    threads: usize,
) -> Result<CholeskyFactor<T>, Error> {
    let kind = base.kind();
    let factor = match CholeskyFactor::with_threads(std::sync::Arc::clone(base.symbolic()), a, kind, threads) {
        Err(CholeskyError::PatternMismatch { .. }) => {
            let symbolic = SymbolicCholesky::with_permutation(a, base.symbolic().permutation())?;
            check_memory::<T>(&symbolic, options)?;
            CholeskyFactor::with_threads(symbolic, a, kind, threads)?
        }
        factor => factor?,
    };
    Ok(factor)
}

/// What [`SavedFactor`] holds, borrowed from a factor (written as it is,
/// without a copy of the values).
#[derive(Debug, Clone, Copy)]
pub(super) struct FactorParts<'a, T> {
    pub(super) permutation: &'a [usize],
    pub(super) kind: FactorKind,
    pub(super) values: &'a [T],
}

fn save<T: arap_sparse::Scalar>(factor: &CholeskyFactor<T>) -> FactorParts<'_, T> {
    FactorParts { permutation: factor.symbolic().permutation(), kind: factor.kind(), values: factor.values() }
}

/// Factors the two base matrices (see [`Step1Factor::new`] and
/// [`Step2Factor::new`]); with `threads` of 2 or more, step 2 on a thread
/// of its own beside step 1, as the two are independent (a 1M-vertex disk:
/// step 2's 6 s run beside step 1's 30 s). The factors are the same either way.
///
/// # Errors
/// As [`Step1Factor::new`], step 1's error first.
pub(super) fn factor_bases(
    step1: &CscMatrix<Complex<f64>>,
    step2: &CscMatrix<f64>,
    options: &DeformOptions,
    coords: &[[f64; 2]],
    threads: usize,
    progress: &mut Progress<'_>,
) -> Result<(Step1Factor, Step2Factor), Error> {
    let second = || Step2Factor::new(step2, options, coords, threads);
    if threads < 2 {
        return Ok((Step1Factor::new(step1, options, coords, threads, progress)?, second()?));
    }
    std::thread::scope(|scope| {
        // A thread that cannot start leaves step 2 to this one, after step 1
        // (the progress is told on this thread, by step 1).
        let beside = std::thread::Builder::new().spawn_scoped(scope, second);
        let first = Step1Factor::new(step1, options, coords, threads, progress);
        let second = match beside {
            Ok(handle) => handle.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            Err(_) => second(),
        };
        Ok((first?, second?))
    })
}

/// A factored step-1 matrix (complex Hermitian).
#[derive(Debug)]
pub(super) struct Step1Factor(CholeskyFactor<Complex<f64>>);

/// A factored step-2 matrix (real symmetric).
#[derive(Debug)]
pub(super) struct Step2Factor(CholeskyFactor);

/// Scratch space of the substitutions, reused between calls.
#[derive(Debug, Default)]
pub(super) struct FactorScratch {
    real: Vec<f64>,
    complex: Vec<Complex<f64>>,
}

impl Step1Factor {
    /// Factors a step-1 matrix (lower triangle) with `options`' ordering and
    /// memory limit, and shares its solves out
    /// to up to `threads` threads; `coords` are the rest positions of the
    /// unknowns, for nested dissection. [`FactorOrdering::Automatic`] is nested
    /// dissection: the wide stencil (an edge couples its four
    /// neighbourhood vertices) gets far less fill from it than from
    /// minimum degree.
    ///
    /// # Errors
    /// [`Error::Factorization`] when the matrix is not positive definite,
    /// [`Error::OutOfMemory`] when its factor does not fit.
    pub(super) fn new(
        a: &CscMatrix<Complex<f64>>,
        options: &DeformOptions,
        coords: &[[f64; 2]],
        threads: usize,
        progress: &mut Progress<'_>,
    ) -> Result<Self, Error> {
        let perm = match options.ordering {
            FactorOrdering::Automatic | FactorOrdering::NestedDissection => nested_dissection(a, coords, 1),
            FactorOrdering::MinimumDegree => Ordering::Amd.permutation(a),
            FactorOrdering::Natural => Ordering::Natural.permutation(a),
        };
        // Supernodal always: the step-1 stencil gives wide supernodes, and
        // only the supernodal solves use several threads.
        progress.reached(Stage::Step1Ordering)?;
        let symbolic = SymbolicCholesky::with_permutation(a, &perm)?;
        check_memory::<Complex<f64>>(&symbolic, options)?;
        progress.reached(Stage::Step1Analysis)?;
        let factor = CholeskyFactor::with_threads(symbolic, a, FactorKind::Supernodal, threads)?;
        progress.reached(Stage::Step1Factor)?;
        Ok(Self(factor))
    }

    /// Factors `a` with `base`'s ordering (see [`factor_like`]).
    ///
    /// # Errors
    /// As [`Step1Factor::new`].
    pub(super) fn like(
        a: &CscMatrix<Complex<f64>>,
        base: &Self,
        options: &DeformOptions,
        threads: usize,
    ) -> Result<Self, Error> {
        factor_like(a, &base.0, options, threads).map(Self)
    }

    /// The factor of `a` that `saved` describes (see [`restore`]).
    ///
    /// # Errors
    /// As [`restore`].
    pub(super) fn restore(
        a: &CscMatrix<Complex<f64>>,
        saved: SavedFactor<Complex<f64>>,
        options: &DeformOptions,
        threads: usize,
    ) -> Result<Self, Error> {
        restore(a, saved, options, threads).map(Self)
    }

    /// What [`Step1Factor::restore`] takes back.
    pub(super) fn save(&self) -> FactorParts<'_, Complex<f64>> {
        save(&self.0)
    }

    /// Factors a matrix of the same pattern again (new edge weights),
    /// keeping the ordering and symbolic analysis.
    ///
    /// # Errors
    /// [`Error::Factorization`] when the matrix is not positive definite or
    /// its pattern differs.
    pub(super) fn refactor(&mut self, a: &CscMatrix<Complex<f64>>) -> Result<(), Error> {
        Ok(self.0.refactor(a)?)
    }

    /// Solves in place for one right-hand side of `2n` interleaved reals.
    #[inline]
    pub(super) fn solve_in_place(&self, rhs: &mut [f64], scratch: &mut FactorScratch) {
        self.0.solve_in_place(as_complex(rhs), 1, &mut scratch.complex);
    }

    /// As [`Step1Factor::solve_in_place`] for a right-hand side that is
    /// zero except at the unknowns `nonzeros` (vertex indices).
    #[inline]
    pub(super) fn solve_sparse_in_place(&self, rhs: &mut [f64], nonzeros: &[usize], scratch: &mut FactorScratch) {
        self.0.solve_sparse_in_place(as_complex(rhs), nonzeros, &mut scratch.complex);
    }

    /// The threads a solve uses.
    #[cfg(feature = "internals")]
    pub(super) fn threads(&self) -> usize {
        self.0.threads()
    }
}

/// Step 1's interleaved `(x, y)` reals as the complex unknowns `x + i y`
/// of its factor, in place (`Complex<f64>` is two `f64`s, `repr(C)`).
fn as_complex(interleaved: &mut [f64]) -> &mut [Complex<f64>] {
    bytemuck::cast_slice_mut(interleaved)
}

impl Step2Factor {
    /// Factors a step-2 matrix (lower triangle) as [`Step1Factor::new`] does
    /// (`options`, `threads`, `coords`).
    /// [`FactorOrdering::Automatic`] is minimum
    /// degree: nested dissection gives a little less fill on this Laplacian
    /// but costs more to compute than it saves.
    ///
    /// # Errors
    /// As [`Step1Factor::new`].
    pub(super) fn new(
        a: &CscMatrix<f64>,
        options: &DeformOptions,
        coords: &[[f64; 2]],
        threads: usize,
    ) -> Result<Self, Error> {
        let symbolic = match options.ordering {
            FactorOrdering::Automatic | FactorOrdering::MinimumDegree => SymbolicCholesky::new(a, Ordering::Amd)?,
            FactorOrdering::Natural => SymbolicCholesky::new(a, Ordering::Natural)?,
            FactorOrdering::NestedDissection => {
                SymbolicCholesky::with_permutation(a, &nested_dissection(a, coords, 1))?
            }
        };
        check_memory::<f64>(&symbolic, options)?;
        Ok(Self(CholeskyFactor::with_threads(symbolic, a, FactorKind::Auto, threads)?))
    }

    /// As [`Step1Factor::like`].
    ///
    /// # Errors
    /// As [`Step1Factor::new`].
    pub(super) fn like(
        a: &CscMatrix<f64>,
        base: &Self,
        options: &DeformOptions,
        threads: usize,
    ) -> Result<Self, Error> {
        factor_like(a, &base.0, options, threads).map(Self)
    }

    /// As [`Step1Factor::restore`].
    ///
    /// # Errors
    /// As [`restore`].
    pub(super) fn restore(
        a: &CscMatrix<f64>,
        saved: SavedFactor<f64>,
        options: &DeformOptions,
        threads: usize,
    ) -> Result<Self, Error> {
        restore(a, saved, options, threads).map(Self)
    }

    /// What [`Step2Factor::restore`] takes back.
    pub(super) fn save(&self) -> FactorParts<'_, f64> {
        save(&self.0)
    }

    /// As [`Step1Factor::refactor`].
    ///
    /// # Errors
    /// As [`Step1Factor::refactor`].
    pub(super) fn refactor(&mut self, a: &CscMatrix<f64>) -> Result<(), Error> {
        Ok(self.0.refactor(a)?)
    }

    /// Solves in place for `nrhs` column-major right-hand sides of length `n`.
    #[inline]
    pub(super) fn solve_in_place(&self, rhs: &mut [f64], nrhs: usize, scratch: &mut FactorScratch) {
        self.0.solve_in_place(rhs, nrhs, &mut scratch.real);
    }

    /// As [`Step2Factor::solve_in_place`] for one right-hand side that is
    /// zero except at the rows `nonzeros`.
    #[inline]
    pub(super) fn solve_sparse_in_place(&self, rhs: &mut [f64], nonzeros: &[usize], scratch: &mut FactorScratch) {
        self.0.solve_sparse_in_place(rhs, nonzeros, &mut scratch.real);
    }

    /// The threads a solve uses.
    #[cfg(feature = "internals")]
    pub(super) fn threads(&self) -> usize {
        self.0.threads()
    }
}

/// A point term's solves with the two base factors: `B₁⁻¹ u_x` (`B₁⁻¹ u_y`
/// is `J` of it, see `low_rank.rs`) and `B₂⁻¹ u`, the columns of `Y` in the
/// Woodbury form.
#[derive(Debug, Clone)]
pub(super) struct TermColumns {
    /// One column of length `2n`.
    pub(super) y1: Vec<f64>,
    /// One column of length `n`.
    pub(super) y2: Vec<f64>,
}

impl TermColumns {
    /// One sparse substitution per base factor for `term` (a few non-zeros).
    pub(super) fn new(
        base1: &Step1Factor,
        base2: &Step2Factor,
        term: &PointTerm,
        n: usize,
        scratch: &mut FactorScratch,
    ) -> Self {
        let mut y1 = vec![0.0; 2 * n];
        let mut y2 = vec![0.0; n];
        let mut rows = Vec::with_capacity(3);
        for (v, u) in term.entries() {
            // Real parts: u_x, interleaved as the complex unknowns.
            y1[2 * v] += u;
            y2[v] += u;
            rows.push(v);
        }
        base1.solve_sparse_in_place(&mut y1, &rows, scratch);
        base2.solve_sparse_in_place(&mut y2, &rows, scratch);
        Self { y1, y2 }
    }

    /// A term of step 2 only (a turning pin's spoke): `B₂⁻¹ u`, one sparse
    /// substitution; it has no step-1 column.
    pub(super) fn step2_only(base2: &Step2Factor, term: &PointTerm, n: usize, scratch: &mut FactorScratch) -> Self {
        let mut y2 = vec![0.0; n];
        let mut rows = Vec::with_capacity(3);
        for (v, u) in term.entries() {
            y2[v] += u;
            rows.push(v);
        }
        base2.solve_sparse_in_place(&mut y2, &rows, scratch);
        Self { y1: Vec::new(), y2 }
    }

    /// A turning pin's ring term: `B₁⁻¹ u` of its column `u` (the complex
    /// vector `a + i b`), one sparse substitution; it has no step-2 column.
    pub(super) fn ring(base1: &Step1Factor, ring: &RingTerm, n: usize, scratch: &mut FactorScratch) -> Self {
        let mut y1 = vec![0.0; 2 * n];
        let mut rows = Vec::with_capacity(ring.entries.len());
        for &(v, a, b) in &ring.entries {
            y1[2 * v] += a;
            y1[2 * v + 1] += b;
            rows.push(v);
        }
        base1.solve_sparse_in_place(&mut y1, &rows, scratch);
        Self { y1, y2: Vec::new() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra_sparse::CooMatrix;

    /// The lower triangle of a path's Laplacian with a heavier diagonal
    /// (positive definite), and the couplings `extra` besides.
    fn matrix(n: usize, extra: &[(usize, usize)]) -> CscMatrix<f64> {
        let mut coo = CooMatrix::new(n, n);
        for i in 0..n {
            coo.push(i, i, 3.0 + 0.01 * i as f64);
        }
        for i in 1..n {
            coo.push(i, i - 1, -1.0);
        }
        for &(row, col) in extra {
            coo.push(row, col, -0.5);
        }
        CscMatrix::from(&coo)
    }

    /// The largest entry of `A x - b` for the solve of `b` with `factor`,
    /// `A` the symmetric matrix of the lower triangle `a`.
    fn residual(factor: &Step2Factor, a: &CscMatrix<f64>) -> f64 {
        let n = a.nrows();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut x = b.clone();
        factor.solve_in_place(&mut x, 1, &mut FactorScratch::default());
        let mut ax = vec![0.0; n];
        for (row, col, &v) in a.triplet_iter() {
            ax[row] += v * x[col];
            if row != col {
                ax[col] += v * x[row];
            }
        }
        ax.iter().zip(&b).map(|(y, b)| (y - b).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn a_matrix_like_the_base_reuses_its_analysis_or_at_least_its_ordering() {
        let n = 40;
        let options = DeformOptions::default();
        let coords: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, 0.0]).collect();
        let base_matrix = matrix(n, &[]);
        let base = Step2Factor::new(&base_matrix, &options, &coords, 1).unwrap();
        // Other values on the base's pattern: its whole analysis.
        let same_pattern = CscMatrix::try_from_pattern_and_values(
            base_matrix.pattern().clone(),
            base_matrix.values().iter().map(|v| 1.5 * v).collect(),
        )
        .unwrap();
        let like = Step2Factor::like(&same_pattern, &base, &options, 1).unwrap();
        assert!(std::sync::Arc::ptr_eq(like.0.symbolic(), base.0.symbolic()));
        assert!(residual(&like, &same_pattern) < 1e-12);
        // A coupling outside it: an analysis of its own, still correct.
        let wider = matrix(n, &[(n - 1, 0), (20, 3)]);
        let like = Step2Factor::like(&wider, &base, &options, 1).unwrap();
        assert!(!std::sync::Arc::ptr_eq(like.0.symbolic(), base.0.symbolic()));
        assert!(residual(&like, &wider) < 1e-12);
        assert!(residual(&base, &base_matrix) < 1e-12);
    }
}
