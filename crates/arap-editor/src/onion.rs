//! Onion skins: the poses of the key frames before and after the time
//! cursor, drawn faintly behind the shown pose while the user scrubs,
//! pauses on the timeline or records. No egui here (`app/paint.rs` draws
//! them).
//!
//! A key's pose is the mesh solved for that key's targets. The poses are
//! cached by what they are solved from (the pins, the key's targets, the
//! mode and the starch field), so that scrubbing between the same keys, a
//! take adding keys after them, or a repaint solves nothing again; a key
//! whose new pins are still being placed is solved from its reference (the
//! pins it had: the same pose, see [`crate::timeline::pending`]).

use std::sync::Arc;

use arap::{DeformMode, PinTarget};
use glam::DVec2;

use crate::document::Document;
use crate::timeline::{Timeline, target_in};

/// The most poses kept (scrubbing back and forth over a few keys solves
/// each once).
const CACHED_POSES: usize = 16;

/// Which side of the cursor a key is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Side {
    Before,
    After,
}

/// One onion skin: a key's solved pose (one position per vertex).
#[derive(Clone, Debug)]
pub(crate) struct OnionPose {
    pub side: Side,
    /// The key's index in the timeline.
    pub key: usize,
    pub positions: Arc<[DVec2]>,
}

/// What a pose is solved from.
#[derive(Clone, Debug, PartialEq)]
struct Source {
    pins: Vec<arap::Pin>,
    targets: Vec<PinTarget>,
    mode: DeformMode,
    /// The starch field's address (the document shares a field until it is painted).
    stiffness: usize,
}

/// The onion skins to draw and the poses solved for them.
#[derive(Debug, Default)]
pub(crate) struct OnionSkins {
    shown: Vec<OnionPose>,
    /// Most recently used last.
    cache: Vec<(Source, Arc<[DVec2]>)>,
    /// How many poses were solved (a test checks that a repaint solves none).
    pub solves: usize,
}

impl OnionSkins {
    /// The poses to draw, behind the shown one.
    pub fn poses(&self) -> &[OnionPose] {
        &self.shown
    }

    /// Drops every cached pose (a new mesh is open).
    pub fn clear(&mut self) {
        self.shown.clear();
        self.cache.clear();
    }

    /// Brings the skins up to date for the cursor: with `on`, the keys just
    /// before and just after it (a key under the cursor is the shown pose,
    /// not a skin); none when off or without keys.
    ///
    /// # Errors
    /// The solver's error for a key's pose (that skin is left out).
    pub fn update(&mut self, on: bool, doc: &mut Document, timeline: &Timeline) -> Result<(), arap::Error> {
        self.shown.clear();
        if !on || timeline.is_empty() {
            return Ok(());
        }
        let (keys, time) = (timeline.keys(), timeline.time());
        // Half a frame, as the timeline tells keys apart.
        let tolerance = 0.5 / timeline.fps();
        let before = keys.iter().rposition(|k| k.time < time - tolerance);
        let after = keys.iter().position(|k| k.time > time + tolerance);
        let mut result = Ok(());
        for (side, key) in [(Side::Before, before), (Side::After, after)] {
            let Some(key) = key else { continue };
            match self.pose(doc, timeline, key) {
                Ok(positions) => self.shown.push(OnionPose { side, key, positions }),
                Err(e) => result = Err(e),
            }
        }
        result
    }

    /// Key `k`'s pose, from the cache or solved.
    fn pose(&mut self, doc: &mut Document, timeline: &Timeline, k: usize) -> Result<Arc<[DVec2]>, arap::Error> {
        let (pins, targets) = match timeline.pending_reference(k) {
            Some((pins, targets)) => (pins.to_vec(), targets.to_vec()),
            None => {
                let key = &timeline.keys()[k];
                (timeline.pins().to_vec(), (0..timeline.pins().len()).map(|j| target_in(key, j)).collect())
            }
        };
        let source = Source { pins, targets, mode: doc.mode(), stiffness: doc.stiffness().as_ptr() as usize };
        if let Some(i) = self.cache.iter().position(|(s, _)| *s == source) {
            let entry = self.cache.remove(i);
            let positions = entry.1.clone();
            self.cache.push(entry);
            return Ok(positions);
        }
        let mut pose = Vec::new();
        doc.solve_pose(&source.pins, &source.targets, &mut pose)?;
        self.solves += 1;
        let positions: Arc<[DVec2]> = pose.into();
        if self.cache.len() >= CACHED_POSES {
            self.cache.remove(0);
        }
        self.cache.push((source, positions.clone()));
        Ok(positions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::default_model;
    use crate::pin::Pin;
    use arap::Handle;

    /// A document with two pins and keys at 0, 1 and 2 s, the second pin
    /// further right in each.
    fn keyed() -> (Document, Timeline) {
        let mut doc = Document::new(default_model().unwrap());
        let (a, b) = (doc.rest()[0], doc.rest()[50]);
        doc.add_pin(Handle::Vertex(0), a);
        doc.add_pin(Handle::Vertex(50), b);
        let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
        let mut timeline = Timeline::default();
        for k in 0..3 {
            let shift = DVec2::new(0.4 * f64::from(k), 0.0);
            timeline.add_key(f64::from(k), &pins, &[PinTarget::at(a), PinTarget::at(b + shift)]).unwrap();
        }
        doc.update().unwrap();
        (doc, timeline)
    }

    fn solved(doc: &mut Document, timeline: &Timeline, k: usize) -> Vec<DVec2> {
        let key = &timeline.keys()[k];
        let targets: Vec<PinTarget> = (0..2).map(|j| target_in(key, j)).collect();
        let mut pose = Vec::new();
        doc.solve_pose(timeline.pins(), &targets, &mut pose).unwrap();
        pose
    }

    fn sides(skins: &OnionSkins) -> Vec<(Side, usize)> {
        skins.poses().iter().map(|p| (p.side, p.key)).collect()
    }

    #[test]
    fn the_keys_around_the_cursor_are_drawn_with_their_solved_poses() {
        let (mut doc, mut timeline) = keyed();
        let mut skins = OnionSkins::default();
        timeline.set_time(0.5);
        skins.update(true, &mut doc, &timeline).unwrap();
        assert_eq!(sides(&skins), [(Side::Before, 0), (Side::After, 1)]);
        for (pose, k) in skins.poses().iter().zip([0, 1]) {
            let expected = solved(&mut doc, &timeline, k);
            assert!(pose.positions.iter().zip(&expected).all(|(p, q)| p.distance(*q) < 1e-12));
        }
        // The two poses differ where the keys do (the second pin moved 0.4).
        let (p0, p1) = (&skins.poses()[0].positions, &skins.poses()[1].positions);
        assert!((p1[50] - p0[50]).x > 0.3, "{} {}", p0[50], p1[50]);
        // On a key: the keys either side of it.
        timeline.set_time(1.0);
        skins.update(true, &mut doc, &timeline).unwrap();
        assert_eq!(sides(&skins), [(Side::Before, 0), (Side::After, 2)]);
        // Past the last key: only the one before.
        timeline.set_time(3.0);
        skins.update(true, &mut doc, &timeline).unwrap();
        assert_eq!(sides(&skins), [(Side::Before, 2)]);
    }

    #[test]
    fn nothing_when_off_or_without_keys_and_no_solve_on_a_repaint() {
        let (mut doc, mut timeline) = keyed();
        let mut skins = OnionSkins::default();
        timeline.set_time(0.5);
        skins.update(false, &mut doc, &timeline).unwrap();
        assert!(skins.poses().is_empty());
        skins.update(true, &mut doc, &Timeline::default()).unwrap();
        assert!(skins.poses().is_empty());
        skins.update(true, &mut doc, &timeline).unwrap();
        assert_eq!(skins.solves, 2);
        // Repaints and scrubbing between the same keys solve nothing.
        for t in [0.5, 0.6, 0.9, 0.2] {
            timeline.set_time(t);
            skins.update(true, &mut doc, &timeline).unwrap();
        }
        assert_eq!(skins.solves, 2);
        // Keys added after them (a take) leave them cached; a moved key's
        // targets or the mode are new sources.
        let pins = timeline.pins().to_vec();
        timeline.add_key(5.0, &pins, &[PinTarget::at(DVec2::ZERO), PinTarget::at(DVec2::ONE)]).unwrap();
        skins.update(true, &mut doc, &timeline).unwrap();
        assert_eq!(skins.solves, 2);
        doc.set_mode(DeformMode::Rigid);
        skins.update(true, &mut doc, &timeline).unwrap();
        assert_eq!(skins.solves, 4);
    }
}
