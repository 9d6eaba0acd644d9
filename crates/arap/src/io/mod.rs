//! Reading and writing the project's file formats (see the repository's
//! `docs/formats.md`): Wavefront OBJ meshes and the JSON handles and key
//! frames files; binary glTF 2.0 animations (feature `gltf`).

#[cfg(feature = "gltf")]
pub mod gltf;
#[cfg(feature = "json")]
pub mod handles;
#[cfg(feature = "json")]
pub mod keyframes;
#[cfg(feature = "obj")]
pub mod obj;
