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
    #[error("{path}: {}", bounded_lines(.message))]
    Parse {
        /// File.
        path: PathBuf,
        /// What the parser said (with line and key where it knows them).
        message: String,
    },
    /// A key's value is out of its physical range.
    #[error("{path}: key `{}` = {}: {}", shown(.key), shown(.value), bounded_lines(.reason))]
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
    #[error("{}: {}", shown(.flag), bounded_lines(.message))]
    Flag {
        /// The flag as given (`--set duration=5`).
        flag: String,
        /// What is wrong and what is there instead.
        message: String,
    },
    /// An element of a structured file (e.g. a URDF joint's axis) with a bad value or a
    /// dangling name.
    #[error("{path}: {} = {}: {}", bounded_lines(.element), shown(.value), bounded_lines(.reason))]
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
///
/// A file that is clearly not text is refused without showing any of it (it may be an
/// unrelated file given by mistake): bytes that are not UTF-8, or a NUL byte.
pub fn read_text(path: &std::path::Path) -> Result<String, InputError> {
    let bytes = read_bytes(path)?;
    let not_text = |what: String| InputError::Parse {
        path: path.to_path_buf(),
        message: format!(
            "not a text file ({what}): a binary file, or text in another encoding (save it as UTF-8)?"
        ),
    };
    if let Some(i) = bytes.iter().position(|&b| b == 0) {
        return Err(not_text(format!("a NUL byte at offset {i}")));
    }
    String::from_utf8(bytes).map_err(|e| {
        not_text(format!(
            "not UTF-8: invalid byte at offset {}",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// The UTF-8 byte-order mark (U+FEFF encoded: EF BB BF), which some editors write at the
/// start of a text file.
pub const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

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
///
/// A UTF-8 byte-order mark at the start ([`UTF8_BOM`], invisible in an editor) is dropped:
/// every input vsasim reads is text or starts with a text header (TOML, CSV, road points,
/// URDF, `.tir`, OpenCRG), where it means nothing, so every reader accepts it alike.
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
    if bytes.starts_with(UTF8_BOM) {
        bytes.drain(..UTF8_BOM.len());
    }
    Ok(bytes)
}

/// Open an input file for streaming, e.g. a CSV read row by row: the checks of
/// [`read_bytes_limited`], and a reader that fails (an I/O error naming the limit) once
/// more than `limit` bytes are read, or a line is longer than [`MAX_INPUT_LINE_BYTES`]
/// (so that a row reader's buffer stays bounded too). A leading UTF-8 byte-order mark is
/// skipped, as [`read_bytes_limited`] drops it.
pub fn open_stream(path: &std::path::Path, limit: u64) -> Result<BoundedReader, InputError> {
    use std::io::{Read, Seek};
    let mut inner = open_regular(path, limit)?;
    let io = |cause| InputError::Io {
        path: path.to_path_buf(),
        cause,
    };
    let mut head = Vec::with_capacity(UTF8_BOM.len());
    (&mut inner)
        .take(UTF8_BOM.len() as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    let skip = if head == UTF8_BOM { head.len() } else { 0 };
    inner
        .seek(std::io::SeekFrom::Start(skip as u64))
        .map_err(io)?;
    Ok(BoundedReader {
        inner,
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
        #[cfg(unix)]
        let pipe = std::os::unix::fs::FileTypeExt::is_fifo(&t);
        #[cfg(not(unix))]
        let pipe = false;
        InputError::BadElement {
            path: path.to_path_buf(),
            element: "file".into(),
            value: what.into(),
            reason: if pipe {
                "an input must be a regular file: a pipe (a FIFO, or the shell's `<(…)`, \
                 which gives /dev/fd/N) has no size to check before it is read and can be \
                 read only once, and some inputs are read twice; write it to a file first \
                 (`command > file`) and give that"
                    .into()
            } else {
                "an input must be a regular file (its size is checked before it is read)".into()
            },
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
        message: toml_message(text, &e),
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

/// Most characters of one line of an error message (a value, a key, an excerpt of the
/// input): a longer line is cut in the middle, so that a file given by mistake (a
/// single-line 400 kB file, a binary) is never echoed whole.
pub const MAX_ERROR_LINE_CHARS: usize = 240;

/// Most characters of the input line an error shows around the place it points at.
pub const MAX_EXCERPT_CHARS: usize = 120;

/// Is `c` a character that a reader of an error cannot see, or cannot tell from another:
/// a control character other than tab and line ends, a format character (the byte-order
/// mark U+FEFF, zero-width spaces and joiners, bidirectional marks, the soft hyphen) or a
/// space other than U+0020 (no-break, thin, ideographic, line and paragraph separators).
pub fn is_invisible(c: char) -> bool {
    matches!(c,
        '\u{0}'..='\u{8}' | '\u{b}' | '\u{c}' | '\u{e}'..='\u{1f}' | '\u{7f}'..='\u{a0}'
        | '\u{ad}' | '\u{34f}' | '\u{61c}' | '\u{1680}' | '\u{180e}'
        | '\u{2000}'..='\u{200f}' | '\u{2028}'..='\u{202f}' | '\u{205f}'..='\u{206f}'
        | '\u{3000}' | '\u{3164}' | '\u{fe00}'..='\u{fe0f}' | '\u{feff}' | '\u{fff9}'..='\u{fffb}')
}

/// The common name of an invisible character, for an error.
fn invisible_name(c: char) -> &'static str {
    match c {
        '\u{feff}' => {
            " (zero-width no-break space: a UTF-8 byte-order mark, EF BB BF, out of place)"
        }
        '\u{200b}' => " (zero-width space)",
        '\u{200c}' => " (zero-width non-joiner)",
        '\u{200d}' => " (zero-width joiner)",
        '\u{2060}' => " (word joiner)",
        '\u{a0}' => " (no-break space)",
        '\u{202f}' => " (narrow no-break space)",
        '\u{2009}' => " (thin space)",
        '\u{ad}' => " (soft hyphen)",
        '\u{200e}' => " (left-to-right mark)",
        '\u{200f}' => " (right-to-left mark)",
        '\r' => " (carriage return)",
        '\u{0}' => " (NUL)",
        _ => "",
    }
}

/// The first invisible character of `s` ([`is_invisible`]), named with its code point and
/// column (1-based, in characters): `invisible character U+FEFF (…) at column 1`.
pub fn invisible_note(s: &str) -> Option<String> {
    s.chars()
        .enumerate()
        .find(|(_, c)| is_invisible(*c))
        .map(|(i, c)| {
            format!(
                "invisible character U+{:04X}{} at column {}",
                c as u32,
                invisible_name(c),
                i + 1
            )
        })
}

/// The first invisible character ([`is_invisible`]) of a file's text, with its line and
/// column, for a parser's error that does not show the input (`invisible character U+FEFF
/// (…) at line 3, column 20`).
pub fn invisible_in_text(text: &str) -> Option<String> {
    text.lines().enumerate().find_map(|(i, line)| {
        invisible_note(line)
            .map(|n| n.replacen(" at column ", &format!(" at line {}, column ", i + 1), 1))
    })
}

/// `why` the text `s` is not a number, naming an invisible character in it ([`is_invisible`]:
/// a byte-order mark, a no-break space copied along with the digits), which the error
/// could not show otherwise.
pub fn not_a_number(s: &str, why: &str) -> String {
    match invisible_note(s) {
        Some(n) => format!("{why}: it holds an {n}"),
        None => why.to_string(),
    }
}

/// What a CSV table's error says of its header when a column is missing: the header as
/// it is (shown, see [`shown`]), and an invisible character in it, named.
pub fn header_note<'a>(columns: impl IntoIterator<Item = &'a str>) -> String {
    let h = columns.into_iter().collect::<Vec<_>>().join(",");
    format!(
        "; the header is `{}`{}",
        shown(&h),
        invisible_note(&h)
            .map(|n| format!(", with an {n}"))
            .unwrap_or_default()
    )
}

/// `s` as an error shows a value or key taken from the input: every invisible character
/// ([`is_invisible`], and tabs and line ends) written as `<U+FEFF>`, and at most
/// [`MAX_ERROR_LINE_CHARS`] characters (cut in the middle).
pub fn shown(s: &str) -> String {
    let visible: String = s
        .chars()
        .map(|c| {
            if is_invisible(c) || c.is_control() {
                format!("<U+{:04X}>", c as u32)
            } else {
                c.to_string()
            }
        })
        .collect();
    cut_middle(&visible, MAX_ERROR_LINE_CHARS)
}

/// Most characters of one line of a message or reason (vsasim's own words, which may
/// quote the input).
pub const MAX_MESSAGE_LINE_CHARS: usize = 2000;

/// A message made of lines (a parser's, with an excerpt of the input, or a reason that
/// quotes it): the line breaks kept, invisible characters written as `<U+…>`, every
/// quoted part (`"…"` or `` `…` ``) cut to [`MAX_EXCERPT_CHARS`] and each line to
/// [`MAX_MESSAGE_LINE_CHARS`] (both in the middle).
pub fn bounded_lines(s: &str) -> String {
    s.split('\n')
        .map(|line| {
            let mut out = String::new();
            let mut rest = line;
            // Quoted parts: from a quote to the next of the same kind.
            while let Some(i) = rest.find(['"', '`']) {
                let q = rest.as_bytes()[i] as char;
                let Some(j) = rest[i + 1..].find(q) else {
                    break;
                };
                out += &rest[..=i];
                out += &cut_middle(&rest[i + 1..i + 1 + j], MAX_EXCERPT_CHARS);
                out.push(q);
                rest = &rest[i + 2 + j..];
            }
            out += rest;
            let visible: String = out
                .chars()
                .map(|c| {
                    if c != '\t' && (is_invisible(c) || c.is_control()) {
                        format!("<U+{:04X}>", c as u32)
                    } else {
                        c.to_string()
                    }
                })
                .collect();
            cut_middle(&visible, MAX_MESSAGE_LINE_CHARS)
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `s` cut to at most about `max` characters by dropping its middle.
fn cut_middle(s: &str, max: usize) -> String {
    let n = s.chars().count();
    if n <= max {
        return s.to_string();
    }
    let keep = max.saturating_sub(30) / 2;
    let head: String = s.chars().take(keep).collect();
    let tail: String = s.chars().skip(n - keep).collect();
    format!("{head} … ({} characters left out) … {tail}", n - 2 * keep)
}

/// A TOML parser's error as vsasim shows it: the line, the column and the parser's
/// message, with at most [`MAX_EXCERPT_CHARS`] of the line around the column (invisible
/// characters written as `<U+…>` and named), never the whole line. When nothing before
/// the error was TOML (the first statement of the file fails), the line is not shown at
/// all: the file is most likely not the one meant (`/etc/passwd` given as a scenario),
/// and its contents do not belong in an error.
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim_end();
    let Some(span) = e.span() else {
        return message.to_string();
    };
    let at = span.start.min(text.len());
    let at = (0..=at)
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let line_no = text[..line_start].matches('\n').count() + 1;
    let line = text[line_start..line_end].trim_end_matches('\r');
    let column = text[line_start..at].chars().count() + 1;
    let first_statement = text[..line_start].lines().all(|l| {
        let t = l.trim();
        t.is_empty() || t.starts_with('#')
    });
    let invisible = invisible_note(line)
        .map(|n| format!(" (the line holds an {n})"))
        .unwrap_or_default();
    if first_statement && !line.trim_start().starts_with(['[', '#']) && !line.contains('=') {
        return format!(
            "TOML parse error at line {line_no}, column {column}: {message}{invisible} (the file does not begin as TOML: is it the file meant?)"
        );
    }
    // The excerpt: up to MAX_EXCERPT_CHARS characters of the line around the column.
    let chars: Vec<char> = line.chars().collect();
    let col0 = (column - 1).min(chars.len());
    let from = col0.saturating_sub(MAX_EXCERPT_CHARS / 2);
    let to = (from + MAX_EXCERPT_CHARS).min(chars.len());
    let from = to.saturating_sub(MAX_EXCERPT_CHARS).min(from);
    let mut excerpt = String::new();
    let mut caret = 0;
    if from > 0 {
        excerpt.push('…');
    }
    for (i, &c) in chars[from..to].iter().enumerate() {
        if from + i == col0 {
            caret = excerpt.chars().count();
        }
        if is_invisible(c) || c.is_control() {
            excerpt += &format!("<U+{:04X}>", c as u32);
        } else {
            excerpt.push(c);
        }
    }
    if col0 >= to {
        caret = excerpt.chars().count();
    }
    if to < chars.len() {
        excerpt.push('…');
    }
    let gutter = " ".repeat(line_no.to_string().len());
    format!(
        "TOML parse error at line {line_no}, column {column}{invisible}\n{gutter} |\n{line_no} | {excerpt}\n{gutter} | {}^\n{message}",
        " ".repeat(caret)
    )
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

#[cfg(test)]
mod text_tests {
    use super::*;

    /// A byte-order mark at the start is dropped by every reader (whole and streamed); a
    /// NUL byte or bytes that are not UTF-8 are refused without showing the file.
    #[test]
    fn a_bom_is_dropped_and_binary_files_are_named_not_shown() {
        use std::io::Read;
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.csv");
        std::fs::write(&p, b"\xEF\xBB\xBFx_m,y_m\n1,2\n").unwrap();
        assert_eq!(read_text(&p).unwrap(), "x_m,y_m\n1,2\n");
        assert_eq!(read_bytes(&p).unwrap(), b"x_m,y_m\n1,2\n");
        let mut s = String::new();
        open_stream(&p, 1 << 20)
            .unwrap()
            .read_to_string(&mut s)
            .unwrap();
        assert_eq!(s, "x_m,y_m\n1,2\n");
        // A file shorter than a BOM, and one that only starts like one, are read whole.
        std::fs::write(&p, b"\xEF\xBB").unwrap();
        let mut b = Vec::new();
        open_stream(&p, 10).unwrap().read_to_end(&mut b).unwrap();
        assert_eq!(b, b"\xEF\xBB");
        std::fs::write(&p, b"secret = 1\n\0\x01\x02").unwrap();
        let e = read_text(&p).unwrap_err().to_string();
        assert!(
            e.contains("NUL byte at offset 11") && !e.contains("secret"),
            "{e}"
        );
        std::fs::write(&p, b"secret = 1\n\xFF\xFE").unwrap();
        let e = read_text(&p).unwrap_err().to_string();
        assert!(e.contains("not UTF-8") && !e.contains("secret"), "{e}");
    }

    #[test]
    fn invisible_characters_are_named_with_their_column() {
        assert_eq!(invisible_note("12.5"), None);
        assert_eq!(invisible_note("Straße ü"), None);
        let n = invisible_note("\u{feff}1.5").unwrap();
        assert!(n.contains("U+FEFF") && n.contains("column 1"), "{n}");
        let n = invisible_note("1\u{a0}000").unwrap();
        assert!(n.contains("U+00A0") && n.contains("no-break space") && n.contains("column 2"));
        assert!(
            invisible_note("a\u{200b}")
                .unwrap()
                .contains("zero-width space")
        );
        assert_eq!(shown("\u{feff}1"), "<U+FEFF>1");
    }

    /// No line of an error holds more than a bounded excerpt of the input, however long
    /// the input's line or value.
    #[test]
    fn errors_show_bounded_excerpts() {
        let long = "a".repeat(400_000);
        let s = shown(&long);
        assert!(
            s.chars().count() <= MAX_ERROR_LINE_CHARS + 40,
            "{}",
            s.len()
        );
        assert!(s.contains("characters left out"));
        let m = bounded_lines(&format!("invalid type: string \"{long}\", expected f64"));
        assert!(
            m.chars().count() < 200 && m.ends_with("expected f64"),
            "{m}"
        );
        // A TOML syntax error on a 400 kB line: the excerpt around the column, the caret
        // under it.
        let text = format!("name = \"x\" {long}\n");
        let e = toml::from_str::<toml::Table>(&text).unwrap_err();
        let m = toml_message(&text, &e);
        assert!(m.len() < 600, "{} bytes: {}", m.len(), &m[..600]);
        let lines: Vec<&str> = m.lines().collect();
        assert!(lines[0].contains("line 1, column 12"), "{m}");
        let caret = lines[3].find('^').unwrap();
        assert_eq!(
            lines[2].chars().nth(caret),
            Some('a'),
            "the caret points at the column:\n{m}"
        );
        // Far along a line, the excerpt starts with an ellipsis and still points there.
        let text = format!("name = \"{}\" x\n", "b".repeat(1000));
        let e = toml::from_str::<toml::Table>(&text).unwrap_err();
        let m = toml_message(&text, &e);
        let lines: Vec<&str> = m.lines().collect();
        assert!(lines[2].contains('…'), "{m}");
        let caret = lines[3].find('^').unwrap();
        assert_eq!(lines[2].chars().nth(caret), Some('x'), "{m}");
        // A file that does not begin as TOML: where and why, but none of its text.
        let text = "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1::/:\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let m = toml_message(text, &e);
        assert!(
            m.contains("line 1") && m.contains("does not begin as TOML") && !m.contains("root"),
            "{m}"
        );
        // An invisible character on the line is named.
        let text = "a = 1\nb = \u{feff}2\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let m = toml_message(text, &e);
        assert!(m.contains("U+FEFF") && m.contains("line 2"), "{m}");
    }
}
