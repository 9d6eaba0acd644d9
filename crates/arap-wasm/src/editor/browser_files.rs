//! Files in and out of the browser: reading `File` objects (picked or
//! re-opened after a restart), the file picker, downloads, and
//! `globalThis.arapLastFiles`, the last files read (for that restart).

use arap_editor::{InputFile, Message, Messenger, SavedKind};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

use crate::js::{describe, js_error};

/// Keeps the files as `globalThis.arapLastFiles` (an array of `File`s), for
/// the page to re-open after a restart.
pub(super) fn remember_files(files: &[InputFile]) {
    let list = js_sys::Array::new();
    for file in files {
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(&file.bytes[..]));
        if let Ok(f) = web_sys::File::new_with_u8_array_sequence(&parts, &file.name) {
            list.push(&f);
        }
    }
    let _ = js_sys::Reflect::set(&js_sys::global(), &JsValue::from_str("arapLastFiles"), &list);
}

/// Reads browser `File`s and sends them as one batch, after a
/// [`Message::ReadingFiles`] sent at once (so the editor is busy meanwhile).
pub(super) async fn read_files(files: Vec<web_sys::File>, messenger: Messenger) {
    messenger.send(Message::ReadingFiles);
    let mut out = Vec::with_capacity(files.len());
    for file in files {
        match JsFuture::from(file.array_buffer()).await {
            Ok(buffer) => out.push(InputFile::new(file.name(), js_sys::Uint8Array::new(&buffer).to_vec())),
            Err(e) => {
                let error = format!("{}: {}", file.name(), describe(&e));
                return messenger.send(Message::FilesRead(Err(error)));
            }
        }
    }
    remember_files(&out);
    messenger.send(Message::FilesRead(Ok(out)));
}

/// Shows an `<input type=file multiple>` and sends the chosen files.
pub(super) fn pick_files(messenger: Messenger) -> Result<(), JsValue> {
    let document = web_sys::window().and_then(|w| w.document()).ok_or_else(|| js_error("no document"))?;
    let input = document.create_element("input")?.dyn_into::<web_sys::HtmlInputElement>()?;
    input.set_type("file");
    input.set_multiple(true);
    input.set_accept(".obj,.mtl,.png,.jpg,.jpeg,.gif,.json");
    let picked = input.clone();
    let on_change = Closure::once_into_js(move || {
        let Some(list) = picked.files() else { return };
        let files: Vec<web_sys::File> = (0..list.length()).filter_map(|i| list.get(i)).collect();
        wasm_bindgen_futures::spawn_local(read_files(files, messenger));
    });
    input.set_onchange(Some(on_change.unchecked_ref()));
    input.click();
    Ok(())
}

/// Offers `contents` as a download named `name`.
pub(super) fn download(name: &str, contents: &[u8]) -> Result<(), JsValue> {
    let document = web_sys::window().and_then(|w| w.document()).ok_or_else(|| js_error("no document"))?;
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(contents));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(SavedKind::of(name).mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob)?;
    let anchor = document.create_element("a")?.dyn_into::<web_sys::HtmlAnchorElement>()?;
    anchor.set_href(&url);
    anchor.set_download(name);
    anchor.click();
    // Free the blob once the download has started.
    let revoke = Closure::once_into_js(move || {
        let _ = web_sys::Url::revoke_object_url(&url);
    });
    web_sys::window()
        .ok_or_else(|| js_error("no window"))?
        .set_timeout_with_callback_and_timeout_and_arguments_0(revoke.unchecked_ref(), 10_000)?;
    Ok(())
}
