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
//! and so small leaves pay off. On the step-2 matrix of a disk of 100k
//! vertices the halo takes the fill from 4.38M to 4.24M entries (leaves of
//! 64), leaves of 16 to 4.22M and six directions instead of four to 4.17M,
//! where AMD gives 4.23M (see `fill_report` below).
//!
//! Tried on the same meshes and not kept: a minimum vertex cut (maximum
//! flow) in a band of two or three rows around the cut instead of the cover
//! (separators hardly smaller, fill the same or worse); split positions off
//! the median chosen by an estimate of the fill (1 % less step-2 fill for
//! twice the time); ordering a separator by minimum degree or row by row
//! instead of along the cut (no change: once both halves are eliminated it
//! is nearly a clique).

use nalgebra_sparse::CscMatrix;

use super::ordering::{amd_with_halo, block_adjacency, expand_blocks};

/// Sub-problems this small are ordered by minimum degree (with a halo).
/// On the step-2 matrix of a 100k disk (four directions), 32 gave 0.1 %
/// more fill, 64 0.4 %, 128 1.2 %.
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
/// [`SymbolicCholesky::with_permutation`](super::SymbolicCholesky::with_permutation).
///
/// Any coordinates give a valid ordering; only the fill depends on them.
/// Non-finite coordinates are treated as 0.
///
/// # Panics
///
/// If `a` is not square, or `coords.len()` is not `ceil(n / max(block, 1))`.
#[must_use]
pub fn nested_dissection(a: &CscMatrix<f64>, coords: &[[f64; 2]], block: usize) -> Vec<usize> {
    let n = a.ncols();
    assert_eq!(a.nrows(), n, "nested_dissection needs a square matrix");
    let block = block.max(1);
    let nb = n.div_ceil(block);
    assert_eq!(coords.len(), nb, "nested_dissection needs one coordinate pair per {block} unknown(s)");
    let adj = block_adjacency(a, block);
    let coords: Vec<[f64; 2]> = coords.iter().map(|c| c.map(|x| if x.is_finite() { x } else { 0.0 })).collect();
    let mut nd = Dissection::new(&adj, &coords);
    nd.dissect((0..nb).collect());
    debug_assert_eq!(nd.order.len(), nb);
    expand_blocks(&nd.order, block, n)
}

/// Cut directions tried, in degrees: every 30°. On disk meshes of 100k
/// vertices four directions (every 45°) give 1 % more step-2 fill and 5 %
/// more step-1 fill; eight give 0.2 % less step-2 fill but 2 % more step-1
/// fill, for a third more time.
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

/// A minimum vertex cover `(left, right)` of the bipartite graph with left
/// nodes `0..cut.len()`, right nodes `0..n_right` and edges `cut[l]`
/// (König: from a maximum matching, the left nodes not reachable by
/// alternating paths from unmatched left nodes, plus the right nodes that
/// are).
fn min_vertex_cover(cut: &[Vec<usize>], n_right: usize) -> (Vec<usize>, Vec<usize>) {
    let n_left = cut.len();
    let mut match_left = vec![usize::MAX; n_left];
    let mut match_right = vec![usize::MAX; n_right];
    let mut seen = vec![usize::MAX; n_right];
    // Kuhn's augmenting paths, iteratively (stack of (left node, next edge)).
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for root in 0..n_left {
        // Greedy first.
        if let Some(&r) = cut[root].iter().find(|&&r| match_right[r] == usize::MAX) {
            match_left[root] = r;
            match_right[r] = root;
            continue;
        }
        stack.clear();
        stack.push((root, 0));
        while let Some(&mut (l, ref mut e)) = stack.last_mut() {
            if *e >= cut[l].len() {
                stack.pop();
                continue;
            }
            let r = cut[l][*e];
            *e += 1;
            if seen[r] == root {
                continue;
            }
            seen[r] = root;
            let owner = match_right[r];
            if owner == usize::MAX {
                // Augment along the stack: each left node takes the right
                // node its last explored edge leads to.
                for &(l2, e2) in &stack {
                    let r2 = cut[l2][e2 - 1];
                    match_left[l2] = r2;
                    match_right[r2] = l2;
                }
                break;
            }
            stack.push((owner, 0));
        }
    }
    // Alternating reachability from the unmatched left nodes.
    let mut reach_left = vec![false; n_left];
    let mut reach_right = vec![false; n_right];
    let mut queue: Vec<usize> = (0..n_left).filter(|&l| match_left[l] == usize::MAX).collect();
    for &l in &queue {
        reach_left[l] = true;
    }
    while let Some(l) = queue.pop() {
        for &r in &cut[l] {
            if !reach_right[r] {
                reach_right[r] = true;
                let next = match_right[r];
                if next != usize::MAX && !reach_left[next] {
                    reach_left[next] = true;
                    queue.push(next);
                }
            }
        }
    }
    let left = (0..n_left).filter(|&l| !reach_left[l]).collect();
    let right = (0..n_right).filter(|&r| reach_right[r]).collect();
    (left, right)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{SplitMix, TestMesh, arap_like_matrices, grid_laplacian, mesh_2x2_blocks, symmetric};
    use crate::{CholeskyFactor, Ordering, SymbolicCholesky};

    fn is_permutation(perm: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        perm.len() == n && perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true))
    }

    fn grid_coords(nx: usize, ny: usize) -> Vec<[f64; 2]> {
        (0..nx * ny).map(|i| [(i % nx) as f64, (i / nx) as f64]).collect()
    }

    #[test]
    fn nested_dissection_is_a_permutation_and_close_to_amd_on_a_grid() {
        let k = 200;
        let a = grid_laplacian(k, k, 1e-2);
        let perm = nested_dissection(&a, &grid_coords(k, k), 1);
        assert!(is_permutation(&perm, k * k));
        let nd = SymbolicCholesky::with_permutation(&a, &perm).expect("valid").nnz_l();
        let amd = SymbolicCholesky::new(&a, Ordering::Amd).expect("square").nnz_l();
        eprintln!("{k}x{k} grid: nnz(L) AMD = {amd}, ND = {nd}");
        // On a regular grid AMD is hard to beat; ND stays close.
        assert!(nd < amd * 6 / 5, "ND {nd} vs AMD {amd}");
        // And the factor through it solves.
        let f = CholeskyFactor::new(SymbolicCholesky::with_permutation(&a, &perm).expect("valid"), &a).expect("SPD");
        let b = vec![1.0; k * k];
        let x = f.solve(&b, 1);
        let res = crate::test_util::relative_residual(&a, &x, &b);
        assert!(res < 1e-13, "{res:e}");
    }

    #[test]
    fn block_orderings_keep_the_blocks_together() {
        let (nx, ny) = (40, 30);
        let a = mesh_2x2_blocks(nx, ny, 1e-3);
        let n = a.ncols();
        for perm in [nested_dissection(&a, &grid_coords(nx, ny), 2), Ordering::BlockAmd { block: 2 }.compute(&a)] {
            assert!(is_permutation(&perm, n));
            for pair in perm.chunks(2) {
                assert_eq!(pair[0] % 2, 0);
                assert_eq!(pair[1], pair[0] + 1);
            }
        }
        let amd = SymbolicCholesky::new(&a, Ordering::Amd).expect("square").nnz_l();
        let bamd = SymbolicCholesky::new(&a, Ordering::BlockAmd { block: 2 }).expect("square").nnz_l();
        let nd = SymbolicCholesky::with_permutation(&a, &nested_dissection(&a, &grid_coords(nx, ny), 2))
            .expect("valid")
            .nnz_l();
        eprintln!("{nx}x{ny} mesh, 2x2 blocks: nnz(L) AMD = {amd}, block AMD = {bamd}, ND = {nd}");
        assert!(bamd <= amd * 11 / 10 && nd <= amd * 11 / 10);
    }

    #[test]
    fn nested_dissection_beats_amd_on_the_step_1_pattern_of_a_disk() {
        let mesh = TestMesh::disk(1.0, 30);
        let (a1, _) = arap_like_matrices(&mesh, 1e-3, 3);
        let perm = nested_dissection(&a1, &mesh.coords, 2);
        let s = SymbolicCholesky::with_permutation(&a1, &perm).expect("valid");
        let amd = SymbolicCholesky::new(&a1, Ordering::BlockAmd { block: 2 }).expect("square").nnz_l();
        assert!(s.nnz_l() < amd, "ND {} vs block AMD {amd}", s.nnz_l());
        let f = CholeskyFactor::new(s, &a1).expect("SPD");
        let b: Vec<f64> = (0..a1.ncols()).map(|i| (i % 7) as f64 - 3.0).collect();
        let x = f.solve(&b, 1);
        let res = crate::test_util::relative_residual(&a1, &x, &b);
        assert!(res < 1e-12, "{res:e}");
    }

    #[test]
    fn odd_sizes_degenerate_coordinates_and_small_graphs() {
        // Dimension not a multiple of the block, all coordinates equal, an
        // empty and a one-node graph: always a valid permutation.
        let mut rng = SplitMix(5);
        for n in [0usize, 1, 2, 7, 300, 1001] {
            let mut t: Vec<_> = (0..n).map(|i| (i, i, 4.0)).collect();
            for j in 0..n {
                for _ in 0..3 {
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let i = (rng.unit() * n as f64) as usize;
                    if i > j {
                        t.push((i, j, -0.5));
                    }
                }
            }
            let a = symmetric(n, &t, false);
            for block in [1, 2, 3] {
                let nb = n.div_ceil(block);
                let same = vec![[1.0, 1.0]; nb];
                let random: Vec<[f64; 2]> = (0..nb).map(|_| [rng.unit(), f64::NAN]).collect();
                for coords in [same, random] {
                    let perm = nested_dissection(&a, &coords, block);
                    assert!(is_permutation(&perm, n), "n = {n}, block = {block}");
                }
                assert!(is_permutation(&Ordering::BlockAmd { block }.compute(&a), n));
            }
        }
    }

    #[test]
    fn vertex_cover_covers_every_edge_and_is_minimum() {
        let mut rng = SplitMix(11);
        for _ in 0..200 {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let (nl, nr) = ((rng.unit() * 7.0) as usize, (rng.unit() * 7.0) as usize);
            let cut: Vec<Vec<usize>> = (0..nl).map(|_| (0..nr).filter(|_| rng.unit() < 0.35).collect()).collect();
            let (l, r) = min_vertex_cover(&cut, nr);
            for (a, edges) in cut.iter().enumerate() {
                for b in edges {
                    assert!(l.contains(&a) || r.contains(b), "{cut:?}: edge ({a}, {b}) uncovered by {l:?} {r:?}");
                }
            }
            // Brute force minimum over all subsets.
            let mut best = usize::MAX;
            for mask in 0u32..1 << (nl + nr) {
                let ok = cut
                    .iter()
                    .enumerate()
                    .all(|(a, e)| e.iter().all(|&b| mask & (1 << a) != 0 || mask & (1 << (nl + b)) != 0));
                if ok {
                    best = best.min(mask.count_ones() as usize);
                }
            }
            assert_eq!(l.len() + r.len(), best, "{cut:?}");
        }
    }

    /// Several components, two of them with holes (annuli), in one mesh.
    fn islands() -> TestMesh {
        TestMesh::union(&[
            (TestMesh::annulus(0.3, 1.0, 6, 48), [0.0, 0.0]),
            (TestMesh::disk(0.8, 12), [2.5, 0.3]),
            (TestMesh::bar(3.0, 0.5, 40, 6), [-0.5, 1.6]),
            (TestMesh::annulus(0.5, 0.7, 3, 30), [2.5, 0.3]),
        ])
    }

    #[test]
    fn median_cuts_separate_the_halves_with_a_minimum_cover() {
        let meshes = [TestMesh::disk(1.0, 20), islands()];
        for mesh in &meshes {
            let (_, a2) = arap_like_matrices(mesh, 1e-3, 1);
            let adj = block_adjacency(&a2, 1);
            let coords = &mesh.coords;
            let mut nd = Dissection::new(&adj, coords);
            // The whole mesh, and a part of it with a straight border.
            let all: Vec<usize> = (0..adj.len()).collect();
            let half: Vec<usize> = all.iter().copied().filter(|&v| coords[v][0] < 0.6).collect();
            for part in [all, half] {
                let m = part.len();
                for degrees in [0.0, 30.0, 45.0, 90.0, 137.0, 150.0] {
                    let (sin, cos) = f64::to_radians(degrees).sin_cos();
                    let dir = [cos, sin];
                    for mid in [m / 3, m / 2] {
                        let reach = nd.mark_inside(&part);
                        let (mut keys, mut near) = (Vec::new(), Vec::new());
                        let (separator, cut) = nd.median_cut(&part, dir, mid, reach, &mut keys, &mut near);
                        // The same cut with every vertex of the part examined.
                        let full = nd.separator(&part, cut);
                        let mut in_separator = vec![false; adj.len()];
                        for &v in &separator {
                            in_separator[v] = true;
                        }
                        let left = part.iter().filter(|&&v| !in_separator[v] && nd.before(v, cut)).count();
                        for &v in &part {
                            nd.side[v] = OUT;
                        }
                        assert_eq!(separator.len(), full.len(), "{degrees}°, mid {mid} of {m}");
                        assert_eq!(left + separator.iter().filter(|&&v| nd.before(v, cut)).count(), mid);
                        let mut member = vec![false; adj.len()];
                        for &v in &part {
                            member[v] = true;
                        }
                        for &v in &part {
                            for &u in &adj[v] {
                                if member[u] && !in_separator[u] && !in_separator[v] {
                                    assert_eq!(
                                        nd.before(u, cut),
                                        nd.before(v, cut),
                                        "{degrees}°, mid {mid}: edge {u}-{v} crosses the separator"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn nested_dissection_orders_meshes_with_holes_and_components() {
        let mesh = islands();
        let (a1, a2) = arap_like_matrices(&mesh, 1e-3, 2);
        for (a, block) in [(&a2, 1), (&a1, 2)] {
            let perm = nested_dissection(a, &mesh.coords, block);
            assert!(is_permutation(&perm, a.ncols()), "block {block}");
            let s = SymbolicCholesky::with_permutation(a, &perm).expect("valid");
            let amd = SymbolicCholesky::new(a, Ordering::Amd).expect("square").nnz_l();
            assert!(s.nnz_l() < amd * 11 / 10, "block {block}: ND {} vs AMD {amd}", s.nnz_l());
            let f = CholeskyFactor::new(s, a).expect("SPD");
            let b: Vec<f64> = (0..a.ncols()).map(|i| (i % 5) as f64 - 2.0).collect();
            let x = f.solve(&b, 1);
            let res = crate::test_util::relative_residual(a, &x, &b);
            assert!(res < 1e-12, "{res:e}");
        }
    }

    #[test]
    fn invalid_permutations_are_rejected() {
        let a = grid_laplacian(3, 3, 1.0);
        for perm in [vec![0, 1, 2], vec![0, 1, 2, 3, 4, 5, 6, 7, 7], vec![0, 1, 2, 3, 4, 5, 6, 7, 9]] {
            let err = SymbolicCholesky::with_permutation(&a, &perm).expect_err("invalid");
            assert_eq!(err, crate::CholeskyError::InvalidPermutation { len: perm.len(), n: 9 });
        }
        let s = SymbolicCholesky::with_permutation(&a, &(0..9).rev().collect::<Vec<_>>()).expect("valid");
        assert_eq!(s.n(), 9);
    }
}
