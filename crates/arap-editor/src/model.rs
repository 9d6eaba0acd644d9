//! A mesh loaded and prepared for solving: the product of a load job
//! (OBJ, picture or scene), made off the UI thread where there is one.
//! Reading the files and building the solver happen here; the open
//! document ([`crate::document`]) takes the result.

use arap::io::obj::ObjMesh;
use arap::{DeformOptions, Deformer, DeformerSnapshot};
use eframe::egui::{self, Pos2, pos2};
use web_time::Instant;

use crate::geometry;
use crate::input::{InputFile, base_name};
use crate::mask::MaskSettings;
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
    /// A picture document's picture as it is, when `texture` is cut out of
    /// it (the mask tool shows it).
    pub picture_texture: Option<egui::ColorImage>,
    /// Why a texture named by the OBJ could not be used, if so.
    pub texture_note: Option<String>,
    pub prepare_ms: f64,
    /// The picture the mesh was made from, for picture documents.
    pub picture: Option<PictureSource>,
}

/// Reads an OBJ (plus the `.mtl` / texture files among `companions`) and
/// prepares the solver. Slow on big meshes: run it as a job.
pub(crate) fn load_model(obj_file: &InputFile, companions: &[InputFile]) -> Result<Model, String> {
    load_obj_model(obj_file, companions, None)
}

/// [`load_model`] with the solver read from `snapshot`, made from the same
/// file by [`prepare_mesh_file`] on a worker: reading it costs a fraction of
/// building it (should it not match the file, the solver is built here).
pub(crate) fn load_prepared_model(
    obj_file: &InputFile,
    companions: &[InputFile],
    snapshot: &[u8],
) -> Result<Model, String> {
    load_obj_model(obj_file, companions, Some(snapshot))
}

/// Reads an OBJ and builds its solver, with the starch field `stiffness`
/// when it is one for the mesh (a scene's; empty for none), reporting
/// `progress(fraction)` (0 to 1; returning `false` cancels): what a Web
/// Worker does for the page, which then opens the file with the snapshot
/// returned ([`arap::Deformer::to_bytes`]). A field that does not fit the
/// mesh is left out, for the scene's own checks to report.
///
/// # Errors
/// A message naming the file: it is not a valid OBJ, its solver cannot be
/// built (e.g. too big for the platform), or it was cancelled.
pub fn prepare_mesh_file(
    file: &InputFile,
    stiffness: &[f64],
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<Vec<u8>, String> {
    let name = base_name(&file.name);
    let fail = |e: arap::Error| format!("{name}: {e}");
    let obj = arap::io::obj::read_obj(&file.bytes).map_err(fail)?;
    // Reading is about a tenth of the work, the snapshot's copy a twentieth.
    if !progress(0.1) {
        return Err(fail(arap::Error::Cancelled));
    }
    // A scene's starch goes into the one factorisation; a field that does
    // not fit is left for the scene's own checks to report.
    let fits = arap::validate_stiffness(stiffness, obj.mesh.vertex_count()).is_ok();
    let mut build_progress = |f| progress(0.1 + 0.85 * f);
    let deformer = if fits && stiffness.iter().any(|&s| s != 0.0) {
        Deformer::new_with_stiffness(obj.mesh, DeformOptions::default(), stiffness, &mut build_progress)
    } else {
        Deformer::new_with_progress(obj.mesh, DeformOptions::default(), &mut build_progress)
    }
    .map_err(fail)?;
    Ok(deformer.to_bytes())
}

fn load_obj_model(obj_file: &InputFile, companions: &[InputFile], snapshot: Option<&[u8]>) -> Result<Model, String> {
    let read = read_obj_file(obj_file, companions)?;
    let deformer = snapshot
        .and_then(|bytes| DeformerSnapshot::read(bytes).ok())
        .filter(|snapshot| read.same_mesh(snapshot.mesh()))
        .and_then(|snapshot| snapshot.into_deformer().ok());
    finish_obj_model(read, deformer)
}

/// An OBJ file read, with its texture, its solver not yet made: the first
/// stage of [`load_prepared_model`], which the web runs in a frame of its
/// own (`opening.rs`).
#[derive(Debug)]
pub(crate) struct ReadObj {
    name: String,
    obj: ObjMesh,
    corner_uvs: Option<Vec<[Pos2; 3]>>,
    texture: Option<egui::ColorImage>,
    texture_note: Option<String>,
    start: Instant,
}

impl ReadObj {
    /// Whether `mesh` (a snapshot's) is this OBJ's mesh.
    pub(crate) fn same_mesh(&self, mesh: &arap::Mesh) -> bool {
        mesh.positions() == self.obj.mesh.positions() && mesh.triangles() == self.obj.mesh.triangles()
    }
}

/// Reads an OBJ and the texture its `.mtl` (among `companions`) names.
///
/// # Errors
/// A message naming the file when it is not a valid OBJ.
pub(crate) fn read_obj_file(obj_file: &InputFile, companions: &[InputFile]) -> Result<ReadObj, String> {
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
    Ok(ReadObj { name, obj, corner_uvs, texture, texture_note, start })
}

/// The last stage of [`load_prepared_model`]: the model, with `deformer`
/// when one was built for this mesh (from the worker's snapshot), else with
/// one built here.
///
/// # Errors
/// A message naming the file when its solver cannot be built.
pub(crate) fn finish_obj_model(read: ReadObj, deformer: Option<Deformer>) -> Result<Model, String> {
    let ReadObj { name, obj, corner_uvs, texture, texture_note, start } = read;
    let model = prepare(name, obj, corner_uvs, texture, start, deformer)?;
    Ok(Model { texture_note, ..model })
}

/// The bundled figure, the editor's fallback start-up document.
const DEFAULT_FIGURE: &[u8] = include_bytes!("../../../assets/figure.obj");

/// The editor's start-up figure: `assets/figure.obj` (or, should that ever
/// fail to load, the same figure generated in code).
pub(crate) fn default_model() -> Result<Model, String> {
    load_model(&InputFile::new("figure.obj", DEFAULT_FIGURE), &[]).or_else(|_| {
        let start = Instant::now();
        let mesh = arap::shapes::figure(60).map_err(|e| e.to_string())?;
        let obj = ObjMesh::from_mesh(mesh, None).map_err(|e| e.to_string())?;
        prepare("figure".to_string(), obj, None, None, start, None)
    })
}

/// The bundled picture the editor opens on.
const DEFAULT_CHARACTER: &[u8] = include_bytes!("../../../assets/character.png");

/// The editor's start-up document: `assets/character.png` meshed at the
/// default density, textured with itself (meshed on this thread: about as
/// long as a drop of the same picture takes on the worker).
pub(crate) fn default_character() -> Result<Model, String> {
    let file = InputFile::new("character.png", DEFAULT_CHARACTER);
    let density = crate::picture::DEFAULT_DENSITY;
    let mask = MaskSettings::default();
    let meshed = crate::picture::mesh_picture_file(&file, density, &mask, true, &mut |_| true)?;
    model_from_picture(file, density, mask, meshed)
}

/// The bundled photo of a drawing on paper (`assets/drawing.jpg`), opened
/// by the first-visit card's "Try a drawing".
const DRAWING: &[u8] = include_bytes!("../../../assets/drawing.jpg");

/// [`DRAWING`] as a file to open.
pub fn drawing_file() -> InputFile {
    InputFile::new("drawing.jpg", DRAWING)
}

/// Pins that make a shape ready to drag: the lowest vertex of its left and
/// of its right half (the feet of a standing figure) and its leftmost vertex
/// (a hand), each pinned where it is. Fewer when vertices coincide.
pub(crate) fn starting_pins(rest: &[glam::DVec2]) -> Vec<(arap::Handle, glam::DVec2)> {
    let Some((lo, hi)) = geometry::bounds(rest.iter().copied()) else { return Vec::new() };
    let middle = 0.5 * (lo.x + hi.x);
    let pick = |keep: &dyn Fn(glam::DVec2) -> bool, key: &dyn Fn(glam::DVec2) -> f64| {
        (0..rest.len()).filter(|&v| keep(rest[v])).min_by(|&a, &b| key(rest[a]).total_cmp(&key(rest[b])))
    };
    let chosen = [pick(&|p| p.x < middle, &|p| p.y), pick(&|p| p.x >= middle, &|p| p.y), pick(&|_| true, &|p| p.x)];
    let mut pins: Vec<(arap::Handle, glam::DVec2)> = Vec::new();
    for v in chosen.into_iter().flatten() {
        let handle = arap::Handle::Vertex(v as u32);
        if !pins.iter().any(|(h, _)| *h == handle) {
            pins.push((handle, rest[v]));
        }
    }
    pins
}

/// Meshes a picture's opaque region (as `arap mesh-image` does) at the
/// default density and opens it textured with the picture (all on this
/// thread; the app meshes on a worker through [`crate::Platform::mesh_picture`]).
#[cfg(test)]
pub(crate) fn picture_model(file: &InputFile) -> Result<Model, String> {
    let density = crate::picture::DEFAULT_DENSITY;
    let mask = MaskSettings::default();
    let meshed = crate::picture::mesh_picture_file(file, density, &mask, true, &mut |_| true)?;
    model_from_picture(file.clone(), density, mask, meshed)
}

/// Opens a meshed picture textured with the picture (the solver's
/// precomputation runs here); without a texture when `meshed` has none (a
/// remesh keeps the document's). `mask`: the settings it was meshed with.
pub(crate) fn model_from_picture(
    file: InputFile,
    density: u32,
    mask: MaskSettings,
    meshed: MeshedPicture,
) -> Result<Model, String> {
    let start = Instant::now();
    let name = base_name(&file.name).to_string();
    let MeshedPicture { picture, texture, picture_texture, silhouette } = meshed;
    let (width, height) = (picture.width, picture.height);
    let obj = ObjMesh::from_mesh(picture.mesh, Some(picture.texcoords)).map_err(|e| format!("{name}: {e}"))?;
    let corner_uvs = corner_uvs(&obj);
    let name = match name.rsplit_once('.') {
        Some((stem, _)) => format!("{stem}.obj"),
        None => format!("{name}.obj"),
    };
    let model = prepare(name, obj, corner_uvs, texture, start, None)?;
    let silhouette = Some(std::sync::Arc::new(silhouette));
    Ok(Model {
        picture: Some(PictureSource { file, width, height, density, mask, silhouette }),
        picture_texture,
        ..model
    })
}

/// The model of `obj`, with its solver `deformer` when already built
/// (for `obj.mesh`), else built here.
fn prepare(
    name: String,
    obj: ObjMesh,
    corner_uvs: Option<Vec<[Pos2; 3]>>,
    texture: Option<egui::ColorImage>,
    start: Instant,
    deformer: Option<Deformer>,
) -> Result<Model, String> {
    let deformer = match deformer {
        Some(deformer) => deformer,
        None => Deformer::new(obj.mesh.clone(), DeformOptions::default()).map_err(|e| format!("{name}: {e}"))?,
    };
    let edges = geometry::unique_edges(deformer.mesh().triangles());
    Ok(Model {
        name,
        obj,
        deformer,
        edges,
        corner_uvs,
        texture,
        picture_texture: None,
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
    fn a_meshed_pictures_texture_is_egui_s_own_premultiplication_of_its_pixels() {
        // Every alpha and a spread of colours, so each branch of the
        // premultiplication (0, 255, between) is met.
        let picture = image::RgbaImage::from_fn(256, 64, |x, y| {
            image::Rgba([(x * 7 % 256) as u8, (y * 4) as u8, (255 - x) as u8, if y < 8 { 255 } else { x as u8 }])
        });
        let mut png = Vec::new();
        picture.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        let model = picture_model(&InputFile::new("alpha.png", png)).unwrap();
        let expected = egui::ColorImage::from_rgba_unmultiplied([256, 64], picture.as_raw());
        let texture = model.texture.unwrap();
        assert_eq!(texture.size, expected.size);
        assert!(texture.pixels == expected.pixels, "the page shows the colours egui would have made");
    }

    #[test]
    fn the_default_character_is_textured_and_its_starting_pins_pose_it() {
        let model = default_character().unwrap();
        assert!(model.texture.is_some() && model.corner_uvs.is_some());
        assert_eq!(model.picture.as_ref().map(|p| p.density), Some(crate::picture::DEFAULT_DENSITY));
        let mut doc = crate::document::Document::new(model);
        let rest = doc.rest().to_vec();
        let pins = starting_pins(&rest);
        assert_eq!(pins.len(), 3, "two feet and a hand");
        let (lo, hi) = geometry::bounds(rest.iter().copied()).unwrap();
        let size = hi - lo;
        // Feet: in the bottom fifth (y up), one each side; the hand: at the left edge.
        for &(h, p) in &pins[..2] {
            assert!(p.y < lo.y + 0.2 * size.y, "{h:?} at {p} is not a foot");
        }
        assert!(pins[0].1.x < pins[1].1.x);
        assert!((pins[2].1.x - lo.x).abs() < 1e-9);
        for &(handle, target) in &pins {
            doc.add_pin(handle, target);
        }
        doc.update().unwrap();
        // Pinned where they are: the solve keeps the rest pose.
        let still = doc.positions.iter().zip(&rest).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(still < 1e-6 * size.length(), "rest pose moved by {still}");
        // Raising the hand moves the arm, not the feet.
        let hand = pins[2].1 + glam::DVec2::new(0.0, 0.2 * size.y);
        let last = doc.pins.len() - 1;
        doc.pins[last].target = hand;
        doc.targets_changed();
        doc.update().unwrap();
        let arap::Handle::Vertex(v) = pins[2].0 else { unreachable!() };
        assert!((doc.positions[v as usize] - hand).length() < 1e-6 * size.length());
        let arap::Handle::Vertex(foot) = pins[0].0 else { unreachable!() };
        assert!((doc.positions[foot as usize] - pins[0].1).length() < 1e-6 * size.length());
    }

    #[test]
    fn the_bundled_drawing_opens_background_removed() {
        let file = drawing_file();
        let meshed =
            crate::picture::mesh_picture_file(&file, 40, &MaskSettings::default(), true, &mut |_| true).unwrap();
        let s = &meshed.silhouette;
        assert_eq!(s.source, arap::picture::SilhouetteSource::RemovedBackground);
        let inside = s.inside_fraction();
        assert!((0.05..0.7).contains(&inside), "{inside}");
        let model = model_from_picture(file, 40, MaskSettings::default(), meshed).unwrap();
        assert!(model.texture.is_some());
        assert_eq!(starting_pins(model.deformer.mesh().positions()).len(), 3);
    }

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
    fn a_prepared_mesh_has_the_scenes_starch_when_it_fits() {
        let mesh = arap::shapes::bar(3.0, 1.0, 12, 4).unwrap();
        let text = arap::io::obj::write_obj(&ObjMesh::from_mesh(mesh.clone(), None).unwrap(), mesh.positions());
        let file = InputFile::new("bar.obj", text.into_bytes());
        let field: Vec<f64> = mesh.positions().iter().map(|p| if p.x > 1.5 { 0.75 } else { 0.0 }).collect();
        let read = |stiffness: &[f64]| {
            let snapshot = prepare_mesh_file(&file, stiffness, &mut |_| true).unwrap();
            Deformer::from_bytes(&snapshot).unwrap()
        };
        let mut starched = read(&field);
        assert_eq!(starched.stiffness(), field.as_slice());
        let mut reference = Deformer::new(mesh.clone(), DeformOptions::default()).unwrap();
        reference.set_stiffness(&field).unwrap();
        let ends = [arap::Handle::Vertex(0), arap::Handle::Vertex(mesh.vertex_count() as u32 - 1)];
        let targets = [glam::DVec2::ZERO, glam::DVec2::new(2.0, 2.0)];
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for (deformer, out) in [(&mut starched, &mut a), (&mut reference, &mut b)] {
            deformer.set_handles(&ends).unwrap();
            deformer.solve_into(&targets, out).unwrap();
        }
        assert_eq!(a, b, "the same solver as a refactorisation in place");
        assert!(read(&[0.5; 3]).stiffness().iter().all(|&s| s == 0.0), "a field that does not fit is left out");
        assert!(read(&[]).stiffness().iter().all(|&s| s == 0.0));
    }

    #[test]
    fn bad_obj_is_an_error() {
        let file = InputFile::new("bad.obj", b"v 0 0\nf 1 2 3\n".to_vec());
        assert!(load_model(&file, &[]).is_err());
    }
}
