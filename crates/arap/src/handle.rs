//! Handles: the points of the mesh that the user pins and drags.

use glam::DVec2;

use crate::{Error, Mesh};

/// How far a barycentric weight may stray outside `[0, 1]`, or their sum from 1,
/// before a handle is refused (room for weights printed with few digits).
const BARY_TOLERANCE: f64 = 1e-6;

/// A point of the mesh whose deformed position is prescribed.
///
/// Its deformed position is `v'_vertex` for [`Handle::Vertex`], and
/// `Σ bary[c] · v'_{triangle[c]}` for [`Handle::Point`], so a handle can sit
/// anywhere on the mesh, not only on vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Handle {
    /// A mesh vertex (0-based index).
    Vertex(u32),
    /// A point inside a triangle (0-based triangle index, in the order of
    /// [`Mesh::triangles`]) with barycentric weights for its corners in that
    /// order: finite, non-negative, summing to 1.
    Point {
        /// 0-based triangle index.
        triangle: u32,
        /// Weights of the triangle's three corners.
        bary: [f64; 3],
    },
}

/// A handle's vertices and weights, validated against a mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Weights {
    pub vertices: [u32; 3],
    pub bary: [f64; 3],
    pub len: usize,
}

impl Weights {
    pub fn iter(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.vertices[..self.len].iter().copied().zip(self.bary[..self.len].iter().copied())
    }

    pub fn apply(&self, positions: &[DVec2]) -> DVec2 {
        self.iter().map(|(v, b)| positions[v as usize] * b).sum()
    }
}

impl Handle {
    /// The handle at a point of the rest mesh, or `None` when the point is
    /// outside it: a [`Handle::Point`] in the triangle that contains it.
    pub fn at(mesh: &Mesh, point: DVec2) -> Option<Self> {
        mesh.locate(point).map(|(triangle, bary)| Self::Point { triangle, bary })
    }

    /// Where this handle is when the mesh's vertices are at `positions`
    /// (for example [`Mesh::positions`] for its rest position, or a solve's output).
    ///
    /// # Errors
    /// When the handle does not fit `mesh` (see [`crate::Deformer::set_handles`]).
    ///
    /// # Panics
    /// If `positions` is shorter than the mesh's vertex count.
    pub fn position(&self, mesh: &Mesh, positions: &[DVec2]) -> Result<DVec2, Error> {
        Ok(self.weights(None, mesh)?.apply(positions))
    }

    /// Checks that the handle fits `mesh`; `index` is its place in the
    /// caller's list, for the error message.
    ///
    /// # Errors
    /// [`Error::HandleVertexOutOfRange`], [`Error::HandleTriangleOutOfRange`]
    /// or [`Error::BadBarycentric`].
    pub fn validate(&self, index: usize, mesh: &Mesh) -> Result<(), Error> {
        self.weights(Some(index), mesh).map(|_| ())
    }

    /// Validates the handle against `mesh`; `index` is its place in the
    /// caller's list, if any, for the error message.
    pub(crate) fn weights(&self, index: Option<usize>, mesh: &Mesh) -> Result<Weights, Error> {
        match *self {
            Self::Vertex(vertex) => {
                if vertex as usize >= mesh.vertex_count() {
                    return Err(Error::HandleVertexOutOfRange {
                        handle: index,
                        vertex: u64::from(vertex),
                        vertex_count: mesh.vertex_count(),
                    });
                }
                Ok(Weights { vertices: [vertex; 3], bary: [1.0, 0.0, 0.0], len: 1 })
            }
            Self::Point { triangle, bary } => {
                let Some(&vertices) = mesh.triangles().get(triangle as usize) else {
                    return Err(Error::HandleTriangleOutOfRange {
                        handle: index,
                        triangle: u64::from(triangle),
                        triangle_count: mesh.triangle_count(),
                    });
                };
                let sum: f64 = bary.iter().sum();
                let valid =
                    bary.iter().all(|b| b.is_finite() && *b >= -BARY_TOLERANCE) && (sum - 1.0).abs() <= BARY_TOLERANCE;
                if !valid {
                    return Err(Error::BadBarycentric { handle: index, bary });
                }
                let clamped = bary.map(|b| b.max(0.0));
                let total: f64 = clamped.iter().sum();
                Ok(Weights { vertices, bary: clamped.map(|b| b / total), len: 3 })
            }
        }
    }
}
