//! Pins that joined key frames but are not placed yet.
//!
//! A pin added while key frames exist goes, in each key, where its handle
//! lies in that key's pose: the mesh solved with the key's targets for the
//! pins it had. That is one solve per key, too many for one frame with
//! hundreds of keys, so each key remembers what to solve (the pins and
//! targets it had, the *reference*) and which columns wait for it, and the
//! app places them a few keys a frame ([`crate::key_edits::place_pending`]).
//!
//! Pins added before the placements are done join the same reference: a pin
//! placed where its handle lies does not change the pose, so the pose of
//! the reference is the pose the eager rule would have used. A pin removed
//! before they are done changes that pose; the timeline then asks for the
//! placements first ([`super::Sync::PlaceFirst`]).

use std::sync::Arc;

use arap::{DVec2, Handle, Pin, PinTarget};

use super::{Timeline, target_in};
use arap::animation::KeyFrame;

/// The pins of one key waiting for its reference pose.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PendingKey {
    /// The pins the key had (shared between keys).
    pins: Arc<[Pin]>,
    /// The key's targets for those pins.
    targets: Vec<PinTarget>,
    /// The columns (indices of the timeline's pins) to place.
    columns: Vec<usize>,
}

/// A key's pending placements after a sync: `previous` (if any) with its
/// columns renumbered through `columns` (new pin -> old column; every old
/// pin is kept when a key is pending), plus the `fresh` columns, whose
/// reference is `old` for `pins` when nothing was pending.
pub(super) fn joined(
    previous: Option<PendingKey>,
    pins: &Arc<[Pin]>,
    old: &KeyFrame,
    columns: &[Option<usize>],
    fresh: &[usize],
) -> Option<PendingKey> {
    match previous {
        Some(mut p) => {
            let renumbered = p.columns.iter().filter_map(|&j| columns.iter().position(|c| *c == Some(j)));
            let mut all: Vec<usize> = renumbered.chain(fresh.iter().copied()).collect();
            all.sort_unstable();
            p.columns = all;
            Some(p)
        }
        None if fresh.is_empty() => None,
        None => Some(PendingKey {
            pins: pins.clone(),
            targets: (0..pins.len()).map(|j| target_in(old, j)).collect(),
            columns: fresh.to_vec(),
        }),
    }
}

impl Timeline {
    /// Whether some key holds pins not placed yet.
    pub fn has_pending(&self) -> bool {
        self.state.pending.iter().any(Option::is_some)
    }

    /// How many keys hold pins not placed yet.
    pub fn pending_count(&self) -> usize {
        self.state.pending.iter().filter(|p| p.is_some()).count()
    }

    /// The pending key nearest to `time`, if any (placed first: playback
    /// and the onion skins need the keys around the cursor).
    pub fn pending_near(&self, time: f64) -> Option<usize> {
        let keys = self.keys();
        (0..keys.len())
            .filter(|&k| self.state.pending[k].is_some())
            .min_by(|&a, &b| (keys[a].time - time).abs().total_cmp(&(keys[b].time - time).abs()))
    }

    /// Whether key `k` holds pins not placed yet.
    pub fn is_pending(&self, k: usize) -> bool {
        self.state.pending.get(k).is_some_and(Option::is_some)
    }

    /// The pose key `k`'s pending pins wait for: the pins and targets to solve.
    pub fn pending_reference(&self, k: usize) -> Option<(&[Pin], &[PinTarget])> {
        let p = self.state.pending.get(k)?.as_ref()?;
        Some((&p.pins, &p.targets))
    }

    /// Places key `k`'s pending pins at `point(handle)` (where the handle
    /// lies in the reference pose; `None` or a non-finite point keeps the
    /// provisional position).
    pub fn place_pending(&mut self, k: usize, mut point: impl FnMut(Handle) -> Option<DVec2>) {
        if !self.is_pending(k) {
            return;
        }
        let state = self.state_mut();
        let Some(pending) = state.pending[k].take() else { return };
        for &c in &pending.columns {
            if let (Some(pin), Some(target)) = (state.pins.get(c), state.keys[k].targets.get_mut(c))
                && let Some(p) = point(pin.handle).filter(|p| p.is_finite())
            {
                *target = p;
            }
        }
        self.edited();
    }
}
