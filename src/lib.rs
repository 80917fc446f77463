//! vsasim: quarter-car and full-car simulation with a detailed hydraulic model of a
//! position-sensitive variable shock absorber (VSA), after Li, Yuan, Xu and Wu (2018).
//!
//! - [`damper`]: the VSA hydraulic model (orifices, valve gaps, spring and shim valves,
//!   bypass grooves), its passive baselines and classic passive force laws, behind one
//!   [`damper::Damper`] trait. Pure physics, SI units, `f64`.
//! - [`bench`]: the damper test bench (sinusoidal F–V, F–S, sensitivity, maps).
//! - [`cli`]: the `vsasim` command line.
//! - [`plot`]: PNG plots.
//!
//! Conventions: velocity positive in rebound (extension); force positive in tension;
//! pressures gauge. See `docs/damper_model.md` for what is modelled, what is not, and
//! every modelling decision.
#![warn(missing_docs)]

pub mod aero;
pub mod bench;
pub mod cli;
pub mod contact;
pub mod control;
pub mod damper;
pub mod driver;
pub mod input;
pub mod integration;
pub mod kinematics;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod procedure;
pub mod road;
pub mod sim;
pub mod sweep;
pub mod telemetry;
pub mod tire;
pub mod vehicle;
