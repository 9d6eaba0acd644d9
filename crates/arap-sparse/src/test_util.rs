//! Test matrices and dense reference computations shared by the tests of
//! the sparse module.

use nalgebra::DMatrix;
use nalgebra_sparse::{CooMatrix, CscMatrix};
use proptest::prelude::*;

pub(crate) use crate::bench_support::{SplitMix, TestMesh, arap_like_complex, arap_like_matrices};

/// Build a CSC matrix from triplets (duplicates are summed by the COO
/// conversion).
pub(crate) fn from_triplets(n: usize, triplets: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let mut coo = CooMatrix::new(n, n);
    for &(i, j, v) in triplets {
        coo.push(i, j, v);
    }
    CscMatrix::from(&coo)
}

/// Symmetric matrix from its lower-triangle triplets (`i >= j`), stored
/// either in full or as the lower triangle only.
pub(crate) fn symmetric(n: usize, lower: &[(usize, usize, f64)], full: bool) -> CscMatrix<f64> {
    let mut t = Vec::with_capacity(2 * lower.len());
    for &(i, j, v) in lower {
        assert!(i >= j);
        t.push((i, j, v));
        if full && i != j {
            t.push((j, i, v));
        }
    }
    from_triplets(n, &t)
}

/// The dense symmetric matrix whose lower triangle is stored in `a`.
pub(crate) fn dense_from_lower(a: &CscMatrix<f64>) -> DMatrix<f64> {
    let n = a.ncols();
    let mut d = DMatrix::zeros(n, n);
    for (i, j, &v) in a.triplet_iter() {
        if i >= j {
            d[(i, j)] += v;
            if i != j {
                d[(j, i)] += v;
            }
        }
    }
    d
}

/// Lower-triangle triplets of the 5-point Laplacian of an `nx x ny` grid,
/// plus `shift` on the diagonal.
pub(crate) fn grid_laplacian_lower(nx: usize, ny: usize, shift: f64) -> Vec<(usize, usize, f64)> {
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
pub(crate) fn grid_laplacian(nx: usize, ny: usize, shift: f64) -> CscMatrix<f64> {
    symmetric(nx * ny, &grid_laplacian_lower(nx, ny, shift), true)
}

/// A matrix shaped like the ARAP systems: a triangulated `nx x ny` grid
/// (each quad split by a diagonal) with two unknowns (x, y) per vertex and a
/// 2x2 block `[[w, c], [c, w]]`-style coupling per edge, made positive
/// definite by a diagonal shift.
pub(crate) fn mesh_2x2_blocks(nx: usize, ny: usize, shift: f64) -> CscMatrix<f64> {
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
    symmetric(2 * nv, &t, true)
}

/// `|| A x - b ||_inf / (||A||_inf ||x||_inf + ||b||_inf)` using the lower
/// triangle of `a` as the symmetric matrix.
pub(crate) fn relative_residual(a: &CscMatrix<f64>, x: &[f64], b: &[f64]) -> f64 {
    let n = a.ncols();
    let mut r: Vec<f64> = b.iter().map(|v| -v).collect();
    let mut row_abs = vec![0.0f64; n];
    for (i, j, &v) in a.triplet_iter() {
        if i >= j {
            r[i] += v * x[j];
            row_abs[i] += v.abs();
            if i != j {
                r[j] += v * x[i];
                row_abs[j] += v.abs();
            }
        }
    }
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    inf(&r) / (inf(&row_abs) * inf(x) + inf(b))
}

/// Strategy: a random symmetric positive definite matrix of size `1..=max_n`
/// as lower-triangle triplets. Half of the cases are diagonally dominant,
/// half are `Bᵀ B + δ I` with a sparse `B` (not diagonally dominant, and
/// with fill patterns of their own).
pub(crate) fn spd_lower(max_n: usize) -> impl Strategy<Value = (usize, Vec<(usize, usize, f64)>)> {
    (1..=max_n, 0.0f64..0.3, any::<bool>(), any::<u64>()).prop_map(|(n, density, dominant, seed)| {
        let mut rng = SplitMix(seed);
        if dominant {
            let mut dense = DMatrix::<f64>::zeros(n, n);
            for j in 0..n {
                for i in j + 1..n {
                    if rng.unit() < density {
                        let v = 2.0 * rng.unit() - 1.0;
                        dense[(i, j)] = v;
                        dense[(j, i)] = v;
                    }
                }
            }
            let mut t = Vec::new();
            for j in 0..n {
                let row_sum: f64 = dense.column(j).iter().map(|v| v.abs()).sum();
                t.push((j, j, row_sum + 0.1 + rng.unit()));
                for i in j + 1..n {
                    if dense[(i, j)] != 0.0 {
                        t.push((i, j, dense[(i, j)]));
                    }
                }
            }
            (n, t)
        } else {
            let m = n + 2;
            let mut b = DMatrix::<f64>::zeros(m, n);
            for r in 0..m {
                for c in 0..n {
                    if rng.unit() < density.max(0.02) {
                        b[(r, c)] = 2.0 * rng.unit() - 1.0;
                    }
                }
            }
            let mut g = b.transpose() * b;
            for k in 0..n {
                g[(k, k)] += 0.05 + rng.unit();
            }
            let mut t = Vec::new();
            for j in 0..n {
                for i in j..n {
                    if i == j || g[(i, j)] != 0.0 {
                        t.push((i, j, g[(i, j)]));
                    }
                }
            }
            (n, t)
        }
    })
}
