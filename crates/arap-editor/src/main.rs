//! `arap-editor`: the desktop editor. `arap-editor [FILE.obj ...]` opens the
//! bundled character, or the given files.

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    use arap_editor::{App, EditorOptions, NativePlatform};

    let paths: Vec<std::path::PathBuf> = std::env::args_os().skip(1).map(Into::into).collect();
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_title("arap editor")
            .with_inner_size([1100.0, 760.0])
            .with_min_inner_size([480.0, 320.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "arap editor",
        options,
        Box::new(move |cc| {
            let app = App::new(cc, EditorOptions { platform: Box::new(NativePlatform), state: None });
            if !paths.is_empty() {
                let messenger = app.messenger();
                std::thread::spawn(move || NativePlatform::load_paths(paths, &messenger));
            }
            Ok(Box::new(app))
        }),
    )
}

/// The web build starts from the `arap-wasm` crate; this binary is empty there.
#[cfg(target_arch = "wasm32")]
fn main() {}
