//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong in `goalfilter-sim`: files that do not parse or do not make sense,
/// and names that are not known.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A scene or scenario file is not valid TOML for its schema (syntax, unknown or missing
    /// field, wrong type).
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file as named by the caller (a path, or `builtin:NAME`).
        file: String,
        /// 1-based line of the problem.
        line: usize,
        /// 1-based column of the problem.
        column: usize,
        /// What the parser said.
        message: String,
    },
    /// A field parses but its value does not make sense.
    #[error("{file}:{line}: {field}: {problem}")]
    Invalid {
        /// The file as named by the caller.
        file: String,
        /// 1-based line of the table that holds the field.
        line: usize,
        /// The field's path, e.g. `objects[2] (oven).joint.limits`.
        field: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A scripted operator could not carry out a goal.
    #[error("script for {goal}: {reason}")]
    Script {
        /// The goal.
        goal: String,
        /// What went wrong.
        reason: String,
    },
    /// Several problems of meaning in one file, each a [`SimError::Invalid`], in the file's
    /// order (one problem alone comes as itself).
    #[error("{} problems in {file}:\n{}", problems.len(), problems.iter().map(|p| format!("  {p}")).collect::<Vec<_>>().join("\n"))]
    Problems {
        /// The file.
        file: String,
        /// Every problem found.
        problems: Vec<SimError>,
    },
    /// No built-in scene or scenario has this name.
    #[error("no built-in scene named {name:?} (built-in: {known})")]
    UnknownScene {
        /// The name asked for.
        name: String,
        /// The names there are, comma-separated.
        known: String,
    },
}

/// Shorthand for results in this crate.
pub type Result<T, E = SimError> = std::result::Result<T, E>;
