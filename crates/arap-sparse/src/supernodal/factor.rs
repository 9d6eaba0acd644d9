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

use super::dense::{chunk_sums, chunk_sums_offset, dense_panel, factor_columns, make_room, update};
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
    /// The stored tile sums of [`shared_dense_panel`] (the calling
    /// thread's only).
    sums: Vec<f64>,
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
            sums: Vec::new(),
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
    // The top on this thread, a large supernode's work shared with a
    // second one (the groups' threads are done).
    let mut spare = helpers.first_mut().map(|lists| &mut lists.tiles);
    for &s in &split.top {
        let (k, m) = ((sn.start[s + 1] - sn.start[s]) as u64, (sn.rowptr[s + 1] - sn.rowptr[s]) as u64);
        match spare.as_deref_mut() {
            Some(tiles) if k * m * m >= split.shared_top_work => factor_shared(sn, values, s, main, tiles, perm)?,
            _ => isa::run(Panels { sn, values: &mut *values, base: 0, supernodes: s..s + 1, lists: &mut *main, perm })?,
        }
    }
    Ok(())
}

/// Top supernode `s` (panels from 0 on) as [`factor_supernode`] factors
/// it, on this thread and another: the updates of its descendants shared
/// out by columns of its panel (both threads walk the same descendants in
/// the same order, each writing its own columns, so every entry takes the
/// same subtractions in the same order), then its dense factorisation by
/// [`shared_dense_panel`] for a panel of two rounds or more. The factor is
/// the same, bit for bit, as with the top on one thread. `spare` is the
/// other thread's tile buffer.
fn factor_shared<T: Scalar>(
    sn: &Supernodes,
    values: &mut [T],
    s: usize,
    lists: &mut Lists<T>,
    spare: &mut Vec<f64>,
    perm: &[usize],
) -> Result<(), CholeskyError> {
    let Lists { map, head, link, pos, tiles, sums, .. } = lists;
    let (f, l) = (sn.start[s], sn.start[s + 1]);
    let k = l - f;
    let srows = &sn.rows[sn.rowptr[s]..sn.rowptr[s + 1]];
    let m = srows.len();
    for (idx, &r) in srows.iter().enumerate() {
        map[r as usize] = idx;
    }
    // The descendants in their list's order, each with its first row in s,
    // moved on to the next supernode it updates (as `factor_supernode` does).
    let mut updates = Vec::new();
    let mut d = head[s];
    head[s] = NONE;
    while d != NONE {
        let next_d = link[d];
        let drows = &sn.rows[sn.rowptr[d]..sn.rowptr[d + 1]];
        let p0 = pos[d];
        #[allow(clippy::cast_possible_truncation)]
        let p1 = p0 + drows[p0..].partition_point(|&r| (r as usize) < l);
        updates.push((d, p0));
        pos[d] = p1;
        if p1 < drows.len() {
            let t = sn.of_col[drows[p1] as usize] as usize;
            link[d] = head[t];
            head[t] = d;
        }
        d = next_d;
    }
    let (done, rest) = values.split_at_mut(sn.valptr[s]);
    let panel = &mut rest[..m * k];
    let c = balanced_columns(m, k);
    let (left, right) = panel.split_at_mut(c * m);
    let (done, map, updates) = (&*done, &*map, updates.as_slice());
    let parts = [(left, f..f + c, &mut *tiles), (right, f + c..l, spare)];
    crate::threads::run_parts(parts, |_, (target, columns, tiles)| {
        isa::run(ColumnUpdates { sn, done, updates, map, columns, m, target, tiles });
    });
    let factored = if k >= 2 * SHARED_CHUNK {
        shared_dense_panel::<T>(panel, m, k, tiles, sums)
    } else {
        isa::run(DensePanel { panel, m, k, tiles })
    };
    factored.map_err(|j| CholeskyError::NonPositivePivot { index: perm[f + j] })?;
    pos[s] = k;
    if k < m {
        let t = sn.of_col[srows[k] as usize] as usize;
        link[s] = head[t];
        head[t] = s;
    }
    Ok(())
}

/// Columns per round of [`shared_dense_panel`]: each round's own columns
/// are factored on one thread (about `1.5 SHARED_CHUNK / k` of the work of
/// a square panel), and each round starts a thread.
const SHARED_CHUNK: usize = 64;

/// [`dense_panel`] in rounds of [`SHARED_CHUNK`] columns, each round's sums
/// over the columns before it (the bulk of its updates) shared out by
/// blocks between this thread and another, then its columns factored here
/// continuing those sums: the same bits as [`dense_panel`].
fn shared_dense_panel<T: Scalar>(
    panel: &mut [T],
    m: usize,
    k: usize,
    packed: &mut Vec<f64>,
    sums: &mut Vec<f64>,
) -> Result<(), usize> {
    make_room::<T>(packed, m, k);
    for c0 in (0..k).step_by(SHARED_CHUNK) {
        let c1 = (c0 + SHARED_CHUNK).min(k);
        if c0 > 0 {
            let blocks = (c1 - c0).div_ceil(4);
            let (mid, end) = (c0 + 4 * (blocks / 2), c0 + 4 * blocks);
            sums.resize(chunk_sums_offset(m, c0, end), 0.0);
            let (first, second) = sums.split_at_mut(chunk_sums_offset(m, c0, mid));
            let packed = &*packed;
            crate::threads::run_parts([(c0..mid, first), (mid..c1, second)], |_, (blocks, out)| {
                isa::run(ChunkSums::<T> { packed, k, m, c0, blocks, out, scalar: std::marker::PhantomData });
            });
        }
        let sums = (c0 > 0).then_some(sums.as_slice());
        isa::run(FactorColumns { panel: &mut *panel, m, k, packed: packed.as_mut_slice(), columns: c0..c1, sums })?;
    }
    Ok(())
}

/// [`chunk_sums`] as a [`Kernel`].
struct ChunkSums<'a, T> {
    packed: &'a [f64],
    k: usize,
    m: usize,
    c0: usize,
    blocks: std::ops::Range<usize>,
    out: &'a mut [f64],
    scalar: std::marker::PhantomData<T>,
}

impl<T: Scalar> Kernel for ChunkSums<'_, T> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        chunk_sums::<T>(self.packed, self.k, self.m, self.c0, self.blocks, self.out);
    }
}

/// [`factor_columns`] as a [`Kernel`].
struct FactorColumns<'a, T> {
    panel: &'a mut [T],
    m: usize,
    k: usize,
    packed: &'a mut [f64],
    columns: std::ops::Range<usize>,
    sums: Option<&'a [f64]>,
}

impl<T: Scalar> Kernel for FactorColumns<'_, T> {
    type Output = Result<(), usize>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        factor_columns(self.panel, self.m, self.k, self.packed, self.columns, self.sums)
    }
}

/// Where to cut the `k` columns of an `m`-row panel so that both sides
/// take about the same updates: column `j` takes about `m - j` rows of
/// each descendant, so the cut `c` solves `c m - c² / 2 = (k m - k² / 2) / 2`.
fn balanced_columns(m: usize, k: usize) -> usize {
    let (m, kf) = (m as f64, k as f64);
    let half = (kf * m - kf * kf / 2.0) / 2.0;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let c = (m - (m * m - 2.0 * half).max(0.0).sqrt()).round() as usize;
    c.clamp(1, k.saturating_sub(1).max(1))
}

/// The updates of a supernode's descendants `(d, first row in it)` to
/// the columns `columns` of its panel (`target`: those columns, `m` rows
/// each), as a [`Kernel`].
struct ColumnUpdates<'a, T> {
    sn: &'a Supernodes,
    done: &'a [T],
    updates: &'a [(usize, usize)],
    map: &'a [usize],
    columns: std::ops::Range<usize>,
    m: usize,
    target: &'a mut [T],
    tiles: &'a mut Vec<f64>,
}

impl<T: Scalar> Kernel for ColumnUpdates<'_, T> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self { sn, done, updates, map, columns, m, target, tiles } = self;
        for &(d, p0) in updates {
            let drows = &sn.rows[sn.rowptr[d]..sn.rowptr[d + 1]];
            let (md, kd) = (drows.len(), sn.start[d + 1] - sn.start[d]);
            let below = &drows[p0..];
            let pa = p0 + below.partition_point(|&r| (r as usize) < columns.start);
            let pb = p0 + below.partition_point(|&r| (r as usize) < columns.end);
            if pa < pb {
                let dpanel = &done[sn.valptr[d]..sn.valptr[d] + md * kd];
                update(dpanel, md, kd, pa, pb, drows, map, columns.start, m, target, tiles);
            }
        }
    }
}

/// [`dense_panel`] as a [`Kernel`].
struct DensePanel<'a, T> {
    panel: &'a mut [T],
    m: usize,
    k: usize,
    tiles: &'a mut Vec<f64>,
}

impl<T: Scalar> Kernel for DensePanel<'_, T> {
    type Output = Result<(), usize>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        dense_panel(self.panel, self.m, self.k, self.tiles)
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::supernodal::dense::tests::definite;
    use nalgebra::Complex;

    fn bits<T: Scalar>(values: &[T]) -> Vec<(u64, u64)> {
        values.iter().map(|v| (v.re().to_bits(), v.im().to_bits())).collect()
    }

    /// The panel factorisation in rounds, its sums shared out between two
    /// threads, gives the bits of the one-thread [`dense_panel`], and stops
    /// at the same failing pivot.
    fn shared_panel_is_bit_for_bit<T: Scalar>() {
        for (m, k) in [(128, 128), (300, 203), (257, 257), (411, 130)] {
            let panel: Vec<T> = definite::<T>(m, (m + 7 * k) as u64)[..m * k].to_vec();
            let (mut alone, mut shared) = (panel.clone(), panel.clone());
            let (mut packed, mut sums) = (Vec::new(), Vec::new());
            isa::run(DensePanel { panel: &mut alone, m, k, tiles: &mut packed }).expect("definite");
            let mut packed = Vec::new();
            shared_dense_panel(&mut shared, m, k, &mut packed, &mut sums).expect("definite");
            assert!(bits(&alone) == bits(&shared), "{m} x {k}: the shared panel differs");
            // A pivot made negative in a later round fails there in both.
            let j = (2 * SHARED_CHUNK + 22).min(k - 1);
            let mut bad = panel.clone();
            bad[j * m + j] = T::from_re(-1e9);
            let mut packed = Vec::new();
            let want = isa::run(DensePanel { panel: &mut bad.clone(), m, k, tiles: &mut packed });
            assert_eq!(want, Err(j));
            assert_eq!(shared_dense_panel(&mut bad, m, k, &mut packed, &mut sums), want, "{m} x {k}");
        }
    }

    #[test]
    fn the_panel_factorisation_shared_in_rounds_gives_the_same_bits() {
        shared_panel_is_bit_for_bit::<f64>();
        shared_panel_is_bit_for_bit::<Complex<f64>>();
    }
}
