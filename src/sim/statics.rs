//! The settled static state of a vehicle (for `vsasim vehicle info`) and the shaker rig.

use std::sync::Arc;

use serde::Serialize;

/// Standard gravity, m/s².
const G: f64 = 9.81;

use super::{axle_positions, build_dampers, start_pose};
use crate::damper::{Damper, DamperSpec};
use crate::road::{Road, RoadModel};
use crate::vehicle::{
    CornerInputs, CornerOutput, Ground, VehicleConfig, VehicleError, VehicleWorld,
};

/// Static facts of one corner.
#[derive(Debug, Clone, Serialize)]
pub struct CornerStatics {
    /// Tyre load at rest, N.
    pub static_load_n: f64,
    /// Unsprung mass (everything below the suspension joint), kg.
    pub unsprung_mass_kg: f64,
    /// Wheel rate: spring rate × motion ratio², N/m.
    pub wheel_rate_n_m: f64,
    /// Motion ratio.
    pub motion_ratio: f64,
    /// Spring travel per wheel travel (at design).
    pub spring_motion_ratio: f64,
    /// Tyre radial stiffness, N/m.
    pub tire_vertical_stiffness_n_m: f64,
    /// Spring compression from its free length at rest, m.
    pub static_spring_deflection_m: f64,
    /// Wheel travel from the design position at rest, m (bump positive).
    pub static_suspension_travel_m: f64,
    /// Damper piston position relative to the groove centre at rest, mm.
    pub piston_offset_from_groove_center_mm: f64,
    /// Force of the end stops at rest, N at the wheel (+ a jounce bumper carrying load,
    /// − a rebound stop holding the wheel up; 0 clear of both).
    pub static_stop_force_n: f64,
}

/// Static facts of a vehicle.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleStatics {
    /// Name.
    pub name: String,
    /// All links, kg.
    pub total_mass_kg: f64,
    /// The chassis link, kg.
    pub sprung_mass_kg: f64,
    /// Front to rear axle, m (0 for a quarter car).
    pub wheelbase_m: f64,
    /// Whole-vehicle CoM behind the front axle, m.
    pub cg_behind_front_axle_m: f64,
    /// Whole-vehicle CoM height at rest, m.
    pub cg_height_m: f64,
    /// The sprung mass's (chassis link's) CoM height above the ground at rest, m.
    pub sprung_cg_height_m: f64,
    /// Corners by id.
    pub corners: std::collections::BTreeMap<String, CornerStatics>,
    /// The sprung mass's ride modes on springs and tyres (a full car; `None` for a
    /// quarter car).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ride: Option<RideModes>,
    /// Where the data come from.
    pub sources: Vec<String>,
    /// The same static state per load case of the vehicle file (empty without cases).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub load_cases: Vec<LoadCaseStatics>,
}

/// The static state under one load case: where the payload puts the pistons.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LoadCaseStatics {
    /// Load case name.
    pub name: String,
    /// What it represents.
    pub description: String,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Total vehicle mass, kg.
    pub total_mass_kg: f64,
    /// Whole-vehicle CoM behind the front axle, m.
    pub cg_behind_front_axle_m: f64,
    /// Whole-vehicle CoM height at rest, m.
    pub cg_height_m: f64,
    /// Per corner: static tyre load, N.
    pub static_load_n: std::collections::BTreeMap<String, f64>,
    /// Per corner: piston position relative to the groove centre, mm (+ extension).
    pub piston_offset_from_groove_center_mm: std::collections::BTreeMap<String, f64>,
    /// Per corner: force of the end stops at rest, N at the wheel (+ resting on the
    /// jounce bumper).
    pub static_stop_force_n: std::collections::BTreeMap<String, f64>,
    /// The corners that rest on a stop (jounce bumper or rebound stop) in this case.
    pub resting_on_stops: Vec<String>,
}

/// [`settle_statics`] for the vehicle as given and under each of its load cases.
pub fn settle_statics_with_load_cases(
    cfg: &VehicleConfig,
    damper: Option<&DamperSpec>,
    settle_s: f64,
) -> Result<VehicleStatics, VehicleError> {
    let mut base = settle_statics(cfg, damper, settle_s)?;
    let mut cases: Vec<_> = cfg.load_cases.iter().collect();
    cases.sort_by(|a, b| a.mass_kg().total_cmp(&b.mass_kg()));
    for case in cases {
        let loaded = cfg.with_load_case(&case.name)?;
        let s = settle_statics(&loaded, damper, settle_s)?;
        base.load_cases.push(LoadCaseStatics {
            name: case.name.clone(),
            description: case.description.clone(),
            payload_kg: case.mass_kg(),
            total_mass_kg: s.total_mass_kg,
            cg_behind_front_axle_m: s.cg_behind_front_axle_m,
            cg_height_m: s.cg_height_m,
            static_load_n: s
                .corners
                .iter()
                .map(|(k, c)| (k.clone(), c.static_load_n))
                .collect(),
            piston_offset_from_groove_center_mm: s
                .corners
                .iter()
                .map(|(k, c)| (k.clone(), c.piston_offset_from_groove_center_mm))
                .collect(),
            static_stop_force_n: s
                .corners
                .iter()
                .map(|(k, c)| (k.clone(), c.static_stop_force_n))
                .collect(),
            resting_on_stops: s
                .corners
                .iter()
                .filter(|(_, c)| c.static_stop_force_n.abs() > 0.0)
                .map(|(k, _)| k.clone())
                .collect(),
        });
    }
    Ok(base)
}

pub(crate) fn subtree_mass(cfg: &VehicleConfig, link: &str) -> f64 {
    let mut m = cfg.urdf.links[link].mass_kg;
    for j in cfg.urdf.joints.iter().filter(|j| j.parent == link) {
        m += subtree_mass(cfg, &j.child);
    }
    m
}

/// What [`check_rest_state`] found that does not refuse a run, one line per corner.
#[derive(Debug, Default)]
pub struct RestNotes {
    /// Corners whose wheels had not come to rest when the settle ended (a lightly damped
    /// corner): the run starts from that motion.
    pub moving: Vec<String>,
    /// Corners resting on (or hanging from) a stop's elastomer, clear of solid.
    pub on_stops: Vec<String>,
}

impl RestNotes {
    /// Every note.
    pub fn all(self) -> impl Iterator<Item = String> {
        self.moving.into_iter().chain(self.on_stops)
    }
}

/// Check the state a vehicle settled into at rest (`settled`; `dampers` in corner order)
/// against what a vehicle can rest in: every damper's piston inside its stroke (a damper
/// that knows it) and no end stop compressed past solid (beyond it the elastomer would
/// have to pass through itself: the stops end the wheel's travel, see
/// [`VehicleConfig::check_stroke`]). A corner out of either is refused, naming the corner,
/// the damper, the rest position, the stroke and what to change. A settle that did not
/// come to rest is judged by where its wheels moved over its last 0.5 s: a corner thrown
/// about past a stop's solid point (driven into the stop's near-solid end, stiffer than
/// the step resolves) has no rest state either.
///
/// A corner resting on a stop's elastomer (clear of solid) can be a design (progressive
/// bump stops engaged at ride height) or a heavy load case, and a lightly damped corner
/// may still move after the settle's 30 s: neither is refused, both are in the notes.
pub fn check_rest_state(
    cfg: &VehicleConfig,
    dampers: &[Arc<dyn Damper>],
    settled: &super::Settled,
) -> Result<RestNotes, VehicleError> {
    let mut notes = RestNotes::default();
    let mm = |v: f64| v * 1e3;
    for (k, (c, d)) in cfg.corners.iter().zip(dampers).enumerate() {
        let id = c.id.as_str();
        let o = &settled.last.corners[k];
        let (s, x) = (o.suspension_travel_m, o.damper_position_m);
        let [(s_lo, s_hi), (x_lo, x_hi)] = if settled.still {
            [(s, s), (x, x)]
        } else {
            settled.ranges_m[k]
        };
        let (bump, rebound) = (c.stops.bump.solid_m(), c.stops.rebound.solid_m());
        let stroke = d.travel_range_m();
        let compressed = s_hi > bump || stroke.is_some_and(|(lo, _)| x_lo < lo);
        let extended = s_lo < -rebound || stroke.is_some_and(|(_, hi)| x_hi > hi);
        if compressed || extended {
            // A corner thrown about past both ends: the side it went further past (wheel
            // travel beyond solid, or damper travel beyond its stroke) is reported.
            let both = compressed && extended;
            let compressed = if both {
                let past = |wheel: f64, damper: Option<f64>| wheel.max(damper.unwrap_or(0.0));
                past(s_hi - bump, stroke.map(|(lo, _)| lo - x_lo))
                    >= past(-rebound - s_lo, stroke.map(|(_, hi)| x_hi - hi))
            } else {
                compressed
            };
            // The side it left its travel on, and how far it went.
            let (xs, ss) = if compressed {
                (x_lo, s_hi)
            } else {
                (x_hi, s_lo)
            };
            let stop = if compressed {
                "jounce bumper"
            } else {
                "rebound stop"
            };
            let stroke_text = match stroke {
                Some((lo, hi)) if xs < lo || xs > hi => {
                    format!("outside its stroke of {:.1} to {:.1} mm", mm(lo), mm(hi))
                }
                Some((lo, hi)) => format!(
                    "inside its stroke of {:.1} to {:.1} mm, but only with the {stop} {:.1} mm past solid",
                    mm(lo),
                    mm(hi),
                    mm(if compressed { ss - bump } else { -ss - rebound })
                ),
                None => format!(
                    "beyond the end of its travel (the damper knows no stroke of its own: its travel ends where the {stop} is solid, at {:.1} mm of wheel travel)",
                    mm(if compressed { bump } else { -rebound })
                ),
            };
            let state = if settled.still {
                format!(
                    "after the static settle, corner {id}'s damper `{}` rests at {:.1} mm, {stroke_text}, at {:.1} mm of wheel travel from design",
                    d.name(),
                    mm(xs),
                    mm(ss)
                )
            } else {
                format!(
                    "corner {id} did not come to rest in the static settle ({:.1} s; its wheel still moving at {:.3} m/s): over the last 0.5 s its damper `{}` went to {:.1} mm, {stroke_text}, at {:.1} mm of wheel travel from design (a wheel driven into a stop's near-solid end bounces there instead of settling)",
                    settled.time_s,
                    o.suspension_velocity_m_s.abs(),
                    d.name(),
                    mm(xs),
                    mm(ss)
                )
            };
            let change = if both {
                // Which way the spring is off cannot be told from a wheel that hits both.
                "The wheel was thrown between its jounce bumper and its rebound stop: check spring_preload_n (too high drives the wheel into the rebound stop, too low onto the jounce bumper), spring_rate_n_m and the damping"
            } else if compressed {
                "The spring holds too little of the corner's load: raise spring_preload_n or spring_rate_n_m (or lighten the corner)"
            } else {
                "The spring pushes the wheel down harder than the corner's load holds it up: lower spring_preload_n"
            };
            return Err(VehicleError::Input(crate::input::InputError::Invalid {
                path: cfg.path.clone(),
                key: format!("corners.{id}"),
                value: format!(
                    "damper piston at {:.1} mm at rest (spring_preload_n = {})",
                    mm(xs),
                    c.spring_preload_n
                ),
                reason: format!(
                    "{state}, {:.0} N on the tyre: no vehicle can rest there. {change}; or move the ride height (piston_offset_from_groove_center_mm, or the design position in the URDF), or use a damper with a longer stroke (geometry.stroke_mm of its file)",
                    o.tire.fz_n
                ),
            }));
        }
        if !settled.still && o.suspension_velocity_m_s.abs() >= 5e-5 {
            notes.moving.push(format!(
                "{}: corner {id} did not come to rest in the static settle ({:.1} s; its wheel still moving at {:.2} mm/s, within {:.1} to {:.1} mm of wheel travel over the last 0.5 s): a lightly damped corner; the run starts from that motion",
                cfg.path.display(),
                settled.time_s,
                mm(o.suspension_velocity_m_s.abs()),
                mm(s_lo),
                mm(s_hi)
            ));
        }
        if o.stop_force_n.abs() > 1.0 {
            let (stop, how) = if o.stop_force_n > 0.0 {
                ("jounce bumper", "rests on")
            } else {
                ("rebound stop", "hangs on")
            };
            notes.on_stops.push(format!(
                "{}: corner {id} {how} its {stop} at rest ({:.0} N of the stop at the wheel, {:.1} mm of wheel travel from design, {:.0} N on the tyre): the suspension starts on the stop's rate, not the spring's",
                cfg.path.display(),
                o.stop_force_n.abs(),
                mm(s),
                o.tire.fz_n
            ));
        }
    }
    Ok(notes)
}

/// Settle a vehicle on a flat road for `settle_s` and report its static state.
pub fn settle_statics(
    cfg: &VehicleConfig,
    damper: Option<&DamperSpec>,
    settle_s: f64,
) -> Result<VehicleStatics, VehicleError> {
    let dampers = build_dampers(cfg, damper, false)?;
    let road = RoadModel::flat();
    let dt = 0.001;
    super::guard::check_step_stability(cfg, &dampers, dt)?;
    let mut w = VehicleWorld::new(
        cfg.clone(),
        dampers.clone(),
        start_pose(cfg, &road, 0.0),
        dt,
    );
    // The free equilibrium, as a K&C rig finds it (`settle_until_still`: floating pads,
    // the chassis held in place, wheels unbraked).
    let settled = super::settle_until_still(&mut w, &road, settle_s)?;
    // Resting on a stop is reported (`static_stop_force_n`, a load case's
    // `resting_on_stops`); a corner still moving is said here, since these statics are
    // then a snapshot of its motion.
    for note in check_rest_state(cfg, &dampers, &settled)?.moving {
        eprintln!("note: {note}");
    }
    let out = settled.last;
    let (xf, xr) = axle_positions(cfg);
    // Whole-vehicle CoM from the bodies.
    let (mut m, mut mx, mut mz) = (0.0, 0.0, 0.0);
    let chassis = *w.chassis().position();
    for o in &w.model.owners {
        let b = &w.world.bodies[w.model.bodies[o]];
        if b.is_dynamic() {
            let local = chassis.inverse_transform_point(b.center_of_mass());
            m += b.mass();
            mx += b.mass() * local.x;
            mz += b.mass() * b.center_of_mass().z;
        }
    }
    let mut corners = std::collections::BTreeMap::new();
    for (c, o) in cfg.corners.iter().zip(&out.corners) {
        let carrier = cfg.carrier_link(c);
        let center = dampers[corners.len()]
            .bypass_span_m()
            .map_or(0.0, |(lo, hi)| 0.5 * (lo + hi));
        corners.insert(
            c.id.as_str().to_string(),
            CornerStatics {
                static_load_n: o.tire.fz_n,
                unsprung_mass_kg: subtree_mass(cfg, carrier),
                wheel_rate_n_m: crate::kinematics::wheel_rate_n_m(
                    c.spring_rate_n_m,
                    o.spring_force_n,
                    c.spring_motion_ratio,
                    c.travel_table
                        .as_ref()
                        .map_or(0.0, |t| t.spring_motion_ratio_slope(o.suspension_travel_m)),
                ),
                motion_ratio: c.motion_ratio,
                spring_motion_ratio: c.spring_motion_ratio,
                tire_vertical_stiffness_n_m: c.tire.vertical_stiffness_n_m,
                static_spring_deflection_m: o.spring_force_n / c.spring_rate_n_m,
                static_suspension_travel_m: o.suspension_travel_m,
                piston_offset_from_groove_center_mm: (o.damper_position_m - center) * 1e3,
                static_stop_force_n: o.stop_force_n,
            },
        );
    }
    let guided = cfg.is_guided();
    let ride = (!guided && corners.len() == 4).then(|| {
        // The chassis link's CoM in its own frame, against the axles in the same frame.
        let com = cfg.urdf.links[&cfg.chassis_link].com_m;
        let axle = |front: bool| {
            let v: Vec<(f64, f64)> = corners
                .iter()
                .filter(|(id, _)| id.starts_with('f') == front)
                .map(|(_, c)| {
                    let k = c.wheel_rate_n_m * c.tire_vertical_stiffness_n_m
                        / (c.wheel_rate_n_m + c.tire_vertical_stiffness_n_m);
                    (k, c.static_load_n / G - c.unsprung_mass_kg)
                })
                .collect();
            (
                v.iter().map(|x| x.0).sum::<f64>(),
                v.iter().map(|x| x.1).sum::<f64>(),
            )
        };
        let ch = &cfg.urdf.links[&cfg.chassis_link];
        let pitch_inertia = ch.inertia.y_axis.y;
        ride_modes(
            ch.mass_kg,
            pitch_inertia,
            xf - com.x,
            xf - xr,
            axle(true),
            axle(false),
        )
    });
    Ok(VehicleStatics {
        name: cfg.name.clone(),
        total_mass_kg: cfg.total_mass_kg(),
        sprung_mass_kg: cfg.urdf.links[&cfg.chassis_link].mass_kg,
        wheelbase_m: if guided { 0.0 } else { xf - xr },
        cg_behind_front_axle_m: if guided { 0.0 } else { xf - mx / m },
        cg_height_m: mz / m,
        sprung_cg_height_m: w.chassis().center_of_mass().z,
        corners,
        ride,
        sources: cfg.sources.clone(),
        load_cases: Vec::new(),
    })
}

/// The sprung mass's ride: each axle's ride frequency (its ride rate, wheel rate in
/// series with the tyre, on the sprung mass it carries) and the two modes of the rigid
/// body on both axles, bounce (heave) and pitch (Gillespie, Fundamentals of Vehicle
/// Dynamics, ch. 5, "Pitch/bounce": the 2-DOF sprung mass on front and rear ride rates).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RideModes {
    /// Front ride frequency, Hz.
    pub front_ride_hz: f64,
    /// Rear ride frequency, Hz.
    pub rear_ride_hz: f64,
    /// The mode whose centre of oscillation lies outside the wheelbase (bounce), Hz.
    pub heave_hz: f64,
    /// The mode whose centre lies between the axles (pitch), Hz.
    pub pitch_hz: f64,
    /// Centre of oscillation of the bounce mode behind the front axle, m (negative: ahead).
    pub heave_centre_behind_front_axle_m: f64,
    /// Centre of oscillation of the pitch mode behind the front axle, m.
    pub pitch_centre_behind_front_axle_m: f64,
    /// Front and rear ride rates (both corners of the axle), N/m.
    pub ride_rate_n_m: [f64; 2],
    /// Sprung pitch inertia about its CoM, kg·m².
    pub pitch_inertia_kg_m2: f64,
}

/// [`RideModes`] of a sprung mass `m` (kg) with pitch inertia `i_y` (kg·m²), its CoM `a` m
/// behind the front axle on a wheelbase `l`, over axles of (ride rate N/m, sprung mass kg)
/// `front` and `rear`. The modes solve det(K − ω²M) = 0 for the heave z and pitch θ (nose
/// up) of the CoM: K = [[k_f + k_r, k_f a − k_r b], [k_f a − k_r b, k_f a² + k_r b²]],
/// b = l − a.
pub fn ride_modes(
    m: f64,
    i_y: f64,
    a: f64,
    l: f64,
    front: (f64, f64),
    rear: (f64, f64),
) -> RideModes {
    let (kf, kr) = (front.0, rear.0);
    let b = l - a;
    let (k11, k12, k22) = (kf + kr, kf * a - kr * b, kf * a * a + kr * b * b);
    // (k11 − λm)(k22 − λI) − k12² = 0.
    let (qa, qb, qc) = (m * i_y, -(k11 * i_y + k22 * m), k11 * k22 - k12 * k12);
    let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
    let lambdas = [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)];
    // Mode shape: (k11 − λm) z + k12 θ = 0. K's coupling k_f a − k_r b is that of a
    // point x_rel ahead of the CoM moving z + θ·x_rel (θ nose up): the front z + aθ, the
    // rear z − bθ. The centre of oscillation, where that vanishes, lies x_rel = −z/θ ahead
    // of the CoM, a + z/θ behind the front axle.
    let centre = |lam: f64| {
        let (z, th) = (-k12, k11 - lam * m);
        if th.abs() < 1e-12 * k11.abs() {
            f64::INFINITY
        } else {
            a + z / th
        }
    };
    let hz = |lam: f64| lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI);
    let modes = lambdas.map(|lam| (hz(lam), centre(lam)));
    let inside = |c: f64| (0.0..=l).contains(&c);
    let (heave, pitch) = if inside(modes[0].1) && !inside(modes[1].1) {
        (modes[1], modes[0])
    } else {
        (modes[0], modes[1])
    };
    RideModes {
        front_ride_hz: (kf / front.1).sqrt() / (2.0 * std::f64::consts::PI),
        rear_ride_hz: (kr / rear.1).sqrt() / (2.0 * std::f64::consts::PI),
        heave_hz: heave.0,
        pitch_hz: pitch.0,
        heave_centre_behind_front_axle_m: heave.1,
        pitch_centre_behind_front_axle_m: pitch.1,
        ride_rate_n_m: [kf, kr],
        pitch_inertia_kg_m2: i_y,
    }
}

#[cfg(test)]
mod ride_tests {
    use super::*;

    /// Gillespie's decoupled case: with k_f a = k_r b the modes are pure heave at
    /// sqrt((k_f + k_r)/m) (centre at infinity) and pure pitch about the CoM at
    /// sqrt((k_f a² + k_r b²)/I).
    #[test]
    fn decoupled_axles_give_pure_heave_and_pitch() {
        let (m, i, l, a) = (1400.0, 2400.0, 2.7, 1.2);
        let kf = 40_000.0;
        let kr = kf * a / (l - a);
        let r = ride_modes(m, i, a, l, (kf, 700.0), (kr, 700.0));
        let tau = 2.0 * std::f64::consts::PI;
        assert!((r.heave_hz - ((kf + kr) / m).sqrt() / tau).abs() < 1e-9);
        let b = l - a;
        assert!((r.pitch_hz - ((kf * a * a + kr * b * b) / i).sqrt() / tau).abs() < 1e-9);
        assert!((r.pitch_centre_behind_front_axle_m - a).abs() < 1e-9);
        assert!((r.front_ride_hz - (kf / 700.0).sqrt() / tau).abs() < 1e-12);
    }

    /// Coupled: the two frequencies satisfy the characteristic polynomial's sum and
    /// product of roots (trace and determinant of M⁻¹K).
    #[test]
    fn coupled_modes_satisfy_the_characteristic_equation() {
        let (m, i, l, a) = (1442.0, 2487.0, 2.757, 1.30);
        let (kf, kr) = (50_000.0, 25_000.0);
        let r = ride_modes(m, i, a, l, (kf, 700.0), (kr, 700.0));
        let w = |f: f64| (2.0 * std::f64::consts::PI * f).powi(2);
        let b = l - a;
        let (k11, k12, k22) = (kf + kr, kf * a - kr * b, kf * a * a + kr * b * b);
        let trace = k11 / m + k22 / i;
        let det = (k11 * k22 - k12 * k12) / (m * i);
        assert!((w(r.heave_hz) + w(r.pitch_hz) - trace).abs() < 1e-9 * trace);
        assert!((w(r.heave_hz) * w(r.pitch_hz) - det).abs() < 1e-9 * det);
        assert!(!(0.0..=l).contains(&r.heave_centre_behind_front_axle_m));
        assert!((0.0..=l).contains(&r.pitch_centre_behind_front_axle_m));
        // The centres from the energy directly (independent of K's form): a mode that
        // rotates about a point x_c behind the front axle by θ moves the front wheel by
        // θ·x_c and the rear by −θ·(l − x_c); its frequency is the Rayleigh quotient
        // (k_f x_c² + k_r (l − x_c)²) / (m (a − x_c)² + I). Each reported centre makes
        // that quotient stationary at its own frequency.
        let rayleigh =
            |xc: f64| (kf * xc * xc + kr * (l - xc).powi(2)) / (m * (a - xc).powi(2) + i);
        for (hz, xc) in [
            (r.heave_hz, r.heave_centre_behind_front_axle_m),
            (r.pitch_hz, r.pitch_centre_behind_front_axle_m),
        ] {
            assert!(
                (rayleigh(xc) / w(hz) - 1.0).abs() < 1e-9,
                "centre {xc} m at {hz} Hz"
            );
            let h = 1e-4;
            let slope = (rayleigh(xc + h) - rayleigh(xc - h)) / (2.0 * h);
            assert!(
                slope.abs() < 1e-6 * w(hz),
                "not stationary at {xc} m: {slope}"
            );
        }
        // The stiff front end pulls the bounce centre ahead of the front axle.
        assert!(r.heave_centre_behind_front_axle_m < 0.0);
    }
}

/// Which posts move on the rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigExcitation {
    /// One corner (index into the vehicle's corners).
    Corner(usize),
    /// All posts in phase (heave).
    All,
}

/// One rig frequency: steady-state amplitude ratios to the post displacement.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RigPoint {
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Sprung-mass vertical acceleration amplitude / post amplitude, 1/s².
    pub body_accel_gain_per_s2: f64,
    /// Suspension travel amplitude / post amplitude.
    pub suspension_travel_gain: f64,
    /// Dynamic tyre load amplitude / post amplitude, N/m.
    pub tire_load_gain_n_per_m: f64,
}

/// Amplitude of the component of `x` at frequency `f` (least-squares sine fit over whole
/// cycles).
pub fn fundamental_amplitude(x: &[f64], dt_s: f64, f_hz: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let (mut a, mut b) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let t = i as f64 * dt_s;
        a += v * (w * t).cos();
        b += v * (w * t).sin();
    }
    let n = x.len() as f64;
    2.0 / n * (a * a + b * b).sqrt()
}

/// Shaker rig: sinusoidal post displacement of `amplitude_m` at each frequency; the
/// vehicle stands still on the posts. Measures the excited corner (the first for `All`).
pub fn rig(
    cfg: &VehicleConfig,
    dampers: Vec<Arc<dyn Damper>>,
    exc: RigExcitation,
    frequencies_hz: &[f64],
    amplitude_m: f64,
    dt_s: f64,
) -> Result<Vec<RigPoint>, VehicleError> {
    let road = RoadModel::flat();
    let n = cfg.corners.len();
    let k = match exc {
        RigExcitation::Corner(i) => i,
        RigExcitation::All => 0,
    };
    let mut out = Vec::new();
    for &f in frequencies_hz {
        let mut w = VehicleWorld::new(
            cfg.clone(),
            dampers.clone(),
            start_pose(cfg, &road as &dyn Road, 0.0),
            dt_s,
        );
        let hold = vec![
            CornerInputs {
                brake_torque_nm: 800.0,
                ..CornerInputs::default()
            };
            n
        ];
        let flat = vec![0.0; n];
        for _ in 0..(2.0 / dt_s) as usize {
            w.step(Ground::Posts(&flat), &hold)?;
        }
        let period = 1.0 / f;
        let settle_cycles = (3.0 * f).ceil().max(8.0);
        let measure_cycles = (3.0 * f).ceil().max(8.0);
        let steps_per_cycle = (period / dt_s).round() as usize;
        let dt = period / steps_per_cycle as f64;
        w.world.integration_parameters.dt = dt;
        let total = ((settle_cycles + measure_cycles) as usize) * steps_per_cycle;
        let start_measure = settle_cycles as usize * steps_per_cycle;
        let (mut acc, mut travel, mut load) = (Vec::new(), Vec::new(), Vec::new());
        let mut prev_v = w.chassis().linvel().z;
        let mut posts = vec![0.0; n];
        for i in 0..total {
            let t = (i + 1) as f64 * dt;
            let z = amplitude_m * (2.0 * std::f64::consts::PI * f * t).sin();
            for (j, p) in posts.iter_mut().enumerate() {
                *p = if exc == RigExcitation::All || j == k {
                    z
                } else {
                    0.0
                };
            }
            let o: Vec<CornerOutput> = w.step(Ground::Posts(&posts), &hold)?.corners;
            let v = w.chassis().linvel().z;
            if i >= start_measure {
                acc.push((v - prev_v) / dt);
                travel.push(o[k].suspension_travel_m);
                load.push(o[k].tire.fz_n);
            }
            prev_v = v;
        }
        // Samples start one step after a cycle boundary: shift the phase reference.
        let shift = |x: &[f64]| fundamental_amplitude(x, dt, f);
        out.push(RigPoint {
            frequency_hz: f,
            body_accel_gain_per_s2: shift(&acc) / amplitude_m,
            suspension_travel_gain: shift(&travel) / amplitude_m,
            tire_load_gain_n_per_m: shift(&load) / amplitude_m,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod rest_tests {
    use super::*;
    use crate::vehicle::{CornerOutput, StepOutput};

    fn quarter_car() -> (VehicleConfig, Vec<Arc<dyn Damper>>) {
        let cfg = VehicleConfig::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("vehicles/quarter_car/vehicle.toml"),
        )
        .unwrap();
        let dampers = build_dampers(&cfg, None, false).unwrap();
        (cfg, dampers)
    }

    fn settled(
        travel_m: f64,
        piston_m: f64,
        still: bool,
        stop_force_n: f64,
    ) -> super::super::Settled {
        super::super::Settled {
            last: StepOutput {
                time_s: 2.0,
                corners: vec![CornerOutput {
                    suspension_travel_m: travel_m,
                    damper_position_m: piston_m,
                    suspension_velocity_m_s: if still { 0.0 } else { 0.3 },
                    stop_force_n,
                    ..CornerOutput::default()
                }],
            },
            still,
            time_s: 2.0,
            ranges_m: vec![[
                (travel_m - 0.01, travel_m + 0.01),
                (piston_m - 0.01, piston_m + 0.01),
            ]],
        }
    }

    /// The quarter car's corner: bump stop solid at 58 mm of wheel travel, rebound stop at
    /// 58 mm, the VSA's stroke ±60 mm about the groove centre (motion ratio 0.95).
    #[test]
    fn a_rest_state_past_a_stop_or_outside_the_stroke_is_refused() {
        let (cfg, d) = quarter_car();
        let (lo, hi) = d[0].travel_range_m().unwrap();
        let mid = 0.5 * (lo + hi);
        // At design: fine, no note.
        let n = check_rest_state(&cfg, &d, &settled(0.0, mid, true, 0.0)).unwrap();
        assert!(n.moving.is_empty() && n.on_stops.is_empty());
        // On the bump stop's elastomer, clear of solid: a note, not a refusal.
        let n = check_rest_state(&cfg, &d, &settled(0.045, mid - 0.043, true, 2500.0)).unwrap();
        assert!(
            n.on_stops[0].contains("rests on its jounce bumper"),
            "{:?}",
            n.on_stops
        );
        // Past the bump stop's solid point, still inside the stroke.
        let e = check_rest_state(&cfg, &d, &settled(0.0585, mid - 0.0556, true, 2e5))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("corners.fl")
                && e.contains("past solid")
                && e.contains("spring_preload_n")
                && e.contains("-60.0 to 60.0 mm"),
            "{e}"
        );
        // Outside the stroke (a piston offset the stops let through would not, but a
        // rest state is checked whatever got it there).
        let e = check_rest_state(&cfg, &d, &settled(-0.02, hi + 0.001, true, 0.0))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("outside its stroke") && e.contains("lower spring_preload_n"),
            "{e}"
        );
        // A settle that did not come to rest, bouncing inside its travel: a note.
        let n = check_rest_state(&cfg, &d, &settled(0.0, mid, false, 0.0)).unwrap();
        assert!(
            n.moving[0].contains("did not come to rest"),
            "{:?}",
            n.moving
        );
        // One whose last 0.5 s went past the rebound stop's solid point: refused.
        let e = check_rest_state(&cfg, &d, &settled(-0.052, mid + 0.045, false, -5e3))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("did not come to rest") && e.contains("rebound stop"),
            "{e}"
        );
        // One thrown past both ends in its last 0.5 s (a wheel driven through its rebound
        // stop bounces onto its bumper too): which way the spring is off cannot be told,
        // so neither "raise" nor "lower" is advised; the side it went further past (here
        // the rebound stop, 20 mm against 1 mm) is the one reported.
        let mut thrown = settled(-0.05, mid, false, 0.0);
        thrown.ranges_m[0] = [(-0.058 - 0.020, 0.058 + 0.001), (mid - 0.05, mid + 0.05)];
        let e = check_rest_state(&cfg, &d, &thrown).unwrap_err().to_string();
        assert!(
            e.contains("thrown between its jounce bumper and its rebound stop")
                && e.contains("check spring_preload_n")
                && !e.contains("raise spring_preload_n")
                && !e.contains("lower spring_preload_n")
                && e.contains("rebound stop 20.0 mm past solid"),
            "{e}"
        );
    }
}
