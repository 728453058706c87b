//! The human's input and its smoothing over a time window.

use std::time::Duration;

use nalgebra::Vector3;

use crate::geometry::Twist;

/// A binary gripper command or state (`"open"` / `"closed"` in files).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Gripper {
    /// Fingers apart.
    #[default]
    Open,
    /// Fingers together (holding, or empty and shut).
    Closed,
}

/// One sample of the human's command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HumanInput {
    /// Monotonic time of the sample since the session started.
    pub t: Duration,
    /// Commanded end-effector velocity, world frame.
    pub twist: Twist,
    /// Commanded gripper state. The gripper is always the human's: it is never blended.
    pub gripper: Gripper,
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    t: Duration,
    twist: Twist,
}

/// The last `window` of human twists, averaged: the paper's "`a_H` averaged over 1 s of inputs".
///
/// The window is a span of time, not a number of samples: a sample counts while its timestamp is
/// within `window` of the newest sample, whatever the input rate. The average is the mean of the
/// samples in that span (at a steady rate this is the time average). Storage is a ring allocated
/// once; when it is full the oldest sample is dropped, so size it for the fastest device
/// (`capacity ≥ window × rate`). A timestamp older than the newest one means the clock was reset:
/// the window starts again.
#[derive(Debug, Clone)]
pub struct InputWindow {
    window: Duration,
    ring: Vec<Sample>,
    head: usize,
    len: usize,
    sum_linear: Vector3<f64>,
    sum_angular: Vector3<f64>,
    pushes_since_resum: usize,
}

impl InputWindow {
    /// An empty window of the given span, with room for `capacity` samples (at least one).
    pub fn new(window: Duration, capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            window,
            ring: vec![
                Sample {
                    t: Duration::ZERO,
                    twist: Twist::ZERO
                };
                capacity
            ],
            head: 0,
            len: 0,
            sum_linear: Vector3::zeros(),
            sum_angular: Vector3::zeros(),
            pushes_since_resum: 0,
        }
    }

    /// Adds a sample (its twist must be finite; the caller filters), expires old ones, and
    /// returns the mean twist over the window.
    pub fn push(&mut self, t: Duration, twist: Twist) -> Twist {
        if self.newest().is_some_and(|newest| t < newest) {
            self.clear();
        }
        if self.len == self.ring.len() {
            self.pop_oldest();
        }
        let slot = self.wrap(self.head + self.len);
        self.ring[slot] = Sample { t, twist };
        self.len += 1;
        self.sum_linear += twist.linear_m_per_s;
        self.sum_angular += twist.angular_rad_per_s;
        while let Some(oldest) = self.oldest() {
            if t.saturating_sub(oldest) < self.window {
                break;
            }
            self.pop_oldest();
        }
        // The newest sample is always inside its own window, so len ≥ 1 here unless window is 0.
        if self.len == 0 {
            return twist;
        }
        // Recompute from scratch once per ring length, so rounding drift in the running sums stays
        // bounded at O(1) amortised cost per push.
        self.pushes_since_resum += 1;
        if self.pushes_since_resum >= self.ring.len() {
            self.pushes_since_resum = 0;
            self.resum();
        }
        self.mean()
    }

    /// The mean twist over the samples now in the window (zero when empty).
    pub fn mean(&self) -> Twist {
        if self.len == 0 {
            return Twist::ZERO;
        }
        let n = self.len as f64;
        Twist {
            linear_m_per_s: self.sum_linear / n,
            angular_rad_per_s: self.sum_angular / n,
        }
    }

    /// Number of samples in the window.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the window holds no sample.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
        self.sum_linear = Vector3::zeros();
        self.sum_angular = Vector3::zeros();
    }

    /// Ring index of `i`, for `i < 2 × capacity` (all callers): a compare instead of a division.
    fn wrap(&self, i: usize) -> usize {
        if i >= self.ring.len() {
            i - self.ring.len()
        } else {
            i
        }
    }

    fn oldest(&self) -> Option<Duration> {
        (self.len > 0).then(|| self.ring[self.head].t)
    }

    fn newest(&self) -> Option<Duration> {
        (self.len > 0).then(|| self.ring[self.wrap(self.head + self.len - 1)].t)
    }

    fn pop_oldest(&mut self) {
        let s = self.ring[self.head];
        self.sum_linear -= s.twist.linear_m_per_s;
        self.sum_angular -= s.twist.angular_rad_per_s;
        self.head = self.wrap(self.head + 1);
        self.len -= 1;
    }

    fn resum(&mut self) {
        self.sum_linear = Vector3::zeros();
        self.sum_angular = Vector3::zeros();
        for k in 0..self.len {
            let s = self.ring[self.wrap(self.head + k)];
            self.sum_linear += s.twist.linear_m_per_s;
            self.sum_angular += s.twist.angular_rad_per_s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    #[test]
    fn averages_by_time_not_by_count() {
        // 1 s window. At 10 Hz for 1 s then one fast burst: the window keeps everything newer
        // than 1 s before the newest sample, however many samples that is.
        let mut w = InputWindow::new(ms(1000), 64);
        for k in 0..10 {
            w.push(ms(k * 100), Twist::linear(1.0, 0.0, 0.0));
        }
        assert_eq!(w.len(), 10);
        // t = 1.5 s: samples at 0.6..=0.9 s and the new one remain (0.5 s is exactly 1 s old: out).
        let mean = w.push(ms(1500), Twist::linear(0.0, 1.0, 0.0));
        assert_eq!(w.len(), 5);
        assert!((mean.linear_m_per_s - Vector3::new(0.8, 0.2, 0.0)).norm() < 1e-12);
        // Two seconds later only the newest sample is left.
        let mean = w.push(ms(3500), Twist::linear(0.0, 0.0, 2.0));
        assert_eq!(w.len(), 1);
        assert!((mean.linear_m_per_s - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
    }

    #[test]
    fn a_full_ring_drops_the_oldest_and_a_clock_reset_restarts() {
        let mut w = InputWindow::new(ms(1000), 3);
        for k in 0..5 {
            w.push(ms(k), Twist::linear(k as f64, 0.0, 0.0));
        }
        assert_eq!(w.len(), 3);
        assert!((w.mean().linear_m_per_s.x - 3.0).abs() < 1e-12);
        let mean = w.push(ms(0), Twist::linear(-1.0, 0.0, 0.0));
        assert_eq!(w.len(), 1);
        assert!((mean.linear_m_per_s.x + 1.0).abs() < 1e-12);
    }
}
