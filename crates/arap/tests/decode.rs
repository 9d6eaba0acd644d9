//! Pictures decoded as a person sees them: upright (EXIF orientation) and
//! in sRGB (ICC profiles), checked against independent formulas.
#![cfg(feature = "image")]
#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use arap::picture::{self, PictureMeshOptions, mesh_from_png_bytes};
use image::{ImageEncoder, Rgb, RgbImage};

/// The picture as it should be seen: 48 x 32, a colour per quadrant.
fn upright() -> RgbImage {
    RgbImage::from_fn(48, 32, |x, y| match (x < 24, y < 16) {
        (true, true) => Rgb([220, 30, 30]),
        (false, true) => Rgb([30, 200, 40]),
        (true, false) => Rgb([30, 40, 210]),
        (false, false) => Rgb([230, 220, 30]),
    })
}

/// The stored (sensor) picture that EXIF orientation `tag` turns into
/// `shown`: for each shown pixel, where the EXIF specification stores it.
fn stored_for(shown: &RgbImage, tag: u16) -> RgbImage {
    let (dw, dh) = shown.dimensions();
    let (sw, sh) = if tag >= 5 { (dh, dw) } else { (dw, dh) };
    let mut stored = RgbImage::new(sw, sh);
    for y in 0..dh {
        for x in 0..dw {
            let (sx, sy) = match tag {
                1 => (x, y),
                2 => (sw - 1 - x, y),
                3 => (sw - 1 - x, sh - 1 - y),
                4 => (x, sh - 1 - y),
                5 => (y, x),
                6 => (y, sh - 1 - x),
                7 => (sw - 1 - y, sh - 1 - x),
                8 => (sw - 1 - y, x),
                _ => unreachable!(),
            };
            stored.put_pixel(sx, sy, *shown.get_pixel(x, y));
        }
    }
    stored
}

/// A TIFF header with one IFD holding the orientation tag (0x0112, SHORT).
fn exif_orientation(tag: u16, big_endian: bool) -> Vec<u8> {
    let u16b = |v: u16| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
    let u32b = |v: u32| if big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
    let mut tiff = if big_endian { b"MM\0\x2a".to_vec() } else { b"II\x2a\0".to_vec() };
    tiff.extend(u32b(8)); // the first IFD follows the header
    tiff.extend(u16b(1)); // one entry
    tiff.extend(u16b(0x0112));
    tiff.extend(u16b(3)); // SHORT
    tiff.extend(u32b(1)); // one value
    tiff.extend(u16b(tag));
    tiff.extend([0, 0]); // the value field's padding
    tiff.extend(u32b(0)); // no next IFD
    tiff
}

/// A JPEG of `image` with an APP1 Exif segment, written by hand right after
/// SOI as cameras do.
fn jpeg_with_orientation(image: &RgbImage, tag: u16, big_endian: bool) -> Vec<u8> {
    let mut jpeg = Vec::new();
    image.write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95)).unwrap();
    assert_eq!(&jpeg[..2], &[0xff, 0xd8]);
    let mut payload = b"Exif\0\0".to_vec();
    payload.extend(exif_orientation(tag, big_endian));
    let mut segment = vec![0xff, 0xe1];
    segment.extend(((payload.len() + 2) as u16).to_be_bytes());
    segment.extend(payload);
    let mut out = jpeg[..2].to_vec();
    out.extend(segment);
    out.extend(&jpeg[2..]);
    out
}

#[test]
fn every_exif_orientation_is_shown_upright() {
    let shown = upright();
    for tag in 1..=8u16 {
        let stored = stored_for(&shown, tag);
        let jpeg = jpeg_with_orientation(&stored, tag, tag % 2 == 0);
        let decoded = picture::decode_image(&jpeg).unwrap();
        assert_eq!(decoded.dimensions(), (48, 32), "orientation {tag}");
        // The middle of each quadrant, within JPEG error.
        for (x, y) in [(12, 8), (36, 8), (12, 24), (36, 24)] {
            let (got, want) = (decoded.get_pixel(x, y), shown.get_pixel(x, y));
            let error: i32 = (0..3).map(|k| (i32::from(got[k]) - i32::from(want[k])).abs()).max().unwrap();
            assert!(error <= 24, "orientation {tag} at ({x}, {y}): {got:?} vs {want:?}");
        }
        // A portrait sensor picture of a landscape scene is meshed upright too.
        let mesh = mesh_from_png_bytes(&jpeg, &PictureMeshOptions::default()).unwrap();
        assert_eq!((mesh.width, mesh.height), (48, 32), "orientation {tag}");
    }
}

/// sRGB's transfer function and its inverse (IEC 61966-2-1).
fn srgb_decode(v: f64) -> f64 {
    if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
}

fn srgb_encode(v: f64) -> f64 {
    if v <= 0.003_130_8 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 }
}

type Matrix = [[f64; 3]; 3];

fn multiply(a: &Matrix, b: &Matrix) -> Matrix {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn inverse(m: &Matrix) -> Matrix {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let mut inv = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (a, b) = ((j + 1) % 3, (j + 2) % 3);
            let (c, d) = ((i + 1) % 3, (i + 2) % 3);
            inv[i][j] = (m[a][c] * m[b][d] - m[a][d] * m[b][c]) / det;
        }
    }
    inv
}

/// RGB → XYZ of a space with these primaries and a D65 white (the textbook
/// construction: scale the primaries' XYZ so that white is RGB (1, 1, 1)).
fn rgb_to_xyz(primaries: [[f64; 2]; 3]) -> Matrix {
    let xyz = |[x, y]: [f64; 2]| [x / y, 1.0, (1.0 - x - y) / y];
    let columns = primaries.map(xyz);
    let p: Matrix = [0, 1, 2].map(|i| [columns[0][i], columns[1][i], columns[2][i]]);
    let white = xyz([0.3127, 0.3290]);
    let inv = inverse(&p);
    let s: Vec<f64> = (0..3).map(|i| (0..3).map(|k| inv[i][k] * white[k]).sum()).collect();
    [0, 1, 2].map(|i| [p[i][0] * s[0], p[i][1] * s[1], p[i][2] * s[2]])
}

const SRGB: [[f64; 2]; 3] = [[0.64, 0.33], [0.30, 0.60], [0.15, 0.06]];

/// `colour` (8-bit, encoded with `decode` in a space with `primaries`) in sRGB.
fn to_srgb(colour: [u8; 3], primaries: [[f64; 2]; 3], decode: impl Fn(f64) -> f64) -> [f64; 3] {
    let m = multiply(&inverse(&rgb_to_xyz(SRGB)), &rgb_to_xyz(primaries));
    let linear = colour.map(|c| decode(f64::from(c) / 255.0));
    [0, 1, 2].map(|i| 255.0 * srgb_encode((0..3).map(|k| m[i][k] * linear[k]).sum::<f64>().clamp(0.0, 1.0)))
}

const PATCHES: [[u8; 3]; 6] =
    [[180, 120, 90], [90, 160, 120], [120, 110, 200], [200, 190, 80], [128, 128, 128], [240, 235, 225]];

/// A picture of the patches, 16 x 16 pixels each.
fn patches() -> RgbImage {
    RgbImage::from_fn(16 * PATCHES.len() as u32, 16, |x, _| Rgb(PATCHES[(x / 16) as usize]))
}

fn png_with_profile(image: &RgbImage, icc: Vec<u8>) -> Vec<u8> {
    let mut png = Vec::new();
    let mut encoder = image::codecs::png::PngEncoder::new(&mut png);
    encoder.set_icc_profile(icc).unwrap();
    encoder.write_image(image.as_raw(), image.width(), image.height(), image::ExtendedColorType::Rgb8).unwrap();
    png
}

#[test]
fn display_p3_and_adobe_rgb_pictures_are_converted_to_srgb() {
    let p3 = [[0.680, 0.320], [0.265, 0.690], [0.150, 0.060]];
    let adobe = [[0.64, 0.33], [0.21, 0.71], [0.15, 0.06]];
    let adobe_gamma = 563.0 / 256.0;
    type Case = (&'static str, Vec<u8>, [[f64; 2]; 3], Box<dyn Fn(f64) -> f64>);
    let cases: [Case; 2] = [
        ("Display P3", moxcms::ColorProfile::new_display_p3().encode().unwrap(), p3, Box::new(srgb_decode)),
        (
            "Adobe RGB",
            moxcms::ColorProfile::new_adobe_rgb().encode().unwrap(),
            adobe,
            Box::new(move |v: f64| v.powf(adobe_gamma)),
        ),
    ];
    for (name, icc, primaries, decode) in cases {
        let decoded = picture::decode_image(&png_with_profile(&patches(), icc)).unwrap();
        let mut shifted = false;
        for (k, &colour) in PATCHES.iter().enumerate() {
            let expected = to_srgb(colour, primaries, &decode);
            let got = decoded.get_pixel(16 * k as u32 + 8, 8);
            let error = (0..3).map(|i| (f64::from(got[i]) - expected[i]).abs()).fold(0.0, f64::max);
            assert!(error <= 3.0, "{name} {colour:?}: got {got:?}, expected {expected:.1?}");
            shifted |= (0..3).any(|i| got[i] != colour[i]);
            assert_eq!(got[3], 255);
        }
        assert!(shifted, "{name}: the colours were not converted");
    }
}

#[test]
fn an_srgb_profile_or_a_broken_one_changes_nothing() {
    let plain = picture::decode_image(&png_with_profile(&patches(), Vec::new())).unwrap();
    let srgb = moxcms::ColorProfile::new_srgb().encode().unwrap();
    assert_eq!(picture::decode_image(&png_with_profile(&patches(), srgb)).unwrap(), plain);
    let broken = b"not an ICC profile at all, just bytes".to_vec();
    assert_eq!(picture::decode_image(&png_with_profile(&patches(), broken)).unwrap(), plain);
}

#[test]
fn a_jpeg_with_a_display_p3_profile_is_converted_too() {
    let mut jpeg = Vec::new();
    let mut encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95);
    encoder.set_icc_profile(moxcms::ColorProfile::new_display_p3().encode().unwrap()).unwrap();
    let image = patches();
    encoder.write_image(image.as_raw(), image.width(), image.height(), image::ExtendedColorType::Rgb8).unwrap();
    // What the file holds, decoded without colour management, then converted by the formulas.
    let raw = image::load_from_memory(&jpeg).unwrap().into_rgb8();
    let decoded = picture::decode_image(&jpeg).unwrap();
    let p3 = [[0.680, 0.320], [0.265, 0.690], [0.150, 0.060]];
    for k in 0..PATCHES.len() as u32 {
        let stored = raw.get_pixel(16 * k + 8, 8).0;
        let expected = to_srgb(stored, p3, srgb_decode);
        let got = decoded.get_pixel(16 * k + 8, 8);
        let error = (0..3).map(|i| (f64::from(got[i]) - expected[i]).abs()).fold(0.0, f64::max);
        assert!(error <= 3.0, "{stored:?}: got {got:?}, expected {expected:.1?}");
    }
}
