//! The options of a glTF export and its texture.

use super::GltfError;

/// The default [`GltfOptions::max_bytes`]: 1 GiB, what a browser can still
/// hand to a download and a viewer load.
pub const DEFAULT_MAX_BYTES: u64 = 1 << 30;

/// The largest frame rate accepted: key times are `f32` seconds, and at
/// 1000 fps the longest animation ([`MAX_FRAMES`](crate::animation::MAX_FRAMES))
/// still has frames far apart in `f32`.
pub const MAX_FPS: f64 = 1000.0;

/// The largest size a `.glb` can declare (its length field is 32 bits).
const GLB_LIMIT: u64 = u32::MAX as u64;

/// Options of a glTF export.
///
/// Start from [`GltfOptions::default`] and change what you need with the
/// `with_*` setters; the struct may gain options in later versions.
///
/// ```
/// use arap::io::gltf::GltfOptions;
///
/// let options = GltfOptions::default().with_name("walk").with_drop_repeated_frames(false);
/// assert_eq!(options.base_color, [1.0; 4]);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct GltfOptions {
    /// The name of the scene's node, mesh and animation. Default: `"arap"`.
    pub name: String,
    /// Whether a frame equal to the one before it (to `f32` precision)
    /// re-uses its morph target instead of adding one. Default: `true`.
    /// It changes the file's size, never what a viewer shows.
    pub drop_repeated_frames: bool,
    /// The material's colour, linear RGBA in `[0, 1]`, which multiplies the
    /// texture (glTF's `baseColorFactor`). Default: opaque white, which shows
    /// the texture as it is.
    pub base_color: [f32; 4],
    /// The largest file the writer produces, in bytes, at most `u32::MAX`
    /// (the GLB format's limit). Default: [`DEFAULT_MAX_BYTES`].
    pub max_bytes: u64,
}

impl Default for GltfOptions {
    fn default() -> Self {
        Self { name: "arap".into(), drop_repeated_frames: true, base_color: [1.0; 4], max_bytes: DEFAULT_MAX_BYTES }
    }
}

impl GltfOptions {
    /// Sets [`GltfOptions::name`].
    #[must_use]
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Sets [`GltfOptions::drop_repeated_frames`].
    #[must_use]
    pub fn with_drop_repeated_frames(mut self, drop: bool) -> Self {
        self.drop_repeated_frames = drop;
        self
    }

    /// Sets [`GltfOptions::base_color`].
    #[must_use]
    pub fn with_base_color(mut self, rgba: [f32; 4]) -> Self {
        self.base_color = rgba;
        self
    }

    /// Sets [`GltfOptions::max_bytes`].
    #[must_use]
    pub fn with_max_bytes(mut self, bytes: u64) -> Self {
        self.max_bytes = bytes;
        self
    }

    /// Checks the options that have a range.
    ///
    /// # Errors
    /// [`GltfError::InvalidOption`] for a colour component outside `[0, 1]`
    /// (or NaN) or a `max_bytes` above `u32::MAX`.
    pub fn validate(&self) -> Result<(), GltfError> {
        if let Some(c) = self.base_color.iter().find(|c| !(0.0..=1.0).contains(*c)) {
            return Err(GltfError::InvalidOption {
                option: "base_color",
                message: format!("component {c} is not between 0 and 1"),
            });
        }
        if self.max_bytes > GLB_LIMIT {
            return Err(GltfError::InvalidOption {
                option: "max_bytes",
                message: format!("{} is more than a GLB file can hold ({GLB_LIMIT} bytes)", self.max_bytes),
            });
        }
        Ok(())
    }
}

/// How a texture's bytes are encoded (the two formats core glTF allows).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ImageFormat {
    /// PNG (`image/png`), with alpha.
    Png,
    /// JPEG (`image/jpeg`), opaque.
    Jpeg,
}

impl ImageFormat {
    /// The MIME type glTF writes for it.
    pub fn mime_type(self) -> &'static str {
        match self {
            Self::Png => "image/png",
            Self::Jpeg => "image/jpeg",
        }
    }
}

/// An encoded picture to embed as the mesh's texture.
#[derive(Clone, PartialEq, Eq)]
pub struct GltfTexture {
    bytes: Vec<u8>,
    format: ImageFormat,
}

impl std::fmt::Debug for GltfTexture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "GltfTexture {{ {:?}, {} bytes }}", self.format, self.bytes.len())
    }
}

impl GltfTexture {
    /// A PNG or JPEG file's bytes, embedded as they are (the format is told
    /// from the file's signature).
    ///
    /// # Errors
    /// [`GltfError::Texture`] for bytes that are neither.
    pub fn from_encoded(bytes: Vec<u8>) -> Result<Self, GltfError> {
        let format = if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            ImageFormat::Png
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            ImageFormat::Jpeg
        } else {
            return Err(GltfError::Texture {
                message: "not a PNG or JPEG file (glTF embeds only these; convert the picture first)".into(),
            });
        };
        Ok(Self { bytes, format })
    }

    /// A picture encoded as PNG (for one that was decoded or edited, such as
    /// a picture with its background removed).
    ///
    /// # Errors
    /// [`GltfError::Texture`] when the PNG encoder fails (an empty picture).
    #[cfg(feature = "image")]
    pub fn from_rgba(picture: &image::RgbaImage) -> Result<Self, GltfError> {
        let bytes = crate::picture::encode_png(picture).map_err(|e| GltfError::Texture { message: e.to_string() })?;
        Ok(Self { bytes, format: ImageFormat::Png })
    }

    /// The encoded bytes.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Their format.
    pub fn format(&self) -> ImageFormat {
        self.format
    }
}
