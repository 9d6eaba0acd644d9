//! Forward and backward substitution with the packed supernodal factor.
//!
//! Several right-hand sides are interleaved (`y[i * nrhs + r]`) and
//! processed in groups of up to 4 with kernels specialised on the group
//! size, so every value of `L` is loaded once per substitution and group.
//! The substitutions run in the best build for the processor
//! ([`isa`](crate::isa)) and request the values ahead of the kernels
//! ([`Lookahead`]).

use crate::isa::{self, Kernel};
use crate::prefetch::Lookahead;
use crate::scalar::Scalar;
use crate::symbolic::supernodes::{Supernodes, group_offset};

/// Forward and backward substitution with the supernodal factor on `nrhs`
/// interleaved right-hand sides (`y[i * nrhs + r]`). Right-hand sides are
/// processed in groups of up to 4 with kernels specialised on the group
/// size; every right-hand side goes through exactly the same operations
/// whatever the group, so results do not depend on `nrhs`.
pub(crate) fn solve<T: Scalar>(sn: &Supernodes, values: &[T], y: &mut [T], nrhs: usize) {
    forward(sn, values, y, nrhs, 0..sn.len());
    backward(sn, values, y, nrhs, (0..sn.len()).rev());
}

/// Forward then backward substitution on one right-hand side that is zero
/// outside the columns of the supernodes in `reach` (increasing): the
/// forward substitution only changes those (they are closed under taking
/// the parent), so it skips every other panel.
pub(crate) fn solve_sparse<T: Scalar>(sn: &Supernodes, values: &[T], y: &mut [T], reach: &[usize]) {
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
pub(crate) fn forward<T: Scalar>(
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
pub(crate) fn backward<T: Scalar>(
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
    isa::run(Substitution { pass, sn, values, y, nrhs, supernodes });
}

/// The arguments of [`substitute`], as a [`Kernel`] (so that the kernels
/// are compiled into both builds).
struct Substitution<'a, T, I> {
    pass: Pass,
    sn: &'a Supernodes,
    values: &'a [T],
    y: &'a mut [T],
    nrhs: usize,
    supernodes: I,
}

impl<T: Scalar, I: Iterator<Item = usize> + Clone> Kernel for Substitution<'_, T, I> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self { pass, sn, values, y, nrhs, supernodes } = self;
        match pass {
            Pass::Forward => by_lane_groups!(forward_group::<T>(sn, values, y, nrhs, supernodes)),
            Pass::Backward => by_lane_groups!(backward_group::<T>(sn, values, y, nrhs, supernodes)),
        }
    }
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
    // branch here the processor mispredicts.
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
            ahead.advance_on(&sn.packed, values, triangle + rows);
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
            ahead.advance_on(&sn.packed, values, triangle + rows);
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
