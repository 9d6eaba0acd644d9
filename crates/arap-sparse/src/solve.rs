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

use super::symbolic::tree_reach;
use super::{CholeskyFactor, FactorKind, parallel, supernodal};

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
fn permute(perm: &[usize], rhs: &mut [f64], y: &mut [f64], nrhs: usize, direction: Direction) {
    match nrhs {
        1 => permute_fixed::<1>(perm, rhs, y, direction),
        2 => permute_fixed::<2>(perm, rhs, y, direction),
        3 => permute_fixed::<3>(perm, rhs, y, direction),
        4 => permute_fixed::<4>(perm, rhs, y, direction),
        _ => permute_any(perm, rhs, y, nrhs, direction),
    }
}

/// [`permute`] with the column count known at compile time (on a large
/// factor a generic loop here costs a tenth of the solve).
#[inline(always)]
fn permute_fixed<const R: usize>(perm: &[usize], rhs: &mut [f64], y: &mut [f64], direction: Direction) {
    let n = perm.len();
    let mut parts = rhs.chunks_exact_mut(n);
    let mut columns: [&mut [f64]; R] = std::array::from_fn(|_| parts.next().unwrap_or_default());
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
fn permute_any(perm: &[usize], rhs: &mut [f64], y: &mut [f64], nrhs: usize, direction: Direction) {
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

impl CholeskyFactor {
    /// Solve `A X = B` in place for `nrhs` right-hand sides.
    ///
    /// `rhs` is column-major `n x nrhs`: right-hand side `j` is
    /// `rhs[j * n..(j + 1) * n]`, and it is overwritten by the solution.
    /// `scratch` is resized as needed (to `n * nrhs` plus a little, times
    /// the [threads](CholeskyFactor::set_threads)) and can be kept by the
    /// caller, so repeated solves do not allocate.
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
        scratch.resize(len + nrhs + extra * len, 0.0);
        let (y, rest) = scratch.split_at_mut(len);
        let (tmp, buffers) = rest.split_at_mut(nrhs);
        permute(perm, rhs, y, nrhs, Direction::Gather);
        if self.kind == FactorKind::Supernodal {
            let sn = &s.supernodes;
            match &self.split {
                Some(split) => parallel::solve(sn, &self.values, y, nrhs, split, buffers),
                None => supernodal::solve(sn, &self.values, y, nrhs),
            }
        } else {
            let l = Lower { colptr: &s.l_colptr, rowidx: &s.l_rowidx, values: &self.values };
            match nrhs {
                1 => l.solve_fixed::<1>(y),
                2 => l.solve_fixed::<2>(y),
                3 => l.solve_fixed::<3>(y),
                4 => l.solve_fixed::<4>(y),
                _ => l.solve_any(y, nrhs, tmp),
            }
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
    /// reads only the columns on these paths; the backward one reads all of `L`.
    ///
    /// # Panics
    ///
    /// As [`solve_in_place`](Self::solve_in_place); in debug builds, if `b`
    /// is non-zero outside `nonzeros`.
    pub fn solve_sparse_in_place(&self, rhs: &mut [f64], nonzeros: &[usize], scratch: &mut Vec<f64>) {
        let n = self.n();
        assert_eq!(rhs.len(), n, "right-hand side has length {} but the factor is {n} x {n}", rhs.len());
        assert!(self.valid, "solve with a Cholesky factor whose last factorisation failed");
        debug_assert!(
            rhs.iter().enumerate().all(|(i, &v)| v == 0.0 || nonzeros.contains(&i)),
            "right-hand side non-zero outside the given indices"
        );
        if n == 0 {
            return;
        }
        let s = &*self.symbolic;
        // The gather writes all of it: stale contents do not matter.
        scratch.resize(n, 0.0);
        permute(&s.perm, rhs, scratch, 1, Direction::Gather);
        // Only the elimination-tree paths from the non-zeros (permuted).
        let starts = nonzeros.iter().map(|&i| s.iperm[i]);
        if self.kind == FactorKind::Supernodal {
            let reach = supernodal::reach(&s.supernodes, starts);
            supernodal::solve_sparse(&s.supernodes, &self.values, scratch, &reach);
        } else {
            let reach = tree_reach(n, starts, |j| s.parent[j]);
            let l = Lower { colptr: &s.l_colptr, rowidx: &s.l_rowidx, values: &self.values };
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
        self.forward_fixed::<R>(y, 0..n);
        self.backward_fixed::<R>(y);
    }

    /// `L z = y` over the given columns (increasing; all columns where `z`
    /// can be non-zero).
    fn forward_fixed<const R: usize>(&self, y: &mut [f64], columns: impl Iterator<Item = usize>) {
        for j in columns {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let d = self.values[start];
            let mut yj = [0.0; R];
            for (r, v) in yj.iter_mut().enumerate() {
                *v = y[j * R + r] / d;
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

    /// `Lᵀ w = z`.
    fn backward_fixed<const R: usize>(&self, y: &mut [f64]) {
        let n = self.colptr.len() - 1;
        for j in (0..n).rev() {
            let (start, end) = (self.colptr[j], self.colptr[j + 1]);
            let mut acc = [0.0; R];
            acc.copy_from_slice(&y[j * R..j * R + R]);
            for (&i, &lij) in self.rowidx[start + 1..end].iter().zip(&self.values[start + 1..end]) {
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

#[cfg(test)]
mod tests {
    use crate::test_util::{
        SplitMix, grid_laplacian, mesh_2x2_blocks, relative_residual, spd_lower, symmetric,
    };
    use crate::{CholeskyFactor, Ordering, SymbolicCholesky};
    use proptest::prelude::*;

    fn random_rhs(n: usize, nrhs: usize, seed: u64) -> Vec<f64> {
        let mut rng = SplitMix(seed);
        (0..n * nrhs).map(|_| 2.0 * rng.unit() - 1.0).collect()
    }

    #[test]
    fn a_sparse_right_hand_side_gives_the_full_solve() {
        use crate::FactorKind;
        let meshes = [grid_laplacian(40, 30, 1e-3), mesh_2x2_blocks(25, 20, 1e-3)];
        for a in &meshes {
            let n = a.ncols();
            for kind in [FactorKind::Simplicial, FactorKind::Supernodal] {
                for ordering in [Ordering::Natural, Ordering::Amd] {
                    let symbolic = std::sync::Arc::new(SymbolicCholesky::new(a, ordering).expect("square"));
                    let factor = CholeskyFactor::with_kind(symbolic, a, kind).expect("SPD");
                    let mut scratch = Vec::new();
                    for nonzeros in [vec![0], vec![n - 1], vec![n / 2, 7, n / 3], vec![]] {
                        let mut b = vec![0.0; n];
                        for (k, &i) in nonzeros.iter().enumerate() {
                            b[i] = 1.0 + k as f64;
                        }
                        let want = factor.solve(&b, 1);
                        factor.solve_sparse_in_place(&mut b, &nonzeros, &mut scratch);
                        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                        let err = b.iter().zip(&want).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
                        assert!(err <= 1e-13 * scale.max(1e-300), "{kind:?} {ordering:?} {nonzeros:?}: {err:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn residual_on_a_grid_laplacian_plus_diagonal() {
        let a = grid_laplacian(60, 45, 1e-2);
        let n = a.ncols();
        for ordering in [Ordering::Natural, Ordering::Amd] {
            let factor = CholeskyFactor::factor(&a, ordering).expect("SPD");
            // 1..=4 use the fixed-width kernels, 5 and 6 the generic one.
            for nrhs in 1..=6 {
                let b = random_rhs(n, nrhs, nrhs as u64);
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
        let b = random_rhs(n, 2, 11);
        let x = factor.solve(&b, 2);
        for r in 0..2 {
            let res = relative_residual(&a, &x[r * n..(r + 1) * n], &b[r * n..(r + 1) * n]);
            assert!(res < 1e-14, "rhs {r}: {res:e}");
        }
        // The ordering keeps the factor sparse: far below the dense count.
        let natural = SymbolicCholesky::new(&a, Ordering::Natural).expect("square");
        assert!(factor.nnz_l() * 2 < natural.nnz_l());
    }

    proptest! {
        #[test]
        fn many_right_hand_sides_equal_one_at_a_time(
            (n, lower) in spd_lower(40),
            nrhs in 1usize..8,
            seed in any::<u64>(),
        ) {
            let a = symmetric(n, &lower, true);
            let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
            let b = random_rhs(n, nrhs, seed);
            let together = factor.solve(&b, nrhs);
            for r in 0..nrhs {
                // Same operations in the same order: bit-identical.
                let alone = factor.solve(&b[r * n..(r + 1) * n], 1);
                prop_assert_eq!(&together[r * n..(r + 1) * n], alone.as_slice());
            }
        }
    }

    #[test]
    fn scratch_is_reused() {
        let a = grid_laplacian(20, 20, 0.5);
        let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
        let mut scratch = Vec::new();
        let mut rhs = random_rhs(400, 2, 3);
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
    #[should_panic(expected = "right-hand side has length 8")]
    fn wrong_rhs_length_panics() {
        let a = grid_laplacian(3, 3, 1.0);
        let factor = CholeskyFactor::factor(&a, Ordering::Amd).expect("SPD");
        let _ = factor.solve(&[0.0; 8], 1);
    }
}
