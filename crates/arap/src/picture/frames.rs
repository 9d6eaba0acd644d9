//! Animation frames as files: an animated GIF written one frame at a time,
//! and single frames as PNG. Shared by `arap animate` and the editor's export.

use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbaImage};

use crate::Error;

/// The GIF encoder's speed (1 slowest and best to 30 fastest): 10 is the
/// `gif` crate's balance of palette quality and time.
pub const GIF_SPEED: i32 = 10;

fn image_error(e: impl std::fmt::Display) -> Error {
    Error::Image { message: e.to_string() }
}

/// The delay of one frame at `fps` frames per second. GIF delays are in
/// hundredths of a second, so the ratio is kept (`1000 / fps` ms, rounded by
/// the encoder) and the total duration stays right on average.
///
/// # Errors
/// [`Error::BadOption`] when `fps` is not a positive finite number.
pub fn gif_delay(fps: f64) -> Result<Delay, Error> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(Error::BadOption { option: "fps", message: format!("must be a positive number, not {fps}") });
    }
    // Frame rates are whole numbers in practice; the encoder needs a ratio.
    let per_second = fps.round().clamp(1.0, 1000.0) as u32;
    Ok(Delay::from_numer_denom_ms(1000, per_second))
}

/// A writer that the GIF encoder and [`GifWriter::finish`] share, so the
/// output can be taken back once the encoder has written its trailer.
struct Shared<W: Write>(Rc<RefCell<W>>);

impl<W: Write> Write for Shared<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.borrow_mut().flush()
    }
}

/// An animated GIF (looping forever) written frame by frame, so a long
/// animation never holds all its frames in memory and can be cancelled.
pub struct GifWriter<W: Write> {
    encoder: GifEncoder<Shared<W>>,
    output: Rc<RefCell<W>>,
    delay: Delay,
    size: Option<(u32, u32)>,
    frames: usize,
}

impl<W: Write> std::fmt::Debug for GifWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GifWriter").field("size", &self.size).field("frames", &self.frames).finish_non_exhaustive()
    }
}

impl<W: Write> GifWriter<W> {
    /// A GIF of frames shown at `fps` frames per second, written to `output`.
    ///
    /// # Errors
    /// [`Error::BadOption`] for a bad `fps` (see [`gif_delay`]).
    pub fn new(output: W, fps: f64) -> Result<Self, Error> {
        let delay = gif_delay(fps)?;
        let output = Rc::new(RefCell::new(output));
        let mut encoder = GifEncoder::new_with_speed(Shared(output.clone()), GIF_SPEED);
        encoder.set_repeat(Repeat::Infinite).map_err(image_error)?;
        Ok(Self { encoder, output, delay, size: None, frames: 0 })
    }

    /// Appends a frame. Every frame must have the size of the first.
    ///
    /// # Errors
    /// [`Error::Image`] for a frame of another size, an empty or too large
    /// frame (GIF sides are at most 65535), or a failed write.
    pub fn add_frame(&mut self, frame: RgbaImage) -> Result<(), Error> {
        let size = frame.dimensions();
        if size.0 == 0 || size.1 == 0 || size.0 > u32::from(u16::MAX) || size.1 > u32::from(u16::MAX) {
            return Err(image_error(format!("a GIF frame cannot be {} x {} pixels", size.0, size.1)));
        }
        if let Some(first) = self.size
            && first != size
        {
            return Err(image_error(format!(
                "frame {} is {} x {} but the first frame is {} x {}",
                self.frames, size.0, size.1, first.0, first.1
            )));
        }
        self.size = Some(size);
        self.encoder.encode_frame(Frame::from_parts(frame, 0, 0, self.delay)).map_err(image_error)?;
        self.frames += 1;
        Ok(())
    }

    /// How many frames have been added.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Ends the GIF (writes its trailer) and returns the output.
    ///
    /// # Errors
    /// [`Error::Image`] when there is no frame (a GIF needs one).
    pub fn finish(self) -> Result<W, Error> {
        if self.frames == 0 {
            return Err(image_error("an animated GIF needs at least one frame"));
        }
        let Self { encoder, output, .. } = self;
        // Dropping the encoder writes the trailer and releases its share.
        drop(encoder);
        match Rc::try_unwrap(output) {
            Ok(cell) => Ok(cell.into_inner()),
            Err(_) => Err(image_error("the GIF output is still in use")),
        }
    }
}

/// A frame as PNG bytes (RGBA, 8 bits per channel).
///
/// # Errors
/// [`Error::Image`] when the encoder fails (e.g. an empty picture).
pub fn encode_png(frame: &RgbaImage) -> Result<Vec<u8>, Error> {
    let mut out = Vec::new();
    frame.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png).map_err(image_error)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The frames of a GIF: (delay in 1/100 s, width, height) of each image.
    fn gif_frames(bytes: &[u8]) -> Vec<(u16, u16, u16)> {
        let decoder = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes)).unwrap();
        use image::AnimationDecoder as _;
        decoder
            .into_frames()
            .map(|f| {
                let f = f.unwrap();
                let (n, d) = f.delay().numer_denom_ms();
                ((n / d / 10) as u16, f.buffer().width() as u16, f.buffer().height() as u16)
            })
            .collect()
    }

    #[test]
    fn gif_has_every_frame_at_the_frame_rate() {
        let mut gif = GifWriter::new(Vec::new(), 20.0).unwrap();
        for k in 0..5u8 {
            gif.add_frame(RgbaImage::from_pixel(8, 6, image::Rgba([k * 40, 0, 0, 255]))).unwrap();
        }
        assert_eq!(gif.frames(), 5);
        let bytes = gif.finish().unwrap();
        assert_eq!(&bytes[..6], b"GIF89a");
        assert_eq!(bytes.last(), Some(&0x3b), "ends with the trailer");
        assert_eq!(gif_frames(&bytes), vec![(5, 8, 6); 5]);
    }

    #[test]
    fn bad_frames_are_errors() {
        assert!(GifWriter::new(Vec::new(), 0.0).is_err());
        assert!(GifWriter::new(Vec::new(), f64::NAN).is_err());
        let mut gif = GifWriter::new(Vec::new(), 10.0).unwrap();
        gif.add_frame(RgbaImage::new(4, 4)).unwrap();
        assert!(gif.add_frame(RgbaImage::new(5, 4)).unwrap_err().to_string().contains("first frame"));
        assert!(gif.add_frame(RgbaImage::new(0, 4)).is_err());
        assert!(GifWriter::new(Vec::new(), 10.0).unwrap().finish().is_err());
        let png = encode_png(&RgbaImage::new(3, 2)).unwrap();
        assert_eq!(image::load_from_memory(&png).unwrap().width(), 3);
    }
}
