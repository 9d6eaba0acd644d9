//! Assembly: the stored lower triangle of `A` scattered into `C = P A Pᵀ`,
//! with the checks every factorisation needs (size, finiteness, pattern).

use nalgebra_sparse::CscMatrix;

use crate::error::CholeskyError;
use crate::scalar::Scalar;
use crate::symbolic::SymbolicCholesky;
use crate::symbolic::tree::NONE;

/// Calls `add(slot, value)` for every stored entry of the lower triangle of
/// `a`: `slot` is its slot in the upper triangle of `C` (as analysed by `s`)
/// and `value` the entry of the *lower* triangle of `C` there, which is the
/// entry of `A` or, when the permutation moved it above the diagonal, its
/// conjugate. With exactly the analysed pattern the slots come from the
/// analysis' map; otherwise each entry is looked up in the analysed pattern.
///
/// # Errors
///
/// [`CholeskyError::NotSquare`] or [`CholeskyError::DimensionMismatch`] for
/// a matrix of the wrong shape, [`CholeskyError::NonFinite`] for a NaN or
/// infinite lower entry, [`CholeskyError::PatternMismatch`] for a lower
/// entry outside the analysed pattern (all in the original numbering).
pub(crate) fn scatter_lower<T: Scalar>(
    s: &SymbolicCholesky,
    a: &CscMatrix<T>,
    mut add: impl FnMut(usize, T),
) -> Result<(), CholeskyError> {
    let n = s.n;
    if a.nrows() != a.ncols() {
        return Err(CholeskyError::NotSquare { rows: a.nrows(), cols: a.ncols() });
    }
    if a.ncols() != n {
        return Err(CholeskyError::DimensionMismatch { expected: n, found: a.ncols() });
    }
    let (offsets, rows, values) = (a.col_offsets(), a.row_indices(), a.values());
    // The lower entry of C for a_ij (i >= j): a_ij itself unless the
    // permutation puts row i before column j (reals skip the test).
    let oriented = |i: usize, j: usize, v: T| if T::IS_REAL || s.iperm[i] >= s.iperm[j] { v } else { v.conj() };
    if s.same_pattern(a) {
        for j in 0..n {
            for idx in offsets[j]..offsets[j + 1] {
                let slot = s.a_to_c[idx];
                if slot == NONE {
                    continue;
                }
                let v = values[idx];
                if !v.is_finite() {
                    return Err(CholeskyError::NonFinite { row: rows[idx], col: j });
                }
                add(slot, if T::IS_REAL { v } else { oriented(rows[idx], j, v) });
            }
        }
    } else {
        for j in 0..n {
            for idx in offsets[j]..offsets[j + 1] {
                let i = rows[idx];
                if i < j {
                    continue;
                }
                let v = values[idx];
                if !v.is_finite() {
                    return Err(CholeskyError::NonFinite { row: i, col: j });
                }
                let (pi, pj) = (s.iperm[i], s.iperm[j]);
                let (r, c) = if pi < pj { (pi, pj) } else { (pj, pi) };
                let start = s.c_colptr[c];
                match s.c_rowidx[start..s.c_colptr[c + 1]].binary_search(&r) {
                    Ok(pos) => add(start + pos, oriented(i, j, v)),
                    Err(_) => return Err(CholeskyError::PatternMismatch { row: i, col: j }),
                }
            }
        }
    }
    Ok(())
}
