//! Triangular solves with a [`CholeskyFactor`].
//!
//! `A x = b` with `A = Pᵀ L Lᵀ P` is solved as
//!
//! 1. `y = P b` (gather),
//! 2. `L z = y` (forward substitution, column-oriented: once `z_j` is known,
//!    column `j` of `L` is subtracted from the rows below),
//! 3. `Lᵀ w = z` (backward substitution, as dot products with the columns of
//!    `L`),
//! 4. `x = Pᵀ w` (scatter).
//!
//! Several right-hand sides are solved together: they are interleaved in the
//! scratch buffer (`scratch[i * nrhs + r]` is row `i` of right-hand side
//! `r`), so every entry of `L` is loaded once per substitution and applied
//! to all of them. For the common counts 1 to 4 the inner loops are
//! specialised on a compile-time width.

use super::CholeskyFactor;

impl CholeskyFactor {
    /// Solve `A X = B` in place for `nrhs` right-hand sides.
    ///
    /// `rhs` is column-major `n x nrhs`: right-hand side `j` is
    /// `rhs[j * n..(j + 1) * n]`, and it is overwritten by the solution.
    /// `scratch` is resized as needed (to `n * nrhs` plus a little) and can
    /// be kept by the caller, so repeated solves do not allocate.
    ///
    /// # Panics
    ///
    /// If `rhs.len() != n * nrhs`, or if the last (re)factorisation failed.
    pub fn solve_in_place(&self, rhs: &mut [f64], nrhs: usize, scratch: &mut Vec<f64>) {
        let n = self.n();
        assert_eq!(
            Some(rhs.len()),
            n.checked_mul(nrhs),
            "right-hand side has length {} but the factor is {n} x {n} with {nrhs} right-hand side(s)",
            rhs.len()
        );
        assert!(
            self.valid,
            "solve with a Cholesky factor whose last factorisation failed"
        );
        if n == 0 || nrhs == 0 {
            return;
        }
        let s = &*self.symbolic;
        let perm = &s.perm;
        scratch.clear();
        scratch.resize(n * nrhs + nrhs, 0.0);
        let (y, tmp) = scratch.split_at_mut(n * nrhs);
        for (i, &old) in perm.iter().enumerate() {
            for r in 0..nrhs {
                y[i * nrhs + r] = rhs[r * n + old];
            }
        }
        let l = Lower {
            colptr: &s.l_colptr,
            rowidx: &s.l_rowidx,
            values: &self.values,
        };
        match nrhs {
            1 => l.solve_fixed::<1>(y),
            2 => l.solve_fixed::<2>(y),
            3 => l.solve_fixed::<3>(y),
            4 => l.solve_fixed::<4>(y),
            _ => l.solve_any(y, nrhs, tmp),
        }
        for (i, &old) in perm.iter().enumerate() {
            for r in 0..nrhs {
                rhs[r * n + old] = y[i * nrhs + r];
            }
        }
    }

    /// Solve `A X = B` for `nrhs` right-hand sides and return `X` (same
    /// column-major layout as `rhs`). Allocates; see
    /// [`solve_in_place`](Self::solve_in_place) for the allocation-free
    /// variant.
    ///
    /// # Panics
    ///
    /// If `rhs.len() != n * nrhs`, or if the last (re)factorisation failed.
    #[must_use]
    pub fn solve(&self, rhs: &[f64], nrhs: usize) -> Vec<f64> {
        let mut x = rhs.to_vec();
        let mut scratch = Vec::new();
        self.solve_in_place(&mut x, nrhs, &mut scratch);
        x
    }
}

/// Borrowed view of `L` in compressed columns, the diagonal first.
struct Lower<'a> {
    colptr: &'a [usize],
    rowidx: &'a [usize],
    values: &'a [f64],
}

impl Lower<'_> {
    /// Forward then backward substitution on `R` interleaved right-hand
    /// sides.
    fn solve_fixed<const R: usize>(&self, y: &mut [f64]) {
        let n = self.colptr.len() - 1;
        // L z = y.
        for j in 0..n {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let d = self.values[start];
            let mut yj = [0.0; R];
            for (r, v) in yj.iter_mut().enumerate() {
                *v = y[j * R + r] / d;
                y[j * R + r] = *v;
            }
            for (&i, &lij) in self.rowidx[start + 1..end]
                .iter()
                .zip(&self.values[start + 1..end])
            {
                let yi = &mut y[i * R..i * R + R];
                for r in 0..R {
                    yi[r] -= lij * yj[r];
                }
            }
        }
        // Lᵀ w = z.
        for j in (0..n).rev() {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let mut acc = [0.0; R];
            acc.copy_from_slice(&y[j * R..j * R + R]);
            for (&i, &lij) in self.rowidx[start + 1..end]
                .iter()
                .zip(&self.values[start + 1..end])
            {
                let yi = &y[i * R..i * R + R];
                for r in 0..R {
                    acc[r] -= lij * yi[r];
                }
            }
            let d = self.values[start];
            for r in 0..R {
                y[j * R + r] = acc[r] / d;
            }
        }
    }

    /// As `solve_fixed` for a run-time count; `tmp` has length `nrhs`.
    fn solve_any(&self, y: &mut [f64], nrhs: usize, tmp: &mut [f64]) {
        let n = self.colptr.len() - 1;
        for j in 0..n {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let d = self.values[start];
            for (t, v) in tmp.iter_mut().zip(&mut y[j * nrhs..(j + 1) * nrhs]) {
                *v /= d;
                *t = *v;
            }
            for (&i, &lij) in self.rowidx[start + 1..end]
                .iter()
                .zip(&self.values[start + 1..end])
            {
                for (v, &t) in y[i * nrhs..(i + 1) * nrhs].iter_mut().zip(tmp.iter()) {
                    *v -= lij * t;
                }
            }
        }
        for j in (0..n).rev() {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            tmp.copy_from_slice(&y[j * nrhs..(j + 1) * nrhs]);
            for (&i, &lij) in self.rowidx[start + 1..end]
                .iter()
                .zip(&self.values[start + 1..end])
            {
                for (t, &v) in tmp.iter_mut().zip(&y[i * nrhs..(i + 1) * nrhs]) {
                    *t -= lij * v;
                }
            }
            let d = self.values[start];
            for (v, &t) in y[j * nrhs..(j + 1) * nrhs].iter_mut().zip(tmp.iter()) {
                *v = t / d;
            }
        }
    }
}
