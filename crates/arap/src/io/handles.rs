//! The JSON handles file:
//!
//! ```json
//! { "mode": "rigid",
//!   "handles": [
//!     { "vertex": 12, "position": [1.5, 2.0] },
//!     { "triangle": 40, "bary": [0.2, 0.3, 0.5], "position": [0.0, -1.0] },
//!     { "vertex": 7, "kind": "advanced", "position": [3.0, 0.5], "rotation": 0.5, "scale": 1.2 },
//!     { "vertex": 30, "kind": "bend", "rotation": -0.3 }
//!   ],
//!   "starch":  [ { "vertex": 40, "amount": 1.0, "extent": 0.5 } ],
//!   "overlap": [ { "vertex": 50, "depth": 1.0, "extent": 0.5 } ] }
//! ```
//!
//! `kind` is `position` (the default), `advanced` or `bend`; `rotation`
//! (radians, counter-clockwise, default 0) and `scale` (default 1) are for
//! advanced and bend pins only, and a bend pin has no `position`. `mode`
//! (optional) is `distort`, `normal` or `rigid` ([`DeformMode`]).
//! `starch` ([`StarchPin`]: `amount` in `[0, 1]`, `extent` >= 0) and
//! `overlap` ([`OverlapPin`]: finite `depth`, `extent` >= 0) are optional
//! lists; the vertices they name are checked by
//! [`starch_field`](crate::starch_field) and [`depth_field`](crate::depth_field).
//!
//! Only the syntax and the ranges of values are checked here; whether the
//! vertices and triangles exist is checked against the mesh by
//! [`crate::Deformer::set_pins`].

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::{DeformMode, Error, Handle, MAX_HANDLES, OverlapPin, Pin, PinKind, PinTarget, StarchPin};

const FORMAT: &str = "handles JSON";

/// A handle and where it should go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandleTarget {
    /// Which point of the mesh.
    pub handle: Handle,
    /// Its target position in mesh coordinates.
    pub position: DVec2,
}

/// A handles file: pins with their targets, and the mode if it names one.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct HandlesFile {
    /// The pins, in the file's order.
    pub pins: Vec<Pin>,
    /// One target per pin (a bend pin's position is its rest point's
    /// unknown, given as NaN: it is not used).
    pub targets: Vec<PinTarget>,
    /// The file's `mode`, if any.
    pub mode: Option<DeformMode>,
    /// The file's `starch` list (empty when it has none).
    pub starch: Vec<StarchPin>,
    /// The file's `overlap` list (empty when it has none).
    pub overlap: Vec<OverlapPin>,
}

impl HandlesFile {
    /// A file of pins and targets, without a mode.
    pub fn new(pins: Vec<Pin>, targets: Vec<PinTarget>) -> Self {
        Self { pins, targets, ..Self::default() }
    }

    /// Sets [`HandlesFile::mode`].
    #[must_use]
    pub fn with_mode(mut self, mode: DeformMode) -> Self {
        self.mode = Some(mode);
        self
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mode: Option<String>,
    handles: Vec<PinEntry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    starch: Vec<StarchEntry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    overlap: Vec<OverlapEntry>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StarchEntry {
    vertex: u64,
    amount: f64,
    extent: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct OverlapEntry {
    vertex: u64,
    depth: f64,
    extent: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PinEntry {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vertex: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    triangle: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bary: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    kind: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    position: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rotation: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<f64>,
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

/// Parses a handles file of position pins only (see [`parse_handles_file`]
/// for advanced and bend pins and the mode).
///
/// # Errors
/// As [`parse_handles_file`], and [`Error::Parse`] for a pin that is not a position pin.
pub fn parse_handles(json: &str) -> Result<Vec<HandleTarget>, Error> {
    let file = parse_handles_file(json)?;
    file.pins
        .iter()
        .zip(&file.targets)
        .enumerate()
        .map(|(i, (pin, target))| match pin.kind {
            PinKind::Position => Ok(HandleTarget { handle: pin.handle, position: target.position }),
            kind => Err(Error::Parse {
                format: FORMAT,
                line: None,
                message: format!("handle {i}: a {} pin, where only position pins are read", kind.name()),
            }),
        })
        .collect()
}

/// Parses a handles file with its pin kinds, rotations, scales and mode.
///
/// # Errors
/// [`Error::Parse`] naming the handle for invalid JSON, a handle with
/// neither or both of `vertex` and `triangle`, `triangle` without `bary`,
/// an index above `u32::MAX`, an unknown `kind` or `mode`, a missing or
/// non-finite position (except on bend pins, which have none), a rotation or
/// scale on a position pin, a non-finite rotation, or a scale that is not
/// finite and above 0; [`Error::TooLarge`] above [`MAX_HANDLES`].
pub fn parse_handles_file(json: &str) -> Result<HandlesFile, Error> {
    let file: File = serde_json::from_str(json).map_err(|e| json_error(FORMAT, &e))?;
    let mode = mode_from_name(FORMAT, file.mode.as_deref())?;
    if file.handles.len() > MAX_HANDLES {
        return Err(Error::TooLarge { what: "handles", count: file.handles.len(), limit: MAX_HANDLES });
    }
    let mut out = HandlesFile { mode, ..HandlesFile::default() };
    for (i, entry) in file.handles.into_iter().enumerate() {
        let (pin, target) = pin_from_entry(i, entry)?;
        out.pins.push(pin);
        out.targets.push(target);
    }
    let (starch, overlap) = field_lists(FORMAT, file.starch, file.overlap)?;
    out.starch = starch;
    out.overlap = overlap;
    Ok(out)
}

/// The mode a file names, if any, checked.
pub(crate) fn mode_from_name(format: &'static str, name: Option<&str>) -> Result<Option<DeformMode>, Error> {
    name.map(|name| {
        DeformMode::from_name(name).ok_or_else(|| Error::Parse {
            format,
            line: None,
            message: format!("unknown mode {name:?} (use \"distort\", \"normal\" or \"rigid\")"),
        })
    })
    .transpose()
}

/// Checks the `starch` and `overlap` lists' values (not their vertices,
/// which need the mesh); errors are in the file `format`.
pub(crate) fn field_lists(
    format: &'static str,
    starch: Vec<StarchEntry>,
    overlap: Vec<OverlapEntry>,
) -> Result<(Vec<StarchPin>, Vec<OverlapPin>), Error> {
    let bad = |list: &str, index: usize, message: String| Error::Parse {
        format,
        line: None,
        message: format!("{list} entry {index}: {message}"),
    };
    let vertex = |list: &str, index: usize, v: u64| {
        u32::try_from(v).map_err(|_| bad(list, index, format!("vertex {v} is too large")))
    };
    let extent = |list: &str, index: usize, e: f64| {
        if e.is_finite() && e >= 0.0 {
            Ok(e)
        } else {
            Err(bad(list, index, format!("extent {e} is not a finite number >= 0")))
        }
    };
    for list in [starch.len(), overlap.len()] {
        if list > MAX_HANDLES {
            return Err(Error::TooLarge { what: "starch or overlap entries", count: list, limit: MAX_HANDLES });
        }
    }
    let starch = starch
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            if !(0.0..=1.0).contains(&e.amount) {
                return Err(bad("starch", i, format!("amount {} is outside [0, 1]", e.amount)));
            }
            Ok(StarchPin {
                vertex: vertex("starch", i, e.vertex)?,
                amount: e.amount,
                extent: extent("starch", i, e.extent)?,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let overlap = overlap
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            if !e.depth.is_finite() {
                return Err(bad("overlap", i, format!("depth {} is not finite", e.depth)));
            }
            Ok(OverlapPin {
                vertex: vertex("overlap", i, e.vertex)?,
                depth: e.depth,
                extent: extent("overlap", i, e.extent)?,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok((starch, overlap))
}

/// Checks one parsed pin object; `index` is its place in its list.
pub(crate) fn pin_from_entry(index: usize, entry: PinEntry) -> Result<(Pin, PinTarget), Error> {
    let bad =
        |message: String| Error::Parse { format: FORMAT, line: None, message: format!("handle {index}: {message}") };
    let kind = match entry.kind.as_deref() {
        None => PinKind::Position,
        Some(name) => PinKind::from_name(name)
            .ok_or_else(|| bad(format!("unknown kind {name:?} (use \"position\", \"advanced\" or \"bend\")")))?,
    };
    let plain = Entry { vertex: entry.vertex, triangle: entry.triangle, bary: entry.bary, position: [0.0; 2] };
    let handle = entry_to_target(index, plain)?.handle;
    let position = match (entry.position, kind) {
        (Some(_), PinKind::Bend) => {
            return Err(bad("a bend pin has no `position` (it goes where the mesh puts it)".into()));
        }
        (None, PinKind::Bend) => DVec2::NAN,
        (None, _) => return Err(bad("missing field `position`".into())),
        (Some(p), _) => DVec2::from(p),
    };
    if kind.holds_position() && !position.is_finite() {
        return Err(bad("`position` is not finite".into()));
    }
    if kind == PinKind::Position && (entry.rotation.is_some() || entry.scale.is_some()) {
        return Err(bad("`rotation` and `scale` need \"kind\": \"advanced\" or \"bend\"".into()));
    }
    let target = PinTarget { position, rotation: entry.rotation.unwrap_or(0.0), scale: entry.scale.unwrap_or(1.0) };
    target.validate(index, kind).map_err(|e| match e {
        Error::BadPinTarget { message, .. } => bad(message),
        other => other,
    })?;
    Ok((Pin { handle, kind }, target))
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

/// Writes handles (position pins) in the file format above.
pub fn handles_to_json(handles: &[HandleTarget]) -> String {
    let pins = handles.iter().map(|h| Pin::position(h.handle)).collect();
    let targets = handles.iter().map(|h| PinTarget::at(h.position)).collect();
    handles_file_to_json(&HandlesFile::new(pins, targets))
}

/// Writes a handles file with its pin kinds and mode (rotation and scale
/// are written for turning pins only, and only when not 0 and 1).
pub fn handles_file_to_json(file: &HandlesFile) -> String {
    let handles = file.pins.iter().zip(&file.targets).map(|(pin, target)| pin_to_entry(pin, target)).collect();
    let (starch, overlap) = field_entries(&file.starch, &file.overlap);
    let file = File { mode: file.mode.map(|m| m.name().to_owned()), handles, starch, overlap };
    // Serialising plain numbers and arrays cannot fail, but NaN becomes null
    // rather than a panic.
    serde_json::to_string_pretty(&file).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// The file form of one pin and its target: the kind unless a position pin,
/// a position unless a bend pin, and a turning pin's rotation and scale when
/// not 0 and 1.
pub(crate) fn pin_to_entry(pin: &Pin, target: &PinTarget) -> PinEntry {
    let plain = target_to_entry(&HandleTarget { handle: pin.handle, position: target.position });
    let turning = pin.kind.holds_rotation();
    PinEntry {
        vertex: plain.vertex,
        triangle: plain.triangle,
        bary: plain.bary,
        kind: (pin.kind != PinKind::Position).then(|| pin.kind.name().to_owned()),
        position: pin.kind.holds_position().then_some(plain.position),
        rotation: (turning && target.rotation != 0.0).then_some(target.rotation),
        scale: (turning && target.scale != 1.0).then_some(target.scale),
    }
}

/// The file form of `starch` and `overlap` lists.
pub(crate) fn field_entries(starch: &[StarchPin], overlap: &[OverlapPin]) -> (Vec<StarchEntry>, Vec<OverlapEntry>) {
    (
        starch
            .iter()
            .map(|p| StarchEntry { vertex: u64::from(p.vertex), amount: p.amount, extent: p.extent })
            .collect(),
        overlap
            .iter()
            .map(|p| OverlapEntry { vertex: u64::from(p.vertex), depth: p.depth, extent: p.extent })
            .collect(),
    )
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

    #[test]
    fn pin_kinds_and_mode_round_trip() {
        let json = r#"{ "mode": "rigid", "handles": [
            { "vertex": 12, "position": [1.5, 2.0] },
            { "vertex": 7, "kind": "advanced", "position": [3.0, 0.5], "rotation": 0.5, "scale": 1.2 },
            { "triangle": 4, "bary": [0.5, 0.5, 0.0], "kind": "bend", "rotation": -0.3 } ] }"#;
        let file = parse_handles_file(json).unwrap();
        assert_eq!(file.mode, Some(DeformMode::Rigid));
        let kinds: Vec<PinKind> = file.pins.iter().map(|p| p.kind).collect();
        assert_eq!(kinds, [PinKind::Position, PinKind::Advanced, PinKind::Bend]);
        assert_eq!(file.targets[1], PinTarget::at(DVec2::new(3.0, 0.5)).with_rotation(0.5).with_scale(1.2));
        assert_eq!((file.targets[2].rotation, file.targets[2].scale), (-0.3, 1.0));
        let again = parse_handles_file(&handles_file_to_json(&file)).unwrap();
        assert_eq!((again.mode, &again.pins), (file.mode, &file.pins));
        assert_eq!(again.targets[1], file.targets[1]);
        assert!(parse_handles(json).unwrap_err().to_string().contains("handle 1: a advanced pin"));
    }

    #[test]
    fn bad_pin_values_name_the_handle() {
        let err = |entry: &str| parse_handles_file(&format!("{{\"handles\": [{entry}]}}")).unwrap_err().to_string();
        let cases = [
            (r#"{"vertex": 1, "kind": "starch", "position": [0, 0]}"#, "unknown kind"),
            (r#"{"vertex": 1, "kind": "advanced", "position": [0, 0], "rotation": 1e999}"#, "handles JSON"),
            (r#"{"vertex": 1, "kind": "advanced", "position": [0, 0], "scale": 0}"#, "scale 0"),
            (r#"{"vertex": 1, "kind": "bend", "scale": -1}"#, "scale -1"),
            (r#"{"vertex": 1, "kind": "bend", "position": [0, 0]}"#, "no `position`"),
            (r#"{"vertex": 1, "kind": "advanced"}"#, "missing field `position`"),
            (r#"{"vertex": 1, "position": [0, 0], "rotation": 1}"#, "need"),
        ];
        for (entry, want) in cases {
            let message = err(entry);
            assert!(message.contains(want) && !message.contains('\n'), "{entry}: {message}");
        }
        let mode = parse_handles_file(r#"{"mode": "stiff", "handles": []}"#).unwrap_err().to_string();
        assert!(mode.contains("unknown mode \"stiff\""), "{mode}");
    }

    #[test]
    fn starch_and_overlap_lists_round_trip_and_bad_values_name_the_entry() {
        let json = r#"{ "handles": [ { "vertex": 1, "position": [0, 0] } ],
            "starch": [ { "vertex": 40, "amount": 1.0, "extent": 0.5 }, { "vertex": 3, "amount": 0.25, "extent": 0 } ],
            "overlap": [ { "vertex": 50, "depth": -1.5, "extent": 2.0 } ] }"#;
        let file = parse_handles_file(json).unwrap();
        assert_eq!(file.starch[1], StarchPin { vertex: 3, amount: 0.25, extent: 0.0 });
        assert_eq!(file.overlap, [OverlapPin { vertex: 50, depth: -1.5, extent: 2.0 }]);
        let again = parse_handles_file(&handles_file_to_json(&file)).unwrap();
        assert_eq!((again.starch, again.overlap), (file.starch, file.overlap));
        let err = |lists: &str| parse_handles_file(&format!("{{\"handles\": [], {lists}}}")).unwrap_err().to_string();
        let cases = [
            (r#""starch": [{"vertex": 1, "amount": 1.5, "extent": 1}]"#, "starch entry 0: amount 1.5"),
            (
                r#""starch": [{"vertex": 1, "amount": 0.5, "extent": 1}, {"vertex": 1, "amount": -0.1, "extent": 1}]"#,
                "starch entry 1: amount -0.1",
            ),
            (r#""starch": [{"vertex": 1, "amount": 0.5, "extent": -2}]"#, "starch entry 0: extent -2"),
            (r#""overlap": [{"vertex": 1, "depth": 1, "extent": -0.5}]"#, "overlap entry 0: extent -0.5"),
            (
                r#""overlap": [{"vertex": 99999999999, "depth": 1, "extent": 1}]"#,
                "overlap entry 0: vertex 99999999999 is too large",
            ),
            (r#""overlap": [{"vertex": 1, "extent": 1}]"#, "missing field `depth`"),
        ];
        for (lists, want) in cases {
            let message = err(lists);
            assert!(message.contains(want) && !message.contains('\n'), "{lists}: {message}");
        }
    }
}
