//! The elimination tree and what it gives: the pattern of `L` and the
//! reach of a sparse right-hand side.
//!
//! With `C = P A Pᵀ = L Lᵀ`, the *elimination tree* (Liu, 1990) has
//! `parent(j)` = the row index of the first off-diagonal non-zero of column
//! `j` of `L`. Two facts make it useful:
//!
//! * The non-zeros of **row** `k` of `L` are exactly the nodes of the
//!   *row subtree* of `k`: the union of the tree paths from every `i` with
//!   `C(i, k) ≠ 0, i < k` up to `k`. Walking those paths, stopping at nodes
//!   already visited for this `k`, visits each entry of row `k` once, so the
//!   column counts and the row indices of `L` cost `O(nnz(L))`.
//! * The tree can be computed from the pattern of `C` alone in nearly
//!   linear time with path compression: for each `k`, every `i < k` with
//!   `C(i, k) ≠ 0` climbs from `i` towards its current root, and that root
//!   becomes a child of `k`.

use crate::error::CholeskyError;
use crate::memory::try_filled;

/// Marker for "no node": roots of the elimination tree, ignored entries.
pub(crate) const NONE: usize = usize::MAX;

/// Elimination tree of the symmetric matrix whose upper triangle is given
/// (column `k` holds rows `i <= k`). `ancestor` is a path-compressed
/// shortcut to the current root of the subtree containing a node.
pub(crate) fn etree(c_colptr: &[usize], c_rowidx: &[usize]) -> Vec<usize> {
    let n = c_colptr.len() - 1;
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &row in &c_rowidx[c_colptr[k]..c_colptr[k + 1]] {
            let mut i = row;
            while i != NONE && i < k {
                let up = ancestor[i];
                ancestor[i] = k;
                if up == NONE {
                    parent[i] = k;
                }
                i = up;
            }
        }
    }
    parent
}

/// A post-order of the forest `parent` (children before parents, each
/// subtree contiguous, children visited in increasing order); `post[new] =
/// old`.
pub(crate) fn postorder(parent: &[usize]) -> Vec<usize> {
    let n = parent.len();
    // Child lists; inserting in decreasing order makes them increasing.
    let mut head = vec![NONE; n];
    let mut sibling = vec![NONE; n];
    for j in (0..n).rev() {
        let p = parent[j];
        if p != NONE {
            sibling[j] = head[p];
            head[p] = j;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in 0..n {
        if parent[root] != NONE {
            continue;
        }
        stack.push(root);
        while let Some(&top) = stack.last() {
            let child = head[top];
            if child == NONE {
                stack.pop();
                post.push(top);
            } else {
                head[top] = sibling[child];
                stack.push(child);
            }
        }
    }
    post
}

/// The nodes on the tree paths from `starts` to their roots (`parent` gives
/// [`NONE`] at a root), each once, increasing: where `L z = y` can be
/// non-zero when `y` is zero outside `starts` (Gilbert & Peierls), for the
/// elimination tree of columns or of supernodes.
pub(crate) fn tree_reach(
    nodes: usize,
    starts: impl Iterator<Item = usize>,
    parent: impl Fn(usize) -> usize,
) -> Vec<usize> {
    let mut seen = vec![false; nodes];
    let mut reach = Vec::new();
    for start in starts {
        let mut k = start;
        while k != NONE && !seen[k] {
            seen[k] = true;
            reach.push(k);
            k = parent(k);
        }
    }
    reach.sort_unstable();
    reach
}

/// Inverse of a permutation.
pub(crate) fn invert(perm: &[usize]) -> Vec<usize> {
    let mut inv = vec![0; perm.len()];
    for (new, &old) in perm.iter().enumerate() {
        inv[old] = new;
    }
    inv
}

/// Column pointers and row indices of `L` by row-subtree traversal: row `k`
/// of `L` is the set of nodes on the tree paths from each `i < k` with
/// `C(i, k) ≠ 0` up to `k`. One pass counts, a second one fills; the rows of
/// each column come out in increasing order after the diagonal.
///
/// # Errors
/// [`CholeskyError::OutOfMemory`] when `L`'s pattern (sized by the counts
/// before it is allocated) does not fit in memory.
pub(crate) fn factor_pattern(
    c_colptr: &[usize],
    c_rowidx: &[usize],
    parent: &[usize],
) -> Result<(Vec<usize>, Vec<usize>), CholeskyError> {
    let n = parent.len();
    let mut mark = vec![NONE; n];
    let mut count = vec![1usize; n];
    for k in 0..n {
        mark[k] = k;
        for &i in &c_rowidx[c_colptr[k]..c_colptr[k + 1]] {
            let mut j = i;
            while mark[j] != k {
                mark[j] = k;
                count[j] += 1;
                j = parent[j];
            }
        }
    }
    // Counted in 64 bits first: on a 32-bit platform a huge factor's count
    // overflows `usize`, and the error should still say how big it is.
    let total: u64 = count.iter().map(|&c| c as u64).sum();
    if usize::try_from(total).is_err() {
        return Err(CholeskyError::OutOfMemory { bytes: total.saturating_mul(size_of::<usize>() as u64) });
    }
    let mut l_colptr = vec![0usize; n + 1];
    for j in 0..n {
        l_colptr[j + 1] = l_colptr[j] + count[j];
    }
    let mut l_rowidx = try_filled(l_colptr[n], 0usize)?;
    let mut next: Vec<usize> = l_colptr[..n].to_vec();
    mark.fill(NONE);
    for k in 0..n {
        mark[k] = k;
        for &i in &c_rowidx[c_colptr[k]..c_colptr[k + 1]] {
            let mut j = i;
            while mark[j] != k {
                mark[j] = k;
                l_rowidx[next[j]] = k;
                next[j] += 1;
                j = parent[j];
            }
        }
        // The diagonal is the first entry of its column.
        l_rowidx[next[k]] = k;
        next[k] += 1;
    }
    Ok((l_colptr, l_rowidx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn etree_and_postorder_of_a_small_example() {
        // Arrow pointing down: column k of the upper triangle has rows 0..k
        // only for k = 4, so every node is a child of 4.
        let colptr = vec![0, 1, 2, 3, 4, 9];
        let rowidx = vec![0, 1, 2, 3, 0, 1, 2, 3, 4];
        let parent = etree(&colptr, &rowidx);
        assert_eq!(parent, vec![4, 4, 4, 4, NONE]);
        assert_eq!(postorder(&parent), vec![0, 1, 2, 3, 4]);
        // A chain 0 - 2 - 1 in upper-triangle form.
        let colptr = vec![0, 1, 2, 5];
        let rowidx = vec![0, 1, 0, 1, 2];
        let parent = etree(&colptr, &rowidx);
        assert_eq!(parent, vec![2, 2, NONE]);
        let parent = vec![2, NONE, 1];
        assert_eq!(postorder(&parent), vec![0, 2, 1]);
    }

    #[test]
    fn the_reach_is_the_union_of_the_paths_to_the_roots() {
        // 0 -> 2 -> 4, 1 -> 2, 3 -> 4, 5 alone.
        let parent = [2, 2, 4, 4, NONE, NONE];
        assert_eq!(tree_reach(6, [0].into_iter(), |k| parent[k]), vec![0, 2, 4]);
        assert_eq!(tree_reach(6, [3, 1, 5].into_iter(), |k| parent[k]), vec![1, 2, 3, 4, 5]);
        assert!(tree_reach(6, std::iter::empty(), |k| parent[k]).is_empty());
        assert_eq!(invert(&[2, 0, 1]), vec![1, 2, 0]);
    }
}
