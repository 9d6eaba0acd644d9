//! Geometric nested dissection: a fill-reducing ordering from vertex
//! coordinates.
//!
//! A mesh matrix's graph is (close to) the mesh itself, and a straight cut
//! through a planar mesh of `n` vertices crosses `O(√n)` edges. Nested
//! dissection (George, 1973) orders the vertices of such a cut, the
//! *separator*, last: eliminating either side never fills across it, so the
//! two halves are independent sub-problems, ordered the same way
//! recursively. That gives `O(n log n)` entries in `L` on planar meshes.
//!
//! Here a sub-problem is split at the median of the vertices' projections on
//! one of [`DIRECTIONS`] (every 30°); the direction whose cut needs the
//! smallest separator wins. The separator is a minimum vertex cover of the
//! edges across the cut (every cut edge has an end in it; König's theorem
//! gives the smallest such set from a maximum bipartite matching). Only
//! vertices within one edge length of the cut (in projection) can have such
//! an edge, so only those are examined.
//!
//! Sub-problems of at most [`LEAF`] vertices are ordered by approximate
//! minimum degree *with a halo* ([`amd_with_halo`]): the separators around
//! the part count in the degrees, though they are ordered later. Ordered on
//! its own, a part would start with its boundary vertices (few neighbours
//! inside) and every one of them would join the separators it touches into
//! a clique early; with the halo the part is eliminated from the inside out,
//! and so small leaves pay off. The fill of these choices, and of the ones
//! tried and not kept, is in `docs/performance.md`.

mod cover;

use nalgebra_sparse::CscMatrix;

use self::cover::min_vertex_cover;
use crate::ordering::amd::amd_with_halo;
use crate::ordering::graph::{block_adjacency, expand_blocks};

/// Sub-problems this small are ordered by minimum degree (with a halo):
/// larger leaves give more fill.
const LEAF: usize = 16;

/// Nested-dissection ordering of the symmetric matrix whose lower triangle is
/// stored in `a`, from the coordinates of its graph's vertices.
///
/// With `block = 1`, `coords[i]` is the position of unknown `i`. With
/// `block = b > 1` the unknowns come in groups of `b` that belong to one
/// vertex (unknowns `b v .. b v + b`, as the interleaved `x, y` unknowns of
/// the step-1 ARAP matrix with `b = 2`), `coords[v]` is the position of
/// vertex `v`, the graph of the vertices is ordered, and every vertex is
/// expanded to its unknowns. Returns `perm[new] = old` for
/// [`SymbolicCholesky::with_permutation`](crate::SymbolicCholesky::with_permutation).
///
/// Any coordinates give a valid ordering; only the fill depends on them.
/// Non-finite coordinates are treated as 0.
///
/// # Panics
///
/// If `a` is not square, or `coords.len()` is not `ceil(n / max(block, 1))`.
#[must_use]
pub fn nested_dissection<T>(a: &CscMatrix<T>, coords: &[[f64; 2]], block: usize) -> Vec<usize> {
    let n = a.ncols();
    assert_eq!(a.nrows(), n, "nested_dissection needs a square matrix");
    let block = block.max(1);
    let nb = n.div_ceil(block);
    assert_eq!(coords.len(), nb, "nested_dissection needs one coordinate pair per {block} unknown(s)");
    let adj = block_adjacency(a.pattern(), block);
    let coords: Vec<[f64; 2]> = coords.iter().map(|c| c.map(|x| if x.is_finite() { x } else { 0.0 })).collect();
    let mut nd = Dissection::new(&adj, &coords);
    nd.dissect((0..nb).collect());
    debug_assert_eq!(nd.order.len(), nb);
    expand_blocks(&nd.order, block, n)
}

/// Cut directions tried, in degrees: every 30°, the count with the least
/// fill on both ARAP matrices.
const DIRECTIONS: [f64; 6] = [0.0, 30.0, 60.0, 90.0, 120.0, 150.0];

/// A unit direction.
type Dir = [f64; 2];

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// `side` value of a vertex outside the current sub-problem.
const OUT: u8 = 0;
/// `side` value of a vertex of the sub-problem being cut.
const INSIDE: u8 = 1;

/// `local` value of a vertex outside the current leaf and its halo.
const NO_LOCAL: usize = usize::MAX;

struct Dissection<'a> {
    leaf_size: usize,
    adj: &'a [Vec<usize>],
    coords: &'a [[f64; 2]],
    /// `INSIDE` for the vertices of the sub-problem being cut, else `OUT`.
    side: Vec<u8>,
    /// Vertices in elimination order.
    order: Vec<usize>,
    /// Local number of a vertex in the current leaf; `NO_LOCAL` between uses.
    local: Vec<usize>,
    /// Length of the longest edge at each vertex (a hair more, for the
    /// rounding of projections).
    edge_reach: Vec<f64>,
}

impl<'a> Dissection<'a> {
    fn new(adj: &'a [Vec<usize>], coords: &'a [[f64; 2]]) -> Self {
        let nb = adj.len();
        Dissection {
            leaf_size: LEAF,
            adj,
            coords,
            side: vec![OUT; nb],
            order: Vec::with_capacity(nb),
            local: vec![NO_LOCAL; nb],
            edge_reach: adj
                .iter()
                .enumerate()
                .map(|(v, list)| {
                    let longest = list.iter().map(|&u| distance(coords[u], coords[v])).fold(0.0, f64::max);
                    longest * (1.0 + 1e-9)
                })
                .collect(),
        }
    }

    /// Append an elimination order of `vertices` (which are consumed).
    fn dissect(&mut self, vertices: Vec<usize>) {
        if vertices.len() <= self.leaf_size {
            self.leaf(&vertices);
            return;
        }
        let m = vertices.len();
        let mid = m / 2;
        let reach = self.mark_inside(&vertices);
        let directions = DIRECTIONS.map(|degrees: f64| {
            let (sin, cos) = degrees.to_radians().sin_cos();
            [cos, sin]
        });
        // (separator, cut) of the best cut so far.
        let mut best: Option<(Vec<usize>, (Dir, f64, usize))> = None;
        let mut near = Vec::new();
        let mut keys: Vec<(f64, usize)> = Vec::with_capacity(m);
        for dir in directions {
            let (separator, cut) = self.median_cut(&vertices, dir, mid, reach, &mut keys, &mut near);
            if best.as_ref().is_none_or(|b| separator.len() < b.0.len()) {
                best = Some((separator, cut));
            }
        }
        let Some((separator, cut)) = best else { return };
        let dir = cut.0;
        if separator.len() * 2 >= m {
            // Not a useful cut (a dense or oddly shaped graph).
            for &v in &vertices {
                self.side[v] = OUT;
            }
            self.leaf(&vertices);
            return;
        }
        // Mark the separator so that it is in neither half.
        for &v in &separator {
            self.side[v] = OUT;
        }
        let (mut left, mut right) = (Vec::with_capacity(mid), Vec::with_capacity(m - mid));
        for &v in &vertices {
            if self.side[v] == OUT {
                continue;
            }
            self.side[v] = OUT;
            if self.before(v, cut) { left.push(v) } else { right.push(v) }
        }
        drop(vertices);
        self.dissect(left);
        self.dissect(right);
        // The separator last, along the cut.
        let mut separator = separator;
        let along = [-dir[1], dir[0]];
        separator.sort_unstable_by(|&u, &v| self.along(u, along).total_cmp(&self.along(v, along)).then(u.cmp(&v)));
        self.order.extend_from_slice(&separator);
    }

    /// Marks `vertices` `INSIDE` and returns how far from a cut (in
    /// projection) a vertex with a neighbour across it can be: the longest
    /// edge at a vertex of the part.
    fn mark_inside(&mut self, vertices: &[usize]) -> f64 {
        let mut reach: f64 = 0.0;
        for &v in vertices {
            self.side[v] = INSIDE;
            reach = reach.max(self.edge_reach[v]);
        }
        reach
    }

    /// The cut of the part `vertices` (marked `INSIDE`) after its `mid`
    /// smallest projections on `dir`: its separator and the cut as
    /// `(dir, pivot's projection, pivot)` (the vertices sorting before the
    /// pivot are the left half, see [`Self::before`]). `keys` and `near` are
    /// buffers.
    fn median_cut(
        &self,
        vertices: &[usize],
        dir: [f64; 2],
        mid: usize,
        reach: f64,
        keys: &mut Vec<(f64, usize)>,
        near: &mut Vec<usize>,
    ) -> (Vec<usize>, (Dir, f64, usize)) {
        keys.clear();
        keys.extend(vertices.iter().map(|&v| (self.along(v, dir), v)));
        keys.select_nth_unstable_by(mid, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (at, pivot) = keys[mid];
        near.clear();
        // (NaN from overflowing projections: examine the vertex.)
        near.extend(keys.iter().filter(|k| (k.0 - at).abs() <= reach || (k.0 - at).is_nan()).map(|k| k.1));
        let cut = (dir, at, pivot);
        (self.separator(near, cut), cut)
    }

    fn along(&self, v: usize, dir: [f64; 2]) -> f64 {
        self.coords[v][0] * dir[0] + self.coords[v][1] * dir[1]
    }

    /// Whether `v` sorts before `pivot` along `dir` (ties by index): the
    /// order of the median selection, so "before" is the left half. `at` is
    /// the pivot's projection.
    fn before(&self, v: usize, (dir, at, pivot): (Dir, f64, usize)) -> bool {
        self.along(v, dir).total_cmp(&at).then(v.cmp(&pivot)).is_lt()
    }

    /// A small vertex separator for the cut `cut` (see [`Self::before`]) of the
    /// part marked `INSIDE` in `side`: a minimum vertex cover of the cut
    /// edges (König's theorem on a maximum matching of the bipartite cut
    /// graph). `near` holds every vertex of the part that may have an edge
    /// across the cut.
    fn separator(&self, near: &[usize], cut: (Dir, f64, usize)) -> Vec<usize> {
        // Boundary vertices of each side, numbered locally; cut edges from
        // the left boundary to local right indices.
        let mut left = Vec::new();
        let mut right = Vec::new();
        for &v in near {
            let is_left = self.before(v, cut);
            if self.adj[v].iter().any(|&u| self.side[u] != OUT && self.before(u, cut) != is_left) {
                if is_left { left.push(v) } else { right.push(v) }
            }
        }
        right.sort_unstable();
        let edges: Vec<Vec<usize>> = left
            .iter()
            .map(|&v| {
                self.adj[v]
                    .iter()
                    .filter(|&&u| self.side[u] != OUT && !self.before(u, cut))
                    .filter_map(|u| right.binary_search(u).ok())
                    .collect()
            })
            .collect();
        let cover = min_vertex_cover(&edges, right.len());
        let mut separator: Vec<usize> = cover.0.iter().map(|&l| left[l]).collect();
        separator.extend(cover.1.iter().map(|&r| right[r]));
        separator
    }

    /// Minimum degree order of `vertices`, with their neighbours outside
    /// as a halo (see [`amd_with_halo`]): those are all in the separators
    /// around this part (it is cut off from everything else), ordered later.
    fn leaf(&mut self, vertices: &[usize]) {
        let interior = vertices.len();
        let mut nodes = vertices.to_vec();
        for (k, &v) in nodes.iter().enumerate() {
            self.local[v] = k;
        }
        for k in 0..interior {
            for &u in &self.adj[nodes[k]] {
                if self.local[u] == NO_LOCAL {
                    self.local[u] = nodes.len();
                    nodes.push(u);
                }
            }
        }
        // Interior lists in full; halo lists hold their interior neighbours
        // only (edges inside the halo change no interior degree).
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
        for k in 0..interior {
            for &u in &self.adj[nodes[k]] {
                let l = self.local[u];
                lists[k].push(l);
                if l >= interior {
                    lists[l].push(k);
                }
            }
        }
        for &v in &nodes {
            self.local[v] = NO_LOCAL;
        }
        self.order.extend(amd_with_halo(lists, interior).into_iter().map(|k| nodes[k]));
    }
}

#[cfg(test)]
mod tests;
