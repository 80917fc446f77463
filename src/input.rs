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

/// Read a whole text file (at most [`MAX_INPUT_FILE_BYTES`]), naming it if that fails.
pub fn read_text(path: &std::path::Path) -> Result<String, InputError> {
    check_size(path)?;
    std::fs::read_to_string(path).map_err(|cause| InputError::Io {
        path: path.to_path_buf(),
        cause,
    })
}

/// Parse a TOML input file into `T`, rejecting any NaN or infinite number anywhere in it
/// (TOML's `nan` and `inf` literals), with its dotted key: no loader needs to remember it.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    text: &str,
) -> Result<T, InputError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| InputError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().into(),
    })?;
    deserialize_table(path, table)
}

/// Deserialize a parsed TOML table into `T` after the non-finite check of [`parse_toml`].
pub fn deserialize_table<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    table: toml::Table,
) -> Result<T, InputError> {
    reject_non_finite(path, "", &toml::Value::Table(table.clone()))?;
    table
        .try_into()
        .map_err(|e: toml::de::Error| InputError::Parse {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().into(),
        })
}

fn reject_non_finite(path: &std::path::Path, key: &str, v: &toml::Value) -> Result<(), InputError> {
    let join = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match v {
        toml::Value::Float(f) if !f.is_finite() => Err(InputError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value: f.to_string(),
            reason: "must be a finite number".into(),
        }),
        toml::Value::Table(t) => {
            for (k, x) in t {
                reject_non_finite(path, &join(k), x)?;
            }
            Ok(())
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                reject_non_finite(path, &format!("{key}[{i}]"), x)?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Check that `value` of `key` lies in `[lo, hi]` (NaN fails), with `why` the physical
/// reason for the range.
pub fn check_range(
    path: &std::path::Path,
    key: &str,
    value: f64,
    lo: f64,
    hi: f64,
    why: &str,
) -> Result<f64, InputError> {
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(InputError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            value: value.to_string(),
            reason: format!("must lie in [{lo}, {hi}] ({why})"),
        })
    }
}

/// Input files larger than this are rejected before they are read, bytes (64 MiB: a CSV
/// road of a million rows is about 30 MB).
pub const MAX_INPUT_FILE_BYTES: u64 = 64 << 20;

/// The size check of [`read_text`].
fn check_size(path: &std::path::Path) -> Result<(), InputError> {
    if let Ok(m) = std::fs::metadata(path)
        && !m.is_file()
    {
        return Err(InputError::BadElement {
            path: path.to_path_buf(),
            element: "file".into(),
            value: if m.is_dir() {
                "a directory"
            } else {
                "a device, pipe or socket"
            }
            .into(),
            reason: "an input must be a regular file (its size is checked before it is read)"
                .into(),
        });
    }
    if let Ok(m) = std::fs::metadata(path)
        && m.len() > MAX_INPUT_FILE_BYTES
    {
        return Err(InputError::BadElement {
            path: path.to_path_buf(),
            element: "file size".into(),
            value: format!("{} bytes", m.len()),
            reason: format!(
                "larger than the {} MiB an input file may have (a road or table of this size is a mistake, or needs to be split into sections)",
                MAX_INPUT_FILE_BYTES >> 20
            ),
        });
    }
    Ok(())
}
