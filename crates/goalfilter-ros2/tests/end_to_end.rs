//! goalfilter drives the simulator over ROS 2: a session on the bridge's workcell, talking
//! `rmw_zenoh`'s wire over loopback to the simulator as a ROS 2 robot (the router itself,
//! multicast off), and then the same over DDS (on loopback, in a network namespace of its own). A simulated participant at the simulator's world does the kitchen's first
//! task under teleoperation, and gets it done; then the robot goes quiet, and the bridge says so
//! and the arm stands still.

mod common;

use std::time::{Duration, Instant};

use goalfilter_core::{DeviceView, GroundTruth, HumanInput, InputDevice, Participant};
use goalfilter_ros2::bridge::{BridgeConfig, Ros2Workcell};
use goalfilter_ros2::msgs::TwistStamped;
use goalfilter_ros2::node::{Node, ServiceMapping};
use goalfilter_ros2::sim_node::{SimNode, SimNodeConfig};
use goalfilter_session::{Condition, Pacer, Session, SessionConfig, run, virtual_session_in};
use goalfilter_sim::{
    OperatorConfig, SimConfig, SimulatedOperator, World, builtin_scenario, builtin_scene,
};
use goalfilter_skills::SkillLibrary;

use common::{Wire, in_loopback_namespace};

/// The participant at the simulator: each poll first steps the simulated robot (so the two
/// run in lockstep), then the operator looks at its world.
struct AtTheSimulator {
    robot: SimNode,
    operator: SimulatedOperator,
}

impl InputDevice<Ros2Workcell> for AtTheSimulator {
    fn name(&self) -> &'static str {
        "at-the-simulator"
    }

    fn poll(&mut self, view: &DeviceView<'_, Ros2Workcell>) -> Option<HumanInput> {
        self.robot.step(0).unwrap();
        self.operator.poll(&DeviceView {
            now: view.now,
            world: self.robot.world(),
            arm_twist: view.arm_twist,
            offer: view.offer,
        })
    }

    fn finished(&self) -> bool {
        InputDevice::<World>::finished(&self.operator)
    }
}

impl GroundTruth for AtTheSimulator {
    fn succeeded(&self) -> Option<bool> {
        GroundTruth::succeeded(&self.operator)
    }

    fn goals_done(&self) -> Option<usize> {
        GroundTruth::goals_done(&self.operator)
    }

    fn true_goal(&self) -> Option<&goalfilter_core::Goal> {
        GroundTruth::true_goal(&self.operator)
    }
}

/// Steps every `real` of wall time, however much session time a step is: the network is real,
/// the session's clock virtual.
struct Brisk {
    start: Instant,
    real: Duration,
    steps: u32,
}

impl Pacer for Brisk {
    fn elapsed(&mut self) -> Duration {
        self.start.elapsed()
    }

    fn wait_until(&mut self, _session_time: Duration) -> bool {
        self.steps += 1;
        let due = self.real * self.steps;
        if let Some(left) = due.checked_sub(self.start.elapsed()) {
            std::thread::sleep(left);
        }
        true
    }
}

/// The three parties on `wire`: the simulated robot (the router, on Zenoh), a third node
/// listening to the twists, and a teleoperated session on the bridge.
fn parties(
    wire: &Wire,
) -> (
    SimNode,
    (Node, goalfilter_ros2::node::Subscription<TwistStamped>),
    Session<Ros2Workcell>,
) {
    let scene = builtin_scene("kitchen").unwrap();
    let robot = SimNode::new(
        World::new(scene.clone(), SimConfig::default()),
        wire.node("sim_node", true),
        SimNodeConfig::default(),
    )
    .unwrap();
    let mut watcher = wire.node("watcher", false);
    let twists = watcher
        .subscription::<TwistStamped>("/servo_node/delta_twist_cmds", 1000)
        .unwrap();
    let workcell = Ros2Workcell::new(
        scene,
        wire.node("goalfilter", false),
        BridgeConfig::default(),
    )
    .unwrap();
    let mut cfg = SessionConfig::default();
    cfg.safety.state_stop_after = Duration::from_millis(100);
    let session = virtual_session_in(
        workcell,
        Condition::Teleop,
        cfg,
        SkillLibrary::in_memory().unwrap(),
        Duration::ZERO,
    )
    .unwrap();
    (robot, (watcher, twists), session)
}

#[test]
fn teleoperation_over_ros_2_gets_the_kitchens_first_task_done() {
    teleoperation_gets_the_kitchens_first_task_done(&Wire::zenoh());
}

#[test]
fn teleoperation_over_dds_gets_the_kitchens_first_task_done() {
    in_loopback_namespace(
        "teleoperation_over_dds_gets_the_kitchens_first_task_done",
        || teleoperation_gets_the_kitchens_first_task_done(&Wire::Dds(ServiceMapping::FastDds)),
    );
}

fn teleoperation_gets_the_kitchens_first_task_done(wire: &Wire) {
    let (robot, watcher, mut session) = parties(wire);
    let twists = &watcher.1;
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let mut device = AtTheSimulator {
        robot,
        operator: SimulatedOperator::new(goals, OperatorConfig::default()),
    };
    // Let the links come up before the person starts.
    let until = Instant::now() + Duration::from_secs(5);
    while !session.workcell().connected() && Instant::now() < until {
        device.robot.step(0).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    let summary = run(
        &mut session,
        &mut device as &mut dyn Participant<Ros2Workcell>,
        Duration::from_millis(10),
        Duration::from_secs(90),
        &mut Brisk {
            start: Instant::now(),
            real: Duration::from_millis(3),
            steps: 0,
        },
        &mut |_, _, _| {},
    )
    .unwrap();
    assert!(summary.success, "{summary:#?}");
    assert_eq!(
        summary.command_failures, 0,
        "{:?}",
        summary.first_command_failure
    );
    assert!(device.robot.stats.twists > 100, "{:?}", device.robot.stats);
    assert!(
        device.robot.stats.gripper_goals >= 1,
        "{:?}",
        device.robot.stats
    );
    let mut seen = 0;
    while twists.take().is_some() {
        seen += 1;
    }
    assert!(seen > 0, "a third node heard the twists");
}

#[test]
fn a_silent_robot_stops_the_arm_within_200_ms_and_a_dead_one_is_reported() {
    silence_stops_the_arm(&Wire::zenoh());
}

#[test]
fn over_dds_a_silent_robot_stops_the_arm_within_200_ms_and_a_dead_one_is_reported() {
    in_loopback_namespace(
        "over_dds_a_silent_robot_stops_the_arm_within_200_ms_and_a_dead_one_is_reported",
        || silence_stops_the_arm(&Wire::Dds(ServiceMapping::FastDds)),
    );
}

fn silence_stops_the_arm(wire: &Wire) {
    use goalfilter_core::{Gripper, Twist};
    let (mut robot, watcher, mut session) = parties(wire);
    let twists = &watcher.1;
    let start = Instant::now();
    // Steps in real time (the pose's age is real): the human pushes along +x throughout.
    let step = |session: &mut goalfilter_session::Session<Ros2Workcell>,
                robot: Option<&mut SimNode>| {
        if let Some(r) = robot {
            r.step(0).unwrap();
        }
        let now = start.elapsed();
        let input = HumanInput {
            t: now,
            twist: Twist::linear(0.05, 0.0, 0.0),
            gripper: Gripper::Open,
        };
        session.step(now, Some(input)).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    };
    // Drive for a second with the robot answering: the twists carry the push.
    while start.elapsed() < Duration::from_secs(1) {
        step(&mut session, Some(&mut robot));
    }
    let mut moving = 0;
    while let Some(t) = twists.take() {
        moving += usize::from(t.linear.x > 0.01);
    }
    assert!(moving > 20, "{moving} moving twists");
    // The robot goes quiet (alive, no poses): within 200 ms every twist is exactly zero.
    let quiet = Instant::now();
    while quiet.elapsed() < Duration::from_millis(400) {
        step(&mut session, None);
    }
    std::thread::sleep(Duration::from_millis(50));
    let mut late_motion = Vec::new();
    while let Some(t) = twists.take() {
        if t.linear.x != 0.0 {
            late_motion.push(t.header.stamp.as_secs_f64());
        }
    }
    // Twists are stamped with wall time: none moving later than 200 ms after the robot quietened.
    let quiet_at = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        - quiet.elapsed().as_secs_f64();
    assert!(
        late_motion.iter().all(|s| s - quiet_at < 0.2),
        "moving twists {:?} s after the robot went quiet",
        late_motion.iter().map(|s| s - quiet_at).collect::<Vec<_>>()
    );
    // The robot dies: the bridge says so, and nothing panics.
    drop(robot);
    let dead = Instant::now();
    while dead.elapsed() < Duration::from_millis(700) {
        step(&mut session, None);
    }
    assert!(session.stats.command_failures > 0);
    let why = session.stats.first_command_failure.clone().unwrap();
    assert!(
        why.contains("no end-effector pose") && why.contains("sim-node"),
        "{why}"
    );
}

#[test]
fn a_bridge_that_never_hears_a_pose_says_so_only_after_its_first_pose_timeout() {
    use goalfilter_core::{Gripper, Robot, RobotCommand, Twist};
    let wire = Wire::zenoh();
    let _router = wire.node("nobody", true);
    // Longer than the link's timeout (0.5 s), which applies once a pose was seen.
    let cfg = BridgeConfig {
        first_pose_timeout: Duration::from_millis(800),
        ..BridgeConfig::default()
    };
    let mut bridge = Ros2Workcell::new(
        builtin_scene("kitchen").unwrap(),
        wire.node("goalfilter", false),
        cfg,
    )
    .unwrap();
    let still = RobotCommand {
        twist: Twist::ZERO,
        gripper: Gripper::Open,
    };
    let start = Instant::now();
    let mut first_failure = None;
    while start.elapsed() < Duration::from_millis(1100) {
        if let Err(e) = bridge.command(&still, Duration::from_millis(10))
            && first_failure.is_none()
        {
            first_failure = Some((start.elapsed(), e.to_string()));
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (at, why) = first_failure.expect("a bridge with no pose reports it");
    assert!(
        at >= Duration::from_millis(800),
        "reported after {at:?}, before the first pose's 800 ms"
    );
    assert!(
        why.contains("no end-effector pose") && why.contains("yet"),
        "{why}"
    );
}
