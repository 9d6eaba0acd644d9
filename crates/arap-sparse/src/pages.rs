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

/// Asks the kernel to back the whole pages inside `values`' allocation with
/// huge pages when they are first touched.
#[cfg(target_os = "linux")]
fn advise_huge_pages<T>(values: &Vec<T>) {
    // SAFETY: `sysconf` only reads a system constant.
    #[allow(unsafe_code)]
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    let Ok(page) = usize::try_from(page) else { return };
    if page == 0 {
        return;
    }
    let start = values.as_ptr() as usize;
    let bytes = values.capacity() * size_of::<T>();
    // Whole pages only: `madvise` needs a page-aligned start, and the pages
    // the allocation shares with its neighbours are left as they are.
    let (from, to) = (start.next_multiple_of(page), (start + bytes) / page * page);
    if to <= from {
        return;
    }
    let first_page = values.as_ptr().cast::<u8>().wrapping_add(from - start).cast_mut();
    // SAFETY: `MADV_HUGEPAGE` is advice on how to back memory: it changes
    // neither the contents, the protection nor the lifetime of any byte. The
    // range is whole pages inside the live allocation of `values` (rounded
    // inward above), so it touches no memory of anyone else, and nothing is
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
        let Ok(smaps) = std::fs::read_to_string("/proc/self/smaps") else { return };
        let middle = v.as_ptr() as usize + v.len() * 4;
        let mut inside = false;
        let mut flags = None;
        for line in smaps.lines() {
            let range = line
                .split_whitespace()
                .next()
                .and_then(|r| r.split_once('-'))
                .and_then(|(a, b)| Some((usize::from_str_radix(a, 16).ok()?, usize::from_str_radix(b, 16).ok()?)));
            if let Some((a, b)) = range {
                inside = (a..b).contains(&middle);
            } else if inside && line.starts_with("VmFlags:") {
                flags = Some(line.to_owned());
                break;
            }
        }
        let flags = flags.expect("the buffer's mapping is in smaps");
        assert!(flags.split_whitespace().any(|f| f == "hg"), "not advised: {flags}");
    }
}
