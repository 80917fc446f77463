//! The error every input-file loader reports (damper, road, tyre, scenario, vehicle): the
//! file, and for a bad value the key or element, the value and why it is rejected.

use std::path::PathBuf;

/// An input file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be read.
    #[error("{path}: cannot read: {cause}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause (in the message, not repeated as an error source).
        cause: std::io::Error,
    },
    /// Not valid TOML/CSV/XML, or unknown, missing or mistyped keys.
    #[error("{path}: {message}")]
    Parse {
        /// File.
        path: PathBuf,
        /// What the parser said (with line and key where it knows them).
        message: String,
    },
    /// A key's value is out of its physical range.
    #[error("{path}: key `{key}` = {value}: {reason}")]
    Invalid {
        /// File.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// Offending value.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// An element of a structured file (e.g. a URDF joint's axis) with a bad value or a
    /// dangling name.
    #[error("{path}: {element} = {value}: {reason}")]
    BadElement {
        /// File.
        path: PathBuf,
        /// The element, named as a user finds it (e.g. ``joint `fl_strut` axis``).
        element: String,
        /// Offending value.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
}

/// Read a whole text file, naming it if that fails.
pub fn read_text(path: &std::path::Path) -> Result<String, InputError> {
    std::fs::read_to_string(path).map_err(|cause| InputError::Io {
        path: path.to_path_buf(),
        cause,
    })
}
