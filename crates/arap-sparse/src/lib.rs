#![doc = include_str!("../README.md")]
// Three measured exceptions say `#[allow(unsafe_code)]`, each with its
// `SAFETY` argument: the prefetch hint of the substitutions (`prefetch.rs`),
// the call into the AVX2 + FMA build after the processor was checked
// (`isa.rs`) and the huge-page advice and prefaulting of large factors
// (`pages.rs`, Linux).
#![deny(unsafe_code)]
#![warn(missing_docs)]

mod assembly;
#[cfg(any(test, feature = "bench-support"))]
pub mod bench_support;
mod dissection;
mod error;
mod factor;
mod isa;
mod memory;
mod ordering;
mod pages;
mod parallel;
mod prefetch;
mod scalar;
mod simplicial;
mod sizes;
mod supernodal;
mod symbolic;
#[cfg(test)]
mod test_util;
pub mod threads;
mod tree_split;

pub use dissection::nested_dissection;
pub use error::CholeskyError;
pub use factor::{AUTO_SUPERNODE_WIDTH, CholeskyFactor, FactorKind};
/// The complex numbers a [`CholeskyFactor<Complex<f64>>`] works on
/// (`num-complex`'s, as nalgebra re-exports them).
pub use nalgebra::Complex;
pub use ordering::Ordering;
pub use scalar::Scalar;
pub use symbolic::SymbolicCholesky;
