//! Profile of the sparse Cholesky on the ARAP-like matrices of a disk: the
//! measurements behind `docs/performance.md` that `cargo xtask bench` does
//! not print (forward and backward substitutions apart, by supernode width,
//! after evicting the caches; the fill of the orderings).
//!
//! ```text
//! cargo bench -p arap-sparse --features bench-support --bench profile -- [options]
//! ```
//!
//! * (default) the solve profile of the step-2-like matrix (edge Laplacian)
//!   of the 100k-vertex disk; `--rings 57` for the 10k disk, `--step1` for
//!   the complex step-1 matrix, `--amd-only` to skip nested dissection,
//!   `--reps N` for the repetitions of each timing (default 20);
//! * `--fill`: nnz(L) of every ordering (ours and faer's AMD) on disks of
//!   1k, 10k and 100k vertices (`--rings 18,57,182,408` to choose);
//! * `--grid`: factor and solve times on a 316 x 316 grid Laplacian and a
//!   224 x 224 mesh with 2 x 2 blocks.
//!
//! Times are minima or medians of wall time on one thread, unless said.

use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

use arap_sparse::bench_support::{
    TestMesh, arap_like_complex, arap_like_matrices, backward_substitution, factor_values, forward_substitution,
    grid_laplacian, mesh_2x2_blocks, supernode_values, supernode_widths, thread_cpu_ms,
};
use arap_sparse::{CholeskyFactor, Complex, FactorKind, Ordering, Scalar, SymbolicCholesky, nested_dissection};
use nalgebra_sparse::CscMatrix;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| args.windows(2).find(|w| w[0] == flag).map(|w| w[1].clone());
    let has = |flag: &str| args.iter().any(|a| a == flag);
    let rings: Vec<usize> =
        value("--rings").map(|r| r.split(',').filter_map(|x| x.parse().ok()).collect()).unwrap_or_default();
    let reps = value("--reps").and_then(|r| r.parse().ok()).unwrap_or(20);
    if has("--fill") {
        fill(if rings.is_empty() { vec![18, 57, 182] } else { rings });
    } else if has("--grid") {
        grid(reps);
    } else {
        let rings = rings.first().copied().unwrap_or(182);
        let mesh = TestMesh::disk(1.0, rings);
        if has("--step1") {
            let a = arap_like_complex(&mesh, 1e-3, 1);
            profile::<Complex<f64>>("step 1 (complex)", &a, &mesh.coords, reps, has("--amd-only"));
        } else {
            let (_, a) = arap_like_matrices(&mesh, 1e-3, 1);
            profile::<f64>("step 2", &a, &mesh.coords, reps, has("--amd-only"));
        }
    }
}

/// Minimum and median of `reps` timed runs of `f`.
fn min_median(reps: usize, mut f: impl FnMut()) -> (Duration, Duration) {
    let mut times: Vec<Duration> = (0..reps.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort();
    (times[0], times[times.len() / 2])
}

/// Reads `values` once with independent sums: the bandwidth floor of a pass.
fn stream<T: Scalar>(values: &[T]) {
    let mut acc = [0.0f64; 8];
    for chunk in values.chunks_exact(8) {
        for (a, v) in acc.iter_mut().zip(chunk) {
            *a += v.re();
        }
    }
    black_box(acc);
}

/// Right-hand sides `(i % 13)` in the interleaved layout.
fn interleaved<T: Scalar>(len: usize) -> Vec<T> {
    (0..len).map(|i| T::from_re((i % 13) as f64)).collect()
}

fn profile<T: Scalar>(matrix: &str, a: &CscMatrix<T>, coords: &[[f64; 2]], reps: usize, amd_only: bool) {
    let n = a.ncols();
    println!("{matrix} matrix of a disk of {} vertices, n = {n}", coords.len());
    let floor: Vec<f64> = (0..10_000_000).map(|i| i as f64).collect();
    println!("streaming 80 MB: {:?} (min)", min_median(10, || stream(&floor)).0);
    let mut orderings = vec![("AMD", Ordering::Amd.permutation(a))];
    if !amd_only {
        orderings.push(("ND", nested_dissection(a, coords, 1)));
    }
    for (name, perm) in orderings {
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(a, &perm).expect("valid"));
        let widths = supernode_widths(&symbolic);
        let stored = supernode_values(&symbolic);
        let mut f = CholeskyFactor::with_kind(Arc::clone(&symbolic), a, FactorKind::Supernodal).expect("definite");
        let cpu = thread_cpu_ms();
        let (refactor, _) = min_median(3, || f.refactor(a).expect("definite"));
        let cpu = thread_cpu_ms().zip(cpu).map_or(f64::NAN, |(b, a)| (b - a) / 3.0);
        // Multiply-adds of the factorisation: column j (c_j values, its
        // diagonal among them) updates the later columns with the lower
        // triangle of its outer product, (c_j - 1) c_j / 2 products; a real
        // multiply-add counts 2 flops, a complex one 8.
        let madds: f64 = (0..n).map(|j| symbolic.column_count(j) as f64).map(|c| (c - 1.0) * c / 2.0).sum();
        let flops = madds * if T::IS_REAL { 2.0 } else { 8.0 };
        println!(
            "{name}: nnz(L) {}, {} supernodes, {} packed values; refactor (min) {refactor:?} ({:.2} GFLOP/s of {:.2} GFLOP), thread CPU {cpu:.0} ms (mean)",
            symbolic.nnz_l(),
            widths.len(),
            factor_values(&f).len(),
            flops / refactor.as_secs_f64() / 1e9,
            flops / 1e9,
        );
        // Warm forward and backward passes, apart, and the forward pass per width class.
        let mut y: Vec<T> = interleaved(2 * n);
        let ns = widths.len();
        let (fw, _) = min_median(3 * reps, || forward_substitution(&f, &mut y, 2, 0..ns));
        let (bw, _) = min_median(3 * reps, || backward_substitution(&f, &mut y, 2));
        let mut classes = String::new();
        for (lo, hi) in [(1, 1), (2, 2), (3, 4), (5, 8), (9, 16), (17, usize::MAX)] {
            let chosen: Vec<usize> = (0..ns).filter(|&s| (lo..=hi).contains(&widths[s])).collect();
            let values: usize = chosen.iter().map(|&s| stored[s]).sum();
            let (t, _) = min_median(3 * reps, || forward_substitution(&f, &mut y, 2, chosen.iter().copied()));
            classes += &format!(" w{lo}-{hi}: {} sn, {values} values, {t:?};", chosen.len());
        }
        println!("{name}: warm 2-rhs forward {fw:?}, backward {bw:?} (min);{classes}");
        // Whole solves, 1, 2 and 4 right-hand sides, and 2 on two threads.
        let mut scratch = Vec::new();
        for nrhs in [1, 2, 4] {
            let b: Vec<T> = interleaved(nrhs * n);
            let mut x = b.clone();
            let (min, median) = min_median(reps, || {
                x.copy_from_slice(&b);
                f.solve_in_place(&mut x, nrhs, &mut scratch);
            });
            println!("{name}: {nrhs}-rhs solve {min:?} (min), {median:?} (median)");
        }
        if f.set_threads(2) > 1 {
            let b: Vec<T> = interleaved(2 * n);
            let mut x = b.clone();
            let (min, median) = min_median(reps, || {
                x.copy_from_slice(&b);
                f.solve_in_place(&mut x, 2, &mut scratch);
            });
            println!("{name}: 2-rhs solve on two threads {min:?} (min), {median:?} (median)");
            f.set_threads(1);
        }
        // Cold passes: after reading 200 MB elsewhere, as in a frame.
        let evict: Vec<f64> = (0..25_000_000).map(|i| i as f64).collect();
        let flush = || {
            let mut acc = 0.0;
            for v in evict.iter().step_by(8) {
                acc += v;
            }
            black_box(acc);
        };
        let (mut tf, mut tb, mut ts) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..15 {
            flush();
            let t = Instant::now();
            forward_substitution(&f, &mut y, 2, 0..ns);
            tf.push(t.elapsed());
            flush();
            let t = Instant::now();
            backward_substitution(&f, &mut y, 2);
            tb.push(t.elapsed());
            y = interleaved(2 * n);
            flush();
            let t = Instant::now();
            stream(factor_values(&f));
            ts.push(t.elapsed());
        }
        for times in [&mut tf, &mut tb, &mut ts] {
            times.sort();
        }
        println!(
            "{name}: cold 2-rhs forward {:?}, backward {:?}, read of the {} MB of values {:?} (medians)",
            tf[7],
            tb[7],
            size_of_val(factor_values(&f)) / 1_000_000,
            ts[7]
        );
        let simplicial = CholeskyFactor::with_kind(Arc::clone(&symbolic), a, FactorKind::Simplicial).expect("definite");
        let b: Vec<T> = interleaved(2 * n);
        let mut x = b.clone();
        let (min, _) = min_median(reps.min(5), || {
            x.copy_from_slice(&b);
            simplicial.solve_in_place(&mut x, 2, &mut scratch);
        });
        let histogram: Vec<usize> = [1, 2, 4, 8, 16, usize::MAX]
            .iter()
            .scan(0, |lo, &hi| {
                let count = widths.iter().filter(|&&w| w > *lo && w <= hi).count();
                *lo = hi;
                Some(count)
            })
            .collect();
        println!("{name}: supernode widths <=1,2,4,8,16,more: {histogram:?}; simplicial 2-rhs solve {min:?} (min)");
    }
}

/// nnz(L) of faer's AMD (simplicial symbolic factorisation).
fn faer_amd_nnz<T>(a: &CscMatrix<T>) -> usize {
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::cholesky::{CholeskySymbolicParams, SymmetricOrdering, factorize_symbolic_cholesky};
    let n = a.ncols();
    let (offsets, rows) = (a.col_offsets(), a.row_indices());
    let mut colptr = vec![0u32];
    let mut rowidx = Vec::new();
    for j in 0..n {
        rowidx.extend(rows[offsets[j]..offsets[j + 1]].iter().filter(|&&i| i >= j).map(|&i| i as u32));
        colptr.push(rowidx.len() as u32);
    }
    let pattern = faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &colptr, None, &rowidx);
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
        ..Default::default()
    };
    factorize_symbolic_cholesky(pattern, faer::Side::Lower, SymmetricOrdering::Amd, params).expect("faer").len_val()
}

fn fill(rings: Vec<usize>) {
    println!("nnz(L) on disks (ordering times are wall time, with the symbolic analysis for AMD)");
    for rings in rings {
        let mesh = TestMesh::disk(1.0, rings);
        let (a1, a2) = arap_like_matrices(&mesh, 1e-3, 1);
        let c1 = arap_like_complex(&mesh, 1e-3, 1);
        let nnz =
            |a: &CscMatrix<f64>, perm: &[usize]| SymbolicCholesky::with_permutation(a, perm).expect("valid").nnz_l();
        let t = Instant::now();
        let nd2 = nested_dissection(&a2, &mesh.coords, 1);
        let t_nd2 = t.elapsed();
        let t = Instant::now();
        let amd2 = SymbolicCholesky::new(&a2, Ordering::Amd).expect("square").nnz_l();
        let t_amd2 = t.elapsed();
        let amd1 = SymbolicCholesky::new(&a1, Ordering::Amd).expect("square").nnz_l();
        let bamd1 = SymbolicCholesky::new(&a1, Ordering::BlockAmd { block: 2 }).expect("square").nnz_l();
        let nd1 = nnz(&a1, &nested_dissection(&a1, &mesh.coords, 2));
        let t = Instant::now();
        let nd_complex = nested_dissection(&c1, &mesh.coords, 1);
        let t_nd_complex = t.elapsed();
        let complex = SymbolicCholesky::with_permutation(&c1, &nd_complex).expect("valid").nnz_l();
        let amd_complex = SymbolicCholesky::new(&c1, Ordering::Amd).expect("square").nnz_l();
        println!(
            "disk of {} vertices: step 2: AMD {amd2} ({t_amd2:?}), ND {} ({t_nd2:?}), faer AMD {}; \
             step 1 real form: AMD {amd1}, block AMD {bamd1}, ND {nd1}, faer AMD {}; \
             step 1 complex: AMD {amd_complex}, ND {complex} ({t_nd_complex:?})",
            mesh.vertex_count(),
            nnz(&a2, &nd2),
            faer_amd_nnz(&a2),
            faer_amd_nnz(&a1),
        );
    }
}

fn grid(reps: usize) {
    for (label, a) in [
        ("316 x 316 grid Laplacian", grid_laplacian(316, 316, 1e-3)),
        ("224 x 224 mesh, 2 x 2 blocks", mesh_2x2_blocks(224, 224, 1e-3)),
    ] {
        let n = a.ncols();
        let t = Instant::now();
        let perm = Ordering::Amd.permutation(&a);
        let t_amd = t.elapsed();
        let t = Instant::now();
        let symbolic = Arc::new(SymbolicCholesky::with_permutation(&a, &perm).expect("valid"));
        let t_symbolic = t.elapsed();
        let t = Instant::now();
        let simplicial = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Simplicial).expect("SPD");
        let t_simplicial = t.elapsed();
        let t = Instant::now();
        let mut supernodal = CholeskyFactor::with_kind(Arc::clone(&symbolic), &a, FactorKind::Supernodal).expect("SPD");
        let t_supernodal = t.elapsed();
        let (t_refactor, _) = min_median(3, || supernodal.refactor(&a).expect("SPD"));
        let b: Vec<f64> = interleaved(2 * n);
        let (mut x, mut scratch) = (b.clone(), Vec::new());
        let mut solve = |f: &CholeskyFactor| {
            min_median(reps, || {
                x.copy_from_slice(&b);
                f.solve_in_place(&mut x, 2, &mut scratch);
            })
            .0
        };
        let (s_simplicial, s_supernodal) = (solve(&simplicial), solve(&supernodal));
        println!(
            "{label}: n = {n}, nnz(A) = {}, nnz(L) = {}; AMD {t_amd:?}, symbolic {t_symbolic:?}; \
             numeric simplicial {t_simplicial:?}, supernodal {t_supernodal:?}, refactor {t_refactor:?} (min); \
             2-rhs solve simplicial {s_simplicial:?}, supernodal {s_supernodal:?} (min)",
            a.nnz(),
            symbolic.nnz_l()
        );
    }
}
