//! Pointer and touch input on the canvas: a press starts a [`Gesture`]
//! (add or drag pins, pan, box selection, two-finger pan and zoom) that the
//! moves update and the release ends (with one undo step for a drag).

use std::collections::BTreeSet;

use arap::Handle;
use eframe::egui::{self, CursorIcon, Event, Modifiers, PointerButton, Pos2, Rect};
use glam::DVec2;

use super::App;
use crate::geometry;
use crate::pin::Pin;

/// Screen radius (points) within which a press grabs a pin.
const PIN_GRAB_RADIUS: f32 = 10.0;
/// Screen radius (points) within which a new pin snaps to a vertex.
const VERTEX_SNAP_RADIUS: f64 = 6.0;

/// What a pointer press started.
#[derive(Debug)]
pub(super) enum Gesture {
    Idle,
    /// Dragging the selected pins.
    DragPins {
        origin: Pos2,
        start: Vec<(usize, DVec2)>,
        before: Vec<Pin>,
        changed: bool,
    },
    /// Panning; a press released without moving clears the selection.
    Pan {
        last: Pos2,
        origin: Pos2,
        clears_selection: bool,
    },
    /// Rubber-band selection of pins.
    BoxSelect {
        origin: Pos2,
        current: Pos2,
    },
    /// Two or more fingers: pan and zoom until they all lift.
    Touch,
}

impl App {
    /// The pin under the screen point `pos`, if any (the nearest).
    fn pin_at(&self, pos: Pos2) -> Option<usize> {
        let doc = self.doc.as_ref()?;
        let mut best: Option<(usize, f32)> = None;
        for (i, pin) in doc.pins.iter().enumerate() {
            let d = self.view.to_screen(self.canvas, pin.target).distance(pos);
            if d <= PIN_GRAB_RADIUS && best.is_none_or(|(_, bd)| d <= bd) {
                best = Some((i, d));
            }
        }
        best.map(|(i, _)| i)
    }

    /// The handle for a new pin at the screen point `pos`: the nearest
    /// vertex when it is within a few pixels, else the point of the mesh
    /// there, if any.
    fn handle_at(&self, pos: Pos2) -> Option<(Handle, DVec2)> {
        let doc = self.doc.as_ref()?;
        let p = self.view.to_mesh(self.canvas, pos);
        if let Some((v, dist)) = geometry::nearest_vertex(&doc.positions, p)
            && dist * self.view.scale <= VERTEX_SNAP_RADIUS
        {
            return Some((Handle::Vertex(v), doc.positions[v as usize]));
        }
        let (triangle, bary) = geometry::locate(&doc.positions, doc.triangles(), p)?;
        Some((Handle::Point { triangle, bary }, p))
    }

    fn press(&mut self, pos: Pos2, button: PointerButton, modifiers: Modifiers) {
        self.welcome = false;
        let hit = self.pin_at(pos);
        match button {
            PointerButton::Secondary => {
                if let (Some(i), Some(doc)) = (hit, self.doc.as_mut()) {
                    doc.checkpoint();
                    doc.remove_pins(&BTreeSet::from([i]));
                }
            }
            PointerButton::Middle => {
                self.gesture = Gesture::Pan { last: pos, origin: pos, clears_selection: false };
            }
            PointerButton::Primary => {
                if modifiers.alt {
                    if let (Some(i), Some(doc)) = (hit, self.doc.as_mut()) {
                        doc.checkpoint();
                        doc.remove_pins(&BTreeSet::from([i]));
                    }
                } else if let Some(i) = hit {
                    let Some(doc) = self.doc.as_mut() else { return };
                    if modifiers.shift {
                        if !doc.selected.remove(&i) {
                            doc.selected.insert(i);
                        }
                    } else if !doc.selected.contains(&i) {
                        doc.selected = BTreeSet::from([i]);
                    }
                    if doc.selected.contains(&i) {
                        self.start_drag(pos, None);
                    }
                } else if modifiers.shift {
                    self.gesture = Gesture::BoxSelect { origin: pos, current: pos };
                } else if let Some((handle, target)) = self.handle_at(pos) {
                    let Some(doc) = self.doc.as_mut() else { return };
                    let before = doc.pins.clone();
                    let i = doc.add_pin(handle, target);
                    doc.selected = BTreeSet::from([i]);
                    self.start_drag(pos, Some(before));
                } else {
                    self.gesture = Gesture::Pan { last: pos, origin: pos, clears_selection: true };
                }
            }
            _ => {}
        }
    }

    fn start_drag(&mut self, origin: Pos2, before: Option<Vec<Pin>>) {
        let Some(doc) = &self.doc else { return };
        let start = doc.selected.iter().filter_map(|&i| Some((i, doc.pins.get(i)?.target))).collect();
        let changed = before.is_some();
        let before = before.unwrap_or_else(|| doc.pins.clone());
        self.gesture = Gesture::DragPins { origin, start, before, changed };
    }

    fn pointer_moved(&mut self, pos: Pos2) {
        match &mut self.gesture {
            Gesture::DragPins { origin, start, changed, .. } => {
                let Some(doc) = self.doc.as_mut() else { return };
                let delta = self.view.delta_to_mesh(pos - *origin);
                for &(i, target) in start.iter() {
                    if let Some(pin) = doc.pins.get_mut(i) {
                        pin.target = target + delta;
                    }
                }
                if pos != *origin {
                    *changed = true;
                }
                doc.targets_changed();
            }
            Gesture::Pan { last, origin, clears_selection } => {
                let d = pos - *last;
                *last = pos;
                if (pos - *origin).length() > 3.0 {
                    *clears_selection = false;
                }
                self.view.pan(d);
            }
            Gesture::BoxSelect { current, .. } => *current = pos,
            Gesture::Idle | Gesture::Touch => {}
        }
    }

    fn release(&mut self) {
        match std::mem::replace(&mut self.gesture, Gesture::Idle) {
            Gesture::DragPins { before, changed: true, .. } => {
                if let Some(doc) = &mut self.doc {
                    doc.push_undo(before);
                }
            }
            Gesture::Pan { clears_selection: true, .. } => {
                if let Some(doc) = &mut self.doc {
                    doc.selected.clear();
                }
            }
            Gesture::BoxSelect { origin, current } => {
                let rect = Rect::from_two_pos(origin, current);
                if let Some(doc) = &mut self.doc {
                    for (i, pin) in doc.pins.iter().enumerate() {
                        if rect.contains(self.view.to_screen(self.canvas, pin.target)) {
                            doc.selected.insert(i);
                        }
                    }
                }
            }
            _ => {}
        }
    }

    /// Cancels a pin drag (when a second finger lands).
    fn cancel_drag(&mut self) {
        if let Gesture::DragPins { before, .. } = std::mem::replace(&mut self.gesture, Gesture::Touch)
            && let Some(doc) = &mut self.doc
        {
            doc.pins = before;
            doc.selected.retain(|&i| i < doc.pins.len());
            doc.handles_changed();
        }
    }

    pub(super) fn canvas_input(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let (events, multi_touch, scroll, zoom, hover) = ui.input(|i| {
            (i.events.clone(), i.multi_touch(), i.smooth_scroll_delta, i.zoom_delta(), i.pointer.hover_pos())
        });
        if let Some(touch) = multi_touch.filter(|t| t.num_touches >= 2) {
            self.cancel_drag();
            self.gesture = Gesture::Touch;
            let fit = self.fit_scale();
            self.view.zoom(self.canvas, touch.center_pos, f64::from(touch.zoom_delta), fit);
            self.view.pan(touch.translation_delta);
            return;
        }
        for event in events {
            match event {
                Event::PointerButton { pos, button, pressed: true, modifiers }
                    if matches!(self.gesture, Gesture::Idle) && self.canvas.contains(pos) && response.hovered() =>
                {
                    self.press(pos, button, modifiers);
                }
                Event::PointerButton { pressed: true, .. } => {}
                Event::PointerButton { pos, pressed: false, .. } => {
                    self.pointer_moved(pos);
                    self.release();
                }
                Event::PointerMoved(pos) => self.pointer_moved(pos),
                Event::PointerGone => self.release(),
                _ => {}
            }
        }
        if let Some(anchor) = hover.filter(|_| response.hovered()) {
            let fit = self.fit_scale();
            if scroll.y != 0.0 {
                self.view.zoom(self.canvas, anchor, (f64::from(scroll.y) * 0.0025).exp(), fit);
            }
            if zoom != 1.0 {
                self.view.zoom(self.canvas, anchor, f64::from(zoom), fit);
            }
        }
        // Cursor feedback.
        if let Some(pos) = hover.filter(|_| response.hovered()) {
            let icon = match self.gesture {
                Gesture::DragPins { .. } => CursorIcon::Grabbing,
                Gesture::Pan { .. } | Gesture::Touch => CursorIcon::Move,
                Gesture::BoxSelect { .. } => CursorIcon::Crosshair,
                Gesture::Idle if self.pin_at(pos).is_some() => CursorIcon::Grab,
                Gesture::Idle if self.handle_at(pos).is_some() => CursorIcon::Crosshair,
                Gesture::Idle => CursorIcon::Default,
            };
            ui.ctx().set_cursor_icon(icon);
        }
    }
}
