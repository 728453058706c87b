//! Every type hash the bridge sends against the value ROS 2 Jazzy prints for it. The values for
//! `TwistStamped`, `TFMessage`, `JointState`, `String` and `PoseStamped` are what `ros2 topic
//! info --verbose` and `rmw_zenoh`'s key expressions show on a Jazzy system; all of the messages'
//! agree with `rosbags` 0.11 (`Typestore.hash_rihs01`, an independent implementation; the two
//! image messages' are from it alone); the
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
        "sensor_msgs/msg/Image",
        "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47",
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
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

/// The gripper action's messages, hashed by `rosbags` 0.11.9 (`hash_rihs01`) from
/// `control_msgs`' Jazzy definitions registered with its `get_types_from_msg`: an implementation
/// we did not write. (Its services' hashes cover the request, the response and the event, which
/// `rosbags` does not build; they are hashed as the Fibonacci action's, whose published values
/// match above.)
const GRIPPER_BY_ROSBAGS: &[(&str, &str)] = &[
    (
        "control_msgs/msg/GripperCommand",
        "RIHS01_57eb8f326c9889ca8bb34ead82cc94cc09bf6bc5c3b6c09546dca3a00b589890",
    ),
    (
        "control_msgs/action/GripperCommand_Goal",
        "RIHS01_607d9f41eb241e1922e90f02125e87ae6bfb78f7f64a71dc92630263d01f8b6d",
    ),
    (
        "control_msgs/action/GripperCommand_Result",
        "RIHS01_bf512d5aa6a0e4fe4d8be22b2ec4a1973c3d250fa1f65e47450322c25c45c0a0",
    ),
    (
        "control_msgs/action/GripperCommand_Feedback",
        "RIHS01_8f7c520077bab528bb9161ee3b83c81eee1f8aecadb8922ce82c79d667a819c4",
    ),
    (
        "control_msgs/action/GripperCommand_FeedbackMessage",
        "RIHS01_392ff03fcd872f9dc2405cbeb2897fcf011ad9998458b6aa85c603b8a49e431d",
    ),
    (
        "control_msgs/action/GripperCommand_SendGoal_Request",
        "RIHS01_1b869b7b4042272dc0f8ed65468c4e57c9e532ea5e53ce74fda0767eefbfa983",
    ),
    (
        "control_msgs/action/GripperCommand_SendGoal_Response",
        "RIHS01_0c8dda5e9d39ab5e3162b66e79b292a4258659ddfcf8722d39463f718b6c59bc",
    ),
    (
        "control_msgs/action/GripperCommand_GetResult_Request",
        "RIHS01_1a3308da3acbc62cd8a3c823de80ba9e5f9b6bb6f6056d1ad6b29f5f285f97ae",
    ),
    (
        "control_msgs/action/GripperCommand_GetResult_Response",
        "RIHS01_32ed5e1b5906767a3e9914dca4c4aed22529918f6c2360e6fb382363d4df4b45",
    ),
];

#[test]
fn the_gripper_actions_messages_hash_as_rosbags_hashes_them() {
    for (name, expected) in GRIPPER_BY_ROSBAGS {
        assert_eq!(rihs01(name).as_deref(), Some(*expected), "{name}");
    }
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
