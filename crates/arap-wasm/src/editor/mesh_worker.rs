//! The preparation of a big OBJ in a Web Worker, so that the page keeps
//! drawing while its solver is built (the web has no threads).
//!
//! The page's worker (`web/mesh-worker.js`, a module worker) loads this same
//! bundle and calls [`prepare_mesh_job`], which reads the file and builds its
//! deformer ([`arap_editor::prepare_mesh_file`]); the deformer comes back as
//! a snapshot ([`arap::Deformer::to_bytes`], its buffer transferred, not
//! copied), which the editor reads in a later frame.
//!
//! Messages, page to worker: `{id, name, bytes, stiffness}` (a scene's
//! starch, a `Float64Array`, empty for none). Worker to page:
//! `{type: "progress", id, fraction}`, then `{type: "done", id, snapshot}`
//! or `{type: "error", id, message}`.

use arap_editor::{Cancel, InputFile, MeshRequest, Message, Messenger};
use wasm_bindgen::prelude::*;

use super::job_worker::{JobWorker, snapshot_answer};
use crate::js::describe;

thread_local! {
    /// The worker, kept between jobs (it loads the wasm once).
    static WORKER: JobWorker = JobWorker::new("./mesh-worker.js");
}

/// Runs in the worker: reads an OBJ and builds its solver as the editor
/// does (with `stiffness`, a scene's starch, when it fits), calling `progress(fraction)` now and then, and returns the
/// deformer's snapshot.
///
/// # Errors
/// An `Error` with the message naming the file (not a valid OBJ, too big
/// for this platform...).
#[wasm_bindgen(js_name = prepareMeshJob)]
pub fn prepare_mesh_job(
    bytes: &[u8],
    name: String,
    stiffness: &[f64],
    progress: &js_sys::Function,
) -> Result<js_sys::Uint8Array, JsError> {
    crate::install_panic_hook();
    let file = InputFile::new(name, bytes.to_vec());
    let mut last = -1.0f32;
    let snapshot = arap_editor::prepare_mesh_file(&file, stiffness, &mut |fraction| {
        if fraction - last >= 0.01 || fraction >= 1.0 {
            last = fraction;
            let _ = progress.call1(&JsValue::NULL, &JsValue::from_f64(f64::from(fraction)));
        }
        true
    })
    .map_err(|e| JsError::new(&e))?;
    Ok(js_sys::Uint8Array::from(snapshot.as_slice()))
}

/// [`arap_editor::Platform::prepare_mesh`] on the web: posts the job to the
/// worker. Failures to start the worker arrive as the job's error.
pub(super) fn start(request: MeshRequest, messenger: Messenger) -> Cancel {
    let id = request.id;
    if let Err(e) = post(request, messenger.clone()) {
        terminate();
        let result = Err(format!("cannot start the mesh worker: {}", describe(&e)));
        messenger.send(Message::MeshPrepared { id, result });
    }
    Cancel::new(terminate)
}

fn terminate() {
    WORKER.with(JobWorker::terminate);
}

fn post(request: MeshRequest, messenger: Messenger) -> Result<(), JsValue> {
    let progress = messenger.clone();
    let on_progress = move |id, fraction| progress.send(Message::MeshProgress { id, fraction });
    let on_end = snapshot_answer("the mesh worker", request.file.name.clone(), move |id, result| {
        messenger.send(Message::MeshPrepared { id, result })
    });
    let message = js_sys::Object::new();
    let bytes = js_sys::Uint8Array::from(&request.file.bytes[..]);
    let stiffness = js_sys::Float64Array::from(&request.stiffness[..]);
    js_sys::Reflect::set(&message, &"id".into(), &JsValue::from_f64(request.id as f64))?;
    js_sys::Reflect::set(&message, &"name".into(), &request.file.name.clone().into())?;
    js_sys::Reflect::set(&message, &"bytes".into(), &bytes)?;
    js_sys::Reflect::set(&message, &"stiffness".into(), &stiffness)?;
    let transfer = js_sys::Array::of2(&bytes.buffer(), &stiffness.buffer());
    WORKER.with(|worker| worker.post_job(request.id, &message, &transfer, "the mesh worker", on_progress, on_end))
}
