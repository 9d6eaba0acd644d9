//! Sparse Cholesky factorisation of symmetric positive definite matrices.
//!
//! The ARAP solver factors its (constant) system matrices once and then
//! solves with new right-hand sides every frame, so the work is split in
//! three stages that can be reused independently:
//!
//! 1. [`SymbolicCholesky::new`]: a fill-reducing [`Ordering`] (approximate
//!    minimum degree by default, or [`Ordering::BlockAmd`] for matrices made
//!    of small dense blocks), the elimination tree, the exact pattern of `L`
//!    and its supernodes. Depends on the sparsity pattern only.
//!    [`SymbolicCholesky::with_permutation`] takes an ordering computed
//!    elsewhere, such as the geometric [`nested_dissection`] of a mesh.
//! 2. [`CholeskyFactor::new`] / [`CholeskyFactor::refactor`]: the numeric
//!    values of `L` with `P A Pᵀ = L Lᵀ`, reusing all buffers on
//!    refactorisation. [`FactorKind`] selects a simplicial up-looking
//!    factorisation or a supernodal left-looking one with dense panels
//!    (what [`FactorKind::Auto`] picks for mesh matrices).
//! 3. [`CholeskyFactor::solve_in_place`]: forward and backward substitution
//!    for any number of right-hand sides in one pass over `L` each, without
//!    allocating once the caller's scratch buffer has grown.
//!
//! # Conventions
//!
//! * The input is a square, symmetric [`CscMatrix<f64>`](nalgebra_sparse::CscMatrix).
//!   **Only the entries with `row >= col` (the lower triangle, diagonal
//!   included) are read.** The caller may therefore pass the full symmetric
//!   matrix or just its lower triangle; the upper triangle is ignored, never
//!   checked for symmetry, finiteness or pattern.
//! * Duplicate entries are **summed** if they reach the factorisation. (A
//!   `CscMatrix` cannot hold duplicates in the first place: nalgebra-sparse
//!   rejects them on construction, and converting from a `CooMatrix` sums
//!   them.)
//! * Explicitly stored zeros are structural non-zeros: they are part of the
//!   analysed pattern, so a later refactorisation may make them non-zero.
//! * The permutation is stored as `perm[new] = old`, and the factorisation
//!   is `A = Pᵀ L Lᵀ P` where `(P x)[new] = x[perm[new]]`.
//! * All indices in [`CholeskyError`] refer to the original numbering.
//! * Right-hand sides are column-major `n x nrhs` slices.
//!
//! ```
//! use arap_sparse::{CholeskyFactor, Ordering};
//! use nalgebra_sparse::{CooMatrix, CscMatrix};
//!
//! // The 1D Laplacian with a unit shift: tridiagonal (-1, 3, -1).
//! let n = 5;
//! let mut coo = CooMatrix::new(n, n);
//! for i in 0..n {
//!     coo.push(i, i, 3.0);
//!     if i + 1 < n {
//!         coo.push(i + 1, i, -1.0); // lower triangle only is enough
//!     }
//! }
//! let a = CscMatrix::from(&coo);
//! let factor = CholeskyFactor::factor(&a, Ordering::Amd)?;
//! let b = vec![1.0; n];
//! let x = factor.solve(&b, 1);
//! // Check row 2: -x1 + 3 x2 - x3 = 1.
//! assert!((-x[1] + 3.0 * x[2] - x[3] - 1.0).abs() < 1e-12);
//! # Ok::<(), arap_sparse::CholeskyError>(())
//! ```

// Three measured exceptions say `#[allow(unsafe_code)]`: the solves'
// prefetch hint, the AVX2 + FMA build of the supernodal kernels and the
// huge-page advice for large factors (Linux).
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[cfg(any(test, feature = "bench-support"))]
pub mod bench_support;
mod dissection;
mod error;
mod hermitian;
#[cfg(target_arch = "x86_64")]
mod isa;
mod numeric;
mod ordering;
mod pages;
mod parallel;
mod prefetch;
mod scalar;
mod solve;
mod supernodal;
mod symbolic;
pub mod threads;

#[cfg(test)]
mod test_util;

pub use dissection::nested_dissection;
pub use error::CholeskyError;
pub use hermitian::{HermitianFactor, real_pattern};
pub use numeric::{AUTO_SUPERNODE_WIDTH, CholeskyFactor, FactorKind};
pub use ordering::Ordering;
pub use symbolic::SymbolicCholesky;
