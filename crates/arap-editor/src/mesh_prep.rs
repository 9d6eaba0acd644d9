//! A big OBJ prepared off the page's thread: on the web its solver is built
//! in a Web Worker ([`Platform::prepare_mesh`]), with a progress bar and
//! Cancel, while the open document stays usable; the snapshot the worker
//! sends back is read into the new document by a job in a later frame.
//! The page reads the OBJ itself while the worker runs
//! ([`MeshPrep::read_ahead`]), so that reading is not one more frame after
//! the worker's answer. Natively the whole load runs as a job on a thread, so nothing is done
//! here.

use eframe::egui::{self, Rect};
use web_time::Instant;

use crate::input::{InputFile, base_name};
use crate::model::ReadObj;
use crate::platform::{Cancel, MeshRequest, Messenger, Platform};
use crate::progress_box::{self, Place};
use crate::scene::Scene;

/// OBJ files smaller than this are loaded on the page: their solver takes
/// about a frame to build (a 256 kB OBJ has about 4 000 vertices), less
/// than a worker's round trip.
pub(crate) const WORKER_MIN_BYTES: usize = 256 * 1024;

/// What waits for the worker's snapshot.
pub(crate) enum Pending {
    /// An OBJ file, with the companions (`.mtl`, textures) seen so far.
    Obj { file: InputFile, companions: Vec<InputFile> },
    /// A scene file's scene (its mesh is the OBJ it holds); `name` is the
    /// scene file's.
    Scene { name: String, scene: Box<Scene> },
}

impl Pending {
    /// The OBJ the worker prepares.
    fn obj(&self) -> InputFile {
        match self {
            Self::Obj { file, .. } => file.clone(),
            Self::Scene { scene, .. } => scene.obj_file(),
        }
    }

    /// The companions of the OBJ (a scene's texture).
    fn companions(&self) -> Vec<InputFile> {
        match self {
            Self::Obj { companions, .. } => companions.clone(),
            Self::Scene { scene, .. } => scene.companions(),
        }
    }

    /// The starch the solver is built with: a scene's.
    fn stiffness(&self) -> Vec<f64> {
        match self {
            Self::Obj { .. } => Vec::new(),
            Self::Scene { scene, .. } => scene.stiffness.clone(),
        }
    }

    /// The file's name, as shown.
    fn name(&self) -> String {
        match self {
            Self::Obj { file, .. } => base_name(&file.name).to_string(),
            Self::Scene { name, .. } => name.clone(),
        }
    }
}

struct Running {
    id: u64,
    name: String,
    pending: Pending,
    fraction: f32,
    started: Instant,
    cancel: Cancel,
    ahead: ReadAhead,
}

/// The page's own read of the OBJ while the worker runs.
enum ReadAhead {
    /// To read once `frames` more frames have been drawn (the drop's frame
    /// and the progress box come first).
    Due {
        frames: u8,
    },
    Done(Box<ReadObj>),
    /// Not a valid OBJ: the worker reports it.
    Nothing,
}

/// The preparation under way (at most one).
#[derive(Default)]
pub(crate) struct MeshPrep {
    next_id: u64,
    running: Option<Running>,
    /// How long the last preparation took, from request to snapshot (ms).
    pub last_ms: Option<f64>,
}

/// A prepared file and its solver's snapshot.
pub(crate) struct Prepared {
    pub pending: Pending,
    pub snapshot: Vec<u8>,
    /// The OBJ as the page read it while the worker ran (`None`: still to read).
    pub read: Option<Box<ReadObj>>,
}

impl MeshPrep {
    /// Starts preparing the mesh of `pending` on the platform's worker,
    /// cancelling any preparation under way; gives `pending` back (nothing
    /// started) when its OBJ is small or the platform has no worker for it:
    /// load it as a job then.
    pub fn start(&mut self, platform: &dyn Platform, messenger: &Messenger, pending: Pending) -> Result<(), Pending> {
        self.cancel();
        let file = pending.obj();
        if file.bytes.len() < WORKER_MIN_BYTES {
            return Err(pending);
        }
        self.next_id += 1;
        let id = self.next_id;
        let request = MeshRequest { id, file, stiffness: pending.stiffness() };
        let Some(cancel) = platform.prepare_mesh(request, messenger.clone()) else {
            return Err(pending);
        };
        let name = pending.name();
        let ahead = ReadAhead::Due { frames: 2 };
        self.running = Some(Running { id, name, pending, fraction: 0.0, started: Instant::now(), cancel, ahead });
        Ok(())
    }

    /// Stops the preparation under way, if any.
    pub fn cancel(&mut self) {
        if let Some(running) = self.running.take() {
            running.cancel.cancel();
        }
    }

    /// Reads the OBJ under preparation on this thread, once, a few frames
    /// after the start: one frame of about 0.2 s at 100k vertices spent
    /// while the worker builds the solver (seconds), instead of after its
    /// answer. A file that is not a valid OBJ is left to the worker, which
    /// reads it first and reports it with the file's (or scene's) name.
    pub fn read_ahead(&mut self) {
        let Some(running) = self.running.as_mut() else { return };
        match &mut running.ahead {
            ReadAhead::Due { frames } if *frames > 0 => *frames -= 1,
            ReadAhead::Due { .. } => {
                let (file, companions) = (running.pending.obj(), running.pending.companions());
                running.ahead = match crate::model::read_obj_file(&file, &companions) {
                    Ok(read) => ReadAhead::Done(Box::new(read)),
                    Err(_) => ReadAhead::Nothing,
                };
            }
            ReadAhead::Done(_) | ReadAhead::Nothing => {}
        }
    }

    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    pub fn progress(&mut self, id: u64, fraction: f32) {
        if let Some(running) = self.running.as_mut().filter(|r| r.id == id) {
            running.fraction = running.fraction.max(fraction);
        }
    }

    /// The label and fraction of the preparation under way.
    pub fn status(&self) -> Option<(String, f32)> {
        let r = self.running.as_ref()?;
        let stage = match r.fraction {
            f if f < 0.1 => "reading",
            f if f < 0.9 => "factoring",
            _ => "almost done",
        };
        Some((format!("Preparing {}: {stage}", r.name), r.fraction))
    }

    /// The prepared file for the result `id` (`None` for a result nobody
    /// waits for any more).
    pub fn finish(&mut self, id: u64, result: Result<Vec<u8>, String>) -> Option<Result<Prepared, String>> {
        let running = self.running.take_if(|r| r.id == id)?;
        self.last_ms = Some(running.started.elapsed().as_secs_f64() * 1e3);
        let read = match running.ahead {
            ReadAhead::Done(read) => Some(read),
            ReadAhead::Due { .. } | ReadAhead::Nothing => None,
        };
        Some(result.map(|snapshot| Prepared { pending: running.pending, snapshot, read }))
    }

    /// The progress box at the top of the canvas, with Cancel.
    pub fn overlay(&mut self, ctx: &egui::Context, canvas: Rect) {
        let Some((label, fraction)) = self.status() else { return };
        if progress_box::show(ctx, "mesh-progress", canvas, Place::Top, label, fraction) {
            self.cancel();
        }
    }
}
