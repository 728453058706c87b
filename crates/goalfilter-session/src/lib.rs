//! goalfilter-session: the whole shared-autonomy loop around the core's tick — transitions on a
//! schedule, skills turned into plans, completion and rejection, corrections recorded and
//! written into the skill library, and the safety layer between the controller and the robot.
//!
//! **Main design decision:** time is an argument. [`Session::step`] takes the time of the step
//! and never reads a clock, so the same session runs paced by a real clock (the binary's
//! runtime) and in virtual time as fast as it computes (`demo --fast`, the evaluation).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod error;
pub mod from_sim;
pub mod inference;
pub mod judged_task;
pub mod run;
pub mod safety;
pub mod session;
pub mod skill_jobs;
pub mod workcell;

pub use error::SessionError;
pub use judged_task::JudgedTask;
pub use run::{CountingClock, Ending, Pacer, StepTiming, Summary, run, run_virtual};
pub use session::{
    GoalSource, Session, SessionConfig, SessionStats, StepReport, TransitionStats, Turns,
};
pub use workcell::{FakeWorkcell, Workcell};
pub mod setup;
pub use setup::{Condition, session, session_in, skill_work, virtual_session, virtual_session_in};
pub use skill_jobs::{
    InlineSkills, LearnRequest, PlanRequest, SkillAnswer, SkillJobs, SkillRefused, SkillWork,
    ThreadedSkills,
};
