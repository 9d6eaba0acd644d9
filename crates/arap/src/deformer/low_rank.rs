//! Pin changes without refactoring: the capacitance-matrix (Woodbury) form.
//!
//! The matrices of both steps are `A = E + Σ_terms u uᵀ`: the edge energy `E`
//! plus one rank-one term per pinned point. `E` alone is singular (it does not
//! see rigid motions), so the deformer factors, once per mesh, a *base*
//! `B = E + Σ_anchors a aᵀ` with two unit-weight anchor points per component.
//! A handle set then differs from the base by a few terms:
//!
//! ```text
//! A = B + U S Uᵀ,   U = [handles (w β) | removed anchors],   S = diag(+1 | -1)
//! ```
//!
//! and the Sherman-Morrison-Woodbury identity gives, with `Y = B⁻¹ U` and the
//! small capacitance matrix `C = S + Uᵀ Y`,
//!
//! ```text
//! A⁻¹ b     = B⁻¹ b - Y C⁻¹ Uᵀ B⁻¹ b
//! A⁻¹ U g   = Y C⁻¹ S g          (since Uᵀ Y = C - S)
//! ```
//!
//! The columns of `Y` are one base solve per term and are cached per handle,
//! so adding a pin costs one solve with each base factor, and removing one
//! costs nothing but rebuilding `C`. Step 1's right-hand side is exactly of
//! the form `U g`, so step 1 is the dense product `Y C⁻¹ S g` per frame.
//!
//! Anchors are weighted 1 (like an edge), not `w`, so that removing one does
//! not subtract two nearly equal large numbers in `C`.
//!
//! # Paired columns (step 1)
//!
//! Step 1 is complex-linear: writing a vertex as `z = x + i y`, the fitted
//! similarity of an edge is `c - i s = Σ (a_n - i b_n) z_n` (see `fit.rs`), so
//! every edge residual and point term is a complex multiple of the unknowns,
//! and the real `2n x 2n` matrix commutes with `J`, the multiplication by `i`
//! (`(x, y) -> (-y, x)` per vertex). A point term's two columns are `u_x` and
//! `u_y = J u_x`, hence `B⁻¹ u_y = J B⁻¹ u_x`: one substitution gives both,
//! and only half of `Y` is stored and streamed per frame.

use nalgebra::{DMatrix, DVector, Dyn, LU};

use crate::threads::run_parts;

/// One step's low-rank correction.
#[derive(Debug)]
pub(crate) struct LowRank {
    /// `Y = B⁻¹ U`, column-major, `rows x columns`; when `paired`, only
    /// its even columns (`rows x columns / 2`): column `2t + 1` is `J` of column `2t`.
    y: Vec<f64>,
    rows: usize,
    paired: bool,
    /// The non-zeros `(row, value)` of each column of `U`.
    u: Vec<Vec<(usize, f64)>>,
    signs: Vec<f64>,
    /// `C`'s rows are stored scaled by these (see `new`); right-hand sides must be too.
    row_scale: Vec<f64>,
    capacitance: LU<f64, Dyn, Dyn>,
    /// Reused per-frame buffers.
    small: DMatrix<f64>,
    coefficients: Vec<[f64; 2]>,
}

impl LowRank {
    /// Builds the correction from `Y`'s columns (each `rows` long), `U`'s
    /// columns and the signs. `None` when the capacitance matrix is singular,
    /// which means the corrected matrix is.
    pub fn new(y: Vec<f64>, rows: usize, u: Vec<Vec<(usize, f64)>>, signs: Vec<f64>) -> Option<Self> {
        Self::build(y, rows, u, signs, false)
    }

    /// Like [`LowRank::new`] for a complex-linear step (see the module docs):
    /// `U`'s columns come in pairs `(u, J u)`, and `y_half` holds `B⁻¹ u` of
    /// each pair only (`rows` even, `rows x columns / 2`).
    pub fn new_paired(y_half: Vec<f64>, rows: usize, u: Vec<Vec<(usize, f64)>>, signs: Vec<f64>) -> Option<Self> {
        Self::build(y_half, rows, u, signs, true)
    }

    fn build(y: Vec<f64>, rows: usize, u: Vec<Vec<(usize, f64)>>, signs: Vec<f64>, paired: bool) -> Option<Self> {
        let m = u.len();
        debug_assert_eq!(y.len(), if paired { rows * m.div_ceil(2) } else { rows * m });
        let mut c = DMatrix::from_diagonal(&DVector::from_vec(signs.clone()));
        for (i, column) in u.iter().enumerate() {
            for j in 0..m {
                let stored = if paired { j / 2 } else { j };
                let y_j = &y[stored * rows..(stored + 1) * rows];
                // (J y)[2v] = -y[2v + 1], (J y)[2v + 1] = y[2v].
                let entry = |row: usize| match (paired && j % 2 == 1, row % 2) {
                    (false, _) => y_j[row],
                    (true, 0) => -y_j[row + 1],
                    (true, _) => y_j[row - 1],
                };
                c[(i, j)] += column.iter().map(|&(row, value)| value * entry(row)).sum::<f64>();
            }
        }
        // Symmetrise away rounding: C is symmetric in exact arithmetic.
        let mut c = (&c + c.transpose()) * 0.5;
        // Handle rows are of the order of w² and anchor rows of 1: scale every
        // row to a largest entry of 1, so that one relative pivot test fits all.
        let row_scale: Vec<f64> = (0..m)
            .map(|i| {
                let largest = c.row(i).iter().fold(0.0f64, |a, v| a.max(v.abs()));
                if largest > 0.0 { 1.0 / largest } else { 1.0 }
            })
            .collect();
        for (i, scale) in row_scale.iter().enumerate() {
            c.row_mut(i).scale_mut(*scale);
        }
        let capacitance = c.lu();
        if m > 0 && capacitance.u().diagonal().iter().any(|p| !(p.abs() > 1e-12)) {
            return None;
        }
        Some(Self {
            y,
            rows,
            paired,
            u,
            signs,
            row_scale,
            capacitance,
            small: DMatrix::zeros(m, 2),
            coefficients: Vec::new(),
        })
    }

    /// Number of low-rank columns.
    pub fn columns(&self) -> usize {
        self.u.len()
    }

    /// `out = A⁻¹ U g = Y C⁻¹ S g` (`g` has one entry per column).
    /// Long columns are shared out to up to `threads` threads.
    pub fn solve_columns(&mut self, g: &[f64], out: &mut [f64], threads: usize) {
        let m = self.columns();
        let mut q = self.small.column_mut(0);
        for j in 0..m {
            q[j] = self.row_scale[j] * self.signs[j] * g[j];
        }
        let mut q = self.small.columns_mut(0, 1);
        // A singular C was refused in `new`, so this cannot fail.
        let _ = self.capacitance.solve_mut(&mut q);
        let rows = self.rows;
        if !self.paired {
            out.fill(0.0);
            for j in 0..m {
                let coefficient = self.small[(j, 0)];
                if coefficient != 0.0 {
                    let y_j = &self.y[j * rows..(j + 1) * rows];
                    for (o, y) in out.iter_mut().zip(y_j) {
                        *o += coefficient * y;
                    }
                }
            }
            return;
        }
        // Σ_t q_2t Y_t + J Σ_t q_2t+1 Y_t, in blocks of rows that stay in L1
        // while every stored column streams through once; the blocks are
        // independent, so long columns are shared out to threads.
        let pairs = m / 2;
        self.coefficients.clear();
        self.coefficients.extend((0..pairs).map(|t| [self.small[(2 * t, 0)], self.small[(2 * t + 1, 0)]]));
        let (y, coefficients) = (&self.y, &self.coefficients);
        let chunks = row_chunks(out, rows, threads, 2 * BLOCK);
        run_parts(chunks, |_, (start, chunk)| paired_product(y, rows, start, coefficients, chunk));
    }

    /// Solves `A x = b + U g` for two right-hand sides (column-major
    /// `rows x 2`; `g` is column-major `columns x 2`), given `z = B⁻¹ b`,
    /// in place:
    ///
    /// ```text
    /// x = z - Y C⁻¹ Uᵀ z + Y C⁻¹ S g = z - Y C⁻¹ (Uᵀ z - S g)
    /// ```
    ///
    /// Keeping the handle part `U g` out of `b` matters: `B⁻¹ (U g)` is of
    /// the order of `w²` and would cancel against the correction.
    /// Long columns are shared out to up to `threads` threads.
    pub fn solve_two(&mut self, z: &mut [f64], g: &[f64], threads: usize) {
        debug_assert!(!self.paired, "paired columns are for step 1's solve_columns");
        let (m, rows) = (self.columns(), self.rows);
        for (j, column) in self.u.iter().enumerate() {
            for rhs in 0..2 {
                let z_r = &z[rhs * rows..(rhs + 1) * rows];
                let utz: f64 = column.iter().map(|&(row, value)| value * z_r[row]).sum();
                self.small[(j, rhs)] = self.row_scale[j] * (utz - self.signs[j] * g[rhs * m + j]);
            }
        }
        let _ = self.capacitance.solve_mut(&mut self.small);
        self.coefficients.clear();
        self.coefficients.extend((0..m).map(|j| [self.small[(j, 0)], self.small[(j, 1)]]));
        let (z0, z1) = z.split_at_mut(rows);
        let (y, coefficients) = (&self.y, &self.coefficients);
        let chunks = row_chunks(z0, rows, threads, BLOCK).zip(row_chunks(z1, rows, threads, BLOCK));
        run_parts(chunks, |_, ((start, z0), (_, z1))| {
            for (j, &[s0, s1]) in coefficients.iter().enumerate() {
                let y_j = &y[j * rows + start..j * rows + start + z0.len()];
                for ((a, b), y) in z0.iter_mut().zip(z1.iter_mut()).zip(y_j) {
                    *a -= s0 * y;
                    *b -= s1 * y;
                }
            }
        });
    }
}

/// Rows per block of the paired product (a block of `out` and its `J` part stay in L1).
const BLOCK: usize = 1024;

/// Columns at least this long are shared out to threads (a thread costs
/// tens of microseconds to start; this many rows take about as long per column).
const MIN_PARALLEL_ROWS: usize = 50_000;

/// `v` cut into up to `threads` contiguous chunks of whole `align`-row
/// blocks, each with the index of its first row; one chunk for short columns.
fn row_chunks(v: &mut [f64], rows: usize, threads: usize, align: usize) -> impl Iterator<Item = (usize, &mut [f64])> {
    let parts = if rows >= MIN_PARALLEL_ROWS { threads.max(1) } else { 1 };
    let size = (rows.div_ceil(parts).div_ceil(align) * align).max(align);
    v.chunks_mut(size).enumerate().map(move |(p, chunk)| (p * size, chunk))
}

/// `out = Σ_t c_t0 Y_t + J Σ_t c_t1 Y_t` for the rows `start..start + out.len()`
/// (`start` even; `Y_t` is stored column `t` of `y`, `rows` long).
fn paired_product(y: &[f64], rows: usize, start: usize, coefficients: &[[f64; 2]], out: &mut [f64]) {
    let mut odd = [0.0; BLOCK];
    for (b, even) in out.chunks_mut(BLOCK).enumerate() {
        let first = start + b * BLOCK;
        let odd = &mut odd[..even.len()];
        even.fill(0.0);
        odd.fill(0.0);
        for (t, &[qe, qo]) in coefficients.iter().enumerate() {
            let y_t = &y[t * rows + first..t * rows + first + even.len()];
            for ((e, o), y) in even.iter_mut().zip(odd.iter_mut()).zip(y_t) {
                *e += qe * y;
                *o += qo * y;
            }
        }
        // (J v)[2k] = -v[2k + 1], (J v)[2k + 1] = v[2k].
        for (e, o) in even.chunks_exact_mut(2).zip(odd.chunks_exact(2)) {
            e[0] -= o[1];
            e[1] += o[0];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn woodbury_matches_a_dense_inverse() {
        // B: a random SPD 6x6; U: two terms, one added, one removed.
        let n = 6;
        let r = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let b = &r * r.transpose() + DMatrix::identity(n, n) * 3.0;
        let u = vec![vec![(0, 2.0), (3, 1.0)], vec![(5, 0.5)]];
        let signs = vec![1.0, -1.0];
        let mut u_dense = DMatrix::zeros(n, 2);
        for (j, col) in u.iter().enumerate() {
            for &(row, v) in col {
                u_dense[(row, j)] = v;
            }
        }
        let s = DMatrix::from_diagonal(&DVector::from_vec(signs.clone()));
        let a = &b + &u_dense * &s * u_dense.transpose();
        let b_inv = b.clone().try_inverse().unwrap();
        let y = &b_inv * &u_dense;
        let mut low = LowRank::new(y.as_slice().to_vec(), n, u, signs).unwrap();

        let rhs = DMatrix::from_fn(n, 2, |i, j| (i as f64 + 1.0) * if j == 0 { 1.0 } else { -0.5 });
        let g2 = DMatrix::from_row_slice(2, 2, &[0.3, -1.0, 0.0, 0.0]);
        let expected = a.clone().lu().solve(&(&rhs + &u_dense * &g2)).unwrap();
        let mut z = (&b_inv * &rhs).as_slice().to_vec();
        low.solve_two(&mut z, g2.as_slice(), 1);
        for (got, want) in z.iter().zip(expected.as_slice()) {
            assert!((got - want).abs() < 1e-10, "{got} {want}");
        }

        let g = [0.7, 0.0];
        let expected = a.lu().solve(&(&u_dense * DVector::from_row_slice(&g))).unwrap();
        let mut out = vec![0.0; n];
        low.solve_columns(&g, &mut out, 1);
        for (got, want) in out.iter().zip(expected.iter()) {
            assert!((got - want).abs() < 1e-10, "{got} {want}");
        }
    }

    /// The real form of a complex Hermitian positive definite matrix
    /// (interleaved `(re, im)` unknowns) commutes with `J`.
    fn complex_spd(vertices: usize) -> DMatrix<f64> {
        let n = 2 * vertices;
        let re = DMatrix::from_fn(vertices, vertices, |i, j| ((i * 5 + j * 3) % 7) as f64 - 3.0);
        let im = DMatrix::from_fn(vertices, vertices, |i, j| ((i * 2 + j * 5) % 5) as f64 - 2.0);
        let mut r = DMatrix::zeros(n, n);
        for i in 0..vertices {
            for j in 0..vertices {
                let (a, b) = (re[(i, j)], im[(i, j)]);
                r[(2 * i, 2 * j)] = a;
                r[(2 * i, 2 * j + 1)] = -b;
                r[(2 * i + 1, 2 * j)] = b;
                r[(2 * i + 1, 2 * j + 1)] = a;
            }
        }
        &r * r.transpose() + DMatrix::identity(n, n) * 2.0
    }

    #[test]
    fn paired_columns_match_the_full_correction() {
        let b = complex_spd(4);
        let n = b.nrows();
        // Two point terms (one added, one removed), each as its (u, J u) pair.
        let points = [vec![(0usize, 2.0), (2, 0.5)], vec![(3, 1.5)]];
        let signs = vec![1.0, 1.0, -1.0, -1.0];
        let mut u = Vec::new();
        for point in &points {
            for axis in 0..2 {
                u.push(point.iter().map(|&(v, value)| (2 * v + axis, value)).collect::<Vec<_>>());
            }
        }
        let mut u_dense = DMatrix::zeros(n, u.len());
        for (j, col) in u.iter().enumerate() {
            for &(row, v) in col {
                u_dense[(row, j)] = v;
            }
        }
        let y = b.clone().try_inverse().unwrap() * &u_dense;
        let half: Vec<f64> =
            (0..u.len()).step_by(2).flat_map(|j| y.column(j).iter().copied().collect::<Vec<_>>()).collect();
        let mut full = LowRank::new(y.as_slice().to_vec(), n, u.clone(), signs.clone()).unwrap();
        let mut paired = LowRank::new_paired(half, n, u, signs).unwrap();
        let g = [0.7, -0.2, 0.0, 0.0];
        let (mut want, mut got) = (vec![0.0; n], vec![0.0; n]);
        full.solve_columns(&g, &mut want, 1);
        paired.solve_columns(&g, &mut got, 1);
        for (got, want) in got.iter().zip(&want) {
            assert!((got - want).abs() < 1e-12 * (1.0 + want.abs()), "{got} {want}");
        }
        assert!(want.iter().any(|v| v.abs() > 1e-3), "a non-trivial solution");
    }

    #[test]
    fn threads_give_the_same_products_bit_for_bit() {
        // Columns long enough to be shared out; the values are arbitrary
        // (C only has to be invertible), the rows do not interact.
        let rows = 2 * (MIN_PARALLEL_ROWS + 777);
        let mut rng = arap_sparse::bench_support::SplitMix(5);
        let columns = 4;
        let y: Vec<f64> = (0..rows * columns).map(|_| rng.unit() - 0.5).collect();
        let u: Vec<Vec<(usize, f64)>> = (0..columns).map(|j| vec![(17 * j + 3, 1.0 + j as f64)]).collect();
        let signs = vec![1.0, -1.0, 1.0, -1.0];
        let mut plain = LowRank::new(y.clone(), rows, u.clone(), signs.clone()).unwrap();
        let mut paired = LowRank::new_paired(y[..rows * columns / 2].to_vec(), rows, u, signs).unwrap();
        let g = [0.3, -1.2, 0.8, 2.0];
        let g2 = [0.3, -1.2, 0.8, 2.0, -0.4, 0.1, 0.0, 1.5];
        let z: Vec<f64> = (0..2 * rows).map(|_| rng.unit() - 0.5).collect();
        let (mut one, mut z_one) = (vec![0.0; rows], z.clone());
        paired.solve_columns(&g, &mut one, 1);
        plain.solve_two(&mut z_one, &g2, 1);
        for threads in [2, 3] {
            let (mut many, mut z_many) = (vec![f64::NAN; rows], z.clone());
            paired.solve_columns(&g, &mut many, threads);
            plain.solve_two(&mut z_many, &g2, threads);
            assert_eq!(many, one, "{threads} threads, paired product");
            assert_eq!(z_many, z_one, "{threads} threads, two-column correction");
        }
        assert!(one.iter().any(|v| v.abs() > 1e-3));
    }

    #[test]
    fn a_singular_correction_is_refused() {
        // B = I (2x2), removing the whole of e_0 e_0ᵀ makes A singular.
        let y = vec![1.0, 0.0];
        assert!(LowRank::new(y, 2, vec![vec![(0, 1.0)]], vec![-1.0]).is_none());
    }
}
