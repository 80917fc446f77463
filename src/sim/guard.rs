//! Divergence detection: a run that leaves physics ends with an error that names the time,
//! the body or corner, the signal and the likely cause, instead of finishing with absurd
//! numbers.
//!
//! Two layers:
//! - before the run, [`check_step_stability`]: the step against each corner's stiffest,
//!   most damped mode (wheel hop on the tyre, spring, anti-roll bar and bump stop, with the
//!   damper's steepest slope), for the force integration used here
//!   ([`crate::integration`]);
//! - every step, [`Guard::check`]: bounds no physical run reaches — chassis acceleration
//!   beyond 30 g, tyre or suspension force beyond ten times the vehicle's weight, wheel
//!   circumferential speed far beyond the vehicle's, vehicle speed far beyond the program's,
//!   suspension travel beyond its joint limits, joints pulled apart (constraint violation),
//!   and kinetic energy of the bodies relative to the chassis (wheel hop, body shake) beyond
//!   what any road input supplies (the energy-growth check).

use crate::damper::Damper;
use crate::vehicle::{VehicleConfig, VehicleError, VehicleWorld};

use super::Sample;
use super::statics::subtree_mass;

/// [`crate::integration::stability_value`] allowed: a quarter of its stability limit 4
/// (phase error of a few per cent at the limit).
pub const STABILITY_MARGIN: f64 = 0.25 * crate::integration::STABILITY_LIMIT;

/// Chassis acceleration no vehicle run reaches without a crash, m/s² (30 g).
pub const MAX_CHASSIS_ACCEL_M_S2: f64 = 30.0 * 9.81;

/// Tyre and suspension forces are bounded by this many times the vehicle's weight.
pub const MAX_FORCE_PER_WEIGHT: f64 = 10.0;

/// Wheel circumferential speed may exceed the vehicle's by at most this, m/s.
pub const MAX_WHEEL_SLIP_SPEED_M_S: f64 = 50.0;

/// Joint constraint violation (distance between the two bodies' joint frames along the
/// locked directions) that means the joint came apart, m.
pub const MAX_JOINT_ERROR_M: f64 = 0.02;

/// How far a suspension may pass its travel limit (URDF joint limit, else its stop
/// clearance) before the run counts as diverged, m.
pub const TRAVEL_OVERRUN_M: f64 = 0.05;

/// Relative kinetic energy (bodies against the chassis' motion) per kilogram of vehicle
/// beyond which the run has diverged, J/kg: 50 J/kg is every unsprung mass moving at 10 m/s
/// against the body with a 20 % unsprung fraction, which no road reaches.
pub const MAX_RELATIVE_KINETIC_ENERGY_J_PER_KG: f64 = 50.0;

/// The steepest secant slope of a damper's force against velocity around `position_m`,
/// N·s/m, over velocities from 5 mm/s to 2 m/s in both directions.
pub fn damper_max_slope_n_s_m(d: &dyn Damper, position_m: f64) -> f64 {
    let f0 = d.evaluate(position_m, 0.0).force_n;
    let mut c: f64 = 0.0;
    for v in [0.005, 0.02, 0.05, 0.1, 0.3, 1.0, 2.0] {
        for s in [1.0, -1.0] {
            let f = d.evaluate(position_m, s * v).force_n;
            if f.is_finite() {
                c = c.max(((f - f0) / v).abs());
            } else {
                return f64::INFINITY;
            }
        }
    }
    c
}

/// Check `dt_s` against each corner's wheel-hop mode; the error names the corner, the
/// mode, the largest step that works and the keys that set the mode.
pub fn check_step_stability(
    vehicle: &VehicleConfig,
    dampers: &[std::sync::Arc<dyn Damper>],
    dt_s: f64,
) -> Result<(), VehicleError> {
    for (c, d) in vehicle.corners.iter().zip(dampers) {
        let m = subtree_mass(vehicle, vehicle.carrier_link(c));
        if m <= 0.0 {
            continue;
        }
        let mr2 = c.motion_ratio * c.motion_ratio;
        let mr2_spring = c.spring_motion_ratio * c.spring_motion_ratio;
        let arb = if c.id.is_front() {
            vehicle.anti_roll_bar_front_n_m
        } else {
            vehicle.anti_roll_bar_rear_n_m
        };
        let stop = c
            .stops
            .bump
            .progressive_rate_n_m()
            .max(c.stops.rebound.progressive_rate_n_m());
        let k = c.tire.vertical_stiffness_n_m + c.spring_rate_n_m * mr2_spring + arb + stop;
        let center = d.bypass_span_m().map_or(0.0, |(lo, hi)| 0.5 * (lo + hi));
        let c_damper = damper_max_slope_n_s_m(d.as_ref(), center + c.piston_offset_m);
        let c_total = c.tire.vertical_damping_n_s_m + c_damper * mr2;
        let omega = (k / m).sqrt();
        let rate = c_total / m;
        let value = crate::integration::stability_value(omega, rate, dt_s);
        if value.is_nan() || value > STABILITY_MARGIN {
            return Err(VehicleError::StepTooLarge {
                corner: c.id.as_str().to_string(),
                mode: format!("wheel-hop mode ({m:.1} kg unsprung)"),
                omega_rad_s: omega,
                damping_rate_1_s: rate,
                dt_s,
                value,
                margin: STABILITY_MARGIN,
                max_dt_s: crate::integration::max_step_for_s(omega, rate, STABILITY_MARGIN),
                keys: format!(
                    "the tyre's vertical_stiffness_n_m ({:.3e} N/m) and vertical_damping_n_s_m ({:.3e} N·s/m) in {}, the spring and stop rates of corner {}, and the damper (steepest slope {:.3e} N·s/m)",
                    c.tire.vertical_stiffness_n_m,
                    c.tire.vertical_damping_n_s_m,
                    c.tire_path.display(),
                    c.id.as_str(),
                    c_damper
                ),
            });
        }
    }
    Ok(())
}

/// Per-corner limits.
#[derive(Debug, Clone)]
struct CornerLimits {
    id: String,
    radius_m: f64,
    bump_m: f64,
    rebound_m: f64,
    /// The piston's stroke in the damper's frame, m, and whose it is (the damper's own
    /// travel, or where the stops are solid for a damper that does not know its travel).
    stroke_m: (f64, f64),
    stroke_of: &'static str,
}

/// How far past the end of its stroke a piston may be before the run stops, m: the
/// elastic give of the stops beyond solid and one step's motion.
pub const STROKE_TOLERANCE_M: f64 = 0.5e-3;

/// Plausibility bounds of one run, checked every step.
#[derive(Debug, Clone)]
pub struct Guard {
    force_limit_n: f64,
    speed_limit_m_s: f64,
    energy_limit_j: f64,
    corners: Vec<CornerLimits>,
}

impl Guard {
    /// Bounds for `vehicle` with `dampers` (corner order) driven at most at
    /// `max_speed_m_s` by its program.
    pub fn new(
        vehicle: &VehicleConfig,
        dampers: &[std::sync::Arc<dyn Damper>],
        max_speed_m_s: f64,
    ) -> Self {
        let mass = vehicle.total_mass_kg();
        let corners = vehicle
            .corners
            .iter()
            .zip(dampers)
            .map(|(c, d)| {
                let limits = vehicle
                    .urdf
                    .joints
                    .iter()
                    .find(|j| j.name == c.suspension_joint)
                    .and_then(|j| j.limits);
                // Joint coordinate q along the URDF axis; travel is positive in bump along
                // the same axis (see `CornerOutput::suspension_travel_m`).
                let (bump, rebound) = match limits {
                    Some((lo, hi)) => (hi.max(-lo), (-lo).max(hi)),
                    None => (c.stops.bump.solid_m(), c.stops.rebound.solid_m()),
                };
                let (stroke_m, stroke_of) = match d.travel_range_m() {
                    Some(r) => (r, "the damper's travel"),
                    None => (
                        (
                            c.piston_position_m(d.as_ref(), c.stops.bump.solid_m()),
                            c.piston_position_m(d.as_ref(), -c.stops.rebound.solid_m()),
                        ),
                        "where the jounce bumper and rebound stop are solid",
                    ),
                };
                CornerLimits {
                    id: c.id.as_str().to_string(),
                    radius_m: c.tire.unloaded_radius_m,
                    bump_m: bump.max(c.stops.bump.solid_m()) + TRAVEL_OVERRUN_M,
                    rebound_m: rebound.max(c.stops.rebound.solid_m()) + TRAVEL_OVERRUN_M,
                    stroke_m,
                    stroke_of,
                }
            })
            .collect();
        Self {
            force_limit_n: MAX_FORCE_PER_WEIGHT * mass * 9.81,
            speed_limit_m_s: 1.5 * max_speed_m_s.abs() + 30.0,
            energy_limit_j: MAX_RELATIVE_KINETIC_ENERGY_J_PER_KG * mass,
            corners,
        }
    }

    /// Check one step's sample and world.
    pub fn check(&self, s: &Sample, world: &VehicleWorld) -> Result<(String, f64), VehicleError> {
        let fail = |location: &str, signal: &str, value: f64, limit: f64, cause: &str| {
            Err(VehicleError::Diverged {
                time_s: s.time_s,
                location: location.to_string(),
                signal: signal.to_string(),
                value,
                limit,
                cause: cause.to_string(),
            })
        };
        const STEP_CAUSE: &str = "a force law too stiff for the step or a non-physical input: reduce dt_s, or check the tyre, spring, damper and speed values";
        let a = s.accel_body_m_s2;
        let acc = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if acc > MAX_CHASSIS_ACCEL_M_S2 {
            return fail(
                "chassis",
                "acceleration [m/s²]",
                acc,
                MAX_CHASSIS_ACCEL_M_S2,
                STEP_CAUSE,
            );
        }
        let v = s.velocity_body_m_s;
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        // Against the program's highest speed, not the current target: a car braking on ice
        // may run far above a target that has already dropped.
        let speed_limit = self.speed_limit_m_s;
        if speed > speed_limit {
            return fail(
                "chassis",
                "speed [m/s]",
                speed,
                speed_limit,
                "the vehicle moves far faster than its speed program: a diverged step or a runaway drive torque",
            );
        }
        for (c, l) in s.corners.iter().zip(&self.corners) {
            for (name, f) in [
                ("tyre Fz [N]", c.tire.fz_n),
                ("tyre Fx [N]", c.tire.fx_n),
                ("tyre Fy [N]", c.tire.fy_n),
                ("suspension force [N]", c.suspension_force_n),
            ] {
                if f.abs() > self.force_limit_n {
                    return fail(&l.id, name, f.abs(), self.force_limit_n, STEP_CAUSE);
                }
            }
            let rim_speed = (c.wheel_spin_rad_s * l.radius_m).abs();
            let rim_limit = speed + MAX_WHEEL_SLIP_SPEED_M_S;
            if rim_speed > rim_limit {
                return fail(
                    &l.id,
                    "wheel circumferential speed [m/s]",
                    rim_speed,
                    rim_limit,
                    "wheel spin beyond the vehicle speed's range: check the drive and brake torques, the wheel's spin inertia in the URDF and the tyre's longitudinal coefficients",
                );
            }
            if let Some(t) = c.damper_thermal
                && (t.temperature_c.is_nan() || t.temperature_c > super::scenario::MAX_OIL_TEMP_C)
            {
                return fail(
                    &l.id,
                    "damper oil temperature [°C]",
                    t.temperature_c,
                    super::scenario::MAX_OIL_TEMP_C,
                    "the damper overheats: seals and oil are not rated beyond (raise the cooling, thermal.air_speed_ratio, or shorten the run)",
                );
            }
            let x = c.damper_position_m;
            let (lo, hi) = l.stroke_m;
            if !(lo - STROKE_TOLERANCE_M..=hi + STROKE_TOLERANCE_M).contains(&x) {
                return Err(VehicleError::OutOfStroke {
                    corner: l.id.clone(),
                    time_s: s.time_s,
                    position_mm: x * 1e3,
                    lo_mm: lo * 1e3,
                    hi_mm: hi * 1e3,
                    what: l.stroke_of.to_string(),
                });
            }
            let q = c.suspension_travel_m;
            if q > l.bump_m || -q > l.rebound_m {
                let limit = if q > 0.0 { l.bump_m } else { l.rebound_m };
                return fail(
                    &l.id,
                    "suspension travel [m]",
                    q.abs(),
                    limit,
                    "the wheel passed its travel limit by more than 5 cm: a diverged step or stops far too soft for the load",
                );
            }
        }
        let (joint, err) = world.max_joint_error_m();
        if err > MAX_JOINT_ERROR_M {
            return fail(
                &format!("joint `{joint}`"),
                "constraint violation [m]",
                err,
                MAX_JOINT_ERROR_M,
                "the joint solver cannot hold the bodies together: forces far too large for the step (reduce dt_s) or masses far apart in scale",
            );
        }
        let e = world.relative_kinetic_energy_j();
        if e > self.energy_limit_j {
            return fail(
                "vehicle",
                "kinetic energy relative to the chassis [J]",
                e,
                self.energy_limit_j,
                "energy growing without an input that could supply it: the step diverged (reduce dt_s) or a force law is non-physical",
            );
        }
        Ok((joint.to_string(), err))
    }
}
