//! glTF 2.0 export: an animation as one binary `.glb` file that any glTF
//! viewer (Blender, three.js, game engines) plays back frame for frame.
//!
//! # What is in the file
//! One scene, one node, one mesh with one triangle primitive:
//!
//! - `POSITION`: the rest mesh as `(x, y, 0)`, `f32`, in the mesh's units
//!   (pixels for a picture mesh), y up as glTF has it.
//! - `TEXCOORD_0` (textured export only): `(u, 1 − v)`: glTF's `v` runs down
//!   the picture, OBJ's and this crate's up. A mesh vertex whose corners use
//!   several texture coordinates (a seam) becomes one glTF vertex per
//!   coordinate, and vertices used by no triangle are left out; triangle `t`
//!   of the index list is triangle `t` of the mesh.
//! - `indices`: `u32`, three per triangle, counter-clockwise seen from +z.
//! - One morph target per exported frame: its `POSITION` is the frame's
//!   displacement from the rest mesh (`f32`, with the `min`/`max` the
//!   specification requires). A frame equal to the one before it (every
//!   coordinate within `4·ε_f32` of the mesh's largest coordinate, the
//!   precision `f32` positions have anyway) re-uses that frame's target
//!   instead of adding one ([`GltfOptions::with_drop_repeated_frames`]).
//!   `mesh.extras.targetNames` names each target after its first frame
//!   (`frame_0000`, as `arap animate` names its OBJ files), which Blender and
//!   three.js show as the shape-key names.
//! - One animation with one channel on the node's `weights`: frame `k` is a
//!   key at `k / fps` seconds (the first frame at 0), and its weights are
//!   one-hot: 1 for frame `k`'s target, 0 for all others. The sampler's
//!   interpolation is `STEP`, so a viewer shows exactly the solved frames at
//!   their times (`LINEAR` would blend two targets between keys, which is a
//!   straight-line morph, not the rigid in-between the solver would give,
//!   and would need two weights per key to stay exact).
//!   `mesh.weights` is frame 0's, for viewers that show the mesh unanimated.
//! - The material is unlit (`KHR_materials_unlit`, listed as used but not
//!   required: a viewer without it falls back to the non-metallic, fully
//!   rough PBR material beside it), double-sided (a flipped part of the mesh
//!   still shows), with [`GltfOptions::base_color`] as its colour. Textured,
//!   the picture is embedded as PNG or JPEG with linear filtering and
//!   clamped edges, and blended by its alpha (`alphaMode: BLEND`); without a
//!   texture the material is opaque unless the colour has alpha below 1.
//!
//! All binary data is one buffer, the GLB's `BIN` chunk, cut into 4-byte
//! aligned buffer views: indices, rest positions, texture coordinates, all
//! morph targets back to back (one accessor each, at its byte offset),
//! key times, weights, and the image. The JSON is written with `gltf-json`
//! (the `gltf` crate family's typed document model).
//!
//! # Size
//! Every distinct frame costs `12` bytes per glTF vertex and every frame
//! `4 · (1 + targets)` bytes of key time and weights, so a long animation of
//! distinct frames grows with frames² through the weights; the writer
//! refuses to go past [`GltfOptions::max_bytes`] as soon as a frame would.
//!
//! # Example
//! ```
//! use arap::io::gltf::{GltfOptions, GltfWriter};
//! use arap::{DVec2, Mesh};
//!
//! let rest = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0)];
//! let mesh = Mesh::new(rest.clone(), vec![[0, 1, 2]])?;
//! let mut writer = GltfWriter::new(&mesh, 30.0, &GltfOptions::default())?;
//! for k in 0..10 {
//!     let lift = DVec2::new(0.0, 0.1 * f64::from(k));
//!     writer.add_frame(&[rest[0], rest[1], rest[2] + lift])?;
//! }
//! let glb: Vec<u8> = writer.finish()?;
//! assert_eq!(&glb[..4], b"glTF");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use glam::DVec2;

use crate::Mesh;
use crate::animation::MAX_FRAMES;

mod document;
mod error;
mod options;

pub use error::GltfError;
pub use options::{DEFAULT_MAX_BYTES, GltfOptions, GltfTexture, ImageFormat, MAX_FPS};

/// Writes a glTF animation frame by frame: build it for a mesh, add the
/// frames' vertex positions one at a time, then [`finish`](Self::finish)
/// into the `.glb` bytes.
#[derive(Debug, Clone)]
pub struct GltfWriter {
    /// For each glTF vertex, the mesh vertex it is.
    source: Vec<u32>,
    indices: Vec<u32>,
    rest: Vec<[f32; 3]>,
    /// `TEXCOORD_0`, with the texture it maps.
    texturing: Option<(Vec<[f32; 2]>, GltfTexture)>,
    mesh_vertices: usize,
    fps: f64,
    options: GltfOptions,
    /// Per morph target: displacement per glTF vertex, and the first frame that uses it.
    targets: Vec<(Vec<[f32; 3]>, usize)>,
    /// Per frame, its target.
    frame_target: Vec<u32>,
    /// Largest difference from the previous target for a frame to re-use it.
    tolerance: f32,
    /// The frame being built (kept to reuse its allocation).
    scratch: Vec<[f32; 3]>,
}

impl GltfWriter {
    /// An export of `mesh` without texture (one colour, see
    /// [`GltfOptions::with_base_color`]) at `fps` frames per second.
    ///
    /// # Errors
    /// [`GltfError::InvalidOption`] for a frame rate that is not in
    /// `(0, MAX_FPS]` or a bad option; [`GltfError::NonFinitePosition`] for
    /// a rest vertex beyond `f32`'s range; [`GltfError::TooLarge`] when the
    /// mesh alone is larger than [`GltfOptions::max_bytes`].
    pub fn new(mesh: &Mesh, fps: f64, options: &GltfOptions) -> Result<Self, GltfError> {
        let mut used = vec![false; mesh.vertex_count()];
        for &v in mesh.triangles().iter().flatten() {
            used[v as usize] = true;
        }
        // Mesh order, without the vertices no triangle uses.
        let mut glb_index = vec![u32::MAX; mesh.vertex_count()];
        let mut source = Vec::new();
        for (v, _) in used.iter().enumerate().filter(|(_, u)| **u) {
            glb_index[v] = source.len() as u32;
            source.push(v as u32);
        }
        let indices = mesh.triangles().iter().flatten().map(|&v| glb_index[v as usize]).collect();
        Self::build(mesh, source, indices, None, fps, options)
    }

    /// An export of `mesh` textured with `texture`. `texcoords` are per
    /// vertex when `texcoord_triangles` is `None`, otherwise
    /// `texcoord_triangles[t][k]` indexes the coordinates of corner `k` of
    /// triangle `t` (as OBJ faces `f v/vt` have them, and as
    /// [`ObjMesh`](crate::io::obj::ObjMesh) holds them); `v` runs up.
    ///
    /// # Errors
    /// [`GltfError::TexcoordCount`] when the coordinates are not one per
    /// vertex or their triangles not one per triangle,
    /// [`GltfError::TexcoordOutOfRange`] for a corner that names a
    /// coordinate that does not exist, [`GltfError::NonFiniteTexcoord`];
    /// as [`GltfWriter::new`] for the frame rate and options.
    pub fn textured(
        mesh: &Mesh,
        texcoords: &[DVec2],
        texcoord_triangles: Option<&[[u32; 3]]>,
        texture: GltfTexture,
        fps: f64,
        options: &GltfOptions,
    ) -> Result<Self, GltfError> {
        let triangles = mesh.triangles();
        let corners = match texcoord_triangles {
            Some(corners) if corners.len() != triangles.len() => {
                return Err(GltfError::TexcoordCount {
                    what: "texture-coordinate triangles",
                    expected: triangles.len(),
                    got: corners.len(),
                });
            }
            Some(corners) => corners,
            None if texcoords.len() != mesh.vertex_count() => {
                return Err(GltfError::TexcoordCount {
                    what: "texture coordinates",
                    expected: mesh.vertex_count(),
                    got: texcoords.len(),
                });
            }
            None => triangles,
        };
        if let Some(index) = texcoords.iter().position(|uv| !uv.is_finite()) {
            return Err(GltfError::NonFiniteTexcoord { index });
        }
        // One glTF vertex per (vertex, texture coordinate) pair, sorted so
        // that a mesh without seams keeps its vertex order.
        let mut pairs = Vec::with_capacity(3 * triangles.len());
        for (t, (tri, corner)) in triangles.iter().zip(corners).enumerate() {
            for (&v, &c) in tri.iter().zip(corner) {
                if c as usize >= texcoords.len() {
                    return Err(GltfError::TexcoordOutOfRange { triangle: t, index: c, count: texcoords.len() });
                }
                pairs.push((v, c));
            }
        }
        let mut unique = pairs.clone();
        unique.sort_unstable();
        unique.dedup();
        let indices = pairs.iter().map(|pair| unique.binary_search(pair).unwrap_or(0) as u32).collect();
        let uv = unique
            .iter()
            .map(|&(_, c)| {
                let uv = texcoords[c as usize];
                [uv.x as f32, (1.0 - uv.y) as f32]
            })
            .collect();
        let source = unique.iter().map(|&(v, _)| v).collect();
        Self::build(mesh, source, indices, Some((uv, texture)), fps, options)
    }

    fn build(
        mesh: &Mesh,
        source: Vec<u32>,
        indices: Vec<u32>,
        texturing: Option<(Vec<[f32; 2]>, GltfTexture)>,
        fps: f64,
        options: &GltfOptions,
    ) -> Result<Self, GltfError> {
        if !(fps > 0.0 && fps <= MAX_FPS) {
            return Err(GltfError::InvalidOption {
                option: "fps",
                message: format!("{fps} frames per second is not in (0, {MAX_FPS}]"),
            });
        }
        options.validate()?;
        let positions = mesh.positions();
        let rest: Vec<[f32; 3]> = source.iter().map(|&v| to_f32(positions[v as usize])).collect();
        if let Some(i) = rest.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(GltfError::NonFinitePosition { frame: None, vertex: source[i] as usize });
        }
        let extent = positions.iter().fold(0.0_f64, |m, p| m.max(p.abs().max_element()));
        let writer = Self {
            source,
            indices,
            rest,
            texturing,
            mesh_vertices: mesh.vertex_count(),
            fps,
            options: options.clone(),
            targets: Vec::new(),
            frame_target: Vec::new(),
            tolerance: 4.0 * f32::EPSILON * (extent as f32).max(f32::MIN_POSITIVE),
            scratch: Vec::new(),
        };
        let bytes = writer.projected_bytes(0, 0);
        if bytes > writer.options.max_bytes {
            return Err(GltfError::TooLarge { frame: None, bytes, limit: writer.options.max_bytes });
        }
        Ok(writer)
    }

    /// Adds the next frame: the deformed position of every mesh vertex (as
    /// [`Deformer::solve`](crate::Deformer::solve) returns them).
    ///
    /// # Errors
    /// [`GltfError::VertexCount`] when `positions` is not one per mesh
    /// vertex; [`GltfError::NonFinitePosition`] for a coordinate that is NaN,
    /// infinite or beyond `f32`'s range; [`GltfError::TooLarge`] when the
    /// file would grow past [`GltfOptions::max_bytes`] or the frames past
    /// [`MAX_FRAMES`]. The writer is unchanged by a refused frame.
    pub fn add_frame(&mut self, positions: &[DVec2]) -> Result<(), GltfError> {
        let frame = self.frame_target.len();
        if positions.len() != self.mesh_vertices {
            return Err(GltfError::VertexCount { frame, expected: self.mesh_vertices, got: positions.len() });
        }
        if frame >= MAX_FRAMES {
            return Err(GltfError::TooManyFrames { limit: MAX_FRAMES });
        }
        let mut displacement = std::mem::take(&mut self.scratch);
        displacement.clear();
        for (&v, rest) in self.source.iter().zip(&self.rest) {
            let p = positions[v as usize];
            let d = [(p.x - f64::from(rest[0])) as f32, (p.y - f64::from(rest[1])) as f32, 0.0];
            if !(d[0].is_finite() && d[1].is_finite()) {
                self.scratch = displacement;
                return Err(GltfError::NonFinitePosition { frame: Some(frame), vertex: v as usize });
            }
            displacement.push(d);
        }
        let repeated = self.options.drop_repeated_frames
            && self.targets.last().is_some_and(|(previous, _)| {
                previous
                    .iter()
                    .zip(&displacement)
                    .all(|(a, b)| (a[0] - b[0]).abs() <= self.tolerance && (a[1] - b[1]).abs() <= self.tolerance)
            });
        let new_targets = self.targets.len() + usize::from(!repeated);
        let bytes = self.projected_bytes(frame + 1, new_targets);
        if bytes > self.options.max_bytes {
            self.scratch = displacement;
            return Err(GltfError::TooLarge { frame: Some(frame), bytes, limit: self.options.max_bytes });
        }
        if repeated {
            self.scratch = displacement;
        } else {
            self.targets.push((displacement, frame));
        }
        self.frame_target.push((self.targets.len() - 1) as u32);
        Ok(())
    }

    /// Frames added so far.
    pub fn frame_count(&self) -> usize {
        self.frame_target.len()
    }

    /// Morph targets so far (frames minus the repeated ones dropped).
    pub fn target_count(&self) -> usize {
        self.targets.len()
    }

    /// Vertices of the glTF mesh (the mesh's used vertices, plus one per
    /// extra texture coordinate at a seam).
    pub fn gltf_vertex_count(&self) -> usize {
        self.source.len()
    }

    /// An upper bound of the `.glb` size with the frames so far, in bytes.
    pub fn estimated_bytes(&self) -> u64 {
        self.projected_bytes(self.frame_count(), self.target_count())
    }

    /// A generous bound of the file size with `frames` frames and `targets`
    /// morph targets: the binary data exactly (padded) and a JSON bound.
    fn projected_bytes(&self, frames: usize, targets: usize) -> u64 {
        let pad = |n: u64| n.div_ceil(4) * 4;
        let vertices = self.source.len() as u64;
        let (frames, targets) = (frames as u64, targets as u64);
        let image = self.texturing.as_ref().map_or(0, |(_, texture)| pad(texture.bytes().len() as u64));
        let uv = if self.texturing.is_some() { 8 * vertices } else { 0 };
        let binary = 4 * self.indices.len() as u64 + 12 * vertices + uv + image;
        let animation = 12 * vertices * targets + 4 * frames + 4 * frames * targets;
        // Fixed objects, and per target its accessor (with min/max), morph
        // target entry, name and initial weight.
        let json = 4096 + 400 * targets;
        28 + binary + animation + json
    }

    /// The `.glb` file: JSON chunk, then the binary chunk.
    ///
    /// # Errors
    /// [`GltfError::TooLarge`] when the file is larger than
    /// [`GltfOptions::max_bytes`] (a bound checked frame by frame, so only
    /// with a name that makes the JSON unusually long).
    pub fn finish(self) -> Result<Vec<u8>, GltfError> {
        let limit = self.options.max_bytes;
        let glb = document::write_glb(self)?;
        if glb.len() as u64 > limit {
            return Err(GltfError::TooLarge { frame: None, bytes: glb.len() as u64, limit });
        }
        Ok(glb)
    }
}

fn to_f32(p: DVec2) -> [f32; 3] {
    [p.x as f32, p.y as f32, 0.0]
}

#[cfg(test)]
mod tests;
