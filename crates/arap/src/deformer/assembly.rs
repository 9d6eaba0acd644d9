//! Assembly of the two system matrices (lower triangles, CSC).
//!
//! Both are "edge energy + point terms": the edge energy depends only on the
//! mesh; each point term `c² (Σ β v)²` pins a point (a handle with `c = w`, or
//! an anchor with `c = 1`, see `low_rank.rs`).

use nalgebra_sparse::{CooMatrix, CscMatrix};

use crate::fit::EdgeFit;

/// A point term: `coefficient · Σ_i β_i v_i` over solvable-vertex indices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PointTerm {
    pub vertices: [u32; 3],
    pub bary: [f64; 3],
    pub len: usize,
    pub coefficient: f64,
}

impl PointTerm {
    /// `(vertex, coefficient · β)` pairs: the non-zeros of the term's column `u`.
    pub fn entries(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        (0..self.len).map(|i| (self.vertices[i] as usize, self.coefficient * self.bary[i]))
    }
}

/// An edge of the solvable part: its fit and its neighbours' solvable indices.
pub(crate) type LocalEdge<'a> = (&'a EdgeFit, &'a [u32; 4]);

/// The step-1 matrix `Σ_k h_kᵀ h_k + Σ_terms u uᵀ ⊗ I₂` over interleaved
/// unknowns `(x_0, y_0, x_1, y_1, ...)`, with `h_k = D_k - E_k P_k`
/// (`D_k` picks `v'_j - v'_i`).
pub(crate) fn similarity_matrix<'a>(
    n: usize,
    edges: impl Iterator<Item = LocalEdge<'a>>,
    terms: &[PointTerm],
) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(2 * n, 2 * n);
    for (fit, local) in edges {
        let mut h = fit.edge_map();
        for value in h.iter_mut().flatten() {
            *value = -*value;
        }
        // D_k: row 0 is x_j - x_i (columns 2 and 0), row 1 is y_j - y_i (3 and 1).
        h[0][2] += 1.0;
        h[0][0] -= 1.0;
        h[1][3] += 1.0;
        h[1][1] -= 1.0;
        let width = 2 * fit.len;
        let dof = |col: usize| 2 * local[col / 2] as usize + col % 2;
        for a in 0..width {
            for b in 0..width {
                let (row, col) = (dof(a), dof(b));
                if row >= col {
                    let value = h[0][a] * h[0][b] + h[1][a] * h[1][b];
                    if value != 0.0 {
                        coo.push(row, col, value);
                    }
                }
            }
        }
    }
    for term in terms {
        for (a, ua) in term.entries() {
            for (b, ub) in term.entries() {
                if a >= b {
                    for axis in 0..2 {
                        coo.push(2 * a + axis, 2 * b + axis, ua * ub);
                    }
                }
            }
        }
    }
    CscMatrix::from(&coo)
}

/// The step-2 matrix: the edge graph Laplacian plus `Σ_terms u uᵀ`.
pub(crate) fn scale_matrix<'a>(
    n: usize,
    edges: impl Iterator<Item = LocalEdge<'a>>,
    terms: &[PointTerm],
) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(n, n);
    for (_, local) in edges {
        let (i, j) = (local[0] as usize, local[1] as usize);
        coo.push(i, i, 1.0);
        coo.push(j, j, 1.0);
        coo.push(i.max(j), i.min(j), -1.0);
    }
    for term in terms {
        for (a, ua) in term.entries() {
            for (b, ub) in term.entries() {
                if a >= b {
                    coo.push(a, b, ua * ub);
                }
            }
        }
    }
    CscMatrix::from(&coo)
}
