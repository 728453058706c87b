//! goalfilter-ros2: goalfilter on a ROS 2 arm.
//!
//! **Main design decision:** the wire of `rmw_zenoh` (ROS 2 Jazzy and later) written out here
//! on the `zenoh` crate — key expressions, liveliness tokens, attachments, CDR and REP-2016
//! type hashes — rather than through `ros2-client`'s Zenoh backend. That backend publishes
//! every type it has no table entry for (`geometry_msgs/msg/TwistStamped`,
//! `tf2_msgs/msg/TFMessage`, `control_msgs/action/GripperCommand`, …) under a placeholder type
//! hash, and `rmw_zenoh` subscribers and queryables declare the real one: a C++ MoveIt Servo
//! would never hear our twists. Here each type's hash is computed from its description
//! ([`types`]) and checked against the hashes ROS prints.
//!
//! For labs on ROS 2's default middlewares the same [`node::Node`] speaks DDS
//! ([`node::Transport::Dds`]) on `rustdds`, the RTPS stack `ros2-client`'s DDS side is built on,
//! used directly so that each message keeps its one codec: the bytes are the Zenoh side's, and
//! only the names (`rt/…`, `pkg::msg::dds_::Name_`) and the services' framing differ.

pub mod bridge;
pub mod cdr;
pub mod error;
pub mod msgs;
pub mod node;
pub mod sim_node;
pub mod tf;
pub mod topics;
pub mod types;
pub mod viz;
pub mod wire;

pub use error::{Result, Ros2Error};

/// Wall-clock time, nanoseconds since the Unix epoch: what ROS stamps and attachments carry.
pub fn unix_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}
