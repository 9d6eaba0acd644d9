//! The field of a factorisation: real (`f64`, `A = L Lᵀ`) or complex
//! (`Complex<f64>`, Hermitian `A = L Lᴴ`).
//!
//! The kernels are written once over [`Scalar`]: every product of a value
//! with a *transposed* one goes through [`Scalar::conj`], which is the
//! identity on `f64`, so the real instantiation compiles to plain real
//! arithmetic. Diagonals of `L` are real and positive in both fields.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Sub, SubAssign};

use nalgebra::Complex;

mod sealed {
    /// Keeps [`Scalar`](super::Scalar) to the two fields the kernels are
    /// written and tested for.
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for nalgebra::Complex<f64> {}
}

/// A value type a [`CholeskyFactor`](crate::CholeskyFactor) can hold: `f64`
/// (real symmetric matrices) or [`Complex<f64>`] (complex Hermitian ones).
///
/// The trait is sealed: it names the two fields so that generic code can
/// say `CholeskyFactor<T>`, but it cannot be implemented outside this crate.
pub trait Scalar:
    sealed::Sealed
    + Copy
    + Default
    + Debug
    + PartialEq
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + AddAssign
    + SubAssign
    + 'static
{
    /// `true` for `f64`: lets generic code skip the conjugation bookkeeping
    /// that only the complex field needs.
    const IS_REAL: bool;
    /// The complex conjugate (the identity for reals).
    fn conj(self) -> Self;
    /// The real part.
    fn re(self) -> f64;
    /// The imaginary part (0 for reals).
    fn im(self) -> f64;
    /// The squared modulus `|self|²`.
    fn abs2(self) -> f64;
    /// The real number `x`.
    fn from_re(x: f64) -> Self;
    /// The value `re + i·im` (for `f64`, `re`: the imaginary part is
    /// dropped, and is 0 wherever the kernels build a real value).
    fn from_parts(re: f64, im: f64) -> Self;
    /// `self · x` for a real `x`.
    fn scale(self, x: f64) -> Self;
    /// `self / x` for a real `x`.
    fn unscale(self, x: f64) -> Self;
    /// Whether every component is finite (neither NaN nor infinite).
    fn is_finite(self) -> bool;
}

impl Scalar for f64 {
    const IS_REAL: bool = true;
    #[inline(always)]
    fn conj(self) -> Self {
        self
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn im(self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn abs2(self) -> f64 {
        self * self
    }
    #[inline(always)]
    fn from_re(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn from_parts(re: f64, _im: f64) -> Self {
        re
    }
    #[inline(always)]
    fn scale(self, x: f64) -> Self {
        self * x
    }
    #[inline(always)]
    fn unscale(self, x: f64) -> Self {
        self / x
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Scalar for Complex<f64> {
    const IS_REAL: bool = false;
    #[inline(always)]
    fn conj(self) -> Self {
        Complex::new(self.re, -self.im)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn im(self) -> f64 {
        self.im
    }
    #[inline(always)]
    fn abs2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    #[inline(always)]
    fn from_re(x: f64) -> Self {
        Complex::new(x, 0.0)
    }
    #[inline(always)]
    fn from_parts(re: f64, im: f64) -> Self {
        Complex::new(re, im)
    }
    #[inline(always)]
    fn scale(self, x: f64) -> Self {
        Complex::new(self.re * x, self.im * x)
    }
    #[inline(always)]
    fn unscale(self, x: f64) -> Self {
        Complex::new(self.re / x, self.im / x)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_complex_field_conjugates_and_the_real_one_does_not() {
        let z = Complex::new(3.0, -4.0);
        assert_eq!(Scalar::conj(z), Complex::new(3.0, 4.0));
        assert_eq!((Scalar::re(z), z.abs2()), (3.0, 25.0));
        assert_eq!(z.scale(2.0), Complex::new(6.0, -8.0));
        assert_eq!(z.unscale(2.0), Complex::new(1.5, -2.0));
        assert_eq!(<Complex<f64> as Scalar>::from_re(2.0), Complex::new(2.0, 0.0));
        assert_eq!(<Complex<f64> as Scalar>::from_parts(2.0, -1.0), Complex::new(2.0, -1.0));
        assert_eq!((Scalar::im(z), Scalar::im(2.0f64), <f64 as Scalar>::from_parts(2.0, 0.0)), (-4.0, 0.0, 2.0));
        assert!(Scalar::is_finite(z) && !Scalar::is_finite(Complex::new(0.0, f64::NAN)));
        assert_eq!((Scalar::conj(-2.5f64), (-2.5f64).abs2(), 3.0f64.unscale(2.0)), (-2.5, 6.25, 1.5));
        assert!(!Scalar::is_finite(f64::INFINITY));
        const { assert!(f64::IS_REAL && !<Complex<f64> as Scalar>::IS_REAL) };
    }
}
