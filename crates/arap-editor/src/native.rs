//! The desktop [`Platform`]: `rfd` file dialogs and `std::fs`, and picture
//! meshing and starch refactorisations on threads, all off the UI thread.

use std::sync::Arc;

use crate::input::{InputFile, material_libs};
use crate::picture::mesh_picture_file;
use crate::platform::{Cancel, Message, Messenger, PictureRequest, Platform, RefactorRequest, SavedKind};

/// [`Platform::mesh_picture`] on a thread (natively).
pub fn mesh_picture_on_thread(request: PictureRequest, messenger: Messenger) -> Cancel {
    use std::sync::atomic::{AtomicBool, Ordering};
    let cancelled = Arc::new(AtomicBool::new(false));
    let flag = cancelled.clone();
    std::thread::spawn(move || {
        let id = request.id;
        let mut last = -1.0f32;
        let result =
            mesh_picture_file(&request.file, request.density, &request.mask, request.texture, &mut |fraction| {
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
#[derive(Debug, Default, Clone, Copy)]
pub struct NativePlatform;

impl NativePlatform {
    /// Reads the files at `paths` (and the companions of each `.obj`) and
    /// sends them as one batch, or the first error: a
    /// [`Message::ReadingFiles`] first, so the editor is busy meanwhile.
    pub fn load_paths(paths: Vec<std::path::PathBuf>, messenger: &Messenger) {
        messenger.send(Message::ReadingFiles);
        messenger.send(Message::FilesRead(read_paths(paths)));
    }
}

/// The files at `paths` and their companions, or the first error.
fn read_paths(paths: Vec<std::path::PathBuf>) -> Result<Vec<InputFile>, String> {
    let mut files = Vec::new();
    for path in paths {
        files.append(&mut read_with_companions(&path)?);
    }
    Ok(files)
}

fn read_file(path: &std::path::Path) -> Result<InputFile, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(InputFile::new(path.display().to_string(), bytes))
}

/// Reads `path`, and for an `.obj` the material libraries it names and the
/// texture of the first of them, when they exist next to it.
fn read_with_companions(path: &std::path::Path) -> Result<Vec<InputFile>, String> {
    let main = read_file(path)?;
    let mut files = Vec::new();
    if main.extension() == "obj" {
        let dir = path.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
        for lib in material_libs(&main.bytes) {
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

impl Platform for NativePlatform {
    fn read_dropped_files(&self, files: Vec<eframe::egui::DroppedFileHandle>, messenger: Messenger) {
        std::thread::spawn(move || {
            let paths = files.iter().map(|f| f.path().to_path_buf()).collect();
            messenger.send(Message::FilesRead(read_paths(paths)));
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

    fn refactors(&self) -> bool {
        true
    }

    fn refactor(&self, request: RefactorRequest, messenger: Messenger) -> Cancel {
        use std::sync::atomic::{AtomicBool, Ordering};
        let cancelled = Arc::new(AtomicBool::new(false));
        let flag = cancelled.clone();
        std::thread::spawn(move || {
            let result = crate::refactor::refactor_mesh(request.mesh, &request.stiffness);
            if !flag.load(Ordering::Relaxed) {
                messenger.send(Message::Refactored { id: request.id, result });
            }
        });
        Cancel::new(move || cancelled.store(true, Ordering::Relaxed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    fn request(id: u64) -> PictureRequest {
        PictureRequest { id, file: disc(), density: 30, mask: Default::default(), texture: true }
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
        let _running = mesh_picture_on_thread(request(7), messenger.clone());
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
        let running = mesh_picture_on_thread(request(8), messenger.clone());
        running.cancel();
        // The same job, not cancelled, to know how long it takes.
        let witness = Messenger::new(eframe::egui::Context::default());
        let _other = mesh_picture_on_thread(request(9), witness.clone());
        assert!(messages_until_done(&witness).iter().any(|m| matches!(m, Message::Picture { id: 9, .. })));
        std::thread::sleep(std::time::Duration::from_millis(300));
        let seen = messenger.drain();
        assert!(!seen.iter().any(|m| matches!(m, Message::Picture { .. })), "{seen:?}");
    }

    /// A starch refactorisation on a thread answers with the solver for the
    /// field (its solves are an in-place refactorisation's), and a bad field
    /// with an error, never a panic.
    #[test]
    fn a_thread_refactors_a_solver_for_a_starch_field() {
        let mesh = arap::shapes::bar(3.0, 1.0, 12, 4).unwrap();
        let mut here = arap::Deformer::new(mesh.clone(), arap::DeformOptions::default()).unwrap();
        let field: Vec<f64> = here.mesh().positions().iter().map(|p| if p.x > 1.5 { 1.0 } else { 0.0 }).collect();
        let messenger = Messenger::new(eframe::egui::Context::default());
        let answer = |id: u64| {
            for _ in 0..400 {
                if let Some(Message::Refactored { id: got, result }) = messenger.drain().into_iter().next() {
                    assert_eq!(got, id);
                    return result;
                }
                std::thread::sleep(std::time::Duration::from_millis(25));
            }
            panic!("no answer to {id}");
        };
        let _running = NativePlatform
            .refactor(RefactorRequest { id: 3, mesh: mesh.clone(), stiffness: field.clone() }, messenger.clone());
        let mut refactored = arap::Deformer::from_bytes(&answer(3).unwrap()).unwrap();
        assert_eq!(refactored.stiffness(), field.as_slice());
        assert!(refactored.pins().is_empty(), "whoever adopts it sets the pins");
        here.set_stiffness(&field).unwrap();
        let ends = [arap::Handle::Vertex(0), arap::Handle::Vertex(here.mesh().vertex_count() as u32 - 1)];
        let targets = [glam::DVec2::new(0.0, 0.0), glam::DVec2::new(2.5, 1.5)];
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for (deformer, out) in [(&mut here, &mut a), (&mut refactored, &mut b)] {
            deformer.set_handles(&ends).unwrap();
            deformer.solve_into(&targets, out).unwrap();
        }
        assert_eq!(a, b);

        let _bad = NativePlatform.refactor(RefactorRequest { id: 4, mesh, stiffness: vec![0.5; 3] }, messenger.clone());
        let e = answer(4).unwrap_err();
        assert!(e.starts_with("starch: "), "{e}");
    }
}
