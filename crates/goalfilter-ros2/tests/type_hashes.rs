//! Every type hash the bridge sends against the value ROS 2 Jazzy prints for it. The values for
//! `TwistStamped`, `TFMessage`, `JointState`, `String` and `PoseStamped` are what `ros2 topic
//! info --verbose` and `rmw_zenoh`'s key expressions show on a Jazzy system; all of the messages'
//! agree with `rosbags` 0.11 (`Typestore.hash_rihs01`, an independent implementation); the
//! Fibonacci action's are those of Jazzy's installed `action_tutorials_interfaces`, which check
//! how services and actions are hashed.

use goalfilter_ros2::types::{dds_name, rihs01};

const JAZZY: &[(&str, &str)] = &[
    (
        "geometry_msgs/msg/TwistStamped",
        "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    ),
    (
        "tf2_msgs/msg/TFMessage",
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    ),
    (
        "sensor_msgs/msg/JointState",
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    ),
    (
        "std_msgs/msg/String",
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    ),
    (
        "geometry_msgs/msg/PoseStamped",
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
    ),
    (
        "sensor_msgs/msg/Joy",
        "RIHS01_0d356c79cad3401e35ffeb75a96a96e08be3ef896b8b83841d73e890989372c5",
    ),
    (
        "visualization_msgs/msg/MarkerArray",
        "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
    ),
    (
        "action_tutorials_interfaces/action/Fibonacci_SendGoal",
        "RIHS01_a0603060ed69fe2dfbd1a6f3b982a1749957ef346e4a4d2b311a05e305ec37bb",
    ),
    (
        "action_tutorials_interfaces/action/Fibonacci_GetResult",
        "RIHS01_8b47e383f1e31f6d8df6417ab54957e7d5ea24dad315646ad711ac3fdea81d58",
    ),
    (
        "action_tutorials_interfaces/action/Fibonacci_FeedbackMessage",
        "RIHS01_50fc26b9cac313652ecbeab3adf9b5414d59fd4d4d5f9058ddcc7525169927f1",
    ),
];

#[test]
fn every_hash_is_the_one_ros_2_jazzy_uses() {
    let mut wrong = Vec::new();
    for (name, expected) in JAZZY {
        let got = rihs01(name).unwrap_or_else(|| panic!("{name} is not known"));
        if got != *expected {
            wrong.push(format!("{name}: {got}, expected {expected}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_gripper_action_is_hashed_like_the_fibonacci_one() {
    for part in ["SendGoal", "GetResult", "FeedbackMessage"] {
        let h = rihs01(&format!("control_msgs/action/GripperCommand_{part}")).unwrap();
        assert!(h.starts_with("RIHS01_") && h.len() == 71, "{h}");
    }
    assert_eq!(rihs01("nobody/msg/Knows"), None);
}

#[test]
fn dds_names_are_rmw_zenohs() {
    assert_eq!(
        dds_name("geometry_msgs/msg/TwistStamped"),
        "geometry_msgs::msg::dds_::TwistStamped_"
    );
    assert_eq!(
        dds_name("control_msgs/action/GripperCommand_SendGoal"),
        "control_msgs::action::dds_::GripperCommand_SendGoal_"
    );
}
