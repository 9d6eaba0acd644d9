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

/// Reusable buffers of the supernodal factorisation.
#[derive(Debug, Clone, Default)]
pub(crate) struct SuperWork<T> {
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
    pub(crate) fn new(n: usize, ns: usize) -> Self {
        Self { map: vec![0; n], head: vec![NONE; ns], link: vec![NONE; ns], pos: vec![0; ns], pack: Vec::new() }
    }
}

/// Left-looking supernodal factorisation. `values` holds the assembled
/// lower triangle of `P A Pᵀ` in the panel layout on entry, and `L` on
/// success, repacked for the solves (see [`pack_for_solves`]).
/// `perm` maps a failing pivot back to the original numbering.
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
) -> Result<(), CholeskyError> {
    isa::run(Panels { sn, values, work, perm })?;
    pack_for_solves(sn, values, &mut work.pack);
    Ok(())
}

/// The factorisation in the panel layout, as a [`Kernel`] (so that it and
/// its kernels are compiled into both builds).
struct Panels<'a, T> {
    sn: &'a Supernodes,
    values: &'a mut [T],
    work: &'a mut SuperWork<T>,
    perm: &'a [usize],
}

impl<T: Scalar> Kernel for Panels<'_, T> {
    type Output = Result<(), CholeskyError>;

    #[inline(always)]
    fn run(self) -> Self::Output {
        factorize_panels(self.sn, self.values, self.work, self.perm)
    }
}

/// The factorisation itself, in the panel layout.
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
