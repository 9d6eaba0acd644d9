//! Where the web editor keeps its autosaved scene: IndexedDB (database
//! `arap-editor`, store `autosave`, key `scene`), which holds scenes of
//! hundreds of megabytes where `localStorage` stops at about 5 MB (a 100k
//! vertex scene did not fit). Scenes autosaved by earlier versions in
//! `localStorage` are still restored, and removed after the first save.
//!
//! IndexedDB is asynchronous and the editor's autosave call is not, so a
//! write runs in the background; when it fails (over the quota, or private
//! browsing without IndexedDB) the previous autosave stays in place and the
//! failure is reported by the next autosave call.

use std::cell::RefCell;

use js_sys::Promise;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;
use web_sys::{IdbDatabase, IdbObjectStore, IdbOpenDbRequest, IdbRequest, IdbTransaction, IdbTransactionMode};

use crate::js::describe;

const DATABASE: &str = "arap-editor";
const STORE: &str = "autosave";
const KEY: &str = "scene";
/// Where earlier versions kept the autosave (`localStorage`).
const LEGACY_KEY: &str = "arap-editor-autosave";

thread_local! {
    /// Why the last background write failed, until an autosave call reports it.
    static LAST_FAILURE: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// A promise settled by `target`'s `success_event` (resolved with
/// `result()`) or by its `error` / `abort` events (rejected).
fn settle(target: &web_sys::EventTarget, success_event: &str, result: impl FnOnce() -> JsValue + 'static) -> Promise {
    let target = target.clone();
    let success_event = success_event.to_owned();
    // `Promise::new` takes an `FnMut` but calls it once.
    let mut result = Some(result);
    Promise::new(&mut move |resolve, reject| {
        let result = result.take();
        let on_success = Closure::once_into_js(move || {
            let value = result.map_or(JsValue::UNDEFINED, |r| r());
            let _ = resolve.call1(&JsValue::NULL, &value);
        });
        let fail = reject.clone();
        let on_error = Closure::once_into_js(move |event: web_sys::Event| {
            let _ = fail.call1(&JsValue::NULL, &event);
        });
        let on_abort = Closure::once_into_js(move |event: web_sys::Event| {
            let _ = reject.call1(&JsValue::NULL, &event);
        });
        let _ = target.add_event_listener_with_callback(&success_event, on_success.unchecked_ref());
        let _ = target.add_event_listener_with_callback("error", on_error.unchecked_ref());
        let _ = target.add_event_listener_with_callback("abort", on_abort.unchecked_ref());
    })
}

/// The message of a rejected IndexedDB request or transaction (its `error`).
fn failure(value: &JsValue) -> String {
    let error = value
        .dyn_ref::<web_sys::Event>()
        .and_then(|e| e.target())
        .and_then(|t| js_sys::Reflect::get(&t, &JsValue::from_str("error")).ok())
        .filter(|e| !e.is_null() && !e.is_undefined());
    describe(error.as_ref().unwrap_or(value))
}

async fn open() -> Result<IdbDatabase, String> {
    let factory = web_sys::window()
        .and_then(|w| w.indexed_db().ok().flatten())
        .ok_or("this browser keeps no IndexedDB (private browsing?)")?;
    let request: IdbOpenDbRequest = factory.open_with_u32(DATABASE, 1).map_err(|e| describe(&e))?;
    // The first open creates the store.
    let upgrade = request.clone();
    let on_upgrade = Closure::once_into_js(move || {
        if let Ok(db) = upgrade.result().and_then(|r| r.dyn_into::<IdbDatabase>())
            && !db.object_store_names().contains(STORE)
        {
            let _ = db.create_object_store(STORE);
        }
    });
    request.set_onupgradeneeded(Some(on_upgrade.unchecked_ref()));
    let result_of = request.clone();
    let opened = settle(&request, "success", move || result_of.result().unwrap_or(JsValue::NULL));
    let db = JsFuture::from(opened).await.map_err(|e| failure(&e))?;
    db.dyn_into::<IdbDatabase>().map_err(|_| "IndexedDB opened something that is not a database".into())
}

fn store(db: &IdbDatabase, mode: IdbTransactionMode) -> Result<(IdbTransaction, IdbObjectStore), String> {
    let transaction = db.transaction_with_str_and_mode(STORE, mode).map_err(|e| describe(&e))?;
    let store = transaction.object_store(STORE).map_err(|e| describe(&e))?;
    Ok((transaction, store))
}

async fn write(scene_json: String) -> Result<(), String> {
    let db = open().await?;
    let (transaction, store) = store(&db, IdbTransactionMode::Readwrite)?;
    store.put_with_key(&JsValue::from_str(&scene_json), &JsValue::from_str(KEY)).map_err(|e| describe(&e))?;
    // Written once the transaction completes (a quota error aborts it).
    JsFuture::from(settle(&transaction, "complete", || JsValue::UNDEFINED)).await.map_err(|e| failure(&e))?;
    db.close();
    if let Some(storage) = local_storage() {
        let _ = storage.remove_item(LEGACY_KEY);
    }
    Ok(())
}

async fn read() -> Result<Option<String>, String> {
    let db = open().await?;
    let (_, store) = store(&db, IdbTransactionMode::Readonly)?;
    let request: IdbRequest = store.get(&JsValue::from_str(KEY)).map_err(|e| describe(&e))?;
    let result_of = request.clone();
    let value = JsFuture::from(settle(&request, "success", move || result_of.result().unwrap_or(JsValue::NULL)))
        .await
        .map_err(|e| failure(&e))?;
    db.close();
    Ok(value.as_string())
}

fn local_storage() -> Option<web_sys::Storage> {
    web_sys::window()?.local_storage().ok().flatten()
}

/// Replaces the autosave with `scene_json`, in the background.
///
/// # Errors
/// A message for the status bar when the previous background write failed
/// (this one is still attempted).
pub(super) fn store_scene(scene_json: &str) -> Result<(), String> {
    let megabytes = scene_json.len() as f64 / 1e6;
    let json = scene_json.to_owned();
    wasm_bindgen_futures::spawn_local(async move {
        if let Err(e) = write(json).await {
            let message = format!(
                "the scene ({megabytes:.1} MB) could not be autosaved in the browser's storage: use Save scene ({e})"
            );
            LAST_FAILURE.with(|f| *f.borrow_mut() = Some(message));
        }
    });
    match LAST_FAILURE.with(|f| f.borrow_mut().take()) {
        Some(message) => Err(message),
        None => Ok(()),
    }
}

/// The autosaved scene, if there is one: IndexedDB's, else an earlier
/// version's in `localStorage`.
pub(super) async fn load() -> Option<String> {
    match read().await {
        Ok(Some(scene)) => Some(scene),
        Ok(None) | Err(_) => local_storage()?.get_item(LEGACY_KEY).ok().flatten(),
    }
}
