//! `arap animate`: key frames in, one solved frame per time step out.

use std::path::Path;
use std::time::Instant;

use arap::animation::Interpolation;
use arap::io::gltf::{GltfOptions, GltfTexture, GltfWriter};
use arap::io::{keyframes, obj};
use arap::picture::{self, Bounds, Canvas, GifWriter, TexturedMesh};

use crate::{CanvasArgs, Failure, LoadedMesh, fail, read_file, read_text};

/// What `arap animate` was asked for.
pub(crate) struct AnimateArgs<'a> {
    pub mesh: &'a Path,
    pub keyframes: &'a Path,
    pub fps: f64,
    pub output_dir: &'a Path,
    pub texture: Option<&'a Path>,
    pub gif: Option<&'a Path>,
    pub canvas: CanvasArgs,
    pub gltf: Option<&'a Path>,
    pub handles: Option<&'a Path>,
    pub linear: bool,
    pub weld: bool,
    pub verbose: bool,
    pub options: &'a arap::DeformOptions,
    /// Whether `--mode` was given (it overrides the files' `mode`).
    pub mode_given: bool,
}

/// `arap animate MESH.obj --keyframes KEYS.json --fps F -o OUTDIR [--texture IMAGE --gif OUT.gif] [--fit] [--margin PX] [--gltf OUT.glb]`.
///
/// The drawn frames share one canvas (a GIF's frames have one size): the
/// picture's frame, grown by `--margin`, and with `--fit` to every frame's
/// deformed mesh (found by solving the frames once more beforehand). The
/// pins keep their kinds, and the frames turn and scale them as keyed. The
/// `overlap` list orders the triangles of the drawn frames and of the glTF;
/// the `starch` list stiffens the mesh. Both come from the key frames file,
/// or from `--handles` where its list is not empty; the mode is `--mode`,
/// else the key frames file's, else the `--handles` file's.
pub(crate) fn animate(args: &AnimateArgs<'_>) -> Result<(), Failure> {
    let start = Instant::now();
    if args.gif.is_some() && args.texture.is_none() {
        return Err(fail(args.gif.unwrap_or(args.mesh), "--gif needs --texture (the picture to draw the frames with)"));
    }
    let keys_file =
        keyframes::parse_keyframes_file(&read_text(args.keyframes)?).map_err(|e| fail(args.keyframes, e))?;
    let animation = &keys_file.animation;
    let times = animation.frame_times(args.fps).map_err(|e| fail(args.keyframes, e))?;
    let mut loaded = LoadedMesh::load(args.mesh, args.weld, args.options)?;
    let handles_file = match args.handles {
        Some(path) => {
            Some((path, arap::io::handles::parse_handles_file(&read_text(path)?).map_err(|e| fail(path, e))?))
        }
        None => None,
    };
    // Each list from `--handles` when it has one there, else from the key frames file.
    let pick = |list: fn(&arap::io::handles::HandlesFile) -> bool| match &handles_file {
        Some((path, file)) if list(file) => *path,
        _ => args.keyframes,
    };
    let (starch_path, overlap_path) = (pick(|f| !f.starch.is_empty()), pick(|f| !f.overlap.is_empty()));
    let starch = match &handles_file {
        Some((_, file)) if !file.starch.is_empty() => &file.starch,
        _ => &keys_file.starch,
    };
    let overlap = match &handles_file {
        Some((_, file)) if !file.overlap.is_empty() => &file.overlap,
        _ => &keys_file.overlap,
    };
    let order = crate::draw_order(&loaded.file.mesh, overlap).map_err(|e| fail(overlap_path, e))?;
    if !starch.is_empty() {
        loaded.set_starch(starch).map_err(|e| fail(starch_path, e))?;
    }
    let mode = keys_file.mode.or_else(|| handles_file.as_ref().and_then(|(_, file)| file.mode));
    if let (Some(mode), false) = (mode, args.mode_given) {
        loaded.set_mode(mode);
    }
    loaded.set_pins(animation.pins()).map_err(|e| fail(args.keyframes, e))?;
    let interpolation = if args.linear { Interpolation::Linear } else { Interpolation::CatmullRom };
    let mut targets = Vec::new();

    // The texture and its drawing setup, when frames are drawn.
    let drawing = match args.texture {
        Some(texture_path) => {
            let texture = picture::decode_image(&read_file(texture_path)?).map_err(|e| fail(texture_path, e))?;
            let Some(corners) = loaded.file.texcoord_triangles.as_deref() else {
                return Err(fail(
                    args.mesh,
                    "the mesh has no texture coordinates, so it cannot be drawn with --texture",
                ));
            };
            let mesh = &loaded.file.mesh;
            let textured =
                TexturedMesh::new(mesh.vertex_count(), mesh.triangles(), &loaded.file.texcoords, Some(corners))
                    .and_then(|t| t.with_draw_order(&order))
                    .map_err(|e| fail(args.mesh, e))?;
            let (width, height) = texture.dimensions();
            let options = args.canvas.options();
            let mut deformed = None;
            if options.fit {
                for &time in &times {
                    animation.pin_targets_at(time, interpolation, &mut targets);
                    let positions = loaded.solve_pins(&targets).map_err(|e| fail(args.keyframes, e))?;
                    deformed = match (deformed, Bounds::of(&positions)) {
                        (Some(a), Some(b)) => Some(Bounds::union(a, b)),
                        (a, b) => a.or(b),
                    };
                }
            }
            let canvas = Canvas::new(width, height, &options, deformed).map_err(|e| fail(args.mesh, e))?;
            Some((texture, textured, canvas))
        }
        None => None,
    };

    std::fs::create_dir_all(args.output_dir).map_err(|e| fail(args.output_dir, e))?;
    let mut gif = match args.gif {
        Some(path) => {
            let file = std::fs::File::create(path).map_err(|e| fail(path, e))?;
            Some((path, GifWriter::new(std::io::BufWriter::new(file), args.fps).map_err(|e| fail(path, e))?))
        }
        None => None,
    };

    let mut gltf = match args.gltf {
        Some(path) => {
            let texture = drawing.as_ref().map(|(texture, ..)| texture);
            let writer = gltf_writer(&loaded, texture, &order, args.fps, path)?;
            // Created now so that an unwritable path fails before the frames are solved.
            let file = std::fs::File::create(path).map_err(|e| fail(path, e))?;
            Some((path, writer, file))
        }
        None => None,
    };
    for (k, &time) in times.iter().enumerate() {
        animation.pin_targets_at(time, interpolation, &mut targets);
        let positions = loaded.solve_pins(&targets).map_err(|e| fail(args.keyframes, e))?;
        let name = args.output_dir.join(format!("frame_{k:04}.obj"));
        std::fs::write(&name, obj::write_obj(&loaded.file, &positions)).map_err(|e| fail(&name, e))?;
        if let Some((texture, textured, canvas)) = &drawing {
            let frame =
                picture::render_textured(textured, &positions, texture, canvas.width, canvas.height, &canvas.view)
                    .map_err(|e| fail(args.mesh, e))?;
            let name = args.output_dir.join(format!("frame_{k:04}.png"));
            frame.save_with_format(&name, image::ImageFormat::Png).map_err(|e| fail(&name, e))?;
            if let Some((path, writer)) = &mut gif {
                writer.add_frame(frame).map_err(|e| fail(path, e))?;
            }
        }
        if let Some((path, writer, _)) = &mut gltf {
            writer.add_frame(&positions).map_err(|e| fail(path, e))?;
        }
        if args.verbose && (k % 10 == 0 || k + 1 == times.len()) {
            eprintln!("arap: frame {} of {} (t = {time:.3} s)", k + 1, times.len());
        }
    }
    if let Some((path, writer)) = gif {
        use std::io::Write as _;
        let mut out = writer.finish().map_err(|e| fail(path, e))?;
        out.flush().map_err(|e| fail(path, e))?;
    }
    if let Some((path, writer, mut file)) = gltf {
        use std::io::Write as _;
        let (frames, targets) = (writer.frame_count(), writer.target_count());
        let glb = writer.finish().map_err(|e| fail(path, e))?;
        file.write_all(&glb).map_err(|e| fail(path, e))?;
        if args.verbose {
            eprintln!(
                "arap: {}: {frames} frames as {targets} morph targets, {:.2} MB",
                path.display(),
                glb.len() as f64 / 1e6
            );
        }
    }
    if args.verbose {
        eprintln!(
            "arap: {} frames of {} vertices in {:.1} ms",
            times.len(),
            loaded.file.mesh.vertex_count(),
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

/// The glTF writer for the loaded mesh, textured with the picture the frames
/// are drawn with (so both show the same pixels), its triangles in the
/// drawing `order` (viewers draw a primitive's triangles in order; the
/// vertices, and so the morph targets, keep theirs).
fn gltf_writer(
    loaded: &LoadedMesh,
    texture: Option<&image::RgbaImage>,
    order: &[u32],
    fps: f64,
    path: &Path,
) -> Result<GltfWriter, Failure> {
    let file = &loaded.file;
    let triangles: Vec<[u32; 3]> = order.iter().map(|&t| file.mesh.triangles()[t as usize]).collect();
    let mesh = arap::Mesh::new(file.mesh.positions().to_vec(), triangles).map_err(|e| fail(path, e))?;
    let corners: Option<Vec<[u32; 3]>> =
        file.texcoord_triangles.as_ref().map(|c| order.iter().map(|&t| c[t as usize]).collect());
    let options = GltfOptions::default()
        .with_name(path.file_stem().map_or_else(|| "arap".into(), |stem| stem.to_string_lossy().into_owned()));
    match texture {
        Some(texture) => {
            let texture = GltfTexture::from_rgba(texture).map_err(|e| fail(path, e))?;
            GltfWriter::textured(&mesh, &file.texcoords, corners.as_deref(), texture, fps, &options)
        }
        None => GltfWriter::new(&mesh, fps, &options),
    }
    .map_err(|e| fail(path, e))
}
