//! `vsasim sweep plan|run|report`.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};

use crate::sweep::{RunOptions, Shard, Study};

#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Plan a study: `DIR/plan.json` with every case's id and exact overrides.
    Plan(PlanArgs),
    /// Run the planned cases not finished yet (all cores), or one shard of them.
    Run(RunArgs),
    /// Merge the results: results.parquet, results.csv, designs.csv, pareto.csv,
    /// report.md, plots.
    Report(ReportArgs),
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Study file (studies/*.toml).
    study: PathBuf,
    /// Sweep directory.
    #[arg(long)]
    out: PathBuf,
    /// Replace a different plan already in the directory.
    #[arg(long)]
    force: bool,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Sweep directory (made by `sweep plan`).
    dir: PathBuf,
    /// Run shard I of N (0-based; case k belongs to shard k mod N). Without it, the shard
    /// comes from SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT, JOB_COMPLETION_INDEX with
    /// VSASIM_SHARD_COUNT, or AWS_BATCH_JOB_ARRAY_INDEX/AWS_BATCH_JOB_ARRAY_SIZE, if set.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Worker threads (default: every core; SLURM_CPUS_PER_TASK under Slurm).
    #[arg(long)]
    threads: Option<usize>,
    /// Run failed cases again (finished cases are always skipped).
    #[arg(long)]
    retry_failed: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Keep every case's time series as DIR/timeseries/<case id>.csv (by default only the
    /// metrics are kept: a worker's memory does not grow with the runs).
    #[arg(long)]
    timeseries: bool,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Sweep directory.
    dir: PathBuf,
    /// Fail if any planned case has no result yet.
    #[arg(long)]
    require_complete: bool,
}

pub fn run(c: &SweepCommand) -> anyhow::Result<()> {
    match c {
        SweepCommand::Plan(a) => plan_cmd(a),
        SweepCommand::Run(a) => run_cmd(a),
        SweepCommand::Report(a) => report_cmd(a),
    }
}

fn plan_cmd(a: &PlanArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let study = Study::load(&a.study)?;
    let plan = crate::sweep::plan(&study)?;
    plan.write(&a.out, a.force)?;
    // The study as planned, beside the plan (the plan names its absolute path too).
    crate::output::write_bytes(
        &a.out.join("study.toml"),
        crate::input::read_bytes(&a.study)?,
    )?;
    println!(
        "{}: {} designs × {} scenarios → {} cases; wrote {} in {:.3} s",
        study.name,
        plan.designs.len(),
        study.scenarios.len(),
        plan.cases.len(),
        crate::sweep::plan_path(&a.out).display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn threads(flag: Option<usize>) -> anyhow::Result<usize> {
    if let Some(n) = flag {
        if n == 0 {
            anyhow::bail!("--threads 0: at least one thread");
        }
        return Ok(n);
    }
    if let Ok(v) = std::env::var("SLURM_CPUS_PER_TASK")
        && let Ok(n) = v.trim().parse::<usize>()
        && n > 0
    {
        return Ok(n);
    }
    Ok(std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn run_cmd(a: &RunArgs) -> anyhow::Result<()> {
    let (shard, source) = Shard::resolve(a.shard.as_deref(), |k| std::env::var(k).ok())
        .map_err(anyhow::Error::msg)?;
    let threads = threads(a.threads)?;
    let s = crate::sweep::run(
        &a.dir,
        &RunOptions {
            shard,
            threads,
            retry_failed: a.retry_failed,
            progress: !a.quiet,
            timeseries: a.timeseries,
        },
    )?;
    let ran = s.ok + s.failed;
    let t = &s.timing;
    // What the sweep adds to the runs themselves: finding the case's files, the cache
    // look-ups and writing the result (not the simulation, not the builds of roads and
    // damper tables that `vsasim run` does as well, not a worker's wait for another's build).
    let overhead = (t.total_s - t.simulate_s - t.build_s - t.wait_s).max(0.0);
    println!(
        "shard {shard} ({source}): {} cases, {} finished before (skipped); ran {ran} ({} ok, {} failed) in {:.2} s on {threads} threads",
        s.shard_cases, s.skipped, s.ok, s.failed, s.wall_s
    );
    if ran > 0 {
        println!(
            "  {:.3} cases per core-second; per case {:.3} s simulation, {:.3} s building roads/dampers/vehicles, {:.3} s waiting for another worker's build, {:.4} s sweep overhead ({:.2} % of the simulation); built {} roads, {} dampers, {} vehicles ({} + {} + {} reused)",
            ran as f64 / (s.wall_s * threads as f64),
            t.simulate_s / ran as f64,
            t.build_s / ran as f64,
            t.wait_s / ran as f64,
            overhead / ran as f64,
            100.0 * overhead / t.simulate_s.max(1e-12),
            s.builds.0,
            s.builds.1,
            s.builds.2,
            s.hits.0,
            s.hits.1,
            s.hits.2
        );
    }
    Ok(())
}

fn report_cmd(a: &ReportArgs) -> anyhow::Result<()> {
    let s = crate::sweep::report(&a.dir)?;
    println!(
        "{} cases: {} ok, {} failed, {} not run; {} designs ({} complete), {} Pareto-optimal: {}",
        s.cases,
        s.ok,
        s.failed,
        s.missing,
        s.designs,
        s.complete_designs,
        s.pareto.len(),
        s.pareto.join(", ")
    );
    println!("wrote {} in {}", s.files.join(", "), a.dir.display());
    if a.require_complete && s.missing > 0 {
        anyhow::bail!(
            "{}: {} planned cases have no result (run `vsasim sweep run {}`)",
            a.dir.display(),
            s.missing,
            a.dir.display()
        );
    }
    Ok(())
}
