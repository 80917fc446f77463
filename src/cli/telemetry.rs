//! Recording flags shared by `run` and `compare`.

use std::path::PathBuf;

use clap::Args;

use crate::telemetry::RecordingTarget;

/// Rerun recording options.
#[derive(Debug, Args, Clone)]
pub struct TelemetryArgs {
    /// Save a Rerun recording (.rrd).
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
    /// Start the Rerun viewer (if installed) and stream to it.
    #[arg(long)]
    pub spawn: bool,
    /// Stream to a running viewer [default URL: rerun+http://127.0.0.1:9876/proxy].
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "rerun+http://127.0.0.1:9876/proxy")]
    pub connect: Option<String>,
    /// Recording rate of the plotted signals, Hz [default: every step, or every n-th step
    /// for a run of more than 60,000 steps, the n that keeps it within 60,000 rows].
    #[arg(long)]
    pub rrd_rate_hz: Option<f64>,
}

impl TelemetryArgs {
    /// Any recording asked for?
    pub fn wants_recording(&self) -> bool {
        self.target().any()
    }

    /// Where to send it.
    pub fn target(&self) -> RecordingTarget {
        RecordingTarget {
            rrd: self.rrd.clone(),
            spawn: self.spawn,
            connect: self.connect.clone(),
        }
    }

    /// Record every n-th step of a run of `duration_s` at `dt_s`: as `--rrd-rate-hz` says,
    /// else every step up to [`crate::telemetry::MAX_DEFAULT_ROWS`] rows (a long run at the
    /// rate that keeps it there, said on stderr).
    pub fn every(&self, dt_s: f64, duration_s: f64) -> anyhow::Result<usize> {
        match self.rrd_rate_hz {
            None => {
                let steps = (duration_s / dt_s).ceil().max(1.0) as usize;
                let n = steps.div_ceil(crate::telemetry::MAX_DEFAULT_ROWS).max(1);
                if n > 1 && self.wants_recording() {
                    eprintln!(
                        "note: recording the plots at {:.4} Hz (every {n}th step; {} rows at most for a run of {duration_s} s), the thermal signals at {} Hz; --rrd-rate-hz sets another rate",
                        1.0 / (dt_s * n as f64),
                        crate::telemetry::MAX_DEFAULT_ROWS,
                        crate::telemetry::SLOW_RATE_HZ
                    );
                }
                Ok(n)
            }
            Some(r) if r.is_finite() && r > 0.0 && r <= 1.0 / dt_s + 1e-9 => {
                crate::sim::decimation(r, dt_s)
                    .map_err(|why| anyhow::anyhow!("--rrd-rate-hz {r}: {why}"))
            }
            Some(r) if r.is_finite() && r > 0.0 => anyhow::bail!(
                "--rrd-rate-hz {r}: above the step rate {} Hz (dt_s = {} ms); a recording holds at most every step",
                1.0 / dt_s,
                dt_s * 1e3
            ),
            Some(r) => anyhow::bail!("--rrd-rate-hz {r}: not a positive number"),
        }
    }
}
