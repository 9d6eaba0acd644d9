//! Reading and writing the project's file formats (see the repository's
//! `docs/formats.md`): Wavefront OBJ meshes and the JSON handles and key
//! frames files; and a minimal ZIP writer for bundles of frames.

#[cfg(feature = "json")]
pub mod handles;
#[cfg(feature = "json")]
pub mod keyframes;
#[cfg(feature = "obj")]
pub mod obj;
pub mod zip;
