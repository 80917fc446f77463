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
    /// Recording rate, Hz [default: every step].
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

    /// Record every n-th step.
    pub fn every(&self, dt_s: f64) -> anyhow::Result<usize> {
        match self.rrd_rate_hz {
            None => Ok(1),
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
