//! Frames as cameras send them, made grey for the detector: the pixel layouts V4L2 webcams
//! offer (`GREY`, `YUYV`, `UYVY`, `MJPG`, `RGB3`, `BGR3`) and the encodings of ROS's
//! `sensor_msgs/msg/Image` (`mono8`, `rgb8`, `bgr8`, `rgba8`, `bgra8`, `yuv422`,
//! `yuv422_yuy2`). The detector reads brightness only, so a YUV frame gives its Y bytes as
//! they are and a colour frame its BT.601 luma; an MJPEG frame is decoded to its luma plane
//! alone. Rows may be padded (`bytes_per_line`). A frame whose buffer is shorter than its
//! size says, or whose JPEG does not decode, is an error naming the frame, never a panic.

use zune_core::bytestream::ZCursor;
use zune_core::colorspace::ColorSpace;
use zune_core::options::DecoderOptions;
use zune_jpeg::JpegDecoder;

use crate::error::{PerceptionError, Result};
use crate::image::{GrayImage, MAX_SIDE_PX};

/// How a frame's bytes hold its pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelLayout {
    /// One byte a pixel, grey (V4L2 `GREY`, ROS `mono8`).
    Grey,
    /// 4:2:2, Y0 U Y1 V (V4L2 `YUYV`, ROS `yuv422_yuy2`).
    Yuyv,
    /// 4:2:2, U Y0 V Y1 (V4L2 `UYVY`, ROS `yuv422`).
    Uyvy,
    /// Red, green, blue bytes (V4L2 `RGB3`, ROS `rgb8`).
    Rgb24,
    /// Blue, green, red bytes (V4L2 `BGR3`, ROS `bgr8`).
    Bgr24,
    /// Red, green, blue, alpha bytes (ROS `rgba8`).
    Rgba32,
    /// Blue, green, red, alpha bytes (ROS `bgra8`).
    Bgra32,
    /// A JPEG picture a frame (V4L2 `MJPG` or `JPEG`), its Huffman tables perhaps left out
    /// as webcams do (the standard ones are then meant).
    Mjpeg,
}

impl PixelLayout {
    /// The layouts this module reads, in the order a V4L2 camera's are preferred: grey
    /// first (nothing to do), then the YUV layouts (Y as it is), then JPEG, then colour.
    pub const PREFERRED: [Self; 6] = [
        Self::Grey,
        Self::Yuyv,
        Self::Uyvy,
        Self::Mjpeg,
        Self::Rgb24,
        Self::Bgr24,
    ];

    /// The layout of a V4L2 four-character code, if read here.
    pub fn from_fourcc(code: [u8; 4]) -> Option<Self> {
        Some(match &code {
            b"GREY" => Self::Grey,
            b"YUYV" => Self::Yuyv,
            b"UYVY" => Self::Uyvy,
            b"RGB3" => Self::Rgb24,
            b"BGR3" => Self::Bgr24,
            b"MJPG" | b"JPEG" => Self::Mjpeg,
            _ => return None,
        })
    }

    /// The layout of a `sensor_msgs/msg/Image` encoding, if read here.
    pub fn from_ros_encoding(encoding: &str) -> Option<Self> {
        Some(match encoding {
            "mono8" | "8UC1" => Self::Grey,
            "yuv422_yuy2" => Self::Yuyv,
            "yuv422" => Self::Uyvy,
            "rgb8" => Self::Rgb24,
            "bgr8" | "8UC3" => Self::Bgr24,
            "rgba8" => Self::Rgba32,
            "bgra8" | "8UC4" => Self::Bgra32,
            _ => return None,
        })
    }

    /// Bytes a pixel takes in a row (JPEG: none fixed).
    pub fn bytes_per_pixel(self) -> Option<usize> {
        match self {
            Self::Grey => Some(1),
            Self::Yuyv | Self::Uyvy => Some(2),
            Self::Rgb24 | Self::Bgr24 => Some(3),
            Self::Rgba32 | Self::Bgra32 => Some(4),
            Self::Mjpeg => None,
        }
    }
}

/// One frame as the camera sent it.
#[derive(Debug, Clone, Copy)]
pub struct RawFrame<'a> {
    /// Its layout.
    pub layout: PixelLayout,
    /// Width, pixels.
    pub width_px: u32,
    /// Height, pixels.
    pub height_px: u32,
    /// Bytes from one row's start to the next's (at least width × bytes a pixel; ignored for
    /// JPEG).
    pub bytes_per_line: usize,
    /// The bytes.
    pub data: &'a [u8],
}

/// Reuses its buffers from frame to frame.
#[derive(Debug, Default)]
pub struct FrameConverter {
    /// A JPEG with the standard Huffman tables' marker put in, when the frame left them out.
    patched: Vec<u8>,
}

impl FrameConverter {
    /// A converter with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// `frame` as grey into `out` (resized to the frame), `what` naming the frame in errors.
    ///
    /// # Errors
    /// [`PerceptionError::Frame`] for a buffer shorter than the frame's size and layout need,
    /// rows shorter than a row of pixels, or a JPEG that does not decode or has another
    /// size; [`PerceptionError::ImageSize`] for a size the detector will not take.
    pub fn to_grey(&mut self, what: &str, frame: &RawFrame<'_>, out: &mut GrayImage) -> Result<()> {
        GrayImage::check_size(what, frame.width_px, frame.height_px)?;
        let (w, h) = (frame.width_px as usize, frame.height_px as usize);
        let fail = |problem: String| PerceptionError::Frame {
            what: what.to_owned(),
            problem,
        };
        out.width_px = frame.width_px;
        out.height_px = frame.height_px;
        out.pixels.resize(w * h, 0);
        let Some(bpp) = frame.layout.bytes_per_pixel() else {
            return self.jpeg(frame, out).map_err(fail);
        };
        let row = w * bpp;
        if frame.bytes_per_line < row {
            return Err(fail(format!(
                "{} bytes a row, expected at least {row} ({w} pixels of {bpp} bytes)",
                frame.bytes_per_line
            )));
        }
        let needed = frame.bytes_per_line * (h - 1) + row;
        if frame.data.len() < needed {
            return Err(fail(format!(
                "{} bytes, expected at least {needed} for {w} × {h} pixels of {:?}",
                frame.data.len(),
                frame.layout
            )));
        }
        for (y, grey) in out.pixels.chunks_exact_mut(w).enumerate() {
            let start = y * frame.bytes_per_line;
            let src = &frame.data[start..start + row];
            match frame.layout {
                PixelLayout::Grey => grey.copy_from_slice(src),
                PixelLayout::Yuyv => every(grey, src, 2, 0),
                PixelLayout::Uyvy => every(grey, src, 2, 1),
                PixelLayout::Rgb24 => luma(grey, src, 3, [0, 1, 2]),
                PixelLayout::Bgr24 => luma(grey, src, 3, [2, 1, 0]),
                PixelLayout::Rgba32 => luma(grey, src, 4, [0, 1, 2]),
                PixelLayout::Bgra32 => luma(grey, src, 4, [2, 1, 0]),
                PixelLayout::Mjpeg => unreachable!("JPEG has no fixed bytes a pixel"),
            }
        }
        Ok(())
    }

    /// Decodes a JPEG frame's luma into `out` (already sized to the frame).
    fn jpeg(
        &mut self,
        frame: &RawFrame<'_>,
        out: &mut GrayImage,
    ) -> std::result::Result<(), String> {
        let data = if has_huffman_tables(frame.data) {
            frame.data
        } else {
            // A webcam's MJPEG frame may leave the tables out, meaning the standard ones
            // (JPEG Annex K.3); the decoder puts those in for a frame marked as AVI's MJPEG.
            self.patched.clear();
            let Some(rest) = frame.data.strip_prefix(&[0xFF, 0xD8]) else {
                return Err("not a JPEG picture (no start-of-image marker)".into());
            };
            self.patched
                .extend_from_slice(&[0xFF, 0xD8, 0xFF, 0xE0, 0, 7]);
            self.patched.extend_from_slice(b"AVI1\0");
            self.patched.extend_from_slice(rest);
            &self.patched
        };
        // Strict: a frame cut short (a USB transfer that lost its end) is refused, not filled
        // out with grey.
        let options = DecoderOptions::default()
            .set_strict_mode(true)
            .jpeg_set_out_colorspace(ColorSpace::Luma)
            .set_max_width(MAX_SIDE_PX as usize)
            .set_max_height(MAX_SIDE_PX as usize);
        let mut decoder = JpegDecoder::new_with_options(ZCursor::new(data), options);
        decoder
            .decode_headers()
            .map_err(|e| format!("its JPEG header: {e}"))?;
        let (w, h) = decoder
            .dimensions()
            .ok_or_else(|| "its JPEG header gave no size".to_owned())?;
        if (w, h) != (frame.width_px as usize, frame.height_px as usize) {
            return Err(format!(
                "a {w} × {h} JPEG picture in a {} × {} frame",
                frame.width_px, frame.height_px
            ));
        }
        decoder
            .decode_into(&mut out.pixels)
            .map_err(|e| format!("its JPEG data: {e}"))
    }
}

/// Every `step`-th byte of `src` from `first`.
fn every(grey: &mut [u8], src: &[u8], step: usize, first: usize) {
    for (g, chunk) in grey.iter_mut().zip(src.chunks_exact(step)) {
        *g = chunk[first];
    }
}

/// BT.601 luma, 0.299 R + 0.587 G + 0.114 B, in 256ths, rounded; `rgb` are the
/// red, green and blue bytes' places in a pixel of `bpp` bytes.
fn luma(grey: &mut [u8], src: &[u8], bpp: usize, rgb: [usize; 3]) {
    for (g, px) in grey.iter_mut().zip(src.chunks_exact(bpp)) {
        let y =
            77 * u32::from(px[rgb[0]]) + 150 * u32::from(px[rgb[1]]) + 29 * u32::from(px[rgb[2]]);
        #[allow(
            clippy::cast_possible_truncation,
            reason = "at most 255 × 256 + 128 >> 8"
        )]
        {
            *g = ((y + 128) >> 8) as u8;
        }
    }
}

/// Whether a JPEG stream defines Huffman tables (a DHT marker) before its first scan.
fn has_huffman_tables(data: &[u8]) -> bool {
    let mut i = 2;
    while i + 4 <= data.len() {
        if data[i] != 0xFF {
            return false;
        }
        let marker = data[i + 1];
        match marker {
            0xC4 => return true,
            0xDA | 0xD9 => return false,
            // Fill bytes, and markers without a length.
            0xFF => i += 1,
            0x01 | 0xD0..=0xD7 => i += 2,
            _ => i += 2 + usize::from(u16::from_be_bytes([data[i + 2], data[i + 3]])),
        }
    }
    false
}
