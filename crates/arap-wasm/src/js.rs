//! Conversions between Rust errors and JavaScript values, shared by the
//! solver's API and the editor's web side (a leaf: it uses no other module).

#[cfg(feature = "editor")]
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;

/// A JavaScript `Error` with `message`, as a value to return or throw.
#[cfg(feature = "editor")]
pub(crate) fn js_error(message: &str) -> JsValue {
    js_sys::Error::new(message).into()
}

/// A thrown `Error` with the message of any Rust error.
pub(crate) fn to_js(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// What a JavaScript exception or rejection says, for a message to a person.
#[cfg(feature = "editor")]
pub(crate) fn describe(value: &JsValue) -> String {
    value
        .dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .or_else(|| value.as_string())
        .unwrap_or_else(|| format!("{value:?}"))
}
