//! The starch refactorisation under way off the UI thread (see
//! `crate::refactor`): at most one, a newer field cancelling the older's.

use web_time::Instant;

use crate::platform::{Cancel, Messenger, Platform, RefactorRequest};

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
