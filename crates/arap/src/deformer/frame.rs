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
use crate::fit::FrameFit;

/// Reusable per-frame buffers, so that a frame allocates nothing.
#[derive(Debug, Default)]
pub(super) struct Workspace {
    g: Vec<f64>,
    step1: Vec<f64>,
    rhs2: Vec<f64>,
    pub(super) factor: FactorScratch,
}

impl Deformer {
    /// Overwrites the solved vertices of `out` (solver-mesh numbering) with
    /// the step-1 result, or with the step-2 result when `adjust_scale`.
    pub(super) fn solve_two_steps(&mut self, targets: &[DVec2], out: &mut [DVec2], adjust_scale: bool) {
        let origin = self.origin;
        let system = &mut self.system;
        let work = &mut self.work;
        let n = self.solvable_vertices.len();
        let w = self.options.handle_weight;

        // Step 1 (each branch sets every entry: no zeroing here).
        work.step1.resize(2 * n, 0.0);
        match &mut system.method {
            Method::Nothing => {}
            Method::LowRank { step1, .. } => {
                work.g.clear();
                work.g.resize(step1.columns(), 0.0);
                for (j, (h, _)) in system.solved.iter().enumerate() {
                    let target = targets[*h] - origin;
                    work.g[2 * j] = w * target.x;
                    work.g[2 * j + 1] = w * target.y;
                }
                step1.solve_columns(&work.g, &mut work.step1, self.threads);
            }
            Method::Direct { step1, .. } => {
                work.step1.fill(0.0);
                for (h, term) in &system.solved {
                    let target = targets[*h] - origin;
                    for (a, u) in term.entries() {
                        work.step1[2 * a] += w * u * target.x;
                        work.step1[2 * a + 1] += w * u * target.y;
                    }
                }
                step1.solve_in_place(&mut work.step1, &mut work.factor);
            }
        }
        let step1_result = &work.step1;

        if !adjust_scale {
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
        match &self.edge_parts {
            None => add_rotated_edges(fits, local, rest, step1_result, rhs_x, rhs_y, 0),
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
                    add_rotated_edges(&fits[edges.clone()], &local[edges], rest, step1_result, x, y, first);
                });
                let crossing = parts.crossing(fits.len());
                add_rotated_edges(&fits[crossing.clone()], &local[crossing], rest, step1_result, rhs_x, rhs_y, 0);
            }
        }
        match &mut system.method {
            Method::Nothing => {}
            Method::LowRank { step2, .. } => {
                // The handle terms enter as U g, g = w C (x and y columns),
                // kept out of the substitution (see `LowRank::solve_two`).
                let m = step2.columns();
                work.g.clear();
                work.g.resize(2 * m, 0.0);
                for (j, (h, _)) in system.solved.iter().enumerate() {
                    let target = targets[*h] - origin;
                    work.g[j] = w * target.x;
                    work.g[m + j] = w * target.y;
                }
                self.base2.solve_in_place(&mut work.rhs2, 2, &mut work.factor);
                step2.solve_two(&mut work.rhs2, &work.g, self.threads);
            }
            Method::Direct { step2, .. } => {
                for (h, term) in &system.solved {
                    let target = targets[*h] - origin;
                    for (a, u) in term.entries() {
                        rhs_x[a] += w * u * target.x;
                        rhs_y[a] += w * u * target.y;
                    }
                }
                step2.solve_in_place(&mut work.rhs2, 2, &mut work.factor);
            }
        }
        for (a, &v) in self.solvable_vertices.iter().enumerate() {
            if system.roles[v as usize] == VertexRole::Solved {
                out[v as usize] = DVec2::new(work.rhs2[a], work.rhs2[n + a]) + origin;
            }
        }
    }
}

/// Step 2's edge terms: rotates each rest edge by its normalised step-1
/// fit and adds it to the right-hand side at its end `j`, subtracting it at
/// its start `i`. `rest` holds the rest positions by unknown; `rhs_x` and
/// `rhs_y` hold the rows from `first` on (every edge's ends must lie among them).
fn add_rotated_edges(
    fits: &[FrameFit],
    local: &[[u32; 4]],
    rest: &[DVec2],
    step1: &[f64],
    rhs_x: &mut [f64],
    rhs_y: &mut [f64],
    first: usize,
) {
    for (fit, local) in fits.iter().zip(local) {
        let (c, s, e) = fit.similarity(
            |k| rest[local[k] as usize],
            |k| {
                let a = local[k] as usize;
                DVec2::new(step1[2 * a], step1[2 * a + 1])
            },
        );
        // Normalise to a pure rotation: divide by sqrt(c² + s²), the scale.
        let norm = (c * c + s * s).sqrt();
        // A collapsed neighbourhood has no rotation; keep the rest edge.
        let (c, s) = if norm > 0.0 {
            let inverse = 1.0 / norm;
            (c * inverse, s * inverse)
        } else {
            (1.0, 0.0)
        };
        let rotated = DVec2::new(c * e.x + s * e.y, -s * e.x + c * e.y);
        let (i, j) = (local[0] as usize - first, local[1] as usize - first);
        rhs_x[j] += rotated.x;
        rhs_y[j] += rotated.y;
        rhs_x[i] -= rotated.x;
        rhs_y[i] -= rotated.y;
    }
}
