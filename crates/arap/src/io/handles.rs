//! The JSON handles file:
//!
//! ```json
//! { "handles": [
//!     { "vertex": 12, "position": [1.5, 2.0] },
//!     { "triangle": 40, "bary": [0.2, 0.3, 0.5], "position": [0.0, -1.0] }
//! ] }
//! ```
//!
//! Only the syntax is checked here; whether the vertices and triangles exist
//! is checked against the mesh by [`crate::Deformer::set_handles`].

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::{Error, Handle, MAX_HANDLES};

const FORMAT: &str = "handles JSON";

/// A handle and where it should go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandleTarget {
    /// Which point of the mesh.
    pub handle: Handle,
    /// Its target position in mesh coordinates.
    pub position: DVec2,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    handles: Vec<Entry>,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct Entry {
    #[serde(skip_serializing_if = "Option::is_none")]
    vertex: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    triangle: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bary: Option<[f64; 3]>,
    position: [f64; 2],
}

/// Parses a handles file.
///
/// # Errors
/// [`Error::Parse`] for invalid JSON, a handle with neither or both of
/// `vertex` and `triangle`, `triangle` without `bary`, a non-finite position,
/// or an index above `u32::MAX`; [`Error::TooLarge`] above [`MAX_HANDLES`].
pub fn parse_handles(json: &str) -> Result<Vec<HandleTarget>, Error> {
    let file: File = serde_json::from_str(json).map_err(|e| json_error(FORMAT, &e))?;
    let entries = file.handles;
    if entries.len() > MAX_HANDLES {
        return Err(Error::TooLarge { what: "handles", count: entries.len(), limit: MAX_HANDLES });
    }
    entries.into_iter().enumerate().map(|(i, entry)| entry_to_target(i, entry)).collect()
}

/// Checks one parsed handle object.
pub(crate) fn entry_to_target(index: usize, entry: Entry) -> Result<HandleTarget, Error> {
    let bad =
        |message: String| Error::Parse { format: FORMAT, line: None, message: format!("handle {index}: {message}") };
    let to_u32 = |value: u64, what: &str| u32::try_from(value).map_err(|_| bad(format!("{what} {value} is too large")));
    let handle = match (entry.vertex, entry.triangle, entry.bary) {
        (Some(v), None, None) => Handle::Vertex(to_u32(v, "vertex")?),
        (None, Some(t), Some(bary)) => Handle::Point { triangle: to_u32(t, "triangle")?, bary },
        (None, Some(_), None) => return Err(bad("`triangle` needs `bary` weights".into())),
        (None, None, _) => return Err(bad("needs `vertex` or `triangle`".into())),
        (Some(_), Some(_), _) | (Some(_), None, Some(_)) => {
            return Err(bad("give either `vertex` or `triangle` + `bary`, not both".into()));
        }
    };
    let position = DVec2::from(entry.position);
    if !position.is_finite() {
        return Err(bad("`position` is not finite".into()));
    }
    Ok(HandleTarget { handle, position })
}

/// The file form of one handle and target.
pub(crate) fn target_to_entry(target: &HandleTarget) -> Entry {
    let position = target.position.to_array();
    match target.handle {
        Handle::Vertex(v) => Entry { vertex: Some(u64::from(v)), triangle: None, bary: None, position },
        Handle::Point { triangle, bary } => {
            Entry { vertex: None, triangle: Some(u64::from(triangle)), bary: Some(bary), position }
        }
    }
}

/// Writes handles in the file format above.
pub fn handles_to_json(handles: &[HandleTarget]) -> String {
    let file = File { handles: handles.iter().map(target_to_entry).collect() };
    // Serialising plain numbers and arrays cannot fail, but NaN becomes null
    // rather than a panic.
    serde_json::to_string_pretty(&file).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// A serde_json error as [`Error::Parse`].
pub(crate) fn json_error(format: &'static str, e: &serde_json::Error) -> Error {
    Error::Parse { format, line: Some(e.line()), message: strip_position(&e.to_string()) }
}

/// serde_json appends " at line L column C"; the line is reported separately.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(at) => message[..at].to_owned(),
        None => message.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let json = r#"{ "handles": [
            { "vertex": 12, "position": [1.5, 2.0] },
            { "triangle": 40, "bary": [0.2, 0.3, 0.5], "position": [0.0, -1.0] } ] }"#;
        let handles = parse_handles(json).unwrap();
        assert_eq!(handles[0], HandleTarget { handle: Handle::Vertex(12), position: DVec2::new(1.5, 2.0) });
        assert_eq!(handles[1].handle, Handle::Point { triangle: 40, bary: [0.2, 0.3, 0.5] });
        assert_eq!(parse_handles(&handles_to_json(&handles)).unwrap(), handles);
    }

    #[test]
    fn bad_files() {
        let err = |j: &str| parse_handles(j).unwrap_err().to_string();
        assert!(err("").contains("handles JSON"));
        assert!(err("{\"handles\": [{\"position\": [0, 0]}]}").contains("needs `vertex`"));
        assert!(err("{\"handles\": [{\"triangle\": 1, \"position\": [0, 0]}]}").contains("bary"));
        assert!(err("{\"handles\": [{\"vertex\": 1}]}").contains("position"));
        assert!(err("{\"handles\": [{\"vertex\": 99999999999, \"position\": [0, 0]}]}").contains("too large"));
        assert!(err("{\"handles\": [{\"vertex\": -1, \"position\": [0, 0]}]}").contains("line 1"));
        assert!(err("{\"handles\": [{\"vertex\": 1, \"position\": [1e999, 0]}]}").contains("handles JSON"));
        assert!(parse_handles("{\"handles\": []}").unwrap().is_empty());
    }
}
