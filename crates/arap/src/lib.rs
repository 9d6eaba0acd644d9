//! As-rigid-as-possible (ARAP) deformation of 2D triangle meshes.
//!
//! This is the two-step method of Igarashi, Moscovich & Hughes,
//! "As-rigid-as-possible shape manipulation" (SIGGRAPH 2005), in the
//! edge-based form of Igarashi & Igarashi, "Implementing as-rigid-as-possible
//! shape manipulation and surface flattening" (JGT 2009): pin a few points
//! of a mesh, move them, and the rest of the mesh follows while every part
//! keeps its local shape as well as it can.
//!
//! Each solve runs two linear least-squares steps: a similarity step, which
//! lets every edge rotate and scale, then a scale adjustment, which keeps each
//! edge's rotation and removes its scale. Both system matrices depend only on
//! the mesh and the set of handles, so they are factored once when the handles
//! change (with this crate's own sparse Cholesky, see [`sparse`]) and each
//! frame costs only substitutions.
//!
//! # Conventions
//! - Positions are [`glam::DVec2`] (`f64`): the solve needs the precision.
//! - The plane is y-up; triangles are stored counter-clockwise.
//! - Vertex, triangle and handle indices are 0-based.
//! - A handle is a vertex or a barycentric point in a triangle ([`Handle`]).
//! - Handle constraints are soft with weight 1000 by default
//!   ([`DeformOptions::handle_weight`]), which places them to within about
//!   `1e-6` of the mesh size.
//! - Bad input is an [`Error`], never a panic.
//!
//! # Example
//! ```
//! use arap::{DVec2, DeformOptions, Deformer, Handle, Mesh};
//!
//! // A 4 x 1 bar of 2 x 8 triangles.
//! let (columns, rows) = (9, 3);
//! let positions: Vec<DVec2> = (0..rows)
//!     .flat_map(|r| (0..columns).map(move |c| DVec2::new(c as f64 * 0.5, r as f64 * 0.5)))
//!     .collect();
//! let mut triangles = Vec::new();
//! for r in 0..rows - 1 {
//!     for c in 0..columns - 1 {
//!         let v = r * columns + c;
//!         triangles.push([v, v + 1, v + columns + 1]);
//!         triangles.push([v, v + columns + 1, v + columns]);
//!     }
//! }
//! let mesh = Mesh::new(positions, triangles)?;
//!
//! // Precompute once per mesh, then factor once per handle set.
//! let mut deformer = Deformer::new(mesh, DeformOptions::default())?;
//! let left = Handle::Vertex(0);
//! let right = Handle::Vertex(8);
//! deformer.set_handles(&[left, right])?;
//!
//! // Every frame: new targets in, deformed positions out.
//! let out = deformer.solve(&[DVec2::new(0.0, 0.0), DVec2::new(3.0, 2.0)])?;
//! assert!((out[8] - DVec2::new(3.0, 2.0)).length() < 1e-4);
//! # Ok::<(), arap::Error>(())
//! ```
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
#[cfg(any(feature = "obj", feature = "json", feature = "gltf"))]
pub mod io;
mod mesh;
#[cfg(feature = "image")]
pub mod picture;
pub mod repair;
pub mod shapes;
pub mod sparse;
mod threads;
pub mod topology;

pub use deformer::{DeformOptions, Deformer, MAX_HANDLES};
pub use error::Error;
pub use glam::DVec2;
pub use handle::Handle;
pub use mesh::{MAX_COORDINATE, MAX_TRIANGLES, MAX_VERTICES, Mesh};
