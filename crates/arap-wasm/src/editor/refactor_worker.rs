//! A new starch field's refactorisation in a Web Worker, so that the page
//! keeps drawing (and solving with the previous field) meanwhile: at 100k
//! vertices it takes seconds in wasm.
//!
//! The worker runs the mesh worker's script (`web/mesh-worker.js`) in an
//! instance of its own, so that a drop cancelling a preparation does not
//! stop a refactorisation, and calls [`refactor_job`]
//! ([`arap_editor::refactor_snapshot`]); the refactored solver comes back as
//! a snapshot, its buffer transferred, which the editor reads in later
//! frames.
//!
//! Messages, page to worker: `{kind: "refactor", id, snapshot, stiffness}`
//! (a `Uint8Array` and a `Float64Array`). Worker to page: `{type: "done",
//! id, snapshot}` or `{type: "error", id, message}`.

use arap_editor::{Cancel, Message, Messenger, RefactorRequest};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

use super::job_worker::{JobWorker, copy_in_chunks, field};
use crate::js::describe;

thread_local! {
    /// The worker, kept between jobs (it loads the wasm once).
    static WORKER: JobWorker = JobWorker::new("./mesh-worker.js");
}

/// Runs in the worker: the solver of `snapshot` refactored for
/// `stiffness`, as a snapshot.
///
/// # Errors
/// An `Error` saying what went wrong (the field does not fit the mesh, a
/// factorisation failed...).
#[wasm_bindgen(js_name = refactorJob)]
pub fn refactor_job(snapshot: &[u8], stiffness: &[f64]) -> Result<js_sys::Uint8Array, JsError> {
    crate::install_panic_hook();
    let refactored = arap_editor::refactor_snapshot(snapshot, stiffness).map_err(|e| JsError::new(&e))?;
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
    let on_end = move |id, result: Result<JsValue, String>| match result {
        Ok(done) => match field(&done, "snapshot").dyn_into::<js_sys::Uint8Array>() {
            Ok(bytes) => {
                let messenger = messenger.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let snapshot = copy_in_chunks(bytes).await;
                    messenger.send(Message::Refactored { id, result: Ok(snapshot) });
                });
            }
            Err(_) => {
                let result = Err("the refactor worker's answer lacks the snapshot".to_string());
                messenger.send(Message::Refactored { id, result });
            }
        },
        Err(message) => messenger.send(Message::Refactored { id, result: Err(message) }),
    };
    let message = js_sys::Object::new();
    let snapshot = js_sys::Uint8Array::from(&request.snapshot[..]);
    let stiffness = js_sys::Float64Array::from(&request.stiffness[..]);
    js_sys::Reflect::set(&message, &"kind".into(), &"refactor".into())?;
    js_sys::Reflect::set(&message, &"id".into(), &JsValue::from_f64(request.id as f64))?;
    js_sys::Reflect::set(&message, &"snapshot".into(), &snapshot)?;
    js_sys::Reflect::set(&message, &"stiffness".into(), &stiffness)?;
    let transfer = js_sys::Array::of2(&snapshot.buffer(), &stiffness.buffer());
    WORKER.with(|worker| worker.post_job(request.id, &message, &transfer, "the refactor worker", |_, _| {}, on_end))
}
