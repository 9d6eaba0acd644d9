//! The simplicial factor: `L` one sparse column at a time, computed
//! *up-looking*, and its substitutions.
//!
//! Writing the leading `(k+1) x (k+1)` block of `C = P A Pᵀ` as
//!
//! ```text
//! [ C₁₁  c₁₂ ]   [ L₁₁   0  ] [ L₁₁ᴴ  l₁₂ ]
//! [ c₁₂ᴴ c₂₂ ] = [ l₁₂ᴴ lₖₖ ] [  0    lₖₖ ]
//! ```
//!
//! row `k` of `L` is `l₁₂ᴴ`, where `l₁₂` solves the sparse triangular system
//! `L₁₁ l₁₂ = c₁₂`, and the pivot is `lₖₖ = √(c₂₂ - |l₁₂|²)`. The non-zeros
//! of `l₁₂` are the row subtree of `k` in the elimination tree (see
//! `symbolic::tree`), which is found by walking up the tree from the entries
//! of `c₁₂` and is already in a valid (topological) order for the triangular
//! solve. Each entry `L(k, j)` is appended at the end of the part of column
//! `j` computed so far, exactly where the symbolic analysis put row `k`, so
//! the values need no index bookkeeping. (For real matrices `ᴴ` is `ᵀ`.)

use crate::error::CholeskyError;
use crate::scalar::Scalar;
use crate::symbolic::SymbolicCholesky;
use crate::symbolic::tree::NONE;

/// Reusable buffers of the up-looking factorisation.
#[derive(Debug, Clone)]
pub(crate) struct UpLooking<T> {
    /// Dense accumulator for one row of `L`, zero between rows.
    x: Vec<T>,
    /// Next free slot of every column of `L`.
    next: Vec<usize>,
    /// Visit marks of the row-subtree walk.
    mark: Vec<usize>,
    /// Row pattern in topological order (filled from the top).
    stack: Vec<usize>,
    /// One tree path being discovered.
    path: Vec<usize>,
}

impl<T: Scalar> UpLooking<T> {
    /// Buffers for a factor of dimension `n`.
    pub(crate) fn new(n: usize) -> Self {
        Self { x: vec![T::default(); n], next: vec![0; n], mark: vec![NONE; n], stack: vec![0; n], path: vec![0; n] }
    }

    /// Factors `C` into `lx` (in the column layout of `s`): `c_values` holds,
    /// for each slot of the upper triangle of `C` in the analysis, the value
    /// of the mirrored entry in the *lower* triangle (the two are conjugate).
    ///
    /// # Errors
    ///
    /// [`CholeskyError::NonPositivePivot`] (original numbering).
    pub(crate) fn factorize(
        &mut self,
        s: &SymbolicCholesky,
        c_values: &[T],
        lx: &mut [T],
    ) -> Result<(), CholeskyError> {
        let n = s.n;
        let (lp, li) = (&s.l_colptr, s.l_rowidx()?);
        let (cp, ci) = (&s.c_colptr, &s.c_rowidx);
        let parent = &s.parent;
        let Self { x, next, mark, stack, path } = self;
        // A previous failed factorisation may have left garbage behind.
        x.fill(T::default());
        mark.fill(NONE);
        for k in 0..n {
            // Scatter column k of C (above the diagonal: the conjugates of
            // the stored lower values) into x and find the pattern of row k
            // of L (the row subtree of k) in topological order: each tree
            // path is pushed so that descendants precede their ancestors.
            mark[k] = k;
            let mut top = n;
            for p in cp[k]..cp[k + 1] {
                let i = ci[p];
                x[i] += c_values[p].conj();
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
            let mut d = x[k].re();
            x[k] = T::default();
            for &j in &stack[top..n] {
                let ljj = lx[lp[j]].re();
                let zj = x[j].unscale(ljj);
                x[j] = T::default();
                let end = next[j];
                let start = lp[j] + 1;
                for (&i, &lij) in li[start..end].iter().zip(&lx[start..end]) {
                    x[i] -= lij * zj;
                }
                d -= zj.abs2();
                debug_assert_eq!(li[end], k);
                lx[end] = zj.conj();
                next[j] = end + 1;
            }
            if d <= 0.0 || !d.is_finite() {
                return Err(CholeskyError::NonPositivePivot { index: s.perm[k] });
            }
            lx[lp[k]] = T::from_re(d.sqrt());
            next[k] = lp[k] + 1;
        }
        Ok(())
    }
}

/// Borrowed view of `L` in compressed columns, the diagonal first.
pub(crate) struct Lower<'a, T> {
    pub(crate) colptr: &'a [usize],
    pub(crate) rowidx: &'a [usize],
    pub(crate) values: &'a [T],
}

impl<T: Scalar> Lower<'_, T> {
    /// Forward then backward substitution on `nrhs` interleaved right-hand
    /// sides (`y[i * nrhs + r]`); `tmp` has length `nrhs`. The counts 1 to 4
    /// run loops specialised on a compile-time width.
    pub(crate) fn solve(&self, y: &mut [T], nrhs: usize, tmp: &mut [T]) {
        let n = self.colptr.len() - 1;
        match nrhs {
            1 => self.solve_fixed::<1>(y, n),
            2 => self.solve_fixed::<2>(y, n),
            3 => self.solve_fixed::<3>(y, n),
            4 => self.solve_fixed::<4>(y, n),
            _ => self.solve_any(y, nrhs, tmp),
        }
    }

    fn solve_fixed<const R: usize>(&self, y: &mut [T], n: usize) {
        self.forward_fixed::<R>(y, 0..n);
        self.backward_fixed::<R>(y);
    }

    /// `L z = y` over the given columns (increasing; all columns where `z`
    /// can be non-zero).
    pub(crate) fn forward_fixed<const R: usize>(&self, y: &mut [T], columns: impl Iterator<Item = usize>) {
        for j in columns {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let d = self.values[start].re();
            let mut yj = [T::default(); R];
            for (r, v) in yj.iter_mut().enumerate() {
                *v = y[j * R + r].unscale(d);
                y[j * R + r] = *v;
            }
            for (&i, &lij) in self.rowidx[start + 1..end].iter().zip(&self.values[start + 1..end]) {
                let yi = &mut y[i * R..i * R + R];
                for r in 0..R {
                    yi[r] -= lij * yj[r];
                }
            }
        }
    }

    /// `Lᴴ w = z`.
    pub(crate) fn backward_fixed<const R: usize>(&self, y: &mut [T]) {
        let n = self.colptr.len() - 1;
        for j in (0..n).rev() {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let mut acc = [T::default(); R];
            acc.copy_from_slice(&y[j * R..j * R + R]);
            for (&i, &lij) in self.rowidx[start + 1..end].iter().zip(&self.values[start + 1..end]) {
                let yi = &y[i * R..i * R + R];
                for r in 0..R {
                    acc[r] -= lij.conj() * yi[r];
                }
            }
            let d = self.values[start].re();
            for r in 0..R {
                y[j * R + r] = acc[r].unscale(d);
            }
        }
    }

    /// As `solve_fixed` for a run-time count; `tmp` has length `nrhs`.
    fn solve_any(&self, y: &mut [T], nrhs: usize, tmp: &mut [T]) {
        let n = self.colptr.len() - 1;
        for j in 0..n {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let d = self.values[start].re();
            for (t, v) in tmp.iter_mut().zip(&mut y[j * nrhs..(j + 1) * nrhs]) {
                *v = v.unscale(d);
                *t = *v;
            }
            for (&i, &lij) in self.rowidx[start + 1..end].iter().zip(&self.values[start + 1..end]) {
                for (v, &t) in y[i * nrhs..(i + 1) * nrhs].iter_mut().zip(tmp.iter()) {
                    *v -= lij * t;
                }
            }
        }
        for j in (0..n).rev() {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            tmp.copy_from_slice(&y[j * nrhs..(j + 1) * nrhs]);
            for (&i, &lij) in self.rowidx[start + 1..end].iter().zip(&self.values[start + 1..end]) {
                for (t, &v) in tmp.iter_mut().zip(&y[i * nrhs..(i + 1) * nrhs]) {
                    *t -= lij.conj() * v;
                }
            }
            let d = self.values[start].re();
            for (v, &t) in y[j * nrhs..(j + 1) * nrhs].iter_mut().zip(tmp.iter()) {
                *v = t.unscale(d);
            }
        }
    }
}
