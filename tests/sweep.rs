//! `vsasim sweep`: a study planned, run whole and in two shards (by flag and by Slurm's
//! array variables) with equal results to the bit; a killed sweep resumed with nothing
//! lost or run twice; a case with an impossible parameter recorded while the others
//! finish; the Parquet table read back by the parquet crate's reader and by pyarrow.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn vsasim_in(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vsasim"));
    c.args(args).current_dir(common::root());
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_CPUS_PER_TASK",
        "JOB_COMPLETION_INDEX",
        "AWS_BATCH_JOB_ARRAY_INDEX",
        "AWS_BATCH_JOB_ARRAY_SIZE",
        "VSASIM_SHARD_COUNT",
    ] {
        c.env_remove(var);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn ok(o: &Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "vsasim failed:\n{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Each result file's JSON without its timing (the only part that may differ between runs).
fn results(dir: &Path) -> Vec<(String, Value)> {
    let mut v: Vec<(String, Value)> = std::fs::read_dir(dir.join("results"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let mut j: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            j.as_object_mut().unwrap().remove("timing");
            (p.file_name().unwrap().to_string_lossy().into_owned(), j)
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

fn smoke() -> PathBuf {
    common::root().join("studies/smoke.toml")
}

/// A study file beside the shipped ones' scenarios, written into `dir`.
fn study(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("study.toml");
    let scen = common::root().join("scenarios/comfort_iso_b_60kph.toml");
    std::fs::write(
        &p,
        format!(
            "scenarios = [\"{}\"]\ndamper = \"vsa\"\n{body}",
            scen.display()
        ),
    )
    .unwrap();
    p
}

#[test]
fn two_shards_by_flag_and_by_slurm_equal_the_whole_sweep_to_the_bit() {
    let t = tempfile::tempdir().unwrap();
    let (whole, sharded) = (t.path().join("whole"), t.path().join("sharded"));
    for d in [&whole, &sharded] {
        ok(&vsasim_in(
            &["sweep", "plan", s(&smoke()), "--out", s(d)],
            &[],
        ));
    }
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("plan.json")).unwrap()).unwrap();
    let n = plan["cases"].as_array().unwrap().len();
    assert!(
        (4..=8).contains(&n),
        "the smoke study has 4 to 8 cases, not {n}"
    );
    // The same study planned twice gives the same case ids.
    assert_eq!(
        std::fs::read_to_string(whole.join("plan.json")).unwrap(),
        std::fs::read_to_string(sharded.join("plan.json")).unwrap()
    );
    let out = ok(&vsasim_in(&["sweep", "run", s(&whole), "--quiet"], &[]));
    assert!(
        out.contains(&format!("ran {n} ({n} ok, 0 failed)")),
        "{out}"
    );
    let a = ok(&vsasim_in(
        &["sweep", "run", s(&sharded), "--shard", "0/2", "--quiet"],
        &[],
    ));
    assert!(a.contains("shard 0/2 (--shard)"), "{a}");
    let b = ok(&vsasim_in(
        &["sweep", "run", s(&sharded), "--quiet", "--threads", "1"],
        &[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ],
    ));
    assert!(
        b.contains("shard 1/2 (SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT)"),
        "{b}"
    );
    assert!(b.contains(&format!("{} cases", n / 2)), "{b}");
    let (ra, rb) = (results(&whole), results(&sharded));
    assert_eq!(ra.len(), n);
    assert_eq!(ra.len(), rb.len());
    for ((fa, ja), (fb, jb)) in ra.iter().zip(&rb) {
        assert_eq!(fa, fb);
        assert_eq!(ja["status"], "ok", "{fa}: {}", ja["error"]);
        // serde_json keeps every f64 to the bit (shortest round-trip text): equal values
        // are equal bits.
        assert_eq!(
            ja, jb,
            "case {fa} differs between the whole and the sharded sweep"
        );
    }
    for d in [&whole, &sharded] {
        ok(&vsasim_in(
            &["sweep", "report", s(d), "--require-complete"],
            &[],
        ));
    }
    for f in [
        "results.csv",
        "designs.csv",
        "pareto.csv",
        "results.parquet",
    ] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(sharded.join(f)).unwrap(),
            "{f} differs between the whole and the sharded sweep"
        );
    }
    // A re-run finds everything finished.
    let again = ok(&vsasim_in(&["sweep", "run", s(&whole), "--quiet"], &[]));
    assert!(
        again.contains(&format!("{n} finished before (skipped); ran 0")),
        "{again}"
    );
}

#[test]
fn a_killed_sweep_resumes_with_nothing_lost_or_repeated() {
    let t = tempfile::tempdir().unwrap();
    // 16 cases of about 0.2 s on one thread: the kill comes with most still to run.
    let st = study(
        t.path(),
        r#"
[set]
duration_s = 2.0
[design]
kind = "full_factorial"
[[parameters]]
key = "damper.bypass_groove.length_mm"
values = [30.0, 40.0, 50.0, 60.0]
[[parameters]]
key = "road.seed"
values = [1, 2, 3, 4]
role = "condition"
[[parameters]]
key = "road.surface.length_m"
values = [200.0]
role = "condition"
[[objectives]]
key = "comfort.aw_z_m_s2"
sense = "minimize"
"#,
    );
    let dir = t.path().join("sweep");
    ok(&vsasim_in(
        &["sweep", "plan", s(&st), "--out", s(&dir)],
        &[],
    ));
    let mut child = Command::new(env!("CARGO_BIN_EXE_vsasim"))
        .args(["sweep", "run", s(&dir), "--threads", "1", "--quiet"])
        .current_dir(common::root())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let count = |d: &Path| {
        std::fs::read_dir(d.join("results"))
            .map(|r| {
                r.flatten()
                    .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                    .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                    .count()
            })
            .unwrap_or(0)
    };
    let start = std::time::Instant::now();
    while count(&dir) < 2 && start.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let before: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.join("results"))
        .unwrap()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    let done = before.len();
    assert!(
        (2..16).contains(&done),
        "the kill should come with 2 to 15 of 16 cases finished, found {done}"
    );
    let out = ok(&vsasim_in(&["sweep", "run", s(&dir), "--quiet"], &[]));
    assert!(
        out.contains(&format!(
            "16 cases, {done} finished before (skipped); ran {} ({} ok, 0 failed)",
            16 - done,
            16 - done
        )),
        "{out}"
    );
    // The finished results were not touched, every case has one, no partial file is left.
    for (name, bytes) in &before {
        assert_eq!(
            &std::fs::read(dir.join("results").join(name)).unwrap(),
            bytes,
            "{name}"
        );
    }
    assert_eq!(count(&dir), 16);
    let leftovers: Vec<_> = std::fs::read_dir(dir.join("results"))
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(".partial."))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_case_with_an_impossible_parameter_fails_alone_and_is_reported() {
    let t = tempfile::tempdir().unwrap();
    let st = study(
        t.path(),
        r#"
[set]
duration_s = 1.0
[design]
kind = "list"
cases = [
  { "damper.bypass_groove.depth_mm" = 1.0 },
  { "damper.bypass_groove.depth_mm" = -1.0 },
  { "damper.bypass_groove.depth_mm" = 0.8 },
]
[[parameters]]
key = "damper.bypass_groove.depth_mm"
[[parameters]]
key = "road.surface.length_m"
values = [200.0]
role = "condition"
[[objectives]]
key = "comfort.aw_z_m_s2"
sense = "minimize"
"#,
    );
    let dir = t.path().join("sweep");
    ok(&vsasim_in(
        &["sweep", "plan", s(&st), "--out", s(&dir)],
        &[],
    ));
    let o = vsasim_in(&["sweep", "run", s(&dir), "--quiet"], &[]);
    let out = ok(&o);
    assert!(out.contains("ran 3 (2 ok, 1 failed)"), "{out}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bypass_groove.depth_mm"), "{err}");
    let r = results(&dir);
    let failed: Vec<_> = r.iter().filter(|(_, j)| j["status"] == "failed").collect();
    assert_eq!(failed.len(), 1);
    let e = failed[0].1["error"].as_str().unwrap();
    assert!(
        e.contains("bypass_groove.depth_mm") && e.contains("-1"),
        "{e}"
    );
    let rep = ok(&vsasim_in(&["sweep", "report", s(&dir)], &[]));
    assert!(rep.contains("3 cases: 2 ok, 1 failed, 0 not run"), "{rep}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("## Failed cases") && md.contains("depth_mm"),
        "{md}"
    );
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    assert_eq!(
        csv.lines().filter(|l| l.contains(",failed,")).count(),
        1,
        "{csv}"
    );
    // A failed case counts as finished; --retry-failed runs it again.
    let again = ok(&vsasim_in(
        &["sweep", "run", s(&dir), "--quiet", "--retry-failed"],
        &[],
    ));
    assert!(again.contains("ran 1 (0 ok, 1 failed)"), "{again}");
}

#[test]
fn a_study_with_a_mistyped_key_is_refused_at_planning_with_the_closest_key() {
    let t = tempfile::tempdir().unwrap();
    let st = study(
        t.path(),
        r#"
[design]
kind = "full_factorial"
[[parameters]]
key = "damper.bypass_groove.lenght_mm"
values = [30.0]
[[objectives]]
key = "comfort.aw_z_m_s2"
sense = "minimize"
"#,
    );
    let o = vsasim_in(
        &["sweep", "plan", s(&st), "--out", s(&t.path().join("x"))],
        &[],
    );
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("lenght_mm") && e.contains("length_mm"), "{e}");
    let st2 = study(
        t.path(),
        r#"
[design]
kind = "full_factorial"
[[parameters]]
key = "dampr.bypass_groove.length_mm"
values = [30.0]
[[objectives]]
key = "comfort.aw_z_m_s2"
sense = "minimize"
"#,
    );
    let o = vsasim_in(
        &["sweep", "plan", s(&st2), "--out", s(&t.path().join("y"))],
        &[],
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("did you mean `damper.…`?"),
        "{e}"
    );
}

#[test]
fn the_parquet_table_reads_back_with_the_parquet_crate_and_pyarrow() {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("sweep");
    ok(&vsasim_in(
        &["sweep", "plan", s(&smoke()), "--out", s(&dir)],
        &[],
    ));
    ok(&vsasim_in(&["sweep", "run", s(&dir), "--quiet"], &[]));
    ok(&vsasim_in(&["sweep", "report", s(&dir)], &[]));
    for png in [
        "pareto_seat_aw_z_m_s2_dynamic_tire_load_ratio.png",
        "sensitivity.png",
    ] {
        assert!(
            std::fs::metadata(dir.join(png)).unwrap().len() > 10_000,
            "{png}"
        );
    }
    // The parquet crate's own reader against the CSV.
    let f = std::fs::File::open(dir.join("results.parquet")).unwrap();
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let batches: Vec<_> = reader.map(|b| b.unwrap()).collect();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    let mut csv = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let records: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows, records.len());
    let b = &batches[0];
    let names: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(names, header);
    for name in [
        "case_id",
        "seat_aw_z_m_s2",
        "damper.bypass_groove.length_mm",
        "vehicle.load_case",
    ] {
        assert!(names.iter().any(|n| n == name), "{name} in {names:?}");
    }
    let aw = b
        .column_by_name("seat_aw_z_m_s2")
        .unwrap()
        .as_any()
        .downcast_ref::<arrow_array::Float64Array>()
        .unwrap();
    let k = header.iter().position(|h| h == "seat_aw_z_m_s2").unwrap();
    for (i, r) in records.iter().enumerate() {
        let from_csv: f64 = r[k].parse().unwrap();
        assert_eq!(aw.value(i).to_bits(), from_csv.to_bits(), "row {i}");
    }
    // pyarrow, the independent reader.
    let home = std::env::var("HOME").unwrap_or_default();
    let py = std::env::var("VSASIM_SWEEP_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|_| Path::new(&home).join(".cache/vsasim-ci/venv-sweep/bin/python"));
    let has_pyarrow = Command::new(&py)
        .args(["-c", "import pyarrow.parquet"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_pyarrow {
        eprintln!(
            "SKIPPED the pyarrow check: no python with pyarrow at {} (make it with `python3 -m venv ~/.cache/vsasim-ci/venv-sweep && ~/.cache/vsasim-ci/venv-sweep/bin/pip install pyarrow`, or set VSASIM_SWEEP_PYTHON)",
            py.display()
        );
        return;
    }
    let o = Command::new(&py)
        .arg(common::root().join("tests/sweep/check_parquet.py"))
        .arg(dir.join("results.parquet"))
        .arg(dir.join("results.csv"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "pyarrow check failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
}
