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

/// The file-type filter (name, extensions) of a dialog saving `name`.
#[cfg(not(target_arch = "wasm32"))]
fn save_filter(name: &str) -> (&'static str, &'static [&'static str]) {
    let lower = name.to_lowercase();
    match lower.rsplit_once('.').map_or("", |(_, ext)| ext) {
        "gif" => ("Animated GIF", &["gif"]),
        "zip" => ("ZIP archive", &["zip"]),
        "json" => ("arap scene", &["json"]),
        _ => ("Wavefront OBJ", &["obj"]),
    }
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
            let (kind, extensions) = save_filter(&suggested_name);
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
}
