//! What is under the pointer on the canvas: a pin, the rotation ring of a
//! selected turning pin, or the point a click would pin. Pure functions of
//! the document and the view, so that the gestures, the hover highlight and
//! the tests agree.

use arap::Handle;
use eframe::egui::{Pos2, Rect};
use glam::DVec2;

use crate::document::Document;
use crate::geometry;
use crate::view::View;

/// Screen radius (points) within which a press grabs a pin.
pub(crate) const PIN_GRAB_RADIUS: f32 = 10.0;
/// Screen radius (points) within which a new pin snaps to a vertex.
pub(crate) const VERTEX_SNAP_RADIUS: f64 = 6.0;
/// Screen radius (points) of the rotation ring of a selected advanced or
/// bend pin.
pub(crate) const RING_RADIUS: f32 = 34.0;
/// How far (points) from the ring a press still grabs it.
pub(crate) const RING_GRAB: f32 = 6.0;

/// What is under the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Hover {
    /// Nothing to grab or pin (off the mesh).
    Nothing,
    /// A pin (the index).
    Pin(usize),
    /// The rotation ring of the selected pin (the index).
    Ring(usize),
    /// Empty mesh: a click adds a pin with this handle at this mesh point.
    NewPin(Handle, DVec2),
}

/// The pin under the screen point `pos`, if any (the nearest).
pub(crate) fn pin_at(doc: &Document, view: View, canvas: Rect, pos: Pos2) -> Option<usize> {
    let mut best: Option<(usize, f32)> = None;
    for i in 0..doc.pins.len() {
        let Some(point) = doc.pin_point(i) else { continue };
        let d = view.to_screen(canvas, point).distance(pos);
        if d <= PIN_GRAB_RADIUS && best.is_none_or(|(_, bd)| d <= bd) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// The selected turning pin whose ring passes under `pos`, if any (a ring
/// is shown only while its pin is the only one selected).
pub(crate) fn ring_at(doc: &Document, view: View, canvas: Rect, pos: Pos2) -> Option<usize> {
    let i = ring_pin(doc)?;
    let centre = view.to_screen(canvas, doc.pin_point(i)?);
    ((centre.distance(pos) - RING_RADIUS).abs() <= RING_GRAB).then_some(i)
}

/// The pin that shows a rotation ring: the selected pin, when exactly one
/// is selected and it turns (advanced or bend).
pub(crate) fn ring_pin(doc: &Document) -> Option<usize> {
    let mut selected = doc.selected.iter();
    let (Some(&i), None) = (selected.next(), selected.next()) else { return None };
    doc.pins.get(i).filter(|p| p.kind.holds_rotation()).map(|_| i)
}

/// The handle for a new pin at the screen point `pos`: the nearest vertex
/// when it is within a few points, else the point of the mesh there, if any.
pub(crate) fn new_pin_at(doc: &Document, view: View, canvas: Rect, pos: Pos2) -> Option<(Handle, DVec2)> {
    let p = view.to_mesh(canvas, pos);
    if let Some((v, dist)) = geometry::nearest_vertex(&doc.positions, p)
        && dist * view.scale <= VERTEX_SNAP_RADIUS
    {
        return Some((Handle::Vertex(v), doc.positions[v as usize]));
    }
    let (triangle, bary) = geometry::locate(&doc.positions, doc.triangles(), p)?;
    Some((Handle::Point { triangle, bary }, p))
}

/// What a press at `pos` would act on, in the order the press tries them:
/// the ring, a pin, the mesh.
pub(crate) fn hover_at(doc: &Document, view: View, canvas: Rect, pos: Pos2) -> Hover {
    if let Some(i) = ring_at(doc, view, canvas, pos) {
        return Hover::Ring(i);
    }
    if let Some(i) = pin_at(doc, view, canvas, pos) {
        return Hover::Pin(i);
    }
    match new_pin_at(doc, view, canvas, pos) {
        Some((handle, at)) => Hover::NewPin(handle, at),
        None => Hover::Nothing,
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use arap::PinKind;
    use eframe::egui::{pos2, vec2};

    use super::*;
    use crate::model::default_model;

    fn fitted() -> (Document, View, Rect) {
        let doc = Document::new(default_model().unwrap());
        let canvas = Rect::from_min_size(pos2(0.0, 40.0), vec2(800.0, 600.0));
        let (lo, hi) = doc.mesh().bounds();
        (doc, View::fit(lo, hi, canvas), canvas)
    }

    #[test]
    fn the_pointer_finds_pins_then_vertices_then_points() {
        let (mut doc, view, canvas) = fitted();
        // Between vertices inside a triangle: a point of it (or its corner,
        // when the triangle is only a few points wide).
        let t = doc.triangles()[5].map(|k| doc.rest()[k as usize]);
        let centroid = (t[0] + t[1] + t[2]) / 3.0;
        match hover_at(&doc, view, canvas, view.to_screen(canvas, centroid)) {
            Hover::NewPin(Handle::Point { triangle, .. }, p) => {
                assert_eq!(triangle, 5);
                assert!(p.distance(centroid) * view.scale < 0.01);
            }
            Hover::NewPin(Handle::Vertex(v), _) => assert!(doc.triangles()[5].contains(&v)),
            other => panic!("inside a triangle: {other:?}"),
        }
        let v = 10;
        let at = view.to_screen(canvas, doc.rest()[v]);
        // Over a vertex: a click would pin that vertex.
        assert_eq!(hover_at(&doc, view, canvas, at), Hover::NewPin(Handle::Vertex(v as u32), doc.rest()[v]));
        doc.add_pin(Handle::Vertex(v as u32), doc.rest()[v]);
        doc.update().unwrap();
        // The pin now, also a few points away, and not far away.
        assert_eq!(hover_at(&doc, view, canvas, at + vec2(4.0, -3.0)), Hover::Pin(0));
        assert_ne!(hover_at(&doc, view, canvas, at + vec2(PIN_GRAB_RADIUS + 2.0, 0.0)), Hover::Pin(0));
        // Off the mesh: nothing.
        assert_eq!(hover_at(&doc, view, canvas, canvas.left_top() + vec2(1.0, 1.0)), Hover::Nothing);
    }

    #[test]
    fn a_ring_belongs_to_the_one_selected_turning_pin() {
        let (mut doc, view, canvas) = fitted();
        doc.add_pin(Handle::Vertex(10), doc.rest()[10]);
        doc.add_pin(Handle::Vertex(60), doc.rest()[60]);
        let on_ring = view.to_screen(canvas, doc.rest()[10]) + vec2(0.0, -RING_RADIUS);
        doc.selected = BTreeSet::from([0]);
        assert_eq!(ring_pin(&doc), None, "a position pin has no ring");
        doc.set_kind(&BTreeSet::from([0]), PinKind::Advanced);
        assert_eq!(ring_pin(&doc), Some(0));
        assert_eq!(hover_at(&doc, view, canvas, on_ring), Hover::Ring(0));
        assert_eq!(ring_at(&doc, view, canvas, on_ring + vec2(0.0, -2.0 * RING_GRAB)), None);
        doc.selected = BTreeSet::from([0, 1]);
        assert_eq!(ring_pin(&doc), None, "two selected: no ring");
    }
}
