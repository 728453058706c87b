//! goalfilter-llm: the transition model — what proposes the goal set the filter reasons over.
//!
//! Two backends of the core's `GoalProposer` seam: [`BuiltinProposer`], an offline commonsense
//! table sampled with a seed (the default: no server, no network), and (soon) an LLM proposer for
//! any OpenAI-compatible server. Both feed the core's bins and Good–Turing stop through
//! [`SceneCanonicaliser`], which maps wordings onto canonical goals over the scene's ids before
//! anything is counted.
//!
//! **Main design decision:** canonicalise first, ask an LLM last. Verb synonyms and object names
//! are resolved by table, which is exact, free and testable; only what the table cannot settle
//! would go to an LLM "same goal?" filter.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod builtin;
pub mod canon;

pub use builtin::{BuiltinConfig, BuiltinProposer};
pub use canon::SceneCanonicaliser;
