//! Allocations that grow with the factor, made fallibly.
//!
//! The sizes of `L`'s pattern and values are known from the symbolic
//! analysis before any of them is allocated, and on a 32-bit platform
//! (wasm32: 2 GiB in one allocation at most, 4 GiB in all) a large mesh's
//! factor does not fit. A plain `Vec::with_capacity` then panics with
//! "capacity overflow" or aborts; these return
//! [`CholeskyError::OutOfMemory`] with the bytes that were asked for, so
//! the caller can refuse the matrix with a message instead of dying.

use crate::error::CholeskyError;

/// An empty vector with room for exactly `capacity` values.
///
/// # Errors
/// [`CholeskyError::OutOfMemory`] when the size overflows the address space
/// or the allocator cannot provide it.
pub(crate) fn try_with_capacity<T>(capacity: usize) -> Result<Vec<T>, CholeskyError> {
    let mut values = Vec::new();
    values.try_reserve_exact(capacity).map_err(|_| CholeskyError::OutOfMemory { bytes: bytes_of::<T>(capacity) })?;
    Ok(values)
}

/// A vector of `len` copies of `value`.
///
/// # Errors
/// As [`try_with_capacity`].
pub(crate) fn try_filled<T: Clone>(len: usize, value: T) -> Result<Vec<T>, CholeskyError> {
    let mut values = try_with_capacity(len)?;
    values.resize(len, value);
    Ok(values)
}

/// The bytes of `len` values of `T`, in 64 bits so that a 32-bit platform
/// can say how much it was asked for.
pub(crate) fn bytes_of<T>(len: usize) -> u64 {
    (len as u64).saturating_mul(size_of::<T>() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_allocations_succeed_with_exact_sizes() {
        let v: Vec<u32> = try_with_capacity(1000).expect("small");
        assert!(v.is_empty() && v.capacity() == 1000);
        assert_eq!(try_filled(5, 7u8).expect("small"), vec![7; 5]);
    }

    /// More than the address space can hold is an error, not a panic: the
    /// case a large mesh meets on wasm32.
    #[test]
    fn impossible_allocations_are_errors_with_their_size() {
        let len = usize::MAX / 4;
        let err = try_with_capacity::<[f64; 2]>(len).unwrap_err();
        assert_eq!(err, CholeskyError::OutOfMemory { bytes: (len as u64).saturating_mul(16) });
        assert!(try_filled(usize::MAX / 2, 0u64).is_err());
    }
}
