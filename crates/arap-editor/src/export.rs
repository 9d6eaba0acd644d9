//! Exporting the animation: every frame from the first key to the last is
//! solved and written into one file: an animated GIF, a ZIP of PNG or OBJ
//! frames (the `zip` crate's writer; OBJ text is deflated, PNGs are stored
//! as they are, already compressed), or a glTF binary (`.glb`,
//! [`arap::io::gltf`]: the rest mesh with its picture and one morph target
//! per frame, for Blender, three.js and game engines). The work is done a few frames
//! at a time ([`Export::step`]) so that the UI stays live, shows progress
//! and can cancel, on the web too (no threads). No egui here.

use std::io::{Cursor, Write as _};

use arap::animation::{Animation, Interpolation};
use arap::io::gltf::GltfWriter;
use arap::io::obj::{ObjMesh, write_obj};
use arap::picture::{GifWriter, TexturedMesh, View, encode_png};
use arap::{DVec2, PinTarget};
use image::RgbaImage;
use web_time::{Duration, Instant};
use zip::CompressionMethod;
use zip::write::{SimpleFileOptions, ZipWriter};

/// What to export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ExportKind {
    /// An animated GIF (looping).
    Gif,
    /// A ZIP of `frame_0000.png`, ...
    PngFrames,
    /// A ZIP of `frame_0000.obj`, ...
    ObjFrames,
    /// A glTF binary: the mesh, its texture and one morph target per frame.
    Gltf,
}

impl ExportKind {
    pub fn label(self) -> &'static str {
        match self {
            Self::Gif => "GIF",
            Self::PngFrames => "PNG frames",
            Self::ObjFrames => "OBJ frames",
            Self::Gltf => "glTF (.glb)",
        }
    }

    fn file_name(self, stem: &str) -> String {
        match self {
            Self::Gif => format!("{stem}.gif"),
            Self::PngFrames => format!("{stem}-png-frames.zip"),
            Self::ObjFrames => format!("{stem}-obj-frames.zip"),
            Self::Gltf => format!("{stem}.glb"),
        }
    }

    /// Whether frames are drawn (and so need a [`Drawing`]).
    pub fn draws(self) -> bool {
        matches!(self, Self::Gif | Self::PngFrames)
    }
}

/// The default size of drawn frames, in pixels.
pub(crate) const DEFAULT_FRAME_SIZE: [u32; 2] = [512, 512];
/// The largest side of a drawn frame.
pub(crate) const MAX_FRAME_SIDE: u32 = 4096;

/// How frames are drawn: the mesh, its texture and the part of the plane shown.
#[derive(Clone, Debug)]
pub(crate) struct Drawing {
    pub mesh: TexturedMesh,
    pub texture: RgbaImage,
    pub view: View,
    pub width: u32,
    pub height: u32,
}

impl Drawing {
    /// A drawing of a mesh whose triangle `t` has texture coordinates
    /// `corner_uvs[t]` (u right, v up) into `texture`.
    ///
    /// # Errors
    /// When the counts disagree or the size is 0 or above [`MAX_FRAME_SIDE`].
    pub fn new(
        vertex_count: usize,
        triangles: &[[u32; 3]],
        corner_uvs: &[[DVec2; 3]],
        texture: RgbaImage,
        view: View,
        size: [u32; 2],
    ) -> Result<Self, String> {
        let [width, height] = size;
        if width == 0 || height == 0 || width > MAX_FRAME_SIDE || height > MAX_FRAME_SIDE {
            return Err(format!("frames of {width} x {height} pixels: each side must be 1 to {MAX_FRAME_SIDE}"));
        }
        let texcoords: Vec<DVec2> = corner_uvs.iter().flatten().copied().collect();
        let corners: Vec<[u32; 3]> = (0..corner_uvs.len() as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let mesh = TexturedMesh::new(vertex_count, triangles, &texcoords, Some(&corners)).map_err(|e| e.to_string())?;
        Ok(Self { mesh, texture, view, width, height })
    }

    /// A drawing in one flat colour (for meshes without a texture).
    ///
    /// # Errors
    /// As [`Drawing::new`].
    pub fn flat(
        vertex_count: usize,
        triangles: &[[u32; 3]],
        colour: [u8; 4],
        view: View,
        size: [u32; 2],
    ) -> Result<Self, String> {
        let uvs = vec![[DVec2::splat(0.5); 3]; triangles.len()];
        Self::new(vertex_count, triangles, &uvs, RgbaImage::from_pixel(1, 1, image::Rgba(colour)), view, size)
    }

    fn draw(&self, positions: &[DVec2]) -> Result<RgbaImage, String> {
        arap::picture::render_textured(&self.mesh, positions, &self.texture, self.width, self.height, &self.view)
            .map_err(|e| e.to_string())
    }
}

enum Output {
    Gif(GifWriter<Vec<u8>>),
    /// Boxed: the zip crate's writer is some hundred bytes.
    Zip(Box<ZipWriter<Cursor<Vec<u8>>>>),
    Gltf(Box<GltfWriter>),
}

/// Adds `bytes` to `zip` as `name`, deflated or stored.
fn add_to_zip(zip: &mut ZipWriter<Cursor<Vec<u8>>>, name: &str, bytes: &[u8], deflate: bool) -> Result<(), String> {
    let method = if deflate { CompressionMethod::Deflated } else { CompressionMethod::Stored };
    // No `time` feature: every entry is dated 1980-01-01, so the same
    // animation gives the same archive.
    let options = SimpleFileOptions::default().compression_method(method);
    zip.start_file(name, options).map_err(|e| format!("ZIP: {e}"))?;
    zip.write_all(bytes).map_err(|e| format!("ZIP: {e}"))
}

/// An export under way.
pub(crate) struct Export {
    kind: ExportKind,
    name: String,
    animation: Animation,
    interpolation: Interpolation,
    times: Vec<f64>,
    next: usize,
    drawing: Option<Drawing>,
    obj: Option<ObjMesh>,
    output: Option<Output>,
    targets: Vec<PinTarget>,
    positions: Vec<DVec2>,
    started: Instant,
}

impl std::fmt::Debug for Export {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Export").field("kind", &self.kind).field("progress", &self.progress()).finish_non_exhaustive()
    }
}

/// Poses the mesh: the pins' targets (positions, rotations, scales) in, the
/// vertex positions out.
pub(crate) type SolveFn<'a> = dyn FnMut(&[PinTarget], &mut Vec<DVec2>) -> Result<(), String> + 'a;

/// What [`Export::step`] reached.
#[derive(Debug)]
pub(crate) enum Step {
    /// More frames to go.
    Running,
    /// Finished: the file's name and contents.
    Done { name: String, bytes: Vec<u8>, frames: usize, seconds: f64 },
}

impl Export {
    /// Prepares the export of `animation` at `fps` as `kind`, named after
    /// `stem`. Drawn kinds need `drawing`; OBJ frames need `obj` (the
    /// mesh's file, to write each frame with its faces and `vt`); glTF
    /// needs `gltf`, the writer made for the mesh (see [`Export::gltf`]).
    ///
    /// # Errors
    /// A readable message: no drawing, mesh or writer for the kind, a bad
    /// frame rate, or more than [`arap::animation::MAX_FRAMES`] frames.
    pub fn new(
        kind: ExportKind,
        stem: &str,
        animation: Animation,
        interpolation: Interpolation,
        fps: f64,
        drawing: Option<Drawing>,
        obj: Option<ObjMesh>,
    ) -> Result<Self, String> {
        Self::with_writer(kind, stem, animation, interpolation, fps, drawing, obj, None)
    }

    /// Prepares a glTF export of `animation` at `fps` into `writer` (made
    /// for the mesh at the same frame rate, textured or not).
    ///
    /// # Errors
    /// As [`Export::new`].
    pub fn gltf(
        stem: &str,
        animation: Animation,
        interpolation: Interpolation,
        fps: f64,
        writer: GltfWriter,
    ) -> Result<Self, String> {
        Self::with_writer(ExportKind::Gltf, stem, animation, interpolation, fps, None, None, Some(writer))
    }

    #[allow(clippy::too_many_arguments)] // the two public constructors above name what each kind needs
    fn with_writer(
        kind: ExportKind,
        stem: &str,
        animation: Animation,
        interpolation: Interpolation,
        fps: f64,
        drawing: Option<Drawing>,
        obj: Option<ObjMesh>,
        gltf: Option<GltfWriter>,
    ) -> Result<Self, String> {
        let times = animation.frame_times(fps).map_err(|e| e.to_string())?;
        if kind.draws() && drawing.is_none() {
            return Err(format!("{} export needs a picture to draw", kind.label()));
        }
        if kind == ExportKind::ObjFrames && obj.is_none() {
            return Err("OBJ frames need the mesh".into());
        }
        let output = match kind {
            ExportKind::Gif => Output::Gif(GifWriter::new(Vec::new(), fps).map_err(|e| e.to_string())?),
            ExportKind::PngFrames | ExportKind::ObjFrames => {
                Output::Zip(Box::new(ZipWriter::new(Cursor::new(Vec::new()))))
            }
            ExportKind::Gltf => Output::Gltf(Box::new(gltf.ok_or("a glTF export needs its writer")?)),
        };
        let stem = if stem.is_empty() { "animation" } else { stem };
        Ok(Self {
            kind,
            name: kind.file_name(stem),
            animation,
            interpolation,
            times,
            next: 0,
            drawing,
            obj,
            output: Some(output),
            targets: Vec::new(),
            positions: Vec::new(),
            started: Instant::now(),
        })
    }

    pub fn kind(&self) -> ExportKind {
        self.kind
    }

    /// The pins the frames are solved for, with their kinds.
    pub fn pins(&self) -> &[arap::Pin] {
        self.animation.pins()
    }

    /// `(frames done, frames in all)`.
    pub fn progress(&self) -> (usize, usize) {
        (self.next, self.times.len())
    }

    /// Solves and writes frames until `budget` has passed (at least one
    /// frame). `solve(targets, out)` poses the mesh for the animation's
    /// pins ([`Export::pins`]).
    ///
    /// # Errors
    /// The solver's or encoder's message; the export is then over.
    pub fn step(&mut self, budget: Duration, solve: &mut SolveFn<'_>) -> Result<Step, String> {
        let start = Instant::now();
        while self.next < self.times.len() {
            let k = self.next;
            self.animation.pin_targets_at(self.times[k], self.interpolation, &mut self.targets);
            solve(&self.targets, &mut self.positions)?;
            self.write_frame(k)?;
            self.next += 1;
            if start.elapsed() >= budget {
                break;
            }
        }
        if self.next < self.times.len() {
            return Ok(Step::Running);
        }
        let bytes = match self.output.take() {
            Some(Output::Gif(gif)) => gif.finish().map_err(|e| e.to_string())?,
            Some(Output::Zip(zip)) => zip.finish().map_err(|e| format!("ZIP: {e}"))?.into_inner(),
            Some(Output::Gltf(gltf)) => gltf.finish().map_err(|e| format!("glTF: {e}"))?,
            None => return Err("the export has already finished".into()),
        };
        Ok(Step::Done {
            name: self.name.clone(),
            bytes,
            frames: self.times.len(),
            seconds: self.started.elapsed().as_secs_f64(),
        })
    }

    fn write_frame(&mut self, k: usize) -> Result<(), String> {
        let error = |e: arap::Error| e.to_string();
        match (self.kind, self.output.as_mut()) {
            (ExportKind::Gif, Some(Output::Gif(gif))) => {
                let frame = self.drawing.as_ref().ok_or("no drawing")?.draw(&self.positions)?;
                gif.add_frame(frame).map_err(error)
            }
            (ExportKind::PngFrames, Some(Output::Zip(zip))) => {
                let frame = self.drawing.as_ref().ok_or("no drawing")?.draw(&self.positions)?;
                add_to_zip(zip, &format!("frame_{k:04}.png"), &encode_png(&frame).map_err(error)?, false)
            }
            (ExportKind::ObjFrames, Some(Output::Zip(zip))) => {
                let obj = self.obj.as_ref().ok_or("no mesh")?;
                add_to_zip(zip, &format!("frame_{k:04}.obj"), write_obj(obj, &self.positions).as_bytes(), true)
            }
            (ExportKind::Gltf, Some(Output::Gltf(gltf))) => {
                gltf.add_frame(&self.positions).map_err(|e| format!("glTF: {e}"))
            }
            _ => Err("the export has already finished".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arap::animation::KeyFrame;
    use arap::{DeformOptions, Deformer, Handle, Pin};

    /// A 2 x 1 bar and an animation of its right end going up.
    fn setup() -> (ObjMesh, Deformer, Animation) {
        let mesh = arap::shapes::bar(2.0, 1.0, 8, 4).unwrap();
        let right = (0..mesh.vertex_count()).max_by(|&a, &b| mesh.positions()[a].x.total_cmp(&mesh.positions()[b].x));
        let (left, right) = (0u32, right.unwrap() as u32);
        let (p0, p1) = (mesh.positions()[0], mesh.positions()[right as usize]);
        let obj = ObjMesh::from_mesh(mesh.clone(), None).unwrap();
        let mut deformer = Deformer::new(mesh, DeformOptions::default()).unwrap();
        let handles = vec![Handle::Vertex(left), Handle::Vertex(right)];
        deformer.set_handles(&handles).unwrap();
        let keys = vec![KeyFrame::new(0.0, vec![p0, p1]), KeyFrame::new(1.0, vec![p0, p1 + DVec2::new(0.0, 1.0)])];
        (obj, deformer, Animation::new(handles, keys).unwrap())
    }

    fn run(export: &mut Export, deformer: &mut Deformer) -> (String, Vec<u8>, usize) {
        let mut solve =
            |t: &[PinTarget], out: &mut Vec<DVec2>| deformer.solve_pins_into(t, out).map_err(|e| e.to_string());
        let mut steps = 0;
        loop {
            steps += 1;
            match export.step(Duration::ZERO, &mut solve).unwrap() {
                Step::Running => {}
                Step::Done { name, bytes, frames, .. } => {
                    assert_eq!(steps, frames, "one frame per step with no time budget");
                    return (name, bytes, frames);
                }
            }
        }
    }

    /// The archive's files in order: name, compression and contents.
    fn unzip(bytes: &[u8]) -> Vec<(String, CompressionMethod, Vec<u8>)> {
        use std::io::Read as _;
        let mut archive = zip::ZipArchive::new(Cursor::new(bytes)).expect("a readable ZIP");
        (0..archive.len())
            .map(|i| {
                let mut file = archive.by_index(i).unwrap();
                let mut contents = Vec::new();
                file.read_to_end(&mut contents).unwrap();
                (file.name().unwrap().into_owned(), file.compression(), contents)
            })
            .collect()
    }

    #[test]
    fn obj_frames_are_the_solved_poses() {
        let (obj, mut deformer, animation) = setup();
        let mut export = Export::new(
            ExportKind::ObjFrames,
            "bar",
            animation.clone(),
            Interpolation::Linear,
            10.0,
            None,
            Some(obj.clone()),
        )
        .unwrap();
        assert_eq!(export.progress(), (0, 11));
        let (name, zip, frames) = run(&mut export, &mut deformer);
        assert_eq!(name, "bar-obj-frames.zip");
        assert_eq!(frames, 11);
        let files = unzip(&zip);
        let names: Vec<&str> = files.iter().map(|(n, _, _)| n.as_str()).collect();
        let want: Vec<String> = (0..11).map(|k| format!("frame_{k:04}.obj")).collect();
        assert_eq!(names, want);
        assert!(files.iter().all(|(_, method, _)| *method == CompressionMethod::Deflated));
        // Each frame is the pose at its time: the first and last keys' poses
        // at the ends, written as the mesh's OBJ.
        for (k, key) in [(0, 0), (10, 1)] {
            let pose = deformer.solve(&animation.keys()[key].targets).unwrap();
            assert_eq!(files[k].2, write_obj(&obj, &pose).into_bytes(), "frame {k}");
        }
        // The same export again gives the very same archive (entries are dated 1980).
        let mut again =
            Export::new(ExportKind::ObjFrames, "bar", animation, Interpolation::Linear, 10.0, None, Some(obj)).unwrap();
        assert_eq!(run(&mut again, &mut deformer).1, zip);
    }

    #[test]
    fn png_frames_are_stored_pictures_of_the_frame_size() {
        let (_, mut deformer, animation) = setup();
        let view = View::fit(DVec2::new(-0.5, -0.5), DVec2::new(2.5, 2.5), 40, 30);
        let tris = deformer.mesh().triangles().to_vec();
        let drawing =
            Drawing::flat(deformer.mesh().vertex_count(), &tris, [200, 100, 50, 255], view, [40, 30]).unwrap();
        let mut export =
            Export::new(ExportKind::PngFrames, "bar", animation, Interpolation::Linear, 4.0, Some(drawing), None)
                .unwrap();
        let (name, zip, frames) = run(&mut export, &mut deformer);
        assert_eq!((name.as_str(), frames), ("bar-png-frames.zip", 5));
        let files = unzip(&zip);
        assert_eq!(files.len(), 5);
        for (k, (name, method, png)) in files.iter().enumerate() {
            assert_eq!(name, &format!("frame_{k:04}.png"));
            assert_eq!(*method, CompressionMethod::Stored);
            let picture = image::load_from_memory(png).unwrap().into_rgba8();
            assert_eq!(picture.dimensions(), (40, 30));
            assert!(picture.pixels().filter(|p| p[3] > 128).count() > 50, "frame {k} shows the bar");
        }
        assert_ne!(files[0].2, files[4].2, "the bar moves");
    }

    #[test]
    fn gif_has_one_frame_per_time_step() {
        let (_, mut deformer, animation) = setup();
        let view = View::fit(DVec2::new(-0.5, -0.5), DVec2::new(2.5, 2.5), 64, 48);
        let tris = deformer.mesh().triangles().to_vec();
        let drawing =
            Drawing::flat(deformer.mesh().vertex_count(), &tris, [200, 100, 50, 255], view, [64, 48]).unwrap();
        let mut export =
            Export::new(ExportKind::Gif, "bar", animation, Interpolation::CatmullRom, 8.0, Some(drawing), None)
                .unwrap();
        let (name, gif, frames) = run(&mut export, &mut deformer);
        assert_eq!((name.as_str(), frames), ("bar.gif", 9));
        use image::AnimationDecoder as _;
        let decoded: Vec<_> = image::codecs::gif::GifDecoder::new(Cursor::new(gif))
            .unwrap()
            .into_frames()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(decoded.len(), 9);
        assert_eq!(decoded[0].buffer().dimensions(), (64, 48));
        // The bar is drawn (opaque pixels) and moves between first and last frame.
        let opaque = |f: &image::Frame| f.buffer().pixels().filter(|p| p[3] > 128).count();
        assert!(opaque(&decoded[0]) > 100);
        assert_ne!(decoded[0].buffer().as_raw(), decoded[8].buffer().as_raw());
    }

    /// The GLB's JSON and its binary chunk.
    fn read_glb(glb: &[u8]) -> (serde_json::Value, Vec<u8>) {
        assert_eq!(&glb[..4], b"glTF");
        let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
        assert_eq!(word(8), glb.len(), "the header states the file's length");
        let json_len = word(12);
        assert_eq!(&glb[16..20], b"JSON");
        let json = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
        let bin_at = 20 + json_len;
        assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
        (json, glb[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec())
    }

    /// The `VEC3` float accessor `index` of the document, as points.
    fn vec3s(json: &serde_json::Value, bin: &[u8], index: u64) -> Vec<[f32; 3]> {
        let accessor = &json["accessors"][index as usize];
        let view = &json["bufferViews"][accessor["bufferView"].as_u64().unwrap() as usize];
        let at = (view["byteOffset"].as_u64().unwrap_or(0) + accessor["byteOffset"].as_u64().unwrap_or(0)) as usize;
        let f = |i: usize| f32::from_le_bytes(bin[at + 4 * i..at + 4 * i + 4].try_into().unwrap());
        (0..accessor["count"].as_u64().unwrap() as usize).map(|v| [f(3 * v), f(3 * v + 1), f(3 * v + 2)]).collect()
    }

    #[test]
    fn gltf_has_the_mesh_and_a_morph_target_per_changing_frame_with_the_solved_poses() {
        let (_, mut deformer, animation) = setup();
        let mesh = deformer.mesh().clone();
        let writer = GltfWriter::new(&mesh, 10.0, &arap::io::gltf::GltfOptions::default()).unwrap();
        let mut export = Export::gltf("bar", animation.clone(), Interpolation::Linear, 10.0, writer).unwrap();
        assert_eq!(export.kind(), ExportKind::Gltf);
        let (name, glb, frames) = run(&mut export, &mut deformer);
        assert_eq!((name.as_str(), frames), ("bar.glb", 11));
        let (json, bin) = read_glb(&glb);
        let primitive = &json["meshes"][0]["primitives"][0];
        let rest = vec3s(&json, &bin, primitive["attributes"]["POSITION"].as_u64().unwrap());
        assert_eq!(rest.len(), mesh.vertex_count());
        let targets = primitive["targets"].as_array().unwrap();
        assert!(!targets.is_empty() && targets.len() <= frames, "{} morph targets", targets.len());
        let sampler = &json["animations"][0]["samplers"][0];
        let times = &json["accessors"][sampler["input"].as_u64().unwrap() as usize];
        assert_eq!(times["count"].as_u64(), Some(frames as u64), "one key of the weights per frame");
        // The last frame is the last key's pose: some target holds its displacement.
        let pose = deformer.solve(&animation.keys()[1].targets).unwrap();
        let matches = targets.iter().any(|t| {
            let moved = vec3s(&json, &bin, t["POSITION"].as_u64().unwrap());
            moved.iter().zip(&rest).zip(&pose).all(|((d, r), p)| {
                ((r[0] + d[0]) as f64 - p.x).abs() < 1e-5 && ((r[1] + d[1]) as f64 - p.y).abs() < 1e-5
            })
        });
        assert!(matches, "no morph target is the last key's pose");
        assert!(Export::new(ExportKind::Gltf, "x", animation, Interpolation::Linear, 10.0, None, None).is_err());
    }

    #[test]
    fn bad_requests_are_errors() {
        let (obj, deformer, animation) = setup();
        let tris = deformer.mesh().triangles().to_vec();
        let view = View::picture(4, 4);
        let n = deformer.mesh().vertex_count();
        assert!(Drawing::flat(n, &tris, [0; 4], view, [0, 10]).is_err());
        assert!(Drawing::flat(n, &tris, [0; 4], view, [10, MAX_FRAME_SIDE + 1]).is_err());
        assert!(Drawing::new(n, &tris, &[], RgbaImage::new(1, 1), view, [8, 8]).is_err());
        let a = || animation.clone();
        let i = Interpolation::Linear;
        assert!(Export::new(ExportKind::Gif, "x", a(), i, 10.0, None, None).unwrap_err().contains("picture"));
        assert!(Export::new(ExportKind::ObjFrames, "x", a(), i, 10.0, None, None).is_err());
        assert!(Export::new(ExportKind::ObjFrames, "x", a(), i, 0.0, None, Some(obj.clone())).is_err());
        // 1 s at 300 000 fps is more frames than an animation may have.
        let e = Export::new(ExportKind::ObjFrames, "x", a(), i, 300_000.0, None, Some(obj)).unwrap_err();
        assert!(e.contains("frames"), "{e}");
    }

    #[test]
    fn turning_pins_are_exported_turned() {
        let (obj, _, plain) = setup();
        // The right end's pin is an advanced pin that turns a quarter turn and grows.
        let pins = vec![Pin::position(plain.handles()[0]), Pin::advanced(plain.handles()[1])];
        let keys: Vec<KeyFrame> = plain
            .keys()
            .iter()
            .enumerate()
            .map(|(k, key)| {
                let turn = k as f64;
                KeyFrame::new(key.time, key.targets.clone()).with_turns(vec![0.0, 1.5 * turn], vec![1.0, 1.0 + turn])
            })
            .collect();
        let animation = Animation::with_pins(pins.clone(), keys).unwrap();
        let mut deformer = Deformer::new(obj.mesh.clone(), DeformOptions::default()).unwrap();
        deformer.set_pins(&pins).unwrap();
        let mut export = Export::new(
            ExportKind::ObjFrames,
            "bar",
            animation.clone(),
            Interpolation::Linear,
            4.0,
            None,
            Some(obj.clone()),
        )
        .unwrap();
        assert_eq!(export.pins(), pins.as_slice());
        let (_, zip, frames) = run(&mut export, &mut deformer);
        let files = unzip(&zip);
        let (mut targets, mut pose, mut unturned) = (Vec::new(), Vec::new(), Vec::new());
        for (k, time) in animation.frame_times(4.0).unwrap().into_iter().enumerate() {
            animation.pin_targets_at(time, Interpolation::Linear, &mut targets);
            deformer.solve_pins_into(&targets, &mut pose).unwrap();
            assert_eq!(files[k].2, write_obj(&obj, &pose).into_bytes(), "frame {k}");
            if k == frames - 1 {
                assert!((targets[1].rotation - 1.5).abs() < 1e-12 && (targets[1].scale - 2.0).abs() < 1e-12);
                let flat: Vec<PinTarget> = targets.iter().map(|t| PinTarget::at(t.position)).collect();
                deformer.solve_pins_into(&flat, &mut unturned).unwrap();
                let moved = pose.iter().zip(&unturned).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
                assert!(moved > 0.1, "the turn shows in the frame ({moved})");
            }
        }
    }
}
