//! Damper parameter files (TOML) and damper names on the command line.
//!
//! A file names its model with `kind`: `vsa`, `linear`, `asymmetric_linear`,
//! `digressive` or `table`. Keys carry their unit (`piston_diameter_mm`); unknown keys,
//! missing keys, wrong types and non-physical values are errors that name the file, the
//! key and the value.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::Damper;
use super::flow::{
    BypassGrooves, ControlValve, DoubleLandCheckValve, NotchedValve, Orifice, SpringLoadedDisc,
    ValveOpening, ValveTopology,
};
use super::oil::OilSpec;
use super::passive::{AsymmetricLinear, Digressive, FvTable, Linear};
use super::plate::AnnularPlate;
use super::thermal::ThermalSpec;
use super::vsa::{BypassMode, ControlValveSpec, GasSpring, RodFriction, VsaDamper, VsaParams};
use crate::input::InputError;

/// The shipped VSA parameter file, relative to the repository root.
pub const DEFAULT_VSA_FILE: &str = "vehicles/dampers/vsa_li2018.toml";

/// Errors from loading a damper.
#[derive(Debug, thiserror::Error)]
pub enum DamperError {
    /// The file cannot be read, is malformed, or holds a value out of range.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// A damper name on the command line that is neither a known name nor a file.
    #[error(
        "unknown damper `{0}`{hint}: use vsa, passive_soft, passive_hard, linear:N_S_PER_M, MODE:FILE.toml, or a .toml/.csv file",
        hint = crate::input::did_you_mean(.0, &["vsa", "passive_soft", "passive_hard", "linear"])
            .map(|c| format!(" (did you mean `{c}`?)"))
            .unwrap_or_default()
    )]
    UnknownSpec(String),
    /// A damper of another kind than a command or model needs (a linear damper where the
    /// VSA's hydraulics are studied).
    #[error("`{spec}` is {what}, not {needed}")]
    WrongKind {
        /// The damper as named.
        spec: String,
        /// What it is.
        what: String,
        /// What is needed, and the names that give it.
        needed: String,
    },
}

/// The damper names that give a VSA (for errors that need one).
pub const VSA_NAMES: &str = "vsa, passive_soft, passive_hard (the shipped VSA in one of its modes), MODE:FILE.toml (a VSA parameter file in a mode) or a VSA parameter file (kind = \"vsa\")";

#[derive(Deserialize)]
struct KindOnly {
    kind: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVsa {
    #[allow(dead_code)]
    kind: String,
    #[serde(default)]
    description: Option<String>,
    model: RawModel,
    geometry: RawGeometry,
    bypass_groove: RawBypass,
    oil: RawOil,
    gas: RawGas,
    friction: RawFriction,
    rebound_orifice: RawOrifice,
    rebound_valve: RawRebound,
    intake_orifice: RawOrifice,
    intake_valve: RawCheck,
    compression_orifice: RawOrifice,
    compression_valve: RawCompression,
    suction_orifice: RawOrifice,
    suction_valve: RawCheck,
    thermal: RawThermal,
    #[serde(default)]
    control_valve: Option<RawControlValve>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControlValve {
    min_area_mm2: f64,
    max_area_mm2: f64,
    discharge_coefficient: f64,
    land_length_mm: f64,
    /// `closed` (default), `position_sensitive` or `open`.
    #[serde(default)]
    grooves: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    valve_topology: ValveTopology,
    slit_loss_coefficient: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawThermal {
    oil_volume_cm3: f64,
    tube_mass_kg: f64,
    tube_specific_heat_j_kg_k: f64,
    outer_diameter_mm: f64,
    exposed_length_mm: f64,
    air_speed_ratio: f64,
    still_air_w_m2_k: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGeometry {
    piston_diameter_mm: f64,
    rod_diameter_mm: f64,
    /// Usable piston travel, mm (default 120: a passenger-car strut).
    #[serde(default)]
    stroke_mm: Option<f64>,
    /// Piston position at mid-stroke, damper frame, mm (default: the groove centre).
    #[serde(default)]
    stroke_center_mm: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBypass {
    count: u32,
    width_mm: f64,
    depth_mm: f64,
    length_mm: f64,
    center_position_mm: f64,
    piston_land_width_mm: f64,
    discharge_coefficient: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOil {
    kinematic_viscosity_40c_mm2_s: f64,
    kinematic_viscosity_100c_mm2_s: f64,
    density_15c_kg_m3: f64,
    thermal_expansion_per_k: f64,
    specific_heat_j_kg_k: f64,
    cavitation_pressure_kpa: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGas {
    pressure_mpa: f64,
    volume_cm3: f64,
    polytropic_index: f64,
    charge_temperature_c: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFriction {
    coulomb_force_n: f64,
    smoothing_velocity_m_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOrifice {
    count: u32,
    diameter_mm: f64,
    length_mm: f64,
    discharge_coefficient: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRebound {
    notch_count: u32,
    notch_width_mm: f64,
    notch_height_mm: f64,
    land_width_mm: f64,
    seat_diameter_mm: f64,
    force_area_mm2: f64,
    spring_rate_n_mm: f64,
    preload_n: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCheck {
    inner_land_radius_mm: f64,
    inner_land_width_mm: f64,
    outer_land_radius_mm: f64,
    outer_land_width_mm: f64,
    force_area_mm2: f64,
    spring_rate_n_mm: f64,
    preload_n: f64,
    seat_clearance_mm: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCompression {
    notch_count: u32,
    notch_width_mm: f64,
    notch_height_mm: f64,
    land_width_mm: f64,
    seat_radius_mm: f64,
    shim_inner_radius_mm: f64,
    shim_outer_radius_mm: f64,
    shim_thickness_mm: f64,
    shim_youngs_modulus_gpa: f64,
    shim_poisson_ratio: f64,
    shim_preload_deflection_mm: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLinear {
    #[allow(dead_code)]
    kind: String,
    coefficient_n_s_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAsymmetric {
    #[allow(dead_code)]
    kind: String,
    rebound_n_s_m: f64,
    compression_n_s_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDigressive {
    #[allow(dead_code)]
    kind: String,
    knee_velocity_m_s: f64,
    rebound_low_n_s_m: f64,
    rebound_high_n_s_m: f64,
    compression_low_n_s_m: f64,
    compression_high_n_s_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTable {
    #[allow(dead_code)]
    kind: String,
    csv: String,
}

/// Checks values against their physical ranges, naming file and key.
struct Check<'a> {
    path: &'a Path,
    slit_loss: f64,
}

impl Check<'_> {
    fn fail(&self, key: &str, value: impl ToString, reason: &str) -> DamperError {
        DamperError::Input(InputError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        })
    }
    fn finite(&self, key: &str, v: f64) -> Result<f64, DamperError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(key, v, "must be a finite number"))
        }
    }
    fn positive(&self, key: &str, v: f64) -> Result<f64, DamperError> {
        if self.finite(key, v)? >= 1e-6 {
            Ok(v)
        } else if v > 0.0 {
            // Gaps enter the laminar laws as h³: a denormal value underflows to zero.
            Err(self.fail(
                key,
                v,
                "is below 1e-6 of its unit: no damper part, gap or rate is that small",
            ))
        } else {
            Err(self.fail(key, v, "must be greater than zero"))
        }
    }
    fn non_negative(&self, key: &str, v: f64) -> Result<f64, DamperError> {
        if self.finite(key, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.fail(key, v, "must not be negative"))
        }
    }
    fn count(&self, key: &str, n: u32) -> Result<u32, DamperError> {
        if n == 0 {
            Err(self.fail(key, n, "must be at least 1"))
        } else if n > 100 {
            Err(self.fail(
                key,
                n,
                "more than 100 ports, notches or grooves is not a damper",
            ))
        } else {
            Ok(n)
        }
    }
    fn coefficient(&self, key: &str, v: f64) -> Result<f64, DamperError> {
        if self.positive(key, v)? <= 1.0 {
            Ok(v)
        } else {
            Err(self.fail(key, v, "a discharge coefficient lies in (0, 1]"))
        }
    }
    fn orifice(&self, section: &str, o: &RawOrifice) -> Result<Orifice, DamperError> {
        Ok(Orifice::holes(
            self.count(&format!("{section}.count"), o.count)?,
            self.positive(&format!("{section}.diameter_mm"), o.diameter_mm)? * 1e-3,
            crate::input::check_range(
                self.path,
                &format!("{section}.length_mm"),
                o.length_mm,
                0.0,
                50.0,
                "length of a port through a piston or valve body (0: a sharp-edged hole)",
            )? * 1e-3,
            self.coefficient(
                &format!("{section}.discharge_coefficient"),
                o.discharge_coefficient,
            )?,
        ))
    }
    fn check_valve(
        &self,
        section: &str,
        v: &RawCheck,
    ) -> Result<DoubleLandCheckValve, DamperError> {
        let k = |name: &str| format!("{section}.{name}");
        let r_in = self.positive(&k("inner_land_radius_mm"), v.inner_land_radius_mm)?;
        let r_out = self.positive(&k("outer_land_radius_mm"), v.outer_land_radius_mm)?;
        if r_out <= r_in {
            return Err(self.fail(
                &k("outer_land_radius_mm"),
                r_out,
                "must exceed inner_land_radius_mm",
            ));
        }
        Ok(DoubleLandCheckValve {
            inner_land_radius_m: r_in * 1e-3,
            inner_land_width_m: self.positive(&k("inner_land_width_mm"), v.inner_land_width_mm)?
                * 1e-3,
            outer_land_radius_m: r_out * 1e-3,
            outer_land_width_m: self.positive(&k("outer_land_width_mm"), v.outer_land_width_mm)?
                * 1e-3,
            disc: SpringLoadedDisc {
                force_area_m2: self.positive(&k("force_area_mm2"), v.force_area_mm2)? * 1e-6,
                spring_rate_n_m: self.positive(&k("spring_rate_n_mm"), v.spring_rate_n_mm)? * 1e3,
                preload_n: self.non_negative(&k("preload_n"), v.preload_n)?,
            },
            seat_clearance_m: crate::input::check_range(
                self.path,
                &k("seat_clearance_mm"),
                self.positive(&k("seat_clearance_mm"), v.seat_clearance_mm)?,
                1e-4,
                0.5,
                "seat leakage gap: surface flatness of a valve disc",
            )? * 1e-3,
            slit_loss: self.slit_loss,
        })
    }
}

fn parse_err(path: &Path, e: impl std::fmt::Display) -> DamperError {
    DamperError::Input(InputError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Read and validate a VSA parameter file.
pub fn load_vsa_params(path: &Path) -> Result<VsaParams, DamperError> {
    parse_vsa_params(&crate::input::read_text(path)?, path)
}

/// Validate VSA parameters from TOML text; `path` names the source in errors.
pub fn parse_vsa_params(text: &str, path: &Path) -> Result<VsaParams, DamperError> {
    let kind: KindOnly = crate::input::parse_toml(path, text)?;
    if kind.kind != "vsa" {
        return Err(DamperError::Input(InputError::Invalid {
            path: path.to_path_buf(),
            key: "kind".into(),
            value: format!("\"{}\"", kind.kind),
            reason: "a VSA parameter file must have kind = \"vsa\"".into(),
        }));
    }
    let raw: RawVsa = crate::input::parse_toml(path, text)?;
    let _ = raw.description;
    let c = Check {
        path,
        slit_loss: crate::input::check_range(
            path,
            "model.slit_loss_coefficient",
            raw.model.slit_loss_coefficient,
            1.0,
            5.0,
            "entry + exit loss of a slit on its mean velocity: the exit jet alone loses 1",
        )?,
    };
    let g = &raw.geometry;
    // Upper bounds of the values the positivity checks below let through: beyond them the
    // file does not describe a road-vehicle damper (or a unit is wrong).
    for (key, v, lo, hi, why) in [
        (
            "geometry.piston_diameter_mm",
            g.piston_diameter_mm,
            10.0,
            100.0,
            "pistons of road-vehicle dampers",
        ),
        (
            "geometry.rod_diameter_mm",
            g.rod_diameter_mm,
            4.0,
            60.0,
            "piston rods of road-vehicle dampers",
        ),
        (
            "bypass_groove.width_mm",
            raw.bypass_groove.width_mm,
            0.05,
            10.0,
            "a groove in the inner tube",
        ),
        (
            "bypass_groove.depth_mm",
            raw.bypass_groove.depth_mm,
            0.02,
            5.0,
            "a groove in the inner tube wall",
        ),
        (
            "bypass_groove.length_mm",
            raw.bypass_groove.length_mm,
            1.0,
            300.0,
            "a groove within the stroke",
        ),
        (
            "oil.kinematic_viscosity_40c_mm2_s",
            raw.oil.kinematic_viscosity_40c_mm2_s,
            1.0,
            500.0,
            "damper oils are 5 to 100 mm²/s at 40 °C",
        ),
        (
            "oil.kinematic_viscosity_100c_mm2_s",
            raw.oil.kinematic_viscosity_100c_mm2_s,
            0.5,
            100.0,
            "damper oils are 2 to 20 mm²/s at 100 °C",
        ),
        (
            "oil.density_15c_kg_m3",
            raw.oil.density_15c_kg_m3,
            700.0,
            1100.0,
            "mineral and synthetic oils",
        ),
        (
            "gas.pressure_mpa",
            raw.gas.pressure_mpa,
            0.0,
            5.0,
            "twin-tube 0.3 to 0.6 MPa, monotube up to about 3 MPa",
        ),
        (
            "friction.coulomb_force_n",
            raw.friction.coulomb_force_n,
            0.0,
            1000.0,
            "seal and guide friction of a damper",
        ),
        (
            "rebound_valve.preload_n",
            raw.rebound_valve.preload_n,
            0.0,
            1e4,
            "valve spring preload",
        ),
        (
            "rebound_valve.spring_rate_n_mm",
            raw.rebound_valve.spring_rate_n_mm,
            0.01,
            1e5,
            "valve spring rate",
        ),
        (
            "compression_valve.shim_thickness_mm",
            raw.compression_valve.shim_thickness_mm,
            0.02,
            5.0,
            "valve shims",
        ),
        (
            "rebound_orifice.diameter_mm",
            raw.rebound_orifice.diameter_mm,
            0.05,
            10.0,
            "a piston or base-valve port",
        ),
        (
            "intake_orifice.diameter_mm",
            raw.intake_orifice.diameter_mm,
            0.05,
            10.0,
            "a piston or base-valve port",
        ),
        (
            "compression_orifice.diameter_mm",
            raw.compression_orifice.diameter_mm,
            0.05,
            10.0,
            "a piston or base-valve port",
        ),
        (
            "suction_orifice.diameter_mm",
            raw.suction_orifice.diameter_mm,
            0.05,
            10.0,
            "a piston or base-valve port",
        ),
        (
            "rebound_valve.notch_height_mm",
            raw.rebound_valve.notch_height_mm,
            0.001,
            2.0,
            "a bleed notch",
        ),
        (
            "rebound_valve.notch_width_mm",
            raw.rebound_valve.notch_width_mm,
            0.01,
            10.0,
            "a bleed notch",
        ),
        (
            "bypass_groove.center_position_mm",
            raw.bypass_groove.center_position_mm,
            -500.0,
            500.0,
            "a groove position within the damper",
        ),
        (
            "bypass_groove.piston_land_width_mm",
            raw.bypass_groove.piston_land_width_mm,
            0.5,
            50.0,
            "a piston seal band",
        ),
        (
            "friction.smoothing_velocity_m_s",
            raw.friction.smoothing_velocity_m_s,
            1e-4,
            1.0,
            "the friction's smoothing velocity",
        ),
        (
            "rebound_valve.land_width_mm",
            raw.rebound_valve.land_width_mm,
            0.05,
            20.0,
            "a valve land (embossing)",
        ),
        (
            "rebound_valve.seat_diameter_mm",
            raw.rebound_valve.seat_diameter_mm,
            1.0,
            100.0,
            "a valve seat on a damper piston",
        ),
        (
            "rebound_valve.force_area_mm2",
            raw.rebound_valve.force_area_mm2,
            1.0,
            8000.0,
            "the area a valve's pressure acts on",
        ),
        (
            "intake_valve.inner_land_radius_mm",
            raw.intake_valve.inner_land_radius_mm,
            0.5,
            60.0,
            "a valve land radius",
        ),
        (
            "intake_valve.outer_land_radius_mm",
            raw.intake_valve.outer_land_radius_mm,
            0.5,
            60.0,
            "a valve land radius",
        ),
        (
            "intake_valve.inner_land_width_mm",
            raw.intake_valve.inner_land_width_mm,
            0.05,
            20.0,
            "a valve land",
        ),
        (
            "intake_valve.outer_land_width_mm",
            raw.intake_valve.outer_land_width_mm,
            0.05,
            20.0,
            "a valve land",
        ),
        (
            "intake_valve.force_area_mm2",
            raw.intake_valve.force_area_mm2,
            1.0,
            8000.0,
            "the area a valve's pressure acts on",
        ),
        (
            "intake_valve.spring_rate_n_mm",
            raw.intake_valve.spring_rate_n_mm,
            0.01,
            1e5,
            "valve spring rate",
        ),
        (
            "intake_valve.preload_n",
            raw.intake_valve.preload_n,
            0.0,
            1e4,
            "valve spring preload",
        ),
        (
            "suction_valve.inner_land_radius_mm",
            raw.suction_valve.inner_land_radius_mm,
            0.5,
            60.0,
            "a valve land radius",
        ),
        (
            "suction_valve.outer_land_radius_mm",
            raw.suction_valve.outer_land_radius_mm,
            0.5,
            60.0,
            "a valve land radius",
        ),
        (
            "suction_valve.inner_land_width_mm",
            raw.suction_valve.inner_land_width_mm,
            0.05,
            20.0,
            "a valve land",
        ),
        (
            "suction_valve.outer_land_width_mm",
            raw.suction_valve.outer_land_width_mm,
            0.05,
            20.0,
            "a valve land",
        ),
        (
            "suction_valve.force_area_mm2",
            raw.suction_valve.force_area_mm2,
            1.0,
            8000.0,
            "the area a valve's pressure acts on",
        ),
        (
            "suction_valve.spring_rate_n_mm",
            raw.suction_valve.spring_rate_n_mm,
            0.01,
            1e5,
            "valve spring rate",
        ),
        (
            "suction_valve.preload_n",
            raw.suction_valve.preload_n,
            0.0,
            1e4,
            "valve spring preload",
        ),
        (
            "compression_valve.notch_width_mm",
            raw.compression_valve.notch_width_mm,
            0.01,
            10.0,
            "a bleed notch",
        ),
        (
            "compression_valve.notch_height_mm",
            raw.compression_valve.notch_height_mm,
            0.001,
            2.0,
            "a bleed notch",
        ),
        (
            "compression_valve.land_width_mm",
            raw.compression_valve.land_width_mm,
            0.05,
            20.0,
            "a valve land (embossing)",
        ),
        (
            "compression_valve.seat_radius_mm",
            raw.compression_valve.seat_radius_mm,
            0.5,
            60.0,
            "a valve seat",
        ),
        (
            "compression_valve.shim_inner_radius_mm",
            raw.compression_valve.shim_inner_radius_mm,
            0.5,
            60.0,
            "a shim clamp radius",
        ),
        (
            "compression_valve.shim_outer_radius_mm",
            raw.compression_valve.shim_outer_radius_mm,
            0.5,
            60.0,
            "a shim radius",
        ),
        (
            "compression_valve.shim_youngs_modulus_gpa",
            raw.compression_valve.shim_youngs_modulus_gpa,
            50.0,
            400.0,
            "metals used for valve shims",
        ),
        (
            "compression_valve.shim_preload_deflection_mm",
            raw.compression_valve.shim_preload_deflection_mm,
            0.0,
            5.0,
            "a shim seat preload",
        ),
    ] {
        crate::input::check_range(path, key, v, lo, hi, why)?;
    }
    let piston = c.positive("geometry.piston_diameter_mm", g.piston_diameter_mm)?;
    let rod = c.positive("geometry.rod_diameter_mm", g.rod_diameter_mm)?;
    if rod >= piston {
        return Err(c.fail(
            "geometry.rod_diameter_mm",
            rod,
            "must be smaller than piston_diameter_mm",
        ));
    }
    let b = &raw.bypass_groove;
    let width = c.positive("bypass_groove.width_mm", b.width_mm)?;
    let depth = c.positive("bypass_groove.depth_mm", b.depth_mm)?;
    let length = c.positive("bypass_groove.length_mm", b.length_mm)?;
    let land = c.positive("bypass_groove.piston_land_width_mm", b.piston_land_width_mm)?;
    if land >= length {
        return Err(c.fail(
            "bypass_groove.piston_land_width_mm",
            land,
            "must be shorter than bypass_groove.length_mm, or the groove never bridges the piston",
        ));
    }
    let bypass = BypassGrooves {
        count: c.count("bypass_groove.count", b.count)?,
        width_m: width * 1e-3,
        section_m2: width * depth * 1e-6,
        length_m: length * 1e-3,
        center_position_m: c.finite("bypass_groove.center_position_mm", b.center_position_mm)?
            * 1e-3,
        piston_land_width_m: land * 1e-3,
        discharge_coefficient: c.coefficient(
            "bypass_groove.discharge_coefficient",
            b.discharge_coefficient,
        )?,
    };
    let o = &raw.oil;
    let nu40 = c.positive(
        "oil.kinematic_viscosity_40c_mm2_s",
        o.kinematic_viscosity_40c_mm2_s,
    )?;
    let nu100 = c.positive(
        "oil.kinematic_viscosity_100c_mm2_s",
        o.kinematic_viscosity_100c_mm2_s,
    )?;
    if nu100 >= nu40 {
        return Err(c.fail(
            "oil.kinematic_viscosity_100c_mm2_s",
            nu100,
            "an oil is thinner at 100 °C than at 40 °C",
        ));
    }
    let alpha = c.non_negative("oil.thermal_expansion_per_k", o.thermal_expansion_per_k)?;
    if alpha > 0.005 {
        return Err(c.fail(
            "oil.thermal_expansion_per_k",
            alpha,
            "above 0.005 1/K is not a liquid",
        ));
    }
    let oil = OilSpec {
        kinematic_viscosity_40c_m2_s: nu40 * 1e-6,
        kinematic_viscosity_100c_m2_s: nu100 * 1e-6,
        density_15c_kg_m3: c.positive("oil.density_15c_kg_m3", o.density_15c_kg_m3)?,
        thermal_expansion_per_k: alpha,
    };
    let f = &raw.friction;
    let friction = RodFriction {
        coulomb_force_n: c.non_negative("friction.coulomb_force_n", f.coulomb_force_n)?,
        smoothing_velocity_m_s: c
            .positive("friction.smoothing_velocity_m_s", f.smoothing_velocity_m_s)?,
    };
    let r = &raw.rebound_valve;
    let rebound_valve = NotchedValve {
        notch_width_m: f64::from(c.count("rebound_valve.notch_count", r.notch_count)?)
            * c.positive("rebound_valve.notch_width_mm", r.notch_width_mm)?
            * 1e-3,
        notch_height_m: c.positive("rebound_valve.notch_height_mm", r.notch_height_mm)? * 1e-3,
        land_width_m: c.positive("rebound_valve.land_width_mm", r.land_width_mm)? * 1e-3,
        gap_circumference_m: std::f64::consts::PI
            * c.positive("rebound_valve.seat_diameter_mm", r.seat_diameter_mm)?
            * 1e-3,
        opening: ValveOpening::Spring(SpringLoadedDisc {
            force_area_m2: c.positive("rebound_valve.force_area_mm2", r.force_area_mm2)? * 1e-6,
            spring_rate_n_m: c.positive("rebound_valve.spring_rate_n_mm", r.spring_rate_n_mm)?
                * 1e3,
            preload_n: c.non_negative("rebound_valve.preload_n", r.preload_n)?,
        }),
        slit_loss: c.slit_loss,
    };
    let cv = &raw.compression_valve;
    let ra = c.positive(
        "compression_valve.shim_inner_radius_mm",
        cv.shim_inner_radius_mm,
    )?;
    let rb = c.positive(
        "compression_valve.shim_outer_radius_mm",
        cv.shim_outer_radius_mm,
    )?;
    if rb <= ra {
        return Err(c.fail(
            "compression_valve.shim_outer_radius_mm",
            rb,
            "must exceed shim_inner_radius_mm",
        ));
    }
    let nu = c.finite(
        "compression_valve.shim_poisson_ratio",
        cv.shim_poisson_ratio,
    )?;
    if !(0.0..0.5).contains(&nu) {
        return Err(c.fail(
            "compression_valve.shim_poisson_ratio",
            nu,
            "Poisson's ratio of a metal lies in [0, 0.5)",
        ));
    }
    let seat = c.positive("compression_valve.seat_radius_mm", cv.seat_radius_mm)?;
    if seat <= ra || seat > rb {
        return Err(c.fail(
            "compression_valve.seat_radius_mm",
            seat,
            "the seat must lie on the shim, between shim_inner_radius_mm (exclusive) and shim_outer_radius_mm",
        ));
    }
    let plate = AnnularPlate {
        inner_radius_m: ra * 1e-3,
        outer_radius_m: rb * 1e-3,
        thickness_m: c.positive("compression_valve.shim_thickness_mm", cv.shim_thickness_mm)?
            * 1e-3,
        youngs_modulus_pa: c.positive(
            "compression_valve.shim_youngs_modulus_gpa",
            cv.shim_youngs_modulus_gpa,
        )? * 1e9,
        poisson_ratio: nu,
    };
    let compression_valve = NotchedValve {
        notch_width_m: f64::from(c.count("compression_valve.notch_count", cv.notch_count)?)
            * c.positive("compression_valve.notch_width_mm", cv.notch_width_mm)?
            * 1e-3,
        notch_height_m: c.positive("compression_valve.notch_height_mm", cv.notch_height_mm)? * 1e-3,
        land_width_m: c.positive("compression_valve.land_width_mm", cv.land_width_mm)? * 1e-3,
        gap_circumference_m: 2.0 * std::f64::consts::PI * seat * 1e-3,
        opening: ValveOpening::Shim {
            plate: plate.solve(),
            seat_radius_m: seat * 1e-3,
            preload_deflection_m: c.non_negative(
                "compression_valve.shim_preload_deflection_mm",
                cv.shim_preload_deflection_mm,
            )? * 1e-3,
        },
        slit_loss: c.slit_loss,
    };
    let stroke_m = crate::input::check_range(
        path,
        "geometry.stroke_mm",
        g.stroke_mm.unwrap_or(DEFAULT_STROKE_MM),
        20.0,
        500.0,
        "usable piston travel of road-vehicle dampers",
    )? * 1e-3;
    let mid_m = c.finite(
        "geometry.stroke_center_mm",
        g.stroke_center_mm.unwrap_or(bypass.center_position_m * 1e3),
    )? * 1e-3;
    let travel_range_m = (mid_m - 0.5 * stroke_m, mid_m + 0.5 * stroke_m);
    let rod_area_m2 = std::f64::consts::PI * (rod * 1e-3).powi(2) / 4.0;
    let gas_volume_m3 = crate::input::check_range(
        path,
        "gas.volume_cm3",
        raw.gas.volume_cm3,
        1.0,
        5000.0,
        "gas volume over the reservoir oil",
    )? * 1e-6;
    let gas = GasSpring {
        charge_pressure_pa: c.non_negative("gas.pressure_mpa", raw.gas.pressure_mpa)? * 1e6,
        volume_m3: gas_volume_m3,
        polytropic_index: crate::input::check_range(
            path,
            "gas.polytropic_index",
            raw.gas.polytropic_index,
            1.0,
            1.67,
            "1 isothermal to 1.4 adiabatic nitrogen (1.67 monatomic gas)",
        )?,
        reference_position_m: mid_m,
        charge_temperature_c: crate::input::check_range(
            path,
            "gas.charge_temperature_c",
            raw.gas.charge_temperature_c,
            -20.0,
            60.0,
            "the temperature a damper is charged at, on an assembly line",
        )?,
        oil_volume_m3: crate::input::check_range(
            path,
            "thermal.oil_volume_cm3",
            raw.thermal.oil_volume_cm3,
            10.0,
            10_000.0,
            "oil fill of a damper",
        )? * 1e-6,
        oil_expansion_per_k: raw.oil.thermal_expansion_per_k,
    };
    // The gas must keep a volume at full bump with the oil at 160 °C, the hottest a run
    // may reach: the rod's mid-to-bump volume plus the oil's expansion.
    let swept_m3 = rod_area_m2 * 0.5 * stroke_m;
    let expansion_m3 =
        gas.oil_volume_m3 * gas.oil_expansion_per_k.max(0.0) * (160.0 - gas.charge_temperature_c);
    if gas_volume_m3 < 1.25 * (swept_m3 + expansion_m3) {
        return Err(c.fail(
            "gas.volume_cm3",
            raw.gas.volume_cm3,
            &format!(
                "the rod displaces {:.1} cm³ from mid-stroke to full bump and the oil expands by {:.1} cm³ up to 160 °C: the gas volume must be at least 1.25 times their sum, or the gas spring locks the damper",
                swept_m3 * 1e6,
                expansion_m3 * 1e6
            ),
        ));
    }
    let cavitation_pressure_abs_pa = crate::input::check_range(
        path,
        "oil.cavitation_pressure_kpa",
        raw.oil.cavitation_pressure_kpa,
        0.0,
        100.0,
        "absolute pressure at which the oil releases gas/vapour, below atmospheric",
    )? * 1e3;
    // The reservoir must stay above the cavitation pressure over the whole travel, or the
    // clamp would lift the compression chamber above the reservoir at rest.
    // Lowest: full extension, coldest oil (-40 °C).
    let p_gas_min_abs = gas.pressure_at_pa(travel_range_m.1, -40.0, rod_area_m2, travel_range_m)
        + super::vsa::ATMOSPHERIC_PRESSURE_PA;
    if cavitation_pressure_abs_pa >= p_gas_min_abs {
        return Err(c.fail(
            "oil.cavitation_pressure_kpa",
            raw.oil.cavitation_pressure_kpa,
            &format!(
                "must lie below the reservoir's lowest absolute pressure ({:.1} kPa at full extension and -40 °C with gas.pressure_mpa and gas.volume_cm3)",
                p_gas_min_abs * 1e-3
            ),
        ));
    }
    let t = &raw.thermal;
    let cp_oil = crate::input::check_range(
        path,
        "oil.specific_heat_j_kg_k",
        raw.oil.specific_heat_j_kg_k,
        1000.0,
        3000.0,
        "mineral and synthetic oils 1.8 to 2.2 kJ/(kg·K)",
    )?;
    let oil_volume = crate::input::check_range(
        path,
        "thermal.oil_volume_cm3",
        t.oil_volume_cm3,
        10.0,
        10_000.0,
        "oil fill of a damper",
    )? * 1e-6;
    let tube_mass = crate::input::check_range(
        path,
        "thermal.tube_mass_kg",
        t.tube_mass_kg,
        0.0,
        50.0,
        "steel that shares the oil temperature",
    )?;
    let cp_tube = crate::input::check_range(
        path,
        "thermal.tube_specific_heat_j_kg_k",
        t.tube_specific_heat_j_kg_k,
        300.0,
        1000.0,
        "steel 460-500, aluminium 900 J/(kg·K)",
    )?;
    let outer_d = crate::input::check_range(
        path,
        "thermal.outer_diameter_mm",
        t.outer_diameter_mm,
        piston,
        200.0,
        "outer tube, at least the piston diameter",
    )? * 1e-3;
    let exposed = crate::input::check_range(
        path,
        "thermal.exposed_length_mm",
        t.exposed_length_mm,
        10.0,
        2000.0,
        "outer tube length in the air stream",
    )? * 1e-3;
    let thermal = ThermalSpec {
        heat_capacity_j_per_k: oil_volume * raw.oil.density_15c_kg_m3 * cp_oil
            + tube_mass * cp_tube,
        outer_diameter_m: outer_d,
        surface_area_m2: std::f64::consts::PI * outer_d * exposed,
        air_speed_ratio: crate::input::check_range(
            path,
            "thermal.air_speed_ratio",
            t.air_speed_ratio,
            0.0,
            1.5,
            "air speed at the damper over vehicle speed",
        )?,
        still_air_w_m2_k: crate::input::check_range(
            path,
            "thermal.still_air_w_m2_k",
            t.still_air_w_m2_k,
            0.0,
            50.0,
            "natural convection and radiation, 5 to 15 W/(m²·K)",
        )?,
    };
    let control_valve = match &raw.control_valve {
        None => None,
        Some(v) => {
            let k = |s: &str| format!("control_valve.{s}");
            let min = crate::input::check_range(
                path,
                &k("min_area_mm2"),
                v.min_area_mm2,
                0.0,
                50.0,
                "the valve's leak area at its hardest setting (0 = shut)",
            )?;
            let max = crate::input::check_range(
                path,
                &k("max_area_mm2"),
                v.max_area_mm2,
                0.01,
                50.0,
                "the valve's area at its softest setting: a few mm² across a damper piston",
            )?;
            if max <= min {
                return Err(c.fail(
                    &k("max_area_mm2"),
                    max,
                    &format!("must exceed control_valve.min_area_mm2 ({min})"),
                ));
            }
            let grooves = match v.grooves.as_deref() {
                None | Some("closed") => BypassMode::Closed,
                Some("position_sensitive") => BypassMode::PositionSensitive,
                Some("open") => BypassMode::AlwaysOpen,
                Some(other) => {
                    return Err(c.fail(
                        &k("grooves"),
                        format!("\"{other}\""),
                        "expected \"closed\", \"position_sensitive\" or \"open\"",
                    ));
                }
            };
            Some(ControlValveSpec {
                valve: ControlValve {
                    min_area_m2: min * 1e-6,
                    max_area_m2: max * 1e-6,
                    discharge_coefficient: crate::input::check_range(
                        path,
                        &k("discharge_coefficient"),
                        v.discharge_coefficient,
                        0.3,
                        1.0,
                        "sharp-edged metering ports 0.6 to 0.8",
                    )?,
                    land_length_m: crate::input::check_range(
                        path,
                        &k("land_length_mm"),
                        v.land_length_mm,
                        0.0,
                        20.0,
                        "the metering land's flow length",
                    )? * 1e-3,
                },
                grooves,
            })
        }
    };
    Ok(VsaParams {
        control_valve,
        piston_diameter_m: piston * 1e-3,
        travel_range_m,
        rod_diameter_m: rod * 1e-3,
        bypass,
        oil,
        gas,
        cavitation_pressure_abs_pa,
        thermal,
        friction,
        rebound_orifice: c.orifice("rebound_orifice", &raw.rebound_orifice)?,
        rebound_valve,
        intake_orifice: c.orifice("intake_orifice", &raw.intake_orifice)?,
        intake_valve: c.check_valve("intake_valve", &raw.intake_valve)?,
        compression_orifice: c.orifice("compression_orifice", &raw.compression_orifice)?,
        compression_valve,
        suction_orifice: c.orifice("suction_orifice", &raw.suction_orifice)?,
        suction_valve: c.check_valve("suction_valve", &raw.suction_valve)?,
        topology: raw.model.valve_topology,
    })
}

fn load_fv_csv(path: &Path, name: String) -> Result<FvTable, DamperError> {
    let text = crate::input::read_text(path)?;
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| parse_err(path, e))?.clone();
    let col = |want: &str| {
        headers
            .iter()
            .position(|h| h.trim() == want)
            .ok_or_else(|| {
                DamperError::Input(InputError::Parse {
                    path: path.to_path_buf(),
                    message: format!(
                        "missing column `{want}` (need velocity_m_s,force_n){}",
                        crate::input::header_note(headers.iter())
                    ),
                })
            })
    };
    let (iv, iforce) = (col("velocity_m_s")?, col("force_n")?);
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| parse_err(path, e))?;
        let num = |i: usize, key: &str| -> Result<f64, DamperError> {
            let s = rec.get(i).unwrap_or("").trim();
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    DamperError::Input(InputError::BadElement {
                        path: path.to_path_buf(),
                        element: format!("row {} `{key}`", row + 2),
                        value: format!("\"{s}\""),
                        reason: crate::input::not_a_number(s, "not a finite number"),
                    })
                })
        };
        v.push(num(iv, "velocity_m_s")?);
        f.push(num(iforce, "force_n")?);
    }
    if v.len() < 2 {
        return Err(DamperError::Input(InputError::Parse {
            path: path.to_path_buf(),
            message: "an F–V table needs at least two rows".into(),
        }));
    }
    for i in 1..v.len() {
        if v[i] <= v[i - 1] {
            return Err(DamperError::Input(InputError::BadElement {
                path: path.to_path_buf(),
                element: format!("row {} `velocity_m_s`", i + 2),
                value: v[i].to_string(),
                reason: "velocities must increase strictly".into(),
            }));
        }
        if f[i] < f[i - 1] {
            return Err(DamperError::Input(InputError::BadElement {
                path: path.to_path_buf(),
                element: format!("row {} `force_n`", i + 2),
                value: f[i].to_string(),
                reason: "a passive damper's force cannot fall as velocity rises".into(),
            }));
        }
    }
    Ok(FvTable {
        name,
        velocity_m_s: v,
        force_n: f,
    })
}

/// Where a damper comes from, as named on the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum DamperSpec {
    /// A VSA parameter file used in one of its modes.
    Vsa {
        /// Parameter file.
        path: PathBuf,
        /// Bypass mode.
        mode: BypassMode,
    },
    /// `linear:N_S_PER_M`.
    Linear(f64),
    /// Any other damper file (`.toml` with a passive `kind`, or a `.csv` F–V table).
    File(PathBuf),
    /// `semi_active:LAW[:FILE]`: the VSA's semi-active variant (its `[control_valve]`)
    /// driven by a control law ([`crate::control`]), with the controller's parameter file.
    SemiActive {
        /// One of [`crate::control::LAW_NAMES`].
        law: String,
        /// The controller's parameter file (defaults without one).
        file: Option<PathBuf>,
    },
}

/// Usable piston travel of a VSA file without `geometry.stroke_mm`, mm: a passenger-car
/// strut or twin-tube damper has 100 to 150 mm (Dixon, The Shock Absorber Handbook, 2nd
/// ed., ch. 1); 120 mm holds the paper's 80 mm test stroke centred on the grooves.
pub const DEFAULT_STROKE_MM: f64 = 120.0;

/// Environment variable naming the directory that holds the shipped data (`vehicles/`,
/// `roads/`, `scenarios/`), for an installed binary.
pub const DATA_DIR_ENV: &str = "VSASIM_DATA_DIR";

/// Resolve a file shipped with vsasim (e.g. the `vsa` damper's parameters), never relative
/// to the current directory (a user's copy there must not replace the built-in silently).
/// In order: `$VSASIM_DATA_DIR/rel`; next to the executable or in one of its ancestors
/// (`target/release/vsasim` finds the project by its `Cargo.toml`, `PREFIX/bin/vsasim` finds
/// `PREFIX/share/vsasim/rel`); the crate's source directory at build time. When none has
/// the file, the last candidate is returned and reading it reports the missing file.
pub fn shipped_path(rel: &str) -> PathBuf {
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(d) = std::env::var_os(DATA_DIR_ENV) {
        candidates.push(PathBuf::from(d).join(rel));
    }
    if let Ok(exe) = std::env::current_exe()
        && let Ok(exe) = exe.canonicalize()
    {
        for dir in exe.ancestors().skip(1).take(4) {
            // A project checkout (its Cargo.toml beside the data), or an installation's
            // share directory; never a directory that merely holds a file of that name.
            if dir.join("Cargo.toml").is_file() {
                candidates.push(dir.join(rel));
            }
            candidates.push(dir.join("share/vsasim").join(rel));
        }
    }
    candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel));
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .unwrap_or_else(|| candidates.pop().unwrap_or_else(|| PathBuf::from(rel)))
}

impl std::str::FromStr for DamperSpec {
    type Err = DamperError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mode_of = |m: &str| match m {
            "vsa" => Some(BypassMode::PositionSensitive),
            "passive_hard" => Some(BypassMode::Closed),
            "passive_soft" => Some(BypassMode::AlwaysOpen),
            _ => None,
        };
        if let Some(mode) = mode_of(s) {
            return Ok(Self::Vsa {
                path: shipped_path(DEFAULT_VSA_FILE),
                mode,
            });
        }
        if s == "semi_active" || s.starts_with("semi_active:") {
            let rest = s.strip_prefix("semi_active").unwrap_or_default();
            let rest = rest.strip_prefix(':').unwrap_or(rest);
            let (law, file) = match rest.split_once(':') {
                Some((l, f)) => (l, Some(f)),
                None => (rest, None),
            };
            if !crate::control::LAW_NAMES.contains(&law) {
                return Err(DamperError::Input(InputError::Invalid {
                    path: PathBuf::from("<command line>"),
                    key: "semi_active".into(),
                    value: format!("\"{s}\""),
                    reason: format!(
                        "expected semi_active:LAW or semi_active:LAW:FILE.toml with LAW one of {}{}",
                        crate::control::LAW_NAMES.join(", "),
                        crate::input::did_you_mean(law, &crate::control::LAW_NAMES)
                            .map(|c| format!(" (did you mean `{c}`?)"))
                            .unwrap_or_default()
                    ),
                }));
            }
            if file.is_some_and(|f| f.trim().is_empty()) {
                return Err(DamperError::Input(InputError::Invalid {
                    path: PathBuf::from("<command line>"),
                    key: "semi_active".into(),
                    value: format!("\"{s}\""),
                    reason: "a controller parameter file is needed after the second colon".into(),
                }));
            }
            return Ok(Self::SemiActive {
                law: law.to_string(),
                file: file.map(PathBuf::from),
            });
        }
        if let Some((head, tail)) = s.split_once(':') {
            if head == "linear" {
                return match tail.parse::<f64>() {
                    Ok(c) if c.is_finite() && c >= 0.0 => Ok(Self::Linear(c)),
                    _ => Err(DamperError::Input(InputError::Invalid {
                        path: PathBuf::from("<command line>"),
                        key: "linear".into(),
                        value: tail.into(),
                        reason: "expected a non-negative damping coefficient in N·s/m".into(),
                    })),
                };
            }
            if let Some(mode) = mode_of(head) {
                if tail.trim().is_empty() {
                    return Err(DamperError::Input(InputError::Invalid {
                        path: PathBuf::from("<command line>"),
                        key: head.into(),
                        value: format!("\"{s}\""),
                        reason: format!("`{head}:` needs a VSA parameter file after the colon"),
                    }));
                }
                return Ok(Self::Vsa {
                    path: PathBuf::from(tail),
                    mode,
                });
            }
        }
        let p = PathBuf::from(s);
        if p.extension().is_some_and(|e| e == "toml" || e == "csv") {
            return Ok(Self::File(p));
        }
        Err(DamperError::UnknownSpec(s.to_string()))
    }
}

impl DamperSpec {
    /// The spec with its file (if it names one) taken relative to `dir`, as a damper named
    /// in an input file is (built-in names resolve to absolute paths and stay as they are).
    pub fn relative_to(self, dir: &Path) -> Self {
        match self {
            Self::File(p) if p.is_relative() => Self::File(dir.join(p)),
            Self::Vsa { path, mode } if path.is_relative() => Self::Vsa {
                path: dir.join(path),
                mode,
            },
            Self::SemiActive { law, file: Some(f) } if f.is_relative() => Self::SemiActive {
                law,
                file: Some(dir.join(f)),
            },
            s => s,
        }
    }

    /// The controller and the semi-active VSA (exact, its oil at `oil_temperature_c`)
    /// this `semi_active:` spec names.
    pub fn load_semi_active(
        &self,
        oil_temperature_c: f64,
    ) -> Result<(crate::control::SemiActiveSpec, VsaDamper), DamperError> {
        let Self::SemiActive { law, file } = self else {
            return Err(self.wrong_kind("a semi-active damper (semi_active:LAW[:FILE])"));
        };
        let spec =
            crate::control::load_spec(law, file.as_deref(), &shipped_path(DEFAULT_VSA_FILE))?;
        let params = load_vsa_params(&spec.damper_file)?;
        let d = VsaDamper::semi_active(params, oil_temperature_c).map_err(|reason| {
            DamperError::Input(InputError::Invalid {
                path: spec.damper_file.clone(),
                key: "control_valve".into(),
                value: "(missing)".into(),
                reason,
            })
        })?;
        Ok((spec, d))
    }

    /// The spec as a user writes it (`linear:1000`, `vsa`, a file's path).
    pub fn as_written(&self) -> String {
        match self {
            Self::Vsa { path, mode } if *path == shipped_path(DEFAULT_VSA_FILE) => {
                mode.damper_name().to_string()
            }
            Self::Vsa { path, mode } => format!("{}:{}", mode.damper_name(), path.display()),
            Self::Linear(c) => format!("linear:{c}"),
            Self::File(p) => p.display().to_string(),
            Self::SemiActive { law, file: None } => format!("semi_active:{law}"),
            Self::SemiActive { law, file: Some(f) } => format!("semi_active:{law}:{}", f.display()),
        }
    }

    /// What kind of damper this spec names, in words (a file's kind is not read).
    fn kind_in_words(&self) -> String {
        match self {
            Self::Vsa { .. } => "a VSA".into(),
            Self::Linear(_) => "a linear damper (F = c·v, one coefficient)".into(),
            Self::File(p) if p.extension().is_some_and(|e| e == "csv") => {
                "a force–velocity table".into()
            }
            Self::File(_) => "a damper file".into(),
            Self::SemiActive { .. } => "a semi-active damper (a VSA driven by a controller)".into(),
        }
    }

    fn wrong_kind(&self, needed: &str) -> DamperError {
        DamperError::WrongKind {
            spec: self.as_written(),
            what: self.kind_in_words(),
            needed: needed.into(),
        }
    }

    /// Load the VSA this spec names: a [`DamperError::WrongKind`] for any other damper
    /// (a linear one, an F–V table, a damper file of another `kind`, a semi-active one).
    pub fn load_vsa(&self, oil_temperature_c: f64) -> Result<VsaDamper, DamperError> {
        let needed = || format!("a VSA (one of {VSA_NAMES})");
        match self {
            Self::Vsa { path, mode } => Ok(VsaDamper::new(
                load_vsa_params(path)?,
                *mode,
                oil_temperature_c,
            )),
            Self::File(path) if path.extension().is_some_and(|e| e == "toml") => {
                let text = crate::input::read_text(path)?;
                let kind = damper_file_kind(&text, path)?;
                if kind != "vsa" {
                    return Err(DamperError::WrongKind {
                        spec: self.as_written(),
                        what: format!("a damper file of kind = \"{kind}\""),
                        needed: needed(),
                    });
                }
                Ok(VsaDamper::new(
                    parse_vsa_params(&text, path)?,
                    BypassMode::PositionSensitive,
                    oil_temperature_c,
                ))
            }
            other => Err(other.wrong_kind(&needed())),
        }
    }
}

/// Load any damper. `oil_temperature_c` applies to the hydraulic model only.
pub fn load_damper(
    spec: &DamperSpec,
    oil_temperature_c: f64,
) -> Result<Box<dyn Damper>, DamperError> {
    match spec {
        DamperSpec::Vsa { .. } => Ok(Box::new(spec.load_vsa(oil_temperature_c)?)),
        DamperSpec::SemiActive { law, .. } => {
            let (s, d) = spec.load_semi_active(oil_temperature_c)?;
            Ok(Box::new(crate::control::SemiActiveDamper::new(
                format!("semi_active:{law}"),
                std::sync::Arc::new(d),
                s,
            )))
        }
        DamperSpec::Linear(c) => Ok(Box::new(Linear {
            name: format!("linear_{c}"),
            coefficient_n_s_m: *c,
        })),
        DamperSpec::File(path) => {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if path.extension().is_some_and(|e| e == "csv") {
                return Ok(Box::new(load_fv_csv(path, stem)?));
            }
            let text = crate::input::read_text(path)?;
            parse_damper_file(&text, path, oil_temperature_c)
        }
    }
}

/// The `kind` of a damper file's text (`path` names it in errors).
pub fn damper_file_kind(text: &str, path: &Path) -> Result<String, DamperError> {
    let kind: KindOnly = crate::input::parse_toml(path, text)?;
    Ok(kind.kind)
}

/// A damper from the text of its TOML file, read once by the caller (`path` names it in
/// errors, anchors a table's CSV and gives the damper its name).
pub fn parse_damper_file(
    text: &str,
    path: &Path,
    oil_temperature_c: f64,
) -> Result<Box<dyn Damper>, DamperError> {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let kind = damper_file_kind(text, path)?;
    let c = Check {
        path,
        slit_loss: 1.0,
    };
    match kind.as_str() {
        "vsa" => Ok(Box::new(
            VsaDamper::new(
                parse_vsa_params(text, path)?,
                BypassMode::PositionSensitive,
                oil_temperature_c,
            )
            .with_name(stem),
        )),
        "linear" => {
            let r: RawLinear = crate::input::parse_toml(path, text)?;
            Ok(Box::new(Linear {
                name: stem,
                coefficient_n_s_m: c.non_negative("coefficient_n_s_m", r.coefficient_n_s_m)?,
            }))
        }
        "asymmetric_linear" => {
            let r: RawAsymmetric = crate::input::parse_toml(path, text)?;
            Ok(Box::new(AsymmetricLinear {
                name: stem,
                rebound_n_s_m: c.non_negative("rebound_n_s_m", r.rebound_n_s_m)?,
                compression_n_s_m: c.non_negative("compression_n_s_m", r.compression_n_s_m)?,
            }))
        }
        "digressive" => {
            let r: RawDigressive = crate::input::parse_toml(path, text)?;
            Ok(Box::new(Digressive {
                name: stem,
                knee_velocity_m_s: c.positive("knee_velocity_m_s", r.knee_velocity_m_s)?,
                rebound_low_n_s_m: c.non_negative("rebound_low_n_s_m", r.rebound_low_n_s_m)?,
                rebound_high_n_s_m: c.non_negative("rebound_high_n_s_m", r.rebound_high_n_s_m)?,
                compression_low_n_s_m: c
                    .non_negative("compression_low_n_s_m", r.compression_low_n_s_m)?,
                compression_high_n_s_m: c
                    .non_negative("compression_high_n_s_m", r.compression_high_n_s_m)?,
            }))
        }
        "table" => {
            let r: RawTable = crate::input::parse_toml(path, text)?;
            let csv = path.parent().unwrap_or(Path::new(".")).join(&r.csv);
            Ok(Box::new(load_fv_csv(&csv, stem)?))
        }
        other => Err(c.fail(
            "kind",
            format!("\"{other}\""),
            "expected one of vsa, linear, asymmetric_linear, digressive, table",
        )),
    }
}
