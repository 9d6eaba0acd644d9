//! The supernodal factorisation and solves, on the layout of
//! `symbolic::supernodes`.
//!
//! * [`factor`]: the *left-looking* factorisation, one panel at a time,
//!   with the dense kernels of [`dense`];
//! * [`pack`]: the repacking of the factored panels into the stream the
//!   substitutions read;
//! * [`solve`]: the forward and backward substitutions.
//!
//! The kernels are written once over [`Scalar`](crate::Scalar) (real and
//! complex) and run in the best build for the processor (see
//! [`isa`](crate::isa)).

mod dense;
pub(crate) mod factor;
mod pack;
pub(crate) mod solve;
