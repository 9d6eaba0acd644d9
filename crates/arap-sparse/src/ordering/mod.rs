//! Fill-reducing orderings.
//!
//! Factoring `A = L Lᵀ` creates *fill*: entries of `L` that are zero in `A`.
//! How much depends entirely on the order in which the unknowns are
//! eliminated. Eliminating vertex `v` of the graph of `A` connects all its
//! not-yet-eliminated neighbours into a clique, so a good heuristic is to
//! always eliminate the vertex with the fewest neighbours next (*minimum
//! degree*, [`amd`]). On a 2D mesh Laplacian the natural (row-by-row) order
//! costs `O(n^1.5)` entries in `L`, minimum degree orders get close to the
//! `O(n log n)` of nested dissection.
//!
//! Matrices made of small dense blocks (several unknowns per mesh vertex)
//! are ordered on their graph of blocks ([`graph`]), which is smaller and
//! keeps the unknowns of a vertex together.
//!
//! The resulting order is post-ordered along the elimination tree by
//! [`SymbolicCholesky`](crate::SymbolicCholesky), which changes neither the
//! fill nor the flop count but makes the columns of each subtree contiguous.

pub(crate) mod amd;
pub(crate) mod graph;

use nalgebra_sparse::CscMatrix;
use nalgebra_sparse::pattern::SparsityPattern;

use self::amd::amd;
use self::graph::{block_adjacency, expand_blocks, lower_adjacency};

/// Which fill-reducing ordering a [`SymbolicCholesky`](crate::SymbolicCholesky)
/// uses. For the geometric ordering of a mesh's matrix, see
/// [`nested_dissection`](crate::nested_dissection).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum Ordering {
    /// Keep the order of the input matrix (`permutation()[i] == i`).
    /// Useful when the caller already ordered the unknowns, and for testing.
    Natural,
    /// Approximate minimum degree (Amestoy, Davis, Duff), followed by an
    /// elimination-tree post-order. The right choice for mesh matrices.
    #[default]
    Amd,
    /// Approximate minimum degree on the graph of `block x block` blocks:
    /// unknowns `block * v .. block * v + block` form node `v` of a
    /// compressed graph (two nodes are adjacent if any of their unknowns
    /// are), which is ordered with AMD; every node is then expanded to its
    /// unknowns, consecutively. For the step-1 ARAP matrix (unknowns
    /// `x0, y0, x1, y1, ...`) use `block: 2`. If the dimension is not a
    /// multiple of `block`, the last node is smaller. `block: 0` or `1` is
    /// plain [`Ordering::Amd`]. Followed by an elimination-tree post-order.
    BlockAmd {
        /// Number of consecutive unknowns per node.
        block: usize,
    },
}

impl Ordering {
    /// The permutation `perm[new] = old` of this ordering for the pattern of
    /// the square matrix `a` (only the positions of the lower triangle are
    /// read; the values, real or complex, are not), before the
    /// elimination-tree post-order that
    /// [`SymbolicCholesky::new`](crate::SymbolicCholesky::new) adds. Useful
    /// to share one ordering between matrices of the same pattern, with
    /// [`SymbolicCholesky::with_permutation`](crate::SymbolicCholesky::with_permutation).
    ///
    /// # Panics
    ///
    /// If `a` is not square.
    #[must_use]
    pub fn permutation<T>(self, a: &CscMatrix<T>) -> Vec<usize> {
        assert_eq!(a.nrows(), a.ncols(), "an ordering needs a square matrix");
        self.compute(a.pattern())
    }

    /// The permutation `perm[new] = old` for the (square) pattern `a` of a
    /// compressed-column matrix.
    pub(crate) fn compute(self, a: &SparsityPattern) -> Vec<usize> {
        match self {
            Self::Natural => (0..a.major_dim()).collect(),
            Self::Amd | Self::BlockAmd { block: 0 | 1 } => amd(lower_adjacency(a)),
            Self::BlockAmd { block } => expand_blocks(&amd(block_adjacency(a, block)), block, a.major_dim()),
        }
    }
}
