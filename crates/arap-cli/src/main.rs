//! The `arap` command: batch as-rigid-as-possible deformation.
//!
//! Every command exits 0 on success; on bad input it prints one line,
//! `arap: FILE: problem`, on stderr and exits 1 (for bad usage, one line
//! `arap: error: ...` and exit code 2).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use arap::io::{handles, obj};
use arap::{DVec2, DeformMode, DeformOptions, Deformer, Handle, Pin, PinTarget, Threads, repair};
use clap::{Parser, Subcommand, ValueEnum};

mod animate;
mod picture;

/// Files larger than this are refused before reading (a 4-million-vertex
/// OBJ, the solver's limit, is well under it).
const MAX_FILE_BYTES: u64 = 1 << 30;

#[derive(Parser)]
#[command(name = "arap", version, about = "As-rigid-as-possible deformation of 2D meshes", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Threads a deformation frame may use (0, the default: as many as the
    /// machine has, up to 4; only meshes of some 20 000 vertices and more are shared out).
    #[arg(long, global = true, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=256))]
    threads: u16,
    /// What a deformation computes: `distort` (similarity step alone: parts
    /// may grow and shrink), `normal` (the default: the two steps) or `rigid`
    /// (the two steps, then iterations that lower the distortion further).
    /// Overrides a handles file's `mode`.
    #[arg(long, global = true, value_parser = parse_mode)]
    mode: Option<DeformMode>,
}

/// A `--mode` value.
fn parse_mode(name: &str) -> Result<DeformMode, String> {
    DeformMode::from_name(name).ok_or_else(|| format!("unknown mode {name:?} (use distort, normal or rigid)"))
}

#[derive(Subcommand)]
enum Command {
    /// Deform a mesh so that its handles reach their target positions.
    Deform {
        /// The rest mesh (Wavefront OBJ, flat in z).
        mesh: PathBuf,
        /// The handles file (JSON: vertex or triangle + bary, kind, target position, rotation, scale; and a mode).
        #[arg(long)]
        handles: PathBuf,
        /// Where to write the deformed mesh (OBJ, same vertices and faces).
        #[arg(short, long)]
        output: PathBuf,
        /// Keep coincident vertices of separate pieces apart (by default they
        /// are welded, which repairs "triangle soup" exports).
        #[arg(long)]
        no_weld: bool,
        /// Also write a JSON report of the result: inverted triangles, the
        /// largest distortion, the mean area change and the ARAP energy.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Print timings to stderr.
        #[arg(short, long)]
        verbose: bool,
    },
    /// Mesh a picture's silhouette (its opaque region, or the character on
    /// its plain or paper background), with texture coordinates.
    MeshImage {
        /// The picture (PNG, JPEG or GIF; EXIF orientation and ICC colours honoured).
        image: PathBuf,
        /// About this many triangle edges across the picture's longer side (default 40).
        #[arg(long)]
        density: Option<u32>,
        /// What to do with an opaque picture's background: `remove` finds the
        /// character on it, `keep` meshes the whole picture, `auto` removes a
        /// near-uniform background and keeps anything else. Pictures with
        /// transparency use their alpha (except with `keep`).
        #[arg(long, value_enum, default_value_t = BackgroundArg::Auto)]
        background: BackgroundArg,
        /// How different from the background a pixel must be to be part of
        /// the drawing, 0 to 1 (default: automatic); for a picture with
        /// alpha, the alpha threshold (default 0.5).
        #[arg(long)]
        threshold: Option<f32>,
        /// Where to write the mesh (OBJ with `vt`; pixel units, y up).
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the mesh's texture (PNG with alpha): the picture, cut
        /// out of its paper when the background was removed (no paper
        /// fringe along the outline), for `arap render --texture` and other
        /// tools.
        #[arg(long, value_name = "PNG")]
        texture_out: Option<PathBuf>,
        /// Print timings to stderr.
        #[arg(short, long)]
        verbose: bool,
    },
    /// Play key frames: write one deformed OBJ per frame (and PNGs and a GIF with --texture).
    Animate {
        /// The rest mesh (OBJ; with `vt` for --texture).
        mesh: PathBuf,
        /// The key frames file (JSON: times and handle targets).
        #[arg(long)]
        keyframes: PathBuf,
        /// Frames per second.
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        /// The folder for `frame_0000.obj`, ... (created if missing).
        #[arg(short, long)]
        output: PathBuf,
        /// Also draw each frame with this picture as `frame_0000.png`, ...
        #[arg(long)]
        texture: Option<PathBuf>,
        /// Also write an animated GIF of the drawn frames (needs --texture).
        #[arg(long)]
        gif: Option<PathBuf>,
        #[command(flatten)]
        canvas: CanvasArgs,
        /// Also write the animation as one binary glTF 2.0 file (.glb): the
        /// rest mesh, the --texture picture, one morph target per frame.
        #[arg(long)]
        gltf: Option<PathBuf>,
        /// A handles file whose `overlap` and `starch` lists, where not empty,
        /// replace the key frames file's (the drawing order of the frames and
        /// the glTF's triangles; the stiffness), and whose `mode` applies when
        /// neither `--mode` nor the key frames file gives one; its handles
        /// are not used.
        #[arg(long)]
        handles: Option<PathBuf>,
        /// Move handles along straight lines between key frames (default: smooth curves).
        #[arg(long)]
        linear: bool,
        /// Keep coincident vertices of separate pieces apart.
        #[arg(long)]
        no_weld: bool,
        /// Print progress and timings to stderr.
        #[arg(short, long)]
        verbose: bool,
    },
    /// Draw a textured mesh (its `vt` into the texture) to a PNG with alpha.
    Render {
        /// The mesh (OBJ with `vt`), for example deformed by `arap deform`.
        mesh: PathBuf,
        /// The picture its texture coordinates refer to.
        #[arg(long)]
        texture: PathBuf,
        /// Where to write the PNG.
        #[arg(short, long)]
        output: PathBuf,
        /// Output width in pixels (default: the texture's).
        #[arg(long)]
        width: Option<u32>,
        /// Output height in pixels (default: the texture's).
        #[arg(long)]
        height: Option<u32>,
        #[command(flatten)]
        canvas: CanvasArgs,
        /// A handles file whose `overlap` list sets the drawing order (the
        /// rest of the file is not used).
        #[arg(long)]
        handles: Option<PathBuf>,
        /// Print timings to stderr.
        #[arg(short, long)]
        verbose: bool,
    },
}

/// `--background` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum BackgroundArg {
    Remove,
    Keep,
    Auto,
}

impl From<BackgroundArg> for arap::picture::Background {
    fn from(b: BackgroundArg) -> Self {
        match b {
            BackgroundArg::Remove => Self::Remove,
            BackgroundArg::Keep => Self::Keep,
            BackgroundArg::Auto => Self::Auto,
        }
    }
}

/// The canvas of drawn pictures (default: the picture's frame).
#[derive(clap::Args, Clone, Copy, Debug)]
pub(crate) struct CanvasArgs {
    /// Grow the canvas to fit the deformed picture, so nothing dragged
    /// beyond the picture's frame is cut off (whole pixels, same scale).
    #[arg(long)]
    pub fit: bool,
    /// Extra pixels around the picture's frame on every side.
    #[arg(long, value_name = "PX", default_value_t = 0.0)]
    pub margin: f64,
}

impl CanvasArgs {
    pub fn options(&self) -> arap::picture::CanvasOptions {
        arap::picture::CanvasOptions::default().with_fit(self.fit).with_margin_px(self.margin)
    }
}

/// An error for the user: the file it concerns and what is wrong.
pub(crate) struct Failure {
    file: PathBuf,
    message: String,
}

pub(crate) fn fail(file: &Path, message: impl ToString) -> Failure {
    Failure { file: file.to_owned(), message: message.to_string() }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line: clap's message and its hints, without the pointer to --help.
            let text = e.render().to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                .collect();
            eprintln!("arap: {}", lines.join("; "));
            return ExitCode::from(2);
        }
    };
    let threads = std::num::NonZeroUsize::new(usize::from(cli.threads)).map_or(Threads::Automatic, Threads::Count);
    let mut options = DeformOptions::default().with_threads(threads);
    if let Some(mode) = cli.mode {
        options = options.with_mode(mode);
    }
    let result = match cli.command {
        Command::Deform { mesh, handles, output, report, no_weld, verbose } => deform(&DeformArgs {
            mesh_path: &mesh,
            handles_path: &handles,
            output: &output,
            report: report.as_deref(),
            weld: !no_weld,
            verbose,
            options: &options,
            mode_given: cli.mode.is_some(),
        }),
        Command::Animate {
            mesh,
            keyframes,
            fps,
            output,
            texture,
            gif,
            canvas,
            gltf,
            handles,
            linear,
            no_weld,
            verbose,
        } => animate::animate(&animate::AnimateArgs {
            mesh: &mesh,
            keyframes: &keyframes,
            fps,
            output_dir: &output,
            texture: texture.as_deref(),
            gif: gif.as_deref(),
            canvas,
            gltf: gltf.as_deref(),
            handles: handles.as_deref(),
            linear,
            weld: !no_weld,
            verbose,
            options: &options,
            mode_given: cli.mode.is_some(),
        }),
        Command::MeshImage { image, density, background, threshold, output, texture_out, verbose } => {
            picture::mesh_image(&picture::MeshImageArgs {
                image: &image,
                density,
                background: background.into(),
                threshold,
                output: &output,
                texture_out: texture_out.as_deref(),
                verbose,
            })
        }
        Command::Render { mesh, texture, output, width, height, canvas, handles, verbose } => {
            picture::render(&mesh, &texture, &output, (width, height), canvas, handles.as_deref(), verbose)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure { file, message }) => {
            // One line, whatever the message contains.
            let message = message.replace('\n', " ");
            eprintln!("arap: {}: {message}", file.display());
            ExitCode::FAILURE
        }
    }
}

pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, Failure> {
    let size = std::fs::metadata(path).map_err(|e| fail(path, e))?.len();
    if size > MAX_FILE_BYTES {
        return Err(fail(path, format!("file is {size} bytes, more than the limit of {MAX_FILE_BYTES}")));
    }
    std::fs::read(path).map_err(|e| fail(path, e))
}

/// A warning on stderr, in the same one-line form as errors.
fn warn(file: &Path, message: impl std::fmt::Display) {
    eprintln!("arap: {}: warning: {message}", file.display());
}

/// A file that must be UTF-8 text.
pub(crate) fn read_text(path: &Path) -> Result<String, Failure> {
    String::from_utf8(read_file(path)?).map_err(|_| fail(path, "not a text file (invalid UTF-8)"))
}

/// A mesh read for deformation: the file as read, the welded mesh the solver
/// works on (with warnings for the repairs), and its deformer.
pub(crate) struct LoadedMesh {
    pub file: obj::ObjMesh,
    welded: repair::Welded,
    deformer: Deformer,
}

impl LoadedMesh {
    /// Reads `path`, welds triangle soup unless `weld` is false, and
    /// precomputes the deformer.
    pub fn load(path: &Path, weld: bool, options: &DeformOptions) -> Result<Self, Failure> {
        let file = obj::read_obj(&read_file(path)?).map_err(|e| fail(path, e))?;
        let unused = file.mesh.unused_vertex_count();
        if unused > 0 {
            warn(
                path,
                format!("{unused} vertices are used by no face; they keep their positions unless a handle is on them"),
            );
        }
        let welded = if weld {
            repair::weld(file.mesh.positions().to_vec(), file.mesh.triangles().to_vec()).map_err(|e| fail(path, e))?
        } else {
            repair::Welded::identity(file.mesh.clone())
        };
        if welded.merged > 0 {
            warn(
                path,
                format!(
                    "welded {} duplicate vertices that joined separate pieces (--no-weld keeps them apart)",
                    welded.merged
                ),
            );
        }
        let deformer = Deformer::new(welded.mesh.clone(), options.clone()).map_err(|e| fail(path, e))?;
        Ok(Self { file, welded, deformer })
    }

    /// Sets pins given in the file's vertex numbering.
    pub fn set_pins(&mut self, pins: &[Pin]) -> Result<(), arap::Error> {
        for (i, pin) in pins.iter().enumerate() {
            // Against the mesh as given, so that messages use the file's numbering.
            pin.handle.validate(i, &self.file.mesh)?;
        }
        let mapped: Vec<Pin> = pins.iter().map(|&p| Pin { handle: self.welded.map_handle(p.handle), ..p }).collect();
        self.deformer.set_pins(&mapped)
    }

    /// Sets the stiffness painted by starch pins given in the file's vertex
    /// numbering (welded vertices take the largest of their copies').
    pub fn set_starch(&mut self, starch: &[arap::StarchPin]) -> Result<(), arap::Error> {
        let field = arap::starch_field(&self.file.mesh, starch)?;
        let mut welded = vec![0.0f64; self.welded.mesh.vertex_count()];
        for (v, &s) in field.iter().enumerate() {
            if let Handle::Vertex(w) = self.welded.map_handle(Handle::Vertex(v as u32)) {
                welded[w as usize] = welded[w as usize].max(s);
            }
        }
        self.deformer.set_stiffness(&welded)
    }

    /// Sets the mode of the solves that follow.
    pub fn set_mode(&mut self, mode: DeformMode) {
        self.deformer.set_mode(mode);
    }

    /// Deformed positions of the file's vertices for full pin targets.
    pub fn solve_pins(&mut self, targets: &[PinTarget]) -> Result<Vec<DVec2>, arap::Error> {
        let mut out = Vec::new();
        self.deformer.solve_pins_into(targets, &mut out)?;
        Ok(self.welded.expand(&out))
    }
}

/// What `arap deform` was asked.
struct DeformArgs<'a> {
    mesh_path: &'a Path,
    handles_path: &'a Path,
    output: &'a Path,
    report: Option<&'a Path>,
    weld: bool,
    verbose: bool,
    options: &'a DeformOptions,
    mode_given: bool,
}

fn deform(args: &DeformArgs<'_>) -> Result<(), Failure> {
    let &DeformArgs { mesh_path, handles_path, output, report, weld, verbose, options, mode_given } = args;
    let start = Instant::now();
    let mut mesh = LoadedMesh::load(mesh_path, weld, options)?;
    let file = handles::parse_handles_file(&read_text(handles_path)?).map_err(|e| fail(handles_path, e))?;
    if let (Some(mode), false) = (file.mode, mode_given) {
        mesh.set_mode(mode);
    }
    let loaded = start.elapsed();
    let handle_list = &file.pins;
    if !file.starch.is_empty() {
        mesh.set_starch(&file.starch).map_err(|e| fail(handles_path, e))?;
    }
    // The overlap list does not change the shape; a bad entry is still reported.
    for (i, pin) in file.overlap.iter().enumerate() {
        pin.validate(i, &mesh.file.mesh).map_err(|e| fail(handles_path, e))?;
    }
    mesh.set_pins(handle_list).map_err(|e| fail(handles_path, e))?;
    let factored = start.elapsed();
    let deformed = mesh.solve_pins(&file.targets).map_err(|e| fail(handles_path, e))?;
    let solved = start.elapsed();

    std::fs::write(output, obj::write_obj(&mesh.file, &deformed)).map_err(|e| fail(output, e))?;
    if let Some(path) = report {
        let figures = arap::DeformationReport::new(&mesh.file.mesh, &deformed).map_err(|e| fail(output, e))?;
        std::fs::write(path, report_json(&figures)).map_err(|e| fail(path, e))?;
    }
    if verbose {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!(
            "arap: {} vertices, {} triangles, {} handles: read + precompute {:.1} ms, set handles {:.1} ms, solve {:.1} ms, total {:.1} ms",
            mesh.file.mesh.vertex_count(),
            mesh.file.mesh.triangle_count(),
            handle_list.len(),
            ms(loaded),
            ms(factored - loaded),
            ms(solved - factored),
            ms(start.elapsed()),
        );
    }
    Ok(())
}

/// The `--report` file: `{ "inverted_triangles": N, "max_distortion": x,
/// "mean_area_change": x, "arap_energy": x }` (an infinite distortion, all
/// triangles collapsed, is written as `null`).
fn report_json(report: &arap::DeformationReport) -> String {
    let number = |x: f64| serde_json::Value::from(x);
    let value = serde_json::json!({
        "inverted_triangles": report.inverted_triangles,
        "max_distortion": number(report.max_distortion),
        "mean_area_change": number(report.mean_area_change),
        "arap_energy": number(report.arap_energy),
    });
    format!("{value:#}\n")
}

/// The drawing order of `mesh`'s triangles for the `overlap` list of the
/// handles file at `handles` (index order without a file or list).
pub(crate) fn overlap_order(mesh: &arap::Mesh, handles: Option<&Path>) -> Result<Vec<u32>, Failure> {
    let Some(path) = handles else {
        return Ok((0..mesh.triangle_count() as u32).collect());
    };
    let file = handles::parse_handles_file(&read_text(path)?).map_err(|e| fail(path, e))?;
    draw_order(mesh, &file.overlap).map_err(|e| fail(path, e))
}

/// The drawing order of `mesh`'s triangles for an `overlap` list (index
/// order for an empty one).
pub(crate) fn draw_order(mesh: &arap::Mesh, overlap: &[arap::OverlapPin]) -> Result<Vec<u32>, arap::Error> {
    let depth = if overlap.is_empty() { Vec::new() } else { arap::depth_field(mesh, overlap)? };
    arap::draw_order(mesh, &depth)
}
