//! The browser [`Platform`]: files through `<input type=file>` and drops,
//! downloads for saving, the picture, mesh and refactor workers, and the autosave.

use arap_editor::eframe;
use arap_editor::{Cancel, InputFile, MeshRequest, Message, Messenger, PictureRequest, Platform, RefactorRequest};

use super::{autosave, browser_files, mesh_worker, picture_worker, refactor_worker};
use crate::js::describe;

/// The browser [`Platform`].
#[derive(Debug, Default)]
pub(super) struct WebPlatform {
    /// The autosave to open at start (read before the app starts, as
    /// IndexedDB answers asynchronously; `None` on a restart), taken once.
    pub autosaved: std::cell::RefCell<Option<String>>,
}

impl Platform for WebPlatform {
    fn read_dropped_files(&self, files: Vec<eframe::egui::DroppedFileHandle>, messenger: Messenger) {
        wasm_bindgen_futures::spawn_local(async move {
            let mut out = Vec::with_capacity(files.len());
            for file in files {
                let name = file.path().display().to_string();
                match file.bytes_async().await {
                    Ok(bytes) => out.push(InputFile::new(name, bytes)),
                    Err(e) => return messenger.send(Message::FilesRead(Err(format!("{name}: {e}")))),
                }
            }
            browser_files::remember_files(&out);
            messenger.send(Message::FilesRead(Ok(out)));
        });
    }

    fn open_files(&self, messenger: Messenger) {
        if let Err(e) = browser_files::pick_files(messenger.clone()) {
            messenger.send(Message::Error(format!("cannot open a file picker: {}", describe(&e))));
        }
    }

    fn save_file(&self, suggested_name: String, contents: Vec<u8>, messenger: Messenger) {
        match browser_files::download(&suggested_name, &contents) {
            Ok(()) => messenger.send(Message::Info(format!("downloaded {suggested_name}"))),
            Err(e) => messenger.send(Message::Error(format!("cannot download: {}", describe(&e)))),
        }
    }

    fn mesh_picture(&self, request: PictureRequest, messenger: Messenger) -> Cancel {
        picture_worker::start(request, messenger)
    }

    fn prepare_mesh(&self, request: MeshRequest, messenger: Messenger) -> Option<Cancel> {
        Some(mesh_worker::start(request, messenger))
    }

    fn refactors(&self) -> bool {
        true
    }

    fn memory_limit(&self) -> Option<u64> {
        // wasm32's address space.
        Some(4 << 30)
    }

    fn refactor(&self, request: RefactorRequest, messenger: Messenger) -> Cancel {
        refactor_worker::start(request, messenger)
    }

    fn autosaves(&self) -> bool {
        true
    }

    fn autosave(&self, scene_json: &str) -> Result<(), String> {
        autosave::store_scene(scene_json)
    }

    fn restore_autosave(&self) -> Option<String> {
        self.autosaved.borrow_mut().take()
    }
}
