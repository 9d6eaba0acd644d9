//! Assembly of the two system matrices (lower triangles, CSC).
//!
//! Both are "edge energy + point terms": the edge energy depends only on the
//! mesh and its edge weights (starch); each point term `c² (Σ β v)²` pins a point (a handle with `c = w`, or
//! an anchor with `c = 1`, see `low_rank.rs`).

use nalgebra::Complex;
use nalgebra_sparse::{CooMatrix, CscMatrix};

use super::rotation_terms::RingTerm;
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

/// An edge of the solvable part: its fit, its neighbours' solvable indices
/// and its weight in the edge energies (`1 + K s`, see `starch.rs`).
pub(crate) type LocalEdge<'a> = (&'a EdgeFit, &'a [u32; 4], f64);

/// The step-1 matrix in real form, `Σ_k h_kᵀ h_k + Σ_terms u uᵀ ⊗ I₂`
/// over interleaved unknowns `(x_0, y_0, x_1, y_1, ...)`, with
/// `h_k = D_k - E_k P_k` (`D_k` picks `v'_j - v'_i`). The deformer factors
/// [`similarity_matrix_complex`]; this form is the reference the tests and
/// benchmarks compare it with.
#[cfg(any(test, feature = "internals"))]
pub(crate) fn similarity_matrix<'a>(
    n: usize,
    edges: impl Iterator<Item = LocalEdge<'a>>,
    terms: &[PointTerm],
) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(2 * n, 2 * n);
    for (fit, local, weight) in edges {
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
                    let value = weight * (h[0][a] * h[0][b] + h[1][a] * h[1][b]);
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

/// The step-1 matrix as the complex Hermitian `n x n` matrix whose real form
/// is [`similarity_matrix`] (lower triangle): with `z = x + i y`, edge `k`'s
/// residual is `h_k · z = (z_j - z_i) - e_k Σ_n (a_n - i b_n) z_n` (`e_k` the
/// rest edge as a complex number, see `fit.rs`), so the energy adds
/// `h_kᴴ h_k`, a point term `u uᵀ`, and a turning pin's ring term (see
/// `rotation_terms.rs`) `qᴴ q` with `q_n = a_n - i b_n`.
pub(crate) fn similarity_matrix_complex<'a>(
    n: usize,
    edges: impl Iterator<Item = LocalEdge<'a>>,
    terms: &[PointTerm],
    rings: &[RingTerm],
) -> CscMatrix<Complex<f64>> {
    let mut coo = CooMatrix::new(n, n);
    // An edge couples up to four unknowns (10 lower entries); reserving
    // them spares the growth's copies (a tenth of the assembly at 100k).
    coo.reserve(10 * edges.size_hint().0 + 6 * terms.len());
    for (fit, local, weight) in edges {
        let e = Complex::new(fit.rest_edge.x, fit.rest_edge.y);
        let mut h = [Complex::new(0.0, 0.0); 4];
        for (q, hq) in h.iter_mut().enumerate().take(fit.len) {
            *hq = -(e * Complex::new(fit.a[q], -fit.b[q]));
        }
        h[0] -= 1.0;
        h[1] += 1.0;
        for p in 0..fit.len {
            for q in 0..fit.len {
                let (row, col) = (local[p] as usize, local[q] as usize);
                if row >= col {
                    coo.push(row, col, h[p].conj() * h[q] * weight);
                }
            }
        }
    }
    for term in terms {
        for (a, ua) in term.entries() {
            for (b, ub) in term.entries() {
                if a >= b {
                    coo.push(a, b, Complex::new(ua * ub, 0.0));
                }
            }
        }
    }
    for ring in rings {
        for &(p, ap, bp) in &ring.entries {
            for &(q, aq, bq) in &ring.entries {
                if p >= q {
                    coo.push(p, q, Complex::new(ap, bp) * Complex::new(aq, -bq));
                }
            }
        }
    }
    CscMatrix::from(&coo)
}

/// The step-2 matrix: the weighted edge graph Laplacian plus `Σ_terms u uᵀ`.
pub(crate) fn scale_matrix<'a>(
    n: usize,
    edges: impl Iterator<Item = LocalEdge<'a>>,
    terms: &[PointTerm],
) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(n, n);
    coo.reserve(3 * edges.size_hint().0 + 6 * terms.len());
    for (_, local, weight) in edges {
        let (i, j) = (local[0] as usize, local[1] as usize);
        coo.push(i, i, weight);
        coo.push(j, j, weight);
        coo.push(i.max(j), i.min(j), -weight);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DVec2;

    #[test]
    fn the_complex_matrix_is_the_real_one_in_complex_form() {
        let mesh = crate::shapes::figure(6).expect("figure");
        let rest: Vec<DVec2> = mesh.positions().to_vec();
        let topology = mesh.topology();
        let fits: Vec<EdgeFit> = topology.edges().iter().map(|e| EdgeFit::new(e, &rest)).collect();
        let local: Vec<[u32; 4]> = topology.edges().iter().map(|e| e.neighbours.map(|v| v.min(u32::MAX - 1))).collect();
        let n = mesh.vertex_count();
        let terms = [PointTerm { vertices: [3, 4, 5], bary: [0.2, 0.3, 0.5], len: 3, coefficient: 7.0 }];
        // Uneven edge weights, as starch makes them.
        let edges = || fits.iter().zip(&local).enumerate().map(|(k, (f, l))| (f, l, 1.0 + (k % 3) as f64));
        let real = similarity_matrix(n, edges(), &terms);
        let complex = similarity_matrix_complex(n, edges(), &terms, &[]);
        let mut blocks = std::collections::HashMap::new();
        for (row, col, &v) in complex.triplet_iter() {
            blocks.insert((row, col), v);
        }
        let largest = real.values().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(largest > 0.0);
        // Real form of z = a + ib: [[a, -b], [b, a]]; the real matrix keeps
        // its lower triangle, so every entry of it is checked once.
        for (row, col, &v) in real.triplet_iter() {
            let z = blocks.get(&(row / 2, col / 2)).copied().unwrap_or_default();
            let want = match (row % 2, col % 2) {
                (0, 0) | (1, 1) => z.re,
                (1, 0) => z.im,
                _ => -z.im,
            };
            assert!((v - want).abs() <= 1e-12 * largest, "({row}, {col}): {v} vs {want}");
        }
        // And the other way: no complex entry is missing from the real matrix.
        let entries: std::collections::HashMap<(usize, usize), f64> =
            real.triplet_iter().map(|(r, c, &v)| ((r, c), v)).collect();
        let at = |r: usize, c: usize| entries.get(&(r, c)).copied().unwrap_or(0.0);
        for (p, q, z) in complex.triplet_iter() {
            assert!((at(2 * p, 2 * q) - z.re).abs() <= 1e-12 * largest, "re ({p}, {q})");
            assert!((at(2 * p + 1, 2 * q) - z.im).abs() <= 1e-12 * largest, "im ({p}, {q})");
        }
    }
}
