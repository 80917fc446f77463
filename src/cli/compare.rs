//! `vsasim compare`: one scenario, several dampers, run in parallel.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use serde_json::{Map, Value, json};

use crate::output::OutputDir;
use crate::plot::{Band, Series, bar_plot, line_plot};
use crate::sim::report::run_metrics;
use crate::sim::{Observer, RunSetup, Sample, Scenario, run};

/// `vsasim compare` arguments.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario file (or `--suite`).
    #[arg(required_unless_present = "suite")]
    scenario: Option<PathBuf>,
    /// Compare over a suite of scenarios instead: `handling` (every handling manoeuvre,
    /// one subdirectory each, and `suite.md`/`suite.json` over them).
    #[arg(long, conflicts_with = "scenario", value_parser = ["handling"])]
    suite: Option<String>,
    /// Where the suite's scenario files are.
    #[arg(long, default_value = "scenarios")]
    scenarios_dir: PathBuf,
    /// Dampers to compare, comma-separated (vsa, passive_soft, passive_hard, linear:N,
    /// semi_active:LAW[:FILE], files).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "vsa,passive_soft,passive_hard"
    )]
    dampers: Vec<String>,
    /// Load case of the vehicle (a `[load_cases.NAME]` of its vehicle.toml), overriding
    /// the scenario's `load_case`.
    #[arg(long)]
    load_case: Option<String>,
    /// Override a scenario key for every run.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    telemetry: super::telemetry::TelemetryArgs,
}

/// Key metrics of the comparison table: (JSON pointer, label).
pub const KEY_METRICS: [(&str, &str); 11] = [
    ("/comfort/aw_z_m_s2", "seat a_w,z [m/s²]"),
    ("/comfort/vdv_z_m_s1_75", "seat VDV z [m/s^1.75]"),
    ("/comfort/mtvv_z_m_s2", "seat MTVV z [m/s²]"),
    ("/comfort/vibration_total_value_m_s2", "seat a_v [m/s²]"),
    ("/handling/peak_roll_deg", "peak roll [°]"),
    ("/handling/roll_overshoot_pct", "roll overshoot [%]"),
    ("/handling/peak_roll_rate_deg_s", "peak roll rate [°/s]"),
    ("/handling/peak_lateral_accel_m_s2", "peak a_y [m/s²]"),
    ("/handling/peak_yaw_rate_deg_s", "peak yaw rate [°/s]"),
    (
        "/road_holding/rms_dynamic_tire_load_ratio",
        "r.m.s. dyn. tyre load / static",
    ),
    ("/road_holding/min_tire_load_n", "min tyre load [N]"),
];

/// What `compare` writes (removed first, see [`OutputDir::prepare`]).
const COMPARE_OUTPUTS: [&str; 10] = [
    "comparison.json",
    "comparison.md",
    "metrics_bars.png",
    "seat_accel_psd.png",
    "seat_accel_z.png",
    "roll.png",
    "yaw_rate.png",
    "lateral_accel.png",
    "sideslip.png",
    "steering.png",
];
/// Per-corner plots of `compare`, by prefix.
const COMPARE_OUTPUT_PREFIXES: [&str; 4] = [
    "damper_position_",
    "damper_force_",
    "tire_load_",
    "piston_histogram_",
];

struct RunOut {
    name: String,
    /// Value ranges of the recorded series (empty without a recording).
    ranges: crate::telemetry::SeriesRanges,
    metrics: Value,
    samples: Vec<Sample>,
    spans: Vec<Option<(f64, f64)>>,
    corners: Vec<String>,
}

/// `a` against `b` for the metric at `pointer` labelled `label`: relative, in per cent,
/// or for a metric that is itself a percentage (`[%]`) the difference in percentage points
/// (an overshoot of 3.4 % against 22.4 % is −19.0 points, not −84.9 %). A difference
/// within the metric's step-convergence tolerance (1 % for comfort, 0.5 % for the rest,
/// [`crate::sim::converge::Tolerance`]: the spread the step itself may leave) is `≈`: no
/// ranking is claimed from it.
fn difference(pointer: &str, label: &str, a: f64, b: f64) -> String {
    let tol = if pointer.starts_with("/comfort/") {
        crate::sim::converge::Tolerance::Comfort
    } else {
        crate::sim::converge::Tolerance::Other
    }
    .relative();
    if !(a.is_finite() && b.is_finite()) {
        "–".into()
    } else if (a - b).abs() <= tol * a.abs().max(b.abs()) && (a - b).abs() > 0.0 {
        format!("≈ (within ±{:.1} %)", tol * 100.0)
    } else if label.ends_with("[%]") {
        format!("{:+.1} pt", a - b)
    } else if b.abs() < 1e-12 {
        "–".into()
    } else {
        format!("{:+.1} %", (a - b) / b * 100.0)
    }
}

/// The handling suite: scenario, and its key KPIs (JSON pointer, label).
pub const HANDLING_SUITE: [(&str, &[(&str, &str)]); 9] = [
    (
        "steady_state_circle_iso4138",
        &[
            (
                "/handling/roll_gradient_deg_per_m_s2",
                "roll gradient [°/(m/s²)]",
            ),
            (
                "/handling/understeer_gradient_deg_per_m_s2",
                "understeer gradient [°/(m/s²)]",
            ),
        ],
    ),
    (
        "step_steer_iso7401_80kph",
        &[
            (
                "/handling/step_steer/yaw_rate_response_time_s",
                "yaw-rate response time [s]",
            ),
            (
                "/handling/step_steer/yaw_rate_overshoot_pct",
                "yaw-rate overshoot [%]",
            ),
            ("/handling/roll_overshoot_pct", "roll overshoot [%]"),
            ("/handling/peak_roll_rate_deg_s", "peak roll rate [°/s]"),
        ],
    ),
    (
        "step_steer_iso7401_80kph_6ms2",
        &[
            (
                "/handling/step_steer/yaw_rate_response_time_s",
                "yaw-rate response time [s]",
            ),
            (
                "/handling/step_steer/yaw_rate_overshoot_pct",
                "yaw-rate overshoot [%]",
            ),
            ("/handling/roll_overshoot_pct", "roll overshoot [%]"),
            ("/handling/peak_roll_rate_deg_s", "peak roll rate [°/s]"),
        ],
    ),
    (
        "sine_with_dwell_fmvss126",
        &[
            (
                "/handling/sine_with_dwell/yaw_rate_ratio_at_1_00_s_pct",
                "yaw-rate ratio at 1.00 s [%]",
            ),
            (
                "/handling/sine_with_dwell/yaw_rate_ratio_at_1_75_s_pct",
                "yaw-rate ratio at 1.75 s [%]",
            ),
            (
                "/handling/sine_with_dwell/peak_yaw_rate_deg_s",
                "first yaw-rate peak, countersteer [°/s]",
            ),
            (
                "/handling/sine_with_dwell/yaw_rate_at_1_00_s_deg_s",
                "yaw rate 1.00 s after steer [°/s]",
            ),
            ("/handling/peak_sideslip_deg", "peak sideslip [°]"),
            (
                "/handling/sine_with_dwell/lateral_displacement_at_1_07_s_m",
                "lateral displacement at 1.07 s [m]",
            ),
        ],
    ),
    (
        "fishhook_nhtsa",
        &[
            ("/handling/peak_roll_deg", "peak roll [°]"),
            ("/handling/peak_roll_rate_deg_s", "peak roll rate [°/s]"),
            (
                "/handling/min_loaded_side_tyre_load_n",
                "min loaded-side tyre load [N]",
            ),
            (
                "/handling/max_two_wheel_lift_m/right",
                "two-wheel lift, right [m]",
            ),
        ],
    ),
    (
        "urban_turn_90_r15_30kph",
        &[
            ("/handling/peak_roll_deg", "peak roll [°]"),
            ("/handling/roll_overshoot_pct", "roll overshoot [%]"),
            ("/handling/peak_roll_rate_deg_s", "peak roll rate [°/s]"),
        ],
    ),
    (
        "bumpy_bend_iso_c",
        &[
            (
                "/handling/min_loaded_side_tyre_load_n",
                "min loaded-side tyre load [N]",
            ),
            (
                "/road_holding/rms_dynamic_tire_load_ratio",
                "r.m.s. dyn. tyre load / static",
            ),
            ("/comfort/aw_z_m_s2", "seat a_w,z [m/s²]"),
        ],
    ),
    (
        "sharp_turn_80kph",
        &[
            ("/handling/peak_roll_deg", "peak roll [°]"),
            ("/handling/roll_overshoot_pct", "roll overshoot [%]"),
            (
                "/handling/min_loaded_side_tyre_load_n",
                "min loaded-side tyre load [N]",
            ),
        ],
    ),
    (
        "lane_change_iso3888_2",
        &[
            (
                "/handling/iso3888_2/cones_hit",
                "lane edges hit (0: a valid run)",
            ),
            (
                "/handling/iso3888_2/largest_boundary_violation_m",
                "largest lane-edge crossing [m]",
            ),
            ("/handling/peak_roll_rate_deg_s", "peak roll rate [°/s]"),
            (
                "/handling/peak_lateral_load_transfer_ratio",
                "peak lateral load transfer",
            ),
            ("/handling/max_path_deviation_m", "max path deviation [m]"),
        ],
    ),
];

/// `vsasim compare`: one scenario, or the suite.
pub fn run_cmd(a: &CompareArgs) -> anyhow::Result<()> {
    match (&a.scenario, &a.suite) {
        (Some(s), None) => compare_scenario(a, s, &a.out, &a.telemetry).map(|_| ()),
        (None, Some(_)) => run_suite(a),
        _ => anyhow::bail!("give a scenario file or --suite, not both"),
    }
}

/// Where each outer (loaded) corner's piston is at the VSA run's peak |roll|, against its
/// groove span: "fl in", "fr +23 mm" (beyond the span's compression end, negative:
/// beyond the extension end).
/// The standard's KPIs of scenario `name` (those of [`HANDLING_SUITE`]); for another
/// steered scenario the generic handling peaks; none for a straight run.
fn handling_kpis(name: &str, straight: bool) -> Vec<(&'static str, &'static str)> {
    if let Some((_, k)) = HANDLING_SUITE.iter().find(|(n, _)| *n == name) {
        return k.to_vec();
    }
    if straight {
        return Vec::new();
    }
    vec![
        (
            "/handling/peak_lateral_accel_m_s2",
            "peak lateral acceleration [m/s²]",
        ),
        ("/handling/peak_yaw_rate_deg_s", "peak yaw rate [°/s]"),
        ("/handling/peak_sideslip_deg", "peak sideslip [°]"),
        ("/handling/peak_roll_deg", "peak roll [°]"),
        ("/handling/roll_overshoot_pct", "roll overshoot [%]"),
    ]
}

/// Which way the key metric at `pointer` is better, for the bar chart's labels.
fn sense(pointer: &str) -> &'static str {
    match pointer {
        "/road_holding/min_tire_load_n" => "higher is better",
        // The same steering gives these: a response to read, not a score.
        "/handling/peak_lateral_accel_m_s2" | "/handling/peak_yaw_rate_deg_s" => "a response",
        _ => "lower is better",
    }
}

/// A standard's pass criterion on a KPI.
#[derive(Clone, Copy)]
struct Criterion {
    text: &'static str,
    check: fn(f64) -> bool,
}

/// The criterion the standard sets on the KPI at `pointer`, if any.
fn criterion(pointer: &str) -> Option<Criterion> {
    Some(match pointer {
        "/handling/sine_with_dwell/yaw_rate_ratio_at_1_00_s_pct" => Criterion {
            text: "FMVSS 126 S5.2.1: ≤ 35 %",
            check: |v| v <= 35.0,
        },
        "/handling/sine_with_dwell/yaw_rate_ratio_at_1_75_s_pct" => Criterion {
            text: "FMVSS 126 S5.2.2: ≤ 20 %",
            check: |v| v <= 20.0,
        },
        "/handling/sine_with_dwell/lateral_displacement_at_1_07_s_m" => Criterion {
            text: "FMVSS 126 S5.2.3: ≥ 1.83 m (≤ 3500 kg GVWR; from 5A on: `procedure fmvss126` finds A)",
            check: |v| v >= 1.83,
        },
        "/handling/iso3888_2/cones_hit" => Criterion {
            text: "ISO 3888-2: 0 (no cone displaced)",
            check: |v| v == 0.0,
        },
        "/handling/max_two_wheel_lift_m/right" | "/handling/max_two_wheel_lift_m/left" => {
            Criterion {
                text: "NHTSA fishhook: < 0.0508 m (2 in)",
                check: |v| v < 0.0508,
            }
        }
        _ => return None,
    })
}

/// `v` to three significant figures.
pub(crate) fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() < 1e-3 {
        return format!("{v:.2e}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}

fn piston_at_peak_roll(r: &RunOut) -> String {
    let Some((k, s)) = r.samples.iter().enumerate().max_by(|a, b| {
        a.1.attitude_rad[0]
            .abs()
            .total_cmp(&b.1.attitude_rad[0].abs())
    }) else {
        return "–".into();
    };
    let _ = k;
    let mut parts = Vec::new();
    for (i, c) in r.corners.iter().enumerate() {
        let Some((lo, hi)) = r.spans[i] else { continue };
        let x = s.corners[i].damper_position_m;
        parts.push(if x < lo {
            format!("{c} {:+.0} mm", (x - lo) * 1e3)
        } else if x > hi {
            format!("{c} {:+.0} mm", (x - hi) * 1e3)
        } else {
            format!("{c} in")
        });
    }
    if parts.is_empty() {
        "no bypass".into()
    } else {
        format!("{:.1} s: {}", s.time_s, parts.join(", "))
    }
}

fn run_suite(a: &CompareArgs) -> anyhow::Result<()> {
    if a.telemetry.wants_recording() {
        anyhow::bail!(
            "--suite: recordings are per scenario; record one with `vsasim compare SCENARIO --rrd FILE`"
        );
    }
    let names: Vec<&str> = HANDLING_SUITE.iter().map(|(n, _)| *n).collect();
    let out = OutputDir::prepare(&a.out, &["suite.md", "suite.json"], &names)?;
    // Every scenario's directory is cleared (and locked) before the first run: a suite
    // that fails half-way leaves none of an earlier suite's results beside its own.
    let _scenario_dirs = names
        .iter()
        .map(|n| OutputDir::prepare(&out.join(n), &COMPARE_OUTPUTS, &COMPARE_OUTPUT_PREFIXES))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut md = String::from(
        "# Handling suite\n\nKey KPIs of each manoeuvre per damper; the last column: where the VSA's pistons are at the instant of peak roll, against the bypass groove span (`in`: inside the grooves, soft; `±N mm`: beyond the span's end by N mm, hard; negative is the compression side).\n\n",
    );
    let mut js = Map::new();
    for (i, (name, kpis)) in HANDLING_SUITE.iter().enumerate() {
        let path = a.scenarios_dir.join(format!("{name}.toml"));
        eprintln!("[{}/{}] {name}", i + 1, HANDLING_SUITE.len());
        let runs = compare_scenario(a, &path, &out.join(name), &a.telemetry)
            .with_context(|| format!("suite scenario {}", path.display()))?;
        md += &format!("## {name}\n\n| KPI |");
        for r in &runs {
            md += &format!(" {} |", r.name);
        }
        md += " VSA pistons at peak roll |\n|---|";
        md += &"---:|".repeat(runs.len());
        md += "---|\n";
        let vsa = runs.iter().find(|r| r.name == "vsa").unwrap_or(&runs[0]);
        let where_ = piston_at_peak_roll(vsa);
        let mut sj = Map::new();
        for (j, (p, label)) in kpis.iter().enumerate() {
            md += &format!("| {label} |");
            let mut kj = Map::new();
            for r in &runs {
                let v = r.metrics.pointer(p).and_then(Value::as_f64);
                md += &match v {
                    Some(v) => format!(" {v:.3} |"),
                    None => " n/a |".into(),
                };
                kj.insert(r.name.clone(), json!(v));
            }
            md += &format!(" {} |\n", if j == 0 { where_.as_str() } else { "" });
            sj.insert((*p).into(), Value::Object(kj));
        }
        sj.insert("vsa_pistons_at_peak_roll".into(), json!(where_));
        md += "\n";
        js.insert((*name).into(), Value::Object(sj));
    }
    crate::output::write_bytes(&out.join("suite.md"), &md)?;
    crate::output::write_json(&out.join("suite.json"), &Value::Object(js))?;
    print!("{md}");
    println!(
        "wrote suite.md, suite.json and one comparison per scenario to {}",
        out.dir().display()
    );
    Ok(())
}

fn compare_scenario(
    a: &CompareArgs,
    scenario_path: &Path,
    out_dir: &Path,
    telemetry: &super::telemetry::TelemetryArgs,
) -> anyhow::Result<Vec<RunOut>> {
    if a.dampers.is_empty() {
        anyhow::bail!("--dampers: name at least one damper");
    }
    if a.dampers.len() > 16 {
        anyhow::bail!(
            "--dampers: {} dampers; a comparison runs each on its own thread, at most 16",
            a.dampers.len()
        );
    }
    for (i, d) in a.dampers.iter().enumerate() {
        if d.trim().is_empty() {
            anyhow::bail!("--dampers: entry {} is empty", i + 1);
        }
        if let Some(j) = a.dampers[..i].iter().position(|e| e.trim() == d.trim()) {
            anyhow::bail!(
                "--dampers: `{d}` is named twice (entries {} and {}); each run needs its own damper",
                j + 1,
                i + 1
            );
        }
    }
    let mut scenario = Scenario::load(scenario_path, &a.set)?;
    // The vehicle and the road are read once for every run: the runs cannot see two
    // versions of a file edited meanwhile, and a clone of the road shares an ISO 8608
    // surface's tile cache, so the runs together hold what the road's memory check
    // allowed for one.
    let vehicle = crate::vehicle::VehicleConfig::load(&scenario.vehicle)?;
    if let Some(case) = &a.load_case {
        super::check_load_case_flag(&vehicle, case)?;
        scenario.load_case = Some(case.clone());
    }
    let mut setups: Vec<RunSetup> = Vec::new();
    for d in &a.dampers {
        let road = setups.first().map(|s| &s.road);
        setups.push(
            RunSetup::with_vehicle(scenario.clone(), &vehicle, road, Some(d))
                .with_context(|| format!("damper `{d}`"))?,
        );
    }
    // Two runs of one name, or of names a recording cannot tell apart (its entity paths
    // hold the names' path-safe keys), would overwrite each other.
    for (i, s) in setups.iter().enumerate() {
        let key = crate::telemetry::run_key(&s.damper_name);
        if let Some(j) = setups[..i]
            .iter()
            .position(|o| crate::telemetry::run_key(&o.damper_name) == key)
        {
            if setups[j].damper_name == s.damper_name {
                // Two files of one name in different directories are two dampers whose runs
                // would share a name; two spellings of one file are one damper.
                let same_file = |x: &str, y: &str| {
                    let canon =
                        |d: &str| std::fs::canonicalize(d.rsplit(':').next().unwrap_or(d)).ok();
                    canon(x).is_some() && canon(x) == canon(y)
                };
                let (x, y) = (a.dampers[j].trim(), a.dampers[i].trim());
                if x != y
                    && Path::new(x.rsplit(':').next().unwrap_or(x)).exists()
                    && !same_file(x, y)
                {
                    anyhow::bail!(
                        "--dampers: `{x}` and `{y}` are different files with one name (`{}`): runs are named by the file's stem (their table rows, plots and recording entries), so the two would be indistinguishable; rename or copy one",
                        s.damper_name
                    );
                }
                anyhow::bail!(
                    "--dampers: `{x}` and `{y}` are the same damper ({}): the comparison would have two runs of one name",
                    s.damper_name
                );
            }
            if !telemetry.wants_recording() {
                continue;
            }
            anyhow::bail!(
                "--dampers: `{}` and `{}` differ only in characters the recording asked for cannot hold apart (both are `{key}` in its entity paths); rename one, or run without a recording",
                a.dampers[j],
                a.dampers[i]
            );
        }
    }
    if let Some(rrd) = &telemetry.target().rrd {
        crate::output::check_extra_output(
            "--rrd",
            rrd,
            out_dir,
            &COMPARE_OUTPUTS,
            &COMPARE_OUTPUT_PREFIXES,
        )?;
    }
    let out = OutputDir::prepare(out_dir, &COMPARE_OUTPUTS, &COMPARE_OUTPUT_PREFIXES)?;
    let every = telemetry.every(scenario.dt_s, scenario.duration_s)?;
    let recording = telemetry.wants_recording();
    // One recording for all runs: each run's scene under runs/<damper>/, side by side.
    let mut layout = crate::telemetry::LayoutSpec::for_runs(
        &setups.iter().collect::<Vec<_>>(),
        "metrics/comparison",
    );
    let recorder = if recording {
        let r = crate::telemetry::Recorder::open(
            &telemetry.target(),
            &format!("{}-compare", scenario.name),
        )?;
        let names: Vec<String> = setups.iter().map(|s| s.damper_name.clone()).collect();
        r.send_properties(
            &format!("{} — {}", scenario.name, names.join(" vs ")),
            &crate::telemetry::recording_properties(&scenario, &names),
        )?;
        r.send_blueprint(&layout, false)?;
        Some(r)
    } else {
        None
    };
    let t0 = std::time::Instant::now();
    // One thread per run; each run is single-threaded and independent.
    let n_runs = setups.len();
    let results: Vec<anyhow::Result<RunOut>> = std::thread::scope(|scope| {
        let recorder = &recorder;
        let handles: Vec<_> = setups
            .iter()
            .enumerate()
            .map(|(index, setup)| {
                scope.spawn(move || -> anyhow::Result<RunOut> {
                    let mut trace = recorder.as_ref().map(|rec| {
                        crate::telemetry::RunTrace::new(
                            setup.damper_name.clone(),
                            index,
                            every,
                            crate::telemetry::scene_every(every, setup.scenario.dt_s),
                            rec.clone(),
                            crate::telemetry::run_offset_y_m(index),
                        )
                        // The scenario's road once, along the first run's path, under
                        // every car (the cars stand side by side on copies of it).
                        .with_road_copies(if index == 0 {
                            (0..n_runs)
                                .map(|i| {
                                    crate::telemetry::run_offset_y_m(i)
                                        - crate::telemetry::run_offset_y_m(0)
                                })
                                .collect()
                        } else {
                            Vec::new()
                        })
                    });
                    let mut obs: Vec<&mut dyn Observer> = vec![];
                    if let Some(t) = trace.as_mut() {
                        obs.push(t);
                    }
                    let r = run(setup, &mut obs, false)
                        .with_context(|| format!("damper `{}`", setup.damper_name))?;
                    let metrics = run_metrics(setup, &r);
                    let ranges = match trace {
                        Some(mut t) => {
                            t.add_metric_events(&metrics);
                            t.finish(&crate::telemetry::json_markdown(&metrics)?)?
                        }
                        None => Default::default(),
                    };
                    Ok(RunOut {
                        ranges,
                        name: setup.damper_name.clone(),
                        metrics,
                        spans: r.info.bypass_spans_m.clone(),
                        corners: r
                            .info
                            .corners
                            .iter()
                            .map(|c| c.as_str().to_string())
                            .collect(),
                        samples: r.record.samples().to_vec(),
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a run panicked")))
            })
            .collect()
    });
    let wall = t0.elapsed().as_secs_f64();
    let runs: Vec<RunOut> = results.into_iter().collect::<anyhow::Result<_>>()?;
    let sum_single: f64 = runs
        .iter()
        .map(|r| r.metrics["wall_time_s"].as_f64().unwrap_or(0.0))
        .sum();
    // comparison.json
    let mut rm = Map::new();
    for r in &runs {
        rm.insert(r.name.clone(), json!({ "metrics": r.metrics }));
    }
    let mut cj = json!({
        "scenario": scenario.name,
        "description": scenario.description,
        "dampers": runs.iter().map(|r| r.name.clone()).collect::<Vec<_>>(),
        "wall_time_s": wall,
        "sum_of_run_wall_times_s": sum_single,
        "runs": Value::Object(rm),
    });
    // comparison.md
    let get = |r: &RunOut, p: &str| {
        r.metrics
            .pointer(p)
            .and_then(Value::as_f64)
            .unwrap_or(f64::NAN)
    };
    let base: Vec<&RunOut> = runs
        .iter()
        .filter(|r| r.name == "passive_soft" || r.name == "passive_hard")
        .collect();
    // Metrics that mean nothing for this scenario are left out: handling on a straight
    // run, comfort of a manoeuvre on a flat road.
    let straight = matches!(
        scenario.steering,
        crate::sim::SteeringSpec::Open(crate::driver::SteeringProgram::None)
    );
    let flat = setups[0].road.is_flat();
    let relevant =
        |p: &str| !(straight && p.starts_with("/handling/") || flat && p.starts_with("/comfort/"));
    let mut md = format!(
        "# {}\n\n{}\n\n| metric |",
        scenario.name, scenario.description
    );
    for r in &runs {
        md += &format!(" {} |", r.name);
    }
    for r in runs
        .iter()
        .filter(|r| !base.iter().any(|b| b.name == r.name))
    {
        for b in &base {
            md += &format!(" {} vs {} |", r.name, b.name);
        }
    }
    md += "\n|---|";
    let ncols = runs.len()
        + runs
            .iter()
            .filter(|r| !base.iter().any(|b| b.name == r.name))
            .count()
            * base.len();
    md += &"---:|".repeat(ncols);
    md += "\n";
    for (p, label) in KEY_METRICS {
        if runs.iter().all(|r| !get(r, p).is_finite()) || !relevant(p) {
            continue;
        }
        md += &format!("| {label} |");
        for r in &runs {
            let v = get(r, p);
            md += &if v.is_finite() {
                format!(" {} |", sig3(v))
            } else {
                " n/a |".to_string()
            };
        }
        for r in runs
            .iter()
            .filter(|r| !base.iter().any(|b| b.name == r.name))
        {
            for b in &base {
                md += &format!(" {} |", difference(p, label, get(r, p), get(b, p)));
            }
        }
        md += "\n";
    }
    // A manoeuvre: its standard's KPIs (those of the handling suite) with their criteria.
    let kpis = handling_kpis(&scenario.name, straight);
    let mut kj = Map::new();
    if !kpis.is_empty() {
        md += &format!("\n## {}: the standard's KPIs\n\n| KPI |", scenario.name);
        for r in &runs {
            md += &format!(" {} |", r.name);
        }
        md += " criterion |\n|---|";
        md += &"---:|".repeat(runs.len());
        md += "---|\n";
        for (p, label) in &kpis {
            let crit = criterion(p);
            md += &format!("| {label} |");
            let mut per = Map::new();
            for r in &runs {
                let v = get(r, p);
                let verdict = crit.map(|c| (c.check)(v));
                md += &match (v.is_finite(), verdict) {
                    (true, Some(true)) => format!(" {} ✓ |", sig3(v)),
                    (true, Some(false)) => format!(" {} ✗ |", sig3(v)),
                    (true, None) => format!(" {} |", sig3(v)),
                    (false, _) => " n/a |".into(),
                };
                per.insert(
                    r.name.clone(),
                    json!({"value": v.is_finite().then_some(v), "meets_criterion": verdict}),
                );
            }
            md += &format!(" {} |\n", crit.map_or("–", |c| c.text));
            kj.insert(
                (*p).to_string(),
                json!({"label": label, "criterion": crit.map(|c| c.text), "runs": per}),
            );
        }
        md += "\nDifferences of these, against each passive damper:\n\n| KPI |";
        let others: Vec<&RunOut> = runs
            .iter()
            .filter(|r| !base.iter().any(|b| b.name == r.name))
            .collect();
        for r in &others {
            for b in &base {
                md += &format!(" {} vs {} |", r.name, b.name);
            }
        }
        md += "\n|---|";
        md += &"---:|".repeat(others.len() * base.len());
        md += "\n";
        for (p, label) in &kpis {
            md += &format!("| {label} |");
            for r in &others {
                for b in &base {
                    md += &format!(" {} |", difference(p, label, get(r, p), get(b, p)));
                }
            }
            md += "\n";
        }
    }
    md += &format!(
        "\nRuns in parallel: {:.2} s wall for all {} runs ({:.2} s if run one after another).\n",
        wall,
        runs.len(),
        sum_single
    );
    // The corner whose piston travels furthest in the first run.
    let k = (0..runs[0].corners.len())
        .max_by(|&i, &j| {
            let ex = |c: usize| {
                runs[0]
                    .samples
                    .iter()
                    .map(|s| s.corners[c].damper_position_m.abs())
                    .fold(0.0, f64::max)
            };
            ex(i).total_cmp(&ex(j))
        })
        .unwrap_or(0);
    // The Rerun overview shows the same corner as the PNGs.
    layout.overview_corner = k;
    layout.path_bounds_m =
        crate::telemetry::path_bounds_m(runs.iter().map(|r| r.samples.as_slice()));
    // Every file of the comparison is renamed into place only once all are written: a
    // disk that fills half-way leaves none of them (see `output::commit_together`).
    crate::output::commit_together(|| -> anyhow::Result<()> {
        // The recording (with the comparison table in it) before comparison.md and .json.
        if let Some(r) = &recorder {
            for run in &runs {
                crate::telemetry::merge_ranges(&mut layout.ranges, &run.ranges);
            }
            // The layout again, now with axis ranges from the data (replaces the first one).
            r.send_blueprint(&layout, true)?;
            r.log_text("metrics/comparison", &md)?;
            r.flush()?;
        }
        if !kj.is_empty() {
            cj["handling_kpis"] = Value::Object(kj);
        }
        crate::output::write_bytes(&out.join("comparison.md"), &md)?;
        // Plots.
        let cats: Vec<String> = KEY_METRICS
            .iter()
            .filter(|(p, _)| relevant(p) && runs.iter().any(|r| get(r, p).is_finite()))
            .map(|(p, l)| {
                // The sense in the unit line: "peak roll [°, lower is better]".
                let sense = sense(p);
                match l.find(" [") {
                    Some(k) => format!(
                        "{} [{}, {sense}]",
                        &l[..k],
                        l[k + 2..].trim_end_matches(']')
                    ),
                    None => format!("{l} [{sense}]"),
                }
            })
            .collect();
        let hard = runs
            .iter()
            .find(|r| r.name == "passive_hard")
            .unwrap_or(&runs[0]);
        let bars: Vec<(String, Vec<f64>)> = runs
            .iter()
            .map(|r| {
                let v = KEY_METRICS
                    .iter()
                    .filter(|(p, _)| relevant(p) && runs.iter().any(|r| get(r, p).is_finite()))
                    .map(|(p, _)| 100.0 * get(r, p) / get(hard, p))
                    .collect();
                (r.name.clone(), v)
            })
            .collect();
        bar_plot(
            &out.join("metrics_bars.png"),
            &format!(
                "{}: key metrics relative to {} (= 100)",
                scenario.name, hard.name
            ),
            "% of baseline",
            &cats,
            &bars,
        )?;
        // Transient overlays zoomed on the manoeuvre: from 1 s before |roll| first exceeds a
        // tenth of its peak to 1.5 s after it last does (the whole run when it never rolls).
        let (t_lo, t_hi) = {
            let s = &runs[0].samples;
            let peak = s
                .iter()
                .map(|x| x.attitude_rad[0].abs())
                .fold(0.0, f64::max);
            let on = |x: &&Sample| x.attitude_rad[0].abs() > 0.1 * peak;
            match (s.iter().find(on), s.iter().rev().find(on)) {
                (Some(a), Some(b)) if !straight && peak > 0.0 => (a.time_s - 1.0, b.time_s + 1.5),
                _ => (f64::NEG_INFINITY, f64::INFINITY),
            }
        };
        let zoomed = |r: &RunOut| -> Vec<Sample> {
            r.samples
                .iter()
                .filter(|s| s.time_s >= t_lo && s.time_s <= t_hi)
                .cloned()
                .collect()
        };
        let windows: Vec<Vec<Sample>> = runs.iter().map(zoomed).collect();
        let every = (windows[0].len() / 4000).max(1);
        // One series per run of a signal against time, thinned to about 4000 points.
        let per_run = |f: &dyn Fn(&Sample) -> f64| -> Vec<Series> {
            runs.iter()
                .zip(&windows)
                .map(|(r, w)| {
                    Series::new(
                        r.name.clone(),
                        w.iter().step_by(every).map(|s| (s.time_s, f(s))).collect(),
                    )
                })
                .collect()
        };
        let overlay = |f: &dyn Fn(&Sample) -> f64,
                       name: &str,
                       title: &str,
                       ylabel: &str,
                       bands: &[Band]|
         -> anyhow::Result<()> {
            line_plot(
                &out.join(name),
                title,
                "time [s]",
                ylabel,
                &per_run(f),
                bands,
            )
        };
        // A manoeuvre: the handling signals with the standard's instants (of the first run)
        // marked; on a flat road no ride plots (there is no ride to see).
        if !straight {
            let instants: Vec<(f64, &str)> = crate::telemetry::METRIC_INSTANTS
                .iter()
                .filter_map(|(p, what)| {
                    runs[0]
                        .metrics
                        .pointer(p)
                        .and_then(Value::as_f64)
                        .filter(|t| *t >= t_lo && *t <= t_hi)
                        .map(|t| (t, *what))
                })
                .collect();
            let marked = |f: &dyn Fn(&Sample) -> f64| -> Vec<Series> {
                let mut v = per_run(f);
                let (lo, hi) = v
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1))
                    .filter(|y| y.is_finite())
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |m, y| {
                        (m.0.min(y), m.1.max(y))
                    });
                if lo.is_finite() {
                    for (t, what) in &instants {
                        let label = format!("{what} ({} {t:.3} s)", runs[0].name);
                        v.push(Series::fixed(
                            label,
                            vec![(*t, lo), (*t, hi)],
                            crate::plot::INSTANT_COLOR,
                        ));
                    }
                }
                v
            };
            for (f, name, title, ylabel) in [
                (
                    &(|s: &Sample| s.rates_body_rad_s[2].to_degrees()) as &dyn Fn(&Sample) -> f64,
                    "yaw_rate.png",
                    "Yaw rate",
                    "yaw rate [°/s]",
                ),
                (
                    &|s: &Sample| s.accel_body_m_s2[1],
                    "lateral_accel.png",
                    "Lateral acceleration (body frame, unfiltered)",
                    "a_y [m/s²]",
                ),
                (
                    &|s: &Sample| s.sideslip_rad().to_degrees(),
                    "sideslip.png",
                    "Sideslip angle at the CoM",
                    "β [°]",
                ),
                (
                    &|s: &Sample| s.steering_wheel_rad.to_degrees(),
                    "steering.png",
                    "Steering-wheel angle",
                    "δ_SW [°]",
                ),
            ] {
                line_plot(
                    &out.join(name),
                    &format!("{}: {title}", scenario.name),
                    "time [s]",
                    ylabel,
                    &marked(f),
                    &[],
                )?;
            }
        }
        let ride = straight || !flat;
        // The seat's vertical acceleration as a ride engineer reads it: its PSD (Welch, Hann,
        // 50 % overlap, ~0.1 Hz), the band where ISO 2631-1's Wk weighting is within 3 dB of
        // its maximum shaded.
        let psd: Vec<Series> = runs
            .iter()
            .map(|r| {
                let dt = match r.samples.as_slice() {
                    [a, b, ..] => b.time_s - a.time_s,
                    _ => scenario.dt_s,
                };
                let x: Vec<f64> = r
                    .samples
                    .iter()
                    .map(|s| s.seat_accel_body_m_s2[2])
                    .collect();
                let seg = ((10.0 / dt) as usize).next_power_of_two().min(x.len());
                let (f, p) = crate::metrics::welch_psd(&x, dt, seg);
                // Averaged in 1/12-octave bands (a ride engineer's smoothing: the raw
                // periodogram of one road is a comb of wheelbase notches and spikes).
                let mut bands: Vec<(i64, f64, f64, usize)> = Vec::new();
                for (fi, pi) in f
                    .into_iter()
                    .zip(p)
                    .filter(|(f, _)| (0.2..=100.0).contains(f))
                {
                    let b = (12.0 * fi.log2()).floor() as i64;
                    match bands.last_mut() {
                        Some(last) if last.0 == b => {
                            last.1 += fi;
                            last.2 += pi;
                            last.3 += 1;
                        }
                        _ => bands.push((b, fi, pi, 1)),
                    }
                }
                Series::new(
                    r.name.clone(),
                    bands
                        .into_iter()
                        .map(|(_, fs, ps, n)| (fs / n as f64, ps / n as f64))
                        .collect(),
                )
            })
            .collect();
        let wk = crate::metrics::Weighting::Wk;
        let g: Vec<(f64, f64)> = (0..400)
            .map(|i| {
                let f = 0.1 * 10f64.powf(i as f64 / 100.0);
                (f, wk.analog_gain(f))
            })
            .collect();
        let gmax = g.iter().map(|p| p.1).fold(0.0, f64::max);
        let in_band: Vec<f64> = g
            .iter()
            .filter(|p| p.1 >= gmax / std::f64::consts::SQRT_2)
            .map(|p| p.0)
            .collect();
        let bands: Vec<Band> = match (in_band.first(), in_band.last()) {
            (Some(&a), Some(&b)) => vec![Band {
                from: a,
                to: b,
                label: format!("Wk within 3 dB of its peak ({a:.1}–{b:.1} Hz)"),
                across_y: false,
            }],
            _ => Vec::new(),
        };
        if ride {
            crate::plot::log_log_plot(
                &out.join("seat_accel_psd.png"),
                "Driver-seat vertical acceleration: PSD (Welch, 1/12-octave averages)",
                "frequency [Hz]",
                "PSD [(m/s²)²/Hz]",
                &psd,
                &bands,
            )?;
            overlay(
                &|s| s.seat_accel_body_m_s2[2],
                "seat_accel_z.png",
                "Driver-seat vertical acceleration",
                "a_z [m/s²]",
                &[],
            )?;
        }
        overlay(
            &|s| s.attitude_rad[0].to_degrees(),
            "roll.png",
            "Roll angle",
            "roll [°]",
            &[],
        )?;
        let cid = runs[0].corners[k].clone();
        let span_series: Vec<Series> = per_run(&|s| s.corners[k].damper_position_m * 1e3);
        let span_y: Vec<Band> = runs
            .iter()
            .find_map(|r| r.spans[k])
            .map(|(lo, hi)| Band::y(lo * 1e3, hi * 1e3, "bypass groove span (soft)"))
            .into_iter()
            .collect();
        line_plot(
            &out.join(format!("damper_position_{cid}.png")),
            &format!("{cid} damper piston position against the bypass groove span"),
            "time [s]",
            "piston position [mm]",
            &span_series,
            &span_y,
        )?;
        // Where the piston spends its time against the groove span: % of the run per 1 mm.
        let hist: Vec<Series> = runs
            .iter()
            .map(|r| {
                let x: Vec<f64> = r
                    .samples
                    .iter()
                    .map(|s| s.corners[k].damper_position_m * 1e3)
                    .collect();
                let (lo, hi) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |m, v| {
                    (m.0.min(*v), m.1.max(*v))
                });
                let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
                let n = (hi - lo) as usize;
                let mut bins = vec![0.0; n.max(1)];
                for v in &x {
                    let i = ((v - lo) as usize).min(bins.len() - 1);
                    bins[i] += 100.0 / x.len().max(1) as f64;
                }
                let mut pts = Vec::with_capacity(2 * bins.len() + 2);
                pts.push((lo, 0.0));
                for (i, b) in bins.iter().enumerate() {
                    pts.push((lo + i as f64, *b));
                    pts.push((lo + i as f64 + 1.0, *b));
                }
                pts.push((hi, 0.0));
                Series::new(r.name.clone(), pts)
            })
            .collect();
        let span_band: Vec<Band> = runs
            .iter()
            .find_map(|r| r.spans[k])
            .map(|(lo, hi)| Band {
                from: lo * 1e3,
                to: hi * 1e3,
                label: "bypass groove span (soft)".into(),
                across_y: false,
            })
            .into_iter()
            .collect();
        line_plot(
            &out.join(format!("piston_histogram_{cid}.png")),
            &format!("{cid} piston position: time spent per 1 mm, against the groove span"),
            "piston position [mm] (extension +)",
            "time [% of the run]",
            &hist,
            &span_band,
        )?;
        overlay(
            &|s| s.corners[k].damper.force_n,
            &format!("damper_force_{cid}.png"),
            &format!("{cid} damper force"),
            "force [N] (tension +)",
            &[],
        )?;
        overlay(
            &|s| s.corners[k].tire.fz_n,
            &format!("tire_load_{cid}.png"),
            &format!("{cid} tyre load"),
            "F_z [N]",
            &[],
        )?;
        // The summary last: its presence means every other output beside it is this run's.
        crate::output::write_json(&out.join("comparison.json"), &cj)?;
        Ok(())
    })?;
    print!("{md}");
    println!(
        "wrote comparison.json, comparison.md and plots to {}",
        out.dir().display()
    );
    Ok(runs)
}

#[cfg(test)]
mod tests {
    use super::difference;

    /// Percentages compare in points, everything else relatively (issue 24's example).
    #[test]
    fn percentages_compare_in_points() {
        let h = "/handling/x";
        assert_eq!(difference(h, "roll overshoot [%]", 3.4, 22.4), "-19.0 pt");
        assert_eq!(difference(h, "peak roll [°]", 3.0, 4.0), "-25.0 %");
        assert_eq!(difference(h, "peak roll [°]", 1.0, 0.0), "–");
        assert_eq!(difference(h, "roll overshoot [%]", 1.0, 0.0), "+1.0 pt");
        assert_eq!(difference(h, "x [%]", f64::NAN, 1.0), "–");
        // Within the step's tolerance: no ranking (0.4 % of a handling figure, 0.9 % of
        // a comfort one), beyond it a difference.
        assert!(difference(h, "peak roll [°]", 1.004, 1.0).starts_with('≈'));
        assert!(difference("/comfort/aw_z_m_s2", "a_w [m/s²]", 1.009, 1.0).starts_with('≈'));
        assert_eq!(difference(h, "peak roll [°]", 1.006, 1.0), "+0.6 %");
    }

    #[test]
    fn three_significant_figures() {
        assert_eq!(super::sig3(12.2386), "12.2");
        assert_eq!(super::sig3(0.050777), "0.0508");
        assert_eq!(super::sig3(1234.5), "1234");
        assert_eq!(super::sig3(-4.04341), "-4.04");
        assert_eq!(super::sig3(1.234e-7), "1.23e-7");
    }
}
