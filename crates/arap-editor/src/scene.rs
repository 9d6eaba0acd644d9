//! The scene file (`*.arap.json`): everything the editor needs to restore
//! a piece of work: the mesh, its texture, the pins, the key frames and the
//! view. The format is documented in the editor's `SCENE.md`; this module
//! reads and writes it and checks it, without egui.
//!
//! A bad scene is an error message; the caller keeps its current work.

use arap::animation::{Interpolation, KeyFrame};
use arap::io::handles::{HandlesFile, handles_file_to_json, parse_handles_file};
use arap::{DVec2, DeformMode};
use base64::Engine as _;
use serde::{Deserialize, Serialize};

use crate::input::{InputFile, base_name};
use crate::mask::MaskSettings;
use crate::model::{Model, decode_image, load_model, load_prepared_model};
use crate::picture::PictureSource;
use crate::pin::Pin;
use crate::timeline::{FPS_RANGE, Timeline};

/// The `format` field of every scene file.
pub(crate) const SCENE_FORMAT: &str = "arap-scene";
/// The version written; files of a later version are refused.
pub(crate) const SCENE_VERSION: u32 = 1;
/// The largest scene file read (the mesh and texture limits come first anyway).
pub(crate) const MAX_SCENE_BYTES: usize = 256 << 20;

/// Display settings saved with a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SceneView {
    pub wireframe: bool,
    pub texture: bool,
    pub pins: bool,
    /// Mesh point at the canvas centre and screen points per mesh unit;
    /// `None`: fit the mesh to the canvas.
    pub camera: Option<(DVec2, f64)>,
}

impl Default for SceneView {
    fn default() -> Self {
        Self { wireframe: true, texture: true, pins: true, camera: None }
    }
}

/// A scene in memory.
#[derive(Clone, Debug)]
pub(crate) struct Scene {
    /// The mesh's file name (e.g. `figure.obj`).
    pub mesh_name: String,
    /// The rest mesh as OBJ text (with `vt` when textured).
    pub obj: String,
    /// The texture as PNG bytes, if any.
    pub texture_png: Option<Vec<u8>>,
    pub pins: Vec<Pin>,
    /// Key frames (one target per pin), interpolation, fps, loop, time.
    pub timeline: Timeline,
    pub view: SceneView,
    /// The solver's mode.
    pub mode: DeformMode,
    /// The starch of each vertex, or empty for none.
    pub stiffness: Vec<f64>,
    /// For a picture document: the picture and how its silhouette was
    /// found and corrected, so that it can be corrected and remeshed again.
    pub picture: Option<ScenePicture>,
}

/// The picture of a picture document's scene.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ScenePicture {
    /// The picture file's name.
    pub name: String,
    /// The picture file as it was opened.
    pub bytes: Vec<u8>,
    pub width: u32,
    pub height: u32,
    /// The density the mesh was made at.
    pub density: u32,
    /// The silhouette's settings and corrections the mesh was made with.
    pub mask: MaskSettings,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    version: u32,
    mesh: MeshPart,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    texture: Option<TexturePart>,
    #[serde(default)]
    pins: Vec<serde_json::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mode: Option<String>,
    /// One stiffness in `[0, 1]` per vertex of the mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    starch: Option<Vec<f64>>,
    #[serde(default)]
    animation: AnimationPart,
    #[serde(default)]
    view: ViewPart,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    picture: Option<PicturePart>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PicturePart {
    name: String,
    file_base64: String,
    width: u32,
    height: u32,
    density: u32,
    #[serde(default)]
    mask: serde_json::Value,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshPart {
    name: String,
    obj: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TexturePart {
    png_base64: String,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AnimationPart {
    interpolation: String,
    fps: f64,
    #[serde(rename = "loop")]
    looping: bool,
    time: f64,
    keyframes: Vec<KeyPart>,
}

impl Default for AnimationPart {
    fn default() -> Self {
        let t = Timeline::default();
        Self {
            interpolation: interpolation_name(t.interpolation).into(),
            fps: t.fps(),
            looping: t.looping,
            time: 0.0,
            keyframes: Vec::new(),
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyPart {
    time: f64,
    positions: Vec<[f64; 2]>,
    /// One rotation per pin (radians), when some pin of the key turns.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    rotations: Vec<f64>,
    /// One scale per pin, when some pin of the key is scaled.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    scales: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ViewPart {
    wireframe: bool,
    texture: bool,
    pins: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    center: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    zoom: Option<f64>,
}

impl Default for ViewPart {
    fn default() -> Self {
        let v = SceneView::default();
        Self { wireframe: v.wireframe, texture: v.texture, pins: v.pins, center: None, zoom: None }
    }
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Linear => "linear",
        Interpolation::CatmullRom => "catmull-rom",
    }
}

fn point(p: DVec2) -> [f64; 2] {
    [p.x, p.y]
}

impl Scene {
    /// The scene's mesh as the OBJ file it holds.
    pub(crate) fn obj_file(&self) -> InputFile {
        InputFile::new(self.mesh_name.clone(), self.obj.as_bytes().to_vec())
    }

    /// The files that go with [`Scene::obj_file`]: its texture, if any.
    pub(crate) fn companions(&self) -> Vec<InputFile> {
        self.texture_png.iter().map(|png| InputFile::new("texture.png", png.clone())).collect()
    }

    /// The scene as JSON text.
    pub fn to_json(&self) -> String {
        let handles = HandlesFile::new(
            self.pins.iter().map(Pin::solver_pin).collect(),
            self.pins.iter().map(Pin::solver_target).collect(),
        );
        // The pins are written as the handles file writes them (kind,
        // rotation and scale included).
        let pins = serde_json::from_str::<serde_json::Value>(&handles_file_to_json(&handles))
            .ok()
            .and_then(|v| v.get("handles").and_then(|h| h.as_array().cloned()))
            .unwrap_or_default();
        let t = &self.timeline;
        let file = File {
            format: SCENE_FORMAT.into(),
            version: SCENE_VERSION,
            mesh: MeshPart { name: self.mesh_name.clone(), obj: self.obj.clone() },
            texture: self
                .texture_png
                .as_ref()
                .map(|png| TexturePart { png_base64: base64::engine::general_purpose::STANDARD.encode(png) }),
            pins,
            mode: (self.mode != DeformMode::Normal).then(|| self.mode.name().to_owned()),
            starch: self.stiffness.iter().any(|&s| s != 0.0).then(|| self.stiffness.clone()),
            animation: AnimationPart {
                interpolation: interpolation_name(t.interpolation).into(),
                fps: t.fps(),
                looping: t.looping,
                time: t.time(),
                keyframes: t
                    .keys()
                    .iter()
                    .map(|k| KeyPart {
                        time: k.time,
                        positions: k.targets.iter().copied().map(point).collect(),
                        rotations: k.rotations.clone(),
                        scales: k.scales.clone(),
                    })
                    .collect(),
            },
            view: ViewPart {
                wireframe: self.view.wireframe,
                texture: self.view.texture,
                pins: self.view.pins,
                center: self.view.camera.map(|(c, _)| point(c)),
                zoom: self.view.camera.map(|(_, s)| s),
            },
            picture: self.picture.as_ref().map(|p| PicturePart {
                name: p.name.clone(),
                file_base64: base64::engine::general_purpose::STANDARD.encode(&p.bytes),
                width: p.width,
                height: p.height,
                density: p.density,
                mask: p.mask.to_json_value(),
            }),
        };
        serde_json::to_string(&file).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Reads and checks a scene's JSON (everything but the mesh itself,
    /// which [`open`] reads).
    ///
    /// # Errors
    /// A readable message: not JSON, not a scene, a later version, unknown
    /// fields, bad pins, key frames that do not match the pins or whose
    /// times are not increasing numbers, a frame rate or zoom out of range.
    pub fn from_json(text: &str) -> Result<Self, String> {
        if text.len() > MAX_SCENE_BYTES {
            return Err(format!(
                "the scene is {} MB, more than the {} MB limit",
                text.len() >> 20,
                MAX_SCENE_BYTES >> 20
            ));
        }
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("not a scene file (invalid JSON: {e})"))?;
        if value.get("format").and_then(serde_json::Value::as_str) != Some(SCENE_FORMAT) {
            return Err(format!("not a scene file (no \"format\": \"{SCENE_FORMAT}\")"));
        }
        match value.get("version").and_then(serde_json::Value::as_u64) {
            Some(v) if v == u64::from(SCENE_VERSION) => {}
            Some(v) if v > u64::from(SCENE_VERSION) => {
                return Err(format!(
                    "scene version {v} was written by a newer editor (this one reads version {SCENE_VERSION})"
                ));
            }
            _ => return Err("the scene has no valid \"version\"".into()),
        }
        let file: File = serde_json::from_value(value).map_err(|e| format!("bad scene: {e}"))?;
        let handles_json = serde_json::json!({ "handles": file.pins }).to_string();
        let handles = parse_handles_file(&handles_json).map_err(|e| format!("bad scene pins: {e}"))?;
        // A bend pin has no position in the file: `open` puts it on its point.
        let pins: Vec<Pin> = handles
            .pins
            .iter()
            .zip(&handles.targets)
            .map(|(p, t)| Pin {
                handle: p.handle,
                kind: p.kind,
                target: if t.position.is_finite() { t.position } else { DVec2::ZERO },
                rotation: t.rotation,
                scale: t.scale,
            })
            .collect();
        let mode = match &file.mode {
            None => DeformMode::Normal,
            Some(name) => DeformMode::from_name(name)
                .ok_or_else(|| format!("bad scene: mode {name:?} is not \"rigid\", \"normal\" or \"distort\""))?,
        };
        let stiffness = file.starch.unwrap_or_default();
        if let Some(bad) = stiffness.iter().position(|s| !(0.0..=1.0).contains(s)) {
            return Err(format!("bad scene: starch value {} of vertex {bad} is not in [0, 1]", stiffness[bad]));
        }
        let texture_png = match file.texture {
            Some(t) => Some(
                base64::engine::general_purpose::STANDARD
                    .decode(t.png_base64.trim())
                    .map_err(|e| format!("bad scene texture (base64): {e}"))?,
            ),
            None => None,
        };

        let picture = match file.picture {
            Some(p) => Some(scene_picture(p)?),
            None => None,
        };

        let a = file.animation;
        let interpolation = match a.interpolation.as_str() {
            "linear" => Interpolation::Linear,
            "catmull-rom" => Interpolation::CatmullRom,
            other => return Err(format!("bad scene: interpolation {other:?} is not \"catmull-rom\" or \"linear\"")),
        };
        if !(a.fps >= FPS_RANGE.0 && a.fps <= FPS_RANGE.1) {
            return Err(format!("bad scene: fps {} is not between {} and {}", a.fps, FPS_RANGE.0, FPS_RANGE.1));
        }
        let keys = a
            .keyframes
            .into_iter()
            .map(|k| {
                let positions = k.positions.iter().map(|p| DVec2::new(p[0], p[1])).collect();
                KeyFrame::new(k.time, positions).with_turns(k.rotations, k.scales)
            })
            .collect();
        let solver_pins: Vec<arap::Pin> = pins.iter().map(Pin::solver_pin).collect();
        let mut timeline = Timeline::with_keys(solver_pins, keys).map_err(|e| format!("bad scene key frames: {e}"))?;
        timeline.set_interpolation(interpolation);
        timeline.set_fps(a.fps);
        timeline.set_looping(a.looping);
        if !(a.time.is_finite() && a.time >= 0.0) {
            return Err(format!("bad scene: time {} is not a number of seconds from 0", a.time));
        }
        timeline.set_time(a.time);

        let v = file.view;
        let camera = match (v.center, v.zoom) {
            (Some(c), Some(zoom)) => {
                let center = DVec2::new(c[0], c[1]);
                if !(center.is_finite() && zoom.is_finite() && zoom > 0.0) {
                    return Err("bad scene: the view's center or zoom is not a finite positive number".into());
                }
                Some((center, zoom))
            }
            _ => None,
        };
        Ok(Self {
            mesh_name: file.mesh.name,
            obj: file.mesh.obj,
            texture_png,
            pins,
            timeline,
            view: SceneView { wireframe: v.wireframe, texture: v.texture, pins: v.pins, camera },
            mode,
            stiffness,
            picture,
        })
    }
}

/// The scene's picture part, checked.
fn scene_picture(p: PicturePart) -> Result<ScenePicture, String> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(p.file_base64.trim())
        .map_err(|e| format!("bad scene picture (base64): {e}"))?;
    let pixels = u64::from(p.width) * u64::from(p.height);
    if pixels == 0 || pixels > arap::picture::MAX_PICTURE_PIXELS {
        return Err(format!("bad scene picture: {} x {} pixels", p.width, p.height));
    }
    if !crate::picture::DENSITY_RANGE.contains(&p.density) {
        return Err(format!("bad scene picture: density {} is out of range", p.density));
    }
    let mask = if p.mask.is_null() {
        MaskSettings::default()
    } else {
        MaskSettings::from_json_value(&p.mask).map_err(|e| format!("bad scene picture: {e}"))?
    };
    Ok(ScenePicture { name: p.name, bytes, width: p.width, height: p.height, density: p.density, mask })
}

/// Reads and prepares a scene file: its mesh and texture, and checks that
/// the pins fit the mesh. Slow on big meshes: run it as a job.
///
/// # Errors
/// A message naming the file and the problem.
pub(crate) fn open(file: &InputFile) -> Result<(Model, Scene), String> {
    let scene = parse(file)?;
    finish_opening(base_name(&file.name), scene, None)
}

/// The scene in a scene file, its mesh not yet prepared (see
/// [`finish_opening`]).
///
/// # Errors
/// A message naming the file when it is not a scene.
pub(crate) fn parse(file: &InputFile) -> Result<Scene, String> {
    let name = base_name(&file.name);
    let text = std::str::from_utf8(&file.bytes).map_err(|_| format!("{name}: not a scene file (not UTF-8 text)"))?;
    Scene::from_json(text).map_err(|e| format!("{name}: {e}"))
}

/// A parsed scene's model, its solver read from `snapshot` when a worker
/// prepared its mesh ([`crate::prepare_mesh_file`] of [`Scene::obj_file`]),
/// else built here; `name` is the scene file's, for the messages.
///
/// # Errors
/// As [`open`].
pub(crate) fn finish_opening(name: &str, mut scene: Scene, snapshot: Option<&[u8]>) -> Result<(Model, Scene), String> {
    let model = model_of(&scene, snapshot).map_err(|e| format!("{name}: {e}"))?;
    place_turning_pins(&mut scene, &model);
    Ok((model, scene))
}

/// The mesh (and texture) of a scene, prepared for solving, after checking
/// the pins against it.
///
/// # Errors
/// The OBJ's or the texture's error, or a pin that does not fit the mesh.
pub(crate) fn model_of(scene: &Scene, snapshot: Option<&[u8]>) -> Result<Model, String> {
    let (obj, companions) = (scene.obj_file(), scene.companions());
    let model = match snapshot {
        Some(bytes) => load_prepared_model(&obj, &companions, bytes)?,
        None => load_model(&obj, &companions)?,
    };
    check_model(scene, model)
}

/// [`finish_opening`] with the scene's mesh already loaded and prepared
/// (in stages, `opening.rs`).
///
/// # Errors
/// As [`open`].
pub(crate) fn finish_with_model(name: &str, mut scene: Scene, model: Model) -> Result<(Model, Scene), String> {
    let model = check_model(&scene, model).map_err(|e| format!("{name}: {e}"))?;
    place_turning_pins(&mut scene, &model);
    Ok((model, scene))
}

/// A scene's pins that hold no position stay at their rest point.
fn place_turning_pins(scene: &mut Scene, model: &Model) {
    let mesh = model.deformer.mesh();
    for pin in scene.pins.iter_mut().filter(|p| !p.kind.holds_position()) {
        if let Ok(p) = pin.handle.position(mesh, mesh.positions()) {
            pin.target = p;
        }
    }
}

/// The scene's checks of its loaded mesh: its texture, its pins, its
/// picture and its starch.
///
/// # Errors
/// The texture's error, or a pin or starch field that does not fit the mesh.
fn check_model(scene: &Scene, mut model: Model) -> Result<Model, String> {
    if let Some(png) = &scene.texture_png {
        if let Some(note) = model.texture_note.take() {
            return Err(format!("bad scene texture: {note}"));
        }
        // A mesh without texture coordinates does not use it, but a broken
        // texture is still a broken scene.
        if model.texture.is_none() {
            decode_image(&InputFile::new("texture.png", png.clone())).map_err(|e| format!("bad scene texture: {e}"))?;
        }
    }
    for (i, pin) in scene.pins.iter().enumerate() {
        pin.handle.validate(i, model.deformer.mesh()).map_err(|e| format!("bad scene pins: {e}"))?;
    }
    if let Some(p) = &scene.picture {
        model.picture = Some(PictureSource {
            file: InputFile::new(p.name.clone(), p.bytes.clone()),
            width: p.width,
            height: p.height,
            density: p.density,
            mask: p.mask.clone(),
            silhouette: None,
        });
    }
    let vertices = model.deformer.mesh().vertex_count();
    if !scene.stiffness.is_empty() && scene.stiffness.len() != vertices {
        return Err(format!("bad scene: starch has {} values for {vertices} vertices", scene.stiffness.len()));
    }
    Ok(model)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::Document;
    use arap::{Handle, PinTarget};

    /// The default figure with two pins, one moved, and three keys.
    fn scene_of_work() -> (Document, Scene) {
        let mut doc = Document::new(crate::model::default_model().unwrap());
        let (a, b) = (doc.rest()[0], doc.rest()[40]);
        doc.add_pin(Handle::Vertex(0), a);
        doc.add_pin(Handle::Point { triangle: 7, bary: [0.2, 0.3, 0.5] }, b + DVec2::new(0.3, -0.1));
        doc.pins[1].target = b + DVec2::new(0.25, 0.4);
        doc.update().unwrap();
        let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
        let mut timeline = Timeline::default();
        for (k, t) in [0.0, 0.75, 2.0].into_iter().enumerate() {
            let d = DVec2::new(0.1 * k as f64, -0.2 * k as f64);
            timeline.add_key(t, &pins, &[PinTarget::at(a), PinTarget::at(b + d)]).unwrap();
        }
        timeline.set_interpolation(Interpolation::Linear);
        timeline.set_fps(30.0);
        timeline.set_looping(false);
        timeline.set_time(0.5);
        let scene = Scene {
            mesh_name: doc.name.clone(),
            obj: arap::io::obj::write_obj(&doc.obj, doc.rest()),
            texture_png: None,
            pins: doc.pins.clone(),
            timeline,
            view: SceneView {
                wireframe: false,
                texture: true,
                pins: false,
                camera: Some((DVec2::new(0.5, -1.0), 123.5)),
            },
            mode: DeformMode::Normal,
            stiffness: Vec::new(),
            picture: None,
        };
        (doc, scene)
    }

    #[test]
    fn save_then_load_gives_the_same_work() {
        let (doc, scene) = scene_of_work();
        let json = scene.to_json();
        let file = InputFile::new("work.arap.json", json.into_bytes());
        let (model, loaded) = open(&file).unwrap();

        // Same pins, same keys, same settings.
        assert_eq!(loaded.pins.len(), 2);
        for (a, b) in loaded.pins.iter().zip(&doc.pins) {
            assert_eq!(a.handle, b.handle);
            assert_eq!(a.target, b.target);
        }
        assert_eq!(loaded.timeline.keys(), scene.timeline.keys());
        assert_eq!(loaded.timeline.pins(), scene.timeline.pins());
        assert_eq!(loaded.timeline.interpolation, Interpolation::Linear);
        assert_eq!(loaded.timeline.fps(), 30.0);
        assert!(!loaded.timeline.looping);
        assert_eq!(loaded.timeline.time(), 0.5);
        assert_eq!(loaded.view, scene.view);
        assert_eq!(loaded.mesh_name, "figure.obj");

        // Same vertices after solving.
        let mut again = Document::new(model);
        assert_eq!(again.rest(), doc.rest());
        assert_eq!(again.triangles(), doc.triangles());
        again.pins = loaded.pins.clone();
        again.handles_changed();
        again.update().unwrap();
        assert_eq!(again.positions, doc.positions);

        // And the saved text reads back to the same text.
        assert_eq!(loaded.to_json(), scene.to_json());
    }

    #[test]
    fn the_texture_travels_as_png() {
        let png = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/character.png")).unwrap();
        let picture = crate::model::picture_model(&InputFile::new("character.png", png.clone())).unwrap();
        let scene = Scene {
            mesh_name: picture.name.clone(),
            obj: arap::io::obj::write_obj(&picture.obj, picture.deformer.mesh().positions()),
            texture_png: Some(png),
            pins: Vec::new(),
            timeline: Timeline::default(),
            view: SceneView::default(),
            mode: DeformMode::Normal,
            stiffness: Vec::new(),
            picture: None,
        };
        let (model, loaded) = open(&InputFile::new("pic.arap.json", scene.to_json().into_bytes())).unwrap();
        assert_eq!(loaded.texture_png, scene.texture_png);
        let (texture, original) = (model.texture.unwrap(), picture.texture.unwrap());
        assert_eq!(texture.size, original.size);
        assert_eq!(texture.pixels, original.pixels);
        assert!(model.corner_uvs.is_some());
    }

    #[test]
    fn bad_scenes_are_readable_errors() {
        let (_, scene) = scene_of_work();
        let good: serde_json::Value = serde_json::from_str(&scene.to_json()).unwrap();
        let with = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut v = good.clone();
            edit(&mut v);
            let file = InputFile::new("bad.arap.json", v.to_string().into_bytes());
            open(&file).map(|_| ()).unwrap_err()
        };
        type Edit = Box<dyn Fn(&mut serde_json::Value)>;
        let cases: Vec<(&str, Edit)> = vec![
            ("no \"format\"", Box::new(|v| v["format"] = "obj".into())),
            ("newer editor", Box::new(|v| v["version"] = 2.into())),
            ("valid \"version\"", Box::new(|v| v["version"] = "one".into())),
            ("unknown field", Box::new(|v| v["extra"] = 1.into())),
            (
                "3 targets for 2 handles",
                Box::new(|v| {
                    if let Some(list) = v["animation"]["keyframes"][1]["positions"].as_array_mut() {
                        list.push(serde_json::json!([0, 0]));
                    }
                }),
            ),
            ("not after", Box::new(|v| v["animation"]["keyframes"][2]["time"] = 0.75.into())),
            ("fps", Box::new(|v| v["animation"]["fps"] = 0.into())),
            ("interpolation", Box::new(|v| v["animation"]["interpolation"] = "cubic".into())),
            ("pins", Box::new(|v| v["pins"][0]["vertex"] = 1_000_000.into())),
            ("pins", Box::new(|v| v["pins"][0] = serde_json::json!({"position": [0, 0]}))),
            ("base64", Box::new(|v| v["texture"] = serde_json::json!({"png_base64": "%%%"}))),
            ("texture", Box::new(|v| v["texture"] = serde_json::json!({"png_base64": "aGVsbG8="}))),
            ("zoom", Box::new(|v| v["view"]["zoom"] = (-1.0).into())),
            ("figure.obj", Box::new(|v| v["mesh"]["obj"] = "v 0 0 0\nf 1 2 3\n".into())),
            ("mode", Box::new(|v| v["mode"] = "stiff".into())),
            ("starch value", Box::new(|v| v["starch"] = serde_json::json!([0.5, 1.5]))),
            ("starch has 2 values", Box::new(|v| v["starch"] = serde_json::json!([0.5, 0.5]))),
            ("scale", Box::new(|v| v["pins"][1] = serde_json::json!({"vertex": 3, "kind": "bend", "scale": 0}))),
            ("kind", Box::new(|v| v["pins"][1]["kind"] = "starch".into())),
            (
                "key frame 1: the scale 0 of pin 1",
                Box::new(|v| v["animation"]["keyframes"][1]["scales"] = serde_json::json!([1, 0])),
            ),
            (
                "1 rotations for 2 pins",
                Box::new(|v| v["animation"]["keyframes"][0]["rotations"] = serde_json::json!([1])),
            ),
        ];
        for (needle, edit) in &cases {
            let e = with(edit.as_ref());
            assert!(e.contains(needle) && e.starts_with("bad.arap.json: "), "{needle:?} not in {e:?}");
        }
        assert!(open(&InputFile::new("x.json", b"{\"a\": ".to_vec())).unwrap_err().contains("invalid JSON"));
        assert!(open(&InputFile::new("x.json", vec![0xff, 0xfe])).unwrap_err().contains("UTF-8"));
    }

    #[test]
    fn kinds_turns_mode_and_starch_travel_in_the_scene() {
        let (mut doc, mut scene) = scene_of_work();
        doc.pins[0].kind = arap::PinKind::Advanced;
        (doc.pins[0].rotation, doc.pins[0].scale) = (0.75, 1.5);
        doc.pins[1].kind = arap::PinKind::Bend;
        doc.pins[1].rotation = -0.5;
        scene.pins = doc.pins.clone();
        scene.mode = DeformMode::Rigid;
        scene.stiffness = (0..doc.rest().len()).map(|v| if v % 3 == 0 { 0.25 } else { 0.0 }).collect();
        let json = scene.to_json();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["pins"][0]["kind"], "advanced");
        assert_eq!(v["pins"][1]["kind"], "bend");
        assert!(v["pins"][1].get("position").is_none(), "a bend pin has no position");
        assert_eq!(v["mode"], "rigid");
        let (model, loaded) = open(&InputFile::new("k.arap.json", json.into_bytes())).unwrap();
        assert_eq!(loaded.mode, DeformMode::Rigid);
        assert_eq!(loaded.stiffness, scene.stiffness);
        assert_eq!(loaded.pins[0], doc.pins[0]);
        let (a, b) = (&loaded.pins[1], &doc.pins[1]);
        assert_eq!((a.handle, a.kind, a.rotation, a.scale), (b.handle, b.kind, b.rotation, b.scale));
        // The bend pin stands on its point of the rest mesh until solved.
        let rest_point = b.handle.position(model.deformer.mesh(), model.deformer.mesh().positions()).unwrap();
        assert!(a.target.distance(rest_point) < 1e-12);
        // An old scene (no kinds, no mode): position pins, normal mode.
        let (_, old) = scene_of_work();
        let (_, reread) = open(&InputFile::new("o.arap.json", old.to_json().into_bytes())).unwrap();
        assert!(reread.pins.iter().all(|p| p.kind == arap::PinKind::Position && p.rotation == 0.0));
        assert_eq!(reread.mode, DeformMode::Normal);
        assert!(reread.stiffness.is_empty());
    }

    #[test]
    fn a_picture_scene_keeps_its_silhouette_corrections() {
        let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/drawing.jpg")).unwrap();
        let file = InputFile::new("drawing.jpg", bytes);
        let (w, h) = image::load_from_memory(&file.bytes).map(|i| (i.width(), i.height())).unwrap();
        let edit = |x: f64| arap::picture::MaskEdit::Cut {
            points: vec![DVec2::new(x, 0.0), DVec2::new(x, f64::from(h))],
            width: 3.0,
        };
        let mask = MaskSettings {
            background: arap::picture::Background::Remove,
            threshold: Some(0.2),
            edits: vec![
                edit(0.5 * f64::from(w)),
                arap::picture::MaskEdit::Add { points: vec![DVec2::new(10.0, 10.0)], radius: 6.0 },
            ],
        };
        let meshed = crate::picture::mesh_picture_file(&file, 24, &mask, true, &mut |_| true).unwrap();
        let cut_when_meshed = meshed.texture.clone().expect("asked for");
        let model = crate::model::model_from_picture(file.clone(), 24, mask.clone(), meshed).unwrap();
        let doc = Document::new(model);
        let scene = Scene {
            mesh_name: doc.name.clone(),
            obj: arap::io::obj::write_obj(&doc.obj, doc.rest()),
            texture_png: None,
            pins: Vec::new(),
            timeline: Timeline::default(),
            view: SceneView::default(),
            mode: DeformMode::Normal,
            stiffness: Vec::new(),
            picture: Some(ScenePicture {
                name: "drawing.jpg".into(),
                bytes: file.bytes.to_vec(),
                width: w,
                height: h,
                density: 24,
                mask: mask.clone(),
            }),
        };
        let json = scene.to_json();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["picture"]["mask"]["background"], "remove");
        assert_eq!(v["picture"]["mask"]["edits"][0]["kind"], "cut");
        let (model, loaded) = open(&InputFile::new("d.arap.json", json.into_bytes())).unwrap();
        assert_eq!(loaded.picture, scene.picture);
        let source = model.picture.clone().expect("a picture document again");
        assert_eq!((source.width, source.height, source.density), (w, h, 24));
        assert_eq!(source.mask, mask);
        assert!(source.silhouette.is_none(), "found again when the mask tool opens");
        // The scene does not store the picture twice: its texture is made
        // by the app's picture worker (a Retexture job) from the picture and
        // the saved settings, cut out of its paper as when it was meshed;
        // the mask tool gets the picture as it is.
        assert!(model.texture.is_none() && model.picture_texture.is_none());
        let again =
            crate::picture::mesh_picture_file(&source.file, source.density, &source.mask, true, &mut |_| true).unwrap();
        let texture = again.texture.as_ref().expect("asked for");
        assert_eq!(texture.size, [w as usize, h as usize]);
        assert!(texture.pixels == cut_when_meshed.pixels, "cut out with the scene's settings");
        assert!(texture.pixels.iter().any(|p| p.a() == 0), "paper cut away");
        let picture = arap::picture::decode_picture(&file.bytes).unwrap().into_rgba8();
        let whole = again.picture_texture.as_ref().expect("the picture as it is, for the mask tool");
        assert!(whole.pixels == eframe::egui::ColorImage::from_rgba_unmultiplied(whole.size, picture.as_raw()).pixels);
        // The same mesh, read back and meshed again from the saved settings.
        let mesh = model.deformer.mesh();
        for other in [mesh, &again.picture.mesh] {
            assert_eq!(other.triangles(), doc.triangles());
            let worst = other.positions().iter().zip(doc.rest()).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
            assert!(worst < 1e-5, "{worst}");
        }
        // Old scenes have no picture part and open as a mesh, as before.
        let (old, _) = scene_of_work();
        let (model, reread) = open(&InputFile::new("o.arap.json", scene_of_work().1.to_json().into_bytes())).unwrap();
        assert!(reread.picture.is_none() && model.picture.is_none() && old.picture.is_none());
        // A bad mask in the file is an error naming it.
        let bad = scene.to_json().replace("\"remove\"", "\"paper\"");
        let e = open(&InputFile::new("b.arap.json", bad.into_bytes())).unwrap_err();
        assert!(e.contains("bad scene picture"), "{e}");
    }

    #[test]
    fn a_minimal_scene_is_just_a_mesh() {
        let json = serde_json::json!({
            "format": "arap-scene", "version": 1,
            "mesh": { "name": "tri.obj", "obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" }
        });
        let (model, scene) = open(&InputFile::new("tri.arap.json", json.to_string().into_bytes())).unwrap();
        assert_eq!(model.deformer.mesh().vertex_count(), 3);
        assert!(scene.pins.is_empty() && scene.timeline.is_empty());
        assert_eq!(scene.view, SceneView::default());
    }

    #[test]
    fn keys_keep_their_rotations_scales_and_kinds_and_old_keys_read_unturned() {
        let (mut doc, mut scene) = scene_of_work();
        doc.pins[1].kind = arap::PinKind::Advanced;
        scene.pins = doc.pins.clone();
        let pins: Vec<arap::Pin> = doc.pins.iter().map(Pin::solver_pin).collect();
        let mut timeline = Timeline::default();
        let (a, b) = (doc.pins[0].target, doc.pins[1].target);
        for (k, t) in [0.0, 1.0].into_iter().enumerate() {
            let turn = PinTarget::at(b).with_rotation(4.0 * k as f64).with_scale(1.0 + k as f64);
            timeline.add_key(t, &pins, &[PinTarget::at(a), turn]).unwrap();
        }
        scene.timeline = timeline;
        let json = scene.to_json();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert!(v["animation"]["keyframes"][0].get("rotations").is_none(), "an unturned key writes none");
        assert_eq!(v["animation"]["keyframes"][1]["rotations"], serde_json::json!([0.0, 4.0]));
        assert_eq!(v["animation"]["keyframes"][1]["scales"], serde_json::json!([1.0, 2.0]));
        let (_, loaded) = open(&InputFile::new("t.arap.json", json.into_bytes())).unwrap();
        assert_eq!(loaded.timeline.keys(), scene.timeline.keys());
        assert_eq!(loaded.timeline.pins()[1].kind, arap::PinKind::Advanced);
        let mut out = Vec::new();
        let mut t = loaded.timeline.clone();
        t.set_time(1.0);
        assert!(t.targets_now(&mut out));
        assert_eq!((out[1].rotation, out[1].scale), (4.0, 2.0));
        assert_eq!(loaded.to_json(), scene.to_json());
        // Keys of an older scene (positions only) read unturned.
        let (_, old) = scene_of_work();
        let (_, reread) = open(&InputFile::new("o.arap.json", old.to_json().into_bytes())).unwrap();
        assert!(reread.timeline.keys().iter().all(|k| k.rotations.is_empty() && k.scales.is_empty()));
    }
}
