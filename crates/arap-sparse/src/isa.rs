//! The instruction set the dense kernels run on, chosen at run time.
//!
//! The crate is built for the x86-64 baseline (SSE2), which every x86-64
//! machine runs. On processors that also have AVX2 and FMA (nearly all
//! since 2013), the supernodal factorisation and substitutions run a second
//! build of the same code compiled for those, which is markedly faster
//! (see `docs/performance.md`). Elsewhere there is one build.
//!
//! A kernel is a value implementing [`Kernel`] whose `run` is
//! `#[inline(always)]`, so that everything it calls is compiled into both
//! [`run`]'s baseline path and its AVX2 + FMA path; the kernels themselves
//! know nothing of instruction sets.
//!
//! Both builds do the same arithmetic in the same order: Rust never fuses
//! a multiply and an add, nor reorders a sum, on its own, so the results are
//! bit for bit the same on every machine (tested).

/// A computation to run in the best build for this processor.
pub(crate) trait Kernel {
    /// What the computation returns.
    type Output;
    /// Does the work. Implementations must be `#[inline(always)]`, or the
    /// AVX2 + FMA build would call a baseline copy of the body.
    fn run(self) -> Self::Output;
}

/// Runs `kernel` in the AVX2 + FMA build if the processor has those, else
/// in the baseline build.
#[inline]
pub(crate) fn run<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if wide_vectors() {
        // SAFETY: `run_wide` is compiled for AVX2 and FMA and needs nothing
        // else beyond the baseline; the processor has both (just checked).
        #[allow(unsafe_code)]
        return unsafe { run_wide(kernel) };
    }
    kernel.run()
}

/// [`Kernel::run`] compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_wide<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

#[cfg(all(test, target_arch = "x86_64"))]
thread_local! {
    /// Tests set this to run the baseline build on a processor that has
    /// the wide one.
    static BASELINE_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether the processor runs the AVX2 + FMA build (the check is cached by
/// the standard library: one atomic load).
#[cfg(target_arch = "x86_64")]
#[inline]
fn wide_vectors() -> bool {
    #[cfg(test)]
    if BASELINE_ONLY.get() {
        return false;
    }
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Runs `f` with the baseline build on this thread.
#[cfg(all(test, target_arch = "x86_64"))]
pub(crate) fn on_baseline<R>(f: impl FnOnce() -> R) -> R {
    BASELINE_ONLY.set(true);
    let result = f();
    BASELINE_ONLY.set(false);
    result
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use crate::test_util::{TestMesh, arap_like_complex, arap_like_matrices};
    use crate::{CholeskyFactor, FactorKind, Ordering, SymbolicCholesky};
    use nalgebra::Complex;
    use std::sync::Arc;

    fn same_bits<T: crate::Scalar>(a: &[T], b: &[T]) -> bool {
        // `f64` and `Complex<f64>` compare equal on equal bits, except NaN
        // (never produced here) and the sign of zero, which `to_bits` sees:
        // compare through the debug text, which prints `-0.0`.
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| format!("{x:?}") == format!("{y:?}"))
    }

    #[test]
    fn both_builds_give_the_same_bits() {
        if !super::wide_vectors() {
            eprintln!("no AVX2 + FMA here: only the baseline build runs");
            return;
        }
        let mesh = TestMesh::disk(1.0, 20);
        let (a1, a2) = arap_like_matrices(&mesh, 1e-3, 1);
        for a in [&a1, &a2] {
            let s = Arc::new(SymbolicCholesky::new(a, Ordering::Amd).expect("square"));
            let wide = CholeskyFactor::with_kind(Arc::clone(&s), a, FactorKind::Supernodal).expect("SPD");
            let base = super::on_baseline(|| {
                CholeskyFactor::with_kind(Arc::clone(&s), a, FactorKind::Supernodal).expect("SPD")
            });
            assert!(same_bits(&wide.values, &base.values));
            let n = a.ncols();
            for nrhs in [1, 2, 3, 5] {
                let b: Vec<f64> = (0..n * nrhs).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
                let x_wide = wide.solve(&b, nrhs);
                let x_base = super::on_baseline(|| wide.solve(&b, nrhs));
                assert!(same_bits(&x_wide, &x_base), "{nrhs} rhs");
            }
        }
        // The complex factor goes through the same kernels.
        let a = arap_like_complex(&mesh, 1e-3, 1);
        let s = Arc::new(SymbolicCholesky::new(&a, Ordering::Natural).expect("square"));
        let wide = CholeskyFactor::with_kind(Arc::clone(&s), &a, FactorKind::Supernodal).expect("HPD");
        let base =
            super::on_baseline(|| CholeskyFactor::with_kind(Arc::clone(&s), &a, FactorKind::Supernodal).expect("HPD"));
        assert!(same_bits(&wide.values, &base.values));
        let b: Vec<Complex<f64>> =
            (0..2 * a.ncols()).map(|i| Complex::new(((i * 7919) % 101) as f64 - 50.0, (i % 7) as f64)).collect();
        for nrhs in [1, 2] {
            let b = &b[..nrhs * a.ncols()];
            let x_wide = wide.solve(b, nrhs);
            let x_base = super::on_baseline(|| base.solve(b, nrhs));
            assert!(same_bits(&x_wide, &x_base), "complex, {nrhs} rhs");
        }
    }
}
