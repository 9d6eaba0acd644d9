//! Pins carried over a restart of the editor (the web page restarts it after
//! a panic, re-opening the last files): they are put back on the first mesh
//! opened afterwards, if they fit it.

use arap::Handle;
use glam::DVec2;

use crate::document::Document;

/// Pins to put back, and the density to mesh a re-opened picture at (so that
/// the pins' triangle and vertex numbers mean the same again).
#[derive(Clone, Debug, Default)]
pub struct Restore {
    /// Each pin's handle and target.
    pub pins: Vec<(Handle, DVec2)>,
    /// The density the picture was meshed at, for a picture.
    pub density: Option<u32>,
}

/// Adds the pins to `doc` (one undo step) when every one is a valid point of
/// its mesh; returns whether it did. Pins for another mesh are dropped.
pub(crate) fn apply(doc: &mut Document, restore: &Restore) -> bool {
    if restore.pins.is_empty()
        || !restore.pins.iter().all(|(h, t)| t.is_finite() && h.position(doc.mesh(), doc.rest()).is_ok())
    {
        return false;
    }
    doc.checkpoint();
    for &(handle, target) in &restore.pins {
        doc.add_pin(handle, target);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::default_model;

    #[test]
    fn pins_that_fit_come_back_and_others_are_dropped() {
        let mut doc = Document::new(default_model().unwrap());
        let n = doc.rest().len() as u32;
        let far = (doc.triangles().len() / 2) as u32;
        let (p0, p1) = (
            doc.rest()[0],
            Handle::Point { triangle: far, bary: [0.2, 0.3, 0.5] }.position(doc.mesh(), doc.rest()).unwrap(),
        );
        let good = Restore {
            pins: vec![
                (Handle::Vertex(0), p0 + DVec2::new(0.3, 0.2)),
                (Handle::Point { triangle: far, bary: [0.2, 0.3, 0.5] }, p1),
            ],
            density: None,
        };
        let bad =
            Restore { pins: vec![(Handle::Vertex(0), DVec2::ZERO), (Handle::Vertex(n), DVec2::ZERO)], density: None };
        assert!(!apply(&mut doc, &bad));
        assert!(doc.pins.is_empty());
        assert!(apply(&mut doc, &good));
        assert_eq!(doc.pins.len(), 2);
        assert_eq!(doc.pins[1].target, p1);
        doc.update().unwrap();
        let moved = doc.positions[0].distance(p0 + DVec2::new(0.3, 0.2));
        assert!(moved < 1e-3, "the pin is back on its target ({moved})");
        assert!(doc.undo() && doc.pins.is_empty());
    }
}
