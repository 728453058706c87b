//! Grey images, and reading them from PNG and JPEG files. A file that is empty, truncated,
//! not an image, or of a size the detector will not take is an error naming it, never a
//! panic.

use std::path::Path;

use crate::error::{PerceptionError, Result};

/// The smallest side the detector takes, pixels (a tag needs at least its 10 cells).
pub const MIN_SIDE_PX: u32 = 16;
/// The largest side, pixels: 8K and a bit. Larger images are refused before they are decoded.
pub const MAX_SIDE_PX: u32 = 8192;

/// An 8-bit grey image, row by row from the top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GrayImage {
    /// Width, pixels.
    pub width_px: u32,
    /// Height, pixels.
    pub height_px: u32,
    /// `width_px × height_px` grey levels.
    pub pixels: Vec<u8>,
}

impl GrayImage {
    /// A black image.
    pub fn new(width_px: u32, height_px: u32) -> Self {
        Self {
            width_px,
            height_px,
            pixels: vec![0; width_px as usize * height_px as usize],
        }
    }

    /// Checks the size is one the detector takes.
    ///
    /// # Errors
    /// [`PerceptionError::ImageSize`], naming `what`.
    pub fn check_size(what: &str, width_px: u32, height_px: u32) -> Result<()> {
        let ok = |s: u32| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&s);
        if ok(width_px) && ok(height_px) {
            Ok(())
        } else {
            Err(PerceptionError::ImageSize {
                what: what.to_owned(),
                width: width_px,
                height: height_px,
                expected: "16 to 8192 pixels a side",
            })
        }
    }

    /// Reads a PNG or JPEG file as grey.
    ///
    /// # Errors
    /// [`PerceptionError::Image`] for a file that cannot be read or decoded (empty,
    /// truncated, another format), [`PerceptionError::ImageSize`] for one too small or too
    /// large, checked from its header before it is decoded.
    pub fn read(path: &Path) -> Result<Self> {
        let fail = |problem: String| PerceptionError::Image {
            path: path.to_owned(),
            problem,
        };
        let reader = image::ImageReader::open(path)
            .map_err(|e| fail(e.to_string()))?
            .with_guessed_format()
            .map_err(|e| fail(e.to_string()))?;
        if reader.format().is_none() {
            return Err(fail("not a PNG or JPEG image".into()));
        }
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| fail(format!("its header: {e}")))?;
        Self::check_size(&path.display().to_string(), w, h)?;
        let decoded = image::ImageReader::open(path)
            .map_err(|e| fail(e.to_string()))?
            .with_guessed_format()
            .map_err(|e| fail(e.to_string()))?
            .decode()
            .map_err(|e| fail(e.to_string()))?
            .into_luma8();
        Ok(Self {
            width_px: decoded.width(),
            height_px: decoded.height(),
            pixels: decoded.into_raw(),
        })
    }

    /// Writes it as an 8-bit grey PNG file.
    ///
    /// # Errors
    /// [`PerceptionError::Image`] when the file cannot be written.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        self.write_png_at(path, None)
    }

    /// Writes it as a grey JPEG file of `quality` (1–100), as webcams send their frames.
    ///
    /// # Errors
    /// [`PerceptionError::Image`] naming the file.
    pub fn write_jpeg(&self, path: &Path, quality: u8) -> Result<()> {
        let fail = |problem: String| PerceptionError::Image {
            path: path.to_owned(),
            problem,
        };
        let file =
            std::fs::File::create(path).map_err(|e| fail(format!("cannot create it: {e}")))?;
        let mut out = std::io::BufWriter::new(file);
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100))
            .encode(
                &self.pixels,
                self.width_px,
                self.height_px,
                image::ExtendedColorType::L8,
            )
            .map_err(|e| fail(e.to_string()))?;
        std::io::Write::flush(&mut out).map_err(|e| fail(e.to_string()))
    }

    /// Writes it as an 8-bit grey PNG that says how large its pixels are
    /// (`pixels_per_metre`, in the PNG's `pHYs` chunk), so that it prints at its true size.
    ///
    /// # Errors
    /// [`PerceptionError::Image`] naming the file.
    pub fn write_png_at(&self, path: &Path, pixels_per_metre: Option<u32>) -> Result<()> {
        let fail = |problem: String| PerceptionError::Image {
            path: path.to_owned(),
            problem,
        };
        let file =
            std::fs::File::create(path).map_err(|e| fail(format!("cannot create it: {e}")))?;
        let mut encoder =
            png::Encoder::new(std::io::BufWriter::new(file), self.width_px, self.height_px);
        encoder.set_color(png::ColorType::Grayscale);
        encoder.set_depth(png::BitDepth::Eight);
        if let Some(ppm) = pixels_per_metre {
            encoder.set_pixel_dims(Some(png::PixelDimensions {
                xppu: ppm,
                yppu: ppm,
                unit: png::Unit::Meter,
            }));
        }
        let mut writer = encoder.write_header().map_err(|e| fail(e.to_string()))?;
        writer
            .write_image_data(&self.pixels)
            .map_err(|e| fail(e.to_string()))?;
        writer.finish().map_err(|e| fail(e.to_string()))
    }
}
