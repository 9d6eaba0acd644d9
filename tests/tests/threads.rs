//! A frame shared out to threads gives what one thread gives.
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::num::NonZeroUsize;

use arap::{DVec2, DeformOptions, Deformer, Handle, Threads, shapes};

#[test]
fn threaded_frames_match_one_thread() {
    // About 30 000 vertices: large enough for every part of a frame to be
    // shared out (edges, both factors), small enough for a test.
    let mesh = shapes::disk(1.0, 100).unwrap();
    let handles: Vec<Handle> = [(0.7, 0.1), (-0.6, 0.3), (0.0, -0.8)]
        .iter()
        .map(|&(x, y)| Handle::Vertex(mesh.nearest_vertex(DVec2::new(x, y))))
        .collect();
    let rest: Vec<DVec2> = handles.iter().map(|h| h.position(&mesh, mesh.positions()).unwrap()).collect();
    let targets = vec![rest[0] + DVec2::new(0.4, 0.3), rest[1] + DVec2::new(-0.2, 0.1), rest[2]];
    for low_rank in [true, false] {
        let options = |threads: usize| {
            DeformOptions::default()
                .with_threads(Threads::Count(NonZeroUsize::new(threads).unwrap()))
                .with_max_low_rank_handles(if low_rank { 48 } else { 0 })
        };
        let mut one = Deformer::new(mesh.clone(), options(1)).unwrap();
        assert_eq!(one.debug_threads(), [1, 1, 1]);
        one.set_handles(&handles).unwrap();
        let want = one.solve(&targets).unwrap();
        let moved = want.iter().zip(mesh.positions()).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(moved > 0.2, "the pose is not trivial");
        for threads in [2, 3] {
            let mut many = Deformer::new(mesh.clone(), options(threads)).unwrap();
            let used = many.debug_threads();
            assert!(used.iter().all(|&t| t == threads), "{threads} threads asked, {used:?} used");
            many.set_handles(&handles).unwrap();
            let got = many.solve(&targets).unwrap();
            let worst = got.iter().zip(&want).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
            // Rounding only: the edges are summed in another order, the
            // top of the tree in other groups. (The low-rank and the direct
            // solve of one thread differ by 5e-10 on this mesh too.)
            assert!(worst < 1e-8, "low rank {low_rank}, {threads} threads: off by {worst:e}");
            // And a second frame from the reused buffers.
            let again = many.solve(&targets).unwrap();
            assert_eq!(again, got);
        }
    }
}
