//! The moving state of a scene and its fixed-step kinematic update.
//!
//! One [`World::step`] applies the command for one period: speed limits, integration, the
//! workspace box, then the gripper (grasp on closing, release and settle on opening), then what
//! the gripper holds (a carried object follows the end effector; a held handle turns or slides
//! its joint and keeps the end effector on the handle's path), then the semantic effects. The
//! order never changes and nothing reads a clock, so the same commands give bit-identical
//! trajectories.

use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};

use goalfilter_core::{
    Gripper, PerceivedState, Pose, Robot, RobotCommand, RobotState, SceneSource,
};

use crate::effects;
use crate::scene::{ObjectKind, Scene};

/// The simulator's parameters. Defaults are ours, chosen for tabletop scenes of the paper's kind.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Fixed step. Default 10 ms (100 Hz).
    pub step: Duration,
    /// Largest end-effector speed, m/s. Default 0.25 (the safety layer's limit).
    pub max_speed_m_per_s: f64,
    /// Largest end-effector turn rate, rad/s. Default 1.0.
    pub max_angular_rad_per_s: f64,
    /// Closing the gripper this close to an object's surface or a handle grasps it. Default 3 cm.
    pub grasp_tolerance_m: f64,
    /// A held pourable tilted at least this far pours. Default 60°.
    pub pour_tilt_rad: f64,
    /// Pouring this long over a container fills it. Default 1 s.
    pub pour_duration: Duration,
    /// A held wiper this close above a surface wipes it. Default 3 cm.
    pub wipe_height_m: f64,
    /// Wiping this far (horizontal path) cleans a surface. Default 0.3 m.
    pub wipe_length_m: f64,
    /// Pushing an object this far from where it started achieves `push`. Default 0.1 m.
    pub push_distance_m: f64,
    /// Lifting an object this far above where it was grasped achieves `pick`. Default 5 cm.
    pub lift_height_m: f64,
    /// Pressing the end effector this far into a button presses it. Default 1 cm.
    pub press_depth_m: f64,
    /// A joint this far open (fraction of its range) counts as open. Default 0.7.
    pub open_fraction: f64,
    /// A joint at most this far open counts as closed. Default 0.05.
    pub closed_fraction: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            step: Duration::from_millis(10),
            max_speed_m_per_s: 0.25,
            max_angular_rad_per_s: 1.0,
            grasp_tolerance_m: 0.03,
            pour_tilt_rad: 60f64.to_radians(),
            pour_duration: Duration::from_secs(1),
            wipe_height_m: 0.03,
            wipe_length_m: 0.3,
            push_distance_m: 0.1,
            lift_height_m: 0.05,
            press_depth_m: 0.01,
            open_fraction: 0.7,
            closed_fraction: 0.05,
        }
    }
}

pub use goalfilter_core::judge::Support;

/// The moving state of one object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectRuntime {
    /// Its pose now.
    pub world_from_object: Pose,
    /// Its joint value now (rad or m); 0 without a joint.
    pub joint_value: f64,
    /// What it rests on or in.
    pub support: Support,
    /// Where it started, for `push`.
    pub start_position_m: Vector3<f64>,
    /// True once a button was pressed.
    pub pressed: bool,
    /// Containers this object has been poured into (latched), by index.
    pub poured_into: Vec<usize>,
    /// Surfaces this wiper has cleaned (latched), by index.
    pub wiped: Vec<usize>,
}

/// What the gripper holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Held {
    /// Nothing.
    Nothing,
    /// A rigid object, rigidly attached.
    Object {
        /// Index of the object.
        index: usize,
        /// The object's pose in the end effector's frame, fixed at the grasp.
        ee_from_object: Pose,
        /// The object's bottom height when it was grasped.
        grasped_bottom_z_m: f64,
    },
    /// The handle of an articulated object.
    Handle {
        /// Index of the object.
        index: usize,
    },
}

/// Progress of the semantic effects that need time or distance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Progress {
    /// (container, seconds poured into it so far).
    pub(crate) pouring: Option<(usize, f64)>,
    /// (surface, metres wiped on it so far).
    pub(crate) wiping: Option<(usize, f64)>,
}

/// A scene in motion.
#[derive(Debug, Clone)]
pub struct World {
    pub(crate) scene: Scene,
    pub(crate) cfg: SimConfig,
    pub(crate) ee: Pose,
    pub(crate) gripper: Gripper,
    pub(crate) held: Held,
    pub(crate) objects: Vec<ObjectRuntime>,
    pub(crate) progress: Progress,
    command: RobotCommand,
    pending: Duration,
    steps: u64,
}

impl World {
    /// The scene at its initial state, the end effector at home with the gripper open.
    pub fn new(scene: Scene, cfg: SimConfig) -> Self {
        let objects = scene
            .objects
            .iter()
            .map(|o| ObjectRuntime {
                world_from_object: o.world_from_object,
                joint_value: o.joint.as_ref().map_or(0.0, |j| j.initial),
                support: Support::None,
                start_position_m: o.world_from_object.position_m,
                pressed: false,
                poured_into: Vec::new(),
                wiped: Vec::new(),
            })
            .collect();
        let mut world = Self {
            ee: scene.home,
            scene,
            cfg,
            gripper: Gripper::Open,
            held: Held::Nothing,
            objects,
            progress: Progress::default(),
            command: RobotCommand::default(),
            pending: Duration::ZERO,
            steps: 0,
        };
        for i in 0..world.objects.len() {
            if world.scene.objects[i].kind == ObjectKind::Rigid {
                world.objects[i].support =
                    effects::support_below(&world, i, goalfilter_core::judge::SETTLE_RISE_M)
                        .map_or(Support::None, |(s, _)| s);
            }
        }
        world
    }

    /// The scene this world moves.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The parameters in force.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The end effector's pose.
    pub fn world_from_ee(&self) -> Pose {
        self.ee
    }

    /// The gripper's state.
    pub fn gripper(&self) -> Gripper {
        self.gripper
    }

    /// What the gripper holds.
    pub fn held(&self) -> Held {
        self.held
    }

    /// The moving state of every object, in scene order.
    pub fn objects(&self) -> &[ObjectRuntime] {
        &self.objects
    }

    /// Simulated time since the start.
    pub fn time(&self) -> Duration {
        self.cfg.step * u32::try_from(self.steps).unwrap_or(u32::MAX)
    }

    /// Places the end effector (and whatever it carries) at `world_from_ee`, for tests and scripts.
    pub fn teleport_ee(&mut self, world_from_ee: Pose) {
        self.ee = world_from_ee;
        self.follow_held();
    }

    /// Sets an articulated object's joint (clamped to its limits), for tests and scripts. Objects
    /// without a joint are left alone.
    pub fn set_joint_value(&mut self, index: usize, value: f64) {
        if let Some(joint) = self.scene.objects.get(index).and_then(|o| o.joint.as_ref()) {
            self.objects[index].joint_value = value.clamp(joint.lower, joint.upper);
        }
    }

    /// One fixed step under `command`.
    pub fn step(&mut self, command: &RobotCommand) {
        let dt_s = self.cfg.step.as_secs_f64();
        let before = self.ee.position_m;
        let twist = if command.twist.is_finite() {
            command.twist
        } else {
            goalfilter_core::Twist::ZERO
        };
        let v = clamp_norm(twist.linear_m_per_s, self.cfg.max_speed_m_per_s);
        let w = clamp_norm(twist.angular_rad_per_s, self.cfg.max_angular_rad_per_s);
        self.ee.position_m = self.scene.workspace.clamp(&(self.ee.position_m + v * dt_s));
        self.ee.orientation = UnitQuaternion::from_scaled_axis(w * dt_s) * self.ee.orientation;
        if command.gripper != self.gripper {
            self.gripper = command.gripper;
            match self.gripper {
                Gripper::Closed => effects::grasp(self),
                Gripper::Open => effects::release(self),
            }
        }
        if let Held::Handle { index } = self.held {
            effects::drive_joint(self, index);
        }
        self.follow_held();
        effects::push(self, before);
        effects::press(self);
        effects::pour(self, dt_s);
        effects::wipe(self, before);
        self.steps += 1;
    }

    /// Moves a carried object with the end effector.
    fn follow_held(&mut self) {
        if let Held::Object {
            index,
            ee_from_object,
            ..
        } = self.held
        {
            self.objects[index].world_from_object = self.ee.compose(&ee_from_object);
        }
    }

    /// World position of an articulated object's handle now.
    pub fn handle_position_m(&self, index: usize) -> Option<Vector3<f64>> {
        let joint = self.scene.objects.get(index)?.joint.as_ref()?;
        let runtime = &self.objects[index];
        Some(
            runtime
                .world_from_object
                .transform_point_m(&joint.handle_at(runtime.joint_value)),
        )
    }
}

pub(crate) fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max { v * (max / n) } else { v }
}

impl Robot for World {
    fn state(&self) -> RobotState {
        RobotState {
            world_from_ee: self.ee,
            gripper: self.gripper,
        }
    }

    /// Holds `command` for `dt`, in whole fixed steps (a remainder carries to the next call).
    /// The simulator's link never fails.
    fn command(&mut self, command: &RobotCommand, dt: Duration) -> goalfilter_core::Result<()> {
        self.command = *command;
        self.pending += dt;
        while self.pending >= self.cfg.step {
            self.pending -= self.cfg.step;
            let command = self.command;
            self.step(&command);
        }
        Ok(())
    }
}

impl SceneSource for World {
    /// The robot, every object's pose with its model from the scene (kind, size, affordances,
    /// joint at its current value) and what is held, as a robot's perception would report them,
    /// all seen at `now`.
    fn perceive(&self, now: Duration, out: &mut PerceivedState) {
        out.robot = self.state();
        out.robot_seen_at = now;
        out.objects.truncate(self.objects.len());
        for (k, (object, runtime)) in self.scene.objects.iter().zip(&self.objects).enumerate() {
            let state = object.perceived(runtime.world_from_object, Some(runtime.joint_value), now);
            match out.objects.get_mut(k) {
                Some(slot) => *slot = state,
                None => out.objects.push(state),
            }
        }
        let held = match self.held {
            Held::Object { index, .. } => self.scene.objects.get(index).map(|o| &o.id),
            _ => None,
        };
        if out.held.as_ref() != held {
            out.held = held.cloned();
        }
        let handle = match self.held {
            Held::Handle { index } => self.scene.objects.get(index).map(|o| &o.id),
            _ => None,
        };
        if out.handle_held.as_ref() != handle {
            out.handle_held = handle.cloned();
        }
    }
}
