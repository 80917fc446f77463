//! Scenario files (`scenarios/*.toml`) and `--set key=value` overrides.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::driver::{Path as DrivePath, SpeedProgram, SteeringProgram};

/// Errors from loading a scenario.
pub type ScenarioError = crate::input::InputError;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    vehicle: String,
    #[serde(default)]
    damper: Option<String>,
    road: String,
    duration_s: f64,
    #[serde(default = "default_dt")]
    dt_s: f64,
    #[serde(default = "default_settle")]
    settle_s: f64,
    #[serde(default = "default_csv_rate")]
    csv_rate_hz: f64,
    #[serde(default)]
    exact_damper: bool,
    speed: SpeedProgram,
    #[serde(default)]
    steering: Option<RawSteering>,
}

fn default_dt() -> f64 {
    0.001
}
fn default_settle() -> f64 {
    2.0
}
fn default_csv_rate() -> f64 {
    200.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum RawSteering {
    None,
    Step {
        start_s: f64,
        angle_deg: f64,
        rate_deg_s: f64,
    },
    JTurn {
        start_s: f64,
        angle_deg: f64,
        rate_deg_s: f64,
    },
    Ramp {
        start_s: f64,
        rate_deg_s: f64,
        max_deg: f64,
    },
    Sine {
        start_s: f64,
        amplitude_deg: f64,
        frequency_hz: f64,
        cycles: f64,
    },
    SineWithDwell {
        start_s: f64,
        amplitude_deg: f64,
        frequency_hz: f64,
        dwell_s: f64,
    },
    Path {
        path: String,
        #[serde(default = "default_preview")]
        preview_s: f64,
        #[serde(default = "default_lookahead")]
        min_lookahead_m: f64,
        #[serde(default)]
        corner_radius_m: Option<f64>,
        #[serde(default)]
        approach_m: Option<f64>,
    },
}

fn default_preview() -> f64 {
    0.6
}
fn default_lookahead() -> f64 {
    5.0
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Source file.
    pub path: PathBuf,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Vehicle file.
    pub vehicle: PathBuf,
    /// Damper for all corners (overrides the vehicle's), as a damper name or file.
    pub damper: Option<String>,
    /// Road file.
    pub road: PathBuf,
    /// Simulated duration after settling, s.
    pub duration_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Settling time at standstill before the run, s.
    pub settle_s: f64,
    /// Rate of the CSV time series, Hz.
    pub csv_rate_hz: f64,
    /// Use the exact damper solve instead of the tabulated fast path.
    pub exact_damper: bool,
    /// Speed program.
    pub speed: SpeedProgram,
    /// Steering program (the path needs the vehicle width: resolved at run time).
    pub steering: SteeringSpec,
}

/// Steering as the scenario states it.
#[derive(Debug, Clone)]
pub enum SteeringSpec {
    /// An open-loop program.
    Open(SteeringProgram),
    /// A path follower on a named path.
    Path {
        /// `iso3888_1`, `iso3888_2` or `corner_90`.
        path: String,
        /// Preview, s.
        preview_s: f64,
        /// Minimum look-ahead, m.
        min_lookahead_m: f64,
        /// Corner radius for `corner_90`, m.
        corner_radius_m: f64,
        /// Straight before the corner, m.
        approach_m: f64,
    },
}

impl SteeringSpec {
    /// The program for a vehicle of `width_m`.
    pub fn resolve(&self, width_m: f64) -> SteeringProgram {
        match self {
            Self::Open(p) => p.clone(),
            Self::Path {
                path,
                preview_s,
                min_lookahead_m,
                corner_radius_m,
                approach_m,
            } => SteeringProgram::Path {
                path: match path.as_str() {
                    "iso3888_1" => DrivePath::iso3888_1(),
                    "iso3888_2" => DrivePath::iso3888_2(width_m),
                    _ => DrivePath::corner_90(*approach_m, *corner_radius_m),
                },
                preview_s: *preview_s,
                min_lookahead_m: *min_lookahead_m,
            },
        }
    }
}

/// Set a dotted `key` in a TOML table to `value` (parsed as a TOML value; bare words are
/// strings).
pub fn apply_override(table: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(t) => t["v"].clone(),
        Err(_) => toml::Value::String(value.to_string()),
    };
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut t = table;
    for p in parts {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` in `{key}` is not a table"))?;
    }
    t.insert(last.to_string(), parsed);
    Ok(())
}

impl Scenario {
    /// Load a scenario with `overrides` (`key=value`) applied.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let text = crate::input::read_text(path)?;
        let perr = |m: String| ScenarioError::Parse {
            path: path.to_path_buf(),
            message: m,
        };
        let mut table: toml::Table =
            toml::from_str(&text).map_err(|e| perr(e.to_string().trim_end().into()))?;
        for o in overrides {
            let (k, v) = o
                .split_once('=')
                .ok_or_else(|| perr(format!("--set `{o}`: expected key=value")))?;
            apply_override(&mut table, k.trim(), v.trim())
                .map_err(|e| perr(format!("--set `{o}`: {e}")))?;
        }
        let raw: RawScenario = table
            .try_into()
            .map_err(|e: toml::de::Error| perr(e.to_string().trim_end().into()))?;
        let bad = |key: &str, value: f64, reason: &str| ScenarioError::Invalid {
            path: path.to_path_buf(),
            key: key.into(),
            value: value.to_string(),
            reason: reason.into(),
        };
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(key, v, "must be a positive number"))
            }
        };
        let dt = pos("dt_s", raw.dt_s)?;
        if dt > 0.005 {
            return Err(bad(
                "dt_s",
                dt,
                "steps above 5 ms do not resolve wheel hop (about 11 Hz) and tyre slip dynamics",
            ));
        }
        let duration = pos("duration_s", raw.duration_s)?;
        if raw.settle_s < 0.0 || !raw.settle_s.is_finite() {
            return Err(bad("settle_s", raw.settle_s, "must not be negative"));
        }
        let csv_rate = pos("csv_rate_hz", raw.csv_rate_hz)?;
        if let SpeedProgram::Hold { speed_kph } = raw.speed
            && !(speed_kph.is_finite() && speed_kph >= 0.0)
        {
            return Err(bad("speed.speed_kph", speed_kph, "must not be negative"));
        }
        let d = std::f64::consts::PI / 180.0;
        let steering = match raw.steering.unwrap_or(RawSteering::None) {
            RawSteering::None => SteeringSpec::Open(SteeringProgram::None),
            RawSteering::Step {
                start_s,
                angle_deg,
                rate_deg_s,
            }
            | RawSteering::JTurn {
                start_s,
                angle_deg,
                rate_deg_s,
            } => SteeringSpec::Open(SteeringProgram::Step {
                start_s,
                angle_rad: angle_deg * d,
                rate_rad_s: pos("steering.rate_deg_s", rate_deg_s)? * d,
            }),
            RawSteering::Ramp {
                start_s,
                rate_deg_s,
                max_deg,
            } => SteeringSpec::Open(SteeringProgram::Ramp {
                start_s,
                rate_rad_s: rate_deg_s * d,
                max_rad: max_deg * d,
            }),
            RawSteering::Sine {
                start_s,
                amplitude_deg,
                frequency_hz,
                cycles,
            } => SteeringSpec::Open(SteeringProgram::Sine {
                start_s,
                amplitude_rad: amplitude_deg * d,
                frequency_hz: pos("steering.frequency_hz", frequency_hz)?,
                cycles: pos("steering.cycles", cycles)?,
            }),
            RawSteering::SineWithDwell {
                start_s,
                amplitude_deg,
                frequency_hz,
                dwell_s,
            } => SteeringSpec::Open(SteeringProgram::SineWithDwell {
                start_s,
                amplitude_rad: amplitude_deg * d,
                frequency_hz: pos("steering.frequency_hz", frequency_hz)?,
                dwell_s,
            }),
            RawSteering::Path {
                path: p,
                preview_s,
                min_lookahead_m,
                corner_radius_m,
                approach_m,
            } => {
                if !["iso3888_1", "iso3888_2", "corner_90"].contains(&p.as_str()) {
                    return Err(ScenarioError::Invalid {
                        path: path.to_path_buf(),
                        key: "steering.path".into(),
                        value: format!("\"{p}\""),
                        reason: "expected iso3888_1, iso3888_2 or corner_90".into(),
                    });
                }
                SteeringSpec::Path {
                    path: p,
                    preview_s: pos("steering.preview_s", preview_s)?,
                    min_lookahead_m: pos("steering.min_lookahead_m", min_lookahead_m)?,
                    corner_radius_m: pos(
                        "steering.corner_radius_m",
                        corner_radius_m.unwrap_or(75.0),
                    )?,
                    approach_m: pos("steering.approach_m", approach_m.unwrap_or(60.0))?,
                }
            }
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        Ok(Self {
            path: path.to_path_buf(),
            name: raw.name.unwrap_or_else(|| {
                path.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            }),
            description: raw.description,
            vehicle: dir.join(raw.vehicle),
            damper: raw.damper,
            road: dir.join(raw.road),
            duration_s: duration,
            dt_s: dt,
            settle_s: raw.settle_s,
            csv_rate_hz: csv_rate,
            exact_damper: raw.exact_damper,
            speed: raw.speed,
            steering,
        })
    }
}
