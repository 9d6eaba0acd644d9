//! Sharing a frame's edge fits out to threads.
//!
//! Step 2's right-hand side gets, from every edge `(i, j)`, its rotated rest
//! edge added at `j` and subtracted at `i`. Cut the unknowns into `parts`
//! contiguous ranges: the edges with both ends in one range only write that
//! range's rows, so each range's thread can do its edges without touching
//! another's; the few edges that cross a cut are done afterwards on one
//! thread. Mesh vertices are usually numbered with some locality (rings,
//! scan lines, the order a mesher emits them), so few edges cross; where
//! they do not, the frame stays on one thread.
//!
//! The deformer stores its edges in the order this gives (each part's
//! edges together, the crossing ones last), so the parts are plain ranges.

use std::ops::Range;

/// Below this many edges the frame's fits stay on one thread (a thread
/// costs tens of microseconds to start; 60 000 edges take about a millisecond).
pub(super) const MIN_PARALLEL_EDGES: usize = 60_000;

/// At most this fraction of the edges may cross a cut (else: one thread).
const MAX_CROSSING: f64 = 0.1;

/// The edges and unknowns of each part, in the stored edge order.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct EdgeParts {
    /// The unknowns of part `p` are `bounds[p]..bounds[p + 1]`.
    pub(super) bounds: Vec<usize>,
    /// The edges of part `p` are `edges[p]..edges[p + 1]`; those from
    /// `edges[parts]` to the end cross a cut.
    pub(super) edges: Vec<usize>,
}

impl EdgeParts {
    /// The number of parts.
    pub(super) fn parts(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The edges of part `p`.
    pub(super) fn part(&self, p: usize) -> Range<usize> {
        self.edges[p]..self.edges[p + 1]
    }

    /// The edges that cross a cut, up to `edge_count`.
    pub(super) fn crossing(&self, edge_count: usize) -> Range<usize> {
        self.edges[self.parts()]..edge_count
    }
}

/// Cuts `n` unknowns into `parts` ranges of about equal edge counts for the
/// edges with ends `ends`, and returns the edge order that groups them
/// (`order[new] = old`) with the parts; `None` when one thread should do it
/// all (one part, few edges, or too many edges crossing the cuts).
pub(super) fn split_edges(ends: &[[u32; 2]], n: usize, parts: usize) -> Option<(Vec<usize>, EdgeParts)> {
    if parts < 2 || ends.len() < MIN_PARALLEL_EDGES || n < parts {
        return None;
    }
    // Cut at quantiles of the edges' lower ends.
    let mut lower: Vec<u32> = ends.iter().map(|e| e[0].min(e[1])).collect();
    lower.sort_unstable();
    let mut bounds = vec![0usize];
    for p in 1..parts {
        let cut = lower[p * lower.len() / parts] as usize;
        bounds.push(cut.max(bounds[p - 1]));
    }
    bounds.push(n);
    let part_of = |v: u32| bounds.partition_point(|&b| b <= v as usize) - 1;
    // Part of each edge, `parts` for the crossing ones; a stable sort keeps
    // the mesh's own order inside a part.
    let key: Vec<usize> = ends
        .iter()
        .map(|&[i, j]| {
            let (pi, pj) = (part_of(i), part_of(j));
            if pi == pj { pi } else { parts }
        })
        .collect();
    let crossing = key.iter().filter(|&&k| k == parts).count();
    #[allow(clippy::cast_precision_loss)]
    if crossing as f64 > MAX_CROSSING * ends.len() as f64 {
        return None;
    }
    let mut order: Vec<usize> = (0..ends.len()).collect();
    order.sort_by_key(|&e| key[e]);
    let mut edges = vec![0usize; parts + 1];
    for &k in &key {
        if k < parts {
            edges[k + 1] += 1;
        }
    }
    for p in 0..parts {
        edges[p + 1] += edges[p];
    }
    Some((order, EdgeParts { bounds, edges }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edges of an `nx x ny` grid numbered by rows, and their count.
    fn grid_edges(nx: u32, ny: u32) -> Vec<[u32; 2]> {
        let mut ends = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                let v = y * nx + x;
                if x + 1 < nx {
                    ends.push([v, v + 1]);
                }
                if y + 1 < ny {
                    ends.push([v, v + nx]);
                }
                if x + 1 < nx && y + 1 < ny {
                    ends.push([v + 1, v + nx]);
                }
            }
        }
        ends
    }

    #[test]
    fn parts_own_their_edges_and_only_crossing_edges_are_left() {
        let ends = grid_edges(150, 150);
        let n = 150 * 150;
        for parts in 2..=4 {
            let (order, split) = split_edges(&ends, n, parts).expect("a grid splits");
            assert_eq!(split.parts(), parts);
            let mut seen = order.clone();
            seen.sort_unstable();
            assert!(seen.iter().enumerate().all(|(k, &e)| k == e), "a permutation of the edges");
            for p in 0..parts {
                let rows = split.bounds[p]..split.bounds[p + 1];
                for &e in &order[split.part(p)] {
                    let [i, j] = ends[e];
                    assert!(rows.contains(&(i as usize)) && rows.contains(&(j as usize)), "edge {e} leaves part {p}");
                }
                // About equal parts.
                let size = split.part(p).len();
                assert!(size * parts * 10 > ends.len() * 8, "part {p} has {size} of {} edges", ends.len());
            }
            let crossing = split.crossing(ends.len());
            assert!(crossing.len() < ends.len() / 50, "{} crossing edges", crossing.len());
            for &e in &order[crossing] {
                let [i, j] = ends[e];
                let part_of = |v: u32| split.bounds.partition_point(|&b| b <= v as usize) - 1;
                assert_ne!(part_of(i), part_of(j), "edge {e} is in one part but left over");
            }
        }
    }

    #[test]
    fn small_or_scrambled_meshes_stay_on_one_thread() {
        assert!(split_edges(&grid_edges(20, 20), 400, 2).is_none(), "too few edges");
        assert!(split_edges(&grid_edges(150, 150), 150 * 150, 1).is_none(), "one part");
        // Numbering the vertices at random makes most edges cross.
        let n = 150 * 150;
        let scramble = |v: u32| ((u64::from(v) * 7919) % n as u64) as u32;
        let ends: Vec<[u32; 2]> = grid_edges(150, 150).iter().map(|e| e.map(scramble)).collect();
        assert!(split_edges(&ends, n, 2).is_none());
    }
}
