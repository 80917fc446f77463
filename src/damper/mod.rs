//! Damper models: the detailed hydraulic model of the variable shock absorber (VSA) of
//! Li et al. (2018), its two passive baselines, and classic passive force laws, all behind
//! one [`Damper`] trait. Pure physics: no rapier types.
//!
//! Sign conventions, for every damper:
//! - `position_m`: piston position along the damper axis, positive towards extension,
//!   measured in the damper's own frame (for the VSA the bypass groove span is placed in
//!   this frame by `bypass_groove.center_position_mm`).
//! - `velocity_m_s`: positive in rebound (extension), negative in compression.
//! - `force_n`: axial force, positive in tension (resisting extension); a dissipative
//!   force therefore has `force · velocity ≥ 0`. Gas force is negative (pushes out).
//!
//! See `docs/damper_model.md` for the modelling decisions.

mod config;
mod flow;
mod oil;
mod passive;
mod plate;
pub(crate) mod solve;
mod table;
mod thermal;
mod vsa;

pub use config::{
    DEFAULT_VSA_FILE, DamperError, DamperSpec, VSA_NAMES, damper_file_kind, load_damper,
    load_vsa_params, parse_damper_file, parse_vsa_params, shipped_path,
};
pub use flow::{
    BypassGrooves, ControlValve, DoubleLandCheckValve, NotchedValve, Orifice, Restriction,
    SpringLoadedDisc, ValveOpening, ValveTopology, slit_flow_m3_s,
};
pub use oil::{OilSpec, OilState};
pub use passive::{AsymmetricLinear, Digressive, FvTable, Linear};
pub use plate::{AnnularPlate, PlateSolution};
pub use table::{COMMAND_POINTS, TableGrid, TabulatedVsa};
pub use thermal::{ThermalSpec, ThermalState};
pub use vsa::{
    ATMOSPHERIC_PRESSURE_PA, BypassMode, ControlValveSpec, ELEMENT_NAMES, ElementFlow, GasSpring,
    RodFriction, VsaDamper, VsaParams, VsaSolution,
};

/// Everything a damper reports at one instant: the force and, for the hydraulic model,
/// its internal state (for telemetry and bench output). Fields a model does not have are 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct DamperState {
    /// Total axial force, N (tension positive).
    pub force_n: f64,
    /// Static gas force included in `force_n`, N (negative: pushes the rod out).
    pub gas_force_n: f64,
    /// Rod friction included in `force_n`, N.
    pub friction_force_n: f64,
    /// Rebound (rod-side) chamber pressure, Pa gauge.
    pub rebound_chamber_pressure_pa: f64,
    /// Compression (piston-side) chamber pressure, Pa gauge.
    pub compression_chamber_pressure_pa: f64,
    /// Rebound chamber pressure, Pa absolute.
    pub rebound_chamber_abs_pressure_pa: f64,
    /// Compression chamber pressure, Pa absolute.
    pub compression_chamber_abs_pressure_pa: f64,
    /// 1 while a chamber is held at the cavitation pressure (the valving would demand
    /// less), else 0.
    pub cavitating: f64,
    /// Oil temperature the force was computed at, °C (0 for models without oil).
    pub oil_temperature_c: f64,
    /// Reservoir (gas) pressure, Pa gauge.
    pub reservoir_pressure_pa: f64,
    /// Flow through the piston valve chain, m³/s (positive: rebound to compression chamber).
    pub piston_valve_flow_m3_s: f64,
    /// Flow through the bypass grooves, m³/s (same sign convention).
    pub bypass_flow_m3_s: f64,
    /// Flow through the foot (base) valve, m³/s (positive: reservoir to compression chamber).
    pub foot_valve_flow_m3_s: f64,
    /// Opening of the active piston valve (rebound valve lift, or intake valve gap), m.
    pub piston_valve_opening_m: f64,
    /// Opening of the active foot valve (compression shim lift, or suction valve gap), m.
    pub foot_valve_opening_m: f64,
    /// Bypass open fraction, 0 (closed) to 1 (full groove section).
    pub bypass_open_fraction: f64,
    /// Flow through the controllable valve of a semi-active damper, m³/s (sign as the
    /// bypass flow's; 0 without one).
    pub control_valve_flow_m3_s: f64,
    /// Open area of the controllable valve, m² (0 without one).
    pub control_valve_area_m2: f64,
}

impl DamperState {
    /// CSV column names for the diagnostics, in the order of [`Self::diagnostics`].
    pub const DIAGNOSTIC_COLUMNS: [&'static str; 15] = [
        "gas_force_n",
        "friction_force_n",
        "rebound_chamber_pressure_pa",
        "compression_chamber_pressure_pa",
        "rebound_chamber_abs_pressure_pa",
        "compression_chamber_abs_pressure_pa",
        "cavitating",
        "oil_temperature_c",
        "reservoir_pressure_pa",
        "piston_valve_flow_m3_s",
        "bypass_flow_m3_s",
        "foot_valve_flow_m3_s",
        "piston_valve_opening_m",
        "foot_valve_opening_m",
        "bypass_open_fraction",
    ];

    /// The diagnostics as numbers, in the order of [`Self::DIAGNOSTIC_COLUMNS`].
    pub fn diagnostics(&self) -> [f64; 15] {
        [
            self.gas_force_n,
            self.friction_force_n,
            self.rebound_chamber_pressure_pa,
            self.compression_chamber_pressure_pa,
            self.rebound_chamber_abs_pressure_pa,
            self.compression_chamber_abs_pressure_pa,
            self.cavitating,
            self.oil_temperature_c,
            self.reservoir_pressure_pa,
            self.piston_valve_flow_m3_s,
            self.bypass_flow_m3_s,
            self.foot_valve_flow_m3_s,
            self.piston_valve_opening_m,
            self.foot_valve_opening_m,
            self.bypass_open_fraction,
        ]
    }
}

/// A damper: axial force from piston position and velocity.
pub trait Damper: Send + Sync {
    /// Short name for reports (`vsa`, `passive_hard`, `linear_1500`, …).
    fn name(&self) -> &str;

    /// Force and internal state at `position_m`, `velocity_m_s` (see the module docs for
    /// the signs).
    fn evaluate(&self, position_m: f64, velocity_m_s: f64) -> DamperState;

    /// Force and state with the oil at `oil_temperature_c` (models without a
    /// temperature dependence ignore it).
    fn evaluate_at_temperature(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
    ) -> DamperState {
        let _ = oil_temperature_c;
        self.evaluate(position_m, velocity_m_s)
    }

    /// Force and state with the oil at `oil_temperature_c` and the controllable valve at
    /// `command` (its open fraction, 0 = hardest … 1 = softest); a damper without one
    /// ignores the command.
    fn evaluate_commanded(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
        command: f64,
    ) -> DamperState {
        let _ = command;
        self.evaluate_at_temperature(position_m, velocity_m_s, oil_temperature_c)
    }

    /// Does the damper have a controllable valve?
    fn has_control_valve(&self) -> bool {
        false
    }

    /// Start building, on another thread, the lookup data a run at oil temperature
    /// `temperature_c` will read first (a tabulated damper's rows near that temperature),
    /// so that the run's first steps need not build them. Nothing for a damper that has
    /// nothing to build. A query of data under construction waits for it; results do not
    /// depend on whether or when this is called.
    fn prefetch(self: std::sync::Arc<Self>, temperature_c: f64) {
        let _ = temperature_c;
    }

    /// The valve command whose hydraulic force (gas and friction excluded) at
    /// `position_m`, `velocity_m_s` and `oil_temperature_c` is `force_n`, clipped to the
    /// valve's range (0 hardest, 1 softest): the inverse of the damper's own F–V map.
    /// 0 for a damper without a controllable valve.
    fn command_for_force_n(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
        force_n: f64,
    ) -> f64 {
        let _ = (position_m, velocity_m_s, oil_temperature_c, force_n);
        0.0
    }

    /// The semi-active controller a damper named `semi_active:LAW` carries (the vehicle
    /// builds one per corner from it).
    fn semi_active(&self) -> Option<&crate::control::SemiActiveSpec> {
        None
    }

    /// The lumped thermal model, for dampers that carry one (the hydraulic model).
    fn thermal(&self) -> Option<ThermalSpec> {
        None
    }

    /// Every flow element (flow, pressure drop, open area) at `position_m`,
    /// `velocity_m_s`, in the order of [`ELEMENT_NAMES`], for the hydraulic model.
    fn element_flows(&self, position_m: f64, velocity_m_s: f64) -> Option<[ElementFlow; 11]> {
        let _ = (position_m, velocity_m_s);
        None
    }

    /// Force only, N.
    #[inline]
    fn force_n(&self, position_m: f64, velocity_m_s: f64) -> f64 {
        self.evaluate(position_m, velocity_m_s).force_n
    }

    /// The positions between which a position-sensitive damper's bypass is open, m.
    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        None
    }

    /// The usable piston travel (lowest, highest position), m, where the damper knows it.
    fn travel_range_m(&self) -> Option<(f64, f64)> {
        None
    }
}

/// A damper with a controllable valve held at one command (the dyno's `--command`): every
/// evaluation is [`Damper::evaluate_commanded`] at that command, at `oil_temperature_c`.
pub struct FixedCommand<'a> {
    /// The damper.
    pub inner: &'a dyn Damper,
    /// Valve command, 0 (hardest) to 1 (softest).
    pub command: f64,
    /// Oil temperature, °C.
    pub oil_temperature_c: f64,
    /// Name for reports.
    pub name: String,
}

impl Damper for FixedCommand<'_> {
    fn name(&self) -> &str {
        &self.name
    }
    fn evaluate(&self, x: f64, v: f64) -> DamperState {
        self.inner
            .evaluate_commanded(x, v, self.oil_temperature_c, self.command)
    }
    fn evaluate_at_temperature(&self, x: f64, v: f64, t: f64) -> DamperState {
        self.inner.evaluate_commanded(x, v, t, self.command)
    }
    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        self.inner.bypass_span_m()
    }
    fn travel_range_m(&self) -> Option<(f64, f64)> {
        self.inner.travel_range_m()
    }
}

/// Check that a stroke of `stroke_m` centred on `center_m` stays within the damper's
/// travel; the error says the limit.
pub fn check_stroke(d: &dyn Damper, center_m: f64, stroke_m: f64) -> Result<(), String> {
    if let Some((lo, hi)) = d.travel_range_m() {
        let (a, b) = (center_m - 0.5 * stroke_m, center_m + 0.5 * stroke_m);
        if a < lo - 1e-12 || b > hi + 1e-12 {
            return Err(format!(
                "the test moves the piston from {:.1} to {:.1} mm, beyond the damper's travel {:.1} to {:.1} mm (geometry.stroke_mm {:.0}): shorten the stroke or move its centre",
                a * 1e3,
                b * 1e3,
                lo * 1e3,
                hi * 1e3,
                (hi - lo) * 1e3
            ));
        }
    }
    Ok(())
}

impl<T: Damper + ?Sized> Damper for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn evaluate(&self, position_m: f64, velocity_m_s: f64) -> DamperState {
        (**self).evaluate(position_m, velocity_m_s)
    }
    fn force_n(&self, position_m: f64, velocity_m_s: f64) -> f64 {
        (**self).force_n(position_m, velocity_m_s)
    }
    fn evaluate_at_temperature(&self, x: f64, v: f64, t: f64) -> DamperState {
        (**self).evaluate_at_temperature(x, v, t)
    }
    fn evaluate_commanded(&self, x: f64, v: f64, t: f64, u: f64) -> DamperState {
        (**self).evaluate_commanded(x, v, t, u)
    }
    fn has_control_valve(&self) -> bool {
        (**self).has_control_valve()
    }
    fn command_for_force_n(&self, x: f64, v: f64, t: f64, f: f64) -> f64 {
        (**self).command_for_force_n(x, v, t, f)
    }
    fn semi_active(&self) -> Option<&crate::control::SemiActiveSpec> {
        (**self).semi_active()
    }
    fn thermal(&self) -> Option<ThermalSpec> {
        (**self).thermal()
    }
    fn element_flows(&self, x: f64, v: f64) -> Option<[ElementFlow; 11]> {
        (**self).element_flows(x, v)
    }
    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        (**self).bypass_span_m()
    }
    fn travel_range_m(&self) -> Option<(f64, f64)> {
        (**self).travel_range_m()
    }
}
