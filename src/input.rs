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
    /// A command-line flag whose value names nothing the input has (a `--set` key the
    /// scenario does not take, a load case the vehicle does not define).
    #[error("{flag}: {message}")]
    Flag {
        /// The flag as given (`--set duration=5`).
        flag: String,
        /// What is wrong and what is there instead.
        message: String,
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

/// Read a whole text file (at most [`MAX_INPUT_FILE_BYTES`], see [`read_bytes`]), naming
/// it if that fails.
pub fn read_text(path: &std::path::Path) -> Result<String, InputError> {
    let bytes = read_bytes(path)?;
    String::from_utf8(bytes).map_err(|e| InputError::Parse {
        path: path.to_path_buf(),
        message: format!(
            "not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Read a whole input file of at most [`MAX_INPUT_FILE_BYTES`]: the one reader every
/// loader goes through (see [`read_bytes_limited`]).
pub fn read_bytes(path: &std::path::Path) -> Result<Vec<u8>, InputError> {
    read_bytes_limited(path, MAX_INPUT_FILE_BYTES)
}

/// Read a whole input file of at most `limit` bytes. Only a regular file is read (after
/// symbolic links): a directory, FIFO, socket or device (`/dev/zero`, a terminal) is
/// refused before anything is read, and the check is made on the opened file, which is
/// opened without blocking so that a FIFO put in its place cannot hang the open. The read
/// itself stops after `limit + 1` bytes, so a file whose size is not what its metadata
/// says (a growing file, `/proc`) cannot take more memory than that either.
pub fn read_bytes_limited(path: &std::path::Path, limit: u64) -> Result<Vec<u8>, InputError> {
    use std::io::Read;
    let f = open_regular(path, limit)?;
    let mut bytes = Vec::new();
    f.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|cause| InputError::Io {
            path: path.to_path_buf(),
            cause,
        })?;
    if bytes.len() as u64 > limit {
        return Err(too_large(path, format!("more than {limit} bytes"), limit));
    }
    Ok(bytes)
}

/// Open an input file for streaming, e.g. a CSV read row by row: the checks of
/// [`read_bytes_limited`], and a reader that fails (an I/O error naming the limit) once
/// more than `limit` bytes are read, or a line is longer than [`MAX_INPUT_LINE_BYTES`]
/// (so that a row reader's buffer stays bounded too).
pub fn open_stream(path: &std::path::Path, limit: u64) -> Result<BoundedReader, InputError> {
    Ok(BoundedReader {
        inner: open_regular(path, limit)?,
        left: limit,
        line: 0,
        path: path.to_path_buf(),
    })
}

/// Longest line a streamed input may have, bytes (1 MiB: a CSV row of a few hundred
/// columns is a few kB).
pub const MAX_INPUT_LINE_BYTES: usize = 1 << 20;

/// The reader of [`open_stream`].
#[derive(Debug)]
pub struct BoundedReader {
    inner: std::fs::File,
    left: u64,
    line: usize,
    path: std::path::PathBuf,
}

impl std::io::Read for BoundedReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // One byte beyond the limit is read to tell "exactly the limit" from "more".
        let want = buf
            .len()
            .min(usize::try_from(self.left + 1).unwrap_or(usize::MAX));
        let n = self.inner.read(&mut buf[..want])?;
        if n as u64 > self.left {
            return Err(std::io::Error::other(format!(
                "{}: more than the {} bytes an input file of this kind may have",
                self.path.display(),
                self.left
            )));
        }
        self.left -= n as u64;
        for &b in &buf[..n] {
            if b == b'\n' {
                self.line = 0;
            } else {
                self.line += 1;
                if self.line > MAX_INPUT_LINE_BYTES {
                    return Err(std::io::Error::other(format!(
                        "{}: a line longer than {} bytes (not a text table?)",
                        self.path.display(),
                        MAX_INPUT_LINE_BYTES
                    )));
                }
            }
        }
        Ok(n)
    }
}

fn too_large(path: &std::path::Path, value: String, limit: u64) -> InputError {
    InputError::BadElement {
        path: path.to_path_buf(),
        element: "file size".into(),
        value,
        reason: format!(
            "larger than the {} an input file of this kind may have (a road or table of this size is a mistake, or needs to be split into sections)",
            if limit.is_multiple_of(1 << 20) {
                format!("{} MiB", limit >> 20)
            } else {
                format!("{limit} bytes")
            }
        ),
    }
}

/// What a file that is neither regular nor a directory is, for an error.
pub fn special_file_kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        } else if t.is_char_device() || t.is_block_device() {
            return "a device";
        } else if t.is_socket() {
            return "a socket";
        }
    }
    let _ = t;
    "not a regular file"
}

/// Open `path` for reading if it is a regular file of at most `limit` bytes.
fn open_regular(path: &std::path::Path, limit: u64) -> Result<std::fs::File, InputError> {
    let not_regular = |m: &std::fs::Metadata| {
        let t = m.file_type();
        let what = if t.is_dir() {
            "a directory"
        } else {
            special_file_kind(&t)
        };
        InputError::BadElement {
            path: path.to_path_buf(),
            element: "file".into(),
            value: what.into(),
            reason: "an input must be a regular file (its size is checked before it is read)"
                .into(),
        }
    };
    let io = |cause| InputError::Io {
        path: path.to_path_buf(),
        cause,
    };
    // Checked before opening (opening a device can have effects) and again on the opened
    // file (it may have been replaced in between).
    let m = std::fs::metadata(path).map_err(io)?;
    if !m.is_file() {
        return Err(not_regular(&m));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32);
    }
    let f = options.open(path).map_err(io)?;
    let m = f.metadata().map_err(io)?;
    if !m.is_file() {
        return Err(not_regular(&m));
    }
    if m.len() > limit {
        return Err(too_large(path, format!("{} bytes", m.len()), limit));
    }
    Ok(f)
}

/// Deepest nesting of elements (XML) or tables and arrays (TOML) an input may have: the
/// deepest file vsasim reads nests 5 levels (a URDF's robot → link → visual → geometry →
/// mesh); parsers recurse, so a deeper file could overflow the stack.
pub const MAX_NESTING_DEPTH: usize = 64;

/// Refuse XML nested deeper than [`MAX_NESTING_DEPTH`] before it is parsed (the XML
/// parser recurses per element). Counts start and end tags, skipping comments, CDATA,
/// processing instructions, declarations and quoted attribute values.
pub fn check_xml_depth(path: &std::path::Path, text: &str) -> Result<(), InputError> {
    let b = text.as_bytes();
    let (mut i, mut depth, mut line) = (0usize, 0usize, 1usize);
    let skip_to = |from: usize, end: &str| {
        text[from..]
            .find(end)
            .map_or(b.len(), |k| from + k + end.len())
    };
    while i < b.len() {
        match b[i] {
            b'\n' => {
                line += 1;
                i += 1;
            }
            b'<' => {
                let rest = &text[i..];
                let next = if rest.starts_with("<!--") {
                    skip_to(i + 4, "-->")
                } else if rest.starts_with("<![CDATA[") {
                    skip_to(i + 9, "]]>")
                } else if rest.starts_with("<?") {
                    skip_to(i + 2, "?>")
                } else if rest.starts_with("<!") {
                    skip_to(i + 2, ">")
                } else if rest.starts_with("</") {
                    depth = depth.saturating_sub(1);
                    skip_to(i + 2, ">")
                } else {
                    // A start tag: to its `>` outside quotes; `/>` closes it at once.
                    let mut j = i + 1;
                    let mut quote = None;
                    while j < b.len() {
                        match (quote, b[j]) {
                            (None, q @ (b'"' | b'\'')) => quote = Some(q),
                            (Some(q), c) if c == q => quote = None,
                            (None, b'>') => break,
                            _ => {}
                        }
                        j += 1;
                    }
                    if !(j > i + 1 && b[j - 1] == b'/') {
                        depth += 1;
                        if depth > MAX_NESTING_DEPTH {
                            return Err(InputError::BadElement {
                                path: path.to_path_buf(),
                                element: format!("line {line}: element nesting"),
                                value: format!("more than {MAX_NESTING_DEPTH} levels"),
                                reason: "deeper than any input vsasim reads (a generated or broken file?)".into(),
                            });
                        }
                    }
                    j + 1
                };
                line += text[i..next.min(b.len())].matches('\n').count();
                i = next;
            }
            _ => i += 1,
        }
    }
    Ok(())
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

/// Most points (table rows, grid samples) one command computes and writes: 10⁷ (a CSV of
/// that many rows is about 0.5 GB, its rows in memory about 1 GB). A grid's size is the
/// product of its axes, so each axis alone is not the bound.
pub const MAX_OUTPUT_POINTS: f64 = 1e7;

/// Check a command's output size, `points` = the product of the axes its `flags` set
/// (e.g. `--positions × --velocities × --command`), against [`MAX_OUTPUT_POINTS`].
pub fn check_output_points(flags: &str, points: f64, what: &str) -> Result<(), InputError> {
    if points <= MAX_OUTPUT_POINTS {
        return Ok(());
    }
    Err(InputError::Flag {
        flag: flags.to_string(),
        message: format!(
            "{points:.4e} {what}: more than the {MAX_OUTPUT_POINTS:.0e} points one command computes and writes (the product of the axes counts, not each alone); give fewer values"
        ),
    })
}

/// Largest memory a lazily built input (an ISO 8608 surface's tiles and segments) may
/// hold, bytes.
pub const MAX_SURFACE_BYTES: f64 = 256e6;

/// Input files larger than this are rejected before they are read, bytes (64 MiB: a CSV
/// road of a million rows is about 30 MB).
pub const MAX_INPUT_FILE_BYTES: u64 = 64 << 20;

/// The candidate closest to `word` by edit distance (Damerau–Levenshtein: insertions,
/// deletions, substitutions, transpositions), or the one that `word` begins or is begun
/// by, when close enough to be a slip of the keyboard (at most a third of the word's
/// length, at least one edit; or the same word in other letter case): for "did you
/// mean …" in an error.
pub fn did_you_mean<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let w: Vec<char> = word.to_lowercase().chars().collect();
    let dist = |c: &str| {
        let c: Vec<char> = c.to_lowercase().chars().collect();
        let (n, m) = (w.len(), c.len());
        let mut d = vec![vec![0usize; m + 1]; n + 1];
        for (i, row) in d.iter_mut().enumerate() {
            row[0] = i;
        }
        for (j, v) in d[0].iter_mut().enumerate() {
            *v = j;
        }
        for i in 1..=n {
            for j in 1..=m {
                let cost = usize::from(w[i - 1] != c[j - 1]);
                let mut v = (d[i - 1][j] + 1)
                    .min(d[i][j - 1] + 1)
                    .min(d[i - 1][j - 1] + cost);
                if i > 1 && j > 1 && w[i - 1] == c[j - 2] && w[i - 2] == c[j - 1] {
                    v = v.min(d[i - 2][j - 2] + 1);
                }
                d[i][j] = v;
            }
        }
        d[n][m]
    };
    let lower = word.to_lowercase();
    let prefix = candidates.iter().copied().find(|c| {
        let c = c.to_lowercase();
        !lower.is_empty() && (c.starts_with(&lower) || lower.starts_with(&c)) && c != lower
    });
    let best = candidates
        .iter()
        .copied()
        .map(|c| (dist(c), c))
        .min_by_key(|(d, _)| *d)
        .filter(|(d, c)| *c != word && *d <= (w.len() / 3).max(1));
    best.map(|(_, c)| c).or(prefix)
}

#[cfg(test)]
mod did_you_mean_tests {
    use super::did_you_mean;

    #[test]
    fn suggests_slips_and_prefixes_and_nothing_far_off() {
        let keys = ["duration_s", "dt_s", "settle_s", "csv_rate_hz"];
        assert_eq!(did_you_mean("duration", &keys), Some("duration_s"));
        assert_eq!(did_you_mean("durtaion_s", &keys), Some("duration_s"));
        assert_eq!(did_you_mean("csv_rate", &keys), Some("csv_rate_hz"));
        assert_eq!(did_you_mean("banana", &keys), None);
        let cases = ["driver_only", "two_adults", "fully_laden"];
        assert_eq!(did_you_mean("full", &cases), Some("fully_laden"));
        assert_eq!(did_you_mean("fully_ladden", &cases), Some("fully_laden"));
        let dampers = ["vsa", "passive_soft", "passive_hard"];
        assert_eq!(did_you_mean("pasive_soft", &dampers), Some("passive_soft"));
        assert_eq!(did_you_mean("PASSIVE_HARD", &dampers), Some("passive_hard"));
        assert_eq!(did_you_mean("vsa", &dampers), None);
    }
}
