//! The dense kernels of the supernodal factorisation, in 4 x 4 register
//! tiles (every loaded value is used 4 times): the update of a panel by a
//! descendant, and the Cholesky factorisation of a panel.
//!
//! The tiles read *packed* rows: a row tile of 4 rows stored column by
//! column, 4 values a column, so that a tile's product reads two
//! contiguous streams. Complex values are packed with their 4 real parts
//! first and their 4 imaginary parts after ([`put`]): the 4 rows of a
//! column then sit side by side in one vector register, the product of two
//! tiles needs no shuffles, and its 16 complex accumulators fit the
//! registers as 8 vectors of 4 reals (interleaved complex numbers took 16
//! and spilled).

use crate::scalar::Scalar;

/// The `f64` values a packed column of a row tile takes: 4, or 8 for
/// complex values (the real parts, then the imaginary ones).
#[inline(always)]
const fn group_len<T: Scalar>() -> usize {
    if T::IS_REAL { 4 } else { 8 }
}

/// Stores `v` as row `ii` of the packed column `dst` (`group_len` values).
#[inline(always)]
fn put<T: Scalar>(dst: &mut [f64], ii: usize, v: T) {
    dst[ii] = v.re();
    if !T::IS_REAL {
        dst[4 + ii] = v.im();
    }
}

/// Packs the (up to 4) `rows` of one column as the packed column `dst`
/// (`group_len` values), the rows past them zero (the last tile of a
/// panel).
#[inline(always)]
fn pack_rows<T: Scalar>(dst: &mut [f64], rows: &[T]) {
    dst.fill(0.0);
    for (ii, &v) in rows.iter().enumerate() {
        put(dst, ii, v);
    }
}

/// The running sums of a 4 x 4 tile, `[jj][ii]`: real parts, imaginary
/// parts (zero for real values).
type Sums = ([[f64; 4]; 4], [[f64; 4]; 4]);

/// The `f64`s one tile's [`Sums`] take when stored.
const SUMS_LEN: usize = 32;

/// The sums at the start of a product.
const ZERO_SUMS: Sums = ([[0.0; 4]; 4], [[0.0; 4]; 4]);

/// The 4 x 4 tile `acc[jj][ii] = Σ_p a_p[ii] · conj(b_p[jj])` of two packed
/// row tiles with the same columns `p`.
#[inline(always)]
fn tile_product<T: Scalar>(a: &[f64], b: &[f64]) -> [[T; 4]; 4] {
    to_tile(tile_sums::<T>(ZERO_SUMS, a, b))
}

/// `sums` continued by the products of two packed row tiles with the same
/// columns `p`: `sums[jj][ii] += a_p[ii] · conj(b_p[jj])`, `p` in order.
/// Each entry is one running sum, so a product split at any column and
/// continued from the stored sums gives the same bits as in one go.
///
/// Written out in reals in the order of `Complex`'s own product and sum
/// (`a · conj(b)` has the real part `ar br + ai bi` and the imaginary part
/// `ai br - ar bi`; negating `bi` first, as `conj` does, changes no bit), so
/// the kernels give the bits the complex arithmetic gave, in every build.
#[inline(always)]
fn tile_sums<T: Scalar>(sums: Sums, a: &[f64], b: &[f64]) -> Sums {
    let (mut re, mut im) = sums;
    if T::IS_REAL {
        for (av, bv) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
            let av = [av[0], av[1], av[2], av[3]];
            for (accj, &bj) in re.iter_mut().zip(bv) {
                for (x, &ai) in accj.iter_mut().zip(&av) {
                    *x += ai * bj;
                }
            }
        }
        // The barrier keeps the loop above in its vector form: seeing how
        // the tile is consumed, the compiler otherwise reshapes it (and,
        // for complex values, pairs real and imaginary parts, with
        // shuffles and spills; measured 1.3-1.8x slower).
        (std::hint::black_box(re), im)
    } else {
        for (av, bv) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
            let (ar, ai) = ([av[0], av[1], av[2], av[3]], [av[4], av[5], av[6], av[7]]);
            for jj in 0..4 {
                let (br, bi) = (bv[jj], bv[4 + jj]);
                for ii in 0..4 {
                    re[jj][ii] += ar[ii] * br + ai[ii] * bi;
                    im[jj][ii] += ai[ii] * br - ar[ii] * bi;
                }
            }
        }
        std::hint::black_box((re, im))
    }
}

/// The tile of finished sums.
#[inline(always)]
fn to_tile<T: Scalar>((re, im): Sums) -> [[T; 4]; 4] {
    std::array::from_fn(|jj| std::array::from_fn(|ii| T::from_parts(re[jj][ii], im[jj][ii])))
}

/// Stores `sums` in `dst` ([`SUMS_LEN`] values).
#[inline(always)]
fn store_sums(dst: &mut [f64], (re, im): &Sums) {
    for (jj, (r, i)) in re.iter().zip(im).enumerate() {
        dst[4 * jj..4 * jj + 4].copy_from_slice(r);
        dst[16 + 4 * jj..16 + 4 * jj + 4].copy_from_slice(i);
    }
}

/// The sums [`store_sums`] stored.
#[inline(always)]
fn load_sums(src: &[f64]) -> Sums {
    let part = |at: usize| std::array::from_fn(|jj| std::array::from_fn(|ii| src[at + 4 * jj + ii]));
    (part(0), part(16))
}

/// Subtract `L_d[p0.., :] · L_d[p0..p1, :]ᵀ` (lower part) from the target
/// panel: row `drows[p0 + i]`, column `drows[p0 + j] - f` of the target is at
/// `map[row] + col * m`.
///
/// The rows `p0..` of `L_d` are first packed in row tiles of 4 (column `p`
/// of tile `t` at `pack[(t * kd + p) * g..]`, `g` from [`group_len`], zero
/// padded), so that the 4 x 4 register tiles of the product read two
/// contiguous streams.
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
    pack: &mut Vec<f64>,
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
    let g = group_len::<T>();
    let tiles = r.div_ceil(4);
    // Every packed column is written below, so the old contents may stay.
    pack.resize(tiles * kd * g, 0.0);
    for p in 0..kd {
        let col = &dpanel[p0 + p * md..p0 + p * md + r];
        for (t, rows) in col.chunks(4).enumerate() {
            let at = (t * kd + p) * g;
            pack_rows(&mut pack[at..at + g], rows);
        }
    }
    for tj in 0..c.div_ceil(4) {
        let j = 4 * tj;
        let jw = (c - j).min(4);
        let b = &pack[tj * kd * g..(tj + 1) * kd * g];
        let cols: [usize; 4] = std::array::from_fn(|jj| if jj < jw { col_at(j + jj) } else { 0 });
        // Row tiles from the diagonal tile down.
        for ti in tj..tiles {
            let i = 4 * ti;
            let iw = (r - i).min(4);
            let acc = tile_product::<T>(&pack[ti * kd * g..(ti + 1) * kd * g], b);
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

/// Where row tile `t` of a panel's packed columns starts, counted in packed
/// columns. A later block reads a column only from the tiles below the
/// column's own block, so tile `t` keeps the `min(4 t, k)` columns left of
/// its rows: half the room of a full copy for a square panel (the largest
/// ones, the top separators, are nearly square).
#[inline(always)]
fn tile_start(t: usize, k: usize) -> usize {
    // Tiles 0..=c (c = k / 4) are 0, 4, .., 4c columns wide, then k each.
    let c = k / 4;
    if t <= c + 1 { 2 * t * t.saturating_sub(1) } else { 2 * c * (c + 1) + (t - c - 1) * k }
}

/// Dense Cholesky of the `k x k` diagonal block of the column-major `m x k`
/// panel and triangular solve of the `m - k` rows below, in place. Blocked
/// left-looking: each block of 4 columns first subtracts the contribution
/// of all columns left of it ([`block_update`], 4 x 4 register tiles), then
/// is factored column by column, then is packed into `packed` (row tiles,
/// as [`update`] packs a descendant) for the blocks after it: a block's
/// update then streams each row tile's left columns contiguously, where
/// reading them in place took one cache line per column and row tile. On a
/// non-positive pivot returns its column in the panel.
#[inline(always)]
pub(super) fn dense_panel<T: Scalar>(panel: &mut [T], m: usize, k: usize, packed: &mut Vec<f64>) -> Result<(), usize> {
    make_room::<T>(packed, m, k);
    factor_columns(panel, m, k, packed, 0..k, None)
}

/// Gives `packed` the room of an `m x k` panel's packed row tiles.
#[inline(always)]
pub(super) fn make_room<T: Scalar>(packed: &mut Vec<f64>, m: usize, k: usize) {
    let room = tile_start(m.div_ceil(4), k) * group_len::<T>();
    if k > 4 && packed.len() < room {
        packed.resize(room, 0.0);
    }
}

/// The columns `columns` (a range of whole blocks of 4) of
/// [`dense_panel`], the columns before them factored and packed. With
/// `sums` (see [`chunk_sums`]) the blocks continue stored sums over the
/// columns before `columns.start` instead of summing them; the result is
/// the same bits.
#[inline(always)]
pub(super) fn factor_columns<T: Scalar>(
    panel: &mut [T],
    m: usize,
    k: usize,
    packed: &mut [f64],
    columns: std::ops::Range<usize>,
    sums: Option<&[f64]>,
) -> Result<(), usize> {
    let g = group_len::<T>();
    let c0 = columns.start;
    let mut jb = c0;
    while jb < columns.end {
        let w = (k - jb).min(4);
        let block = &mut panel[jb * m..(jb + w) * m];
        if jb > 0 {
            match sums {
                Some(sums) => {
                    let block_sums = &sums[chunk_sums_offset(m, c0, jb)..];
                    block_update(packed, k, block, m, jb, w, c0, Some(block_sums));
                }
                None => block_update(packed, k, block, m, jb, w, 0, None),
            }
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
        if jb + w < k {
            // Later blocks read the row tiles below this block's own
            // (rows jb + 4..), every entry of which is below the diagonal;
            // the last tile's rows past m are zeros.
            for q in 0..w {
                let below = &block[q * m + jb + 4..(q + 1) * m];
                for (t, rows) in (jb / 4 + 1..).zip(below.chunks(4)) {
                    let at = (tile_start(t, k) + jb + q) * g;
                    pack_rows(&mut packed[at..at + g], rows);
                }
            }
        }
        jb += w;
    }
    Ok(())
}

/// `block[i, q] -= Σ_{p < jb} L[i, p] · conj(L[jb + q, p])` for the rows
/// `i >= jb + q` of the `w <= 4` block columns (column-major, leading
/// dimension `m`), with the columns `from <= p < jb` of `L` read from
/// `packed` (row tile `t`, column `p` at `(tile_start(t, k) + p) * g`; `jb`
/// is a multiple of 4, so the block's own rows are tile `jb / 4`) and the
/// sums over the columns before `from` from `sums` (one tile's after
/// another, from tile `jb / 4` down; `from` is 0 without them).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block_update<T: Scalar>(
    packed: &[f64],
    k: usize,
    block: &mut [T],
    m: usize,
    jb: usize,
    w: usize,
    from: usize,
    sums: Option<&[f64]>,
) {
    let g = group_len::<T>();
    let tile = |t: usize| &packed[(tile_start(t, k) + from) * g..(tile_start(t, k) + jb) * g];
    let b = tile(jb / 4);
    for (n, t) in (jb / 4..m.div_ceil(4)).enumerate() {
        let i = 4 * t;
        let iw = (m - i).min(4);
        let start = sums.map_or(ZERO_SUMS, |sums| load_sums(&sums[n * SUMS_LEN..(n + 1) * SUMS_LEN]));
        let acc = to_tile::<T>(tile_sums::<T>(start, tile(t), b));
        for (q, accq) in acc.iter().enumerate().take(w) {
            for (ii, &v) in accq.iter().enumerate().take(iw) {
                if i + ii >= jb + q {
                    block[q * m + i + ii] -= v;
                }
            }
        }
    }
}

/// Where the sums of block `jb` start among those of the blocks from `c0`
/// on ([`chunk_sums`]): block `b` (counted in blocks of 4 columns) keeps
/// the row tiles `b..` of the panel's `ceil(m / 4)`.
#[inline(always)]
pub(super) fn chunk_sums_offset(m: usize, c0: usize, jb: usize) -> usize {
    let (tiles, b0, n) = (m.div_ceil(4), c0 / 4, (jb - c0) / 4);
    (n * tiles - (b0 * n + n * n.saturating_sub(1) / 2)) * SUMS_LEN
}

/// Columns of the packed tiles [`chunk_sums`] reads per pass: a row
/// tile's part (8 KiB of complex values) stays in the first-level cache
/// while every block of the chunk uses it, the blocks' own parts (64-128
/// KiB) in the second.
const SUMS_PASS: usize = 128;

/// For the blocks `blocks` (starts, multiples of 4, from `c0` on) of a
/// panel whose columns before `c0` are factored and packed: every tile's
/// sums over those columns (the bulk of the blocks' updates, which needs
/// nothing of the columns from `c0` on, so that threads can share it out
/// by blocks), one tile after another from each block's own down, into
/// `out` (the blocks' part of the chunk's sums, from
/// [`chunk_sums_offset`]`(m, c0, blocks.start)`).
///
/// In passes of [`SUMS_PASS`] columns, each row tile's part read once for
/// all the blocks: block by block, every block streamed all the columns
/// before it from memory again, and two threads doing that shared the
/// memory bandwidth rather than the work. Each sum runs over the columns
/// in order, continued from pass to pass, so the bits are those of one go.
#[inline(always)]
pub(super) fn chunk_sums<T: Scalar>(
    packed: &[f64],
    k: usize,
    m: usize,
    c0: usize,
    blocks: std::ops::Range<usize>,
    out: &mut [f64],
) {
    let g = group_len::<T>();
    let base = chunk_sums_offset(m, c0, blocks.start);
    let part = |t: usize, p: &std::ops::Range<usize>| {
        &packed[(tile_start(t, k) + p.start) * g..(tile_start(t, k) + p.end) * g]
    };
    out.fill(0.0);
    for p0 in (0..c0).step_by(SUMS_PASS) {
        let p = p0..(p0 + SUMS_PASS).min(c0);
        for t in blocks.start / 4..m.div_ceil(4) {
            let a = part(t, &p);
            for jb in blocks.clone().step_by(4).take_while(|&jb| jb / 4 <= t) {
                let at = chunk_sums_offset(m, c0, jb) - base + (t - jb / 4) * SUMS_LEN;
                let sums = &mut out[at..at + SUMS_LEN];
                store_sums(sums, &tile_sums::<T>(load_sums(sums), a, part(jb / 4, &p)));
            }
        }
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use nalgebra::Complex;

    /// A Hermitian positive definite `m x m` matrix (column-major, full),
    /// from a deterministic pseudo-random `B`: `B Bᴴ + m I`.
    pub(in crate::supernodal) fn definite<T: Scalar>(m: usize, seed: u64) -> Vec<T> {
        let mut state = seed;
        let mut next = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let b: Vec<T> = (0..m * m).map(|_| T::from_parts(next(), next())).collect();
        let mut a = vec![T::default(); m * m];
        for j in 0..m {
            for i in 0..m {
                let mut s = T::default();
                for p in 0..m {
                    s += b[p * m + i] * b[p * m + j].conj();
                }
                a[j * m + i] = s;
            }
            a[j * m + j] += T::from_re(m as f64);
        }
        a
    }

    /// The blocked left-looking factorisation of [`dense_panel`] in plain
    /// `T` arithmetic, entry by entry, the sums in the same order.
    fn reference<T: Scalar>(panel: &mut [T], m: usize, k: usize) {
        for jb in (0..k).step_by(4) {
            let w = (k - jb).min(4);
            for q in 0..w {
                for i in jb + q..m {
                    let mut acc = T::default();
                    for p in 0..jb {
                        acc += panel[p * m + i] * panel[p * m + jb + q].conj();
                    }
                    panel[(jb + q) * m + i] -= acc;
                }
            }
            for q in 0..w {
                let j = jb + q;
                let ljj = panel[j * m + j].re().sqrt();
                panel[j * m + j] = T::from_re(ljj);
                let inv = 1.0 / ljj;
                for i in j + 1..m {
                    panel[j * m + i] = panel[j * m + i].scale(inv);
                }
                for q2 in q + 1..w {
                    let jj = jb + q2;
                    let t = panel[j * m + jj].conj();
                    for i in jj..m {
                        let v = panel[j * m + i] * t;
                        panel[jj * m + i] -= v;
                    }
                }
            }
        }
    }

    /// [`dense_panel`] in the processor's best build (as the factorisation
    /// runs it), not only the baseline one a plain call gets.
    struct Panel<'a, T>(&'a mut [T], usize, usize, &'a mut Vec<f64>);

    impl<T: Scalar> crate::isa::Kernel for Panel<'_, T> {
        type Output = Result<(), usize>;
        #[inline(always)]
        fn run(self) -> Self::Output {
            dense_panel(self.0, self.1, self.2, self.3)
        }
    }

    fn check<T: Scalar>() {
        for (m, k) in [(1, 1), (4, 4), (9, 5), (13, 13), (23, 13), (30, 17), (41, 40)] {
            // The panel: the first k columns of a definite m x m matrix (its
            // rows below k are the ones a supernode's panel has below its
            // diagonal block).
            let full = definite::<T>(m, (m * 31 + k) as u64);
            let panel: Vec<T> = full[..m * k].to_vec();
            let mut packed = Vec::new();
            let mut ours = panel.clone();
            crate::isa::run(Panel(&mut ours, m, k, &mut packed)).expect("definite");
            let mut plain = panel.clone();
            reference(&mut plain, m, k);
            for j in 0..k {
                for i in j..m {
                    let (a, b) = (ours[j * m + i], plain[j * m + i]);
                    assert!(
                        a.re().to_bits() == b.re().to_bits() && a.im().to_bits() == b.im().to_bits(),
                        "{m} x {k}, entry ({i}, {j}): {a:?} against {b:?}"
                    );
                }
            }
            // Independently: L Lᴴ gives back the panel's lower part.
            for j in 0..k {
                for i in j..m {
                    let mut s = T::default();
                    for p in 0..=j {
                        s += ours[p * m + i] * ours[p * m + j].conj();
                    }
                    let d = s - panel[j * m + i];
                    assert!(d.abs2().sqrt() <= 1e-12 * m as f64, "{m} x {k}, ({i}, {j}) off by {d:?}");
                }
            }
        }
    }

    #[test]
    fn the_panel_kernel_gives_the_bits_of_plain_arithmetic_and_factors() {
        check::<f64>();
        check::<Complex<f64>>();
    }

    #[test]
    fn the_packed_tiles_follow_each_other() {
        for k in 1..30 {
            let mut start = 0;
            for t in 0..20 {
                assert_eq!(tile_start(t, k), start, "tile {t} of a panel {k} wide");
                start += (4 * t).min(k);
            }
        }
    }

    #[test]
    fn a_non_positive_pivot_is_reported_at_its_column() {
        let m = 11;
        let mut a = definite::<Complex<f64>>(m, 7);
        // Column 6's pivot made negative: columns 0-5 factor, 6 fails.
        a[6 * m + 6] = Complex::new(-1e3, 0.0);
        let mut packed = Vec::new();
        assert_eq!(dense_panel(&mut a, m, m, &mut packed), Err(6));
    }
}
