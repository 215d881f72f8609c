//! Errors of reading and validating a robot file.

use std::path::PathBuf;

/// A robot file that cannot be used, with the file, the field and the problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read at all.
    #[error("{path}: cannot read the robot file: {error}")]
    Read {
        /// The robot file.
        path: PathBuf,
        /// What the operating system said.
        error: std::io::Error,
    },
    /// The file is not TOML.
    #[error("{path}: not a valid TOML file: {message}")]
    Syntax {
        /// The robot file.
        path: PathBuf,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A field is missing, of the wrong type, out of range, or unknown.
    #[error("{path}: `{field}`: {problem}")]
    Field {
        /// The robot file.
        path: PathBuf,
        /// Dotted path of the field, e.g. `legs[3].cylinder.inertia` (legs count from 1, as actuators do).
        field: String,
        /// What is wrong and, where it helps, what to write instead.
        problem: String,
    },
}
