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
    /// A Zenoh configuration Zenoh refuses.
    #[error("zenoh configuration: {0}")]
    Config(String),
    /// Zenoh failed (a session that cannot open, a declaration refused, a closed session).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// DDS failed (a participant that cannot be created, a topic or endpoint refused).
    #[error("dds: {0}")]
    Dds(String),
    /// A service call no server answered in time (no server, or a server that died).
    #[error("{service}: no answer within {timeout:?} (is its server running?)")]
    NoAnswer {
        /// The service's key expression.
        service: String,
        /// How long the call waited.
        timeout: std::time::Duration,
    },
    /// A topic, service or frame name ROS would refuse (or one that would be a Zenoh wildcard).
    #[error("{field} = {name:?}: {problem}")]
    BadName {
        /// Where the name came from.
        field: &'static str,
        /// The name.
        name: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A number out of its range.
    #[error("{field} = {value}: expected {expected}")]
    OutOfRange {
        /// Which.
        field: &'static str,
        /// What it was, as written.
        value: String,
        /// What it should be.
        expected: &'static str,
    },
    /// A message or service type whose REP-2016 hash the bridge does not know.
    #[error("{0}: a type the bridge does not know (no REP-2016 hash)")]
    UnknownType(String),
}

/// Results of this crate.
pub type Result<T, E = Ros2Error> = std::result::Result<T, E>;
