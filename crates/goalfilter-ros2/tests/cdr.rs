//! Our CDR against payloads `rosbags` wrote (an independent implementation of ROS 2's CDR):
//! `tests/interop/cdr_vectors.py` builds the same messages and prints the vectors below. Each
//! message encodes to those bytes exactly and decodes from them to itself.

use goalfilter_ros2::cdr::CdrWriter;
use goalfilter_ros2::msgs::{
    Color, CompressedImage, Header, Image, JointState, Joy, Marker, MarkerArray, Message, Pose,
    PoseStamped, Quaternion, StringMsg, TfMessage, Time, TransformStamped, TwistStamped, Vector3,
    kind,
};

/// From `cdr_vectors.py` with rosbags 0.11.9 (ROS 2 Jazzy's types).
const ROSBAGS: &[(&str, &str)] = &[
    (
        "sensor_msgs/msg/Image",
        "000100000c000000404890140700000063616d657261000002000000040000000c0000007975763432325f7975793200000000000a00000014000000000102030405060708090a0b0c0d0e0f10111213",
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "000100000c000000404890140700000063616d65726100001b000000726762383b206a70656720636f6d707265737365642062677238000005000000ffd8ffe000",
    ),
    (
        "geometry_msgs/msg/TwistStamped",
        "000100000c0000004048901406000000776f726c64000000000000009a9999999999b93f9a9999999999c9bf9a9999999999a93f00000000000000000000000000000000000000000000e03f",
    ),
    (
        "geometry_msgs/msg/PoseStamped",
        "000100000c0000004048901406000000776f726c6400000000000000000000000000e03f000000000000d0bf000000000000c03f00000000000000000000000000000000333333333333e33f9a9999999999e93f",
    ),
    (
        "tf2_msgs/msg/TFMessage",
        "00010000020000000c0000004048901406000000776f726c640000000300000065650000000000000000e03f000000000000d0bf000000000000c03f00000000000000000000000000000000333333333333e33f9a9999999999e93f0c0000004048901406000000776f726c64000000050000006f76656e00000000000000000000e03f000000000000d0bf000000000000c03f00000000000000000000000000000000333333333333e33f9a9999999999e93f",
    ),
    (
        "sensor_msgs/msg/Joy",
        "000100000c00000040489014040000006a6f7900040000000000003f000080bf000000000000803e050000000000000001000000000000000000000001000000",
    ),
    (
        "sensor_msgs/msg/JointState",
        "000100000c0000004048901406000000776f726c64000000020000000a0000006f76656e5f646f6f7200000007000000647261776572000002000000000000000000e83f9a9999999999b93f0000000000000000",
    ),
    (
        "std_msgs/msg/String",
        "00010000160000007b226d6170223a20226f70656e286f76656e29227d00",
    ),
    (
        "visualization_msgs/msg/MarkerArray",
        "00010000010000000c0000004048901406000000776f726c6400000006000000676f616c73000000030000000400000000000000000000000000e03f000000000000d0bf000000000000c03f00000000000000000000000000000000333333333333e33f9a9999999999e93f7b14ae47e17a843f00000000000000000000000000000000cdcc4c3ecdcccc3e9a99193f0000803f000000000065cd1d00000000020000000000000000000000000000000000000000000000000000009a9999999999b93f9a9999999999c93f333333333333d33f0000000001000000000000000000000000000000010000000000000001000000000000000000000000000000100000006f70656e286f76656e2920302e383200010000000000000001000000000000000000000000",
    ),
];

fn header(frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: 12,
            nanosec: 345_000_000,
        },
        frame_id: frame.into(),
    }
}

fn pose() -> Pose {
    Pose {
        position: Vector3 {
            x: 0.5,
            y: -0.25,
            z: 0.125,
        },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.6,
            w: 0.8,
        },
    }
}

fn expected(name: &str) -> Vec<u8> {
    let hex = ROSBAGS.iter().find(|(n, _)| *n == name).unwrap().1;
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
        .collect()
}

fn check<M: Message + PartialEq + std::fmt::Debug>(m: &M) {
    let mut w = CdrWriter::default();
    let want = expected(M::TYPE_NAME);
    assert_eq!(
        m.encode(&mut w),
        want.as_slice(),
        "{} encodes as rosbags does",
        M::TYPE_NAME
    );
    assert_eq!(
        &M::decode(&want).unwrap(),
        m,
        "{} decodes rosbags' bytes",
        M::TYPE_NAME
    );
    // Every truncation of a valid payload is an error, not a panic.
    for cut in 0..want.len() {
        let _ = M::decode(&want[..cut]);
    }
}

#[test]
fn every_message_matches_rosbags_byte_for_byte() {
    check(&TwistStamped {
        header: header("world"),
        linear: Vector3 {
            x: 0.1,
            y: -0.2,
            z: 0.05,
        },
        angular: Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.5,
        },
    });
    check(&PoseStamped {
        header: header("world"),
        pose: pose(),
    });
    check(&TfMessage {
        transforms: ["ee", "oven"]
            .iter()
            .map(|c| TransformStamped {
                header: header("world"),
                child_frame_id: (*c).into(),
                transform: pose(),
            })
            .collect(),
    });
    check(&Joy {
        header: header("joy"),
        axes: vec![0.5, -1.0, 0.0, 0.25],
        buttons: vec![0, 1, 0, 0, 1],
    });
    check(&JointState {
        header: header("world"),
        name: vec!["oven_door".into(), "drawer".into()],
        position: vec![0.75, 0.1],
        velocity: vec![],
        effort: vec![],
    });
    check(&Image {
        header: header("camera"),
        height: 2,
        width: 4,
        encoding: "yuv422_yuy2".into(),
        is_bigendian: 0,
        step: 10,
        data: (0..20).collect(),
    });
    check(&CompressedImage {
        header: header("camera"),
        format: "rgb8; jpeg compressed bgr8".into(),
        data: vec![0xFF, 0xD8, 0xFF, 0xE0, 0x00],
    });
    check(&StringMsg {
        data: r#"{"map": "open(oven)"}"#.into(),
    });
    check(&MarkerArray {
        markers: vec![Marker {
            header: header("world"),
            ns: "goals".into(),
            id: 3,
            kind: kind::LINE_STRIP,
            action: 0,
            pose: pose(),
            scale: Vector3 {
                x: 0.01,
                y: 0.0,
                z: 0.0,
            },
            color: Color {
                r: 0.2,
                g: 0.4,
                b: 0.6,
                a: 1.0,
            },
            lifetime: Time {
                sec: 0,
                nanosec: 500_000_000,
            },
            frame_locked: false,
            points: vec![
                Vector3::default(),
                Vector3 {
                    x: 0.1,
                    y: 0.2,
                    z: 0.3,
                },
            ],
            colors: vec![],
            text: "open(oven) 0.82".into(),
        }],
    });
}
