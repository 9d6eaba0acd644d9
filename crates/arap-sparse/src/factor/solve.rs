//! Solves with a [`CholeskyFactor`].
//!
//! `A x = b` with `A = Pᵀ L Lᴴ P` is solved as
//!
//! 1. `y = P b` (gather),
//! 2. `L z = y` (forward substitution),
//! 3. `Lᴴ w = z` (backward substitution),
//! 4. `x = Pᵀ w` (scatter).
//!
//! Several right-hand sides are solved together: they are interleaved in the
//! scratch buffer (`scratch[i * nrhs + r]` is row `i` of right-hand side
//! `r`), so every entry of `L` is loaded once per substitution and applied
//! to all of them.

use super::{CholeskyFactor, FactorKind};
use crate::parallel;
use crate::scalar::Scalar;
use crate::simplicial::Lower;
use crate::supernodal::solve::{solve, solve_sparse};
use crate::symbolic::tree::tree_reach;

/// Which way [`permute`] copies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Direction {
    /// `y = P b`, interleaved: `y[i * R + r] = b_r[perm[i]]`.
    Gather,
    /// `b = Pᵀ y`, back to the columns.
    Scatter,
}

/// The permutation between `nrhs` column-major right-hand sides and the
/// interleaved scratch vector.
fn permute<T: Scalar>(perm: &[usize], rhs: &mut [T], y: &mut [T], nrhs: usize, direction: Direction) {
    match nrhs {
        1 => permute_fixed::<T, 1>(perm, rhs, y, direction),
        2 => permute_fixed::<T, 2>(perm, rhs, y, direction),
        3 => permute_fixed::<T, 3>(perm, rhs, y, direction),
        4 => permute_fixed::<T, 4>(perm, rhs, y, direction),
        _ => permute_any(perm, rhs, y, nrhs, direction),
    }
}

/// [`permute`] with the column count known at compile time (on a large
/// factor a generic loop here costs a tenth of the solve).
#[inline(always)]
fn permute_fixed<T: Scalar, const R: usize>(perm: &[usize], rhs: &mut [T], y: &mut [T], direction: Direction) {
    let n = perm.len();
    let mut parts = rhs.chunks_exact_mut(n);
    let mut columns: [&mut [T]; R] = std::array::from_fn(|_| parts.next().unwrap_or_default());
    let rows = y.chunks_exact_mut(R).zip(perm);
    match direction {
        Direction::Gather => rows.for_each(|(row, &old)| {
            for r in 0..R {
                row[r] = columns[r][old];
            }
        }),
        Direction::Scatter => rows.for_each(|(row, &old)| {
            for r in 0..R {
                columns[r][old] = row[r];
            }
        }),
    }
}

/// [`permute`] for any number of right-hand sides.
fn permute_any<T: Scalar>(perm: &[usize], rhs: &mut [T], y: &mut [T], nrhs: usize, direction: Direction) {
    let n = perm.len();
    for (i, &old) in perm.iter().enumerate() {
        for r in 0..nrhs {
            match direction {
                Direction::Gather => y[i * nrhs + r] = rhs[r * n + old],
                Direction::Scatter => rhs[r * n + old] = y[i * nrhs + r],
            }
        }
    }
}

impl<T: Scalar> CholeskyFactor<T> {
    /// Solve `A X = B` in place for `nrhs` right-hand sides.
    ///
    /// `rhs` is column-major `n x nrhs`: right-hand side `j` is
    /// `rhs[j * n..(j + 1) * n]`, and it is overwritten by the solution.
    /// `scratch` is resized as needed (to `n * nrhs` plus a little, times
    /// the [threads](CholeskyFactor::set_threads)) and can be kept by the
    /// caller, so repeated solves do not allocate; its contents on entry do
    /// not matter.
    ///
    /// # Panics
    ///
    /// If `rhs.len() != n * nrhs`, or if the last (re)factorisation failed.
    pub fn solve_in_place(&self, rhs: &mut [T], nrhs: usize, scratch: &mut Vec<T>) {
        let n = self.n();
        assert_eq!(
            Some(rhs.len()),
            n.checked_mul(nrhs),
            "right-hand side has length {} but the factor is {n} x {n} with {nrhs} right-hand side(s)",
            rhs.len()
        );
        assert!(self.valid, "solve with a Cholesky factor whose last factorisation failed");
        if n == 0 || nrhs == 0 {
            return;
        }
        let s = &*self.symbolic;
        let perm = &s.perm;
        let len = n * nrhs;
        // The gathered vector, a little room for the simplicial kernels, and
        // one vector per extra thread. Every part is written before it is
        // read (the gather fills all of the first), so stale contents do
        // not matter.
        let extra = self.threads() - 1;
        scratch.resize(len + nrhs + extra * len, T::default());
        let (y, rest) = scratch.split_at_mut(len);
        let (tmp, buffers) = rest.split_at_mut(nrhs);
        permute(perm, rhs, y, nrhs, Direction::Gather);
        if self.kind == FactorKind::Supernodal {
            let sn = &s.supernodes;
            match &self.split {
                Some(split) => parallel::solve(sn, &self.values, y, nrhs, split, buffers),
                None => solve(sn, &self.values, y, nrhs),
            }
        } else {
            Lower { colptr: &s.l_colptr, rowidx: s.made_l_rowidx(), values: &self.values }.solve(y, nrhs, tmp);
        }
        permute(perm, rhs, y, nrhs, Direction::Scatter);
    }

    /// Solve `A x = b` in place for one right-hand side `b` that is zero
    /// except at the indices in `nonzeros` (a point constraint's column, say).
    ///
    /// Same result as [`solve_in_place`](Self::solve_in_place) with
    /// `nrhs = 1`, in about half the time on a large factor: `L z = P b` is
    /// non-zero only on the paths from those indices to the root of the
    /// elimination tree (Gilbert & Peierls), so the forward substitution
    /// reads only the columns on these paths; the backward one reads all of
    /// `L`. Runs on one thread.
    ///
    /// # Panics
    ///
    /// As [`solve_in_place`](Self::solve_in_place), or if an index in
    /// `nonzeros` is `n` or more; in debug builds, if `b` is non-zero outside
    /// `nonzeros`.
    pub fn solve_sparse_in_place(&self, rhs: &mut [T], nonzeros: &[usize], scratch: &mut Vec<T>) {
        let n = self.n();
        assert_eq!(rhs.len(), n, "right-hand side has length {} but the factor is {n} x {n}", rhs.len());
        assert!(self.valid, "solve with a Cholesky factor whose last factorisation failed");
        debug_assert!(
            rhs.iter().enumerate().all(|(i, &v)| v == T::default() || nonzeros.contains(&i)),
            "right-hand side non-zero outside the given indices"
        );
        if n == 0 {
            return;
        }
        let s = &*self.symbolic;
        // The gather writes all of it: stale contents do not matter.
        scratch.resize(n, T::default());
        permute(&s.perm, rhs, scratch, 1, Direction::Gather);
        // Only the elimination-tree paths from the non-zeros (permuted).
        let starts = nonzeros.iter().map(|&i| s.iperm[i]);
        if self.kind == FactorKind::Supernodal {
            let reach = s.supernodes.reach(starts);
            solve_sparse(&s.supernodes, &self.values, scratch, &reach);
        } else {
            let reach = tree_reach(n, starts, |j| s.parent[j]);
            let l = Lower { colptr: &s.l_colptr, rowidx: s.made_l_rowidx(), values: &self.values };
            l.forward_fixed::<1>(scratch, reach.iter().copied());
            l.backward_fixed::<1>(scratch);
        }
        permute(&s.perm, rhs, scratch, 1, Direction::Scatter);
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
    pub fn solve(&self, rhs: &[T], nrhs: usize) -> Vec<T> {
        let mut x = rhs.to_vec();
        let mut scratch = Vec::new();
        self.solve_in_place(&mut x, nrhs, &mut scratch);
        x
    }
}
