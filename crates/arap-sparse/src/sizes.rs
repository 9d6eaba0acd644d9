//! Size thresholds shared by the modules that allocate and stream large
//! factors ([`pages`](crate::pages), [`prefetch`](crate::prefetch)).

/// From this many bytes of values on, a factor does not stay in cache
/// between two solves: its values are requested ahead of the substitutions
/// and allocated in huge pages. Below it, both would only add work.
pub(crate) const LARGE_FACTOR_BYTES: usize = 8 << 20;
