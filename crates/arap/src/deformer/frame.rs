//! One frame: the two steps for new handle targets.
//!
//! Step 1's right-hand side is `w² Σ β C = U g` with `g = w C`: for the
//! low-rank method it is the dense product `Y C⁻¹ S g` (no substitution at
//! all), for the direct method one substitution. Step 2's right-hand side
//! holds every rest edge rotated by its normalised step-1 fit (the pass over
//! the edges, shared out to threads on large meshes, see `edge_parts.rs`)
//! plus the handle terms; it costs one substitution with the x and y columns
//! together, plus the low-rank correction.

use glam::DVec2;

use super::Deformer;
use super::factor::FactorScratch;
use super::handle_system::{Method, VertexRole};
use super::options::DeformMode;
use super::rigid::RigidWork;
use super::step2::{point_target, rotate, solve_step2};
use crate::PinTarget;
use crate::fit::FrameFit;

/// Reusable per-frame buffers, so that a frame allocates nothing.
#[derive(Debug, Default)]
pub(super) struct Workspace {
    pub(super) g: Vec<f64>,
    pub(super) step1: Vec<f64>,
    /// Step 2's right-hand side and then its solution: x column, then y.
    pub(super) rhs2: Vec<f64>,
    /// The pin targets of the frame (from `solve_into`'s positions).
    pub(super) targets: Vec<PinTarget>,
    pub(super) rigid: RigidWork,
    pub(super) factor: FactorScratch,
}

impl Deformer {
    /// Overwrites the solved vertices of `out` (solver-mesh numbering) with
    /// the step-1 result ([`DeformMode::Distort`]), the step-2 result
    /// ([`DeformMode::Normal`]) or the rigid iterations' ([`DeformMode::Rigid`]).
    /// In rigid mode, at most `rigid_budget` iterations are done (the rest
    /// can follow with [`Deformer::refine_into`]).
    pub(super) fn solve_two_steps(
        &mut self,
        targets: &[PinTarget],
        out: &mut [DVec2],
        mode: DeformMode,
        rigid_budget: usize,
    ) {
        let origin = self.origin;
        let system = &mut self.system;
        let work = &mut self.work;
        let n = self.solvable_vertices.len();

        // Step 1 (each branch sets every entry: no zeroing here).
        work.step1.resize(2 * n, 0.0);
        match &mut system.method {
            Method::Nothing => {}
            Method::LowRank { step1, .. } => {
                work.g.clear();
                work.g.resize(step1.columns(), 0.0);
                for (j, point) in system.solved.iter().enumerate() {
                    let target = point_target(&system.rest_points, point, targets, origin) * point.term.coefficient;
                    work.g[2 * j] = target.x;
                    work.g[2 * j + 1] = target.y;
                }
                let first = 2 * system.solved.len();
                for (r, ring) in system.rings.iter().enumerate() {
                    let g = targets[ring.source].similarity() * ring.term.target_scale;
                    work.g[first + 2 * r] = g.x;
                    work.g[first + 2 * r + 1] = g.y;
                }
                step1.solve_columns(&work.g, &mut work.step1, self.threads);
            }
            Method::Direct { step1, .. } => {
                work.step1.fill(0.0);
                for point in &system.solved {
                    let target = point_target(&system.rest_points, point, targets, origin) * point.term.coefficient;
                    for (a, u) in point.term.entries() {
                        work.step1[2 * a] += u * target.x;
                        work.step1[2 * a + 1] += u * target.y;
                    }
                }
                for ring in &system.rings {
                    ring.term.add_rhs(targets[ring.source].similarity(), &mut work.step1);
                }
                step1.solve_in_place(&mut work.step1, &mut work.factor);
            }
        }
        let step1_result = &work.step1;

        if mode == DeformMode::Distort {
            for (a, &v) in self.solvable_vertices.iter().enumerate() {
                if system.roles[v as usize] == VertexRole::Solved {
                    out[v as usize] = DVec2::new(step1_result[2 * a], step1_result[2 * a + 1]) + origin;
                }
            }
            return;
        }

        // Step 2: rotate each rest edge by its normalised step-1 fit.
        work.rhs2.clear();
        work.rhs2.resize(2 * n, 0.0);
        let (rhs_x, rhs_y) = work.rhs2.split_at_mut(n);
        let (fits, local, rest) = (&self.frame_fits, &self.local_edges, &self.rest_unknowns);
        let weights = &self.edge_weights;
        match &self.edge_parts {
            None => add_rotated_edges(fits, local, weights, rest, step1_result, rhs_x, rhs_y, 0),
            Some(parts) => {
                // Each part's rows are its own: cut both halves at the bounds.
                let mut chunks = Vec::with_capacity(parts.parts());
                let (mut rest_x, mut rest_y) = (&mut *rhs_x, &mut *rhs_y);
                for p in 0..parts.parts() {
                    let len = parts.bounds[p + 1] - parts.bounds[p];
                    let (x, tail_x) = rest_x.split_at_mut(len);
                    let (y, tail_y) = rest_y.split_at_mut(len);
                    (rest_x, rest_y) = (tail_x, tail_y);
                    chunks.push((x, y));
                }
                crate::threads::run_parts(chunks, |p, (x, y)| {
                    let edges = parts.part(p);
                    let first = parts.bounds[p];
                    let (f, l, w) = (&fits[edges.clone()], &local[edges.clone()], &weights[edges]);
                    add_rotated_edges(f, l, w, rest, step1_result, x, y, first);
                });
                let crossing = parts.crossing(fits.len());
                let (f, l, w) = (&fits[crossing.clone()], &local[crossing.clone()], &weights[crossing]);
                add_rotated_edges(f, l, w, rest, step1_result, rhs_x, rhs_y, 0);
            }
        }
        // The edges inside a turning pin's ring take its similarity instead.
        for &(k, r) in &system.ring_edges {
            let (k, l) = (k as usize, &local[k as usize]);
            let (i, j) = (l[0] as usize, l[1] as usize);
            let e = rest[j] - rest[i];
            let fitted = rotate(normalised_fit(&fits[k], l, rest, step1_result), e);
            let wanted = rotate(targets[system.rings[r as usize].source].similarity(), e);
            let change = (wanted - fitted) * weights[k];
            rhs_x[j] += change.x;
            rhs_y[j] += change.y;
            rhs_x[i] -= change.x;
            rhs_y[i] -= change.y;
        }
        solve_step2(system, &self.base2, targets, origin, &mut work.g, &mut work.rhs2, &mut work.factor, self.threads);
        if mode == DeformMode::Rigid {
            self.start_rigid(targets);
            self.advance_rigid(targets, rigid_budget);
        }
        self.write_step2_result(out);
    }

    /// Overwrites the solved vertices of `out` with the solution in `rhs2`.
    pub(super) fn write_step2_result(&self, out: &mut [DVec2]) {
        let (system, work) = (&self.system, &self.work);
        let n = self.solvable_vertices.len();
        for (a, &v) in self.solvable_vertices.iter().enumerate() {
            if system.roles[v as usize] == VertexRole::Solved {
                out[v as usize] = DVec2::new(work.rhs2[a], work.rhs2[n + a]) + self.origin;
            }
        }
    }
}

/// An edge's step-1 fit normalised to a rotation, as the complex number
/// `(c - i s) / |c - i s|` (the identity for a collapsed neighbourhood).
#[inline]
fn normalised_fit(fit: &FrameFit, local: &[u32; 4], rest: &[DVec2], step1: &[f64]) -> DVec2 {
    let (c, s, _) = fit.similarity(
        |k| rest[local[k] as usize],
        |k| {
            let a = local[k] as usize;
            DVec2::new(step1[2 * a], step1[2 * a + 1])
        },
    );
    // Normalise to a pure rotation: divide by sqrt(c² + s²), the scale.
    let norm = (c * c + s * s).sqrt();
    // A collapsed neighbourhood has no rotation; keep the rest edge.
    if norm > 0.0 { DVec2::new(c, -s) / norm } else { DVec2::X }
}

/// Edges per block of [`add_rotated_edges`]: a block's fits are computed
/// first, then normalised together, then added (fits the stack: 4 KB).
const EDGE_BLOCK: usize = 128;

/// Step 2's edge terms: rotates each rest edge by its normalised step-1
/// fit, times its weight, and adds it to the right-hand side at its end
/// `j`, subtracting it at its start `i`. `rest` holds the rest positions by unknown; `rhs_x` and
/// `rhs_y` hold the rows from `first` on (every edge's ends must lie among them).
///
/// The same arithmetic as [`normalised_fit`] edge by edge, in three passes
/// per block of [`EDGE_BLOCK`] edges: the square roots and divisions of the
/// normalisation, a long latency chain per edge, then run over plain arrays
/// where they vectorise and overlap instead of waiting on each edge's
/// gathers (about half of this pass's time at 100k, `docs/performance.md`).
#[allow(clippy::too_many_arguments)] // a part's slices, borrowed apart
fn add_rotated_edges(
    fits: &[FrameFit],
    local: &[[u32; 4]],
    weights: &[f64],
    rest: &[DVec2],
    step1: &[f64],
    rhs_x: &mut [f64],
    rhs_y: &mut [f64],
    first: usize,
) {
    let [mut c, mut s, mut edge_x, mut edge_y] = [[0.0f64; EDGE_BLOCK]; 4];
    let blocks = fits.chunks(EDGE_BLOCK).zip(local.chunks(EDGE_BLOCK)).zip(weights.chunks(EDGE_BLOCK));
    for ((fits, local), weights) in blocks {
        let m = fits.len();
        for (k, (fit, l)) in fits.iter().zip(local).enumerate() {
            let (ck, sk, e) = fit.similarity(
                |n| rest[l[n] as usize],
                |n| {
                    let a = l[n] as usize;
                    DVec2::new(step1[2 * a], step1[2 * a + 1])
                },
            );
            (c[k], s[k], edge_x[k], edge_y[k]) = (ck, sk, e.x, e.y);
        }
        // `(c - i s) / |c - i s|` in place, as in `normalised_fit`.
        for (ck, sk) in c[..m].iter_mut().zip(&mut s[..m]) {
            let norm = (*ck * *ck + *sk * *sk).sqrt();
            (*ck, *sk) = if norm > 0.0 { (*ck / norm, -*sk / norm) } else { (1.0, 0.0) };
        }
        for (k, (l, &weight)) in local.iter().zip(weights).enumerate() {
            let rotated = rotate(DVec2::new(c[k], s[k]), DVec2::new(edge_x[k], edge_y[k])) * weight;
            let (i, j) = (l[0] as usize - first, l[1] as usize - first);
            rhs_x[j] += rotated.x;
            rhs_y[j] += rotated.y;
            rhs_x[i] -= rotated.x;
            rhs_y[i] -= rotated.y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DeformOptions, shapes};

    /// Step 2's edge terms edge by edge, with [`normalised_fit`]: the
    /// reference for the blocked pass.
    fn edge_by_edge(d: &Deformer, step1: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = d.rest_unknowns.len();
        let (mut x, mut y) = (vec![0.0; n], vec![0.0; n]);
        for ((fit, l), &weight) in d.frame_fits.iter().zip(&d.local_edges).zip(&d.edge_weights) {
            let e = d.rest_unknowns[l[1] as usize] - d.rest_unknowns[l[0] as usize];
            let rotated = rotate(normalised_fit(fit, l, &d.rest_unknowns, step1), e) * weight;
            let (i, j) = (l[0] as usize, l[1] as usize);
            x[j] += rotated.x;
            y[j] += rotated.y;
            x[i] -= rotated.x;
            y[i] -= rotated.y;
        }
        (x, y)
    }

    /// The blocked pass gives bit for bit what the edge-by-edge one does:
    /// over several blocks and a partial last one, with weights from a
    /// stiffness field, for scattered step-1 positions and for all of them
    /// at one point (every neighbourhood collapsed: the rest edges kept).
    #[test]
    fn blocked_edge_terms_match_edge_by_edge() {
        let mesh = shapes::disk(1.0, 12).expect("disk");
        let mut d = Deformer::new(mesh, DeformOptions::default()).expect("deformer");
        let stiffness: Vec<f64> = (0..d.mesh().vertex_count()).map(|v| (v % 3) as f64 / 2.0).collect();
        d.set_stiffness(&stiffness).expect("stiffness");
        let edges = d.local_edges.len();
        assert!(edges > 3 * EDGE_BLOCK && !edges.is_multiple_of(EDGE_BLOCK), "{edges} edges");
        let n = d.rest_unknowns.len();
        let mut seed = 0x2545_F491_4F6C_DD1D_u64;
        let scattered: Vec<f64> = (0..2 * n)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect();
        for step1 in [scattered, vec![0.0; 2 * n]] {
            let (x, y) = edge_by_edge(&d, &step1);
            let (mut bx, mut by) = (vec![0.0; n], vec![0.0; n]);
            add_rotated_edges(
                &d.frame_fits,
                &d.local_edges,
                &d.edge_weights,
                &d.rest_unknowns,
                &step1,
                &mut bx,
                &mut by,
                0,
            );
            assert!(x.iter().chain(&y).any(|&v| v != 0.0));
            assert_eq!(bx, x);
            assert_eq!(by, y);
        }
    }
}
