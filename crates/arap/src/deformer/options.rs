//! The options of a [`Deformer`](super::Deformer).

use std::num::NonZeroUsize;

use crate::Error;

/// Options of a [`Deformer`](crate::Deformer).
///
/// Start from [`DeformOptions::default`] and change what you need with the
/// `with_*` setters; the struct may gain options in later versions.
///
/// ```
/// use arap::{DeformOptions, FactorOrdering, Threads};
///
/// let options = DeformOptions::default()
///     .with_handle_weight(1e4)
///     .with_threads(Threads::ONE)
///     .with_ordering(FactorOrdering::MinimumDegree);
/// assert_eq!(options.max_low_rank_handles, 48);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DeformOptions {
    /// The weight `w` of the soft handle constraints (see
    /// `docs/method.md`). Default: 1000, the reference of Igarashi &
    /// Igarashi, which puts a handle within about `1e-6` of the mesh size
    /// of its target. Larger values pin handles more exactly (the error
    /// shrinks like `1/w²`) at some cost in conditioning. Must be positive
    /// and finite.
    pub handle_weight: f64,
    /// The fill-reducing ordering of the sparse factorisations. Default:
    /// [`FactorOrdering::Automatic`].
    pub ordering: FactorOrdering,
    /// Up to this many distinct handle points, a pin change is a low-rank
    /// update of the factorisations made once per mesh: one substitution
    /// per new handle, and per-frame work that grows with the handle count.
    /// Above it, each handle set's own matrices are factored. Default: 48.
    /// With 0, every handle set is factored.
    pub max_low_rank_handles: usize,
    /// The threads a frame may use. Default: [`Threads::Automatic`].
    pub threads: Threads,
    /// What a solve computes. Default: [`DeformMode::Normal`]. Changing it
    /// ([`Deformer::set_mode`](crate::Deformer::set_mode)) factors nothing.
    pub mode: DeformMode,
    /// The most local-global iterations of [`DeformMode::Rigid`] per frame
    /// (it stops earlier when the energy stalls). Default: 8.
    pub rigid_iterations: usize,
    /// The most memory, in bytes, that one factorisation's values may take;
    /// a mesh whose factor (sized by the symbolic analysis before anything
    /// large is allocated) is bigger is refused with
    /// [`Error::OutOfMemory`] instead of being factored. Default: `None`,
    /// the platform's own limit (what the allocator can give; on wasm32 at
    /// most 2 GiB in one block and 4 GiB in all), which gives the same
    /// error when it is reached.
    pub memory_limit: Option<u64>,
}

/// What a solve computes (Photoshop's Puppet Warp calls these Rigid,
/// Normal and Distort). `docs/method.md` derives each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum DeformMode {
    /// The similarity step alone: parts turn and may grow or shrink.
    Distort,
    /// The two steps: parts turn and keep their size.
    #[default]
    Normal,
    /// The two steps, then local-global iterations of the as-rigid-as-possible
    /// energy warm-started from them, reusing step 2's factorisation: less
    /// distortion for a few more substitutions per frame, never turning over
    /// a triangle the two steps left upright.
    Rigid,
}

impl DeformMode {
    /// The name used in files and on the command line: `distort`, `normal`, `rigid`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Distort => "distort",
            Self::Normal => "normal",
            Self::Rigid => "rigid",
        }
    }

    /// The mode of a [`DeformMode::name`], or `None`.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Distort, Self::Normal, Self::Rigid].into_iter().find(|m| m.name() == name)
    }
}

impl Default for DeformOptions {
    fn default() -> Self {
        Self {
            handle_weight: 1000.0,
            ordering: FactorOrdering::Automatic,
            max_low_rank_handles: 48,
            threads: Threads::Automatic,
            mode: DeformMode::Normal,
            rigid_iterations: 8,
            memory_limit: None,
        }
    }
}

impl DeformOptions {
    /// Sets [`DeformOptions::handle_weight`].
    #[must_use]
    pub fn with_handle_weight(mut self, handle_weight: f64) -> Self {
        self.handle_weight = handle_weight;
        self
    }

    /// Sets [`DeformOptions::ordering`].
    #[must_use]
    pub fn with_ordering(mut self, ordering: FactorOrdering) -> Self {
        self.ordering = ordering;
        self
    }

    /// Sets [`DeformOptions::max_low_rank_handles`].
    #[must_use]
    pub fn with_max_low_rank_handles(mut self, max_low_rank_handles: usize) -> Self {
        self.max_low_rank_handles = max_low_rank_handles;
        self
    }

    /// Sets [`DeformOptions::threads`].
    #[must_use]
    pub fn with_threads(mut self, threads: Threads) -> Self {
        self.threads = threads;
        self
    }

    /// Sets [`DeformOptions::mode`].
    #[must_use]
    pub fn with_mode(mut self, mode: DeformMode) -> Self {
        self.mode = mode;
        self
    }

    /// Sets [`DeformOptions::rigid_iterations`].
    #[must_use]
    pub fn with_rigid_iterations(mut self, rigid_iterations: usize) -> Self {
        self.rigid_iterations = rigid_iterations;
        self
    }

    /// Sets [`DeformOptions::memory_limit`].
    #[must_use]
    pub fn with_memory_limit(mut self, bytes: Option<u64>) -> Self {
        self.memory_limit = bytes;
        self
    }

    /// Checks the options that have a range.
    ///
    /// # Errors
    /// [`Error::BadOption`] for a [`DeformOptions::handle_weight`] that is
    /// not positive and finite.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.handle_weight.is_finite() && self.handle_weight > 0.0) {
            return Err(Error::BadOption {
                option: "handle_weight",
                message: format!("must be a positive finite number, not {}", self.handle_weight),
            });
        }
        Ok(())
    }
}

/// The fill-reducing ordering of the deformer's two factorisations.
///
/// The step-1 matrix couples every edge's four neighbourhood vertices, a
/// wide stencil on which a geometric nested dissection gives far less fill
/// than minimum degree; the step-2 matrix is a plain graph Laplacian, on
/// which minimum degree is as good and cheaper to compute
/// (`docs/performance.md` has the figures).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum FactorOrdering {
    /// The best ordering for each step: nested dissection for step 1,
    /// minimum degree for step 2.
    #[default]
    Automatic,
    /// Approximate minimum degree (AMD) for both steps.
    MinimumDegree,
    /// Geometric nested dissection of the rest positions for both steps.
    NestedDissection,
    /// No reordering: much more fill and time. For testing.
    Natural,
}

/// The threads a frame may use ([`DeformOptions::threads`]).
///
/// Only large meshes are shared out (from some 20 000 vertices: below that,
/// starting threads costs more than it saves), and a frame starts its
/// threads a few times, so beyond the memory bandwidth of a few cores more
/// threads only add start-up time. Results agree with one thread's up to
/// rounding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Threads {
    /// What the platform offers, up to 4 (1 on `wasm32`, which has no threads).
    #[default]
    Automatic,
    /// At most this many; counts above 8 are taken as 8, the most any of
    /// the solver's work is shared out to.
    Count(NonZeroUsize),
}

impl Threads {
    /// One thread: the calling one.
    pub const ONE: Self = Self::Count(NonZeroUsize::MIN);
}

impl From<NonZeroUsize> for Threads {
    fn from(count: NonZeroUsize) -> Self {
        Self::Count(count)
    }
}

/// Most threads [`Threads::Automatic`] picks.
const MAX_AUTOMATIC_THREADS: usize = 4;

impl Threads {
    /// The number of threads this means on this machine (at least 1).
    #[must_use]
    pub fn resolve(self) -> usize {
        match self {
            Self::Automatic => crate::threads::available(MAX_AUTOMATIC_THREADS),
            Self::Count(count) => count.get().min(crate::threads::MAX_THREADS),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setters_set_one_option_each() {
        let base = DeformOptions::default();
        assert_eq!(base.handle_weight, 1000.0);
        assert_eq!(base.ordering, FactorOrdering::Automatic);
        assert_eq!(base.max_low_rank_handles, 48);
        assert_eq!(base.threads, Threads::Automatic);
        let two = Threads::Count(NonZeroUsize::new(2).expect("non-zero"));
        let changed = base
            .clone()
            .with_handle_weight(5.0)
            .with_ordering(FactorOrdering::NestedDissection)
            .with_max_low_rank_handles(0)
            .with_threads(two)
            .with_memory_limit(Some(1 << 30));
        assert_eq!(changed.memory_limit, Some(1 << 30));
        assert_eq!(base.memory_limit, None);
        assert_eq!(changed.handle_weight, 5.0);
        assert_eq!(changed.ordering, FactorOrdering::NestedDissection);
        assert_eq!(changed.max_low_rank_handles, 0);
        assert_eq!(changed.threads, two);
        assert_eq!(base.clone().with_threads(two).with_threads(Threads::Automatic), base);
        assert_eq!(base.mode, DeformMode::Normal);
        let rigid = base.clone().with_mode(DeformMode::Rigid).with_rigid_iterations(3);
        assert_eq!((rigid.mode, rigid.rigid_iterations, rigid.handle_weight), (DeformMode::Rigid, 3, 1000.0));
        for mode in [DeformMode::Distort, DeformMode::Normal, DeformMode::Rigid] {
            assert_eq!(DeformMode::from_name(mode.name()), Some(mode));
        }
        assert_eq!(DeformMode::from_name("stiff"), None);
    }

    #[test]
    fn a_handle_weight_must_be_positive_and_finite() {
        assert_eq!(DeformOptions::default().validate(), Ok(()));
        for weight in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let error = DeformOptions::default().with_handle_weight(weight).validate().unwrap_err();
            assert!(matches!(error, Error::BadOption { option: "handle_weight", .. }), "{weight}: {error:?}");
            let message = error.to_string();
            assert!(message.contains("handle_weight") && !message.contains('\n'), "{message}");
        }
    }

    #[test]
    fn thread_counts_resolve_within_bounds() {
        let count = |n: usize| Threads::Count(NonZeroUsize::new(n).expect("non-zero")).resolve();
        assert_eq!(count(1), 1);
        assert_eq!(count(3), 3);
        assert_eq!(count(1000), crate::threads::MAX_THREADS);
        assert!((1..=MAX_AUTOMATIC_THREADS).contains(&Threads::Automatic.resolve()));
        assert_eq!(Threads::from(NonZeroUsize::MIN), Threads::ONE);
        assert_eq!(Threads::ONE.resolve(), 1);
    }
}
