//! The evaluation's one error type.

use std::path::PathBuf;

/// What can go wrong in a study.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A scene or scenario file is wrong (the message names the file, line and field).
    #[error(transparent)]
    Scene(#[from] goalfilter_sim::SimError),
    /// A scenes directory is unusable as a whole.
    #[error("{dir}: {problem}")]
    ScenesDir {
        /// The directory.
        dir: PathBuf,
        /// What is wrong, and what was expected.
        problem: String,
    },
    /// The study's settings do not make sense.
    #[error("study settings: {field}: {problem}")]
    Settings {
        /// The setting.
        field: &'static str,
        /// What is wrong, and what was expected.
        problem: String,
    },
    /// A session could not be made or failed.
    #[error("trial {trial}: {source}")]
    Session {
        /// Which trial.
        trial: String,
        /// What failed.
        source: goalfilter_session::SessionError,
    },
    /// The skill library of a trial could not be made.
    #[error("trial {trial}: skill library: {source}")]
    Library {
        /// Which trial.
        trial: String,
        /// What failed.
        source: goalfilter_skills::SkillError,
    },
    /// Reading or writing a result file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A result file is not what a study writes.
    #[error("{path}: {problem}")]
    Results {
        /// The file.
        path: PathBuf,
        /// What is wrong, and what was expected.
        problem: String,
    },
    /// Drawing a plot.
    #[error("plot {path}: {problem}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// What failed.
        problem: String,
    },
}

/// The evaluation's result type.
pub type Result<T, E = EvalError> = std::result::Result<T, E>;
