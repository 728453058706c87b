//! The crate's one error type.

use std::time::Duration;

use thiserror::Error;

/// Everything that can go wrong with a skill.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SkillError {
    /// The script does not compile.
    #[error("skill {name}: does not compile: {message}")]
    Compile {
        /// The script's name (its label or file).
        name: String,
        /// What the compiler said.
        message: String,
    },
    /// The script raised an error, or touched something the sandbox does not offer.
    #[error("skill {name}: failed: {message}")]
    Runtime {
        /// The script's name.
        name: String,
        /// What went wrong.
        message: String,
    },
    /// The script called `decline(why)`: the goal is not one it plans for. Not a failure of
    /// the skill; the robot falls back to the straight line.
    #[error("skill {name}: declined: {reason}")]
    Declined {
        /// The script's name.
        name: String,
        /// Why, in the script's words.
        reason: String,
    },
    /// The script ran past its operation budget.
    #[error("skill {name}: stopped after {budget} operations (its budget)")]
    OperationBudget {
        /// The script's name.
        name: String,
        /// The budget, in interrupt checks.
        budget: u64,
    },
    /// The script ran past its time budget.
    #[error("skill {name}: stopped after {budget:?} (its time budget)")]
    TimeBudget {
        /// The script's name.
        name: String,
        /// The budget.
        budget: Duration,
    },
    /// The script asked for more memory than its budget.
    #[error("skill {name}: stopped at its memory budget of {budget_bytes} bytes")]
    MemoryBudget {
        /// The script's name.
        name: String,
        /// The budget.
        budget_bytes: usize,
    },
    /// The skill library file could not be opened, read or written.
    #[error("skill library {path}: {message}")]
    Library {
        /// The library file (or `:memory:`).
        path: String,
        /// What went wrong, and what was expected.
        message: String,
    },
    /// An import was refused; nothing was changed.
    #[error("import from {origin}: {message}; nothing was imported")]
    Import {
        /// Where the import came from (a file name).
        origin: String,
        /// The field or value that was wrong, and what was expected.
        message: String,
    },
    /// A skill writer could not produce a usable skill; the previous version stays.
    #[error("skill writer {writer} for {goal}: {message}")]
    Writer {
        /// The writer's name.
        writer: &'static str,
        /// The goal it wrote for.
        goal: String,
        /// What went wrong.
        message: String,
    },
    /// A demonstration could not be turned into waypoints.
    #[error("demonstration of {goal}: {message}")]
    Demonstration {
        /// The goal demonstrated.
        goal: String,
        /// What was wrong with it.
        message: String,
    },
    /// The sandbox itself could not be set up.
    #[error("the skill sandbox could not be set up: {0}")]
    Setup(String),
}
