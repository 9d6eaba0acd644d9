//! A mesh loaded and prepared for solving: the product of a load job
//! (OBJ, picture or scene), made off the UI thread where there is one.
//! Reading the files and building the solver happen here; the open
//! document ([`crate::document`]) takes the result.

use arap::io::obj::ObjMesh;
use arap::{DeformOptions, Deformer};
use eframe::egui::{self, Pos2, pos2};
use web_time::Instant;

use crate::geometry;
use crate::input::{InputFile, base_name};
use crate::picture::{MAX_TEXTURE_SIDE, MeshedPicture, PictureSource};

/// A mesh loaded and prepared (the product of a load job, which may run on
/// another thread).
#[derive(Debug)]
pub(crate) struct Model {
    pub name: String,
    pub obj: ObjMesh,
    pub deformer: Deformer,
    pub edges: Vec<[u32; 2]>,
    /// Texture coordinates of each corner of each triangle (egui convention:
    /// v down), when the OBJ has usable `vt`.
    pub corner_uvs: Option<Vec<[Pos2; 3]>>,
    pub texture: Option<egui::ColorImage>,
    /// Why a texture named by the OBJ could not be used, if so.
    pub texture_note: Option<String>,
    pub prepare_ms: f64,
    /// The picture the mesh was made from, for picture documents.
    pub picture: Option<PictureSource>,
}

/// Reads an OBJ (plus the `.mtl` / texture files among `companions`) and
/// prepares the solver. Slow on big meshes: run it as a job.
pub(crate) fn load_model(obj_file: &InputFile, companions: &[InputFile]) -> Result<Model, String> {
    let start = Instant::now();
    let name = base_name(&obj_file.name).to_string();
    let obj = arap::io::obj::read_obj(&obj_file.bytes).map_err(|e| format!("{name}: {e}"))?;
    let mut texture_note = None;
    let mut texture = None;
    let corner_uvs = corner_uvs(&obj);
    if corner_uvs.is_some() {
        match find_texture(&obj, companions) {
            Ok(Some(file)) => match decode_image(file) {
                Ok(image) => texture = Some(image),
                Err(e) => texture_note = Some(e),
            },
            Ok(None) => {}
            Err(e) => texture_note = Some(e),
        }
    }
    let model = prepare(name, obj, corner_uvs, texture, start)?;
    Ok(Model { texture_note, ..model })
}

/// The bundled figure the editor opens on.
const DEFAULT_FIGURE: &[u8] = include_bytes!("../../../assets/figure.obj");

/// The editor's start-up figure: `assets/figure.obj` (or, should that ever
/// fail to load, the same figure generated in code).
pub(crate) fn default_model() -> Result<Model, String> {
    load_model(&InputFile::new("figure.obj", DEFAULT_FIGURE), &[]).or_else(|_| {
        let start = Instant::now();
        let mesh = arap::shapes::figure(60).map_err(|e| e.to_string())?;
        let obj = ObjMesh::from_mesh(mesh, None).map_err(|e| e.to_string())?;
        prepare("figure".to_string(), obj, None, None, start)
    })
}

/// Meshes a picture's opaque region (as `arap mesh-image` does) at the
/// default density and opens it textured with the picture (all on this
/// thread; the app meshes on a worker through [`crate::Platform::mesh_picture`]).
#[cfg(test)]
pub(crate) fn picture_model(file: &InputFile) -> Result<Model, String> {
    let density = crate::picture::DEFAULT_DENSITY;
    let meshed = crate::picture::mesh_picture_file(file, density, &mut |_| true)?;
    model_from_picture(file.clone(), density, meshed)
}

/// Opens a meshed picture textured with the picture (the solver's
/// precomputation runs here).
pub(crate) fn model_from_picture(file: InputFile, density: u32, meshed: MeshedPicture) -> Result<Model, String> {
    let start = Instant::now();
    let name = base_name(&file.name).to_string();
    let MeshedPicture { picture, texture } = meshed;
    let (width, height) = (picture.width, picture.height);
    let obj = ObjMesh::from_mesh(picture.mesh, Some(picture.texcoords)).map_err(|e| format!("{name}: {e}"))?;
    let corner_uvs = corner_uvs(&obj);
    let texture = color_image(image::DynamicImage::ImageRgba8(texture));
    let name = match name.rsplit_once('.') {
        Some((stem, _)) => format!("{stem}.obj"),
        None => format!("{name}.obj"),
    };
    let model = prepare(name, obj, corner_uvs, Some(texture), start)?;
    Ok(Model { picture: Some(PictureSource { file, width, height, density }), ..model })
}

fn prepare(
    name: String,
    obj: ObjMesh,
    corner_uvs: Option<Vec<[Pos2; 3]>>,
    texture: Option<egui::ColorImage>,
    start: Instant,
) -> Result<Model, String> {
    let deformer = Deformer::new(obj.mesh.clone(), DeformOptions::default()).map_err(|e| format!("{name}: {e}"))?;
    let edges = geometry::unique_edges(deformer.mesh().triangles());
    Ok(Model {
        name,
        obj,
        deformer,
        edges,
        corner_uvs,
        texture,
        texture_note: None,
        prepare_ms: start.elapsed().as_secs_f64() * 1e3,
        picture: None,
    })
}

/// Texture coordinates per triangle corner, in egui's convention (v down),
/// matching the corner order of the mesh's triangles.
fn corner_uvs(obj: &ObjMesh) -> Option<Vec<[Pos2; 3]>> {
    let mesh = &obj.mesh;
    let uv = |i: u32| obj.texcoords.get(i as usize).map(|t| pos2(t.x as f32, 1.0 - t.y as f32));
    let mut out = Vec::with_capacity(mesh.triangle_count());
    match &obj.texcoord_triangles {
        Some(tt) if tt.len() == mesh.triangle_count() => {
            for t in tt {
                let mut c = [uv(t[0])?, uv(t[1])?, uv(t[2])?];
                // The mesh turns clockwise triangles counter-clockwise by
                // swapping two corners; do the same to their texture corners
                // (a texture triangle is normally oriented like its triangle).
                let area = (c[1] - c[0]).x * (c[2] - c[0]).y - (c[1] - c[0]).y * (c[2] - c[0]).x;
                if area > 0.0 {
                    c.swap(1, 2);
                }
                out.push(c);
            }
        }
        None if !obj.texcoords.is_empty() && obj.texcoords.len() == mesh.vertex_count() => {
            for tri in mesh.triangles() {
                out.push([uv(tri[0])?, uv(tri[1])?, uv(tri[2])?]);
            }
        }
        _ => return None,
    }
    Some(out)
}

/// The texture file for `obj` among `files`: the `map_Kd` of its first
/// material library found there, else the only image there.
fn find_texture<'a>(obj: &ObjMesh, files: &'a [InputFile]) -> Result<Option<&'a InputFile>, String> {
    let by_name = |name: &str| {
        let wanted = base_name(name).to_lowercase();
        files.iter().find(|f| f.base_name() == wanted)
    };
    for lib in &obj.material_libs {
        if let Some(mtl) = by_name(lib) {
            let text = String::from_utf8_lossy(&mtl.bytes);
            if let Some(tex) = arap::io::obj::texture_name_from_mtl(&text) {
                return match by_name(tex.trim()) {
                    Some(file) => Ok(Some(file)),
                    None => Err(format!("texture {} not found: drop it too", tex.trim())),
                };
            }
        }
    }
    let mut images = files.iter().filter(|f| f.is_image());
    match (images.next(), images.next()) {
        (Some(only), None) => Ok(Some(only)),
        _ => Ok(None),
    }
}

/// Decodes a PNG, JPEG or GIF.
pub(crate) fn decode_image(file: &InputFile) -> Result<egui::ColorImage, String> {
    let name = base_name(&file.name);
    let image = image::load_from_memory(&file.bytes).map_err(|e| format!("{name}: {e}"))?;
    Ok(color_image(image))
}

fn color_image(mut image: image::DynamicImage) -> egui::ColorImage {
    if image.width().max(image.height()) > MAX_TEXTURE_SIDE {
        image = image.resize(MAX_TEXTURE_SIDE, MAX_TEXTURE_SIDE, image::imageops::FilterType::Triangle);
    }
    let rgba = image.into_rgba8();
    let size = [rgba.width() as usize, rgba.height() as usize];
    egui::ColorImage::from_rgba_unmultiplied(size, rgba.as_raw())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_model_is_the_bundled_figure() {
        let model = default_model().unwrap();
        assert_eq!(model.name, "figure.obj");
        assert!(model.deformer.mesh().vertex_count() > 100);
    }

    #[test]
    fn a_picture_becomes_a_textured_mesh() {
        let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/character.png")).unwrap();
        let model = picture_model(&InputFile::new("character.png", bytes)).unwrap();
        assert_eq!(model.name, "character.obj");
        assert!(model.texture.is_some());
        assert_eq!(model.corner_uvs.as_ref().map(Vec::len), Some(model.deformer.mesh().triangle_count()));
    }

    #[test]
    fn bad_obj_is_an_error() {
        let file = InputFile::new("bad.obj", b"v 0 0\nf 1 2 3\n".to_vec());
        assert!(load_model(&file, &[]).is_err());
    }
}
