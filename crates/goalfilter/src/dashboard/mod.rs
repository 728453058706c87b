//! The live dashboard in the browser (`demo --dashboard`): what the robot believes, drawn from
//! snapshots the control thread hands over without waiting.

mod server;
mod snapshot;

use std::time::Duration;

use goalfilter_session::StepTiming;

pub(crate) use server::{Dashboard, Publisher, serve_timeline, start};
pub(crate) use snapshot::{Snapshot, TickView};

/// Where the dashboard listens unless told otherwise: loopback only.
pub(crate) const DEFAULT_ADDR: &str = "127.0.0.1:8080";

/// Session time between snapshots: 20 a second, live or replayed.
pub(crate) const SNAPSHOT_EVERY: Duration = Duration::from_millis(50);

/// Says when the next snapshot is due, at most every `every` of session time, and gathers the
/// step costs in between (plain counters: nothing allocates on the control thread).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sampler {
    every: Duration,
    period: Duration,
    last: Option<Duration>,
    steps: u64,
    sum_ns: u64,
    max_ns: u64,
    worst_ns: u64,
}

impl Sampler {
    /// A sampler for a run stepped every `period`.
    pub(crate) fn new(every: Duration, period: Duration) -> Self {
        Self {
            every,
            period,
            last: None,
            steps: 0,
            sum_ns: 0,
            max_ns: 0,
            worst_ns: 0,
        }
    }

    /// Counts the step `timing` describes; when a snapshot is due at its time, the step costs
    /// since the last snapshot (and the window starts again).
    pub(crate) fn due(&mut self, timing: &StepTiming) -> Option<TickView> {
        let ns = u64::try_from(timing.cost.as_nanos()).unwrap_or(u64::MAX);
        self.steps += 1;
        self.sum_ns = self.sum_ns.saturating_add(ns);
        self.max_ns = self.max_ns.max(ns);
        self.worst_ns = self.worst_ns.max(ns);
        let now = timing.now;
        if self
            .last
            .is_some_and(|t| now.saturating_sub(t) < self.every)
        {
            return None;
        }
        self.last = Some(now);
        #[allow(clippy::cast_precision_loss)] // nanoseconds and step counts far below 2^52
        let view = TickView {
            step_mean_us: self.sum_ns as f64 / self.steps as f64 / 1000.0,
            step_max_us: self.max_ns as f64 / 1000.0,
            step_worst_us: self.worst_ns as f64 / 1000.0,
            steps_since: self.steps,
            deadline_misses: timing.deadline_misses,
            rate_hz: 1.0 / self.period.as_secs_f64(),
        };
        self.steps = 0;
        self.sum_ns = 0;
        self.max_ns = 0;
        Some(view)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(ms: u64, cost_us: u64, misses: u64) -> StepTiming {
        StepTiming {
            now: Duration::from_millis(ms),
            cost: Duration::from_micros(cost_us),
            deadline_misses: misses,
            inference: goalfilter_session::inference::InferenceSoFar::default(),
        }
    }

    #[test]
    fn a_sampler_is_due_every_interval_with_the_costs_in_between() {
        let mut s = Sampler::new(Duration::from_millis(50), Duration::from_millis(10));
        let first = s.due(&step(0, 30, 0)).expect("the first step is due");
        assert_eq!(first.steps_since, 1);
        assert_eq!(first.step_max_us, 30.0);
        for (ms, cost) in [(10, 10), (20, 90), (30, 20), (40, 40)] {
            assert!(s.due(&step(ms, cost, 1)).is_none(), "{ms} ms is not due");
        }
        let next = s.due(&step(50, 40, 2)).expect("due after 50 ms");
        assert_eq!(next.steps_since, 5);
        assert_eq!(next.step_max_us, 90.0);
        assert!((next.step_mean_us - 40.0).abs() < 1e-9, "{next:?}");
        assert_eq!(next.step_worst_us, 90.0);
        assert_eq!(next.deadline_misses, 2);
        assert!((next.rate_hz - 100.0).abs() < 1e-9);
        let calm = s.due(&step(100, 5, 2)).unwrap();
        assert_eq!(calm.step_max_us, 5.0, "the window starts again");
        assert_eq!(calm.step_worst_us, 90.0, "the worst is the run's");
    }
}
