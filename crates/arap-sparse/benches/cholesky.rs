//! Criterion benchmark of the sparse Cholesky on one size: the step-2-like
//! matrix (edge Laplacian) of a 10k-vertex disk, refactor and 2-rhs solve.
//! Run with `cargo bench -p arap-sparse --features bench-support --bench cholesky`.

use std::hint::black_box;

use arap_sparse::bench_support::{TestMesh, arap_like_matrices};
use arap_sparse::{CholeskyFactor, Ordering, SymbolicCholesky};
use criterion::{Criterion, criterion_group, criterion_main};

fn cholesky_10k(c: &mut Criterion) {
    let (_, a) = arap_like_matrices(&TestMesh::disk(1.0, 57), 1e-3, 1);
    let n = a.ncols();
    let symbolic = SymbolicCholesky::new(&a, Ordering::Amd).expect("square");
    let mut factor = CholeskyFactor::new(symbolic, &a).expect("SPD");
    c.bench_function("cholesky_10k_step2_refactor", |b| b.iter(|| factor.refactor(black_box(&a)).expect("SPD")));
    let rhs: Vec<f64> = (0..2 * n).map(|i| (i % 17) as f64 - 8.0).collect();
    let mut x = rhs.clone();
    let mut scratch = Vec::new();
    c.bench_function("cholesky_10k_step2_solve2", |b| {
        b.iter(|| {
            x.copy_from_slice(&rhs);
            factor.solve_in_place(black_box(&mut x), 2, &mut scratch);
        });
    });
}

criterion_group!(benches, cholesky_10k);
criterion_main!(benches);
