//! The JSON key frames file:
//!
//! ```json
//! { "keyframes": [
//!     { "time": 0.0, "handles": [ { "vertex": 12, "position": [1.5, 2.0] } ] },
//!     { "time": 1.5, "handles": [ { "vertex": 12, "position": [2.0, 2.5] } ] }
//! ] }
//! ```
//!
//! Every key frame lists the same handles (same vertex, or triangle and
//! bary, in the same order), with that key's positions; times increase.
//!
//! An optional `follow` list beside `keyframes` makes handles trail others
//! (follow-through, see [`crate::animation::follow`]):
//!
//! ```json
//! "follow": [ { "handle": 3, "leader": 0, "delay": 0.2, "damping": 0.5, "frequency": 2.0 } ]
//! ```
//!
//! `handle` and `leader` are positions in the key frames' handle list
//! (0-based); `delay` (seconds, default 0.1), `damping` (ratio, 1 =
//! critically damped, default 0.5) and `frequency` (Hz, default 2) may be
//! left out. The list is written only when it is not empty, so files without
//! follow-through read and write as before.

use serde::{Deserialize, Serialize};

use super::handles::{Entry, HandleTarget, entry_to_target, json_error, target_to_entry};
use crate::animation::{Animation, Follow, KeyFrame};
use crate::{Error, MAX_HANDLES};

const FORMAT: &str = "key frames JSON";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    keyframes: Vec<Key>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    follow: Vec<FollowEntry>,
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
    handles: Vec<Entry>,
}

/// Parses a key frames file into an [`Animation`].
///
/// # Errors
/// [`Error::Parse`] for invalid JSON, a bad handle, key frames that do not
/// list the same handles, or times that do not increase (see
/// [`Animation::new`]), and for a bad follow list (see [`Animation::with_follow`]).
pub fn parse_keyframes(json: &str) -> Result<Animation, Error> {
    let file: File = serde_json::from_str(json).map_err(|e| json_error(FORMAT, &e))?;
    let bad = |message: String| Error::Parse { format: FORMAT, line: None, message };
    let mut handles = Vec::new();
    let mut keys = Vec::with_capacity(file.keyframes.len());
    for (k, key) in file.keyframes.into_iter().enumerate() {
        if key.handles.len() > MAX_HANDLES {
            return Err(Error::TooLarge { what: "handles", count: key.handles.len(), limit: MAX_HANDLES });
        }
        let targets: Vec<HandleTarget> = key
            .handles
            .into_iter()
            .enumerate()
            .map(|(i, e)| entry_to_target(i, e))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(format!("key frame {k}: {e}")))?;
        if k == 0 {
            handles = targets.iter().map(|t| t.handle).collect();
        } else if targets.len() != handles.len() || targets.iter().zip(&handles).any(|(t, h)| t.handle != *h) {
            return Err(bad(format!("key frame {k} does not list the same handles as key frame 0")));
        }
        keys.push(KeyFrame { time: key.time, targets: targets.iter().map(|t| t.position).collect() });
    }
    let follow = file
        .follow
        .iter()
        .map(|f| {
            Follow::new(f.handle, f.leader).with_delay(f.delay).with_damping(f.damping).with_frequency(f.frequency)
        })
        .collect();
    // In a file, a bad key frame or follow entry is a parse error of that file.
    Animation::new(handles, keys).and_then(|a| a.with_follow(follow)).map_err(|e| match e {
        Error::NoKeyFrames | Error::BadKeyFrame { .. } | Error::BadFollow { .. } => bad(e.to_string()),
        other => other,
    })
}

/// Writes an animation in the file format above.
pub fn keyframes_to_json(animation: &Animation) -> String {
    let file = File {
        keyframes: animation
            .keys()
            .iter()
            .map(|key| Key {
                time: key.time,
                handles: animation
                    .handles()
                    .iter()
                    .zip(&key.targets)
                    .map(|(&handle, &position)| target_to_entry(&HandleTarget { handle, position }))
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
}
