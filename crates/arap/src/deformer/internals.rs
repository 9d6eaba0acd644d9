//! Hooks for this workspace's tests and benchmarks (feature `internals`):
//! the deformer's matrices and how it shares a frame out. Not a stable API.

use nalgebra::Complex;
use nalgebra_sparse::CscMatrix;

use super::Deformer;
use super::assembly::{PointTerm, scale_matrix, similarity_matrix, similarity_matrix_complex};
use super::edge_parts::EdgeParts;

impl Deformer {
    /// The two base matrices that [`Deformer::new`] factors (lower
    /// triangles): step 1 in its real `2n x 2n` form over interleaved
    /// `(x, y)` unknowns, and step 2.
    pub fn debug_matrices(&self) -> (CscMatrix<f64>, CscMatrix<f64>) {
        let terms: Vec<PointTerm> = self.anchors.iter().map(|a| a.term).collect();
        let n = self.solvable_vertices.len();
        let edges = || self.edges();
        (similarity_matrix(n, edges(), &terms), scale_matrix(n, edges(), &terms))
    }

    /// The step-1 base matrix as [`Deformer::new`] factors it: complex
    /// Hermitian, `n x n` (lower triangle).
    pub fn debug_similarity_complex(&self) -> CscMatrix<Complex<f64>> {
        let terms: Vec<PointTerm> = self.anchors.iter().map(|a| a.term).collect();
        similarity_matrix_complex(self.solvable_vertices.len(), self.edges(), &terms, &[])
    }

    /// How a frame is shared out: the threads of the edge fits, of the
    /// step-1 base solves and of the step-2 base solves (1 = not shared).
    pub fn debug_threads(&self) -> [usize; 3] {
        [self.edge_parts.as_ref().map_or(1, EdgeParts::parts), self.base1.threads(), self.base2.threads()]
    }

    /// The rigid iterations' energy after each local step of the last
    /// [`DeformMode::Rigid`](crate::DeformMode::Rigid) solve (see `rigid.rs`).
    pub fn debug_rigid_energies(&self) -> &[f64] {
        &self.work.rigid.energies
    }
}
