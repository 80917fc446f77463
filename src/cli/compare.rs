//! `vsasim compare`: one scenario, several dampers, run in parallel.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde_json::{Map, Value, json};

use crate::output::OutputDir;
use crate::plot::{Band, Series, bar_plot, line_plot};
use crate::sim::report::run_metrics;
use crate::sim::{Observer, RunSetup, Sample, Scenario, run};

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Scenario file.
    scenario: PathBuf,
    /// Dampers to compare, comma-separated (vsa, passive_soft, passive_hard, linear:N, files).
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

/// Key metrics of the comparison table: (JSON pointer, label, lower is better).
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
const COMPARE_OUTPUTS: [&str; 5] = [
    "comparison.json",
    "comparison.md",
    "metrics_bars.png",
    "seat_accel_z.png",
    "roll.png",
];
/// Per-corner plots of `compare`, by prefix.
const COMPARE_OUTPUT_PREFIXES: [&str; 3] = ["damper_position_", "damper_force_", "tire_load_"];

struct RunOut {
    name: String,
    /// Value ranges of the recorded series (empty without a recording).
    ranges: crate::telemetry::SeriesRanges,
    metrics: Value,
    samples: Vec<Sample>,
    spans: Vec<Option<(f64, f64)>>,
    corners: Vec<String>,
}

fn pct(a: f64, b: f64) -> String {
    if !(a.is_finite() && b.is_finite()) || b.abs() < 1e-12 {
        "–".into()
    } else {
        format!("{:+.1} %", (a - b) / b * 100.0)
    }
}

pub fn run_cmd(a: &CompareArgs) -> anyhow::Result<()> {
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
    let mut scenario = Scenario::load(&a.scenario, &a.set)?;
    if let Some(case) = &a.load_case {
        scenario.load_case = Some(case.clone());
    }
    let mut setups = Vec::new();
    for d in &a.dampers {
        setups.push(
            RunSetup::load(scenario.clone(), Some(d)).with_context(|| format!("damper `{d}`"))?,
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
                anyhow::bail!(
                    "--dampers: `{}` and `{}` are the same damper ({}): the comparison would have two runs of one name",
                    a.dampers[j],
                    a.dampers[i],
                    s.damper_name
                );
            }
            anyhow::bail!(
                "--dampers: `{}` and `{}` differ only in characters a recording cannot hold apart (both are `{key}` there)",
                a.dampers[j],
                a.dampers[i]
            );
        }
    }
    let out = OutputDir::prepare(&a.out, &COMPARE_OUTPUTS, &COMPARE_OUTPUT_PREFIXES)?;
    let every = a.telemetry.every(scenario.dt_s)?;
    let recording = a.telemetry.wants_recording();
    // One recording for all runs: each run's scene under runs/<damper>/, side by side.
    let mut layout = crate::telemetry::LayoutSpec::for_runs(
        &setups.iter().collect::<Vec<_>>(),
        "metrics/comparison",
    );
    let recorder = if recording {
        let r = crate::telemetry::Recorder::open(
            &a.telemetry.target(),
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
                    });
                    let mut obs: Vec<&mut dyn Observer> = vec![];
                    if let Some(t) = trace.as_mut() {
                        obs.push(t);
                    }
                    let r = run(setup, &mut obs, false)
                        .with_context(|| format!("damper `{}`", setup.damper_name))?;
                    let metrics = run_metrics(setup, &r);
                    let ranges = match trace {
                        Some(t) => t.finish(&crate::telemetry::json_markdown(&metrics)?)?,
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
    let cj = json!({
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
        if runs.iter().all(|r| !get(r, p).is_finite()) {
            continue;
        }
        md += &format!("| {label} |");
        for r in &runs {
            let v = get(r, p);
            md += &if v.is_finite() {
                format!(" {v:.4} |")
            } else {
                " n/a |".to_string()
            };
        }
        for r in runs
            .iter()
            .filter(|r| !base.iter().any(|b| b.name == r.name))
        {
            for b in &base {
                md += &format!(" {} |", pct(get(r, p), get(b, p)));
            }
        }
        md += "\n";
    }
    md += &format!(
        "\nRuns in parallel: {:.2} s wall for all {} runs ({:.2} s if run one after another).\n",
        wall,
        runs.len(),
        sum_single
    );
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
    crate::output::write_bytes(&out.join("comparison.md"), &md)?;
    // Plots.
    let cats: Vec<String> = KEY_METRICS
        .iter()
        .filter(|(p, _)| runs.iter().any(|r| get(r, p).is_finite()))
        .map(|(_, l)| l.to_string())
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
                .filter(|(p, _)| runs.iter().any(|r| get(r, p).is_finite()))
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
    let every = (runs[0].samples.len() / 4000).max(1);
    // One series per run of a signal against time, thinned to about 4000 points.
    let per_run = |f: &dyn Fn(&Sample) -> f64| -> Vec<Series> {
        runs.iter()
            .map(|r| {
                Series::new(
                    r.name.clone(),
                    r.samples
                        .iter()
                        .step_by(every)
                        .map(|s| (s.time_s, f(s)))
                        .collect(),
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
    overlay(
        &|s| s.seat_accel_body_m_s2[2],
        "seat_accel_z.png",
        "Driver-seat vertical acceleration",
        "a_z [m/s²]",
        &[],
    )?;
    overlay(
        &|s| s.attitude_rad[0].to_degrees(),
        "roll.png",
        "Roll angle",
        "roll [°]",
        &[],
    )?;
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
    let cid = runs[0].corners[k].clone();
    let span_series: Vec<Series> = per_run(&|s| s.corners[k].damper_position_m * 1e3)
        .into_iter()
        .chain(
            runs.iter()
                .find_map(|r| r.spans[k])
                .into_iter()
                .flat_map(|(lo, hi)| {
                    let t_end = runs[0].samples.last().map_or(0.0, |s| s.time_s);
                    [
                        Series::new(
                            "groove span start",
                            vec![(0.0, lo * 1e3), (t_end, lo * 1e3)],
                        ),
                        Series::new("groove span end", vec![(0.0, hi * 1e3), (t_end, hi * 1e3)]),
                    ]
                }),
        )
        .collect();
    line_plot(
        &out.join(format!("damper_position_{cid}.png")),
        &format!("{cid} damper piston position against the bypass groove span"),
        "time [s]",
        "piston position [mm]",
        &span_series,
        &[],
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
    print!("{md}");
    println!(
        "wrote comparison.json, comparison.md and plots to {}",
        out.dir().display()
    );
    Ok(())
}
