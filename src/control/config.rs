//! The semi-active controller's parameter file (`semi_active:LAW:FILE`): every section
//! and key optional, defaults as documented on each type; keys carry their unit.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::actuator::{ActuatorSpec, Lag};
use super::laws::{Law, Variant};
use super::sensors::{SensorSet, SensorSpec};
use super::{IdealForce, SemiActiveSpec};
use crate::input::{InputError, check_range};

/// The laws a damper name can choose.
pub const LAW_NAMES: [&str; 5] = ["skyhook", "groundhook", "add", "mixed", "constant"];

/// Default skyhook coefficient at the wheel, N·s/m: about 0.7 of critical for the
/// sedan's front corner (27 kN/m wheel rate, 362 kg: `2·0.72·√(k m)`), where Karnopp's
/// ideal skyhook has no resonant peak (ζ ≥ 1/√2).
pub const DEFAULT_C_SKY_N_S_M: f64 = 4500.0;
/// Default groundhook coefficient at the wheel, N·s/m (about 0.7 of the wheel hop's
/// critical damping, `2·0.7·√((k + k_t)·m_u)` with 37 kg and 240 kN/m).
pub const DEFAULT_C_GH_N_S_M: f64 = 4000.0;
/// Default switching frequency of the mixed law, Hz: between the body resonance
/// (1.3–1.6 Hz) and the band above it where ADD filters better than skyhook
/// (Savaresi & Spelta 2007 choose α near the frequency where the two laws' filtering
/// curves cross).
pub const DEFAULT_MIXED_ALPHA_HZ: f64 = 2.0;
/// Default controller rate, Hz.
pub const DEFAULT_CONTROLLER_RATE_HZ: f64 = 500.0;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    description: Option<String>,
    /// The VSA parameter file (with a `[control_valve]`), relative to this file.
    #[serde(default)]
    damper: Option<PathBuf>,
    #[serde(default)]
    law: RawLaw,
    #[serde(default)]
    controller: RawController,
    #[serde(default)]
    sensors: RawSensors,
    #[serde(default)]
    actuator: RawActuator,
    #[serde(default)]
    ideal_force: Option<RawIdealForce>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawLaw {
    variant: Option<String>,
    c_sky_n_s_m: Option<f64>,
    c_gh_n_s_m: Option<f64>,
    alpha_hz: Option<f64>,
    command: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawController {
    rate_hz: Option<f64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawSensors {
    ideal: Option<bool>,
    accelerometer_rate_hz: Option<f64>,
    accelerometer_noise_m_s2: Option<f64>,
    accelerometer_bias_m_s2: Option<f64>,
    height_rate_hz: Option<f64>,
    height_noise_mm: Option<f64>,
    height_bias_mm: Option<f64>,
    highpass_hz: Option<f64>,
    integrator_corner_hz: Option<f64>,
    differentiator_hz: Option<f64>,
    seed: Option<u64>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawActuator {
    dead_time_ms: Option<f64>,
    /// `first_order` (default), `second_order`, `instant`.
    lag: Option<String>,
    time_constant_ms: Option<f64>,
    natural_frequency_hz: Option<f64>,
    damping_ratio: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawIdealForce {
    c_max_n_s_m: f64,
    c_min_n_s_m: f64,
}

fn invalid(path: &Path, key: &str, value: impl ToString, reason: &str) -> InputError {
    InputError::Invalid {
        path: path.to_path_buf(),
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// The controller `law` (one of [`LAW_NAMES`]) with the parameters of `file` (defaults
/// without one). `default_damper` is the VSA file used when the file names none.
pub fn load_spec(
    law: &str,
    file: Option<&Path>,
    default_damper: &Path,
) -> Result<SemiActiveSpec, InputError> {
    let cmd_line = PathBuf::from("<command line>");
    let (raw, path): (RawFile, PathBuf) = match file {
        Some(p) => (
            crate::input::parse_toml(p, &crate::input::read_text(p)?)?,
            p.to_path_buf(),
        ),
        None => (RawFile::default(), cmd_line.clone()),
    };
    let _ = raw.description;
    let p = path.as_path();
    let l = &raw.law;
    let variant = match l.variant.as_deref() {
        None | Some("continuous") => Variant::Continuous,
        Some("on_off") => Variant::OnOff,
        Some(other) => {
            return Err(invalid(
                p,
                "law.variant",
                format!("\"{other}\""),
                "expected \"continuous\" or \"on_off\"",
            ));
        }
    };
    let gain = |key: &str, v: Option<f64>, default: f64| -> Result<f64, InputError> {
        check_range(
            p,
            key,
            v.unwrap_or(default),
            0.0,
            1e5,
            "a damping coefficient at the wheel, N·s/m",
        )
    };
    let law = match law {
        "skyhook" => Law::Skyhook {
            variant,
            c_sky_n_s_m: gain("law.c_sky_n_s_m", l.c_sky_n_s_m, DEFAULT_C_SKY_N_S_M)?,
        },
        "groundhook" => Law::Groundhook {
            variant,
            c_gh_n_s_m: gain("law.c_gh_n_s_m", l.c_gh_n_s_m, DEFAULT_C_GH_N_S_M)?,
        },
        "add" => Law::Add,
        "mixed" => Law::Mixed {
            alpha_rad_s: std::f64::consts::TAU
                * check_range(
                    p,
                    "law.alpha_hz",
                    l.alpha_hz.unwrap_or(DEFAULT_MIXED_ALPHA_HZ),
                    0.05,
                    50.0,
                    "the mixed law's switching frequency, between body and wheel modes",
                )?,
        },
        "constant" => Law::Constant {
            command: check_range(
                p,
                "law.command",
                l.command.unwrap_or(0.5),
                0.0,
                1.0,
                "the valve's open fraction, 0 (hardest) to 1 (softest)",
            )?,
        },
        other => {
            return Err(invalid(
                &cmd_line,
                "semi_active",
                format!("\"{other}\""),
                &format!(
                    "unknown control law{}: expected one of {}",
                    crate::input::did_you_mean(other, &LAW_NAMES)
                        .map(|c| format!(" (did you mean `{c}`?)"))
                        .unwrap_or_default(),
                    LAW_NAMES.join(", ")
                ),
            ));
        }
    };
    let rate = |key: &str, v: Option<f64>, d: f64| {
        check_range(p, key, v.unwrap_or(d), 1.0, 1e5, "a sample rate, Hz")
    };
    let s = &raw.sensors;
    let def = SensorSet::default();
    let sensors = SensorSet {
        accelerometer: SensorSpec {
            sample_rate_hz: rate(
                "sensors.accelerometer_rate_hz",
                s.accelerometer_rate_hz,
                def.accelerometer.sample_rate_hz,
            )?,
            noise_std: check_range(
                p,
                "sensors.accelerometer_noise_m_s2",
                s.accelerometer_noise_m_s2
                    .unwrap_or(def.accelerometer.noise_std),
                0.0,
                5.0,
                "noise of a vehicle accelerometer, m/s² r.m.s.",
            )?,
            bias: check_range(
                p,
                "sensors.accelerometer_bias_m_s2",
                s.accelerometer_bias_m_s2.unwrap_or(def.accelerometer.bias),
                -5.0,
                5.0,
                "offset of a vehicle accelerometer, m/s²",
            )?,
        },
        height: SensorSpec {
            sample_rate_hz: rate(
                "sensors.height_rate_hz",
                s.height_rate_hz,
                def.height.sample_rate_hz,
            )?,
            noise_std: check_range(
                p,
                "sensors.height_noise_mm",
                s.height_noise_mm.unwrap_or(def.height.noise_std * 1e3),
                0.0,
                10.0,
                "noise of a ride-height sensor, mm r.m.s.",
            )? * 1e-3,
            bias: check_range(
                p,
                "sensors.height_bias_mm",
                s.height_bias_mm.unwrap_or(def.height.bias * 1e3),
                -50.0,
                50.0,
                "offset of a ride-height sensor, mm",
            )? * 1e-3,
        },
        highpass_hz: check_range(
            p,
            "sensors.highpass_hz",
            s.highpass_hz.unwrap_or(def.highpass_hz),
            0.0,
            1.0,
            "below the body's modes (about 1 Hz)",
        )?,
        integrator_corner_hz: check_range(
            p,
            "sensors.integrator_corner_hz",
            s.integrator_corner_hz.unwrap_or(def.integrator_corner_hz),
            0.0,
            1.0,
            "below the body's modes (about 1 Hz)",
        )?,
        differentiator_hz: check_range(
            p,
            "sensors.differentiator_hz",
            s.differentiator_hz.unwrap_or(def.differentiator_hz),
            1.0,
            500.0,
            "above the wheel hop (10–15 Hz), below half the height sensor's rate",
        )?,
        seed: s.seed.unwrap_or(def.seed),
    };
    let a = &raw.actuator;
    let lag = match a.lag.as_deref() {
        None | Some("first_order") => Lag::FirstOrder {
            time_constant_s: check_range(
                p,
                "actuator.time_constant_ms",
                a.time_constant_ms.unwrap_or(5.0),
                0.01,
                500.0,
                "a valve's time constant, ms",
            )? * 1e-3,
        },
        Some("second_order") => Lag::SecondOrder {
            natural_frequency_hz: check_range(
                p,
                "actuator.natural_frequency_hz",
                a.natural_frequency_hz.unwrap_or(30.0),
                0.5,
                1000.0,
                "a valve's natural frequency, Hz",
            )?,
            damping_ratio: check_range(
                p,
                "actuator.damping_ratio",
                a.damping_ratio.unwrap_or(0.7),
                0.05,
                5.0,
                "a valve's damping ratio",
            )?,
        },
        Some("instant") => Lag::Instant,
        Some(other) => {
            return Err(invalid(
                p,
                "actuator.lag",
                format!("\"{other}\""),
                "expected \"first_order\", \"second_order\" or \"instant\"",
            ));
        }
    };
    let actuator = ActuatorSpec {
        dead_time_s: check_range(
            p,
            "actuator.dead_time_ms",
            a.dead_time_ms.unwrap_or(2.0),
            0.0,
            200.0,
            "a valve's dead time, ms",
        )? * 1e-3,
        lag,
    };
    let ideal_force = match &raw.ideal_force {
        None => None,
        Some(f) => {
            let c_max = gain("ideal_force.c_max_n_s_m", Some(f.c_max_n_s_m), 0.0)?;
            let c_min = gain("ideal_force.c_min_n_s_m", Some(f.c_min_n_s_m), 0.0)?;
            if c_min > c_max {
                return Err(invalid(
                    p,
                    "ideal_force.c_min_n_s_m",
                    c_min,
                    "must not exceed ideal_force.c_max_n_s_m",
                ));
            }
            Some(IdealForce {
                c_max_n_s_m: c_max,
                c_min_n_s_m: c_min,
            })
        }
    };
    let damper = match (&raw.damper, file) {
        (Some(d), Some(f)) if d.is_relative() => f.parent().unwrap_or(Path::new(".")).join(d),
        (Some(d), _) => d.clone(),
        (None, _) => default_damper.to_path_buf(),
    };
    Ok(SemiActiveSpec {
        law,
        controller_rate_hz: rate(
            "controller.rate_hz",
            raw.controller.rate_hz,
            DEFAULT_CONTROLLER_RATE_HZ,
        )?,
        sensors,
        ideal_sensors: s.ideal.unwrap_or(false),
        actuator,
        ideal_force,
        damper_file: damper,
    })
}
