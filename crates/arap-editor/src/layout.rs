//! Where the editor's panels are on screen, and whether the window is small
//! enough (a phone) for the compact layout.
//!
//! The app records each panel's rectangle every frame; the web host serves the
//! record as `globalThis.arapLayout()` and the desktop app writes it to the
//! file named by `ARAP_LAYOUT_REPORT`, so that tests can check that nothing
//! overlaps, nothing is cut off and the canvas keeps most of the window.

use std::fmt::Write as _;

use eframe::egui::{self, Rect, Vec2, vec2};

/// Below this width or height (points) the editor uses its compact layout:
/// fewer, larger controls and the timeline folded away.
const COMPACT_WIDTH: f32 = 700.0;
/// See [`COMPACT_WIDTH`]; a phone held sideways is wide but short.
const COMPACT_HEIGHT: f32 = 500.0;

/// The height (points) of the controls in the compact layout: a fingertip
/// (Apple and Google both ask for about 44 / 48 px touch targets).
const TOUCH_SIZE: f32 = 40.0;

/// Makes the controls of `ui` large enough for a fingertip.
pub(crate) fn touch_style(ui: &mut egui::Ui) {
    let spacing = &mut ui.style_mut().spacing;
    spacing.interact_size.y = TOUCH_SIZE;
    spacing.button_padding = vec2(8.0, 10.0);
    spacing.item_spacing.x = 4.0;
    spacing.icon_width = 20.0;
}

/// Whether a window of `size` points gets the compact layout.
pub(crate) fn is_compact(size: Vec2) -> bool {
    size.x < COMPACT_WIDTH || size.y < COMPACT_HEIGHT
}

/// The rectangles of one frame, in egui points from the window's top-left.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layout {
    /// The whole window (or, on the web, the canvas element).
    pub window: Option<Rect>,
    /// Whether the compact (phone) layout is in use.
    pub compact: bool,
    /// The docked panels, which must not overlap one another:
    /// `"toolbar"`, `"timeline"` (when open), `"status"` and `"canvas"`.
    pub panels: Vec<(&'static str, Rect)>,
    /// Floating cards over the canvas (`"welcome"`, `"help"`), which must stay
    /// inside the window.
    pub overlays: Vec<(&'static str, Rect)>,
    /// The screen bounds of the shown mesh, if any (cards must not cover it).
    pub mesh: Option<Rect>,
    /// How the mesh's fill is drawn, as `arapStats()` says it (`"gpu"`,
    /// `"egui"` or `"egui: <why>"`), so that the desktop app's report says it too.
    pub fill: String,
}

impl Layout {
    /// Forgets the previous frame's rectangles.
    pub(crate) fn clear(&mut self) {
        self.panels.clear();
        self.overlays.clear();
        self.mesh = None;
    }

    /// The layout as JSON: `{"window": R, "compact": b, "panels": {name: R},
    /// "overlays": {name: R}, "mesh": R | null, "fill": how}` where `R` is
    /// `[left, top, width, height]`, every coordinate moved by `offset` (the
    /// canvas element's page position on the web).
    pub fn to_json(&self, offset: [f64; 2]) -> String {
        let mut out = String::with_capacity(400);
        let rect = |out: &mut String, r: Option<Rect>| match r {
            Some(r) if r.is_finite() => {
                let _ = write!(
                    out,
                    "[{:.1},{:.1},{:.1},{:.1}]",
                    f64::from(r.left()) + offset[0],
                    f64::from(r.top()) + offset[1],
                    r.width(),
                    r.height()
                );
            }
            _ => out.push_str("null"),
        };
        out.push_str("{\"window\":");
        rect(&mut out, self.window);
        let _ = write!(out, ",\"compact\":{}", self.compact);
        for (key, list) in [("panels", &self.panels), ("overlays", &self.overlays)] {
            let _ = write!(out, ",\"{key}\":{{");
            for (i, (name, r)) in list.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                let _ = write!(out, "\"{name}\":");
                rect(&mut out, Some(*r));
            }
            out.push('}');
        }
        out.push_str(",\"mesh\":");
        rect(&mut out, self.mesh);
        out.push_str(",\"fill\":");
        out.push_str(&serde_json::Value::String(self.fill.clone()).to_string());
        out.push('}');
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use eframe::egui::{pos2, vec2};

    #[test]
    fn phones_are_compact_in_both_orientations() {
        assert!(is_compact(vec2(390.0, 844.0)));
        assert!(is_compact(vec2(844.0, 390.0)));
        assert!(!is_compact(vec2(1024.0, 768.0)));
    }

    #[test]
    fn json_names_each_rectangle_with_the_offset_applied() {
        let layout = Layout {
            window: Some(Rect::from_min_size(pos2(0.0, 0.0), vec2(100.0, 50.0))),
            compact: true,
            panels: vec![("toolbar", Rect::from_min_size(pos2(0.0, 0.0), vec2(100.0, 10.0)))],
            overlays: vec![],
            mesh: None,
            fill: "egui: shader: \"oops\"".into(),
        };
        assert_eq!(
            layout.to_json([1.0, 2.0]),
            "{\"window\":[1.0,2.0,100.0,50.0],\"compact\":true,\"panels\":{\"toolbar\":[1.0,2.0,100.0,10.0]},\
             \"overlays\":{},\"mesh\":null,\"fill\":\"egui: shader: \\\"oops\\\"\"}"
        );
    }
}
