//! `goalfilter demo --robot ros2 --user ros2-joy` on loopback (multicast off), driven by
//! `sensor_msgs/msg/Joy` messages the test publishes:
//!
//! - against `goalfilter sim-node --zenoh-router`, two processes: the left stick pushed up moves
//!   the simulated arm forward in `/tf`, the belief goes out, the live dashboard shows the arm
//!   where `/tf` has it, Start ends the session and the dashboard then replays it;
//! - against the simulator as a ROS 2 robot in the test's own process (`SimNode`, the router), a
//!   simulated participant looking at that world pushes the stick and the gripper's button
//!   through `Joy`, and gets the kitchen's first task done: the demo judges it done on what it
//!   perceived over the wire and ends with success;
//! - with the test as the router, a `sim-node` killed mid-push: within 200 ms every twist the
//!   demo sends is zero, and it names what is missing and where to look;
//! - the first again over DDS (`--transport dds`, 127.0.0.1 only, in a network namespace that
//!   holds only loopback): the stick moves the arm, Start ends the session.
//!
//! Every wait is bounded.

#[path = "../../goalfilter-ros2/tests/common/mod.rs"]
mod common;

use std::net::TcpListener;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use goalfilter_core::{DeviceView, Gripper, HumanInput, InputDevice, Twist};
use goalfilter_ros2::msgs::{Header, Joy, MarkerArray, StringMsg, TfMessage};
use goalfilter_ros2::node::{Node, NodeConfig, ZenohConfig, free_loopback_endpoint};
use goalfilter_ros2::sim_node::{SimNode, SimNodeConfig};
use goalfilter_sim::{
    OperatorConfig, SimConfig, SimulatedOperator, World, builtin_scenario, builtin_scene,
};

/// These tests run in real time against processes of their own (the kitchen's task at 100 Hz
/// among them), on a machine that may have two cores: run together they starve each other and
/// the person's presses go late. Each holds this while it runs.
fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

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

/// The test's own node, called `name`, on `zenoh`.
fn node(name: &str, zenoh: ZenohConfig) -> Node {
    Node::open(NodeConfig::named(name, zenoh)).unwrap()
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

/// The first snapshot the dashboard at `addr` sends over its WebSocket, within 10 s.
fn first_snapshot(addr: &str) -> serde_json::Value {
    let until = Instant::now() + Duration::from_secs(10);
    let stream = std::net::TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let (mut ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).unwrap();
    loop {
        assert!(
            Instant::now() < until,
            "no snapshot from the dashboard in 10 s"
        );
        if let Ok(tungstenite::Message::Text(text)) = ws.read() {
            return serde_json::from_str(text.as_str()).unwrap();
        }
    }
}

/// The left stick fully up (ROS: axes[1] = +1), triggers released; with `start`, the stick
/// centred and Start held instead.
fn push(start: bool) -> Joy {
    Joy {
        header: Header::default(),
        axes: vec![0.0, if start { 0.0 } else { 1.0 }, 1.0, 0.0, 0.0, 1.0],
        buttons: vec![0, 0, 0, 0, 0, 0, 0, i32::from(start)],
    }
}

/// Pushes the stick for up to `limit` or until the hand has gone 5 cm forward in `/tf`; how far
/// it went.
fn push_for_5_cm(
    joy: &mut goalfilter_ros2::node::Publisher<Joy>,
    tf: &goalfilter_ros2::node::Subscription<TfMessage>,
    limit: Duration,
) -> f64 {
    let first = first_x(tf);
    let until = Instant::now() + limit;
    let mut moved = 0.0;
    while Instant::now() < until && moved < 0.05 {
        joy.publish(&push(false), 0).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if let Some(x) = tf.latest().as_ref().and_then(ee_x) {
            moved = x - first;
        }
    }
    moved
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
    let _one_at_a_time = one_at_a_time();
    let endpoint = free_loopback_endpoint().unwrap();
    let dashboard = format!("127.0.0.1:{}", free_port());
    let _robot = start(
        "sim-node --scene kitchen --zenoh-router --seconds 60 --zenoh",
        &endpoint,
    );
    std::thread::sleep(Duration::from_millis(500));
    let mut demo = start(
        &format!(
            "demo --robot ros2 --scene kitchen --user ros2-joy --condition teleop --seconds 30 \
             --json --dashboard {dashboard} --zenoh"
        ),
        &endpoint,
    );
    let mut node = node("test_joy", ZenohConfig::peer_of(&endpoint));
    let tf = node.subscription::<TfMessage>("/tf", 10).unwrap();
    let mut joy = node.publisher::<Joy>("/joy", 10).unwrap();
    let belief = node
        .subscription::<StringMsg>("/goalfilter/belief", 10)
        .unwrap();
    let markers = node
        .subscription::<MarkerArray>("/goalfilter/markers", 10)
        .unwrap();
    let moved = push_for_5_cm(&mut joy, &tf, Duration::from_secs(5));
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
    // The live dashboard shows the arm where `/tf` says it is.
    let snapshot = first_snapshot(&dashboard);
    let shown_x = snapshot["ee_m"][0].as_f64().unwrap();
    // `latest` took what had come: wait for the next `/tf`.
    let tf_x = first_x(&tf);
    assert!((shown_x - tf_x).abs() < 0.03, "{shown_x} against {tf_x}");
    assert_eq!(
        snapshot["objects"].as_array().unwrap().len(),
        builtin_scene("kitchen").unwrap().objects.len(),
        "{snapshot}"
    );
    // Start: the session ends by itself, cleanly, and says so. The dashboard then serves the
    // session's replay until told to stop (as Ctrl-C would).
    for _ in 0..20 {
        joy.publish(&push(true), 0).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        demo.0.try_wait().unwrap().is_none(),
        "the dashboard serves on"
    );
    let replay = first_snapshot(&dashboard);
    let replayed = replay["timeline"].as_array().map_or(0, Vec::len);
    assert!(replayed >= 5, "{replayed} snapshots replayed");
    let stopped = Command::new("kill")
        .args(["-TERM", &demo.0.id().to_string()])
        .status()
        .unwrap();
    assert!(stopped.success());
    let (summary, _) = ended(&mut demo);
    assert_eq!(summary["ended"], "device_finished", "{summary}");
    assert!(
        summary["control_time_s"].as_f64().unwrap() > 0.3,
        "{summary}"
    );
    assert_eq!(summary["command_failures"], 0, "{summary}");
}

/// The gamepad mapping's top speeds and dead zone (`crates/goalfilter/src/gamepad.rs`): full
/// deflection is 0.15 m/s and 0.5 rad/s; a stick within 0.15 of its centre is centred.
const PAD_SPEED_M_PER_S: f64 = 0.15;
const PAD_TURN_RAD_PER_S: f64 = 0.5;
const DEAD_ZONE: f64 = 0.15;
/// A button press, and the pause after it, in the simulator's 10 ms steps.
const PRESS_STEPS: i32 = 10;

/// Where a stick must be pushed (raw, as `joy_node` reports it) for the mapping to read `(a, b)`
/// of full deflection: past the radial dead zone, which the mapping rescales away.
fn stick(a: f64, b: f64) -> (f32, f32) {
    let m = a.hypot(b);
    if m < 1e-9 {
        return (0.0, 0.0);
    }
    let r = DEAD_ZONE + m.min(1.0) * (1.0 - DEAD_ZONE);
    #[allow(clippy::cast_possible_truncation)]
    ((a / m * r) as f32, (b / m * r) as f32)
}

/// A thumb on an Xbox-layout pad as `joy_node` numbers it: the `Joy` that asks for `input`'s
/// twist. ROS's stick axes point left and up: axes 0/1 are the left stick (+y, +x), 3/4 the
/// right (turn about +z, +z); the triggers (2 left, 5 right) read 1 released and −1 pressed and
/// roll the hand. Button 0 (A) toggles the gripper; `press` holds it down.
fn joy_for(input: &HumanInput, press: bool) -> Joy {
    let v = input.twist.linear_m_per_s / PAD_SPEED_M_PER_S;
    let w = input.twist.angular_rad_per_s / PAD_TURN_RAD_PER_S;
    let (left_y_axis, left_x_axis) = stick(v.y, v.x);
    let (right_turn, right_up) = stick(w.z, v.z);
    #[allow(clippy::cast_possible_truncation)]
    let trigger = |p: f64| (1.0 - 2.0 * p.clamp(0.0, 1.0)) as f32;
    Joy {
        header: Header::default(),
        axes: vec![
            left_y_axis,
            left_x_axis,
            trigger(-w.x),
            right_turn,
            right_up,
            trigger(w.x),
        ],
        buttons: vec![i32::from(press), 0, 0, 0, 0, 0, 0, 0],
    }
}

/// The thumb on the pad: the person's newest input as `Joy`, and the gripper's button, which
/// toggles. A thumb holds a button down for about 100 ms and lets it up as long before the
/// next press, so one lost `Joy` message loses no press.
struct Thumb {
    held: HumanInput,
    /// What the pad's toggle says.
    pad_gripper: Gripper,
    /// Steps the button stays down (positive) or up before the next press (negative).
    button_steps: i32,
}

impl Default for Thumb {
    fn default() -> Self {
        Self {
            held: HumanInput {
                t: Duration::ZERO,
                twist: Twist::ZERO,
                gripper: Gripper::Open,
            },
            pad_gripper: Gripper::Open,
            button_steps: 0,
        }
    }
}

impl Thumb {
    fn joy(&mut self, input: Option<HumanInput>) -> Joy {
        if let Some(input) = input {
            self.held = input;
        }
        if self.button_steps == 0 && self.held.gripper != self.pad_gripper {
            self.pad_gripper = self.held.gripper;
            self.button_steps = PRESS_STEPS;
        }
        let down = self.button_steps > 0;
        self.button_steps = match self.button_steps {
            1 => -PRESS_STEPS,
            n if n > 0 => n - 1,
            n if n < 0 => n + 1,
            _ => 0,
        };
        joy_for(&self.held, down)
    }
}

/// Waits for the demo to end (it has): its summary and what it wrote to stderr.
fn ended(demo: &mut Running) -> (serde_json::Value, String) {
    let out = std::mem::replace(&mut demo.0, Command::new("true").spawn().unwrap())
        .wait_with_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    (serde_json::from_slice(&out.stdout).unwrap(), stderr)
}

#[test]
fn joy_messages_get_the_kitchens_first_task_done_through_demo_robot_ros2() {
    let _one_at_a_time = one_at_a_time();
    let endpoint = free_loopback_endpoint().unwrap();
    let mut robot = SimNode::new(
        World::new(builtin_scene("kitchen").unwrap(), SimConfig::default()),
        node("sim_node", ZenohConfig::router(&endpoint)),
        SimNodeConfig::default(),
    )
    .unwrap();
    let mut demo = start(
        "demo --robot ros2 --scene kitchen --user ros2-joy --condition ours --tasks 1 \
         --seconds 80 --json --zenoh",
        &endpoint,
    );
    let mut node = node("test_thumb", ZenohConfig::peer_of(&endpoint));
    let mut joy = node.publisher::<Joy>("/joy", 10).unwrap();
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let task_goals = goals.len();
    let mut person = SimulatedOperator::new(goals, OperatorConfig::default());
    // The simulator steps in real time, the person looks at it each step, and their thumb
    // goes out as `Joy` at the simulator's rate.
    let period = robot.world().config().step;
    let started = Instant::now();
    let mut steps = 0u32;
    let mut thumb = Thumb::default();
    let mut last_ee = robot.world().world_from_ee().position_m;
    let dt_s = period.as_secs_f64();
    while demo.0.try_wait().unwrap().is_none() {
        assert!(
            started.elapsed() < Duration::from_secs(90),
            "the demo did not end in 90 s; the person had done {:?} goals",
            goalfilter_core::GroundTruth::goals_done(&person)
        );
        robot.step(goalfilter_ros2::unix_ns()).unwrap();
        let ee = robot.world().world_from_ee().position_m;
        let arm_twist = Twist::linear(
            (ee.x - last_ee.x) / dt_s,
            (ee.y - last_ee.y) / dt_s,
            (ee.z - last_ee.z) / dt_s,
        );
        last_ee = ee;
        let view = DeviceView {
            now: robot.world().time(),
            world: robot.world(),
            arm_twist,
            offer: None,
        };
        let input = person.poll(&view);
        joy.publish(&thumb.joy(input), 0).unwrap();
        steps += 1;
        if let Some(left) = (period * steps).checked_sub(started.elapsed()) {
            std::thread::sleep(left);
        }
    }
    let (summary, stderr) = ended(&mut demo);
    let person_saw = format!(
        "the person: {:?} goals done, finished {}, {:?} given up; the simulator: {:?}",
        goalfilter_core::GroundTruth::goals_done(&person),
        InputDevice::<World>::finished(&person),
        person.given_up,
        builtin_scenario("kitchen").unwrap().tasks[0]
            .goals
            .iter()
            .map(|g| (g.to_string(), goalfilter_sim::evaluate(robot.world(), g)))
            .collect::<Vec<_>>()
    );
    assert_eq!(
        summary["ended"], "tasks_done",
        "{summary}\n{person_saw}\n{stderr}"
    );
    assert_eq!(summary["success"], true, "{summary}");
    assert_eq!(summary["goals_completed"], task_goals, "{summary}");
    assert_eq!(summary["command_failures"], 0, "{summary}");
    // And it is: in the simulator's own truth, the bread is in the oven and the oven closed.
    for done in ["place(bread, oven)", "close(oven)"] {
        let goal = done.parse().unwrap();
        assert_eq!(
            goalfilter_sim::evaluate(robot.world(), &goal),
            goalfilter_sim::Truth::Holds,
            "{done}"
        );
    }
    assert!(robot.stats.gripper_goals >= 2, "{:?}", robot.stats);
}

/// The test is the router; `sim-node` and the demo connect to it. The stick pushes the arm,
/// then `sim-node` is killed while the stick still pushes: within 200 ms every twist the demo
/// sends is zero, the demo says why, and it ends cleanly on Start.
#[test]
fn a_killed_sim_node_gets_zero_twists_within_200_ms_and_a_clear_message() {
    use goalfilter_ros2::msgs::TwistStamped;
    let _one_at_a_time = one_at_a_time();
    let endpoint = free_loopback_endpoint().unwrap();
    let mut router = node("test_router", ZenohConfig::router(&endpoint));
    let tf = router.subscription::<TfMessage>("/tf", 10).unwrap();
    let twists = router
        .subscription::<TwistStamped>("/servo_node/delta_twist_cmds", 1000)
        .unwrap();
    let mut joy = router.publisher::<Joy>("/joy", 10).unwrap();
    let mut robot = start("sim-node --scene kitchen --seconds 60 --zenoh", &endpoint);
    let mut demo = start(
        "demo --robot ros2 --scene kitchen --user ros2-joy --condition teleop --seconds 30 \
         --json --zenoh",
        &endpoint,
    );
    let first = first_x(&tf);
    let until = Instant::now() + Duration::from_secs(5);
    while tf
        .latest()
        .as_ref()
        .and_then(ee_x)
        .is_none_or(|x| x - first < 0.03)
    {
        assert!(
            Instant::now() < until,
            "the stick did not move the arm 3 cm in 5 s"
        );
        joy.publish(&push(false), 0).unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    robot.0.kill().unwrap();
    robot.0.wait().unwrap();
    let killed_s = goalfilter_ros2::unix_ns() as f64 * 1e-9;
    while twists.take().is_some() {}
    // The stick keeps pushing for another 1.5 s.
    let (mut late_moving, mut late_zero) = (Vec::new(), 0);
    let pushing = Instant::now();
    while pushing.elapsed() < Duration::from_millis(1500) {
        joy.publish(&push(false), 0).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        while let Some(t) = twists.take() {
            let after_s =
                f64::from(t.header.stamp.sec) + f64::from(t.header.stamp.nanosec) * 1e-9 - killed_s;
            if after_s > 0.2 {
                if t.linear.x == 0.0 && t.linear.y == 0.0 && t.linear.z == 0.0 {
                    late_zero += 1;
                } else {
                    late_moving.push(after_s);
                }
            }
        }
    }
    assert!(
        late_moving.is_empty(),
        "moving twists {late_moving:?} s after sim-node was killed"
    );
    assert!(late_zero > 20, "{late_zero} zero twists after the kill");
    for _ in 0..20 {
        joy.publish(&push(true), 0).unwrap();
        std::thread::sleep(Duration::from_millis(50));
    }
    let (summary, stderr) = ended(&mut demo);
    assert_eq!(summary["ended"], "device_finished", "{summary}");
    let why = summary["first_command_failure"]
        .as_str()
        .unwrap_or_default();
    assert!(
        why.contains("no end-effector pose") && why.contains("sim-node"),
        "{summary}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn over_dds_a_joystick_drives_sim_node_and_start_ends_the_session() {
    let _one_at_a_time = one_at_a_time();
    common::in_loopback_namespace(
        "over_dds_a_joystick_drives_sim_node_and_start_ends_the_session",
        || {
            let config = std::env::temp_dir().join(format!("gf-dds-{}.toml", std::process::id()));
            std::fs::write(
                &config,
                "[ros2]\ntransport = \"dds\"\n[ros2.dds]\ninterfaces = [\"127.0.0.1\"]\n",
            )
            .unwrap();
            let _cleanup = Cleanup(config.clone());
            let config = config.to_str().unwrap();
            let _robot = start("sim-node --scene kitchen --seconds 60 --config", config);
            let mut demo = start(
                "demo --robot ros2 --scene kitchen --user ros2-joy --condition teleop \
                 --seconds 30 --json --config",
                config,
            );
            let mut node = common::Wire::Dds(goalfilter_ros2::node::ServiceMapping::FastDds)
                .node("test_joy", false);
            let tf = node.subscription::<TfMessage>("/tf", 10).unwrap();
            let mut joy = node.publisher::<Joy>("/joy", 10).unwrap();
            let moved = push_for_5_cm(&mut joy, &tf, Duration::from_secs(10));
            assert!(
                moved >= 0.05,
                "the hand moved {moved:.3} m forward in 10 s of a full stick over DDS"
            );
            for _ in 0..20 {
                joy.publish(&push(true), 0).unwrap();
                std::thread::sleep(Duration::from_millis(50));
            }
            let (summary, _) = ended(&mut demo);
            assert_eq!(summary["ended"], "device_finished", "{summary}");
            assert_eq!(summary["command_failures"], 0, "{summary}");
        },
    );
}

/// Removes a file when the test ends, however it ends.
struct Cleanup(std::path::PathBuf);

impl Drop for Cleanup {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
