//! FMVSS No. 126 (49 CFR 571.126) run as the standard runs it: the slowly increasing steer
//! left and right (S7.6) at 80 km/h, A from each (S7.6.1), then the sine with dwell series
//! (S7.9) in both directions, every run judged by S5.2.1–S5.2.3
//! ([`crate::metrics::fmvss126`]).
//!
//! The runs are the shipped scenarios `scenarios/slowly_increasing_steer_fmvss126.toml`
//! and `scenarios/sine_with_dwell_fmvss126.toml` with the vehicle, load case, damper and
//! the direction or amplitude set on them: `vsasim run SCENARIO --set
//! steering.amplitude_deg=-42.5` repeats any one of them. The standard's three runs per
//! direction of the slowly increasing steer are one here: a simulation repeats itself
//! exactly, and the mean of three equal |A| is that |A|.
//!
//! Outputs, all under the output directory:
//! - `sis/left/`, `sis/right/`: each run's `timeseries.csv` and `metrics.json` (A in
//!   `handling.slowly_increasing_steer`); `sis/timeseries.csv`: the left run's series
//!   again (the first run of the procedure); `sis/sis_fit.png`: lateral acceleration
//!   against steering-wheel angle with the fitted lines.
//! - `swd/<left|right>_<amplitude>/metrics.json` (and `timeseries.csv` when asked):
//!   each sine with dwell run; `<amplitude>` is the magnitude in degrees as `%06.2f`.
//! - `fmvss126.json`, `fmvss126.md`: A, the series, each run's figures and verdict, the
//!   overall verdict; `fmvss126_ratios.png`, `fmvss126_displacement.png`.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context;
use serde_json::{Map, Value, json};

use crate::metrics::fmvss126 as std126;
use crate::output::OutputDir;
use crate::plot::{Band, Series, line_plot};
use crate::sim::report::run_metrics;
use crate::sim::{CsvObserver, Observer, RunEnd, RunSetup, Sample, Scenario, run};

/// The slowly increasing steer scenario (shipped file, relative to the data directory).
pub const SIS_SCENARIO: &str = "scenarios/slowly_increasing_steer_fmvss126.toml";
/// The sine with dwell scenario.
pub const SWD_SCENARIO: &str = "scenarios/sine_with_dwell_fmvss126.toml";
/// The vehicle when none is named.
pub const DEFAULT_VEHICLE: &str = "vehicles/compact_sedan/vehicle.toml";

/// What one run directory holds (removed first).
const RUN_OUTPUTS: [&str; 2] = ["metrics.json", "timeseries.csv"];
/// What the procedure writes at the top of its directory (removed first).
const OUTPUTS: [&str; 4] = [
    "fmvss126.json",
    "fmvss126.md",
    "fmvss126_ratios.png",
    "fmvss126_displacement.png",
];

/// How to run the procedure.
#[derive(Debug, Clone)]
pub struct Options {
    /// Vehicle file.
    pub vehicle: PathBuf,
    /// Damper on every corner (a damper name or file), else the vehicle's own.
    pub damper: Option<String>,
    /// Load case of the vehicle.
    pub load_case: Option<String>,
    /// GVWR for S5.2.3's limit, kg; `None`: the vehicle's mass as run (vsasim has no
    /// GVWR), said so in the report.
    pub gvwr_kg: Option<f64>,
    /// Write each sine with dwell run's time series too.
    pub timeseries: bool,
    /// Run only this many amplitudes of the series, spread over it (first and last
    /// kept): for tests and quick looks; the verdict is then not the standard's.
    pub series_limit: Option<usize>,
    /// Worker threads for the sine with dwell runs.
    pub threads: usize,
    /// Print progress on standard error.
    pub progress: bool,
}

/// Direction of the first steer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Counterclockwise (positive steering-wheel angle).
    Left,
    /// Clockwise.
    Right,
}

impl Direction {
    /// `left` / `right`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Left => "left",
            Self::Right => "right",
        }
    }
    /// +1 left, −1 right.
    pub fn sign(self) -> f64 {
        match self {
            Self::Left => 1.0,
            Self::Right => -1.0,
        }
    }
}

const DIRECTIONS: [Direction; 2] = [Direction::Left, Direction::Right];

/// `count` indices spread evenly over `0..len` (first and last included).
fn spread(len: usize, count: usize) -> Vec<usize> {
    if count >= len {
        return (0..len).collect();
    }
    if count <= 1 {
        return vec![0];
    }
    let mut v: Vec<usize> = (0..count)
        .map(|i| ((i * (len - 1)) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    v.dedup();
    v
}

/// Directory name of a sine with dwell run.
pub fn run_dir_name(direction: Direction, amplitude_deg: f64) -> String {
    format!("{}_{:06.2}", direction.as_str(), amplitude_deg)
}

/// A scenario of the procedure: the shipped file with `overrides`, then the vehicle and
/// load case set.
fn scenario(file: &str, overrides: &[String], opts: &Options) -> anyhow::Result<Scenario> {
    let path = crate::damper::shipped_path(file);
    let mut s = Scenario::load(&path, overrides)
        .with_context(|| format!("the procedure's scenario {}", path.display()))?;
    s.vehicle = opts.vehicle.clone();
    if let Some(c) = &opts.load_case {
        s.load_case = Some(c.clone());
    }
    Ok(s)
}

/// `base`'s vehicle, dampers and road with another scenario of the same vehicle, road
/// and damper settings (built once, not per run).
fn sibling(base: &RunSetup, scenario: Scenario) -> anyhow::Result<RunSetup> {
    let b = &base.scenario;
    if scenario.road != b.road
        || scenario.exact_damper != b.exact_damper
        || scenario.damper_heat != b.damper_heat
    {
        anyhow::bail!(
            "{} and {} differ in road or damper settings: the procedure builds the vehicle once for both",
            b.path.display(),
            scenario.path.display()
        );
    }
    Ok(RunSetup {
        scenario,
        vehicle: base.vehicle.clone(),
        dampers: base.dampers.clone(),
        damper_name: base.damper_name.clone(),
        road: base.road.clone(),
    })
}

/// One finished run: its metrics and its record.
struct Done {
    metrics: Value,
    samples: Vec<Sample>,
    end: RunEnd,
}

/// Run `setup`, its time series to `dir/timeseries.csv` if `csv`, its metrics to
/// `dir/metrics.json` (last).
fn run_one(setup: &RunSetup, dir: &Path, csv: bool) -> anyhow::Result<Done> {
    let out = OutputDir::prepare(dir, &RUN_OUTPUTS, &[])?;
    let mut writer = if csv {
        Some(CsvObserver::new(
            &out.join("timeseries.csv"),
            setup.scenario.csv_rate_hz,
            setup.scenario.dt_s,
        )?)
    } else {
        None
    };
    let mut obs: Vec<&mut dyn Observer> = Vec::new();
    if let Some(w) = writer.as_mut() {
        obs.push(w);
    }
    let r = run(setup, &mut obs, false)?;
    let metrics = run_metrics(setup, &r);
    if let Some(w) = writer {
        w.commit()?;
    }
    crate::output::write_json(&out.join("metrics.json"), &metrics)?;
    Ok(Done {
        metrics,
        samples: r.record.samples().to_vec(),
        end: r.end,
    })
}

/// One sine with dwell run of the series, as reported.
#[derive(Debug, Clone)]
struct SwdRun {
    direction: Direction,
    amplitude_deg: f64,
    dir: String,
    figures: std126::SwdFigures,
    verdict: std126::RunVerdict,
    /// The run's error (a divergence), if it did not finish.
    error: Option<String>,
    rollover_s: Option<f64>,
    peak_yaw_rate_deg_s: Option<f64>,
    wall_time_s: f64,
}

fn f64_at(v: &Value, pointer: &str) -> Option<f64> {
    v.pointer(pointer).and_then(Value::as_f64)
}

/// The outcome of the procedure, as written to `fmvss126.json`.
pub struct Outcome {
    /// The report.
    pub json: Value,
    /// Did the vehicle pass (the full series, every run)?
    pub pass: bool,
    /// Runs that did not finish (diverged), with their errors.
    pub errors: Vec<String>,
}

/// Run the procedure into `out_dir`.
pub fn run_procedure(opts: &Options, out_dir: &Path) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    if let Some(g) = opts.gvwr_kg
        && !(g.is_finite() && g > 0.0)
    {
        anyhow::bail!("--gvwr-kg: {g} is not a positive mass in kg");
    }
    if opts.series_limit == Some(0) {
        anyhow::bail!(
            "--series-limit: 0 runs; give at least 1 (or leave it out for the full series)"
        );
    }
    if opts.threads == 0 {
        anyhow::bail!("--threads: 0; give at least 1");
    }
    if !opts.vehicle.is_file() {
        anyhow::bail!(
            "vehicle {}: no such file (give a vehicle.toml or its directory)",
            opts.vehicle.display()
        );
    }
    let out = OutputDir::prepare(out_dir, &OUTPUTS, &[])?;
    let sis_dir = OutputDir::prepare(&out.join("sis"), &["timeseries.csv", "sis_fit.png"], &[])?;
    // Earlier sine with dwell runs (another A gives other amplitudes): their files go.
    let swd_root = out.join("swd");
    std::fs::create_dir_all(&swd_root)
        .with_context(|| format!("cannot create {}", swd_root.display()))?;
    if let Ok(entries) = std::fs::read_dir(&swd_root) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if e.file_type().is_ok_and(|t| t.is_dir())
                && (name.starts_with("left_") || name.starts_with("right_"))
            {
                OutputDir::prepare(&e.path(), &RUN_OUTPUTS, &[])?;
                // Left in place if something else is in it.
                let _ = std::fs::remove_dir(e.path());
            }
        }
    }

    // S7.6: slowly increasing steer, left and right.
    let sis_scenarios: Vec<Scenario> = DIRECTIONS
        .iter()
        .map(|d| {
            scenario(
                SIS_SCENARIO,
                &[format!(
                    "steering.rate_deg_s={}",
                    d.sign() * std126::SIS_RATE_DEG_S
                )],
                opts,
            )
        })
        .collect::<anyhow::Result<_>>()?;
    if let Some(d) = &opts.damper {
        d.parse::<crate::damper::DamperSpec>()
            .with_context(|| format!("--damper `{d}`"))?;
    }
    // Vehicle and load-case errors name their file and key themselves.
    let base = RunSetup::load(sis_scenarios[0].clone(), opts.damper.as_deref())?;
    let mut sis_setups = vec![];
    for s in sis_scenarios {
        sis_setups.push(sibling(&base, s)?);
    }
    if opts.progress {
        eprintln!(
            "fmvss126: {} with {}: slowly increasing steer (S7.6) left and right, 80 km/h, 13.5 °/s to 0.5 g",
            base.vehicle.name, base.damper_name
        );
    }
    let sis_results: Vec<anyhow::Result<Done>> = std::thread::scope(|scope| {
        let handles: Vec<_> = DIRECTIONS
            .iter()
            .zip(&sis_setups)
            .map(|(d, setup)| {
                let dir = sis_dir.join(d.as_str());
                scope.spawn(move || run_one(setup, &dir, true))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("the run panicked")))
            })
            .collect()
    });
    let mut sis = Vec::new();
    for (d, r) in DIRECTIONS.iter().zip(sis_results) {
        let done = r.with_context(|| {
            format!(
                "slowly increasing steer, {}: the run did not finish (its output is in {})",
                d.as_str(),
                sis_dir.join(d.as_str()).display()
            )
        })?;
        let group = &done.metrics["handling"]["slowly_increasing_steer"];
        let Some(a) = group["a_deg"].as_f64() else {
            let why = group["null_reasons"]["a_deg"]
                .as_str()
                .unwrap_or("no reason recorded");
            anyhow::bail!(
                "slowly increasing steer, {}: no A: {why} (the run's metrics are in {})",
                d.as_str(),
                sis_dir.join(d.as_str()).join("metrics.json").display()
            );
        };
        if !group["fit"]["reached_band_top"].as_bool().unwrap_or(false) && opts.progress {
            eprintln!(
                "fmvss126: slowly increasing steer, {}: the lateral acceleration stays below {} g; the fit ends at its peak",
                d.as_str(),
                std126::SIS_FIT_BAND_G.1
            );
        }
        sis.push((*d, a, done));
    }
    // The first run's series also as sis/timeseries.csv.
    let first_csv = sis_dir.join("left").join("timeseries.csv");
    crate::output::write_with(&sis_dir.join("timeseries.csv"), |p| {
        std::fs::copy(&first_csv, p)
            .map(|_| ())
            .map_err(anyhow::Error::from)
    })?;
    sis_plot(&sis_dir.join("sis_fit.png"), &sis)?;
    let a_deg =
        std126::final_a_deg(&sis.iter().map(|s| s.1).collect::<Vec<_>>()).expect("two runs");
    if a_deg <= 0.0 {
        anyhow::bail!("A rounds to {a_deg}°: no sine with dwell series can be built on it");
    }

    // S7.9: the sine with dwell series, both directions.
    let series = std126::swd_amplitudes_deg(a_deg);
    let chosen: Vec<f64> = match opts.series_limit {
        Some(n) => spread(series.len(), n).iter().map(|&i| series[i]).collect(),
        None => series.clone(),
    };
    let complete = chosen.len() == series.len();
    let mut cases: Vec<(Direction, f64)> = Vec::new();
    for d in DIRECTIONS {
        for &amp in &chosen {
            cases.push((d, amp));
        }
    }
    let mut swd_setups = Vec::new();
    for &(d, amp) in &cases {
        let s = scenario(
            SWD_SCENARIO,
            &[format!("steering.amplitude_deg={}", d.sign() * amp)],
            opts,
        )?;
        swd_setups.push(sibling(&base, s)?);
    }
    let gvwr = opts.gvwr_kg.unwrap_or_else(|| base.vehicle.total_mass_kg());
    let threads = opts.threads.min(cases.len()).max(1);
    if opts.progress {
        eprintln!(
            "fmvss126: A = {a_deg:.1}° (left {:.1}°, right {:.1}°): {} sine with dwell runs ({} amplitudes from {:.2}° to {:.2}° × 2 directions{}) on {threads} threads",
            sis[0].1,
            sis[1].1,
            cases.len(),
            chosen.len(),
            chosen.first().copied().unwrap_or(0.0),
            chosen.last().copied().unwrap_or(0.0),
            if complete {
                String::new()
            } else {
                format!(", {} of the series' {}", chosen.len(), series.len())
            }
        );
    }
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<SwdRun>>> = Mutex::new(vec![None; cases.len()]);
    let swd_t0 = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= cases.len() {
                        break;
                    }
                    let (d, amp) = cases[i];
                    let name = run_dir_name(d, amp);
                    let started = Instant::now();
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        run_one(&swd_setups[i], &swd_root.join(&name), opts.timeseries)
                    }))
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("the run panicked")));
                    let run = judge(d, amp, name, r, a_deg, gvwr, started);
                    let k = finished.fetch_add(1, Ordering::Relaxed) + 1;
                    if opts.progress {
                        eprintln!("[{k:>3}/{}] {}", cases.len(), progress_line(&run, a_deg));
                    }
                    results.lock().expect("no poisoned lock")[i] = Some(run);
                }
            });
        }
    });
    let swd_wall = swd_t0.elapsed().as_secs_f64();
    let runs: Vec<SwdRun> = results
        .into_inner()
        .expect("no poisoned lock")
        .into_iter()
        .map(|r| r.expect("every case ran"))
        .collect();
    let errors: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            r.error
                .as_ref()
                .map(|e| format!("{} {:.2}°: {e}", r.direction.as_str(), r.amplitude_deg))
        })
        .collect();
    let all_pass = runs.iter().all(|r| r.verdict.pass);
    let pass = all_pass && complete && errors.is_empty();
    // The first failure as the series meets it: the lowest amplitude, left before right.
    let first_failure = runs.iter().filter(|r| !r.verdict.pass).min_by(|a, b| {
        a.amplitude_deg
            .total_cmp(&b.amplitude_deg)
            .then((a.direction == Direction::Right).cmp(&(b.direction == Direction::Right)))
    });
    let json = report_json(ReportInput {
        opts,
        base: &base,
        sis: &sis,
        a_deg,
        series: &series,
        complete,
        runs: &runs,
        gvwr,
        pass,
        first_failure,
        errors: &errors,
        threads,
        swd_wall_s: swd_wall,
        wall_s: t0.elapsed().as_secs_f64(),
    });
    crate::output::write_json(&out.join("fmvss126.json"), &json)?;
    crate::output::write_bytes(&out.join("fmvss126.md"), report_md(&json))?;
    ratio_plot(&out.join("fmvss126_ratios.png"), &runs, a_deg)?;
    displacement_plot(
        &out.join("fmvss126_displacement.png"),
        &runs,
        a_deg,
        std126::displacement_limit_m(gvwr),
    )?;
    Ok(Outcome { json, pass, errors })
}

/// The figures and verdict of one finished (or failed) sine with dwell run.
fn judge(
    direction: Direction,
    amplitude_deg: f64,
    dir: String,
    r: anyhow::Result<Done>,
    a_deg: f64,
    gvwr_kg: f64,
    started: Instant,
) -> SwdRun {
    let wall = started.elapsed().as_secs_f64();
    let done = match r {
        Ok(d) => d,
        Err(e) => {
            let figures = std126::SwdFigures {
                amplitude_deg,
                yaw_rate_ratio_at_1_00_s_pct: None,
                yaw_rate_ratio_at_1_75_s_pct: None,
                lateral_displacement_m: None,
            };
            let mut verdict = std126::assess_run(&figures, a_deg, gvwr_kg);
            let msg = format!("{e:#}");
            verdict
                .failures
                .insert(0, format!("the run did not finish: {msg}"));
            return SwdRun {
                direction,
                amplitude_deg,
                dir: format!("swd/{dir}"),
                figures,
                verdict,
                error: Some(msg),
                rollover_s: None,
                peak_yaw_rate_deg_s: None,
                wall_time_s: wall,
            };
        }
    };
    let m = &done.metrics;
    let g = "/handling/sine_with_dwell";
    let figures = std126::SwdFigures {
        amplitude_deg,
        yaw_rate_ratio_at_1_00_s_pct: f64_at(m, &format!("{g}/yaw_rate_ratio_at_1_00_s_pct")),
        yaw_rate_ratio_at_1_75_s_pct: f64_at(m, &format!("{g}/yaw_rate_ratio_at_1_75_s_pct")),
        lateral_displacement_m: f64_at(m, &format!("{g}/lateral_displacement_at_1_07_s_m")),
    };
    let mut verdict = std126::assess_run(&figures, a_deg, gvwr_kg);
    let rollover_s = match done.end {
        RunEnd::Rollover { time_s, .. } => Some(time_s),
        _ => None,
    };
    if let Some(t) = rollover_s {
        verdict
            .failures
            .insert(0, format!("the vehicle rolled over at t = {t:.2} s"));
        verdict.pass = false;
    }
    SwdRun {
        direction,
        amplitude_deg,
        dir: format!("swd/{dir}"),
        figures,
        verdict,
        error: None,
        rollover_s,
        peak_yaw_rate_deg_s: f64_at(m, &format!("{g}/peak_yaw_rate_deg_s")),
        wall_time_s: wall,
    }
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.digits$}"))
}

fn progress_line(r: &SwdRun, a_deg: f64) -> String {
    format!(
        "{} {:.2}° ({:.1}A): ratio 1.00 s {} %, 1.75 s {} %, displacement {} m: {} ({:.1} s)",
        r.direction.as_str(),
        r.amplitude_deg,
        r.amplitude_deg / a_deg,
        fmt_opt(r.figures.yaw_rate_ratio_at_1_00_s_pct, 1),
        fmt_opt(r.figures.yaw_rate_ratio_at_1_75_s_pct, 1),
        fmt_opt(r.figures.lateral_displacement_m, 2),
        if r.verdict.pass {
            "pass".to_string()
        } else {
            format!("FAIL ({})", r.verdict.failures.join("; "))
        },
        r.wall_time_s
    )
}

struct ReportInput<'a> {
    opts: &'a Options,
    base: &'a RunSetup,
    sis: &'a [(Direction, f64, Done)],
    a_deg: f64,
    series: &'a [f64],
    complete: bool,
    runs: &'a [SwdRun],
    gvwr: f64,
    pass: bool,
    first_failure: Option<&'a SwdRun>,
    errors: &'a [String],
    threads: usize,
    swd_wall_s: f64,
    wall_s: f64,
}

fn run_json(r: &SwdRun, a_deg: f64) -> Value {
    json!({
        "amplitude_deg": r.amplitude_deg,
        "amplitude_a": r.amplitude_deg / a_deg,
        "direction": r.direction.as_str(),
        "yaw_rate_ratio_at_1_00_s_pct": r.figures.yaw_rate_ratio_at_1_00_s_pct,
        "yaw_rate_ratio_at_1_75_s_pct": r.figures.yaw_rate_ratio_at_1_75_s_pct,
        "lateral_displacement_m": r.figures.lateral_displacement_m,
        "responsiveness_applies": r.verdict.responsiveness_applies,
        "pass": r.verdict.pass,
        "failures": r.verdict.failures,
        "peak_yaw_rate_deg_s": r.peak_yaw_rate_deg_s,
        "rollover_time_s": r.rollover_s,
        "error": r.error,
        "dir": r.dir,
        "wall_time_s": r.wall_time_s,
    })
}

fn report_json(i: ReportInput<'_>) -> Value {
    let mut sis = Map::new();
    for (d, a, done) in i.sis {
        let g = &done.metrics["handling"]["slowly_increasing_steer"];
        sis.insert(
            d.as_str().into(),
            json!({
                "a_deg": a,
                "fit": g["fit"],
                "ramp_end_s": g["ramp_end_s"],
                "ramp_ended_by": g["ramp_ended_by"],
                "final_steering_wheel_deg": g["final_steering_wheel_deg"],
                "dir": format!("sis/{}", d.as_str()),
            }),
        );
    }
    sis.insert(
        "method".into(),
        i.sis[0].2.metrics["handling"]["slowly_increasing_steer"]["method"].clone(),
    );
    sis.insert(
        "repetitions".into(),
        json!("S7.6 runs three times each way; a simulation repeats itself exactly, so one run each way stands for three, and A is the mean of the two |A| (S7.6.1), rounded to 0.1 deg"),
    );
    sis.insert(
        "conditions".into(),
        json!(format!(
            "{} km/h held, steering-wheel rate {} deg/s from 1 s until {} g (then held 0.5 s and the run ends): {}",
            std126::SIS_SPEED_KPH,
            std126::SIS_RATE_DEG_S,
            std126::SIS_END_G,
            SIS_SCENARIO
        )),
    );
    let gvwr_source = match i.opts.gvwr_kg {
        Some(_) => "--gvwr-kg".to_string(),
        None => format!(
            "vsasim's vehicles carry no GVWR: the mass of the vehicle as run ({:.0} kg{}) stands for it; give --gvwr-kg for the rating",
            i.base.vehicle.total_mass_kg(),
            i.opts
                .load_case
                .as_ref()
                .map_or(String::new(), |c| format!(", load case {c}"))
        ),
    };
    let ff = i.first_failure.map(|r| {
        json!({
            "direction": r.direction.as_str(),
            "amplitude_deg": r.amplitude_deg,
            "amplitude_a": r.amplitude_deg / i.a_deg,
            "reasons": r.verdict.failures,
            "dir": r.dir,
        })
    });
    let failed = i.runs.iter().filter(|r| !r.verdict.pass).count();
    let verdict = if !i.errors.is_empty() {
        format!(
            "no verdict: {} run(s) did not finish (diverged); see errors",
            i.errors.len()
        )
    } else if !i.complete {
        format!(
            "not a test to the standard: {} of the series' {} amplitudes were run (--series-limit); {} of {} runs failed",
            i.runs.len() / 2,
            i.series.len(),
            failed,
            i.runs.len()
        )
    } else if i.pass {
        "pass: every run meets S5.2.1 and S5.2.2, and every run of 5A or more meets S5.2.3".into()
    } else {
        let r = i.first_failure.expect("a failed run");
        format!(
            "fail: {} of {} runs miss a criterion; first {} {:.2} deg ({:.1}A): {}",
            failed,
            i.runs.len(),
            r.direction.as_str(),
            r.amplitude_deg,
            r.amplitude_deg / i.a_deg,
            r.verdict.failures.join("; ")
        )
    };
    json!({
        "standard": "FMVSS No. 126, 49 CFR 571.126: slowly increasing steer (S7.6), sine with dwell (S7.9), criteria S5.2.1-S5.2.3",
        "vehicle": i.base.vehicle.name,
        "vehicle_file": i.opts.vehicle.display().to_string(),
        "damper": i.base.damper_name,
        "load_case": i.opts.load_case,
        "a_deg": i.a_deg,
        "sis": Value::Object(sis),
        "series_deg": i.series,
        "final_amplitude_deg": std126::final_amplitude_deg(i.a_deg),
        "complete_series": i.complete,
        "criteria": {
            "yaw_rate_ratio_at_1_00_s_max_pct": std126::RATIO_1_00_MAX_PCT,
            "yaw_rate_ratio_at_1_75_s_max_pct": std126::RATIO_1_75_MAX_PCT,
            "lateral_displacement_min_m": std126::displacement_limit_m(i.gvwr),
            "responsiveness_from_amplitude_deg": std126::RESPONSIVENESS_FROM_A * i.a_deg,
            "gvwr_kg": i.gvwr,
            "gvwr_source": gvwr_source,
            "text": "S5.2.1: yaw rate 1.00 s after completion of steer <= 35 % of the first local peak yaw rate after the steering wheel changes sign; S5.2.2: 1.75 s, <= 20 %; both in every run. S5.2.3: lateral displacement of the CoG 1.07 s after beginning of steer >= 1.83 m (GVWR <= 3,500 kg; 1.52 m above) in every run of 5A or more. A figure a run does not yield fails its criterion.",
            "figures": "each run's handling.sine_with_dwell in its metrics.json: beginning of steer where the commanded angle reaches 5 deg, completion of steer where it returns to zero, yaw rate low-pass filtered (see the run's handling.signal_filter)",
        },
        "runs": i.runs.iter().map(|r| run_json(r, i.a_deg)).collect::<Vec<_>>(),
        "runs_passed": i.runs.len() - failed,
        "runs_failed": failed,
        "first_failure": ff,
        "errors": i.errors,
        "pass": i.pass,
        "verdict": verdict,
        "threads": i.threads,
        "swd_wall_time_s": i.swd_wall_s,
        "wall_time_s": i.wall_s,
    })
}

fn report_md(j: &Value) -> String {
    let num = |v: &Value, d: usize| v.as_f64().map_or("n/a".into(), |x| format!("{x:.d$}"));
    let mut md = format!(
        "# FMVSS No. 126 — {} with {}\n\n**Verdict: {}**\n\n",
        j["vehicle"].as_str().unwrap_or(""),
        j["damper"].as_str().unwrap_or(""),
        j["verdict"].as_str().unwrap_or("")
    );
    md += &format!(
        "## Slowly increasing steer (S7.6) → A = {} °\n\n{}\n\n| direction | A [°] | slope [g/°] | intercept [g] | r² | points | angles fitted [°] | peak a_y [g] | ramp ended by |\n|---|---:|---:|---:|---:|---:|---|---:|---|\n",
        num(&j["a_deg"], 1),
        j["sis"]["method"].as_str().unwrap_or("")
    );
    for d in ["left", "right"] {
        let s = &j["sis"][d];
        let f = &s["fit"];
        md += &format!(
            "| {d} | {} | {} | {} | {} | {} | {}–{} | {} | {} |\n",
            num(&s["a_deg"], 1),
            num(&f["slope_g_per_deg"], 5),
            num(&f["intercept_g"], 4),
            num(&f["r_squared"], 5),
            f["points"],
            num(&f["swa_span_deg"][0], 1),
            num(&f["swa_span_deg"][1], 1),
            num(&f["peak_lateral_accel_g"], 3),
            s["ramp_ended_by"].as_str().unwrap_or("n/a"),
        );
    }
    md += &format!(
        "\n{}\n\n## Sine with dwell (S7.9), criteria S5.2\n\nSeries (S7.9.2–S7.9.4): 1.5A in steps of 0.5A up to {} ° ({} amplitudes), each left first and right first{}.\nLimits: ratio at 1.00 s ≤ {} %, at 1.75 s ≤ {} % (every run); lateral displacement ≥ {} m from 5A = {} ° (GVWR {} kg: {}).\n\n| direction | amplitude [°] | × A | ratio 1.00 s [%] | ratio 1.75 s [%] | lateral displacement [m] | S5.2.3 applies | result |\n|---|---:|---:|---:|---:|---:|:---:|---|\n",
        j["sis"]["repetitions"].as_str().unwrap_or(""),
        num(&j["final_amplitude_deg"], 2),
        j["series_deg"].as_array().map_or(0, Vec::len),
        if j["complete_series"].as_bool().unwrap_or(false) {
            ""
        } else {
            " — **only part of the series was run (--series-limit)**"
        },
        num(&j["criteria"]["yaw_rate_ratio_at_1_00_s_max_pct"], 0),
        num(&j["criteria"]["yaw_rate_ratio_at_1_75_s_max_pct"], 0),
        num(&j["criteria"]["lateral_displacement_min_m"], 2),
        num(&j["criteria"]["responsiveness_from_amplitude_deg"], 2),
        num(&j["criteria"]["gvwr_kg"], 0),
        j["criteria"]["gvwr_source"].as_str().unwrap_or(""),
    );
    for r in j["runs"].as_array().into_iter().flatten() {
        let result = if r["pass"].as_bool().unwrap_or(false) {
            "pass".to_string()
        } else {
            format!(
                "**fail**: {}",
                r["failures"]
                    .as_array()
                    .map(|f| f
                        .iter()
                        .filter_map(Value::as_str)
                        .collect::<Vec<_>>()
                        .join("; "))
                    .unwrap_or_default()
            )
        };
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r["direction"].as_str().unwrap_or(""),
            num(&r["amplitude_deg"], 2),
            num(&r["amplitude_a"], 1),
            num(&r["yaw_rate_ratio_at_1_00_s_pct"], 1),
            num(&r["yaw_rate_ratio_at_1_75_s_pct"], 1),
            num(&r["lateral_displacement_m"], 3),
            if r["responsiveness_applies"].as_bool().unwrap_or(false) {
                "yes"
            } else {
                "–"
            },
            result
        );
    }
    md += &format!(
        "\nEach run's outputs are in its `dir` (`swd/<direction>_<amplitude>/metrics.json`). Repeat one with `vsasim run {SWD_SCENARIO} --set steering.amplitude_deg=<±amplitude>` (negative: right first) and the same vehicle, `--damper`, `--load-case`.\n\nPlots: `fmvss126_ratios.png`, `fmvss126_displacement.png`, `sis/sis_fit.png`. Wall time {} s ({} s for the sine with dwell runs on {} threads).\n",
        num(&j["wall_time_s"], 1),
        num(&j["swd_wall_time_s"], 1),
        j["threads"]
    );
    md
}

fn sis_plot(path: &Path, sis: &[(Direction, f64, Done)]) -> anyhow::Result<()> {
    let deg = 180.0 / std::f64::consts::PI;
    let mut series = Vec::new();
    for (d, _, done) in sis {
        let s = d.sign();
        series.push(Series::new(
            format!("{}: a_y", d.as_str()),
            done.samples
                .iter()
                .map(|x| {
                    (
                        s * x.steering_wheel_rad * deg,
                        s * x.accel_body_m_s2[1] / std126::G_M_S2,
                    )
                })
                .collect(),
        ));
        let f = &done.metrics["handling"]["slowly_increasing_steer"]["fit"];
        if let (Some(k), Some(c), Some(hi)) = (
            f["slope_g_per_deg"].as_f64(),
            f["intercept_g"].as_f64(),
            f["swa_span_deg"][1].as_f64(),
        ) {
            let x1 = hi.max((std126::A_LATERAL_ACCEL_G - c) / k) * 1.1;
            series.push(Series::new(
                format!(
                    "{}: fit, A = {:.1}°",
                    d.as_str(),
                    f["a_deg"].as_f64().unwrap_or(0.0).abs()
                ),
                vec![(0.0, c), (x1, c + k * x1)],
            ));
        }
    }
    let xmax = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(1.0f64, f64::max);
    series.push(Series::new(
        "0.3 g",
        vec![
            (0.0, std126::A_LATERAL_ACCEL_G),
            (xmax, std126::A_LATERAL_ACCEL_G),
        ],
    ));
    line_plot(
        path,
        "FMVSS 126 slowly increasing steer: lateral acceleration vs steering-wheel angle",
        "steering-wheel angle, in the direction of the steer [°]",
        "lateral acceleration [g]",
        &series,
        &[],
    )
}

fn by_direction(
    runs: &[SwdRun],
    d: Direction,
    f: impl Fn(&SwdRun) -> Option<f64>,
) -> Vec<(f64, f64)> {
    runs.iter()
        .filter(|r| r.direction == d)
        .filter_map(|r| f(r).map(|v| (r.amplitude_deg, v)))
        .collect()
}

fn amplitude_span(runs: &[SwdRun]) -> (f64, f64) {
    runs.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
            (l.min(r.amplitude_deg), h.max(r.amplitude_deg))
        })
}

fn ratio_plot(path: &Path, runs: &[SwdRun], a_deg: f64) -> anyhow::Result<()> {
    let (lo, hi) = amplitude_span(runs);
    let mut series = Vec::new();
    for d in DIRECTIONS {
        series.push(Series::new(
            format!("{}: ratio at 1.00 s", d.as_str()),
            by_direction(runs, d, |r| r.figures.yaw_rate_ratio_at_1_00_s_pct),
        ));
        series.push(Series::new(
            format!("{}: ratio at 1.75 s", d.as_str()),
            by_direction(runs, d, |r| r.figures.yaw_rate_ratio_at_1_75_s_pct),
        ));
    }
    series.push(Series::new(
        "S5.2.1 limit 35 % (1.00 s)",
        vec![
            (lo, std126::RATIO_1_00_MAX_PCT),
            (hi, std126::RATIO_1_00_MAX_PCT),
        ],
    ));
    series.push(Series::new(
        "S5.2.2 limit 20 % (1.75 s)",
        vec![
            (lo, std126::RATIO_1_75_MAX_PCT),
            (hi, std126::RATIO_1_75_MAX_PCT),
        ],
    ));
    series.push(Series::new("zero", vec![(lo, 0.0), (hi, 0.0)]));
    line_plot(
        path,
        &format!("FMVSS 126 sine with dwell: yaw-rate ratios (A = {a_deg:.1}°)"),
        "steering-wheel amplitude [°]",
        "yaw rate / first peak after reversal [%]",
        &series,
        &[],
    )
}

fn displacement_plot(path: &Path, runs: &[SwdRun], a_deg: f64, min_m: f64) -> anyhow::Result<()> {
    let (lo, hi) = amplitude_span(runs);
    let from = std126::RESPONSIVENESS_FROM_A * a_deg;
    let mut series: Vec<Series> = DIRECTIONS
        .iter()
        .map(|&d| {
            Series::new(
                format!("{}: lateral displacement at 1.07 s", d.as_str()),
                by_direction(runs, d, |r| r.figures.lateral_displacement_m),
            )
        })
        .collect();
    series.push(Series::new(
        format!("S5.2.3 limit {min_m} m (from 5A)"),
        vec![(from.max(lo), min_m), (hi.max(from), min_m)],
    ));
    series.push(Series::new("zero", vec![(lo, 0.0), (hi, 0.0)]));
    let bands = if hi >= from {
        vec![Band {
            from: from.max(lo),
            to: hi,
            label: "S5.2.3 applies (≥ 5A)".into(),
            across_y: false,
        }]
    } else {
        vec![]
    };
    line_plot(
        path,
        &format!("FMVSS 126 sine with dwell: lateral displacement (A = {a_deg:.1}°)"),
        "steering-wheel amplitude [°]",
        "lateral displacement 1.07 s after beginning of steer [m]",
        &series,
        &bands,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_limited_series_keeps_its_ends() {
        assert_eq!(spread(30, 3), vec![0, 15, 29]);
        assert_eq!(spread(30, 2), vec![0, 29]);
        assert_eq!(spread(5, 9), vec![0, 1, 2, 3, 4]);
        assert_eq!(spread(30, 1), vec![0]);
        assert_eq!(run_dir_name(Direction::Right, 25.5), "right_025.50");
    }

    /// A run that diverged is a failed run that says why, never a silent pass or a
    /// default figure.
    #[test]
    fn a_run_that_did_not_finish_fails_with_its_error() {
        let r = judge(
            Direction::Left,
            120.0,
            "left_120.00".into(),
            Err(anyhow::anyhow!("non-finite chassis state at t = 2.1 s")),
            20.0,
            1500.0,
            Instant::now(),
        );
        assert!(!r.verdict.pass && r.verdict.responsiveness_applies);
        assert!(r.error.as_deref().is_some_and(|e| e.contains("non-finite")));
        assert!(r.verdict.failures[0].starts_with("the run did not finish"));
        assert!(r.figures.yaw_rate_ratio_at_1_00_s_pct.is_none());
        assert_eq!(r.dir, "swd/left_120.00");
    }
}
