//! Symbolic analysis: everything about `L` that depends only on the
//! sparsity pattern of `A`.
//!
//! With the fill-reducing permutation `P` (see [`Ordering`]) we factor
//! `C = P A Pᵀ = L Lᵀ` (`L Lᴴ` for a Hermitian `A`). The analysis orders
//! the unknowns, computes the elimination tree and the exact pattern of `L`
//! ([`tree`]) and lays `L` out in supernodes ([`supernodes`]).
//!
//! It also keeps the pattern of the upper triangle of `C` together with,
//! for every stored entry of `A`, the slot it goes to in `C`. A numeric
//! factorisation of a matrix with exactly the analysed pattern then
//! assembles `C` with one indexed pass and no searching.

pub(crate) mod supernodes;
pub(crate) mod tree;

use std::sync::OnceLock;

use nalgebra_sparse::CscMatrix;
use nalgebra_sparse::pattern::SparsityPattern;

use self::supernodes::Supernodes;
use self::tree::{NONE, etree, factor_pattern, invert, postorder};
use crate::error::CholeskyError;
use crate::ordering::Ordering;

/// The pattern-only part of a sparse Cholesky factorisation
/// `A = Pᵀ L Lᵀ P`: the fill-reducing permutation, the elimination tree, the
/// column counts and the row indices of `L`.
///
/// One analysis can be shared (it is usually wrapped in an
/// [`Arc`](std::sync::Arc)) by any number of
/// [`CholeskyFactor`](crate::CholeskyFactor)s of matrices with the same
/// pattern, or a subset of it, real or complex.
#[derive(Clone)]
pub struct SymbolicCholesky {
    pub(crate) n: usize,
    /// `perm[new] = old`.
    pub(crate) perm: Vec<usize>,
    /// `iperm[old] = new`.
    pub(crate) iperm: Vec<usize>,
    /// Elimination tree of `C`, `NONE` for roots.
    pub(crate) parent: Vec<usize>,
    /// Column pointers of `L` (length `n + 1`).
    pub(crate) l_colptr: Vec<usize>,
    /// Row indices of `L`, per column: the diagonal first, then increasing.
    /// Only the simplicial layout reads them (the supernodes keep their own
    /// compressed rows), and they are the analysis's largest part (a
    /// million-vertex ARAP mesh's step-1 pattern takes 1.1 GB): kept when
    /// [`FactorKind::Auto`](crate::FactorKind::Auto) would pick the
    /// simplicial layout, else made again when first asked for (see
    /// [`SymbolicCholesky::l_rowidx`]).
    l_rowidx: OnceLock<Vec<usize>>,
    /// Upper triangle of `C = P A Pᵀ`, rows sorted, the diagonal always
    /// present (and last in its column).
    pub(crate) c_colptr: Vec<usize>,
    pub(crate) c_rowidx: Vec<usize>,
    /// The pattern of `A` as analysed, to recognise it on refactorisation.
    pub(crate) a_colptr: Vec<usize>,
    pub(crate) a_rowidx: Vec<usize>,
    /// For every stored entry of `A`, its slot in `C` (`NONE` for the
    /// ignored upper-triangle entries).
    pub(crate) a_to_c: Vec<usize>,
    /// The supernodal layout of `L` (relaxed supernodes).
    pub(crate) supernodes: Supernodes,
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

/// The average number of columns per supernode from which
/// [`FactorKind::Auto`](crate::FactorKind::Auto) picks the supernodal
/// layout (here, because the analysis keeps the rows of `L` only for a
/// factor that will be simplicial).
pub const AUTO_SUPERNODE_WIDTH: f64 = 3.0;

/// Whether [`FactorKind::Auto`](crate::FactorKind::Auto) picks the
/// supernodal layout for `n` columns in `supernodes` supernodes.
pub(crate) fn picks_supernodal(n: usize, supernodes: usize) -> bool {
    #[allow(clippy::cast_precision_loss)]
    let wide = n as f64 >= AUTO_SUPERNODE_WIDTH * supernodes as f64;
    supernodes > 0 && wide
}
impl SymbolicCholesky {
    /// Analyse the pattern of the square matrix `a` with the given ordering.
    ///
    /// Only the positions of the entries with `row >= col` are looked at; the
    /// values (of any type: the pattern of a complex matrix is analysed the
    /// same way) are ignored, and an explicitly stored zero counts as a
    /// non-zero. A missing diagonal entry is allowed here, the numeric
    /// factorisation will then report a non-positive pivot.
    ///
    /// # Errors
    ///
    /// [`CholeskyError::NotSquare`] if `a` is not square,
    /// [`CholeskyError::OutOfMemory`] if the pattern of `L` does not fit in
    /// memory.
    pub fn new<T>(a: &CscMatrix<T>, ordering: Ordering) -> Result<Self, CholeskyError> {
        let pattern = square_pattern(a)?;
        let perm = ordering.compute(pattern);
        if ordering == Ordering::Natural {
            Self::analyse(pattern, perm)
        } else {
            Self::analyse(pattern, postordered(pattern, perm))
        }
    }

    /// Analyse the pattern of the square matrix `a` with a fill-reducing
    /// permutation computed elsewhere (`perm[new] = old`), for example by
    /// [`nested_dissection`](crate::nested_dissection) or one shared between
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
    /// of `0..n`, [`CholeskyError::OutOfMemory`] as for [`SymbolicCholesky::new`].
    pub fn with_permutation<T>(a: &CscMatrix<T>, perm: &[usize]) -> Result<Self, CholeskyError> {
        let pattern = square_pattern(a)?;
        let n = pattern.major_dim();
        let mut seen = vec![false; n];
        let valid = perm.len() == n && perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true));
        if !valid {
            return Err(CholeskyError::InvalidPermutation { len: perm.len(), n });
        }
        Self::analyse(pattern, postordered(pattern, perm.to_vec()))
    }

    /// The analysis for the final permutation `perm`.
    fn analyse(a: &SparsityPattern, perm: Vec<usize>) -> Result<Self, CholeskyError> {
        let n = a.major_dim();
        let iperm = invert(&perm);
        let (c_colptr, c_rowidx, a_to_c) = permuted_upper(a, &iperm);
        let parent = etree(&c_colptr, &c_rowidx);
        let (l_colptr, l_rowidx) = factor_pattern(&c_colptr, &c_rowidx, &parent)?;
        let supernodes = Supernodes::new(&parent, &l_colptr, &l_rowidx, &c_colptr, &c_rowidx)?;
        let l_rowidx = if picks_supernodal(n, supernodes.len()) {
            drop(l_rowidx);
            OnceLock::new()
        } else {
            OnceLock::from(l_rowidx)
        };
        Ok(Self {
            n,
            perm,
            iperm,
            parent,
            l_colptr,
            l_rowidx,
            c_colptr,
            c_rowidx,
            a_colptr: a.major_offsets().to_vec(),
            a_rowidx: a.minor_indices().to_vec(),
            a_to_c,
            supernodes,
        })
    }

    /// Dimension of the analysed matrix.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries of `L`, diagonal included.
    #[must_use]
    pub fn nnz_l(&self) -> usize {
        self.l_colptr[self.n]
    }

    /// The row indices of `L` (see the field), made again from the
    /// elimination tree if they were not kept.
    ///
    /// # Errors
    /// [`CholeskyError::OutOfMemory`] when they do not fit in memory.
    pub(crate) fn l_rowidx(&self) -> Result<&[usize], CholeskyError> {
        if let Some(rows) = self.l_rowidx.get() {
            return Ok(rows);
        }
        let (_, rows) = factor_pattern(&self.c_colptr, &self.c_rowidx, &self.parent)?;
        Ok(self.l_rowidx.get_or_init(|| rows))
    }

    /// The row indices of `L` once [`SymbolicCholesky::l_rowidx`] has made
    /// them, as every simplicial factor's construction does.
    ///
    /// # Panics
    /// If they were never made (a bug).
    pub(crate) fn made_l_rowidx(&self) -> &[usize] {
        self.l_rowidx.get().expect("a simplicial factor makes the pattern of L when it is built")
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
    /// `j` first, then the others in increasing order. For a matrix whose
    /// factor is supernodal the analysis does not keep them (they are its
    /// largest part): the first call makes them again, in about the time of
    /// the analysis.
    ///
    /// # Panics
    ///
    /// If `j >= n()`, or if the pattern of `L` does not fit in memory (see
    /// [`SymbolicCholesky::factor_bytes`] for a size known beforehand).
    #[must_use]
    pub fn column_pattern(&self, j: usize) -> &[usize] {
        let rows = self.l_rowidx().unwrap_or_else(|e| panic!("the pattern of L: {e}"));
        &rows[self.l_colptr[j]..self.l_colptr[j + 1]]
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

    /// The bytes the numeric factor's values take for scalars of type `T`,
    /// known before they are allocated: the supernodal panels (the larger
    /// of the two layouts, see [`supernodal_values`](Self::supernodal_values)).
    /// With the analysis's own pattern (about `nnz_l` indices) this is what
    /// a [`CholeskyFactor`](crate::CholeskyFactor) holds.
    #[must_use]
    pub fn factor_bytes<T>(&self) -> u64 {
        crate::memory::bytes_of::<T>(self.supernodes.values_len().max(self.nnz_l()))
    }

    /// Whether `a` has exactly the pattern this analysis was computed from
    /// (so the precomputed scatter map applies).
    pub(crate) fn same_pattern<T>(&self, a: &CscMatrix<T>) -> bool {
        a.col_offsets() == self.a_colptr.as_slice() && a.row_indices() == self.a_rowidx.as_slice()
    }
}

/// The pattern of `a`, which must be square.
fn square_pattern<T>(a: &CscMatrix<T>) -> Result<&SparsityPattern, CholeskyError> {
    if a.nrows() == a.ncols() {
        Ok(a.pattern())
    } else {
        Err(CholeskyError::NotSquare { rows: a.nrows(), cols: a.ncols() })
    }
}

/// `perm` refined by a post-order of the elimination tree of `P A Pᵀ`:
/// same fill, but every subtree becomes a contiguous range of columns, which
/// keeps the factor and solves cache friendly (and is what supernodes need).
fn postordered(a: &SparsityPattern, perm: Vec<usize>) -> Vec<usize> {
    let iperm = invert(&perm);
    let (c_colptr, c_rowidx, _) = permuted_upper(a, &iperm);
    let parent = etree(&c_colptr, &c_rowidx);
    let post = postorder(&parent);
    post.iter().map(|&k| perm[k]).collect()
}

/// The upper triangle of `C = P A Pᵀ` from the lower triangle of `A`, with
/// sorted rows and every diagonal entry present (last in its column), plus
/// the slot in `C` of every stored entry of `A`.
///
/// Sorting is done by two counting sorts: the off-diagonal entries are first
/// bucketed by their row in `C`, then distributed to their columns in that
/// row order, which leaves every column sorted. `O(nnz(A) + n)`.
fn permuted_upper(a: &SparsityPattern, iperm: &[usize]) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let n = a.major_dim();
    let offsets = a.major_offsets();
    let rows = a.minor_indices();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{SplitMix, TestMesh, arap_like_complex, grid_laplacian, symmetric};
    use crate::{CholeskyFactor, FactorKind};
    use nalgebra::Complex;
    use proptest::prelude::*;
    use std::sync::Arc;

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

    /// A supernodal analysis drops the rows of `L` and makes them again
    /// when asked: the same pattern, and a simplicial factor of it solves
    /// as the supernodal one does.
    #[test]
    fn a_supernodal_analysis_makes_the_rows_of_l_again() {
        // The step-1 stencil of a disk: wide supernodes.
        let a = arap_like_complex(&TestMesh::disk(1.0, 24), 1e-3, 3);
        let s = Arc::new(SymbolicCholesky::new(&a, Ordering::Amd).expect("square"));
        assert!(picks_supernodal(s.n(), s.supernodes.len()), "the disk is supernodal");
        assert!(s.l_rowidx.get().is_none(), "the rows are not kept");
        let supernodal = CholeskyFactor::new(Arc::clone(&s), &a).expect("HPD");
        assert_eq!(supernodal.kind(), FactorKind::Supernodal);
        assert!(s.l_rowidx.get().is_none(), "a supernodal factor does not need them");
        let simplicial = CholeskyFactor::with_kind(Arc::clone(&s), &a, FactorKind::Simplicial).expect("HPD");
        // The rows made again are L's pattern: column by column, the
        // diagonal first, then increasing, and as many as the counts say.
        let rows = s.made_l_rowidx();
        assert_eq!(rows.len(), s.nnz_l());
        for j in 0..s.n() {
            let column = s.column_pattern(j);
            assert_eq!(column.len(), s.column_count(j));
            assert_eq!(column[0], j);
            assert!(column.windows(2).all(|w| w[0] < w[1]), "column {j}");
            assert_eq!(s.etree_parent(j), column.get(1).copied());
        }
        // And the simplicial factor on them solves as the supernodal one.
        let b: Vec<Complex<f64>> =
            (0..a.ncols()).map(|i| Complex::new((i % 13) as f64 - 6.0, (i % 5) as f64)).collect();
        let (x, y) = (supernodal.solve(&b, 1), simplicial.solve(&b, 1));
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.norm()));
        assert!(scale > 0.0);
        assert!(x.iter().zip(&y).all(|(u, v)| (u - v).norm() <= 1e-10 * scale));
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
            assert_eq!(a.l_rowidx(), b.l_rowidx());
        }
    }
}
