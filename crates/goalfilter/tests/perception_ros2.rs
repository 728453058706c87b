//! `goalfilter perceive --ros2` on loopback (Zenoh, multicast off): the test is the router and
//! publishes the example's second picture as a camera driver would, in several encodings (one
//! of them unusable), and as `image_transport`'s compressed topic would; perceive finds the
//! objects in each usable frame, the microwave's door open 60°, and names the frame it could
//! not use. Every wait is bounded.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use goalfilter_core::{PerceivedState, SceneSource};
use goalfilter_perception::image::GrayImage;
use goalfilter_ros2::bridge::{BridgeConfig, Ros2Workcell};
use goalfilter_ros2::msgs::{CompressedImage, Header, Image, Message};
use goalfilter_ros2::node::{Node, NodeConfig, ZenohConfig, free_loopback_endpoint};
use goalfilter_sim::builtin_scene;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/perception")
}

/// Kills the process when the test ends, however it ends.
struct Running(Option<Child>);

impl Drop for Running {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// `goalfilter perceive --ros2` on `topic` through the router at `endpoint`, for `frames`,
/// with `more` arguments.
fn perceive(endpoint: &str, topic: &str, frames: u32, more: &[&str]) -> Running {
    let camera = example().join("camera.yaml");
    Running(Some(
        Command::new(env!("CARGO_BIN_EXE_goalfilter"))
            .args(["perceive", "--scene", "kitchen", "--camera"])
            .arg(camera)
            .args([
                "--ros2",
                "--image-topic",
                topic,
                "--zenoh",
                endpoint,
                "--json",
            ])
            .args(["--frames", &frames.to_string()])
            .args(more)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    ))
}

/// Publishes `messages` in turn, every 100 ms, until `perceive` ends (at most 60 s), calling
/// `each` after each; its JSON lines and its stderr.
fn publish_until_done<M: Message + Send + 'static>(
    node: &mut Node,
    topic: &str,
    messages: &[M],
    mut perceive: Running,
    mut each: impl FnMut(),
) -> (Vec<serde_json::Value>, String) {
    let mut publisher = node.publisher::<M>(topic, 2).unwrap();
    let started = Instant::now();
    let child = perceive.0.as_mut().unwrap();
    // Read as it comes: a pipe left unread fills (64 KiB) and stops perceive mid-line.
    let reader = |mut pipe: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = pipe.read_to_string(&mut text);
            text
        })
    };
    let stdout = reader(Box::new(child.stdout.take().unwrap()));
    let stderr = reader(Box::new(child.stderr.take().unwrap()));
    let mut k = 0;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_mins(1) {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "perceive did not end in 60 s; it wrote {} lines and:\n{}",
                stdout.join().unwrap().lines().count(),
                stderr.join().unwrap()
            );
        }
        publisher.publish(&messages[k % messages.len()], 0).unwrap();
        k += 1;
        std::thread::sleep(Duration::from_millis(100));
        each();
    };
    let (stdout, stderr) = (stdout.join().unwrap(), stderr.join().unwrap());
    assert!(status.success(), "{stderr}");
    let lines = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (lines, stderr)
}

/// Every line sees at least seven of the kitchen's objects, the microwave's door at 60°.
fn check_objects(lines: &[serde_json::Value], stderr: &str) {
    for line in lines {
        let objects = line["objects"].as_array().unwrap();
        assert!(objects.len() >= 7, "{line}\n{stderr}");
        let door = objects
            .iter()
            .find(|o| o["id"] == "microwave")
            .and_then(|o| o["joint"]["value_deg"].as_f64())
            .unwrap_or_else(|| panic!("no microwave door in {line}"));
        assert!((door - 60.0).abs() < 3.0, "{door}° for 60°");
    }
}

fn header() -> Header {
    Header {
        frame_id: "camera_optical_frame".into(),
        ..Header::default()
    }
}

#[test]
fn frames_from_a_ros_2_image_topic_are_perceived_in_each_encoding() {
    let picture = GrayImage::read(&example().join("images/frame_01.jpg")).unwrap();
    let (w, h) = (picture.width_px, picture.height_px);
    let image = |encoding: &str, step: u32, data: Vec<u8>| Image {
        header: header(),
        height: h,
        width: w,
        encoding: encoding.into(),
        is_bigendian: 0,
        step,
        data,
    };
    // Rows padded by 16 bytes in the YUYV frame, as some drivers pad them.
    let yuyv: Vec<u8> = picture
        .pixels
        .chunks_exact(w as usize)
        .flat_map(|row| {
            let mut out: Vec<u8> = row.iter().flat_map(|&v| [v, 128]).collect();
            out.extend([0; 16]);
            out
        })
        .collect();
    let bgr: Vec<u8> = picture.pixels.iter().flat_map(|&v| [v, v, v]).collect();
    let messages = [
        image("mono8", w, picture.pixels.clone()),
        image("yuv422_yuy2", 2 * w + 16, yuyv),
        image("16UC1", 2 * w, vec![0; (2 * w * h) as usize]),
        image("bgr8", 3 * w, bgr),
    ];
    let endpoint = free_loopback_endpoint().unwrap();
    let mut node = Node::open(NodeConfig::named(
        "test_camera",
        ZenohConfig::router(&endpoint),
    ))
    .unwrap();
    let topic = "/camera/image_raw";
    let (lines, stderr) = publish_until_done(
        &mut node,
        topic,
        &messages,
        perceive(&endpoint, topic, 8, &[]),
        || {},
    );
    assert!(lines.len() >= 4, "{} frames used:\n{stderr}", lines.len());
    check_objects(&lines, &stderr);
    assert!(
        stderr.contains("the encoding \"16UC1\"") && stderr.contains("skipped"),
        "{stderr}"
    );
}

#[test]
fn jpeg_frames_from_a_compressed_topic_are_perceived() {
    let jpeg = std::fs::read(example().join("images/frame_01.jpg")).unwrap();
    let message = CompressedImage {
        header: header(),
        format: "mono8; jpeg compressed mono8".into(),
        data: jpeg,
    };
    let endpoint = free_loopback_endpoint().unwrap();
    let mut node = Node::open(NodeConfig::named(
        "test_camera",
        ZenohConfig::router(&endpoint),
    ))
    .unwrap();
    let topic = "/camera/image_raw/compressed";
    let (lines, stderr) = publish_until_done(
        &mut node,
        topic,
        &[message],
        perceive(&endpoint, topic, 2, &[]),
        || {},
    );
    assert_eq!(lines.len(), 2, "{stderr}");
    check_objects(&lines, &stderr);
}

/// `--publish`: what perceive finds goes out as a marker detector's `/tf` frames and
/// `/joint_states`, and the bridge `demo --robot ros2` drives through reads it: the mug where
/// the picture has it, the microwave's door open 60°.
#[test]
fn published_objects_reach_the_bridge_as_a_marker_detectors_would() {
    let picture = GrayImage::read(&example().join("images/frame_01.jpg")).unwrap();
    let message = Image {
        header: header(),
        height: picture.height_px,
        width: picture.width_px,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: picture.width_px,
        data: picture.pixels,
    };
    let endpoint = free_loopback_endpoint().unwrap();
    let mut node = Node::open(NodeConfig::named(
        "test_camera",
        ZenohConfig::router(&endpoint),
    ))
    .unwrap();
    let bridge = Ros2Workcell::new(
        builtin_scene("kitchen").unwrap(),
        Node::open(NodeConfig::named(
            "test_arm",
            ZenohConfig::peer_of(&endpoint),
        ))
        .unwrap(),
        BridgeConfig::default(),
    )
    .unwrap();
    let topic = "/camera/image_raw";
    let mut seen = PerceivedState::default();
    let (lines, stderr) = publish_until_done(
        &mut node,
        topic,
        &[message],
        perceive(&endpoint, topic, 20, &["--publish"]),
        || bridge.perceive(Duration::from_secs(100), &mut seen),
    );
    assert_eq!(lines.len(), 20, "{stderr}");
    let object = |id: &str| seen.objects.iter().find(|o| o.id.as_str() == id).unwrap();
    let mug = object("mug");
    let at = mug.world_from_object.position_m;
    assert!(
        (at.x - 0.55).hypot(at.y + 0.05) < 0.01,
        "the mug at {at:?}, from /tf\n{stderr}"
    );
    assert!(mug.seen_at > Duration::ZERO, "the mug was seen over /tf");
    let door = object("microwave").joint.unwrap().value.to_degrees();
    assert!(
        (door - 60.0).abs() < 3.0,
        "the microwave's door at {door:.1}° from /joint_states"
    );
}
