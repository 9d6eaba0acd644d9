//! The `arap` command: batch as-rigid-as-possible deformation.
//!
//! Every command exits 0 on success; on bad input it prints one line,
//! `arap: FILE: problem`, on stderr and exits 1 (2 for bad usage).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use arap::io::{handles, obj};
use arap::{DVec2, DeformOptions, Deformer, Handle};
use clap::{Parser, Subcommand};

mod picture;

/// Files larger than this are refused before reading (a 4-million-vertex
/// OBJ, the solver's limit, is well under it).
const MAX_FILE_BYTES: u64 = 1 << 30;

#[derive(Parser)]
#[command(name = "arap", version, about = "As-rigid-as-possible deformation of 2D meshes", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Deform a mesh so that its handles reach their target positions.
    Deform {
        /// The rest mesh (Wavefront OBJ, flat in z).
        mesh: PathBuf,
        /// The handles file (JSON: vertex or triangle + bary, and target position).
        #[arg(long)]
        handles: PathBuf,
        /// Where to write the deformed mesh (OBJ, same vertices and faces).
        #[arg(short, long)]
        output: PathBuf,
        /// Print timings to stderr.
        #[arg(short, long)]
        verbose: bool,
    },
    /// Mesh the opaque region (alpha > 0.5) of a picture, with texture coordinates.
    MeshImage {
        /// The picture (PNG; JPEG and GIF also read).
        image: PathBuf,
        /// About this many triangle edges across the picture's longer side (default 40).
        #[arg(long)]
        density: Option<u32>,
        /// Where to write the mesh (OBJ with `vt`; pixel units, y up).
        #[arg(short, long)]
        output: PathBuf,
        /// Print timings to stderr.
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
        /// Print timings to stderr.
        #[arg(short, long)]
        verbose: bool,
    },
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
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Deform { mesh, handles, output, verbose } => deform(&mesh, &handles, &output, verbose),
        Command::MeshImage { image, density, output, verbose } => {
            picture::mesh_image(&image, density, &output, verbose)
        }
        Command::Render { mesh, texture, output, width, height, verbose } => {
            picture::render(&mesh, &texture, &output, (width, height), verbose)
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

fn deform(mesh_path: &Path, handles_path: &Path, output: &Path, verbose: bool) -> Result<(), Failure> {
    let start = Instant::now();
    let mesh_file = obj::read_obj(&read_file(mesh_path)?).map_err(|e| fail(mesh_path, e))?;
    let handles_text = String::from_utf8(read_file(handles_path)?)
        .map_err(|_| fail(handles_path, "not a text file (invalid UTF-8)"))?;
    let targets = handles::parse_handles(&handles_text).map_err(|e| fail(handles_path, e))?;
    let loaded = start.elapsed();

    let mut deformer =
        Deformer::new(mesh_file.mesh.clone(), DeformOptions::default()).map_err(|e| fail(mesh_path, e))?;
    let handle_list: Vec<Handle> = targets.iter().map(|t| t.handle).collect();
    let positions: Vec<DVec2> = targets.iter().map(|t| t.position).collect();
    deformer.set_handles(&handle_list).map_err(|e| fail(handles_path, e))?;
    let factored = start.elapsed();
    let deformed = deformer.solve(&positions).map_err(|e| fail(handles_path, e))?;
    let solved = start.elapsed();

    std::fs::write(output, obj::write_obj(&mesh_file, &deformed)).map_err(|e| fail(output, e))?;
    if verbose {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!(
            "arap: {} vertices, {} triangles, {} handles: read {:.1} ms, precompute+factor {:.1} ms, solve {:.1} ms, total {:.1} ms",
            mesh_file.mesh.vertex_count(),
            mesh_file.mesh.triangle_count(),
            handle_list.len(),
            ms(loaded),
            ms(factored - loaded),
            ms(solved - factored),
            ms(start.elapsed()),
        );
    }
    Ok(())
}
