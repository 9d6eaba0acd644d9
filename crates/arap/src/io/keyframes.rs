//! The JSON key frames file:
//!
//! ```json
//! { "mode": "rigid",
//!   "keyframes": [
//!     { "time": 0.0, "handles": [ { "vertex": 12, "position": [1.5, 2.0] },
//!                                 { "vertex": 30, "kind": "advanced", "position": [0, 1], "rotation": 0 } ] },
//!     { "time": 1.5, "handles": [ { "vertex": 12, "position": [2.0, 2.5] },
//!                                 { "vertex": 30, "kind": "advanced", "position": [0, 1], "rotation": 1.2, "scale": 1.5 } ] }
//!   ],
//!   "starch":  [ { "vertex": 40, "amount": 1.0, "extent": 0.5 } ],
//!   "overlap": [ { "vertex": 50, "depth": 1.0, "extent": 0.5 } ] }
//! ```
//!
//! Every key frame lists the same handles (same vertex, or triangle and
//! bary, in the same order, of the same `kind`), with that key's values;
//! times increase. A handle entry is a handles file entry
//! ([`crate::io::handles`]): `kind` (`position`, the default, `advanced` or
//! `bend`), `position` (none on a bend pin), and on advanced and bend pins
//! `rotation` (radians, counter-clockwise, default 0) and `scale` (default 1),
//! interpolated as [`crate::animation`] says. `mode`, `starch` and `overlap`
//! are optional and mean what they mean in the handles file.
//!
//! An optional `follow` list beside `keyframes` makes handles trail others
//! (follow-through, see [`crate::animation::follow`]):
//!
//! ```json
//! "follow": [ { "handle": 3, "leader": 0, "delay": 0.2, "damping": 0.5, "frequency": 2.0 } ]
//! ```
//!
//! `handle` and `leader` are positions in the key frames' handle list
//! (0-based; neither may be a bend pin); `delay` (seconds, default 0.1),
//! `damping` (ratio, 1 = critically damped, default 0.5) and `frequency` (Hz,
//! default 2) may be left out. The optional lists and fields are written only
//! when they say something, so files of position pins alone read and write
//! as before.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::handles::{
    OverlapEntry, PinEntry, StarchEntry, field_entries, field_lists, json_error, mode_from_name, pin_from_entry,
    pin_to_entry,
};
use crate::animation::{Animation, Follow, KeyFrame};
use crate::{DeformMode, Error, MAX_HANDLES, OverlapPin, Pin, PinTarget, StarchPin};

const FORMAT: &str = "key frames JSON";

/// A key frames file: the animation, and the mode and fields it names.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct KeyframesFile {
    /// The pins, their key frames and follow list.
    pub animation: Animation,
    /// The file's `mode`, if any.
    pub mode: Option<DeformMode>,
    /// The file's `starch` list (empty when it has none).
    pub starch: Vec<StarchPin>,
    /// The file's `overlap` list (empty when it has none).
    pub overlap: Vec<OverlapPin>,
}

impl KeyframesFile {
    /// A file of `animation` alone: no mode, no starch, no overlap.
    pub fn new(animation: Animation) -> Self {
        Self { animation, mode: None, starch: Vec::new(), overlap: Vec::new() }
    }

    /// Sets [`KeyframesFile::mode`].
    #[must_use]
    pub fn with_mode(mut self, mode: DeformMode) -> Self {
        self.mode = Some(mode);
        self
    }

    /// Sets [`KeyframesFile::starch`].
    #[must_use]
    pub fn with_starch(mut self, starch: Vec<StarchPin>) -> Self {
        self.starch = starch;
        self
    }

    /// Sets [`KeyframesFile::overlap`].
    #[must_use]
    pub fn with_overlap(mut self, overlap: Vec<OverlapPin>) -> Self {
        self.overlap = overlap;
        self
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mode: Option<String>,
    keyframes: Vec<Key>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    follow: Vec<FollowEntry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    starch: Vec<StarchEntry>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    overlap: Vec<OverlapEntry>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FollowEntry {
    handle: usize,
    leader: usize,
    #[serde(default = "default_delay")]
    delay: f64,
    #[serde(default = "default_damping")]
    damping: f64,
    #[serde(default = "default_frequency")]
    frequency: f64,
}

fn default_delay() -> f64 {
    Follow::DEFAULT_DELAY
}

fn default_damping() -> f64 {
    Follow::DEFAULT_DAMPING
}

fn default_frequency() -> f64 {
    Follow::DEFAULT_FREQUENCY
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Key {
    time: f64,
    handles: Vec<PinEntry>,
}

/// Parses a key frames file into an [`Animation`] (the file's mode, starch
/// and overlap, if any, are checked and dropped: see [`parse_keyframes_file`]).
///
/// # Errors
/// As [`parse_keyframes_file`].
pub fn parse_keyframes(json: &str) -> Result<Animation, Error> {
    parse_keyframes_file(json).map(|file| file.animation)
}

/// Parses a key frames file with its pin kinds, rotations, scales, mode,
/// starch and overlap.
///
/// # Errors
/// [`Error::Parse`] for invalid JSON; a bad handle entry (as in
/// [`crate::io::handles::parse_handles_file`], named by key frame and handle);
/// key frames that do not list the same handles of the same kinds; times
/// that do not increase or other bad key values (see
/// [`Animation::with_pins`]); a bad follow list (see
/// [`Animation::with_follow`]); an unknown mode or a bad starch or overlap
/// entry. [`Error::TooLarge`] above [`MAX_HANDLES`] handles per key.
pub fn parse_keyframes_file(json: &str) -> Result<KeyframesFile, Error> {
    let file: File = serde_json::from_str(json).map_err(|e| json_error(FORMAT, &e))?;
    let bad = |message: String| Error::Parse { format: FORMAT, line: None, message };
    let mode = mode_from_name(FORMAT, file.mode.as_deref())?;
    let (starch, overlap) = field_lists(FORMAT, file.starch, file.overlap)?;
    let mut pins: Vec<Pin> = Vec::new();
    let mut keys = Vec::with_capacity(file.keyframes.len());
    for (k, key) in file.keyframes.into_iter().enumerate() {
        if key.handles.len() > MAX_HANDLES {
            return Err(Error::TooLarge { what: "handles", count: key.handles.len(), limit: MAX_HANDLES });
        }
        let entries: Vec<(Pin, PinTarget)> =
            key.handles.into_iter().enumerate().map(|(i, e)| pin_from_entry(i, e)).collect::<Result<_, _>>().map_err(
                |e| match e {
                    // "handle i: ..." from the handles file's checks, here in a key.
                    Error::Parse { message, .. } => bad(format!("key frame {k}: {message}")),
                    other => other,
                },
            )?;
        if k == 0 {
            pins = entries.iter().map(|(p, _)| *p).collect();
        } else if entries.len() != pins.len() || entries.iter().zip(&pins).any(|((p, _), q)| p.handle != q.handle) {
            return Err(bad(format!("key frame {k} does not list the same handles as key frame 0")));
        } else if let Some(i) = (0..pins.len()).find(|&i| entries[i].0.kind != pins[i].kind) {
            return Err(bad(format!(
                "key frame {k}: handle {i} is {} pin, but {} pin in key frame 0 (a pin keeps its kind in every key)",
                a_kind(entries[i].0.kind),
                a_kind(pins[i].kind)
            )));
        }
        let targets: Vec<DVec2> = entries.iter().map(|(_, t)| t.position).collect();
        let rotations = entries.iter().map(|(_, t)| t.rotation).collect();
        let scales = entries.iter().map(|(_, t)| t.scale).collect();
        keys.push(KeyFrame::new(key.time, targets).with_turns(rotations, scales));
    }
    let follow = file
        .follow
        .iter()
        .map(|f| {
            Follow::new(f.handle, f.leader).with_delay(f.delay).with_damping(f.damping).with_frequency(f.frequency)
        })
        .collect();
    // In a file, a bad key frame or follow entry is a parse error of that file.
    let animation = Animation::with_pins(pins, keys).and_then(|a| a.with_follow(follow)).map_err(|e| match e {
        Error::NoKeyFrames | Error::BadKeyFrame { .. } | Error::BadFollow { .. } => bad(e.to_string()),
        other => other,
    })?;
    Ok(KeyframesFile { animation, mode, starch, overlap })
}

/// "a position", "an advanced", "a bend".
fn a_kind(kind: crate::PinKind) -> String {
    let article = if kind == crate::PinKind::Advanced { "an" } else { "a" };
    format!("{article} {}", kind.name())
}

/// Writes an animation in the file format above.
pub fn keyframes_to_json(animation: &Animation) -> String {
    to_json(animation, None, &[], &[])
}

/// Writes a key frames file with its mode, starch and overlap.
pub fn keyframes_file_to_json(file: &KeyframesFile) -> String {
    to_json(&file.animation, file.mode, &file.starch, &file.overlap)
}

fn to_json(animation: &Animation, mode: Option<DeformMode>, starch: &[StarchPin], overlap: &[OverlapPin]) -> String {
    let (starch, overlap) = field_entries(starch, overlap);
    let file = File {
        mode: mode.map(|m| m.name().to_owned()),
        keyframes: animation
            .keys()
            .iter()
            .map(|key| Key {
                time: key.time,
                handles: animation
                    .pins()
                    .iter()
                    .zip(&key.targets)
                    .enumerate()
                    .map(|(i, (pin, &position))| {
                        pin_to_entry(pin, &PinTarget { position, rotation: key.rotation(i), scale: key.scale(i) })
                    })
                    .collect(),
            })
            .collect(),
        follow: animation
            .follow()
            .iter()
            .map(|f| FollowEntry {
                handle: f.handle,
                leader: f.leader,
                delay: f.delay,
                damping: f.damping,
                frequency: f.frequency,
            })
            .collect(),
        starch,
        overlap,
    };
    serde_json::to_string_pretty(&file).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let json = r#"{ "keyframes": [
            { "time": 0.0, "handles": [ { "vertex": 1, "position": [0, 0] },
                                        { "triangle": 2, "bary": [0.2, 0.3, 0.5], "position": [1, 0] } ] },
            { "time": 1.5, "handles": [ { "vertex": 1, "position": [0, 1] },
                                        { "triangle": 2, "bary": [0.2, 0.3, 0.5], "position": [2, 0] } ] } ] }"#;
        let animation = parse_keyframes(json).unwrap();
        assert_eq!(animation.keys().len(), 2);
        assert_eq!(animation.handles().len(), 2);
        assert_eq!(parse_keyframes(&keyframes_to_json(&animation)).unwrap(), animation);

        let err = |j: &str| parse_keyframes(j).unwrap_err().to_string();
        assert!(err(r#"{"keyframes": []}"#).contains("no key frames"));
        assert!(err("[1, 2").contains("key frames JSON"));
        let different = r#"{"keyframes": [
            {"time": 0, "handles": [{"vertex": 1, "position": [0, 0]}]},
            {"time": 1, "handles": [{"vertex": 2, "position": [0, 0]}]}]}"#;
        assert!(err(different).contains("same handles"));
        let backwards = r#"{"keyframes": [
            {"time": 1, "handles": [{"vertex": 1, "position": [0, 0]}]},
            {"time": 0, "handles": [{"vertex": 1, "position": [0, 0]}]}]}"#;
        assert!(err(backwards).contains("not after"));
    }

    #[test]
    fn follow_lists_read_write_and_are_checked() {
        let file = |follow: &str| {
            format!(
                r#"{{ "keyframes": [
                {{ "time": 0, "handles": [ {{ "vertex": 1, "position": [0, 0] }}, {{ "vertex": 2, "position": [1, 0] }} ] }},
                {{ "time": 1, "handles": [ {{ "vertex": 1, "position": [0, 1] }}, {{ "vertex": 2, "position": [1, 0] }} ] }} ]
                {follow} }}"#
            )
        };
        let plain = parse_keyframes(&file("")).unwrap();
        assert!(plain.follow().is_empty());
        assert!(!keyframes_to_json(&plain).contains("follow"), "no follow list is written when there is none");

        let animation =
            parse_keyframes(&file(r#", "follow": [ { "handle": 1, "leader": 0, "delay": 0.25 } ]"#)).unwrap();
        let follow = animation.follow()[0];
        assert_eq!((follow.handle, follow.leader, follow.delay), (1, 0, 0.25));
        assert_eq!((follow.damping, follow.frequency), (Follow::DEFAULT_DAMPING, Follow::DEFAULT_FREQUENCY));
        assert_eq!(parse_keyframes(&keyframes_to_json(&animation)).unwrap(), animation);

        let err = |follow: &str| parse_keyframes(&file(follow)).unwrap_err().to_string();
        assert!(err(r#", "follow": [ { "handle": 1, "leader": 1 } ]"#).contains("cannot follow itself"));
        assert!(err(r#", "follow": [ { "handle": 5, "leader": 0 } ]"#).contains("handle 5 does not exist"));
        assert!(err(r#", "follow": [ { "handle": 1, "leader": 0, "damping": -1 } ]"#).contains("damping -1"));
        assert!(err(r#", "follow": [ { "handle": -1, "leader": 0 } ]"#).contains("line"));
        assert!(err(r#", "follow": [ { "handle": 1, "leader": 0, "stiffness": 3 } ]"#).contains("stiffness"));
    }

    #[test]
    fn kinds_turns_mode_and_fields_read_write_and_are_checked() {
        let json = r#"{ "mode": "rigid",
          "keyframes": [
            { "time": 0, "handles": [ { "vertex": 1, "position": [0, 0] },
                                      { "vertex": 2, "kind": "advanced", "position": [1, 0] },
                                      { "vertex": 3, "kind": "bend", "rotation": -0.5 } ] },
            { "time": 2, "handles": [ { "vertex": 1, "position": [0, 1] },
                                      { "vertex": 2, "kind": "advanced", "position": [1, 0], "rotation": 1.5, "scale": 2 },
                                      { "vertex": 3, "kind": "bend", "scale": 0.5 } ] } ],
          "starch": [ { "vertex": 4, "amount": 0.5, "extent": 1 } ],
          "overlap": [ { "vertex": 5, "depth": -1, "extent": 2 } ] }"#;
        let file = parse_keyframes_file(json).unwrap();
        let a = &file.animation;
        let kinds: Vec<crate::PinKind> = a.pins().iter().map(|p| p.kind).collect();
        assert_eq!(kinds, [crate::PinKind::Position, crate::PinKind::Advanced, crate::PinKind::Bend]);
        assert_eq!((a.keys()[1].rotation(1), a.keys()[1].scale(1)), (1.5, 2.0));
        assert_eq!((a.keys()[0].rotation(2), a.keys()[1].scale(2)), (-0.5, 0.5));
        assert!(a.keys()[0].targets[2].is_nan(), "a bend pin has no position");
        assert_eq!(file.mode, Some(DeformMode::Rigid));
        assert_eq!(file.starch, [StarchPin { vertex: 4, amount: 0.5, extent: 1.0 }]);
        assert_eq!(file.overlap, [OverlapPin { vertex: 5, depth: -1.0, extent: 2.0 }]);
        // The middle of the linear scale of pin 1 is the geometric mean, √2.
        let mut out = Vec::new();
        a.pin_targets_at(1.0, crate::animation::Interpolation::Linear, &mut out);
        assert!((out[1].scale - 2f64.sqrt()).abs() < 1e-12 && (out[1].rotation - 0.75).abs() < 1e-12);
        // Round trip (text to text: a bend pin's NaN position is not equal to itself).
        let written = keyframes_file_to_json(&file);
        assert!(!written.contains("null"), "{written}");
        let again = parse_keyframes_file(&written).unwrap();
        assert_eq!(keyframes_file_to_json(&again), written);
        assert_eq!((again.mode, &again.starch, &again.overlap), (file.mode, &file.starch, &file.overlap));
        assert_eq!(again.animation.pins(), a.pins());
        assert_eq!(again.animation.keys()[1].rotations, a.keys()[1].rotations);
        // A file of position pins writes no kinds, turns or top-level lists.
        let plain = keyframes_to_json(
            &parse_keyframes(r#"{"keyframes": [{"time": 0, "handles": [{"vertex": 1, "position": [0, 0]}]}]}"#)
                .unwrap(),
        );
        for absent in ["kind", "rotation", "scale", "mode", "starch", "overlap"] {
            assert!(!plain.contains(absent), "{absent} in {plain}");
        }

        let err = |j: &str| parse_keyframes_file(j).unwrap_err().to_string();
        let two = |a: &str, b: &str| {
            format!(r#"{{"keyframes": [{{"time": 0, "handles": [{a}]}}, {{"time": 1, "handles": [{b}]}}]}}"#)
        };
        let advanced = r#"{"vertex": 1, "kind": "advanced", "position": [0, 0]}"#;
        let cases = [
            (
                two(advanced, r#"{"vertex": 1, "kind": "bend"}"#),
                "key frame 1: handle 0 is a bend pin, but an advanced pin in key frame 0",
            ),
            (
                two(advanced, r#"{"vertex": 1, "kind": "advanced", "position": [0, 0], "scale": 0}"#),
                "key frame 1: handle 0: its scale 0",
            ),
            (two(advanced, r#"{"vertex": 1, "kind": "advanced", "position": [0, 0], "scale": -1}"#), "scale -1"),
            (
                two(advanced, r#"{"vertex": 1, "kind": "advanced", "position": [0, 0], "rotation": 1e999}"#),
                "key frames JSON line",
            ),
            (
                two(r#"{"vertex": 1, "kind": "bend", "position": [0, 0]}"#, advanced),
                "key frame 0: handle 0: a bend pin has no `position`",
            ),
            (
                two(r#"{"vertex": 1, "position": [0, 0], "rotation": 1}"#, advanced),
                "key frame 0: handle 0: `rotation` and `scale` need",
            ),
            (two(advanced, r#"{"vertex": 1, "kind": "advanced"}"#), "key frame 1: handle 0: missing field `position`"),
            (r#"{"mode": "stiff", "keyframes": []}"#.to_owned(), "unknown mode \"stiff\""),
            (
                r#"{"keyframes": [], "starch": [{"vertex": 1, "amount": 2, "extent": 1}]}"#.to_owned(),
                "starch entry 0: amount 2",
            ),
            (
                r#"{"keyframes": [], "overlap": [{"vertex": 1, "depth": 1, "extent": -1}]}"#.to_owned(),
                "overlap entry 0: extent -1",
            ),
        ];
        for (json, want) in &cases {
            let message = err(json);
            assert!(message.contains(want) && !message.contains('\n'), "{json}: {message}");
        }
        let bend = r#"{"time": 0, "handles": [{"vertex": 1, "position": [0, 0]}, {"vertex": 2, "kind": "bend"}]}"#;
        let follows = format!(r#"{{"keyframes": [{bend}], "follow": [{{"handle": 1, "leader": 0}}]}}"#);
        assert!(err(&follows).contains("follow entry 0: handle 1 is a bend pin"), "{}", err(&follows));
    }
}
