//! The instruction set the dense kernels run on (x86-64 only; elsewhere
//! there is one build).
//!
//! The crate is built for the x86-64 baseline (SSE2), which every x86-64
//! machine runs. On processors that also have AVX2 and FMA (nearly all
//! since 2013), the supernodal factorisation and substitutions run a second
//! build of the same code compiled for those, chosen at run time. Measured
//! on the 100k disk (`cargo xtask bench`, runs in turn): the step-2 solve
//! went from 0.78–0.80 to 0.68–0.71 of faer's time, and the step-1
//! refactorisation (real form) from 2.6 s to 1.7 s.
//!
//! Both builds do the same arithmetic in the same order: Rust never fuses
//! a multiply and an add, nor reorders a sum, on its own, so the results are
//! bit for bit the same on every machine (tested).

#[cfg(test)]
thread_local! {
    /// Tests set this to run the baseline build on a processor that has
    /// the wide one.
    static BASELINE_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether the processor runs the AVX2 + FMA build (the check is cached by
/// the standard library: one atomic load).
#[inline]
pub(super) fn wide_vectors() -> bool {
    #[cfg(test)]
    if BASELINE_ONLY.get() {
        return false;
    }
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Runs `f` with the baseline build on this thread.
#[cfg(test)]
pub(super) fn on_baseline<R>(f: impl FnOnce() -> R) -> R {
    BASELINE_ONLY.set(true);
    let result = f();
    BASELINE_ONLY.set(false);
    result
}

#[cfg(test)]
mod tests {
    use crate::test_util::{TestMesh, arap_like_complex, arap_like_matrices};
    use crate::{CholeskyFactor, FactorKind, HermitianFactor, Ordering, SymbolicCholesky};
    use std::sync::Arc;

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
            assert!(wide.values.iter().zip(&base.values).all(|(w, b)| w.to_bits() == b.to_bits()));
            let n = a.ncols();
            for nrhs in [1, 2, 3, 5] {
                let b: Vec<f64> = (0..n * nrhs).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
                let x_wide = wide.solve(&b, nrhs);
                let x_base = super::on_baseline(|| wide.solve(&b, nrhs));
                assert!(x_wide.iter().zip(&x_base).all(|(w, b)| w.to_bits() == b.to_bits()), "{nrhs} rhs");
            }
        }
        // The complex factor of step 1 goes through the same kernels.
        let a = arap_like_complex(&mesh, 1e-3, 1);
        let perm: Vec<usize> = (0..a.ncols()).collect();
        let wide = HermitianFactor::with_permutation(&a, &perm).expect("HPD");
        let base = super::on_baseline(|| HermitianFactor::with_permutation(&a, &perm).expect("HPD"));
        let b: Vec<f64> = (0..2 * a.ncols()).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let (mut x_wide, mut x_base, mut scratch) = (b.clone(), b.clone(), Vec::new());
        wide.solve_in_place(&mut x_wide, &mut scratch);
        super::on_baseline(|| base.solve_in_place(&mut x_base, &mut scratch));
        assert!(x_wide.iter().zip(&x_base).all(|(w, b)| w.to_bits() == b.to_bits()), "complex");
    }
}
