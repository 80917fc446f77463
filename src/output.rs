//! Output files written atomically.
//!
//! Every file a command writes goes first to a hidden sibling `.partial.PID.NAME` (the name's
//! extension kept, so that writers choosing a format by extension still work) and is
//! renamed into place only when it is complete: a reader never sees a half-written file
//! under its final name, and an interrupted command leaves only `.partial.*` files, which
//! the next command into the same directory removes. A run's `metrics.json` is renamed
//! last, after its time series and recording, so its presence means the run finished.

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
    // other's files.
    dest.with_file_name(format!("{PARTIAL_PREFIX}{}.{name}", std::process::id()))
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

    /// Rename the finished file into place.
    pub fn commit(mut self) -> anyhow::Result<()> {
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

/// Write `path` atomically with `write`, which writes the file at the path it is given.
pub fn write_with<F>(path: &Path, write: F) -> anyhow::Result<()>
where
    F: FnOnce(&Path) -> anyhow::Result<()>,
{
    let staged = Staged::new(path);
    write(staged.tmp_path()).with_context(|| format!("cannot write {}", path.display()))?;
    staged.commit()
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

/// An output directory, prepared for one command.
#[derive(Debug, Clone)]
pub struct OutputDir {
    dir: PathBuf,
}

impl OutputDir {
    /// Create `dir`, check that a file can be written in it (before any long computation),
    /// and remove what an earlier command left there that this one would write again:
    /// the files named in `outputs`, files starting with one of `output_prefixes`, and
    /// every unfinished `.partial.*` file. A command that then fails leaves none of its
    /// outputs behind that could be mistaken for this run's.
    pub fn prepare(dir: &Path, outputs: &[&str], output_prefixes: &[&str]) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create output directory {}", dir.display()))?;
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
