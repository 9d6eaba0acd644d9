//! Triangle meshes as plain arrays and matrices with the stencils of the
//! ARAP systems on them.
//!
//! The two-step ARAP method (Igarashi & Igarashi, 2009) factors two
//! matrices per mesh: an edge Laplacian (`n x n`), and a similarity matrix
//! that couples every pair of vertices of an edge's *neighbourhood* (its two
//! ends and the vertex opposite it in each of its triangles), `n x n`
//! complex Hermitian or `2n x 2n` real with interleaved `x, y` unknowns.
//! The generators here give those patterns with random values, made
//! positive definite by a diagonal shift; the meshes number their vertices
//! as `arap::shapes` does (a disk ring by ring from the centre), since the
//! tie-breaks of minimum degree depend on the numbering.

use std::f64::consts::TAU;

use nalgebra::Complex;
use nalgebra_sparse::{CooMatrix, CscMatrix};

use super::SplitMix;

/// A 2D triangle mesh: vertex coordinates and triangles (indices into them).
#[derive(Debug, Clone, PartialEq)]
pub struct TestMesh {
    /// Vertex positions.
    pub coords: Vec<[f64; 2]>,
    /// Triangles as three vertex indices.
    pub triangles: Vec<[usize; 3]>,
}

impl TestMesh {
    /// A disk of radius `radius`, `rings` rings deep: ring `r` has `6 r`
    /// vertices (vertex 0 is the centre), about `3 rings²` vertices in all.
    #[must_use]
    pub fn disk(radius: f64, rings: usize) -> Self {
        let mut coords = vec![[0.0, 0.0]];
        let ring_start = |r: usize| if r == 0 { 0 } else { 1 + 3 * r * (r - 1) };
        for r in 1..=rings {
            for s in 0..6 * r {
                let angle = TAU * s as f64 / (6 * r) as f64;
                let length = radius * r as f64 / rings as f64;
                coords.push([angle.cos() * length, angle.sin() * length]);
            }
        }
        let mut triangles = Vec::new();
        for r in 1..=rings {
            let (inner, outer) = (ring_start(r - 1), ring_start(r));
            let (n_inner, n_outer) = (if r == 1 { 1 } else { 6 * (r - 1) }, 6 * r);
            // Walk both rings together, always advancing the one that lags in angle.
            let (mut i, mut o) = (0, 0);
            while i < n_inner * usize::from(r > 1) || o < n_outer {
                let angle_i = (i + 1) as f64 / n_inner as f64;
                let angle_o = (o + 1) as f64 / n_outer as f64;
                let (vi, vo) = (inner + i % n_inner, outer + o % n_outer);
                if r == 1 || (o < n_outer && angle_o <= angle_i) || i >= n_inner {
                    triangles.push([vi, vo, outer + (o + 1) % n_outer]);
                    o += 1;
                } else {
                    triangles.push([vi, vo, inner + (i + 1) % n_inner]);
                    i += 1;
                }
            }
        }
        Self { coords, triangles }
    }

    /// A `width x height` rectangle of `columns x rows` squares, each split
    /// in two triangles, the diagonals alternating.
    #[must_use]
    pub fn bar(width: f64, height: f64, columns: usize, rows: usize) -> Self {
        let stride = columns + 1;
        let coords = (0..=rows)
            .flat_map(|r| {
                (0..=columns).map(move |c| [width * c as f64 / columns as f64, height * r as f64 / rows as f64])
            })
            .collect();
        let mut triangles = Vec::with_capacity(2 * columns * rows);
        for r in 0..rows {
            for c in 0..columns {
                let v = r * stride + c;
                if (r + c) % 2 == 0 {
                    triangles.push([v, v + 1, v + stride + 1]);
                    triangles.push([v, v + stride + 1, v + stride]);
                } else {
                    triangles.push([v, v + 1, v + stride]);
                    triangles.push([v + 1, v + stride + 1, v + stride]);
                }
            }
        }
        Self { coords, triangles }
    }

    /// A ring between radii `inner` and `outer` of `rings` rings of
    /// `segments` quads each (a mesh with a hole).
    #[must_use]
    pub fn annulus(inner: f64, outer: f64, rings: usize, segments: usize) -> Self {
        let mut coords = Vec::new();
        for r in 0..=rings {
            let radius = inner + (outer - inner) * r as f64 / rings.max(1) as f64;
            for s in 0..segments {
                let angle = TAU * (s as f64 + 0.5 * (r % 2) as f64) / segments as f64;
                coords.push([angle.cos() * radius, angle.sin() * radius]);
            }
        }
        let mut triangles = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let (a, b) = (r * segments + s, r * segments + (s + 1) % segments);
                let (c, d) = ((r + 1) * segments + s, (r + 1) * segments + (s + 1) % segments);
                if r % 2 == 0 {
                    triangles.extend([[a, b, c], [b, d, c]]);
                } else {
                    triangles.extend([[a, d, c], [a, b, d]]);
                }
            }
        }
        Self { coords, triangles }
    }

    /// The meshes side by side in one (several connected components),
    /// each moved by its offset.
    #[must_use]
    pub fn union(parts: &[(Self, [f64; 2])]) -> Self {
        let mut out = Self { coords: Vec::new(), triangles: Vec::new() };
        for (mesh, offset) in parts {
            let base = out.coords.len();
            out.coords.extend(mesh.coords.iter().map(|p| [p[0] + offset[0], p[1] + offset[1]]));
            out.triangles.extend(mesh.triangles.iter().map(|t| t.map(|v| v + base)));
        }
        out
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.coords.len()
    }

    /// The neighbourhood of every undirected edge, edges sorted by their
    /// ends `i < j`: `[i, j, l]` or `[i, j, l, r]`, with `l` and `r` the
    /// vertices opposite the edge in its one or two triangles.
    #[must_use]
    pub fn edge_neighbourhoods(&self) -> Vec<Vec<usize>> {
        let mut half_edges: Vec<(usize, usize, usize)> = Vec::with_capacity(3 * self.triangles.len());
        for &[a, b, c] in &self.triangles {
            for (p, q, opposite) in [(a, b, c), (b, c, a), (c, a, b)] {
                half_edges.push((p.min(q), p.max(q), opposite));
            }
        }
        half_edges.sort_unstable();
        let mut edges = Vec::with_capacity(half_edges.len() / 2 + 1);
        let mut start = 0;
        while start < half_edges.len() {
            let (i, j, _) = half_edges[start];
            let mut end = start + 1;
            while end < half_edges.len() && (half_edges[end].0, half_edges[end].1) == (i, j) {
                end += 1;
            }
            edges.push([i, j].into_iter().chain(half_edges[start..end].iter().map(|h| h.2)).collect());
            start = end;
        }
        edges
    }
}

/// The two real ARAP-shaped matrices of `mesh`, stored in full: the step-1
/// (similarity) matrix, `2n x 2n` with interleaved unknowns `x0, y0, x1, ...`,
/// whose 2x2 blocks couple every pair of vertices of an edge's neighbourhood
/// (`Σ_k h_kᵀ h_k` for a random `2 x 2|N_k|` row block `h_k`); and the step-2
/// (scale) matrix, the edge Laplacian, `n x n`. Both get `shift` on the
/// diagonal, which makes them positive definite.
#[must_use]
pub fn arap_like_matrices(mesh: &TestMesh, shift: f64, seed: u64) -> (CscMatrix<f64>, CscMatrix<f64>) {
    let n = mesh.vertex_count();
    let mut rng = SplitMix(seed);
    let (mut step1, mut step2) = (CooMatrix::new(2 * n, 2 * n), CooMatrix::new(n, n));
    for v in 0..n {
        step2.push(v, v, shift);
        step1.push(2 * v, 2 * v, shift);
        step1.push(2 * v + 1, 2 * v + 1, shift);
    }
    for neighbourhood in mesh.edge_neighbourhoods() {
        let (i, j) = (neighbourhood[0], neighbourhood[1]);
        push_symmetric(&mut step2, &[(i, i, 1.0), (j, j, 1.0), (j, i, -1.0)]);
        let unknowns: Vec<usize> = neighbourhood.iter().flat_map(|&v| [2 * v, 2 * v + 1]).collect();
        let h: Vec<[f64; 2]> = unknowns.iter().map(|_| [2.0 * rng.unit() - 1.0, 2.0 * rng.unit() - 1.0]).collect();
        for (p, &up) in unknowns.iter().enumerate() {
            for (q, &uq) in unknowns.iter().enumerate() {
                if up >= uq {
                    push_symmetric(&mut step1, &[(up, uq, h[p][0] * h[q][0] + h[p][1] * h[q][1])]);
                }
            }
        }
    }
    (CscMatrix::from(&step1), CscMatrix::from(&step2))
}

/// The step-1 matrix of `mesh` in its complex form, as the ARAP deformer
/// factors it: `n x n` Hermitian, `Σ_k h_kᴴ h_k` for a random complex row
/// `h_k` on each edge's neighbourhood, plus `shift` on the diagonal. Only
/// the lower triangle is stored.
#[must_use]
pub fn arap_like_complex(mesh: &TestMesh, shift: f64, seed: u64) -> CscMatrix<Complex<f64>> {
    let n = mesh.vertex_count();
    let mut rng = SplitMix(seed);
    let mut coo = CooMatrix::new(n, n);
    for v in 0..n {
        coo.push(v, v, Complex::new(shift, 0.0));
    }
    for neighbourhood in mesh.edge_neighbourhoods() {
        let h: Vec<Complex<f64>> =
            neighbourhood.iter().map(|_| Complex::new(2.0 * rng.unit() - 1.0, 2.0 * rng.unit() - 1.0)).collect();
        for (p, &a) in neighbourhood.iter().enumerate() {
            for (q, &b) in neighbourhood.iter().enumerate() {
                // Entry (a, b) of hᴴ h is conj(h_a) h_b; keep a >= b.
                if a >= b {
                    coo.push(a, b, h[p].conj() * h[q]);
                }
            }
        }
    }
    CscMatrix::from(&coo)
}

/// Pushes lower-triangle entries `(i, j, v)`, `i >= j`, and their mirror
/// images above the diagonal.
fn push_symmetric(coo: &mut CooMatrix<f64>, lower: &[(usize, usize, f64)]) {
    for &(i, j, v) in lower {
        coo.push(i, j, v);
        if i != j {
            coo.push(j, i, v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disk_has_the_expected_counts_and_a_closed_interior() {
        for rings in [1, 2, 5, 12] {
            let mesh = TestMesh::disk(1.0, rings);
            assert_eq!(mesh.vertex_count(), 1 + 3 * rings * (rings + 1));
            assert_eq!(mesh.triangles.len(), 6 * rings * rings);
            // Euler: V - E + F = 1 for a disk; boundary edges are the outer ring.
            let edges = mesh.edge_neighbourhoods();
            assert_eq!(mesh.vertex_count() + mesh.triangles.len(), edges.len() + 1);
            let boundary = edges.iter().filter(|e| e.len() == 3).count();
            assert_eq!(boundary, 6 * rings);
            assert!(edges.iter().all(|e| e.len() == 3 || e.len() == 4));
        }
    }

    #[test]
    fn bar_and_annulus_are_valid_meshes() {
        let bar = TestMesh::bar(3.0, 1.0, 6, 2);
        assert_eq!((bar.vertex_count(), bar.triangles.len()), (21, 24));
        let ring = TestMesh::annulus(0.5, 1.0, 3, 12);
        assert_eq!((ring.vertex_count(), ring.triangles.len()), (48, 72));
        // An annulus has Euler characteristic 0.
        assert_eq!(ring.vertex_count() + ring.triangles.len(), ring.edge_neighbourhoods().len());
        let both = TestMesh::union(&[(bar, [0.0, 0.0]), (ring, [5.0, 0.0])]);
        assert_eq!(both.vertex_count(), 69);
        assert!(both.triangles.iter().flatten().all(|&v| v < 69));
    }

    #[test]
    fn arap_like_matrices_are_symmetric_with_the_neighbourhood_stencils() {
        let mesh = TestMesh::disk(1.0, 3);
        let n = mesh.vertex_count();
        let (a1, a2) = arap_like_matrices(&mesh, 1e-3, 1);
        assert_eq!((a1.nrows(), a2.nrows()), (2 * n, n));
        for a in [&a1, &a2] {
            let dense = nalgebra::DMatrix::from(a);
            // Equal up to the order in which the conversion sums duplicates.
            assert!((&dense - dense.transpose()).abs().max() < 1e-13 * dense.abs().max());
            assert!(dense.clone().cholesky().is_some(), "positive definite");
        }
        // Step 2 couples the ends of an edge only, step 1 the whole neighbourhood.
        let stored = |a: &CscMatrix<f64>, i: usize, j: usize| {
            a.row_indices()[a.col_offsets()[j]..a.col_offsets()[j + 1]].contains(&i)
        };
        let edges = mesh.edge_neighbourhoods();
        let interior = edges.iter().find(|e| e.len() == 4).expect("an interior edge");
        let (l, r) = (interior[2], interior[3]);
        let is_edge = edges.iter().any(|e| e[..2] == [l.min(r), l.max(r)]);
        assert!(!is_edge, "opposite vertices of an interior edge of this disk are not adjacent");
        assert!(!stored(&a2, l, r));
        assert!(stored(&a1, 2 * l, 2 * r) && stored(&a1, 2 * l + 1, 2 * r));
        let c = arap_like_complex(&mesh, 1e-3, 1);
        assert_eq!(c.nrows(), n);
        assert!(c.triplet_iter().all(|(i, j, _)| i >= j), "lower triangle only");
        let (hi, lo) = (l.max(r), l.min(r));
        assert!(c.row_indices()[c.col_offsets()[lo]..c.col_offsets()[lo + 1]].contains(&hi));
    }
}
