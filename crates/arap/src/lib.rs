#![doc = include_str!("../README.md")]
//!
//! # Where to start
//!
//! [`Mesh::new`] validates a mesh; [`Deformer::new`] takes it with
//! [`DeformOptions`]; [`Deformer::set_handles`] takes the [`Handle`]s and
//! [`Deformer::solve_into`] their targets, every frame, without allocating.
//! Files are read and written by the [`io`] modules, pictures meshed and
//! drawn by `picture` (feature `image`). Every fallible call returns an
//! [`Error`].
// Three measured exceptions say `#[allow(unsafe_code)]` (see ARCHITECTURE.md):
// the solves' prefetch hint, the AVX2 + FMA build of the sparse kernels and
// the huge-page advice for large factors (Linux).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod animation;
mod deformer;
mod error;
mod fit;
mod handle;
#[cfg(any(feature = "obj", feature = "json"))]
pub mod io;
mod mesh;
#[cfg(feature = "image")]
pub mod picture;
pub mod repair;
pub mod shapes;
// The sparse Cholesky is moving to a crate of its own; it is not part of
// this crate's API (its error type is, as `CholeskyError`).
#[doc(hidden)]
pub mod sparse;
mod threads;
mod topology;

pub use deformer::{DeformOptions, Deformer, FactorOrdering, MAX_HANDLES, Threads};
pub use error::Error;
pub use glam::DVec2;
pub use handle::Handle;
pub use mesh::{MAX_COORDINATE, MAX_TRIANGLES, MAX_VERTICES, Mesh};
pub use sparse::CholeskyError;
pub use topology::{Edge, Topology};
