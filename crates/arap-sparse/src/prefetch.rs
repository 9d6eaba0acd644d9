//! Software prefetch of the factor ahead of a substitution.
//!
//! A substitution reads every value of `L` once, and on large factors they
//! come from main memory. The hardware prefetchers follow a plain stream,
//! but they stop at each 4 KiB page and lose the stream between the small
//! panels, and the kernels' dependent arithmetic (the triangles, the
//! updates of `y`) keeps too few misses in flight to cover the memory
//! latency. Asking for the values [`DISTANCE_BYTES`] ahead of the kernels
//! keeps the memory busy (the gain is measured in `docs/performance.md`).
//!
//! [`Lookahead`] walks a second copy of the substitution's supernode
//! iterator, so it follows any order (forward, backward, the subtrees of a
//! threaded solve, the reach of a sparse right-hand side) and never asks
//! for values the substitution will not read. It only knows where each
//! supernode's values start (`packed[s]..packed[s + 1]`).

use crate::sizes::LARGE_FACTOR_BYTES;

/// How far ahead of the kernels the values are requested: enough to cover
/// the memory latency at full bandwidth (about 100 ns × 12 GB/s) several
/// times over. The lines go to L2 (`_MM_HINT_T1`), which measured best
/// (see `docs/performance.md`).
pub(crate) const DISTANCE_BYTES: usize = 32 << 10;

const LINE_BYTES: usize = 64;

/// The prefetch cursor of one substitution: which supernode's values it has
/// requested up to where, and how far that is ahead of the kernels.
#[derive(Debug)]
pub(crate) struct Lookahead<I> {
    /// The supernodes still to be requested, in the substitution's order.
    supernodes: I,
    /// The part of the front supernode's values not requested yet.
    next: usize,
    end: usize,
    /// Values requested but not yet consumed by the kernels.
    lead: usize,
    /// The lead to keep, in values.
    distance: usize,
}

impl<I: Iterator<Item = usize>> Lookahead<I> {
    /// A cursor over `supernodes` (the order the substitution visits them)
    /// for a factor of `values_len` values of `value_bytes` bytes each;
    /// it stays idle when the factor is small (it stays in cache, where
    /// requests only add instructions).
    pub(crate) fn new(supernodes: I, values_len: usize, value_bytes: usize) -> Self {
        let enabled = cfg!(target_arch = "x86_64") && values_len.saturating_mul(value_bytes) >= LARGE_FACTOR_BYTES;
        let distance = if enabled { DISTANCE_BYTES / value_bytes.max(1) } else { 0 };
        Self { supernodes, next: 0, end: 0, lead: 0, distance }
    }

    /// Records that the kernels are reading `consumed` more values, and
    /// requests lines (through `fetch`, given a value index) until the
    /// cursor is `distance` values ahead of them again or the supernodes
    /// run out. Values the kernels have overtaken are skipped, not fetched.
    #[inline]
    pub(crate) fn advance(
        &mut self,
        packed: &[usize],
        consumed: usize,
        line_values: usize,
        mut fetch: impl FnMut(usize),
    ) {
        if consumed <= self.lead {
            self.lead -= consumed;
        } else {
            let mut behind = consumed - self.lead;
            self.lead = 0;
            while behind > 0 {
                if self.next == self.end && !self.next_supernode(packed) {
                    return;
                }
                let step = behind.min(self.end - self.next);
                self.next += step;
                behind -= step;
            }
        }
        while self.lead < self.distance {
            if self.next == self.end && !self.next_supernode(packed) {
                return;
            }
            // Within a panel the values are contiguous: one request per
            // line, in whole lines up to the panel's end (whose last line
            // may be shared with the next panel).
            let wanted = (self.distance - self.lead).next_multiple_of(line_values).min(self.end - self.next);
            for at in (self.next..self.next + wanted).step_by(line_values) {
                fetch(at);
            }
            self.next += wanted;
            self.lead += wanted;
        }
    }

    /// Moves the cursor to the next non-empty supernode; `false`, and idle
    /// from then on, when they have run out.
    #[inline]
    fn next_supernode(&mut self, packed: &[usize]) -> bool {
        while self.next == self.end {
            let Some(s) = self.supernodes.next() else {
                self.distance = 0;
                return false;
            };
            (self.next, self.end) = (packed[s], packed[s + 1]);
        }
        true
    }

    /// [`Self::advance`] with the machine's prefetch instruction.
    #[inline]
    pub(crate) fn advance_on<T>(&mut self, packed: &[usize], values: &[T], consumed: usize) {
        if self.distance == 0 {
            return;
        }
        let line_values = (LINE_BYTES / size_of::<T>()).max(1);
        self.advance(packed, consumed, line_values, |at| prefetch(values, at));
    }
}

/// Asks the memory system for the cache line holding `values[at]`, without
/// waiting for it (a no-op off x86-64, and for `at` past the end).
#[inline(always)]
fn prefetch<T>(values: &[T], at: usize) {
    #[cfg(target_arch = "x86_64")]
    if at < values.len() {
        // SAFETY: `_mm_prefetch` is `unsafe` only because it needs SSE, which
        // every x86-64 processor has (it is part of the architecture's
        // baseline, and the `target_arch` gate keeps this to x86-64). The
        // instruction is a hint: it reads nothing architecturally and cannot
        // fault, and the address is inside `values` (the `if`), so no
        // invalid pointer is even formed. The measurements that show the need
        // are in `docs/performance.md`.
        #[allow(unsafe_code)]
        unsafe {
            use std::arch::x86_64::{_MM_HINT_T1, _mm_prefetch};
            _mm_prefetch::<_MM_HINT_T1>(values.as_ptr().add(at).cast());
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (values, at);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::supernodes::Supernodes;
    use crate::test_util::{TestMesh, arap_like_matrices};
    use crate::{Ordering, SymbolicCholesky};

    /// Runs a cursor over `order` as a substitution does (announcing each
    /// supernode's values as it starts on them) and returns each request's
    /// position in the substitution's stream of values, with the number of
    /// values announced when it was made.
    fn requests(sn: &Supernodes, order: &[usize], distance: usize, line: usize) -> Vec<(usize, usize)> {
        let mut stream_position = std::collections::HashMap::new();
        let mut offset = 0;
        for &s in order {
            for v in sn.packed[s]..sn.packed[s + 1] {
                stream_position.insert(v, offset + v - sn.packed[s]);
            }
            offset += sn.packed[s + 1] - sn.packed[s];
        }
        let mut cursor = Lookahead { supernodes: order.iter().copied(), next: 0, end: 0, lead: 0, distance };
        let mut got = Vec::new();
        let mut announced = 0;
        for &s in order {
            let len = sn.packed[s + 1] - sn.packed[s];
            announced += len;
            cursor.advance(&sn.packed, len, line, |at| got.push((stream_position[&at], announced)));
        }
        got
    }

    #[test]
    fn lookahead_requests_the_visited_panels_ahead_of_the_kernels() {
        let mesh = TestMesh::disk(1.0, 12);
        let (_, a) = arap_like_matrices(&mesh, 1e-3, 1);
        let s = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
        let sn = &s.supernodes;
        let line = 8;
        let total = sn.packed[sn.len()];
        let forward: Vec<usize> = (0..sn.len()).collect();
        let backward: Vec<usize> = forward.iter().rev().copied().collect();
        let every_third: Vec<usize> = forward.iter().copied().filter(|s| s % 3 == 0).collect();
        for order in [forward, backward, every_third] {
            let visited: usize = order.iter().map(|&s| sn.packed[s + 1] - sn.packed[s]).sum();
            for distance in [1, 40, 400, 2 * total] {
                let got = requests(sn, &order, distance, line);
                assert!(!got.is_empty());
                for pair in got.windows(2) {
                    assert!(pair[0].0 < pair[1].0, "requests go forward through the stream, once each");
                }
                for &(position, announced) in &got {
                    assert!(position < visited, "only values the substitution reads");
                    assert!(position >= announced, "requested after the kernels started on it");
                    assert!(position < announced + distance, "requested too early");
                }
                if distance == 2 * total {
                    // Far enough ahead to never be overtaken: every line of
                    // every visited panel, in order.
                    let mut expected = Vec::new();
                    let mut offset = 0;
                    for &s in &order {
                        let (from, to) = (sn.packed[s], sn.packed[s + 1]);
                        let mut at = from;
                        while at < to {
                            expected.push(offset + at - from);
                            at += line.min(to - at);
                        }
                        offset += to - from;
                    }
                    // The first supernode's values are announced with the
                    // first call, so its lines are not requested.
                    let first = sn.packed[order[0] + 1] - sn.packed[order[0]];
                    expected.retain(|&p| p >= first);
                    let positions: Vec<usize> = got.iter().map(|g| g.0).collect();
                    assert_eq!(positions, expected);
                }
            }
        }
    }

    #[test]
    fn small_factors_are_left_to_the_hardware() {
        let small = Lookahead::new(0..10, LARGE_FACTOR_BYTES / 8 - 1, 8);
        assert_eq!(small.distance, 0);
        let large = Lookahead::new(0..10, LARGE_FACTOR_BYTES / 8, 8);
        assert_eq!(large.distance, if cfg!(target_arch = "x86_64") { DISTANCE_BYTES / 8 } else { 0 });
    }
}
