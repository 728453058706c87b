//! `goalfilter perceive --ros2`: camera frames from a ROS 2 topic, as a camera driver
//! publishes them (`sensor_msgs/msg/Image`: `mono8`, `rgb8`, `bgr8`, `rgba8`, `bgra8`,
//! `yuv422`, `yuv422_yuy2`) or as `image_transport` compresses them
//! (`sensor_msgs/msg/CompressedImage` in JPEG, on a topic whose name ends in `/compressed`). The newest frame is taken each time, older ones waiting
//! are dropped, as a tracker that cannot keep up should. A frame that cannot be used (another
//! encoding, another size than the calibration's) is reported and skipped.
//!
//! With `--publish`, whatever the pictures' source, the objects found go out as a marker
//! detector's would ([`FoundOut`]).

use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use goalfilter_perception::image::GrayImage;
use goalfilter_perception::raw_frame::{FrameConverter, PixelLayout, RawFrame};
use goalfilter_perception::tracker::{FrameReport, Tracker};
use goalfilter_ros2::msgs::{
    CompressedImage, Header, Image, JointState, TfMessage, Time, TransformStamped,
};
use goalfilter_ros2::node::{Node, NodeConfig, Publisher, Subscription, Transport};
use goalfilter_ros2::topics::Topics;

/// No frame for this long and the topic is given up on.
pub(crate) const SILENT_FOR: Duration = Duration::from_secs(10);

/// Where frames come from: raw or compressed.
enum Feed {
    Raw(Subscription<Image>),
    Compressed(Subscription<CompressedImage>),
}

/// A ROS 2 image topic, subscribed on a node of its own.
pub(crate) struct ImageTopic {
    topic: String,
    feed: Feed,
    converter: FrameConverter,
    received: u64,
    _node: Node,
}

impl ImageTopic {
    /// Subscribes to `topic` over `transport`.
    ///
    /// # Errors
    /// When the node cannot be opened or the topic's name is not a ROS name.
    pub(crate) fn open(transport: Transport, domain: u32, topic: &str) -> Result<Self> {
        let mut node = Node::open(NodeConfig {
            name: "goalfilter_perceive".into(),
            namespace: "/".into(),
            domain,
            transport,
        })
        .context("opening the camera's ROS 2 node")?;
        let subscribe = || format!("subscribing to {topic}");
        let feed = if topic.ends_with("/compressed") {
            Feed::Compressed(node.subscription(topic, 2).with_context(subscribe)?)
        } else {
            Feed::Raw(node.subscription(topic, 2).with_context(subscribe)?)
        };
        Ok(Self {
            topic: topic.to_owned(),
            feed,
            converter: FrameConverter::new(),
            received: 0,
            _node: node,
        })
    }

    /// The topic's name.
    pub(crate) fn topic(&self) -> &str {
        &self.topic
    }

    /// Waits (at most `timeout`, polling, or until `stop` says so) for the newest frame, and
    /// writes it grey into `out`, checked against the calibration's `width × height`. `None`
    /// when stopped; `Some(Err)` for a frame that cannot be used, naming it.
    ///
    /// # Errors
    /// When no frame comes within `timeout`.
    pub(crate) fn next_frame(
        &mut self,
        (width, height): (u32, u32),
        timeout: Duration,
        stop: &dyn Fn() -> bool,
        out: &mut GrayImage,
    ) -> Result<Option<Result<()>>> {
        let until = Instant::now() + timeout;
        loop {
            if stop() {
                return Ok(None);
            }
            let used = match &self.feed {
                Feed::Raw(sub) => sub.latest().map(|image| {
                    self.received += 1;
                    let what = format!("{} message {}", self.topic, self.received);
                    raw(&mut self.converter, &what, &image, (width, height), out)
                }),
                Feed::Compressed(sub) => sub.latest().map(|image| {
                    self.received += 1;
                    let what = format!("{} message {}", self.topic, self.received);
                    compressed(&mut self.converter, &what, &image, (width, height), out)
                }),
            };
            if let Some(used) = used {
                return Ok(Some(used));
            }
            if Instant::now() >= until {
                bail!(
                    "{}: no frame in {:.0} s (is the camera's driver running, on this topic? \
                     `ros2 topic list` shows what is published)",
                    self.topic,
                    timeout.as_secs_f64()
                );
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

/// A `sensor_msgs/msg/Image` made grey.
fn raw(
    converter: &mut FrameConverter,
    what: &str,
    image: &Image,
    (width, height): (u32, u32),
    out: &mut GrayImage,
) -> Result<()> {
    let Some(layout) = PixelLayout::from_ros_encoding(&image.encoding) else {
        bail!(
            "{what}: the encoding {:?}; expected mono8, rgb8, bgr8, rgba8, bgra8, yuv422 or \
             yuv422_yuy2",
            image.encoding
        );
    };
    if (image.width, image.height) != (width, height) {
        bail!(
            "{what}: {} × {} pixels, but the camera file is for {width} × {height}",
            image.width,
            image.height
        );
    }
    let frame = RawFrame {
        layout,
        width_px: image.width,
        height_px: image.height,
        bytes_per_line: image.step as usize,
        data: &image.data,
    };
    converter.to_grey(what, &frame, out)?;
    Ok(())
}

/// A `sensor_msgs/msg/CompressedImage` made grey (JPEG only).
fn compressed(
    converter: &mut FrameConverter,
    what: &str,
    image: &CompressedImage,
    (width, height): (u32, u32),
    out: &mut GrayImage,
) -> Result<()> {
    if !image.format.to_ascii_lowercase().contains("jpeg") {
        bail!(
            "{what}: the format {:?}; expected JPEG (image_transport's compressed topic with \
             format jpeg)",
            image.format
        );
    }
    let frame = RawFrame {
        layout: PixelLayout::Mjpeg,
        width_px: width,
        height_px: height,
        bytes_per_line: 0,
        data: &image.data,
    };
    converter.to_grey(what, &frame, out)?;
    Ok(())
}

/// What perceive found, out to ROS 2 as a marker detector would publish it: each object seen in
/// a frame as a `/tf` frame named by its id in the base frame, and each joint read as a
/// `/joint_states` joint named by its object's id; what `demo --robot ros2` reads.
pub(crate) struct FoundOut {
    tf: Publisher<TfMessage>,
    joints: Publisher<JointState>,
    base_frame: String,
    _node: Node,
}

impl FoundOut {
    /// Publishers on `topics`' `/tf` and `/joint_states`, on a node of their own.
    ///
    /// # Errors
    /// When the node or a publisher cannot be opened.
    pub(crate) fn open(transport: Transport, domain: u32, topics: &Topics) -> Result<Self> {
        let mut node = Node::open(NodeConfig {
            name: "goalfilter_markers".into(),
            namespace: "/".into(),
            domain,
            transport,
        })
        .context("opening perceive's ROS 2 node")?;
        let tf = node
            .publisher(&topics.tf, 10)
            .with_context(|| format!("publishing on {}", topics.tf))?;
        let joints = node
            .publisher(&topics.joint_states, 10)
            .with_context(|| format!("publishing on {}", topics.joint_states))?;
        Ok(Self {
            tf,
            joints,
            base_frame: topics.base_frame.clone(),
            _node: node,
        })
    }

    /// Publishes the objects seen in the frame at `at` (`report`), stamped now.
    ///
    /// # Errors
    /// When a message cannot be sent.
    pub(crate) fn publish(
        &mut self,
        tracker: &Tracker,
        report: &FrameReport,
        at: Duration,
    ) -> Result<()> {
        let now_ns = goalfilter_ros2::unix_ns();
        let header = Header {
            stamp: Time::from_unix_ns(now_ns),
            frame_id: self.base_frame.clone(),
        };
        let mut tf = TfMessage::default();
        let mut joints = JointState {
            header: header.clone(),
            ..JointState::default()
        };
        for &i in &report.seen {
            let Some(e) = tracker.estimates().get(i) else {
                continue;
            };
            if let Some((pose, seen_at)) = e.pose
                && seen_at == at
            {
                tf.transforms.push(TransformStamped {
                    header: header.clone(),
                    child_frame_id: e.id.as_str().to_owned(),
                    transform: goalfilter_ros2::topics::pose(&pose),
                });
            }
            if let Some((value, seen_at)) = e.joint
                && seen_at == at
            {
                joints.name.push(e.id.as_str().to_owned());
                joints.position.push(value);
            }
        }
        if !tf.transforms.is_empty() {
            self.tf.publish(&tf, now_ns)?;
        }
        if !joints.name.is_empty() {
            self.joints.publish(&joints, now_ns)?;
        }
        Ok(())
    }
}

/// How the camera's thread did.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CameraNodeStats {
    /// Frames processed.
    pub frames: u64,
    /// Frames that could not be used.
    pub broken: u64,
}

/// `demo --robot ros2 --perception`: the camera topic through the detector and the tracker on
/// a thread of its own, the objects found published as [`FoundOut`] does, for the bridge to
/// read like any marker detector's. A silent camera is waited for (the objects keep their
/// last poses and grow old); it is said once.
pub(crate) struct CameraNode {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<Result<CameraNodeStats>>>,
}

impl CameraNode {
    /// Starts the thread: frames from `topics.image`, objects out on `topics.tf` and
    /// `topics.joint_states`.
    ///
    /// # Errors
    /// When the thread cannot be started; what fails on it is [`CameraNode::finish`]'s.
    pub(crate) fn start(
        tracker: Tracker,
        (transport, domain): (Transport, u32),
        topics: Topics,
    ) -> Result<Self> {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let stopped = std::sync::Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("goalfilter-camera".into())
            .spawn(move || camera_loop(tracker, (transport, domain), &topics, &stopped))
            .context("starting the camera's thread")?;
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }

    /// Stops the thread: how it did.
    ///
    /// # Errors
    /// What ended it early.
    pub(crate) fn finish(mut self) -> Result<CameraNodeStats> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        match self.thread.take().map(std::thread::JoinHandle::join) {
            Some(Ok(stats)) => stats,
            Some(Err(_)) => bail!("the camera's thread panicked"),
            None => Ok(CameraNodeStats::default()),
        }
    }
}

impl Drop for CameraNode {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
    }
}

fn camera_loop(
    mut tracker: Tracker,
    (transport, domain): (Transport, u32),
    topics: &Topics,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<CameraNodeStats> {
    let size = (
        tracker.camera().info.width_px,
        tracker.camera().info.height_px,
    );
    let mut source = ImageTopic::open(transport.clone(), domain, &topics.image)?;
    let mut out = FoundOut::open(transport, domain, topics)?;
    let mut detector = goalfilter_perception::detect::Detector::new();
    let mut image = GrayImage::new(size.0, size.1);
    let started = Instant::now();
    let mut stats = CameraNodeStats::default();
    let mut told_silent = false;
    let stopped = || stop.load(std::sync::atomic::Ordering::Relaxed);
    while !stopped() {
        let used = match source.next_frame(size, SILENT_FOR, &stopped, &mut image) {
            Ok(Some(used)) => used,
            Ok(None) => break,
            Err(e) => {
                if !told_silent {
                    eprintln!("{e:#}; the objects keep their last poses meanwhile");
                    told_silent = true;
                }
                continue;
            }
        };
        if let Err(e) = used {
            if stats.broken == 0 {
                eprintln!("{e:#}; skipped (said for the first only)");
            }
            stats.broken += 1;
            continue;
        }
        let at = started.elapsed();
        let sightings = detector.detect(&image)?;
        let report = tracker.update(&sightings, at, &goalfilter_core::Pose::IDENTITY);
        out.publish(&tracker, &report, at)?;
        stats.frames += 1;
    }
    Ok(stats)
}
