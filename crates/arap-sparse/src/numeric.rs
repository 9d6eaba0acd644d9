//! Numeric factorisation: the values of `L` with `P A Pᵀ = L Lᵀ`.
//!
//! The factor is computed *up-looking*, one row of `L` at a time. Writing
//! the leading `(k+1) x (k+1)` block of `C = P A Pᵀ` as
//!
//! ```text
//! [ C₁₁  c₁₂ ]   [ L₁₁   0  ] [ L₁₁ᵀ  l₁₂ ]
//! [ c₁₂ᵀ c₂₂ ] = [ l₁₂ᵀ lₖₖ ] [  0    lₖₖ ]
//! ```
//!
//! row `k` of `L` is the solution of the sparse triangular system
//! `L₁₁ l₁₂ = c₁₂`, and the pivot is `lₖₖ = √(c₂₂ - l₁₂ᵀ l₁₂)`. The
//! non-zeros of `l₁₂` are the row subtree of `k` in the elimination tree
//! (see [`SymbolicCholesky`]), which is found by walking up the tree from
//! the entries of `c₁₂` and is already in a valid (topological) order for
//! the triangular solve. Each entry `L(k, j)` is appended at the end of the
//! part of column `j` computed so far, exactly where the symbolic analysis
//! put row `k`, so the values need no index bookkeeping.
//!
//! A failing pivot is reported with its index in the original numbering,
//! which is the natural diagnosis for "this unknown is not constrained".

use std::sync::Arc;

use nalgebra_sparse::CscMatrix;

use super::parallel::TreeSplit;
use super::supernodal::{self, SuperWork};
use super::symbolic::NONE;
use super::{CholeskyError, Ordering, SymbolicCholesky};

/// How a [`CholeskyFactor`] computes and stores `L`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FactorKind {
    /// Supernodal when the supernodes are wide enough to pay off (on
    /// average at least [`AUTO_SUPERNODE_WIDTH`] columns), simplicial
    /// otherwise.
    #[default]
    Auto,
    /// One sparse column at a time, up-looking (the reference path).
    Simplicial,
    /// Dense panels of supernodes, left-looking (see the `supernodal`
    /// module). Much faster on mesh matrices, for both the factorisation
    /// and the solves.
    Supernodal,
}

/// The average number of columns per supernode from which
/// [`FactorKind::Auto`] picks the supernodal layout.
pub const AUTO_SUPERNODE_WIDTH: f64 = 3.0;

/// A numeric sparse Cholesky factor `A = Pᵀ L Lᵀ P` of a symmetric positive
/// definite matrix.
///
/// The factor keeps its work buffers, so [`refactor`](Self::refactor) (new
/// values, same pattern) and the solves do not allocate once warmed up.
#[derive(Clone)]
pub struct CholeskyFactor {
    pub(super) symbolic: Arc<SymbolicCholesky>,
    /// Values of `L`: in the column layout of the symbolic analysis
    /// (simplicial), or the supernodal panels.
    pub(super) values: Vec<f64>,
    /// `Simplicial` or `Supernodal`, never `Auto`.
    pub(super) kind: FactorKind,
    /// `false` after a failed (re)factorisation: the values are garbage.
    pub(super) valid: bool,
    /// How the solves share out the tree between threads (`None`: one thread).
    pub(super) split: Option<TreeSplit>,
    work: Workspace,
}

/// Reusable buffers of the numeric factorisation.
#[derive(Debug, Clone, Default)]
struct Workspace {
    /// Values of the upper triangle of `C = P A Pᵀ`.
    c_values: Vec<f64>,
    /// Dense accumulator for one row of `L`, zero between rows.
    x: Vec<f64>,
    /// Next free slot of every column of `L`.
    next: Vec<usize>,
    /// Visit marks of the row-subtree walk.
    mark: Vec<usize>,
    /// Row pattern in topological order (filled from the top).
    stack: Vec<usize>,
    /// One tree path being discovered.
    path: Vec<usize>,
    /// Buffers of the supernodal factorisation.
    sup: SuperWork<f64>,
}

impl std::fmt::Debug for CholeskyFactor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CholeskyFactor")
            .field("n", &self.n())
            .field("nnz_l", &self.nnz_l())
            .field("kind", &self.kind)
            .field("valid", &self.valid)
            .finish_non_exhaustive()
    }
}

impl CholeskyFactor {
    /// Factor `a` using a precomputed symbolic analysis.
    ///
    /// `a` must have the pattern `symbolic` was computed for, or a subset of
    /// it (only its lower triangle, `row >= col`, is read). With exactly the
    /// analysed pattern the assembly is a single indexed pass; otherwise
    /// each entry is looked up in the analysed pattern.
    ///
    /// # Errors
    ///
    /// * [`CholeskyError::NotSquare`] / [`CholeskyError::DimensionMismatch`]
    ///   if `a` is not square or not of the analysed size,
    /// * [`CholeskyError::NonFinite`] for a NaN or infinite lower entry,
    /// * [`CholeskyError::PatternMismatch`] for a lower entry outside the
    ///   analysed pattern,
    /// * [`CholeskyError::NonPositivePivot`] if `a` is not positive definite.
    pub fn new(symbolic: impl Into<Arc<SymbolicCholesky>>, a: &CscMatrix<f64>) -> Result<Self, CholeskyError> {
        Self::with_kind(symbolic, a, FactorKind::Auto)
    }

    /// As [`CholeskyFactor::new`], with the choice of the simplicial or the
    /// supernodal factorisation. Both give the same factor up to rounding.
    ///
    /// # Errors
    ///
    /// As [`CholeskyFactor::new`].
    pub fn with_kind(
        symbolic: impl Into<Arc<SymbolicCholesky>>,
        a: &CscMatrix<f64>,
        kind: FactorKind,
    ) -> Result<Self, CholeskyError> {
        let symbolic = symbolic.into();
        let n = symbolic.n();
        let ns = symbolic.supernodes.len();
        let kind = match kind {
            #[allow(clippy::cast_precision_loss)]
            FactorKind::Auto if ns > 0 && n as f64 >= AUTO_SUPERNODE_WIDTH * ns as f64 => FactorKind::Supernodal,
            FactorKind::Auto => FactorKind::Simplicial,
            other => other,
        };
        let (values, work) = if kind == FactorKind::Supernodal {
            (
                // Filled by `refactor`, which fills the panels each time.
                super::pages::values_buffer(symbolic.supernodes.values_len()),
                Workspace {
                    c_values: vec![0.0; symbolic.c_rowidx.len()],
                    sup: SuperWork::new(n, ns),
                    ..Workspace::default()
                },
            )
        } else {
            (
                {
                    let mut values = super::pages::values_buffer(symbolic.nnz_l());
                    values.resize(symbolic.nnz_l(), 0.0);
                    values
                },
                Workspace {
                    c_values: vec![0.0; symbolic.c_rowidx.len()],
                    x: vec![0.0; n],
                    next: vec![0; n],
                    mark: vec![NONE; n],
                    stack: vec![0; n],
                    path: vec![0; n],
                    sup: SuperWork::default(),
                },
            )
        };
        let mut factor = Self { values, kind, valid: false, split: None, work, symbolic };
        factor.refactor(a)?;
        Ok(factor)
    }

    /// Analyse and factor `a` in one go.
    ///
    /// # Errors
    ///
    /// As [`SymbolicCholesky::new`] and [`CholeskyFactor::new`].
    pub fn factor(a: &CscMatrix<f64>, ordering: Ordering) -> Result<Self, CholeskyError> {
        let symbolic = SymbolicCholesky::new(a, ordering)?;
        Self::new(symbolic, a)
    }

    /// Recompute the factor for new values, reusing the analysis and all
    /// buffers (no allocation).
    ///
    /// `a` must have the analysed pattern or a subset of it.
    ///
    /// # Errors
    ///
    /// As [`CholeskyFactor::new`]. After an error the factor holds no valid
    /// values and the solves panic until a later `refactor` succeeds.
    pub fn refactor(&mut self, a: &CscMatrix<f64>) -> Result<(), CholeskyError> {
        self.valid = false;
        self.assemble(a)?;
        if self.kind == FactorKind::Supernodal {
            let s = &*self.symbolic;
            let sn = &s.supernodes;
            // The last factorisation left the values packed (shorter).
            self.values.clear();
            self.values.resize(sn.values_len(), 0.0);
            for (&pos, &v) in sn.c_to_panel.iter().zip(&self.work.c_values) {
                self.values[pos] += v;
            }
            supernodal::factorize(sn, &mut self.values, &mut self.work.sup, &s.perm)?;
        } else {
            self.factorize()?;
        }
        self.valid = true;
        Ok(())
    }

    /// Dimension of the factored matrix.
    #[must_use]
    pub fn n(&self) -> usize {
        self.symbolic.n()
    }

    /// Number of stored entries of `L`, diagonal included.
    #[must_use]
    pub fn nnz_l(&self) -> usize {
        self.symbolic.nnz_l()
    }

    /// Lets the solves use up to `threads` threads (the default is 1), and
    /// returns how many they will use: more than one only for a supernodal
    /// factor of at least about a million stored values (a mesh of some
    /// 20 000 vertices) whose elimination tree branches, and at most 8.
    /// The solves then work on disjoint subtrees at once (see
    /// `parallel.rs`); results agree with one thread's to rounding. On
    /// `wasm32` the work is shared out the same way but runs on one thread.
    pub fn set_threads(&mut self, threads: usize) -> usize {
        self.split =
            if self.kind == FactorKind::Supernodal { TreeSplit::new(&self.symbolic.supernodes, threads) } else { None };
        self.threads()
    }

    /// How many threads the solves use (see [`CholeskyFactor::set_threads`]).
    #[must_use]
    pub fn threads(&self) -> usize {
        self.split.as_ref().map_or(1, TreeSplit::threads)
    }

    /// Whether this factor is [`FactorKind::Simplicial`] or
    /// [`FactorKind::Supernodal`] (never `Auto`).
    #[must_use]
    pub fn kind(&self) -> FactorKind {
        self.kind
    }

    /// The symbolic analysis this factor uses (shareable with other
    /// factors of the same pattern).
    #[must_use]
    pub fn symbolic(&self) -> &Arc<SymbolicCholesky> {
        &self.symbolic
    }

    /// Scatter the lower triangle of `a` into the upper triangle of
    /// `C = P A Pᵀ` (`work.c_values`), checking the values.
    fn assemble(&mut self, a: &CscMatrix<f64>) -> Result<(), CholeskyError> {
        let s = &*self.symbolic;
        let n = s.n;
        if a.nrows() != a.ncols() {
            return Err(CholeskyError::NotSquare { rows: a.nrows(), cols: a.ncols() });
        }
        if a.ncols() != n {
            return Err(CholeskyError::DimensionMismatch { expected: n, found: a.ncols() });
        }
        let offsets = a.col_offsets();
        let rows = a.row_indices();
        let vals = a.values();
        let cx = &mut self.work.c_values;
        cx.fill(0.0);
        if s.same_pattern(a) {
            for j in 0..n {
                for idx in offsets[j]..offsets[j + 1] {
                    let slot = s.a_to_c[idx];
                    if slot == NONE {
                        continue;
                    }
                    let v = vals[idx];
                    if !v.is_finite() {
                        return Err(CholeskyError::NonFinite { row: rows[idx], col: j });
                    }
                    cx[slot] += v;
                }
            }
        } else {
            for j in 0..n {
                for idx in offsets[j]..offsets[j + 1] {
                    let i = rows[idx];
                    if i < j {
                        continue;
                    }
                    let v = vals[idx];
                    if !v.is_finite() {
                        return Err(CholeskyError::NonFinite { row: i, col: j });
                    }
                    let (pi, pj) = (s.iperm[i], s.iperm[j]);
                    let (r, c) = if pi < pj { (pi, pj) } else { (pj, pi) };
                    let start = s.c_colptr[c];
                    let column = &s.c_rowidx[start..s.c_colptr[c + 1]];
                    match column.binary_search(&r) {
                        Ok(pos) => cx[start + pos] += v,
                        Err(_) => return Err(CholeskyError::PatternMismatch { row: i, col: j }),
                    }
                }
            }
        }
        Ok(())
    }

    /// Up-looking factorisation of the assembled `C` into `self.values`.
    fn factorize(&mut self) -> Result<(), CholeskyError> {
        let s = &*self.symbolic;
        let n = s.n;
        let (lp, li) = (&s.l_colptr, &s.l_rowidx);
        let (cp, ci) = (&s.c_colptr, &s.c_rowidx);
        let parent = &s.parent;
        let lx = &mut self.values;
        let Workspace { c_values: cx, x, next, mark, stack, path, .. } = &mut self.work;
        // A previous failed factorisation may have left garbage behind.
        x.fill(0.0);
        mark.fill(NONE);
        for k in 0..n {
            // Scatter column k of C into x and find the pattern of row k of
            // L (the row subtree of k) in topological order: each tree path
            // is pushed so that descendants precede their ancestors.
            mark[k] = k;
            let mut top = n;
            for p in cp[k]..cp[k + 1] {
                let i = ci[p];
                x[i] += cx[p];
                let mut len = 0;
                let mut j = i;
                while mark[j] != k {
                    path[len] = j;
                    len += 1;
                    mark[j] = k;
                    j = parent[j];
                }
                while len > 0 {
                    len -= 1;
                    top -= 1;
                    stack[top] = path[len];
                }
            }
            // Sparse triangular solve for row k, accumulating the pivot.
            let mut d = x[k];
            x[k] = 0.0;
            for &j in &stack[top..n] {
                let ljj = lx[lp[j]];
                let lkj = x[j] / ljj;
                x[j] = 0.0;
                let end = next[j];
                let start = lp[j] + 1;
                for (&i, &lij) in li[start..end].iter().zip(&lx[start..end]) {
                    x[i] -= lij * lkj;
                }
                d -= lkj * lkj;
                debug_assert_eq!(li[end], k);
                lx[end] = lkj;
                next[j] = end + 1;
            }
            if d <= 0.0 || !d.is_finite() {
                return Err(CholeskyError::NonPositivePivot { index: s.perm[k] });
            }
            lx[lp[k]] = d.sqrt();
            next[k] = lp[k] + 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{SplitMix, dense_from_lower, from_triplets, grid_laplacian, spd_lower, symmetric};
    use nalgebra::DMatrix;
    use proptest::prelude::*;

    const ORDERINGS: [Ordering; 2] = [Ordering::Natural, Ordering::Amd];

    fn random_rhs(n: usize, nrhs: usize, seed: u64) -> Vec<f64> {
        let mut rng = SplitMix(seed);
        (0..n * nrhs).map(|_| 2.0 * rng.unit() - 1.0).collect()
    }

    /// 2-norm condition number of a symmetric positive definite matrix.
    fn condition(a: &DMatrix<f64>) -> f64 {
        let eig = a.clone().symmetric_eigen().eigenvalues;
        let max = eig.iter().fold(f64::MIN, |m, &v| m.max(v));
        let min = eig.iter().fold(f64::MAX, |m, &v| m.min(v));
        max / min
    }

    /// Compare a sparse solve with nalgebra's dense Cholesky, with a
    /// forward-error tolerance proportional to the condition number.
    fn check_solution(
        a: &CscMatrix<f64>,
        factor: &CholeskyFactor,
        nrhs: usize,
        seed: u64,
    ) -> Result<(), TestCaseError> {
        let n = a.ncols();
        let dense = dense_from_lower(a);
        let b = random_rhs(n, nrhs, seed);
        let x = factor.solve(&b, nrhs);
        let reference =
            dense.clone().cholesky().expect("test matrix is SPD").solve(&DMatrix::from_column_slice(n, nrhs, &b));
        let tol = 1e-13 * condition(&dense).max(1.0) * (n as f64).max(10.0);
        for r in 0..nrhs {
            let xr = &x[r * n..(r + 1) * n];
            let refr = reference.column(r);
            let scale = refr.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            let err = xr.iter().zip(refr.iter()).fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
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
    /// (same pattern), hence still SPD.
    fn perturbed(lower: &[(usize, usize, f64)], n: usize, seed: u64) -> Vec<(usize, usize, f64)> {
        let mut rng = SplitMix(seed);
        let mut extra = vec![0.0; n];
        let mut t: Vec<_> = lower
            .iter()
            .map(|&(i, j, v)| {
                if i == j {
                    (i, j, v)
                } else {
                    let e = 0.3 * (2.0 * rng.unit() - 1.0) * v;
                    extra[i] += e.abs();
                    extra[j] += e.abs();
                    (i, j, v + e)
                }
            })
            .collect();
        for (i, j, v) in &mut t {
            if i == j {
                *v += extra[*i] + rng.unit();
            }
        }
        t
    }

    proptest! {
        #[test]
        fn solves_match_dense_cholesky(
            (n, lower) in spd_lower(60),
            full in any::<bool>(),
            seed in any::<u64>(),
        ) {
            let a = symmetric(n, &lower, full);
            for ordering in ORDERINGS {
                let factor = CholeskyFactor::factor(&a, ordering).expect("SPD");
                for nrhs in 1..=3 {
                    check_solution(&a, &factor, nrhs, seed ^ nrhs as u64)?;
                }
            }
        }

        #[test]
        fn refactor_equals_a_fresh_factor(
            (n, lower) in spd_lower(60),
            full in any::<bool>(),
            seed in any::<u64>(),
        ) {
            let a = symmetric(n, &lower, full);
            let a2 = symmetric(n, &perturbed(&lower, n, seed), full);
            for ordering in ORDERINGS {
                let mut factor = CholeskyFactor::factor(&a, ordering).expect("SPD");
                factor.refactor(&a2).expect("still SPD");
                let fresh = CholeskyFactor::factor(&a2, ordering).expect("SPD");
                prop_assert_eq!(&factor.values, &fresh.values);
                let b = random_rhs(n, 2, seed);
                prop_assert_eq!(factor.solve(&b, 2), fresh.solve(&b, 2));
                check_solution(&a2, &factor, 2, seed)?;
            }
        }

        #[test]
        fn refactor_with_a_sub_pattern(
            (n, lower) in spd_lower(40),
            seed in any::<u64>(),
        ) {
            // Drop some off-diagonal entries (compensating on the diagonal
            // keeps the matrix SPD): the analysed pattern still covers it.
            let mut rng = SplitMix(seed);
            let mut add = vec![0.0; n];
            let mut kept = Vec::new();
            for &(i, j, v) in &lower {
                if i != j && rng.unit() < 0.5 {
                    add[i] += v.abs();
                    add[j] += v.abs();
                } else {
                    kept.push((i, j, v));
                }
            }
            for (i, j, v) in &mut kept {
                if i == j {
                    *v += add[*i];
                }
            }
            let a = symmetric(n, &lower, true);
            let sub = symmetric(n, &kept, false);
            for ordering in ORDERINGS {
                let symbolic = Arc::new(SymbolicCholesky::new(&a, ordering).expect("square"));
                let mut factor = CholeskyFactor::new(Arc::clone(&symbolic), &a).expect("SPD");
                factor.refactor(&sub).expect("SPD sub-pattern");
                check_solution(&sub, &factor, 1, seed)?;
                let direct = CholeskyFactor::new(symbolic, &sub).expect("SPD sub-pattern");
                prop_assert_eq!(&factor.values, &direct.values);
            }
        }
    }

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
            let b = random_rhs(n, 3, 7);
            let x = factor.solve(&b, 3);
            let dense = dense_from_lower(&a);
            let reference = dense.cholesky().expect("SPD").solve(&DMatrix::from_column_slice(n, 3, &b));
            for (u, v) in x.iter().zip(reference.iter()) {
                assert!((u - v).abs() < 1e-13, "{u} vs {v}");
            }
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
    fn distance(x: &[f64], y: &[f64]) -> f64 {
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        x.iter().zip(y).fold(0.0f64, |m, (u, v)| m.max((u - v).abs())) / scale
    }

    proptest! {
        #[test]
        fn supernodal_matches_dense_and_simplicial(
            (n, lower) in spd_lower(70),
            full in any::<bool>(),
            seed in any::<u64>(),
        ) {
            let a = symmetric(n, &lower, full);
            let a2 = symmetric(n, &perturbed(&lower, n, seed), full);
            for ordering in ORDERINGS {
                let symbolic = Arc::new(SymbolicCholesky::new(&a, ordering).expect("square"));
                let mut sup = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Supernodal).expect("SPD");
                let simp = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Simplicial).expect("SPD");
                prop_assert_eq!(sup.kind(), FactorKind::Supernodal);
                prop_assert_eq!(simp.kind(), FactorKind::Simplicial);
                for nrhs in [1, 2, 5] {
                    check_solution(&a, &sup, nrhs, seed ^ nrhs as u64)?;
                    let b = random_rhs(n, nrhs, seed);
                    let d = distance(&sup.solve(&b, nrhs), &simp.solve(&b, nrhs));
                    let tol = 1e-13 * condition(&dense_from_lower(&a)).max(1.0) * (n as f64).max(10.0);
                    prop_assert!(d <= tol, "supernodal vs simplicial: {:e} > {:e}", d, tol);
                }
                // Refactor with new values equals a fresh supernodal factor.
                sup.refactor(&a2).expect("still SPD");
                let fresh = CholeskyFactor::with_kind(symbolic, &a2, FactorKind::Supernodal).expect("SPD");
                prop_assert_eq!(&sup.values, &fresh.values);
                check_solution(&a2, &sup, 2, seed)?;
            }
        }
    }

    #[test]
    fn supernodal_on_mesh_matrices_with_wide_supernodes() {
        // Nested dissection and the 2x2-block mesh give supernodes of tens
        // of columns: the 4 x 4 update tiles and the panel kernels all run.
        let grid = grid_laplacian(40, 35, 1e-2);
        let coords: Vec<[f64; 2]> = (0..40 * 35).map(|i| [(i % 40) as f64, (i / 40) as f64]).collect();
        let mesh = crate::test_util::mesh_2x2_blocks(30, 25, 1e-3);
        let mesh_coords: Vec<[f64; 2]> = (0..30 * 25).map(|i| [(i % 30) as f64, (i / 30) as f64]).collect();
        let cases = [
            (grid.clone(), crate::nested_dissection(&grid, &coords, 1)),
            (mesh.clone(), crate::nested_dissection(&mesh, &mesh_coords, 2)),
            (mesh.clone(), Ordering::BlockAmd { block: 2 }.compute(&mesh)),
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
                let b = random_rhs(n, nrhs, 9);
                let x = sup.solve(&b, nrhs);
                assert!(distance(&x, &simp.solve(&b, nrhs)) < 1e-11);
                for r in 0..nrhs {
                    let res =
                        crate::test_util::relative_residual(&a, &x[r * n..(r + 1) * n], &b[r * n..(r + 1) * n]);
                    assert!(res < 1e-14, "nrhs {nrhs}, rhs {r}: {res:e}");
                }
            }
        }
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
        let mut lower = crate::test_util::grid_laplacian_lower(12, 11, 0.1);
        for (i, j, v) in &mut lower {
            if *i == 57 && *j == 57 {
                *v = -3.0;
            }
        }
        let a = symmetric(132, &lower, true);
        for ordering in ORDERINGS {
            let symbolic = Arc::new(SymbolicCholesky::new(&a, ordering).expect("square"));
            let e1 =
                CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Supernodal).expect_err("indefinite");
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
        assert!(crate::test_util::relative_residual(&good, &x, &vec![1.0; 132]) < 1e-14);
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
}
