//! `arap mesh-image` and `arap render`: pictures in, meshes and pictures out.

use std::path::Path;
use std::time::Instant;

use arap::io::obj;
use arap::picture::{self, PictureMeshOptions, TexturedMesh, View};

use crate::{Failure, fail, read_file};

/// `arap mesh-image IMAGE [--density N] -o MESH.obj`.
pub(crate) fn mesh_image(image: &Path, density: Option<u32>, output: &Path, verbose: bool) -> Result<(), Failure> {
    let start = Instant::now();
    let bytes = read_file(image)?;
    let mut options = PictureMeshOptions::default();
    if let Some(density) = density {
        options.density = density;
    }
    let meshed = picture::mesh_from_png_bytes(&bytes, &options).map_err(|e| fail(image, e))?;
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
    if verbose {
        eprintln!(
            "arap: {} x {} pixels -> {vertices} vertices, {triangles} triangles in {:.1} ms",
            meshed.width,
            meshed.height,
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

/// `arap render MESH.obj --texture IMAGE -o OUT.png [--width W --height H]`.
///
/// The view is the one `mesh-image` made the mesh in: mesh coordinates
/// `[0, texture width] × [0, texture height]`, so an undeformed mesh lands on
/// its picture. With `--width`/`--height` that view is scaled to fit the
/// output (centred; one of them alone keeps the texture's aspect ratio).
pub(crate) fn render(
    mesh_path: &Path,
    texture_path: &Path,
    output: &Path,
    size: (Option<u32>, Option<u32>),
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

    let (tw, th) = texture.dimensions();
    let (width, height) = match size {
        (None, None) => (tw, th),
        (Some(w), None) => (w, scaled(th, w, tw)),
        (None, Some(h)) => (scaled(tw, h, th), h),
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
    let rest = View::picture(tw, th);
    let view = View::fit(rest.min, rest.max, width, height);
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
