//! `goalfilter perceive --ros2` on loopback (Zenoh, multicast off): the test is the router and
//! publishes the example's second picture as a camera driver would, in several encodings (one
//! of them unusable), and as `image_transport`'s compressed topic would; perceive finds the
//! objects in each usable frame, the microwave's door open 60°, and names the frame it could
//! not use. Every wait is bounded.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use goalfilter_perception::image::GrayImage;
use goalfilter_ros2::msgs::{CompressedImage, Header, Image, Message};
use goalfilter_ros2::node::{Node, NodeConfig, ZenohConfig, free_loopback_endpoint};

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

/// `goalfilter perceive --ros2` on `topic` through the router at `endpoint`, for `frames`.
fn perceive(endpoint: &str, topic: &str, frames: u32) -> Running {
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
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    ))
}

/// Publishes `messages` in turn, every 100 ms, until `perceive` ends (at most 60 s); its JSON
/// lines and its stderr.
fn publish_until_done<M: Message + Send + 'static>(
    node: &mut Node,
    topic: &str,
    messages: &[M],
    mut perceive: Running,
) -> (Vec<serde_json::Value>, String) {
    let mut publisher = node.publisher::<M>(topic, 2).unwrap();
    let started = Instant::now();
    let child = perceive.0.as_mut().unwrap();
    let mut k = 0;
    while child.try_wait().unwrap().is_none() {
        assert!(
            started.elapsed() < Duration::from_mins(1),
            "perceive did not end in 60 s"
        );
        publisher.publish(&messages[k % messages.len()], 0).unwrap();
        k += 1;
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = perceive.0.take().unwrap().wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let lines = String::from_utf8_lossy(&out.stdout)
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
    let (lines, stderr) =
        publish_until_done(&mut node, topic, &messages, perceive(&endpoint, topic, 8));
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
    let (lines, stderr) =
        publish_until_done(&mut node, topic, &[message], perceive(&endpoint, topic, 2));
    assert_eq!(lines.len(), 2, "{stderr}");
    check_objects(&lines, &stderr);
}
