//! Pins carried over a restart of the editor (the web page restarts it after
//! a panic, re-opening the last files): they are put back on the first mesh
//! opened afterwards, if they fit it.

use arap::{Pin, PinTarget};

use crate::document::Document;

/// Pins to put back, and the density and mask settings to mesh a re-opened
/// picture with (so that the pins' triangle and vertex numbers mean the same
/// again, and a corrected silhouette comes back corrected).
#[derive(Clone, Debug, Default)]
pub struct Restore {
    /// Each pin (handle and kind) and its target: position (not used for a
    /// bend pin, which may give NaN), rotation and scale.
    pub pins: Vec<(Pin, PinTarget)>,
    /// The density the picture was meshed at, for a picture.
    pub density: Option<u32>,
    /// The picture's mask settings (background, threshold, corrections).
    pub mask: Option<crate::mask::MaskSettings>,
}

/// Adds the pins to `doc` (one undo step) with their kinds, rotations and
/// scales when every one is a valid point of its mesh with valid values;
/// returns whether it did. Pins for another mesh are dropped.
pub(crate) fn apply(doc: &mut Document, restore: &Restore) -> bool {
    let fits = |(i, (pin, target)): (usize, &(Pin, PinTarget))| {
        target.validate(i, pin.kind).is_ok() && pin.handle.position(doc.mesh(), doc.rest()).is_ok()
    };
    if restore.pins.is_empty() || !restore.pins.iter().enumerate().all(fits) {
        return false;
    }
    doc.checkpoint();
    for (pin, target) in &restore.pins {
        // A bend pin stands on its rest point until the solve places it.
        let at =
            if pin.kind.holds_position() { Ok(target.position) } else { pin.handle.position(doc.mesh(), doc.rest()) };
        let i = doc.add_pin(pin.handle, at.unwrap_or(target.position));
        let added = &mut doc.pins[i];
        (added.kind, added.rotation, added.scale) = (pin.kind, target.rotation, target.scale);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::default_model;
    use arap::{DVec2, Handle, PinKind};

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
                (Pin::position(Handle::Vertex(0)), PinTarget::at(p0 + DVec2::new(0.3, 0.2))),
                (Pin::position(Handle::Point { triangle: far, bary: [0.2, 0.3, 0.5] }), PinTarget::at(p1)),
            ],
            density: None,
            mask: None,
        };
        let at_zero = |v: u32| (Pin::position(Handle::Vertex(v)), PinTarget::at(DVec2::ZERO));
        let bad = Restore { pins: vec![at_zero(0), at_zero(n)], density: None, mask: None };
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

    #[test]
    fn kinds_rotations_and_scales_come_back() {
        let mut doc = Document::new(default_model().unwrap());
        let p0 = doc.rest()[0];
        let advanced = (Pin::advanced(Handle::Vertex(0)), PinTarget::at(p0).with_rotation(0.8).with_scale(1.5));
        let bend = (Pin::bend(Handle::Vertex(30)), PinTarget::at(DVec2::NAN).with_rotation(-0.4));
        let bad_scale = (Pin::bend(Handle::Vertex(30)), PinTarget::at(DVec2::NAN).with_scale(0.0));
        assert!(!apply(&mut doc, &Restore { pins: vec![advanced, bad_scale], density: None, mask: None }));
        assert!(apply(&mut doc, &Restore { pins: vec![advanced, bend], density: None, mask: None }));
        let kinds: Vec<(PinKind, f64, f64)> = doc.pins.iter().map(|p| (p.kind, p.rotation, p.scale)).collect();
        assert_eq!(kinds, [(PinKind::Advanced, 0.8, 1.5), (PinKind::Bend, -0.4, 1.0)]);
        assert_eq!(doc.pins[1].target, doc.rest()[30], "a bend pin starts on its rest point");
        doc.update().unwrap();
        assert!(doc.positions.iter().all(|p| p.is_finite()));
        assert!(doc.positions[0].distance(p0) < 1e-3, "the advanced pin holds its point");
    }
}
