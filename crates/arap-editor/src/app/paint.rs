//! Drawing the canvas, one egui mesh for the fill and one for the
//! wireframe, with the pins and the notes over them.

use eframe::egui::{self, Align2, Color32, FontId, Pos2, Rect, Shape, Stroke, vec2};

use super::gestures::Gesture;
use super::{App, CANVAS_COLOUR};

/// The colour of meshes without a texture (the animation export draws them
/// in it too).
pub(super) const FLAT_COLOUR: [u8; 4] = [214, 178, 132, 255];

impl App {
    /// Draws the canvas: the mesh (textured or flat), its wireframe, the
    /// pins, the box selection and the hints and busy notes over it.
    pub(super) fn paint(&self, ui: &egui::Ui) {
        let painter = ui.painter_at(self.canvas);
        painter.rect_filled(self.canvas, 0.0, CANVAS_COLOUR);
        let Some(doc) = &self.doc else { return };
        let screen: Vec<Pos2> = doc.positions.iter().map(|&p| self.view.to_screen(self.canvas, p)).collect();

        // Fill.
        let textured = self.show_texture && doc.corner_uvs.is_some();
        let mut fill = match (&self.texture, textured) {
            (Some(tex), true) => egui::Mesh::with_texture(tex.id()),
            _ => egui::Mesh::default(),
        };
        match (&doc.corner_uvs, textured && self.texture.is_some()) {
            (Some(uvs), true) => {
                fill.reserve_vertices(3 * doc.triangles().len());
                fill.reserve_triangles(doc.triangles().len());
                for (tri, uv) in doc.triangles().iter().zip(uvs) {
                    let base = fill.vertices.len() as u32;
                    for k in 0..3 {
                        fill.vertices.push(egui::epaint::Vertex {
                            pos: screen[tri[k] as usize],
                            uv: uv[k],
                            color: Color32::WHITE,
                        });
                    }
                    fill.add_triangle(base, base + 1, base + 2);
                }
            }
            _ => {
                let [r, g, b, _] = FLAT_COLOUR;
                let color = Color32::from_rgb(r, g, b);
                fill.vertices.extend(screen.iter().map(|&pos| egui::epaint::Vertex {
                    pos,
                    uv: egui::epaint::WHITE_UV,
                    color,
                }));
                fill.indices.extend(doc.triangles().iter().flatten());
            }
        }
        painter.add(Shape::mesh(fill));

        // Wireframe: one thin quad per edge, in one mesh; skipped when the
        // edges are so short on screen that it would be a uniform wash.
        if self.show_wireframe && mean_edge_length(&screen, &doc.edges) >= 2.5 {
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

        // Pins.
        if self.show_pins {
            for (i, pin) in doc.pins.iter().enumerate() {
                let p = self.view.to_screen(self.canvas, pin.target);
                if doc.selected.contains(&i) {
                    painter.circle_stroke(p, 10.0, Stroke::new(2.0, Color32::WHITE));
                    painter.circle(p, 6.5, Color32::from_rgb(255, 72, 56), Stroke::new(1.5, Color32::BLACK));
                } else {
                    painter.circle(p, 6.0, Color32::from_rgb(255, 214, 10), Stroke::new(1.5, Color32::BLACK));
                }
                painter.circle_filled(p, 1.5, Color32::BLACK);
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
            let hint = "Click the figure to add pins, drag a pin to deform. Right-click or Alt-click removes a pin.";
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

/// The mean screen length of (a sample of) `edges`.
fn mean_edge_length(screen: &[Pos2], edges: &[[u32; 2]]) -> f32 {
    let step = (edges.len() / 256).max(1);
    let (sum, n) = edges
        .iter()
        .step_by(step)
        .filter_map(|&[i, j]| Some(screen.get(i as usize)?.distance(*screen.get(j as usize)?)))
        .fold((0.0, 0_u32), |(s, n), d| (s + d, n + 1));
    if n == 0 { 0.0 } else { sum / n as f32 }
}
