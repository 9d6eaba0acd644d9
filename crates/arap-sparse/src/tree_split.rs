//! The deal of an elimination tree between threads: a *top* (a few
//! supernodes near the roots: on a mesh, the first separators) and the
//! subtrees hanging below it, dealt into groups of about equal work. The
//! solves (`parallel.rs`) and the factorisation (`supernodal/factor.rs`)
//! both run the groups at once and the top alone.
//!
//! Postorder numbering (see `symbolic`) makes each subtree a contiguous
//! range of supernodes, and so of columns and of panels.

use std::ops::Range;

use crate::symbolic::supernodes::Supernodes;
use crate::symbolic::tree::NONE;
use crate::threads::MAX_THREADS;

/// Below this many stored values a factor is solved on one thread: the
/// start of a thread (tens of microseconds) would cost more than it saves.
pub(crate) const MIN_PARALLEL_VALUES: usize = 1 << 20;

/// The supernodes dealt into independent groups (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TreeSplit {
    /// Per group, its subtrees as increasing ranges of supernodes.
    pub(crate) groups: Vec<Vec<Range<usize>>>,
    /// The other supernodes (ancestors of every subtree), increasing.
    pub(crate) top: Vec<usize>,
    /// The factorisation shares a top supernode's updates out between
    /// threads from this much work (`k m²`) on ([`SHARED_TOP_WORK`]; tests
    /// change it).
    pub(crate) shared_top_work: u64,
}

/// A top supernode of at least this much work (`k m²`, about 4 M: a panel
/// of 160 x 160) has the updates of its descendants shared out between two
/// threads in the factorisation: below, starting a thread costs more than
/// half the work saves.
pub(crate) const SHARED_TOP_WORK: u64 = 1 << 22;

impl TreeSplit {
    /// Deals the supernodes of `sn` into `parts` groups, or `None` when
    /// fewer than two groups would do useful work (a small factor, a path
    /// of a tree, or `parts < 2`).
    ///
    /// The top starts empty with the roots as candidate subtrees; while the
    /// largest-first deal of the candidates into `parts` groups leaves the
    /// largest group more than 5 % above the mean, the largest candidate
    /// moves to the top and its children become candidates. The top never
    /// takes more than a quarter of the work.
    pub(crate) fn new(sn: &Supernodes, parts: usize) -> Option<Self> {
        Self::with_min_values(sn, parts, MIN_PARALLEL_VALUES)
    }

    /// As [`TreeSplit::new`] with another size threshold (tests split small factors).
    pub(crate) fn with_min_values(sn: &Supernodes, parts: usize, min_values: usize) -> Option<Self> {
        // The values a substitution streams per supernode.
        Self::by_work(sn, parts, min_values, |s| (sn.packed[s + 1] - sn.packed[s]) as u64)
    }

    /// The split of the numeric factorisation on `parts` threads, or `None`
    /// where [`TreeSplit::new`] gives none. The work of a supernode of `k`
    /// columns and `m` rows is taken as `k m²`: about what its own dense
    /// factorisation and the updates it sends to its ancestors cost.
    pub(crate) fn for_factorization(sn: &Supernodes, parts: usize) -> Option<Self> {
        Self::for_factorization_with_min_values(sn, parts, MIN_PARALLEL_VALUES)
    }

    /// As [`TreeSplit::for_factorization`] with another size threshold.
    pub(crate) fn for_factorization_with_min_values(sn: &Supernodes, parts: usize, min_values: usize) -> Option<Self> {
        Self::by_work(sn, parts, min_values, |s| {
            let k = (sn.start[s + 1] - sn.start[s]) as u64;
            let m = (sn.rowptr[s + 1] - sn.rowptr[s]) as u64;
            k * m * m
        })
    }

    /// The deal of the tree into `parts` groups with `work_of(s)` per
    /// supernode (`None` below `min_values` stored values, or for fewer than
    /// two parts).
    fn by_work(sn: &Supernodes, parts: usize, min_values: usize, work_of: impl Fn(usize) -> u64) -> Option<Self> {
        let ns = sn.len();
        let parts = parts.min(MAX_THREADS);
        if parts < 2 || sn.values_len() < min_values {
            return None;
        }
        let work: Vec<u64> = (0..ns).map(work_of).collect();
        let parent: Vec<usize> = (0..ns).map(|s| sn.parent(s)).collect();
        // Subtree work and first supernode: children come before parents.
        let mut subtree = work.clone();
        let mut first: Vec<usize> = (0..ns).collect();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); ns];
        let mut roots = Vec::new();
        for s in 0..ns {
            match parent[s] {
                NONE => roots.push(s),
                p => {
                    subtree[p] += subtree[s];
                    first[p] = first[p].min(first[s]);
                    children[p].push(s);
                }
            }
        }
        let total: u64 = work.iter().sum();
        let mut candidates = roots;
        let mut top = Vec::new();
        let mut top_work = 0u64;
        let deal = |candidates: &mut Vec<usize>| {
            candidates.sort_by_key(|&s| std::cmp::Reverse(subtree[s]));
            let mut load = vec![0u64; parts];
            let mut groups = vec![Vec::new(); parts];
            for &s in candidates.iter() {
                let g = (0..parts).min_by_key(|&g| load[g]).unwrap_or(0);
                load[g] += subtree[s];
                groups[g].push(s);
            }
            (load, groups)
        };
        loop {
            let (load, groups) = deal(&mut candidates);
            let sum: u64 = load.iter().sum();
            let largest = load.iter().copied().max().unwrap_or(0);
            // largest <= 1.05 * mean, in integers.
            let balanced = largest * parts as u64 * 20 <= sum * 21;
            let &biggest = candidates.first()?;
            if balanced || (top_work + work[biggest]) * 4 > total {
                if load.iter().filter(|&&l| l > 0).count() < 2 {
                    return None;
                }
                let groups = groups
                    .into_iter()
                    .filter(|g| !g.is_empty())
                    .map(|mut g| {
                        g.sort_unstable();
                        g.into_iter().map(|s| first[s]..s + 1).collect()
                    })
                    .collect();
                top.sort_unstable();
                return Some(Self { groups, top, shared_top_work: SHARED_TOP_WORK });
            }
            candidates.remove(0);
            top.push(biggest);
            top_work += work[biggest];
            candidates.extend_from_slice(&children[biggest]);
        }
    }

    /// Number of threads the split uses.
    pub(crate) fn threads(&self) -> usize {
        self.groups.len()
    }
}
