//! A new starch field refactored off the UI thread. The field changes the
//! values of both base matrices, so the solver factors them again: about
//! 1.5 s natively and 4 to 5 s in wasm at 100k vertices, far longer than a
//! frame. For a big mesh the document keeps the new field while the pose
//! goes on being solved with the previous one, a copy of the solver is
//! refactored elsewhere ([`crate::Platform::refactor`]: a Web Worker, or a
//! thread natively) with [`refactor_snapshot`], and its snapshot is read
//! back in stages, one per frame (as an opened mesh's is), for the document
//! to adopt if the field is still the one wanted (the request under way is
//! the app's, `app/refactoring.rs`).

use arap::{Deformer, DeformerBuild, DeformerSnapshot};

/// Meshes with at least this many vertices are refactored elsewhere when
/// the platform offers it: below, the refactorisation takes about a frame
/// (the bound of `mesh_prep::WORKER_MIN_BYTES`, some 4 000 vertices).
pub(crate) const ELSEWHERE_MIN_VERTICES: usize = 4_000;

/// Refactors the solver of `snapshot` ([`arap::Deformer::to_bytes`]) for
/// the starch field `stiffness` and returns its snapshot, without pins
/// (whoever adopts it sets its own). What a Web Worker or a thread runs.
///
/// # Errors
/// A message saying what went wrong: the snapshot cannot be read (a bug),
/// the field does not fit the mesh, or a factorisation fails.
pub fn refactor_snapshot(snapshot: &[u8], stiffness: &[f64]) -> Result<Vec<u8>, String> {
    let fail = |e: arap::Error| format!("starch: {e}");
    let mut deformer = Deformer::from_bytes(snapshot).map_err(fail)?;
    // No pins: the low-rank system of the pins is not refactored for nothing.
    deformer.set_pins(&[]).map_err(fail)?;
    deformer.set_stiffness(stiffness).map_err(fail)?;
    Ok(deformer.to_bytes())
}

/// A refactored solver's snapshot read back into a deformer, a stage per
/// call (decode, then the stages of [`DeformerBuild`]).
#[derive(Debug)]
pub(crate) enum Reading {
    /// The snapshot's bytes, to decode.
    Bytes(Vec<u8>),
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
            Self::Bytes(bytes) => {
                let snapshot = DeformerSnapshot::read(&bytes).map_err(fail)?;
                Ok(Read::More(Self::Build(Box::new(snapshot.into_build()))))
            }
            Self::Build(mut build) => match build.step().map_err(fail)? {
                Some(deformer) => Ok(Read::Done(Box::new(deformer))),
                None => Ok(Read::More(Self::Build(build))),
            },
        }
    }
}
