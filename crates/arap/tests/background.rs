//! Background removal on generated photos of drawings: outlines with the
//! paper they enclose, filled drawings, stick figures, on paper lit
//! unevenly with a shadow at one side, fibres, noise and JPEG; and the
//! corrections an editor makes (threshold, brush, cut).
#![cfg(feature = "image")]
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod support;

use arap::DVec2;
use arap::picture::{self, Background, MaskEdit, PictureMeshOptions, Silhouette, SilhouetteOptions, SilhouetteSource};
use support::drawings::{self, Drawing, Sheet};
use support::fidelity;

/// The silhouette's mask at picture resolution (these pictures are small
/// enough for one cell per pixel).
fn pixels(silhouette: &Silhouette) -> Vec<bool> {
    let mask = silhouette.mask();
    assert_eq!(mask.block(), 1);
    (0..mask.rows()).flat_map(|r| (0..mask.columns()).map(move |c| (c, r))).map(|(c, r)| mask.is_inside(c, r)).collect()
}

fn find(photo: &drawings::Photo, options: &SilhouetteOptions) -> Silhouette {
    let decoded = picture::decode_picture(&photo.bytes).unwrap();
    Silhouette::from_image(&decoded, options, &mut |_| true).unwrap()
}

/// Half the default minimum thickness of a `longer`-pixel picture.
fn min_radius(longer: u32) -> f64 {
    0.5 * SilhouetteOptions::default().min_thickness * f64::from(longer)
}

fn check(drawing: &Drawing, sheet: &Sheet) {
    let photo = drawings::photograph(drawing, sheet);
    let silhouette = find(&photo, &SilhouetteOptions::default());
    assert_eq!(silhouette.source(), SilhouetteSource::RemovedBackground, "{}: {sheet:?}", drawing.name);
    let truth = drawing.truth(min_radius(drawing.width.max(drawing.height)));
    let found = pixels(&silhouette);
    let overlap = fidelity::iou(&found, &truth);
    eprintln!(
        "{} on {sheet:?}: IoU {overlap:.4}, {} parts, threshold {:?}",
        drawing.name,
        silhouette.part_count(),
        silhouette.threshold()
    );
    assert!(overlap >= 0.9, "{}: IoU {overlap}", drawing.name);
    assert_eq!(silhouette.part_count(), drawing.parts, "{}: parts", drawing.name);
    // The mesh has the same parts.
    let mesh = picture::mesh_silhouette(&silhouette, &PictureMeshOptions::default(), &mut |_| true).unwrap();
    assert_eq!(mesh.mesh.topology().component_count(), drawing.parts, "{}: mesh parts", drawing.name);
}

fn sheets() -> Vec<Sheet> {
    let phone = Sheet::default();
    vec![
        phone,
        // A clean scan.
        Sheet { gradient: 0.0, shadow: 0.0, texture: 0.0, noise: 0.0, blur: 1.0, jpeg_quality: None, ..phone },
        // A dim, noisy photo with a deep shadow, heavily compressed.
        Sheet {
            gradient: 0.35,
            shadow: 0.45,
            shadow_width: 0.2,
            noise: 5.0,
            jpeg_quality: Some(60),
            seed: 11,
            ..phone
        },
        // Yellowed paper on the other exposure.
        Sheet { paper: [0.9, 0.85, 0.7], gradient: 0.15, seed: 3, ..phone },
    ]
}

#[test]
fn an_outline_drawing_is_cut_out_with_the_paper_it_encloses() {
    for sheet in sheets() {
        check(&drawings::outline_figure(800, 600), &sheet);
    }
}

#[test]
fn a_filled_drawing_and_a_ball_apart_stay_two_parts() {
    for sheet in sheets() {
        check(&drawings::filled_figure(800, 600), &sheet);
    }
}

#[test]
fn a_stick_figure_becomes_thick_enough_to_drag() {
    for sheet in sheets() {
        let drawing = drawings::stick_figure(800, 600);
        check(&drawing, &sheet);
        // Every drawn stroke pixel is kept, and the lines are at least the minimum thickness.
        let photo = drawings::photograph(&drawing, &sheet);
        let found = pixels(&find(&photo, &SilhouetteOptions::default()));
        let drawn = drawing.truth(0.0);
        let missed = drawn.iter().zip(&found).filter(|(d, f)| **d && !**f).count();
        assert!(missed * 100 <= drawn.iter().filter(|d| **d).count(), "{missed} stroke pixels lost");
        // Across the body line (x = 360, from y = 175 to 360): a band about 2 · 3.2 px wide.
        let row = 270 * 800;
        let width = (340..380).filter(|&x| found[row + x]).count();
        assert!((6..=10).contains(&width), "body line {width} px wide");
    }
}

#[test]
fn two_figures_drawn_apart_stay_apart() {
    for sheet in sheets() {
        check(&drawings::two_figures(900, 500), &sheet);
    }
}

#[test]
fn a_scene_keeps_the_whole_picture_under_auto() {
    let scene = drawings::scene(640, 480);
    let silhouette = find(&scene, &SilhouetteOptions::default());
    assert_eq!(silhouette.source(), SilhouetteSource::WholePicture);
    assert!(silhouette.can_remove_background());
    assert_eq!(silhouette.mask().inside_count(), silhouette.mask().cells().len());
    let mesh = picture::mesh_from_png_bytes(&scene.bytes, &PictureMeshOptions::default()).unwrap();
    let (lo, hi) = mesh.mesh.bounds();
    assert_eq!((lo, hi), (DVec2::ZERO, DVec2::new(640.0, 480.0)));
}

#[test]
fn a_picture_with_alpha_uses_its_alpha_under_auto_and_remove() {
    let shape = drawings::hand();
    let mut png = Vec::new();
    shape.image.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    for background in [Background::Auto, Background::Remove] {
        let decoded = picture::decode_picture(&png).unwrap();
        let silhouette =
            Silhouette::from_image(&decoded, &SilhouetteOptions::default().with_background(background), &mut |_| true)
                .unwrap();
        assert_eq!(silhouette.source(), SilhouetteSource::Alpha);
        assert_eq!(pixels(&silhouette), shape.mask, "{background:?}: alpha > 0.5 exactly");
    }
    // Keep: the whole rectangle.
    let decoded = picture::decode_picture(&png).unwrap();
    let keep = SilhouetteOptions::default().with_background(Background::Keep);
    let whole = Silhouette::from_image(&decoded, &keep, &mut |_| true).unwrap();
    assert_eq!(whole.source(), SilhouetteSource::WholePicture);
}

#[test]
fn keep_and_remove_are_obeyed_and_remove_on_a_blank_sheet_says_so() {
    let photo = drawings::photograph(&drawings::outline_figure(400, 300), &Sheet::default());
    let keep = find(&photo, &SilhouetteOptions::default().with_background(Background::Keep));
    assert_eq!(keep.source(), SilhouetteSource::WholePicture);
    let blank = Drawing { name: "blank", width: 400, height: 300, pieces: Vec::new(), parts: 0 };
    let blank = drawings::photograph(&blank, &Sheet::default());
    // Auto finds nothing and keeps the whole sheet; Remove finds nothing and says so.
    assert_eq!(find(&blank, &SilhouetteOptions::default()).source(), SilhouetteSource::WholePicture);
    let remove = PictureMeshOptions::default().with_background(Background::Remove);
    let error = picture::mesh_from_png_bytes(&blank.bytes, &remove).unwrap_err().to_string();
    assert!(error.contains("nothing was found"), "{error}");
    // A threshold out of range is refused.
    let bad = PictureMeshOptions::default().with_threshold(Some(1.5));
    assert!(matches!(
        picture::mesh_from_png_bytes(&photo.bytes, &bad),
        Err(arap::Error::BadOption { option: "threshold", .. })
    ));
}

/// Two filled discs drawn touching, on a phone photo.
fn touching_discs() -> drawings::Photo {
    let drawing = Drawing {
        name: "touching discs",
        width: 400,
        height: 240,
        pieces: vec![drawings::Piece::filled([0.2, 0.3, 0.8], 2.0, |p| {
            drawings::circle(p, [130.0, 120.0], 70.0).min(drawings::circle(p, [270.0, 120.0], 70.0))
        })],
        parts: 1,
    };
    drawings::photograph(&drawing, &Sheet::default())
}

#[test]
fn a_cut_separates_touching_parts_and_the_mesh_follows() {
    let mut silhouette = find(&touching_discs(), &SilhouetteOptions::default());
    assert_eq!(silhouette.part_count(), 1);
    // A cut from top to bottom where they touch (x = 200), in mesh coordinates (y up).
    let cut = MaskEdit::Cut { points: vec![DVec2::new(200.0, 240.0), DVec2::new(201.0, 0.0)], width: 2.0 };
    silhouette.edit(cut.clone()).unwrap();
    assert_eq!(silhouette.part_count(), 2);
    let options = PictureMeshOptions::default();
    for density in [10, 40, 120] {
        let mesh =
            picture::mesh_silhouette(&silhouette, &options.clone().with_density(density), &mut |_| true).unwrap();
        assert_eq!(mesh.mesh.topology().component_count(), 2, "density {density}: the margin bridged the cut");
    }
    // A new threshold keeps the cut; undo takes it back.
    silhouette.set_threshold(Some(0.3)).unwrap();
    assert_eq!(silhouette.part_count(), 2);
    assert_eq!(silhouette.undo_edit(), Some(cut));
    assert_eq!(silhouette.part_count(), 1);
}

#[test]
fn the_brush_adds_and_removes_and_the_threshold_is_cheap_to_change() {
    let photo = drawings::photograph(&drawings::outline_figure(400, 300), &Sheet::default());
    let mut silhouette = find(&photo, &SilhouetteOptions::default());
    let automatic = silhouette.automatic_threshold().unwrap();
    assert!((0.05..0.9).contains(&automatic), "{automatic}");
    assert_eq!(silhouette.threshold(), Some(automatic));
    let before = silhouette.mask().inside_count();
    // Paint a disc in the empty top-left corner (mesh y up: near y = 300).
    let corner = DVec2::new(30.0, 270.0);
    assert!(!silhouette.mask().contains(corner));
    silhouette.edit(MaskEdit::Add { points: vec![corner], radius: 12.0 }).unwrap();
    assert!(silhouette.mask().contains(corner));
    assert_eq!(silhouette.part_count(), 2);
    let added = silhouette.mask().inside_count() - before;
    let disc = std::f64::consts::PI * 144.0;
    assert!((added as f64 - disc).abs() < 0.1 * disc, "{added} cells for a disc of {disc}");
    // Erase it again with a stroke through it.
    silhouette
        .edit(MaskEdit::Remove { points: vec![DVec2::new(10.0, 270.0), DVec2::new(50.0, 270.0)], radius: 14.0 })
        .unwrap();
    assert!(!silhouette.mask().contains(corner));
    assert_eq!(silhouette.mask().inside_count(), before);
    assert_eq!(silhouette.edits().len(), 2);
    // A high threshold loses the faint parts, a low one takes paper noise; edits stay.
    silhouette.set_threshold(Some(0.95)).unwrap();
    let high = silhouette.mask().inside_count();
    silhouette.set_threshold(None).unwrap();
    assert_eq!(silhouette.mask().inside_count(), before);
    assert!(high < before);
    assert!(silhouette.set_threshold(Some(f32::NAN)).is_err());
    assert!(silhouette.edit(MaskEdit::Add { points: vec![], radius: 3.0 }).is_err());
    // Keep, then remove again: the same silhouette.
    silhouette.set_background(Background::Keep);
    assert_eq!(silhouette.source(), SilhouetteSource::WholePicture);
    silhouette.set_background(Background::Remove);
    assert_eq!(silhouette.mask().inside_count(), before);
}

/// Over the editor's dark canvas, the mean luminance of the pixels the
/// mesh covers outside the silhouette (its margin: within 2 px), for the
/// cut-out texture and for the photo as it is.
fn fringe_luminance(silhouette: &Silhouette, photo: &image::RgbaImage, cut: &image::RgbaImage) -> (f64, f64) {
    let found = pixels(silhouette);
    let (w, h) = (photo.width() as i64, photo.height() as i64);
    let canvas = [44.0, 47.0, 54.0];
    let luminance = |c: [f64; 3]| 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
    let (mut cut_sum, mut photo_sum, mut n) = (0.0, 0.0, 0.0);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let near = !found[i]
                && (-2..=2i64).any(|dy| {
                    (-2..=2i64).any(|dx| {
                        let (nx, ny) = (x + dx, y + dy);
                        nx >= 0 && ny >= 0 && nx < w && ny < h && found[(ny * w + nx) as usize]
                    })
                });
            if !near {
                continue;
            }
            let p = cut.get_pixel(x as u32, y as u32).0;
            let a = f64::from(p[3]) / 255.0;
            cut_sum += luminance(std::array::from_fn(|k| a * f64::from(p[k]) + (1.0 - a) * canvas[k]));
            photo_sum += luminance(std::array::from_fn(|k| f64::from(photo.get_pixel(x as u32, y as u32).0[k])));
            n += 1.0;
        }
    }
    (cut_sum / n, photo_sum / n)
}

#[test]
fn the_cut_out_shows_the_drawing_without_its_paper() {
    for (drawing, sheet) in [
        (drawings::outline_figure(800, 600), Sheet::default()),
        (drawings::stick_figure(800, 600), Sheet::default()),
        (drawings::filled_figure(800, 600), sheets()[2]),
    ] {
        let photo = drawings::photograph(&drawing, &sheet);
        let silhouette = find(&photo, &SilhouetteOptions::default());
        let rgba = photo.rgba();
        let cut = silhouette.cut_out(&rgba).expect("a removed background is cut out");
        assert_eq!(cut.dimensions(), rgba.dimensions());
        let found = pixels(&silhouette);
        let drawn = drawing.truth(0.0);
        // What is drawn (and found) is opaque.
        let drawn_found: Vec<usize> = (0..found.len()).filter(|&i| found[i] && drawn[i]).collect();
        let opaque = drawn_found.iter().filter(|&&i| cut.as_raw()[4 * i + 3] == 255).count();
        assert!(
            opaque * 100 >= 99 * drawn_found.len(),
            "{}: {opaque} of {} drawn pixels opaque",
            drawing.name,
            drawn_found.len()
        );
        // The paper inside the mesh only because thin strokes were inflated
        // (2 px or more from any drawn pixel) is transparent.
        let w = drawing.width as usize;
        let near_drawn = |i: usize| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            (-2..=2i64).any(|dy| {
                (-2..=2i64).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0
                        && ny >= 0
                        && (nx as usize) < w
                        && (ny as usize) < found.len() / w
                        && drawn[ny as usize * w + nx as usize]
                })
            })
        };
        let inflated: Vec<usize> = (0..found.len()).filter(|&i| found[i] && !near_drawn(i)).collect();
        // Paper enclosed by an outline is drawn (the truth counts it); the
        // rest of `inflated` is the bands around strokes.
        let shown = inflated.iter().filter(|&&i| cut.as_raw()[4 * i + 3] > 25).count();
        assert!(
            shown * 20 <= inflated.len().max(1),
            "{}: {shown} of {} inflated paper pixels show",
            drawing.name,
            inflated.len()
        );
        // No light fringe where the mesh reaches past the silhouette.
        let (cut_fringe, photo_fringe) = fringe_luminance(&silhouette, &rgba, &cut);
        eprintln!(
            "{}: {} inflated paper pixels ({shown} shown); fringe luminance {cut_fringe:.0} cut out, {photo_fringe:.0} as photographed",
            drawing.name,
            inflated.len()
        );
        assert!(
            cut_fringe < 60.0 && photo_fringe > 120.0,
            "{}: fringe {cut_fringe} (photo {photo_fringe})",
            drawing.name
        );
        // At the texture's scale (a quarter of the pixels) as well.
        let small = image::imageops::thumbnail(&rgba, 400, 300);
        let cut_small = silhouette.cut_out(&small).unwrap();
        assert_eq!(cut_small.dimensions(), (400, 300));
        let cover = |image: &image::RgbaImage| {
            image.pixels().map(|p| f64::from(p.0[3])).sum::<f64>() / (255.0 * f64::from(image.width() * image.height()))
        };
        let (full, quarter) = (cover(&cut), cover(&cut_small));
        assert!((quarter / full - 1.0).abs() < 0.15, "{}: cover {quarter} at a quarter, {full} in full", drawing.name);
    }
}

#[test]
fn pictures_with_alpha_or_kept_whole_are_not_cut_out() {
    let shape = drawings::hand();
    let alpha = Silhouette::from_rgba(
        shape.image.width(),
        shape.image.height(),
        shape.image.as_raw(),
        &SilhouetteOptions::default(),
        &mut |_| true,
    )
    .unwrap();
    assert!(alpha.cut_out(&shape.image).is_none());
    let photo = drawings::photograph(&drawings::outline_figure(400, 300), &Sheet::default());
    let kept = find(&photo, &SilhouetteOptions::default().with_background(Background::Keep));
    assert!(kept.cut_out(&photo.rgba()).is_none());
}
