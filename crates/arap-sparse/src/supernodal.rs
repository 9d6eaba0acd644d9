//! Supernodal layout, factorisation and solves.
//!
//! Consecutive columns of `L` whose patterns nest (`parent(j) = j + 1` and
//! `pattern(j) = {j} ∪ pattern(j + 1)`) form a *fundamental supernode*: a
//! dense trapezoid that can be stored as one column-major `m x k` panel with
//! a single list of `m` row indices (the `k` columns themselves first). On
//! mesh matrices the supernodes near the root of the elimination tree (the
//! separators) are tens to hundreds of columns wide.
//!
//! *Relaxed amalgamation* (the rules of CHOLMOD) then merges a supernode
//! into its parent when the explicit zeros this adds are few, since wider
//! panels make the dense kernels faster.
//!
//! The numeric factorisation is *left-looking*: for each supernode `s`, the
//! columns of `P A Pᵀ` are scattered into its panel, every earlier supernode
//! `d` with rows in the columns of `s` subtracts its contribution
//! `L_d[rows ≥ first(s)] · L_d[rows in s]ᵀ` (a small dense product, computed
//! in 4 x 4 register tiles and scattered through a relative row map), and
//! the panel is factored densely: Cholesky of the `k x k` diagonal block, a
//! triangular solve for the rows below. The descendants that update `s` are
//! found through linked lists, one per supernode, of the descendants whose
//! next unprocessed row falls in it (as in CHOLMOD and Ng & Peyton, 1993).
//!
//! The solves read each panel once per substitution: 8 bytes per entry plus
//! one `u32` row index per panel row (not per entry), which is what makes
//! them fast: a solve is bound by the memory bandwidth of streaming `L`.

use super::CholeskyError;
#[cfg(target_arch = "x86_64")]
use super::isa;
use super::prefetch::Lookahead;
use super::scalar::Scalar;
use super::symbolic::{NONE, tree_reach};

/// Supernodes of `L`: the column ranges, the shared row patterns and the
/// positions of the dense panels.
#[derive(Debug, Clone)]
pub(super) struct Supernodes {
    /// First column of each supernode, plus `n` at the end.
    pub(super) start: Vec<usize>,
    /// Row pattern of supernode `s`: `rows[rowptr[s]..rowptr[s + 1]]`, the
    /// supernode's own columns first, then the rows below, increasing.
    pub(super) rowptr: Vec<usize>,
    pub(super) rows: Vec<u32>,
    /// The `m x k` column-major panel of supernode `s` starts at
    /// `valptr[s]` in the values (the upper part of its diagonal block is
    /// stored but unused).
    pub(super) valptr: Vec<usize>,
    /// After the factorisation the panels are repacked for the solves (see
    /// [`pack_for_solves`]): supernode `s` then starts at `packed[s]`.
    pub(super) packed: Vec<usize>,
    /// Supernode of each column.
    pub(super) of_col: Vec<u32>,
    /// For every slot of the upper triangle of `C` (see the symbolic
    /// analysis), its position in the panel values.
    pub(super) c_to_panel: Vec<usize>,
}

impl Supernodes {
    /// Number of supernodes.
    pub(super) fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Number of stored values (panels, zeros included).
    pub(super) fn values_len(&self) -> usize {
        self.valptr[self.len()]
    }

    /// Find the supernodes of the factor with column pointers `l_colptr`,
    /// row indices `l_rowidx` and elimination tree `parent`, merge them by
    /// relaxed amalgamation, and map the slots of the upper triangle of `C`
    /// (`c_colptr`, `c_rowidx`) to panel positions.
    pub(super) fn new(
        parent: &[usize],
        l_colptr: &[usize],
        l_rowidx: &[usize],
        c_colptr: &[usize],
        c_rowidx: &[usize],
    ) -> Self {
        let n = parent.len();
        assert!(u32::try_from(n).is_ok(), "the supernodal factor supports at most 2^32 - 1 unknowns");
        let count = |j: usize| l_colptr[j + 1] - l_colptr[j];
        // Fundamental supernodes (without the single-child condition, which
        // only matters for the tree shape, not for nesting patterns).
        let mut fstart = vec![0usize];
        for j in 1..n {
            if !(parent[j - 1] == j && count(j - 1) == count(j) + 1) {
                fstart.push(j);
            }
        }
        if n > 0 {
            fstart.push(n);
        }
        let nf = fstart.len().saturating_sub(1);
        let mut fof = vec![0usize; n];
        for s in 0..nf {
            fof[fstart[s]..fstart[s + 1]].fill(s);
        }
        // Relaxed amalgamation, from the root down: merge supernode s into
        // the group starting at s + 1 when s + 1 is its parent and the
        // merged panel has few explicit zeros.
        // Per group (indexed by its first supernode): columns, rows below,
        // real entries.
        let mut cols = vec![0usize; nf];
        let mut below = vec![0usize; nf];
        let mut real = vec![0usize; nf];
        for s in 0..nf {
            let (f, l) = (fstart[s], fstart[s + 1]);
            cols[s] = l - f;
            below[s] = count(l - 1) - 1;
            real[s] = (f..l).map(count).sum();
        }
        let mut merged_into_next = vec![false; nf];
        for s in (0..nf.saturating_sub(1)).rev() {
            let last = fstart[s + 1] - 1;
            let sparent = if parent[last] == NONE { NONE } else { fof[parent[last]] };
            if sparent != s + 1 {
                continue;
            }
            let g = s + 1; // a group always starts at its lowest supernode
            let k = cols[s] + cols[g];
            let m = k + below[g];
            let stored = k * m - k * (k - 1) / 2;
            let nz = real[s] + real[g];
            #[allow(clippy::cast_precision_loss)]
            let z = (stored - nz) as f64 / stored as f64;
            let merge = k <= 4 || (k <= 16 && z < 0.8) || (k <= 48 && z < 0.1) || z < 0.05;
            if merge {
                merged_into_next[s] = true;
                cols[s] = k;
                below[s] = below[g];
                real[s] = nz;
            }
        }
        let mut start = Vec::with_capacity(nf + 1);
        for s in 0..nf {
            if s == 0 || !merged_into_next[s - 1] {
                start.push(fstart[s]);
            }
        }
        start.push(n);
        if n == 0 {
            start = vec![0];
        }
        let ns = start.len() - 1;
        let mut of_col = vec![0u32; n];
        let mut rowptr = vec![0usize; ns + 1];
        let mut valptr = vec![0usize; ns + 1];
        let mut packed = vec![0usize; ns + 1];
        for s in 0..ns {
            let (f, l) = (start[s], start[s + 1]);
            #[allow(clippy::cast_possible_truncation)]
            of_col[f..l].fill(s as u32);
            let m = (l - f) + count(l - 1) - 1;
            rowptr[s + 1] = rowptr[s] + m;
            valptr[s + 1] = valptr[s] + m * (l - f);
            packed[s + 1] = packed[s] + trapezoid(m, l - f);
        }
        let mut rows = Vec::with_capacity(rowptr[ns]);
        for s in 0..ns {
            let (f, l) = (start[s], start[s + 1]);
            #[allow(clippy::cast_possible_truncation)]
            rows.extend((f..l).map(|r| r as u32));
            #[allow(clippy::cast_possible_truncation)]
            rows.extend(l_rowidx[l_colptr[l - 1] + 1..l_colptr[l]].iter().map(|&r| r as u32));
        }
        // Upper slot (row i <= col k) of C is the lower entry (k, i): column
        // i of supernode of_col[i], at the position of row k in its pattern.
        let mut c_to_panel = vec![0usize; c_rowidx.len()];
        for k in 0..n {
            for slot in c_colptr[k]..c_colptr[k + 1] {
                let i = c_rowidx[slot];
                let s = of_col[i] as usize;
                let (f, l) = (start[s], start[s + 1]);
                let m = rowptr[s + 1] - rowptr[s];
                let pos = if k < l {
                    k - f
                } else {
                    let below = &rows[rowptr[s] + (l - f)..rowptr[s + 1]];
                    #[allow(clippy::cast_possible_truncation)]
                    let at = below.binary_search(&(k as u32)).expect("C's pattern lies inside L's");
                    (l - f) + at
                };
                c_to_panel[slot] = valptr[s] + (i - f) * m + pos;
            }
        }
        Self { start, rowptr, rows, valptr, packed, of_col, c_to_panel }
    }
}

/// Values of an `m x k` panel's lower trapezoid (the diagonal block's lower
/// triangle and the rows below).
fn trapezoid(m: usize, k: usize) -> usize {
    k * m - k * (k.max(1) - 1) / 2
}

/// Offset, in a supernode's packed values, of its column group starting at
/// column `j0` (`k` columns, `nb` rows below): the triangle columns of the
/// groups before it, `Σ_{j < j0} (k - j)`, and their blocks below, `nb j0`.
#[inline(always)]
fn group_offset(k: usize, nb: usize, j0: usize) -> usize {
    j0 * k - j0 * (j0.max(1) - 1) / 2 + nb * j0
}

/// Repacks factored panels, in place, into the layout of the solves: per
/// supernode, per group of (up to) 4 columns `j0..j0 + w`, first the
/// group's `w x w` lower triangle column by column (the diagonal entries
/// replaced by their reciprocals, so that the solves multiply instead of
/// divide), then every row after it, `j0 + w..m` (the rest of the diagonal
/// block and the rows below alike), as rows of `w` values. The upper
/// triangles of the diagonal blocks are dropped, and each group's rows
/// become one contiguous stream with one list of row indices (the tail of
/// the supernode's pattern), so that a substitution passes over them in a
/// single loop per group. `values` shrinks to `sn.packed[ns]`.
pub(super) fn pack_for_solves<T: Scalar>(sn: &Supernodes, values: &mut Vec<T>, group: &mut Vec<T>) {
    for s in 0..sn.len() {
        let k = sn.start[s + 1] - sn.start[s];
        let m = sn.rowptr[s + 1] - sn.rowptr[s];
        let nb = m - k;
        let (from, to) = (sn.valptr[s], sn.packed[s]);
        for j0 in (0..k).step_by(4) {
            let w = (k - j0).min(4);
            // The group's packed values never reach past its own panel
            // columns (they are fewer and start no later), so copying the
            // columns out first makes the move safe.
            group.clear();
            group.extend_from_slice(&values[from + j0 * m..from + (j0 + w) * m]);
            let mut at = to + group_offset(k, nb, j0);
            for q in 0..w {
                let j = j0 + q;
                values[at..at + w - q].copy_from_slice(&group[q * m + j..q * m + j0 + w]);
                // The solves multiply by the diagonal's reciprocal.
                values[at] = T::from_re(1.0 / values[at].re());
                at += w - q;
            }
            for i in j0 + w..m {
                for q in 0..w {
                    values[at] = group[q * m + i];
                    at += 1;
                }
            }
        }
    }
    values.truncate(sn.packed[sn.len()]);
}

/// Reusable buffers of the supernodal factorisation.
#[derive(Debug, Clone, Default)]
pub(super) struct SuperWork<T> {
    /// Relative position of a row in the current supernode's pattern.
    map: Vec<usize>,
    /// Linked lists of the descendants that update a supernode next.
    head: Vec<usize>,
    link: Vec<usize>,
    /// Next unprocessed position in each supernode's row pattern.
    pos: Vec<usize>,
    /// Packed rows of a descendant for the update kernel.
    pack: Vec<T>,
}

impl<T> SuperWork<T> {
    pub(super) fn new(n: usize, ns: usize) -> Self {
        Self { map: vec![0; n], head: vec![NONE; ns], link: vec![NONE; ns], pos: vec![0; ns], pack: Vec::new() }
    }
}

/// Left-looking supernodal factorisation. `values` holds the assembled
/// lower triangle of `P A Pᵀ` in the panel layout on entry, and `L` on
/// success, repacked for the solves (see [`pack_for_solves`]).
/// `perm` maps a failing pivot back to the original numbering.
pub(super) fn factorize<T: Scalar>(
    sn: &Supernodes,
    values: &mut Vec<T>,
    work: &mut SuperWork<T>,
    perm: &[usize],
) -> Result<(), CholeskyError> {
    #[cfg(target_arch = "x86_64")]
    let factored = if isa::wide_vectors() {
        // SAFETY: the processor has AVX2 and FMA (just checked), all that
        // `factorize_panels_wide` needs beyond the baseline.
        #[allow(unsafe_code)]
        unsafe {
            factorize_panels_wide(sn, values, work, perm)
        }
    } else {
        factorize_panels(sn, values, work, perm)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let factored = factorize_panels(sn, values, work, perm);
    factored?;
    pack_for_solves(sn, values, &mut work.pack);
    Ok(())
}

/// [`factorize_panels`] compiled for AVX2 and FMA (see [`isa`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn factorize_panels_wide<T: Scalar>(
    sn: &Supernodes,
    values: &mut [T],
    work: &mut SuperWork<T>,
    perm: &[usize],
) -> Result<(), CholeskyError> {
    factorize_panels(sn, values, work, perm)
}

/// The factorisation itself, in the panel layout (inlined into both
/// builds, with its kernels).
#[inline(always)]
fn factorize_panels<T: Scalar>(
    sn: &Supernodes,
    values: &mut [T],
    work: &mut SuperWork<T>,
    perm: &[usize],
) -> Result<(), CholeskyError> {
    let ns = sn.len();
    let SuperWork { map, head, link, pos, pack } = work;
    head.fill(NONE);
    for s in 0..ns {
        let (f, l) = (sn.start[s], sn.start[s + 1]);
        let k = l - f;
        let srows = &sn.rows[sn.rowptr[s]..sn.rowptr[s + 1]];
        let m = srows.len();
        for (idx, &r) in srows.iter().enumerate() {
            map[r as usize] = idx;
        }
        // Updates from the descendants whose next rows fall in s.
        let (done, rest) = values.split_at_mut(sn.valptr[s]);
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
            let dpanel = &done[sn.valptr[d]..sn.valptr[d] + md * kd];
            update(dpanel, md, kd, p0, p1, drows, map, f, m, panel, pack);
            pos[d] = p1;
            if p1 < md {
                let t = sn.of_col[drows[p1] as usize] as usize;
                link[d] = head[t];
                head[t] = d;
            }
            d = next_d;
        }
        // Dense factorisation of the panel.
        dense_panel(panel, m, k).map_err(|j| CholeskyError::NonPositivePivot { index: perm[f + j] })?;
        pos[s] = k;
        if k < m {
            let t = sn.of_col[srows[k] as usize] as usize;
            link[s] = head[t];
            head[t] = s;
        }
    }
    Ok(())
}

/// Subtract `L_d[p0.., :] · L_d[p0..p1, :]ᵀ` (lower part) from the target
/// panel: row `drows[p0 + i]`, column `drows[p0 + j] - f` of the target is at
/// `map[row] + col * m`.
///
/// The rows `p0..` of `L_d` are first packed in tiles of 4 rows, `p` major
/// (`pack[(t * kd + p) * 4 + ii] = L_d[p0 + 4 t + ii, p]`, zero padded), so
/// that the 4 x 4 register tiles of the product read two contiguous streams.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn update<T: Scalar>(
    dpanel: &[T],
    md: usize,
    kd: usize,
    p0: usize,
    p1: usize,
    drows: &[u32],
    map: &[usize],
    f: usize,
    m: usize,
    target: &mut [T],
    pack: &mut Vec<T>,
) {
    let r = md - p0; // rows of the product
    let c = p1 - p0; // columns of the product
    let row_at = |i: usize| map[drows[p0 + i] as usize];
    let col_at = |j: usize| (drows[p0 + j] as usize - f) * m;
    if c <= 4 {
        // One column tile: every row of L_d is used once, packing would
        // only copy. Read the columns in place.
        let cols: [usize; 4] = std::array::from_fn(|jj| if jj < c { col_at(jj) } else { 0 });
        let mut i = 0;
        while i < r {
            let iw = (r - i).min(4);
            let mut acc = [[T::default(); 4]; 4];
            if iw == 4 && c == 4 {
                for p in 0..kd {
                    let col = &dpanel[p0 + p * md..p0 + p * md + r];
                    let av = [col[i], col[i + 1], col[i + 2], col[i + 3]];
                    let bv = [col[0].conj(), col[1].conj(), col[2].conj(), col[3].conj()];
                    for (jj, accj) in acc.iter_mut().enumerate() {
                        for ii in 0..4 {
                            accj[ii] += av[ii] * bv[jj];
                        }
                    }
                }
            } else {
                for p in 0..kd {
                    let col = &dpanel[p0 + p * md..p0 + p * md + r];
                    for (jj, accj) in acc.iter_mut().enumerate().take(c) {
                        for ii in 0..iw {
                            accj[ii] += col[i + ii] * col[jj].conj();
                        }
                    }
                }
            }
            for (jj, accj) in acc.iter().enumerate().take(c) {
                for (ii, &v) in accj.iter().enumerate().take(iw) {
                    if i + ii >= jj {
                        target[row_at(i + ii) + cols[jj]] -= v;
                    }
                }
            }
            i += iw;
        }
        return;
    }
    let tiles = r.div_ceil(4);
    pack.clear();
    pack.resize(tiles * kd * 4, T::default());
    for p in 0..kd {
        let col = &dpanel[p0 + p * md..p0 + p * md + r];
        for (i, &v) in col.iter().enumerate() {
            pack[((i / 4) * kd + p) * 4 + i % 4] = v;
        }
    }
    for tj in 0..c.div_ceil(4) {
        let j = 4 * tj;
        let jw = (c - j).min(4);
        let b = &pack[tj * kd * 4..(tj + 1) * kd * 4];
        let cols: [usize; 4] = std::array::from_fn(|jj| if jj < jw { col_at(j + jj) } else { 0 });
        // Row tiles from the diagonal tile down.
        for ti in tj..tiles {
            let i = 4 * ti;
            let iw = (r - i).min(4);
            let a = &pack[ti * kd * 4..(ti + 1) * kd * 4];
            let mut acc = [[T::default(); 4]; 4];
            for (av, bv) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
                for (jj, accj) in acc.iter_mut().enumerate() {
                    let bj = bv[jj].conj();
                    for ii in 0..4 {
                        accj[ii] += av[ii] * bj;
                    }
                }
            }
            for (jj, accj) in acc.iter().enumerate().take(jw) {
                for (ii, &v) in accj.iter().enumerate().take(iw) {
                    if i + ii >= j + jj {
                        target[row_at(i + ii) + cols[jj]] -= v;
                    }
                }
            }
        }
    }
}

/// Dense Cholesky of the `k x k` diagonal block of the column-major `m x k`
/// panel and triangular solve of the `m - k` rows below, in place. Blocked
/// left-looking: each block of 4 columns first subtracts the contribution
/// of all columns left of it (4 x 4 register tiles, every loaded value used
/// 4 times), then is factored column by column. On a non-positive pivot
/// returns its column in the panel.
#[inline(always)]
fn dense_panel<T: Scalar>(panel: &mut [T], m: usize, k: usize) -> Result<(), usize> {
    let mut jb = 0;
    while jb < k {
        let w = (k - jb).min(4);
        let (left, right) = panel.split_at_mut(jb * m);
        let block = &mut right[..w * m];
        if jb > 0 {
            block_update(left, block, m, jb, w);
        }
        for q in 0..w {
            let j = jb + q;
            let (done, rest) = block.split_at_mut((q + 1) * m);
            let colj = &mut done[q * m..];
            // The diagonal of a Hermitian matrix is real: its imaginary
            // part is rounding and is dropped.
            let d = colj[j].re();
            if d <= 0.0 || !d.is_finite() {
                return Err(j);
            }
            let ljj = d.sqrt();
            colj[j] = T::from_re(ljj);
            let inv = 1.0 / ljj;
            for v in &mut colj[j + 1..] {
                *v = v.scale(inv);
            }
            for q2 in q + 1..w {
                let jj = jb + q2;
                let t = colj[jj].conj();
                let c = &mut rest[(q2 - q - 1) * m..(q2 - q) * m];
                for i in jj..m {
                    c[i] -= colj[i] * t;
                }
            }
        }
        jb += w;
    }
    Ok(())
}

/// `block[i, q] -= Σ_{p < jb} left[i, p] · left[jb + q, p]` for the rows
/// `i >= jb + q` of the `w <= 4` block columns (column-major, leading
/// dimension `m`; `left` holds the `jb` columns before the block).
#[inline(always)]
fn block_update<T: Scalar>(left: &[T], block: &mut [T], m: usize, jb: usize, w: usize) {
    let mut i = jb;
    while i < m {
        let iw = (m - i).min(4);
        let mut acc = [[T::default(); 4]; 4];
        if iw == 4 && w == 4 {
            for p in 0..jb {
                let col = &left[p * m..(p + 1) * m];
                let av = [col[i], col[i + 1], col[i + 2], col[i + 3]];
                let bv = [col[jb].conj(), col[jb + 1].conj(), col[jb + 2].conj(), col[jb + 3].conj()];
                for (q, accq) in acc.iter_mut().enumerate() {
                    for ii in 0..4 {
                        accq[ii] += av[ii] * bv[q];
                    }
                }
            }
        } else {
            for p in 0..jb {
                let col = &left[p * m..(p + 1) * m];
                for (q, accq) in acc.iter_mut().enumerate().take(w) {
                    for ii in 0..iw {
                        accq[ii] += col[i + ii] * col[jb + q].conj();
                    }
                }
            }
        }
        for (q, accq) in acc.iter().enumerate().take(w) {
            for (ii, &v) in accq.iter().enumerate().take(iw) {
                if i + ii >= jb + q {
                    block[q * m + i + ii] -= v;
                }
            }
        }
        i += iw;
    }
}

/// Forward and backward substitution with the supernodal factor on `nrhs`
/// interleaved right-hand sides (`y[i * nrhs + r]`). Right-hand sides are
/// processed in groups of up to 4 with kernels specialised on the group
/// size; every right-hand side goes through exactly the same operations
/// whatever the group, so results do not depend on `nrhs`.
pub(super) fn solve<T: Scalar>(sn: &Supernodes, values: &[T], y: &mut [T], nrhs: usize) {
    forward(sn, values, y, nrhs, 0..sn.len());
    backward(sn, values, y, nrhs, (0..sn.len()).rev());
}

/// Forward and backward substitution on one right-hand side (any field).
pub(super) fn solve_one<T: Scalar>(sn: &Supernodes, values: &[T], y: &mut [T]) {
    solve(sn, values, y, 1);
}

/// Forward then backward substitution on one right-hand side that is zero
/// outside the columns of the supernodes in `reach` (increasing): the
/// forward substitution only changes those (they are closed under taking
/// the parent), so it skips every other panel.
pub(super) fn solve_sparse<T: Scalar>(sn: &Supernodes, values: &[T], y: &mut [T], reach: &[usize]) {
    forward(sn, values, y, 1, reach.iter().copied());
    backward(sn, values, y, 1, (0..sn.len()).rev());
}

/// Runs `kernel::<T, R>` over `nrhs` interleaved right-hand sides in lane
/// groups of up to 4: the common counts with literal strides, so that the
/// row offsets are shifts (the kernels are inlined into each arm).
macro_rules! by_lane_groups {
    ($kernel:ident::<$t:ty>($sn:expr, $values:expr, $y:expr, $nrhs:expr, $supernodes:expr)) => {
        match $nrhs {
            1 => $kernel::<$t, 1>($sn, $values, $y, 1, 0, $supernodes),
            2 => $kernel::<$t, 2>($sn, $values, $y, 2, 0, $supernodes),
            3 => $kernel::<$t, 3>($sn, $values, $y, 3, 0, $supernodes),
            4 => $kernel::<$t, 4>($sn, $values, $y, 4, 0, $supernodes),
            nrhs => {
                for off in (0..nrhs).step_by(4) {
                    let it = $supernodes.clone();
                    match nrhs - off {
                        1 => $kernel::<$t, 1>($sn, $values, $y, nrhs, off, it),
                        2 => $kernel::<$t, 2>($sn, $values, $y, nrhs, off, it),
                        3 => $kernel::<$t, 3>($sn, $values, $y, nrhs, off, it),
                        _ => $kernel::<$t, 4>($sn, $values, $y, nrhs, off, it),
                    }
                }
            }
        }
    };
}

/// `L z = y` over the given supernodes (increasing; each after all of its
/// descendants that the right-hand side reaches), on `nrhs` interleaved
/// right-hand sides.
pub(super) fn forward<T: Scalar>(
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    nrhs: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    substitute(Pass::Forward, sn, values, y, nrhs, supernodes);
}

/// `Lᴴ w = z` over the given supernodes (decreasing; each after all of its
/// ancestors), on `nrhs` interleaved right-hand sides.
pub(super) fn backward<T: Scalar>(
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    nrhs: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    substitute(Pass::Backward, sn, values, y, nrhs, supernodes);
}

/// Which substitution [`substitute`] runs.
#[derive(Debug, Clone, Copy)]
enum Pass {
    Forward,
    Backward,
}

/// One substitution, in the build the processor runs best (see [`isa`]).
fn substitute<T: Scalar>(
    pass: Pass,
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    nrhs: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    #[cfg(target_arch = "x86_64")]
    if isa::wide_vectors() {
        // SAFETY: the processor has AVX2 and FMA (just checked), all that
        // `substitute_wide` needs beyond the baseline.
        #[allow(unsafe_code)]
        unsafe {
            substitute_wide(pass, sn, values, y, nrhs, supernodes);
        }
        return;
    }
    substitute_baseline(pass, sn, values, y, nrhs, supernodes);
}

/// The substitution kernels, inlined into each build.
#[inline(always)]
fn substitute_baseline<T: Scalar>(
    pass: Pass,
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    nrhs: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    match pass {
        Pass::Forward => by_lane_groups!(forward_group::<T>(sn, values, y, nrhs, supernodes)),
        Pass::Backward => by_lane_groups!(backward_group::<T>(sn, values, y, nrhs, supernodes)),
    }
}

/// [`substitute_baseline`] compiled for AVX2 and FMA (see [`isa`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn substitute_wide<T: Scalar>(
    pass: Pass,
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    nrhs: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    substitute_baseline(pass, sn, values, y, nrhs, supernodes);
}

/// The supernodes on the elimination-tree paths from the given (permuted)
/// columns to the root, increasing: where `L z = y` can be non-zero when `y`
/// is zero outside those columns (Gilbert & Peierls).
pub(super) fn reach(sn: &Supernodes, columns: impl Iterator<Item = usize>) -> Vec<usize> {
    tree_reach(sn.len(), columns.map(|column| sn.of_col[column] as usize), |k| supernode_parent(sn, k))
}

/// The parent of supernode `s` in the supernodal elimination tree, or
/// [`NONE`] for a root: the supernode of its first row below its columns
/// (every stored row of a panel is an ancestor of its columns, and the
/// smallest one is the parent of its last column).
pub(super) fn supernode_parent(sn: &Supernodes, s: usize) -> usize {
    let k = sn.start[s + 1] - sn.start[s];
    let (from, to) = (sn.rowptr[s], sn.rowptr[s + 1]);
    if to - from > k { sn.of_col[sn.rows[from + k] as usize] as usize } else { NONE }
}

/// Calls a kernel with its group width `W` (1 to 4) as a constant.
macro_rules! by_group_width {
    ($w:expr, $kernel:ident::<$t:ty, $r:ident>($($arg:expr),*)) => {
        match $w {
            4 => $kernel::<$t, $r, 4>($($arg),*),
            3 => $kernel::<$t, $r, 3>($($arg),*),
            2 => $kernel::<$t, $r, 2>($($arg),*),
            _ => $kernel::<$t, $r, 1>($($arg),*),
        }
    };
}

/// `L z = y` over the given supernodes (increasing), on packed values.
#[inline(always)]
fn forward_group<T: Scalar, const R: usize>(
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    stride: usize,
    off: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    let mut ahead = Lookahead::new(supernodes.clone(), values.len(), size_of::<T>());
    // Per supernode, in groups of up to 4 columns (the packed order): the
    // group's small triangle, then all rows after it (the rest of the
    // diagonal block and the rows below, one list of row indices) as a
    // matrix-vector product: one loop per group, whose end is the one
    // branch here the processor mispredicts (a loop per column, as before,
    // made the passes a fifth slower).
    for s in supernodes {
        let (f, l) = (sn.start[s], sn.start[s + 1]);
        let k = l - f;
        let pattern = &sn.rows[sn.rowptr[s]..sn.rowptr[s + 1]];
        let packed = &values[sn.packed[s]..sn.packed[s + 1]];
        let mut p = 0;
        let mut j0 = 0;
        while j0 < k {
            let w = (k - j0).min(4);
            let after = &pattern[j0 + w..];
            let (triangle, rows) = (w * (w + 1) / 2, after.len() * w);
            ahead.advance_on(sn, values, triangle + rows);
            by_group_width!(w, forward_diagonal::<T, R>(&packed[p..p + triangle], f + j0, y, stride, off));
            p += triangle;
            by_group_width!(w, forward_below::<T, R>(&packed[p..p + rows], f + j0, after, y, stride, off));
            p += rows;
            j0 += w;
        }
    }
}

/// `Lᴴ w = z` over the given supernodes (decreasing), on packed values.
#[inline(always)]
fn backward_group<T: Scalar, const R: usize>(
    sn: &Supernodes,
    values: &[T],
    y: &mut [T],
    stride: usize,
    off: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    let mut ahead = Lookahead::new(supernodes.clone(), values.len(), size_of::<T>());
    // Per supernode in reverse, in groups of up to 4 columns from the last:
    // all rows after the group's small triangle as dot products (one loop),
    // then the transposed triangle.
    for s in supernodes {
        let (f, l) = (sn.start[s], sn.start[s + 1]);
        let k = l - f;
        let pattern = &sn.rows[sn.rowptr[s]..sn.rowptr[s + 1]];
        let nb = pattern.len() - k;
        let packed = &values[sn.packed[s]..sn.packed[s + 1]];
        let mut j1 = k;
        while j1 > 0 {
            // Groups start at multiples of 4: the last one may be narrower.
            let j0 = (j1 - 1) / 4 * 4;
            let w = j1 - j0;
            let after = &pattern[j1..];
            let group = group_offset(k, nb, j0);
            let (triangle, rows) = (w * (w + 1) / 2, after.len() * w);
            ahead.advance_on(sn, values, triangle + rows);
            let block = &packed[group + triangle..group + triangle + rows];
            by_group_width!(w, backward_below::<T, R>(block, f + j0, after, y, stride, off));
            by_group_width!(w, backward_diagonal::<T, R>(&packed[group..group + triangle], f + j0, y, stride, off));
            j1 = j0;
        }
    }
}

/// `L z = y` on a group's `W x W` diagonal triangle at column `j` (`tri`
/// holds it column by column, reciprocal diagonals first). Fixed-size
/// loops: the compiler unrolls them, so they end without a mispredicted
/// branch.
#[inline(always)]
fn forward_diagonal<T: Scalar, const R: usize, const W: usize>(
    tri: &[T],
    j: usize,
    y: &mut [T],
    stride: usize,
    off: usize,
) {
    let at = |i: usize| i * stride + off;
    let mut start = 0;
    for q in 0..W {
        let col = &tri[start..start + W - q];
        start += W - q;
        let inv = col[0].re();
        let mut x = [T::default(); R];
        for r in 0..R {
            x[r] = y[at(j + q) + r].scale(inv);
            y[at(j + q) + r] = x[r];
        }
        for q2 in q + 1..W {
            let v = col[q2 - q];
            for r in 0..R {
                y[at(j + q2) + r] -= v * x[r];
            }
        }
    }
}

/// `Lᴴ w = z` on a group's diagonal triangle (as in [`forward_diagonal`]),
/// last column first.
#[inline(always)]
fn backward_diagonal<T: Scalar, const R: usize, const W: usize>(
    tri: &[T],
    j: usize,
    y: &mut [T],
    stride: usize,
    off: usize,
) {
    let at = |i: usize| i * stride + off;
    for q in (0..W).rev() {
        // Column q starts where a group from q would in a W-column panel.
        let start = group_offset(W, 0, q);
        let col = &tri[start..start + W - q];
        let inv = col[0].re();
        for r in 0..R {
            let mut sum = y[at(j + q) + r];
            for q2 in q + 1..W {
                sum -= col[q2 - q].conj() * y[at(j + q2) + r];
            }
            y[at(j + q) + r] = sum.scale(inv);
        }
    }
}

/// `y[below] -= L[below, j..j + W] · y[j..j + W]` for one group of
/// right-hand sides; `below` lists the rows after the group's triangle (in
/// the supernode's own columns first), `block` holds them, `W` values per row.
#[inline(always)]
fn forward_below<T: Scalar, const R: usize, const W: usize>(
    block: &[T],
    j: usize,
    below: &[u32],
    y: &mut [T],
    stride: usize,
    off: usize,
) {
    let x: [[T; R]; W] = std::array::from_fn(|q| {
        let base = (j + q) * stride + off;
        std::array::from_fn(|r| y[base + r])
    });
    for (row_values, &row) in block.chunks_exact(W).zip(below) {
        let base = row as usize * stride + off;
        let yi = &mut y[base..base + R];
        let mut t = [T::default(); R];
        for q in 0..W {
            let v = row_values[q];
            for r in 0..R {
                t[r] += v * x[q][r];
            }
        }
        for r in 0..R {
            yi[r] -= t[r];
        }
    }
}

/// `y[j..j + W] -= L[below, j..j + W]ᴴ · y[below]` for one group of
/// right-hand sides (two partial sums per column); `block` as in
/// [`forward_below`].
#[inline(always)]
fn backward_below<T: Scalar, const R: usize, const W: usize>(
    block: &[T],
    j: usize,
    below: &[u32],
    y: &mut [T],
    stride: usize,
    off: usize,
) {
    let mut acc = [[[T::default(); R]; W]; 2];
    let mut rows = block.chunks_exact(W).zip(below);
    while let (Some((v0, &r0)), Some((v1, &r1))) = (rows.next(), rows.next()) {
        for (h, (values, row)) in [(v0, r0), (v1, r1)].into_iter().enumerate() {
            let base = row as usize * stride + off;
            let yi = &y[base..base + R];
            for q in 0..W {
                let v = values[q].conj();
                for r in 0..R {
                    acc[h][q][r] += v * yi[r];
                }
            }
        }
    }
    if below.len() % 2 == 1 {
        let values = &block[(below.len() - 1) * W..];
        let base = below[below.len() - 1] as usize * stride + off;
        let yi = &y[base..base + R];
        for q in 0..W {
            let v = values[q].conj();
            for r in 0..R {
                acc[0][q][r] += v * yi[r];
            }
        }
    }
    for q in 0..W {
        let base = (j + q) * stride + off;
        for r in 0..R {
            y[base + r] -= acc[0][q][r] + acc[1][q][r];
        }
    }
}
