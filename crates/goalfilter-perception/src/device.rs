//! A V4L2 camera (`/dev/videoN`) as a source of grey frames at its calibration's size.
//!
//! The device is asked for the camera file's width and height, in the first layout of
//! [`PixelLayout::PREFERRED`] it offers; a device that gives another size is refused, since the
//! intrinsics hold for one size only. Frames come from memory-mapped buffers and are converted
//! into the caller's image, whose buffer is reused. Waiting for a frame is bounded.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use linuxvideo::format::{PixFormat, PixelFormat};
use linuxvideo::stream::ReadStream;
use linuxvideo::{BufType, CapabilityFlags, Device};

use crate::error::{PerceptionError, Result};
use crate::image::GrayImage;
use crate::raw_frame::{FrameConverter, PixelLayout, RawFrame};

/// An open, streaming V4L2 capture device.
pub struct VideoDevice {
    path: PathBuf,
    stream: ReadStream,
    layout: PixelLayout,
    fourcc: [u8; 4],
    width_px: u32,
    height_px: u32,
    bytes_per_line: usize,
    converter: FrameConverter,
    frames: u64,
}

impl std::fmt::Debug for VideoDevice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VideoDevice")
            .field("path", &self.path)
            .field("layout", &self.layout)
            .field("width_px", &self.width_px)
            .field("height_px", &self.height_px)
            .finish_non_exhaustive()
    }
}

impl VideoDevice {
    /// Opens `path` and starts it streaming `width_px × height_px` frames.
    ///
    /// # Errors
    /// [`PerceptionError::Device`], naming the device: it cannot be opened, is no V4L2
    /// capture device, offers none of the layouts read here (the error lists what it offers),
    /// or gives another size than asked.
    pub fn open(path: &Path, width_px: u32, height_px: u32) -> Result<Self> {
        let fail = |problem: String| PerceptionError::Device {
            device: path.to_owned(),
            problem,
        };
        std::fs::metadata(path).map_err(|e| fail(format!("cannot open it: {e}")))?;
        let device =
            Device::open(path).map_err(|e| fail(format!("not a V4L2 video device ({e})")))?;
        let capabilities = device
            .capabilities()
            .map_err(|e| fail(format!("cannot read its capabilities: {e}")))?;
        if !capabilities
            .device_capabilities()
            .contains(CapabilityFlags::VIDEO_CAPTURE)
        {
            return Err(fail(format!(
                "{} ({}) does not capture single-plane video; a camera's capture node is \
                 usually the first of its /dev/video nodes",
                capabilities.card(),
                capabilities.driver()
            )));
        }
        let mut offered = Vec::new();
        for format in device.formats(BufType::VIDEO_CAPTURE) {
            let format = format.map_err(|e| fail(format!("cannot list its formats: {e}")))?;
            offered.push(format.pixel_format().as_fourcc());
        }
        let Some(fourcc) = PixelLayout::PREFERRED.iter().find_map(|&layout| {
            offered
                .iter()
                .copied()
                .find(|&code| PixelLayout::from_fourcc(code) == Some(layout))
        }) else {
            let names: Vec<String> = offered
                .iter()
                .map(|c| String::from_utf8_lossy(c).into_owned())
                .collect();
            return Err(fail(format!(
                "offers the layouts [{}]; expected one of GREY, YUYV, UYVY, MJPG, JPEG, RGB3, \
                 BGR3",
                names.join(", ")
            )));
        };
        let capture = device
            .video_capture(PixFormat::new(
                width_px,
                height_px,
                PixelFormat::from_fourcc(fourcc),
            ))
            .map_err(|e| {
                fail(format!(
                    "refused {width_px} × {height_px} {}: {e}",
                    String::from_utf8_lossy(&fourcc)
                ))
            })?;
        let got = capture.format();
        if (got.width(), got.height()) != (width_px, height_px) {
            return Err(fail(format!(
                "gives {} × {} for {width_px} × {height_px} {}, but the camera file's \
                 calibration is for {width_px} × {height_px}: calibrate the camera at a size \
                 it gives",
                got.width(),
                got.height(),
                String::from_utf8_lossy(&fourcc)
            )));
        }
        let got_fourcc = got.pixel_format().as_fourcc();
        let layout = PixelLayout::from_fourcc(got_fourcc).ok_or_else(|| {
            fail(format!(
                "gave the layout {} for {}",
                String::from_utf8_lossy(&got_fourcc),
                String::from_utf8_lossy(&fourcc)
            ))
        })?;
        let bytes_per_line = got.bytes_per_line() as usize;
        let stream = capture
            .into_stream()
            .map_err(|e| fail(format!("cannot start streaming: {e}")))?;
        Ok(Self {
            path: path.to_owned(),
            stream,
            layout,
            fourcc: got_fourcc,
            width_px,
            height_px,
            bytes_per_line,
            converter: FrameConverter::new(),
            frames: 0,
        })
    }

    /// The layout its frames come in, and its four-character code.
    pub fn layout(&self) -> (PixelLayout, [u8; 4]) {
        (self.layout, self.fourcc)
    }

    /// Waits, at most `timeout`, for its next frame, and writes it grey into `out`.
    ///
    /// # Errors
    /// [`PerceptionError::Device`] when no frame comes in time or the device fails;
    /// [`PerceptionError::Frame`] for a frame that cannot be converted (a broken JPEG).
    pub fn next_frame(&mut self, timeout: Duration, out: &mut GrayImage) -> Result<()> {
        let fail = |problem: String| PerceptionError::Device {
            device: self.path.clone(),
            problem,
        };
        let until = Instant::now() + timeout;
        loop {
            match self.stream.will_block() {
                Ok(false) => break,
                Ok(true) if Instant::now() < until => std::thread::sleep(Duration::from_millis(1)),
                Ok(true) => {
                    return Err(fail(format!("no frame in {:.1} s", timeout.as_secs_f64())));
                }
                Err(e) => return Err(fail(format!("cannot query its buffers: {e}"))),
            }
        }
        self.frames += 1;
        let what = format!("{} frame {}", self.path.display(), self.frames);
        let (layout, width_px, height_px, bytes_per_line) = (
            self.layout,
            self.width_px,
            self.height_px,
            self.bytes_per_line,
        );
        let converter = &mut self.converter;
        let mut converted = Ok(());
        self.stream
            .dequeue(|buffer| {
                let frame = RawFrame {
                    layout,
                    width_px,
                    height_px,
                    bytes_per_line,
                    data: &buffer,
                };
                converted = converter.to_grey(&what, &frame, out);
                Ok(())
            })
            .map_err(|e| fail(format!("cannot take a frame: {e}")))?;
        converted
    }
}
