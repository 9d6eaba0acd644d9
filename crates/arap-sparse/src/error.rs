//! The error type shared by the symbolic analysis, the numeric factorisation
//! and the refactorisation.

use std::fmt;

/// Why a sparse Cholesky analysis or factorisation failed.
///
/// All indices are in the *original* numbering of the matrix the caller
/// passed in, never in the internal fill-reducing permuted numbering, so they
/// can be mapped straight back to mesh vertices or unknowns.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum CholeskyError {
    /// The matrix is not square, so it cannot be symmetric positive definite.
    NotSquare {
        /// Number of rows of the matrix.
        rows: usize,
        /// Number of columns of the matrix.
        cols: usize,
    },
    /// The matrix handed to a numeric factorisation does not have the
    /// dimension the [`SymbolicCholesky`](crate::SymbolicCholesky) was
    /// computed for.
    DimensionMismatch {
        /// Dimension of the analysed pattern.
        expected: usize,
        /// Dimension of the matrix that was passed.
        found: usize,
    },
    /// A pivot was zero, negative or not finite: the matrix is not
    /// (numerically) positive definite. `index` is the row/column of the
    /// original matrix whose pivot failed.
    NonPositivePivot {
        /// Original row/column index of the failed pivot.
        index: usize,
    },
    /// An entry of the lower triangle is NaN or infinite (in either part,
    /// for a complex matrix).
    NonFinite {
        /// Original row of the entry.
        row: usize,
        /// Original column of the entry.
        col: usize,
    },
    /// A refactorisation was given an entry (in the lower triangle) that is
    /// not part of the pattern the symbolic analysis was computed for.
    PatternMismatch {
        /// Original row of the offending entry.
        row: usize,
        /// Original column of the offending entry.
        col: usize,
    },
    /// A permutation passed to
    /// [`SymbolicCholesky::with_permutation`](crate::SymbolicCholesky::with_permutation)
    /// is not a permutation of `0..n`.
    InvalidPermutation {
        /// Length of the slice that was passed.
        len: usize,
        /// Dimension of the matrix.
        n: usize,
    },
    /// The factor (its pattern or its values, whose sizes the symbolic
    /// analysis gives before anything is allocated) needs more memory than
    /// the platform can provide: `bytes` in one allocation. On wasm32 one
    /// allocation is at most 2 GiB and all of memory 4 GiB.
    OutOfMemory {
        /// The size of the allocation that could not be made.
        bytes: u64,
    },
    /// Values given to
    /// [`CholeskyFactor::from_values`](crate::CholeskyFactor::from_values)
    /// are not as many as the symbolic analysis stores.
    ValueCount {
        /// The number of values the analysis and kind store.
        expected: usize,
        /// The number given.
        found: usize,
    },
    /// A value given to
    /// [`CholeskyFactor::from_values`](crate::CholeskyFactor::from_values)
    /// is NaN or infinite (a factor's values are all finite).
    NonFiniteValue {
        /// Its position among the values.
        index: usize,
    },
}

impl fmt::Display for CholeskyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NotSquare { rows, cols } => {
                write!(f, "Cholesky factorisation needs a square matrix, but this one is {rows} x {cols}")
            }
            Self::DimensionMismatch { expected, found } => write!(
                f,
                "the matrix is {found} x {found}, but the symbolic analysis was done for \
                 {expected} x {expected}"
            ),
            Self::NonPositivePivot { index } => write!(
                f,
                "the matrix is not positive definite: the pivot of row/column {index} is \
                 zero, negative or not finite"
            ),
            Self::NonFinite { row, col } => {
                write!(f, "the matrix entry at row {row}, column {col} is NaN or infinite")
            }
            Self::PatternMismatch { row, col } => write!(
                f,
                "the matrix has an entry at row {row}, column {col} that is not in the \
                 sparsity pattern the factorisation was analysed for"
            ),
            Self::OutOfMemory { bytes } => {
                #[allow(clippy::cast_precision_loss)] // a size in GB for a person
                let gigabytes = bytes as f64 / 1e9;
                write!(
                    f,
                    "the factorisation needs {gigabytes:.1} GB in one block of memory, more than this platform can provide"
                )
            }
            Self::ValueCount { expected, found } => {
                write!(f, "the factor has {found} values where its symbolic analysis stores {expected}")
            }
            Self::NonFiniteValue { index } => write!(f, "value {index} of the factor is NaN or infinite"),
            Self::InvalidPermutation { len, n } => {
                write!(f, "the ordering of length {len} is not a permutation of the {n} rows/columns of the matrix")
            }
        }
    }
}

impl std::error::Error for CholeskyError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_messages_name_the_indices() {
        let cases = [
            (CholeskyError::NotSquare { rows: 3, cols: 4 }, "3 x 4"),
            (CholeskyError::DimensionMismatch { expected: 5, found: 6 }, "analysis was done for 5 x 5"),
            (CholeskyError::NonPositivePivot { index: 7 }, "row/column 7"),
            (CholeskyError::NonFinite { row: 2, col: 1 }, "row 2, column 1 is NaN"),
            (CholeskyError::PatternMismatch { row: 9, col: 8 }, "row 9, column 8 that is not in the sparsity pattern"),
            (CholeskyError::InvalidPermutation { len: 3, n: 4 }, "length 3 is not a permutation of the 4"),
            (CholeskyError::OutOfMemory { bytes: 2_400_000_000 }, "needs 2.4 GB in one block"),
            (CholeskyError::ValueCount { expected: 10, found: 9 }, "9 values where its symbolic analysis stores 10"),
            (CholeskyError::NonFiniteValue { index: 4 }, "value 4 of the factor is NaN"),
        ];
        for (err, needle) in cases {
            let msg = err.to_string();
            assert!(msg.contains(needle), "{msg:?} should contain {needle:?}");
        }
        let boxed: Box<dyn std::error::Error> = Box::new(CholeskyError::NotSquare { rows: 1, cols: 2 });
        assert!(boxed.source().is_none());
    }
}
