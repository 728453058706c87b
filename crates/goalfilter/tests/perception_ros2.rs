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

/// The snapshots the dashboard at `addr` sends over its WebSocket, until one satisfies
/// `wanted` (it is returned) or `limit` passes (`None`).
fn snapshot_until(
    addr: &str,
    limit: Duration,
    wanted: impl Fn(&serde_json::Value) -> bool,
) -> Option<serde_json::Value> {
    let until = Instant::now() + limit;
    let stream = loop {
        match std::net::TcpStream::connect(addr) {
            Ok(stream) => break stream,
            Err(_) if Instant::now() < until => std::thread::sleep(Duration::from_millis(100)),
            Err(e) => panic!("no dashboard at {addr}: {e}"),
        }
    };
    stream
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let (mut ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).unwrap();
    while Instant::now() < until {
        if let Ok(tungstenite::Message::Text(text)) = ws.read() {
            let snapshot: serde_json::Value = serde_json::from_str(text.as_str()).unwrap();
            if wanted(&snapshot) {
                return Some(snapshot);
            }
        }
    }
    None
}

/// The whole path in two processes, as on a real arm: `sim-node --camera` publishes the arm on
/// `/tf` and pictures of the objects' markers (not the objects), and `demo --robot ros2
/// --perception` finds the objects in them. The simulator's scene has the mug moved 12 cm from
/// where the demo's scene file has it: the demo's dashboard shows it where the camera sees it.
#[test]
fn a_ros_2_session_takes_its_objects_from_the_camera() {
    let kitchen = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/kitchen.toml"),
    )
    .unwrap();
    let mug_at = "position_m = [0.50, -0.20, 0.05]";
    assert_eq!(kitchen.matches(mug_at).count(), 1, "the mug's line");
    let dir = std::env::temp_dir().join(format!("goalfilter-camera-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let moved = dir.join("kitchen.toml");
    std::fs::write(
        &moved,
        kitchen.replace(mug_at, "position_m = [0.62, -0.18, 0.05]"),
    )
    .unwrap();
    let endpoint = free_loopback_endpoint().unwrap();
    let camera = example().join("camera.yaml");
    let goalfilter = || Command::new(env!("CARGO_BIN_EXE_goalfilter"));
    let mut robot = Running(Some(
        goalfilter()
            .args([
                "sim-node",
                "--zenoh-router",
                "--seconds",
                "60",
                "--zenoh",
                &endpoint,
            ])
            .arg("--scene")
            .arg(&moved)
            .arg("--camera")
            .arg(&camera)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    ));
    std::thread::sleep(Duration::from_millis(500));
    let dashboard = {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        format!("127.0.0.1:{port}")
    };
    let mut demo = Running(Some(
        goalfilter()
            .args([
                "demo", "--robot", "ros2", "--scene", "kitchen", "--user", "ros2-joy",
            ])
            .args(["--condition", "teleop", "--seconds", "30", "--json"])
            .args(["--dashboard", &dashboard, "--zenoh", &endpoint])
            .arg("--perception")
            .arg(&camera)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    ));
    let mug_moved = |s: &serde_json::Value| {
        s["objects"].as_array().is_some_and(|objects| {
            objects.iter().any(|o| {
                o["id"] == "mug"
                    && o["position_m"][0]
                        .as_f64()
                        .is_some_and(|x| (x - 0.62).abs() < 0.01)
                    && o["position_m"][1]
                        .as_f64()
                        .is_some_and(|y| (y + 0.18).abs() < 0.01)
            })
        })
    };
    let seen = snapshot_until(&dashboard, Duration::from_secs(30), mug_moved);
    // The first signal ends the session, the second the dashboard's replay after it.
    let child = demo.0.as_mut().unwrap();
    for _ in 0..2 {
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        std::thread::sleep(Duration::from_millis(500));
    }
    let out = demo.0.take().unwrap().wait_with_output().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if seen.is_none() {
        let sim = robot.0.take().unwrap();
        let _ = Command::new("kill").arg(sim.id().to_string()).status();
        let sim = sim.wait_with_output().unwrap();
        panic!(
            "the dashboard never showed the mug where the camera sees it\n{stderr}\nsim-node: {}",
            String::from_utf8_lossy(&sim.stderr)
        );
    }
    assert!(stderr.contains("the camera: "), "{stderr}");
}
