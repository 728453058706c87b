//! goalfilter-core: goal-oriented shared autonomy as a particle filter, with no I/O.
//!
//! A person drives a robot arm; the robot keeps a belief over semantic goals `ACTION(OBJECT)`
//! (the particles), re-weights them every tick by how well the human's smoothed input agrees with
//! each goal's assistive action, and blends a little of the most likely goal's action into the
//! human's command when it is confident. New goal sets come from a transition model (a backend
//! crate); this crate holds the machinery that turns its samples into a goal set: semantic bins,
//! the Good–Turing stop, the prior, merging.
//!
//! **Main design decision:** the core is a pure state machine. Time, randomness and the perceived
//! state are arguments; it reads no clock, touches no file or socket and spawns nothing
//! (`clippy.toml` beside this crate forbids those APIs). The [`Controller`] owns every buffer the
//! tick needs, sized when the goal set changes, so [`Controller::tick`] allocates nothing and
//! cannot panic on any float: bad numbers come back as a [`Fault`] in the [`Command`].
//!
//! ```
//! use std::time::Duration;
//! use goalfilter_core::{
//!     Belief, Config, Controller, Gripper, HumanInput, ObjectId, ObjectState, PerceivedState, Pose,
//!     Twist,
//! };
//!
//! let mut controller = Controller::new(Config::default())?;
//! let goals = ["open(oven)".parse()?, "wipe(plate)".parse()?];
//! controller.set_goal_set(&Belief::uniform(goals)?);
//! let object = |id, x, y, z| ObjectState::at(ObjectId::new(id), Pose::from_position_m(x, y, z));
//! let state = PerceivedState {
//!     objects: vec![object("oven", 0.6, 0.2, 0.3), object("plate", 0.3, -0.4, 0.05)],
//!     ..PerceivedState::default()
//! };
//! // One second at 100 Hz of the human pushing the stick toward the oven.
//! let mut command = None;
//! for k in 0..100u32 {
//!     let input = HumanInput {
//!         t: Duration::from_millis(10) * k,
//!         twist: Twist::linear(0.06, 0.02, 0.03),
//!         gripper: Gripper::Open,
//!     };
//!     command = Some(controller.tick(&input, &state));
//! }
//! let (map, weight) = controller.map().expect("two goals");
//! assert_eq!(controller.belief().goals()[map.0].to_string(), "open(oven)");
//! assert!(weight > 0.8);
//! assert_eq!(command.map(|c| c.alpha), Some(0.1), "the paper's α once confident");
//! # Ok::<(), goalfilter_core::Error>(())
//! ```
//!
//! Map of the crate: [`goal`] (ids and goals), [`geometry`] (poses, twists), [`input`]
//! (the human's input and its smoothing), [`belief`] and [`observation`] (the weight update),
//! [`arbitration`] (blending rules), [`plan`] (plans and the tracker that turns them into `a_R`),
//! [`transition`] (bins, coverage, prior, merge), [`proposer`] (the `GoalProposer` seam and the
//! transition loop), [`history`], [`facts`] (what a transition may know of the scene), [`seams`] (`Robot`, `SceneSource` and their fakes), [`device`] (`InputDevice`: where the human's input comes from, and `GroundTruth`: what a study knows of the person), [`compress`](mod@compress) (trajectories to
//! waypoints), [`controller`] (the tick), [`config`], [`alloc_counter`] (proof of no allocation),
//! [`workload`] (the synthetic workload that tests and benchmarks share).
#![deny(clippy::print_stdout, clippy::print_stderr, clippy::dbg_macro)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod alloc_counter;
pub mod arbitration;
pub mod belief;
pub mod compress;
pub mod config;
pub mod controller;
pub mod device;
pub mod error;
pub mod facts;
pub mod geometry;
pub mod goal;
pub mod history;
pub mod input;
pub mod judge;
mod lanes;
pub mod observation;
pub mod plan;
pub mod proposer;
pub mod seams;
pub mod serde_secs;
pub(crate) mod simd;
pub mod state;
mod tagged;
pub mod transition;
pub mod workload;

pub use arbitration::{Arbitration, Blend, Commitment};
pub use belief::{Belief, ParticleIndex};
pub use compress::{CompressionConfig, TrajectorySample, compress};
pub use config::Config;
pub use controller::{Command, Controller, Fault};
pub use device::{
    ControlByPhase, ControlPhase, DeviceView, GroundTruth, InputDevice, Participant,
    ScriptedInputs, Unknown,
};
pub use error::{Error, Result};
pub use geometry::{Pose, Twist};
pub use goal::{Action, Goal, ObjectId};
pub use history::{History, HistoryEvent};
pub use input::{Gripper, HumanInput, InputWindow};
pub use observation::{Alignment, CosineSubspace, ObservationConfig};
pub use plan::{Frame, Plan, PlanTracker, TrackerConfig, Waypoint};
pub use proposer::{
    GoalProposer, ProposalContext, ProposalFate, ScriptedProposer, TransitionOutcome,
    run_transition,
};
pub use seams::{FakeRobot, FixedScene, Robot, RobotCommand, SceneSource};
pub use state::{JointState, ObjectState, PerceivedState, RobotState};
pub use transition::{
    Canonicaliser, CoverageConfig, CoverageSampler, IdentityCanonicaliser, MapCanonicaliser,
    MergePolicy, Proposal, ProposedGoalSet, StopReason, Stopping,
};
