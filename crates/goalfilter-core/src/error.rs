//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong in `goalfilter-core`.
///
/// The tick itself never returns an error: bad numbers there become a [`crate::Fault`] in the
/// command. Errors are for what a caller builds: goals parsed from text, configurations, plans.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A goal's text is not `ACTION(OBJECT)` or `ACTION(OBJECT, TARGET)`.
    #[error(
        "cannot read goal {input:?}: {reason} (expected ACTION(OBJECT) or ACTION(OBJECT, TARGET))"
    )]
    GoalSyntax {
        /// The text as given.
        input: String,
        /// What was wrong with it.
        reason: &'static str,
    },
    /// A configuration field holds a value outside its range.
    #[error("config field `{field}` = {value}: expected {expected}")]
    Config {
        /// Dotted path of the field, e.g. `observation.weight_cap`.
        field: &'static str,
        /// The offending value, printed.
        value: String,
        /// What the field accepts.
        expected: &'static str,
    },
    /// A canonicaliser refused a proposed goal.
    #[error("goal {goal} rejected: {reason}")]
    Rejected {
        /// The goal as proposed (after parsing).
        goal: String,
        /// Why it was refused, e.g. "unknown verb".
        reason: String,
    },
    /// An error read back from a session record, as it was displayed when it happened.
    #[error("{0}")]
    Recorded(String),
    /// A transition backend failed: unreachable, timed out, refused or talking nonsense.
    #[error("{backend}: {message}")]
    Backend {
        /// Which backend, e.g. "llm".
        backend: &'static str,
        /// What went wrong.
        message: String,
    },
    /// A plan, goal set or trajectory is malformed.
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// What was being built, e.g. "plan" or "goal set".
        what: &'static str,
        /// Why it is invalid.
        reason: String,
    },
}

/// Shorthand for results in this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
