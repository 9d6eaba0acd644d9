//! Work that may take longer than a frame (loading a mesh or a scene,
//! decoding a texture, rendering a PNG): natively on a thread, on the web
//! (no threads) on a later frame, after one frame has shown the spinner.

use eframe::egui;

use crate::model::Model;
use crate::scene::Scene;

/// What a job made.
pub(super) enum JobOutput {
    Model(Result<Box<Model>, String>),
    Texture(Result<egui::ColorImage, String>),
    /// A file to save: its suggested name and contents.
    Save(String, Result<Vec<u8>, String>),
    /// A scene file's mesh, and the scene (pins, keys, view).
    Scene(Result<Box<(Model, Scene)>, String>),
    /// More work, to start as a job of its own (on the web, in a later
    /// frame: a long load in steps, so that frames are drawn between them),
    /// with its label.
    Continue(String, Job),
    /// A scene file read (its name and scene), its mesh still to prepare.
    SceneParsed(Result<Box<(String, Scene)>, String>),
    /// The document's solver refactored for a new starch field elsewhere
    /// (`crate::refactor`), read back.
    Refactored(Result<Box<arap::Deformer>, String>),
}

pub(super) type Job = Box<dyn FnOnce() -> JobOutput + Send>;

/// The jobs under way.
pub(super) struct Jobs {
    /// What the last job started does, while any runs (shown with a spinner).
    pub label: Option<String>,
    pub running: usize,
    #[cfg(not(target_arch = "wasm32"))]
    channel: (std::sync::mpsc::Sender<JobOutput>, std::sync::mpsc::Receiver<JobOutput>),
    #[cfg(target_arch = "wasm32")]
    queued: Vec<(u64, Job)>,
}

impl Jobs {
    pub fn new() -> Self {
        Self {
            label: None,
            running: 0,
            #[cfg(not(target_arch = "wasm32"))]
            channel: std::sync::mpsc::channel(),
            #[cfg(target_arch = "wasm32")]
            queued: Vec::new(),
        }
    }

    /// Starts `job`; `frame` is the app's frame number (the web runs the job
    /// two frames later, so that one frame shows `label`).
    pub fn spawn(&mut self, label: String, job: Job, ctx: &egui::Context, frame: u64) {
        self.label = Some(label);
        self.running += 1;
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = frame;
            let tx = self.channel.0.clone();
            let ctx = ctx.clone();
            std::thread::spawn(move || {
                let _ = tx.send(job());
                ctx.request_repaint();
            });
        }
        #[cfg(target_arch = "wasm32")]
        {
            self.queued.push((frame, job));
            ctx.request_repaint();
        }
    }

    /// Finished jobs' outputs.
    pub fn poll(&mut self, frame: u64, ctx: &egui::Context) -> Vec<JobOutput> {
        #[cfg(not(target_arch = "wasm32"))]
        let done: Vec<JobOutput> = {
            let _ = (frame, ctx);
            self.channel.1.try_iter().collect()
        };
        #[cfg(target_arch = "wasm32")]
        let done: Vec<JobOutput> = {
            let (ready, waiting): (Vec<_>, Vec<_>) =
                std::mem::take(&mut self.queued).into_iter().partition(|(f, _)| *f + 1 < frame);
            self.queued = waiting;
            if !self.queued.is_empty() {
                ctx.request_repaint();
            }
            ready.into_iter().map(|(_, job)| job()).collect()
        };
        self.running = self.running.saturating_sub(done.len());
        if self.running == 0 {
            self.label = None;
        }
        done
    }
}
