//! Semi-active suspension control: the control laws, the sensors and their estimator, the
//! valve's actuator, and the controller that ties them together per corner. Pure: no
//! rapier types; the damper is reached only through [`crate::damper::Damper`] (its F–V
//! map and its valve command).
//!
//! One corner, every vehicle step (`VehicleWorld`'s `semi_active_control` stage):
//! 1. the sensors sample the true motion at their own rates ([`sensors`]) and the
//!    estimator updates the body velocity, body acceleration and damper velocity;
//! 2. at the controller's rate (default 500 Hz, independent of the step), the law
//!    ([`laws`]) turns the estimate into a demand, and a demanded force into a valve
//!    command by inverting the damper's own F–V map at the estimated velocity and
//!    position and the oil's temperature ([`Damper::command_for_force_n`]);
//! 3. the actuator ([`actuator`]: dead time, lag) moves the valve towards the command;
//! 4. the damper's force follows from the valve's actual open fraction.
//!
//! With `ideal_sensors` the laws see the true motion; with an `[ideal_force]` section the
//! damper is Karnopp's ideal semi-active force generator (any dissipative force, at once)
//! instead of the valve: the reference the valve is measured against.
//!
//! Passivity: the valve only changes a restriction's area, so the hydraulic force always
//! opposes the motion (`F·v ≥ 0`); the ideal force generator clips its demand to the
//! same. `tests/semi_active.rs` checks it at every step of randomised runs.

pub mod actuator;
mod config;
pub mod laws;
pub mod sensors;

use std::path::PathBuf;
use std::sync::Arc;

pub use actuator::{Actuator, ActuatorSpec, Lag};
pub use config::{
    DEFAULT_C_GH_N_S_M, DEFAULT_C_SKY_N_S_M, DEFAULT_CONTROLLER_RATE_HZ, DEFAULT_MIXED_ALPHA_HZ,
    LAW_NAMES, load_spec,
};
pub use laws::{Demand, Law, Measured, Variant};
pub use sensors::{CornerSensors, Estimate, SensorSet, SensorSpec, TrueMotion};

use crate::damper::{Damper, DamperState, ElementFlow, ThermalSpec};

/// Karnopp's ideal semi-active force generator: the demanded force wherever it
/// dissipates, none elsewhere; on–off demands as the two coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealForce {
    /// The "on" (hardest) coefficient, N·s/m along the damper.
    pub c_max_n_s_m: f64,
    /// The "off" (softest) coefficient, N·s/m along the damper.
    pub c_min_n_s_m: f64,
}

/// A semi-active damper's controller, as its damper name and file give it.
#[derive(Debug, Clone, PartialEq)]
pub struct SemiActiveSpec {
    /// The law.
    pub law: Law,
    /// Controller rate, Hz.
    pub controller_rate_hz: f64,
    /// Sensors and estimator.
    pub sensors: SensorSet,
    /// The laws see the true motion (`[sensors] ideal`, or the scenario's
    /// `ideal_sensors = true`).
    pub ideal_sensors: bool,
    /// Dead time and lag of the valve.
    pub actuator: ActuatorSpec,
    /// An ideal force generator instead of the valve.
    pub ideal_force: Option<IdealForce>,
    /// The VSA file whose `[control_valve]` is controlled.
    pub damper_file: PathBuf,
}

/// A damper with its controller: the semi-active VSA (exact or tabulated) and the spec
/// the vehicle builds each corner's [`CornerController`] from. Evaluated without a
/// controller (statics, the step-stability check), its valve rests at its hardest.
pub struct SemiActiveDamper {
    name: String,
    inner: Arc<dyn Damper>,
    spec: SemiActiveSpec,
}

impl SemiActiveDamper {
    /// `inner` (a damper with a controllable valve) driven by `spec`, named `name`.
    pub fn new(name: String, inner: Arc<dyn Damper>, spec: SemiActiveSpec) -> Self {
        Self { name, inner, spec }
    }
}

impl Damper for SemiActiveDamper {
    fn name(&self) -> &str {
        &self.name
    }
    fn prefetch(self: Arc<Self>, temperature_c: f64) {
        self.inner.clone().prefetch(temperature_c);
    }
    fn evaluate(&self, x: f64, v: f64) -> DamperState {
        self.inner.evaluate(x, v)
    }
    fn evaluate_at_temperature(&self, x: f64, v: f64, t: f64) -> DamperState {
        self.inner.evaluate_at_temperature(x, v, t)
    }
    fn evaluate_commanded(&self, x: f64, v: f64, t: f64, u: f64) -> DamperState {
        self.inner.evaluate_commanded(x, v, t, u)
    }
    fn has_control_valve(&self) -> bool {
        true
    }
    fn command_for_force_n(&self, x: f64, v: f64, t: f64, f: f64) -> f64 {
        self.inner.command_for_force_n(x, v, t, f)
    }
    fn semi_active(&self) -> Option<&SemiActiveSpec> {
        Some(&self.spec)
    }
    fn thermal(&self) -> Option<ThermalSpec> {
        self.inner.thermal()
    }
    fn element_flows(&self, x: f64, v: f64) -> Option<[ElementFlow; 11]> {
        self.inner.element_flows(x, v)
    }
    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        self.inner.bypass_span_m()
    }
    fn travel_range_m(&self) -> Option<(f64, f64)> {
        self.inner.travel_range_m()
    }
}

/// What the controller of a corner did in a step (time series and telemetry).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ControlOutput {
    /// The command the ECU sent last, 0 (hardest) to 1 (softest).
    pub valve_command: f64,
    /// The valve's actual open fraction after the actuator.
    pub valve_open_fraction: f64,
    /// The valve's actual open area, m² (0 for the ideal force generator).
    pub valve_area_m2: f64,
    /// The force the law demanded at its last tick (for on–off laws, the force of the
    /// chosen end of the range at the estimated motion), N.
    pub demanded_force_n: f64,
    /// The damper's achieved hydraulic force (gas and friction excluded), N.
    pub achieved_force_n: f64,
    /// Estimated body vertical velocity, m/s.
    pub est_body_velocity_m_s: f64,
    /// Estimated body vertical acceleration, m/s².
    pub est_body_accel_m_s2: f64,
    /// Estimated damper velocity, m/s.
    pub est_damper_velocity_m_s: f64,
}

/// The controller of one corner, running.
#[derive(Debug, Clone)]
pub struct CornerController {
    law: Law,
    period_s: f64,
    ideal_sensors: bool,
    ideal_force: Option<IdealForce>,
    sensors: CornerSensors,
    actuator: Actuator,
    next_tick_s: Option<f64>,
    demand: Demand,
    out: ControlOutput,
}

impl CornerController {
    /// The controller of corner `index` (seeds its sensors' noise).
    pub fn new(spec: &SemiActiveSpec, index: u64) -> Self {
        let actuator = if spec.ideal_force.is_some() {
            ActuatorSpec::instant()
        } else {
            spec.actuator
        };
        Self {
            law: spec.law,
            period_s: 1.0 / spec.controller_rate_hz,
            ideal_sensors: spec.ideal_sensors,
            ideal_force: spec.ideal_force,
            sensors: CornerSensors::new(spec.sensors, index),
            actuator: Actuator::new(actuator, 0.0),
            next_tick_s: None,
            demand: Demand::Hardest,
            out: ControlOutput::default(),
        }
    }

    /// Use the true motion instead of the sensors' estimate.
    pub fn set_ideal_sensors(&mut self, ideal: bool) {
        self.ideal_sensors = ideal;
    }

    /// One vehicle step of `dt_s` starting at `m.time_s`: sensors, controller (when its
    /// tick is due), actuator, then the damper's state with the valve where it is, with
    /// the oil at `oil_temperature_c`.
    pub fn step(
        &mut self,
        m: &TrueMotion,
        dt_s: f64,
        damper: &dyn Damper,
        oil_temperature_c: f64,
    ) -> (DamperState, ControlOutput) {
        let t = m.time_s;
        self.sensors.update(m);
        let est = if self.ideal_sensors {
            Estimate {
                body_velocity_m_s: m.body_velocity_m_s,
                body_accel_m_s2: m.body_accel_m_s2,
                damper_position_m: m.damper_position_m,
                damper_velocity_m_s: m.damper_velocity_m_s,
            }
        } else {
            self.sensors.estimate()
        };
        if self.next_tick_s.is_none_or(|n| t >= n - 1e-12) {
            self.next_tick_s = Some(self.next_tick_s.map_or(t, |n| n) + self.period_s);
            let meas = Measured {
                body_velocity_m_s: est.body_velocity_m_s,
                body_accel_m_s2: est.body_accel_m_s2,
                damper_velocity_m_s: est.damper_velocity_m_s,
                damper_position_m: est.damper_position_m,
                motion_ratio: m.motion_ratio,
            };
            self.demand = self.law.demand(&meas);
            let (x, v) = (est.damper_position_m, est.damper_velocity_m_s);
            let command = match self.demand {
                Demand::Force(f) => {
                    self.out.demanded_force_n = f;
                    if self.ideal_force.is_some() {
                        0.0
                    } else {
                        damper.command_for_force_n(x, v, oil_temperature_c, f)
                    }
                }
                Demand::Hardest => 0.0,
                Demand::Softest => 1.0,
                Demand::Command(u) => u,
            };
            if !matches!(self.demand, Demand::Force(_)) {
                self.out.demanded_force_n = match self.ideal_force {
                    Some(i) => i.c_max_n_s_m * v - command * (i.c_max_n_s_m - i.c_min_n_s_m) * v,
                    None => {
                        let s = damper.evaluate_commanded(x, v, oil_temperature_c, command);
                        s.force_n - s.gas_force_n - s.friction_force_n
                    }
                };
            }
            self.out.valve_command = command;
            self.actuator.command(t, command);
        }
        let u = self.actuator.step(t, dt_s);
        let (x, v) = (m.damper_position_m, m.damper_velocity_m_s);
        let mut ds = damper.evaluate_commanded(x, v, oil_temperature_c, u);
        match self.ideal_force {
            None => {
                self.out.valve_area_m2 = ds.control_valve_area_m2;
                self.out.achieved_force_n = ds.force_n - ds.gas_force_n - ds.friction_force_n;
            }
            Some(i) => {
                let f = match self.demand {
                    Demand::Force(f) if f * v > 0.0 => f,
                    Demand::Force(_) => 0.0,
                    _ => (i.c_max_n_s_m - u * (i.c_max_n_s_m - i.c_min_n_s_m)) * v,
                };
                ds.force_n = ds.gas_force_n + f;
                ds.friction_force_n = 0.0;
                ds.control_valve_area_m2 = 0.0;
                self.out.valve_area_m2 = 0.0;
                self.out.achieved_force_n = f;
            }
        }
        self.out.valve_open_fraction = u;
        self.out.est_body_velocity_m_s = est.body_velocity_m_s;
        self.out.est_body_accel_m_s2 = est.body_accel_m_s2;
        self.out.est_damper_velocity_m_s = est.damper_velocity_m_s;
        (ds, self.out)
    }
}
