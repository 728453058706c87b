//! goalfilter-llm: the transition model — what proposes the goal set the filter reasons over.
//!
//! Two backends of the core's `GoalProposer` seam: [`BuiltinProposer`], an offline commonsense
//! table sampled with a seed (the default: no server, no network), and [`LlmProposer`] for any
//! OpenAI-compatible server. Both feed the core's bins and Good–Turing stop through
//! [`SceneCanonicaliser`], which maps wordings onto canonical goals over the scene's ids before
//! anything is counted.
//!
//! The same client writes skills: `goalfilter_skills::LlmSkillWriter` asks through a
//! [`ChatClient`] for a Luau script and dry-runs every answer in the sandbox before it is
//! accepted; the transition model does not carry the skill engine.
//!
//! **Main design decision:** canonicalise first, ask an LLM last. Verb synonyms and object names
//! are resolved by table, which is exact, free and testable; only what the table cannot settle
//! would go to an LLM "same goal?" filter.
//!
//! ```
//! use std::time::Duration;
//! use goalfilter_core::facts::{Affordances, JointKind, ObjectFacts, ObjectKind, SceneFacts};
//! use goalfilter_core::{Belief, CoverageConfig, History, ObjectId, ProposalContext, run_transition};
//! use goalfilter_llm::{BuiltinProposer, SceneCanonicaliser};
//!
//! let oven = ObjectFacts {
//!     id: ObjectId::new("oven"),
//!     label: "oven".into(),
//!     aliases: vec![],
//!     kind: ObjectKind::Articulated,
//!     affordances: Affordances { container: true, ..Affordances::default() },
//!     joint: Some((JointKind::Revolute, 0.0)), // closed
//!     relation: None,
//! };
//! let facts = SceneFacts { objects: vec![oven], held: None };
//! let (history, current) = (History::default(), Belief::default());
//! let context = ProposalContext {
//!     description: "There is an \"oven\" (id oven). Its door is closed.",
//!     facts: &facts,
//!     history: &history,
//!     current: &current,
//!     none_aligned: false,
//!     now: Duration::ZERO,
//!     seed: 1,
//! };
//! let outcome = run_transition(
//!     &mut BuiltinProposer::default(),
//!     &context,
//!     &CoverageConfig::default(),
//!     &SceneCanonicaliser::new(&facts),
//! );
//! let (map, _) = outcome.set.prior.map().expect("a goal set");
//! assert_eq!(outcome.set.prior.goals()[map.0].to_string(), "open(oven)");
//! ```
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod builtin;
pub mod canon;
pub mod chat;
pub mod client;
pub mod fake_server;
pub mod filter;
pub mod job;
pub mod parse;
pub mod prompt;

pub use builtin::{BuiltinConfig, BuiltinProposer};
pub use canon::SceneCanonicaliser;
pub use chat::{ChatClient, LlmConfig, StructuredOutput};
pub use client::LlmProposer;
pub use filter::LlmFilter;
pub use job::{
    Refused, ThreadedTransitions, TransitionAnswer, TransitionJobs, TransitionRequest,
    VirtualTransitions,
};
