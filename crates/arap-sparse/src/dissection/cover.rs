//! Minimum vertex covers of bipartite graphs (König's theorem): the
//! smallest separator of the edges crossing a straight cut.

/// A minimum vertex cover `(left, right)` of the bipartite graph with left
/// nodes `0..cut.len()`, right nodes `0..n_right` and edges `cut[l]`
/// (König: from a maximum matching, the left nodes not reachable by
/// alternating paths from unmatched left nodes, plus the right nodes that
/// are).
pub(crate) fn min_vertex_cover(cut: &[Vec<usize>], n_right: usize) -> (Vec<usize>, Vec<usize>) {
    let n_left = cut.len();
    let mut match_left = vec![usize::MAX; n_left];
    let mut match_right = vec![usize::MAX; n_right];
    let mut seen = vec![usize::MAX; n_right];
    // Kuhn's augmenting paths, iteratively (stack of (left node, next edge)).
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for root in 0..n_left {
        // Greedy first.
        if let Some(&r) = cut[root].iter().find(|&&r| match_right[r] == usize::MAX) {
            match_left[root] = r;
            match_right[r] = root;
            continue;
        }
        stack.clear();
        stack.push((root, 0));
        while let Some(&mut (l, ref mut e)) = stack.last_mut() {
            if *e >= cut[l].len() {
                stack.pop();
                continue;
            }
            let r = cut[l][*e];
            *e += 1;
            if seen[r] == root {
                continue;
            }
            seen[r] = root;
            let owner = match_right[r];
            if owner == usize::MAX {
                // Augment along the stack: each left node takes the right
                // node its last explored edge leads to.
                for &(l2, e2) in &stack {
                    let r2 = cut[l2][e2 - 1];
                    match_left[l2] = r2;
                    match_right[r2] = l2;
                }
                break;
            }
            stack.push((owner, 0));
        }
    }
    // Alternating reachability from the unmatched left nodes.
    let mut reach_left = vec![false; n_left];
    let mut reach_right = vec![false; n_right];
    let mut queue: Vec<usize> = (0..n_left).filter(|&l| match_left[l] == usize::MAX).collect();
    for &l in &queue {
        reach_left[l] = true;
    }
    while let Some(l) = queue.pop() {
        for &r in &cut[l] {
            if !reach_right[r] {
                reach_right[r] = true;
                let next = match_right[r];
                if next != usize::MAX && !reach_left[next] {
                    reach_left[next] = true;
                    queue.push(next);
                }
            }
        }
    }
    let left = (0..n_left).filter(|&l| !reach_left[l]).collect();
    let right = (0..n_right).filter(|&r| reach_right[r]).collect();
    (left, right)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::SplitMix;

    #[test]
    fn vertex_cover_covers_every_edge_and_is_minimum() {
        let mut rng = SplitMix(11);
        for _ in 0..200 {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let (nl, nr) = ((rng.unit() * 7.0) as usize, (rng.unit() * 7.0) as usize);
            let cut: Vec<Vec<usize>> = (0..nl).map(|_| (0..nr).filter(|_| rng.unit() < 0.35).collect()).collect();
            let (l, r) = min_vertex_cover(&cut, nr);
            for (a, edges) in cut.iter().enumerate() {
                for b in edges {
                    assert!(l.contains(&a) || r.contains(b), "{cut:?}: edge ({a}, {b}) uncovered by {l:?} {r:?}");
                }
            }
            // Brute force minimum over all subsets.
            let mut best = usize::MAX;
            for mask in 0u32..1 << (nl + nr) {
                let ok = cut
                    .iter()
                    .enumerate()
                    .all(|(a, e)| e.iter().all(|&b| mask & (1 << a) != 0 || mask & (1 << (nl + b)) != 0));
                if ok {
                    best = best.min(mask.count_ones() as usize);
                }
            }
            assert_eq!(l.len() + r.len(), best, "{cut:?}");
        }
    }
}
