//! The live dashboard in the browser (`demo --dashboard`): what the robot believes, drawn from
//! snapshots the control thread hands over without waiting.

mod server;
mod snapshot;

pub(crate) use server::{Publisher, serve_timeline, start};
pub(crate) use snapshot::Snapshot;

/// Where the dashboard listens unless told otherwise: loopback only.
pub(crate) const DEFAULT_ADDR: &str = "127.0.0.1:8080";
