//! A picture's silhouette as the editor keeps it, without egui: the
//! corrections the user made ([`MaskSettings`]: background choice,
//! threshold, brush and cut strokes), what the meshing found
//! ([`SilhouetteInfo`]: the mask on the picture's grid, its part count and
//! automatic threshold), and their JSON (for the scene file and the web
//! worker's messages; documented in `docs/formats.md`).
//!
//! Strokes are in the picture's mesh coordinates (pixels, y up, origin at
//! the picture's bottom-left corner), as pins are: see [`arap::picture`].

use arap::DVec2;
use arap::picture::{Background, Mask, MaskEdit, SilhouetteSource};
use eframe::egui::{Color32, ColorImage};
use serde_json::{Value, json};

/// The threshold slider's range (a difference from the paper, or an alpha, of 1).
pub const THRESHOLD_RANGE: std::ops::RangeInclusive<f32> = 0.0..=1.0;

/// How a picture's silhouette is found and corrected: replayed by every
/// meshing of the picture, so a new density keeps the corrections.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaskSettings {
    /// What to do with an opaque picture's background (default: automatic).
    pub background: Background,
    /// The threshold, or `None` for the automatic one.
    pub threshold: Option<f32>,
    /// The brush and cut strokes, in order.
    pub edits: Vec<MaskEdit>,
}

impl MaskSettings {
    /// Whether these are the settings a picture starts with.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The settings as JSON (`{"background": "auto", "threshold": null,
    /// "edits": [{"kind": "cut", "points": [[x, y], ...], "width": 2}, ...]}`).
    pub fn to_json_value(&self) -> Value {
        let edits: Vec<Value> = self
            .edits
            .iter()
            .filter_map(|e| {
                let (kind, size_key) = match e {
                    MaskEdit::Add { .. } => ("add", "radius"),
                    MaskEdit::Remove { .. } => ("remove", "radius"),
                    MaskEdit::Cut { .. } => ("cut", "width"),
                    _ => return None,
                };
                let (points, radius) = e.path();
                let size = if kind == "cut" { 2.0 * radius } else { radius };
                let points: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
                Some(json!({ "kind": kind, "points": points, size_key: size }))
            })
            .collect();
        json!({
            "background": background_name(self.background),
            "threshold": self.threshold,
            "edits": edits,
        })
    }

    /// [`Self::to_json_value`] as text.
    pub fn to_json(&self) -> String {
        self.to_json_value().to_string()
    }

    /// Reads [`Self::to_json`]'s text.
    ///
    /// # Errors
    /// As [`Self::from_json_value`], or for text that is not JSON.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let value: Value = serde_json::from_str(text).map_err(|e| format!("the mask is not JSON: {e}"))?;
        Self::from_json_value(&value)
    }

    /// Reads [`Self::to_json_value`]'s JSON; missing fields take their defaults.
    ///
    /// # Errors
    /// A readable message for an unknown background, a threshold outside
    /// [0, 1], or a bad stroke (see [`MaskEdit::validate`]).
    pub fn from_json_value(value: &Value) -> Result<Self, String> {
        let object = value.as_object().ok_or("the mask is not a JSON object")?;
        if let Some(key) = object.keys().find(|k| !["background", "threshold", "edits"].contains(&k.as_str())) {
            return Err(format!("unknown mask field {key:?}"));
        }
        let background = match object.get("background") {
            None | Some(Value::Null) => Background::Auto,
            Some(Value::String(s)) => s.parse().map_err(|e: arap::Error| e.to_string())?,
            Some(other) => return Err(format!("mask background {other} is not a string")),
        };
        let threshold = match object.get("threshold") {
            None | Some(Value::Null) => None,
            Some(v) => {
                let t = v.as_f64().ok_or_else(|| format!("mask threshold {v} is not a number"))? as f32;
                if !THRESHOLD_RANGE.contains(&t) {
                    return Err(format!("mask threshold {t} is not between 0 and 1"));
                }
                Some(t)
            }
        };
        let mut edits = Vec::new();
        if let Some(list) = object.get("edits") {
            let list = list.as_array().ok_or("mask edits are not a list")?;
            for (i, e) in list.iter().enumerate() {
                edits.push(edit_from_json(e).map_err(|m| format!("mask edit {i}: {m}"))?);
            }
        }
        Ok(Self { background, threshold, edits })
    }
}

fn edit_from_json(value: &Value) -> Result<MaskEdit, String> {
    let number = |key: &str| value.get(key).and_then(Value::as_f64).ok_or(format!("no number {key:?}"));
    let points = value
        .get("points")
        .and_then(Value::as_array)
        .ok_or("no \"points\" list")?
        .iter()
        .map(|p| match p.as_array().map(Vec::as_slice) {
            Some([x, y]) => x.as_f64().zip(y.as_f64()).map(|(x, y)| DVec2::new(x, y)).ok_or("a point is not [x, y]"),
            _ => Err("a point is not [x, y]"),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let edit = match value.get("kind").and_then(Value::as_str) {
        Some("add") => MaskEdit::Add { points, radius: number("radius")? },
        Some("remove") => MaskEdit::Remove { points, radius: number("radius")? },
        Some("cut") => MaskEdit::Cut { points, width: number("width")? },
        other => return Err(format!("kind {other:?} is not \"add\", \"remove\" or \"cut\"")),
    };
    edit.validate().map_err(|e| e.to_string())?;
    Ok(edit)
}

/// The name of a background choice in files and the automation snapshot.
pub fn background_name(background: Background) -> &'static str {
    match background {
        Background::Remove => "remove",
        Background::Keep => "keep",
        _ => "auto",
    }
}

/// The name of a silhouette's source in the automation snapshot.
pub fn source_name(source: SilhouetteSource) -> &'static str {
    match source {
        SilhouetteSource::Alpha => "alpha",
        SilhouetteSource::RemovedBackground => "removed-background",
        _ => "whole-picture",
    }
}

/// What a meshing found: the silhouette shown in the mask tool.
#[derive(Clone, Debug)]
pub struct SilhouetteInfo {
    /// The silhouette with its corrections, on the picture's grid.
    pub mask: Mask,
    /// Where it came from (alpha, background removed, the whole picture).
    pub source: SilhouetteSource,
    /// The threshold in use (`None` for the whole picture).
    pub threshold: Option<f32>,
    /// The automatic threshold of the source (where the slider's Auto goes).
    pub automatic_threshold: Option<f32>,
    /// Whether the picture is opaque, so its background can be removed.
    pub can_remove_background: bool,
    /// How many separate parts the silhouette has.
    pub parts: usize,
    /// How many grid cells are inside.
    pub inside_cells: usize,
}

impl SilhouetteInfo {
    /// The information of a silhouette (counts its parts: one pass over the grid).
    pub fn of(silhouette: &arap::picture::Silhouette) -> Self {
        let mask = silhouette.mask().clone();
        Self {
            source: silhouette.source(),
            threshold: silhouette.threshold(),
            automatic_threshold: silhouette.automatic_threshold(),
            can_remove_background: silhouette.can_remove_background(),
            parts: mask.part_count(),
            inside_cells: mask.inside_count(),
            mask,
        }
    }

    /// The fraction of the picture's cells inside the silhouette.
    pub fn inside_fraction(&self) -> f64 {
        self.inside_cells as f64 / self.mask.cells().len().max(1) as f64
    }

    /// The overlay drawn over the picture in the mask tool, one pixel per
    /// grid cell (rows from the top): transparent inside, the outside
    /// darkened and a cut's cells red.
    pub fn overlay_image(&self) -> ColorImage {
        const CUT: Color32 = Color32::from_rgba_unmultiplied_const(230, 40, 40, 220);
        const OUTSIDE: Color32 = Color32::from_rgba_unmultiplied_const(20, 24, 40, 170);
        let pixels = self
            .mask
            .cells()
            .iter()
            .map(|&cell| {
                if cell & Mask::CUT != 0 {
                    CUT
                } else if cell & Mask::INSIDE != 0 {
                    Color32::TRANSPARENT
                } else {
                    OUTSIDE
                }
            })
            .collect();
        ColorImage::new([self.mask.columns(), self.mask.rows()], pixels)
    }
}

/// The edges of `triangles` that belong to one triangle only: the outline
/// of the mesh (of a picture mesh: the silhouette's outline).
pub fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i == 1 {
            out.push(edges[i]);
        }
        i = j;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_round_trip_through_json() {
        let settings = MaskSettings {
            background: Background::Remove,
            threshold: Some(0.25),
            edits: vec![
                MaskEdit::Add { points: vec![DVec2::new(1.0, 2.0)], radius: 3.0 },
                MaskEdit::Remove { points: vec![DVec2::new(1.0, 2.0), DVec2::new(4.5, 6.0)], radius: 2.0 },
                MaskEdit::Cut { points: vec![DVec2::new(10.0, 0.0), DVec2::new(10.0, 40.0)], width: 2.0 },
            ],
        };
        let text = settings.to_json_value().to_string();
        let back = MaskSettings::from_json_value(&serde_json::from_str(&text).unwrap()).unwrap();
        assert_eq!(back, settings);
        assert_eq!(MaskSettings::from_json_value(&json!({})).unwrap(), MaskSettings::default());
        for bad in [
            json!({"background": "paper"}),
            json!({"threshold": 1.5}),
            json!({"edits": [{"kind": "cut", "points": [], "width": 2}]}),
            json!({"edits": [{"kind": "add", "points": [[0, 0]], "radius": -1}]}),
            json!({"edits": [{"kind": "smudge", "points": [[0, 0]], "radius": 1}]}),
            json!({"colour": 1}),
        ] {
            assert!(MaskSettings::from_json_value(&bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_overlay_is_clear_inside_dark_outside_and_red_on_a_cut() {
        // An opaque disc on a transparent picture, cut through the middle.
        let (w, h) = (64u32, 48u32);
        let rgba: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let (x, y) = (f64::from(i % w) - 32.0, f64::from(i / w) - 24.0);
                [200, 100, 50, if x * x + y * y < 400.0 { 255 } else { 0 }]
            })
            .collect();
        let mut silhouette = arap::picture::Silhouette::from_rgba(
            w,
            h,
            &rgba,
            &arap::picture::SilhouetteOptions::default(),
            &mut |_| true,
        )
        .unwrap();
        let cut = MaskEdit::Cut { points: vec![DVec2::new(32.0, 0.0), DVec2::new(32.0, 48.0)], width: 2.0 };
        silhouette.set_edits(vec![cut]).unwrap();
        let info = SilhouetteInfo::of(&silhouette);
        let image = info.overlay_image();
        assert_eq!(image.size, [info.mask.columns(), info.mask.rows()]);
        let count = |c: Color32| image.pixels.iter().filter(|&&p| p == c).count();
        assert_eq!(count(Color32::TRANSPARENT), info.inside_cells);
        let cut_cells = info.mask.cells().iter().filter(|&&c| c & Mask::CUT != 0).count();
        assert!(cut_cells > 0);
        assert_eq!(count(Color32::from_rgba_unmultiplied(230, 40, 40, 220)), cut_cells);
        let outside = image.pixels.len() - info.inside_cells - cut_cells;
        assert!(outside > 0);
        assert_eq!(count(Color32::from_rgba_unmultiplied(20, 24, 40, 170)), outside);
    }

    #[test]
    fn boundary_edges_are_those_of_one_triangle() {
        // A square of two triangles: four outline edges, not the diagonal.
        let edges = boundary_edges(&[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(edges, vec![[0, 1], [0, 3], [1, 2], [2, 3]]);
    }
}
