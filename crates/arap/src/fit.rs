//! The per-edge similarity fit of Igarashi & Igarashi (JGT 2009).
//!
//! For an edge `k = (i, j)` with neighbourhood `N_k` (3 or 4 vertices), the
//! best similarity transform `[[c, s], [-s, c]]` plus translation taking the
//! rest neighbourhood to a deformed one solves the least-squares problem
//! `G_k (c, s, t_x, t_y)ᵀ ≈ v'_{N_k}`, where `G_k` has two rows per neighbour
//! `v`:
//!
//! ```text
//! [ v_x   v_y   1  0 ]
//! [ v_y  -v_x   0  1 ]
//! ```
//!
//! So `(c, s)` is a fixed linear function of the deformed neighbourhood: the
//! first two rows `P_k` of `(G_kᵀ G_k)⁻¹ G_kᵀ`, precomputed once per mesh.
//! The translation columns make `(c, s)` independent of where the mesh is;
//! building `G_k` from coordinates relative to `v_i` gives the same `P_k`
//! (a translation of the rest neighbourhood only mixes the translation
//! unknowns) with far better conditioning.
//!
//! `G_kᵀ G_k` has the form `[[σ, 0, X, Y], [0, σ, Y, -X], [X, Y, m, 0],
//! [Y, -X, 0, m]]`, and so does its inverse `[[α, 0, β, γ], [0, α, γ, -β],
//! ...]`. Applying it to a neighbour's two columns of `G_kᵀ` shows that `P_k`
//! needs only two numbers per neighbour, `a_n = α x_n + β` and
//! `b_n = α y_n + γ`:
//!
//! ```text
//! c = Σ a_n x'_n + b_n y'_n,    s = Σ b_n x'_n - a_n y'_n
//! ```
//!
//! i.e. `c - i s = Σ (a_n - i b_n) z'_n` with `z = x + i y`: the fit is
//! complex-linear, which `deformer/low_rank.rs` relies on. Storing `a, b`
//! instead of `P_k` halves what a frame streams through.

use glam::DVec2;
use nalgebra::{Matrix4, Vector4};

use crate::topology::Edge;

/// The precomputed fit of one edge.
#[derive(Debug, Clone, Copy)]
pub(crate) struct EdgeFit {
    /// `a_n` and `b_n` of each neighbour (see the module docs); zero past `len`.
    pub a: [f64; 4],
    pub b: [f64; 4],
    /// The rest edge `e_k = v_j - v_i`.
    pub rest_edge: DVec2,
    /// Size of `N_k`: 3 on the boundary, 4 inside.
    pub len: usize,
    /// `α, β, γ` of the module docs (`a_n = α x_n + β`, `b_n = α y_n + γ`).
    pub alpha_beta_gamma: [f64; 3],
}

impl EdgeFit {
    /// Precomputes the fit from rest positions.
    pub fn new(edge: &Edge, rest: &[DVec2]) -> Self {
        let neighbourhood = edge.neighbourhood();
        let origin = rest[neighbourhood[0] as usize];
        let local: Vec<DVec2> = neighbourhood.iter().map(|&v| rest[v as usize] - origin).collect();
        let (p, alpha_beta_gamma) = general_fit(&local);
        let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
        for n in 0..local.len() {
            a[n] = p[0][2 * n];
            b[n] = p[0][2 * n + 1];
        }
        let [i, j] = edge.ends();
        Self { a, b, rest_edge: rest[j as usize] - rest[i as usize], len: local.len(), alpha_beta_gamma }
    }

    /// `P_k` in full: row 0 gives `c`, row 1 gives `s`, from the interleaved
    /// coordinates `(x_0, y_0, x_1, y_1, ...)` of the deformed neighbourhood.
    #[cfg(any(test, feature = "internals"))]
    pub fn p(&self) -> [[f64; 8]; 2] {
        let mut p = [[0.0; 8]; 2];
        for n in 0..self.len {
            p[0][2 * n] = self.a[n];
            p[0][2 * n + 1] = self.b[n];
            p[1][2 * n] = self.b[n];
            p[1][2 * n + 1] = -self.a[n];
        }
        p
    }

    /// `(c, s)` of the similarity that best fits the deformed neighbourhood;
    /// `deformed(n)` is the deformed position of neighbour `n` (`0..len`).
    /// The reference form of [`FrameFit::similarity`], which frames use.
    #[cfg(test)]
    pub fn similarity(&self, deformed: impl Fn(usize) -> DVec2) -> (f64, f64) {
        let (mut c, mut s) = (0.0, 0.0);
        for n in 0..self.len {
            let v = deformed(n);
            c += self.a[n] * v.x + self.b[n] * v.y;
            s += self.b[n] * v.x - self.a[n] * v.y;
        }
        (c, s)
    }

    /// As [`EdgeFit::similarity`] over all four slots: a boundary edge's
    /// missing fourth neighbour has `a = b = 0`, so `deformed(3)` only has to
    /// be finite.
    #[cfg(test)]
    pub fn similarity4(&self, deformed: impl Fn(usize) -> DVec2) -> (f64, f64) {
        let (mut c, mut s) = (0.0, 0.0);
        for n in 0..4 {
            let v = deformed(n);
            c += self.a[n] * v.x + self.b[n] * v.y;
            s += self.b[n] * v.x - self.a[n] * v.y;
        }
        (c, s)
    }

    /// `E_k P_k` as a 2 x 2len matrix: the fitted transform applied to the
    /// rest edge, `T_k e_k = E_k (c, s)ᵀ` with `E_k = [[e_x, e_y], [e_y, -e_x]]`
    /// (for the real form of the step-1 matrix).
    #[cfg(any(test, feature = "internals"))]
    pub fn edge_map(&self) -> [[f64; 8]; 2] {
        let e = self.rest_edge;
        let p = self.p();
        let mut out = [[0.0; 8]; 2];
        for col in 0..2 * self.len {
            out[0][col] = e.x * p[0][col] + e.y * p[1][col];
            out[1][col] = e.y * p[0][col] - e.x * p[1][col];
        }
        out
    }
}

/// `P_k` of a neighbourhood (relative to its first vertex) from the general
/// least-squares formula, `(Gᵀ G)⁻¹ Gᵀ` with `Gᵀ G` in the closed form of the
/// module docs, invertible because a valid triangle has three distinct,
/// non-collinear corners.
/// Also returns the first row's `α, β, γ` (see the module docs).
fn general_fit(local: &[DVec2]) -> ([[f64; 8]; 2], [f64; 3]) {
    let (mut sum_sq, mut sum_x, mut sum_y) = (0.0, 0.0, 0.0);
    for q in local {
        sum_sq += q.length_squared();
        sum_x += q.x;
        sum_y += q.y;
    }
    let m = local.len() as f64;
    #[rustfmt::skip]
    let gtg = Matrix4::new(
        sum_sq, 0.0,    sum_x, sum_y,
        0.0,    sum_sq, sum_y, -sum_x,
        sum_x,  sum_y,  m,     0.0,
        sum_y,  -sum_x, 0.0,   m,
    );
    // A valid mesh never gives a singular matrix; the identity fallback
    // only keeps this function total.
    let inverse = gtg.try_inverse().unwrap_or_else(Matrix4::identity);
    let mut p = [[0.0; 8]; 2];
    for (n, q) in local.iter().enumerate() {
        // Columns of Gᵀ for this neighbour's x and y rows.
        let px = inverse * Vector4::new(q.x, q.y, 1.0, 0.0);
        let py = inverse * Vector4::new(q.y, -q.x, 0.0, 1.0);
        p[0][2 * n] = px[0];
        p[1][2 * n] = px[1];
        p[0][2 * n + 1] = py[0];
        p[1][2 * n + 1] = py[1];
    }
    (p, [inverse[(0, 0)], inverse[(0, 2)], inverse[(0, 3)]])
}

/// The per-frame form of an edge's fit: 32 bytes instead of the 88 of
/// `EdgeFit`'s per-neighbour coefficients and rest edge,
/// since a frame streams one per edge. With the neighbourhood's rest
/// coordinates `(x_n, y_n)` relative to its first vertex (gathered from the
/// rest positions, which stay in cache) and its deformed ones `(x'_n, y'_n)`,
/// the module docs' sums regroup as
///
/// ```text
/// c = α Σ (x_n x'_n + y_n y'_n) + β Σ x'_n + γ Σ y'_n
/// s = α Σ (y_n x'_n - x_n y'_n) + γ Σ x'_n - β Σ y'_n
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FrameFit {
    alpha: f64,
    beta: f64,
    gamma: f64,
    /// 1 when the fourth neighbour exists, 0 on the boundary (it then
    /// must not count: its slot holds some other vertex).
    fourth: f64,
}

impl FrameFit {
    pub fn new(fit: &EdgeFit) -> Self {
        let [alpha, beta, gamma] = fit.alpha_beta_gamma;
        Self { alpha, beta, gamma, fourth: if fit.len == 4 { 1.0 } else { 0.0 } }
    }

    /// `(c, s)` as [`EdgeFit::similarity`], and the rest edge, from the
    /// rest and deformed positions of the four slots (`rest(0)` is the
    /// edge's start, `rest(1)` its end; slot 3 only has to be finite on the boundary).
    #[inline]
    pub fn similarity(&self, rest: impl Fn(usize) -> DVec2, deformed: impl Fn(usize) -> DVec2) -> (f64, f64, DVec2) {
        // Slot 0 is the origin of the rest coordinates: it only counts in the sums.
        let origin = rest(0);
        let (mut dot, mut cross, mut sum) = (0.0, 0.0, deformed(0));
        let edge = rest(1) - origin;
        for n in 1..4 {
            let r = if n == 1 { edge } else { rest(n) - origin };
            let d = if n == 3 { deformed(n) * self.fourth } else { deformed(n) };
            dot += r.x * d.x + r.y * d.y;
            cross += r.y * d.x - r.x * d.y;
            sum += d;
        }
        let c = self.alpha * dot + self.beta * sum.x + self.gamma * sum.y;
        let s = self.alpha * cross + self.gamma * sum.x - self.beta * sum.y;
        (c, s, edge)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge_fit(rest: &[DVec2]) -> EdgeFit {
        EdgeFit::new(&Edge { neighbours: [0, 1, 2, 3] }, rest)
    }

    #[test]
    fn fit_recovers_a_similarity_exactly_wherever_the_mesh_is() {
        let rest = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.1), DVec2::new(0.4, 0.8), DVec2::new(0.6, -0.7)];
        let fit = edge_fit(&rest);
        let (c, s) = (0.8, -0.35);
        for offset in [DVec2::ZERO, DVec2::new(1e6, -1e6)] {
            let deformed: Vec<DVec2> = rest
                .iter()
                .map(|v| DVec2::new(c * v.x + s * v.y, -s * v.x + c * v.y) + DVec2::new(3.0, -2.0) + offset)
                .collect();
            let (fc, fs) = fit.similarity(|n| deformed[n]);
            assert!((fc - c).abs() < 1e-9 && (fs - s).abs() < 1e-9, "{fc} {fs}");
            assert_eq!(fit.similarity4(|n| deformed[n]), (fc, fs));
        }
        // Same result when the rest neighbourhood is far from the origin.
        let far: Vec<DVec2> = rest.iter().map(|v| *v + DVec2::new(1e6, -1e6)).collect();
        let fit_far = edge_fit(&far);
        for row in 0..2 {
            for col in 0..8 {
                assert!((fit.p()[row][col] - fit_far.p()[row][col]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn two_numbers_per_neighbour_give_the_general_fit() {
        // Irregular neighbourhoods, interior and boundary, at several scales.
        let shapes: [&[DVec2]; 3] = [
            &[DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.1), DVec2::new(0.4, 0.8), DVec2::new(0.6, -0.7)],
            &[DVec2::new(0.0, 0.0), DVec2::new(3e-3, 1e-3), DVec2::new(-1e-3, 2e-3)],
            &[DVec2::new(0.0, 0.0), DVec2::new(-40.0, 7.0), DVec2::new(-13.0, 31.0), DVec2::new(-5.0, -22.0)],
        ];
        for local in shapes {
            let (general, _) = general_fit(local);
            let neighbours = [0, 1, 2, if local.len() == 4 { 3 } else { crate::topology::NO_VERTEX }];
            let compact = EdgeFit::new(&Edge { neighbours }, local).p();
            let scale = general.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for row in 0..2 {
                for col in 0..2 * local.len() {
                    let (g, c) = (general[row][col], compact[row][col]);
                    assert!((g - c).abs() <= 1e-12 * scale, "row {row} col {col}: {g} vs {c}");
                }
            }
        }
    }

    #[test]
    fn the_frame_form_gives_the_same_fit() {
        let shapes: [&[DVec2]; 3] = [
            &[DVec2::new(0.3, -0.2), DVec2::new(1.0, 0.1), DVec2::new(0.4, 0.8), DVec2::new(0.6, -0.7)],
            &[DVec2::new(5.0, 5.0), DVec2::new(5.003, 5.001), DVec2::new(4.999, 5.002)],
            &[DVec2::new(-2.0, 1.0), DVec2::new(-40.0, 7.0), DVec2::new(-13.0, 31.0), DVec2::new(-5.0, -22.0)],
        ];
        for rest in shapes {
            let neighbours = [0, 1, 2, if rest.len() == 4 { 3 } else { crate::topology::NO_VERTEX }];
            let fit = EdgeFit::new(&Edge { neighbours }, rest);
            let frame = FrameFit::new(&fit);
            // Some deformation that is not a similarity, far from the origin.
            let deformed: Vec<DVec2> =
                rest.iter().map(|v| DVec2::new(1.3 * v.x - 0.4 * v.y + 1e3, 0.2 * v.x + 0.9 * v.y - 7.0)).collect();
            // The boundary's fourth slot holds a stand-in, as in the deformer.
            let slot = |v: &[DVec2], n: usize| if n < v.len() { v[n] } else { v[0] + DVec2::new(9.0, -9.0) };
            let want = fit.similarity(|n| deformed[n]);
            let (c, s, edge) = frame.similarity(|n| slot(rest, n), |n| slot(&deformed, n));
            let scale = want.0.abs().max(want.1.abs());
            assert!((c - want.0).abs() <= 1e-9 * scale && (s - want.1).abs() <= 1e-9 * scale, "{c} {s} vs {want:?}");
            assert_eq!(edge, fit.rest_edge);
        }
    }

    #[test]
    fn edge_map_rotates_the_rest_edge() {
        let rest = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(0.5, 1.0)];
        let fit = EdgeFit::new(&Edge { neighbours: [0, 1, 2, crate::topology::NO_VERTEX] }, &rest);
        let angle: f64 = 0.3;
        let rotated: Vec<DVec2> = rest.iter().map(|v| DVec2::from_angle(angle).rotate(*v)).collect();
        let map = fit.edge_map();
        let flat: Vec<f64> = rotated.iter().flat_map(|v| [v.x, v.y]).collect();
        let te = DVec2::new((0..6).map(|c| map[0][c] * flat[c]).sum(), (0..6).map(|c| map[1][c] * flat[c]).sum());
        assert!(te.distance(rotated[1] - rotated[0]) < 1e-12);
        // A boundary edge ignores whatever its missing fourth slot reads.
        let with_fourth = |n: usize| rotated.get(n).copied().unwrap_or(DVec2::new(123.0, -4.0e5));
        assert_eq!(fit.similarity4(with_fourth), fit.similarity(|n| rotated[n]));
    }
}
