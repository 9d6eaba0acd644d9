//! The automation snapshot behind `globalThis.arapState()` (see
//! `docs/formats.md`): the app refreshes it every frame, the host serialises it
//! only when asked.

use std::fmt::Write as _;
use std::sync::{Arc, Mutex};

use arap::{Handle, PinKind};
use glam::DVec2;

/// What the editor shows, for tests and scripts.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    /// Current (deformed) vertex positions.
    pub vertices: Vec<DVec2>,
    /// Rest positions.
    pub rest: Vec<DVec2>,
    /// Triangles (0-based).
    pub triangles: Vec<[u32; 3]>,
    /// Pins in order: the handle and its target (mesh coordinates).
    pub handles: Vec<(Handle, DVec2)>,
    /// Each pin's kind, rotation (radians, counter-clockwise) and scale, in
    /// the order of `handles` (written into each handle's JSON as `"kind"`,
    /// `"rotation"` and `"scale"`).
    pub pin_turns: Vec<(PinKind, f64, f64)>,
    /// The indices of the selected pins.
    pub selected: Vec<usize>,
    /// What the mouse is over: `("pin", i)`, `("ring", i)` (the rotation
    /// ring of pin `i`), `("vertex", v)` or `("triangle", t)` (where a click
    /// would pin), or `None`.
    pub hovered: Option<(&'static str, u32)>,
    /// The solver's mode: `"rigid"`, `"normal"` or `"distort"`.
    pub mode: &'static str,
    /// How many triangles the shown pose turns over.
    pub inverted: usize,
    /// Whether the distortion colours are shown.
    pub distortion_view: bool,
    /// Whether the wireframe is shown.
    pub wireframe: bool,
    /// How the mesh's fill is drawn: `"gpu"` (its own GL program, the
    /// positions uploaded each frame), `"egui"` (an egui mesh, before the GPU
    /// first drew or without GL), or `"egui: <why the GPU fill failed>"`.
    pub fill: String,
    /// How the starch tint is drawn, as [`Snapshot::fill`] says it (`"egui"`
    /// until the starch tool first showed it on the GPU).
    pub tint: String,
    /// The canvas tool: `"pins"` or `"starch"`.
    pub tool: &'static str,
    /// The largest starch value, and how many vertices have some.
    pub starch: (f64, usize),
    /// How long the document took to load and prepare, in milliseconds.
    pub load_ms: Option<f64>,
    /// `vertices` in egui points relative to the top-left of the canvas
    /// (CSS pixels on the web).
    pub screen_vertices: Vec<[f32; 2]>,
    /// Duration of the last solve in milliseconds.
    pub solve_ms: Option<f64>,
    /// The error shown to the user, if any.
    pub error: Option<String>,
    /// CPU time of the previous frame in milliseconds (as eframe measures it).
    pub frame_ms: Option<f64>,
    /// CPU time of the last frame that solved without factorising (a drag
    /// frame: the solve, building what is drawn and the drawing calls), in
    /// milliseconds; `None` until one did.
    pub drag_frame_ms: Option<f64>,
    /// How many frames the editor has drawn.
    pub frames: u64,
    /// Whether a load or factorisation is under way.
    pub busy: bool,
    /// Changes whenever `rest` or `triangles` change (a new mesh), so that
    /// their JSON, the bulk of the snapshot, is written once per mesh.
    pub mesh_version: u64,
    /// For a picture document: its size, density and meshing time.
    pub picture: Option<PictureState>,
    /// The picture meshing under way: its label and fraction done.
    pub progress: Option<(String, f32)>,
    /// Whether the first-visit hint is shown.
    pub welcome: bool,
    /// Whether the list of controls (`?` or F1) is shown.
    pub help: bool,
    /// `(mesh_version, JSON of rest and triangles)` from the last call.
    static_json: Option<(u64, String)>,
    /// The animation: time cursor, key frames, playback, recording, export.
    pub animation: AnimationSnapshot,
    /// Where the panels are (served apart, as `globalThis.arapLayout()`).
    pub layout: crate::layout::Layout,
}

/// The animation part of a [`Snapshot`] (fields after those of `docs/formats.md`).
#[derive(Clone, Debug, Default)]
pub struct AnimationSnapshot {
    /// The timeline cursor, in seconds.
    pub time: f64,
    /// The key frames' times, in order.
    pub key_times: Vec<f64>,
    /// Frames per second of playback, recording and export.
    pub fps: f64,
    /// Whether playback is running.
    pub playing: bool,
    /// Whether Record is on.
    pub recording: bool,
    /// `(frames done, frames in all)` of an export under way.
    pub export_progress: Option<(usize, usize)>,
    /// How many times the scene has been autosaved.
    pub autosaves: u64,
    /// The keys drawn as onion skins, before the cursor then after it.
    pub onion_keys: Vec<usize>,
    /// How many keys still wait for a new pin's placement.
    pub pending_keys: usize,
    /// The seconds across the timeline track (see `"timeline-track"` in the layout).
    pub track_span: f64,
}

/// The `"picture"` field of the snapshot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PictureState {
    /// The picture's frame on screen: left, top, right, bottom, in egui
    /// points from the canvas's top-left (CSS pixels on the web), as the
    /// rest mesh is drawn (the mask tool's strokes go there).
    pub screen_frame: [f32; 4],
    /// The silhouette the mesh was made from (`None` until it is known).
    pub mask: Option<MaskState>,
    /// The picture's size in pixels.
    pub width: u32,
    /// The picture's height in pixels.
    pub height: u32,
    /// The density of the current mesh.
    pub density: u32,
    /// The mask settings wanted (background, threshold, corrections), as a
    /// scene saves them: the page hands them to the editor it restarts
    /// after a panic, so a corrected silhouette comes back.
    pub mask_settings: crate::mask::MaskSettings,
    /// How long the last meshing took from request to result (worker
    /// included), in milliseconds.
    pub mesh_ms: Option<f64>,
}

/// The `"mask"` field of a picture's snapshot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MaskState {
    /// Where the silhouette comes from: `"alpha"`, `"removed-background"` or `"whole-picture"`.
    pub source: &'static str,
    /// How many separate parts it has.
    pub parts: usize,
    /// The fraction of the picture inside it.
    pub inside: f64,
    /// The threshold in use, and the automatic one.
    pub threshold: Option<f32>,
    /// The automatic threshold of the source.
    pub automatic_threshold: Option<f32>,
    /// The background choice wanted: `"auto"`, `"remove"` or `"keep"`.
    pub background: &'static str,
    /// How many corrections (brush strokes and cuts) are wanted.
    pub edits: usize,
}

/// A [`Snapshot`] shared between the app and its host.
pub type SharedState = Arc<Mutex<Snapshot>>;

fn push_f64(out: &mut String, x: f64) {
    if x.is_finite() {
        let _ = write!(out, "{x:?}");
    } else {
        out.push_str("null");
    }
}

/// `x` (as [`push_f64`]), or `null` for `None`.
fn push_optional_f64(out: &mut String, x: Option<f64>) {
    match x {
        Some(x) => push_f64(out, x),
        None => out.push_str("null"),
    }
}

/// `text` as a JSON string, or `null` for `None`.
fn push_optional_str(out: &mut String, text: Option<&str>) {
    match text {
        Some(text) => out.push_str(&serde_json::Value::String(text.to_owned()).to_string()),
        None => out.push_str("null"),
    }
}

fn push_point(out: &mut String, p: DVec2) {
    out.push('[');
    push_f64(out, p.x);
    out.push(',');
    push_f64(out, p.y);
    out.push(']');
}

fn push_list<T>(out: &mut String, items: &[T], mut each: impl FnMut(&mut String, &T)) {
    out.push('[');
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        each(out, item);
    }
    out.push(']');
}

impl Snapshot {
    /// The JSON of `globalThis.arapStats()` (`docs/formats.md`): the
    /// document's numbers, without any per-vertex list.
    pub fn stats_json(&mut self) -> String {
        let mut out = format!(
            "{{\"vertices\":{},\"triangles\":{},\"pins\":{},\"mode\":\"{}\",\"ready\":{},\"inverted\":{}",
            self.rest.len(),
            self.triangles.len(),
            self.handles.len(),
            self.mode,
            !self.busy,
            self.inverted
        );
        let times = [
            ("solve_ms", self.solve_ms),
            ("frame_ms", self.frame_ms),
            ("drag_frame_ms", self.drag_frame_ms),
            ("load_ms", self.load_ms),
        ];
        for (name, value) in times {
            let _ = write!(out, ",\"{name}\":");
            push_optional_f64(&mut out, value);
        }
        out.push_str(",\"progress\":");
        push_optional_f64(&mut out, self.progress.as_ref().map(|(_, fraction)| f64::from(*fraction)));
        out.push_str(",\"fill\":");
        push_optional_str(&mut out, Some(&self.fill));
        out.push_str(",\"tint\":");
        push_optional_str(&mut out, Some(&self.tint));
        out.push_str(",\"error\":");
        push_optional_str(&mut out, self.error.as_deref());
        out.push('}');
        out
    }

    /// The JSON of `docs/formats.md`, with the screen positions shifted by
    /// `offset` (the canvas's position on the page).
    ///
    /// Takes `&mut self` to cache the JSON of the rest mesh between calls.
    pub fn to_json(&mut self, offset: [f64; 2]) -> String {
        let version = self.mesh_version;
        if self.static_json.as_ref().is_none_or(|(v, _)| *v != version) {
            let mut part = String::with_capacity(64 + 60 * (self.rest.len() + self.triangles.len()));
            part.push_str(",\"rest\":");
            push_list(&mut part, &self.rest, |o, p| push_point(o, *p));
            part.push_str(",\"triangles\":");
            push_list(&mut part, &self.triangles, |o, t| {
                let _ = write!(o, "[{},{},{}]", t[0], t[1], t[2]);
            });
            self.static_json = Some((version, part));
        }
        let static_part = self.static_json.as_ref().map_or("", |(_, json)| json.as_str());
        let mut out = String::with_capacity(64 + 100 * self.vertices.len() + static_part.len());
        out.push_str("{\"vertices\":");
        push_list(&mut out, &self.vertices, |o, p| push_point(o, *p));
        out.push_str(static_part);
        out.push_str(",\"handles\":");
        // Each entry is a handles file entry (`arap::io::handles`): a kind,
        // a turning pin's rotation and scale, and no position for a bend pin.
        let mut turns = self.pin_turns.iter();
        push_list(&mut out, &self.handles, |o, (handle, target)| {
            match handle {
                Handle::Vertex(v) => {
                    let _ = write!(o, "{{\"vertex\":{v},");
                }
                Handle::Point { triangle, bary } => {
                    let _ = write!(o, "{{\"triangle\":{triangle},\"bary\":");
                    push_list(o, bary, |o, w| push_f64(o, *w));
                    o.push(',');
                }
            }
            let (kind, rotation, scale) = turns.next().copied().unwrap_or((PinKind::Position, 0.0, 1.0));
            let _ = write!(o, "\"kind\":\"{}\"", kind.name());
            if kind.holds_rotation() {
                o.push_str(",\"rotation\":");
                push_f64(o, rotation);
                o.push_str(",\"scale\":");
                push_f64(o, scale);
            }
            if kind.holds_position() {
                o.push_str(",\"position\":");
                push_point(o, *target);
            }
            o.push('}');
        });
        out.push_str(",\"selected\":");
        push_list(&mut out, &self.selected, |o, i| {
            let _ = write!(o, "{i}");
        });
        out.push_str(",\"hovered\":");
        match self.hovered {
            Some((what, i)) => {
                let _ = write!(out, "{{\"{what}\":{i}}}");
            }
            None => out.push_str("null"),
        }
        let _ = write!(
            out,
            ",\"mode\":\"{}\",\"inverted\":{},\"distortion_view\":{},\"wireframe\":{},\"tool\":\"{}\",\"starch\":{{\"max\":",
            self.mode, self.inverted, self.distortion_view, self.wireframe, self.tool
        );
        push_f64(&mut out, self.starch.0);
        let _ = write!(out, ",\"vertices\":{}}}", self.starch.1);
        out.push_str(",\"screen_vertices\":");
        // Screen positions are f32: print them as such (shortest form that
        // reads back as the same f32, a tenth of a micro-pixel at 1000 px).
        let (dx, dy) = (offset[0] as f32, offset[1] as f32);
        push_list(&mut out, &self.screen_vertices, |o, s| {
            let (x, y) = (s[0] + dx, s[1] + dy);
            if x.is_finite() && y.is_finite() {
                let _ = write!(o, "[{x:?},{y:?}]");
            } else {
                o.push_str("[null,null]");
            }
        });
        out.push_str(",\"solve_ms\":");
        push_optional_f64(&mut out, self.solve_ms);
        out.push_str(",\"error\":");
        push_optional_str(&mut out, self.error.as_deref());
        out.push_str(",\"frame_ms\":");
        push_optional_f64(&mut out, self.frame_ms);
        out.push_str(",\"picture\":");
        match &self.picture {
            Some(p) => {
                let _ = write!(
                    out,
                    "{{\"width\":{},\"height\":{},\"density\":{},\"mesh_ms\":",
                    p.width, p.height, p.density
                );
                push_optional_f64(&mut out, p.mesh_ms);
                // Shifted like the other screen positions.
                let [l, t, r, b] = p.screen_frame.map(f64::from);
                let (x, y) = (offset[0], offset[1]);
                out.push_str(",\"screen_frame\":");
                push_list(&mut out, &[l + x, t + y, r + x, b + y], |o, v| push_f64(o, *v));
                out.push_str(",\"mask\":");
                match &p.mask {
                    Some(m) => {
                        let _ = write!(
                            out,
                            "{{\"source\":\"{}\",\"parts\":{},\"background\":\"{}\",\"edits\":{},\"inside\":",
                            m.source, m.parts, m.background, m.edits
                        );
                        push_f64(&mut out, m.inside);
                        for (key, value) in [("threshold", m.threshold), ("automatic_threshold", m.automatic_threshold)]
                        {
                            let _ = write!(out, ",\"{key}\":");
                            push_optional_f64(&mut out, value.map(f64::from));
                        }
                        out.push('}');
                    }
                    None => out.push_str("null"),
                }
                out.push_str(",\"mask_settings\":");
                out.push_str(&p.mask_settings.to_json_value().to_string());
                out.push('}');
            }
            None => out.push_str("null"),
        }
        out.push_str(",\"progress\":");
        match &self.progress {
            Some((label, fraction)) => {
                let _ = write!(out, "{{\"label\":{},\"fraction\":", serde_json::Value::String(label.clone()));
                push_f64(&mut out, f64::from(*fraction));
                out.push('}');
            }
            None => out.push_str("null"),
        }
        let _ = write!(
            out,
            ",\"welcome\":{},\"help\":{},\"frames\":{},\"busy\":{}",
            self.welcome, self.help, self.frames, self.busy
        );
        let a = &self.animation;
        out.push_str(",\"time\":");
        push_f64(&mut out, a.time);
        let _ = write!(out, ",\"keyframes\":{},\"key_times\":", a.key_times.len());
        push_list(&mut out, &a.key_times, |o, t| push_f64(o, *t));
        out.push_str(",\"fps\":");
        push_f64(&mut out, a.fps);
        let _ = write!(out, ",\"playing\":{},\"recording\":{},\"export_progress\":", a.playing, a.recording);
        match a.export_progress {
            Some((done, all)) => {
                let _ = write!(out, "[{done},{all}]");
            }
            None => out.push_str("null"),
        }
        let _ = write!(out, ",\"autosaves\":{},\"onion_keys\":", a.autosaves);
        push_list(&mut out, &a.onion_keys, |o, k| {
            let _ = write!(o, "{k}");
        });
        let _ = write!(out, ",\"pending_keys\":{},\"track_span\":", a.pending_keys);
        push_f64(&mut out, a.track_span);
        out.push('}');
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_parses_back() {
        let s = Snapshot {
            vertices: vec![DVec2::new(0.1, -2.0)],
            rest: vec![DVec2::ZERO],
            triangles: vec![[0, 1, 2]],
            handles: vec![
                (Handle::Vertex(3), DVec2::new(1.0, 2.0)),
                (Handle::Point { triangle: 4, bary: [0.2, 0.3, 0.5] }, DVec2::new(-1.0, 0.0)),
                (Handle::Vertex(5), DVec2::new(2.0, 2.0)),
            ],
            pin_turns: vec![(PinKind::Position, 0.0, 1.0), (PinKind::Advanced, 0.5, 2.0), (PinKind::Bend, -0.25, 1.0)],
            selected: vec![1],
            hovered: Some(("ring", 1)),
            mode: "rigid",
            inverted: 4,
            distortion_view: true,
            wireframe: true,
            fill: "gpu".into(),
            tint: "egui".into(),
            tool: "starch",
            starch: (0.75, 12),
            load_ms: Some(20.0),
            screen_vertices: vec![[10.0, 20.0]],
            solve_ms: Some(0.5),
            error: Some("bad \"file\"".into()),
            frame_ms: None,
            drag_frame_ms: Some(12.5),
            frames: 3,
            busy: false,
            mesh_version: 1,
            picture: Some(PictureState {
                width: 64,
                height: 48,
                density: 40,
                mesh_ms: Some(12.5),
                mask_settings: crate::mask::MaskSettings {
                    threshold: Some(0.25),
                    edits: vec![arap::picture::MaskEdit::Cut {
                        points: vec![DVec2::new(1.0, 2.0), DVec2::new(3.0, 4.0)],
                        width: 2.0,
                    }],
                    ..Default::default()
                },
                ..Default::default()
            }),
            progress: Some(("Meshing \"a\"".into(), 0.25)),
            welcome: true,
            help: true,
            static_json: None,
            layout: crate::layout::Layout::default(),
            animation: AnimationSnapshot {
                time: 1.5,
                key_times: vec![0.0, 2.0],
                export_progress: Some((3, 10)),
                onion_keys: vec![0, 1],
                ..AnimationSnapshot::default()
            },
        };
        let mut s = s;
        let v: serde_json::Value = serde_json::from_str(&s.to_json([1.0, 2.0])).unwrap();
        assert_eq!(v["vertices"][0][0], 0.1);
        assert_eq!(v["handles"][0]["vertex"], 3);
        assert_eq!(v["handles"][1]["bary"][2], 0.5);
        assert_eq!(v["handles"][1]["position"][0], -1.0);
        assert_eq!(v["handles"][1]["kind"], "advanced");
        assert_eq!(v["handles"][2]["kind"], "bend");
        assert_eq!(v["handles"][1]["rotation"], 0.5);
        assert_eq!(v["handles"][1]["scale"], 2.0);
        assert!(v["handles"][2].get("position").is_none(), "a bend pin has no position");
        assert_eq!(v["handles"][0]["kind"], "position");
        assert!(v["handles"][0].get("rotation").is_none());
        // The handles are a handles file (the web page's restart reads them so).
        let file = format!("{{\"handles\":{}}}", v["handles"]);
        let parsed = arap::io::handles::parse_handles_file(&file).unwrap();
        assert_eq!(parsed.pins[1], arap::Pin::advanced(Handle::Point { triangle: 4, bary: [0.2, 0.3, 0.5] }));
        assert_eq!((parsed.targets[1].rotation, parsed.targets[1].scale), (0.5, 2.0));
        assert_eq!(parsed.pins[2], arap::Pin::bend(Handle::Vertex(5)));
        assert_eq!(parsed.targets[2].rotation, -0.25);
        assert_eq!(v["selected"][0], 1);
        assert_eq!(v["hovered"]["ring"], 1);
        assert_eq!(v["mode"], "rigid");
        assert_eq!(v["inverted"], 4);
        assert_eq!(v["distortion_view"], true);
        assert_eq!(v["wireframe"], true);
        assert_eq!(v["tool"], "starch");
        assert_eq!(v["starch"]["max"], 0.75);
        assert_eq!(v["starch"]["vertices"], 12);
        assert_eq!(v["screen_vertices"][0][1], 22.0);
        assert_eq!(v["error"], "bad \"file\"");
        assert_eq!(v["rest"][0][0], 0.0);
        assert_eq!(v["triangles"][0][2], 2);
        assert_eq!(v["picture"]["width"], 64);
        // The mask settings read back as a scene's (the page's restart hands them on).
        let settings = crate::mask::MaskSettings::from_json_value(&v["picture"]["mask_settings"]).unwrap();
        assert_eq!(Some(&settings), s.picture.as_ref().map(|p| &p.mask_settings));
        assert_eq!(v["picture"]["density"], 40);
        assert_eq!(v["picture"]["mesh_ms"], 12.5);
        assert_eq!(v["progress"]["label"], "Meshing \"a\"");
        assert_eq!(v["progress"]["fraction"], 0.25);
        assert_eq!(v["welcome"], true);
        assert_eq!(v["help"], true);
        assert_eq!(v["time"], 1.5);
        assert_eq!(v["keyframes"], 2);
        assert_eq!(v["key_times"][1], 2.0);
        assert_eq!(v["onion_keys"][1], 1);
        assert_eq!(v["pending_keys"], 0);
        assert_eq!(v["track_span"], 0.0);
        assert_eq!(v["export_progress"][1], 10);
        assert_eq!(v["playing"], false);
        let stats: serde_json::Value = serde_json::from_str(&s.stats_json()).unwrap();
        assert_eq!(stats["vertices"], 1);
        assert_eq!(stats["pins"], 3);
        assert_eq!(stats["mode"], "rigid");
        assert_eq!(stats["inverted"], 4);
        assert_eq!(stats["ready"], true);
        assert_eq!(stats["load_ms"], 20.0);
        assert_eq!(stats["progress"], 0.25);
        assert!(stats["frame_ms"].is_null());
        assert_eq!(stats["drag_frame_ms"], 12.5);
        assert_eq!(stats["fill"], "gpu");
        assert_eq!(stats["tint"], "egui");
        assert_eq!(stats["error"], "bad \"file\"");
        // A new mesh replaces the cached part.
        s.rest = vec![DVec2::new(5.0, 6.0)];
        s.mesh_version = 2;
        let v: serde_json::Value = serde_json::from_str(&s.to_json([0.0; 2])).unwrap();
        assert_eq!(v["rest"][0][1], 6.0);
        let empty: serde_json::Value = serde_json::from_str(&Snapshot::default().to_json([0.0; 2])).unwrap();
        assert!(empty["error"].is_null());
        assert_eq!(empty["help"], false);
        assert!(empty["picture"].is_null() && empty["progress"].is_null());
        assert!(empty["hovered"].is_null());
    }
}
