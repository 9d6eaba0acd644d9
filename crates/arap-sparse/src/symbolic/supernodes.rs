//! The supernodal layout of `L`.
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
//! Two layouts of the values follow from the supernodes: the panels the
//! factorisation works in (`valptr`), and the packed trapezoids the solves
//! read (`packed`, see [`group_offset`] and `supernodal::pack`).

use super::tree::{NONE, tree_reach};
use crate::error::CholeskyError;
use crate::memory::try_with_capacity;

/// Supernodes of `L`: the column ranges, the shared row patterns and the
/// positions of the dense panels.
#[derive(Debug, Clone)]
pub(crate) struct Supernodes {
    /// First column of each supernode, plus `n` at the end.
    pub(crate) start: Vec<usize>,
    /// Row pattern of supernode `s`: `rows[rowptr[s]..rowptr[s + 1]]`, the
    /// supernode's own columns first, then the rows below, increasing.
    pub(crate) rowptr: Vec<usize>,
    pub(crate) rows: Vec<u32>,
    /// The `m x k` column-major panel of supernode `s` starts at
    /// `valptr[s]` in the values (the upper part of its diagonal block is
    /// stored but unused).
    pub(crate) valptr: Vec<usize>,
    /// After the factorisation the panels are repacked for the solves (see
    /// `supernodal::pack`): supernode `s` then starts at `packed[s]`.
    pub(crate) packed: Vec<usize>,
    /// Supernode of each column.
    pub(crate) of_col: Vec<u32>,
    /// For every slot of the upper triangle of `C` (see the symbolic
    /// analysis), its position in the panel values.
    pub(crate) c_to_panel: Vec<usize>,
}

impl Supernodes {
    /// Number of supernodes.
    pub(crate) fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Number of stored values (panels, zeros included).
    pub(crate) fn values_len(&self) -> usize {
        self.valptr[self.len()]
    }

    /// The parent of supernode `s` in the supernodal elimination tree, or
    /// [`NONE`] for a root: the supernode of its first row below its columns
    /// (every stored row of a panel is an ancestor of its columns, and the
    /// smallest one is the parent of its last column).
    pub(crate) fn parent(&self, s: usize) -> usize {
        let k = self.start[s + 1] - self.start[s];
        let (from, to) = (self.rowptr[s], self.rowptr[s + 1]);
        if to - from > k { self.of_col[self.rows[from + k] as usize] as usize } else { NONE }
    }

    /// The supernodes on the elimination-tree paths from the given (permuted)
    /// columns to the root, increasing: where `L z = y` can be non-zero when
    /// `y` is zero outside those columns (Gilbert & Peierls).
    pub(crate) fn reach(&self, columns: impl Iterator<Item = usize>) -> Vec<usize> {
        tree_reach(self.len(), columns.map(|column| self.of_col[column] as usize), |k| self.parent(k))
    }

    /// Find the supernodes of the factor with column pointers `l_colptr`,
    /// row indices `l_rowidx` and elimination tree `parent`, merge them by
    /// relaxed amalgamation, and map the slots of the upper triangle of `C`
    /// (`c_colptr`, `c_rowidx`) to panel positions.
    ///
    /// # Errors
    /// [`CholeskyError::OutOfMemory`] when the panels' values would not fit
    /// in this platform's address space (their count overflows `usize`).
    pub(crate) fn new(
        parent: &[usize],
        l_colptr: &[usize],
        l_rowidx: &[usize],
        c_colptr: &[usize],
        c_rowidx: &[usize],
    ) -> Result<Self, CholeskyError> {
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
        // The panels hold more values than `L` has entries (the zeros of the
        // amalgamation, the diagonal blocks' upper parts): on a 32-bit
        // platform their count can overflow `usize` although `L`'s pattern
        // fitted. Counted in 64 bits first (a packed panel is never larger).
        let panel_values: u64 = (0..ns)
            .map(|s| {
                let (f, l) = (start[s], start[s + 1]);
                ((l - f) + count(l - 1) - 1) as u64 * (l - f) as u64
            })
            .sum();
        if usize::try_from(panel_values).is_err() {
            // In complex values' bytes, the larger of the two scalar kinds.
            return Err(CholeskyError::OutOfMemory { bytes: panel_values.saturating_mul(16) });
        }
        for s in 0..ns {
            let (f, l) = (start[s], start[s + 1]);
            #[allow(clippy::cast_possible_truncation)]
            of_col[f..l].fill(s as u32);
            let m = (l - f) + count(l - 1) - 1;
            rowptr[s + 1] = rowptr[s] + m;
            valptr[s + 1] = valptr[s] + m * (l - f);
            packed[s + 1] = packed[s] + trapezoid(m, l - f);
        }
        let mut rows = try_with_capacity(rowptr[ns])?;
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
        Ok(Self { start, rowptr, rows, valptr, packed, of_col, c_to_panel })
    }
}

/// Values of an `m x k` panel's lower trapezoid (the diagonal block's lower
/// triangle and the rows below).
pub(crate) fn trapezoid(m: usize, k: usize) -> usize {
    k * m - k * (k.max(1) - 1) / 2
}

/// Offset, in a supernode's packed values, of its column group starting at
/// column `j0` (`k` columns, `nb` rows below): the triangle columns of the
/// groups before it, `Σ_{j < j0} (k - j)`, and their blocks below, `nb j0`.
#[inline(always)]
pub(crate) fn group_offset(k: usize, nb: usize, j0: usize) -> usize {
    j0 * k - j0 * (j0.max(1) - 1) / 2 + nb * j0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symbolic::tree::{etree, factor_pattern};

    /// The layout of the upper-triangle pattern `(colptr, rowidx)` of `C`.
    fn layout(colptr: &[usize], rowidx: &[usize]) -> Supernodes {
        let parent = etree(colptr, rowidx);
        let (l_colptr, l_rowidx) = factor_pattern(colptr, rowidx, &parent).expect("small");
        Supernodes::new(&parent, &l_colptr, &l_rowidx, colptr, rowidx).expect("small")
    }

    #[test]
    fn a_dense_matrix_is_one_supernode_and_a_diagonal_one_is_amalgamated() {
        // Dense 6 x 6: one panel of 6 columns, no rows below.
        let colptr: Vec<usize> = (0..=6).map(|k| k * (k + 1) / 2).collect();
        let rowidx: Vec<usize> = (0..6).flat_map(|k| 0..=k).collect();
        let sn = layout(&colptr, &rowidx);
        assert_eq!((sn.start.clone(), sn.values_len()), (vec![0, 6], 36));
        assert_eq!(sn.packed[1], trapezoid(6, 6));
        assert_eq!(sn.parent(0), NONE);
        // Diagonal 3 x 3: three roots, so nothing to merge into.
        let sn = layout(&[0, 1, 2, 3], &[0, 1, 2]);
        assert_eq!(sn.start, vec![0, 1, 2, 3]);
        assert_eq!(sn.reach([1].into_iter()), vec![1]);
    }

    #[test]
    fn a_path_is_merged_and_its_reach_runs_to_the_root() {
        // Tridiagonal 10 x 10 in upper-triangle form: column k holds k - 1, k.
        let rowidx: Vec<usize> = (0..10usize).flat_map(|k| k.saturating_sub(1)..=k).collect();
        let colptr: Vec<usize> = std::iter::once(0).chain((0..10).map(|k| 2 * k + 1)).collect();
        let sn = layout(&colptr, &rowidx);
        // Every column has one row below: panels of width <= 4 always merge.
        assert!(sn.len() < 10);
        let last = sn.len() - 1;
        assert_eq!(sn.parent(last), NONE);
        assert_eq!(sn.reach([0].into_iter()), (0..sn.len()).collect::<Vec<_>>());
        // Each column of C lands in its own supernode's panel, at its row.
        for k in 0..10 {
            for slot in colptr[k]..colptr[k + 1] {
                let i = rowidx[slot];
                let s = sn.of_col[i] as usize;
                assert!(sn.c_to_panel[slot] >= sn.valptr[s] && sn.c_to_panel[slot] < sn.valptr[s + 1]);
            }
        }
        assert_eq!(group_offset(6, 3, 0), 0);
        assert_eq!(group_offset(6, 3, 4), (6 + 5 + 4 + 3) + 3 * 4);
    }
}
