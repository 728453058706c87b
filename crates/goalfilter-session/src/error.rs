//! The crate's one error type.

use goalfilter_skills::SkillError;
use thiserror::Error;

/// What can stop a session.
#[derive(Debug, Error)]
pub enum SessionError {
    /// A setting is out of range.
    #[error("session configuration: {0}")]
    Config(String),
    /// The skill library failed (a failing skill is not an error).
    #[error(transparent)]
    Skills(#[from] SkillError),
}
