//! Reading and writing the project's file formats (see the repository's
//! `shared/FORMATS.md`): Wavefront OBJ meshes and the JSON handles file.

#[cfg(feature = "json")]
pub mod handles;
#[cfg(feature = "obj")]
pub mod obj;
