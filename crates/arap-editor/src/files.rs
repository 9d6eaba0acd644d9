//! Files in and out of the editor, and the [`Platform`] seam between the
//! native and the web builds.

use std::sync::{Arc, Mutex};

/// A file handed to the editor (dropped, picked or given on the command line).
#[derive(Clone, Debug)]
pub struct InputFile {
    /// The file name (a full path natively when known; only the name on the web).
    pub name: String,
    /// Its contents.
    pub bytes: Arc<[u8]>,
}

impl InputFile {
    /// A file from its name and contents.
    pub fn new(name: impl Into<String>, bytes: impl Into<Arc<[u8]>>) -> Self {
        Self { name: name.into(), bytes: bytes.into() }
    }

    /// The name without any directory, lower-cased, for matching.
    pub(crate) fn base_name(&self) -> String {
        base_name(&self.name).to_lowercase()
    }

    /// The lower-cased extension (`"obj"`, `"png"`...), or `""`.
    pub(crate) fn extension(&self) -> String {
        let base = self.base_name();
        match base.rsplit_once('.') {
            Some((_, ext)) => ext.to_string(),
            None => String::new(),
        }
    }
}

/// The part of a path after its last `/` or `\`.
pub(crate) fn base_name(path: &str) -> &str {
    path.rsplit(['/', '\\']).next().unwrap_or(path)
}

/// Something a [`Platform`] reports back to the app, possibly from another
/// thread or a JavaScript callback.
#[derive(Debug)]
pub enum Message {
    /// Files to load together (an `.obj` with its `.mtl` and texture, or an
    /// image to texture the current mesh).
    Files(Vec<InputFile>),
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
        result: Result<Box<crate::MeshedPicture>, String>,
    },
    /// Pins to put back on the next mesh opened (after a restart).
    Restore(crate::Restore),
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
    /// [`Message::Files`] (natively also the `.mtl` and texture files that
    /// an `.obj` names, when they sit next to it).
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

    /// Whether [`Platform::autosave`] keeps anything. When it does, the
    /// editor saves the scene a second after each change and restores it at
    /// start. The desktop build keeps no autosave (its files are on disk; see
    /// the editor's `SCENE.md`); the web build uses `localStorage`.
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

/// [`Platform::mesh_picture`] on a thread (natively).
#[cfg(not(target_arch = "wasm32"))]
pub fn mesh_picture_on_thread(request: PictureRequest, messenger: Messenger) -> Cancel {
    use std::sync::atomic::{AtomicBool, Ordering};
    let cancelled = Arc::new(AtomicBool::new(false));
    let flag = cancelled.clone();
    std::thread::spawn(move || {
        let id = request.id;
        let mut last = -1.0f32;
        let result = crate::mesh_picture_file(&request.file, request.density, &mut |fraction| {
            // At most about a hundred progress messages.
            if fraction - last >= 0.01 || fraction >= 1.0 {
                last = fraction;
                messenger.send(Message::PictureProgress { id, fraction });
            }
            !flag.load(Ordering::Relaxed)
        });
        if !flag.load(Ordering::Relaxed) {
            messenger.send(Message::Picture { id, result: result.map(Box::new) });
        }
    });
    Cancel::new(move || cancelled.store(true, Ordering::Relaxed))
}

/// The desktop [`Platform`]: `rfd` dialogs and `std::fs`, off the UI thread.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Debug, Default, Clone, Copy)]
pub struct NativePlatform;

#[cfg(not(target_arch = "wasm32"))]
impl NativePlatform {
    /// Reads the files at `paths` (and the companions of each `.obj`) and
    /// sends them as one batch, or the first error.
    pub fn load_paths(paths: Vec<std::path::PathBuf>, messenger: &Messenger) {
        let mut files = Vec::new();
        for path in paths {
            match read_with_companions(&path) {
                Ok(mut more) => files.append(&mut more),
                Err(e) => return messenger.send(Message::Error(e)),
            }
        }
        if !files.is_empty() {
            messenger.send(Message::Files(files));
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn read_file(path: &std::path::Path) -> Result<InputFile, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(InputFile::new(path.display().to_string(), bytes))
}

/// Reads `path`, and for an `.obj` the material libraries it names and the
/// texture of the first of them, when they exist next to it.
#[cfg(not(target_arch = "wasm32"))]
fn read_with_companions(path: &std::path::Path) -> Result<Vec<InputFile>, String> {
    let main = read_file(path)?;
    let mut files = Vec::new();
    if main.extension() == "obj" {
        let dir = path.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
        for lib in crate::document::material_libs(&main.bytes) {
            let mtl_path = dir.join(&lib);
            let Ok(mtl) = read_file(&mtl_path) else { continue };
            let text = String::from_utf8_lossy(&mtl.bytes).into_owned();
            if let Some(texture) = arap::io::obj::texture_name_from_mtl(&text)
                && let Ok(image) = read_file(&mtl_path.parent().unwrap_or(&dir).join(texture.trim()))
            {
                files.push(image);
            }
            files.push(mtl);
        }
    }
    files.insert(0, main);
    Ok(files)
}

#[cfg(not(target_arch = "wasm32"))]
impl Platform for NativePlatform {
    fn read_dropped_files(&self, files: Vec<eframe::egui::DroppedFileHandle>, messenger: Messenger) {
        std::thread::spawn(move || {
            let paths = files.iter().map(|f| f.path().to_path_buf()).collect();
            Self::load_paths(paths, &messenger);
        });
    }

    fn open_files(&self, messenger: Messenger) {
        std::thread::spawn(move || {
            let picked = rfd::FileDialog::new()
                .set_title("Open a mesh, a texture or a scene")
                .add_filter("Meshes, images and scenes", &["obj", "mtl", "png", "jpg", "jpeg", "gif", "json"])
                .add_filter("All files", &["*"])
                .pick_files();
            if let Some(paths) = picked {
                Self::load_paths(paths, &messenger);
            }
        });
    }

    fn save_file(&self, suggested_name: String, contents: Vec<u8>, messenger: Messenger) {
        std::thread::spawn(move || {
            let SavedKind { description: kind, extensions, .. } = SavedKind::of(&suggested_name);
            let picked = rfd::FileDialog::new()
                .set_title(format!("Save {kind}"))
                .set_file_name(&suggested_name)
                .add_filter(kind, extensions)
                .save_file();
            if let Some(path) = picked {
                match std::fs::write(&path, contents) {
                    Ok(()) => messenger.send(Message::Info(format!("saved {}", path.display()))),
                    Err(e) => messenger.send(Message::Error(format!("{}: {e}", path.display()))),
                }
            }
        });
    }

    fn mesh_picture(&self, request: PictureRequest, messenger: Messenger) -> Cancel {
        mesh_picture_on_thread(request, messenger)
    }
}

#[cfg(test)]
#[cfg(not(target_arch = "wasm32"))]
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

    /// A 1500 x 1500 PNG, opaque in a disc.
    fn disc() -> InputFile {
        let picture = image::RgbaImage::from_fn(1500, 1500, |x, y| {
            let inside = (f64::from(x) - 750.0).hypot(f64::from(y) - 750.0) < 700.0;
            image::Rgba([200, 90, 30, if inside { 255 } else { 0 }])
        });
        let mut png = Vec::new();
        picture.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        InputFile::new("disc.png", png)
    }

    /// Waits up to 20 s for the job's end; returns every message seen.
    fn messages_until_done(messenger: &Messenger) -> Vec<Message> {
        let mut seen = Vec::new();
        for _ in 0..400 {
            seen.extend(messenger.drain());
            if seen.iter().any(|m| matches!(m, Message::Picture { .. })) {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        seen
    }

    #[test]
    fn a_thread_meshes_a_picture_with_progress() {
        let messenger = Messenger::new(eframe::egui::Context::default());
        let _running = mesh_picture_on_thread(PictureRequest { id: 7, file: disc(), density: 30 }, messenger.clone());
        let seen = messages_until_done(&messenger);
        let progress: Vec<f32> = seen
            .iter()
            .filter_map(|m| match m {
                Message::PictureProgress { id: 7, fraction } => Some(*fraction),
                _ => None,
            })
            .collect();
        assert!(progress.len() >= 5 && progress.windows(2).all(|w| w[0] <= w[1]), "{progress:?}");
        match seen.last() {
            Some(Message::Picture { id: 7, result: Ok(meshed) }) => assert_eq!(meshed.picture.width, 1500),
            other => panic!("no result: {other:?}"),
        }
    }

    #[test]
    fn a_cancelled_thread_sends_no_result() {
        let messenger = Messenger::new(eframe::egui::Context::default());
        let running = mesh_picture_on_thread(PictureRequest { id: 8, file: disc(), density: 30 }, messenger.clone());
        running.cancel();
        // The same job, not cancelled, to know how long it takes.
        let witness = Messenger::new(eframe::egui::Context::default());
        let _other = mesh_picture_on_thread(PictureRequest { id: 9, file: disc(), density: 30 }, witness.clone());
        assert!(messages_until_done(&witness).iter().any(|m| matches!(m, Message::Picture { id: 9, .. })));
        std::thread::sleep(std::time::Duration::from_millis(300));
        let seen = messenger.drain();
        assert!(!seen.iter().any(|m| matches!(m, Message::Picture { .. })), "{seen:?}");
    }
}
