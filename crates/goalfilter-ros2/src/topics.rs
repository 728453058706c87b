//! Where things are on the ROS 2 side, with the defaults a MoveIt Servo arm and a
//! `ros2_control` gripper use, and the conversions between our types and ROS's messages.

use goalfilter_core::{Gripper, Pose, Twist};
use nalgebra::{Quaternion as NQuaternion, UnitQuaternion, Vector3 as NVector3};

use crate::msgs::{self, GripperCommand};

/// Topic, action and frame names, and the gripper's widths (the config file's `[ros2.topics]`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Topics {
    /// Twist commands out (`geometry_msgs/msg/TwistStamped`). Default
    /// `/servo_node/delta_twist_cmds`, MoveIt Servo's.
    pub twist: String,
    /// The frame twists are stamped in. Default `world`.
    pub twist_frame: String,
    /// The gripper's `control_msgs/action/GripperCommand` action. Default
    /// `/gripper_controller/gripper_cmd`.
    pub gripper_action: String,
    /// The width the gripper opens to, m. Default 0.08.
    pub open_width_m: f64,
    /// The width it closes to, m. Default 0.0.
    pub closed_width_m: f64,
    /// The most effort the gripper may use, N. Default 20.
    pub max_effort_n: f64,
    /// Transforms in (`tf2_msgs/msg/TFMessage`). Default `/tf`.
    pub tf: String,
    /// The frame the session's world is (poses are resolved into it). Default `world`.
    pub base_frame: String,
    /// The end effector's frame. Default `tool0`.
    pub ee_frame: String,
    /// If set, the end effector's pose from this `geometry_msgs/msg/PoseStamped` topic instead
    /// of `/tf`. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ee_pose: Option<String>,
    /// Articulated objects' joints (`sensor_msgs/msg/JointState`, a joint named by its object's
    /// id). Default `/joint_states`.
    pub joint_states: String,
    /// The joystick (`sensor_msgs/msg/Joy`). Default `/joy`.
    pub joy: String,
    /// Markers for RViz out (`visualization_msgs/msg/MarkerArray`). Default
    /// `/goalfilter/markers`.
    pub markers: String,
    /// The belief as JSON out (`std_msgs/msg/String`). Default `/goalfilter/belief`.
    pub belief: String,
    /// Camera frames in, for `goalfilter perceive --ros2`: `sensor_msgs/msg/Image`, or
    /// `sensor_msgs/msg/CompressedImage` (JPEG) when the name ends in `/compressed`, as
    /// `image_transport` names it. Default `/camera/image_raw`.
    pub image: String,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            twist: "/servo_node/delta_twist_cmds".into(),
            twist_frame: "world".into(),
            gripper_action: "/gripper_controller/gripper_cmd".into(),
            open_width_m: 0.08,
            closed_width_m: 0.0,
            max_effort_n: 20.0,
            tf: "/tf".into(),
            base_frame: "world".into(),
            ee_frame: "tool0".into(),
            ee_pose: None,
            joint_states: "/joint_states".into(),
            joy: "/joy".into(),
            markers: "/goalfilter/markers".into(),
            belief: "/goalfilter/belief".into(),
            image: "/camera/image_raw".into(),
        }
    }
}

impl Topics {
    /// Checks every name: topics and the action as ROS names ([`crate::wire::check_name`]),
    /// frames non-empty, widths and effort finite (effort ≥ 0).
    ///
    /// # Errors
    /// [`crate::Ros2Error::BadName`] or [`crate::Ros2Error::OutOfRange`], naming the field.
    pub fn validate(&self) -> crate::Result<()> {
        let topics = [
            ("twist", Some(&self.twist)),
            ("gripper_action", Some(&self.gripper_action)),
            ("tf", Some(&self.tf)),
            ("ee_pose", self.ee_pose.as_ref()),
            ("joint_states", Some(&self.joint_states)),
            ("joy", Some(&self.joy)),
            ("markers", Some(&self.markers)),
            ("belief", Some(&self.belief)),
            ("image", Some(&self.image)),
        ];
        for (field, name) in topics {
            if let Some(name) = name {
                crate::wire::check_name(name).map_err(|problem| crate::Ros2Error::BadName {
                    field,
                    name: name.clone(),
                    problem,
                })?;
            }
        }
        for (field, frame) in [
            ("twist_frame", &self.twist_frame),
            ("base_frame", &self.base_frame),
            ("ee_frame", &self.ee_frame),
        ] {
            if frame.trim().is_empty() {
                return Err(crate::Ros2Error::BadName {
                    field,
                    name: frame.clone(),
                    problem: "a frame needs a name".into(),
                });
            }
        }
        for (field, v) in [
            ("open_width_m", self.open_width_m),
            ("closed_width_m", self.closed_width_m),
            ("max_effort_n", self.max_effort_n),
        ] {
            let effort = field == "max_effort_n";
            if !v.is_finite() || (effort && v < 0.0) {
                return Err(crate::Ros2Error::OutOfRange {
                    field,
                    value: v.to_string(),
                    expected: if effort {
                        "a force ≥ 0, N"
                    } else {
                        "a finite width, m"
                    },
                });
            }
        }
        Ok(())
    }

    /// The gripper action's goal service.
    pub fn send_goal_service(&self) -> String {
        format!(
            "{}/_action/send_goal",
            self.gripper_action.trim_end_matches('/')
        )
    }

    /// The gripper action's result service.
    pub fn get_result_service(&self) -> String {
        format!(
            "{}/_action/get_result",
            self.gripper_action.trim_end_matches('/')
        )
    }

    /// The command that puts the gripper in `state`.
    pub fn gripper_command(&self, state: Gripper) -> GripperCommand {
        GripperCommand {
            position: match state {
                Gripper::Open => self.open_width_m,
                Gripper::Closed => self.closed_width_m,
            },
            max_effort: self.max_effort_n,
        }
    }

    /// The gripper state a commanded width means (nearer the closed width: closed).
    pub fn gripper_of(&self, command: &GripperCommand) -> Gripper {
        if (command.position - self.closed_width_m).abs()
            < (command.position - self.open_width_m).abs()
        {
            Gripper::Closed
        } else {
            Gripper::Open
        }
    }
}

/// A ROS vector.
pub fn vector(v: &NVector3<f64>) -> msgs::Vector3 {
    msgs::Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// Our vector.
pub fn vector_of(v: &msgs::Vector3) -> NVector3<f64> {
    NVector3::new(v.x, v.y, v.z)
}

/// A ROS pose (or transform).
pub fn pose(p: &Pose) -> msgs::Pose {
    let q = p.orientation.quaternion();
    msgs::Pose {
        position: vector(&p.position_m),
        orientation: msgs::Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

/// Our pose from a ROS one; `None` for non-finite numbers or a quaternion of zero length.
pub fn pose_of(p: &msgs::Pose) -> Option<Pose> {
    let o = &p.orientation;
    let q = NQuaternion::new(o.w, o.x, o.y, o.z);
    let n = q.norm();
    let position_m = vector_of(&p.position);
    if !(n.is_finite() && n > 1e-9 && position_m.iter().all(|c| c.is_finite())) {
        return None;
    }
    Some(Pose {
        position_m,
        orientation: UnitQuaternion::from_quaternion(q),
    })
}

/// A twist as ROS sends it.
pub fn twist_msg(t: &Twist) -> (msgs::Vector3, msgs::Vector3) {
    (vector(&t.linear_m_per_s), vector(&t.angular_rad_per_s))
}

/// Our twist from ROS's; `None` for non-finite numbers.
pub fn twist_of(linear: &msgs::Vector3, angular: &msgs::Vector3) -> Option<Twist> {
    let t = Twist {
        linear_m_per_s: vector_of(linear),
        angular_rad_per_s: vector_of(angular),
    };
    (t.linear_m_per_s
        .iter()
        .chain(t.angular_rad_per_s.iter())
        .all(|c| c.is_finite()))
    .then_some(t)
}
