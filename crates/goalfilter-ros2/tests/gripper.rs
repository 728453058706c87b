//! The gripper action's result has the last word on what is held: an arm of the test's own
//! (a router on loopback, multicast off; or a DDS node on loopback, in a network namespace of
//! its own) puts the end effector at the kitchen's bread, takes the bridge's gripper goal and
//! answers its result as a real gripper controller would — fingers stalled on the bread, or
//! closed to nothing. On DDS, in both service mappings. Every wait is bounded.

mod common;

use std::time::{Duration, Instant};

use goalfilter_core::{Gripper, ObjectId, PerceivedState, Robot, RobotCommand, SceneSource, Twist};
use goalfilter_ros2::bridge::{BridgeConfig, Ros2Workcell};
use goalfilter_ros2::msgs::{
    GetResultRequest, GetResultResponse, GripperResult, Header, SendGoalRequest, SendGoalResponse,
    TfMessage, Time, TransformStamped, goal_status,
};
use goalfilter_ros2::node::ServiceMapping;
use goalfilter_sim::builtin_scene;

use common::{Wire, in_loopback_namespace};

/// Closes the gripper at the bread with an arm whose controller answers `fingers`; what the
/// bridge then perceives as held.
fn held_after_closing_on(wire: &Wire, fingers: GripperResult) -> Option<ObjectId> {
    let scene = builtin_scene("kitchen").unwrap();
    let bread_pose = scene
        .objects
        .iter()
        .find(|o| o.id.as_str() == "bread")
        .unwrap()
        .world_from_object;
    let bread = bread_pose.position_m;
    let mut arm = wire.node("arm", true);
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
        wire.node("goalfilter", false),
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

/// Stalled fingers hold the bread; fingers closed to nothing hold nothing.
fn the_result_has_the_last_word(wire: &Wire) {
    let stalled = GripperResult {
        position: 0.06,
        effort: 20.0,
        stalled: true,
        reached_goal: false,
    };
    assert_eq!(
        held_after_closing_on(wire, stalled)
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
    assert_eq!(held_after_closing_on(wire, empty), None);
}

#[test]
fn fingers_stalled_on_the_bread_hold_it_and_fingers_closed_to_nothing_hold_nothing() {
    the_result_has_the_last_word(&Wire::zenoh());
}

#[test]
fn over_dds_the_result_has_the_last_word_in_both_service_mappings() {
    in_loopback_namespace(
        "over_dds_the_result_has_the_last_word_in_both_service_mappings",
        || {
            for mapping in [ServiceMapping::FastDds, ServiceMapping::CycloneDds] {
                the_result_has_the_last_word(&Wire::Dds(mapping));
            }
        },
    );
}
