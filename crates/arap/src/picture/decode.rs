//! Decoding a picture file as a person sees it: upright, in sRGB.
//!
//! - The size is checked from the header, before the pixels are decoded
//!   ([`MAX_PICTURE_PIXELS`](super::MAX_PICTURE_PIXELS)).
//! - *Orientation*: a phone stores a portrait photo as a landscape sensor
//!   image with an EXIF orientation tag (1 to 8: the rotation and mirroring
//!   that shows it upright). The tag is read from the file's EXIF (JPEG
//!   APP1, PNG eXIf) and applied to the pixels, so width and height are the
//!   upright picture's.
//! - *Colour*: a picture with an embedded ICC profile (Display P3 from a
//!   phone, Adobe RGB from a camera) has its colours converted to sRGB, the
//!   space the texture is shown in, with `moxcms` (pure Rust, relative
//!   colorimetric intent). A profile that is sRGB already is recognised by
//!   converting a few probe colours first, and costs nothing more; a profile
//!   that cannot be read or converted (a CMYK profile on a decoded RGB
//!   picture) leaves the colours as they are, as browsers do.

use std::io::Cursor;

use image::{DynamicImage, ImageDecoder, ImageReader};
use moxcms::{ColorProfile, Layout, RenderingIntent, TransformOptions};

use crate::Error;

/// Decodes a picture file (PNG, JPEG or GIF, recognised from its content;
/// the first frame of an animation) upright and in sRGB (see the [module
/// docs](self)), keeping the stored sample layout.
///
/// # Errors
/// [`Error::PictureTooLarge`] above [`MAX_PICTURE_PIXELS`](super::MAX_PICTURE_PIXELS)
/// (from the header, before decoding the pixels); [`Error::Image`] for a
/// file that is not a picture, is corrupt or is truncated.
pub fn decode_picture(bytes: &[u8]) -> Result<DynamicImage, Error> {
    let image_error = |message: String| Error::Image { message };
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| image_error(format!("cannot read the picture: {e}")))?;
    if reader.format().is_none() {
        return Err(image_error("not a PNG, JPEG or GIF picture (unrecognised content)".into()));
    }
    let mut decoder = reader.into_decoder().map_err(|e| image_error(describe(&e)))?;
    let (width, height) = decoder.dimensions();
    super::check_size(width, height)?;
    // Metadata that cannot be read is as good as none: the pixels still are.
    let orientation = decoder.orientation().unwrap_or(image::metadata::Orientation::NoTransforms);
    let profile = decoder.icc_profile().ok().flatten();
    let mut picture = DynamicImage::from_decoder(decoder).map_err(|e| image_error(describe(&e)))?;
    if let Some(profile) = profile {
        to_srgb(&mut picture, &profile);
    }
    picture.apply_orientation(orientation);
    Ok(picture)
}

/// Words for a decoding failure.
fn describe(error: &image::ImageError) -> String {
    use image::ImageError;
    match error {
        ImageError::IoError(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => {
            "the picture is truncated (the file ends before its pixels do)".into()
        }
        ImageError::Decoding(e) => format!("the picture is corrupt: {e}"),
        ImageError::Limits(e) => format!("the picture is too large to decode: {e}"),
        ImageError::Unsupported(e) => format!("unsupported picture: {e}"),
        other => format!("cannot decode the picture: {other}"),
    }
}

/// Rows converted at a time (bounded scratch memory).
const ROWS_PER_CHUNK: usize = 64;

/// Converts an RGB or RGBA picture's colours from the ICC profile `icc` to
/// sRGB, in place. Leaves the picture as it is when the profile cannot be
/// used or is sRGB already.
fn to_srgb(picture: &mut DynamicImage, icc: &[u8]) {
    let Ok(source) = ColorProfile::new_from_slice(icc) else { return };
    let srgb = ColorProfile::new_srgb();
    let options = TransformOptions { rendering_intent: RenderingIntent::RelativeColorimetric, ..Default::default() };
    if !picture.color().has_color() {
        return; // A grey profile on a grey picture: nothing visible to fix.
    }
    if !matches!(picture, DynamicImage::ImageRgb8(_) | DynamicImage::ImageRgba8(_)) {
        *picture = if picture.color().has_alpha() {
            DynamicImage::ImageRgba8(picture.to_rgba8())
        } else {
            DynamicImage::ImageRgb8(picture.to_rgb8())
        };
    }
    let (layout, channels) = if picture.color().has_alpha() { (Layout::Rgba, 4) } else { (Layout::Rgb, 3) };
    let Ok(transform) = source.create_transform_8bit(layout, &srgb, layout, options) else { return };
    // Probe colours: a transform that changes none of them by more than a
    // level is sRGB already.
    let probe: Vec<u8> = (0..64u8)
        .flat_map(|i| {
            let c = [(i & 3) * 85, ((i >> 2) & 3) * 85, ((i >> 4) & 3) * 85];
            if channels == 4 { vec![c[0], c[1], c[2], 255] } else { c.to_vec() }
        })
        .collect();
    let mut probed = vec![0u8; probe.len()];
    if transform.transform(&probe, &mut probed).is_err() {
        return;
    }
    if probe.iter().zip(&probed).all(|(a, b)| a.abs_diff(*b) <= 1) {
        return;
    }
    let width = picture.width() as usize;
    let samples: &mut [u8] = match picture {
        DynamicImage::ImageRgb8(p) => p,
        DynamicImage::ImageRgba8(p) => p,
        _ => return,
    };
    let chunk = ROWS_PER_CHUNK * width * channels;
    let mut scratch = vec![0u8; chunk.min(samples.len())];
    for rows in samples.chunks_mut(chunk) {
        let source = &mut scratch[..rows.len()];
        source.copy_from_slice(rows);
        if transform.transform(source, rows).is_err() {
            // Cannot happen with matching layouts; the rows stay as they were.
            rows.copy_from_slice(source);
        }
    }
}
