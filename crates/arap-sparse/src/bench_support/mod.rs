//! Helpers for the benchmarks of this workspace (feature `bench-support`,
//! off by default; not part of the stable API).
//!
//! One copy of what the benchmarks of `arap-sparse` and of `arap` share: the
//! CPU time from `/proc`; matrices on grids and matrices shaped like the
//! ARAP systems on plain coordinate and triangle arrays ([`TestMesh`]),
//! which the unit tests of this crate use as well; and the hooks of the solve profile
//! (`benches/profile.rs`) into the substitutions.

mod grids;
mod meshes;

pub use grids::{grid_laplacian, grid_laplacian_lower, mesh_2x2_blocks};
pub use meshes::{TestMesh, arap_like_complex, arap_like_matrices};

use crate::factor::CholeskyFactor;
use crate::scalar::Scalar;
use crate::supernodal::solve::{backward, forward};
use crate::symbolic::SymbolicCholesky;

/// The number of columns of each supernode of the analysis.
#[must_use]
pub fn supernode_widths(symbolic: &SymbolicCholesky) -> Vec<usize> {
    symbolic.supernodes.start.windows(2).map(|w| w[1] - w[0]).collect()
}

/// The values each supernode of `symbolic` stores in the packed layout the
/// solves read (its lower trapezoid).
#[must_use]
pub fn supernode_values(symbolic: &SymbolicCholesky) -> Vec<usize> {
    symbolic.supernodes.packed.windows(2).map(|w| w[1] - w[0]).collect()
}

/// The values of `L` as the substitutions stream them.
#[must_use]
pub fn factor_values<T: Scalar>(factor: &CholeskyFactor<T>) -> &[T] {
    &factor.values
}

/// The forward substitution `L z = y` alone, over the given supernodes
/// (increasing), on `nrhs` right-hand sides already permuted and
/// interleaved (`y[i * nrhs + r]`).
///
/// # Panics
///
/// If the factor is not supernodal or `y` is too short.
pub fn forward_substitution<T: Scalar>(
    factor: &CholeskyFactor<T>,
    y: &mut [T],
    nrhs: usize,
    supernodes: impl Iterator<Item = usize> + Clone,
) {
    assert_eq!(factor.kind(), crate::FactorKind::Supernodal, "a supernodal factor");
    forward(&factor.symbolic.supernodes, &factor.values, y, nrhs, supernodes);
}

/// The backward substitution `Lᴴ w = z` alone, over all supernodes, as
/// [`forward_substitution`].
///
/// # Panics
///
/// As [`forward_substitution`].
pub fn backward_substitution<T: Scalar>(factor: &CholeskyFactor<T>, y: &mut [T], nrhs: usize) {
    assert_eq!(factor.kind(), crate::FactorKind::Supernodal, "a supernodal factor");
    let sn = &factor.symbolic.supernodes;
    backward(sn, &factor.values, y, nrhs, (0..sn.len()).rev());
}

/// CPU time of this process (all its threads, the finished ones too) in
/// milliseconds, from `/proc/self/stat` (Linux); `None` elsewhere. On a
/// loaded machine it leaves out the time spent waiting for a core, which
/// wall time includes. The kernel counts in 10 ms ticks, so only a mean over
/// many runs is meaningful.
#[must_use]
pub fn process_cpu_ms() -> Option<f64> {
    cpu_ms("/proc/self/stat")
}

/// CPU time of the calling thread in milliseconds, from
/// `/proc/thread-self/stat` (Linux); `None` elsewhere. 10 ms resolution.
#[must_use]
pub fn thread_cpu_ms() -> Option<f64> {
    cpu_ms("/proc/thread-self/stat")
}

/// User plus system time of a `stat` file of `/proc`, in milliseconds.
fn cpu_ms(path: &str) -> Option<f64> {
    let stat = std::fs::read_to_string(path).ok()?;
    parse_cpu_ms(&stat)
}

/// The user and system times of a `/proc/.../stat` line in milliseconds.
/// After the command name (which may contain spaces and parentheses, so the
/// line is cut at its last `)`), fields 14 and 15 of the whole line, utime
/// and stime, are the 12th and 13th. The kernel's `USER_HZ` is 100 on Linux.
fn parse_cpu_ms(stat: &str) -> Option<f64> {
    let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let ticks: f64 = fields.get(11..13)?.iter().map(|f| f.parse::<f64>().ok()).sum::<Option<f64>>()?;
    Some(ticks * 10.0)
}

/// Tiny deterministic generator (SplitMix64), so that test matrices are the
/// same on every run and proptest strategies shrink on their seed.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        #[allow(clippy::cast_precision_loss)]
        let v = (self.next_u64() >> 11) as f64;
        v / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_lines_are_parsed_after_the_command_name() {
        // pid (comm) state ppid pgrp session tty tpgid flags minflt cminflt majflt cmajflt utime stime ...
        let line = "42 (a (strange) name) S 1 42 42 0 -1 4194560 100 0 0 0 250 31 0 0 20 0 1 0";
        assert_eq!(parse_cpu_ms(line), Some(2810.0));
        assert_eq!(parse_cpu_ms("42 (short) S 1"), None);
        assert_eq!(parse_cpu_ms(""), None);
        if cfg!(target_os = "linux") {
            let (process, thread) = (process_cpu_ms().expect("/proc"), thread_cpu_ms().expect("/proc"));
            assert!(process >= 0.0 && thread >= 0.0);
        }
    }

    #[test]
    fn split_mix_is_uniform_enough() {
        let mut rng = SplitMix(3);
        let values: Vec<f64> = (0..10_000).map(|_| rng.unit()).collect();
        assert!(values.iter().all(|v| (0.0..1.0).contains(v)));
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
    }
}
