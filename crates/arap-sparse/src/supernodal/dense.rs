//! The dense kernels of the supernodal factorisation, in 4 x 4 register
//! tiles (every loaded value is used 4 times): the update of a panel by a
//! descendant, and the Cholesky factorisation of a panel.

use crate::scalar::Scalar;

/// Subtract `L_d[p0.., :] · L_d[p0..p1, :]ᵀ` (lower part) from the target
/// panel: row `drows[p0 + i]`, column `drows[p0 + j] - f` of the target is at
/// `map[row] + col * m`.
///
/// The rows `p0..` of `L_d` are first packed in tiles of 4 rows, `p` major
/// (`pack[(t * kd + p) * 4 + ii] = L_d[p0 + 4 t + ii, p]`, zero padded), so
/// that the 4 x 4 register tiles of the product read two contiguous streams.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn update<T: Scalar>(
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
pub(super) fn dense_panel<T: Scalar>(panel: &mut [T], m: usize, k: usize) -> Result<(), usize> {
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
