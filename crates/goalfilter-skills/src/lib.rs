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
//! assert!(matches!(runaway, Err(SkillError::OperationBudget { .. })));
//! # Ok::<(), SkillError>(())
//! ```
//!
//! This crate grows with issue 5: today it holds the sandbox ([`sandbox`]) and the primitive API
//! with script → plan ([`api`]); the starter skills, the library and the skill writers follow.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod api;
pub mod error;
pub mod sandbox;

pub use api::{SkillJoint, SkillObject, SkillRunner, SkillScene};
pub use error::SkillError;
pub use sandbox::{Budget, Sandbox};
