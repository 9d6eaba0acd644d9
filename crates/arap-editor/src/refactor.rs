//! A new starch field refactored off the UI thread. The field changes the
//! values of both base matrices, so the solver factors them again: about
//! 1.5 s natively and 4 to 5 s in wasm at 100k vertices, far longer than a
//! frame. For a big mesh the document keeps the new field while the pose
//! goes on being solved with the previous one, a copy of the solver is
//! refactored elsewhere ([`crate::Platform::refactor`]: a Web Worker, or a
//! thread natively) with [`refactor_snapshot`], and its snapshot is read
//! back in stages, one per frame (as an opened mesh's is), for the document
//! to adopt if the field is still the one wanted.

use arap::{Deformer, DeformerBuild, DeformerSnapshot};
use web_time::Instant;

use crate::platform::{Cancel, Messenger, Platform, RefactorRequest};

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

struct Running {
    id: u64,
    started: Instant,
    cancel: Cancel,
}

/// The refactorisation under way elsewhere (at most one: a newer field
/// cancels the older's).
#[derive(Default)]
pub(crate) struct Refactoring {
    next_id: u64,
    running: Option<Running>,
    /// How long the last refactorisation took, from request to snapshot (ms).
    pub last_ms: Option<f64>,
}

impl Refactoring {
    /// Asks `platform` to refactor `snapshot` for `stiffness`, cancelling
    /// the refactorisation under way, if any.
    pub fn start(&mut self, platform: &dyn Platform, messenger: &Messenger, snapshot: Vec<u8>, stiffness: Vec<f64>) {
        self.cancel();
        self.next_id += 1;
        let id = self.next_id;
        let cancel = platform.refactor(RefactorRequest { id, snapshot, stiffness }, messenger.clone());
        self.running = Some(Running { id, started: Instant::now(), cancel });
    }

    /// Stops the refactorisation under way, if any (its answer is ignored).
    pub fn cancel(&mut self) {
        if let Some(running) = self.running.take() {
            running.cancel.cancel();
        }
    }

    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// The answer `id`'s snapshot or error (`None` for an answer nobody
    /// waits for any more).
    pub fn finish(&mut self, id: u64, result: Result<Vec<u8>, String>) -> Option<Result<Vec<u8>, String>> {
        let running = self.running.take_if(|r| r.id == id)?;
        self.last_ms = Some(running.started.elapsed().as_secs_f64() * 1e3);
        Some(result)
    }
}
