//! Left-looking supernodal factorisation.
//!
//! For each supernode `s`, the columns of `P A Pᵀ` are scattered into its
//! panel (by the caller), every earlier supernode `d` with rows in the
//! columns of `s` subtracts its contribution
//! `L_d[rows ≥ first(s)] · L_d[rows in s]ᴴ` (a small dense product, see
//! [`update`]), and the panel is factored densely ([`dense_panel`]):
//! Cholesky of the `k x k` diagonal block, a triangular solve for the rows
//! below. The descendants that update `s` are found through linked lists,
//! one per supernode, of the descendants whose next unprocessed row falls in
//! it (as in CHOLMOD and Ng & Peyton, 1993).

use super::dense::{dense_panel, update};
use super::pack::pack_for_solves;
use crate::error::CholeskyError;
use crate::isa::{self, Kernel};
use crate::scalar::Scalar;
use crate::symbolic::supernodes::Supernodes;
use crate::symbolic::tree::NONE;
use crate::tree_split::TreeSplit;

/// The linked lists and maps of one thread of the factorisation.
#[derive(Debug, Clone, Default)]
struct Lists<T> {
    /// Relative position of a row in the current supernode's pattern.
    map: Vec<usize>,
    /// Linked lists of the descendants that update a supernode next.
    head: Vec<usize>,
    link: Vec<usize>,
    /// Next unprocessed position in each supernode's row pattern.
    pos: Vec<usize>,
    /// Packed row tiles of a descendant (for [`update`]) or of the panel's
    /// factored columns (for [`dense_panel`]).
    tiles: Vec<f64>,
    /// The buffer of [`pack_for_solves`] (the calling thread's only).
    pack: Vec<T>,
}

impl<T> Lists<T> {
    fn new(n: usize, ns: usize) -> Self {
        Self {
            map: vec![0; n],
            head: vec![NONE; ns],
            link: vec![NONE; ns],
            pos: vec![0; ns],
            tiles: Vec::new(),
            pack: Vec::new(),
        }
    }
}

/// Reusable buffers of the supernodal factorisation: the calling thread's
/// lists, and those of the other threads of a [`TreeSplit`] (made on first
/// use).
#[derive(Debug, Clone, Default)]
pub(crate) struct SuperWork<T> {
    main: Lists<T>,
    helpers: Vec<Lists<T>>,
}

impl<T> SuperWork<T> {
    pub(crate) fn new(n: usize, ns: usize) -> Self {
        Self { main: Lists::new(n, ns), helpers: Vec::new() }
    }

    /// The packing buffer, which `pack_for_solves` reuses.
    fn pack(&mut self) -> &mut Vec<T> {
        &mut self.main.pack
    }
}

/// Left-looking supernodal factorisation. `values` holds the assembled
/// lower triangle of `P A Pᵀ` in the panel layout on entry, and `L` on
/// success, repacked for the solves (see [`pack_for_solves`]).
/// `perm` maps a failing pivot back to the original numbering.
///
/// With a `split`, its groups of subtrees are factored at once, one thread
/// each, then its top on this thread. A supernode's panel only takes updates
/// from its descendants, which lie in its own subtree, so the groups touch
/// disjoint panels; the top then takes the updates of every group. The
/// updates reach a top panel in another order than on one thread, so the
/// factor agrees with one thread's to rounding, not bit for bit.
///
/// # Errors
///
/// [`CholeskyError::NonPositivePivot`] (original numbering); `values` then
/// holds no factor.
pub(crate) fn factorize<T: Scalar>(
    sn: &Supernodes,
    values: &mut Vec<T>,
    work: &mut SuperWork<T>,
    perm: &[usize],
    split: Option<&TreeSplit>,
) -> Result<(), CholeskyError> {
    match split {
        None => {
            work.main.head.fill(NONE);
            isa::run(Panels { sn, values, base: 0, supernodes: 0..sn.len(), lists: &mut work.main, perm })?;
        }
        Some(split) => factorize_split(sn, values, work, perm, split)?,
    }
    pack_for_solves(sn, values, work.pack());
    Ok(())
}

/// [`factorize`] with a split: the groups at once, then the top.
fn factorize_split<T: Scalar>(
    sn: &Supernodes,
    values: &mut [T],
    work: &mut SuperWork<T>,
    perm: &[usize],
    split: &TreeSplit,
) -> Result<(), CholeskyError> {
    let (n, ns) = (sn.start[sn.len()], sn.len());
    let groups = split.groups.len();
    work.helpers.resize_with(groups.saturating_sub(1), || Lists::new(n, ns));
    // Every subtree's panels as a slice of its own, dealt to its group.
    let mut ranges: Vec<(usize, std::ops::Range<usize>)> =
        split.groups.iter().enumerate().flat_map(|(g, rs)| rs.iter().map(move |r| (g, r.clone()))).collect();
    ranges.sort_by_key(|(_, r)| r.start);
    let mut slices: Vec<Vec<(std::ops::Range<usize>, &mut [T])>> = (0..groups).map(|_| Vec::new()).collect();
    let mut rest = &mut *values;
    let mut at = 0;
    for (g, r) in ranges {
        let (_, tail) = rest.split_at_mut(sn.valptr[r.start] - at);
        let (mine, tail) = tail.split_at_mut(sn.valptr[r.end] - sn.valptr[r.start]);
        rest = tail;
        at = sn.valptr[r.end];
        slices[g].push((r, mine));
    }
    let lists = std::iter::once(&mut work.main).chain(work.helpers.iter_mut());
    let results: Vec<std::sync::Mutex<Result<(), CholeskyError>>> =
        (0..groups).map(|_| std::sync::Mutex::new(Ok(()))).collect();
    crate::threads::run_parts(slices.into_iter().zip(lists), |g, (subtrees, lists)| {
        lists.head.fill(NONE);
        let mut result = Ok(());
        for (supernodes, panels) in subtrees {
            let base = sn.valptr[supernodes.start];
            result = isa::run(Panels { sn, values: panels, base, supernodes, lists: &mut *lists, perm });
            if result.is_err() {
                break;
            }
        }
        *results[g].lock().unwrap_or_else(std::sync::PoisonError::into_inner) = result;
    });
    for result in results {
        result.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner)?;
    }
    // The other groups' lists join the calling thread's: their supernodes'
    // positions and links, and their lists of the top's supernodes (the only
    // ones still pending) in front of the lists there.
    let SuperWork { main, helpers } = work;
    for (lists, subtrees) in helpers.iter().zip(&split.groups[1..]) {
        for d in subtrees.iter().flat_map(Clone::clone) {
            main.link[d] = lists.link[d];
            main.pos[d] = lists.pos[d];
        }
        for &t in &split.top {
            let first = lists.head[t];
            if first == NONE {
                continue;
            }
            let mut last = first;
            while main.link[last] != NONE {
                last = main.link[last];
            }
            main.link[last] = main.head[t];
            main.head[t] = first;
        }
    }
    for &s in &split.top {
        isa::run(Panels { sn, values: &mut *values, base: 0, supernodes: s..s + 1, lists: &mut *main, perm })?;
    }
    Ok(())
}

/// The factorisation of some supernodes in the panel layout, as a
/// [`Kernel`] (so that it and its kernels are compiled into both builds).
/// `values` holds the panels from `base` on (in the panel numbering of
/// [`Supernodes::valptr`]); the supernodes' descendants are done or among
/// them, in increasing order, and their pending updates are in `lists`.
struct Panels<'a, T> {
    sn: &'a Supernodes,
    values: &'a mut [T],
    base: usize,
    supernodes: std::ops::Range<usize>,
    lists: &'a mut Lists<T>,
    perm: &'a [usize],
}

impl<T: Scalar> Kernel for Panels<'_, T> {
    type Output = Result<(), CholeskyError>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        let Self { sn, values, base, supernodes, lists, perm } = self;
        for s in supernodes {
            factor_supernode(sn, values, base, s, lists, perm)?;
        }
        Ok(())
    }
}

/// Supernode `s`: the updates of its descendants, the dense factorisation
/// of its panel, and its link to the next supernode it updates.
#[inline(always)]
fn factor_supernode<T: Scalar>(
    sn: &Supernodes,
    values: &mut [T],
    base: usize,
    s: usize,
    lists: &mut Lists<T>,
    perm: &[usize],
) -> Result<(), CholeskyError> {
    let Lists { map, head, link, pos, tiles, .. } = lists;
    let (f, l) = (sn.start[s], sn.start[s + 1]);
    let k = l - f;
    let srows = &sn.rows[sn.rowptr[s]..sn.rowptr[s + 1]];
    let m = srows.len();
    for (idx, &r) in srows.iter().enumerate() {
        map[r as usize] = idx;
    }
    // Updates from the descendants whose next rows fall in s.
    let (done, rest) = values.split_at_mut(sn.valptr[s] - base);
    let panel = &mut rest[..m * k];
    let mut d = head[s];
    head[s] = NONE;
    while d != NONE {
        let next_d = link[d];
        let drows = &sn.rows[sn.rowptr[d]..sn.rowptr[d + 1]];
        let md = drows.len();
        let kd = sn.start[d + 1] - sn.start[d];
        let p0 = pos[d];
        #[allow(clippy::cast_possible_truncation)]
        let p1 = p0 + drows[p0..].partition_point(|&r| (r as usize) < l);
        let dpanel = &done[sn.valptr[d] - base..sn.valptr[d] - base + md * kd];
        update(dpanel, md, kd, p0, p1, drows, map, f, m, panel, tiles);
        pos[d] = p1;
        if p1 < md {
            let t = sn.of_col[drows[p1] as usize] as usize;
            link[d] = head[t];
            head[t] = d;
        }
        d = next_d;
    }
    // Dense factorisation of the panel.
    dense_panel(panel, m, k, tiles).map_err(|j| CholeskyError::NonPositivePivot { index: perm[f + j] })?;
    pos[s] = k;
    if k < m {
        let t = sn.of_col[srows[k] as usize] as usize;
        link[s] = head[t];
        head[t] = s;
    }
    Ok(())
}
