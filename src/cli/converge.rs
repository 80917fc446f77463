//! `vsasim converge`: each scenario's headline KPIs against the integration step
//! (`crate::sim::converge`), tabulated and plotted, with the largest converged step.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use crate::output::OutputDir;
use crate::sim::converge::{Group, StepRun, Study, study};
use crate::sim::{RunSetup, Scenario, run};

/// `vsasim converge` arguments.
#[derive(Debug, Args)]
pub struct ConvergeArgs {
    /// Scenario files (scenarios/*.toml).
    #[arg(required = true)]
    scenarios: Vec<PathBuf>,
    /// Steps to run, ms, comma-separated; the finest is the reference [default: steps that
    /// divide the default 200 Hz time-series period, 5 ms].
    #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,1,1.25,2.5,5")]
    steps_ms: Vec<f64>,
    /// Damper on every corner [default: each scenario's own].
    #[arg(long)]
    damper: Option<String>,
    /// Override a scenario key for every run (as `run --set`), e.g. --set duration_s=5.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory: convergence.md, convergence.csv, convergence.json, one PNG per
    /// scenario.
    #[arg(long)]
    out: PathBuf,
}

/// Run every (scenario, step) pair, compare, write the tables and plots.
pub fn run_cmd(a: &ConvergeArgs) -> anyhow::Result<()> {
    super::check_positive("--steps-ms", &a.steps_ms)?;
    let mut steps: Vec<f64> = a.steps_ms.iter().map(|ms| ms * 1e-3).collect();
    steps.sort_by(f64::total_cmp);
    steps.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
    if steps.len() < 2 {
        anyhow::bail!("--steps-ms: give at least two steps (the finest is the reference)");
    }
    // Every scenario loads (and every step is a valid `dt_s`) before anything runs.
    // Each scenario's file, vehicle and road are read once for all its steps (a vehicle or
    // road that does not load fails that scenario's runs, as a run's error would).
    let mut jobs = Vec::new();
    let mut groups = Vec::new();
    let mut parts = Vec::new();
    for (k, path) in a.scenarios.iter().enumerate() {
        let text = Scenario::read(path)?;
        let scenario = Scenario::parse(&text, path, &a.set)?;
        groups.push(groups_of(&scenario)?);
        parts.push(
            crate::vehicle::VehicleConfig::load(&scenario.vehicle)
                .map_err(anyhow::Error::from)
                .and_then(|v| Ok((v, crate::road::load_road(&scenario.road)?)))
                .map_err(|e| format!("{e:#}")),
        );
        for &dt in &steps {
            let mut set = a.set.clone();
            set.push(format!("dt_s={dt}"));
            // The time series is not written here: a CSV rate the step cannot give does
            // not stop the study.
            set.push(format!("csv_rate_hz={}", 1.0 / dt));
            let scenario = Scenario::parse(&text, path, &set)
                .with_context(|| format!("converge: {} at {} ms", path.display(), dt * 1e3))?;
            jobs.push((path.clone(), dt, scenario, k));
        }
    }
    let out = OutputDir::prepare(
        &a.out,
        &["convergence.md", "convergence.csv", "convergence.json"],
        &[],
    )?;
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let total = jobs.len();
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "converge [{bar:40}] {pos}/{len} runs ({eta}) {msg}",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    let queue = std::sync::Mutex::new(jobs.into_iter().enumerate().collect::<Vec<_>>());
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.min(total) {
            s.spawn(|| {
                loop {
                    let job = queue.lock().unwrap_or_else(|e| e.into_inner()).pop();
                    let Some((i, (path, dt, scenario, k))) = job else {
                        break;
                    };
                    let metrics = parts[k]
                        .as_ref()
                        .map_err(|e| anyhow::anyhow!("{e}"))
                        .and_then(|(vehicle, road)| {
                            RunSetup::with_vehicle(
                                scenario,
                                vehicle,
                                Some(road),
                                a.damper.as_deref(),
                            )
                        })
                        .and_then(|setup| {
                            let r = run(&setup, &mut [], false)?;
                            Ok(crate::sim::report::run_metrics(&setup, &r))
                        })
                        .map_err(|e| format!("{e:#}"));
                    bar.set_message(format!("{} at {} ms", path.display(), dt * 1e3));
                    bar.inc(1);
                    results
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push((i, path, dt, metrics));
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    results.sort_by_key(|r| r.0);
    let mut studies = Vec::new();
    for (path, groups) in a.scenarios.iter().zip(&groups) {
        let runs: Vec<StepRun> = results
            .iter()
            .filter(|r| &r.1 == path)
            .map(|r| StepRun {
                dt_s: r.2,
                metrics: r.3.clone(),
            })
            .collect();
        let name = path.file_stem().map_or_else(
            || path.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        studies.push(study(&name, groups, runs));
    }
    for s in &studies {
        plot(&out.join(format!("{}_convergence.png", s.scenario)), s)?;
    }
    write_csv(&out.join("convergence.csv"), &studies)?;
    crate::output::write_json(
        &out.join("convergence.json"),
        &serde_json::to_value(&studies)?,
    )?;
    let md = markdown(&studies);
    crate::output::write_with(&out.join("convergence.md"), |p| {
        std::fs::write(p, &md).map_err(Into::into)
    })?;
    print!("{md}");
    println!("wrote {}", out.dir().display());
    Ok(())
}

/// What a scenario measures: ride on a rough road, obstacles, a steering manoeuvre, and a
/// long (thermal) run of two minutes or more.
fn groups_of(s: &Scenario) -> anyhow::Result<Vec<Group>> {
    let road = crate::road::load_road(&s.road)?;
    let mut g = Vec::new();
    if !matches!(road.surface, crate::road::Surface::Flat) {
        g.push(Group::Ride);
    }
    if !road.obstacles.is_empty() {
        g.push(Group::Obstacle);
    }
    let straight = match &s.steering {
        crate::sim::SteeringSpec::Open(p) => matches!(p, crate::driver::SteeringProgram::None),
        crate::sim::SteeringSpec::Path { path, .. } => path == "straight",
    };
    if !straight {
        g.push(Group::Handling);
    }
    if s.duration_s >= 120.0 {
        g.push(Group::Thermal);
    }
    Ok(g)
}

fn fmt_ms(dt_s: f64) -> String {
    format!("{}", (dt_s * 1e6).round() / 1e3)
}

/// Per scenario: KPIs × steps (value at the finest step, deviations at the others).
pub fn markdown(studies: &[Study]) -> String {
    let mut md = String::from(
        "# Step convergence\n\nEach KPI's relative deviation from the finest step's run; \
         tolerance 1 % for the ISO 2631 comfort figures, 0.5 % for the rest (KPIs below \
         their floor, such as a roll of hundredths of a degree on a straight road, are not \
         compared). `ok` marks a step where every KPI is within tolerance.\n",
    );
    for s in studies {
        let groups: Vec<String> = s
            .groups
            .iter()
            .map(|g| format!("{g:?}").to_lowercase())
            .collect();
        md += &format!(
            "\n## {} ({})\n\n| KPI | value |",
            s.scenario,
            groups.join(", ")
        );
        for dt in &s.steps_s[1..] {
            md += &format!(" {} ms |", fmt_ms(*dt));
        }
        md += "\n|---|---:|";
        md += &"---:|".repeat(s.steps_s.len() - 1);
        md += "\n";
        for k in &s.kpis {
            md += &format!(
                "| {} | {} |",
                k.name,
                k.values[0].map_or("–".into(), |v| format!("{v:.4}"))
            );
            for d in &k.deviations[1..] {
                md += &d.map_or(" failed |".into(), |d| format!(" {:+.2} % |", 100.0 * d));
            }
            md += "\n";
        }
        md += &format!("| **within tolerance** | ({} ms) |", fmt_ms(s.steps_s[0]));
        for p in &s.passes[1..] {
            md += if *p { " ok |" } else { " no |" };
        }
        md += "\n";
        for (i, e) in &s.failures {
            md += &format!("\nAt {} ms the run failed: {e}\n", fmt_ms(s.steps_s[*i]));
        }
        md += &format!(
            "\nLargest converged step: {}\n",
            s.largest_converged_s
                .map_or("none".into(), |d| format!("{} ms", fmt_ms(d)))
        );
    }
    md
}

fn write_csv(path: &std::path::Path, studies: &[Study]) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| {
        let mut w = csv::Writer::from_path(p)?;
        w.write_record([
            "scenario",
            "kpi",
            "tolerance",
            "step_ms",
            "value",
            "deviation",
        ])?;
        for s in studies {
            for k in &s.kpis {
                for (i, dt) in s.steps_s.iter().enumerate() {
                    w.write_record([
                        s.scenario.clone(),
                        k.name.clone(),
                        format!("{}", k.tolerance.relative()),
                        fmt_ms(*dt),
                        k.values[i].map_or(String::new(), |v| format!("{v}")),
                        k.deviations[i].map_or(String::new(), |v| format!("{v}")),
                    ])?;
                }
            }
        }
        w.flush()?;
        Ok(())
    })
}

/// |deviation| in % against the step, one line per KPI, the tolerances as bands.
fn plot(path: &std::path::Path, s: &Study) -> anyhow::Result<()> {
    let series: Vec<crate::plot::Series> = s
        .kpis
        .iter()
        .map(|k| {
            crate::plot::Series::new(
                k.name.clone(),
                s.steps_s
                    .iter()
                    .zip(&k.deviations)
                    .filter_map(|(dt, d)| d.map(|d| (dt * 1e3, 100.0 * d)))
                    .collect(),
            )
        })
        .collect();
    crate::plot::line_plot(
        path,
        &format!("{}: KPIs against the step", s.scenario),
        "step [ms]",
        "deviation from the finest step [%]",
        &series,
        &[],
    )
}
