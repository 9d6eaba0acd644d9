//! The starch refactorisation under way off the UI thread (see
//! `crate::refactor`): at most one, a newer field cancelling the older's.

use crate::platform::{Cancel, Messenger, Platform, RefactorRequest};

struct Running {
    id: u64,
    cancel: Cancel,
}

/// The refactorisation under way elsewhere (at most one: a newer field
/// cancels the older's).
#[derive(Default)]
pub(crate) struct Refactoring {
    next_id: u64,
    running: Option<Running>,
}

impl Refactoring {
    /// Asks `platform` to build the solver of `mesh` for `stiffness`,
    /// cancelling the refactorisation under way, if any.
    pub fn start(&mut self, platform: &dyn Platform, messenger: &Messenger, mesh: arap::Mesh, stiffness: Vec<f64>) {
        self.cancel();
        self.next_id += 1;
        let id = self.next_id;
        let cancel = platform.refactor(RefactorRequest { id, mesh, stiffness }, messenger.clone());
        self.running = Some(Running { id, cancel });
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
        self.running.take_if(|r| r.id == id)?;
        Some(result)
    }
}
