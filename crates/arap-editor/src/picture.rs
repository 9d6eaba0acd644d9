//! Picture documents: meshing a picture file (on a worker, with progress),
//! moving pins onto a new mesh of the same picture, and rendering the deformed
//! picture to a PNG.
//!
//! A picture mesh is in the picture's pixel coordinates (y up, origin at the
//! bottom-left corner; see [`arap::picture`]), whatever the density, so a
//! point of one mesh of a picture is the same *image* point in any other
//! mesh of that picture.

use std::sync::{Arc, Mutex};

use arap::picture::{PictureMesh, PictureMeshOptions, Silhouette, SilhouetteOptions, TexturedMesh, View};
use arap::{Handle, Mesh};
use eframe::egui::ColorImage;
use glam::DVec2;

use crate::input::{InputFile, base_name};
use crate::mask::{MaskSettings, SilhouetteInfo};
use crate::pin::Pin;

/// The density a dropped picture is meshed at first
/// ([`PictureMeshOptions::default`]'s).
pub const DEFAULT_DENSITY: u32 = 40;
/// The density range offered in the editor.
pub const DENSITY_RANGE: std::ops::RangeInclusive<u32> = 4..=300;

/// Where a picture document came from: the file (kept compressed, to mesh it
/// again or export it) and how it was meshed.
#[derive(Clone, Debug)]
pub struct PictureSource {
    /// The picture file as dropped or opened.
    pub file: InputFile,
    /// The picture's size in pixels.
    pub width: u32,
    /// The picture's height in pixels.
    pub height: u32,
    /// The [`PictureMeshOptions::density`] of the current mesh.
    pub density: u32,
    /// The silhouette's settings and corrections the current mesh was made with.
    pub mask: MaskSettings,
    /// What the meshing found (`None` for a picture restored from a scene
    /// until it is meshed again).
    pub silhouette: Option<Arc<SilhouetteInfo>>,
}

/// A meshed picture: the product of [`mesh_picture_file`], made on a worker.
#[derive(Debug)]
pub struct MeshedPicture {
    /// The mesh in the picture's pixel coordinates.
    pub picture: PictureMesh,
    /// The texture: the picture as egui pixels (alpha premultiplied here,
    /// on the worker, so the page takes it in with one copy), scaled down to
    /// at most `MAX_TEXTURE_SIDE` on its longer side, and cut out of its
    /// paper when the background was removed ([`Silhouette::cut_out`]);
    /// `None` when not asked for (a remesh at another density keeps the
    /// document's).
    pub texture: Option<ColorImage>,
    /// The picture as it is, when `texture` is cut out of it (the mask tool
    /// shows the whole picture), at most [`MAX_MASK_PICTURE_SIDE`] long;
    /// `None` otherwise.
    pub picture_texture: Option<ColorImage>,
    /// The silhouette the mesh was made from.
    pub silhouette: SilhouetteInfo,
}

/// The largest texture side uploaded; bigger pictures are scaled down
/// (WebGL guarantees only 4096).
pub const MAX_TEXTURE_SIDE: u32 = 4096;

/// The part of [`mesh_picture_file`] done at `fraction` (0 to 1), in words.
pub fn stage_label(fraction: f32) -> &'static str {
    // The bands of `mesh_picture_file`: decoding to 0.1, finding the
    // silhouette to 0.3, the library's meshing stages (margin to 0.5,
    // outline to 0.6, triangulation to 0.95 of its own range) mapped to
    // 0.3..0.9, then the texture.
    match fraction {
        f if f < 0.1 => "Decoding",
        f if f < 0.3 => "Finding the silhouette",
        f if f < 0.6 => "Tracing the outline",
        f if f < 0.87 => "Triangulating",
        f if f < 0.9 => "Building the mesh",
        _ => "Preparing the texture",
    }
}

/// The last picture decoded and analysed, so that a correction of its
/// silhouette (or a new density) does not decode it again: one per process
/// (per worker on the web).
struct Analysed {
    /// The file's name, length and hash.
    key: (String, usize, u64),
    /// Found with the default background and threshold.
    silhouette: Silhouette,
    /// The picture at the texture's size (straight alpha).
    pixels: image::RgbaImage,
}

static LAST_PICTURE: Mutex<Option<Arc<Analysed>>> = Mutex::new(None);

fn file_key(file: &InputFile) -> (String, usize, u64) {
    use std::hash::{Hash as _, Hasher as _};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    file.bytes.hash(&mut hasher);
    (file.name.clone(), file.bytes.len(), hasher.finish())
}

/// Decodes a picture file, finds its silhouette (background removed as
/// `mask` says, its corrections replayed), meshes it at `density` (as
/// `arap mesh-image` does) and, if `texture`, prepares its texture. Slow
/// for big pictures: run it on a worker. The decoded picture and its
/// analysis are kept for the next call with the same file, so corrections
/// cost only the meshing. `progress` gets the fraction done (see
/// [`stage_label`]) and returns `false` to cancel.
///
/// # Errors
/// A message naming the file: not a picture, too big, fully transparent,
/// nothing found on the background, everything removed, a density out of
/// range, or `"cancelled"`.
pub fn mesh_picture_file(
    file: &InputFile,
    density: u32,
    mask: &MaskSettings,
    texture: bool,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<MeshedPicture, String> {
    let name = base_name(&file.name).to_string();
    let fail = |e: arap::Error| format!("{name}: {e}");
    // Never report less than before (the stages' ends are rounded floats).
    let mut done = 0.0f32;
    let mut progress = |f: f32| {
        done = done.max(f);
        progress(done)
    };
    if !progress(0.0) {
        return Err(fail(arap::Error::Cancelled));
    }
    let options = PictureMeshOptions::default().with_density(density);
    options.validate().map_err(fail)?;
    let (analysed, silhouette) = silhouette_of(file, mask, &mut |f| progress(0.3 * f))?;
    if !progress(0.3) {
        return Err(fail(arap::Error::Cancelled));
    }
    let picture =
        arap::picture::mesh_silhouette(&silhouette, &options, &mut |f| progress(0.3 + 0.6 * f)).map_err(fail)?;
    if !progress(0.9) {
        return Err(fail(arap::Error::Cancelled));
    }
    let info = SilhouetteInfo::of(&silhouette);
    let (texture, picture_texture) = if texture {
        let (texture, picture_texture) = textures(&analysed.pixels, &silhouette);
        (Some(texture), picture_texture)
    } else {
        (None, None)
    };
    progress(1.0);
    Ok(MeshedPicture { picture, texture, picture_texture, silhouette: info })
}

/// The silhouette of `file` with the settings and corrections of `mask`,
/// and the decoded picture it was found in: from [`LAST_PICTURE`] when
/// `file` is the last picture analysed (so a correction costs no decoding),
/// else decoded, analysed and kept there. `progress` gets the fraction
/// done: decoding to a third, then the analysis.
fn silhouette_of(
    file: &InputFile,
    mask: &MaskSettings,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<(Arc<Analysed>, Silhouette), String> {
    let name = base_name(&file.name).to_string();
    let fail = |e: arap::Error| format!("{name}: {e}");
    let key = file_key(file);
    let analysed = match last_analysed(&key) {
        Some(analysed) => analysed,
        None => {
            let picture = arap::picture::decode_picture(&file.bytes).map_err(fail)?;
            if !progress(1.0 / 3.0) {
                return Err(fail(arap::Error::Cancelled));
            }
            let silhouette = Silhouette::from_image(&picture, &SilhouetteOptions::default(), &mut |f| {
                progress((1.0 + 2.0 * f) / 3.0)
            })
            .map_err(fail)?;
            let analysed = Arc::new(Analysed { key, silhouette, pixels: texture_pixels(picture) });
            *LAST_PICTURE.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(analysed.clone());
            analysed
        }
    };
    let silhouette = with_mask(analysed.silhouette.clone(), mask).map_err(fail)?;
    Ok((analysed, silhouette))
}

/// The last picture analysed, if it is the file of `key`.
fn last_analysed(key: &(String, usize, u64)) -> Option<Arc<Analysed>> {
    let cached = LAST_PICTURE.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone();
    cached.filter(|a| a.key == *key)
}

/// `silhouette` with the settings and corrections of `mask`.
fn with_mask(mut silhouette: Silhouette, mask: &MaskSettings) -> Result<Silhouette, arap::Error> {
    silhouette.set_background(mask.background);
    silhouette.set_threshold(mask.threshold)?;
    silhouette.set_edits(mask.edits.clone())?;
    Ok(silhouette)
}

/// A picture's pixels at the texture's size: scaled down to at most
/// [`MAX_TEXTURE_SIDE`] on the longer side.
fn texture_pixels(picture: image::DynamicImage) -> image::RgbaImage {
    at_most(picture.into_rgba8(), MAX_TEXTURE_SIDE)
}

/// The mask tool's picture is at most this long: a quarter of a photo's
/// texture, as it is sent to the page and uploaded besides the texture.
pub const MAX_MASK_PICTURE_SIDE: u32 = 2048;

/// `rgba` scaled down to at most `longest` pixels on its longer side.
fn at_most(rgba: image::RgbaImage, longest: u32) -> image::RgbaImage {
    let (w, h) = rgba.dimensions();
    if w.max(h) > longest {
        // Area averaging: fast, and right for shrinking.
        let scale = f64::from(longest) / f64::from(w.max(h));
        let side = |s: u32| ((f64::from(s) * scale).round() as u32).clamp(1, longest);
        image::imageops::thumbnail(&rgba, side(w), side(h))
    } else {
        rgba
    }
}

/// A picture document's textures, for egui (alpha premultiplied): the one
/// its mesh is drawn with (cut out of the paper when `silhouette` removed
/// the background), and the picture as it is when that differs (at most
/// [`MAX_MASK_PICTURE_SIDE`] long).
fn textures(pixels: &image::RgbaImage, silhouette: &Silhouette) -> (ColorImage, Option<ColorImage>) {
    let colour_image = |rgba: &image::RgbaImage| {
        ColorImage::from_rgba_unmultiplied([rgba.width() as usize, rgba.height() as usize], rgba.as_raw())
    };
    match silhouette.cut_out(pixels) {
        Some(cut) => (colour_image(&cut), Some(colour_image(&at_most(pixels.clone(), MAX_MASK_PICTURE_SIDE)))),
        None => (colour_image(pixels), None),
    }
}

/// The pins of a document moved onto a new mesh of the same picture: each
/// pin keeps its *image* point (its rest position in `old`, which is a point
/// of the picture) and its target, so the pose is kept.
///
/// A point inside `new` becomes a barycentric handle there; a point outside
/// it (the outlines of two densities differ by up to a pixel or so) goes to
/// the nearest vertex of `new`. Pins that would land on the same handle as an
/// earlier one are dropped (a handle set may not repeat a point).
pub fn transfer_pins(old: &Mesh, pins: &[Pin], new: &Mesh) -> Vec<Pin> {
    let mut out: Vec<Pin> = Vec::with_capacity(pins.len());
    for pin in pins {
        let Ok(point) = pin.handle.position(old, old.positions()) else { continue };
        let handle = match new.locate(point) {
            Some((triangle, bary)) => Handle::Point { triangle, bary },
            None => match nearest_vertex(new.positions(), point) {
                Some(v) => Handle::Vertex(v),
                None => continue,
            },
        };
        let repeated = out
            .iter()
            .any(|p| p.handle.position(new, new.positions()).ok() == handle.position(new, new.positions()).ok());
        if !repeated {
            out.push(Pin { handle, ..pin.clone() });
        }
    }
    out
}

fn nearest_vertex(positions: &[DVec2], point: DVec2) -> Option<u32> {
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| (i, p.distance_squared(point)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i as u32)
}

/// The file name to suggest for a PNG export of `source`.
pub fn export_png_name(source: &PictureSource) -> String {
    let base = base_name(&source.file.name);
    let stem = base.rsplit_once('.').map_or(base, |(stem, _)| stem);
    format!("{}-deformed.png", if stem.is_empty() { "picture" } else { stem })
}

/// Renders a picture mesh with its vertices at `positions` to a PNG of the
/// source picture's size, with alpha, as `arap render` does without a size:
/// the output frame is the picture's frame, so the rest pose reproduces the
/// picture and parts dragged outside the frame are cut off.
///
/// `texcoords` / `texcoord_triangles` are the mesh's (as an OBJ holds them).
///
/// # Errors
/// A message naming the file when it cannot be decoded again or the counts
/// disagree.
pub fn export_png(
    source: &PictureSource,
    mesh: &Mesh,
    texcoords: &[DVec2],
    texcoord_triangles: Option<&[[u32; 3]]>,
    positions: &[DVec2],
) -> Result<Vec<u8>, String> {
    let name = base_name(&source.file.name);
    let fail = |e: arap::Error| format!("{name}: {e}");
    // Cut out of its paper at full size, as the editor shows it: the
    // picture is decoded once, for the texture and (unless this file was
    // the last analysed) its silhouette.
    let picture = arap::picture::decode_picture(&source.file.bytes).map_err(fail)?;
    let found = match last_analysed(&file_key(&source.file)) {
        Some(analysed) => analysed.silhouette.clone(),
        None => Silhouette::from_image(&picture, &SilhouetteOptions::default(), &mut |_| true).map_err(fail)?,
    };
    let silhouette = with_mask(found, &source.mask).map_err(fail)?;
    let texture = picture.into_rgba8();
    let texture = silhouette.cut_out(&texture).unwrap_or(texture);
    let textured =
        TexturedMesh::new(mesh.vertex_count(), mesh.triangles(), texcoords, texcoord_triangles).map_err(fail)?;
    let (width, height) = texture.dimensions();
    let frame =
        arap::picture::render_textured(&textured, positions, &texture, width, height, &View::picture(width, height))
            .map_err(fail)?;
    let mut png = Vec::new();
    frame
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("{name}: cannot write the PNG: {e}"))?;
    Ok(png)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::document::Document;
    use crate::model::model_from_picture;
    use arap::picture::MaskEdit;

    fn character() -> InputFile {
        let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/character.png")).unwrap();
        InputFile::new("character.png", bytes)
    }

    fn open(file: &InputFile, density: u32) -> Document {
        let meshed = mesh_picture_file(file, density, &MaskSettings::default(), true, &mut |_| true).unwrap();
        Document::new(model_from_picture(file.clone(), density, MaskSettings::default(), meshed).unwrap())
    }

    #[test]
    fn progress_is_monotonic_and_cancel_stops() {
        let file = character();
        let mut seen = Vec::new();
        mesh_picture_file(&file, 30, &MaskSettings::default(), true, &mut |f| {
            seen.push(f);
            true
        })
        .unwrap();
        assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
        assert_eq!(seen.last(), Some(&1.0));
        let mut calls = 0;
        let cancelled = mesh_picture_file(&file, 30, &MaskSettings::default(), true, &mut |_| {
            calls += 1;
            calls < 3
        });
        assert!(cancelled.unwrap_err().contains("cancelled"));
    }

    #[test]
    fn big_pictures_get_a_reduced_texture() {
        let picture = image::RgbaImage::from_fn(4300, 40, |x, _| image::Rgba([(x % 256) as u8, 90, 30, 255]));
        let mut png = Vec::new();
        picture.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        let meshed =
            mesh_picture_file(&InputFile::new("wide.png", png), 20, &MaskSettings::default(), true, &mut |_| true)
                .unwrap();
        assert_eq!((meshed.picture.width, meshed.picture.height), (4300, 40));
        assert_eq!(meshed.texture.map(|t| t.size), Some([MAX_TEXTURE_SIDE as usize, 38]));
    }

    #[test]
    fn remeshed_pins_keep_their_image_points_and_the_pose() {
        let file = character();
        let mut doc = open(&file, 30);
        // Three pins: two vertices and a point inside a triangle; drag one.
        let n = doc.rest().len();
        let inner = Handle::Point { triangle: (doc.triangles().len() / 2) as u32, bary: [0.2, 0.3, 0.5] };
        let handles = [Handle::Vertex(0), Handle::Vertex((n / 2) as u32), inner];
        for h in handles {
            let p = h.position(doc.mesh(), doc.rest()).unwrap();
            doc.add_pin(h, p);
        }
        doc.pins[2].target += DVec2::new(25.0, -40.0);
        doc.update().unwrap();
        let old_points: Vec<DVec2> =
            doc.pins.iter().map(|p| p.handle.position(doc.mesh(), doc.rest()).unwrap()).collect();

        let mut new = open(&file, 60);
        assert!(new.rest().len() > 2 * n, "a denser mesh: {} vs {n} vertices", new.rest().len());
        // The drag of pin 2 is undoable before and after the remesh.
        doc.push_undo({
            let mut before = doc.pins.clone();
            before[2].target -= DVec2::new(25.0, -40.0);
            before
        });
        new.adopt_pins(&doc);
        new.update().unwrap();
        assert_eq!(new.pins.len(), 3);
        for (k, (pin, old)) in new.pins.iter().zip(&old_points).enumerate() {
            let p = pin.handle.position(new.mesh(), new.rest()).unwrap();
            // Points inside both meshes map exactly; boundary vertices may
            // snap to the nearest vertex of the new outline.
            assert!(p.distance(*old) < 1.5, "pin {k} moved on the image: {p} vs {old}");
            assert_eq!(pin.target, doc.pins[k].target);
        }
        // The pose: sample image points inside both meshes and compare where
        // the two deformations put them.
        let mut worst: f64 = 0.0;
        let mut compared = 0;
        for (t, tri) in doc.triangles().iter().enumerate().step_by(7) {
            let centre = tri.iter().map(|&v| doc.rest()[v as usize]).sum::<DVec2>() / 3.0;
            let Some((nt, bary)) = new.mesh().locate(centre) else { continue };
            let old_at = Handle::Point { triangle: t as u32, bary: [1.0 / 3.0; 3] }
                .position(doc.mesh(), &doc.positions)
                .unwrap();
            let new_at = Handle::Point { triangle: nt, bary }.position(new.mesh(), &new.positions).unwrap();
            worst = worst.max(old_at.distance(new_at));
            compared += 1;
        }
        assert!(compared > 20);
        let size = f64::from(doc.picture.as_ref().unwrap().height);
        assert!(worst < 0.03 * size, "the pose changed by {worst} px (picture {size} px high)");

        // Undo on the new mesh: pin 2 back at its image point's rest position.
        assert!(new.undo());
        new.update().unwrap();
        let p = new.pins[2].handle.position(new.mesh(), new.rest()).unwrap();
        assert!(new.pins[2].target.distance(p) < 1e-9 && p.distance(old_points[2]) < 1e-9);
        assert!(
            new.positions.iter().zip(new.rest()).all(|(a, b)| a.distance(*b) < 1e-6),
            "undo restored the rest pose"
        );
        assert!(new.redo());
    }

    /// A photo of a drawing: two ink discs that touch (at x = 120) on
    /// noisy paper, as a JPEG.
    fn touching_blobs() -> InputFile {
        let picture = image::RgbImage::from_fn(240, 160, |x, y| {
            let (fx, fy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let ink = (fx - 88.0).hypot(fy - 80.0) < 34.0 || (fx - 152.0).hypot(fy - 80.0) < 34.0;
            let noise = ((x * 7919 + y * 104_729) % 13) as u8;
            if ink { image::Rgb([40 + noise, 36, 60]) } else { image::Rgb([232 + noise, 228 + noise / 2, 214]) }
        });
        let mut jpeg = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 90).encode_image(&picture).unwrap();
        InputFile::new("blobs.jpg", jpeg)
    }

    /// How many connected parts the triangles of `mesh` make.
    fn mesh_parts(mesh: &Mesh) -> usize {
        let mut parent: Vec<usize> = (0..mesh.vertex_count()).collect();
        fn root(parent: &mut [usize], mut v: usize) -> usize {
            while parent[v] != v {
                parent[v] = parent[parent[v]];
                v = parent[v];
            }
            v
        }
        for t in mesh.triangles() {
            for k in 1..3 {
                let (a, b) = (root(&mut parent, t[0] as usize), root(&mut parent, t[k] as usize));
                parent[a] = b;
            }
        }
        let mut roots: Vec<usize> = (0..parent.len()).map(|v| root(&mut parent, v)).collect();
        roots.sort_unstable();
        roots.dedup();
        roots.len()
    }

    /// What the app does when a document's mask changed: mesh the picture
    /// again with the wanted settings and move the pins onto the new mesh.
    fn remesh(doc: &mut Document) -> Document {
        assert!(doc.take_mask_change(), "the correction asks for a remesh");
        let source = doc.picture.clone().unwrap();
        let mask = doc.mask().clone();
        let meshed = mesh_picture_file(&source.file, source.density, &mask, false, &mut |_| true).unwrap();
        assert!(meshed.texture.is_none());
        let mut new = Document::new(model_from_picture(source.file, source.density, mask, meshed).unwrap());
        new.adopt_pins(doc);
        new.update().unwrap();
        new
    }

    fn rest_points(doc: &Document) -> Vec<DVec2> {
        doc.pins.iter().map(|p| p.handle.position(doc.mesh(), doc.rest()).unwrap()).collect()
    }

    #[test]
    fn a_cut_separates_touching_parts_and_the_pins_keep_their_picture_points() {
        let file = touching_blobs();
        let mut doc = open(&file, 40);
        let info = doc.picture.as_ref().unwrap().silhouette.clone().unwrap();
        assert_eq!(info.source, arap::picture::SilhouetteSource::RemovedBackground);
        assert_eq!((info.parts, mesh_parts(doc.mesh())), (1, 1), "the discs touch");
        let inside = info.inside_fraction();
        // Two discs of radius 34 in 240 x 160, a little less where they overlap.
        assert!((0.16..0.2).contains(&inside), "{inside}");
        // A pin in each disc, the right one dragged.
        for x in [88.0, 152.0] {
            let p = DVec2::new(x, 80.0);
            let (triangle, bary) = doc.mesh().locate(p).unwrap();
            doc.add_pin(Handle::Point { triangle, bary }, p);
        }
        doc.pins[1].target += DVec2::new(30.0, 10.0);
        doc.update().unwrap();
        let before = rest_points(&doc);

        // The cut, drawn top to bottom where they touch (picture coordinates, y up).
        let mut mask = doc.mask().clone();
        mask.edits.push(MaskEdit::Cut { points: vec![DVec2::new(120.0, 150.0), DVec2::new(120.0, 10.0)], width: 2.0 });
        doc.set_mask(mask);
        let mut cut = remesh(&mut doc);
        let info = cut.picture.as_ref().unwrap().silhouette.clone().unwrap();
        assert_eq!(info.parts, 2);
        assert_eq!(mesh_parts(cut.mesh()), 2, "two parts of the mesh");
        assert!(cut.rest().iter().all(|p| (p.x - 120.0).abs() >= 0.9), "no vertex on the cut line");
        for (p, q) in rest_points(&cut).iter().zip(&before) {
            assert!(p.distance(*q) < 1e-6, "a pin moved on the picture: {p} vs {q}");
        }
        assert_eq!(cut.pins[1].target, doc.pins[1].target, "the pose is kept");
        // Apart now, the dragged disc no longer pulls the other.
        let left = cut.mesh().locate(DVec2::new(70.0, 80.0)).unwrap();
        let at = Handle::Point { triangle: left.0, bary: left.1 }.position(cut.mesh(), &cut.positions).unwrap();
        assert!(at.distance(DVec2::new(70.0, 80.0)) < 1e-6, "the left disc moved to {at}");

        // A threshold below the paper's noise takes paper too.
        let mut mask = cut.mask().clone();
        mask.threshold = Some(0.02);
        cut.set_mask(mask);
        let mut loose = remesh(&mut cut);
        let loose_info = loose.picture.as_ref().unwrap().silhouette.clone().unwrap();
        let (more, before_fraction) = (loose_info.inside_fraction(), info.inside_fraction());
        assert!(more > before_fraction + 0.05, "{more} vs {before_fraction}");
        assert_eq!(loose_info.threshold, Some(0.02));
        assert!(loose_info.automatic_threshold.is_some_and(|a| a > 0.1));

        // Undo: the threshold, then the cut, each a remesh with the pins kept.
        assert!(loose.undo());
        let mut undone = remesh(&mut loose);
        assert_eq!(undone.picture.as_ref().unwrap().silhouette.as_ref().unwrap().parts, 2);
        assert!(undone.undo());
        let mut whole = remesh(&mut undone);
        assert!(whole.mask().edits.is_empty());
        assert_eq!(mesh_parts(whole.mesh()), 1);
        for (p, q) in rest_points(&whole).iter().zip(&before) {
            assert!(p.distance(*q) < 1e-6, "a pin moved on the picture: {p} vs {q}");
        }
        // And redo brings the cut back.
        assert!(whole.redo());
        let again = remesh(&mut whole);
        assert_eq!(mesh_parts(again.mesh()), 2);
    }

    #[test]
    fn a_failed_correction_is_dropped() {
        let file = touching_blobs();
        let mut doc = open(&file, 30);
        // Everything painted out: nothing left to mesh.
        let mut mask = doc.mask().clone();
        mask.edits.push(MaskEdit::Remove { points: vec![DVec2::new(120.0, 80.0)], radius: 400.0 });
        doc.set_mask(mask.clone());
        assert!(doc.take_mask_change() && doc.can_undo());
        assert!(mesh_picture_file(&file, 30, &mask, false, &mut |_| true).unwrap_err().contains("blobs.jpg"));
        doc.mask_failed();
        assert!(doc.mask().is_default() && !doc.can_undo());
    }

    /// A picture document's PNG export as posed, decoded, and its picture.
    fn export_as_posed(doc: &Document) -> (image::RgbaImage, image::RgbaImage) {
        let source = doc.picture.clone().unwrap();
        let png =
            export_png(&source, doc.mesh(), &doc.obj.texcoords, doc.obj.texcoord_triangles.as_deref(), &doc.positions)
                .unwrap();
        let out = image::load_from_memory(&png).unwrap().into_rgba8();
        (out, arap::picture::decode_image(&source.file.bytes).unwrap())
    }

    #[test]
    fn a_photo_of_a_drawing_is_textured_cut_out_of_its_paper_and_exported_so() {
        let file = touching_blobs();
        let alpha = |image: &ColorImage, x: usize, y: usize| image.pixels[y * image.size[0] + x].a();
        let meshed = mesh_picture_file(&file, 30, &MaskSettings::default(), true, &mut |_| true).unwrap();
        assert_eq!(meshed.silhouette.source, arap::picture::SilhouetteSource::RemovedBackground);
        let texture = meshed.texture.as_ref().unwrap();
        let whole = meshed.picture_texture.as_ref().expect("the picture as it is, for the mask tool");
        assert_eq!(texture.size, whole.size);
        // Paper transparent, ink opaque; the mask tool's picture is all there.
        assert_eq!((alpha(texture, 5, 5), alpha(texture, 120, 20)), (0, 0));
        assert_eq!((alpha(texture, 88, 80), alpha(texture, 152, 80)), (255, 255));
        assert!(whole.pixels.iter().all(|p| p.a() == 255));
        // The PNG export of the rest pose: the blobs as they are, no paper
        // (the mesh covers up to a pixel or so beyond them).
        let doc = Document::new(model_from_picture(file.clone(), 30, MaskSettings::default(), meshed).unwrap());
        let (out, original) = export_as_posed(&doc);
        let light = |p: &image::Rgba<u8>| f64::from(p[3]) / 255.0 * f64::from(p[0]);
        for y in 0..160u32 {
            for x in 0..240u32 {
                let (fx, fy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
                let r = (fx - 88.0).hypot(fy - 80.0).min((fx - 152.0).hypot(fy - 80.0));
                let p = out.get_pixel(x, y);
                if r < 31.0 {
                    assert_eq!(p[3], 255, "ink at ({x}, {y})");
                    assert!(p.0[..3].iter().zip(&original.get_pixel(x, y).0).all(|(a, b)| a.abs_diff(*b) <= 3));
                } else if r > 35.0 {
                    // Over black, the paper (red 232) would show as light.
                    assert!(light(p) < 40.0, "paper shows at ({x}, {y}): {p:?}");
                }
            }
        }
        // A correction cuts the texture out anew: the left blob removed.
        let removed = MaskSettings {
            edits: vec![MaskEdit::Remove { points: vec![DVec2::new(88.0, 80.0)], radius: 40.0 }],
            ..MaskSettings::default()
        };
        let recut = mesh_picture_file(&file, 30, &removed, true, &mut |_| true).unwrap();
        let texture = recut.texture.as_ref().unwrap();
        assert_eq!((alpha(texture, 88, 80), alpha(texture, 152, 80)), (0, 255));
    }

    #[test]
    fn export_of_the_rest_pose_reproduces_the_picture() {
        let file = character();
        let doc = open(&file, 40);
        let source = doc.picture.clone().unwrap();
        let (out, original) = export_as_posed(&doc);
        assert_eq!(out.dimensions(), original.dimensions());
        // PSNR over the opaque region of the source.
        let (mut sum, mut n) = (0.0f64, 0u64);
        for (a, b) in original.pixels().zip(out.pixels()) {
            if a[3] == 255 {
                for c in 0..4 {
                    let d = f64::from(a[c]) - f64::from(b[c]);
                    sum += d * d;
                }
                n += 4;
            }
        }
        assert!(n > 1000);
        let mse = sum / n as f64;
        let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
        assert!(psnr >= 30.0, "PSNR {psnr:.1} dB");
        assert_eq!(export_png_name(&source), "character-deformed.png");
    }
}
