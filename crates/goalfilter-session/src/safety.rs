//! The safety layer: limits applied to every command between the controller and the robot, as
//! a wrapper around any [`Robot`] (openrr's `arci` style). Software limits only; real hardware
//! also needs its hardware e-stop.
//!
//! In order: a non-finite command or state → exactly zero and a fault; stale robot state (no
//! fresh state for 20 ms) → zero; stale human input (100 ms → decelerate linearly, 200 ms →
//! exactly zero); speed limits; the change of velocity per step limited by `a_max·dt`; and the
//! workspace: a command that would carry the end effector out of the box in the next step loses
//! the components that point outward.

use std::time::Duration;

use goalfilter_core::{Pose, Robot, RobotCommand, RobotState, Twist};

use crate::error::SessionError;
use nalgebra::Vector3;

/// The limits (DESIGN.md §7).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SafetyLimits {
    /// Largest commanded linear speed. Default 0.25 m/s (ISO 10218 reduced speed).
    pub max_speed_m_per_s: f64,
    /// Largest commanded angular speed. Default 1.0 rad/s.
    pub max_angular_speed_rad_per_s: f64,
    /// Largest linear acceleration. Default 2 m/s² (libfranka-style rate limiting).
    pub max_accel_m_per_s2: f64,
    /// Largest angular acceleration. Default 8 rad/s².
    pub max_angular_accel_rad_per_s2: f64,
    /// Human input older than this starts to be faded out. Default 100 ms (as `MoveIt` Servo).
    #[serde(
        rename = "input_decelerate_after_s",
        with = "goalfilter_core::serde_secs"
    )]
    pub input_decelerate_after: Duration,
    /// Human input older than this gives exactly zero. Default 200 ms.
    #[serde(rename = "input_stop_after_s", with = "goalfilter_core::serde_secs")]
    pub input_stop_after: Duration,
    /// Robot state older than this stops the arm. Default 20 ms (UR, Franka).
    #[serde(rename = "state_stop_after_s", with = "goalfilter_core::serde_secs")]
    pub state_stop_after: Duration,
    /// The box the end effector must stay in, metres (from the scene, never from a file).
    #[serde(skip)]
    pub workspace_min_m: Vector3<f64>,
    /// Upper corner of the box.
    #[serde(skip)]
    pub workspace_max_m: Vector3<f64>,
}

impl SafetyLimits {
    /// Checks that every limit is a positive finite number and that input fades before it
    /// stops.
    ///
    /// # Errors
    /// [`SessionError::Config`] naming the field.
    pub fn validate(&self) -> Result<(), SessionError> {
        for (field, v) in [
            ("safety.max_speed_m_per_s", self.max_speed_m_per_s),
            (
                "safety.max_angular_speed_rad_per_s",
                self.max_angular_speed_rad_per_s,
            ),
            ("safety.max_accel_m_per_s2", self.max_accel_m_per_s2),
            (
                "safety.max_angular_accel_rad_per_s2",
                self.max_angular_accel_rad_per_s2,
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SessionError::Config(format!(
                    "{field} = {v}: expected a positive finite number"
                )));
            }
        }
        if self.input_decelerate_after > self.input_stop_after {
            return Err(SessionError::Config(format!(
                "safety.input_decelerate_after_s = {} is after input_stop_after_s = {}: input \
                 must fade before it stops",
                self.input_decelerate_after.as_secs_f64(),
                self.input_stop_after.as_secs_f64()
            )));
        }
        if self.state_stop_after.is_zero() {
            return Err(SessionError::Config(
                "safety.state_stop_after_s = 0: expected a positive time".to_owned(),
            ));
        }
        Ok(())
    }
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            max_speed_m_per_s: 0.25,
            max_angular_speed_rad_per_s: 1.0,
            max_accel_m_per_s2: 2.0,
            max_angular_accel_rad_per_s2: 8.0,
            input_decelerate_after: Duration::from_millis(100),
            input_stop_after: Duration::from_millis(200),
            state_stop_after: Duration::from_millis(20),
            workspace_min_m: Vector3::repeat(f64::NEG_INFINITY),
            workspace_max_m: Vector3::repeat(f64::INFINITY),
        }
    }
}

/// Why the safety layer changed a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafetyFault {
    /// The command or the state held NaN or ±∞: zero.
    NotFinite,
    /// No fresh robot state: zero.
    StaleState,
    /// The human's input stopped arriving: faded out, then zero.
    StaleInput,
}

/// What the layer knows about freshness this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Freshness {
    /// Time since the human's last input sample.
    pub input_age: Duration,
    /// Time since the last robot state.
    pub state_age: Duration,
}

/// The safety filter: remembers the last command it let through (for the acceleration limit).
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyLayer {
    /// The limits.
    pub limits: SafetyLimits,
    last: Twist,
    /// The last fault, if the last command was changed for one.
    pub fault: Option<SafetyFault>,
}

fn finite(t: &Twist) -> bool {
    t.linear_m_per_s
        .iter()
        .chain(t.angular_rad_per_s.iter())
        .all(|v| v.is_finite())
}

fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max && n > 0.0 { v * (max / n) } else { v }
}

impl SafetyLayer {
    /// A layer with `limits`, starting from rest.
    pub fn new(limits: SafetyLimits) -> Self {
        Self {
            limits,
            last: Twist::ZERO,
            fault: None,
        }
    }

    /// The command to send instead of `command`, for a step of `dt` from the end effector at
    /// `world_from_ee`.
    pub fn filter(
        &mut self,
        command: &RobotCommand,
        world_from_ee: &Pose,
        fresh: Freshness,
        dt: Duration,
    ) -> RobotCommand {
        let l = &self.limits;
        let mut twist = command.twist;
        self.fault = None;
        if !finite(&twist) || !world_from_ee.is_finite() {
            self.fault = Some(SafetyFault::NotFinite);
            self.last = Twist::ZERO;
            return RobotCommand {
                twist: Twist::ZERO,
                gripper: command.gripper,
            };
        }
        if fresh.state_age > l.state_stop_after {
            self.fault = Some(SafetyFault::StaleState);
            self.last = Twist::ZERO;
            return RobotCommand {
                twist: Twist::ZERO,
                gripper: command.gripper,
            };
        }
        if fresh.input_age >= l.input_stop_after {
            self.fault = Some(SafetyFault::StaleInput);
            twist = Twist::ZERO;
        } else if fresh.input_age > l.input_decelerate_after {
            self.fault = Some(SafetyFault::StaleInput);
            let span = l
                .input_stop_after
                .saturating_sub(l.input_decelerate_after)
                .as_secs_f64();
            let left = l
                .input_stop_after
                .saturating_sub(fresh.input_age)
                .as_secs_f64();
            twist = twist.scaled(if span > 0.0 {
                (left / span).clamp(0.0, 1.0)
            } else {
                0.0
            });
        }
        let mut linear = clamp_norm(twist.linear_m_per_s, l.max_speed_m_per_s);
        let mut angular = clamp_norm(twist.angular_rad_per_s, l.max_angular_speed_rad_per_s);
        let dt_s = dt.as_secs_f64();
        // Stopping is always allowed at once: zero is exactly zero.
        if linear != Vector3::zeros() || angular != Vector3::zeros() {
            linear = self.last.linear_m_per_s
                + clamp_norm(
                    linear - self.last.linear_m_per_s,
                    l.max_accel_m_per_s2 * dt_s,
                );
            angular = self.last.angular_rad_per_s
                + clamp_norm(
                    angular - self.last.angular_rad_per_s,
                    l.max_angular_accel_rad_per_s2 * dt_s,
                );
        }
        let p = world_from_ee.position_m;
        for k in 0..3 {
            let next = p[k] + linear[k] * dt_s;
            if (next > l.workspace_max_m[k] && linear[k] > 0.0)
                || (next < l.workspace_min_m[k] && linear[k] < 0.0)
            {
                linear[k] = 0.0;
            }
        }
        let out = Twist {
            linear_m_per_s: linear,
            angular_rad_per_s: angular,
        };
        self.last = out;
        RobotCommand {
            twist: out,
            gripper: command.gripper,
        }
    }
}

/// Any robot behind the safety layer. Freshness is set by whoever knows it (the session).
#[derive(Debug, Clone)]
pub struct SafeRobot<R> {
    /// The robot.
    pub inner: R,
    /// The layer.
    pub layer: SafetyLayer,
    /// How fresh input and state are; the session updates it every step.
    pub freshness: Freshness,
    /// The last command actually sent.
    pub sent: RobotCommand,
}

impl<R: Robot> SafeRobot<R> {
    /// `inner` behind `limits`.
    pub fn new(inner: R, limits: SafetyLimits) -> Self {
        Self {
            inner,
            layer: SafetyLayer::new(limits),
            freshness: Freshness {
                input_age: Duration::ZERO,
                state_age: Duration::ZERO,
            },
            sent: RobotCommand::default(),
        }
    }
}

impl<R: Robot> SafeRobot<R> {
    /// Stops the arm: exactly zero twist now, the gripper as it was (the end of a session, or
    /// an interrupt; no ramp, as for input gone stale).
    ///
    /// # Errors
    /// The robot's, when the stop could not be delivered.
    pub fn halt(&mut self) -> goalfilter_core::Result<()> {
        self.layer.last = Twist::ZERO;
        self.sent = RobotCommand {
            twist: Twist::ZERO,
            gripper: self.sent.gripper,
        };
        self.inner.command(&self.sent, Duration::ZERO)
    }
}

impl<R: Robot> Robot for SafeRobot<R> {
    fn state(&self) -> RobotState {
        self.inner.state()
    }

    fn command(&mut self, command: &RobotCommand, dt: Duration) -> goalfilter_core::Result<()> {
        let ee = self.inner.state().world_from_ee;
        self.sent = self.layer.filter(command, &ee, self.freshness, dt);
        self.inner.command(&self.sent, dt)
    }
}
