//! Matrices on regular grids: the 5-point Laplacian, and a triangulated
//! grid with 2 x 2 blocks (two unknowns per vertex).

use nalgebra_sparse::{CooMatrix, CscMatrix};

/// Lower-triangle triplets of the 5-point Laplacian of an `nx x ny` grid,
/// plus `shift` on the diagonal.
pub fn grid_laplacian_lower(nx: usize, ny: usize, shift: f64) -> Vec<(usize, usize, f64)> {
    let id = |x: usize, y: usize| y * nx + x;
    let mut t = Vec::new();
    for y in 0..ny {
        for x in 0..nx {
            let mut deg = 0.0;
            if x > 0 {
                deg += 1.0;
            }
            if x + 1 < nx {
                deg += 1.0;
                t.push((id(x + 1, y), id(x, y), -1.0));
            }
            if y > 0 {
                deg += 1.0;
            }
            if y + 1 < ny {
                deg += 1.0;
                t.push((id(x, y + 1), id(x, y), -1.0));
            }
            t.push((id(x, y), id(x, y), deg + shift));
        }
    }
    t
}

/// The full 5-point grid Laplacian plus `shift` I.
pub fn grid_laplacian(nx: usize, ny: usize, shift: f64) -> CscMatrix<f64> {
    full(nx * ny, &grid_laplacian_lower(nx, ny, shift))
}

/// A matrix shaped like the ARAP systems: a triangulated `nx x ny` grid
/// (each quad split by a diagonal) with two unknowns (x, y) per vertex and a
/// 2x2 block `[[w, c], [c, w]]`-style coupling per edge, made positive
/// definite by a diagonal shift.
pub fn mesh_2x2_blocks(nx: usize, ny: usize, shift: f64) -> CscMatrix<f64> {
    let id = |x: usize, y: usize| y * nx + x;
    let mut edges = Vec::new();
    for y in 0..ny {
        for x in 0..nx {
            if x + 1 < nx {
                edges.push((id(x, y), id(x + 1, y)));
            }
            if y + 1 < ny {
                edges.push((id(x, y), id(x, y + 1)));
            }
            if x + 1 < nx && y + 1 < ny {
                edges.push((id(x, y), id(x + 1, y + 1)));
            }
        }
    }
    let nv = nx * ny;
    let mut diag = vec![[0.0f64; 3]; nv]; // (xx, yx, yy) per vertex
    let mut t = Vec::new();
    for (k, &(a, b)) in edges.iter().enumerate() {
        // A symmetric PSD 2x2 edge block B = [[p, q], [q, r]]; the edge
        // contributes [[B, -B], [-B, B]].
        #[allow(clippy::cast_precision_loss)]
        let s = (k % 7) as f64 * 0.1;
        let (p, q, r) = (1.0 + s, 0.3 * s, 1.2 - 0.5 * s);
        let (hi, lo) = (a.max(b), a.min(b));
        t.push((2 * hi, 2 * lo, -p));
        t.push((2 * hi + 1, 2 * lo, -q));
        t.push((2 * hi, 2 * lo + 1, -q));
        t.push((2 * hi + 1, 2 * lo + 1, -r));
        for v in [a, b] {
            diag[v][0] += p;
            diag[v][1] += q;
            diag[v][2] += r;
        }
    }
    for (v, d) in diag.iter().enumerate() {
        t.push((2 * v, 2 * v, d[0] + shift));
        t.push((2 * v + 1, 2 * v, d[1]));
        t.push((2 * v + 1, 2 * v + 1, d[2] + shift));
    }
    full(2 * nv, &t)
}

/// The symmetric matrix of the lower-triangle triplets `lower`, stored in full.
fn full(n: usize, lower: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(n, n);
    for &(i, j, v) in lower {
        coo.push(i, j, v);
        if i != j {
            coo.push(j, i, v);
        }
    }
    CscMatrix::from(&coo)
}
