//! Reliability of files and waits (issue 25, §1–2): no input reader blocks on a FIFO or
//! reads a device until memory runs out, no parser recurses without a bound, no wait on
//! a viewer is unbounded, sizes are bounded as products, and outputs are owned (a lock),
//! checked before the run, and never left half-written or stale.
//!
//! Each command runs as a child process with a time limit: a hang is a failure, not a
//! stuck test.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::root;

/// Run vsasim in `dir` with a time limit of `secs`; kill it and fail if it takes longer.
fn bounded_in(dir: &Path, args: &[&str], secs: u64) -> (Output, Duration) {
    bounded_cmd(
        Command::new(env!("CARGO_BIN_EXE_vsasim"))
            .args(args)
            .current_dir(dir),
        &format!("vsasim {args:?}"),
        secs,
    )
}

fn bounded_cmd(cmd: &mut Command, what: &str, secs: u64) -> (Output, Duration) {
    let t0 = Instant::now();
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes on threads so a chatty child cannot block on a full pipe.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ho = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = so.read_to_end(&mut v);
        v
    });
    let he = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = se.read_to_end(&mut v);
        v
    });
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            let err = String::from_utf8_lossy(&he.join().unwrap()).into_owned();
            panic!("{what} did not end within {secs} s (killed); stderr: {err}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = Output {
        status,
        stdout: ho.join().unwrap(),
        stderr: he.join().unwrap(),
    };
    (out, t0.elapsed())
}

fn bounded(args: &[&str], secs: u64) -> Output {
    bounded_in(&root(), args, secs).0
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Expect a clear failure (no panic, no abort by a signal); its stderr.
/// vsasim with `args` (shell words, from the repository root) under a file-size limit of
/// `blocks` × 512 B, SIGXFSZ ignored, so that a write past the limit fails (EFBIG) as on a
/// full disk instead of killing the process.
fn with_file_size_limit(blocks: u32, args: &str, what: &str) -> Output {
    let exe = env!("CARGO_BIN_EXE_vsasim");
    let script = format!("ulimit -f {blocks}; trap '' XFSZ; exec '{exe}' {args}");
    bounded_cmd(
        Command::new("sh")
            .arg("-c")
            .arg(&script)
            .current_dir(root()),
        what,
        120,
    )
    .0
}

fn refused(o: &Output, what: &str) -> String {
    let err = stderr(o);
    assert!(!o.status.success(), "{what} succeeded: {err}");
    assert!(
        o.status.code().is_some(),
        "{what} ended by a signal ({:?}): {err}",
        o.status
    );
    assert!(!err.contains("panicked"), "{what} panicked: {err}");
    err
}

fn mkfifo(p: &Path) {
    let s = Command::new("mkfifo").arg(p).status().unwrap();
    assert!(s.success(), "mkfifo {}", p.display());
}

fn symlink(target: &str, link: &Path) {
    std::os::unix::fs::symlink(target, link).unwrap();
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Every kind of input that used to be read without the regular-file check (the `.tir`
/// loader, an OpenCRG file and its `$ROAD_CRG_FILE` include, the damper file whose kind
/// is sniffed, the `metrics comfort` CSV) is refused when it is a FIFO (which blocked
/// forever) or `/dev/zero` behind a symbolic link (which filled memory).
#[test]
fn special_files_as_inputs_are_refused_without_blocking_or_filling_memory() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    for (name, special) in [("fifo", None), ("zero", Some("/dev/zero"))] {
        let base = |ext: &str| dir.join(format!("{name}.{ext}"));
        for ext in ["tir", "crg", "toml", "csv"] {
            match special {
                None => mkfifo(&base(ext)),
                Some(t) => symlink(t, &base(ext)),
            }
        }
        // An OpenCRG file that refers to the special file.
        let include = dir.join(format!("{name}_include.crg"));
        std::fs::write(&include, format!("$ROAD_CRG_FILE\n {name}.crg\n$\n")).unwrap();
        for (road, crg) in [
            ("direct", format!("{name}.crg")),
            ("include", format!("{name}_include.crg")),
        ] {
            std::fs::write(
                dir.join(format!("{name}_{road}.toml")),
                format!(
                    "name = \"r\"\nfriction = 1.0\n[surface]\nkind = \"crg\"\nfile = \"{crg}\"\n"
                ),
            )
            .unwrap();
        }
        let out = dir.join("out");
        let cases: Vec<(String, Vec<String>)> = vec![
            (
                ".tir".into(),
                vec![
                    "tire".into(),
                    "curves".into(),
                    s(&base("tir")).into(),
                    "--loads-n".into(),
                    "4000".into(),
                    "--slip-angles-deg".into(),
                    "1".into(),
                    "--slip-ratios".into(),
                    "0.1".into(),
                    "--out".into(),
                    s(&out).into(),
                ],
            ),
            (
                "OpenCRG".into(),
                vec![
                    "road".into(),
                    s(&dir.join(format!("{name}_direct.toml"))).into(),
                    "--length-m".into(),
                    "10".into(),
                    "--out".into(),
                    s(&out).into(),
                ],
            ),
            (
                "OpenCRG include".into(),
                vec![
                    "road".into(),
                    s(&dir.join(format!("{name}_include.toml"))).into(),
                    "--length-m".into(),
                    "10".into(),
                    "--out".into(),
                    s(&out).into(),
                ],
            ),
            (
                "--damper FILE".into(),
                vec![
                    "run".into(),
                    "scenarios/quarter_car_bump.toml".into(),
                    "--damper".into(),
                    s(&base("toml")).into(),
                    "--out".into(),
                    s(&out).into(),
                ],
            ),
            (
                "metrics comfort".into(),
                vec![
                    "metrics".into(),
                    "comfort".into(),
                    "--input".into(),
                    s(&base("csv")).into(),
                    "--column".into(),
                    "a".into(),
                    "--weighting".into(),
                    "wk".into(),
                ],
            ),
        ];
        for (what, args) in cases {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let err = refused(&bounded(&args, 30), &format!("{what} from {name}"));
            assert!(
                err.contains(name) && (err.contains("FIFO") || err.contains("a device")),
                "{what} from {name}: the error names neither the file nor what it is: {err}"
            );
        }
    }
}

/// A URDF nested 200,000 elements deep overflowed the XML parser's stack (SIGABRT): it
/// is refused before parsing, as TOML of that depth is by its parser.
#[test]
fn deeply_nested_files_are_refused_not_aborted() {
    let d = tempfile::tempdir().unwrap();
    let qc = d.path().join("qc");
    std::fs::create_dir(&qc).unwrap();
    for f in ["vehicle.toml", "quarter_car.urdf"] {
        std::fs::copy(root().join("vehicles/quarter_car").join(f), qc.join(f)).unwrap();
    }
    let urdf = std::fs::read_to_string(qc.join("quarter_car.urdf")).unwrap();
    let n = 200_000;
    let deep = format!("{}{}", "<extra>".repeat(n), "</extra>".repeat(n));
    let at = urdf.rfind("</robot>").unwrap();
    std::fs::write(
        qc.join("quarter_car.urdf"),
        format!("{}{deep}{}", &urdf[..at], &urdf[at..]),
    )
    .unwrap();
    let err = refused(
        &bounded(&["vehicle", "info", s(&qc.join("vehicle.toml"))], 60),
        "a URDF nested 200,000 deep",
    );
    assert!(err.contains("quarter_car.urdf"), "{err}");
    assert!(err.contains("nesting"), "{err}");
    // TOML of the same depth, for comparison: refused too, naming the file.
    let toml = d.path().join("deep.toml");
    std::fs::write(&toml, format!("x = {}{}\n", "[".repeat(n), "]".repeat(n))).unwrap();
    let err = refused(
        &bounded(&["run", s(&toml), "--out", s(&d.path().join("o"))], 60),
        "a TOML nested 200,000 deep",
    );
    assert!(err.contains("deep.toml"), "{err}");
}

/// A server that accepts connections and never answers (or answers the HTTP/2
/// handshake and then reads nothing): the run writes its outputs, warns, and exits.
#[test]
fn a_viewer_that_never_answers_does_not_keep_the_run_from_exiting() {
    for handshake in [false, true] {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        std::thread::spawn(move || {
            let mut held = Vec::new();
            for c in listener.incoming().flatten() {
                if handshake {
                    use std::io::Write;
                    // An empty SETTINGS frame: the server's side of the handshake.
                    let _ = (&c).write_all(&[0, 0, 0, 4, 0, 0, 0, 0, 0]);
                }
                held.push(c); // never read, never closed
            }
        });
        let out = tempfile::tempdir().unwrap();
        let url = format!("rerun+http://127.0.0.1:{port}/proxy");
        let (o, took) = bounded_in(
            &root(),
            &[
                "run",
                "scenarios/quarter_car_bump.toml",
                "--set",
                "duration_s=0.5",
                "--connect",
                &url,
                "--out",
                s(out.path()),
            ],
            90,
        );
        let err = stderr(&o);
        assert!(o.status.success(), "handshake {handshake}: {err}");
        assert!(out.path().join("metrics.json").exists());
        assert!(err.contains("warning: --connect"), "no warning: {err}");
        eprintln!("silent viewer (handshake answered: {handshake}): the run ended after {took:?}");
    }
}

/// Grids are bounded by their number of points, not per axis.
#[test]
fn output_sizes_are_bounded_as_products_of_their_axes() {
    let out = tempfile::tempdir().unwrap();
    // 5,000 × 5,000 (each list within the 128 kB a single argument may have).
    let many = (0..5_000)
        .map(|i| format!("{:.3}", -10.0 + 20.0 * i as f64 / 4999.0))
        .collect::<Vec<_>>()
        .join(",");
    let err = refused(
        &bounded(
            &[
                "tire",
                "curves",
                "vehicles/tires/pacejka_205_60r15.toml",
                "--loads-n",
                &(0..5_000)
                    .map(|i| format!("{}", 1000 + i))
                    .collect::<Vec<_>>()
                    .join(","),
                "--slip-angles-deg",
                &many,
                "--slip-ratios",
                "0.1",
                "--out",
                s(out.path()),
            ],
            60,
        ),
        "tire curves 5,000 × 5,000",
    );
    assert!(
        err.contains("--loads-n × (--slip-angles-deg + --slip-ratios)"),
        "{err}"
    );
    let err = refused(
        &bounded(
            &[
                "dyno",
                "map",
                "vsa",
                "--positions",
                "10001",
                "--velocities",
                "10001",
                "--out",
                s(out.path()),
            ],
            60,
        ),
        "dyno map 10,001 × 10,001",
    );
    assert!(err.contains("--positions × --velocities"), "{err}");
    assert!(!out.path().join("map.csv").exists());
}

/// Sections fan out: 17 section files of 17 sections each are 289 surfaces, more than a
/// road holds, though each file alone is within the per-file limit.
#[test]
fn nested_sections_are_counted_over_the_whole_road() {
    let d = tempfile::tempdir().unwrap();
    let flat = "name = \"f\"\n[surface]\nkind = \"flat\"\n";
    std::fs::write(d.path().join("flat.toml"), flat).unwrap();
    let sections = |file: &str| {
        let mut t = String::from("name = \"s\"\n[surface]\nkind = \"sections\"\n");
        for i in 0..17 {
            t += &format!(
                "[[surface.sections]]\nstart_m = {}\nfile = \"{file}\"\n",
                i * 10
            );
        }
        t
    };
    std::fs::write(d.path().join("inner.toml"), sections("flat.toml")).unwrap();
    std::fs::write(d.path().join("outer.toml"), sections("inner.toml")).unwrap();
    let o = s(&d.path().join("o")).to_string();
    let inner = bounded(
        &[
            "road",
            s(&d.path().join("inner.toml")),
            "--length-m",
            "10",
            "--out",
            &o,
        ],
        60,
    );
    assert!(inner.status.success(), "{}", stderr(&inner));
    let err = refused(
        &bounded(
            &[
                "road",
                s(&d.path().join("outer.toml")),
                "--length-m",
                "10",
                "--out",
                &o,
            ],
            60,
        ),
        "289 nested sections",
    );
    assert!(err.contains("at most 256 sections"), "{err}");
}

/// The ISO 8608 surface's memory check counts what the surface holds at once; its
/// message names the size and the limit it is held to.
#[test]
fn the_iso_surface_memory_check_names_its_size_and_limit() {
    let d = tempfile::tempdir().unwrap();
    let road = std::fs::read_to_string(root().join("roads/iso8608_c_wide.toml"))
        .unwrap()
        .replace(
            "band_min_cycles_per_m = 0.05",
            "band_min_cycles_per_m = 0.01",
        );
    std::fs::write(d.path().join("r.toml"), road).unwrap();
    let err = refused(
        &bounded(
            &[
                "road",
                s(&d.path().join("r.toml")),
                "--length-m",
                "10",
                "--out",
                s(&d.path().join("o")),
            ],
            60,
        ),
        "a 20 m wide surface of 0.01 cycles/m",
    );
    assert!(
        err.contains("would hold up to 400 MB, above 256 MB"),
        "{err}"
    );
}

fn quick_run(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "duration_s=0.3",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    bounded(&args, 120)
}

/// A second command into a directory another one is writing into is refused (it used to
/// delete the first's partial files); a lock of a process that no longer runs is taken
/// over; the lock is gone after the run.
#[test]
fn a_second_run_into_the_same_directory_is_refused() {
    let out = tempfile::tempdir().unwrap();
    let lock = out.path().join(".vsasim.lock");
    // This test process is alive: its id holds the directory.
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    std::fs::write(out.path().join(".partial.1.timeseries.csv"), "theirs").unwrap();
    let err = refused(&quick_run(out.path(), &[]), "a run into a locked directory");
    assert!(err.contains("another vsasim"), "{err}");
    assert!(
        out.path().join(".partial.1.timeseries.csv").exists(),
        "the refused run removed the other command's partial file"
    );
    // A process id that does not run (above the kernel's pid_max of 4194304).
    std::fs::write(&lock, "4194305\n").unwrap();
    let o = quick_run(out.path(), &[]);
    assert!(
        o.status.success(),
        "a stale lock was not taken over: {}",
        stderr(&o)
    );
    assert!(out.path().join("metrics.json").exists());
    assert!(!lock.exists(), "the lock outlived the run");
    // dyno takes the lock as well (it prepares its directory like run).
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    let err = refused(
        &bounded(
            &[
                "dyno",
                "fv",
                "linear:1000",
                "--mode",
                "hard",
                "--out",
                s(out.path()),
            ],
            60,
        ),
        "dyno into a locked directory",
    );
    assert!(err.contains("another vsasim"), "{err}");
}

/// `--rrd` onto one of the run's outputs, a directory, a device node or a FIFO is refused
/// before the run: nothing is written, the device and the FIFO stay what they are.
#[test]
fn rrd_onto_an_output_a_directory_a_device_or_a_fifo_is_refused_before_the_run() {
    use std::os::unix::fs::FileTypeExt;
    let out = tempfile::tempdir().unwrap();
    let fifo = out.path().join("fifo.rrd");
    mkfifo(&fifo);
    let dir = out.path().join("dir.rrd");
    std::fs::create_dir(&dir).unwrap();
    let run_dir = out.path().join("run");
    let own = run_dir.join("timeseries.csv");
    let own_metrics = run_dir.join("metrics.json");
    for (rrd, what) in [
        (own.as_path(), "one of this command's own outputs"),
        (own_metrics.as_path(), "one of this command's own outputs"),
        (dir.as_path(), "a directory"),
        (Path::new("/dev/null"), "a device"),
        (fifo.as_path(), "a FIFO"),
    ] {
        let (o, took) = bounded_in(
            &root(),
            &[
                "run",
                "scenarios/quarter_car_bump.toml",
                "--out",
                s(&run_dir),
                "--rrd",
                s(rrd),
            ],
            60,
        );
        let err = refused(&o, &format!("--rrd {}", rrd.display()));
        assert!(err.contains("--rrd") && err.contains(what), "{err}");
        assert!(
            !own_metrics.exists() && !own.exists(),
            "{}: the run ran",
            rrd.display()
        );
        assert!(
            took < Duration::from_secs(20),
            "refused only after {took:?}"
        );
    }
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
}

/// A directory where an output goes fails before the run (it failed after the whole
/// run, leaving its time series).
#[test]
fn an_output_path_that_cannot_be_written_fails_before_the_run() {
    let out = tempfile::tempdir().unwrap();
    std::fs::create_dir(out.path().join("metrics.json")).unwrap();
    let (o, took) = bounded_in(
        &root(),
        &[
            "run",
            "scenarios/quarter_car_bump.toml",
            "--out",
            s(out.path()),
        ],
        60,
    );
    let err = refused(&o, "a run whose metrics.json is a directory");
    assert!(
        err.contains("metrics.json") && err.contains("a directory"),
        "{err}"
    );
    assert!(!out.path().join("timeseries.csv").exists());
    assert!(
        took < Duration::from_secs(20),
        "refused only after {took:?}"
    );
}

/// The partial file of an interrupted recording is cleared by the next run writing it.
#[test]
fn an_interrupted_partial_recording_is_cleared_by_the_next_run() {
    let d = tempfile::tempdir().unwrap();
    let rrd = d.path().join("rec.rrd");
    let stale = d.path().join(".partial.4194305.rec.rrd");
    std::fs::write(&stale, "interrupted").unwrap();
    let o = quick_run(&d.path().join("out"), &["--rrd", s(&rrd)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(rrd.is_file());
    assert!(
        !stale.exists(),
        "the interrupted partial recording is still there"
    );
}

/// `compare --suite` clears every scenario directory it will write before its first run:
/// a suite that fails at once leaves none of an earlier suite's results.
#[test]
fn a_failed_suite_leaves_no_earlier_scenario_results() {
    let d = tempfile::tempdir().unwrap();
    let scen = d.path().join("scenarios");
    std::fs::create_dir(&scen).unwrap();
    let out = d.path().join("out");
    let last = out.join("sine_with_dwell_fmvss126");
    std::fs::create_dir_all(&last).unwrap();
    for f in ["comparison.json", "comparison.md", "roll.png"] {
        std::fs::write(last.join(f), "old").unwrap();
    }
    let o = bounded(
        &[
            "compare",
            "--suite",
            "handling",
            "--scenarios-dir",
            s(&scen),
            "--out",
            s(&out),
        ],
        60,
    );
    refused(&o, "a suite without its scenarios");
    for f in ["comparison.json", "comparison.md", "roll.png"] {
        assert!(!last.join(f).exists(), "{f} of an earlier suite is left");
    }
}

/// A full disk (here: a file size limit, which fails writes the same way) half-way
/// through a comparison's outputs leaves none of them.
#[test]
fn a_full_disk_leaves_no_part_of_a_comparison() {
    let out = tempfile::tempdir().unwrap();
    // 64 blocks of 512 B: comparison.md fits, a plot does not.
    let o = with_file_size_limit(
        64,
        &format!(
            "compare scenarios/quarter_car_bump.toml --set duration_s=0.5 --out '{}'",
            out.path().display()
        ),
        "compare on a full disk",
    );
    let err = refused(&o, "compare on a full disk");
    let left: Vec<PathBuf> = std::fs::read_dir(out.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(
        left.is_empty(),
        "left after the failed compare: {left:?} ({err})"
    );
}

/// Issue 25, second round: a pipe as an input (the shell's `<(…)` gives `/dev/fd/63`, which
/// can be read once and has no size) is refused before anything is read, saying what it
/// is and how to pass the data instead: the one reader refuses it for every input, so no
/// input is half-read on its second read (`metrics comfort` reads its CSV twice, a
/// damper's kind was read before the damper). A FIFO with a writer waiting behind it is
/// refused the same way, without blocking either side.
#[test]
fn a_pipe_as_an_input_is_refused_saying_how_to_pass_it() {
    let d = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_vsasim");
    let out = d.path().join("o");
    for (what, args) in [
        (
            "road --points <(…)",
            format!(
                "road roads/flat.toml --points <(printf 'x_m,y_m\\n1,0\\n') --out '{}'",
                out.display()
            ),
        ),
        (
            "metrics comfort --input <(…)",
            "metrics comfort --input <(printf 'time_s,a\\n0,1\\n') --column a --weighting wk"
                .to_string(),
        ),
        (
            "run <(…)",
            format!(
                "run <(cat scenarios/quarter_car_bump.toml) --out '{}'",
                out.display()
            ),
        ),
    ] {
        let (o, _) = bounded_cmd(
            Command::new("bash")
                .arg("-c")
                .arg(format!("exec '{exe}' {args}"))
                .current_dir(root()),
            what,
            30,
        );
        let err = refused(&o, what);
        assert!(
            err.contains("/dev/fd/")
                && err.contains("a FIFO")
                && err.contains("<(…)")
                && err.contains("write it to a file first"),
            "{what}: {err}"
        );
    }
    // A FIFO with a writer waiting on it: refused, and the writer released by the test.
    let fifo = d.path().join("points.csv");
    mkfifo(&fifo);
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) {
                let _ = f.write_all(b"x_m,y_m\n1,0\n");
            }
        })
    };
    let o = bounded(
        &[
            "road",
            "roads/flat.toml",
            "--points",
            s(&fifo),
            "--out",
            s(&out),
        ],
        30,
    );
    let err = refused(&o, "a FIFO with a writer");
    assert!(err.contains("points.csv") && err.contains("FIFO"), "{err}");
    // Open the reading end so that the writer's open returns.
    let mut r = std::fs::File::open(&fifo).unwrap();
    let mut sink = Vec::new();
    let _ = r.read_to_end(&mut sink);
    writer.join().unwrap();
}

/// Issue 25, second round: an output write that fails (here under a file-size limit,
/// which fails writes as a full disk does, root-free) names the file being written and the
/// cause, wherever it fails: the time series streamed during the run (it said only "No
/// space left on device"), a PNG (the encoder's error buried the cause), the metrics. The
/// full-disk wording itself (ENOSPC naming the directory) is checked by `output`'s unit
/// tests.
#[test]
fn a_failed_output_write_names_the_file_and_the_cause() {
    // (file-size limit in 512-byte blocks, run length, the output that cannot be written)
    for (blocks, duration, file) in [
        (64, "3", "timeseries.csv"),
        (250, "0.5", "damper_fv_fl.png"),
    ] {
        let out = tempfile::tempdir().unwrap();
        let o = with_file_size_limit(
            blocks,
            &format!(
                "run scenarios/quarter_car_bump.toml --set duration_s={duration} --out '{}'",
                out.path().display()
            ),
            &format!("run with {file} beyond the limit"),
        );
        let err = refused(&o, file);
        let dest = out.path().join(file);
        assert!(
            err.contains(&format!("cannot write {}: File too large", dest.display()))
                && err.contains("file-size limit")
                && !err.contains("ImageError"),
            "{file}: {err}"
        );
        assert!(!out.path().join("metrics.json").exists());
    }
}
