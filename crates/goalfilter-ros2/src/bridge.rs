//! The bridge: a [`Workcell`] that is a ROS 2 arm. Commands go out as MoveIt Servo twists and
//! gripper action goals; the end effector's pose comes from `/tf` (or a pose topic), the
//! objects' poses from `/tf` frames named by their ids (what marker detectors publish), their
//! joints from `/joint_states`, and everything else about them — kinds, sizes, affordances,
//! joints' axes and limits — from the scene file.
//!
//! **Safety.** The session's safety layer stays the last word: the bridge stamps the pose with
//! when it arrived, so the layer stops the arm when it is too old. Beyond that, a command sent
//! with no pose for [`BridgeConfig::link_timeout`] is reported as failed (the link or the
//! arm's driver is gone), and dropping the bridge sends a zero twist.
//!
//! **What is held.** ROS says nothing of it, so the bridge judges as the simulator does: on
//! closing, the object whose surface, or the handle, is within `grasp_tolerance_m` of the end
//! effector is held until the gripper opens. The gripper action's result then has the last
//! word: fingers that closed to the closed width without stalling on anything hold nothing
//! ([`EMPTY_GRASP_GAP_M`]). A server that sends no results leaves the judgement on closing.

use std::cell::RefCell;
use std::collections::HashMap;
use std::time::{Duration, Instant};

use goalfilter_core::{
    Gripper, ObjectId, ObjectState, PerceivedState, Pose, Robot, RobotCommand, RobotState,
    SceneSource,
};
use goalfilter_session::Workcell;
use goalfilter_sim::Scene;

use crate::error::Result;
use crate::msgs::{Header, JointState, PoseStamped, TfMessage, Time, TwistStamped, goal_status};
use crate::node::{Node, Publisher, Subscription};
use crate::tf::TfBuffer;
use crate::topics::{Topics, pose_of, twist_msg};
use crate::unix_ns;

mod gripper;
use gripper::{GripperLink, Heard};

/// How the bridge behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// Names.
    pub topics: Topics,
    /// With no end-effector pose for this long, commands are reported as failed. Default
    /// 0.5 s.
    pub link_timeout: Duration,
    /// Until the first end-effector pose, commands are reported as failed only after this
    /// long: finding the arm (a router's answer, DDS discovery) takes longer than losing it.
    /// The safety layer stops the arm meanwhile all the same. Default 5 s.
    pub first_pose_timeout: Duration,
    /// How long a gripper goal may wait to be accepted. Default 1 s.
    pub gripper_timeout: Duration,
    /// How long an accepted goal's result may take (the fingers' travel). Default 3 s.
    pub gripper_result_timeout: Duration,
    /// Closing this near an object's surface or a handle holds it. Default 3 cm (the
    /// simulator's).
    pub grasp_tolerance_m: f64,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self {
            topics: Topics::default(),
            link_timeout: Duration::from_millis(500),
            first_pose_timeout: Duration::from_secs(5),
            gripper_timeout: Duration::from_secs(1),
            gripper_result_timeout: Duration::from_secs(3),
            grasp_tolerance_m: goalfilter_sim::SimConfig::default().grasp_tolerance_m,
        }
    }
}

/// What arrived so far.
#[derive(Debug, Default)]
struct Seen {
    tf: TfBuffer,
    /// The end effector's pose from a pose topic, and when it arrived.
    ee: Option<(Pose, Instant)>,
    /// Joint values by object id, and when they arrived.
    joints: HashMap<String, (f64, Instant)>,
    held: Option<ObjectId>,
    handle_held: Option<ObjectId>,
}

/// A ROS 2 arm behind `rmw_zenoh`.
pub struct Ros2Workcell {
    scene: Scene,
    cfg: BridgeConfig,
    twists: Publisher<TwistStamped>,
    gripper: GripperLink,
    tf: Subscription<TfMessage>,
    pose: Option<Subscription<PoseStamped>>,
    joints: Subscription<JointState>,
    seen: RefCell<Seen>,
    /// The gripper state last sent.
    gripper_sent: Gripper,
    /// Failed gripper goals, and results that did not arrive, already reported.
    gripper_failures_told: (u64, u64),
    started: Instant,
    /// Counts of what went wrong, for the summary's messages.
    pub refused_goals: u64,
    node: Node,
}

impl std::fmt::Debug for Ros2Workcell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Workcell")
            .field("scene", &self.scene.name)
            .finish_non_exhaustive()
    }
}

fn stamp_now() -> Time {
    Time::from_unix_ns(unix_ns())
}

impl Ros2Workcell {
    /// The arm `scene` describes, reached through `node`.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn new(scene: Scene, mut node: Node, cfg: BridgeConfig) -> Result<Self> {
        let t = &cfg.topics;
        let twists = node.publisher(&t.twist, 10)?;
        let gripper = GripperLink::new(
            &mut node,
            t,
            (cfg.gripper_timeout, cfg.gripper_result_timeout),
        )?;
        let tf = node.subscription(&t.tf, 100)?;
        let pose = match &t.ee_pose {
            Some(topic) => Some(node.subscription(topic, 10)?),
            None => None,
        };
        let joints = node.subscription(&t.joint_states, 10)?;
        Ok(Self {
            scene,
            twists,
            gripper,
            tf,
            pose,
            joints,
            seen: RefCell::new(Seen::default()),
            gripper_sent: Gripper::Open,
            gripper_failures_told: (0, 0),
            started: Instant::now(),
            refused_goals: 0,
            cfg,
            node,
        })
    }

    /// Publishers of the belief's markers and JSON on its node.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn viz(&mut self) -> Result<crate::viz::Viz> {
        crate::viz::Viz::new(&mut self.node, &self.cfg.topics)
    }

    /// Whether its session reaches a router or a peer now.
    pub fn connected(&self) -> bool {
        self.node.connected()
    }

    /// Takes in everything that arrived.
    fn drain(&self) {
        let now = Instant::now();
        let mut seen = self.seen.borrow_mut();
        while let Some(msg) = self.tf.take() {
            seen.tf.insert(&msg, now);
        }
        if let Some(sub) = &self.pose
            && let Some(msg) = sub.latest()
            && let Some(p) = pose_of(&msg.pose)
        {
            seen.ee = Some((p, now));
        }
        while let Some(msg) = self.joints.take() {
            for (name, value) in msg.name.iter().zip(&msg.position) {
                if value.is_finite() {
                    seen.joints.insert(name.clone(), (*value, now));
                }
            }
        }
    }

    /// The end effector's pose and when it arrived.
    fn ee(&self) -> Option<(Pose, Instant)> {
        let seen = self.seen.borrow();
        if self.pose.is_some() {
            return seen.ee;
        }
        seen.tf
            .lookup(&self.cfg.topics.base_frame, &self.cfg.topics.ee_frame)
    }

    /// Sends `twist`, stamped now in the twist frame.
    fn send_twist(&mut self, twist: &goalfilter_core::Twist) -> Result<()> {
        let (linear, angular) = twist_msg(twist);
        let msg = TwistStamped {
            header: Header {
                stamp: stamp_now(),
                frame_id: self.cfg.topics.twist_frame.clone(),
            },
            linear,
            angular,
        };
        self.twists.publish(&msg, unix_ns())
    }
}

impl Drop for Ros2Workcell {
    fn drop(&mut self) {
        let _ = self.send_twist(&goalfilter_core::Twist::ZERO);
    }
}

fn backend(message: String) -> goalfilter_core::Error {
    goalfilter_core::Error::Backend {
        backend: "ros2",
        message,
    }
}

/// How far `point_m` is from `o`'s box.
fn distance_to_box_m(o: &ObjectState, point_m: &nalgebra::Vector3<f64>) -> f64 {
    let local = o.world_from_object.inverse().transform_point_m(point_m);
    let half = o.size_m / 2.0;
    let outside = local.abs() - half;
    outside.map(|c| c.max(0.0)).norm()
}

impl Ros2Workcell {
    /// Who the gripper holds once it closes at `ee_m`: an object within the tolerance of its
    /// surface, or else a handle within the tolerance.
    fn judge_grasp(&self, ee_m: &nalgebra::Vector3<f64>) {
        let mut state = PerceivedState::default();
        self.perceive(Duration::ZERO, &mut state);
        let tol = self.cfg.grasp_tolerance_m;
        let near = |o: &&ObjectState| distance_to_box_m(o, ee_m) <= tol;
        let handle = |o: &&ObjectState| {
            o.joint.is_some_and(|j| {
                (o.world_from_object.transform_point_m(&j.handle_m) - ee_m).norm() <= tol
            })
        };
        let mut seen = self.seen.borrow_mut();
        if let Some(o) = state.objects.iter().find(handle) {
            seen.handle_held = Some(o.id.clone());
        } else if let Some(o) = state
            .objects
            .iter()
            .filter(|o| o.joint.is_none() && o.affordances.graspable)
            .find(near)
        {
            seen.held = Some(o.id.clone());
        }
    }
}

impl Robot for Ros2Workcell {
    fn state(&self) -> RobotState {
        self.drain();
        RobotState {
            world_from_ee: self.ee().map_or(self.scene.home, |(p, _)| p),
            gripper: self.gripper_sent,
        }
    }

    fn command(&mut self, command: &RobotCommand, _dt: Duration) -> goalfilter_core::Result<()> {
        self.drain();
        self.send_twist(&command.twist)
            .map_err(|e| backend(e.to_string()))?;
        if command.gripper != self.gripper_sent {
            self.gripper_sent = command.gripper;
            match command.gripper {
                Gripper::Closed => {
                    let ee = self.ee().map_or(self.scene.home, |(p, _)| p).position_m;
                    self.judge_grasp(&ee);
                }
                Gripper::Open => {
                    let mut seen = self.seen.borrow_mut();
                    seen.held = None;
                    seen.handle_held = None;
                }
            }
            self.gripper
                .send(command.gripper, &self.cfg.topics)
                .map_err(|e| backend(e.to_string()))?;
        }
        self.hear_the_gripper()?;
        let t = &self.cfg.topics;
        let (age, limit, since) = match self.ee() {
            Some((_, at)) => (at.elapsed(), self.cfg.link_timeout, "for"),
            None => (
                self.started.elapsed(),
                self.cfg.first_pose_timeout,
                "yet, after",
            ),
        };
        if age > limit {
            return Err(backend(format!(
                "no end-effector pose ({} in {} on {}) {since} {:.1} s: is the arm's driver, or \
                 sim-node, running and reachable?",
                t.ee_frame,
                t.base_frame,
                t.ee_pose.as_deref().unwrap_or(&t.tf),
                age.as_secs_f64()
            )));
        }
        self.gripper_failures()
    }
}

/// Fingers that stopped within this of the closed width closed on nothing.
pub const EMPTY_GRASP_GAP_M: f64 = 0.005;

impl Ros2Workcell {
    /// Takes in the gripper's answers: a refused goal is a failure; a closing that ended with
    /// the fingers at the closed width, not stalled on anything, holds nothing, whatever was
    /// near the hand.
    fn hear_the_gripper(&mut self) -> goalfilter_core::Result<()> {
        while let Some(heard) = self.gripper.heard().map_err(|e| backend(e.to_string()))? {
            match heard {
                Heard::Refused => {
                    self.refused_goals += 1;
                    return Err(backend(format!(
                        "the gripper refused its goal on {}",
                        self.cfg.topics.gripper_action
                    )));
                }
                Heard::Ended(end) => {
                    let empty = !end.result.stalled
                        && end.result.position
                            <= self.cfg.topics.closed_width_m + EMPTY_GRASP_GAP_M;
                    let over = matches!(end.status, goal_status::SUCCEEDED | goal_status::ABORTED);
                    if self.gripper_sent == Gripper::Closed && over && empty {
                        let mut seen = self.seen.borrow_mut();
                        seen.held = None;
                        seen.handle_held = None;
                    }
                }
            }
        }
        Ok(())
    }

    /// Each failed gripper goal is reported once, with the first reason; results that do not
    /// arrive only once in all (what is held is then judged on closing alone).
    fn gripper_failures(&mut self) -> goalfilter_core::Result<()> {
        if let (n, Some(first)) = self.gripper.goal_failures()
            && n > self.gripper_failures_told.0
        {
            self.gripper_failures_told.0 = n;
            return Err(backend(format!("gripper: {first}")));
        }
        if let (n, Some(first)) = self.gripper.result_failures()
            && n > 0
            && self.gripper_failures_told.1 == 0
        {
            self.gripper_failures_told.1 = n;
            return Err(backend(format!(
                "gripper: its goals' results do not arrive ({first}); what is held is judged on \
                 closing alone"
            )));
        }
        Ok(())
    }
}

impl SceneSource for Ros2Workcell {
    fn perceive(&self, now: Duration, out: &mut PerceivedState) {
        self.drain();
        let seen_at = |at: Instant| now.saturating_sub(at.elapsed());
        if let Some((p, at)) = self.ee() {
            out.robot.world_from_ee = p;
            out.robot_seen_at = seen_at(at);
        } else {
            // Never seen: the home pose, as old as the session, so the safety layer stops.
            out.robot.world_from_ee = self.scene.home;
            out.robot_seen_at = Duration::ZERO;
        }
        out.robot.gripper = self.gripper_sent;
        let seen = self.seen.borrow();
        out.objects.clear();
        for o in &self.scene.objects {
            let (world_from_object, at) =
                match seen.tf.lookup(&self.cfg.topics.base_frame, o.id.as_str()) {
                    Some((p, at)) => (p, seen_at(at)),
                    None => (o.world_from_object, Duration::ZERO),
                };
            let value = seen.joints.get(o.id.as_str()).map(|(v, _)| *v);
            out.objects.push(o.perceived(world_from_object, value, at));
        }
        out.held.clone_from(&seen.held);
        out.handle_held.clone_from(&seen.handle_held);
    }
}

impl Workcell for Ros2Workcell {
    fn scene(&self) -> &Scene {
        &self.scene
    }
}
