//! Drawing the canvas: the fill (on the GPU, `gl_fill.rs`, or an egui mesh)
//! and one egui mesh for the wireframe, with the pins and the notes over them.

use arap::PinKind;
use eframe::egui::{self, Align2, Color32, FontId, Pos2, Rect, Shape, Stroke, Vec2, vec2};

use super::gestures::Gesture;
use super::{App, CANVAS_COLOUR};
use crate::pick::{self, Hover, RING_RADIUS};

/// A pin's fill, and a selected pin's.
const PIN_COLOUR: Color32 = Color32::from_rgb(255, 214, 10);
const SELECTED_COLOUR: Color32 = Color32::from_rgb(255, 72, 56);

/// Onion skins: the key before the cursor in red, the one after in blue.
pub(super) const ONION_BEFORE: Color32 = Color32::from_rgb(255, 90, 70);
pub(super) const ONION_AFTER: Color32 = Color32::from_rgb(70, 170, 255);

/// The colour of meshes without a texture (the animation export draws them
/// in it too).
pub(super) const FLAT_COLOUR: [u8; 4] = [214, 178, 132, 255];

/// The mean on-screen edge length below which the wireframe is not drawn.
const WIREFRAME_MIN_EDGE_PX: f32 = 4.0;

impl App {
    /// The onion skins (see [`crate::onion`]), behind the shown pose: each
    /// key's outline, and its edges fainter when they are long enough on
    /// screen to read.
    fn paint_onion_skins(&self, painter: &egui::Painter, doc: &crate::document::Document) {
        for skin in self.anim.onion.poses() {
            if skin.positions.len() != doc.positions.len() {
                continue;
            }
            let colour = match skin.side {
                crate::onion::Side::Before => ONION_BEFORE,
                crate::onion::Side::After => ONION_AFTER,
            };
            let screen: Vec<Pos2> = skin.positions.iter().map(|&p| self.view.to_screen(self.canvas, p)).collect();
            let mut lines = egui::Mesh::default();
            if mean_edge_length(&screen, &doc.edges) >= 4.0 {
                add_lines(&mut lines, &screen, &doc.edges, 0.5, colour.gamma_multiply(0.25));
            }
            add_lines(&mut lines, &screen, doc.boundary_edges(), 1.0, colour.gamma_multiply(0.8));
            painter.add(Shape::mesh(lines));
        }
    }

    /// Draws the canvas: the mesh (textured or flat), its wireframe, the
    /// pins, the box selection and the hints and busy notes over it.
    pub(super) fn paint(&self, ui: &egui::Ui) {
        let painter = ui.painter_at(self.canvas);
        painter.rect_filled(self.canvas, 0.0, CANVAS_COLOUR);
        let Some(doc) = &self.doc else { return };
        if self.tool == super::Tool::Mask && doc.picture.is_some() {
            // `paint_mask` draws the picture at rest instead.
            return;
        }
        self.paint_onion_skins(&painter, doc);
        let screen: Vec<Pos2> = doc.positions.iter().map(|&p| self.view.to_screen(self.canvas, p)).collect();

        // Fill: on the GPU when it can (see `gl_fill.rs`), else an egui mesh.
        let textured = self.show_texture && doc.corner_uvs.is_some();
        let texture = self.texture.as_ref().filter(|_| textured).map(egui::TextureHandle::id);
        let colour = if texture.is_some() {
            Color32::WHITE
        } else {
            let [r, g, b, _] = FLAT_COLOUR;
            Color32::from_rgb(r, g, b)
        };
        // `prepare_fill_layout` leaves no layout when the GPU fill failed.
        let on_gpu = self
            .gl_fill
            .as_ref()
            .zip(self.fill_layout.as_ref())
            .and_then(|(gpu, (_, layout))| gpu.shape(self.canvas, layout, &screen, texture, colour));
        painter.add(on_gpu.unwrap_or_else(|| Shape::mesh(fill_mesh(doc, &screen, texture, colour))));

        // Wireframe: one thin quad per edge, in one mesh; skipped when the
        // edges are so short on screen that it would be a uniform wash (below
        // 4 px the lines of a 1 px wire fill a quarter of the area and more:
        // a grey blur that costs the frame 300k quads at 100k vertices).
        if self.show_wireframe && mean_edge_length(&screen, &doc.edges) >= WIREFRAME_MIN_EDGE_PX {
            let visible = self.canvas.expand(2.0);
            let color = if textured { Color32::from_white_alpha(70) } else { Color32::from_black_alpha(90) };
            let mut wire = egui::Mesh::default();
            wire.reserve_vertices(4 * doc.edges.len());
            wire.reserve_triangles(2 * doc.edges.len());
            for &[i, j] in &doc.edges {
                let (a, b) = (screen[i as usize], screen[j as usize]);
                if !visible.contains(a) && !visible.contains(b) {
                    continue;
                }
                let dir = b - a;
                let len = dir.length();
                if len.is_nan() || len <= 1e-3 {
                    continue;
                }
                let n = vec2(-dir.y, dir.x) / len * 0.5;
                let base = wire.vertices.len() as u32;
                for p in [a + n, a - n, b - n, b + n] {
                    wire.colored_vertex(p, color);
                }
                wire.add_triangle(base, base + 1, base + 2);
                wire.add_triangle(base, base + 2, base + 3);
            }
            painter.add(Shape::mesh(wire));
        }

        self.paint_overlays(&painter, doc, &screen);

        // Pins.
        if self.show_pins {
            if let Hover::NewPin(_, at) = self.hover {
                // Where a click would pin, faintly.
                let p = self.view.to_screen(self.canvas, at);
                painter.circle_stroke(p, 5.0, Stroke::new(1.5, Color32::from_white_alpha(140)));
                painter.circle_filled(p, 1.5, Color32::from_white_alpha(140));
            }
            let turning = match self.gesture {
                Gesture::TurnPin { index, .. } => Some(index),
                _ => None,
            };
            for (i, pin) in doc.pins.iter().enumerate() {
                let Some(point) = doc.pin_point(i) else { continue };
                let p = self.view.to_screen(self.canvas, point);
                let hovered = matches!(self.hover, Hover::Pin(h) if h == i);
                let selected = doc.selected.contains(&i);
                draw_pin(&painter, p, pin.kind, pin.rotation, selected, hovered || turning == Some(i));
            }
            if let Some(i) = pick::ring_pin(doc)
                && let Some(point) = doc.pin_point(i)
            {
                let hot = turning == Some(i) || matches!(self.hover, Hover::Ring(h) if h == i);
                let pin = &doc.pins[i];
                draw_ring(&painter, self.view.to_screen(self.canvas, point), pin.rotation, pin.scale, hot);
            }
        }

        if let Gesture::BoxSelect { origin, current } = self.gesture {
            let rect = Rect::from_two_pos(origin, current);
            painter.rect_filled(rect, 0.0, Color32::from_rgba_unmultiplied(90, 150, 255, 40));
            painter.rect_stroke(
                rect,
                0.0,
                Stroke::new(1.0, Color32::from_rgb(120, 170, 255)),
                egui::StrokeKind::Inside,
            );
        }

        let text = Color32::from_gray(200);
        if doc.pins.is_empty() && !self.welcome {
            let hint = "Click the figure to add pins, drag a pin to deform. Alt-click removes a pin; right-click a pin for its kind.";
            let galley = painter.layout(
                hint.to_string(),
                FontId::proportional(14.0),
                text,
                (self.canvas.width() - 24.0).max(40.0),
            );
            painter.galley(self.canvas.left_top() + vec2(12.0, 10.0), galley, text);
        }
        if ui.input(|i| !i.raw.hovered_files.is_empty()) {
            painter.rect_filled(self.canvas, 0.0, Color32::from_black_alpha(160));
            painter.text(
                self.canvas.center(),
                Align2::CENTER_CENTER,
                "Drop an .obj mesh (with its .mtl and texture) or a picture",
                FontId::proportional(22.0),
                Color32::WHITE,
            );
        }
        let busy = self.jobs.label.clone().or_else(|| self.factorise_next_frame.then(|| "Factorising...".into()));
        if let Some(label) = busy {
            let centre = self.canvas.center();
            painter.rect_filled(Rect::from_center_size(centre, vec2(260.0, 56.0)), 8.0, Color32::from_black_alpha(190));
            painter.text(centre, Align2::CENTER_CENTER, label, FontId::proportional(18.0), Color32::WHITE);
        }
    }
}

impl App {
    /// Makes the GPU fill's layout of the open mesh when it is new (a load or
    /// remesh), or drops it when there is nothing to draw it with; the same
    /// for the starch tint's (flat) layout, kept while the starch tool is on.
    pub(super) fn prepare_fill_layout(&mut self) {
        use crate::gl_fill::FillLayout;
        let usable = |gpu: &Option<crate::gl_fill::GlFill>| gpu.as_ref().is_some_and(|gpu| !gpu.failed());
        let Some(doc) = self.doc.as_ref().filter(|_| usable(&self.gl_fill)) else {
            self.fill_layout = None;
            self.tint_layout = None;
            return;
        };
        let vertices = doc.rest().len();
        if self.fill_layout.as_ref().is_none_or(|(loads, _)| *loads != self.loads) {
            let layout = match &doc.corner_uvs {
                Some(uvs) => FillLayout::textured(doc.triangles(), uvs, vertices),
                None => FillLayout::flat(doc.triangles(), vertices),
            };
            self.fill_layout = Some((self.loads, std::sync::Arc::new(layout)));
        }
        if self.tool != super::Tool::Starch || !usable(&self.gl_tint) {
            self.tint_layout = None;
        } else if self.tint_layout.as_ref().is_none_or(|(loads, _)| *loads != self.loads) {
            let layout = match &self.fill_layout {
                Some((_, fill)) if !fill.textured_layout() => fill.clone(),
                _ => std::sync::Arc::new(FillLayout::flat(doc.triangles(), vertices)),
            };
            self.tint_layout = Some((self.loads, layout));
        }
    }

    /// The distortion colours (with their legend) and the starch tint,
    /// each when switched on, and the brush outline.
    fn paint_overlays(&self, painter: &egui::Painter, doc: &crate::document::Document, screen: &[Pos2]) {
        let rest = doc.rest();
        if self.show_distortion && rest.len() == screen.len() {
            let mut mesh = egui::Mesh::default();
            mesh.reserve_vertices(3 * doc.triangles().len());
            for tri in doc.triangles() {
                let corners = |points: &[glam::DVec2]| tri.map(|v| points[v as usize]);
                let colour = distortion_colour(crate::distortion::ratio(corners(rest), corners(&doc.positions)));
                let base = mesh.vertices.len() as u32;
                for &v in tri {
                    mesh.colored_vertex(screen[v as usize], colour);
                }
                mesh.add_triangle(base, base + 1, base + 2);
            }
            painter.add(Shape::mesh(mesh));
            self.paint_legend(painter, doc.inverted);
        }
        let painting = match &self.gesture {
            Gesture::PaintStarch { field, .. } => Some(field.as_slice()),
            _ => None,
        };
        if self.tool == super::Tool::Starch {
            let field = painting.unwrap_or(doc.stiffness());
            if field.len() == screen.len() {
                // On the GPU when it can, as the fill; else an egui mesh.
                let on_gpu = self
                    .gl_tint
                    .as_ref()
                    .zip(self.tint_layout.as_ref())
                    .and_then(|(gpu, (_, layout))| gpu.tint(self.canvas, layout, screen, field, starch_colour));
                painter.add(on_gpu.unwrap_or_else(|| {
                    let mut mesh = egui::Mesh::default();
                    mesh.vertices.extend(screen.iter().zip(field).map(|(&pos, &s)| egui::epaint::Vertex {
                        pos,
                        uv: egui::epaint::WHITE_UV,
                        color: starch_colour(s),
                    }));
                    mesh.indices.extend(doc.triangles().iter().flatten());
                    Shape::mesh(mesh)
                }));
            }
            if let Some(at) = self.brush_at {
                painter.circle_stroke(at, self.brush.radius, Stroke::new(2.5, Color32::from_black_alpha(120)));
                painter.circle_stroke(at, self.brush.radius, Stroke::new(1.0, Color32::WHITE));
            }
        }
    }

    /// The distortion view's key, at the canvas's lower left.
    fn paint_legend(&self, painter: &egui::Painter, inverted: usize) {
        let size = vec2(230.0, 58.0);
        let origin = self.canvas.left_bottom() + vec2(10.0, -size.y - 10.0);
        let rect = Rect::from_min_size(origin, size);
        painter.rect_filled(rect, 6.0, Color32::from_black_alpha(170));
        let font = FontId::proportional(12.0);
        let text = Color32::from_gray(220);
        painter.text(origin + vec2(8.0, 6.0), Align2::LEFT_TOP, "Distortion (stretch ratio)", font.clone(), text);
        let bar = Rect::from_min_size(origin + vec2(8.0, 24.0), vec2(120.0, 10.0));
        let mut mesh = egui::Mesh::default();
        for k in 0..=8 {
            let t = k as f32 / 8.0;
            let x = bar.left() + t * bar.width();
            let c = distortion_colour(1.0 + 2.0 * t).to_opaque();
            mesh.colored_vertex(egui::pos2(x, bar.top()), c);
            mesh.colored_vertex(egui::pos2(x, bar.bottom()), c);
            if k > 0 {
                let b = 2 * k as u32;
                mesh.add_triangle(b - 2, b - 1, b);
                mesh.add_triangle(b - 1, b + 1, b);
            }
        }
        painter.add(Shape::mesh(mesh));
        let inv = Rect::from_min_size(bar.right_top() + vec2(18.0, 0.0), vec2(10.0, 10.0));
        painter.rect_filled(inv, 0.0, distortion_colour(crate::distortion::INVERTED).to_opaque());
        let small = FontId::proportional(11.0);
        painter.text(bar.left_bottom() + vec2(0.0, 3.0), Align2::LEFT_TOP, "1", small.clone(), text);
        painter.text(bar.center_bottom() + vec2(0.0, 3.0), Align2::CENTER_TOP, "2", small.clone(), text);
        painter.text(bar.right_bottom() + vec2(0.0, 3.0), Align2::RIGHT_TOP, "3+", small.clone(), text);
        painter.text(
            inv.right_center() + vec2(4.0, 0.0),
            Align2::LEFT_CENTER,
            format!("{inverted} flipped"),
            small,
            text,
        );
    }
}

/// The colour of a triangle of stretch ratio `ratio` (1 green, 2 yellow,
/// 3 and above red; turned over: magenta).
pub(super) fn distortion_colour(ratio: f32) -> Color32 {
    if ratio == crate::distortion::INVERTED {
        return Color32::from_rgba_unmultiplied(255, 0, 220, 210);
    }
    let t = if ratio.is_finite() { ((ratio - 1.0) / 2.0).clamp(0.0, 1.0) } else { 1.0 };
    let (r, g) = if t < 0.5 { (60.0 + 390.0 * t, 200.0) } else { (255.0, 200.0 - 300.0 * (t - 0.5)) };
    Color32::from_rgba_unmultiplied(r.min(255.0) as u8, g as u8, 60, (90.0 + 100.0 * t) as u8)
}

/// The starch tint of a vertex of stiffness `s` (transparent at 0).
fn starch_colour(s: f64) -> Color32 {
    let alpha = (170.0 * s.clamp(0.0, 1.0)) as u8;
    Color32::from_rgba_unmultiplied(70, 150, 255, alpha)
}

/// The screen direction of the mesh angle `angle` (counter-clockwise, y up).
fn direction(angle: f64) -> Vec2 {
    vec2(angle.cos() as f32, -angle.sin() as f32)
}

/// A pin as After Effects draws its kinds: a position pin is a filled dot;
/// an advanced pin a filled dot in a ring with a tick at its angle; a bend
/// pin a hollow dot with an arc about its angle. Selected pins are red with
/// a white ring; the hovered pin has a bright halo.
fn draw_pin(painter: &egui::Painter, p: Pos2, kind: PinKind, rotation: f64, selected: bool, hovered: bool) {
    let colour = if selected { SELECTED_COLOUR } else { PIN_COLOUR };
    let outline = Stroke::new(1.5, Color32::BLACK);
    if hovered {
        painter.circle_filled(p, 14.0, Color32::from_white_alpha(70));
    }
    if selected {
        painter.circle_stroke(p, 13.0, Stroke::new(2.0, Color32::WHITE));
    }
    let dir = direction(rotation);
    match kind {
        PinKind::Position => {
            painter.circle(p, 6.0, colour, outline);
            painter.circle_filled(p, 1.5, Color32::BLACK);
        }
        PinKind::Advanced => {
            painter.circle_stroke(p, 9.5, Stroke::new(3.5, Color32::BLACK));
            painter.circle_stroke(p, 9.5, Stroke::new(2.0, colour));
            painter.circle(p, 5.0, colour, outline);
            painter.line_segment([p + dir * 5.0, p + dir * 15.0], Stroke::new(3.5, Color32::BLACK));
            painter.line_segment([p + dir * 5.0, p + dir * 15.0], Stroke::new(2.0, colour));
        }
        PinKind::Bend => {
            painter.circle_stroke(p, 5.5, Stroke::new(4.5, Color32::BLACK));
            painter.circle_stroke(p, 5.5, Stroke::new(2.5, colour));
            let arc: Vec<Pos2> =
                (0..=12).map(|k| p + direction(rotation - 0.9 + 1.8 * f64::from(k) / 12.0) * 11.0).collect();
            painter.add(Shape::line(arc.clone(), Stroke::new(3.5, Color32::BLACK)));
            painter.add(Shape::line(arc, Stroke::new(2.0, colour)));
        }
    }
}

/// The rotation ring of the selected advanced or bend pin: drag it to turn
/// the pin, with Shift to scale it. Its knob sits at the pin's angle; a
/// scale other than 1 is written beside it.
fn draw_ring(painter: &egui::Painter, p: Pos2, rotation: f64, scale: f64, hot: bool) {
    let alpha = if hot { 230 } else { 150 };
    let width = if hot { 2.5 } else { 1.5 };
    painter.circle_stroke(p, RING_RADIUS, Stroke::new(width + 2.0, Color32::from_black_alpha(alpha / 2)));
    painter.circle_stroke(p, RING_RADIUS, Stroke::new(width, Color32::from_white_alpha(alpha)));
    let knob = p + direction(rotation) * RING_RADIUS;
    painter.line_segment([p, knob], Stroke::new(1.0, Color32::from_white_alpha(alpha / 2)));
    painter.circle(knob, 5.0, SELECTED_COLOUR, Stroke::new(1.5, Color32::WHITE));
    if (scale - 1.0).abs() > 1e-3 {
        let at = p + direction(rotation) * (RING_RADIUS + 16.0);
        painter.text(at, Align2::CENTER_CENTER, format!("x{scale:.2}"), FontId::proportional(12.0), Color32::WHITE);
    }
}

/// The mean screen length of (a sample of) `edges`.
/// The fill as an egui mesh: one vertex per mesh vertex in `colour`, or
/// with `texture` one per triangle corner (corners of one vertex may have
/// different texture points).
fn fill_mesh(
    doc: &crate::document::Document,
    screen: &[Pos2],
    texture: Option<egui::TextureId>,
    colour: Color32,
) -> egui::Mesh {
    match (texture, &doc.corner_uvs) {
        (Some(texture), Some(uvs)) => {
            let mut fill = egui::Mesh::with_texture(texture);
            fill.reserve_vertices(3 * doc.triangles().len());
            fill.reserve_triangles(doc.triangles().len());
            for (tri, uv) in doc.triangles().iter().zip(uvs) {
                let base = fill.vertices.len() as u32;
                for k in 0..3 {
                    fill.vertices.push(egui::epaint::Vertex { pos: screen[tri[k] as usize], uv: uv[k], color: colour });
                }
                fill.add_triangle(base, base + 1, base + 2);
            }
            fill
        }
        _ => {
            let mut fill = egui::Mesh::default();
            fill.vertices.extend(screen.iter().map(|&pos| egui::epaint::Vertex {
                pos,
                uv: egui::epaint::WHITE_UV,
                color: colour,
            }));
            fill.indices.extend(doc.triangles().iter().flatten());
            fill
        }
    }
}

fn mean_edge_length(screen: &[Pos2], edges: &[[u32; 2]]) -> f32 {
    let step = (edges.len() / 256).max(1);
    let (sum, n) = edges
        .iter()
        .step_by(step)
        .filter_map(|&[i, j]| Some(screen.get(i as usize)?.distance(*screen.get(j as usize)?)))
        .fold((0.0, 0_u32), |(s, n), d| (s + d, n + 1));
    if n == 0 { 0.0 } else { sum / n as f32 }
}

/// Adds the `edges` between `screen` points to `mesh` as quads of
/// half-width `half_width` in `colour`.
fn add_lines(mesh: &mut egui::Mesh, screen: &[Pos2], edges: &[[u32; 2]], half_width: f32, colour: Color32) {
    for &[i, j] in edges {
        let (Some(&a), Some(&b)) = (screen.get(i as usize), screen.get(j as usize)) else { continue };
        let dir = b - a;
        let len = dir.length();
        if len.is_nan() || len <= 1e-3 {
            continue;
        }
        let n = vec2(-dir.y, dir.x) / len * half_width;
        let base = mesh.vertices.len() as u32;
        for p in [a + n, a - n, b - n, b + n] {
            mesh.colored_vertex(p, colour);
        }
        mesh.add_triangle(base, base + 1, base + 2);
        mesh.add_triangle(base, base + 2, base + 3);
    }
}
