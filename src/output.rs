//! Output files written atomically.
//!
//! Every file a command writes goes first to a hidden sibling `.partial.PID.NAME` (the name's
//! extension kept, so that writers choosing a format by extension still work) and is
//! renamed into place only when it is complete: a reader never sees a half-written file
//! under its final name, and an interrupted command leaves only `.partial.*` files, which
//! the next command into the same directory removes. A run's `metrics.json` is renamed
//! last, after its time series and recording, so its presence means the run finished.
//! A command whose outputs belong together (a comparison's table and plots) writes them
//! inside [`commit_together`]: none is renamed into place unless all were written.
//!
//! An output directory is locked while a command writes into it ([`LOCK_NAME`], holding
//! the process id): a second command into the same directory is refused, a lock left by
//! a process that no longer runs is taken over.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// Prefix of a file being written.
pub const PARTIAL_PREFIX: &str = ".partial.";

/// The temporary sibling of `dest`.
pub fn partial_path(dest: &Path) -> PathBuf {
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // The process id keeps two commands writing into one directory from finishing each
    // other's files, the sequence number two threads of one process writing one output
    // (a sweep's workers building the same damper file).
    static SEQ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let seq = SEQ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    dest.with_file_name(format!(
        "{PARTIAL_PREFIX}{}-{seq}.{name}",
        std::process::id()
    ))
}

/// A file being written under its temporary name; [`Staged::commit`] renames it into
/// place, dropping it uncommitted removes it.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
    done: bool,
}

impl Staged {
    /// Stage `dest`: any earlier temporary of it is removed.
    pub fn new(dest: &Path) -> Self {
        let tmp = partial_path(dest);
        let _ = std::fs::remove_file(&tmp);
        Self {
            tmp,
            dest: dest.to_path_buf(),
            done: false,
        }
    }

    /// Where to write now.
    pub fn tmp_path(&self) -> &Path {
        &self.tmp
    }

    /// The final path.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Rename the finished file into place (inside [`commit_together`]: when all are
    /// written).
    pub fn commit(mut self) -> anyhow::Result<()> {
        let deferred = DEFERRED.with(|d| match d.borrow_mut().as_mut() {
            Some(list) => {
                list.push(Staged {
                    tmp: std::mem::take(&mut self.tmp),
                    dest: std::mem::take(&mut self.dest),
                    done: false,
                });
                true
            }
            None => false,
        });
        if deferred {
            self.done = true;
            return Ok(());
        }
        std::fs::rename(&self.tmp, &self.dest).with_context(|| {
            format!(
                "cannot move {} into place as {}",
                self.tmp.display(),
                self.dest.display()
            )
        })?;
        self.done = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

thread_local! {
    /// The files staged inside [`commit_together`] on this thread, to rename at its end.
    static DEFERRED: std::cell::RefCell<Option<Vec<Staged>>> = const { std::cell::RefCell::new(None) };
}

/// Run `write`, which writes outputs through this module on this thread, and rename them
/// into place only if it succeeds and only once all are written (in the order they were
/// committed); if it fails (a full disk half-way), none of them appears. Renames take
/// no space, so what was written completely is moved in completely.
pub fn commit_together<T>(write: impl FnOnce() -> anyhow::Result<T>) -> anyhow::Result<T> {
    let outer = DEFERRED.with(|d| d.borrow_mut().replace(Vec::new()));
    let r = write();
    let staged = DEFERRED.with(|d| std::mem::replace(&mut *d.borrow_mut(), outer));
    let v = r?;
    for s in staged.unwrap_or_default() {
        s.commit()?;
    }
    Ok(v)
}

/// Write `path` atomically with `write`, which writes the file at the path it is given.
/// A failure names `path` and its cause ([`write_error`]).
pub fn write_with<F>(path: &Path, write: F) -> anyhow::Result<()>
where
    F: FnOnce(&Path) -> anyhow::Result<()>,
{
    let staged = Staged::new(path);
    write(staged.tmp_path()).map_err(|e| write_error(path, &e))?;
    staged.commit()
}

/// The error of a failed write of the output `dest`: `cannot write DEST: CAUSE`, the cause
/// being the I/O error under the writer's own errors (a PNG encoder's, a CSV or Parquet
/// writer's) when there is one, and what it means where that is not plain: a full file
/// system (`No space left on device`, or no free block left where `dest` goes when the
/// writer's error hides its cause) names the directory whose file system is full.
pub fn write_error(dest: &Path, e: &anyhow::Error) -> anyhow::Error {
    let io = e
        .chain()
        .find_map(|c| c.downcast_ref::<std::io::Error>())
        .map(|io| (io.raw_os_error(), io.to_string()))
        .or_else(|| os_error_in(&format!("{e:?}")).map(|io| (io.raw_os_error(), io.to_string())));
    let dir = dest
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let full = |why: &str| {
        format!(
            " ({why}: the file system holding {} is full; free space there, or write elsewhere)",
            dir.display()
        )
    };
    match io {
        Some((code, text)) => anyhow::anyhow!(
            "cannot write {}: {text}{}",
            dest.display(),
            match code {
                Some(ENOSPC) => full("no space left"),
                Some(EDQUOT) => format!(
                    " (the disk quota of the file system holding {} is used up)",
                    dir.display()
                ),
                Some(EFBIG) => " (larger than this process or its file system may write: a file-size limit, `ulimit -f`)".into(),
                _ => String::new(),
            }
        ),
        None if no_space_left(dir) => anyhow::anyhow!(
            "cannot write {}: {e:#}{}",
            dest.display(),
            full("no free block is left")
        ),
        None => anyhow::anyhow!("cannot write {}: {e:#}", dest.display()),
    }
}

/// Linux error numbers [`write_error`] explains.
const EFBIG: i32 = 27;
const ENOSPC: i32 = 28;
const EDQUOT: i32 = 122;

/// An OS error a writer reports only in its text (the PNG encoder wraps the I/O error in
/// its own without a source): `Os { code: 28, … }` or `(os error 28)`.
fn os_error_in(text: &str) -> Option<std::io::Error> {
    let code = |after: &str| {
        text.split(after).nth(1).and_then(|rest| {
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            digits.parse::<i32>().ok()
        })
    };
    code("Os { code: ")
        .or_else(|| code("(os error "))
        .map(std::io::Error::from_raw_os_error)
}

/// Is no block left for an unprivileged writer on the file system holding `dir`?
fn no_space_left(dir: &Path) -> bool {
    #[cfg(unix)]
    {
        rustix::fs::statvfs(dir).is_ok_and(|st| st.f_blocks > 0 && st.f_bavail == 0)
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        false
    }
}

/// A writer of the output `dest` whose I/O errors name it ([`write_error`]'s message, the
/// error kind kept): for a file written in pieces outside [`write_with`] (a run's time
/// series, written as the run goes), whose errors would otherwise surface bare (`No space
/// left on device`) wherever a write happens to fail.
#[derive(Debug)]
pub struct NamedWriter<W> {
    inner: W,
    dest: PathBuf,
}

impl<W> NamedWriter<W> {
    /// Wrap `inner`, which writes the output `dest` (or its staged temporary).
    pub fn new(inner: W, dest: &Path) -> Self {
        Self {
            inner,
            dest: dest.to_path_buf(),
        }
    }

    fn name(&self, e: std::io::Error) -> std::io::Error {
        let kind = e.kind();
        let message = write_error(&self.dest, &anyhow::Error::from(e)).to_string();
        std::io::Error::new(kind, message)
    }
}

impl<W: std::io::Write> std::io::Write for NamedWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).map_err(|e| self.name(e))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().map_err(|e| self.name(e))
    }
}

/// Write `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    write_with(path, |p| {
        std::fs::write(p, bytes.as_ref()).map_err(anyhow::Error::from)
    })
}

/// Write `value` as pretty JSON to `path` atomically.
pub fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    write_bytes(path, serde_json::to_string_pretty(value)? + "\n")
}

/// An output directory, prepared for one command (locked until the last clone of it is
/// dropped).
#[derive(Debug, Clone)]
pub struct OutputDir {
    dir: PathBuf,
    _lock: Option<std::sync::Arc<DirLock>>,
}

/// The lock file in an output directory.
pub const LOCK_NAME: &str = ".vsasim.lock";

/// An output directory's lock, removed on drop.
#[derive(Debug)]
struct DirLock(PathBuf);

impl Drop for DirLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Is the process `pid` running? (Linux: its `/proc` entry; elsewhere a lock cannot be
/// told stale and is taken as held.)
fn process_runs(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Lock `dir` for this process: `None` if this process holds it already (a command that
/// prepares one directory twice).
fn lock(dir: &Path) -> anyhow::Result<Option<DirLock>> {
    use std::io::Write;
    let path = dir.join(LOCK_NAME);
    for _ in 0..3 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                f.write_all(format!("{}\n", std::process::id()).as_bytes())
                    .with_context(|| format!("cannot write the lock {}", path.display()))?;
                return Ok(Some(DirLock(path)));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let held = crate::input::read_text(&path)
                    .ok()
                    .and_then(|t| t.trim().parse::<u32>().ok());
                match held {
                    Some(pid) if pid == std::process::id() => return Ok(None),
                    Some(pid) if process_runs(pid) => anyhow::bail!(
                        "{}: another vsasim (process {pid}) is writing into this directory; wait for it, or use another --out (remove {} if that process is not vsasim)",
                        dir.display(),
                        path.display()
                    ),
                    // Left by a process that ended without removing it (or unreadable,
                    // half-written): taken over.
                    _ => {
                        let _ = std::fs::remove_file(&path);
                    }
                }
            }
            Err(e) => {
                return Err(e)
                    .with_context(|| format!("cannot create the lock {}", path.display()));
            }
        }
    }
    anyhow::bail!("{}: cannot take the lock {}", dir.display(), path.display())
}

/// Refuse `path` as the place of an output unless it is free or a regular file (a
/// directory, FIFO or device there would make the command fail at its end, or be
/// replaced by a file).
pub fn check_output_place(what: &str, path: &Path) -> anyhow::Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if !m.is_file() => anyhow::bail!(
            "{what} {}: {} is there; an output is written as a regular file (remove it, or choose another path)",
            path.display(),
            if m.is_dir() {
                "a directory"
            } else {
                crate::input::special_file_kind(&m.file_type())
            }
        ),
        _ => Ok(()),
    }
}

/// Refuse a file given on the command line as an extra output (`--rrd FILE`) that is not a
/// place for one (see [`check_output_place`]) or is one of the files the command writes
/// into `dir` (its `outputs`, or names starting with `output_prefixes`, or its lock and
/// partial files): checked before the run, so nothing is lost or overwritten.
pub fn check_extra_output(
    flag: &str,
    path: &Path,
    dir: &Path,
    outputs: &[&str],
    output_prefixes: &[&str],
) -> anyhow::Result<()> {
    check_output_place(flag, path)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if name.is_empty() {
        anyhow::bail!("{flag} {}: names no file", path.display());
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    let canon = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let same_dir = canon(parent.unwrap_or(Path::new("."))) == canon(dir);
    if same_dir
        && (outputs.contains(&name.as_str())
            || output_prefixes.iter().any(|p| name.starts_with(p))
            || name == LOCK_NAME
            || name.starts_with(PARTIAL_PREFIX))
    {
        anyhow::bail!(
            "{flag} {}: that is one of this command's own outputs in {}; give the recording another name",
            path.display(),
            dir.display()
        );
    }
    Ok(())
}

/// Remove `.partial.PID-SEQ.NAME` files of `dest` left by processes that no longer run (an
/// interrupted command), for outputs outside a prepared directory (`--rrd`).
pub fn clear_stale_partials(dest: &Path) {
    let (Some(dir), Some(name)) = (dest.parent(), dest.file_name()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let name = name.to_string_lossy();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let f = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = f.strip_prefix(PARTIAL_PREFIX) else {
            continue;
        };
        let Some((pid, n)) = rest.split_once('.') else {
            continue;
        };
        // `PID-SEQ` (see [`partial_path`]).
        let pid = pid.split_once('-').map_or(pid, |(p, _)| p);
        if n == name
            && let Ok(pid) = pid.parse::<u32>()
            && !process_runs(pid)
            && e.file_type().is_ok_and(|t| t.is_file())
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

impl OutputDir {
    /// Create `dir`, check that a file can be written in it (before any long computation),
    /// and remove what an earlier command left there that this one would write again:
    /// the files named in `outputs`, files starting with one of `output_prefixes`, and
    /// every unfinished `.partial.*` file. A command that then fails leaves none of its
    /// outputs behind that could be mistaken for this run's.
    ///
    /// The directory is locked first (see [`LOCK_NAME`]), and every named output's place
    /// is checked ([`check_output_place`]), so that neither fails only after the work.
    pub fn prepare(dir: &Path, outputs: &[&str], output_prefixes: &[&str]) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
        let lock = lock(dir)?;
        for name in outputs {
            check_output_place("output", &dir.join(name))?;
        }
        let probe = dir.join(format!(
            "{PARTIAL_PREFIX}write-check-{}",
            std::process::id()
        ));
        std::fs::write(&probe, b"")
            .with_context(|| format!("cannot write in output directory {}", dir.display()))?;
        let _ = std::fs::remove_file(&probe);
        let entries = std::fs::read_dir(dir)
            .with_context(|| format!("cannot list output directory {}", dir.display()))?;
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let stale = name.starts_with(PARTIAL_PREFIX)
                || outputs.contains(&name.as_str())
                || output_prefixes.iter().any(|p| name.starts_with(p));
            if stale && e.file_type().is_ok_and(|t| t.is_file()) {
                std::fs::remove_file(e.path()).with_context(|| {
                    format!(
                        "cannot remove the earlier output {} (it would be left beside this run's)",
                        e.path().display()
                    )
                })?;
            }
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            _lock: lock.map(std::sync::Arc::new),
        })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Path of an output file in the directory.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.dir.join(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer whose every write fails as on a full disk.
    struct Full;

    impl std::io::Write for Full {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::from_raw_os_error(ENOSPC))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Err(std::io::Error::from_raw_os_error(ENOSPC))
        }
    }

    /// A full disk names the file being written and the directory whose file system is
    /// full, however the error reaches the command: through the named writer of a file
    /// written as a run goes (behind a buffer), from a writer inside `write_with`, or
    /// buried in a PNG encoder's error text.
    #[test]
    fn a_failed_write_names_the_file_and_a_full_disk_its_directory() {
        use std::io::Write;
        let dest = Path::new("/out/run/timeseries.csv");
        let mut w = std::io::BufWriter::new(NamedWriter::new(Full, dest));
        w.write_all(b"time_s\n").unwrap(); // buffered
        let e = w.flush().unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::StorageFull);
        let m = anyhow::Error::from(e).to_string();
        assert!(
            m.starts_with("cannot write /out/run/timeseries.csv: No space left on device")
                && m.contains("the file system holding /out/run is full"),
            "{m}"
        );
        let d = tempfile::tempdir().unwrap();
        let dest = d.path().join("metrics.json");
        let e = write_with(&dest, |p| {
            let mut f = std::fs::File::create(p)?;
            Full.write_all(b"{}")?;
            f.flush()?;
            Ok(())
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains(&format!("cannot write {}", dest.display()))
                && e.contains("os error 28")
                && e.contains(&d.path().display().to_string()),
            "{e}"
        );
        assert!(std::fs::read_dir(d.path()).unwrap().next().is_none());
        // The PNG encoder's error has no source, only its text.
        let png = anyhow::anyhow!(
            "backend error: Drawing backend error: ImageError(IoError(Os {{ code: 28, kind: StorageFull, message: \"No space left on device\" }}))"
        );
        let e = write_error(Path::new("/out/fv.png"), &png).to_string();
        assert!(
            e.starts_with("cannot write /out/fv.png: No space left on device (os error 28)")
                && !e.contains("ImageError"),
            "{e}"
        );
        // A file-size limit is told from a full disk.
        let e = write_error(
            Path::new("/out/r.rrd"),
            &std::io::Error::from_raw_os_error(EFBIG).into(),
        )
        .to_string();
        assert!(e.contains("File too large") && e.contains("ulimit"), "{e}");
    }

    #[test]
    fn an_uncommitted_file_never_appears_under_its_name() {
        let d = tempfile::tempdir().unwrap();
        let dest = d.path().join("metrics.json");
        {
            let s = Staged::new(&dest);
            std::fs::write(s.tmp_path(), "{").unwrap();
            // dropped without commit: as if the run failed
        }
        assert!(!dest.exists());
        assert!(!partial_path(&dest).exists());
        write_bytes(&dest, "{}").unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "{}");
    }

    #[test]
    fn outputs_committed_together_appear_all_or_none() {
        let d = tempfile::tempdir().unwrap();
        let (a, b) = (d.path().join("a.md"), d.path().join("b.json"));
        let r: anyhow::Result<()> = commit_together(|| {
            write_bytes(&a, "table")?;
            assert!(!a.exists(), "renamed before the others were written");
            write_bytes(&b, "summary")?;
            anyhow::bail!("the disk is full")
        });
        assert!(r.is_err());
        assert!(!a.exists() && !b.exists());
        assert!(std::fs::read_dir(d.path()).unwrap().next().is_none());
        commit_together(|| {
            write_bytes(&a, "table")?;
            write_bytes(&b, "summary")
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "table");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "summary");
    }

    #[test]
    fn prepare_removes_the_earlier_outputs_and_leftover_partials_only() {
        let d = tempfile::tempdir().unwrap();
        for f in [
            "metrics.json",
            "timeseries.csv",
            ".partial.1.timeseries.csv",
            "notes.txt",
            "tire_load_fl.png",
        ] {
            std::fs::write(d.path().join(f), "old").unwrap();
        }
        OutputDir::prepare(
            d.path(),
            &["metrics.json", "timeseries.csv"],
            &["tire_load_"],
        )
        .unwrap();
        let mut left: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, vec!["notes.txt".to_string()]);
    }
}
