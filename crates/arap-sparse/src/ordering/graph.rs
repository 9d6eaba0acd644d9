//! Graphs of a matrix pattern for the orderings: the adjacency of the
//! unknowns, and of blocks of consecutive unknowns (block AMD, and nested
//! dissection of a mesh with several unknowns per vertex).

use nalgebra_sparse::pattern::SparsityPattern;

/// Marker for "not visited yet".
const NONE: usize = usize::MAX;

/// The adjacency lists of the undirected graph of the symmetric matrix whose
/// lower triangle has the pattern `a` (diagonal entries are not edges).
pub(crate) fn lower_adjacency(a: &SparsityPattern) -> Vec<Vec<usize>> {
    let n = a.major_dim();
    let offsets = a.major_offsets();
    let rows = a.minor_indices();
    let mut count = vec![0usize; n];
    for j in 0..n {
        for &i in &rows[offsets[j]..offsets[j + 1]] {
            if i > j {
                count[i] += 1;
                count[j] += 1;
            }
        }
    }
    let mut adj: Vec<Vec<usize>> = count.iter().map(|&c| Vec::with_capacity(c)).collect();
    for j in 0..n {
        for &i in &rows[offsets[j]..offsets[j + 1]] {
            if i > j {
                adj[i].push(j);
                adj[j].push(i);
            }
        }
    }
    adj
}

/// Adjacency lists of the graph of `block x block` blocks of the symmetric
/// matrix whose lower triangle is stored in `a`: node `v` stands for the
/// unknowns `block * v .. block * v + block` (the last node may be smaller).
/// No self loops, no duplicates.
pub(crate) fn block_adjacency(a: &SparsityPattern, block: usize) -> Vec<Vec<usize>> {
    let block = block.max(1);
    let n = a.major_dim();
    let nb = n.div_ceil(block);
    let offsets = a.major_offsets();
    let rows = a.minor_indices();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); nb];
    let mut mark = vec![NONE; nb];
    // Node `u`'s neighbours are collected from the columns of its unknowns
    // (lower entries i > j give an edge between block(i) and block(j)); the
    // upper neighbours arrive from the other side below.
    for u in 0..nb {
        mark[u] = u;
        for j in u * block..((u + 1) * block).min(n) {
            for &i in &rows[offsets[j]..offsets[j + 1]] {
                let v = i / block;
                if i > j && mark[v] != u {
                    mark[v] = u;
                    adj[u].push(v);
                }
            }
        }
    }
    // Symmetrise: every (u, v) with v > u so far is stored at u only.
    let mut degree: Vec<usize> = adj.iter().map(Vec::len).collect();
    for u in 0..nb {
        for &v in &adj[u] {
            if v > u {
                degree[v] += 1;
            }
        }
    }
    let mut full: Vec<Vec<usize>> = degree.iter().map(|&d| Vec::with_capacity(d)).collect();
    for u in 0..nb {
        for &v in &adj[u] {
            if v > u {
                full[u].push(v);
                full[v].push(u);
            }
        }
    }
    full
}

/// Expand an order of block nodes (`order[new] = old node`) to the unknowns:
/// node `v` becomes `block * v .. min(block * v + block, n)`.
pub(crate) fn expand_blocks(order: &[usize], block: usize, n: usize) -> Vec<usize> {
    let block = block.max(1);
    let mut perm = Vec::with_capacity(n);
    for &v in order {
        perm.extend(v * block..((v + 1) * block).min(n));
    }
    debug_assert_eq!(perm.len(), n);
    perm
}
