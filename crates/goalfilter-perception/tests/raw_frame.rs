//! Camera frames made grey: each layout a V4L2 camera or a ROS `Image` sends, packed here from
//! a known grey picture (rows padded as drivers pad them), comes back as that picture; colour
//! becomes BT.601 luma; a webcam's MJPEG frame decodes with or without its Huffman tables; and
//! every broken frame is an error naming it.

use goalfilter_perception::PerceptionError;
use goalfilter_perception::image::GrayImage;
use goalfilter_perception::raw_frame::{FrameConverter, PixelLayout, RawFrame};

const W: u32 = 64;
const H: u32 = 40;

/// A grey picture with detail in every row and column.
fn picture() -> GrayImage {
    let mut image = GrayImage::new(W, H);
    for y in 0..H as usize {
        for x in 0..W as usize {
            #[allow(clippy::cast_possible_truncation)]
            let v = ((x * 7 + y * 13 + (x * y) % 5) % 256) as u8;
            image.pixels[y * W as usize + x] = v;
        }
    }
    image
}

/// `image` packed as `layout`, each row followed by `pad` bytes of 0xEE.
fn pack(image: &GrayImage, layout: PixelLayout, pad: usize) -> (Vec<u8>, usize) {
    let mut data = Vec::new();
    for row in image.pixels.chunks_exact(W as usize) {
        for (x, &v) in row.iter().enumerate() {
            match layout {
                PixelLayout::Grey => data.push(v),
                // Chroma that changes from pixel pair to pixel pair, which must not show.
                PixelLayout::Yuyv => data.extend([v, if x % 2 == 0 { 40 } else { 200 }]),
                PixelLayout::Uyvy => data.extend([if x % 2 == 0 { 90 } else { 160 }, v]),
                PixelLayout::Rgb24 | PixelLayout::Bgr24 => data.extend([v, v, v]),
                PixelLayout::Rgba32 | PixelLayout::Bgra32 => data.extend([v, v, v, 7]),
                PixelLayout::Mjpeg => unreachable!(),
            }
        }
        data.extend(std::iter::repeat_n(0xEE, pad));
    }
    let bytes_per_line = data.len() / H as usize;
    (data, bytes_per_line)
}

fn convert(
    layout: PixelLayout,
    data: &[u8],
    bytes_per_line: usize,
) -> Result<GrayImage, PerceptionError> {
    let mut out = GrayImage::new(1, 1);
    FrameConverter::new()
        .to_grey(
            "frame 7",
            &RawFrame {
                layout,
                width_px: W,
                height_px: H,
                bytes_per_line,
                data,
            },
            &mut out,
        )
        .map(|()| out)
}

#[test]
fn every_raw_layout_padded_or_not_gives_the_grey_picture_back() {
    let original = picture();
    for layout in [
        PixelLayout::Grey,
        PixelLayout::Yuyv,
        PixelLayout::Uyvy,
        PixelLayout::Rgb24,
        PixelLayout::Bgr24,
        PixelLayout::Rgba32,
        PixelLayout::Bgra32,
    ] {
        for pad in [0, 6] {
            let (data, bytes_per_line) = pack(&original, layout, pad);
            let grey = convert(layout, &data, bytes_per_line).unwrap();
            assert_eq!(grey, original, "{layout:?}, {pad} bytes of padding a row");
        }
    }
}

#[test]
fn colour_becomes_bt601_luma_with_red_and_blue_in_their_places() {
    // Pure red, green and blue, then a mixed colour: 0.299 R + 0.587 G + 0.114 B.
    let pixels: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [200, 100, 50]];
    let expected = [76.245, 149.685, 29.07, 124.2];
    for (layout, swap) in [(PixelLayout::Rgb24, false), (PixelLayout::Bgr24, true)] {
        let mut data = Vec::new();
        for _ in 0..(W * H) as usize / 4 {
            for p in pixels {
                let [r, g, b] = p;
                data.extend(if swap { [b, g, r] } else { [r, g, b] });
            }
        }
        let grey = convert(layout, &data, W as usize * 3).unwrap();
        for (i, want) in expected.iter().enumerate() {
            let got = f64::from(grey.pixels[i]);
            assert!(
                (got - want).abs() <= 1.0,
                "{layout:?} pixel {i}: {got} for {want}"
            );
        }
    }
}

/// `image` as a JPEG of quality 90, the way the image crate writes one (grey or colour).
fn jpeg(image: &GrayImage, colour: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90);
    if colour {
        let rgb: Vec<u8> = image.pixels.iter().flat_map(|&v| [v, v, v]).collect();
        encoder
            .encode(&rgb, W, H, image::ExtendedColorType::Rgb8)
            .unwrap();
    } else {
        encoder
            .encode(&image.pixels, W, H, image::ExtendedColorType::L8)
            .unwrap();
    }
    out
}

/// The JPEG with its Huffman table segments (DHT, 0xFFC4) cut out, as many webcams send.
fn without_huffman_tables(jpeg: &[u8]) -> Vec<u8> {
    let mut out = vec![0xFF, 0xD8];
    let mut i = 2;
    loop {
        assert_eq!(jpeg[i], 0xFF, "a marker at {i}");
        let marker = jpeg[i + 1];
        if marker == 0xDA {
            out.extend_from_slice(&jpeg[i..]);
            return out;
        }
        let length = usize::from(u16::from_be_bytes([jpeg[i + 2], jpeg[i + 3]]));
        if marker != 0xC4 {
            out.extend_from_slice(&jpeg[i..i + 2 + length]);
        }
        i += 2 + length;
    }
}

fn mean_abs_difference(a: &GrayImage, b: &GrayImage) -> f64 {
    let sum: u32 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(&x, &y)| u32::from(x.abs_diff(y)))
        .sum();
    f64::from(sum) / f64::from(W * H)
}

#[test]
fn an_mjpeg_frame_decodes_to_its_luma_with_or_without_its_huffman_tables() {
    let original = picture();
    for colour in [false, true] {
        let full = jpeg(&original, colour);
        let bare = without_huffman_tables(&full);
        assert!(bare.len() < full.len(), "the tables were cut out");
        let a = convert(PixelLayout::Mjpeg, &full, 0).unwrap();
        let b = convert(PixelLayout::Mjpeg, &bare, 0).unwrap();
        assert_eq!(a, b, "the standard tables are the ones the encoder used");
        let error = mean_abs_difference(&a, &original);
        assert!(
            error < 3.0,
            "colour {colour}: {error:.2} levels off on average"
        );
    }
}

/// The error for a broken frame, as text.
fn refused(layout: PixelLayout, data: &[u8], bytes_per_line: usize) -> String {
    convert(layout, data, bytes_per_line)
        .expect_err("a broken frame is refused")
        .to_string()
}

#[test]
fn broken_frames_are_errors_naming_the_frame_and_what_was_expected() {
    let original = picture();
    let (yuyv, bytes_per_line) = pack(&original, PixelLayout::Yuyv, 0);
    let short = refused(PixelLayout::Yuyv, &yuyv[..yuyv.len() - 1], bytes_per_line);
    assert!(
        short.starts_with("frame 7: ") && short.contains("expected at least 5120"),
        "{short}"
    );
    let narrow = refused(PixelLayout::Yuyv, &yuyv, 100);
    assert!(narrow.contains("expected at least 128"), "{narrow}");
    let garbage = refused(PixelLayout::Mjpeg, &[0xFF, 0xD8, 0xFF, 0x00, 1, 2, 3], 0);
    assert!(garbage.starts_with("frame 7: its JPEG"), "{garbage}");
    let not_jpeg = refused(PixelLayout::Mjpeg, b"plain text", 0);
    assert!(not_jpeg.contains("not a JPEG"), "{not_jpeg}");
    let full = jpeg(&original, false);
    let truncated = refused(PixelLayout::Mjpeg, &full[..full.len() / 3], 0);
    assert!(truncated.starts_with("frame 7: "), "{truncated}");
    // A JPEG of another size than the frame says.
    let mut small = GrayImage::new(32, 32);
    small.pixels.fill(128);
    let mut other = Vec::new();
    image::codecs::jpeg::JpegEncoder::new(&mut other)
        .encode(&small.pixels, 32, 32, image::ExtendedColorType::L8)
        .unwrap();
    let wrong_size = refused(PixelLayout::Mjpeg, &other, 0);
    assert!(
        wrong_size.contains("a 32 × 32 JPEG picture in a 64 × 40 frame"),
        "{wrong_size}"
    );
    // A frame too small for the detector.
    let mut out = GrayImage::new(1, 1);
    let tiny = FrameConverter::new()
        .to_grey(
            "frame 8",
            &RawFrame {
                layout: PixelLayout::Grey,
                width_px: 1,
                height_px: 1,
                bytes_per_line: 1,
                data: &[0],
            },
            &mut out,
        )
        .expect_err("a 1 × 1 frame is refused")
        .to_string();
    assert!(tiny.starts_with("frame 8: 1 × 1 pixels"), "{tiny}");
}

#[test]
fn the_codes_of_v4l2_and_ros_name_the_layouts() {
    assert_eq!(PixelLayout::from_fourcc(*b"YUYV"), Some(PixelLayout::Yuyv));
    assert_eq!(PixelLayout::from_fourcc(*b"MJPG"), Some(PixelLayout::Mjpeg));
    assert_eq!(PixelLayout::from_fourcc(*b"NV12"), None);
    assert_eq!(
        PixelLayout::from_ros_encoding("yuv422"),
        Some(PixelLayout::Uyvy)
    );
    assert_eq!(
        PixelLayout::from_ros_encoding("bgr8"),
        Some(PixelLayout::Bgr24)
    );
    assert_eq!(PixelLayout::from_ros_encoding("16UC1"), None);
}
