//! placeholder
pub mod sparse;
