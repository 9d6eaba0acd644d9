//! The crate's error type.

use std::fmt;

use arap_sparse::CholeskyError;

/// Everything that can go wrong when building a mesh, setting handles,
/// solving, or reading files.
///
/// Every variant names what is wrong and where (a vertex, triangle, handle
/// or line number), so that its [`Display`](fmt::Display) text can be shown
/// to a person as it is.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The mesh has no triangles.
    NoTriangles,
    /// More vertices, triangles or handles than this library accepts.
    TooLarge {
        /// What there is too much of ("vertices", "triangles", "handles").
        what: &'static str,
        /// How many were given.
        count: usize,
        /// The largest accepted count.
        limit: usize,
    },
    /// A vertex coordinate is NaN or infinite, or so large that squaring it overflows.
    NonFiniteVertex {
        /// 0-based vertex index.
        vertex: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    IndexOutOfRange {
        /// 0-based triangle index.
        triangle: usize,
        /// The offending vertex index.
        index: u64,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A triangle uses the same vertex twice.
    RepeatedVertex {
        /// 0-based triangle index.
        triangle: usize,
    },
    /// A triangle has (numerically) zero area.
    DegenerateTriangle {
        /// 0-based triangle index.
        triangle: usize,
    },
    /// Two triangles have the same three vertices.
    DuplicateTriangle {
        /// 0-based index of the later triangle.
        triangle: usize,
        /// 0-based index of the earlier one.
        first: usize,
    },
    /// An edge is shared by more than two triangles.
    NonManifoldEdge {
        /// The edge's two vertices.
        vertices: [u32; 2],
        /// How many triangles share it.
        triangles: usize,
    },
    /// A handle names a vertex that does not exist.
    HandleVertexOutOfRange {
        /// 0-based position of the handle in the list (`None` for a handle
        /// checked on its own, as by [`Handle::position`](crate::Handle::position)).
        handle: Option<usize>,
        /// The vertex it names.
        vertex: u64,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A handle names a triangle that does not exist.
    HandleTriangleOutOfRange {
        /// 0-based position of the handle in the list, if in one.
        handle: Option<usize>,
        /// The triangle it names.
        triangle: u64,
        /// Number of triangles in the mesh.
        triangle_count: usize,
    },
    /// A handle's barycentric weights are not finite, negative, or do not sum to 1.
    BadBarycentric {
        /// 0-based position of the handle in the list, if in one.
        handle: Option<usize>,
        /// The weights as given.
        bary: [f64; 3],
    },
    /// `solve` was given a different number of targets than there are handles.
    TargetCount {
        /// Number of handles set.
        expected: usize,
        /// Number of targets given.
        got: usize,
    },
    /// A handle target is NaN or infinite.
    NonFiniteTarget {
        /// 0-based position of the handle in the list.
        handle: usize,
    },
    /// A pin's rotation or scale is out of range (a NaN or infinite
    /// rotation, a scale that is not finite and above 0).
    BadPinTarget {
        /// 0-based position of the pin in the list.
        pin: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// A per-vertex field (such as the stiffness) has a bad entry.
    BadField {
        /// The field's name ("stiffness", ...).
        field: &'static str,
        /// 0-based vertex of the entry.
        vertex: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// A per-vertex field has the wrong number of entries.
    FieldLength {
        /// The field's name ("stiffness", ...).
        field: &'static str,
        /// The mesh's vertex count.
        expected: usize,
        /// The entries given.
        got: usize,
    },
    /// A pin that paints a field (a starch or overlap pin) is bad.
    BadFieldPin {
        /// The list it is in ("starch", "overlap").
        field: &'static str,
        /// 0-based position of the pin in its list.
        pin: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// The sparse factorisation failed. With a valid mesh this indicates a bug;
    /// it is reported rather than panicking.
    Factorization(CholeskyError),
    /// The mesh's factorisations need more memory than the platform can
    /// provide, or than [`DeformOptions::memory_limit`](crate::DeformOptions::memory_limit)
    /// allows: `bytes` for one factor, known from the symbolic analysis
    /// before it is allocated.
    OutOfMemory {
        /// The bytes one factorisation needs.
        bytes: u64,
        /// The limit it exceeds: the option's, or `None` for the platform's.
        limit: Option<u64>,
    },
    /// A picture could not be read, meshed or encoded: not a picture,
    /// corrupt, truncated, of the wrong size, or the encoder failed
    /// (picture feature).
    Image {
        /// What is wrong, in words.
        message: String,
    },
    /// A picture has more pixels than `picture::MAX_PICTURE_PIXELS`
    /// (picture feature; checked from the file's header, before decoding).
    PictureTooLarge {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// The most pixels accepted.
        limit: u64,
    },
    /// A picture has no opaque pixels (alpha > 0.5), so there is nothing to mesh.
    EmptyPicture,
    /// The work was cancelled by its progress callback.
    Cancelled,
    /// Data given alongside a mesh has the wrong number of entries, for
    /// example texture coordinates that are not one per vertex.
    CountMismatch {
        /// What was given ("texture coordinates", "positions", ...).
        what: &'static str,
        /// How many were given.
        got: usize,
        /// What they are counted against ("vertices", "triangles").
        per: &'static str,
        /// How many of those there are.
        expected: usize,
    },
    /// A triangle's texture coordinates refer to one that does not exist.
    TexcoordOutOfRange {
        /// 0-based triangle index.
        triangle: usize,
        /// The offending texture coordinate index.
        index: u64,
        /// Number of texture coordinates.
        texcoord_count: usize,
    },
    /// An animation has no key frames.
    NoKeyFrames,
    /// A key frame of an animation is invalid: its time is not finite or not
    /// after the previous key's, or its targets do not fit the handles.
    BadKeyFrame {
        /// 0-based index of the key frame.
        key: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// An entry of an animation's follow list is invalid: it names a handle
    /// that does not exist, follows itself or a second leader, or a value is
    /// out of its range (see [`animation::Follow`](crate::animation::Follow)).
    BadFollow {
        /// 0-based index of the entry in the follow list.
        entry: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// An option is out of its range.
    BadOption {
        /// The option's name.
        option: &'static str,
        /// What is wrong with its value.
        message: String,
    },
    /// Bytes given to [`Deformer::from_bytes`](crate::Deformer::from_bytes)
    /// are not a snapshot of this version, or are truncated or damaged.
    BadSnapshot {
        /// The part that is wrong ("header", "mesh", "step-1 factor", ...).
        part: &'static str,
        /// What is wrong with it, in words.
        message: String,
    },
    /// A file could not be parsed.
    Parse {
        /// What kind of file ("OBJ", "handles JSON", ...).
        format: &'static str,
        /// 1-based line number, when known.
        line: Option<usize>,
        /// What is wrong, in words.
        message: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoTriangles => write!(f, "the mesh has no triangles"),
            Self::TooLarge { what, count, limit } => {
                write!(f, "too many {what}: {count} (the limit is {limit})")
            }
            Self::NonFiniteVertex { vertex } => {
                write!(f, "vertex {vertex} has a NaN, infinite or too large coordinate")
            }
            Self::IndexOutOfRange { triangle, index, vertex_count } => {
                write!(f, "triangle {triangle} refers to vertex {index}, but the mesh has only {vertex_count} vertices")
            }
            Self::RepeatedVertex { triangle } => {
                write!(f, "triangle {triangle} uses the same vertex twice")
            }
            Self::DegenerateTriangle { triangle } => {
                write!(f, "triangle {triangle} has zero area (its corners are on one line)")
            }
            Self::DuplicateTriangle { triangle, first } => {
                write!(f, "triangle {triangle} repeats triangle {first} (same three vertices)")
            }
            Self::NonManifoldEdge { vertices: [a, b], triangles } => write!(
                f,
                "the edge between vertices {a} and {b} is shared by {triangles} triangles (at most 2 allowed)"
            ),
            Self::HandleVertexOutOfRange { handle, vertex, vertex_count } => write!(
                f,
                "{} is on vertex {vertex}, but the mesh has only {vertex_count} vertices",
                HandleName(*handle)
            ),
            Self::HandleTriangleOutOfRange { handle, triangle, triangle_count } => write!(
                f,
                "{} is in triangle {triangle}, but the mesh has only {triangle_count} triangles",
                HandleName(*handle)
            ),
            Self::BadBarycentric { handle, bary } => write!(
                f,
                "{} has barycentric weights {bary:?}; they must be finite, non-negative and sum to 1",
                HandleName(*handle)
            ),
            Self::TargetCount { expected, got } => {
                write!(f, "got {got} handle targets, but {expected} handles are set (one target per handle)")
            }
            Self::NonFiniteTarget { handle } => {
                write!(f, "the target of handle {handle} is NaN or infinite")
            }
            Self::BadPinTarget { pin, message } => write!(f, "pin {pin}: {message}"),
            Self::BadField { field, vertex, message } => write!(f, "{field} of vertex {vertex}: {message}"),
            Self::FieldLength { field, expected, got } => {
                write!(f, "the {field} field has {got} values, the mesh has {expected} vertices")
            }
            Self::BadFieldPin { field, pin, message } => write!(f, "{field} entry {pin}: {message}"),
            Self::Factorization(e) => write!(f, "the solver failed: {e}"),
            Self::OutOfMemory { bytes, limit } => {
                let limit = match limit {
                    Some(limit) => format!("more than the limit of {}", human_bytes(*limit)),
                    None => {
                        "more than this platform can provide (a browser tab: 2 GB in one block, 4 GB in all)".to_owned()
                    }
                };
                write!(
                    f,
                    "this mesh needs {} of memory for its solver, {limit}: simplify it (fewer vertices, \
                     e.g. a lower picture density) or use the desktop app",
                    human_bytes(*bytes)
                )
            }
            Self::Image { message } => write!(f, "{message}"),
            Self::PictureTooLarge { width, height, limit } => {
                write!(f, "the picture has {width} x {height} pixels, more than the limit of {limit} pixels")
            }
            Self::EmptyPicture => {
                write!(f, "the picture has no opaque pixels (alpha > 0.5), so there is nothing to mesh")
            }
            Self::Cancelled => write!(f, "cancelled"),
            Self::CountMismatch { what, got, per, expected } => write!(f, "{got} {what} for {expected} {per}"),
            Self::TexcoordOutOfRange { triangle, index, texcoord_count } => write!(
                f,
                "triangle {triangle} refers to texture coordinate {index}, but there are only {texcoord_count}"
            ),
            Self::NoKeyFrames => write!(f, "there are no key frames"),
            Self::BadKeyFrame { key, message } => write!(f, "key frame {key}: {message}"),
            Self::BadFollow { entry, message } => write!(f, "follow entry {entry}: {message}"),
            Self::BadOption { option, message } => write!(f, "option {option}: {message}"),
            Self::BadSnapshot { part, message } => write!(f, "the saved deformer is unusable: {part}: {message}"),
            Self::Parse { format, line: Some(line), message } => {
                write!(f, "{format} line {line}: {message}")
            }
            Self::Parse { format, line: None, message } => write!(f, "{format}: {message}"),
        }
    }
}

/// "handle 3", or "the handle" for one that is not in a list.
struct HandleName(Option<usize>);

impl fmt::Display for HandleName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(index) => write!(f, "handle {index}"),
            None => write!(f, "the handle"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Factorization(e) => Some(e),
            _ => None,
        }
    }
}

/// A size for a person: `1.3 GB`, `196 MB`.
fn human_bytes(bytes: u64) -> String {
    #[allow(clippy::cast_precision_loss)] // a rounded size
    let b = bytes as f64;
    if b >= 1e9 { format!("{:.1} GB", b / 1e9) } else { format!("{:.0} MB", (b / 1e6).max(1.0)) }
}

impl From<CholeskyError> for Error {
    fn from(e: CholeskyError) -> Self {
        match e {
            CholeskyError::OutOfMemory { bytes } => Self::OutOfMemory { bytes, limit: None },
            e => Self::Factorization(e),
        }
    }
}
