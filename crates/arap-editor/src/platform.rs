//! The seam between the editor and its host: the [`Platform`] trait (file
//! dialogs, dropped files, downloads, the picture worker, the autosave),
//! implemented natively by `NativePlatform` and on the web by the
//! `arap-wasm` crate, and the [`Messenger`] through which its results come
//! back to the app.

use std::sync::{Arc, Mutex};

use crate::input::InputFile;
use crate::picture::MeshedPicture;
use crate::restore::Restore;

/// Something a [`Platform`] reports back to the app, possibly from another
/// thread or a JavaScript callback.
#[derive(Debug)]
pub enum Message {
    /// Files to load together (an `.obj` with its `.mtl` and texture, or an
    /// image to texture the current mesh).
    Files(Vec<InputFile>),
    /// The platform has started reading files the user picked; a
    /// [`Message::FilesRead`] ends it. Until then the editor counts as busy,
    /// so that `ready` never shows the previous document while the new one
    /// is still on its way. Drops need none: the editor counts a drop when
    /// it hands it to [`Platform::read_dropped_files`].
    ReadingFiles,
    /// The end of reading files the user gave (dropped or picked): the files
    /// to load together, or the first error, naming the file. Exactly one
    /// per [`Platform::read_dropped_files`] and per [`Message::ReadingFiles`].
    FilesRead(Result<Vec<InputFile>, String>),
    /// Something went wrong (shown in the status bar).
    Error(String),
    /// A short note for the status bar (e.g. "saved figure.obj").
    Info(String),
    /// How far the picture meshing `id` ([`Platform::mesh_picture`]) is:
    /// the fraction done, 0 to 1 (see [`crate::stage_label`]).
    PictureProgress {
        /// The [`PictureRequest::id`].
        id: u64,
        /// The fraction done.
        fraction: f32,
    },
    /// The result of the picture meshing `id`.
    Picture {
        /// The [`PictureRequest::id`].
        id: u64,
        /// The meshed picture, or a message naming the file.
        result: Result<Box<MeshedPicture>, String>,
    },
    /// How far the preparation of the mesh `id` ([`Platform::prepare_mesh`])
    /// is: the fraction done, 0 to 1.
    MeshProgress {
        /// The [`MeshRequest::id`].
        id: u64,
        /// The fraction done.
        fraction: f32,
    },
    /// The result of preparing the mesh `id`: the deformer's snapshot
    /// ([`crate::prepare_mesh_file`]), or a message naming the file.
    MeshPrepared {
        /// The [`MeshRequest::id`].
        id: u64,
        /// The snapshot's bytes, or what went wrong.
        result: Result<Vec<u8>, String>,
    },
    /// The result of the refactorisation `id` ([`Platform::refactor`]): the
    /// refactored solver's snapshot ([`crate::refactor_mesh`]), or what
    /// went wrong.
    Refactored {
        /// The [`RefactorRequest::id`].
        id: u64,
        /// The snapshot's bytes, or what went wrong.
        result: Result<Vec<u8>, String>,
    },
    /// Pins to put back on the next mesh opened (after a restart).
    Restore(Restore),
    /// Makes the app panic in its next frame with this message: only for
    /// testing how a host recovers from a bug (the web page's `?test-panic`).
    #[doc(hidden)]
    Panic(String),
}

/// A picture to mesh off the UI thread ([`Platform::mesh_picture`]).
#[derive(Clone, Debug)]
pub struct PictureRequest {
    /// Names the request in the messages that answer it.
    pub id: u64,
    /// The picture file.
    pub file: InputFile,
    /// About this many triangle edges across the longer side.
    pub density: u32,
    /// The silhouette's background choice, threshold and corrections.
    pub mask: crate::mask::MaskSettings,
    /// Whether the answer needs the texture (a remesh of the open picture
    /// keeps its own).
    pub texture: bool,
}

/// An OBJ whose solver to prepare off the UI thread ([`Platform::prepare_mesh`]).
#[derive(Clone, Debug)]
pub struct MeshRequest {
    /// Names the request in the messages that answer it.
    pub id: u64,
    /// The `.obj` file.
    pub file: InputFile,
    /// The starch field to build the solver with (a scene's), empty for none.
    pub stiffness: Vec<f64>,
}

/// A solver to refactor for a new starch field off the UI thread
/// ([`Platform::refactor`]).
#[derive(Clone, Debug)]
pub struct RefactorRequest {
    /// Names the request in the message that answers it.
    pub id: u64,
    /// The document's rest mesh.
    pub mesh: arap::Mesh,
    /// The new starch field, one value in `[0, 1]` per vertex.
    pub stiffness: Vec<f64>,
}

/// Stops a job started by [`Platform::mesh_picture`] (its result, if any,
/// is then ignored).
pub struct Cancel(Option<Box<dyn FnOnce()>>);

impl Cancel {
    /// A handle that runs `stop` when [`Cancel::cancel`] is called.
    pub fn new(stop: impl FnOnce() + 'static) -> Self {
        Self(Some(Box::new(stop)))
    }

    /// Stops the job.
    pub fn cancel(mut self) {
        if let Some(stop) = self.0.take() {
            stop();
        }
    }
}

impl std::fmt::Debug for Cancel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Cancel")
    }
}

/// The app's mailbox: clone it into callbacks and threads; each
/// [`Messenger::send`] wakes the UI up.
#[derive(Clone, Debug)]
pub struct Messenger {
    queue: Arc<Mutex<Vec<Message>>>,
    ctx: eframe::egui::Context,
}

impl Messenger {
    pub(crate) fn new(ctx: eframe::egui::Context) -> Self {
        Self { queue: Arc::default(), ctx }
    }

    /// Queues a message for the next frame and asks for that frame.
    pub fn send(&self, message: Message) {
        self.queue.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(message);
        self.ctx.request_repaint();
    }

    pub(crate) fn drain(&self) -> Vec<Message> {
        std::mem::take(&mut *self.queue.lock().unwrap_or_else(std::sync::PoisonError::into_inner))
    }
}

/// What differs between the desktop and the browser.
///
/// Every method returns at once; results arrive later through the
/// [`Messenger`].
pub trait Platform {
    /// Reads files dropped on the window and sends them as one
    /// [`Message::FilesRead`] (natively also the `.mtl` and texture files that
    /// an `.obj` names, when they sit next to it), or the first error: always
    /// exactly one such message, as the editor is busy until it comes.
    fn read_dropped_files(&self, files: Vec<eframe::egui::DroppedFileHandle>, messenger: Messenger);
    /// Lets the user pick files to open (a file dialog natively, an
    /// `<input type=file>` on the web).
    fn open_files(&self, messenger: Messenger);
    /// Saves `contents` under a name the user picks (natively) or as a
    /// download named `suggested_name` (on the web).
    fn save_file(&self, suggested_name: String, contents: Vec<u8>, messenger: Messenger);
    /// Meshes a picture with [`crate::mesh_picture_file`] off the UI thread
    /// (a thread natively, a Web Worker on the web), sending
    /// [`Message::PictureProgress`] now and then and one
    /// [`Message::Picture`] at the end (none once cancelled).
    fn mesh_picture(&self, request: PictureRequest, messenger: Messenger) -> Cancel;

    /// Reads an OBJ and builds its solver with [`crate::prepare_mesh_file`]
    /// where the editor's own jobs would block the UI (the web has no
    /// threads: a Web Worker), sending [`Message::MeshProgress`] now and
    /// then and one [`Message::MeshPrepared`] at the end (none once
    /// cancelled). `None` when the platform runs the whole load as a job of
    /// its own (natively, on a thread): the default.
    fn prepare_mesh(&self, request: MeshRequest, messenger: Messenger) -> Option<Cancel> {
        let _ = (request, messenger);
        None
    }

    /// Whether [`Platform::refactor`] runs off the UI thread; when it does,
    /// a new starch field on a big mesh is refactored there while the pose
    /// is solved with the previous field (else in place, holding up a frame).
    fn refactors(&self) -> bool {
        false
    }

    /// The memory the editor can have in all, when the platform caps it (a
    /// browser tab's wasm: 4 GiB), for refusing work that cannot fit with a
    /// message rather than failing in the middle of it. `None` natively.
    fn memory_limit(&self) -> Option<u64> {
        None
    }

    /// Refactors a solver for a new starch field with
    /// [`crate::refactor_mesh`] (a thread natively, a Web Worker on the
    /// web), sending one [`Message::Refactored`] at the end (none once
    /// cancelled). The default runs it here and now.
    fn refactor(&self, request: RefactorRequest, messenger: Messenger) -> Cancel {
        let result = crate::refactor::refactor_mesh(request.mesh, &request.stiffness);
        messenger.send(Message::Refactored { id: request.id, result });
        Cancel::new(|| {})
    }

    /// Whether [`Platform::autosave`] keeps anything. When it does, the
    /// editor saves the scene a second after each change and restores it at
    /// start. The desktop build keeps no autosave (its files are on disk; see
    /// the editor's `SCENE.md`); the web build uses IndexedDB.
    fn autosaves(&self) -> bool {
        false
    }

    /// Stores `scene_json` (a scene file) as the autosave, replacing the last.
    ///
    /// # Errors
    /// A message for the status bar (e.g. the scene is too big for the
    /// browser's storage); the work itself is not affected.
    fn autosave(&self, scene_json: &str) -> Result<(), String> {
        let _ = scene_json;
        Ok(())
    }

    /// The autosaved scene file, if there is one.
    fn restore_autosave(&self) -> Option<String> {
        None
    }
}

/// What the editor saves, by the suggested name's extension: the save
/// dialog's filter natively and the download's MIME type on the web.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SavedKind {
    /// The dialog filter's name.
    pub description: &'static str,
    /// The dialog filter's extensions.
    pub extensions: &'static [&'static str],
    /// The download's MIME type.
    pub mime: &'static str,
}

impl SavedKind {
    /// The kind of a file saved as `name` (an OBJ when the extension is not known).
    pub fn of(name: &str) -> Self {
        let kind = |description, extensions, mime| Self { description, extensions, mime };
        let lower = name.to_lowercase();
        match lower.rsplit_once('.').map_or("", |(_, ext)| ext) {
            "gif" => kind("Animated GIF", &["gif"], "image/gif"),
            "zip" => kind("ZIP archive", &["zip"], "application/zip"),
            "json" => kind("arap scene", &["json"], "application/json"),
            "png" => kind("PNG picture", &["png"], "image/png"),
            _ => kind("Wavefront OBJ", &["obj"], "model/obj"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saved_kinds_follow_the_extension() {
        assert_eq!(SavedKind::of("walk.GIF").mime, "image/gif");
        assert_eq!(SavedKind::of("frames.zip").extensions, &["zip"]);
        assert_eq!(SavedKind::of("figure.arap.json").description, "arap scene");
        assert_eq!(SavedKind::of("character-deformed.png").mime, "image/png");
        assert_eq!(SavedKind::of("figure-deformed.obj").mime, "model/obj");
        assert_eq!(SavedKind::of("no-extension").extensions, &["obj"]);
    }
}
