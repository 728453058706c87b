//! goalfilter-eval: the paper's user study in simulation — a population of simulated
//! participants, the conditions it compares (each a configuration of the same session code),
//! trials in virtual time, the protocol, statistics, reports and plots (`goalfilter eval`).
//!
//! **Main design decision:** a trial is a pure function of its specification. Participant
//! parameters, the session's seed and the operator's noise all derive from the study seed and
//! the trial's coordinates (participant, scene, condition, repetition), never from the order in
//! which trials run, so trials can run in any order, in parallel or in shards, and give the same
//! rows.
//!
//! ## The participant model
//!
//! Each participant is a [`goalfilter_sim::SimulatedOperator`] with sampled parameters (see
//! [`ParticipantModel`] for the ranges). It follows its scenario's task list and carries each
//! goal out its own way — the simulator's scripted motions, travelled straight, compressed to
//! waypoints — never with the robot's skill code. It is
//! - a *noisy pilot* (Reddy et al. 2018; Schaff & Walter 2020): direction noise proportional to
//!   its speed, of a sampled size (precision);
//! - a *laggy pilot* (same sources): it acts on what it saw a sampled reaction time ago;
//! - of a sampled speed, with a smallest push it gives the stick, and pauses at a sampled rate;
//! - of a joystick style: free 3-D, or one axis at a time with a mode-switching cost;
//! - trusting to a sampled degree: it lets go of the stick now and then (often in the fine phase of
//!   a motion) and watches while the arm carries on its way, until its patience ends or the arm
//!   goes wrong (the behaviour the paper's control-time measure rewards);
//! - changing its mind at a sampled rate: it starts on the task's next goal instead of the one
//!   at hand, follows its own way there for a sampled while (up to where it would grasp or
//!   let go), then goes back. While it does, the next goal is its true goal (for the accuracy
//!   measure).
//!
//! Its commands are a noisy, delayed version of the direction to its next waypoint, which is
//! what the Boltzmann-rational user of Javdani et al. (2018) approximates with a soft-max over
//! actions by their cost-to-go; we do not sample actions from that distribution.
//!
//! Experience is modelled only through the ranges (an expert is faster, more precise and
//! quicker to react); participants do not learn or tire from trial to trial, so the order of
//! conditions (a Latin square, as in the paper) is recorded but changes nothing.
//!
//! ## The protocol
//!
//! A trial is one participant doing one task of a scene under one condition, from a fresh
//! world, in virtual time at 100 Hz, failed if not done within 90 s. In distribution every
//! trial starts from the starter skill library; a scene out of distribution starts from an empty
//! library, each participant does its tasks three times, and the library one participant
//! built under one condition is carried from task to task and repetition to repetition (a
//! temporary `SQLite` file per chain). The analysis follows the paper: participant means per
//! condition, repeated-measures ANOVA, Bonferroni-corrected paired t-tests.

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod error;
pub mod output;
pub mod plots;
pub mod population;
pub mod report;
pub mod runner;
pub mod stats;
pub mod study;
pub mod summary;
pub mod sweep;
pub mod trial;

pub use error::{EvalError, Result};
pub use output::{merge, read_run, write_report, write_run};
pub use population::{Participant, ParticipantModel, population};
pub use report::StudyInfo;
pub use runner::{StudyRun, run_study, trial_count};
pub use study::{Chain, Shard, StudyConfig, StudyScene, builtin_scenes, chains, load_scenes};
pub use summary::SummaryRow;
pub use trial::{BeliefSample, TrialRow, run_chain};
