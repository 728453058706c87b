//! A deterministic synthetic workload for tests and benchmarks: N goals around a table, a
//! simulated human heading for one of them with a wobble, pausing, and pulling up now and then.
//!
//! It exists so the allocation test, the property tests, the criterion-style bench and
//! `goalfilter bench tick` all measure the same tick on the same inputs. It is not a simulator
//! (that is `goalfilter-sim`): the end effector simply integrates the command.

use std::time::Duration;

use nalgebra::Vector3;

use crate::belief::Belief;
use crate::config::Config;
use crate::controller::{Command, Controller};
use crate::error::Result;
use crate::geometry::{Pose, Twist};
use crate::goal::{Action, Goal, ObjectId};
use crate::input::{Gripper, HumanInput};
use crate::plan::{Frame, Plan, Waypoint};
use crate::state::{ObjectState, PerceivedState, RobotState};

/// Ticks per cycle of the human's behaviour: move, pause, pull up.
const CYCLE_TICKS: u64 = 4000;
/// The end effector starts this high, well above every object and waypoint.
const START_HEIGHT_M: f64 = 0.4;

/// N objects on a circle, one goal per object, every other goal with a 3-waypoint object-frame
/// plan (approach, grasp, lift), and a human who drives toward object 0 at a constant height above
/// everything on the table.
#[derive(Debug, Clone)]
pub struct Workload {
    /// The controller under test.
    pub controller: Controller,
    /// The perceived state, updated in place.
    pub state: PerceivedState,
    dt: Duration,
    k: u64,
}

impl Workload {
    /// Builds the workload with `particles` goals (at least one) and a tick period `dt`.
    ///
    /// # Errors
    /// When `cfg` is invalid.
    pub fn ring(particles: usize, dt: Duration, cfg: Config) -> Result<Self> {
        let n = particles.max(1);
        let objects: Vec<ObjectState> = (0..n)
            .map(|i| {
                let angle = std::f64::consts::TAU * i as f64 / n as f64;
                ObjectState::at(
                    ObjectId::new(format!("obj_{i}")),
                    Pose::from_position_yaw(
                        Vector3::new(0.5 + 0.4 * angle.cos(), 0.4 * angle.sin(), 0.05),
                        angle,
                    ),
                )
            })
            .collect();
        // Goals share the scene's ids, as a canonicaliser's output does.
        let pick = Action::new("pick");
        let goals: Vec<Goal> = objects
            .iter()
            .map(|o| Goal {
                action: pick.clone(),
                object: o.id.clone(),
                target: None,
            })
            .collect();
        let mut controller = Controller::new(cfg)?;
        controller.set_goal_set(&Belief::uniform(goals.iter().cloned())?);
        for (i, goal) in goals.iter().enumerate().filter(|(i, _)| i % 2 == 1) {
            let frame = Frame::Object(objects[i].id.clone());
            let in_frame = |z| Waypoint {
                frame: frame.clone(),
                ..Waypoint::world(0.0, 0.0, z)
            };
            let grasp = Waypoint {
                gripper: Some(Gripper::Closed),
                ..in_frame(0.0)
            };
            let lift = Waypoint::world(0.5, 0.0, 0.3);
            controller.set_plan(goal, Some(Plan::new(vec![in_frame(0.1), grasp, lift])?))?;
        }
        let state = PerceivedState {
            robot: RobotState {
                world_from_ee: Pose::from_position_m(0.5, 0.0, START_HEIGHT_M),
                gripper: Gripper::Open,
            },
            objects,
            held: None,
            handle_held: None,
            robot_seen_at: std::time::Duration::ZERO,
        };
        Ok(Self {
            controller,
            state,
            dt,
            k: 0,
        })
    }

    /// The same workload with every plan removed: all goals get the straight-line action, as in
    /// the numpy baseline (`bench/numpy_reference.py`).
    #[must_use]
    pub fn without_plans(mut self) -> Self {
        let goals = self.controller.belief().goals().to_vec();
        for goal in &goals {
            // Every goal is in the set, so this cannot fail.
            let _ = self.controller.set_plan(goal, None);
        }
        self
    }

    /// Ticks so far.
    pub fn ticks(&self) -> u64 {
        self.k
    }

    /// The human's input for the current tick: toward object 0 with a wobble for most of each
    /// cycle (3 s at 1 kHz, ending about 15 cm above the table), then idle, then straight up, away
    /// from every goal (so the no-match gate closes).
    pub fn input(&self) -> HumanInput {
        let phase = self.k % CYCLE_TICKS;
        let t = self.dt * u32::try_from(self.k).unwrap_or(u32::MAX);
        let ee = self.state.robot.world_from_ee.position_m;
        let goal = self
            .state
            .objects
            .first()
            .map_or(ee, |o| o.world_from_object.position_m);
        let wobble = self.k as f64 * 0.01;
        let toward = (goal - ee).try_normalize(1e-9).unwrap_or_else(Vector3::x);
        let direction = toward + Vector3::new(wobble.sin(), wobble.cos(), 0.0) * 0.3;
        let speed_m_per_s = 0.1;
        let linear = match phase {
            p if p < 3000 => direction * speed_m_per_s,
            p if p < 3400 => Vector3::zeros(),
            _ => Vector3::z() * speed_m_per_s,
        };
        HumanInput {
            t,
            twist: Twist {
                linear_m_per_s: linear,
                angular_rad_per_s: Vector3::zeros(),
            },
            gripper: Gripper::Open,
        }
    }

    /// Moves the end effector by the command for one tick and advances time. Once per cycle the
    /// arm is put back at its start so the workload never settles.
    pub fn advance(&mut self, command: &Command) {
        let dt_s = self.dt.as_secs_f64();
        let ee = &mut self.state.robot.world_from_ee;
        ee.position_m += command.twist.linear_m_per_s * dt_s;
        self.k += 1;
        if self.k.is_multiple_of(CYCLE_TICKS) {
            *ee = Pose::from_position_m(0.5, 0.0, START_HEIGHT_M);
        }
    }

    /// One whole step: input, tick, advance.
    pub fn step(&mut self) -> Command {
        let input = self.input();
        let command = self.controller.tick(&input, &self.state);
        self.advance(&command);
        command
    }
}
