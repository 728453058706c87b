//! The live dashboard in the browser (`demo --dashboard`): what the robot believes, drawn from
//! snapshots the control thread hands over without waiting.

mod server;
mod snapshot;

use std::time::Duration;

pub(crate) use server::{Publisher, serve_timeline, start};
pub(crate) use snapshot::Snapshot;

/// Where the dashboard listens unless told otherwise: loopback only.
pub(crate) const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// Session time between snapshots: 20 a second, live or replayed.
pub(crate) const SNAPSHOT_EVERY: Duration = Duration::from_millis(50);

/// Says when the next snapshot is due, at most every `every` of session time.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cadence {
    every: Duration,
    last: Option<Duration>,
}

impl Cadence {
    pub(crate) fn new(every: Duration) -> Self {
        Self { every, last: None }
    }

    /// True (and counted from now) when a snapshot is due at `now`.
    pub(crate) fn due(&mut self, now: Duration) -> bool {
        let due = self
            .last
            .is_none_or(|t| now.saturating_sub(t) >= self.every);
        if due {
            self.last = Some(now);
        }
        due
    }
}
