//! Two nodes over Zenoh on loopback (peer to peer, multicast off, no router): a topic, a
//! service, a sample that does not decode, and a call no one answers. Every wait is bounded.

mod common;

use std::time::{Duration, Instant};

use goalfilter_ros2::cdr::{CdrReader, CdrWriter};
use goalfilter_ros2::msgs::{
    GripperCommand, Header, Message, SendGoalRequest, SendGoalResponse, Time, TwistStamped, Vector3,
};
use goalfilter_ros2::node::{
    Node, NodeConfig, ServiceMapping, ZenohConfig, free_loopback_endpoint,
};

use common::{Wire, in_loopback_namespace};

const SEND_GOAL: &str = "control_msgs/action/GripperCommand_SendGoal";

/// Two nodes that reach each other: on Zenoh two peers, one listening and one connecting.
fn pair(wire: &Wire) -> (Node, Node) {
    if let Wire::Dds(_) = wire {
        return (wire.node("a", true), wire.node("b", false));
    }
    let endpoint = free_loopback_endpoint().unwrap();
    let a = Node::open(NodeConfig {
        name: "a".into(),
        namespace: "/".into(),
        domain: 0,
        transport: ZenohConfig {
            mode: "peer".into(),
            connect: vec![],
            listen: vec![endpoint.clone()],
        }
        .into(),
    })
    .unwrap();
    let b = Node::open(NodeConfig {
        name: "b".into(),
        namespace: "/".into(),
        domain: 0,
        transport: ZenohConfig {
            mode: "peer".into(),
            connect: vec![endpoint],
            listen: vec![],
        }
        .into(),
    })
    .unwrap();
    (a, b)
}

/// Polls `f` every millisecond for up to `limit`.
fn within<T>(limit: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

#[test]
fn a_twist_crosses_and_a_gripper_goal_is_answered() {
    a_twist_crosses_and_a_goal_is_answered(
        &Wire::zenoh(),
        "0/servo_node/delta_twist_cmds/geometry_msgs::msg::dds_::TwistStamped_/\
         RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    );
}

#[test]
fn over_dds_a_twist_crosses_and_a_gripper_goal_is_answered_in_both_mappings() {
    in_loopback_namespace(
        "over_dds_a_twist_crosses_and_a_gripper_goal_is_answered_in_both_mappings",
        || {
            for mapping in [ServiceMapping::FastDds, ServiceMapping::CycloneDds] {
                a_twist_crosses_and_a_goal_is_answered(
                    &Wire::Dds(mapping),
                    "rt/servo_node/delta_twist_cmds",
                );
            }
        },
    );
}

/// `key` is where the twist is published.
fn a_twist_crosses_and_a_goal_is_answered(wire: &Wire, key: &str) {
    let (mut a, mut b) = pair(wire);
    let sub = b
        .subscription::<TwistStamped>("/servo_node/delta_twist_cmds", 10)
        .unwrap();
    let mut publisher = a
        .publisher::<TwistStamped>("/servo_node/delta_twist_cmds", 10)
        .unwrap();
    // Each sees the other (on DDS, by the other's endpoints).
    assert!(within(Duration::from_secs(5), || a.connected().then_some(())).is_some());
    assert_eq!(publisher.key(), key);
    let twist = TwistStamped {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "world".into(),
        },
        linear: Vector3 {
            x: 0.1,
            y: 0.0,
            z: -0.05,
        },
        angular: Vector3::default(),
    };
    // Declarations take a moment to reach the other side: publish until one arrives.
    let got = within(Duration::from_secs(5), || {
        publisher.publish(&twist, 0).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        sub.take()
    });
    assert_eq!(got, Some(twist));

    let mut server = a
        .service_server::<SendGoalRequest>("/gripper/gripper_cmd/_action/send_goal", SEND_GOAL, 4)
        .unwrap();
    let mut client = b
        .service_client::<SendGoalResponse>("/gripper/gripper_cmd/_action/send_goal", SEND_GOAL)
        .unwrap();
    let goal = SendGoalRequest {
        goal_id: [7; 16],
        command: GripperCommand {
            position: 0.0,
            max_effort: 20.0,
        },
    };
    let mut calls = 0;
    let answer = within(Duration::from_secs(5), || {
        calls = client.call(&goal, 0, Duration::from_millis(200)).unwrap();
        let served = within(Duration::from_millis(250), || server.take());
        if let Some(request) = served {
            assert_eq!(request.request, goal);
            server
                .reply(
                    request,
                    &SendGoalResponse {
                        accepted: true,
                        stamp: Time::default(),
                    },
                )
                .unwrap();
        }
        within(Duration::from_millis(250), || client.answer())
    });
    let (call, answer) = answer.expect("an answer");
    assert!(answer.accepted);
    // Calls are numbered from 1, and each answer carries its call's number.
    assert!(
        (1..=calls).contains(&call),
        "answer to call {call} of {calls}"
    );
}

#[test]
fn a_call_no_one_answers_fails_and_bad_bytes_are_counted() {
    unanswered_calls_fail_and_bad_bytes_are_counted(&Wire::zenoh());
}

#[test]
fn over_dds_a_call_no_one_answers_fails_and_bad_bytes_are_counted() {
    in_loopback_namespace(
        "over_dds_a_call_no_one_answers_fails_and_bad_bytes_are_counted",
        || unanswered_calls_fail_and_bad_bytes_are_counted(&Wire::Dds(ServiceMapping::CycloneDds)),
    );
}

fn unanswered_calls_fail_and_bad_bytes_are_counted(wire: &Wire) {
    let (mut a, mut b) = pair(wire);
    let mut client = b
        .service_client::<SendGoalResponse>("/nobody/send_goal", SEND_GOAL)
        .unwrap();
    let goal = SendGoalRequest::default();
    client.call(&goal, 0, Duration::from_millis(100)).unwrap();
    // No server: the call fails once its query is over, with a reason that names the service.
    let failed = within(Duration::from_secs(2), || {
        let (n, first) = client.failures();
        (n > 0).then_some(first)
    });
    assert!(client.answer().is_none());
    let reason = failed.expect("the call fails").unwrap();
    assert!(
        reason.contains("nobody/send_goal") && reason.contains("no answer"),
        "{reason}"
    );

    // Bytes on the twist's key that are not a twist: counted, with the reason; nothing taken.
    let sub = b.subscription::<TwistStamped>("/cmd", 10).unwrap();
    let mut garbage = a.publisher::<Garbage>("/cmd", 10).unwrap();
    let troubles = within(Duration::from_secs(5), || {
        garbage.publish(&Garbage, 0).unwrap();
        std::thread::sleep(Duration::from_millis(10));
        let t = sub.troubles();
        (t.undecodable > 0).then_some(t)
    })
    .expect("the bad sample arrives");
    assert!(sub.take().is_none());
    let reason = troubles.first_undecodable.unwrap();
    assert!(
        reason.contains("geometry_msgs/msg/TwistStamped"),
        "{reason}"
    );
}

/// Three bytes that claim to be a twist.
#[derive(Debug)]
struct Garbage;

impl Message for Garbage {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/TwistStamped";

    fn write(&self, w: &mut CdrWriter) {
        w.u8(1).u8(2).u8(3);
    }

    fn read(_: &mut CdrReader<'_>) -> goalfilter_ros2::Result<Self> {
        Ok(Self)
    }
}
