//! `goalfilter bench perception`: frames per second of tag detection and pose, on one core
//! (the detector runs one thread, on the caller's), at 640 × 480 and 1280 × 720. The frames are rendered (`goalfilter_perception::synth`): four tags at
//! 0.5–0.9 m on a textured background, with noise, blur and a lighting gradient, each the
//! marker of an object of its own. A frame's latency is from its grey pixels to the perceived
//! state the session reads: detection, each tag's pose, the objects' poses through the marker
//! map, and the `PerceivedState` written. Before that, a camera's frame must be made grey: the
//! bench also times that for a 1280 × 720 frame sent as MJPEG (colour, quality 85, as webcams
//! send it) and as YUYV.

use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use goalfilter_core::{ObjectId, PerceivedState, Pose};
use goalfilter_perception::camera::CameraInfo;
use goalfilter_perception::camera_file::{Camera, Mount};
use goalfilter_perception::detect::Detector;
use goalfilter_perception::image::GrayImage;
use goalfilter_perception::raw_frame::{FrameConverter, PixelLayout, RawFrame};
use goalfilter_perception::synth::{Effects, PlacedTag, Renderer};
use goalfilter_perception::tracker::{Tracker, TrackerConfig};
use goalfilter_sim::{
    Affordances, Marker, MarkerId, ObjectKind, Scene, SceneObject, Shape, Workspace,
};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

#[derive(Debug, Args)]
pub(crate) struct PerceptionArgs {
    /// Frames timed at each size.
    #[arg(long, default_value_t = 60)]
    frames: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct Report {
    fps_640x480: f64,
    fps_1280x720: f64,
    latency_p50_ms_640x480: f64,
    latency_p99_ms_640x480: f64,
    latency_p50_ms_1280x720: f64,
    latency_p99_ms_1280x720: f64,
    /// Objects seen per frame (one tag each), of the 4 shown (the same at both sizes, or the
    /// bench is wrong).
    objects_per_frame_640x480: f64,
    objects_per_frame_1280x720: f64,
    /// A camera's 1280 × 720 frame made grey, median: an MJPEG frame decoded to its luma,
    /// and a YUYV frame's Y bytes taken.
    mjpeg_to_grey_p50_ms_1280x720: f64,
    yuyv_to_grey_p50_ms_1280x720: f64,
    threads: usize,
}

/// Four tags across the view, tilted a little, at 0.5–0.9 m.
fn tags() -> Vec<PlacedTag> {
    let facing = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    [
        (-0.12, -0.06, 0.5),
        (0.1, -0.05, 0.6),
        (-0.15, 0.12, 0.8),
        (0.2, 0.12, 0.9),
    ]
    .iter()
    .enumerate()
    .map(|(i, &(x, y, z))| {
        #[allow(clippy::cast_precision_loss)]
        let tilt = UnitQuaternion::from_euler_angles(0.3 - 0.2 * i as f64, 0.25, 0.4 * i as f64);
        PlacedTag {
            id: u16::try_from(i * 11).unwrap_or(0),
            size_m: 0.08,
            camera_from_tag: Pose {
                position_m: Vector3::new(x, y, z),
                orientation: tilt * facing,
            },
        }
    })
    .collect()
}

/// A scene of one object per tag, each object where its tag is (the camera at the world's
/// origin), its marker at its centre.
fn scene_of(tags: &[PlacedTag]) -> Scene {
    let objects = tags
        .iter()
        .map(|t| SceneObject {
            id: ObjectId::new(format!("tagged_{}", t.id)),
            label: format!("tagged object {}", t.id),
            aliases: Vec::new(),
            kind: ObjectKind::Rigid,
            shape: Shape::Box,
            world_from_object: t.camera_from_tag,
            size_m: Vector3::new(0.1, 0.1, 0.01),
            affordances: Affordances::default(),
            joint: None,
            markers: vec![Marker {
                id: MarkerId(t.id),
                size_m: t.size_m,
                object_from_marker: Pose::IDENTITY,
                moving: false,
            }],
        })
        .collect();
    Scene {
        name: "bench".to_owned(),
        description: String::new(),
        out_of_distribution: false,
        home: Pose::IDENTITY,
        workspace: Workspace {
            min_m: Vector3::from_element(-2.0),
            max_m: Vector3::from_element(2.0),
        },
        objects,
    }
}

/// Frames per second, latency percentiles (ms) and tags found per frame, at `width × height`.
fn measure(width: u32, height: u32, frames: usize) -> Result<(f64, f64, f64, f64)> {
    let f = 0.9375 * f64::from(width);
    let camera = CameraInfo::pinhole(
        width,
        height,
        [f, f, f64::from(width) / 2.0, f64::from(height) / 2.0],
    );
    let renderer = Renderer::new(&camera);
    let shown = tags();
    let pictures: Vec<_> = (0..4u64)
        .map(|seed| {
            renderer.render(
                &shown,
                &Effects {
                    noise_sigma: 3.0,
                    blur_radius_px: 1,
                    gradient: 0.2,
                    seed,
                    ..Effects::default()
                },
            )
        })
        .collect();
    let mut detector = Detector::new();
    let fixed = Camera {
        name: "bench".to_owned(),
        info: camera,
        mount: Mount::World {
            world_from_camera: Pose::IDENTITY,
        },
    };
    let mut tracker = Tracker::new(scene_of(&shown), fixed, TrackerConfig::default());
    let mut perceived = PerceivedState::default();
    let mut latencies = Vec::with_capacity(frames);
    let mut found = 0usize;
    for k in 0..frames + 3 {
        let picture = &pictures[k % pictures.len()];
        #[allow(clippy::cast_precision_loss)]
        let at = Duration::from_secs_f64(k as f64 / 30.0);
        let start = Instant::now();
        let sightings = detector.detect(picture)?;
        let report = tracker.update(&sightings, at, &Pose::IDENTITY);
        tracker.perceive_into(&mut perceived);
        let took = start.elapsed();
        // The first frames warm the detector's buffers.
        if k >= 3 {
            latencies.push(took);
            found += report.seen.len();
        }
    }
    let total: Duration = latencies.iter().sum();
    latencies.sort_unstable();
    let at = |q: f64| {
        #[allow(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss
        )]
        let i = ((q * latencies.len() as f64).ceil() as usize).clamp(1, latencies.len()) - 1;
        latencies[i].as_secs_f64() * 1e3
    };
    #[allow(clippy::cast_precision_loss)]
    let n = latencies.len() as f64;
    #[allow(clippy::cast_precision_loss)]
    let per_frame = found as f64 / n;
    Ok((n / total.as_secs_f64(), at(0.5), at(0.99), per_frame))
}

/// The median times (ms) to make a 1280 × 720 frame grey from MJPEG and from YUYV.
fn conversions(frames: usize) -> Result<(f64, f64)> {
    let (width, height) = (1280, 720);
    let f = 0.9375 * f64::from(width);
    let camera = CameraInfo::pinhole(width, height, [f, f, 640.0, 360.0]);
    let picture = Renderer::new(&camera).render(
        &tags(),
        &Effects {
            noise_sigma: 3.0,
            ..Effects::default()
        },
    );
    let rgb: Vec<u8> = picture.pixels.iter().flat_map(|&v| [v, v, v]).collect();
    let mut mjpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut mjpeg, 85).encode(
        &rgb,
        width,
        height,
        image::ExtendedColorType::Rgb8,
    )?;
    let yuyv: Vec<u8> = picture.pixels.iter().flat_map(|&v| [v, 128]).collect();
    let mut converter = FrameConverter::new();
    let mut out = GrayImage::new(width, height);
    let mut median = |layout: PixelLayout, data: &[u8]| -> Result<f64> {
        let frame = RawFrame {
            layout,
            width_px: width,
            height_px: height,
            bytes_per_line: 2 * width as usize,
            data,
        };
        let mut times = Vec::with_capacity(frames);
        for _ in 0..frames {
            let start = Instant::now();
            converter.to_grey("bench frame", &frame, &mut out)?;
            times.push(start.elapsed());
        }
        times.sort_unstable();
        Ok(times[times.len() / 2].as_secs_f64() * 1e3)
    };
    Ok((
        median(PixelLayout::Mjpeg, &mjpeg)?,
        median(PixelLayout::Yuyv, &yuyv)?,
    ))
}

pub(crate) fn run(args: &PerceptionArgs) -> Result<()> {
    let frames = args.frames.max(1);
    let (small, large) = (measure(640, 480, frames)?, measure(1280, 720, frames)?);
    let (mjpeg_ms, yuyv_ms) = conversions(frames)?;
    let report = Report {
        fps_640x480: small.0,
        fps_1280x720: large.0,
        latency_p50_ms_640x480: small.1,
        latency_p99_ms_640x480: small.2,
        latency_p50_ms_1280x720: large.1,
        latency_p99_ms_1280x720: large.2,
        objects_per_frame_640x480: small.3,
        objects_per_frame_1280x720: large.3,
        mjpeg_to_grey_p50_ms_1280x720: mjpeg_ms,
        yuyv_to_grey_p50_ms_1280x720: yuyv_ms,
        threads: 1,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "frame to perceived state on one core: 640×480 {:.1} fps (p50 {:.2} ms, p99 {:.2} ms, {:.2} of 4 objects a frame); 1280×720 {:.1} fps (p50 {:.2} ms, p99 {:.2} ms, {:.2} of 4); a 1280×720 frame made grey: MJPEG {:.2} ms, YUYV {:.2} ms",
            report.fps_640x480,
            report.latency_p50_ms_640x480,
            report.latency_p99_ms_640x480,
            report.objects_per_frame_640x480,
            report.fps_1280x720,
            report.latency_p50_ms_1280x720,
            report.latency_p99_ms_1280x720,
            report.objects_per_frame_1280x720,
            report.mjpeg_to_grey_p50_ms_1280x720,
            report.yuyv_to_grey_p50_ms_1280x720,
        );
    }
    Ok(())
}
