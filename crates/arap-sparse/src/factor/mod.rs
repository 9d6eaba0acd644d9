//! The numeric factor `P A Pᵀ = L Lᴴ` and its solves ([`solve`]), for real
//! symmetric (`f64`, `Lᴴ = Lᵀ`) and complex Hermitian (`Complex<f64>`)
//! positive definite matrices alike.
//!
//! A factor keeps its work buffers: a refactorisation (new values, same
//! pattern) and the solves allocate nothing once warmed up. A failing pivot
//! is reported with its index in the original numbering, which is the
//! natural diagnosis for "this unknown is not constrained".

mod solve;

use std::sync::Arc;

use nalgebra_sparse::CscMatrix;

use crate::assembly::scatter_lower;
use crate::error::CholeskyError;
use crate::memory::try_filled;
use crate::ordering::Ordering;
use crate::pages::values_buffer;
use crate::scalar::Scalar;
use crate::simplicial::UpLooking;
use crate::supernodal::factor::{SuperWork, factorize};
pub use crate::symbolic::AUTO_SUPERNODE_WIDTH;
use crate::symbolic::SymbolicCholesky;
use crate::symbolic::picks_supernodal;
use crate::tree_split::TreeSplit;

/// How a [`CholeskyFactor`] computes and stores `L`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum FactorKind {
    /// Supernodal when the supernodes are wide enough to pay off (on
    /// average at least [`AUTO_SUPERNODE_WIDTH`] columns), simplicial
    /// otherwise.
    #[default]
    Auto,
    /// One sparse column at a time, up-looking (the reference path).
    Simplicial,
    /// Dense panels of supernodes, left-looking. Much faster on mesh
    /// matrices, for both the factorisation and the solves, and the only
    /// kind whose solves can use several threads.
    Supernodal,
}

/// A numeric sparse Cholesky factor `A = Pᵀ L Lᴴ P` of a symmetric
/// (`T = f64`) or Hermitian (`T = Complex<f64>`) positive definite matrix.
///
/// Built from a shared [`SymbolicCholesky`] ([`new`](Self::new),
/// [`with_kind`](Self::with_kind)) or in one go ([`factor`](Self::factor));
/// [`refactor`](Self::refactor) takes new values of the same pattern. The
/// factor keeps its work buffers, so refactorisations and the solves do not
/// allocate once warmed up.
#[derive(Clone)]
pub struct CholeskyFactor<T: Scalar = f64> {
    pub(crate) symbolic: Arc<SymbolicCholesky>,
    /// Values of `L`: in the column layout of the symbolic analysis
    /// (simplicial), or the supernodal panels packed for the solves.
    pub(crate) values: Vec<T>,
    /// `Simplicial` or `Supernodal`, never `Auto`.
    kind: FactorKind,
    /// `false` after a failed (re)factorisation: the values are garbage.
    valid: bool,
    /// How the solves share out the tree between threads (`None`: one thread).
    pub(crate) split: Option<TreeSplit>,
    /// How the factorisations share it out (`None`: one thread).
    /// (Boxed: a factor is held by value in large enums of the deformer.)
    pub(crate) factor_split: Option<Box<TreeSplit>>,
    work: Workspace<T>,
}

/// Reusable buffers of the numeric factorisation.
#[derive(Debug, Clone)]
enum Workspace<T> {
    Simplicial {
        /// Values of `C = P A Pᵀ` per slot of its analysed upper triangle
        /// (the lower entry: see `scatter_lower`).
        c_values: Vec<T>,
        up: UpLooking<T>,
    },
    Supernodal(SuperWork<T>),
}

impl<T: Scalar> std::fmt::Debug for CholeskyFactor<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CholeskyFactor")
            .field("n", &self.n())
            .field("nnz_l", &self.nnz_l())
            .field("kind", &self.kind)
            .field("valid", &self.valid)
            .field("threads", &self.threads())
            .finish_non_exhaustive()
    }
}

impl<T: Scalar> CholeskyFactor<T> {
    /// Factor `a` using a precomputed symbolic analysis, with the
    /// [`FactorKind::Auto`] choice of layout.
    ///
    /// `a` must have the pattern `symbolic` was computed for, or a subset of
    /// it. Only its lower triangle (`row >= col`) is read; for a complex `a`
    /// the upper triangle is implied by `a_ji = conj(a_ij)`. With exactly the
    /// analysed pattern the assembly is a single indexed pass; otherwise
    /// each entry is looked up in the analysed pattern.
    ///
    /// # Errors
    ///
    /// * [`CholeskyError::NotSquare`] / [`CholeskyError::DimensionMismatch`]
    ///   if `a` is not square or not of the analysed size,
    /// * [`CholeskyError::NonFinite`] for a NaN or infinite lower entry,
    /// * [`CholeskyError::PatternMismatch`] for a lower entry outside the
    ///   analysed pattern,
    /// * [`CholeskyError::NonPositivePivot`] if `a` is not positive definite,
    /// * [`CholeskyError::OutOfMemory`] if the factor's values do not fit in
    ///   memory (their size is [`SymbolicCholesky::factor_bytes`]).
    pub fn new(symbolic: impl Into<Arc<SymbolicCholesky>>, a: &CscMatrix<T>) -> Result<Self, CholeskyError> {
        Self::with_kind(symbolic, a, FactorKind::Auto)
    }

    /// As [`CholeskyFactor::new`], with the choice of the simplicial or the
    /// supernodal factorisation. Both give the same factor up to rounding.
    ///
    /// # Errors
    ///
    /// As [`CholeskyFactor::new`].
    pub fn with_kind(
        symbolic: impl Into<Arc<SymbolicCholesky>>,
        a: &CscMatrix<T>,
        kind: FactorKind,
    ) -> Result<Self, CholeskyError> {
        Self::with_threads(symbolic, a, kind, 1)
    }

    /// As [`CholeskyFactor::with_kind`], factored and solved on up to
    /// `threads` threads (see [`set_threads`](Self::set_threads)): a
    /// supernodal factor shares out disjoint subtrees of its elimination
    /// tree as the solves do, then factors the supernodes above them. The
    /// factor agrees with one thread's to rounding (the updates of those
    /// top supernodes are summed in another order), and is the same for
    /// the same number of threads.
    ///
    /// # Errors
    ///
    /// As [`CholeskyFactor::new`].
    pub fn with_threads(
        symbolic: impl Into<Arc<SymbolicCholesky>>,
        a: &CscMatrix<T>,
        kind: FactorKind,
        threads: usize,
    ) -> Result<Self, CholeskyError> {
        let mut factor = Self::empty(symbolic.into(), kind, true)?;
        factor.set_threads(threads);
        if factor.kind == FactorKind::Simplicial {
            factor.values.resize(factor.symbolic.nnz_l(), T::default());
        }
        factor.refactor(a)?;
        Ok(factor)
    }

    /// A factor of `symbolic`'s layout `kind` (`Auto` resolved) with its
    /// work buffers and no values yet (`with_room`: room for the largest
    /// layout).
    fn empty(symbolic: Arc<SymbolicCholesky>, kind: FactorKind, with_room: bool) -> Result<Self, CholeskyError> {
        let (n, ns) = (symbolic.n(), symbolic.supernodes.len());
        let kind = Self::resolved_kind(&symbolic, kind);
        let (room, work) = if kind == FactorKind::Supernodal {
            // `refactor` fills the panels each time.
            (symbolic.supernodes.values_len(), Workspace::Supernodal(SuperWork::new(n, ns)))
        } else {
            // Made here, once, if the analysis did not keep them: the solves read them.
            symbolic.l_rowidx()?;
            let c_values = try_filled(symbolic.c_rowidx.len(), T::default())?;
            (symbolic.nnz_l(), Workspace::Simplicial { c_values, up: UpLooking::new(n) })
        };
        let values = if with_room { values_buffer(room)? } else { Vec::new() };
        Ok(Self { values, kind, valid: false, split: None, factor_split: None, work, symbolic })
    }

    /// A factor from the [`values`](Self::values) (taken, not copied) of an earlier one with the
    /// same symbolic analysis (the same matrix pattern and
    /// [`permutation`](SymbolicCholesky::permutation)) and the same
    /// [`kind`](Self::kind): what a saved factor is read back with, with no
    /// factorisation. It solves exactly as the earlier one did, bit for bit.
    /// The solves use one thread until [`set_threads`](Self::set_threads).
    ///
    /// The values are checked for their number and for being finite, which
    /// is all the solves need to run; they are not checked to be a factor of
    /// any particular matrix (a checksum around them is the caller's).
    ///
    /// # Errors
    ///
    /// * [`CholeskyError::ValueCount`] if `values` does not have the length
    ///   this analysis and kind store,
    /// * [`CholeskyError::NonFiniteValue`] for a NaN or infinite value,
    /// * [`CholeskyError::OutOfMemory`] as for [`CholeskyFactor::new`].
    pub fn from_values(
        symbolic: impl Into<Arc<SymbolicCholesky>>,
        kind: FactorKind,
        values: Vec<T>,
    ) -> Result<Self, CholeskyError> {
        let symbolic = symbolic.into();
        let expected = match Self::resolved_kind(&symbolic, kind) {
            FactorKind::Supernodal => symbolic.supernodes.packed[symbolic.supernodes.len()],
            _ => symbolic.nnz_l(),
        };
        if values.len() != expected {
            return Err(CholeskyError::ValueCount { expected, found: values.len() });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(CholeskyError::NonFiniteValue { index });
        }
        let mut factor = Self::empty(symbolic, kind, false)?;
        // A later `refactor` grows them to the panel layout again.
        factor.values = values;
        factor.valid = true;
        Ok(factor)
    }

    /// `kind` with [`FactorKind::Auto`] resolved for `symbolic`.
    fn resolved_kind(symbolic: &SymbolicCholesky, kind: FactorKind) -> FactorKind {
        match kind {
            FactorKind::Auto if picks_supernodal(symbolic.n(), symbolic.supernodes.len()) => FactorKind::Supernodal,
            FactorKind::Auto => FactorKind::Simplicial,
            other => other,
        }
    }

    /// The values of `L` in the layout the solves read (the simplicial
    /// columns, or the supernodal panels packed for the solves): what
    /// [`CholeskyFactor::from_values`] takes back.
    ///
    /// # Panics
    /// If the last (re)factorisation failed (the values are garbage).
    #[must_use]
    pub fn values(&self) -> &[T] {
        assert!(self.valid, "values of a Cholesky factor whose last factorisation failed");
        &self.values
    }

    /// Analyse and factor `a` in one go.
    ///
    /// # Errors
    ///
    /// As [`SymbolicCholesky::new`] and [`CholeskyFactor::new`].
    pub fn factor(a: &CscMatrix<T>, ordering: Ordering) -> Result<Self, CholeskyError> {
        let symbolic = SymbolicCholesky::new(a, ordering)?;
        Self::new(symbolic, a)
    }

    /// Recompute the factor for new values, reusing the analysis and all
    /// buffers (no allocation).
    ///
    /// `a` must have the analysed pattern or a subset of it.
    ///
    /// # Errors
    ///
    /// As [`CholeskyFactor::new`]. After an error the factor holds no valid
    /// values and the solves panic until a later `refactor` succeeds.
    pub fn refactor(&mut self, a: &CscMatrix<T>) -> Result<(), CholeskyError> {
        self.valid = false;
        let s = &*self.symbolic;
        match &mut self.work {
            Workspace::Supernodal(work) => {
                let sn = &s.supernodes;
                // The last factorisation left the values packed (shorter,
                // and the room of the panels given back).
                self.values.clear();
                let room = sn.values_len();
                self.values
                    .try_reserve_exact(room)
                    .map_err(|_| CholeskyError::OutOfMemory { bytes: crate::memory::bytes_of::<T>(room) })?;
                // The fill below backs the pages; the factorisation's threads back them first, at once.
                crate::pages::prefault(&self.values, self.factor_split.as_ref().map_or(1, |split| split.threads()));
                self.values.resize(room, T::default());
                let values = &mut self.values;
                scatter_lower(s, a, |slot, v| values[sn.c_to_panel[slot]] += v)?;
                factorize(sn, &mut self.values, work, &s.perm, self.factor_split.as_deref())?;
            }
            Workspace::Simplicial { c_values, up } => {
                c_values.fill(T::default());
                scatter_lower(s, a, |slot, v| c_values[slot] += v)?;
                up.factorize(s, c_values, &mut self.values)?;
            }
        }
        self.valid = true;
        Ok(())
    }

    /// Dimension of the factored matrix.
    #[must_use]
    pub fn n(&self) -> usize {
        self.symbolic.n()
    }

    /// Number of stored entries of `L`, diagonal included.
    #[must_use]
    pub fn nnz_l(&self) -> usize {
        self.symbolic.nnz_l()
    }

    /// Lets the solves and later [`refactor`](Self::refactor)s use up to
    /// `threads` threads (the default is 1), and returns how many the
    /// solves will use: more than one only for a supernodal
    /// factor of at least about a million stored values (a mesh of some
    /// 20 000 vertices) whose elimination tree branches, and at most
    /// [`MAX_THREADS`](crate::threads::MAX_THREADS). The full solves then
    /// work on disjoint subtrees at once; results agree with one thread's to
    /// rounding. A refactorisation shares out the subtrees likewise, dealt
    /// by their dense work (see [`with_threads`](Self::with_threads)).
    /// [`solve_sparse_in_place`](Self::solve_sparse_in_place)
    /// stays on one thread. On `wasm32` the work is shared out the same way
    /// but runs on one thread.
    pub fn set_threads(&mut self, threads: usize) -> usize {
        let supernodal = self.kind == FactorKind::Supernodal;
        let sn = &self.symbolic.supernodes;
        self.split = if supernodal { TreeSplit::new(sn, threads) } else { None };
        self.factor_split = if supernodal { TreeSplit::for_factorization(sn, threads).map(Box::new) } else { None };
        self.threads()
    }

    /// How many threads the solves use (see [`CholeskyFactor::set_threads`]).
    #[must_use]
    pub fn threads(&self) -> usize {
        self.split.as_ref().map_or(1, TreeSplit::threads)
    }

    /// Whether this factor is [`FactorKind::Simplicial`] or
    /// [`FactorKind::Supernodal`] (never `Auto`).
    #[must_use]
    pub fn kind(&self) -> FactorKind {
        self.kind
    }

    /// The symbolic analysis this factor uses (shareable with other
    /// factors of the same pattern, of either scalar type).
    #[must_use]
    pub fn symbolic(&self) -> &Arc<SymbolicCholesky> {
        &self.symbolic
    }
}

#[cfg(test)]
mod tests;
