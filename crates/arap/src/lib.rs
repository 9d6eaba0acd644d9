#![doc = include_str!("../README.md")]
//!
//! # Where to start
//!
//! [`Mesh::new`] validates a mesh; [`Deformer::new`] takes it with
//! [`DeformOptions`]; [`Deformer::set_handles`] takes the [`Handle`]s and
//! [`Deformer::solve_into`] their targets, every frame, without allocating.
//! Pins that also turn and scale the mesh around them are [`Pin`]s of a
//! [`PinKind`], set by [`Deformer::set_pins`] and posed every frame by
//! [`Deformer::solve_pins_into`] with [`PinTarget`]s; [`DeformMode`] picks
//! the similarity step alone, the two steps, or the rigid iterations.
//! Files are read and written by the [`io`] modules, pictures meshed and
//! drawn by `picture` (feature `image`). Every fallible call returns an
//! [`Error`].
// The measured `unsafe` of the sparse kernels lives in `arap-sparse`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod animation;
mod deformer;
mod error;
mod field;
mod fit;
mod handle;
#[cfg(any(feature = "obj", feature = "json", feature = "gltf"))]
pub mod io;
mod mesh;
mod overlap;
#[cfg(feature = "image")]
pub mod picture;
mod pin;
pub mod repair;
mod report;
pub mod shapes;
mod starch;
use arap_sparse::threads;
mod topology;

/// The sparse Cholesky's error, as [`Error::Factorization`] carries it
/// (from the `arap-sparse` crate).
pub use arap_sparse::CholeskyError;
pub use deformer::{
    BuildStage, DeformMode, DeformOptions, Deformer, DeformerBuild, DeformerSnapshot, FactorOrdering, MAX_HANDLES,
    RigidProgress, SNAPSHOT_VERSION, SnapshotRead, Threads,
};
pub use error::Error;
pub use glam::DVec2;
pub use handle::Handle;
pub use mesh::{MAX_COORDINATE, MAX_TRIANGLES, MAX_VERTICES, Mesh};
pub use overlap::{OverlapPin, depth_field, draw_order};
pub use pin::{Pin, PinKind, PinTarget};
pub use report::{DeformationReport, TriangleStrain};
pub use starch::{STARCH_STIFFNESS, StarchPin, starch_field, validate_stiffness};
pub use topology::{Edge, Topology};
