//! The rotation terms of advanced and bend pins.
//!
//! A pin that turns (rotation `θ`, scale `σ`) asks the mesh around it to be
//! its rest shape times `λ = σ e^{iθ}`. Around the pin is its *ring*: the
//! vertices of the triangles that touch the pin's vertex (or the corners of
//! its triangle, for a barycentric pin). With `z = x + i y`, the similarity
//! that best fits the deformed ring to the rest ring `p_n` (least squares,
//! with a free translation) is, with `d_n = p_n - mean(p)` and `D = Σ |d_n|²`,
//!
//! ```text
//! λ_fit = Σ_n conj(d_n) z_n / D
//! ```
//!
//! (the translation drops out because `Σ d_n = 0`). It is complex-linear in
//! the unknowns, like the edge fits of step 1, so step 1 gets one more
//! complex residual per turning pin,
//!
//! ```text
//! w · Σ_n conj(d_n) z_n / √D  -  w √D λ
//! ```
//!
//! whose square is `w²` times the squared distance, summed over the ring,
//! between the ring under its fitted similarity and the ring under `λ`: the
//! same units and weight as a position pin. Its coefficients depend on the
//! rest mesh only, its target `w √D λ` on the frame: turning a pin changes a
//! right-hand side. Step 2 has no rotations of its own (x and y are solved
//! apart, so a term coupling them would not fit its matrix): there the edges
//! inside the ring take `λ e_k` instead of their normalised step-1 fit, and
//! the pin's *spokes* (the edges from its vertex, or its triangle's corners,
//! to the ring) are held like a position pin holds its point, with the
//! terms `w² |(z_j - z_i) - λ e_k|²`: rank-one point terms of the step-2
//! matrix with weights `(-1, +1)` on the spoke's ends and target `λ e_k`. Rotating every position
//! target about a point by `φ` and adding `φ` to every pin's rotation
//! multiplies every target of both steps by `e^{iφ}`, so the result turns
//! rigidly.

use glam::DVec2;

use crate::Mesh;
use crate::handle::Weights;

/// One turning pin's step-1 residual.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RingTerm {
    /// `(unknown, a, b)` with `a - i b` the coefficient of `z_unknown`
    /// (`w conj(d_n) / √D`): the real form's column `u` is `a` at `2v` and
    /// `b` at `2v + 1`, and its pair `J u` is `-b` at `2v`, `a` at `2v + 1`.
    pub entries: Vec<(usize, f64, f64)>,
    /// `w √D`: the target is this times the pin's `λ`.
    pub target_scale: f64,
}

impl RingTerm {
    /// The real-form columns `(u, J u)`, as `(row, value)` lists over `2n` interleaved unknowns.
    pub fn columns(&self) -> [Vec<(usize, f64)>; 2] {
        let u = self.entries.iter().flat_map(|&(v, a, b)| [(2 * v, a), (2 * v + 1, b)]).collect();
        let ju = self.entries.iter().flat_map(|&(v, a, b)| [(2 * v, -b), (2 * v + 1, a)]).collect();
        [u, ju]
    }

    /// Adds `U g` for the target `λ` to an interleaved right-hand side:
    /// `g = target_scale (λ_x, λ_y)` on the columns `(u, J u)`.
    pub fn add_rhs(&self, lambda: DVec2, rhs: &mut [f64]) {
        let g = lambda * self.target_scale;
        for &(v, a, b) in &self.entries {
            rhs[2 * v] += a * g.x - b * g.y;
            rhs[2 * v + 1] += b * g.x + a * g.y;
        }
    }
}

/// A turning pin's ring: its unknowns, its step-1 term, and its spokes
/// (pairs of unknowns `[centre, other]`).
pub(crate) struct Ring {
    pub unknowns: Vec<u32>,
    pub term: RingTerm,
    pub spokes: Vec<[u32; 2]>,
}

/// The rings of the turning pins: for each `(weights)` of a pin on the
/// solver mesh, its ring with a step-1 term of weight `w`.
/// `solvable_index` maps vertices to unknowns; `rest` is centred.
pub(crate) fn ring_terms(mesh: &Mesh, rest: &[DVec2], solvable_index: &[u32], pins: &[Weights], w: f64) -> Vec<Ring> {
    // Which pins each vertex is a centre of (a vertex pin's vertex, a point pin's corners).
    let mut centre_of: Vec<Vec<usize>> = vec![Vec::new(); mesh.vertex_count()];
    for (p, weights) in pins.iter().enumerate() {
        for (v, _) in weights.iter() {
            centre_of[v as usize].push(p);
        }
    }
    let mut rings: Vec<Vec<u32>> = vec![Vec::new(); pins.len()];
    let mut spokes: Vec<Vec<[u32; 2]>> = vec![Vec::new(); pins.len()];
    for triangle in mesh.triangles() {
        for (c, &corner) in triangle.iter().enumerate() {
            for &p in &centre_of[corner as usize] {
                rings[p].extend_from_slice(triangle);
                for other in [triangle[(c + 1) % 3], triangle[(c + 2) % 3]] {
                    spokes[p].push([corner.min(other), corner.max(other)]);
                }
            }
        }
    }
    rings
        .into_iter()
        .zip(spokes)
        .map(|(mut ring, mut spokes)| {
            spokes.sort_unstable();
            spokes.dedup();
            let spokes = spokes.iter().map(|s| s.map(|v| solvable_index[v as usize])).collect();
            ring.sort_unstable();
            ring.dedup();
            let mean = ring.iter().map(|&v| rest[v as usize]).sum::<DVec2>() / ring.len().max(1) as f64;
            let spread: f64 = ring.iter().map(|&v| (rest[v as usize] - mean).length_squared()).sum();
            // A valid triangle has three distinct corners, so `spread > 0`.
            let root = spread.sqrt().max(f64::MIN_POSITIVE);
            let entries = ring
                .iter()
                .map(|&v| {
                    let d = (rest[v as usize] - mean) * (w / root);
                    (solvable_index[v as usize] as usize, d.x, d.y)
                })
                .collect();
            let unknowns = ring.iter().map(|&v| solvable_index[v as usize]).collect();
            Ring { unknowns, term: RingTerm { entries, target_scale: w * root }, spokes }
        })
        .collect()
}

/// Per unknown, the last ring (index into `rings`) that holds it, or `None`.
pub(crate) fn ring_owners(rings: &[Vec<u32>], unknowns: usize) -> Vec<Option<u32>> {
    let mut owner = vec![None; unknowns];
    for (r, ring) in rings.iter().enumerate() {
        for &v in ring {
            owner[v as usize] = Some(r as u32);
        }
    }
    owner
}

/// The edges (stored order) whose two ends belong to the same ring, with that ring.
pub(crate) fn ring_edges(local_edges: &[[u32; 4]], owner: &[Option<u32>]) -> Vec<(u32, u32)> {
    local_edges
        .iter()
        .enumerate()
        .filter_map(|(k, l)| match (owner[l[0] as usize], owner[l[1] as usize]) {
            (Some(a), Some(b)) if a == b => Some((k as u32, a)),
            _ => None,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ring_term_vanishes_on_its_similarity() {
        let mesh = crate::shapes::disk(1.0, 3).expect("disk");
        let rest: Vec<DVec2> = mesh.positions().to_vec();
        let index: Vec<u32> = (0..rest.len() as u32).collect();
        let pin = Weights { vertices: [5, 0, 0], bary: [1.0, 0.0, 0.0], len: 1 };
        let rings = ring_terms(&mesh, &rest, &index, &[pin], 7.0);
        let (ring, term) = (&rings[0].unknowns, &rings[0].term);
        assert_eq!(rings[0].spokes.len(), ring.len() - 1, "one spoke per neighbour");
        assert!(ring.len() >= 4 && ring.contains(&5), "{ring:?}");
        // z = λ p + t: the residual Σ q z - target_scale λ is zero.
        let lambda = DVec2::new(0.6, 1.1);
        let t = DVec2::new(-3.0, 2.0);
        let mul = |a: DVec2, b: DVec2| DVec2::new(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
        let mut residual = -lambda * term.target_scale;
        for &(v, a, b) in &term.entries {
            let z = mul(lambda, rest[v]) + t;
            residual += mul(DVec2::new(a, -b), z);
        }
        assert!(residual.length() < 1e-12 * term.target_scale, "{residual}");
        // The right-hand side is U g with the explicit columns.
        let mut rhs = vec![0.0; 2 * rest.len()];
        term.add_rhs(lambda, &mut rhs);
        let [u, ju] = term.columns();
        let g = lambda * term.target_scale;
        let mut want = vec![0.0; 2 * rest.len()];
        for &(row, value) in &u {
            want[row] += value * g.x;
        }
        for &(row, value) in &ju {
            want[row] += value * g.y;
        }
        for (got, want) in rhs.iter().zip(&want) {
            assert!((got - want).abs() < 1e-12);
        }
    }
}
