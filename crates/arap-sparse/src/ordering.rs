//! Fill-reducing orderings.
//!
//! Factoring `A = L Lᵀ` creates *fill*: entries of `L` that are zero in `A`.
//! How much depends entirely on the order in which the unknowns are
//! eliminated. Eliminating vertex `v` of the graph of `A` connects all its
//! not-yet-eliminated neighbours into a clique, so a good heuristic is to
//! always eliminate the vertex with the fewest neighbours next (*minimum
//! degree*). On a 2D mesh Laplacian the natural (row-by-row) order costs
//! `O(n^1.5)` entries in `L`, minimum degree orders get close to the
//! `O(n log n)` of nested dissection.
//!
//! [`Ordering::Amd`] is an implementation of the *approximate minimum degree*
//! algorithm of Amestoy, Davis and Duff (SIAM J. Matrix Anal. Appl. 17(4),
//! 1996). The pieces, in the terms of that paper:
//!
//! * **Quotient graph.** Eliminated vertices are never expanded into their
//!   cliques. Instead an eliminated pivot `p` becomes an *element* `e` that
//!   stores the list `Lₑ` of variables in its clique. A variable `i` keeps a
//!   list `Aᵢ` of adjacent variables (original edges not yet covered by an
//!   element) and a list `Eᵢ` of adjacent elements; its true neighbourhood is
//!   `Aᵢ ∪ ⋃_{e ∈ Eᵢ} Lₑ`. This keeps the storage `O(nnz(A))`.
//! * **Element absorption.** When `p` is eliminated, every element adjacent to
//!   `p` is contained in the new clique `Lₚ`, so it is absorbed (deleted).
//!   *Aggressive absorption* also deletes any other element `e` with
//!   `Lₑ ⊆ Lₚ`, detected for free while computing degrees.
//! * **Approximate external degree.** Exact degrees need the size of a union
//!   of sets. AMD bounds it instead, for every `i ∈ Lₚ`, by
//!   `d̄ᵢ = min(n - k, d̄ᵢ_old + |Lₚ \ i|, |Aᵢ \ i| + |Lₚ \ i| + Σ_{e ∈ Eᵢ \ p} |Lₑ \ Lₚ|)`,
//!   where the set differences `|Lₑ \ Lₚ|` for all elements touching `Lₚ`
//!   are computed in one sweep over the lists of `Lₚ`. That makes a pivot
//!   step cost time proportional to the size of the lists it touches.
//! * **Supervariables and mass elimination.** Variables with identical
//!   adjacency (`Aᵢ = Aⱼ`, `Eᵢ = Eⱼ`) are *indistinguishable*: they will be
//!   eliminated consecutively with identical structure, so they are merged
//!   into one weighted *supervariable* (found by hashing the lists and
//!   comparing within a hash bucket). A variable adjacent to nothing but the
//!   new element `p` is eliminated together with `p` (*mass elimination*).
//! * **Dense rows.** Variables with more than `max(16, 10 √n)` neighbours
//!   would make every list long; they are removed before the ordering and
//!   placed last.
//!
//! The resulting order is post-ordered along the elimination tree by
//! [`SymbolicCholesky`](super::SymbolicCholesky), which changes neither the
//! fill nor the flop count but makes the columns of each subtree contiguous.

use nalgebra_sparse::CscMatrix;

/// Marker for "no node" in the linked lists.
const NONE: usize = usize::MAX;

/// Which fill-reducing ordering a [`SymbolicCholesky`](super::SymbolicCholesky)
/// uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Ordering {
    /// Keep the order of the input matrix (`permutation()[i] == i`).
    /// Useful when the caller already ordered the unknowns, and for testing.
    Natural,
    /// Approximate minimum degree (Amestoy, Davis, Duff), followed by an
    /// elimination-tree post-order. The right choice for mesh matrices.
    #[default]
    Amd,
    /// Approximate minimum degree on the graph of `block x block` blocks:
    /// unknowns `block * v .. block * v + block` form node `v` of a
    /// compressed graph (two nodes are adjacent if any of their unknowns
    /// are), which is ordered with AMD; every node is then expanded to its
    /// unknowns, consecutively. For the step-1 ARAP matrix (unknowns
    /// `x0, y0, x1, y1, ...`) use `block: 2`. If the dimension is not a
    /// multiple of `block`, the last node is smaller. `block: 0` or `1` is
    /// plain [`Ordering::Amd`]. Followed by an elimination-tree post-order.
    BlockAmd {
        /// Number of consecutive unknowns per node.
        block: usize,
    },
}

impl Ordering {
    /// The permutation `perm[new] = old` of this ordering for the pattern of
    /// the square matrix `a` (only the lower triangle is read), before the
    /// elimination-tree post-order that [`SymbolicCholesky::new`](super::SymbolicCholesky::new)
    /// adds. Useful to share one ordering between matrices of the same
    /// pattern, with [`SymbolicCholesky::with_permutation`](super::SymbolicCholesky::with_permutation).
    ///
    /// # Panics
    ///
    /// If `a` is not square.
    #[must_use]
    pub fn permutation(self, a: &CscMatrix<f64>) -> Vec<usize> {
        assert_eq!(a.nrows(), a.ncols(), "an ordering needs a square matrix");
        self.compute(a)
    }

    /// Compute the permutation `perm[new] = old` for the pattern of the
    /// square matrix `a` (only the lower triangle is read). The caller has
    /// checked that `a` is square.
    pub(crate) fn compute(self, a: &CscMatrix<f64>) -> Vec<usize> {
        match self {
            Self::Natural => (0..a.ncols()).collect(),
            Self::Amd | Self::BlockAmd { block: 0 | 1 } => amd(lower_adjacency(a)),
            Self::BlockAmd { block } => expand_blocks(&amd(block_adjacency(a, block)), block, a.ncols()),
        }
    }
}

/// The adjacency lists of the undirected graph of the symmetric matrix whose
/// lower triangle is stored in `a` (diagonal entries are not edges).
pub(crate) fn lower_adjacency(a: &CscMatrix<f64>) -> Vec<Vec<usize>> {
    let n = a.ncols();
    let offsets = a.col_offsets();
    let rows = a.row_indices();
    let mut count = vec![0usize; n];
    for j in 0..n {
        for &i in &rows[offsets[j]..offsets[j + 1]] {
            if i > j {
                count[i] += 1;
                count[j] += 1;
            }
        }
    }
    let mut adj: Vec<Vec<usize>> = count.iter().map(|&c| Vec::with_capacity(c)).collect();
    for j in 0..n {
        for &i in &rows[offsets[j]..offsets[j + 1]] {
            if i > j {
                adj[i].push(j);
                adj[j].push(i);
            }
        }
    }
    adj
}

/// Adjacency lists of the graph of `block x block` blocks of the symmetric
/// matrix whose lower triangle is stored in `a`: node `v` stands for the
/// unknowns `block * v .. block * v + block` (the last node may be smaller).
/// No self loops, no duplicates.
pub(crate) fn block_adjacency(a: &CscMatrix<f64>, block: usize) -> Vec<Vec<usize>> {
    let block = block.max(1);
    let n = a.ncols();
    let nb = n.div_ceil(block);
    let offsets = a.col_offsets();
    let rows = a.row_indices();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nb];
    let mut mark = vec![NONE; nb];
    // Node `u`'s neighbours are collected from the columns of its unknowns
    // (lower entries i > j give an edge between block(i) and block(j)); the
    // upper neighbours arrive from the other side below.
    for u in 0..nb {
        mark[u] = u;
        for j in u * block..((u + 1) * block).min(n) {
            for &i in &rows[offsets[j]..offsets[j + 1]] {
                let v = i / block;
                if i > j && mark[v] != u {
                    mark[v] = u;
                    adj[u].push(v);
                }
            }
        }
    }
    // Symmetrise: every (u, v) with v > u so far is stored at u only.
    let mut degree: Vec<usize> = adj.iter().map(Vec::len).collect();
    for u in 0..nb {
        for &v in &adj[u] {
            if v > u {
                degree[v] += 1;
            }
        }
    }
    let mut full: Vec<Vec<usize>> = degree.iter().map(|&d| Vec::with_capacity(d)).collect();
    for u in 0..nb {
        for &v in &adj[u] {
            if v > u {
                full[u].push(v);
                full[v].push(u);
            }
        }
    }
    full
}

/// Expand an order of block nodes (`order[new] = old node`) to the unknowns:
/// node `v` becomes `block * v .. min(block * v + block, n)`.
pub(crate) fn expand_blocks(order: &[usize], block: usize, n: usize) -> Vec<usize> {
    let block = block.max(1);
    let mut perm = Vec::with_capacity(n);
    for &v in order {
        perm.extend(v * block..((v + 1) * block).min(n));
    }
    debug_assert_eq!(perm.len(), n);
    perm
}

/// Role of a node of the quotient graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// A principal (super)variable that has not been eliminated.
    Variable,
    /// An eliminated pivot whose clique is still alive.
    Element,
    /// An element that was absorbed into a later element.
    Absorbed,
    /// A variable that was merged into another supervariable, or mass
    /// eliminated together with a pivot; see `Amd::representative`.
    Merged,
    /// A dense variable, removed from the graph and ordered last.
    Dense,
}

/// Working state of the approximate minimum degree algorithm.
#[derive(Debug)]
struct Amd {
    /// Number of variables to eliminate (dense and halo ones excluded).
    n_active: usize,
    /// Number of variables in the graph (dense ones excluded, halo included).
    n_live: usize,
    /// Variables `n_interior..` are the halo: never eliminated, see
    /// [`amd_with_halo`].
    n_interior: usize,
    state: Vec<State>,
    /// Weight of a supervariable (number of original variables in it); for
    /// an element, the number of variables eliminated by its pivot step.
    nv: Vec<usize>,
    /// `Aᵢ` for a variable, `Lₑ` for an element (may contain stale entries,
    /// pruned lazily).
    adj: Vec<Vec<usize>>,
    /// `Eᵢ` for a variable.
    elems: Vec<Vec<usize>>,
    /// Approximate external degree for a variable, weighted `|Lₑ|` for an
    /// element.
    degree: Vec<usize>,
    /// `w[e] - wflg` is `|Lₑ \ Lₚ|` during a pivot step when `w[e] >= wflg`.
    w: Vec<usize>,
    wflg: usize,
    /// Generic stamp array (membership in `Lₚ`, supervariable comparison).
    mark: Vec<usize>,
    stamp: usize,
    /// Per-variable hash of its lists, for supervariable detection.
    hash: Vec<usize>,
    /// Degree lists: `head[d]` is the first variable of approximate degree
    /// `d`, `next`/`prev` link the list.
    head: Vec<usize>,
    next: Vec<usize>,
    prev: Vec<usize>,
    mindeg: usize,
    /// For a `Merged` variable, the supervariable or pivot it went into.
    representative: Vec<usize>,
    /// Pivots in elimination order.
    pivots: Vec<usize>,
    /// Number of original variables eliminated so far.
    nel: usize,
}

/// Approximate minimum degree ordering of the graph given by symmetric
/// adjacency lists (no self loops, no duplicates). Returns `perm[new] = old`.
pub(crate) fn amd(adj: Vec<Vec<usize>>) -> Vec<usize> {
    let n = adj.len();
    amd_with_halo(adj, n)
}

/// Approximate minimum degree ordering of the nodes `0..n_interior` of the
/// graph given by symmetric adjacency lists, where the nodes
/// `n_interior..` (the *halo*) are eliminated after all of them (Pellegrini,
/// Roman and Amestoy's "halo AMD" for the parts of a nested dissection).
///
/// A halo node is never a pivot, is never merged into an interior
/// supervariable and is never mass eliminated, but it is a neighbour like
/// any other: it counts in the degrees. That is the point. A part of a
/// dissection touches the separators around it, which are eliminated later;
/// ordered alone, its boundary vertices look cheap (few neighbours inside)
/// and would be eliminated first, connecting the separator vertices they
/// touch. With the halo their true degree is seen and the part is
/// eliminated from the inside out. Returns the interior nodes,
/// `perm[new] = old`.
pub(crate) fn amd_with_halo(mut adj: Vec<Vec<usize>>, n_interior: usize) -> Vec<usize> {
    let n = adj.len();
    debug_assert!(n_interior <= n);
    if n_interior == 0 {
        return Vec::new();
    }
    // Dense rows: SuiteSparse's rule of thumb, 10 √n but at least 16.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let dense = ((10.0 * (n as f64).sqrt()) as usize).max(16);
    let mut state = vec![State::Variable; n];
    let mut n_dense = 0;
    for i in 0..n {
        if adj[i].len() > dense {
            state[i] = State::Dense;
            n_dense += 1;
        }
    }
    if n_dense > 0 {
        for list in &mut adj {
            list.retain(|&j| state[j] != State::Dense);
        }
        for i in 0..n {
            if state[i] == State::Dense {
                adj[i] = Vec::new();
            }
        }
    }
    let degree: Vec<usize> = adj.iter().map(Vec::len).collect();
    let interior_dense = state[..n_interior].iter().filter(|&&s| s == State::Dense).count();
    let mut amd = Amd {
        n_active: n_interior - interior_dense,
        n_live: n - n_dense,
        n_interior,
        state,
        nv: vec![1; n],
        adj,
        elems: vec![Vec::new(); n],
        degree,
        w: vec![0; n],
        wflg: 1,
        mark: vec![0; n],
        stamp: 0,
        hash: vec![0; n],
        head: vec![NONE; n + 1],
        next: vec![NONE; n],
        prev: vec![NONE; n],
        mindeg: 0,
        representative: vec![NONE; n],
        pivots: Vec::with_capacity(n),
        nel: 0,
    };
    // Insert in increasing index order, so that among equal degrees high
    // indices come out first (the lists are LIFO), as SuiteSparse's AMD
    // does. On meshes numbered from the inside out (rings of a disk) this
    // starts at the boundary and gives about 30 % less fill than the
    // opposite tie-break.
    for i in 0..n_interior {
        if amd.state[i] == State::Variable {
            amd.insert(i);
        }
    }
    amd.mindeg = 0;
    let mut lp = Vec::new();
    let mut keys = Vec::new();
    while amd.nel < amd.n_active {
        let p = amd.select_pivot();
        amd.eliminate(p, &mut lp, &mut keys);
    }
    amd.into_permutation()
}

impl Amd {
    fn insert(&mut self, i: usize) {
        let d = self.degree[i];
        let h = self.head[d];
        self.next[i] = h;
        self.prev[i] = NONE;
        if h != NONE {
            self.prev[h] = i;
        }
        self.head[d] = i;
        self.mindeg = self.mindeg.min(d);
    }

    fn remove(&mut self, i: usize) {
        let (p, nx) = (self.prev[i], self.next[i]);
        if nx != NONE {
            self.prev[nx] = p;
        }
        if p == NONE {
            self.head[self.degree[i]] = nx;
        } else {
            self.next[p] = nx;
        }
    }

    fn select_pivot(&mut self) -> usize {
        while self.head[self.mindeg] == NONE {
            self.mindeg += 1;
        }
        let p = self.head[self.mindeg];
        self.remove(p);
        p
    }

    fn new_stamp(&mut self) -> usize {
        if self.stamp == usize::MAX {
            self.mark.fill(0);
            self.stamp = 0;
        }
        self.stamp += 1;
        self.stamp
    }

    /// Eliminate the supervariable `p`; `lp` and `keys` are reusable buffers.
    fn eliminate(&mut self, p: usize, lp: &mut Vec<usize>, keys: &mut Vec<(usize, usize)>) {
        let n = self.state.len();
        let mut nvpiv = self.nv[p];
        self.nel += nvpiv;

        // --- 1. Form the new element Lₚ = (Aₚ ∪ ⋃_{e∈Eₚ} Lₑ) \ p and absorb
        // the elements of Eₚ into it.
        let stamp = self.new_stamp();
        self.mark[p] = stamp;
        lp.clear();
        let mut a_p = std::mem::take(&mut self.adj[p]);
        for &j in &a_p {
            if self.state[j] == State::Variable && self.mark[j] != stamp {
                self.mark[j] = stamp;
                lp.push(j);
            }
        }
        let e_p = std::mem::take(&mut self.elems[p]);
        for &e in &e_p {
            if self.state[e] != State::Element {
                continue;
            }
            for &j in &self.adj[e] {
                if self.state[j] == State::Variable && self.mark[j] != stamp {
                    self.mark[j] = stamp;
                    lp.push(j);
                }
            }
            self.absorb(e);
        }
        drop(e_p);
        self.state[p] = State::Element;
        let mut degme = 0;
        for &i in lp.iter() {
            degme += self.nv[i];
            if i < self.n_interior {
                self.remove(i);
            }
        }

        // --- 2. |Lₑ \ Lₚ| for every element e ≠ p adjacent to Lₚ:
        // start from |Lₑ| and subtract the weight of each i ∈ Lₑ ∩ Lₚ.
        if self.wflg > usize::MAX - 2 * (n + 1) {
            for (w, s) in self.w.iter_mut().zip(&self.state) {
                if *s == State::Element {
                    *w = 0;
                }
            }
            self.wflg = 1;
        }
        let wflg = self.wflg;
        for &i in lp.iter() {
            let nvi = self.nv[i];
            for &e in &self.elems[i] {
                if self.state[e] == State::Element {
                    if self.w[e] < wflg {
                        self.w[e] = self.degree[e] + wflg;
                    }
                    debug_assert!(self.w[e] >= wflg + nvi);
                    self.w[e] -= nvi;
                }
            }
        }

        // --- 3. Prune the lists of every i ∈ Lₚ, bound its degree, detect
        // aggressive absorption and mass elimination.
        for slot in lp.iter_mut() {
            let i = *slot;
            let mut deg = 0;
            let mut hash = 0usize;
            let mut ei = std::mem::take(&mut self.elems[i]);
            let mut keep = 0;
            for t in 0..ei.len() {
                let e = ei[t];
                if self.state[e] != State::Element {
                    continue;
                }
                let outside = self.w[e] - wflg;
                if outside == 0 {
                    // Lₑ ⊆ Lₚ: e is redundant.
                    self.absorb(e);
                } else {
                    deg += outside;
                    hash = hash.wrapping_add(e);
                    ei[keep] = e;
                    keep += 1;
                }
            }
            ei.truncate(keep);
            let mut ai = std::mem::take(&mut self.adj[i]);
            ai.retain(|&j| {
                // Variables in Lₚ are now reached through the element p.
                let live = self.state[j] == State::Variable && self.mark[j] != stamp;
                if live {
                    deg += self.nv[j];
                    hash = hash.wrapping_add(j);
                }
                live
            });
            if ei.is_empty() && ai.is_empty() && i < self.n_interior {
                // Only adjacent to p: eliminate i together with p.
                self.state[i] = State::Merged;
                self.representative[i] = p;
                nvpiv += self.nv[i];
                degme -= self.nv[i];
                self.nel += self.nv[i];
                self.nv[i] = 0;
                *slot = NONE;
            } else {
                ei.push(p);
                self.elems[i] = ei;
                self.adj[i] = ai;
                self.degree[i] = self.degree[i].min(deg);
                self.hash[i] = hash.wrapping_add(p);
            }
        }
        lp.retain(|&i| i != NONE);

        // --- 4. Supervariable detection: variables of Lₚ with equal hash
        // are compared list by list; identical ones are merged.
        keys.clear();
        keys.extend(lp.iter().map(|&i| (self.hash[i], i)));
        keys.sort_unstable();
        let mut start = 0;
        while start < keys.len() {
            let mut end = start + 1;
            while end < keys.len() && keys[end].0 == keys[start].0 {
                end += 1;
            }
            for s in start..end.saturating_sub(1) {
                let i = keys[s].1;
                if self.state[i] != State::Variable {
                    continue;
                }
                let mut marked = None;
                for &(_, j) in &keys[s + 1..end] {
                    if self.state[j] != State::Variable
                        || (i < self.n_interior) != (j < self.n_interior)
                        || self.adj[i].len() != self.adj[j].len()
                        || self.elems[i].len() != self.elems[j].len()
                    {
                        continue;
                    }
                    let m = match marked {
                        Some(m) => m,
                        None => {
                            let m = self.new_stamp();
                            for &x in self.adj[i].iter().chain(&self.elems[i]) {
                                self.mark[x] = m;
                            }
                            marked = Some(m);
                            m
                        }
                    };
                    let same = self.adj[j].iter().chain(&self.elems[j]).all(|&x| self.mark[x] == m);
                    if same {
                        self.nv[i] += self.nv[j];
                        self.nv[j] = 0;
                        self.state[j] = State::Merged;
                        self.representative[j] = i;
                        self.adj[j] = Vec::new();
                        self.elems[j] = Vec::new();
                    }
                }
            }
            start = end;
        }
        lp.retain(|&i| self.state[i] == State::Variable);

        // --- 5. Final approximate degrees; put the variables back into the
        // degree lists and store the element.
        let remaining = self.n_live - self.nel;
        for &i in lp.iter() {
            let nvi = self.nv[i];
            let d = (self.degree[i] + degme - nvi).min(remaining - nvi);
            self.degree[i] = d;
            if i < self.n_interior {
                self.insert(i);
            }
        }
        a_p.clear();
        a_p.extend_from_slice(lp);
        self.adj[p] = a_p;
        self.degree[p] = degme;
        self.nv[p] = nvpiv;
        self.wflg += n + 1;
        self.pivots.push(p);
    }

    fn absorb(&mut self, e: usize) {
        self.state[e] = State::Absorbed;
        self.adj[e] = Vec::new();
    }

    /// The pivot that finally eliminated the merged variable `j`.
    fn root(&mut self, j: usize) -> usize {
        let mut r = j;
        while self.state[r] == State::Merged {
            r = self.representative[r];
        }
        // Path compression.
        let mut k = j;
        while self.state[k] == State::Merged && self.representative[k] != r {
            let up = self.representative[k];
            self.representative[k] = r;
            k = up;
        }
        r
    }

    fn into_permutation(mut self) -> Vec<usize> {
        let n = self.state.len();
        // Group merged variables under their pivot (counting sort).
        let mut owner = vec![NONE; n];
        let mut count = vec![0usize; n + 1];
        for j in 0..n {
            if self.state[j] == State::Merged {
                let r = self.root(j);
                owner[j] = r;
                count[r + 1] += 1;
            }
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut members = vec![0; count[n]];
        let mut fill = count.clone();
        for j in 0..n {
            if owner[j] != NONE {
                members[fill[owner[j]]] = j;
                fill[owner[j]] += 1;
            }
        }
        let mut perm = Vec::with_capacity(n);
        for &p in &self.pivots {
            perm.push(p);
            perm.extend_from_slice(&members[count[p]..count[p + 1]]);
        }
        perm.extend((0..self.n_interior).filter(|&i| self.state[i] == State::Dense));
        debug_assert_eq!(perm.len(), self.n_interior);
        perm
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SymbolicCholesky;
    use crate::test_util::{SplitMix, grid_laplacian, symmetric};
    use proptest::prelude::*;

    fn is_permutation(perm: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        perm.len() == n && perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true))
    }

    fn nnz_l(a: &CscMatrix<f64>, ordering: Ordering) -> usize {
        SymbolicCholesky::new(a, ordering).expect("square matrix").nnz_l()
    }

    #[test]
    fn amd_beats_natural_order_on_grid_laplacians() {
        for (k, min_ratio) in [(100, 5.0), (300, 8.0)] {
            let a = grid_laplacian(k, k, 0.0);
            let natural = nnz_l(&a, Ordering::Natural);
            let amd = nnz_l(&a, Ordering::Amd);
            eprintln!("{k}x{k} grid: nnz(L) natural = {natural}, AMD = {amd}");
            #[allow(clippy::cast_precision_loss)]
            let ratio = natural as f64 / amd as f64;
            assert!(ratio >= min_ratio, "{k}x{k}: AMD gives {amd}, natural {natural} (ratio {ratio:.2} < {min_ratio})");
        }
    }

    #[test]
    fn amd_is_no_worse_than_a_reference_bound_on_a_100_grid() {
        // SuiteSparse AMD gives nnz(L) = 206 332 (diagonal included) on
        // this matrix (measured with SuiteSparse's `amd_order`, default
        // parameters). A broken degree update, absorption or supervariable
        // detection easily costs 20 % or more.
        let a = grid_laplacian(100, 100, 0.0);
        let amd = nnz_l(&a, Ordering::Amd);
        assert!(amd < 216_000, "nnz(L) = {amd}");
    }

    #[test]
    fn tree_and_path_graphs_get_no_fill() {
        // A path ordered badly (middle first would fill) and a star: minimum
        // degree eliminates leaves first, so nnz(L) = n + edges exactly.
        let n = 50;
        let path: Vec<_> = (0..n).map(|i| (i, i, 2.0)).chain((1..n).map(|i| (i, i - 1, -1.0))).collect();
        let a = symmetric(n, &path, false);
        assert_eq!(nnz_l(&a, Ordering::Amd), 2 * n - 1);
        let star: Vec<_> = (0..n).map(|i| (i, i, 2.0)).chain((1..n).map(|i| (i, 0, -1.0))).collect();
        let a = symmetric(n, &star, false);
        assert_eq!(nnz_l(&a, Ordering::Amd), 2 * n - 1);
        // Natural order on the star eliminates the hub first: a dense factor.
        assert_eq!(nnz_l(&a, Ordering::Natural), n * (n + 1) / 2);
    }

    #[test]
    fn dense_rows_are_ordered_last() {
        // Arrow matrix with a hub of degree n - 1 > max(16, 10 sqrt n), and a
        // sparse path among the other vertices.
        let n = 400;
        let mut t: Vec<_> = (0..n).map(|i| (i, i, 4.0)).collect();
        t.extend((2..n).map(|i| (i, i - 1, -1.0)));
        t.extend((1..n).map(|i| (i, 0, -1.0)));
        let a = symmetric(n, &t, true);
        let perm = Ordering::Amd.compute(&a);
        assert!(is_permutation(&perm, n));
        assert_eq!(perm[n - 1], 0, "the dense hub goes last");
        // Path plus hub last: every column gets the hub and its successor.
        let s = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
        assert_eq!(s.nnz_l(), n + (n - 2) + (n - 1));
    }

    #[test]
    fn empty_and_edgeless_graphs() {
        assert!(amd(Vec::new()).is_empty());
        let perm = amd(vec![Vec::new(); 7]);
        assert!(is_permutation(&perm, 7));
    }

    #[test]
    fn halo_amd_orders_the_interior_only() {
        let mut rng = SplitMix(17);
        for _ in 0..200 {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let n = (rng.unit() * 60.0) as usize;
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let interior = (rng.unit() * (n + 1) as f64) as usize;
            let density = rng.unit() * 0.3;
            let mut adj = vec![Vec::new(); n];
            for i in 0..n {
                for j in i + 1..n {
                    if rng.unit() < density {
                        adj[i].push(j);
                        adj[j].push(i);
                    }
                }
            }
            let perm = amd_with_halo(adj, interior);
            assert!(is_permutation(&perm, interior), "n = {n}, interior = {interior}: {perm:?}");
        }
    }

    #[test]
    fn a_halo_keeps_the_border_of_a_part_from_going_first() {
        // A 12 x 12 grid patch inside a 16 x 16 grid: the outer ring of
        // width 2 is the halo, ordered last. Ordering the patch alone starts
        // at its border (fewest neighbours inside) and joins the halo up.
        let (k, w) = (16, 2);
        let a = grid_laplacian(k, k, 1.0);
        let adj = lower_adjacency(&a);
        let inside = |v: usize| (w..k - w).contains(&(v % k)) && (w..k - w).contains(&(v / k));
        let interior: Vec<usize> = (0..k * k).filter(|&v| inside(v)).collect();
        let halo: Vec<usize> = (0..k * k).filter(|&v| !inside(v)).collect();
        let nodes: Vec<usize> = interior.iter().chain(&halo).copied().collect();
        let mut local = vec![0; k * k];
        for (l, &v) in nodes.iter().enumerate() {
            local[v] = l;
        }
        let local_adj: Vec<Vec<usize>> = nodes.iter().map(|&v| adj[v].iter().map(|&u| local[u]).collect()).collect();
        let interior_adj: Vec<Vec<usize>> = local_adj[..interior.len()]
            .iter()
            .map(|l| l.iter().copied().filter(|&u| u < interior.len()).collect())
            .collect();
        let fill = |order: Vec<usize>| {
            let perm: Vec<usize> = order.into_iter().map(|l| interior[l]).chain(halo.iter().copied()).collect();
            assert!(is_permutation(&perm, k * k));
            SymbolicCholesky::with_permutation(&a, &perm).expect("valid").nnz_l()
        };
        let with_halo = fill(amd_with_halo(local_adj, interior.len()));
        let alone = fill(amd(interior_adj));
        assert!(with_halo < alone, "with halo {with_halo}, alone {alone}");
    }

    fn random_pattern(n: usize, density: f64, seed: u64) -> CscMatrix<f64> {
        let mut rng = SplitMix(seed);
        let mut t: Vec<_> = (0..n).map(|i| (i, i, 1.0)).collect();
        for j in 0..n {
            for i in j + 1..n {
                if rng.unit() < density {
                    t.push((i, j, 1.0));
                }
            }
        }
        // A few dense-ish hubs now and then.
        if n > 20 && seed.is_multiple_of(3) {
            for i in 1..n {
                if rng.unit() < 0.9 {
                    t.push((i, 0, 1.0));
                }
            }
        }
        symmetric(n, &t, seed.is_multiple_of(2))
    }

    proptest! {
        #[test]
        fn amd_returns_a_valid_permutation(
            n in 0usize..120,
            density in 0.0f64..0.4,
            seed in any::<u64>(),
        ) {
            let a = random_pattern(n, density, seed);
            let perm = Ordering::Amd.compute(&a);
            prop_assert!(is_permutation(&perm, n), "{perm:?}");
            let natural = Ordering::Natural.compute(&a);
            prop_assert_eq!(natural, (0..n).collect::<Vec<_>>());
            // With the post-order of the symbolic analysis as well.
            let s = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
            prop_assert!(is_permutation(s.permutation(), n));
            for (new, &old) in s.permutation().iter().enumerate() {
                prop_assert_eq!(s.inverse_permutation()[old], new);
            }
        }

        #[test]
        fn amd_fill_is_not_worse_than_a_dense_factor(
            n in 1usize..80,
            density in 0.0f64..0.3,
            seed in any::<u64>(),
        ) {
            let a = random_pattern(n, density, seed);
            let amd = nnz_l(&a, Ordering::Amd);
            // L contains the pattern of A and fits in a dense triangle.
            let lower_off = a.triplet_iter().filter(|&(i, j, _)| i > j).count();
            prop_assert!(amd <= n * (n + 1) / 2);
            prop_assert!(amd >= n + lower_off);
        }
    }
}
