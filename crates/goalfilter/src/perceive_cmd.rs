//! `goalfilter perceive --scene S --camera FILE (--images DIR | --device /dev/videoN | --ros2)
//! [--publish] [--json]`: where the scene's objects are in each picture, from their markers. A
//! folder's pictures are taken in name order, `1/--fps` seconds apart; a picture that cannot be
//! read is reported and skipped, and the command fails at the end if any was. A V4L2 camera's
//! frames, and a ROS 2 topic's ([`crate::perceive_ros2`]), are timed by the clock as they come,
//! until `--frames` or Ctrl-C; a frame that cannot be converted is reported and skipped, and a
//! source that stops sending ends the command with an error. `--publish` sends what is found
//! out on `/tf` and `/joint_states` as a marker detector would.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use goalfilter_core::Pose;
use goalfilter_perception::PerceptionError;
use goalfilter_perception::camera_file::{Camera, Mount, read_camera};
use goalfilter_perception::detect::Detector;
use goalfilter_perception::device::VideoDevice;
use goalfilter_perception::image::GrayImage;
use goalfilter_perception::tracker::{FrameReport, Tracker, TrackerConfig};
use goalfilter_sim::JointKind;
use serde::Serialize;

use crate::scene_cmd::load_scene;

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["images", "device", "ros2"])))]
pub(crate) struct PerceiveArgs {
    /// The scene: a built-in scene's name or a scene file, with its objects' markers.
    #[arg(long)]
    scene: String,
    /// The camera file: a ROS camera calibration (YAML) with the fixed camera's pose added.
    #[arg(long)]
    camera: PathBuf,
    /// A folder of PNG or JPEG pictures from that camera, taken in name order.
    #[arg(long)]
    images: Option<PathBuf>,
    /// A V4L2 camera (e.g. /dev/video0), set to the calibration's size: GREY, YUYV, UYVY,
    /// MJPG or RGB3/BGR3 frames.
    #[arg(long)]
    device: Option<PathBuf>,
    /// Frames from a ROS 2 topic: the config's ros2 image topic (by default the camera's
    /// image raw topic), or --image-topic; raw images, or JPEG on a topic ending in compressed.
    #[arg(long)]
    ros2: bool,
    /// With --ros2: the topic.
    #[arg(long, requires = "ros2")]
    image_topic: Option<String>,
    /// Publish what is found as a marker detector would, for demo with the ROS 2 robot: each
    /// object seen as a tf frame named by its id in the base frame (the config's ros2 topics),
    /// each joint read as a joint state named by its object's id.
    #[arg(long)]
    publish: bool,
    /// With --ros2 or --publish: the Zenoh router to connect to, tcp/HOST:PORT (default: the
    /// config's ros2.zenoh).
    #[arg(long)]
    zenoh: Option<String>,
    /// With --ros2 or --publish: the wire, zenoh or dds (default: the config's ros2.transport).
    #[arg(long)]
    transport: Option<String>,
    /// A configuration file (goalfilter config default prints one), for its ros2 section.
    #[arg(long)]
    config: Option<PathBuf>,
    /// With --device or --ros2: stop after this many frames (otherwise at Ctrl-C).
    #[arg(long, conflicts_with = "images")]
    frames: Option<u64>,
    /// With --images: pictures a second, for the times objects were seen.
    #[arg(long, default_value_t = 30.0)]
    fps: f64,
    /// Print one JSON object a picture (JSON Lines) instead of text.
    #[arg(long)]
    json: bool,
}

/// One object seen in one picture.
#[derive(Debug, Serialize)]
struct Seen {
    id: String,
    position_m: [f64; 3],
    yaw_deg: f64,
    quaternion_xyzw: [f64; 4],
    #[serde(skip_serializing_if = "Option::is_none")]
    joint: Option<JointSeen>,
    tags: Vec<u16>,
    reprojection_error_px: f64,
}

/// A joint's value: degrees for a hinge, metres for a slide.
#[derive(Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum JointSeen {
    Revolute { value_deg: f64 },
    Prismatic { value_m: f64 },
}

#[derive(Debug, Serialize)]
struct FrameOut {
    frame: String,
    t_s: f64,
    objects: Vec<Seen>,
    unknown_tags: Vec<u16>,
    refused_tags: Vec<u16>,
}

pub(crate) fn run(args: &PerceiveArgs) -> Result<()> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        bail!("--fps {}: expected a positive number", args.fps);
    }
    let scene = load_scene(&args.scene)?;
    if scene.objects.iter().all(|o| o.markers.is_empty()) {
        bail!(
            "{}: no object has markers, so nothing can be found",
            args.scene
        );
    }
    let camera = read_camera(&args.camera)?;
    if let Mount::Wrist { .. } = camera.mount {
        bail!(
            "{}: a wrist camera (ee_from_camera) needs the hand's pose at each picture, which \
             perceive does not have; it takes a fixed camera (world_from_camera)",
            args.camera.display()
        );
    }
    if !(args.ros2 || args.publish) && (args.zenoh.is_some() || args.transport.is_some()) {
        bail!("--zenoh and --transport are for --ros2 and --publish");
    }
    let file = crate::config::load_or_default(args.config.as_deref())?;
    let found_out = if args.publish {
        let ros2 = &file.ros2;
        let transport = ros2.transport(args.transport.as_deref(), args.zenoh.as_deref(), false)?;
        eprintln!(
            "publishing objects on {} and joints on {} through {}",
            ros2.topics.tf,
            ros2.topics.joint_states,
            crate::ros2_config::describe(&transport, ros2.domain)
        );
        Some(crate::perceive_ros2::FoundOut::open(
            transport,
            ros2.domain,
            &ros2.topics,
        )?)
    } else {
        None
    };
    let mut out = Output {
        json: args.json,
        found_out,
    };
    let tracker = Tracker::new(scene, camera, TrackerConfig::default());
    match (&args.images, &args.device) {
        (Some(dir), _) => from_folder(args, dir, tracker, &mut out),
        (None, Some(device)) => from_device(args, device, tracker, &mut out),
        (None, None) if args.ros2 => from_ros2(args, &file.ros2, tracker, &mut out),
        (None, None) => bail!("give --images DIR, --device /dev/videoN or --ros2"),
    }
}

/// Where each frame's objects go: stdout, and ROS 2 with `--publish`.
struct Output {
    json: bool,
    found_out: Option<crate::perceive_ros2::FoundOut>,
}

impl Output {
    /// One frame's objects.
    fn frame(
        &mut self,
        tracker: &Tracker,
        frame: &str,
        at: Duration,
        report: &FrameReport,
    ) -> Result<()> {
        let out = frame_out(tracker, frame, at, report);
        if self.json {
            println!("{}", serde_json::to_string(&out)?);
        } else {
            print_text(&out);
        }
        if let Some(found_out) = &mut self.found_out {
            found_out.publish(tracker, report, at)?;
        }
        Ok(())
    }
}

fn calibrated_size(camera: &Camera) -> (u32, u32) {
    (camera.info.width_px, camera.info.height_px)
}

fn from_folder(
    args: &PerceiveArgs,
    dir: &Path,
    mut tracker: Tracker,
    out: &mut Output,
) -> Result<()> {
    let (width, height) = calibrated_size(tracker.camera());
    let frames = pictures(dir)?;
    let mut detector = Detector::new();
    let mut failed = 0usize;
    for (n, path) in frames.iter().enumerate() {
        #[allow(clippy::cast_precision_loss)]
        let at = Duration::from_secs_f64(n as f64 / args.fps);
        let image = match GrayImage::read(path) {
            Ok(image) if (image.width_px, image.height_px) == (width, height) => image,
            Ok(image) => {
                eprintln!(
                    "{}: {} × {} pixels, but the camera file is for {width} × {height}; skipped",
                    path.display(),
                    image.width_px,
                    image.height_px
                );
                failed += 1;
                continue;
            }
            Err(e) => {
                eprintln!("{e}; skipped");
                failed += 1;
                continue;
            }
        };
        let sightings = detector.detect(&image)?;
        let seen = tracker.update(&sightings, at, &Pose::IDENTITY);
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        out.frame(&tracker, &name, at, &seen)?;
    }
    if failed > 0 {
        bail!("{failed} of {} pictures could not be used", frames.len());
    }
    Ok(())
}

fn from_ros2(
    args: &PerceiveArgs,
    ros2: &crate::ros2_config::Ros2Section,
    mut tracker: Tracker,
    out: &mut Output,
) -> Result<()> {
    let size = calibrated_size(tracker.camera());
    let transport = ros2.transport(args.transport.as_deref(), args.zenoh.as_deref(), false)?;
    let topic = args.image_topic.as_deref().unwrap_or(&ros2.topics.image);
    eprintln!(
        "{topic}: frames through {}",
        crate::ros2_config::describe(&transport, ros2.domain)
    );
    let mut source = crate::perceive_ros2::ImageTopic::open(transport, ros2.domain, topic)?;
    let interrupt = crate::runtime::interrupt_flag()?;
    let stop = || interrupt.load(std::sync::atomic::Ordering::Relaxed);
    let mut detector = Detector::new();
    let mut image = GrayImage::new(size.0, size.1);
    let started = std::time::Instant::now();
    let (mut n, mut broken) = (0u64, 0u64);
    while args.frames.is_none_or(|limit| n < limit) {
        let wait = crate::perceive_ros2::SILENT_FOR;
        let Some(used) = source.next_frame(size, wait, &stop, &mut image)? else {
            break;
        };
        n += 1;
        if let Err(e) = used {
            eprintln!("{e:#}; skipped");
            broken += 1;
            continue;
        }
        let at = started.elapsed();
        let sightings = detector.detect(&image)?;
        let seen = tracker.update(&sightings, at, &Pose::IDENTITY);
        out.frame(&tracker, &format!("frame {n}"), at, &seen)?;
    }
    if broken > 0 {
        eprintln!(
            "{broken} of {n} frames from {} could not be used",
            source.topic()
        );
    }
    Ok(())
}

/// How long a camera may send nothing before the command gives up on it.
const FRAME_TIMEOUT: Duration = Duration::from_secs(3);

fn from_device(
    args: &PerceiveArgs,
    path: &Path,
    mut tracker: Tracker,
    out: &mut Output,
) -> Result<()> {
    let (width, height) = calibrated_size(tracker.camera());
    let mut device = VideoDevice::open(path, width, height)?;
    let (_, fourcc) = device.layout();
    eprintln!(
        "{}: {width} × {height} {} frames",
        path.display(),
        String::from_utf8_lossy(&fourcc)
    );
    let interrupt = crate::runtime::interrupt_flag()?;
    let mut detector = Detector::new();
    let mut image = GrayImage::new(width, height);
    let started = std::time::Instant::now();
    let (mut n, mut broken) = (0u64, 0u64);
    while args.frames.is_none_or(|limit| n < limit)
        && !interrupt.load(std::sync::atomic::Ordering::Relaxed)
    {
        n += 1;
        match device.next_frame(FRAME_TIMEOUT, &mut image) {
            Ok(()) => {}
            // A broken frame (a JPEG cut short on the wire) is normal weather: the next one
            // comes a frame's time later.
            Err(e @ PerceptionError::Frame { .. }) => {
                eprintln!("{e}; skipped");
                broken += 1;
                continue;
            }
            Err(e) => return Err(e.into()),
        }
        let at = started.elapsed();
        let sightings = detector.detect(&image)?;
        let seen = tracker.update(&sightings, at, &Pose::IDENTITY);
        out.frame(&tracker, &format!("frame {n}"), at, &seen)?;
    }
    if broken > 0 {
        eprintln!("{broken} of {n} frames could not be used");
    }
    Ok(())
}

/// The folder's PNG and JPEG files, by name.
fn pictures(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the folder {}", dir.display()))?;
    let mut frames = Vec::new();
    for entry in entries {
        let path = entry
            .with_context(|| format!("reading {}", dir.display()))?
            .path();
        let picture = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"));
        if picture && path.is_file() {
            frames.push(path);
        }
    }
    frames.sort();
    if frames.is_empty() {
        bail!("{}: no PNG or JPEG pictures in it", dir.display());
    }
    Ok(frames)
}

fn frame_out(tracker: &Tracker, frame: &str, at: Duration, report: &FrameReport) -> FrameOut {
    let scene = tracker.scene();
    let objects = report
        .seen
        .iter()
        .filter_map(|&i| {
            let e = tracker.estimates().get(i)?;
            let model = scene.objects.get(i)?;
            // Its body as last seen (this picture may have shown only a door's tag).
            let pose = e.pose.map_or(model.world_from_object, |p| p.0);
            let joint = e.joint.filter(|j| j.1 == at).and_then(|(value, _)| {
                model.joint.as_ref().map(|j| match j.kind {
                    JointKind::Revolute => JointSeen::Revolute {
                        value_deg: value.to_degrees(),
                    },
                    JointKind::Prismatic => JointSeen::Prismatic { value_m: value },
                })
            });
            let q = pose.orientation.quaternion();
            let x_axis = pose.orientation * nalgebra::Vector3::x();
            Some(Seen {
                id: e.id.as_str().to_owned(),
                position_m: pose.position_m.into(),
                yaw_deg: x_axis.y.atan2(x_axis.x).to_degrees(),
                quaternion_xyzw: [q.i, q.j, q.k, q.w],
                joint,
                tags: e.tags.iter().map(|t| t.0).collect(),
                reprojection_error_px: e.rms_error_px,
            })
        })
        .collect();
    FrameOut {
        frame: frame.to_owned(),
        t_s: at.as_secs_f64(),
        objects,
        unknown_tags: report.unknown_tags.clone(),
        refused_tags: report.refused_tags.iter().map(|t| t.0).collect(),
    }
}

fn print_text(out: &FrameOut) {
    println!(
        "{}  t {:.3} s  {} objects seen",
        out.frame,
        out.t_s,
        out.objects.len()
    );
    for o in &out.objects {
        let [x, y, z] = o.position_m;
        let joint = match &o.joint {
            Some(JointSeen::Revolute { value_deg }) => format!("  joint {value_deg:6.1}°"),
            Some(JointSeen::Prismatic { value_m }) => format!("  joint {:5.1} cm", value_m * 100.0),
            None => String::new(),
        };
        let tags: Vec<String> = o.tags.iter().map(u16::to_string).collect();
        println!(
            "  {:<12} [{x:6.3}, {y:6.3}, {z:6.3}] m  yaw {:6.1}°{joint}  tags {}  {:.2} px",
            o.id,
            o.yaw_deg,
            tags.join(","),
            o.reprojection_error_px
        );
    }
    if !out.unknown_tags.is_empty() {
        println!("  tags not in the scene: {:?}", out.unknown_tags);
    }
    if !out.refused_tags.is_empty() {
        println!("  tags refused (fit too poor): {:?}", out.refused_tags);
    }
}
