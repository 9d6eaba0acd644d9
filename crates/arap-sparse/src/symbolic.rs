//! Symbolic analysis: everything about `L` that depends only on the
//! sparsity pattern of `A`.
//!
//! With the fill-reducing permutation `P` (see [`Ordering`]) we factor
//! `C = P A Pᵀ = L Lᵀ`. The structure of `L` is described by the
//! *elimination tree* (Liu, 1990): `parent(j)` is the row index of the first
//! off-diagonal non-zero of column `j` of `L`. Two facts make it useful:
//!
//! * The non-zeros of **row** `k` of `L` are exactly the nodes of the
//!   *row subtree* of `k`: the union of the tree paths from every `i` with
//!   `C(i, k) ≠ 0, i < k` up to `k`. Walking those paths, stopping at nodes
//!   already visited for this `k`, visits each entry of row `k` once, so the
//!   column counts and the row indices of `L` cost `O(nnz(L))`.
//! * The tree can be computed from the pattern of `C` alone in nearly
//!   linear time with path compression: for each `k`, every `i < k` with
//!   `C(i, k) ≠ 0` climbs from `i` towards its current root, and that root
//!   becomes a child of `k`.
//!
//! The analysis also keeps the pattern of the upper triangle of `C` together
//! with, for every stored entry of `A`, the slot it goes to in `C`. A
//! numeric factorisation of a matrix with exactly the analysed pattern then
//! assembles `C` with one indexed pass and no searching.

use nalgebra_sparse::CscMatrix;

use super::supernodal::Supernodes;
use super::{CholeskyError, Ordering};

/// Marker for "no node": roots of the elimination tree, ignored entries.
pub(super) const NONE: usize = usize::MAX;

/// The pattern-only part of a sparse Cholesky factorisation
/// `A = Pᵀ L Lᵀ P`: the fill-reducing permutation, the elimination tree, the
/// column counts and the row indices of `L`.
///
/// One analysis can be shared (it is usually wrapped in an
/// [`Arc`](std::sync::Arc)) by any number of
/// [`CholeskyFactor`](super::CholeskyFactor)s of matrices with the same
/// pattern, or a subset of it.
#[derive(Clone)]
pub struct SymbolicCholesky {
    pub(super) n: usize,
    /// `perm[new] = old`.
    pub(super) perm: Vec<usize>,
    /// `iperm[old] = new`.
    pub(super) iperm: Vec<usize>,
    /// Elimination tree of `C`, `NONE` for roots.
    pub(super) parent: Vec<usize>,
    /// Column pointers of `L` (length `n + 1`).
    pub(super) l_colptr: Vec<usize>,
    /// Row indices of `L`, per column: the diagonal first, then increasing.
    pub(super) l_rowidx: Vec<usize>,
    /// Upper triangle of `C = P A Pᵀ`, rows sorted, the diagonal always
    /// present (and last in its column).
    pub(super) c_colptr: Vec<usize>,
    pub(super) c_rowidx: Vec<usize>,
    /// The pattern of `A` as analysed, to recognise it on refactorisation.
    pub(super) a_colptr: Vec<usize>,
    pub(super) a_rowidx: Vec<usize>,
    /// For every stored entry of `A`, its slot in `C` (`NONE` for the
    /// ignored upper-triangle entries).
    pub(super) a_to_c: Vec<usize>,
    /// The supernodal layout of `L` (relaxed supernodes).
    pub(super) supernodes: Supernodes,
}

impl std::fmt::Debug for SymbolicCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SymbolicCholesky")
            .field("n", &self.n)
            .field("nnz_a_lower", &self.c_rowidx.len())
            .field("nnz_l", &self.nnz_l())
            .field("supernodes", &self.supernodes.len())
            .finish_non_exhaustive()
    }
}

impl SymbolicCholesky {
    /// Analyse the pattern of the square matrix `a` with the given ordering.
    ///
    /// Only the entries with `row >= col` are looked at; values are ignored
    /// (an explicitly stored zero counts as a non-zero). A missing diagonal
    /// entry is allowed here, the numeric factorisation will then report a
    /// non-positive pivot.
    ///
    /// # Errors
    ///
    /// [`CholeskyError::NotSquare`] if `a` is not square.
    pub fn new(a: &CscMatrix<f64>, ordering: Ordering) -> Result<Self, CholeskyError> {
        let n = a.ncols();
        if a.nrows() != n {
            return Err(CholeskyError::NotSquare { rows: a.nrows(), cols: n });
        }
        let perm = ordering.compute(a);
        if ordering == Ordering::Natural {
            Ok(Self::analyse(a, perm))
        } else {
            Ok(Self::analyse(a, postordered(a, perm)))
        }
    }

    /// Analyse the pattern of the square matrix `a` with a fill-reducing
    /// permutation computed elsewhere (`perm[new] = old`), for example by
    /// [`nested_dissection`](super::nested_dissection) or one shared between
    /// several matrices.
    ///
    /// The permutation is refined by a post-order of its elimination tree,
    /// which changes neither the pattern of `L` up to renumbering nor its
    /// number of entries, but makes every subtree a contiguous range of
    /// columns (what supernodes need). [`permutation`](Self::permutation)
    /// returns the refined one. As with [`SymbolicCholesky::new`], only the
    /// entries with `row >= col` are looked at.
    ///
    /// # Errors
    ///
    /// [`CholeskyError::NotSquare`] if `a` is not square,
    /// [`CholeskyError::InvalidPermutation`] if `perm` is not a permutation
    /// of `0..n`.
    pub fn with_permutation(a: &CscMatrix<f64>, perm: &[usize]) -> Result<Self, CholeskyError> {
        let n = a.ncols();
        if a.nrows() != n {
            return Err(CholeskyError::NotSquare { rows: a.nrows(), cols: n });
        }
        let mut seen = vec![false; n];
        let valid = perm.len() == n && perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true));
        if !valid {
            return Err(CholeskyError::InvalidPermutation { len: perm.len(), n });
        }
        Ok(Self::analyse(a, postordered(a, perm.to_vec())))
    }

    /// The analysis for the final permutation `perm`.
    fn analyse(a: &CscMatrix<f64>, perm: Vec<usize>) -> Self {
        let n = a.ncols();
        let iperm = invert(&perm);
        let (c_colptr, c_rowidx, a_to_c) = permuted_upper(a, &iperm);
        let parent = etree(&c_colptr, &c_rowidx);
        let (l_colptr, l_rowidx) = factor_pattern(&c_colptr, &c_rowidx, &parent);
        let supernodes = Supernodes::new(&parent, &l_colptr, &l_rowidx, &c_colptr, &c_rowidx);
        Self {
            n,
            perm,
            iperm,
            parent,
            l_colptr,
            l_rowidx,
            c_colptr,
            c_rowidx,
            a_colptr: a.col_offsets().to_vec(),
            a_rowidx: a.row_indices().to_vec(),
            a_to_c,
            supernodes,
        }
    }

    /// Dimension of the analysed matrix.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries of `L`, diagonal included.
    #[must_use]
    pub fn nnz_l(&self) -> usize {
        self.l_rowidx.len()
    }

    /// The fill-reducing permutation, `perm[new] = old`: row/column `new` of
    /// the factored matrix `P A Pᵀ` is row/column `perm[new]` of `A`.
    #[must_use]
    pub fn permutation(&self) -> &[usize] {
        &self.perm
    }

    /// The inverse permutation, `inverse_permutation()[old] = new`.
    #[must_use]
    pub fn inverse_permutation(&self) -> &[usize] {
        &self.iperm
    }

    /// Parent of column `j` (permuted numbering) in the elimination tree of
    /// `P A Pᵀ`, or `None` for a root.
    ///
    /// # Panics
    ///
    /// If `j >= n()`.
    #[must_use]
    pub fn etree_parent(&self, j: usize) -> Option<usize> {
        let p = self.parent[j];
        (p != NONE).then_some(p)
    }

    /// Number of entries (diagonal included) of column `j` (permuted
    /// numbering) of `L`.
    ///
    /// # Panics
    ///
    /// If `j >= n()`.
    #[must_use]
    pub fn column_count(&self, j: usize) -> usize {
        self.l_colptr[j + 1] - self.l_colptr[j]
    }

    /// Row indices (permuted numbering) of column `j` of `L`: the diagonal
    /// `j` first, then the others in increasing order.
    ///
    /// # Panics
    ///
    /// If `j >= n()`.
    #[must_use]
    pub fn column_pattern(&self, j: usize) -> &[usize] {
        &self.l_rowidx[self.l_colptr[j]..self.l_colptr[j + 1]]
    }

    /// Number of (relaxed) supernodes of the supernodal layout.
    #[must_use]
    pub fn supernode_count(&self) -> usize {
        self.supernodes.len()
    }

    /// Number of values the supernodal layout stores: the dense panels,
    /// including the explicit zeros of relaxed amalgamation and the unused
    /// upper parts of the diagonal blocks.
    #[must_use]
    pub fn supernodal_values(&self) -> usize {
        self.supernodes.values_len()
    }

    /// Whether `a` has exactly the pattern this analysis was computed from
    /// (so the precomputed scatter map applies).
    pub(super) fn same_pattern(&self, a: &CscMatrix<f64>) -> bool {
        a.col_offsets() == self.a_colptr.as_slice() && a.row_indices() == self.a_rowidx.as_slice()
    }
}

/// `perm` refined by a post-order of the elimination tree of `P A Pᵀ`:
/// same fill, but every subtree becomes a contiguous range of columns, which
/// keeps the factor and solves cache friendly (and is what supernodes need).
fn postordered(a: &CscMatrix<f64>, perm: Vec<usize>) -> Vec<usize> {
    let iperm = invert(&perm);
    let (c_colptr, c_rowidx, _) = permuted_upper(a, &iperm);
    let parent = etree(&c_colptr, &c_rowidx);
    let post = postorder(&parent);
    post.iter().map(|&k| perm[k]).collect()
}

/// The nodes on the tree paths from `starts` to their roots (`parent` gives
/// [`NONE`] at a root), each once, increasing: where `L z = y` can be
/// non-zero when `y` is zero outside `starts` (Gilbert & Peierls), for the
/// elimination tree of columns or of supernodes.
pub(super) fn tree_reach(
    nodes: usize,
    starts: impl Iterator<Item = usize>,
    parent: impl Fn(usize) -> usize,
) -> Vec<usize> {
    let mut seen = vec![false; nodes];
    let mut reach = Vec::new();
    for start in starts {
        let mut k = start;
        while k != NONE && !seen[k] {
            seen[k] = true;
            reach.push(k);
            k = parent(k);
        }
    }
    reach.sort_unstable();
    reach
}

/// Inverse of a permutation.
pub(super) fn invert(perm: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; perm.len()];
    for (new, &old) in perm.iter().enumerate() {
        inv[old] = new;
    }
    inv
}

/// The upper triangle of `C = P A Pᵀ` from the lower triangle of `A`, with
/// sorted rows and every diagonal entry present (last in its column), plus
/// the slot in `C` of every stored entry of `A`.
///
/// Sorting is done by two counting sorts: the off-diagonal entries are first
/// bucketed by their row in `C`, then distributed to their columns in that
/// row order, which leaves every column sorted. `O(nnz(A) + n)`.
fn permuted_upper(a: &CscMatrix<f64>, iperm: &[usize]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let n = a.ncols();
    let offsets = a.col_offsets();
    let rows = a.row_indices();
    let mut a_to_c = vec![NONE; rows.len()];
    // Pass 1: count off-diagonals per row and per column of C.
    let mut row_count = vec![0usize; n + 1];
    let mut col_count = vec![0usize; n];
    for j in 0..n {
        for &i in &rows[offsets[j]..offsets[j + 1]] {
            if i > j {
                let (r, c) = min_max(iperm[i], iperm[j]);
                row_count[r + 1] += 1;
                col_count[c] += 1;
            }
        }
    }
    for r in 0..n {
        row_count[r + 1] += row_count[r];
    }
    // Bucket (column, source index) pairs by row of C.
    let mut by_row = vec![(0usize, 0usize); row_count[n]];
    let mut fill = row_count.clone();
    for j in 0..n {
        for (idx, &i) in rows.iter().enumerate().take(offsets[j + 1]).skip(offsets[j]) {
            if i > j {
                let (r, c) = min_max(iperm[i], iperm[j]);
                by_row[fill[r]] = (c, idx);
                fill[r] += 1;
            }
        }
    }
    // Column pointers of C: off-diagonals plus the diagonal.
    let mut c_colptr = vec![0usize; n + 1];
    for c in 0..n {
        c_colptr[c + 1] = c_colptr[c] + col_count[c] + 1;
    }
    let mut c_rowidx = vec![0usize; c_colptr[n]];
    let mut next: Vec<usize> = c_colptr[..n].to_vec();
    for r in 0..n {
        for &(c, idx) in &by_row[row_count[r]..row_count[r + 1]] {
            c_rowidx[next[c]] = r;
            a_to_c[idx] = next[c];
            next[c] += 1;
        }
    }
    for c in 0..n {
        let diag = c_colptr[c + 1] - 1;
        c_rowidx[diag] = c;
    }
    // Diagonal entries of A map to the diagonal slots.
    for j in 0..n {
        for (idx, &i) in rows.iter().enumerate().take(offsets[j + 1]).skip(offsets[j]) {
            if i == j {
                a_to_c[idx] = c_colptr[iperm[j] + 1] - 1;
            }
        }
    }
    (c_colptr, c_rowidx, a_to_c)
}

fn min_max(a: usize, b: usize) -> (usize, usize) {
    if a < b { (a, b) } else { (b, a) }
}

/// Elimination tree of the symmetric matrix whose upper triangle is given
/// (column `k` holds rows `i <= k`). `ancestor` is a path-compressed
/// shortcut to the current root of the subtree containing a node.
pub(super) fn etree(c_colptr: &[usize], c_rowidx: &[usize]) -> Vec<usize> {
    let n = c_colptr.len() - 1;
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &row in &c_rowidx[c_colptr[k]..c_colptr[k + 1]] {
            let mut i = row;
            while i != NONE && i < k {
                let up = ancestor[i];
                ancestor[i] = k;
                if up == NONE {
                    parent[i] = k;
                }
                i = up;
            }
        }
    }
    parent
}

/// A post-order of the forest `parent` (children before parents, each
/// subtree contiguous, children visited in increasing order); `post[new] =
/// old`.
pub(super) fn postorder(parent: &[usize]) -> Vec<usize> {
    let n = parent.len();
    // Child lists; inserting in decreasing order makes them increasing.
    let mut head = vec![NONE; n];
    let mut sibling = vec![NONE; n];
    for j in (0..n).rev() {
        let p = parent[j];
        if p != NONE {
            sibling[j] = head[p];
            head[p] = j;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in 0..n {
        if parent[root] != NONE {
            continue;
        }
        stack.push(root);
        while let Some(&top) = stack.last() {
            let child = head[top];
            if child == NONE {
                stack.pop();
                post.push(top);
            } else {
                head[top] = sibling[child];
                stack.push(child);
            }
        }
    }
    post
}

/// Column pointers and row indices of `L` by row-subtree traversal: row `k`
/// of `L` is the set of nodes on the tree paths from each `i < k` with
/// `C(i, k) ≠ 0` up to `k`. One pass counts, a second one fills; the rows of
/// each column come out in increasing order after the diagonal.
fn factor_pattern(c_colptr: &[usize], c_rowidx: &[usize], parent: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let n = parent.len();
    let mut mark = vec![NONE; n];
    let mut count = vec![1usize; n];
    for k in 0..n {
        mark[k] = k;
        for &i in &c_rowidx[c_colptr[k]..c_colptr[k + 1]] {
            let mut j = i;
            while mark[j] != k {
                mark[j] = k;
                count[j] += 1;
                j = parent[j];
            }
        }
    }
    let mut l_colptr = vec![0usize; n + 1];
    for j in 0..n {
        l_colptr[j + 1] = l_colptr[j] + count[j];
    }
    let mut l_rowidx = vec![0usize; l_colptr[n]];
    let mut next: Vec<usize> = l_colptr[..n].to_vec();
    mark.fill(NONE);
    for k in 0..n {
        mark[k] = k;
        for &i in &c_rowidx[c_colptr[k]..c_colptr[k + 1]] {
            let mut j = i;
            while mark[j] != k {
                mark[j] = k;
                l_rowidx[next[j]] = k;
                next[j] += 1;
                j = parent[j];
            }
        }
        // The diagonal is the first entry of its column.
        l_rowidx[next[k]] = k;
        next[k] += 1;
    }
    (l_colptr, l_rowidx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{SplitMix, grid_laplacian, symmetric};
    use proptest::prelude::*;

    /// Boolean dense Gaussian elimination of the pattern of `P A Pᵀ`: the
    /// reference for the pattern of `L`.
    fn dense_pattern_of_l(a: &CscMatrix<f64>, perm: &[usize]) -> Vec<Vec<bool>> {
        let n = a.ncols();
        let iperm = invert(perm);
        let mut m = vec![vec![false; n]; n];
        for (i, j, _) in a.triplet_iter() {
            if i >= j {
                let (r, c) = (iperm[i], iperm[j]);
                m[r.max(c)][r.min(c)] = true;
            }
        }
        for k in 0..n {
            m[k][k] = true;
            let below: Vec<usize> = (k + 1..n).filter(|&i| m[i][k]).collect();
            for (x, &i) in below.iter().enumerate() {
                for &j in &below[..x] {
                    m[i][j] = true;
                }
            }
        }
        m
    }

    fn random_pattern(n: usize, density: f64, seed: u64) -> CscMatrix<f64> {
        let mut rng = SplitMix(seed);
        let mut t = Vec::new();
        for j in 0..n {
            if rng.unit() < 0.9 {
                t.push((j, j, 1.0));
            }
            for i in j + 1..n {
                if rng.unit() < density {
                    t.push((i, j, 1.0));
                }
            }
        }
        symmetric(n, &t, seed.is_multiple_of(2))
    }

    fn check_against_dense(a: &CscMatrix<f64>, ordering: Ordering) -> Result<(), TestCaseError> {
        let s = SymbolicCholesky::new(a, ordering).expect("square");
        let n = s.n();
        let reference = dense_pattern_of_l(a, s.permutation());
        let mut total = 0;
        for j in 0..n {
            let expected: Vec<usize> = std::iter::once(j).chain((j + 1..n).filter(|&i| reference[i][j])).collect();
            prop_assert_eq!(s.column_pattern(j), expected.as_slice(), "column {}", j);
            prop_assert_eq!(s.column_count(j), expected.len());
            // The parent is the first off-diagonal row of the column.
            prop_assert_eq!(s.etree_parent(j), expected.get(1).copied());
            total += expected.len();
        }
        prop_assert_eq!(s.nnz_l(), total);
        Ok(())
    }

    proptest! {
        #[test]
        fn pattern_of_l_matches_dense_elimination(
            n in 0usize..50,
            density in 0.0f64..0.3,
            seed in any::<u64>(),
        ) {
            let a = random_pattern(n, density, seed);
            check_against_dense(&a, Ordering::Natural)?;
            check_against_dense(&a, Ordering::Amd)?;
        }

        #[test]
        fn amd_result_is_postordered(
            n in 0usize..80,
            density in 0.0f64..0.2,
            seed in any::<u64>(),
        ) {
            let a = random_pattern(n, density, seed);
            let s = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
            // In a post-order every subtree is the contiguous range ending
            // at its root: j - size(j) + 1 ..= j.
            let mut size = vec![1usize; n];
            for j in 0..n {
                if let Some(p) = s.etree_parent(j) {
                    prop_assert!(p > j);
                    size[p] += size[j];
                }
            }
            for j in 0..n {
                if let Some(p) = s.etree_parent(j) {
                    prop_assert!(p + 1 - size[p] <= j + 1 - size[j]);
                }
            }
            let mut first = vec![0usize; n];
            for j in 0..n {
                first[j] = j + 1 - size[j];
            }
            for j in 0..n {
                if let Some(p) = s.etree_parent(j) {
                    // j's range lies inside p's range.
                    prop_assert!(first[p] <= first[j] && j < p);
                }
            }
        }
    }

    #[test]
    fn not_square_is_rejected() {
        let a = CscMatrix::<f64>::zeros(3, 4);
        let err = SymbolicCholesky::new(&a, Ordering::Amd).expect_err("3 x 4");
        assert_eq!(err, CholeskyError::NotSquare { rows: 3, cols: 4 });
    }

    #[test]
    fn empty_matrix() {
        let a = CscMatrix::<f64>::zeros(0, 0);
        for ordering in [Ordering::Natural, Ordering::Amd] {
            let s = SymbolicCholesky::new(&a, ordering).expect("0 x 0 is square");
            assert_eq!((s.n(), s.nnz_l()), (0, 0));
            assert!(s.permutation().is_empty());
        }
    }

    #[test]
    fn lower_triangle_and_full_matrix_give_the_same_analysis() {
        let full = grid_laplacian(7, 5, 1.0);
        let lower = full.lower_triangle();
        for ordering in [Ordering::Natural, Ordering::Amd] {
            let a = SymbolicCholesky::new(&full, ordering).expect("square");
            let b = SymbolicCholesky::new(&lower, ordering).expect("square");
            assert_eq!(a.permutation(), b.permutation());
            assert_eq!(a.l_colptr, b.l_colptr);
            assert_eq!(a.l_rowidx, b.l_rowidx);
        }
    }

    #[test]
    fn etree_and_postorder_of_a_small_example() {
        // Arrow pointing down: column k of the upper triangle has rows 0..k
        // only for k = 4, so every node is a child of 4.
        let colptr = vec![0, 1, 2, 3, 4, 9];
        let rowidx = vec![0, 1, 2, 3, 0, 1, 2, 3, 4];
        let parent = etree(&colptr, &rowidx);
        assert_eq!(parent, vec![4, 4, 4, 4, NONE]);
        assert_eq!(postorder(&parent), vec![0, 1, 2, 3, 4]);
        // A chain 0 - 2 - 1 in upper-triangle form.
        let colptr = vec![0, 1, 2, 5];
        let rowidx = vec![0, 1, 0, 1, 2];
        let parent = etree(&colptr, &rowidx);
        assert_eq!(parent, vec![2, 2, NONE]);
        let parent = vec![2, NONE, 1];
        assert_eq!(postorder(&parent), vec![0, 2, 1]);
    }
}
