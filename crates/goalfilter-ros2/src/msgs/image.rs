//! Camera frames: `sensor_msgs/msg/Image` as a camera driver publishes it (`image_raw`), and
//! `sensor_msgs/msg/CompressedImage` as `image_transport`'s compressed topic does. The pixels
//! are kept as bytes; making them grey is perception's (`goalfilter_perception::raw_frame`).

use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;
use crate::msgs::{Header, Message};

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Image {
    /// When the frame was taken, in the camera's optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// How pixels are held (`mono8`, `rgb8`, `bgr8`, `yuv422_yuy2`, …).
    pub encoding: String,
    /// 1 when multi-byte pixels are big-endian.
    pub is_bigendian: u8,
    /// Bytes from one row's start to the next's.
    pub step: u32,
    /// The rows.
    pub data: Vec<u8>,
}

impl Message for Image {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/Image";

    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.u32(self.height).u32(self.width).string(&self.encoding);
        w.u8(self.is_bigendian).u32(self.step);
        w.len(self.data.len()).raw(&self.data);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let header = Header::read(r)?;
        let (height, width, encoding) = (r.u32()?, r.u32()?, r.string()?);
        let (is_bigendian, step) = (r.u8()?, r.u32()?);
        let n = r.len(1)?;
        Ok(Self {
            header,
            height,
            width,
            encoding,
            is_bigendian,
            step,
            data: r.raw(n)?.to_vec(),
        })
    }
}

/// `sensor_msgs/msg/CompressedImage`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CompressedImage {
    /// When the frame was taken, in the camera's optical frame.
    pub header: Header,
    /// `jpeg` or `png`, or as `image_transport` writes it, e.g. `rgb8; jpeg compressed bgr8`.
    pub format: String,
    /// The compressed picture.
    pub data: Vec<u8>,
}

impl Message for CompressedImage {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/CompressedImage";

    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.string(&self.format);
        w.len(self.data.len()).raw(&self.data);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let header = Header::read(r)?;
        let format = r.string()?;
        let n = r.len(1)?;
        Ok(Self {
            header,
            format,
            data: r.raw(n)?.to_vec(),
        })
    }
}
