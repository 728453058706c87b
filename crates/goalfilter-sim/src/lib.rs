//! goalfilter-sim: a deterministic kinematic tabletop simulator to assist in.
//!
//! Scenes hold what a robot would perceive (objects with poses, sizes, affordances and one-joint
//! articulations); a [`World`] steps them at a fixed rate under an end-effector
//! twist and a gripper command, with grasping, doors and drawers driven through their handles,
//! and a few semantic effects (pouring, wiping, pressing, pushing) that household goals need.
//! Goal predicates say whether an `ACTION(OBJECT)` goal holds in a world state.
//!
//! **Main design decision:** kinematics, not physics. Every effect is a small explicit rule on
//! the state (attach within a tolerance, project onto a joint's degree of freedom, settle onto the
//! highest support below), so a step is a few microseconds, bit-for-bit deterministic, and every
//! rule can be tested against hand-worked numbers. Scenarios (what simulated users want) live in
//! their own module and types, and nothing that the system under test receives refers to them.
//! The simulated participant ([`SimulatedOperator`]) is the simulator's too: it looks at the
//! [`World`] through the core's `InputDevice` seam, as a person looks at the real scene, and
//! the session under test never sees it.
//!
//! ```
//! use goalfilter_core::{Gripper, Pose, RobotCommand, Twist};
//! use goalfilter_sim::{SimConfig, Truth, World, builtin_scene, evaluate};
//!
//! let mut world = World::new(builtin_scene("storage")?, SimConfig::default());
//! // Put the gripper on the light switch and push down 2 cm.
//! world.teleport_ee(Pose::from_position_m(0.30, -0.45, 0.04));
//! let down = RobotCommand { twist: Twist::linear(0.0, 0.0, -0.1), gripper: Gripper::Closed };
//! for _ in 0..40 {
//!     world.step(&down);
//! }
//! assert_eq!(evaluate(&world, &"press(light_switch)".parse()?), Truth::Holds);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod builtin;
mod carry_out;
pub mod describe;
mod effects;
pub mod error;
pub mod operator;
pub mod predicates;
pub mod scenario;
pub mod scene;
pub mod scene_file;
mod scene_markers;
pub mod script;
pub mod world;

pub use builtin::{BUILTINS, builtin_scenario, builtin_scene};
pub use describe::{describe, describe_of, facts, facts_of};
pub use error::{Result, SimError};
pub use operator::{OperatorConfig, SimulatedOperator};
pub use predicates::{Truth, Verb, evaluate};
pub use scenario::{Participant, Scenario, Task, parse_scenario, scene_name_of};
pub use scene::{
    Affordances, Joint, JointKind, Marker, MarkerId, ObjectKind, Scene, SceneObject, Shape,
    Workspace,
};
pub use scene_file::parse_scene;
pub use scene_markers::PoseFile;
pub use script::{ScriptedOperator, TraceStep, Travel};
pub use world::{Held, ObjectRuntime, SimConfig, Support, World};
