//! Huge pages for the values of large factors.
//!
//! A substitution streams every value of `L`, and a large factor does not
//! stay in cache between frames. In 4 KiB pages the 38 MB step-2 factor of
//! a 100k-vertex ARAP mesh spans 9,500 pages, more than the second-level TLB
//! maps, so the stream (and the prefetch requests running ahead of it, see
//! [`prefetch`](crate::prefetch)) pays a page walk every 4 KiB; in 2 MiB
//! pages it spans 19. The price is paid once per factor, when the kernel
//! compacts memory to find free 2 MiB pages on the first factorisation;
//! refactorisations reuse the pages. The measurements are in
//! `docs/performance.md`.
//!
//! On Linux the buffer is marked with `madvise(MADV_HUGEPAGE)` before its
//! pages are first touched; the kernel honours it when transparent huge
//! pages are enabled (`/sys/kernel/mm/transparent_hugepage/enabled` says
//! `always` or `madvise`, the usual defaults) and ignores it otherwise.
//! Elsewhere, and for small factors (which stay in cache), it is a plain
//! allocation.
//!
//! With several threads the pages are then backed by all of them at once,
//! before the first fill ([`prefault`]): on a virtual machine whose host
//! takes back the memory its guest frees (free page reporting, which works
//! on blocks of 2 MiB and more: exactly the huge pages), the first write to
//! each huge page waits for the host. Measured on this project's 2-core
//! machine: about 2 s per GB on one thread and 1.1 s on two, where touching
//! memory already backed runs at about 20 GB/s (`docs/performance.md`).

use crate::error::CholeskyError;
use crate::memory::try_with_capacity;
use crate::sizes::LARGE_FACTOR_BYTES;

/// An empty vector with room for exactly `capacity` values, in huge pages
/// where the system offers them and the vector is large (see the module
/// docs). Nothing is written: the pages are touched, and so backed, by the
/// caller's first fill, and `clear` and `resize` up to `capacity` keep them.
///
/// # Errors
/// [`CholeskyError::OutOfMemory`] when the platform cannot provide it.
pub(crate) fn values_buffer<T>(capacity: usize) -> Result<Vec<T>, CholeskyError> {
    let values = try_with_capacity(capacity)?;
    if capacity.saturating_mul(size_of::<T>()) >= LARGE_FACTOR_BYTES {
        advise_huge_pages(&values);
    }
    Ok(values)
}

/// Backs the pages of `values`' allocation (its whole capacity), `threads`
/// ranges at once, before the caller's first fill, for a large buffer and
/// `threads >= 2` (see the module docs); otherwise nothing: the fill
/// backs them. The values are untouched.
pub(crate) fn prefault<T: Sync>(values: &Vec<T>, threads: usize) {
    let threads = threads.min(crate::threads::MAX_THREADS);
    if threads < 2 || values.capacity().saturating_mul(size_of::<T>()) < LARGE_FACTOR_BYTES {
        return;
    }
    populate_in_parts(values, threads);
}

/// The whole pages inside `values`' allocation, as byte offsets from its
/// start: `madvise` needs a page-aligned start, and the pages the allocation
/// shares with its neighbours are left as they are. `None` when there are
/// none or the page size is unknown.
#[cfg(target_os = "linux")]
fn whole_pages<T>(values: &Vec<T>) -> Option<(usize, usize, usize)> {
    // SAFETY: `sysconf` only reads a system constant.
    #[allow(unsafe_code)]
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    let page = usize::try_from(page).ok().filter(|&p| p > 0)?;
    let start = values.as_ptr() as usize;
    let bytes = values.capacity() * size_of::<T>();
    let (from, to) = (start.next_multiple_of(page), (start + bytes) / page * page);
    (from < to).then_some((from - start, to - start, page))
}

/// `madvise(MADV_POPULATE_WRITE)` on `values`' whole pages, in chunks of
/// [`POPULATE_CHUNK`] that `threads` threads take in turn (on kernels
/// before 5.14 the call fails and the first fill backs the pages, as
/// without it).
///
/// Chunks, not one range per thread: the call holds the address space's
/// lock for reading while it runs, and starting a thread (its stack is a
/// new mapping) waits for that lock; with one long call the calling thread
/// did every range before the other thread started (measured: 8.3 s for the
/// 2.6 GB of a 1M-vertex step-1 factor, against 4-4.7 s in chunks).
#[cfg(target_os = "linux")]
fn populate_in_parts<T: Sync>(values: &Vec<T>, threads: usize) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let Some((from, to, page)) = whole_pages(values) else { return };
    let chunk = POPULATE_CHUNK.next_multiple_of(page);
    let next = AtomicUsize::new(from);
    crate::threads::run_parts(0..threads, |_, _| {
        loop {
            let start = next.fetch_add(chunk, Ordering::Relaxed);
            if start >= to {
                break;
            }
            let len = chunk.min(to - start);
            let first = values.as_ptr().cast::<u8>().wrapping_add(start).cast_mut();
            // SAFETY: `MADV_POPULATE_WRITE` backs pages as a write to each
            // of them would, without writing: the contents (zeros for fresh
            // anonymous memory, whatever was there otherwise), the
            // protection and the lifetime of every byte stay as they are.
            // The range is whole pages inside the live allocation of
            // `values`, which the caller borrows for the whole call, so it
            // touches no memory of anyone else, and nothing is read or
            // written through the pointer. A failure leaves the pages to be
            // backed by the first write, as without the call, so the result
            // is ignored.
            #[allow(unsafe_code)]
            unsafe {
                libc::madvise(first.cast(), len, libc::MADV_POPULATE_WRITE);
            }
        }
    });
}

/// The bytes one `MADV_POPULATE_WRITE` call backs (8 huge pages): short
/// enough that a thread being started waits little for the lock the call
/// holds, long enough that the calls cost nothing beside the faults.
#[cfg(target_os = "linux")]
const POPULATE_CHUNK: usize = 16 << 20;

#[cfg(not(target_os = "linux"))]
fn populate_in_parts<T: Sync>(_values: &Vec<T>, _threads: usize) {}

/// Asks the kernel to back the whole pages inside `values`' allocation with
/// huge pages when they are first touched.
#[cfg(target_os = "linux")]
fn advise_huge_pages<T>(values: &Vec<T>) {
    let Some((from, to, _)) = whole_pages(values) else { return };
    let first_page = values.as_ptr().cast::<u8>().wrapping_add(from).cast_mut();
    // SAFETY: `MADV_HUGEPAGE` is advice on how to back memory: it changes
    // neither the contents, the protection nor the lifetime of any byte. The
    // range is whole pages inside the live allocation of `values` (rounded
    // inward by `whole_pages`), so it touches no memory of anyone else, and nothing is
    // read or written through the pointer. A failure (a kernel without
    // transparent huge pages says EINVAL) leaves ordinary pages, which is
    // fine, so the result is ignored.
    #[allow(unsafe_code)]
    unsafe {
        libc::madvise(first_page.cast(), to - from, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages<T>(_values: &Vec<T>) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_buffer_is_empty_with_exact_capacity() {
        for len in [0, 1, 1000, LARGE_FACTOR_BYTES / 8 + 4097] {
            let mut v: Vec<f64> = values_buffer(len).expect("small");
            assert!(v.is_empty());
            assert_eq!(v.capacity(), len);
            v.resize(len, 0.0);
            assert_eq!(v.capacity(), len, "filling it does not reallocate");
        }
    }

    /// The line `key` of the mapping holding `address` in `/proc/self/smaps`.
    #[cfg(target_os = "linux")]
    fn mapping_line(address: usize, key: &str) -> Option<String> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            let range = line
                .split_whitespace()
                .next()
                .and_then(|r| r.split_once('-'))
                .and_then(|(a, b)| Some((usize::from_str_radix(a, 16).ok()?, usize::from_str_radix(b, 16).ok()?)));
            if let Some((a, b)) = range {
                inside = (a..b).contains(&address);
            } else if inside && line.starts_with(key) {
                return Some(line.to_owned());
            }
        }
        None
    }

    /// The advice reaches the kernel for a large buffer: its pages are in a
    /// mapping marked `hg` (huge pages advised) in `/proc/self/smaps`.
    /// Skipped on kernels built without transparent huge pages.
    #[cfg(target_os = "linux")]
    #[test]
    fn large_values_are_advised() {
        if !std::path::Path::new("/sys/kernel/mm/transparent_hugepage/enabled").exists() {
            return;
        }
        let mut v: Vec<f64> = values_buffer(3 * LARGE_FACTOR_BYTES / 8).expect("small");
        v.resize(v.capacity(), 0.0);
        let flags =
            mapping_line(v.as_ptr() as usize + v.len() * 4, "VmFlags:").expect("the buffer's mapping is in smaps");
        assert!(flags.split_whitespace().any(|f| f == "hg"), "not advised: {flags}");
    }

    /// With two threads a large buffer is backed before anything is
    /// written to it: its mapping's resident size grows from nothing to the
    /// whole buffer. Skipped on kernels before 5.14 (no
    /// `MADV_POPULATE_WRITE`).
    #[cfg(target_os = "linux")]
    #[test]
    fn prefault_backs_a_large_buffer_before_its_first_write() {
        let release = std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default();
        let mut numbers = release.split(|c: char| !c.is_ascii_digit()).filter_map(|n| n.parse::<u32>().ok());
        if (numbers.next().unwrap_or(0), numbers.next().unwrap_or(0)) < (5, 14) {
            return;
        }
        // 64 MiB: above glibc's largest mmap threshold, so a fresh mapping.
        let v: Vec<f64> = values_buffer(8 << 20).expect("64 MiB");
        let middle = v.as_ptr() as usize + v.capacity() * 4;
        let resident_kb = || {
            let line = mapping_line(middle, "Rss:").expect("the buffer's mapping is in smaps");
            line.split_whitespace().nth(1).and_then(|kb| kb.parse::<usize>().ok()).expect("Rss in kB")
        };
        let bytes = v.capacity() * 8;
        assert!(resident_kb() * 1024 < bytes / 10, "already backed before: {} kB", resident_kb());
        prefault(&v, 1);
        assert!(resident_kb() * 1024 < bytes / 10, "one thread leaves the pages to the fill");
        prefault(&v, 2);
        assert!(resident_kb() * 1024 >= bytes * 9 / 10, "{} kB of {bytes} bytes backed", resident_kb());
        assert!(v.is_empty() && v.capacity() == 8 << 20);
    }
}
