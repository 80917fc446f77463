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
    #[serde(default)]
    load_case: Option<String>,
    road: String,
    duration_s: f64,
    #[serde(default = "default_dt")]
    dt_s: f64,
    #[serde(default = "default_settle")]
    settle_s: f64,
    #[serde(default)]
    metrics_start_s: Option<f64>,
    #[serde(default = "default_csv_rate")]
    csv_rate_hz: f64,
    #[serde(default)]
    exact_damper: bool,
    #[serde(default)]
    ideal_sensors: bool,
    #[serde(default = "default_ambient")]
    ambient_temp_c: f64,
    #[serde(default)]
    oil_temp_start_c: Option<f64>,
    #[serde(default = "default_true")]
    damper_heat: bool,
    #[serde(default = "default_true")]
    damper_convection: bool,
    #[serde(default)]
    tire_contact: crate::vehicle::ContactMode,
    speed: SpeedProgram,
    #[serde(default)]
    steering: Option<RawSteering>,
}

fn default_ambient() -> f64 {
    20.0
}
fn default_true() -> bool {
    true
}
/// Highest oil temperature a run may reach, °C: damper seals and oils are rated to about
/// 120–150 °C; beyond, the run stops with an error (the tabulated damper ends here too).
pub const MAX_OIL_TEMP_C: f64 = 160.0;
fn default_dt() -> f64 {
    0.001
}
fn default_settle() -> f64 {
    1.0
}
/// Default start of the metrics window, s: the start-up transient is over by then.
const DEFAULT_METRICS_START_S: f64 = 0.5;
fn default_csv_rate() -> f64 {
    200.0
}

/// NHTSA fishhook: the dwell ends when the roll rate falls to 1.5 °/s.
fn default_roll_rate_threshold() -> f64 {
    1.5
}

/// NHTSA fishhook: the countersteer is held 3 s.
fn default_fishhook_hold() -> f64 {
    3.0
}

/// A dwell longer than this means the roll never settled: reverse anyway.
fn default_fishhook_dwell() -> f64 {
    1.0
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum RawSteering {
    /// No steering. An empty struct variant, not a unit one: serde's internally tagged unit
    /// variants accept any other key silently, `deny_unknown_fields` applies to struct
    /// variants only.
    None {},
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
    Fishhook {
        start_s: f64,
        amplitude_deg: f64,
        rate_deg_s: f64,
        #[serde(default = "default_roll_rate_threshold")]
        roll_rate_threshold_deg_s: f64,
        #[serde(default = "default_fishhook_hold")]
        hold_s: f64,
        #[serde(default = "default_fishhook_dwell")]
        max_dwell_s: f64,
    },
    SlowlyIncreasingSteer {
        start_s: f64,
        rate_deg_s: f64,
        max_deg: f64,
        #[serde(default)]
        until_lateral_accel_g: Option<f64>,
        #[serde(default = "default_sis_hold")]
        hold_s: f64,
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
        #[serde(default)]
        follower: Option<String>,
        #[serde(default)]
        gain_1_s: Option<f64>,
    },
}

/// Slowly increasing steer: the angle is held this long after the ramp ends, s.
fn default_sis_hold() -> f64 {
    0.5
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
    /// Load case of the vehicle (`vehicle.toml` `[load_cases.NAME]`), if any.
    pub load_case: Option<String>,
    /// Road file.
    pub road: PathBuf,
    /// Simulated duration after settling, s.
    pub duration_s: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Least settling time at standstill before the run, s (default 1): the settle goes
    /// on until the car is still (`settle_until_still`).
    pub settle_s: f64,
    /// Metrics start this long after the run sets off (the start-up transient of the
    /// speed controller and the tyres is excluded), s (default 0.5, or a quarter of a run
    /// shorter than 2 s).
    pub metrics_start_s: f64,
    /// Rate of the CSV time series, Hz.
    pub csv_rate_hz: f64,
    /// Use the exact damper solve instead of the tabulated fast path.
    pub exact_damper: bool,
    /// Semi-active controllers see the true motion instead of their sensors' estimate
    /// (key `ideal_sensors`, default false).
    pub ideal_sensors: bool,
    /// The dampers' oil temperature: ambient air, start, heat and convection on or off
    /// (keys `ambient_temp_c`, default 20; `oil_temp_start_c`, default ambient;
    /// `damper_heat`, default true; `damper_convection`, default true).
    pub damper_heat: crate::vehicle::DamperHeat,
    /// Tyre–road contact (key `tire_contact`: `"enveloping"`, the default, or `"point"`).
    pub tire_contact: crate::vehicle::ContactMode,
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
        /// `iso3888_1`, `iso3888_2`, `corner_90` or `circle`.
        path: String,
        /// Preview, s.
        preview_s: f64,
        /// Minimum look-ahead, m.
        min_lookahead_m: f64,
        /// Corner radius for `corner_90` and `circle`, m.
        corner_radius_m: f64,
        /// Straight before the corner, m.
        approach_m: f64,
        /// Which follower.
        follower: crate::driver::PathFollower,
    },
}

impl SteeringSpec {
    /// When an open-loop manoeuvre starts, s.
    pub fn start_s(&self) -> Option<f64> {
        match self {
            Self::Open(
                SteeringProgram::Step { start_s, .. }
                | SteeringProgram::Ramp { start_s, .. }
                | SteeringProgram::Sine { start_s, .. }
                | SteeringProgram::SineWithDwell { start_s, .. }
                | SteeringProgram::Fishhook(crate::driver::Fishhook { start_s, .. })
                | SteeringProgram::SlowlyIncreasingSteer(crate::driver::SlowlyIncreasingSteer {
                    start_s,
                    ..
                }),
            ) => Some(*start_s),
            _ => None,
        }
    }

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
                follower,
            } => SteeringProgram::Path {
                path: match path.as_str() {
                    "iso3888_1" => DrivePath::iso3888_1(),
                    "iso3888_2" => DrivePath::iso3888_2(width_m),
                    "straight" => DrivePath::straight(),
                    // 5 km of circle: longer than any run's reach at its top speed.
                    "circle" => DrivePath::circle(*approach_m, *corner_radius_m, 5000.0),
                    _ => DrivePath::corner_90(*approach_m, *corner_radius_m),
                },
                preview_s: *preview_s,
                min_lookahead_m: *min_lookahead_m,
                follower: *follower,
            },
        }
    }
}

/// A scenario file that does not exist, with the closest scenario files beside where it
/// was looked for (its folder, or `scenarios/`).
fn missing_scenario(e: ScenarioError, path: &Path) -> ScenarioError {
    let ScenarioError::Io { cause, .. } = &e else {
        return e;
    };
    if cause.kind() != std::io::ErrorKind::NotFound {
        return e;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() && d.is_dir() => d.to_path_buf(),
        _ => PathBuf::from("scenarios"),
    };
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return e;
    };
    let mut stems: Vec<String> = entries
        .filter_map(|f| f.ok())
        .map(|f| f.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    stems.sort();
    let want = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let refs: Vec<&str> = stems.iter().map(String::as_str).collect();
    let mut close: Vec<&str> = crate::input::did_you_mean(&want, &refs)
        .into_iter()
        .collect();
    // Also every scenario that shares the name's first word (comfort_…, step_steer_…).
    let first = want.split('_').next().unwrap_or("");
    for s in &refs {
        if !first.is_empty() && s.starts_with(first) && !close.contains(s) {
            close.push(s);
        }
    }
    if close.is_empty() {
        return e;
    }
    let list: Vec<String> = close
        .iter()
        .take(4)
        .map(|s| dir.join(format!("{s}.toml")).display().to_string())
        .collect();
    ScenarioError::Io {
        path: path.to_path_buf(),
        cause: std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("no such file; did you mean {}?", list.join(" or ")),
        ),
    }
}

/// A `--set` whose key the scenario does not take, as an error naming the flag (not the
/// file) with the closest key it does take: from the parser's "unknown field `k`, expected
/// one of `a`, `b`, …" when `k` is the last part of an override's key.
fn unknown_set_key(e: &ScenarioError, overrides: &[String], path: &Path) -> Option<ScenarioError> {
    let ScenarioError::Parse { message, .. } = e else {
        return None;
    };
    let rest = message.split("unknown field `").nth(1)?;
    let (field, after) = rest.split_once('`')?;
    let set = overrides.iter().find(|o| {
        o.split_once('=')
            .is_some_and(|(k, _)| k.trim().rsplit('.').next() == Some(field))
    })?;
    let expected: Vec<&str> = after
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| !w.is_empty())
        .collect();
    let hint = crate::input::did_you_mean(field, &expected)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default();
    Some(ScenarioError::Flag {
        flag: format!("--set {set}"),
        message: format!(
            "{} takes no key `{field}`{hint}; its keys there: {}",
            path.display(),
            expected.join(", ")
        ),
    })
}

/// A `--set` whose value has the wrong type for its key (a string where a number goes):
/// the flag and the key named, not the table the parser was in. The culprit is the first
/// override after which the scenario no longer deserializes with a type error.
fn mistyped_set_value(
    e: &ScenarioError,
    base: &toml::Table,
    overrides: &[String],
) -> Option<ScenarioError> {
    let ScenarioError::Parse { message, .. } = e else {
        return None;
    };
    if !message.contains("invalid type") {
        return None;
    }
    let type_error = |t: &toml::Table| -> Option<String> {
        match t.clone().try_into::<RawScenario>() {
            Err(e) if e.to_string().contains("invalid type") => Some(e.to_string()),
            _ => None,
        }
    };
    if type_error(base).is_some() {
        return None;
    }
    let mut t = base.clone();
    for o in overrides {
        let (k, v) = o.split_once('=')?;
        apply_override(&mut t, k.trim(), v.trim()).ok()?;
        if let Some(m) = type_error(&t) {
            let what = m
                .lines()
                .next()
                .unwrap_or("")
                .split("invalid type: ")
                .nth(1)
                .unwrap_or("")
                .to_string();
            return Some(ScenarioError::Flag {
                flag: format!("--set {o}"),
                message: format!("key `{}`: invalid type: {what}", k.trim()),
            });
        }
    }
    None
}

/// Set a dotted `key` in a TOML table to `value`: one TOML value (number, boolean, quoted
/// string, array, inline table) with nothing after it, or a bare word of letters, digits and
/// `_ . / : + -` taken as a string (`--set road=../roads/flat.toml`).
pub fn apply_override(table: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    let parsed: toml::Value = match value.parse::<toml::Value>() {
        Ok(v) => v,
        Err(e) => {
            let bare = !value.is_empty()
                && value
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_./:+-".contains(c));
            if bare {
                toml::Value::String(value.to_string())
            } else {
                return Err(format!(
                    "`{value}` is not one TOML value (a number, true/false, a \"quoted string\", an array) nor a bare word, or has content after the value: {}",
                    e.to_string().trim_end()
                ));
            }
        }
    };
    let mut parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.trim().is_empty()) {
        return Err(format!("`{key}` has an empty key segment"));
    }
    let last = parts.pop().ok_or("empty key")?;
    let mut t = table;
    for p in parts {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` in `{key}` is not a table"))?;
    }
    if matches!(t.get(last), Some(toml::Value::Table(_))) && !parsed.is_table() {
        return Err(format!(
            "`{key}` is a table in the scenario; set one of its keys (`{key}.KEY=VALUE`)"
        ));
    }
    t.insert(last.to_string(), parsed);
    Ok(())
}

impl Scenario {
    /// Load a scenario with `overrides` (`key=value`) applied.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        Self::parse(&Self::read(path)?, path, overrides)
    }

    /// The text of a scenario file, for [`Scenario::parse`] (a missing file named with the
    /// closest scenario files).
    pub fn read(path: &Path) -> Result<String, ScenarioError> {
        crate::input::read_text(path).map_err(|e| missing_scenario(e, path))
    }

    /// [`Scenario::load`] from the file's text, read once by the caller (a study that
    /// builds one scenario per step); `path` names it in errors and anchors its files.
    pub fn parse(text: &str, path: &Path, overrides: &[String]) -> Result<Self, ScenarioError> {
        let perr = |m: String| ScenarioError::Parse {
            path: path.to_path_buf(),
            message: m,
        };
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| perr(crate::input::toml_message(text, &e)))?;
        let base = table.clone();
        for o in overrides {
            let (k, v) = o
                .split_once('=')
                .ok_or_else(|| perr(format!("--set `{o}`: expected key=value")))?;
            apply_override(&mut table, k.trim(), v.trim())
                .map_err(|e| perr(format!("--set `{o}`: {e}")))?;
        }
        let raw: RawScenario = crate::input::deserialize_table(path, table).map_err(|e| {
            unknown_set_key(&e, overrides, path)
                .or_else(|| mistyped_set_value(&e, &base, overrides))
                .unwrap_or(e)
        })?;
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
        let range = |key: &str, v: f64, lo: f64, hi: f64, why: &str| {
            crate::input::check_range(path, key, v, lo, hi, why)
        };
        let dt = pos("dt_s", raw.dt_s)?;
        if dt > 0.005 {
            return Err(bad(
                "dt_s",
                dt,
                "steps above 5 ms do not resolve wheel hop (about 11 Hz) and tyre slip dynamics",
            ));
        }
        range(
            "dt_s",
            dt,
            1e-5,
            0.005,
            "below 10 µs a run of seconds takes hours of wall time for no accuracy gained",
        )?;
        let duration = pos("duration_s", raw.duration_s)?;
        range(
            "duration_s",
            duration,
            dt,
            1e6,
            "at least one step, at most 1e6 s (11.6 days) of simulated time",
        )?;
        range(
            "settle_s",
            raw.settle_s,
            0.0,
            60.0,
            "settling at standstill takes a few seconds",
        )?;
        let csv_rate = pos("csv_rate_hz", raw.csv_rate_hz)?;
        range(
            "csv_rate_hz",
            csv_rate,
            1e-3,
            1.0 / dt + 1e-9,
            "the time series cannot be written faster than the step rate 1/dt_s",
        )?;
        super::decimation(csv_rate, dt).map_err(|why| bad("csv_rate_hz", csv_rate, &why))?;
        let kph = |key: &str, v: f64| {
            range(
                key,
                v,
                0.0,
                400.0,
                "0 to 400 km/h: beyond it no road vehicle and no tyre model applies",
            )
        };
        match raw.speed {
            SpeedProgram::Hold { speed_kph } => {
                kph("speed.speed_kph", speed_kph)?;
            }
            SpeedProgram::Coast {
                speed_kph,
                release_s,
            } => {
                kph("speed.speed_kph", speed_kph)?;
                range(
                    "speed.release_s",
                    release_s,
                    0.0,
                    duration,
                    "the throttle is released within the run",
                )?;
            }
            SpeedProgram::Ramp {
                from_kph,
                to_kph,
                start_s,
                rate_m_s2,
            } => {
                kph("speed.from_kph", from_kph)?;
                kph("speed.to_kph", to_kph)?;
                range(
                    "speed.start_s",
                    start_s,
                    0.0,
                    duration,
                    "the ramp starts within the run",
                )?;
                range(
                    "speed.rate_m_s2",
                    rate_m_s2,
                    1e-3,
                    15.0,
                    "a positive rate up to 15 m/s² (1.5 g); its sign follows from the speeds",
                )?;
            }
        }
        let start = |v: f64| {
            range(
                "steering.start_s",
                v,
                0.0,
                duration,
                "the manoeuvre starts within the run",
            )
        };
        let angle = |key: &str, v: f64| {
            range(
                key,
                v.abs(),
                1e-3,
                720.0,
                "a steering-wheel angle of magnitude up to two turns",
            )
            .map(|_| v)
        };
        let rate = |key: &str, v: f64| {
            range(
                key,
                v.abs(),
                1e-3,
                2000.0,
                "a steering-wheel rate of magnitude up to 2000 °/s",
            )
            .map(|_| v)
        };
        let freq = |v: f64| {
            range(
                "steering.frequency_hz",
                v,
                1e-3,
                5.0,
                "a driver's or robot's steering input up to 5 Hz",
            )
        };
        let d = std::f64::consts::PI / 180.0;
        let steering = match raw.steering.unwrap_or(RawSteering::None {}) {
            RawSteering::None {} => SteeringSpec::Open(SteeringProgram::None),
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
                start_s: start(start_s)?,
                angle_rad: angle("steering.angle_deg", angle_deg)? * d,
                rate_rad_s: pos(
                    "steering.rate_deg_s",
                    rate("steering.rate_deg_s", rate_deg_s)?,
                )? * d,
            }),
            RawSteering::Ramp {
                start_s,
                rate_deg_s,
                max_deg,
            } => SteeringSpec::Open(SteeringProgram::Ramp {
                start_s: start(start_s)?,
                rate_rad_s: rate("steering.rate_deg_s", rate_deg_s)? * d,
                max_rad: angle("steering.max_deg", max_deg)? * d,
            }),
            RawSteering::Sine {
                start_s,
                amplitude_deg,
                frequency_hz,
                cycles,
            } => SteeringSpec::Open(SteeringProgram::Sine {
                start_s: start(start_s)?,
                amplitude_rad: angle("steering.amplitude_deg", amplitude_deg)? * d,
                frequency_hz: freq(frequency_hz)?,
                cycles: range(
                    "steering.cycles",
                    cycles,
                    1e-3,
                    1000.0,
                    "a positive number of cycles",
                )?,
            }),
            RawSteering::SineWithDwell {
                start_s,
                amplitude_deg,
                frequency_hz,
                dwell_s,
            } => SteeringSpec::Open(SteeringProgram::SineWithDwell {
                start_s: start(start_s)?,
                amplitude_rad: angle("steering.amplitude_deg", amplitude_deg)? * d,
                frequency_hz: freq(frequency_hz)?,
                dwell_s: range(
                    "steering.dwell_s",
                    dwell_s,
                    0.0,
                    10.0,
                    "a dwell of 0 to 10 s",
                )?,
            }),
            RawSteering::Fishhook {
                start_s,
                amplitude_deg,
                rate_deg_s,
                roll_rate_threshold_deg_s,
                hold_s,
                max_dwell_s,
            } => SteeringSpec::Open(SteeringProgram::Fishhook(crate::driver::Fishhook {
                start_s: start(start_s)?,
                amplitude_rad: angle("steering.amplitude_deg", amplitude_deg)? * d,
                rate_rad_s: rate("steering.rate_deg_s", rate_deg_s)? * d,
                roll_rate_threshold_rad_s: range(
                    "steering.roll_rate_threshold_deg_s",
                    roll_rate_threshold_deg_s,
                    0.01,
                    20.0,
                    "a roll rate of 0.01 to 20 °/s (NHTSA: 1.5)",
                )? * d,
                hold_s: range("steering.hold_s", hold_s, 0.0, 30.0, "a hold of 0 to 30 s")?,
                max_dwell_s: range(
                    "steering.max_dwell_s",
                    max_dwell_s,
                    0.05,
                    10.0,
                    "a dwell limit of 0.05 to 10 s",
                )?,
            })),
            RawSteering::SlowlyIncreasingSteer {
                start_s,
                rate_deg_s,
                max_deg,
                until_lateral_accel_g,
                hold_s,
            } => SteeringSpec::Open(SteeringProgram::SlowlyIncreasingSteer(
                crate::driver::SlowlyIncreasingSteer {
                    start_s: start(start_s)?,
                    rate_rad_s: rate("steering.rate_deg_s", rate_deg_s)? * d,
                    max_rad: range(
                        "steering.max_deg",
                        max_deg,
                        1e-3,
                        720.0,
                        "a positive steering-wheel angle up to two turns (the direction is the sign of rate_deg_s)",
                    )? * d,
                    until_lateral_accel_m_s2: match until_lateral_accel_g {
                        Some(g) => Some(
                            range(
                                "steering.until_lateral_accel_g",
                                g,
                                0.01,
                                2.0,
                                "a lateral acceleration of 0.01 to 2 g (FMVSS 126 S7.6: about 0.5)",
                            )? * crate::metrics::fmvss126::G_M_S2,
                        ),
                        None => None,
                    },
                    hold_s: range("steering.hold_s", hold_s, 0.0, 30.0, "a hold of 0 to 30 s")?,
                },
            )),
            RawSteering::Path {
                path: p,
                preview_s,
                min_lookahead_m,
                corner_radius_m,
                approach_m,
                follower,
                gain_1_s,
            } => {
                let follower = match follower.as_deref() {
                    None | Some("pure_pursuit") => {
                        if let Some(g) = gain_1_s {
                            return Err(bad(
                                "steering.gain_1_s",
                                g,
                                "applies only to follower = \"preview\"",
                            ));
                        }
                        crate::driver::PathFollower::PurePursuit
                    }
                    Some("preview") => crate::driver::PathFollower::Preview {
                        gain_1_s: range(
                            "steering.gain_1_s",
                            gain_1_s.unwrap_or(1.0),
                            0.01,
                            20.0,
                            "a lateral-error gain of 0.01 to 20 1/s",
                        )?,
                    },
                    Some(other) => {
                        return Err(ScenarioError::Invalid {
                            path: path.to_path_buf(),
                            key: "steering.follower".into(),
                            value: format!("\"{other}\""),
                            reason: "expected pure_pursuit or preview".into(),
                        });
                    }
                };
                if !["iso3888_1", "iso3888_2", "corner_90", "circle", "straight"]
                    .contains(&p.as_str())
                {
                    return Err(ScenarioError::Invalid {
                        path: path.to_path_buf(),
                        key: "steering.path".into(),
                        value: format!("\"{p}\""),
                        reason: "expected iso3888_1, iso3888_2, corner_90, circle or straight"
                            .into(),
                    });
                }
                if p != "corner_90" && p != "circle" {
                    for (k, v) in [
                        ("steering.corner_radius_m", corner_radius_m),
                        ("steering.approach_m", approach_m),
                    ] {
                        if let Some(v) = v {
                            return Err(bad(
                                k,
                                v,
                                "applies only to path = \"corner_90\" or \"circle\"",
                            ));
                        }
                    }
                }
                SteeringSpec::Path {
                    path: p,
                    preview_s: range(
                        "steering.preview_s",
                        preview_s,
                        0.01,
                        5.0,
                        "a driver's preview of up to 5 s",
                    )?,
                    min_lookahead_m: range(
                        "steering.min_lookahead_m",
                        min_lookahead_m,
                        0.1,
                        200.0,
                        "a look-ahead of up to 200 m",
                    )?,
                    corner_radius_m: range(
                        "steering.corner_radius_m",
                        corner_radius_m.unwrap_or(75.0),
                        5.0,
                        2000.0,
                        "a road bend of 5 m (a hairpin) to 2 km",
                    )?,
                    approach_m: range(
                        "steering.approach_m",
                        approach_m.unwrap_or(60.0),
                        1.0,
                        5000.0,
                        "a straight approach of up to 5 km",
                    )?,
                    follower,
                }
            }
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        for (key, v) in [("vehicle", &raw.vehicle), ("road", &raw.road)] {
            if v.trim().is_empty() {
                return Err(ScenarioError::Invalid {
                    path: path.to_path_buf(),
                    key: key.into(),
                    value: format!("{v:?}"),
                    reason: format!(
                        "an empty path: name the {key} file, relative to this scenario (e.g. {})",
                        if key == "vehicle" {
                            "\"../vehicles/compact_sedan/vehicle.toml\""
                        } else {
                            "\"../roads/flat.toml\""
                        }
                    ),
                });
            }
        }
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
            load_case: raw.load_case,
            road: dir.join(raw.road),
            duration_s: duration,
            dt_s: dt,
            settle_s: raw.settle_s,
            metrics_start_s: match raw.metrics_start_s {
                Some(t) => range(
                    "metrics_start_s",
                    t,
                    0.0,
                    0.99 * duration,
                    "the metrics window starts within the run",
                )?,
                // A short run keeps three quarters of itself; an early manoeuvre keeps
                // the time before it.
                None => DEFAULT_METRICS_START_S
                    .min(0.25 * duration)
                    .min(0.5 * steering.start_s().unwrap_or(f64::INFINITY)),
            },
            csv_rate_hz: csv_rate,
            exact_damper: raw.exact_damper,
            ideal_sensors: raw.ideal_sensors,
            damper_heat: {
                let ambient = range(
                    "ambient_temp_c",
                    raw.ambient_temp_c,
                    -40.0,
                    50.0,
                    "air temperatures cars are driven in",
                )?;
                crate::vehicle::DamperHeat {
                    ambient_c: ambient,
                    initial_oil_c: range(
                        "oil_temp_start_c",
                        raw.oil_temp_start_c.unwrap_or(ambient),
                        -40.0,
                        MAX_OIL_TEMP_C - 10.0,
                        "a damper's oil from a cold start to hot",
                    )?,
                    enabled: raw.damper_heat,
                    convection: raw.damper_convection,
                }
            },
            tire_contact: raw.tire_contact,
            speed: raw.speed,
            steering,
        })
    }
}
