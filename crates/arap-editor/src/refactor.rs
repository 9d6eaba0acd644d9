//! A new starch field refactored off the UI thread. The field changes the
//! values of both base matrices, so the solver factors them again: about
//! 1.5 s natively and 4 to 5 s in wasm at 100k vertices, far longer than a
//! frame. For a big mesh the document keeps the new field while the pose
//! goes on being solved with the previous one, the solver for the new field
//! is built elsewhere ([`crate::Platform::refactor`]: a Web Worker, or a
//! thread natively) from the mesh with [`refactor_mesh`], and its snapshot
//! is read back in stages, one per frame (as an opened mesh's is), for the
//! document to adopt if the field is still the one wanted (the request
//! under way is the app's, `app/refactoring.rs`).
//!
//! The request carries the mesh, not the solver: a snapshot of the page's
//! solver would cost the page a copy of its factors (215 MB at 100k
//! vertices, in one frame) and that much more memory at its peak, while
//! the worker's ordering of the mesh, which a snapshot would spare it, is a
//! small part of a build.

use arap::{DeformOptions, Deformer, DeformerBuild, Mesh, SnapshotRead};

/// Meshes with at least this many vertices are refactored elsewhere when
/// the platform offers it: below, the refactorisation takes about a frame
/// (the bound of `mesh_prep::WORKER_MIN_BYTES`, some 4 000 vertices).
pub(crate) const ELSEWHERE_MIN_VERTICES: usize = 4_000;

/// Builds the solver of `mesh` with the starch field `stiffness` (the
/// editor's options, one factorisation of each base matrix:
/// [`Deformer::new_with_stiffness`]) and returns its snapshot, without pins
/// (whoever adopts it sets its own). What a Web Worker or a thread runs.
///
/// # Errors
/// A message saying what went wrong: the field does not fit the mesh, the
/// factors do not fit in memory, or a factorisation fails.
pub fn refactor_mesh(mesh: Mesh, stiffness: &[f64]) -> Result<Vec<u8>, String> {
    let fail = |e: arap::Error| format!("starch: {e}");
    let deformer =
        Deformer::new_with_stiffness(mesh, DeformOptions::default(), stiffness, &mut |_| true).map_err(fail)?;
    Ok(deformer.to_bytes())
}

/// What the page holds beside its solvers (the editor, the mesh drawn, the
/// undo history): a margin in [`check_room`].
const OTHER_MEMORY: u64 = 256 << 20;

/// Whether a solver of `solver_bytes` ([`arap::Deformer::snapshot_size`])
/// can be refactored elsewhere within `limit` ([`crate::Platform::memory_limit`]):
/// while the new solver is read back, the old one, the new one's snapshot
/// and its decoded factors are in memory together, three times the solver,
/// and the allocator's holes make it four (a 360k-vertex grid in Chromium:
/// a 0.96 GB solver, the tab's memory 2.17 GB before the stroke, 3.88 GB
/// after).
///
/// # Errors
/// A message saying what it would take and what to do instead.
pub(crate) fn check_room(solver_bytes: u64, limit: Option<u64>) -> Result<(), String> {
    let Some(limit) = limit else { return Ok(()) };
    let need = 4 * solver_bytes + OTHER_MEMORY;
    if need <= limit {
        return Ok(());
    }
    let gb = |b: u64| b as f64 / 1e9;
    Err(format!(
        "starch: this mesh's solver is {:.1} GB; a new starch field needs {:.1} GB in all while it is applied, \
         more than the {:.1} GB this platform gives a page: simplify the mesh (fewer vertices), or use the desktop app",
        gb(solver_bytes),
        gb(need),
        gb(limit),
    ))
}

/// A refactored solver's snapshot read back into a deformer, a stage per
/// call (the stages of [`SnapshotRead`], then those of [`DeformerBuild`]).
#[derive(Debug)]
pub(crate) enum Reading {
    /// The snapshot's bytes, to decode.
    Bytes(Vec<u8>),
    /// The snapshot being decoded.
    Decoding(Box<SnapshotRead>),
    /// The deformer being built.
    Build(Box<DeformerBuild>),
}

/// What a stage of [`Reading`] made.
#[derive(Debug)]
pub(crate) enum Read {
    /// More to do, in another frame.
    More(Reading),
    /// The refactored solver.
    Done(Box<Deformer>),
}

impl Reading {
    /// Runs the next stage.
    ///
    /// # Errors
    /// A message when the snapshot cannot be read (a bug).
    pub fn step(self) -> Result<Read, String> {
        let fail = |e: arap::Error| format!("starch: {e}");
        match self {
            Self::Bytes(bytes) => Self::Decoding(Box::new(SnapshotRead::new(bytes))).step(),
            Self::Decoding(mut reading) => match reading.step().map_err(fail)? {
                Some(snapshot) => Ok(Read::More(Self::Build(Box::new(snapshot.into_build())))),
                None => Ok(Read::More(Self::Decoding(reading))),
            },
            Self::Build(mut build) => match build.step().map_err(fail)? {
                Some(deformer) => Ok(Read::Done(Box::new(deformer))),
                None => Ok(Read::More(Self::Build(build))),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solver_too_big_to_refactor_beside_itself_is_refused_with_what_it_needs() {
        let gib = 1u64 << 30;
        assert!(check_room(10 * gib, None).is_ok(), "no limit natively");
        // 100k vertices in a tab: a 215 MB solver.
        assert!(check_room(215_000_000, Some(4 * gib)).is_ok());
        // 360k vertices: 0.96 GB, which fitted (3.88 GB at the peak).
        assert!(check_room(963_600_000, Some(4 * gib)).is_ok());
        // 490k vertices: 1.36 GB, four of which do not fit in 4 GiB.
        let e = check_room(1_364_500_000, Some(4 * gib)).unwrap_err();
        assert!(
            e.contains("1.4 GB") && e.contains("5.7 GB") && e.contains("4.3 GB") && e.contains("desktop app"),
            "{e}"
        );
    }
}
