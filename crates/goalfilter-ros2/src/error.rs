//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong on the ROS 2 side.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Ros2Error {
    /// A message's CDR bytes do not decode as the type says.
    #[error("{type_name}: {problem} at byte {offset}")]
    Decode {
        /// The ROS type, e.g. `geometry_msgs/msg/TwistStamped`.
        type_name: &'static str,
        /// What was wrong.
        problem: String,
        /// Where in the payload (after the 4-byte encapsulation header).
        offset: usize,
    },
}

/// Results of this crate.
pub type Result<T, E = Ros2Error> = std::result::Result<T, E>;
