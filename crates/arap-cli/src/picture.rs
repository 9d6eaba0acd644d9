//! `arap mesh-image` and `arap render`: pictures in, meshes and pictures out.

use std::path::Path;
use std::time::Instant;

use arap::io::obj;
use arap::picture::{
    self, Background, Bounds, Canvas, PictureMeshOptions, Silhouette, SilhouetteSource, TexturedMesh, View,
};

use crate::{CanvasArgs, Failure, fail, read_file};

/// What `arap mesh-image` was asked for.
pub(crate) struct MeshImageArgs<'a> {
    pub image: &'a Path,
    pub density: Option<u32>,
    pub background: Background,
    pub threshold: Option<f32>,
    pub output: &'a Path,
    pub texture_out: Option<&'a Path>,
    pub verbose: bool,
}

/// `arap mesh-image IMAGE [--density N] [--background remove|keep|auto] [--threshold T] -o MESH.obj [--texture-out PNG]`.
pub(crate) fn mesh_image(args: &MeshImageArgs<'_>) -> Result<(), Failure> {
    let (image, output) = (args.image, args.output);
    let start = Instant::now();
    let bytes = read_file(image)?;
    let mut options = PictureMeshOptions::default().with_background(args.background).with_threshold(args.threshold);
    if let Some(density) = args.density {
        options.density = density;
    }
    let picture = picture::decode_picture(&bytes).map_err(|e| fail(image, e))?;
    drop(bytes);
    let decoded = start.elapsed();
    let silhouette =
        Silhouette::from_image(&picture, &options.silhouette, &mut |_| true).map_err(|e| fail(image, e))?;
    if let Some(texture_out) = args.texture_out {
        let rgba = picture.into_rgba8();
        let texture = silhouette.cut_out(&rgba).unwrap_or(rgba);
        let png = picture::encode_png(&texture).map_err(|e| fail(texture_out, e))?;
        std::fs::write(texture_out, png).map_err(|e| fail(texture_out, e))?;
    } else {
        drop(picture);
    }
    let found = start.elapsed();
    let meshed = picture::mesh_silhouette(&silhouette, &options, &mut |_| true).map_err(|e| fail(image, e))?;
    let vertices = meshed.mesh.vertex_count();
    let triangles = meshed.mesh.triangle_count();
    let file = obj::ObjMesh::from_mesh(meshed.mesh, Some(meshed.texcoords)).map_err(|e| fail(image, e))?;
    let mut text = format!(
        "# mesh of {} ({} x {} pixels): pixel units, y up, origin at the bottom-left corner\n",
        image.file_name().map_or_else(|| image.display().to_string(), |n| n.to_string_lossy().into_owned()),
        meshed.width,
        meshed.height
    );
    text.push_str(&obj::write_obj(&file, file.mesh.positions()));
    std::fs::write(output, text).map_err(|e| fail(output, e))?;
    if args.verbose {
        let source = match silhouette.source() {
            SilhouetteSource::Alpha => "its alpha",
            SilhouetteSource::RemovedBackground => "the background removed",
            _ => "the whole picture",
        };
        let threshold = silhouette.threshold().map_or(String::new(), |t| format!(", threshold {t:.3}"));
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        eprintln!(
            "arap: {} x {} pixels, {source}{threshold}, {} parts -> {vertices} vertices, {triangles} triangles: decode {:.1} ms, silhouette {:.1} ms, mesh {:.1} ms",
            meshed.width,
            meshed.height,
            silhouette.part_count(),
            ms(decoded),
            ms(found - decoded),
            ms(start.elapsed() - found),
        );
    }
    Ok(())
}

/// `arap render MESH.obj --texture IMAGE -o OUT.png [--width W --height H] [--fit] [--margin PX]`.
///
/// The view is the one `mesh-image` made the mesh in: mesh coordinates
/// `[0, texture width] × [0, texture height]`, so an undeformed mesh lands on
/// its picture, grown by `--margin` and (with `--fit`) to the deformed mesh
/// (see [`Canvas`]). With `--width`/`--height` that view is scaled to fit the
/// output (centred; one of them alone keeps the canvas's aspect ratio).
pub(crate) fn render(
    mesh_path: &Path,
    texture_path: &Path,
    output: &Path,
    size: (Option<u32>, Option<u32>),
    canvas: CanvasArgs,
    handles: Option<&Path>,
    verbose: bool,
) -> Result<(), Failure> {
    let start = Instant::now();
    let file = obj::read_obj(&read_file(mesh_path)?).map_err(|e| fail(mesh_path, e))?;
    let texture = picture::decode_image(&read_file(texture_path)?).map_err(|e| fail(texture_path, e))?;
    let Some(corners) = file.texcoord_triangles.as_deref() else {
        return Err(fail(
            mesh_path,
            "the mesh has no texture coordinates (every face needs `vt` indices, as `arap mesh-image` writes them)",
        ));
    };
    let textured = TexturedMesh::new(file.mesh.vertex_count(), file.mesh.triangles(), &file.texcoords, Some(corners))
        .map_err(|e| fail(mesh_path, e))?;
    let order = crate::overlap_order(&file.mesh, handles)?;
    let textured = textured.with_draw_order(&order).map_err(|e| fail(mesh_path, e))?;

    let (tw, th) = texture.dimensions();
    let canvas =
        Canvas::new(tw, th, &canvas.options(), Bounds::of(file.mesh.positions())).map_err(|e| fail(output, e))?;
    let (cw, ch) = (canvas.width, canvas.height);
    let (width, height) = match size {
        (None, None) => (cw, ch),
        (Some(w), None) => (w, scaled(ch, w, cw)),
        (None, Some(h)) => (scaled(cw, h, ch), h),
        (Some(w), Some(h)) => (w, h),
    };
    let pixels = u64::from(width) * u64::from(height);
    if width == 0 || height == 0 || pixels > picture::MAX_PICTURE_PIXELS {
        return Err(fail(
            output,
            format!(
                "an output of {width} x {height} pixels is not possible (1 to {} pixels)",
                picture::MAX_PICTURE_PIXELS
            ),
        ));
    }
    let view = if (width, height) == (cw, ch) {
        canvas.view
    } else {
        View::fit(canvas.view.min, canvas.view.max, width, height)
    };
    let frame = picture::render_textured(&textured, file.mesh.positions(), &texture, width, height, &view)
        .map_err(|e| fail(mesh_path, e))?;
    let rendered = start.elapsed();
    frame.save_with_format(output, image::ImageFormat::Png).map_err(|e| fail(output, e))?;
    if verbose {
        eprintln!(
            "arap: {} triangles -> {width} x {height} pixels: read + render {:.1} ms, total {:.1} ms",
            file.mesh.triangle_count(),
            rendered.as_secs_f64() * 1e3,
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

/// `value · numerator / denominator`, rounded, at least 1.
fn scaled(value: u32, numerator: u32, denominator: u32) -> u32 {
    let v = (u64::from(value) * u64::from(numerator) + u64::from(denominator) / 2) / u64::from(denominator.max(1));
    v.clamp(1, u64::from(u32::MAX)) as u32
}
