//! The kinematic simulator as a ROS 2 robot (`goalfilter sim-node`): it takes MoveIt Servo's
//! twist commands and the gripper's action goals, steps the [`World`], and publishes `/tf` for
//! the end effector and every object and `/joint_states` for the articulated ones, as an arm's
//! drivers and a marker detector would (or, with [`SimNodeConfig::publish_objects`] off, the
//! end effector only, leaving the objects to a camera). A lab can drive it with goalfilter or
//! its own nodes.
//!
//! A twist older than [`SimNodeConfig::command_timeout`] is taken as zero, as MoveIt Servo
//! halts on stale commands (`incoming_command_timeout`, 0.1 s by default). The gripper moves at
//! once; a goal's result (`get_result`) says where its fingers stopped: on the object the
//! simulator has it grasp (stalled, at the object's width) or at the goal's width.

use std::time::Duration;

use goalfilter_core::{Gripper, RobotCommand, Twist};
use goalfilter_sim::{Held, World};

use crate::error::Result;
use crate::msgs::{
    GetResultRequest, GetResultResponse, GoalId, GripperResult, Header, JointState,
    SendGoalRequest, SendGoalResponse, TfMessage, Time, TransformStamped, TwistStamped,
    goal_status,
};
use crate::node::{Node, Publisher, ServiceServer, Subscription};
use crate::topics::{Topics, pose, twist_of};

/// How the simulated robot behaves on the wire.
#[derive(Debug, Clone, PartialEq)]
pub struct SimNodeConfig {
    /// Names.
    pub topics: Topics,
    /// A twist older than this is taken as zero. Default 0.1 s (MoveIt Servo's).
    pub command_timeout: Duration,
    /// Publish the objects' poses on `/tf` and their joints on `/joint_states`, as a marker
    /// detector would. Off, only the end effector goes out, as from a real arm's driver, and
    /// the objects are for a camera to find. Default on.
    pub publish_objects: bool,
}

impl Default for SimNodeConfig {
    fn default() -> Self {
        Self {
            topics: Topics::default(),
            command_timeout: Duration::from_millis(100),
            publish_objects: true,
        }
    }
}

/// Counts of what the node did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SimNodeStats {
    /// Steps taken.
    pub steps: u64,
    /// Twists received.
    pub twists: u64,
    /// Twists refused (non-finite numbers).
    pub bad_twists: u64,
    /// Gripper goals received.
    pub gripper_goals: u64,
    /// Steps at which the last twist had gone stale and the arm stood still.
    pub stale_steps: u64,
}

/// How many goals' ids the node remembers for their results.
const RECENT_GOALS: usize = 16;

/// How wide a handle is between the fingers, m.
const HANDLE_WIDTH_M: f64 = 0.02;

/// The simulator on the wire.
pub struct SimNode {
    world: World,
    cfg: SimNodeConfig,
    twists: Subscription<TwistStamped>,
    goals: ServiceServer<SendGoalRequest>,
    results: ServiceServer<GetResultRequest>,
    /// The newest goals' ids and states, newest last.
    recent_goals: std::collections::VecDeque<(GoalId, Gripper)>,
    tf: Publisher<TfMessage>,
    joints: Publisher<JointState>,
    tf_msg: TfMessage,
    joint_msg: JointState,
    /// The last twist and the world time it arrived.
    last: Option<(Twist, Duration)>,
    gripper: Gripper,
    /// What it did.
    pub stats: SimNodeStats,
    _node: Node,
}

impl std::fmt::Debug for SimNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimNode")
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl SimNode {
    /// `world` on `node`'s session.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn new(world: World, mut node: Node, cfg: SimNodeConfig) -> Result<Self> {
        let t = &cfg.topics;
        let twists = node.subscription(&t.twist, 10)?;
        let goals = node.service_server(
            &t.send_goal_service(),
            "control_msgs/action/GripperCommand_SendGoal",
            10,
        )?;
        let results = node.service_server(
            &t.get_result_service(),
            "control_msgs/action/GripperCommand_GetResult",
            10,
        )?;
        let tf = node.publisher(&t.tf, 100)?;
        let joints = node.publisher(&t.joint_states, 10)?;
        let gripper = world.gripper();
        Ok(Self {
            world,
            twists,
            goals,
            results,
            recent_goals: std::collections::VecDeque::with_capacity(RECENT_GOALS),
            tf,
            joints,
            tf_msg: TfMessage::default(),
            joint_msg: JointState::default(),
            last: None,
            gripper,
            stats: SimNodeStats::default(),
            cfg,
            _node: node,
        })
    }

    /// The world it simulates.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// One step of the world (its configured step): the newest twist and every gripper goal
    /// in, then the state out, stamped `now_unix_ns`.
    ///
    /// # Errors
    /// [`crate::Ros2Error::Zenoh`] when the session is closed.
    pub fn step(&mut self, now_unix_ns: i64) -> Result<()> {
        let now = self.world.time();
        if let Some(msg) = self.twists.latest() {
            self.stats.twists += 1;
            match twist_of(&msg.linear, &msg.angular) {
                Some(t) => self.last = Some((t, now)),
                None => self.stats.bad_twists += 1,
            }
        }
        while let Some(request) = self.goals.take() {
            self.stats.gripper_goals += 1;
            self.gripper = self.cfg.topics.gripper_of(&request.request.command);
            if self.recent_goals.len() == RECENT_GOALS {
                self.recent_goals.pop_front();
            }
            self.recent_goals
                .push_back((request.request.goal_id, self.gripper));
            let answer = SendGoalResponse {
                accepted: true,
                stamp: Time::from_unix_ns(now_unix_ns),
            };
            self.goals.reply(request, &answer)?;
        }
        let twist = match self.last {
            Some((t, at)) if now.saturating_sub(at) <= self.cfg.command_timeout => t,
            Some(_) => {
                self.stats.stale_steps += 1;
                Twist::ZERO
            }
            None => Twist::ZERO,
        };
        self.world.step(&RobotCommand {
            twist,
            gripper: self.gripper,
        });
        self.stats.steps += 1;
        self.answer_results()?;
        self.publish(now_unix_ns)
    }

    /// Answers every request for a goal's result, the world having stepped with the goal.
    fn answer_results(&mut self) -> Result<()> {
        while let Some(request) = self.results.take() {
            let id = request.request.goal_id;
            let newest = self.recent_goals.back().is_some_and(|(g, _)| *g == id);
            let answer = match self.recent_goals.iter().find(|(g, _)| *g == id) {
                None => GetResultResponse {
                    status: goal_status::UNKNOWN,
                    result: GripperResult::default(),
                },
                Some((_, state)) => GetResultResponse {
                    // A goal a newer one replaced was given up.
                    status: if newest {
                        goal_status::SUCCEEDED
                    } else {
                        goal_status::ABORTED
                    },
                    result: self.fingers(*state),
                },
            };
            self.results.reply(request, &answer)?;
        }
        Ok(())
    }

    /// Where the fingers are after a goal for `state`: closed on what the world has grasped
    /// (stalled at its narrower side), or at the goal's width.
    fn fingers(&self, state: Gripper) -> GripperResult {
        let t = &self.cfg.topics;
        let grasped = match self.world.held() {
            Held::Object { index, .. } => self
                .world
                .scene()
                .objects
                .get(index)
                .map(|o| o.size_m.x.min(o.size_m.y).min(t.open_width_m)),
            // A handle is narrower than the fingers' travel: they stop on it.
            Held::Handle { .. } => Some(t.closed_width_m + HANDLE_WIDTH_M),
            Held::Nothing => None,
        };
        match (state, grasped) {
            (Gripper::Closed, Some(width_m)) => GripperResult {
                position: width_m,
                effort: t.max_effort_n,
                stalled: true,
                reached_goal: false,
            },
            _ => GripperResult {
                position: t.gripper_command(state).position,
                effort: 0.0,
                stalled: false,
                reached_goal: true,
            },
        }
    }

    fn publish(&mut self, now_unix_ns: i64) -> Result<()> {
        let t = &self.cfg.topics;
        let header = Header {
            stamp: Time::from_unix_ns(now_unix_ns),
            frame_id: t.base_frame.clone(),
        };
        let objects = if self.cfg.publish_objects {
            self.world.objects()
        } else {
            &[]
        };
        let frames = std::iter::once((t.ee_frame.as_str(), self.world.world_from_ee())).chain(
            self.world
                .scene()
                .objects
                .iter()
                .zip(objects)
                .map(|(o, r)| (o.id.as_str(), r.world_from_object)),
        );
        self.tf_msg.transforms.clear();
        for (child, p) in frames {
            self.tf_msg.transforms.push(TransformStamped {
                header: header.clone(),
                child_frame_id: child.to_owned(),
                transform: pose(&p),
            });
        }
        self.tf.publish(&self.tf_msg, now_unix_ns)?;
        if !self.cfg.publish_objects {
            return Ok(());
        }
        self.joint_msg.header = header;
        self.joint_msg.name.clear();
        self.joint_msg.position.clear();
        for (o, r) in self.world.scene().objects.iter().zip(self.world.objects()) {
            if o.joint.is_some() {
                self.joint_msg.name.push(o.id.as_str().to_owned());
                self.joint_msg.position.push(r.joint_value);
            }
        }
        self.joints.publish(&self.joint_msg, now_unix_ns)
    }
}
