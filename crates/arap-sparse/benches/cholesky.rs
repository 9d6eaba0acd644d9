//! Criterion benchmark of the sparse Cholesky on one size: the step-2
//! matrix of a 10k-vertex disk (refactor and 2-rhs solve).
//! Run with `cargo bench -p arap --bench cholesky`.

use std::hint::black_box;

use arap::sparse::{CholeskyFactor, Ordering, SymbolicCholesky};
use arap::{DeformOptions, Deformer};
use criterion::{Criterion, criterion_group, criterion_main};

fn cholesky_10k(c: &mut Criterion) {
    let mesh = arap::shapes::disk(1.0, 57).expect("disk");
    let deformer = Deformer::new(mesh, DeformOptions::default()).expect("deformer");
    let (_, a) = deformer.debug_matrices();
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
