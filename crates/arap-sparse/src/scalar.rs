//! The field of a factorisation: real (`f64`, `A = L Lᵀ`) or complex
//! (`Complex<f64>`, Hermitian `A = L Lᴴ`).
//!
//! The supernodal kernels are written once over [`Scalar`]: every product of
//! a value with a *transposed* one goes through [`Scalar::conj`], which is the
//! identity on `f64`, so the real instantiation compiles to the same code as
//! before. Diagonals of `L` are real and positive in both fields.

use std::ops::{Add, AddAssign, Mul, Sub, SubAssign};

use nalgebra::Complex;

/// A real or complex number as the factorisation kernels need it.
pub(crate) trait Scalar:
    Copy + Default + Send + Sync + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + AddAssign + SubAssign
{
    /// The complex conjugate (the identity for reals).
    fn conj(self) -> Self;
    /// The real part.
    fn re(self) -> f64;
    /// The real number `x`.
    fn from_re(x: f64) -> Self;
    /// `self · x` for a real `x`.
    fn scale(self, x: f64) -> Self;
}

impl Scalar for f64 {
    #[inline(always)]
    fn conj(self) -> Self {
        self
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn from_re(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn scale(self, x: f64) -> Self {
        self * x
    }
}

impl Scalar for Complex<f64> {
    #[inline(always)]
    fn conj(self) -> Self {
        Complex::new(self.re, -self.im)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn from_re(x: f64) -> Self {
        Complex::new(x, 0.0)
    }
    #[inline(always)]
    fn scale(self, x: f64) -> Self {
        Complex::new(self.re * x, self.im * x)
    }
}
