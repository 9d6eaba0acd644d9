//! Step 2's solve with the pin-set terms (position pins and the spokes of
//! turning pins), shared by a frame (`frame.rs`) and the rigid iterations
//! (`rigid.rs`), whose global step is step 2's problem with other edge targets.

use glam::DVec2;

use super::factor::{FactorScratch, Step2Factor};
use super::handle_system::{HandleSystem, Method, SolvedPoint, SolvedRing, SolvedSpoke};
use crate::PinTarget;

/// The target (centred) of a solved position term.
pub(super) fn point_target(rest_points: &[DVec2], point: &SolvedPoint, targets: &[PinTarget], origin: DVec2) -> DVec2 {
    if point.at_rest { rest_points[point.source] } else { targets[point.source].position - origin }
}

/// Step 2's solve: `rhs2` holds the edge terms (x column, then y); adds
/// the handle terms and overwrites it with the solution.
#[allow(clippy::too_many_arguments)] // the frame's buffers, borrowed apart
pub(super) fn solve_step2(
    system: &mut HandleSystem,
    base2: &Step2Factor,
    targets: &[PinTarget],
    origin: DVec2,
    g: &mut Vec<f64>,
    rhs2: &mut [f64],
    factor: &mut FactorScratch,
    threads: usize,
) {
    let n = rhs2.len() / 2;
    match &mut system.method {
        Method::Nothing => {}
        Method::LowRank { step2, .. } => {
            // The handle terms enter as U g, g = w C (x and y columns),
            // kept out of the substitution (see `LowRank::solve_two`).
            let m = step2.columns();
            g.clear();
            g.resize(2 * m, 0.0);
            for (j, point) in system.solved.iter().enumerate() {
                let target = point_target(&system.rest_points, point, targets, origin) * point.term.coefficient;
                g[j] = target.x;
                g[m + j] = target.y;
            }
            let first = system.solved.len();
            for (s, spoke) in system.spokes.iter().enumerate() {
                let target = spoke_target(&system.rings, spoke, targets) * spoke.term.coefficient;
                g[first + s] = target.x;
                g[m + first + s] = target.y;
            }
            base2.solve_in_place(rhs2, 2, factor);
            step2.solve_two(rhs2, g, threads);
        }
        Method::Direct { step2, .. } => {
            for point in &system.solved {
                let target = point_target(&system.rest_points, point, targets, origin) * point.term.coefficient;
                for (a, u) in point.term.entries() {
                    rhs2[a] += u * target.x;
                    rhs2[n + a] += u * target.y;
                }
            }
            for spoke in &system.spokes {
                let target = spoke_target(&system.rings, spoke, targets) * spoke.term.coefficient;
                for (a, u) in spoke.term.entries() {
                    rhs2[a] += u * target.x;
                    rhs2[n + a] += u * target.y;
                }
            }
            step2.solve_in_place(rhs2, 2, factor);
        }
    }
}

/// The target of a spoke: its rest edge turned and scaled by its pin.
#[inline]
pub(super) fn spoke_target(rings: &[SolvedRing], spoke: &SolvedSpoke, targets: &[PinTarget]) -> DVec2 {
    rotate(targets[rings[spoke.ring as usize].source].similarity(), spoke.rest_edge)
}

/// The complex product `λ e` of a similarity `(λ_x, λ_y)` and an edge.
#[inline]
pub(super) fn rotate(lambda: DVec2, e: DVec2) -> DVec2 {
    DVec2::new(lambda.x * e.x - lambda.y * e.y, lambda.x * e.y + lambda.y * e.x)
}
