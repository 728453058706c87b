//! `goalfilter demo --robot ros2 --user ros2-joy` against `goalfilter sim-node --zenoh-router`,
//! two processes on loopback (multicast off): the test publishes `sensor_msgs/msg/Joy` with the
//! left stick pushed up (forward, +x) and watches the simulated arm move in `/tf`; then it
//! presses Start and the session ends by itself. Every wait is bounded.

use std::net::TcpListener;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use goalfilter_ros2::msgs::{Header, Joy, MarkerArray, StringMsg, TfMessage};
use goalfilter_ros2::node::{Node, NodeConfig, ZenohConfig};

/// Kills the process when the test ends, however it ends.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn ee_x(tf: &TfMessage) -> Option<f64> {
    tf.transforms
        .iter()
        .find(|t| t.header.frame_id == "world" && t.child_frame_id == "tool0")
        .map(|t| t.transform.position.x)
}

/// Waits for the end effector's x in `/tf` from sim-node.
fn first_x(tf: &goalfilter_ros2::node::Subscription<TfMessage>) -> f64 {
    let until = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(x) = tf.latest().as_ref().and_then(ee_x) {
            return x;
        }
        assert!(Instant::now() < until, "no /tf from sim-node in 10 s");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// `goalfilter` with `args` (split at spaces) and then `last`, its output piped.
fn start(args: &str, last: &str) -> Running {
    Running(
        Command::new(env!("CARGO_BIN_EXE_goalfilter"))
            .args(args.split_whitespace())
            .arg(last)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    )
}

#[test]
fn a_joystick_over_ros_2_drives_the_simulated_arm_and_start_ends_the_session() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let _robot = start(
        "sim-node --scene kitchen --zenoh-router --seconds 60 --zenoh",
        &endpoint,
    );
    std::thread::sleep(Duration::from_millis(500));
    let mut demo = start(
        "demo --robot ros2 --scene kitchen --user ros2-joy --condition teleop --seconds 30 \
         --json --zenoh",
        &endpoint,
    );
    let mut node = Node::open(NodeConfig {
        name: "test_joy".into(),
        namespace: "/".into(),
        domain: 0,
        zenoh: ZenohConfig {
            connect: vec![endpoint.clone()],
            ..ZenohConfig::default()
        },
    })
    .unwrap();
    let tf = node.subscription::<TfMessage>("/tf", 10).unwrap();
    let mut joy = node.publisher::<Joy>("/joy", 10).unwrap();
    let belief = node
        .subscription::<StringMsg>("/goalfilter/belief", 10)
        .unwrap();
    let markers = node
        .subscription::<MarkerArray>("/goalfilter/markers", 10)
        .unwrap();
    let first = first_x(&tf);
    // Left stick fully up (ROS: axes[1] = +1), triggers released, for up to 5 s or until the
    // hand has gone 5 cm forward.
    let push = |start: bool| Joy {
        header: Header::default(),
        axes: vec![0.0, if start { 0.0 } else { 1.0 }, 1.0, 0.0, 0.0, 1.0],
        buttons: vec![0, 0, 0, 0, 0, 0, 0, i32::from(start)],
    };
    let until = Instant::now() + Duration::from_secs(5);
    let mut moved = 0.0;
    while Instant::now() < until && moved < 0.05 {
        joy.publish(&push(false), 0).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if let Some(x) = tf.latest().as_ref().and_then(ee_x) {
            moved = x - first;
        }
    }
    assert!(
        moved >= 0.05,
        "the hand moved {moved:.3} m forward in 5 s of a full stick"
    );
    // The belief goes out as JSON and as markers for RViz, ten times a second.
    let json = belief.latest().expect("the belief arrives").data;
    let parsed: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(
        parsed["goals"].is_array() && parsed["t_s"].as_f64().unwrap() > 0.0,
        "{json}"
    );
    assert!(markers.latest().is_some_and(|m| !m.markers.is_empty()));
    // Start: the session ends by itself, cleanly, and says so.
    let until = Instant::now() + Duration::from_secs(10);
    while demo.0.try_wait().unwrap().is_none() {
        assert!(Instant::now() < until, "the session did not end on Start");
        joy.publish(&push(true), 0).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = std::mem::replace(&mut demo.0, Command::new("true").spawn().unwrap())
        .wait_with_output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["ended"], "device_finished", "{summary}");
    assert!(
        summary["control_time_s"].as_f64().unwrap() > 0.3,
        "{summary}"
    );
    assert_eq!(summary["command_failures"], 0, "{summary}");
}
