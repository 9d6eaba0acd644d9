//! The layout of the solves: factored panels repacked, in place, into one
//! stream per column group.
//!
//! The solves read each value once per substitution, which makes them bound
//! by the memory bandwidth of streaming `L`; the packed layout drops
//! everything they do not read (the upper triangles of the diagonal blocks)
//! and lets one loop per group of 4 columns pass over its rows, with one
//! `u32` row index per row, not per entry.

use crate::scalar::Scalar;
use crate::symbolic::supernodes::{Supernodes, group_offset};

/// Repacks factored panels, in place, into the layout of the solves: per
/// supernode, per group of (up to) 4 columns `j0..j0 + w`, first the
/// group's `w x w` lower triangle column by column (the diagonal entries
/// replaced by their reciprocals, so that the solves multiply instead of
/// divide), then every row after it, `j0 + w..m` (the rest of the diagonal
/// block and the rows below alike), as rows of `w` values. The upper
/// triangles of the diagonal blocks are dropped, and each group's rows
/// become one contiguous stream with one list of row indices (the tail of
/// the supernode's pattern), so that a substitution passes over them in a
/// single loop per group. `values` shrinks to `sn.packed[ns]`, and gives
/// the room of the panels back (on a large mesh the panels are some 15 %
/// larger; a refactorisation asks for the room again).
pub(crate) fn pack_for_solves<T: Scalar>(sn: &Supernodes, values: &mut Vec<T>, group: &mut Vec<T>) {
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
    values.shrink_to_fit();
}
