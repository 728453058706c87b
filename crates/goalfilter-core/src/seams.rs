//! The seams between the core and the world: a robot to command, a scene to perceive. Each has
//! an in-memory fake beside it; the simulator and (later) hardware bridges are the real backends.
//!
//! Time is an argument: a backend never reads a clock to decide what happens, so the same
//! session runs in real time and in virtual time.

use std::time::Duration;

use crate::error::{Error, Result};
use crate::geometry::Twist;
use crate::input::Gripper;
use crate::state::{PerceivedState, RobotState};

/// One command to the robot: an end-effector twist and a gripper state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotCommand {
    /// End-effector velocity, world frame.
    pub twist: Twist,
    /// Desired gripper state.
    pub gripper: Gripper,
}

/// A robot arm commanded by end-effector twists.
pub trait Robot {
    /// The latest measured state.
    fn state(&self) -> RobotState;

    /// Applies `command` for the next `dt` of (virtual or real) time.
    ///
    /// # Errors
    /// [`Error::Backend`] when the command could not be delivered (a link that is down): the
    /// robot may not have moved.
    fn command(&mut self, command: &RobotCommand, dt: Duration) -> Result<()>;
}

/// What a robot could perceive of its surroundings.
pub trait SceneSource {
    /// Writes what is perceived at `now` (the session's time) into `out`, reusing its storage,
    /// with when each part was measured (`robot_seen_at`, each object's `seen_at`), on the same
    /// clock: a simulator's perception is never late, a real robot's may be.
    fn perceive(&self, now: Duration, out: &mut PerceivedState);
}

/// A point end effector that integrates commanded twists exactly; the gripper follows at once.
#[derive(Debug, Clone, Default)]
pub struct FakeRobot {
    /// The state, public so tests can place the arm.
    pub state: RobotState,
    /// Its link is down: every command fails and nothing moves.
    pub link_down: bool,
}

impl Robot for FakeRobot {
    fn state(&self) -> RobotState {
        self.state
    }

    fn command(&mut self, command: &RobotCommand, dt: Duration) -> Result<()> {
        if self.link_down {
            return Err(Error::Backend {
                backend: "fake robot",
                message: "the link is down".to_owned(),
            });
        }
        let dt_s = dt.as_secs_f64();
        let ee = &mut self.state.world_from_ee;
        ee.position_m += command.twist.linear_m_per_s * dt_s;
        let turn =
            nalgebra::UnitQuaternion::from_scaled_axis(command.twist.angular_rad_per_s * dt_s);
        ee.orientation = turn * ee.orientation;
        self.state.gripper = command.gripper;
        Ok(())
    }
}

/// A scene that never changes: a fixed set of objects (and a robot state) handed out on request.
#[derive(Debug, Clone, Default)]
pub struct FixedScene {
    /// What is perceived.
    pub perceived: PerceivedState,
}

impl SceneSource for FixedScene {
    fn perceive(&self, now: Duration, out: &mut PerceivedState) {
        out.robot = self.perceived.robot;
        out.robot_seen_at = now;
        out.objects.clone_from(&self.perceived.objects);
        for o in &mut out.objects {
            o.seen_at = now;
        }
        out.held.clone_from(&self.perceived.held);
        out.handle_held.clone_from(&self.perceived.handle_held);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose;
    use crate::goal::ObjectId;
    use crate::state::ObjectState;

    #[test]
    fn the_fake_robot_integrates_its_commands() {
        let mut robot = FakeRobot::default();
        let command = RobotCommand {
            twist: Twist::linear(0.1, 0.0, -0.2),
            gripper: Gripper::Closed,
        };
        for _ in 0..100 {
            robot.command(&command, Duration::from_millis(10)).unwrap();
        }
        let p = robot.state().world_from_ee.position_m;
        assert!((p.x - 0.1).abs() < 1e-12 && (p.z + 0.2).abs() < 1e-12);
        assert_eq!(robot.state().gripper, Gripper::Closed);
    }

    #[test]
    fn the_fixed_scene_hands_out_its_objects() {
        let scene = FixedScene {
            perceived: PerceivedState {
                objects: vec![ObjectState::at(
                    ObjectId::new("mug"),
                    Pose::from_position_m(0.5, 0.0, 0.1),
                )],
                ..PerceivedState::default()
            },
        };
        let mut out = PerceivedState::default();
        scene.perceive(Duration::ZERO, &mut out);
        assert_eq!(out, scene.perceived);
    }
}
