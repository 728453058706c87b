//! The gripper action's result has the last word on what is held: an arm of the test's own
//! (a router on loopback, multicast off) puts the end effector at the kitchen's bread, takes the
//! bridge's gripper goal and answers its result as a real gripper controller would — fingers
//! stalled on the bread, or closed to nothing. Every wait is bounded.

use std::time::{Duration, Instant};

use goalfilter_core::{Gripper, ObjectId, PerceivedState, Robot, RobotCommand, SceneSource, Twist};
use goalfilter_ros2::bridge::{BridgeConfig, Ros2Workcell};
use goalfilter_ros2::msgs::{
    GetResultRequest, GetResultResponse, GripperResult, Header, SendGoalRequest, SendGoalResponse,
    TfMessage, Time, TransformStamped, goal_status,
};
use goalfilter_ros2::node::{Node, NodeConfig, ZenohConfig, free_loopback_endpoint};
use goalfilter_sim::builtin_scene;

fn node(name: &str, zenoh: ZenohConfig) -> Node {
    Node::open(NodeConfig::named(name, zenoh)).unwrap()
}

/// Closes the gripper at the bread with an arm whose controller answers `fingers`; what the
/// bridge then perceives as held.
fn held_after_closing_on(fingers: GripperResult) -> Option<ObjectId> {
    let endpoint = free_loopback_endpoint().unwrap();
    let scene = builtin_scene("kitchen").unwrap();
    let bread_pose = scene
        .objects
        .iter()
        .find(|o| o.id.as_str() == "bread")
        .unwrap()
        .world_from_object;
    let bread = bread_pose.position_m;
    let mut arm = node("arm", ZenohConfig::router(&endpoint));
    let topics = BridgeConfig::default().topics;
    let mut tf = arm.publisher::<TfMessage>(&topics.tf, 10).unwrap();
    let mut goals = arm
        .service_server::<SendGoalRequest>(
            &topics.send_goal_service(),
            "control_msgs/action/GripperCommand_SendGoal",
            10,
        )
        .unwrap();
    let mut results = arm
        .service_server::<GetResultRequest>(
            &topics.get_result_service(),
            "control_msgs/action/GripperCommand_GetResult",
            10,
        )
        .unwrap();
    let mut bridge = Ros2Workcell::new(
        scene,
        node("goalfilter", ZenohConfig::peer_of(&endpoint)),
        BridgeConfig::default(),
    )
    .unwrap();
    // The hand at the bread's centre.
    let hand = TfMessage {
        transforms: vec![TransformStamped {
            header: Header {
                stamp: Time::default(),
                frame_id: topics.base_frame.clone(),
            },
            child_frame_id: topics.ee_frame.clone(),
            transform: goalfilter_ros2::topics::pose(&bread_pose),
        }],
    };
    let command = |gripper| RobotCommand {
        twist: Twist::ZERO,
        gripper,
    };
    let step = Duration::from_millis(10);
    // Until the hand is seen where the arm says it is.
    let until = Instant::now() + Duration::from_secs(10);
    while (bridge.state().world_from_ee.position_m - bread).norm() > 1e-6 {
        assert!(Instant::now() < until, "the bridge never saw the hand");
        tf.publish(&hand, 0).unwrap();
        let _ = bridge.command(&command(Gripper::Open), step);
        std::thread::sleep(step);
    }
    let mut answered = false;
    let until = Instant::now() + Duration::from_secs(10);
    while !answered {
        assert!(Instant::now() < until, "no result was asked for");
        tf.publish(&hand, 0).unwrap();
        bridge.command(&command(Gripper::Closed), step).unwrap();
        while let Some(goal) = goals.take() {
            let accepted = SendGoalResponse {
                accepted: true,
                stamp: Time::default(),
            };
            goals.reply(goal, &accepted).unwrap();
        }
        while let Some(request) = results.take() {
            let over = GetResultResponse {
                status: goal_status::SUCCEEDED,
                result: fingers,
            };
            results.reply(request, &over).unwrap();
            answered = true;
        }
        std::thread::sleep(step);
    }
    // A few more steps for the answer to come back and be taken in.
    for _ in 0..50 {
        tf.publish(&hand, 0).unwrap();
        bridge.command(&command(Gripper::Closed), step).unwrap();
        std::thread::sleep(step);
    }
    let mut seen = PerceivedState::default();
    bridge.perceive(Duration::ZERO, &mut seen);
    seen.held
}

#[test]
fn fingers_stalled_on_the_bread_hold_it_and_fingers_closed_to_nothing_hold_nothing() {
    let stalled = GripperResult {
        position: 0.06,
        effort: 20.0,
        stalled: true,
        reached_goal: false,
    };
    assert_eq!(
        held_after_closing_on(stalled)
            .as_ref()
            .map(ObjectId::as_str),
        Some("bread")
    );
    let empty = GripperResult {
        position: 0.001,
        effort: 0.0,
        stalled: false,
        reached_goal: true,
    };
    assert_eq!(held_after_closing_on(empty), None);
}
