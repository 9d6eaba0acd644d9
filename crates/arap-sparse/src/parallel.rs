//! Substitutions on several threads, by subtrees of the elimination tree.
//!
//! Forward substitution at a supernode needs only its descendants to be
//! done, and backward substitution only its ancestors, so disjoint subtrees
//! of the (supernodal) elimination tree are independent. A [`TreeSplit`]
//! cuts the tree into a *top* (a few supernodes near the roots: on a mesh,
//! the first separators) and subtrees hanging below it, dealt into `parts`
//! groups of about equal work (panel values, which a substitution streams).
//!
//! * Forward: the groups run at the same time, then the top alone. Each
//!   group only writes the rows of its own columns and of their ancestors,
//!   which lie in its own subtrees or in the top. So the groups other than
//!   the first run on private copies in which the top's rows start at zero:
//!   they collect *minus* their contributions there, which are added to the
//!   shared vector afterwards, and their own rows are copied back.
//! * Backward: the top alone, then the groups at the same time; each reads
//!   the top's (final) rows and writes only its own.
//!
//! Every column goes through the same operations as in the one-thread
//! substitution except the top's rows in the forward pass, whose sums are
//! grouped differently: the results agree to rounding, not bit for bit.
//!
//! Postorder numbering (see `symbolic`) makes each subtree a contiguous
//! range of supernodes, and so of columns and of vector rows.

use std::ops::Range;

use crate::scalar::Scalar;
use crate::supernodal::solve::{backward, forward};
use crate::symbolic::supernodes::Supernodes;
use crate::threads::run_parts;
use crate::tree_split::TreeSplit;

/// The vector rows of the columns of `supernodes`, `stride` values per column.
fn rows_of(sn: &Supernodes, supernodes: &Range<usize>, stride: usize) -> Range<usize> {
    sn.start[supernodes.start] * stride..sn.start[supernodes.end] * stride
}

/// The vectors of the groups: `y` for the first, then the buffers.
fn parts<'a, T>(y: &'a mut [T], buffers: &'a mut [T]) -> impl Iterator<Item = &'a mut [T]> {
    let len = y.len();
    std::iter::once(y).chain(buffers.chunks_exact_mut(len))
}

/// Forward then backward substitution of `nrhs` interleaved right-hand
/// sides (as `supernodal::solve::solve`) on `split.threads()` threads.
/// `buffers` holds `split.threads() - 1` vectors of `y.len()` values; their
/// contents on entry do not matter.
pub(crate) fn solve<T: Scalar>(
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    nrhs: usize,
    split: &TreeSplit,
    buffers: &mut [T],
) {
    let len = y.len();
    debug_assert_eq!(buffers.len(), (split.threads() - 1) * len);
    let own = |g: usize| split.groups[g].iter().map(|r| rows_of(sn, r, nrhs));
    let top_rows = || split.top.iter().map(|&s| rows_of(sn, &(s..s + 1), nrhs));
    let forward_group = |ranges: &[Range<usize>], y: &mut [T]| {
        forward(sn, values, y, nrhs, ranges.iter().flat_map(Clone::clone));
    };
    let backward_group = |ranges: &[Range<usize>], y: &mut [T]| {
        backward(sn, values, y, nrhs, ranges.iter().rev().flat_map(|r| r.clone().rev()));
    };

    // Forward: the groups (the others collect minus their top contributions
    // from zero), then the top.
    for (g, buffer) in buffers.chunks_exact_mut(len).enumerate() {
        for rows in own(g + 1) {
            buffer[rows.clone()].copy_from_slice(&y[rows]);
        }
        for rows in top_rows() {
            buffer[rows].fill(T::default());
        }
    }
    run_parts(parts(y, buffers), |g, y| forward_group(&split.groups[g], y));
    for (g, buffer) in buffers.chunks_exact(len).enumerate() {
        for rows in own(g + 1) {
            y[rows.clone()].copy_from_slice(&buffer[rows]);
        }
        for rows in top_rows() {
            for (t, &b) in y[rows.clone()].iter_mut().zip(&buffer[rows]) {
                *t += b;
            }
        }
    }
    forward(sn, values, y, nrhs, split.top.iter().copied());

    // Backward: the top, then the groups, each reading the top's rows.
    backward(sn, values, y, nrhs, split.top.iter().rev().copied());
    for (g, buffer) in buffers.chunks_exact_mut(len).enumerate() {
        for rows in own(g + 1).chain(top_rows()) {
            buffer[rows.clone()].copy_from_slice(&y[rows]);
        }
    }
    run_parts(parts(y, buffers), |g, y| backward_group(&split.groups[g], y));
    for (g, buffer) in buffers.chunks_exact(len).enumerate() {
        for rows in own(g + 1) {
            y[rows.clone()].copy_from_slice(&buffer[rows]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::tree::NONE;
    use crate::test_util::{SplitMix, TestMesh, TestScalar, arap_like_complex, arap_like_matrices, grid_laplacian};
    use crate::{CholeskyFactor, FactorKind, Ordering, SymbolicCholesky, nested_dissection};
    use nalgebra::Complex;
    use std::sync::Arc;

    /// Supernodal factors of a grid Laplacian (AMD) and of the step-2-like
    /// matrix of a disk (nested dissection).
    fn factors() -> Vec<(&'static str, CholeskyFactor)> {
        let grid = grid_laplacian(45, 40, 0.01);
        let mesh = TestMesh::disk(1.0, 24);
        let (_, disk) = arap_like_matrices(&mesh, 1e-3, 2);
        let disk_perm = nested_dissection(&disk, &mesh.coords, 1);
        let mut out = Vec::new();
        for (name, a, perm) in [("grid, AMD", &grid, Ordering::Amd.permutation(&grid)), ("disk, ND", &disk, disk_perm)]
        {
            let symbolic = Arc::new(SymbolicCholesky::with_permutation(a, &perm).expect("square"));
            out.push((name, CholeskyFactor::with_kind(symbolic, a, FactorKind::Supernodal).expect("SPD")));
        }
        out
    }

    #[test]
    fn a_split_deals_whole_subtrees_below_the_top() {
        for (name, factor) in factors() {
            let sn = &factor.symbolic.supernodes;
            for parts in 2..=4 {
                let split = TreeSplit::with_min_values(sn, parts, 0).expect("a branching tree splits");
                assert!(split.threads() >= 2 && split.threads() <= parts, "{name}");
                // Every supernode in exactly one group or the top.
                let mut owner = vec![usize::MAX; sn.len()];
                for (g, ranges) in split.groups.iter().enumerate() {
                    for range in ranges {
                        for s in range.clone() {
                            assert_eq!(owner[s], usize::MAX, "{name}: supernode {s} twice");
                            owner[s] = g;
                        }
                    }
                }
                for &s in &split.top {
                    assert_eq!(owner[s], usize::MAX, "{name}: top supernode {s} also in a group");
                    owner[s] = parts;
                }
                assert!(owner.iter().all(|&o| o != usize::MAX), "{name}: a supernode is nowhere");
                // A group's ancestors are its own or the top's; the top's are the top's.
                for s in 0..sn.len() {
                    let mut p = sn.parent(s);
                    while p != NONE {
                        assert!(owner[p] == owner[s] || owner[p] == parts, "{name}: {s} -> ancestor {p}");
                        p = sn.parent(p);
                    }
                }
                // The deal is balanced: no group above 1.05 x the mean, or the top is at its limit.
                let work = |s: usize| sn.packed[s + 1] - sn.packed[s];
                let loads: Vec<usize> =
                    split.groups.iter().map(|g| g.iter().flat_map(Clone::clone).map(work).sum()).collect();
                let top: usize = split.top.iter().map(|&s| work(s)).sum();
                let sum: usize = loads.iter().sum();
                let largest = *loads.iter().max().expect("groups");
                assert!(
                    largest * loads.len() * 20 <= sum * 21 || top * 4 > sn.packed[sn.len()] / 2,
                    "{name}, {parts} parts: loads {loads:?}, top {top}"
                );
            }
        }
    }

    /// A threaded solve of `factor` agrees with the one-thread solve to
    /// rounding, with any stale scratch, and again on a second call.
    fn threaded_matches_serial<T: TestScalar>(name: &str, mut factor: CholeskyFactor<T>) {
        let n = factor.n();
        for nrhs in [1, 2, 5] {
            let mut rng = SplitMix(nrhs as u64);
            let b: Vec<T> = (0..n * nrhs).map(|_| T::random(&mut rng)).collect();
            factor.split = None;
            let want = factor.solve(&b, nrhs);
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.modulus_f64()));
            for parts in 2..=4 {
                factor.split = TreeSplit::with_min_values(&factor.symbolic.supernodes, parts, 0);
                assert!(factor.threads() >= 2, "{name}: not split");
                let mut x = b.clone();
                let mut scratch = vec![T::default(); 3];
                factor.solve_in_place(&mut x, nrhs, &mut scratch);
                for (k, (&g, &w)) in x.iter().zip(&want).enumerate() {
                    assert!(
                        (g - w).modulus_f64() <= 1e-12 * scale,
                        "{name}, {parts} threads, {nrhs} rhs, entry {k}: {g:?} vs {w:?}"
                    );
                }
                // Again with the buffers of the first call (garbage now).
                let mut again = b.clone();
                factor.solve_in_place(&mut again, nrhs, &mut scratch);
                assert_eq!(again, x, "{name}: a second threaded solve differs");
                // The sparse solve stays on one thread and still agrees.
                let mut e = vec![T::default(); n];
                e[n / 3] = T::from_re(1.0);
                let mut full = e.clone();
                factor.solve_in_place(&mut full, 1, &mut scratch);
                factor.solve_sparse_in_place(&mut e, &[n / 3], &mut scratch);
                let tol = 1e-12 * full.iter().fold(0.0f64, |m, v| m.max(v.modulus_f64()));
                assert!(e.iter().zip(&full).all(|(&u, &v)| (u - v).modulus_f64() <= tol), "{name}: sparse");
            }
        }
    }

    #[test]
    fn threaded_solves_match_the_one_thread_solve() {
        for (name, factor) in factors() {
            threaded_matches_serial(name, factor);
        }
        let a = arap_like_complex(&TestMesh::disk(1.0, 24), 1e-3, 3);
        let symbolic = Arc::new(SymbolicCholesky::new(&a, Ordering::Amd).expect("square"));
        let mut factor = CholeskyFactor::<Complex<f64>>::new(symbolic, &a).expect("HPD");
        assert_eq!(factor.kind(), FactorKind::Supernodal);
        assert_eq!(factor.set_threads(2), 1, "far below the size that pays for a thread");
        threaded_matches_serial("complex disk, AMD", factor);
    }

    #[test]
    fn small_factors_and_one_thread_stay_serial() {
        for (_, mut factor) in factors() {
            // Both are far below a million stored values.
            assert_eq!(factor.set_threads(4), 1);
            assert_eq!(factor.set_threads(1), 1);
            assert!(TreeSplit::with_min_values(&factor.symbolic.supernodes, 1, 0).is_none());
        }
        // A path (tridiagonal matrix) has no two subtrees to share out.
        let path = grid_laplacian(300, 1, 0.1);
        let factor = CholeskyFactor::with_kind(
            Arc::new(SymbolicCholesky::new(&path, Ordering::Natural).expect("square")),
            &path,
            FactorKind::Supernodal,
        )
        .expect("SPD");
        assert!(TreeSplit::with_min_values(&factor.symbolic.supernodes, 2, 0).is_none());
    }

    /// A factorisation shared out by subtrees gives one thread's factor to
    /// rounding, and solves as a dense solve does.
    fn split_factor_matches_serial<T: TestScalar>(name: &str, a: &nalgebra_sparse::CscMatrix<T>, perm: &[usize]) {
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(a, perm).expect("square"));
        let serial = CholeskyFactor::with_kind(Arc::clone(&symbolic), a, FactorKind::Supernodal).expect("PD");
        let scale = serial.values().iter().fold(0.0f64, |m, v| m.max(v.modulus_f64()));
        for parts in 2..=4 {
            let mut factor = serial.clone();
            let split = TreeSplit::for_factorization_with_min_values(&symbolic.supernodes, parts, 0)
                .expect("a branching tree splits");
            assert!(split.threads() >= 2, "{name}");
            assert!(!split.top.is_empty(), "{name}: a top to take the groups' updates");
            factor.factor_split = Some(Box::new(split));
            // Twice: the second refactorisation reuses the helpers' lists.
            for round in 0..2 {
                factor.refactor(a).expect("PD");
                assert_eq!(factor.values().len(), serial.values().len());
                for (k, (&g, &w)) in factor.values().iter().zip(serial.values()).enumerate() {
                    assert!(
                        (g - w).modulus_f64() <= 1e-12 * scale,
                        "{name}, {parts} threads, round {round}, value {k}: {g:?} vs {w:?}"
                    );
                }
            }
            // Against a dense solve of the same system.
            let n = a.nrows();
            let mut rng = SplitMix(parts as u64);
            let b: Vec<T> = (0..n).map(|_| T::random(&mut rng)).collect();
            let x = factor.solve(&b, 1);
            let dense = crate::test_util::dense_from_lower(a);
            let want = dense.lu().solve(&nalgebra::DVector::from_column_slice(&b)).expect("regular");
            let size = want.iter().fold(0.0f64, |m, v| m.max(v.modulus_f64()));
            for (k, (&g, &w)) in x.iter().zip(&want).enumerate() {
                assert!((g - w).modulus_f64() <= 1e-8 * size, "{name}, {parts} threads, x[{k}]: {g:?} vs {w:?}");
            }
        }
    }

    #[test]
    fn factorisations_shared_out_by_subtrees_match_the_one_thread_factor() {
        let mesh = TestMesh::disk(1.0, 24);
        let (_, disk) = arap_like_matrices(&mesh, 1e-3, 2);
        let perm = nested_dissection(&disk, &mesh.coords, 1);
        split_factor_matches_serial("real disk, ND", &disk, &perm);
        let grid = grid_laplacian(45, 40, 0.01);
        split_factor_matches_serial("grid, AMD", &grid, &Ordering::Amd.permutation(&grid));
        let complex = arap_like_complex(&mesh, 1e-3, 3);
        let perm = nested_dissection(&complex, &mesh.coords, 1);
        split_factor_matches_serial("complex disk, ND", &complex, &perm);
    }

    /// A top supernode's updates shared out between two threads by columns
    /// give the factor of the top on one thread, bit for bit.
    fn shared_top_is_bit_for_bit<T: TestScalar>(name: &str, a: &nalgebra_sparse::CscMatrix<T>, perm: &[usize]) {
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(a, perm).expect("square"));
        let mut split = TreeSplit::for_factorization_with_min_values(&symbolic.supernodes, 2, 0).expect("splits");
        let sn = &symbolic.supernodes;
        assert!(split.top.iter().any(|&s| sn.start[s + 1] - sn.start[s] > 4), "{name}: a wide top supernode");
        let mut factor_with = |shared_top_work| {
            split.shared_top_work = shared_top_work;
            let mut factor = CholeskyFactor::with_kind(Arc::clone(&symbolic), a, FactorKind::Supernodal).expect("PD");
            factor.factor_split = Some(Box::new(split.clone()));
            factor.refactor(a).expect("PD");
            factor.values().to_vec()
        };
        let (alone, shared) = (factor_with(u64::MAX), factor_with(0));
        let bits = |v: T| (Scalar::re(v).to_bits(), Scalar::im(v).to_bits());
        for (k, (&x, &y)) in alone.iter().zip(&shared).enumerate() {
            assert!(bits(x) == bits(y) && Scalar::is_finite(x), "{name}, value {k}: {x:?} on one thread, {y:?} shared");
        }
    }

    #[test]
    fn a_top_shared_out_by_columns_gives_the_same_bits() {
        let mesh = TestMesh::disk(1.0, 24);
        let (_, disk) = arap_like_matrices(&mesh, 1e-3, 2);
        shared_top_is_bit_for_bit("real disk, ND", &disk, &nested_dissection(&disk, &mesh.coords, 1));
        let complex = arap_like_complex(&mesh, 1e-3, 3);
        shared_top_is_bit_for_bit("complex disk, ND", &complex, &nested_dissection(&complex, &mesh.coords, 1));
        let grid = grid_laplacian(45, 40, 0.01);
        shared_top_is_bit_for_bit("grid, AMD", &grid, &Ordering::Amd.permutation(&grid));
    }

    #[test]
    fn a_failing_pivot_in_a_group_or_the_top_is_reported() {
        let grid = grid_laplacian(45, 40, 0.01);
        let perm = Ordering::Amd.permutation(&grid);
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(&grid, &perm).expect("square"));
        let split = TreeSplit::for_factorization_with_min_values(&symbolic.supernodes, 2, 0).expect("splits");
        let sn = &symbolic.supernodes;
        // The first column of the first group's first subtree, and the last column (in the top).
        let in_group = sn.start[split.groups[0][0].start];
        let in_top = sn.start[*split.top.last().expect("top")];
        for column in [in_group, in_top] {
            let mut bad = grid.clone();
            let original = perm[column];
            // A very negative diagonal entry makes that pivot negative.
            let (offsets, rows, values) = bad.csc_data_mut();
            let (lo, hi) = (offsets[original], offsets[original + 1]);
            for k in lo..hi {
                if rows[k] == original {
                    values[k] = -1e6;
                }
            }
            let mut factor =
                CholeskyFactor::with_kind(Arc::clone(&symbolic), &grid, FactorKind::Supernodal).expect("SPD");
            factor.factor_split = Some(Box::new(split.clone()));
            let err = factor.refactor(&bad).expect_err("not positive definite");
            assert!(matches!(err, crate::CholeskyError::NonPositivePivot { .. }), "column {column}: {err:?}");
            // The good matrix factors again afterwards.
            factor.refactor(&grid).expect("SPD again");
        }
    }
}
