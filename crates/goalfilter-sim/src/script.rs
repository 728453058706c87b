//! A scripted operator: hand-written waypoint scripts, one per verb, that drive the end effector
//! through a world to achieve a goal. It proves every built-in task can be done, moves worlds to
//! the states a test needs, and drives the simulator benchmark. It is not a model of a person
//! (simulated participants, with their own noise and habits, belong to the evaluation).
//!
//! Motions are straight lines under a speed-limited P controller (4 /s, at most 0.2 m/s); travel
//! between places goes up to a safe height, across, and down ([`Travel::SafeHeight`], the
//! default), or straight there ([`Travel::Direct`], as a person at a joystick tends to: the
//! simulator has no collisions between the hand and the scene, so both arrive).

use std::time::Duration;

use goalfilter_core::{Goal, Gripper, ObjectId, Pose, RobotCommand, Twist};
use nalgebra::Vector3;

use crate::error::{Result, SimError};
use crate::scene::JointKind;
use crate::world::{Held, World};

/// Steps one motion may take before the script gives up (30 s at 100 Hz).
const MAX_STEPS: usize = 3_000;
/// Height the operator travels at between places, metres.
const SAFE_HEIGHT_M: f64 = 0.40;

/// One step of the operator, as a recorder of demonstrations sees it (state after the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceStep {
    /// World time after the step.
    pub t: Duration,
    /// The end effector.
    pub world_from_ee: Pose,
    /// The gripper command.
    pub gripper: Gripper,
    /// The twist commanded.
    pub twist: Twist,
    /// The traced object's pose.
    pub world_from_object: Pose,
}

/// How the operator gets from one place to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Travel {
    /// Up to a safe height (0.40 m), across, and down.
    #[default]
    SafeHeight,
    /// In a straight line.
    Direct,
}

/// Drives a world by script.
#[derive(Debug, Clone)]
pub struct ScriptedOperator {
    /// The world it drives.
    pub world: World,
    /// How it travels between places.
    pub travel: Travel,
    gripper: Gripper,
    steps: u64,
    trace: Option<(usize, Vec<TraceStep>)>,
}

fn fail(goal: &Goal, reason: impl Into<String>) -> SimError {
    SimError::Script {
        goal: goal.to_string(),
        reason: reason.into(),
    }
}

impl ScriptedOperator {
    /// An operator for `world`, keeping its gripper as it is (what the hand holds stays held).
    pub fn new(world: World) -> Self {
        Self {
            gripper: world.gripper(),
            world,
            travel: Travel::default(),
            steps: 0,
            trace: None,
        }
    }

    /// Starts recording every step, with the pose of the object at `index`; the first entry is
    /// the state now.
    pub fn start_trace(&mut self, index: usize) {
        let first = self.trace_step(index, Twist::ZERO);
        self.trace = Some((index, vec![first]));
    }

    /// Stops recording and returns what was recorded (empty if nothing was).
    pub fn take_trace(&mut self) -> Vec<TraceStep> {
        self.trace.take().map(|(_, t)| t).unwrap_or_default()
    }

    fn trace_step(&self, index: usize, twist: Twist) -> TraceStep {
        TraceStep {
            t: self.world.time(),
            world_from_ee: self.world.world_from_ee(),
            gripper: self.gripper,
            twist,
            world_from_object: self
                .world
                .objects()
                .get(index)
                .map_or(Pose::IDENTITY, |o| o.world_from_object),
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    fn step(&mut self, twist: Twist) {
        self.world.step(&RobotCommand {
            twist,
            gripper: self.gripper,
        });
        self.steps += 1;
        if let Some((index, _)) = self.trace {
            let step = self.trace_step(index, twist);
            if let Some((_, trace)) = &mut self.trace {
                trace.push(step);
            }
        }
    }

    fn ee(&self) -> Vector3<f64> {
        self.world.world_from_ee().position_m
    }

    /// Straight to a point; false if it was not reached in time.
    fn go(&mut self, target: Vector3<f64>) -> bool {
        for _ in 0..MAX_STEPS {
            let error = target - self.ee();
            if error.norm() < 0.002 {
                return true;
            }
            let v = error * 4.0;
            let v = if v.norm() > 0.2 {
                v * (0.2 / v.norm())
            } else {
                v
            };
            self.step(Twist::linear(v.x, v.y, v.z));
        }
        false
    }

    /// To a place, as [`Self::travel`] says.
    fn travel(&mut self, target: Vector3<f64>) -> bool {
        if self.travel == Travel::Direct {
            return self.go(target);
        }
        let here = self.ee();
        self.go(Vector3::new(here.x, here.y, SAFE_HEIGHT_M))
            && self.go(Vector3::new(target.x, target.y, SAFE_HEIGHT_M))
            && self.go(target)
    }

    fn set_gripper(&mut self, gripper: Gripper) {
        self.gripper = gripper;
        self.step(Twist::ZERO);
    }

    fn centre(&self, i: usize) -> Vector3<f64> {
        self.world.objects()[i].world_from_object.position_m
    }

    fn half(&self, i: usize) -> Vector3<f64> {
        self.world.scene().objects[i].half_size_m()
    }

    fn top(&self, i: usize) -> f64 {
        self.centre(i).z + self.half(i).z
    }

    fn home(&mut self) -> bool {
        let home = self.world.scene().home.position_m;
        self.travel(home)
    }

    /// Runs the script for `goal`. Whether the goal then holds is for the predicates to say.
    ///
    /// # Errors
    /// [`SimError::Script`] when the goal names no object of the scene, its verb has no script,
    /// or a motion could not be completed.
    pub fn achieve(&mut self, goal: &Goal) -> Result<()> {
        let index = |id: &ObjectId| {
            self.world.scene().index_of(id).ok_or_else(|| {
                fail(
                    goal,
                    format!(
                        "no object {:?}; the scene has {}",
                        id.as_str(),
                        self.world.scene().object_ids()
                    ),
                )
            })
        };
        let o = index(&goal.object)?;
        let t = goal.target.as_ref().map(index).transpose()?;
        let need_target = || t.ok_or_else(|| fail(goal, "needs a target"));
        let done = match goal.action.as_str() {
            "pick" => self.pick(o),
            "place" | "stack" => self.put(o, need_target()?),
            "open" => self.articulate(o, true, goal)?,
            "close" => self.articulate(o, false, goal)?,
            "pour" => self.pour(need_target()?),
            "wipe" => self.wipe(t.unwrap_or(o)),
            "push" => self.push(o),
            "press" => self.press(o),
            other => return Err(fail(goal, format!("no script for the verb {other:?}"))),
        };
        if done {
            Ok(())
        } else {
            Err(fail(goal, "a motion did not reach its waypoint in time"))
        }
    }

    fn pick(&mut self, o: usize) -> bool {
        let c = self.centre(o);
        let above = Vector3::new(c.x, c.y, self.top(o) + 0.05);
        self.travel(above) && self.go(c) && {
            self.set_gripper(Gripper::Closed);
            self.go(c + Vector3::new(0.0, 0.0, 0.15))
        }
    }

    /// Where the held object `o`'s centre is from the hand (zero when `o` is not held): a person
    /// puts the object where it should go, not the hand, so a block grasped 2 cm above its
    /// centre is let go 2 cm higher than one grasped at its centre.
    fn held_offset(&self, o: usize) -> Vector3<f64> {
        match self.world.held() {
            Held::Object { index, .. } if index == o => self.centre(o) - self.ee(),
            _ => Vector3::zeros(),
        }
    }

    /// Puts the held object `o` on or in `t` (on a big surface, back where `o` started).
    fn put(&mut self, o: usize, t: usize) -> bool {
        let target = &self.world.scene().objects[t];
        let big = target.size_m.x > 0.5;
        let container = target.affordances.container;
        let spot = if big {
            self.world.objects()[o].start_position_m
        } else {
            self.centre(t)
        };
        let half = self.half(o).z;
        let z = if container {
            self.centre(t).z - self.half(t).z + 0.01 + half + 0.005
        } else {
            self.top(t) + half + 0.005
        };
        self.travel(Vector3::new(spot.x, spot.y, z) - self.held_offset(o)) && {
            self.set_gripper(Gripper::Open);
            let here = self.ee();
            self.go(here + Vector3::new(0.0, 0.0, 0.02)) && self.home()
        }
    }

    /// Opens or closes an articulated object through its handle.
    fn articulate(&mut self, o: usize, to_open: bool, goal: &Goal) -> Result<bool> {
        let (Some(handle), Some(joint)) = (
            self.world.handle_position_m(o),
            self.world.scene().objects[o].joint.clone(),
        ) else {
            return Err(fail(goal, "the object has no joint"));
        };
        if !self.travel(handle) {
            return Ok(false);
        }
        self.set_gripper(Gripper::Closed);
        if self.world.held() != (Held::Handle { index: o }) {
            return Err(fail(goal, "the gripper did not catch the handle"));
        }
        let body = self.world.objects()[o].world_from_object;
        let axis = body.orientation * joint.axis.into_inner();
        for _ in 0..MAX_STEPS {
            let fraction = joint.fraction_open(self.world.objects()[o].joint_value);
            if (to_open && fraction >= 0.95) || (!to_open && fraction <= 0.0) {
                break;
            }
            let Some(handle) = self.world.handle_position_m(o) else {
                break;
            };
            let direction = match joint.kind {
                JointKind::Revolute => axis
                    .cross(&(handle - body.transform_point_m(&joint.origin_m)))
                    .normalize(),
                JointKind::Prismatic => axis,
            };
            let v = direction * if to_open { 0.1 } else { -0.1 };
            self.step(Twist::linear(v.x, v.y, v.z));
        }
        self.set_gripper(Gripper::Open);
        Ok(self.home())
    }

    /// Tilts the held object a quarter turn over `t`, holds it 1.5 s, and turns it back.
    fn pour(&mut self, t: usize) -> bool {
        let c = self.centre(t);
        if !self.travel(Vector3::new(c.x, c.y, self.top(t) + 0.15)) {
            return false;
        }
        for (rate, steps) in [(1.0, 157), (0.0, 150), (-1.0, 157)] {
            for _ in 0..steps {
                self.step(Twist {
                    linear_m_per_s: Vector3::zeros(),
                    angular_rad_per_s: Vector3::new(rate, 0.0, 0.0),
                });
            }
        }
        true
    }

    /// Rubs the held wiper back and forth just above `surface`: eight 10 cm strokes.
    fn wipe(&mut self, surface: usize) -> bool {
        let Held::Object { index: o, .. } = self.world.held() else {
            return false;
        };
        let c = self.centre(surface);
        let z = self.top(surface) + self.half(o).z + 0.005 - self.held_offset(o).z;
        self.travel(Vector3::new(c.x, c.y, z))
            && (0..8).all(|k| {
                let dx = if k % 2 == 0 { 0.05 } else { -0.05 };
                self.go(Vector3::new(c.x + dx, c.y, z))
            })
    }

    /// Closes the gripper behind `o` and drives 22 cm through it along +x.
    fn push(&mut self, o: usize) -> bool {
        let c = self.centre(o);
        let start = Vector3::new(c.x - self.half(o).x - 0.06, c.y, c.z);
        self.travel(start) && {
            self.set_gripper(Gripper::Closed);
            let through = self.go(start + Vector3::new(0.22, 0.0, 0.0));
            self.set_gripper(Gripper::Open);
            through && self.home()
        }
    }

    /// Pushes 1.5 cm down into a button and back up.
    fn press(&mut self, o: usize) -> bool {
        let c = self.centre(o);
        let top = self.top(o);
        self.travel(Vector3::new(c.x, c.y, top + 0.05))
            && self.go(Vector3::new(c.x, c.y, top - 0.015))
            && self.go(Vector3::new(c.x, c.y, top + 0.05))
    }
}
