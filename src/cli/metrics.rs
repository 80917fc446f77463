//! `vsasim metrics comfort`: ISO 2631-1 measures of a measured signal.

use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};
use serde_json::json;

use crate::metrics::{ComfortAccumulator, Weighting};

#[derive(Debug, Subcommand)]
pub enum MetricsCommand {
    /// Weighted r.m.s., VDV, MTVV and crest factor of one acceleration column.
    Comfort(ComfortArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum WeightingArg {
    /// Vertical, seated.
    Wk,
    /// Horizontal.
    Wd,
    /// Rotational.
    We,
    /// Motion sickness.
    Wf,
}

#[derive(Debug, Args)]
pub struct ComfortArgs {
    /// CSV file with a header row.
    #[arg(long)]
    input: PathBuf,
    /// Acceleration column, m/s² (rad/s² for `we`).
    #[arg(long)]
    column: String,
    /// ISO 2631-1 weighting.
    #[arg(long, value_enum)]
    weighting: WeightingArg,
    /// Time column, s (uniformly sampled).
    #[arg(long, default_value = "time_s")]
    time_column: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Largest CSV file `metrics comfort` reads, bytes (16 GiB: a day of 40 columns at
/// 1 kHz).
const MAX_COMFORT_INPUT_BYTES: u64 = 16 << 30;

/// Stream the (time, value) pairs of two columns of a CSV file, checking each value.
fn for_each_sample(
    a: &ComfortArgs,
    mut f: impl FnMut(usize, f64, f64) -> anyhow::Result<()>,
) -> anyhow::Result<usize> {
    // Streamed, so memory stays bounded by a row; the size is bounded only to refuse a
    // file that never ends.
    let mut rdr = csv::Reader::from_reader(crate::input::open_stream(
        &a.input,
        MAX_COMFORT_INPUT_BYTES,
    )?);
    let headers = rdr
        .headers()
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?
        .clone();
    let find = |name: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .ok_or_else(|| {
                let columns = headers.iter().collect::<Vec<_>>().join(", ");
                anyhow::anyhow!(
                    "{}: no column `{name}` (columns: {}){}",
                    a.input.display(),
                    crate::input::shown(&columns),
                    crate::input::invisible_note(&columns)
                        .map(|n| format!("; the header holds an {n}"))
                        .unwrap_or_default()
                )
            })
    };
    let (it, ix) = (find(&a.time_column)?, find(&a.column)?);
    let mut rec = csv::StringRecord::new();
    let mut row = 0;
    while rdr
        .read_record(&mut rec)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?
    {
        let num = |i: usize, name: &str| -> anyhow::Result<f64> {
            let s = rec.get(i).unwrap_or("").trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "{}: row {} column `{name}`: \"{}\" is {}",
                        a.input.display(),
                        row + 2,
                        crate::input::shown(s),
                        crate::input::not_a_number(s, "not a finite number")
                    )
                })
        };
        let x = num(ix, &a.column)?;
        if x.abs() > MAX_ACCELERATION_M_S2 {
            anyhow::bail!(
                "{}: row {} column `{}`: {x} m/s² is beyond any vehicle measurement (at most {MAX_ACCELERATION_M_S2} m/s², 1000 g, in magnitude; check the unit)",
                a.input.display(),
                row + 2,
                a.column
            );
        }
        f(row, num(it, &a.time_column)?, x)?;
        row += 1;
    }
    Ok(row)
}

/// Largest acceleration magnitude a comfort input may hold, m/s² (1000 g: shocks in crash
/// tests; ride data stay below a few g).
const MAX_ACCELERATION_M_S2: f64 = 1e4;

pub fn run(c: &MetricsCommand) -> anyhow::Result<()> {
    let MetricsCommand::Comfort(a) = c;
    // Two passes over the file, in memory that does not grow with it: the first finds the
    // sample rate, the second weights the signal.
    let (mut t0, mut t_last) = (f64::NAN, f64::NAN);
    let n = for_each_sample(a, |row, t, _| {
        if row == 0 {
            t0 = t;
        }
        t_last = t;
        Ok(())
    })?;
    if n < 16 {
        anyhow::bail!(
            "{}: {n} samples are too few for a weighted r.m.s.",
            a.input.display(),
        );
    }
    let dt = (t_last - t0) / (n - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        anyhow::bail!(
            "{}: column `{}` does not increase",
            a.input.display(),
            a.time_column
        );
    }
    let w = match a.weighting {
        WeightingArg::Wk => Weighting::Wk,
        WeightingArg::Wd => Weighting::Wd,
        WeightingArg::We => Weighting::We,
        WeightingArg::Wf => Weighting::Wf,
    };
    // The weighting filters are band-limited at 100 Hz (Wk, Wd, We; the pre-warped
    // bilinear transform needs the sample rate above twice that) or at 0.63 Hz (Wf).
    let fs_hz = 1.0 / dt;
    let min_hz = if w == Weighting::Wf { 5.0 } else { 210.0 };
    if !(min_hz..=1e6).contains(&fs_hz) {
        anyhow::bail!(
            "{}: column `{}` samples at {fs_hz:.4e} Hz; the {w:?} weighting needs {min_hz} Hz to 1 MHz: resample first",
            a.input.display(),
            a.time_column
        );
    }
    let mut acc = ComfortAccumulator::new(w, fs_hz);
    let mut prev = f64::NAN;
    let mut first = f64::NAN;
    let n2 = for_each_sample(a, |row, t, x| {
        if row == 0 {
            first = t;
        }
        if row > 0 && ((t - prev) / dt - 1.0).abs() > 0.01 {
            anyhow::bail!(
                "{}: row {}: time step {} s differs from the mean {dt} s; resample to a uniform rate first",
                a.input.display(),
                row + 2,
                t - prev
            );
        }
        prev = t;
        acc.push(x);
        Ok(())
    })?;
    // The file is read twice (an input must be a regular file, see `input::open_stream`):
    // the second pass must have read what the first did.
    if n2 != n || first.to_bits() != t0.to_bits() || prev.to_bits() != t_last.to_bits() {
        anyhow::bail!(
            "{}: the file changed while it was read (the first pass read {n} samples from t = {t0} to {t_last} s, the second {n2} from {first} to {prev} s); copy it and give the copy",
            a.input.display()
        );
    }
    let t = [t0, t_last];
    let fs = 1.0 / dt;
    let m = acc.finish();
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "input": a.input, "column": a.column, "weighting": w, "sample_rate_hz": fs, "duration_s": t[t.len() - 1] - t[0],
                "aw": m.aw, "vdv": m.vdv, "mtvv": m.mtvv, "crest_factor": m.crest_factor,
                "units": {"aw": "m/s^2", "vdv": "m/s^1.75", "mtvv": "m/s^2", "crest_factor": "1"},
            }))?
        );
    } else {
        println!(
            "{} `{}`, {w:?}, {fs:.0} Hz, {:.1} s",
            a.input.display(),
            a.column,
            t[t.len() - 1] - t[0]
        );
        println!(
            "a_w = {:.4} m/s², VDV = {:.4} m/s^1.75, MTVV = {:.4} m/s², crest factor = {:.2}",
            m.aw, m.vdv, m.mtvv, m.crest_factor
        );
    }
    Ok(())
}
