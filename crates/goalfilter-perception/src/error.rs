//! The crate's one error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything perception can refuse.
#[derive(Debug, Error)]
pub enum PerceptionError {
    /// An image file that cannot be read or decoded.
    #[error("{path}: {problem}")]
    Image {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// An image whose size the detector will not take.
    #[error("{what}: {width} × {height} pixels: expected {expected}")]
    ImageSize {
        /// Which image.
        what: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// What the detector takes.
        expected: &'static str,
    },
    /// A text file (the camera file) that cannot be read, parsed, or means nothing good.
    #[error("{file}:{}{field}: {problem}", line.map_or_else(|| " ".to_owned(), |l| format!("{l}: ")))]
    File {
        /// The file.
        file: String,
        /// Its line, where known (1-based).
        line: Option<usize>,
        /// The field, dotted (empty for the file as a whole).
        field: String,
        /// What is wrong, and what was expected.
        problem: String,
    },
    /// A camera's frame that cannot be made an image (too short, a broken JPEG).
    #[error("{what}: {problem}")]
    Frame {
        /// Which frame.
        what: String,
        /// What is wrong with it, and what was expected.
        problem: String,
    },
    /// A video device that cannot be opened, set up or read.
    #[error("{device}: {problem}")]
    Device {
        /// The device file.
        device: PathBuf,
        /// What went wrong, and what to do.
        problem: String,
    },
    /// The detector failed.
    #[error("the tag detector: {0}")]
    Detector(String),
}

/// Results of this crate.
pub type Result<T, E = PerceptionError> = std::result::Result<T, E>;
