//! A new starch field's refactorisation in a Web Worker, so that the page
//! keeps drawing (and solving with the previous field) meanwhile: at 100k
//! vertices it takes seconds in wasm.
//!
//! The worker runs the mesh worker's script (`web/mesh-worker.js`) in an
//! instance of its own, so that a drop cancelling a preparation does not
//! stop a refactorisation, and calls [`refactor_job`]
//! ([`arap_editor::refactor_mesh`]) with the document's rest mesh; the
//! solver built comes back as a snapshot, its buffer transferred, which the
//! editor reads in later frames.
//!
//! Messages, page to worker: `{kind: "refactor", id, positions, triangles,
//! stiffness}` (a `Float64Array` of x, y pairs, a `Uint32Array` of index
//! triples, a `Float64Array`). Worker to page: `{type: "done", id,
//! snapshot}` or `{type: "error", id, message}`.

use arap_editor::{Cancel, Message, Messenger, RefactorRequest};
use wasm_bindgen::prelude::*;

use super::job_worker::{JobWorker, snapshot_answer};
use crate::js::describe;

thread_local! {
    /// The worker, kept between jobs (it loads the wasm once).
    static WORKER: JobWorker = JobWorker::new("./mesh-worker.js");
}

/// Runs in the worker: the solver of the mesh (`positions` as x, y pairs,
/// `triangles` as index triples) built for `stiffness`, as a snapshot.
///
/// # Errors
/// An `Error` saying what went wrong (not a valid mesh, the field does not
/// fit it, a factorisation failed...).
#[wasm_bindgen(js_name = refactorJob)]
pub fn refactor_job(positions: &[f64], triangles: &[u32], stiffness: &[f64]) -> Result<js_sys::Uint8Array, JsError> {
    crate::install_panic_hook();
    let mesh =
        crate::solver::mesh_from_arrays(positions, triangles).map_err(|e| JsError::new(&format!("starch: {e}")))?;
    let refactored = arap_editor::refactor_mesh(mesh, stiffness).map_err(|e| JsError::new(&e))?;
    Ok(js_sys::Uint8Array::from(refactored.as_slice()))
}

/// [`arap_editor::Platform::refactor`] on the web: posts the job to the
/// worker. Failures to start the worker arrive as the job's error.
pub(super) fn start(request: RefactorRequest, messenger: Messenger) -> Cancel {
    let id = request.id;
    if let Err(e) = post(&request, messenger.clone()) {
        terminate();
        let result = Err(format!("cannot start the refactor worker: {}", describe(&e)));
        messenger.send(Message::Refactored { id, result });
    }
    Cancel::new(terminate)
}

fn terminate() {
    WORKER.with(JobWorker::terminate);
}

fn post(request: &RefactorRequest, messenger: Messenger) -> Result<(), JsValue> {
    let on_end = snapshot_answer("the refactor worker", "starch".to_owned(), move |id, result| {
        messenger.send(Message::Refactored { id, result })
    });
    let message = js_sys::Object::new();
    let positions: Vec<f64> = request.mesh.positions().iter().flat_map(|p| [p.x, p.y]).collect();
    let triangles: Vec<u32> = request.mesh.triangles().iter().flatten().copied().collect();
    let positions = js_sys::Float64Array::from(&positions[..]);
    let triangles = js_sys::Uint32Array::from(&triangles[..]);
    let stiffness = js_sys::Float64Array::from(&request.stiffness[..]);
    js_sys::Reflect::set(&message, &"kind".into(), &"refactor".into())?;
    js_sys::Reflect::set(&message, &"id".into(), &JsValue::from_f64(request.id as f64))?;
    js_sys::Reflect::set(&message, &"positions".into(), &positions)?;
    js_sys::Reflect::set(&message, &"triangles".into(), &triangles)?;
    js_sys::Reflect::set(&message, &"stiffness".into(), &stiffness)?;
    let transfer = js_sys::Array::of3(&positions.buffer(), &triangles.buffer(), &stiffness.buffer());
    WORKER.with(|worker| worker.post_job(request.id, &message, &transfer, "the refactor worker", |_, _| {}, on_end))
}
