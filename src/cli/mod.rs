//! The command line: argument structs (what the flags say, no I/O) and one function per
//! subcommand that resolves them into a validated run and executes it.

pub mod compare;
mod converge;
mod dyno;
mod kc;
mod metrics;
mod procedure;
mod shim;
mod sim;
mod sweep;
mod telemetry;
mod tire;

use std::path::Path;

use clap::{Parser, Subcommand};

/// vsasim: vehicles with variable shock absorbers.
#[derive(Debug, Parser)]
#[command(name = "vsasim", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Damper test bench: F–V, F–S loops, groove sensitivity, 2-D maps, the paper's figures.
    #[command(subcommand)]
    Dyno(dyno::DynoCommand),
    /// Annular shim (clamped inside, free outside) under uniform pressure.
    Shim(shim::ShimArgs),
    /// Run a scenario: timeseries.csv and metrics.json.
    Run(sim::RunArgs),
    /// Sample a road's two wheel tracks to road.csv, or query it at points.
    Road(sim::RoadArgs),
    /// Vehicle facts: masses and the settled static state.
    #[command(subcommand)]
    Vehicle(sim::VehicleCommand),
    /// Shaker rig: frequency response of a quarter car or a full car on posts.
    Rig(sim::RigArgs),
    /// Kinematics report of the suspension hardpoints (camber, toe, roll centre, anti-dive).
    Kc(kc::KcArgs),
    /// Run one scenario with several dampers in parallel and compare them.
    Compare(compare::CompareArgs),
    /// Metrics of measured data.
    #[command(subcommand)]
    Metrics(metrics::MetricsCommand),
    /// Tyre test rig: steady-state force and moment curves of a TOML or `.tir` tyre.
    #[command(subcommand)]
    Tire(tire::TireCommand),
    /// Multi-run test procedures of the standards (FMVSS 126: slowly increasing steer,
    /// then the sine with dwell series).
    #[command(subcommand)]
    Procedure(procedure::ProcedureCommand),
    /// Step convergence: scenarios' headline KPIs against the integration step, tabulated
    /// and plotted, with the largest step whose KPIs stay within tolerance.
    Converge(converge::ConvergeArgs),
    /// Design studies: plan a study's cases, run them (all cores, or one shard of a job
    /// array), report the merged results and the Pareto-optimal designs.
    #[command(subcommand)]
    Sweep(sweep::SweepCommand),
}

/// Parse the command line and run it.
pub fn run() -> anyhow::Result<()> {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    check_visible_words(&args)?;
    execute(Cli::parse_from(args))
}

/// Run a command line given as words (the first is the program name), as the binary would;
/// for benchmarks and embedding. `--help` and bad flags come back as errors.
pub fn run_args<I, T>(args: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    check_visible_words(&args)?;
    execute(Cli::try_parse_from(args)?)
}

/// Refuse a command-line word holding an invisible character ([`crate::input::is_invisible`]:
/// a byte-order mark, a zero-width or no-break space, a control character), naming it, its
/// column and the flag it is the value of: copied from a document or a web page, it would
/// make a number "invalid" or a file "missing" with nothing to see in the error. Decided
/// once, here, for every flag and value of every command.
fn check_visible_words(args: &[std::ffi::OsString]) -> anyhow::Result<()> {
    for (i, a) in args.iter().enumerate().skip(1) {
        let word = a.to_string_lossy();
        let Some(note) = crate::input::invisible_note(&word) else {
            continue;
        };
        let prev = args[i - 1].to_string_lossy();
        let of = if !word.starts_with('-') && prev.starts_with('-') && i > 1 {
            format!(" (the value of {})", crate::input::shown(&prev))
        } else {
            String::new()
        };
        anyhow::bail!(
            "command-line word {i} `{}`{of}: {note}; retype it (copied from a document or a web page?)",
            crate::input::shown(&word)
        );
    }
    Ok(())
}

fn execute(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Dyno(c) => dyno::run(c),
        Command::Shim(a) => shim::run(&a),
        Command::Run(a) => sim::run_cmd(&a),
        Command::Road(a) => sim::road_cmd(&a),
        Command::Vehicle(c) => sim::vehicle_cmd(&c),
        Command::Rig(a) => sim::rig_cmd(&a),
        Command::Kc(a) => kc::run_cmd(&a),
        Command::Compare(a) => compare::run_cmd(&a),
        Command::Metrics(c) => metrics::run(&c),
        Command::Tire(c) => tire::run(&c),
        Command::Procedure(c) => procedure::run(&c),
        Command::Converge(a) => converge::run_cmd(&a),
        Command::Sweep(c) => sweep::run(&c),
    }
}

/// Write rows to a CSV file with a header.
pub(crate) fn write_csv(
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = Vec<f64>>,
) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| {
        let mut w = csv::Writer::from_path(p)?;
        w.write_record(header)?;
        for r in rows {
            w.write_record(r.iter().map(|v| format!("{v}")))?;
        }
        w.flush()?;
        Ok(())
    })
}

/// Reject non-finite or non-positive numbers given for a flag.
pub(crate) fn check_positive(flag: &str, values: &[f64]) -> anyhow::Result<()> {
    for &v in values {
        if !(v.is_finite() && v > 0.0) {
            anyhow::bail!("{flag}: {v} is not a positive number");
        }
    }
    Ok(())
}

/// A `--load-case NAME` flag checked against the vehicle it applies to, so that a case the
/// vehicle does not define is an error that names the flag, the cases there are and the
/// closest of them.
pub(crate) fn check_load_case_flag(
    v: &crate::vehicle::VehicleConfig,
    case: &str,
) -> anyhow::Result<()> {
    let vehicle = &v.path;
    let names: Vec<&str> = v.load_cases.iter().map(|c| c.name.as_str()).collect();
    if names.contains(&case) {
        return Ok(());
    }
    let hint = crate::input::did_you_mean(case, &names)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default();
    if names.is_empty() {
        anyhow::bail!(
            "--load-case {case}: {} defines no load cases",
            vehicle.display()
        );
    }
    anyhow::bail!(
        "--load-case {case}: {} defines no load case `{case}`{hint}; its cases: {}",
        vehicle.display(),
        names.join(", ")
    )
}
