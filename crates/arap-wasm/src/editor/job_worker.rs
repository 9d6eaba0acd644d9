//! A module Web Worker that runs the editor's jobs of one kind, one at a
//! time (the picture meshing, the preparation of a big mesh): started on
//! first use and kept between jobs (it loads the wasm once), terminated to
//! cancel (the next job starts a new one).

use std::cell::RefCell;
use std::rc::Rc;

use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

/// A worker script, started when first needed.
#[derive(Clone)]
pub(super) struct JobWorker {
    url: &'static str,
    worker: Rc<RefCell<Option<web_sys::Worker>>>,
}

impl JobWorker {
    /// The worker of the script at `url` (relative to the page), not started.
    pub(super) fn new(url: &'static str) -> Self {
        Self { url, worker: Rc::default() }
    }

    /// Stops the worker (and so its job).
    pub(super) fn terminate(&self) {
        if let Some(worker) = self.worker.borrow_mut().take() {
            worker.terminate();
        }
    }

    /// Posts `message`, transferring `transfer`; each message back goes to
    /// `on_message`, a failure to load the script or an uncaught exception
    /// to `on_failure` (with the worker dropped). The handlers replace the
    /// last job's; the old ones are leaked, a few bytes per job.
    ///
    /// # Errors
    /// The worker cannot be started or the message cannot be posted.
    pub(super) fn post(
        &self,
        message: &JsValue,
        transfer: &js_sys::Array,
        mut on_message: impl FnMut(&JsValue) + 'static,
        mut on_failure: impl FnMut(String) + 'static,
    ) -> Result<(), JsValue> {
        let existing = self.worker.borrow().clone();
        let worker = match existing {
            Some(worker) => worker,
            None => {
                let options = web_sys::WorkerOptions::new();
                options.set_type(web_sys::WorkerType::Module);
                let worker = web_sys::Worker::new_with_options(self.url, &options)?;
                *self.worker.borrow_mut() = Some(worker.clone());
                worker
            }
        };
        let on_message = Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |event: web_sys::MessageEvent| {
            on_message(&event.data())
        });
        let this = self.clone();
        let failed = Closure::<dyn FnMut(web_sys::ErrorEvent)>::new(move |event: web_sys::ErrorEvent| {
            this.terminate();
            on_failure(event.message());
        });
        worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
        worker.set_onerror(Some(failed.as_ref().unchecked_ref()));
        on_message.forget();
        failed.forget();
        worker.post_message_with_transfer(message, transfer)
    }
}

impl JobWorker {
    /// Posts job `id` (see [`JobWorker::post`]) to a worker that answers in
    /// the jobs' protocol: `{type: "progress", id, fraction}` messages, then
    /// `{type: "done", id, ...}` or `{type: "error", id, message}`. Each
    /// progress goes to `on_progress(id, fraction)`; the end, once, to
    /// `on_end(id, result)`: the done message itself, or the error (an
    /// error message, a script that fails to load, an uncaught exception),
    /// after which the worker is stopped, as a panic may have left its wasm
    /// instance unusable. `what` names the worker in messages ("the mesh
    /// worker"). The `id` passed on is the message's own, so that a late
    /// answer of an earlier job is seen as such.
    ///
    /// # Errors
    /// As [`JobWorker::post`].
    pub(super) fn post_job(
        &self,
        id: u64,
        message: &JsValue,
        transfer: &js_sys::Array,
        what: &'static str,
        on_progress: impl Fn(u64, f32) + 'static,
        on_end: impl Fn(u64, Result<JsValue, String>) + 'static,
    ) -> Result<(), JsValue> {
        let on_end = Rc::new(on_end);
        let on_failure = {
            let on_end = Rc::clone(&on_end);
            move |detail: String| {
                let message = if detail.is_empty() { format!("{what} failed to start") } else { detail };
                on_end(id, Err(message));
            }
        };
        let this = self.clone();
        let on_message = move |data: &JsValue| {
            let Some(id) = field(data, "id").as_f64().map(|id| id as u64) else { return };
            match field(data, "type").as_string().as_deref() {
                Some("progress") => on_progress(id, field(data, "fraction").as_f64().unwrap_or(0.0) as f32),
                Some("done") => on_end(id, Ok(data.clone())),
                Some("error") => {
                    this.terminate();
                    let message = field(data, "message").as_string().unwrap_or_else(|| format!("{what} failed"));
                    on_end(id, Err(message));
                }
                _ => {}
            }
        };
        self.post(message, transfer, on_message, on_failure)
    }
}

/// `data[key]`, or undefined.
pub(super) fn field(data: &JsValue, key: &str) -> JsValue {
    js_sys::Reflect::get(data, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

/// The `on_end` of [`JobWorker::post_job`] for a job that answers with a
/// solver's snapshot (the done message's `snapshot`, a `Uint8Array`): the
/// snapshot copied into wasm memory ([`copy_in_chunks`]), or the error,
/// goes to `send(id, result)`. `what` names the worker ("the mesh worker")
/// in the message for an answer without a snapshot; `subject` (a file's
/// name, "starch") begins the message of a copy that does not fit, as the
/// worker's own messages begin.
pub(super) fn snapshot_answer(
    what: &'static str,
    subject: String,
    send: impl Fn(u64, Result<Vec<u8>, String>) + Clone + 'static,
) -> impl Fn(u64, Result<JsValue, String>) + 'static {
    move |id, result| match result {
        Ok(done) => match field(&done, "snapshot").dyn_into::<js_sys::Uint8Array>() {
            Ok(bytes) => {
                let (send, subject) = (send.clone(), subject.clone());
                wasm_bindgen_futures::spawn_local(async move {
                    send(id, copy_in_chunks(bytes).await.map_err(|e| format!("{subject}: {e}")));
                });
            }
            Err(_) => send(id, Err(format!("{what}'s answer lacks the snapshot"))),
        },
        Err(message) => send(id, Err(message)),
    }
}

/// How much of a worker's answer is copied into wasm memory at a time
/// (about 10 ms).
const COPY_CHUNK: u32 = 16 << 20;

/// How long one task of the copy runs before it lets the page draw. Each
/// yield costs about a frame (on software WebGL 30-60 ms): a yield per
/// chunk made the 215 MB of a 100k-vertex solver take 0.9 s in 14 tasks.
const COPY_TASK_MS: f64 = 40.0;

/// `bytes` copied into wasm memory a chunk at a time, yielding to the
/// browser when a task has run [`COPY_TASK_MS`], so that a big answer (a
/// 100k-vertex mesh's solver is 215 MB) never holds up a frame for the
/// whole copy.
///
/// # Errors
/// A message when wasm memory cannot hold the copy (a solver of some 500k
/// vertices and more, beside the document open), rather than the abort of
/// a failed allocation, which would stop the editor.
pub(super) async fn copy_in_chunks(bytes: js_sys::Uint8Array) -> Result<Vec<u8>, String> {
    let length = bytes.length();
    let mut out = Vec::new();
    if out.try_reserve_exact(length as usize).is_err() {
        return Err(out_of_memory(u64::from(length)));
    }
    let mut start = 0;
    let mut task_start = js_sys::Date::now();
    while start < length {
        let end = length.min(start + COPY_CHUNK);
        let at = out.len();
        out.resize(at + (end - start) as usize, 0);
        bytes.subarray(start, end).copy_to(&mut out[at..]);
        start = end;
        if start < length && js_sys::Date::now() - task_start >= COPY_TASK_MS {
            yield_to_browser().await;
            task_start = js_sys::Date::now();
        }
    }
    Ok(out)
}

/// The message for a worker's answer of `bytes` that wasm memory cannot
/// take: what it would need, where the limit is, what to do.
fn out_of_memory(bytes: u64) -> String {
    let in_use = crate::memory_bytes();
    format!(
        "the solver needs {:.1} GB more than this browser tab can give beside the {:.1} GB in use \
         (4 GB in all): simplify the mesh, or use the desktop app",
        bytes as f64 / 1e9,
        in_use as f64 / 1e9,
    )
}

/// Resolves in a later task (a zero timeout), letting the browser draw.
async fn yield_to_browser() {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        if let Some(window) = web_sys::window() {
            let _ = window.set_timeout_with_callback(&resolve);
        } else {
            let _ = resolve.call0(&JsValue::NULL);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}
