//! Tests of minimum degree: valid permutations, no fill on trees, dense rows
//! last, the halo, and fill within a bound of SuiteSparse's on grids.

use super::*;
use crate::ordering::Ordering;
use crate::ordering::graph::lower_adjacency;
use crate::symbolic::SymbolicCholesky;
use crate::test_util::{SplitMix, grid_laplacian, symmetric};
use nalgebra_sparse::CscMatrix;
use proptest::prelude::*;

fn is_permutation(perm: &[usize], n: usize) -> bool {
    let mut seen = vec![false; n];
    perm.len() == n && perm.iter().all(|&p| p < n && !std::mem::replace(&mut seen[p], true))
}

fn nnz_l(a: &CscMatrix<f64>, ordering: Ordering) -> usize {
    SymbolicCholesky::new(a, ordering).expect("square matrix").nnz_l()
}

#[test]
fn amd_beats_natural_order_on_grid_laplacians() {
    for (k, min_ratio) in [(100, 5.0), (300, 8.0)] {
        let a = grid_laplacian(k, k, 0.0);
        let natural = nnz_l(&a, Ordering::Natural);
        let amd = nnz_l(&a, Ordering::Amd);
        eprintln!("{k}x{k} grid: nnz(L) natural = {natural}, AMD = {amd}");
        #[allow(clippy::cast_precision_loss)]
        let ratio = natural as f64 / amd as f64;
        assert!(ratio >= min_ratio, "{k}x{k}: AMD gives {amd}, natural {natural} (ratio {ratio:.2} < {min_ratio})");
    }
}

#[test]
fn amd_is_no_worse_than_a_reference_bound_on_a_100_grid() {
    // SuiteSparse AMD gives nnz(L) = 206 332 (diagonal included) on
    // this matrix (measured with SuiteSparse's `amd_order`, default
    // parameters). A broken degree update, absorption or supervariable
    // detection easily costs 20 % or more.
    let a = grid_laplacian(100, 100, 0.0);
    let amd = nnz_l(&a, Ordering::Amd);
    assert!(amd < 216_000, "nnz(L) = {amd}");
}

#[test]
fn tree_and_path_graphs_get_no_fill() {
    // A path ordered badly (middle first would fill) and a star: minimum
    // degree eliminates leaves first, so nnz(L) = n + edges exactly.
    let n = 50;
    let path: Vec<_> = (0..n).map(|i| (i, i, 2.0)).chain((1..n).map(|i| (i, i - 1, -1.0))).collect();
    let a = symmetric(n, &path, false);
    assert_eq!(nnz_l(&a, Ordering::Amd), 2 * n - 1);
    let star: Vec<_> = (0..n).map(|i| (i, i, 2.0)).chain((1..n).map(|i| (i, 0, -1.0))).collect();
    let a = symmetric(n, &star, false);
    assert_eq!(nnz_l(&a, Ordering::Amd), 2 * n - 1);
    // Natural order on the star eliminates the hub first: a dense factor.
    assert_eq!(nnz_l(&a, Ordering::Natural), n * (n + 1) / 2);
}

#[test]
fn dense_rows_are_ordered_last() {
    // Arrow matrix with a hub of degree n - 1 > max(16, 10 sqrt n), and a
    // sparse path among the other vertices.
    let n = 400;
    let mut t: Vec<_> = (0..n).map(|i| (i, i, 4.0)).collect();
    t.extend((2..n).map(|i| (i, i - 1, -1.0)));
    t.extend((1..n).map(|i| (i, 0, -1.0)));
    let a = symmetric(n, &t, true);
    let perm = Ordering::Amd.permutation(&a);
    assert!(is_permutation(&perm, n));
    assert_eq!(perm[n - 1], 0, "the dense hub goes last");
    // Path plus hub last: every column gets the hub and its successor.
    let s = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
    assert_eq!(s.nnz_l(), n + (n - 2) + (n - 1));
}

#[test]
fn empty_and_edgeless_graphs() {
    assert!(amd(Vec::new()).is_empty());
    let perm = amd(vec![Vec::new(); 7]);
    assert!(is_permutation(&perm, 7));
}

#[test]
fn halo_amd_orders_the_interior_only() {
    let mut rng = SplitMix(17);
    for _ in 0..200 {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (rng.unit() * 60.0) as usize;
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let interior = (rng.unit() * (n + 1) as f64) as usize;
        let density = rng.unit() * 0.3;
        let mut adj = vec![Vec::new(); n];
        for i in 0..n {
            for j in i + 1..n {
                if rng.unit() < density {
                    adj[i].push(j);
                    adj[j].push(i);
                }
            }
        }
        let perm = amd_with_halo(adj, interior);
        assert!(is_permutation(&perm, interior), "n = {n}, interior = {interior}: {perm:?}");
    }
}

#[test]
fn a_halo_keeps_the_border_of_a_part_from_going_first() {
    // A 12 x 12 grid patch inside a 16 x 16 grid: the outer ring of
    // width 2 is the halo, ordered last. Ordering the patch alone starts
    // at its border (fewest neighbours inside) and joins the halo up.
    let (k, w) = (16, 2);
    let a = grid_laplacian(k, k, 1.0);
    let adj = lower_adjacency(a.pattern());
    let inside = |v: usize| (w..k - w).contains(&(v % k)) && (w..k - w).contains(&(v / k));
    let interior: Vec<usize> = (0..k * k).filter(|&v| inside(v)).collect();
    let halo: Vec<usize> = (0..k * k).filter(|&v| !inside(v)).collect();
    let nodes: Vec<usize> = interior.iter().chain(&halo).copied().collect();
    let mut local = vec![0; k * k];
    for (l, &v) in nodes.iter().enumerate() {
        local[v] = l;
    }
    let local_adj: Vec<Vec<usize>> = nodes.iter().map(|&v| adj[v].iter().map(|&u| local[u]).collect()).collect();
    let interior_adj: Vec<Vec<usize>> = local_adj[..interior.len()]
        .iter()
        .map(|l| l.iter().copied().filter(|&u| u < interior.len()).collect())
        .collect();
    let fill = |order: Vec<usize>| {
        let perm: Vec<usize> = order.into_iter().map(|l| interior[l]).chain(halo.iter().copied()).collect();
        assert!(is_permutation(&perm, k * k));
        SymbolicCholesky::with_permutation(&a, &perm).expect("valid").nnz_l()
    };
    let with_halo = fill(amd_with_halo(local_adj, interior.len()));
    let alone = fill(amd(interior_adj));
    assert!(with_halo < alone, "with halo {with_halo}, alone {alone}");
}

fn random_pattern(n: usize, density: f64, seed: u64) -> CscMatrix<f64> {
    let mut rng = SplitMix(seed);
    let mut t: Vec<_> = (0..n).map(|i| (i, i, 1.0)).collect();
    for j in 0..n {
        for i in j + 1..n {
            if rng.unit() < density {
                t.push((i, j, 1.0));
            }
        }
    }
    // A few dense-ish hubs now and then.
    if n > 20 && seed.is_multiple_of(3) {
        for i in 1..n {
            if rng.unit() < 0.9 {
                t.push((i, 0, 1.0));
            }
        }
    }
    symmetric(n, &t, seed.is_multiple_of(2))
}

proptest! {
    #[test]
    fn amd_returns_a_valid_permutation(
        n in 0usize..120,
        density in 0.0f64..0.4,
        seed in any::<u64>(),
    ) {
        let a = random_pattern(n, density, seed);
        let perm = Ordering::Amd.permutation(&a);
        prop_assert!(is_permutation(&perm, n), "{perm:?}");
        let natural = Ordering::Natural.permutation(&a);
        prop_assert_eq!(natural, (0..n).collect::<Vec<_>>());
        // With the post-order of the symbolic analysis as well.
        let s = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
        prop_assert!(is_permutation(s.permutation(), n));
        for (new, &old) in s.permutation().iter().enumerate() {
            prop_assert_eq!(s.inverse_permutation()[old], new);
        }
    }

    #[test]
    fn amd_fill_is_not_worse_than_a_dense_factor(
        n in 1usize..80,
        density in 0.0f64..0.3,
        seed in any::<u64>(),
    ) {
        let a = random_pattern(n, density, seed);
        let amd = nnz_l(&a, Ordering::Amd);
        // L contains the pattern of A and fits in a dense triangle.
        let lower_off = a.triplet_iter().filter(|&(i, j, _)| i > j).count();
        prop_assert!(amd <= n * (n + 1) / 2);
        prop_assert!(amd >= n + lower_off);
    }
}
