//! goalfilter-skills: the skill library — generated code, run in a sandbox, that turns a goal
//! into a plan the core's tracker follows.
//!
//! **Main design decision:** skills are Luau scripts. Luau was built to run untrusted code: its
//! sandbox mode makes the standard library read-only, it has no file, process or network library,
//! and an interrupt callback plus a memory limit give every run an operation, time and memory
//! budget. We remove what remains of the outside world (`require`, `loadstring`, `getfenv`,
//! `setfenv`, `debug`, `os`, `print`) before any script runs. A script that fails or runs over a
//! budget yields an error value, never a hang or a crash.
//!
//! ```
//! use goalfilter_skills::{Budget, Sandbox, SkillError};
//!
//! let sandbox = Sandbox::new(Budget::default())?;
//! let source = "local s = 0 for i = 1, 10 do s = s + i end return s";
//! let sum: f64 = sandbox.run("sum", source, |lua, v| lua.unpack(v))?;
//! assert_eq!(sum, 55.0);
//! let runaway = sandbox.run("spin", "while true do end", |_, _| Ok(()));
//! // The operation budget stops it (or the time budget, on a busy machine).
//! assert!(matches!(
//!     runaway,
//!     Err(SkillError::OperationBudget { .. } | SkillError::TimeBudget { .. })
//! ));
//! # Ok::<(), SkillError>(())
//! ```
//!
//! Around the sandbox: the primitive API and script → plan ([`api`]); the versioned library in
//! one SQLite file ([`library`], [`exchange`] for JSON export/import, [`starter`] for the shipped
//! scripts); recording a goal episode into a demonstration ([`demonstration`]); and the
//! [`SkillWriter`] seam with the offline demonstration writer ([`synth`]), the language-model
//! writer ([`llm_writer`], through `goalfilter-llm`'s chat client) and [`learn`], which dry-runs
//! a written script before it may become a new version; [`SkillPlanner`] turns a goal
//! into a plan outside the tick (retrieve, run, record the run against the version).
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod api;
pub mod demonstration;
pub mod error;
pub mod exchange;
pub mod library;
pub mod llm_writer;
pub mod planner;
pub mod record;
pub mod sandbox;
pub mod starter;
pub mod synth;
pub mod writer;

pub use api::{API_REFERENCE, SkillJoint, SkillObject, SkillRunner, SkillScene};
pub use demonstration::{DemoWaypoint, Demonstration, EpisodeSample, Recorder, anchor_of};
pub use error::SkillError;
pub use exchange::{EXPORT_FORMAT, ExportedSkill, ImportReport, LibraryExport};
pub use library::{
    Match, NewVersion, Retrieved, SkillEvent, SkillLibrary, SkillSummary, object_kinds,
};
pub use llm_writer::LlmSkillWriter;
pub use planner::{PlanOutcome, SkillPlanner};
pub use record::{Provenance, RunStats, SkillKey, SkillVersion};
pub use sandbox::{Budget, Sandbox};
pub use starter::{STARTER_SKILLS, StarterSkill, load_starter_skills};
pub use synth::{DemonstrationWriter, DemonstrationWriterConfig, task_waypoints};
pub use writer::{FixedWriter, Previous, SkillWriter, WriteRequest, WrittenSkill, learn};
