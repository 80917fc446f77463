//! Vehicles: URDF multi-body models on rapier (f64), their description files, and the
//! simulation world that drives the suspension joints with the damper models, the tyres
//! with the road, and the wheels with the driver. The only module (with `sim`) that talks
//! to rapier.

mod config;
pub mod urdf;
mod world;

pub use config::{CornerConfig, CornerId, VehicleConfig};
pub use world::{CornerInputs, CornerOutput, Ground, StepOutput, VehicleWorld};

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
}
