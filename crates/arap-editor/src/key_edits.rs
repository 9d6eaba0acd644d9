//! The key frames and the document together: timeline edits as undo steps
//! of the document, and the keys following the pins, with new pins placed in
//! the keys' poses a few keys a frame. No egui here (the app calls these).
//!
//! # Architecture Invariant
//! The document's [`Document::keys`] is the timeline's [`KeyState`] as of
//! the last edit: every undo step records the keys as they were before it,
//! so that undo puts back the pins *and* the keys exactly (a removed pin's
//! keyed targets come back with it). Timeline edits go through [`edit`] (one
//! step), or [`begin`] and [`commit`] around a gesture that edits many times
//! (a marker drag), or a take ([`Document::merge_steps_since`]); edits that
//! follow from a pin edit (the keys following the pins) only mirror the
//! keys ([`sync`]): they belong to the pin edit's step.

use std::sync::Arc;

use arap::PinTarget;
use glam::DVec2;
use web_time::Instant;

use crate::document::Document;
use crate::pin::Pin;
use crate::timeline::{KeyState, Sync, Timeline};

/// The time a frame spends placing new pins in key poses (as the rigid
/// mode's refinement budget): the rest follows on the next frames.
pub(crate) const PLACEMENT_BUDGET: Budget = Budget::Millis(20.0);

/// How much work one call of [`place_pending`] may do (it always places at
/// least one key, so that every call makes progress).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Budget {
    /// Until this many milliseconds are spent.
    Millis(f64),
    /// At most this many keys.
    Keys(usize),
}

impl Budget {
    /// Whether a call that placed `placed` keys since `start` is done.
    fn spent(self, placed: usize, start: Instant) -> bool {
        match self {
            Self::Millis(ms) => start.elapsed().as_secs_f64() * 1e3 >= ms,
            Self::Keys(n) => placed >= n,
        }
    }
}

/// Runs `change` on the timeline as one undo step of `doc` (no step when
/// the keys did not change).
pub(crate) fn edit<R>(doc: &mut Document, timeline: &mut Timeline, change: impl FnOnce(&mut Timeline) -> R) -> R {
    let before = begin(timeline);
    let result = change(timeline);
    commit(doc, timeline, before);
    result
}

/// The keys before a gesture that edits them many times (see [`commit`]).
pub(crate) fn begin(timeline: &Timeline) -> Arc<KeyState> {
    timeline.key_state().clone()
}

/// Ends an edit that started with the keys `before`: one undo step if they
/// changed.
pub(crate) fn commit(doc: &mut Document, timeline: &Timeline, before: Arc<KeyState>) {
    let now = timeline.key_state();
    if *before != **now {
        doc.push_keys_step(before, now.clone());
    } else {
        doc.set_keys(now.clone());
    }
}

/// After an undo or redo: the timeline takes the keys the document restored.
pub(crate) fn restored(doc: &Document, timeline: &mut Timeline) {
    timeline.restore_keys(doc.keys().clone());
}

/// Brings the keys in line with the document's pins (see
/// [`Timeline::sync_pins`]): new pins hold, until placed, where their
/// handles are in the shown pose. Part of the pin edit's undo step.
///
/// # Errors
/// The solver's error when pending pins had to be placed first and a pose
/// failed (they keep their provisional positions then).
pub(crate) fn sync(doc: &mut Document, timeline: &mut Timeline) -> Result<(), arap::Error> {
    let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
    let mut result = Ok(());
    loop {
        let (mesh, shown) = (doc.mesh(), &doc.positions);
        let current = &doc.pins;
        let provisional = |handle: arap::Handle| {
            let fallback = current.iter().find(|p| p.handle == handle).map_or(DVec2::ZERO, |p| p.target);
            handle.position(mesh, shown).ok().filter(|p| p.is_finite()).unwrap_or(fallback)
        };
        match timeline.sync_pins(&pins, provisional) {
            Sync::PlaceFirst => {
                let placed = place_all(doc, timeline);
                result = result.and(placed);
            }
            Sync::Changed | Sync::Unchanged => break,
        }
    }
    if !Arc::ptr_eq(doc.keys(), timeline.key_state()) {
        doc.set_keys(timeline.key_state().clone());
    }
    result
}

/// Places pending pins, the keys nearest `time` first, until `budget` is
/// spent (at least one key, so that every call makes progress). Returns
/// how many keys were placed. Mirrors the keys into `doc` (the placements
/// complete the pin edit that asked for them).
///
/// # Errors
/// The first solver error (that key keeps its provisional positions).
pub(crate) fn place_pending(
    doc: &mut Document,
    timeline: &mut Timeline,
    time: f64,
    budget: Budget,
) -> Result<usize, arap::Error> {
    let start = Instant::now();
    let (mut placed, mut result) = (0, Ok(()));
    let mut pose = Vec::new();
    while let Some(k) = timeline.pending_near(time) {
        if placed > 0 && budget.spent(placed, start) {
            break;
        }
        result = result.and(place_key(doc, timeline, k, &mut pose));
        placed += 1;
    }
    if placed > 0 {
        doc.set_keys(timeline.key_state().clone());
    }
    result.map(|()| placed)
}

/// Places every pending pin (before an export or a saved scene).
///
/// # Errors
/// As [`place_pending`].
pub(crate) fn place_all(doc: &mut Document, timeline: &mut Timeline) -> Result<(), arap::Error> {
    place_pending(doc, timeline, timeline.time(), Budget::Keys(usize::MAX)).map(|_| ())
}

/// Places the pending pins of the keys that shape the pose at `time` (the
/// two keys around it and their neighbours, which Catmull-Rom reads).
///
/// # Errors
/// As [`place_pending`].
pub(crate) fn place_around(doc: &mut Document, timeline: &mut Timeline, time: f64) -> Result<(), arap::Error> {
    let next = timeline.keys().partition_point(|k| k.time <= time);
    let mut pose = Vec::new();
    let mut result = Ok(());
    for k in next.saturating_sub(2)..(next + 2).min(timeline.keys().len()) {
        if timeline.is_pending(k) {
            result = result.and(place_key(doc, timeline, k, &mut pose));
        }
    }
    doc.set_keys(timeline.key_state().clone());
    result
}

/// Solves key `k`'s reference pose and places its pending pins there.
fn place_key(doc: &mut Document, timeline: &mut Timeline, k: usize, pose: &mut Vec<DVec2>) -> Result<(), arap::Error> {
    let Some((pins, targets)) = timeline.pending_reference(k) else { return Ok(()) };
    let (pins, targets): (Vec<arap::Pin>, Vec<PinTarget>) = (pins.to_vec(), targets.to_vec());
    let solved = doc.solve_pose(&pins, &targets, pose);
    let mesh = doc.mesh();
    let pose = &*pose;
    timeline.place_pending(k, |handle| solved.is_ok().then(|| handle.position(mesh, pose).ok()).flatten());
    solved
}

#[cfg(test)]
mod tests;
