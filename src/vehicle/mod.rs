//! Vehicles: URDF multi-body models on rapier (f64), their description files, and the
//! simulation world that drives the suspension joints with the damper models, the tyres
//! with the road, and the wheels with the driver. The only module (with `sim`) that talks
//! to rapier.

mod config;
pub mod stops;
pub mod urdf;
mod world;

pub use config::{CornerConfig, CornerId, LoadCase, Payload, SuspensionGeometry, VehicleConfig};
pub use world::{
    ContactMode, CornerInputs, CornerOutput, DamperHeat, Ground, StepOutput, VehicleWorld,
};

/// Errors from loading or running a vehicle.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    /// A file (vehicle, URDF, tyre) cannot be read, is malformed, or holds a bad value or a
    /// dangling name.
    #[error(transparent)]
    Input(#[from] crate::input::InputError),
    /// A damper file of a corner.
    #[error(transparent)]
    Damper(#[from] crate::damper::DamperError),
    /// The simulation produced a non-finite state.
    #[error(
        "non-finite state of `{body}` at t = {time_s:.4} s (the step diverged; try a smaller step)"
    )]
    NonFinite {
        /// Body.
        body: String,
        /// Time.
        time_s: f64,
    },
    /// A physical quantity left its plausible range: the step diverged or a model was used
    /// beyond its limits.
    #[error(
        "the run diverged at t = {time_s:.4} s: {location} {signal} = {value:.4e} is beyond its plausible limit {limit:.4e} ({cause})"
    )]
    Diverged {
        /// Time since the start of the run, s.
        time_s: f64,
        /// Body or corner.
        location: String,
        /// The signal, with its unit.
        signal: String,
        /// Its value.
        value: f64,
        /// The limit it passed.
        limit: f64,
        /// The likely cause and what to change.
        cause: String,
    },
    /// A damper's piston passed the end of its stroke: the stops did not hold the wheel
    /// (an event harder than the car is built for, or stops too soft for the load).
    #[error(
        "corner {corner}: at t = {time_s:.4} s the damper piston is at {position_mm:.1} mm, beyond its stroke {lo_mm:.1} to {hi_mm:.1} mm ({what}): the event is harder than the jounce bumper and rebound stop can hold (check the stops' clearance and travel in the vehicle file, the load case, and the road or obstacle)"
    )]
    OutOfStroke {
        /// Corner.
        corner: String,
        /// Time since the start of the run, s.
        time_s: f64,
        /// Piston position, damper frame, mm.
        position_mm: f64,
        /// Stroke, mm.
        lo_mm: f64,
        /// Stroke, mm.
        hi_mm: f64,
        /// Whose stroke: the damper's own, or the stops' solid points.
        what: String,
    },
    /// The time step cannot integrate a mode of the vehicle stably.
    #[error(
        "{corner}: dt_s = {dt_s} s is too large for the {mode} (natural frequency {omega_rad_s:.0} rad/s, damping rate c/m = {damping_rate_1_s:.0} 1/s): the force integration needs (ω·dt)² + 2·(c/m)·dt ≤ {margin} and gets {value:.3}; set dt_s ≤ {max_dt_s:.2e} s, or check {keys}"
    )]
    StepTooLarge {
        /// Corner.
        corner: String,
        /// The mode.
        mode: String,
        /// Undamped natural frequency, rad/s.
        omega_rad_s: f64,
        /// Damping coefficient over mass, 1/s.
        damping_rate_1_s: f64,
        /// The step, s.
        dt_s: f64,
        /// (ω·dt)² + 2·(c/m)·dt ([`crate::integration::stability_value`]).
        value: f64,
        /// Its allowed maximum.
        margin: f64,
        /// Largest step that meets it, s.
        max_dt_s: f64,
        /// The input keys that set the mode.
        keys: String,
    },
}
