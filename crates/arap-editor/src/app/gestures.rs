//! Pointer and touch input on the canvas: a press starts a [`Gesture`]
//! (add, drag or turn pins, pan, box selection, two-finger pan and zoom)
//! that the moves update and the release ends (with one undo step for a
//! drag or a turn). What is under the pointer is decided by `pick.rs`.
//!
//! A bend pin has no position to drag (After Effects moves it only by the
//! solve, and turns it from its rotation handle): dragging its dot turns it
//! like a dial, [`SLIDE_RADIANS_PER_POINT`] per point to the left
//! (counter-clockwise) or right, and with Shift scales it up or down, so a
//! bend pin can be turned with one finger on a phone, ring or not.

use std::collections::BTreeSet;

use arap::{Handle, PinKind};
use eframe::egui::{self, CursorIcon, Event, Modifiers, PointerButton, Pos2, Rect};
use glam::DVec2;

use super::App;
use crate::pick::{self, Hover};
use crate::pin::{Pin, SCALE_RANGE, screen_stretch, screen_turn};

/// How fast dragging a bend pin's dot sideways turns it.
const SLIDE_RADIANS_PER_POINT: f64 = 0.01;
/// How fast dragging a bend pin's dot up (with Shift) scales it: `e` per this many points.
const SLIDE_POINTS_PER_E: f64 = 200.0;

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
    /// Turning (or, with Shift, scaling) a pin about its point, by its
    /// ring or, for a bend pin, its dot.
    TurnPin {
        index: usize,
        /// The pin's screen point at the press.
        centre: Pos2,
        /// The pointer at the previous move (the angle is accumulated move
        /// by move, so that several full turns add up).
        last: Pos2,
        before: Vec<Pin>,
        changed: bool,
        /// Turning by the dot of a bend pin (sideways moves), not the ring.
        slide: bool,
    },
    /// A stroke of the starch brush: the field as painted so far (put in
    /// force, one undo step, at the release).
    PaintStarch {
        field: Vec<f64>,
        last: Pos2,
        erase: bool,
        changed: bool,
    },
    /// A stroke of the mask tool, in picture coordinates (one correction
    /// at the release).
    MaskStroke {
        stroke: StrokeKind,
        points: Vec<DVec2>,
    },
    /// Two or more fingers: pan and zoom until they all lift.
    Touch,
}

/// What a stroke of the mask tool does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) enum StrokeKind {
    /// Paint the silhouette in.
    #[default]
    Add,
    /// Paint it out.
    Remove,
    /// Draw a line that separates touching parts.
    Cut,
}

/// Which tool the primary button uses on the canvas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Tool {
    /// Add, drag and turn pins.
    Pins,
    /// Paint starch (Alt: erase).
    Starch,
    /// Correct a picture's silhouette (brush, cut), shown at rest.
    Mask,
}

impl App {
    /// The pin under the screen point `pos`, if any (the nearest).
    pub(super) fn pin_at(&self, pos: Pos2) -> Option<usize> {
        pick::pin_at(self.doc.as_ref()?, self.view, self.canvas, pos)
    }

    /// The handle for a new pin at the screen point `pos` (see [`pick::new_pin_at`]).
    fn handle_at(&self, pos: Pos2) -> Option<(Handle, DVec2)> {
        pick::new_pin_at(self.doc.as_ref()?, self.view, self.canvas, pos)
    }

    /// What the pointer is over, for the hover highlight and the cursor.
    fn hover_at(&self, pos: Pos2) -> Hover {
        self.doc.as_ref().map_or(Hover::Nothing, |doc| pick::hover_at(doc, self.view, self.canvas, pos))
    }

    fn press(&mut self, pos: Pos2, button: PointerButton, modifiers: Modifiers) {
        self.welcome = false;
        let ring = self.doc.as_ref().and_then(|doc| pick::ring_at(doc, self.view, self.canvas, pos));
        let hit = self.pin_at(pos);
        match button {
            PointerButton::Secondary => {
                // The context menu (kind, remove) acts on this pin.
                self.context_pin = hit;
                if let (Some(i), Some(doc)) = (hit, self.doc.as_mut())
                    && !doc.selected.contains(&i)
                {
                    doc.selected = BTreeSet::from([i]);
                }
            }
            PointerButton::Middle => {
                self.gesture = Gesture::Pan { last: pos, origin: pos, clears_selection: false };
            }
            PointerButton::Primary if self.tool == Tool::Mask => self.start_mask_stroke(pos, modifiers.alt),
            PointerButton::Primary if self.tool == Tool::Starch => {
                let Some(doc) = &self.doc else { return };
                let erase = self.brush.erase != modifiers.alt;
                self.gesture =
                    Gesture::PaintStarch { field: doc.stiffness().to_vec(), last: pos, erase, changed: false };
                self.dab(pos, pos);
            }
            PointerButton::Primary => {
                if let Some(i) = ring.filter(|_| !modifiers.alt) {
                    self.start_turn(i, pos, false);
                } else if modifiers.alt {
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
                    let bend = doc.pins[i].kind == PinKind::Bend;
                    if bend && !modifiers.shift {
                        doc.selected = BTreeSet::from([i]);
                        self.start_turn(i, pos, true);
                    } else if doc.selected.contains(&i) {
                        self.start_drag(pos, None);
                    }
                } else if modifiers.shift {
                    self.gesture = Gesture::BoxSelect { origin: pos, current: pos };
                } else if let Some((handle, target)) = self.handle_at(pos) {
                    let Some(doc) = self.doc.as_mut() else { return };
                    let before = doc.pins.clone();
                    let i = doc.add_pin(handle, target);
                    let kind = self.new_pin_kind;
                    doc.set_kind(&BTreeSet::from([i]), kind);
                    doc.selected = BTreeSet::from([i]);
                    if kind == PinKind::Bend {
                        doc.push_undo(before);
                    } else {
                        self.start_drag(pos, Some(before));
                    }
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

    /// Starts turning pin `index` from the pointer at `pos`.
    fn start_turn(&mut self, index: usize, pos: Pos2, slide: bool) {
        let Some(doc) = &self.doc else { return };
        let Some(point) = doc.pin_point(index) else { return };
        let centre = self.view.to_screen(self.canvas, point);
        let before = doc.pins.clone();
        self.gesture = Gesture::TurnPin { index, centre, last: pos, before, changed: false, slide };
    }

    /// Paints the stroke from `from` to `to` (screen points) into the
    /// brush gesture's field, a dab every third of the radius.
    fn dab(&mut self, from: Pos2, to: Pos2) {
        let (Some(doc), Gesture::PaintStarch { field, erase, changed, .. }) = (&self.doc, &mut self.gesture) else {
            return;
        };
        let brush = crate::starch::Brush { erase: *erase, ..self.brush };
        let radius = f64::from(brush.radius) / self.view.scale;
        let steps = ((to - from).length() / (brush.radius / 3.0).max(1.0)).ceil().max(1.0) as usize;
        for k in 1..=steps {
            let at = from + (to - from) * (k as f32 / steps as f32);
            let centre = self.view.to_mesh(self.canvas, at);
            *changed |= crate::starch::dab(field, &doc.positions, centre, radius, &brush);
        }
    }

    fn pointer_moved(&mut self, pos: Pos2) {
        let shift = self.modifiers.shift;
        if let Gesture::PaintStarch { last, .. } = &mut self.gesture {
            let from = std::mem::replace(last, pos);
            if from != pos {
                self.dab(from, pos);
            }
            return;
        }
        if matches!(self.gesture, Gesture::MaskStroke { .. }) {
            self.extend_mask_stroke(pos);
            return;
        }
        match &mut self.gesture {
            Gesture::TurnPin { index, centre, last, changed, slide, .. } => {
                let Some(doc) = self.doc.as_mut() else { return };
                let Some(pin) = doc.pins.get_mut(*index) else { return };
                let (c, from, to) = ([centre.x, centre.y], [last.x, last.y], [pos.x, pos.y]);
                let d = pos - *last;
                if *slide && shift {
                    let factor = (-f64::from(d.y) / SLIDE_POINTS_PER_E).exp();
                    pin.scale = (pin.scale * factor).clamp(SCALE_RANGE.0, SCALE_RANGE.1);
                } else if *slide {
                    pin.rotation -= f64::from(d.x) * SLIDE_RADIANS_PER_POINT;
                } else if shift {
                    pin.scale = (pin.scale * screen_stretch(c, from, to)).clamp(SCALE_RANGE.0, SCALE_RANGE.1);
                } else {
                    pin.rotation += screen_turn(c, from, to);
                }
                if pos != *last {
                    *changed = true;
                    *last = pos;
                    doc.targets_changed();
                }
            }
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
            Gesture::Idle | Gesture::Touch | Gesture::PaintStarch { .. } | Gesture::MaskStroke { .. } => {}
        }
    }

    fn release(&mut self) {
        match std::mem::replace(&mut self.gesture, Gesture::Idle) {
            Gesture::DragPins { before, changed: true, .. } | Gesture::TurnPin { before, changed: true, .. } => {
                if let Some(doc) = &mut self.doc {
                    doc.push_undo(before);
                }
            }
            Gesture::PaintStarch { field, changed: true, .. } => {
                if let Some(doc) = &mut self.doc
                    && let Err(e) = doc.set_stiffness(field)
                {
                    self.error = Some(format!("starch: {e}"));
                }
            }
            Gesture::MaskStroke { stroke, points } => self.finish_mask_stroke(stroke, points),
            Gesture::Pan { clears_selection: true, .. } => {
                if let Some(doc) = &mut self.doc {
                    doc.selected.clear();
                }
            }
            Gesture::BoxSelect { origin, current } => {
                let rect = Rect::from_two_pos(origin, current);
                if let Some(doc) = &mut self.doc {
                    for i in 0..doc.pins.len() {
                        if doc.pin_point(i).is_some_and(|p| rect.contains(self.view.to_screen(self.canvas, p))) {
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
        if let Gesture::DragPins { before, .. } | Gesture::TurnPin { before, .. } =
            std::mem::replace(&mut self.gesture, Gesture::Touch)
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
        self.modifiers = ui.input(|i| i.modifiers);
        // Hover marks are for a mouse: a touch has no hover (its last
        // position would keep a mark where the finger lifted).
        if events.iter().any(|e| matches!(e, Event::Touch { .. })) {
            self.touch_input = true;
        } else if events.iter().any(|e| matches!(e, Event::PointerMoved(_))) {
            self.touch_input = false;
        }
        // A press that closes the context menu does nothing else.
        let menu_open = response.context_menu_opened();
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
                    if matches!(self.gesture, Gesture::Idle)
                        && self.canvas.contains(pos)
                        && response.hovered()
                        && !menu_open =>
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
        // Only when zooming: the fit's scale takes a pass over the mesh's
        // triangles, a third of the editor's own time in a 100k drag frame
        // in wasm when it was taken whenever the pointer is over the canvas.
        if let Some(anchor) = hover.filter(|_| response.hovered() && (scroll.y != 0.0 || zoom != 1.0)) {
            let fit = self.fit_scale();
            if scroll.y != 0.0 {
                self.view.zoom(self.canvas, anchor, (f64::from(scroll.y) * 0.0025).exp(), fit);
            }
            if zoom != 1.0 {
                self.view.zoom(self.canvas, anchor, f64::from(zoom), fit);
            }
        }
        self.hover = match hover.filter(|_| response.hovered() && !self.touch_input) {
            Some(pos) if matches!(self.gesture, Gesture::Idle) && self.tool == Tool::Pins => self.hover_at(pos),
            _ => Hover::Nothing,
        };
        let brush_tool = matches!(self.tool, Tool::Starch | Tool::Mask);
        self.brush_at = hover.filter(|_| response.hovered() && !self.touch_input && brush_tool);
        // Cursor feedback.
        if let Some(pos) = hover.filter(|_| response.hovered()) {
            let icon = match self.gesture {
                Gesture::DragPins { .. } => CursorIcon::Grabbing,
                Gesture::TurnPin { .. } => CursorIcon::Alias,
                Gesture::PaintStarch { .. } | Gesture::MaskStroke { .. } => CursorIcon::Crosshair,
                Gesture::Idle if matches!(self.tool, Tool::Starch | Tool::Mask) => CursorIcon::Crosshair,
                Gesture::Pan { .. } | Gesture::Touch => CursorIcon::Move,
                Gesture::BoxSelect { .. } => CursorIcon::Crosshair,
                Gesture::Idle => match self.hover_at(pos) {
                    Hover::Ring(_) => CursorIcon::Alias,
                    Hover::Pin(_) => CursorIcon::Grab,
                    Hover::NewPin(..) => CursorIcon::Crosshair,
                    Hover::Nothing => CursorIcon::Default,
                },
            };
            ui.ctx().set_cursor_icon(icon);
        }
    }
}
