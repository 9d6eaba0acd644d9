//! The glTF export's error type.

use std::fmt;

/// What can go wrong while writing a glTF file. The
/// [`Display`](fmt::Display) text is one line a person can act on.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum GltfError {
    /// A frame does not have one position per mesh vertex.
    VertexCount {
        /// 0-based frame number.
        frame: usize,
        /// The mesh's vertex count.
        expected: usize,
        /// Positions given.
        got: usize,
    },
    /// A coordinate is NaN, infinite, or beyond the range of `f32` (which
    /// glTF stores).
    NonFinitePosition {
        /// 0-based frame number, `None` for the rest mesh.
        frame: Option<usize>,
        /// 0-based mesh vertex.
        vertex: usize,
    },
    /// The file would be larger than the limit ([`GltfOptions::max_bytes`](super::GltfOptions::max_bytes)).
    TooLarge {
        /// The frame that would pass the limit (`None`: the mesh and texture alone, or the finished file).
        frame: Option<usize>,
        /// The size the file would have, in bytes (an upper bound while frames are added).
        bytes: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// More frames than an animation can have ([`MAX_FRAMES`](crate::animation::MAX_FRAMES)).
    TooManyFrames {
        /// The most frames accepted.
        limit: usize,
    },
    /// Texture coordinates, or their triangles, are not one per vertex or triangle.
    TexcoordCount {
        /// "texture coordinates" or "texture-coordinate triangles".
        what: &'static str,
        /// How many the mesh needs.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A triangle corner names a texture coordinate that does not exist.
    TexcoordOutOfRange {
        /// 0-based triangle.
        triangle: usize,
        /// The index it gives.
        index: u32,
        /// How many texture coordinates there are.
        count: usize,
    },
    /// A texture coordinate is NaN or infinite.
    NonFiniteTexcoord {
        /// 0-based index into the texture coordinates.
        index: usize,
    },
    /// The texture is not a PNG or JPEG file (the formats glTF allows), or
    /// could not be encoded as PNG.
    Texture {
        /// What is wrong, in words.
        message: String,
    },
    /// An option or the frame rate is out of its range.
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// What is wrong with its value.
        message: String,
    },
    /// The JSON document could not be written (a bug if it happens).
    Json {
        /// serde_json's message.
        message: String,
    },
}

impl fmt::Display for GltfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::VertexCount { frame, expected, got } => {
                write!(f, "frame {frame} has {got} vertex positions for a mesh of {expected} vertices")
            }
            Self::NonFinitePosition { frame: Some(frame), vertex } => write!(
                f,
                "frame {frame}: vertex {vertex} has a NaN, infinite or too large coordinate (glTF stores 32-bit floats)"
            ),
            Self::NonFinitePosition { frame: None, vertex } => {
                write!(f, "vertex {vertex} of the rest mesh has a coordinate too large for glTF's 32-bit floats")
            }
            Self::TooLarge { frame, bytes, limit } => {
                let mb = |b: u64| b as f64 / 1e6;
                match frame {
                    Some(frame) => write!(
                        f,
                        "the glTF file would grow to {:.1} MB with frame {frame}, more than the limit of {:.1} MB \
                         (export fewer frames, a lower frame rate or a coarser mesh)",
                        mb(*bytes),
                        mb(*limit)
                    ),
                    None => {
                        write!(f, "the glTF file is {:.1} MB, more than the limit of {:.1} MB", mb(*bytes), mb(*limit))
                    }
                }
            }
            Self::TooManyFrames { limit } => write!(f, "too many frames for one glTF animation (the limit is {limit})"),
            Self::TexcoordCount { what, expected, got } => write!(f, "{got} {what} for a mesh that needs {expected}"),
            Self::TexcoordOutOfRange { triangle, index, count } => {
                write!(f, "triangle {triangle} refers to texture coordinate {index}, but there are only {count}")
            }
            Self::NonFiniteTexcoord { index } => write!(f, "texture coordinate {index} is NaN or infinite"),
            Self::Texture { message } => write!(f, "texture: {message}"),
            Self::InvalidOption { option, message } => write!(f, "option {option}: {message}"),
            Self::Json { message } => write!(f, "writing the glTF JSON failed: {message}"),
        }
    }
}

impl std::error::Error for GltfError {}
