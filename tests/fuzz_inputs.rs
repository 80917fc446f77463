//! Fuzzing every kind of input file (proptest-driven, stable Rust): each case takes one
//! shipped file — scenario, road, vehicle TOML, URDF, damper TOML, tyre TOML, a road CSV
//! and a damper F–V CSV — mutates it (a number replaced by NaN, ±inf, 0, a negative, a
//! huge or a tiny value, or scaled by 1e±3/1e±6; a line deleted or doubled; the file cut
//! short; an invisible character before a number; a byte-order mark at the start; a
//! 100 kB line), loads it as the program does and, where it loads, runs a short simulation
//! or evaluates it. Property: no panic, no hang (each case has a time limit), and either an
//! error that names the file (or a divergence, with its time and signal) or finite,
//! plausible output. An error is bounded (it never echoes the 100 kB line) and names an
//! inserted invisible character; a byte-order mark changes nothing; a run starts from a
//! rest state inside its strokes.
//!
//! Cases per file kind: `VSASIM_FUZZ_CASES` (default 48). The seed is fixed (CI is
//! reproducible); `VSASIM_FUZZ_SEED=N` draws other cases, `VSASIM_FUZZ_SEED=random` new
//! ones each run. Each test prints how many cases ran and how they ended. A failure shows
//! the mutation (proptest shrinks it) and the file it was applied to.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};

use vsasim::damper::{DamperSpec, load_damper};
use vsasim::road::load_road;
use vsasim::sim::report::run_metrics;
use vsasim::sim::{Observer, RunSetup, Sample, Scenario, run};
use vsasim::vehicle::VehicleWorld;

mod common;

/// How one file is changed.
#[derive(Debug, Clone)]
enum Mutation {
    /// The k-th numeric token (mod their count) becomes this text.
    Number(usize, String),
    /// The k-th number scaled by 10^e.
    Scale(usize, i32),
    /// Delete line k (mod the line count).
    DeleteLine(usize),
    /// Write line k twice.
    DuplicateLine(usize),
    /// Keep only this fraction (per mille) of the bytes.
    Truncate(u16),
    /// This invisible character put before the k-th number.
    Invisible(usize, char),
    /// A UTF-8 byte-order mark at the start (as Windows editors write): must change
    /// nothing.
    Bom,
    /// A line of 100,000 characters inserted before line k: no error may echo it.
    LongLine(usize),
}

/// Longest error a case may give, bytes (a 100 kB line inserted must not be echoed).
const MAX_ERROR_BYTES: usize = 8000;

fn mutation() -> impl Strategy<Value = Mutation> {
    let values = prop::sample::select(vec![
        "nan", "NaN", "inf", "-inf", "0", "0.0", "-1", "-0.5", "1e300", "-1e300", "1e-300", "1e9",
        "-1e9", "1e-9", "12345678", "2", "99999",
    ]);
    // A byte-order mark out of place, zero-width space, no-break space, word joiner.
    let invisible = prop::sample::select(vec!['\u{feff}', '\u{200b}', '\u{a0}', '\u{2060}']);
    prop_oneof![
        6 => (any::<usize>(), values).prop_map(|(k, v)| Mutation::Number(k, v.to_string())),
        3 => (any::<usize>(), prop::sample::select(vec![-6, -3, 3, 6])).prop_map(|(k, e)| Mutation::Scale(k, e)),
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (0u16..1000).prop_map(Mutation::Truncate),
        1 => (any::<usize>(), invisible).prop_map(|(k, c)| Mutation::Invisible(k, c)),
        1 => Just(Mutation::Bom),
        1 => any::<usize>().prop_map(Mutation::LongLine),
    ]
}

/// Byte ranges of the numeric tokens of `text` (outside comments).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_comment = false;
    while i < b.len() {
        let c = b[i];
        if c == b'\n' {
            in_comment = false;
        }
        if c == b'#' {
            in_comment = true;
        }
        let starts = (c.is_ascii_digit()
            || c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts && !in_comment {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || b[i] == b'.'
                    || b[i] == b'e'
                    || b[i] == b'E'
                    || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &str, m: &Mutation) -> String {
    match m {
        Mutation::Number(k, v) => {
            let n = numbers(text);
            if n.is_empty() {
                return text.to_string();
            }
            let (a, b) = n[k % n.len()];
            format!("{}{v}{}", &text[..a], &text[b..])
        }
        Mutation::Scale(k, e) => {
            let n = numbers(text);
            if n.is_empty() {
                return text.to_string();
            }
            let (a, b) = n[k % n.len()];
            let v: f64 = text[a..b].parse().unwrap_or(1.0);
            let scaled = v * 10f64.powi(*e);
            let s = if text[a..b].contains(['.', 'e', 'E']) {
                format!("{scaled:e}")
            } else {
                format!("{}", scaled.round() as i64)
            };
            format!("{}{s}{}", &text[..a], &text[b..])
        }
        Mutation::DeleteLine(k) | Mutation::DuplicateLine(k) => {
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                return text.to_string();
            }
            let k = k % lines.len();
            let mut out = Vec::new();
            for (i, l) in lines.iter().enumerate() {
                if i == k && matches!(m, Mutation::DeleteLine(_)) {
                    continue;
                }
                out.push(*l);
                if i == k && matches!(m, Mutation::DuplicateLine(_)) {
                    out.push(*l);
                }
            }
            out.join("\n") + "\n"
        }
        Mutation::Truncate(per_mille) => {
            let mut end = text.len() * *per_mille as usize / 1000;
            while !text.is_char_boundary(end) {
                end -= 1;
            }
            text[..end].to_string()
        }
        Mutation::Invisible(k, c) => {
            let n = numbers(text);
            if n.is_empty() {
                return text.to_string();
            }
            let (a, _) = n[k % n.len()];
            format!("{}{c}{}", &text[..a], &text[a..])
        }
        Mutation::Bom => format!("\u{feff}{text}"),
        Mutation::LongLine(k) => {
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            let k = k % (lines.len() + 1);
            lines.insert(k, "x".repeat(100_000));
            lines.join("\n") + "\n"
        }
    }
}

/// A private copy of the shipped inputs, plus a road CSV and a damper F–V CSV.
struct Tree {
    dir: tempfile::TempDir,
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}

impl Tree {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        for d in ["vehicles", "roads", "scenarios"] {
            copy_dir(&common::root().join(d), &dir.path().join(d));
        }
        let mut csv = String::from("x_m,z_left_m,z_right_m\n");
        for i in 0..400 {
            let x = i as f64 * 0.5;
            csv += &format!(
                "{x},{:.5},{:.5}\n",
                0.01 * (0.3 * x).sin(),
                0.008 * (0.2 * x).cos()
            );
        }
        std::fs::write(dir.path().join("roads/profile.csv"), csv).unwrap();
        std::fs::write(
            dir.path().join("roads/csv_road.toml"),
            "name = \"csv\"\nfriction = 1.0\n[surface]\nkind = \"csv\"\nfile = \"profile.csv\"\ntrack_width_m = 1.5\n",
        )
        .unwrap();
        std::fs::write(
            dir.path().join("vehicles/dampers/fv.csv"),
            "velocity_m_s,force_n\n-1.0,-900\n-0.3,-500\n0.0,0\n0.3,900\n1.0,1700\n",
        )
        .unwrap();
        Self { dir }
    }
    fn path(&self, rel: &str) -> PathBuf {
        self.dir.path().join(rel)
    }
}

/// What a case did.
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    cases: usize,
    errors: usize,
    ok: usize,
}

/// Every number in a metrics document is finite (null allowed), and the headline values
/// are plausible.
fn plausible(v: &serde_json::Value) -> Result<(), String> {
    // serde_json writes a NaN as null: every null must be one of the metrics that are null
    // with a reason (under its group's `null_reasons`) or an event that did not happen.
    fn walk(v: &serde_json::Value, at: &str) -> Result<(), String> {
        match v {
            serde_json::Value::Number(n) => match n.as_f64() {
                Some(x) if x.is_finite() => Ok(()),
                _ => Err(format!("{at} = {n} is not finite")),
            },
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    if x.is_null() {
                        let explained = m
                            .get("null_reasons")
                            .and_then(|r| r.get(k))
                            .is_some_and(|r| r.is_string());
                        let no_event = k.starts_with("first_") && k.ends_with("lift_s");
                        if !(explained || no_event) {
                            return Err(format!("{at}/{k} is null without a reason (a NaN?)"));
                        }
                    }
                    walk(x, &format!("{at}/{k}"))?;
                }
                Ok(())
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{at}[{i}]"))?;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    walk(v, "")?;
    let f = |p: &str| {
        v.pointer(p)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(0.0)
    };
    if f("/comfort/aw_z_m_s2") > 50.0 {
        return Err(format!("seat a_w {} m/s²", f("/comfort/aw_z_m_s2")));
    }
    if f("/handling/peak_lateral_accel_m_s2") > 30.0 * 9.81 {
        return Err("lateral acceleration beyond 30 g".into());
    }
    Ok(())
}

/// Run `check` on a thread with a time limit: a hang is a failure.
fn bounded<F>(what: String, check: F) -> Result<Result<(), String>, TestCaseError>
where
    F: FnOnce() -> Result<(), String> + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(check));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(Duration::from_secs(120)) {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(_)) => Err(TestCaseError::fail(format!("panic: {what}"))),
        Err(_) => Err(TestCaseError::fail(format!("no answer in 120 s: {what}"))),
    }
}

/// An error is clear when it names a file of the tree (with its key or element), or says
/// the run diverged or its step is too large, with where and why.
fn clear(msg: &str, tree: &Path) -> bool {
    let tree = tree.to_string_lossy();
    !msg.trim().is_empty()
        && (msg.contains(tree.as_ref())
            || msg.contains("the run diverged at t =")
            || msg.contains("is too large for the")
            || msg.contains("non-finite state of"))
}

/// The runner's seed (see the module docs).
fn seed() -> RngSeed {
    match std::env::var("VSASIM_FUZZ_SEED").ok().as_deref() {
        Some("random") => RngSeed::Random,
        Some(s) => RngSeed::Fixed(s.parse().unwrap_or(2026)),
        None => RngSeed::Fixed(2026),
    }
}

/// Fuzz the file `rel` of a fresh tree: every case mutates it, runs `action` on the tree
/// (`Err` = the program's error text), and checks the property.
fn fuzz(rel: &'static str, action: fn(&Path) -> Result<Option<serde_json::Value>, String>) {
    let cases = std::env::var("VSASIM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(48);
    let tree = Tree::new();
    let original = std::fs::read_to_string(tree.path(rel)).unwrap();
    // The unmutated file must pass: otherwise every case would be rejected for a reason
    // that has nothing to do with its mutation.
    if let Err(e) = action(tree.dir.path()).and_then(|m| m.map_or(Ok(()), |m| plausible(&m))) {
        panic!("{rel}: the shipped file itself fails the case: {e}");
    }
    let tally = std::sync::Arc::new(std::sync::Mutex::new(Tally::default()));
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: seed(),
        ..Config::default()
    });
    let root = tree.dir.path().to_path_buf();
    let result = runner.run(&mutation(), |m| {
        let text = apply(&original, &m);
        std::fs::write(tree.path(rel), &text).unwrap();
        let root2 = root.clone();
        let m2 = m.clone();
        let outcome = bounded(format!("{rel} with {m:?}"), move || match action(&root2) {
            Ok(Some(metrics)) => plausible(&metrics).map(|_| ()),
            Ok(None) => Ok(()),
            Err(e) if matches!(m2, Mutation::Bom) => Err(format!(
                "a byte-order mark at the start made the file fail: {e}"
            )),
            Err(e) if e.len() > MAX_ERROR_BYTES => Err(format!(
                "an error of {} bytes (echoing the input?): {}…",
                e.len(),
                &e[..e.floor_char_boundary(600)]
            )),
            Err(e)
                if matches!(m2, Mutation::Invisible(..))
                    && clear(&e, &root2)
                    && !e.contains("U+") =>
            {
                Err(format!("the invisible character is not named: {e}"))
            }
            Err(e) if clear(&e, &root2) => Err(String::new()),
            Err(e) => Err(format!("unclear error: {e}")),
        })?;
        let mut t = tally.lock().unwrap();
        t.cases += 1;
        match outcome {
            Ok(()) => t.ok += 1,
            Err(e) if e.is_empty() => t.errors += 1,
            Err(e) => {
                return Err(TestCaseError::fail(format!("{rel} with {m:?}: {e}")));
            }
        }
        Ok(())
    });
    std::fs::write(tree.path(rel), &original).unwrap();
    let t = *tally.lock().unwrap();
    eprintln!(
        "fuzz {rel}: {} cases ran ({} rejected with a clear error, {} ran to finite, plausible output)",
        t.cases, t.errors, t.ok
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// A short run of `scenario` (relative to the tree) and its metrics.
fn short_run(root: &Path, scenario: &str) -> Result<Option<serde_json::Value>, String> {
    let sc = Scenario::load(
        &root.join(scenario),
        &["duration_s=0.4".into(), "settle_s=0.3".into()],
    )
    .map_err(|e| format!("{e:#}"))?;
    metrics_of(sc)
}

/// The first step of a run: each corner's wheel travel and damper piston position, m.
#[derive(Default)]
struct FirstStep(Option<Vec<(f64, f64)>>);

impl Observer for FirstStep {
    fn observe_step(&mut self, s: &Sample, _w: &VehicleWorld) -> anyhow::Result<()> {
        if self.0.is_none() {
            self.0 = Some(
                s.corners
                    .iter()
                    .map(|c| (c.suspension_travel_m, c.damper_position_m))
                    .collect(),
            );
        }
        Ok(())
    }
}

/// Run `sc` with its own damper and return its metrics. The run must start from a rest
/// state a vehicle can be in (issue 25): every wheel inside its stops' solid points and
/// every piston inside its damper's stroke (1 mm allowed for the first step's motion).
fn metrics_of(sc: Scenario) -> Result<Option<serde_json::Value>, String> {
    let setup = RunSetup::load(sc, None).map_err(|e| format!("{e:#}"))?;
    let mut first = FirstStep::default();
    let r = run(&setup, &mut [&mut first], false).map_err(|e| format!("{e:#}"))?;
    for ((c, d), (travel, piston)) in setup
        .vehicle
        .corners
        .iter()
        .zip(&setup.dampers)
        .zip(first.0.unwrap_or_default())
    {
        let (bump, rebound) = (c.stops.bump.solid_m(), c.stops.rebound.solid_m());
        let stroke = d.travel_range_m();
        if travel > bump + 1e-3
            || travel < -rebound - 1e-3
            || stroke.is_some_and(|(lo, hi)| piston < lo - 1e-3 || piston > hi + 1e-3)
        {
            return Err(format!(
                "the run started from an impossible rest: corner {} at {:.1} mm of wheel travel (stops solid at -{:.1} and {:.1} mm), piston at {:.1} mm (stroke {stroke:?})",
                c.id.as_str(),
                travel * 1e3,
                rebound * 1e3,
                bump * 1e3,
                piston * 1e3
            ));
        }
    }
    Ok(Some(run_metrics(&setup, &r)))
}

#[test]
fn fuzz_scenario_files() {
    fuzz("scenarios/sharp_turn_80kph.toml", |root| {
        let sc = Scenario::load(&root.join("scenarios/sharp_turn_80kph.toml"), &[])
            .map_err(|e| format!("{e:#}"))?;
        // Bound the cost of a case whatever the mutation made of the duration.
        let sc = Scenario {
            duration_s: sc.duration_s.min(0.4),
            settle_s: sc.settle_s.min(0.3),
            metrics_start_s: sc.metrics_start_s.min(0.1),
            ..sc
        };
        metrics_of(sc)
    });
}

#[test]
fn fuzz_step_steer_scenarios() {
    fuzz("scenarios/step_steer_80kph.toml", |root| {
        let sc = Scenario::load(&root.join("scenarios/step_steer_80kph.toml"), &[])
            .map_err(|e| format!("{e:#}"))?;
        let sc = Scenario {
            duration_s: sc.duration_s.min(1.5),
            settle_s: sc.settle_s.min(0.3),
            ..sc
        };
        metrics_of(sc)
    });
}

#[test]
fn fuzz_obstacle_roads() {
    fuzz("roads/pothole.toml", |root| {
        let road = load_road(&root.join("roads/pothole.toml")).map_err(|e| format!("{e:#}"))?;
        for i in 0..400 {
            let h = vsasim::road::Road::height_m(&road, i as f64 * 0.11, 0.75);
            if !h.is_finite() || h.abs() > 1.0 {
                return Err(format!("road height {h}"));
            }
        }
        Ok(None)
    });
}

#[test]
fn fuzz_road_files() {
    fuzz("roads/bump.toml", |root| {
        let road = load_road(&root.join("roads/bump.toml")).map_err(|e| format!("{e:#}"))?;
        for i in 0..200 {
            let (x, y) = (i as f64 * 0.37 - 5.0, (i % 7) as f64 * 0.5 - 1.5);
            let h = vsasim::road::Road::height_m(&road, x, y);
            if !h.is_finite() || h.abs() > 1.0 {
                return Err(format!("road height {h} at ({x}, {y})"));
            }
        }
        Ok(None)
    });
}

#[test]
fn fuzz_random_road_files() {
    fuzz("roads/iso8608_c.toml", |root| {
        let road = load_road(&root.join("roads/iso8608_c.toml")).map_err(|e| format!("{e:#}"))?;
        for i in 0..200 {
            let h = vsasim::road::Road::height_m(&road, i as f64 * 1.3, 0.2);
            if !h.is_finite() || h.abs() > 1.0 {
                return Err(format!("road height {h}"));
            }
        }
        Ok(None)
    });
}

#[test]
fn fuzz_road_csv_files() {
    fuzz("roads/profile.csv", |root| {
        let road = load_road(&root.join("roads/csv_road.toml")).map_err(|e| format!("{e:#}"))?;
        for i in 0..200 {
            let h = vsasim::road::Road::height_m(&road, i as f64, -0.75);
            if !h.is_finite() {
                return Err(format!("road height {h}"));
            }
        }
        Ok(None)
    });
}

#[test]
fn fuzz_vehicle_files() {
    fuzz("vehicles/compact_sedan/vehicle.toml", |root| {
        short_run(root, "scenarios/sharp_turn_80kph.toml")
    });
}

#[test]
fn fuzz_urdf_files() {
    fuzz("vehicles/compact_sedan/compact_sedan.urdf", |root| {
        short_run(root, "scenarios/speed_bump_30kph.toml")
    });
}

#[test]
fn fuzz_tire_files() {
    fuzz("vehicles/tires/pacejka_205_60r15.toml", |root| {
        short_run(root, "scenarios/quarter_car_bump.toml")
    });
}

#[test]
fn fuzz_damper_files() {
    fuzz("vehicles/dampers/vsa_li2018.toml", |root| {
        let spec: DamperSpec = format!(
            "vsa:{}",
            root.join("vehicles/dampers/vsa_li2018.toml").display()
        )
        .parse()
        .map_err(|e| format!("{e:#}"))?;
        let d = load_damper(&spec, 20.0).map_err(|e| format!("{e:#}"))?;
        for x in [-0.03, 0.0, 0.03] {
            for v in [-1.0, -0.1, -0.01, 0.0, 0.01, 0.1, 1.0] {
                let f = d.force_n(x, v);
                if !f.is_finite() {
                    return Err(format!("force {f} at x {x} v {v}"));
                }
            }
        }
        Ok(None)
    });
}

#[test]
fn fuzz_damper_csv_files() {
    fuzz("vehicles/dampers/fv.csv", |root| {
        let spec = DamperSpec::File(root.join("vehicles/dampers/fv.csv"));
        let d = load_damper(&spec, 20.0).map_err(|e| format!("{e:#}"))?;
        for v in [-2.0, -0.5, 0.0, 0.5, 2.0] {
            if !d.force_n(0.0, v).is_finite() {
                return Err(format!("force at {v}"));
            }
        }
        Ok(None)
    });
}

#[test]
fn fuzz_set_overrides() {
    // `--set` values: never a panic; every accepted value is the value given.
    let tree = Tree::new();
    let path = tree.path("scenarios/comfort_iso_b_60kph.toml");
    let keys = prop::sample::select(vec![
        "duration_s",
        "dt_s",
        "settle_s",
        "csv_rate_hz",
        "speed.speed_kph",
        "road",
        "name",
        "steering.angle_deg",
        "speed",
    ]);
    let values = "[ -~]{0,12}";
    let mut runner = TestRunner::new(Config {
        cases: 256,
        failure_persistence: None,
        rng_seed: seed(),
        ..Config::default()
    });
    let n = std::cell::Cell::new(0usize);
    runner
        .run(&(keys, values), |(k, v)| {
            n.set(n.get() + 1);
            let r = std::panic::catch_unwind(|| Scenario::load(&path, &[format!("{k}={v}")]));
            prop_assert!(r.is_ok(), "panic for --set {k}={v}");
            if let Ok(Err(e)) = r {
                prop_assert!(!e.to_string().is_empty());
            }
            Ok(())
        })
        .unwrap();
    eprintln!("fuzz --set: {} cases ran", n.get());
}

// ---------------------------------------------------------------------------------------
// Issue 25 §3 (nothing silently ignored): structural mutations of kind-switched tables.
// Kept apart from the numeric/line mutations above.

/// A key of another kind inserted into a table whose kind takes none (`[steering] kind =
/// "none"`, `[surface] kind = "flat"`): every such file must be refused with an error
/// naming the key, never loaded with the key ignored.
#[test]
fn fuzz_keys_given_to_a_kind_that_takes_none() {
    let tree = Tree::new();
    // (file, the table as written, keys other kinds of that table take)
    let cases: [(&str, &str, &[&str]); 2] = [
        (
            "roads/bump.toml",
            "[surface]\nkind = \"flat\"\n",
            &[
                "class",
                "seed",
                "amplitude_m",
                "wavelength_m",
                "file",
                "track_width_m",
                "length_m",
            ],
        ),
        (
            "scenarios/quarter_car_bump.toml",
            "[steering]\nkind = \"none\"\n",
            &[
                "angle_deg",
                "rate_deg_s",
                "start_s",
                "amplitude_deg",
                "frequency_hz",
                "path",
            ],
        ),
    ];
    let values = ["1.0", "3", "\"C\"", "0.0", "-2.5", "\"x.csv\""];
    let mut runner = TestRunner::new(Config {
        cases: 32,
        failure_persistence: None,
        rng_seed: seed(),
        ..Config::default()
    });
    let strategy = (0usize..cases.len(), any::<usize>(), 0usize..values.len());
    let tried = std::cell::Cell::new(0);
    let result = runner.run(&strategy, |(c, k, v)| {
        let (rel, table, keys) = cases[c];
        let key = keys[k % keys.len()];
        let path = tree.path(rel);
        let original = std::fs::read_to_string(common::root().join(rel)).unwrap();
        let base = if original.contains(table) {
            original.clone()
        } else {
            format!("{original}\n{table}")
        };
        let text = base.replacen(table, &format!("{table}{key} = {}\n", values[v]), 1);
        std::fs::write(&path, &text).unwrap();
        let loaded = if rel.starts_with("roads/") {
            load_road(&path).map(|_| ()).map_err(|e| format!("{e:#}"))
        } else {
            Scenario::load(&path, &[])
                .map(|_| ())
                .map_err(|e| format!("{e:#}"))
        };
        std::fs::write(&path, &original).unwrap();
        tried.set(tried.get() + 1);
        match loaded {
            Ok(()) => Err(TestCaseError::fail(format!(
                "{rel}: `{key}` in `{}` was accepted (silently ignored)",
                table.lines().next().unwrap_or("")
            ))),
            Err(e) if e.contains(key) => Ok(()),
            Err(e) => Err(TestCaseError::fail(format!(
                "{rel}: `{key}` refused without naming it: {e}"
            ))),
        }
    });
    eprintln!(
        "fuzz keys given to a kind that takes none: {} cases",
        tried.get()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------------------------------
// Structural mutations (issue 25 §1): deep nesting, the class of input that made a
// recursive parser overflow its stack (a URDF nested 200,000 deep aborted the process).
// Kept apart from the value mutations above; the same property holds: a clear error
// naming the file, or finite, plausible output, and never an abort or a hang.
// ---------------------------------------------------------------------------------------

/// How a file's structure is changed.
#[derive(Debug, Clone)]
enum Structural {
    /// XML: `depth` nested unknown elements before the k-th closing tag.
    XmlNest(usize, usize),
    /// TOML: a key holding an array nested `depth` deep, at the start of line k.
    TomlArray(usize, usize),
    /// TOML: a key holding an inline table nested `depth` deep, at the start of line k.
    TomlInline(usize, usize),
    /// TOML: a dotted key of `depth` parts, at the start of line k.
    TomlDotted(usize, usize),
}

fn structural(xml: bool) -> BoxedStrategy<Structural> {
    // Around the limit (64) and far beyond it.
    let depth = prop::sample::select(vec![2usize, 63, 64, 65, 1_000, 200_000]);
    if xml {
        (any::<usize>(), depth)
            .prop_map(|(k, d)| Structural::XmlNest(k, d))
            .boxed()
    } else {
        prop_oneof![
            (any::<usize>(), depth.clone()).prop_map(|(k, d)| Structural::TomlArray(k, d)),
            (any::<usize>(), depth.clone()).prop_map(|(k, d)| Structural::TomlInline(k, d)),
            (any::<usize>(), depth).prop_map(|(k, d)| Structural::TomlDotted(k, d)),
        ]
        .boxed()
    }
}

fn apply_structural(text: &str, m: &Structural) -> String {
    let at_line = |k: usize, insert: String| {
        let lines: Vec<&str> = text.lines().collect();
        let k = k % (lines.len() + 1);
        let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        out.insert(k, insert);
        out.join("\n") + "\n"
    };
    match *m {
        Structural::XmlNest(k, d) => {
            let closes: Vec<usize> = text.match_indices("</").map(|(i, _)| i).collect();
            let at = if closes.is_empty() {
                text.len()
            } else {
                closes[k % closes.len()]
            };
            format!(
                "{}{}{}{}",
                &text[..at],
                "<nested>".repeat(d),
                "</nested>".repeat(d),
                &text[at..]
            )
        }
        Structural::TomlArray(k, d) => {
            at_line(k, format!("nested = {}1{}", "[".repeat(d), "]".repeat(d)))
        }
        Structural::TomlInline(k, d) => at_line(
            k,
            format!("nested = {}1{}", "{ a = ".repeat(d), " }".repeat(d)),
        ),
        Structural::TomlDotted(k, d) => at_line(k, format!("{} = 1", vec!["a"; d].join("."))),
    }
}

/// Fuzz the structure of the file `rel` (see the block's comment); `VSASIM_FUZZ_CASES / 4`
/// cases (at least 8).
fn fuzz_structure(
    rel: &'static str,
    action: fn(&Path) -> Result<Option<serde_json::Value>, String>,
) {
    let cases = std::env::var("VSASIM_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(48)
        .div_ceil(4)
        .max(8);
    let tree = Tree::new();
    let original = std::fs::read_to_string(tree.path(rel)).unwrap();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: seed(),
        ..Config::default()
    });
    let root = tree.dir.path().to_path_buf();
    let tally = std::sync::Arc::new(std::sync::Mutex::new(Tally::default()));
    let result = runner.run(&structural(rel.ends_with(".urdf")), |m| {
        std::fs::write(tree.path(rel), apply_structural(&original, &m)).unwrap();
        let root2 = root.clone();
        let what = format!("{rel} with {m:?}");
        let outcome = bounded(what.clone(), move || match action(&root2) {
            Ok(Some(metrics)) => plausible(&metrics).map(|_| ()),
            Ok(None) => Ok(()),
            Err(e) if clear(&e, &root2) => Err(String::new()),
            Err(e) => Err(format!("unclear error: {e}")),
        })?;
        let mut t = tally.lock().unwrap();
        t.cases += 1;
        match outcome {
            Ok(()) => t.ok += 1,
            Err(e) if e.is_empty() => t.errors += 1,
            Err(e) => return Err(TestCaseError::fail(format!("{what}: {e}"))),
        }
        Ok(())
    });
    std::fs::write(tree.path(rel), &original).unwrap();
    let t = *tally.lock().unwrap();
    eprintln!(
        "fuzz structure of {rel}: {} cases ran ({} rejected with a clear error, {} ran to finite, plausible output)",
        t.cases, t.errors, t.ok
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn fuzz_structure_of_urdf_files() {
    fuzz_structure("vehicles/quarter_car/quarter_car.urdf", |root| {
        short_run(root, "scenarios/quarter_car_bump.toml")
    });
}

#[test]
fn fuzz_structure_of_toml_files() {
    for rel in [
        "scenarios/quarter_car_bump.toml",
        "roads/bump.toml",
        "vehicles/quarter_car/vehicle.toml",
        "vehicles/tires/pacejka_205_60r15.toml",
    ] {
        fuzz_structure(rel, |root| {
            short_run(root, "scenarios/quarter_car_bump.toml")
        });
    }
}
