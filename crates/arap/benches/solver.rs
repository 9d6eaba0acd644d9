//! Solver benchmark: our sparse Cholesky against faer and nalgebra-sparse on
//! the ARAP system matrices of disk meshes, plus the deformer's drag frame and
//! pin change times.
//!
//! Run with `cargo bench -p arap --bench solver -- --quick` (sizes up to
//! 100k vertices) or without `--quick` (up to 500k). Single-threaded
//! throughout (faer with `Par::Seq`). Times are medians, in milliseconds.
//!
//! For each mesh size and each of the two matrices (step 2: `n x n` edge
//! Laplacian plus handle terms; step 1: `2n x 2n`, interleaved unknowns) one
//! row compares nnz(L) and the symbolic, numeric, refactor and 2-rhs solve
//! times. Ours uses AMD on the step-2 matrix and geometric nested
//! dissection (2x2 blocks) on the step-1 matrix, as the deformer does, faer its AMD and whichever
//! of its simplicial or supernodal variants is faster (the letter after the
//! time says which), nalgebra-sparse (which has no fill-reducing ordering)
//! gets the matrix permuted by our ordering and is skipped where its factor
//! would take too long.
//!
//! The last line is `summary: key=value ...`; the ratios are ours / faer's on
//! the step-2 matrix at 100k vertices (`..._step1` on the step-1 matrix),
//! `solve_over_floor_100k` is our step-2 solve over the time to stream its
//! factor twice, and `frame_ratio_faer_solve_100k` our whole drag frame (one
//! thread) over faer's bare step-2 solve. `--wasm-case FILE` writes the 100k
//! mesh and handles for `cargo xtask bench`, which times the same frame in
//! Node's wasm.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use arap_sparse::{CholeskyFactor, Complex, FactorKind, Ordering, SymbolicCholesky, nested_dissection};
// The CPU time from /proc, shared with the benches of arap-sparse through
// its `bench-support` feature (enabled for this dev-dependency): one copy of
// the parsing, which a file included by path from the other crate would
// also give, but `cargo package` would not carry.
use arap::{DVec2, DeformOptions, Deformer, Handle, Mesh};
use arap_sparse::bench_support::process_cpu_ms;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky as FaerSymbolic, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, Par, Side};
use nalgebra::DMatrix;
use nalgebra_sparse::factorization::CscCholesky;
use nalgebra_sparse::{CooMatrix, CscMatrix};

/// Median wall time of up to `reps` runs of `f`, in milliseconds; stops
/// early once the runs have taken more than [`BUDGET_MS`] (at least one run).
fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut times = Vec::new();
    let mut total = 0.0;
    while times.len() < reps.max(1) && (times.is_empty() || total < BUDGET_MS) {
        let t = Instant::now();
        f();
        let ms = t.elapsed().as_secs_f64() * 1e3;
        total += ms;
        times.push(ms);
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Mean process CPU time of `reps` runs of `f` (NaN where not available;
/// the count has a 10 ms resolution, so only a mean over many runs is
/// meaningful).
fn mean_cpu_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    let start = process_cpu_ms();
    for _ in 0..reps.max(1) {
        f();
    }
    match (start, process_cpu_ms()) {
        (Some(a), Some(b)) => (b - a) / reps.max(1) as f64,
        _ => f64::NAN,
    }
}

/// Time budget of one repeated measurement.
const BUDGET_MS: f64 = 1000.0;

fn once_ms<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let v = f();
    (v, t.elapsed().as_secs_f64() * 1e3)
}

/// Deterministic right-hand sides.
fn rhs(n: usize, nrhs: usize) -> Vec<f64> {
    (0..n * nrhs).map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0).collect()
}

/// Computes a fill-reducing permutation.
type OrderFn<'a> = dyn Fn() -> Vec<usize> + 'a;

/// One matrix's measurements.
#[derive(Debug, Default, Clone)]
struct Row {
    n: usize,
    nnz: [usize; 3],
    symbolic: [f64; 2],
    numeric: [f64; 3],
    refactor: [f64; 3],
    solve: [f64; 3],
    faer_numeric_variant: char,
    faer_solve_variant: char,
    residual: f64,
    /// Time to stream `2 nnz(L)` values (the bandwidth floor of our solve).
    stream: f64,
    /// Our 2-rhs solve on two threads (0 when the factor is too small to split).
    solve_two_threads: f64,
}

/// A timed operation kept for the interleaved re-measurement.
type Timed<'a> = Box<dyn FnMut() + 'a>;

fn ours<'a>(
    a: &'a CscMatrix<f64>,
    order: &OrderFn<'_>,
    reps: usize,
    row: &mut Row,
) -> (Vec<usize>, Timed<'a>, Timed<'a>) {
    let ((symbolic, perm), t_sym) = once_ms(|| {
        let perm = order();
        let s = SymbolicCholesky::with_permutation(a, &perm).expect("square");
        (s, perm)
    });
    let symbolic = Arc::new(symbolic);
    row.n = a.ncols();
    row.nnz[0] = symbolic.nnz_l();
    row.symbolic[0] = t_sym;
    let (factor, t_num) = once_ms(|| CholeskyFactor::new(Arc::clone(&symbolic), a).expect("SPD"));
    row.numeric[0] = t_num;
    let mut factor = factor;
    // The refactor and solve times come from the runs in turn with faer's
    // (see `interleaved_medians`); one solve here gives the residual.
    let b = rhs(a.ncols(), 2);
    let mut x = b.clone();
    let mut scratch = Vec::new();
    factor.solve_in_place(&mut x, 2, &mut scratch);
    row.residual = residual(a, &x[..a.ncols()], &b[..a.ncols()]);
    // The same solve sharing the elimination tree out to two threads.
    if factor.set_threads(2) > 1 {
        row.solve_two_threads = median_ms(reps * 2, || {
            x.copy_from_slice(&b);
            factor.solve_in_place(&mut x, 2, &mut scratch);
        });
    }
    factor.set_threads(1);
    // The least any substitution pair must read: every value of L twice.
    let floor_bytes = 2 * 8 * symbolic.nnz_l();
    black_box(stream_sum(floor_bytes)); // allocate and fill outside the timing
    row.stream = median_ms(reps * 2, || {
        black_box(stream_sum(floor_bytes));
    });
    let factor = std::rc::Rc::new(std::cell::RefCell::new(factor));
    let refactor: Timed<'a> = {
        let factor = std::rc::Rc::clone(&factor);
        Box::new(move || factor.borrow_mut().refactor(a).expect("SPD"))
    };
    let solve: Timed<'a> = Box::new(move || {
        x.copy_from_slice(&b);
        factor.borrow().solve_in_place(&mut x, 2, &mut scratch);
    });
    (perm, solve, refactor)
}

/// Median times of `ops` run in turn, `reps` rounds (within the time
/// budget): on a noisy machine, a change of load then hits all of them
/// alike instead of whichever was measured at the time.
fn interleaved_medians(reps: usize, ops: &mut [&mut Timed<'_>]) -> Vec<f64> {
    let mut times = vec![Vec::new(); ops.len()];
    let start = Instant::now();
    while times[0].len() < reps.max(1) && (times[0].is_empty() || start.elapsed().as_secs_f64() * 1e3 < 2.0 * BUDGET_MS)
    {
        for (op, t) in ops.iter_mut().zip(&mut times) {
            t.push(once_ms(&mut **op).1);
        }
    }
    times
        .iter_mut()
        .map(|t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect()
}

/// Reads `bytes` of f64s (a buffer kept between calls) as fast as this core
/// can, and returns their sum: the memory-bandwidth floor of a solve.
fn stream_sum(bytes: usize) -> f64 {
    thread_local! {
        static BUFFER: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    BUFFER.with(|buffer| {
        let mut buffer = buffer.borrow_mut();
        let len = bytes / 8;
        if buffer.len() != len {
            *buffer = (0..len).map(|i| (i % 17) as f64).collect();
        }
        let mut acc = [0.0f64; 8];
        for chunk in buffer.chunks_exact(8) {
            for (a, v) in acc.iter_mut().zip(chunk) {
                *a += v;
            }
        }
        acc.iter().sum()
    })
}

/// `‖A x − b‖∞ / ‖b‖∞` with `a` holding the lower triangle.
fn residual(a: &CscMatrix<f64>, x: &[f64], b: &[f64]) -> f64 {
    let mut r: Vec<f64> = b.iter().map(|v| -v).collect();
    for (i, j, &v) in a.triplet_iter() {
        if i >= j {
            r[i] += v * x[j];
            if i != j {
                r[j] += v * x[i];
            }
        }
    }
    r.iter().fold(0.0f64, |m, v| m.max(v.abs())) / b.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// faer's measurements; returns its faster solve and factorisation for the
/// interleaved re-measurement.
/// `a`'s pattern with faer's `u32` indices: column pointers, row indices.
fn u32_pattern(a: &CscMatrix<f64>) -> (Vec<u32>, Vec<u32>) {
    let narrow = |v: &[usize]| v.iter().map(|&x| u32::try_from(x).expect("fits")).collect();
    (narrow(a.col_offsets()), narrow(a.row_indices()))
}

fn faer<'a>(
    a: &'a CscMatrix<f64>,
    pattern: &'a (Vec<u32>, Vec<u32>),
    reps: usize,
    row: &mut Row,
) -> (Timed<'a>, Timed<'a>) {
    let n = a.ncols();
    let pattern = SymbolicSparseColMatRef::new_checked(n, n, &pattern.0, None, &pattern.1);
    let mat = SparseColMatRef::new(pattern, a.values());
    let b = rhs(n, 2);
    let mut best_num = (f64::INFINITY, ' ');
    let mut best_solve = (f64::INFINITY, ' ');
    let mut kept_solve: Option<Timed<'a>> = None;
    let mut kept_factor: Option<Timed<'a>> = None;
    let mut best_sym = f64::INFINITY;
    for (threshold, letter) in
        [(SupernodalThreshold::FORCE_SIMPLICIAL, 's'), (SupernodalThreshold::FORCE_SUPERNODAL, 'S')]
    {
        let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: threshold, ..Default::default() };
        let (symbolic, t_sym): (FaerSymbolic<u32>, f64) = once_ms(|| {
            factorize_symbolic_cholesky(pattern, Side::Lower, SymmetricOrdering::Amd, params).expect("faer")
        });
        best_sym = best_sym.min(t_sym);
        if letter == 's' {
            row.nnz[1] = symbolic.len_val();
        }
        let symbolic = std::rc::Rc::new(symbolic);
        let values = std::rc::Rc::new(std::cell::RefCell::new(vec![0.0f64; symbolic.len_val()]));
        let mut factor_once: Timed<'a> = {
            let (symbolic, values) = (std::rc::Rc::clone(&symbolic), std::rc::Rc::clone(&values));
            let mut buf = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
            Box::new(move || {
                symbolic
                    .factorize_numeric_llt(
                        &mut values.borrow_mut(),
                        mat,
                        Side::Lower,
                        Default::default(),
                        Par::Seq,
                        MemStack::new(&mut buf),
                        Default::default(),
                    )
                    .map(|_| ())
                    .expect("faer SPD");
            })
        };
        let (_, t_num) = once_ms(&mut factor_once);
        let t_re = median_ms(reps.min(5), &mut factor_once);
        let mut sbuf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(2, Par::Seq));
        let mut x = Mat::<f64>::zeros(n, 2);
        let b = b.clone();
        let mut solve: Timed<'a> = Box::new(move || {
            for c in 0..2 {
                for i in 0..n {
                    x[(i, c)] = b[c * n + i];
                }
            }
            let values = values.borrow();
            let llt = LltRef::<'_, u32, f64>::new(&symbolic, &values);
            llt.solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, MemStack::new(&mut sbuf));
            black_box(&x);
        });
        let t_solve = median_ms(reps * 2, &mut solve);
        if t_num.min(t_re) < best_num.0 {
            best_num = (t_num.min(t_re), letter);
            row.numeric[1] = t_num;
            row.refactor[1] = t_re;
            kept_factor = Some(factor_once);
        }
        if t_solve < best_solve.0 {
            best_solve = (t_solve, letter);
            kept_solve = Some(solve);
        }
    }
    row.symbolic[1] = best_sym;
    row.solve[1] = best_solve.0;
    row.faer_numeric_variant = best_num.1;
    row.faer_solve_variant = best_solve.1;
    (kept_solve.expect("a faer solve"), kept_factor.expect("a faer factorisation"))
}

/// nalgebra-sparse's `CscCholesky` on `P A Pᵀ` (full symmetric storage).
fn nalgebra(a: &CscMatrix<f64>, perm: &[usize], reps: usize, row: &mut Row) {
    let n = a.ncols();
    let mut iperm = vec![0; n];
    for (new, &old) in perm.iter().enumerate() {
        iperm[old] = new;
    }
    let mut coo = CooMatrix::new(n, n);
    for (i, j, &v) in a.triplet_iter() {
        if i >= j {
            coo.push(iperm[i], iperm[j], v);
            if i != j {
                coo.push(iperm[j], iperm[i], v);
            }
        }
    }
    let full = CscMatrix::from(&coo);
    let (factor, t_num) = once_ms(|| CscCholesky::factor(&full).expect("SPD"));
    row.nnz[2] = factor.l().nnz();
    row.numeric[2] = t_num;
    let mut factor = factor;
    row.refactor[2] = median_ms(reps.min(3), || factor.refactor(full.values()).expect("SPD"));
    let b = DMatrix::from_column_slice(n, 2, &rhs(n, 2));
    row.solve[2] = median_ms(reps, || {
        black_box(factor.solve(&b));
    });
}

/// Vertex handles near `count` points on a circle of radius 0.7.
fn handles(mesh: &Mesh, count: usize) -> Vec<Handle> {
    (0..count)
        .map(|k| {
            let angle = std::f64::consts::TAU * k as f64 / count as f64 + 0.3;
            Handle::Vertex(mesh.nearest_vertex(DVec2::from_angle(angle) * 0.7))
        })
        .collect()
}

/// Writes `mesh` and the drag frame's handles (see [`deformer_times`]) as
/// `{"positions": [x, y, ...], "triangles": [...], "handles": [...]}`.
fn write_wasm_case(path: &std::path::Path, mesh: &Mesh) {
    let mut text = String::from("{\"positions\":[");
    let numbers: Vec<String> = mesh.positions().iter().flat_map(|p| [p.x, p.y]).map(|v| format!("{v:?}")).collect();
    text.push_str(&numbers.join(","));
    text.push_str("],\"triangles\":[");
    let indices: Vec<String> = mesh.triangles().iter().flatten().map(u32::to_string).collect();
    text.push_str(&indices.join(","));
    text.push_str("],\"handles\":[");
    let vertices: Vec<String> = handles(mesh, 6)
        .iter()
        .filter_map(|h| match h {
            Handle::Vertex(v) => Some(v.to_string()),
            Handle::Point { .. } => None,
        })
        .collect();
    text.push_str(&vertices.join(","));
    text.push_str("]}");
    std::fs::write(path, text).expect("write the wasm case");
}

/// Median drag frame (wall, process CPU), and pin add / pin remove (6 <-> 7 handles).
fn deformer_times(deformer: &mut Deformer, reps: usize) -> (f64, f64, f64, f64) {
    let mesh = deformer.mesh().clone();
    let six = handles(&mesh, 6);
    let mut seven = six.clone();
    seven.push(Handle::Vertex(mesh.nearest_vertex(DVec2::new(0.1, -0.2))));
    deformer.set_handles(&six).expect("handles");
    let rest: Vec<DVec2> = six.iter().map(|h| h.position(&mesh, mesh.positions()).expect("on mesh")).collect();
    let mut out = Vec::new();
    let mut frame = 0usize;
    let mut targets = rest.clone();
    deformer.solve_into(&targets, &mut out).expect("solve");
    let drag = median_ms(reps * 3, || {
        frame += 1;
        targets[0] = rest[0] + DVec2::new(0.002 * frame as f64, 0.001 * frame as f64);
        deformer.solve_into(&targets, &mut out).expect("solve");
    });
    let drag_cpu = mean_cpu_ms(reps * 20, || {
        frame += 1;
        targets[0] = rest[0] + DVec2::new(0.002 * frame as f64, 0.001 * frame as f64);
        deformer.solve_into(&targets, &mut out).expect("solve");
    });
    black_box(&out);
    let mut add = Vec::new();
    let mut remove = Vec::new();
    let start = Instant::now();
    while add.len() < reps.min(5) && (add.is_empty() || start.elapsed().as_secs_f64() * 1e3 < 2.0 * BUDGET_MS) {
        add.push(once_ms(|| deformer.set_handles(&seven).expect("handles")).1);
        remove.push(once_ms(|| deformer.set_handles(&six).expect("handles")).1);
    }
    add.sort_by(f64::total_cmp);
    remove.sort_by(f64::total_cmp);
    (drag, drag_cpu, add[add.len() / 2], remove[remove.len() / 2])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let sizes: &[(u32, &str)] = if quick {
        &[(18, "1k"), (57, "10k"), (182, "100k")]
    } else {
        &[(18, "1k"), (57, "10k"), (182, "100k"), (408, "500k")]
    };
    // Development filters: `--size 100k` (repeatable) runs only those sizes,
    // `--no-deformer`, `--no-nalgebra` and `--deformer-only` skip those parts,
    // `--matrix step2` (repeatable) measures only those matrices.
    let only: Vec<&str> = args.windows(2).filter(|w| w[0] == "--size").map(|w| w[1].as_str()).collect();
    let sizes: Vec<(u32, &str)> = sizes.iter().copied().filter(|(_, l)| only.is_empty() || only.contains(l)).collect();
    let with_deformer = !args.iter().any(|a| a == "--no-deformer");
    let with_nalgebra = !args.iter().any(|a| a == "--no-nalgebra");
    let with_matrices = !args.iter().any(|a| a == "--deformer-only");
    let only_matrices: Vec<&str> = args.windows(2).filter(|w| w[0] == "--matrix").map(|w| w[1].as_str()).collect();
    println!(
        "arap solver benchmark: disk meshes, times in ms (median); ours / faer / nalgebra-sparse, each on one thread (the deformer: the default threads)"
    );
    println!(
        "faer: AMD, best of simplicial (s) and supernodal (S); nalgebra: on our ordering, '-' = skipped (too slow); floor: streaming 2 nnz(L) values"
    );
    println!(
        "{:>5} {:>6} {:>8} | {:>26} | {:>15} | {:>24} | {:>22} | {:>21} | {:>8} | {:>8}",
        "size",
        "matrix",
        "n",
        "nnz(L) ours/faer/nalg",
        "symbolic o/f",
        "numeric o/f/nalg",
        "refactor o/f/nalg",
        "solve2 o/f/nalg",
        "floor",
        "residual"
    );
    let mut summary: Vec<(String, f64)> = Vec::new();
    // At 100k: our step-2 solve, faer's, and the streaming floor (for the
    // frame and floor ratios), and our drag frame on one thread.
    let mut step2_100k: Option<(f64, f64, f64)> = None;
    let mut frame_100k_one_thread: Option<f64> = None;
    // `--wasm-case FILE`: writes the 100k mesh and its handles as JSON, for
    // `cargo xtask bench` to time the same frame in Node's wasm.
    let wasm_case = args.windows(2).find(|w| w[0] == "--wasm-case").map(|w| std::path::PathBuf::from(&w[1]));
    let mut deformer_lines = Vec::new();
    let mut order_lines = Vec::new();
    let mut threads_lines = Vec::new();
    for &(rings, label) in &sizes {
        let mesh = arap::shapes::disk(1.0, rings).expect("disk");
        let nv = mesh.vertex_count();
        let reps = if nv > 200_000 {
            3
        } else if nv > 50_000 {
            5
        } else {
            15
        };
        let (mut deformer, t_new) =
            once_ms(|| Deformer::new(mesh.clone(), DeformOptions::default()).expect("deformer"));
        let (a1, a2) = deformer.debug_matrices();
        let coords: Vec<[f64; 2]> = mesh.positions().iter().map(|p| [p.x, p.y]).collect();
        // As the deformer orders step 2 (see `Step2Factor::new` in `deformer/factor.rs`).
        let step2_order = || Ordering::Amd.permutation(&a2);
        let step1_order = || nested_dissection(&a1, &coords, 2);
        let step2_alt = || nested_dissection(&a2, &coords, 1);
        let step1_alt = || Ordering::BlockAmd { block: 2 }.permutation(&a1);
        let nnz = |a: &CscMatrix<f64>, perm: Vec<usize>| {
            SymbolicCholesky::with_permutation(a, &perm).expect("square").nnz_l()
        };
        let alt = if with_matrices {
            [("step2 ND", nnz(&a2, step2_alt())), ("step1 block AMD", nnz(&a1, step1_alt()))]
        } else {
            [("step2 ND", 0), ("step1 block AMD", 0)]
        };
        let matrices: [(&str, &CscMatrix<f64>, &OrderFn<'_>); 2] =
            [("step2", &a2, &step2_order), ("step1", &a1, &step1_order)];
        let mut faer_step1 = None;
        for (name, a, order) in matrices
            .into_iter()
            .filter(|(name, ..)| with_matrices && (only_matrices.is_empty() || only_matrices.contains(name)))
        {
            let mut row = Row::default();
            let faer_pattern = u32_pattern(a);
            let (perm, mut our_solve, mut our_refactor) = ours(a, order, reps, &mut row);
            let (mut faer_solve, mut faer_factor) = faer(a, &faer_pattern, reps, &mut row);
            // The ratios come from runs in turn (see `interleaved_medians`).
            let solves = interleaved_medians(reps * 4, &mut [&mut our_solve, &mut faer_solve]);
            let factors = interleaved_medians(reps.min(5), &mut [&mut our_refactor, &mut faer_factor]);
            (row.solve[0], row.solve[1]) = (solves[0], solves[1]);
            (row.refactor[0], row.refactor[1]) = (factors[0], factors[1]);
            row.numeric[1] = row.numeric[1].min(factors[1]);
            drop((our_solve, our_refactor, faer_solve, faer_factor));
            // nalgebra-sparse's factorisation is simplicial and slow: only
            // where it takes seconds, not minutes.
            if with_nalgebra && row.nnz[0] < if quick { 6_000_000 } else { 12_000_000 } {
                nalgebra(a, &perm, reps, &mut row);
            }
            let nal = |v: f64, present: bool| if present { format!("{v:.1}") } else { "-".to_string() };
            let has_nal = row.nnz[2] > 0;
            println!(
                "{:>5} {:>6} {:>8} | {:>26} | {:>15} | {:>24} | {:>22} | {:>21} | {:>8.2} | {:>8.1e}",
                label,
                name,
                row.n,
                format!("{}/{}/{}", row.nnz[0], row.nnz[1], if has_nal { row.nnz[2].to_string() } else { "-".into() }),
                format!("{:.1}/{:.1}", row.symbolic[0], row.symbolic[1]),
                format!(
                    "{:.1}/{:.1}{}/{}",
                    row.numeric[0],
                    row.numeric[1].min(row.refactor[1]),
                    row.faer_numeric_variant,
                    nal(row.numeric[2], has_nal)
                ),
                format!("{:.1}/{:.1}/{}", row.refactor[0], row.refactor[1], nal(row.refactor[2], has_nal)),
                format!(
                    "{:.2}/{:.2}{}/{}",
                    row.solve[0],
                    row.solve[1],
                    row.faer_solve_variant,
                    nal(row.solve[2], has_nal)
                ),
                row.stream,
                row.residual
            );
            if label == "100k" && name == "step2" {
                step2_100k = Some((row.solve[0], row.solve[1], row.stream));
            }
            if label == "100k" {
                let suffix = if name == "step2" { "" } else { "_step1" };
                summary.push((format!("solve_ratio_faer_100k{suffix}"), row.solve[0] / row.solve[1]));
                // What the ratio would be if our solve ran at this core's
                // streaming bandwidth (reading L twice and nothing else).
                summary.push((format!("solve_floor_ratio_faer_100k{suffix}"), row.stream / row.solve[1]));
                // Against faer's faster variant, refactor (warm) against
                // refactor: both reuse their analysis and buffers.
                summary.push((
                    format!("factor_ratio_faer_100k{suffix}"),
                    row.refactor[0] / row.numeric[1].min(row.refactor[1]),
                ));
                summary.push((format!("nnz_ratio_faer_100k{suffix}"), row.nnz[0] as f64 / row.nnz[1] as f64));
            }
            if row.solve_two_threads > 0.0 {
                threads_lines.push(format!(
                    "{label:>5} {name}: 2-rhs solve on two threads {:.2} ms (one thread {:.2}, faer {:.2})",
                    row.solve_two_threads, row.solve[0], row.solve[1]
                ));
                if label == "100k" && name == "step2" {
                    summary.push(("solve_ratio_faer_100k_two_threads".into(), row.solve_two_threads / row.solve[1]));
                }
            }
            if name == "step1" {
                faer_step1 = Some((row.numeric[1].min(row.refactor[1]), row.solve[1], row.nnz[1]));
            }
        }
        if let Some((faer_factor, faer_solve, faer_nnz)) = faer_step1 {
            // What the deformer factors for step 1: the same problem as a
            // complex Hermitian n x n matrix.
            let h = deformer.debug_similarity_complex();
            let perm = nested_dissection(&h, &coords, 1);
            let (factor, t_new) = once_ms(|| {
                let symbolic = SymbolicCholesky::with_permutation(&h, &perm).expect("valid");
                CholeskyFactor::with_kind(symbolic, &h, FactorKind::Supernodal).expect("definite")
            });
            let mut factor = factor;
            let t_re = median_ms(reps.min(5), || factor.refactor(&h).expect("definite"));
            // Two real right-hand sides of the real form are two complex ones.
            let b: Vec<Complex<f64>> =
                rhs(2 * h.ncols(), 2).chunks_exact(2).map(|p| Complex::new(p[0], p[1])).collect();
            let (mut x, mut scratch) = (b.clone(), Vec::new());
            let t_solve = median_ms(reps * 2, || {
                x.copy_from_slice(&b);
                // One at a time, as the deformer solves step 1.
                let (x0, x1) = x.split_at_mut(h.ncols());
                factor.solve_in_place(x0, 1, &mut scratch);
                factor.solve_in_place(x1, 1, &mut scratch);
            });
            println!(
                "{label:>5} step1 as Hermitian (ours, ND): nnz(L) {} complex = {} reals (faer, real form: {faer_nnz}), analyse + factor {t_new:.1} ms, refactor {t_re:.1} ms (faer {faer_factor:.1}), 2 solves {t_solve:.2} ms (faer {faer_solve:.2})",
                factor.nnz_l(),
                2 * factor.nnz_l(),
            );
            if label == "100k" {
                summary.push(("factor_ratio_faer_100k_step1_hermitian".into(), t_re / faer_factor));
                summary.push(("solve_ratio_faer_100k_step1_hermitian".into(), t_solve / faer_solve));
            }
        }
        if with_matrices {
            order_lines.push(format!(
                "{label:>5}: nnz(L) with the other orderings: {} = {}, {} = {}",
                alt[0].0, alt[0].1, alt[1].0, alt[1].1
            ));
        }
        if !with_deformer {
            continue;
        }
        let (drag, drag_cpu, add, remove) = deformer_times(&mut deformer, reps);
        let used = deformer.debug_threads();
        // The same frame on one thread, where the default shares it out.
        let one_thread = if used.iter().any(|&t| t > 1) {
            let options = DeformOptions::default().with_threads(arap::Threads::ONE);
            let mut single = Deformer::new(mesh.clone(), options).expect("deformer");
            let (drag1, cpu1, _, _) = deformer_times(&mut single, reps);
            if label == "100k" {
                summary.push(("drag_ms_100k_one_thread".into(), drag1));
                frame_100k_one_thread = Some(drag1);
            }
            format!(", on one thread {drag1:.2} ms (CPU {cpu1:.2} ms)")
        } else {
            String::new()
        };
        deformer_lines.push(format!(
            "{label:>5}: {nv:>7} vertices, Deformer::new {t_new:.1} ms, drag frame {drag:.2} ms (threads: edges {}, step-1 solves {}, step-2 solves {}; CPU {drag_cpu:.2} ms){one_thread}, pin add {add:.1} ms, pin remove {remove:.1} ms",
            used[0], used[1], used[2]
        ));
        // The other modes and starch on the same deformer (no new factorisation
        // for a mode; starch is one numeric refactorisation, timed).
        let mut mode_times = Vec::new();
        for mode in [arap::DeformMode::Distort, arap::DeformMode::Rigid] {
            deformer.set_mode(mode);
            let (drag_mode, _, _, _) = deformer_times(&mut deformer, reps);
            mode_times.push((mode.name(), drag_mode));
        }
        // A rigid drag frame as the editor makes it on big meshes: the two
        // steps and one iteration (the others follow once the pins hold still).
        let rigid_one = {
            let six = handles(&mesh, 6);
            deformer.set_handles(&six).expect("handles");
            let rest: Vec<arap::PinTarget> = six
                .iter()
                .map(|h| arap::PinTarget::at(h.position(&mesh, mesh.positions()).expect("on mesh")))
                .collect();
            let (mut targets, mut out, mut frame) = (rest.clone(), Vec::new(), 0usize);
            median_ms(reps * 3, || {
                frame += 1;
                targets[0].position = rest[0].position + DVec2::new(0.002, 0.001) * frame as f64;
                deformer.solve_pins_partly_into(&targets, 1, &mut out).expect("solve");
            })
        };
        mode_times.push(("rigid_one_iteration", rigid_one));
        deformer.set_mode(arap::DeformMode::Normal);
        // A turning pin: the first of the six handles made advanced (one
        // pin-set change) and turned a little more each frame, which changes
        // only right-hand sides, against the same six as position pins with
        // the first dragged, timed in turn (the machine's noise is larger
        // than the difference).
        let six = handles(&mesh, 6);
        let plain: Vec<arap::Pin> = six.iter().map(|&h| arap::Pin::position(h)).collect();
        let mut turning = plain.clone();
        turning[0] = arap::Pin::advanced(six[0]);
        let rest_targets: Vec<arap::PinTarget> =
            six.iter().map(|h| arap::PinTarget::at(h.position(&mesh, mesh.positions()).expect("on mesh"))).collect();
        let mut pin_targets = rest_targets.clone();
        let mut posed = Vec::new();
        let mut frame = 0usize;
        let (mut plain_ms, mut turning_ms) = (Vec::new(), Vec::new());
        for _ in 0..3 {
            deformer.set_pins(&plain).expect("pins");
            pin_targets.clone_from(&rest_targets);
            plain_ms.push(median_ms(reps, || {
                frame += 1;
                pin_targets[0].position = rest_targets[0].position + DVec2::new(0.002, 0.001) * frame as f64;
                deformer.solve_pins_into(&pin_targets, &mut posed).expect("solve");
            }));
            deformer.set_pins(&turning).expect("pins");
            pin_targets.clone_from(&rest_targets);
            turning_ms.push(median_ms(reps, || {
                frame += 1;
                pin_targets[0] = rest_targets[0].with_rotation(0.002 * frame as f64);
                deformer.solve_pins_into(&pin_targets, &mut posed).expect("solve");
            }));
        }
        black_box(&posed);
        let median3 = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[1]
        };
        let (drag_plain, drag_turning) = (median3(plain_ms), median3(turning_ms));
        let field = arap::starch_field(
            &mesh,
            &[arap::StarchPin { vertex: mesh.nearest_vertex(DVec2::ZERO), amount: 1.0, extent: 0.3 }],
        )
        .expect("starch");
        let (_, t_starch) = once_ms(|| deformer.set_stiffness(&field).expect("starch"));
        let (drag_starch, _, _, _) = deformer_times(&mut deformer, reps);
        deformer_lines.push(format!(
            "{label:>5}: drag frame by mode: distort {:.2} ms, normal {drag:.2} ms, rigid {:.2} ms (with one iteration, as the editor drags big meshes: {:.2} ms); turning an advanced pin {drag_turning:.2} ms (dragging a position pin {drag_plain:.2} ms); set starch {t_starch:.1} ms, drag with starch {drag_starch:.2} ms",
            mode_times[0].1, mode_times[1].1, mode_times[2].1
        ));
        if label == "10k" || label == "100k" {
            for (name, t) in &mode_times {
                summary.push((format!("drag_ms_{label}_{name}"), *t));
            }
            summary.push((format!("starch_change_ms_{label}"), t_starch));
            summary.push((format!("turning_pin_ratio_{label}"), drag_turning / drag_plain));
        }
        if label == "10k" {
            summary.push(("drag_ms_10k".into(), drag));
        }
        if label == "100k" {
            summary.push(("drag_ms_100k".into(), drag));
            summary.push(("pin_change_ms_100k".into(), add.max(remove)));
            // The default used one thread: that frame is the one-thread frame.
            frame_100k_one_thread.get_or_insert(drag);
            if let Some(path) = &wasm_case {
                write_wasm_case(path, &mesh);
            }
        }
    }
    if let Some((ours, faer, stream)) = step2_100k {
        // Our step-2 solve against the time to stream its factor twice.
        summary.push(("solve_over_floor_100k".into(), ours / stream));
        if let Some(frame) = frame_100k_one_thread {
            // A whole drag frame (both steps, fits, output) against faer's
            // bare step-2 solve with two right-hand sides, both one thread.
            summary.push(("frame_ratio_faer_solve_100k".into(), frame / faer));
        }
    }
    for line in order_lines.iter().chain(&threads_lines) {
        println!("{line}");
    }
    println!("deformer (6 vertex handles, pin change 6 <-> 7):");
    for line in deformer_lines {
        println!("{line}");
    }
    let order = [
        "drag_ms_10k",
        "drag_ms_100k",
        "pin_change_ms_100k",
        "solve_ratio_faer_100k",
        "factor_ratio_faer_100k",
        "nnz_ratio_faer_100k",
    ];
    let mut keys: Vec<&(String, f64)> = Vec::new();
    for k in order {
        keys.extend(summary.iter().filter(|(name, _)| name == k));
    }
    keys.extend(summary.iter().filter(|(name, _)| !order.contains(&name.as_str())));
    let line: Vec<String> = keys.iter().map(|(k, v)| format!("{k}={v:.3}")).collect();
    println!("summary: {}", line.join(" "));
}
