//! Approximate minimum degree (AMD) ordering, with an optional halo.
//!
//! This is the algorithm of Amestoy, Davis and Duff (SIAM J. Matrix Anal.
//! Appl. 17(4), 1996). The pieces, in the terms of that paper:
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
//! With a *halo* ([`amd_with_halo`]) some nodes count in the degrees but are
//! never eliminated: nested dissection orders its parts that way.

/// Marker for "no node" in the linked lists.
const NONE: usize = usize::MAX;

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
    // does: on meshes numbered from the inside out (rings of a disk) this
    // starts at the boundary, which gives much less fill.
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
mod tests;
