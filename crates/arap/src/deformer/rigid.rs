//! [`DeformMode::Rigid`](super::DeformMode::Rigid): local-global iterations
//! of an as-rigid-as-possible energy after the two steps.
//!
//! The energy is the spoke form of Sorkine & Alexa (2007) with the edge
//! weights `ω_k` of step 2 (1, or `1 + K s` with starch): one rotation `R_i`
//! per vertex (a unit complex number) and, for every edge `k = (i, j)` with
//! rest edge `e_k` and deformed edge `d_k = z_j - z_i`, half a spoke at each end,
//!
//! ```text
//! E(z, R) = Σ_k ½ ω_k (|d_k - R_i e_k|² + |d_k - R_j e_k|²)  +  Σ_h |w (Σ β z) - w C_h|²
//!           + Σ_spokes w² |d_s - λ_s e_s|²
//! ```
//!
//! (the last sum: the spokes of turning pins, see `rotation_terms.rs`).
//!
//! - *local step*: for fixed `z`, each `R_i` minimises its spokes on its
//!   own: the closest rotation to `Σ_{k∋i} ω_k conj(e_k) d_k`, i.e. that number
//!   normalised (2 x 2 Procrustes in complex form, `det = +1`). A vertex in
//!   a turning pin's ring keeps the pin's `σ e^{iθ}` instead.
//! - *global step*: for fixed `R`, since
//!   `½|d - a|² + ½|d - b|² = |d - (a + b)/2|² + const`, `E` is step 2's energy with the rest edge `e_k` replaced by
//!   `½ (R_i + R_j) e_k`: the same matrix, so the same factorisation (and
//!   low-rank correction) gives the minimiser with one substitution pair.
//!
//! Each step minimises `E` over its block, so `E` never increases
//! (block-coordinate descent). The global step is followed by a line search
//! on `z_prev + t (z_new - z_prev)`: the largest `t ≤ 1` (times 0.9 when
//! limited) at which no triangle that is upright (same orientation as at
//! rest) turns over; each triangle's signed area is a quadratic in `t`, so
//! the limit is an exact root. `E` is convex in `z`, so `E` at `t` is at most
//! `E` at `t = 0`: the energy still does not increase. Triangles already
//! turned over are free to come back, which the local step (a proper
//! rotation) pulls them towards.

use glam::DVec2;

use super::Deformer;
use super::handle_system::VertexRole;
use super::step2::{point_target, rotate, solve_step2, spoke_target};
use crate::PinTarget;

/// The iterations stop when an iteration lowers the energy by less than this fraction.
const STALL: f64 = 1e-9;

/// How far the rigid iterations of the last frame have gone (see
/// [`Deformer::solve_pins_partly_into`](super::Deformer::solve_pins_partly_into)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RigidProgress {
    /// Global steps done so far in this frame.
    pub iterations: usize,
    /// True when the result is the converged one: what
    /// [`Deformer::solve_pins_into`](super::Deformer::solve_pins_into) gives
    /// for these targets (the options' iteration count reached, or an
    /// iteration lowered the energy by a negligible fraction). Always true
    /// in the other modes.
    pub complete: bool,
}

/// Reused buffers of the iterations.
#[derive(Debug, Default)]
pub(crate) struct RigidWork {
    rotations: Vec<DVec2>,
    previous: Vec<f64>,
    /// Per unknown: in a solved component (the others' values are not used).
    solved: Vec<bool>,
    /// `E` after each local step of the last frame (for tests).
    pub(crate) energies: Vec<f64>,
    /// Where the last frame's iterations stand.
    pub(crate) progress: RigidProgress,
    /// Whether the state above belongs to the last frame, with the current
    /// pins, stiffness and mode, so that it may be continued.
    pub(crate) resumable: bool,
}

impl Deformer {
    /// Starts the iterations on the step-2 solution in `self.work.rhs2`: the
    /// first local step. [`Self::advance_rigid`] then does the global steps.
    pub(super) fn start_rigid(&mut self, targets: &[PinTarget]) {
        let n = self.solvable_vertices.len();
        let rigid = &mut self.work.rigid;
        rigid.energies.clear();
        rigid.rotations.resize(n, DVec2::X);
        rigid.solved.clear();
        let roles = &self.system.roles;
        rigid.solved.extend(self.solvable_vertices.iter().map(|&v| roles[v as usize] == VertexRole::Solved));
        rigid.progress = RigidProgress::default();
        rigid.resumable = true;
        self.local_step(targets);
    }

    /// At most `budget` more iterations (global step, line search, local
    /// step) of the frame begun by [`Self::start_rigid`]. Splitting a frame's
    /// iterations over several calls gives the same numbers as one call:
    /// the state between them is `rhs2`, the rotations and the energies.
    pub(super) fn advance_rigid(&mut self, targets: &[PinTarget], budget: usize) {
        let mut steps = 0;
        while !self.work.rigid.progress.complete && steps < budget {
            self.global_step(targets);
            self.work.rigid.progress.iterations += 1;
            steps += 1;
            self.local_step(targets);
        }
    }

    /// Local step: each vertex's closest rotation for the current `z`, then
    /// the energy at `(z, R)`, and whether the iterations are complete.
    fn local_step(&mut self, targets: &[PinTarget]) {
        let n = self.solvable_vertices.len();
        let origin = self.origin;
        let rigid = &mut self.work.rigid;
        let z = &self.work.rhs2;
        let local = &self.local_edges;
        let weights = &self.edge_weights;
        let rest = &self.rest_unknowns;
        let at = |v: usize| DVec2::new(z[v], z[n + v]);
        rigid.rotations.fill(DVec2::ZERO);
        for (l, &weight) in local.iter().zip(weights) {
            let (i, j) = (l[0] as usize, l[1] as usize);
            let (e, d) = (rest[j] - rest[i], at(j) - at(i));
            // ω conj(e) d
            let p = DVec2::new(e.x * d.x + e.y * d.y, e.x * d.y - e.y * d.x) * weight;
            rigid.rotations[i] += p;
            rigid.rotations[j] += p;
        }
        for (v, r) in rigid.rotations.iter_mut().enumerate() {
            *r = match self.system.ring_owner.get(v).copied().flatten() {
                Some(ring) => targets[self.system.rings[ring as usize].source].similarity(),
                None => r.try_normalize().unwrap_or(DVec2::X),
            };
        }
        // The energy at (z, R).
        let mut energy = 0.0;
        for (l, &weight) in local.iter().zip(weights) {
            let (i, j) = (l[0] as usize, l[1] as usize);
            if !rigid.solved[i] {
                continue;
            }
            let (e, d) = (rest[j] - rest[i], at(j) - at(i));
            energy += 0.5
                * weight
                * ((d - rotate(rigid.rotations[i], e)).length_squared()
                    + (d - rotate(rigid.rotations[j], e)).length_squared());
        }
        for point in &self.system.solved {
            let target = point_target(&self.system.rest_points, point, targets, origin);
            let held: DVec2 = point.term.entries().map(|(a, u)| at(a) * u).sum();
            energy += (held - target * point.term.coefficient).length_squared();
        }
        for spoke in &self.system.spokes {
            let target = spoke_target(&self.system.rings, spoke, targets);
            let held: DVec2 = spoke.term.entries().map(|(a, u)| at(a) * u).sum();
            energy += (held - target * spoke.term.coefficient).length_squared();
        }
        let stalled = rigid.energies.last().is_some_and(|&last| last - energy <= STALL * last);
        rigid.energies.push(energy);
        rigid.progress.complete = stalled || rigid.progress.iterations >= self.options.rigid_iterations;
    }

    /// Global step for the current rotations, then the line search that
    /// keeps every upright triangle upright.
    fn global_step(&mut self, targets: &[PinTarget]) {
        let n = self.solvable_vertices.len();
        let work = &mut self.work;
        let rigid = &mut work.rigid;
        let local = &self.local_edges;
        let weights = &self.edge_weights;
        let rest = &self.rest_unknowns;
        rigid.previous.clear();
        rigid.previous.extend_from_slice(&work.rhs2);
        work.rhs2.fill(0.0);
        let (rhs_x, rhs_y) = work.rhs2.split_at_mut(n);
        for (l, &weight) in local.iter().zip(weights) {
            let (i, j) = (l[0] as usize, l[1] as usize);
            let t = rotate((rigid.rotations[i] + rigid.rotations[j]) * 0.5, rest[j] - rest[i]) * weight;
            rhs_x[j] += t.x;
            rhs_y[j] += t.y;
            rhs_x[i] -= t.x;
            rhs_y[i] -= t.y;
        }
        solve_step2(
            &mut self.system,
            &self.base2,
            targets,
            self.origin,
            &mut work.g,
            &mut work.rhs2,
            &mut work.factor,
            self.threads,
        );

        // Line search: keep every upright triangle upright.
        let at = |z: &[f64], v: usize| DVec2::new(z[v], z[n + v]);
        let (old, new) = (&rigid.previous, &work.rhs2);
        let mut limit = 1.0f64;
        for triangle in self.solver_mesh.triangles() {
            let [a, b, c] = triangle.map(|v| self.solvable_index[v as usize] as usize);
            if !rigid.solved[a] {
                continue;
            }
            let orientation = cross(rest[b] - rest[a], rest[c] - rest[a]).signum();
            let (e1, e2) = (at(old, b) - at(old, a), at(old, c) - at(old, a));
            let (f1, f2) = (at(new, b) - at(new, a) - e1, at(new, c) - at(new, a) - e2);
            let area0 = orientation * cross(e1, e2);
            if area0 > 0.0 {
                let linear = orientation * (cross(e1, f2) + cross(f1, e2));
                let quadratic = orientation * cross(f1, f2);
                if let Some(root) = first_root(area0, linear, quadratic) {
                    limit = limit.min(0.9 * root);
                }
            }
        }
        if limit < 1.0 {
            for (z, &p) in work.rhs2.iter_mut().zip(old.iter()) {
                *z = p + limit * (*z - p);
            }
        }
    }
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The smallest root in `(0, 1]` of `c + b t + a t²` (with `c > 0`), if any.
fn first_root(c: f64, b: f64, a: f64) -> Option<f64> {
    let scale = c.abs().max(b.abs()).max(a.abs());
    let roots: [Option<f64>; 2] = if a.abs() <= 1e-14 * scale {
        [(b < 0.0).then(|| -c / b), None]
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            [None, None]
        } else {
            // The stable pair: q = -(b + sign(b) √disc) / 2, roots q / a and c / q.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            [(q != 0.0).then(|| q / a), (q != 0.0).then(|| c / q)]
        }
    };
    roots.into_iter().flatten().filter(|t| *t > 0.0 && *t <= 1.0).min_by(f64::total_cmp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_roots_match_the_closed_form() {
        // (t - 0.5)(t - 2) = t² - 2.5 t + 1
        assert!((first_root(1.0, -2.5, 1.0).unwrap() - 0.5).abs() < 1e-12);
        // 1 - 4 t: root 0.25
        assert!((first_root(1.0, -4.0, 0.0).unwrap() - 0.25).abs() < 1e-12);
        // Never zero on (0, 1]
        assert_eq!(first_root(1.0, 1.0, 1.0), None);
        assert_eq!(first_root(1.0, -0.5, 0.0), None);
        // -t² ... 1 - t²: root at 1
        assert!((first_root(1.0, 0.0, -1.0).unwrap() - 1.0).abs() < 1e-12);
    }
}
