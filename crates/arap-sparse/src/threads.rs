//! Running the parts of one computation on threads of their own.
//!
//! The parallel work of the solves (and of `arap`'s deformer, which uses
//! this module too) is a few large, equal parts per call (subtrees of a
//! factor, ranges of edges), so a scoped thread per part is enough; no pool
//! is kept between calls. Starting a thread takes some tens of
//! microseconds, which is why the callers only split work of milliseconds.
//! On `wasm32` (no threads) and wherever a thread cannot be started, the
//! parts run on the calling thread, with the same results.

use std::sync::{Mutex, PoisonError};

/// Most threads any of the work is shared out to: beyond that, the parts
/// done by one thread (the top of an elimination tree, the edges that cross
/// a cut) and memory bandwidth leave little to gain.
pub const MAX_THREADS: usize = 8;

/// The number of threads "automatic" means: what the platform reports as
/// available (1 on `wasm32`), at most `cap`.
#[must_use]
pub fn available(cap: usize) -> usize {
    #[cfg(target_arch = "wasm32")]
    let threads = 1;
    #[cfg(not(target_arch = "wasm32"))]
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    threads.clamp(1, cap.max(1))
}

/// Runs `f(p, item)` for the `p`-th item of `items`: part 0 on this
/// thread, the others on scoped threads, all at once; returns when all are
/// done. One item runs here without allocating.
///
/// Each item is taken exactly once, by its own thread or, if that thread
/// cannot be started (or has not started yet when this thread is done with
/// part 0), by this thread.
///
/// # Panics
///
/// If `f` panics on any part: the panic reaches the caller once every
/// started part has returned.
pub fn run_parts<T: Send>(items: impl IntoIterator<Item = T>, f: impl Fn(usize, T) + Sync) {
    let mut items = items.into_iter();
    let Some(first) = items.next() else { return };
    let Some(second) = items.next() else { return f(0, first) };
    let all = [first, second].into_iter().chain(items);
    if cfg!(target_arch = "wasm32") {
        for (p, item) in all.enumerate() {
            f(p, item);
        }
        return;
    }
    let slots: Vec<Mutex<Option<T>>> = all.map(|item| Mutex::new(Some(item))).collect();
    // No lock is held while `f` runs, so a panic cannot poison one.
    let take = |p: usize| slots[p].lock().unwrap_or_else(PoisonError::into_inner).take();
    std::thread::scope(|scope| {
        let (f, take) = (&f, &take);
        for p in 1..slots.len() {
            // A thread that does not start leaves its part to the loop below.
            let _ = std::thread::Builder::new().spawn_scoped(scope, move || {
                if let Some(item) = take(p) {
                    f(p, item);
                }
            });
        }
        for p in 0..slots.len() {
            if let Some(item) = take(p) {
                f(p, item);
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn every_part_runs_once_on_its_own_data() {
        for parts in 1..=5 {
            let mut data = vec![0u64; parts * 1000];
            let calls = AtomicUsize::new(0);
            run_parts(data.chunks_mut(1000), |p, chunk: &mut [u64]| {
                calls.fetch_add(1, Ordering::Relaxed);
                for (i, v) in chunk.iter_mut().enumerate() {
                    *v += (p * 1000 + i) as u64;
                }
            });
            assert_eq!(calls.load(Ordering::Relaxed), parts);
            assert!(data.iter().enumerate().all(|(i, &v)| v == i as u64), "{parts} parts");
        }
        run_parts(Vec::<u8>::new(), |_, _| unreachable!("no parts"));
    }

    #[test]
    fn available_respects_the_cap() {
        assert_eq!(available(1), 1);
        assert!((1..=8).contains(&available(8)));
        assert_eq!(available(0), 1);
    }
}
