//! Simulation runs: a scenario (vehicle, dampers, road, manoeuvre) stepped in time, with
//! observers that receive every sample (CSV writer, metrics, telemetry), after argmin's
//! observer pattern: the physics knows nothing of what watches it.

pub mod converge;
pub mod guard;
mod record;
pub mod report;
mod scenario;
pub mod statics;

use std::io::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::prelude::*;

pub use record::SampleRecord;
pub use report::MetricsAccumulator;
pub use scenario::{MAX_OIL_TEMP_C, Scenario, ScenarioError, SteeringSpec, apply_override};

use crate::damper::{BypassMode, Damper, DamperSpec, TableGrid, TabulatedVsa, load_damper};
use crate::driver::{
    FollowerState, PathFollower, SpeedController, SteeringProgram, preview_stanley_rad,
    pure_pursuit_rad,
};
use crate::road::{Road, RoadModel, load_road};
use crate::vehicle::{
    CornerId, CornerInputs, CornerOutput, Ground, VehicleConfig, VehicleError, VehicleWorld,
};

/// Oil temperature of the dampers in vehicle runs, °C.
pub const VEHICLE_OIL_TEMP_C: f64 = 20.0;

/// One sample of a run (after each step).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sample {
    /// Time since the start of the run (after settling), s.
    pub time_s: f64,
    /// Chassis (sprung CoM) position, world, m.
    pub position_m: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub attitude_rad: [f64; 3],
    /// Chassis velocity in the chassis frame, m/s.
    pub velocity_body_m_s: [f64; 3],
    /// Roll, pitch, yaw rates in the chassis frame, rad/s.
    pub rates_body_rad_s: [f64; 3],
    /// Chassis CoM acceleration in the chassis frame (kinematic, without gravity), m/s².
    pub accel_body_m_s2: [f64; 3],
    /// Driver-seat acceleration in the chassis frame (kinematic), m/s².
    pub seat_accel_body_m_s2: [f64; 3],
    /// Steering-wheel angle, rad.
    pub steering_wheel_rad: f64,
    /// Target speed, m/s.
    pub target_speed_m_s: f64,
    /// Lateral deviation from the path (closed loop), m.
    pub path_deviation_m: f64,
    /// Corners.
    pub corners: Vec<CornerOutput>,
}

/// Below this forward speed the sideslip is taken against it (a car at rest has no
/// sideslip to speak of), m/s.
pub const SIDESLIP_MIN_SPEED_M_S: f64 = 0.5;

impl Sample {
    /// Sideslip angle of the chassis CoM, rad: the angle of its velocity to the chassis
    /// x axis, atan(vy / vx) (ISO 8855 β, positive with the velocity to the left), taken
    /// against at least [`SIDESLIP_MIN_SPEED_M_S`].
    pub fn sideslip_rad(&self) -> f64 {
        self.velocity_body_m_s[1].atan2(self.velocity_body_m_s[0].abs().max(SIDESLIP_MIN_SPEED_M_S))
    }
}

/// Static facts of a run, given to observers first.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Scenario name.
    pub scenario: String,
    /// Damper name.
    pub damper: String,
    /// Corner ids.
    pub corners: Vec<CornerId>,
    /// Bypass span of each corner's damper (damper frame), if position sensitive, m.
    pub bypass_spans_m: Vec<Option<(f64, f64)>>,
    /// Time step, s.
    pub dt_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// The dampers are semi-active: the time series carries [`CONTROL_COLUMNS`] per corner.
    pub semi_active: bool,
}

/// Something that watches a run.
pub trait Observer {
    /// Before the first step.
    fn observe_init(
        &mut self,
        _info: &RunInfo,
        _world: &VehicleWorld,
        _road: &dyn Road,
    ) -> anyhow::Result<()> {
        Ok(())
    }
    /// After every step.
    fn observe_step(&mut self, sample: &Sample, world: &VehicleWorld) -> anyhow::Result<()>;
    /// After the last step (the road, e.g. to draw it along the driven path).
    fn observe_final(&mut self, _road: &dyn Road) -> anyhow::Result<()> {
        Ok(())
    }
}

/// Everything needed to run a scenario.
pub struct RunSetup {
    /// Scenario.
    pub scenario: Scenario,
    /// Vehicle.
    pub vehicle: VehicleConfig,
    /// Dampers per corner.
    pub dampers: Vec<Arc<dyn Damper>>,
    /// Name of the damper choice.
    pub damper_name: String,
    /// Road.
    pub road: RoadModel,
}

/// Dampers for each corner: `override_spec` for all, or each corner's own, at the
/// default oil temperature without heat. VSA dampers use the tabulated fast path unless
/// `exact`.
pub fn build_dampers(
    vehicle: &VehicleConfig,
    override_spec: Option<&DamperSpec>,
    exact: bool,
) -> Result<Vec<Arc<dyn Damper>>, VehicleError> {
    build_dampers_hot(
        vehicle,
        override_spec,
        exact,
        &crate::vehicle::DamperHeat {
            ambient_c: VEHICLE_OIL_TEMP_C,
            initial_oil_c: VEHICLE_OIL_TEMP_C,
            enabled: false,
            convection: true,
        },
    )
}

/// [`build_dampers`] for a run whose oil temperature evolves as `heat` says: the exact
/// models start at the initial oil temperature and the tables span every temperature the
/// oil can reach (from the lower of ambient and start to [`scenario::MAX_OIL_TEMP_C`]).
pub fn build_dampers_hot(
    vehicle: &VehicleConfig,
    override_spec: Option<&DamperSpec>,
    exact: bool,
    heat: &crate::vehicle::DamperHeat,
) -> Result<Vec<Arc<dyn Damper>>, VehicleError> {
    let mut cache: Vec<(DamperSpec, Arc<dyn Damper>)> = Vec::new();
    let mut out = Vec::new();
    for c in &vehicle.corners {
        let spec = override_spec.unwrap_or(&c.damper).clone();
        if let Some((_, d)) = cache.iter().find(|(s, _)| *s == spec) {
            out.push(d.clone());
            continue;
        }
        let d = build_damper(&spec, exact, heat)?;
        cache.push((spec, d.clone()));
        out.push(d);
    }
    vehicle.check_stroke(&out)?;
    Ok(out)
}

/// One damper of [`build_dampers_hot`] (without the vehicle's stroke check): a VSA as its
/// table over the temperatures `heat` can reach unless `exact`, any other damper as it is.
/// A pure function of its inputs, so that a sweep can build each variant once and share it.
pub fn build_damper(
    spec: &DamperSpec,
    exact: bool,
    heat: &crate::vehicle::DamperHeat,
) -> Result<Arc<dyn Damper>, VehicleError> {
    let t0 = heat.initial_oil_c;
    let grid = TableGrid {
        temperature_range_c: heat
            .enabled
            .then(|| (heat.ambient_c.min(t0), scenario::MAX_OIL_TEMP_C)),
        ..TableGrid::default()
    };
    Ok(match spec {
        DamperSpec::Vsa { .. } if !exact => Arc::new(TabulatedVsa::new(spec.load_vsa(t0)?, grid)),
        DamperSpec::File(p) if p.extension().is_some_and(|e| e == "toml") => {
            // Read once: its kind decides how the same text is loaded.
            let text = crate::input::read_text(p)?;
            if !exact && crate::damper::damper_file_kind(&text, p)? == "vsa" {
                let params = crate::damper::parse_vsa_params(&text, p)?;
                Arc::new(TabulatedVsa::new(
                    crate::damper::VsaDamper::new(params, BypassMode::PositionSensitive, t0),
                    grid,
                ))
            } else {
                Arc::from(crate::damper::parse_damper_file(&text, p, t0)?)
            }
        }
        DamperSpec::SemiActive { .. } => {
            let (ctl, d) = spec.load_semi_active(t0)?;
            let inner: Arc<dyn Damper> = if exact {
                Arc::new(d)
            } else {
                Arc::new(TabulatedVsa::new(d, grid))
            };
            Arc::new(crate::control::SemiActiveDamper::new(
                damper_label(spec),
                inner,
                ctl,
            ))
        }
        _ => Arc::from(load_damper(spec, t0)?),
    })
}

/// Short name of a damper spec for reports.
pub fn damper_label(spec: &DamperSpec) -> String {
    match spec {
        DamperSpec::Vsa { mode, path } => {
            let base = mode.damper_name().to_string();
            if *path == crate::damper::shipped_path(crate::damper::DEFAULT_VSA_FILE) {
                base
            } else {
                format!("{base}:{}", path.display())
            }
        }
        DamperSpec::Linear(c) => format!("linear:{c}"),
        DamperSpec::SemiActive { law, file } => match file {
            None => format!("semi_active:{law}"),
            Some(f) => format!(
                "semi_active:{law}:{}",
                f.file_stem()
                    .map(|s| s.to_string_lossy())
                    .unwrap_or_default()
            ),
        },
        DamperSpec::File(p) => p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    }
}

impl RunSetup {
    /// Load a scenario's vehicle, dampers (or `damper_override`) and road.
    pub fn load(scenario: Scenario, damper_override: Option<&str>) -> anyhow::Result<Self> {
        let vehicle = VehicleConfig::load(&scenario.vehicle)?;
        Self::with_vehicle(scenario, &vehicle, None, damper_override)
    }

    /// [`RunSetup::load`] with the scenario's vehicle (and road, if given) already loaded,
    /// so that several runs of one command (a comparison's dampers, a convergence study's
    /// steps) read each file once and share what they read. `vehicle` is the file the
    /// scenario names, before its load case (applied here).
    pub fn with_vehicle(
        scenario: Scenario,
        vehicle: &VehicleConfig,
        road: Option<&RoadModel>,
        damper_override: Option<&str>,
    ) -> anyhow::Result<Self> {
        // The road first: the part the car stands on is synthesised on another thread
        // while the dampers are built.
        let road = match road {
            Some(r) => r.clone(),
            None => load_road(&scenario.road)?,
        };
        road.prefetch(-START_REACH_M, START_REACH_M);
        let mut vehicle = vehicle.clone();
        if let Some(case) = &scenario.load_case {
            vehicle = vehicle.with_load_case(case)?;
        }
        // A damper on the command line is relative to the current directory, one named in
        // the scenario file relative to that file.
        let spec = match (damper_override, &scenario.damper) {
            (Some(s), _) => Some(s.parse::<DamperSpec>()?),
            (None, Some(s)) => Some(
                s.parse::<DamperSpec>()?
                    .relative_to(scenario.path.parent().unwrap_or(Path::new("."))),
            ),
            (None, None) => None,
        };
        let dampers = build_dampers_hot(
            &vehicle,
            spec.as_ref(),
            scenario.exact_damper,
            &scenario.damper_heat,
        )?;
        // The dampers' tables near the start temperature, on another core (with one core
        // there is nobody to hand the work to).
        if std::thread::available_parallelism().is_ok_and(|n| n.get() > 1) {
            let mut started: Vec<&Arc<dyn Damper>> = Vec::new();
            for d in &dampers {
                if !started.iter().any(|s| Arc::ptr_eq(s, d)) {
                    d.clone().prefetch(scenario.damper_heat.initial_oil_c);
                    started.push(d);
                }
            }
        }
        let damper_name = match &spec {
            Some(s) => damper_label(s),
            None => damper_label(&vehicle.corners[0].damper),
        };
        Ok(Self {
            scenario,
            vehicle,
            dampers,
            damper_name,
            road,
        })
    }
}

/// How far from the start (x = 0) a vehicle's wheels and tyre contact reach while it
/// settles, m (a long sedan's axle 1.8 m, its tandem cams 0.3 m more), for the road's
/// prefetch.
const START_REACH_M: f64 = 4.0;

/// A scenario's programs against what its vehicle can do, before anything is built: a
/// steering program needs a free vehicle with a steered corner (a guided quarter car
/// cannot steer, and would run straight and report); a speed the drive must hold needs
/// the tractive force for the tyres' rolling resistance and the drag at that speed
/// (`max_drive_torque_nm` at the driven wheels' radius), or the run would end far below
/// its program and still report.
pub fn check_program_fits_vehicle(s: &Scenario, v: &VehicleConfig) -> Result<(), VehicleError> {
    let invalid = |key: &str, value: String, reason: String| {
        VehicleError::Input(crate::input::InputError::Invalid {
            path: s.path.clone(),
            key: key.into(),
            value,
            reason,
        })
    };
    let steers = !matches!(s.steering, SteeringSpec::Open(SteeringProgram::None));
    if steers {
        let why = if v.is_guided() {
            Some("is guided along the road (a quarter car): it cannot steer")
        } else if v.corners.iter().all(|c| c.steering_joint.is_none()) {
            Some("has no steered corner (no steering_joint)")
        } else {
            None
        };
        if let Some(why) = why {
            return Err(invalid(
                "steering.kind",
                "(a [steering] program)".into(),
                format!(
                    "vehicle `{}` ({}) {why}; remove the [steering] table or run a vehicle that steers",
                    v.name,
                    v.path.display()
                ),
            ));
        }
    }
    if v.is_guided() {
        return Ok(());
    }
    // The speed the drive must hold: the program's highest, unless it coasts from (almost)
    // the start.
    let (key, held_m_s) = match s.speed {
        crate::driver::SpeedProgram::Hold { speed_kph } => ("speed.speed_kph", speed_kph / 3.6),
        crate::driver::SpeedProgram::Coast {
            speed_kph,
            release_s,
        } if release_s > 0.5 => ("speed.speed_kph", speed_kph / 3.6),
        crate::driver::SpeedProgram::Coast { .. } => return Ok(()),
        crate::driver::SpeedProgram::Ramp {
            from_kph, to_kph, ..
        } => (
            if to_kph >= from_kph {
                "speed.to_kph"
            } else {
                "speed.from_kph"
            },
            from_kph.max(to_kph) / 3.6,
        ),
    };
    if held_m_s <= 0.0 {
        return Ok(());
    }
    let m = v.total_mass_kg();
    let crr = v
        .corners
        .iter()
        .map(|c| c.tire.rolling_resistance_coefficient)
        .sum::<f64>()
        / v.corners.len() as f64;
    let rolling_n = crr * m * 9.81;
    let radius_m = v
        .corners
        .iter()
        .filter(|c| v.driven.contains(&c.id))
        .map(|c| c.tire.unloaded_radius_m)
        .fold(0.0, f64::max);
    let drive_n = if v.driven.is_empty() || radius_m <= 0.0 {
        0.0
    } else {
        v.drive_torque_limit_nm(held_m_s) / radius_m
    };
    let drag_n = v.aero.map_or(0.0, |a| a.forces(held_m_s).drag_n);
    if drive_n < rolling_n + drag_n {
        // The highest speed the drive holds: bisect drive force = resistance.
        let excess = |u: f64| {
            let d = if drive_n > 0.0 {
                v.drive_torque_limit_nm(u) / radius_m
            } else {
                0.0
            };
            d - rolling_n - v.aero.map_or(0.0, |a| a.forces(u).drag_n)
        };
        let (mut lo, mut hi) = (0.0, held_m_s);
        if excess(0.0) < 0.0 {
            hi = 0.0;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) >= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let reach = lo;
        return Err(invalid(
            key,
            format!("{:.1} km/h", held_m_s * 3.6),
            format!(
                "vehicle `{}` cannot hold this speed: its drive gives {drive_n:.0} N there (max_drive_torque_nm = {} N·m{}{}), against {rolling_n:.0} N of rolling resistance and {drag_n:.0} N of drag there; it holds at most {:.1} km/h on the level ({})",
                v.name,
                v.max_drive_torque_nm,
                if v.driven.is_empty() {
                    ", no driven_wheels".to_string()
                } else {
                    format!(" at the driven wheels' {radius_m:.3} m radius")
                },
                v.max_drive_power_w
                    .map(|p| format!(", max_drive_power_kw = {}", p * 1e-3))
                    .unwrap_or_default(),
                reach * 3.6,
                v.path.display()
            ),
        ));
    }
    Ok(())
}

/// Chassis pose for the vehicle standing at (x, y) on `road` at design ride height.
pub fn start_pose(vehicle: &VehicleConfig, road: &dyn Road, x_m: f64) -> Pose {
    let zero = vehicle.urdf.zero_poses(Pose::identity());
    let chassis = zero[&vehicle.chassis_link];
    // Height of the chassis frame above the lowest wheel centre at design, plus the tyre
    // radius less a nominal static deflection.
    let mut dz: f64 = 0.0;
    for c in &vehicle.corners {
        let wheel = zero[vehicle.carrier_link(c)];
        let static_defl = 0.06 * c.tire.unloaded_radius_m;
        dz = dz.max(
            chassis.translation.z - wheel.translation.z + c.tire.unloaded_radius_m - static_defl,
        );
    }
    let h = road.height_m(x_m, 0.0);
    if vehicle.is_guided() {
        // The guide's root carries the chassis: place the root so that the chassis is where
        // its URDF says relative to the ground (the rig stands on z = road height).
        Pose::from_translation(DVec3::new(x_m, 0.0, chassis.translation.z + h))
    } else {
        Pose::from_translation(DVec3::new(x_m, 0.0, dz + h))
    }
}

/// Chassis kinematics helper: velocity of a chassis-fixed point.
fn chassis_point_velocity(b: &RigidBody, local: DVec3) -> (DVec3, DVec3) {
    let p = *b.position() * local;
    (p, b.velocity_at_point(p))
}

/// The running simulation of a scenario.
pub struct Run {
    /// The world.
    pub world: VehicleWorld,
    program: SteeringProgram,
    follower: FollowerState,
    fishhook: crate::driver::FishhookState,
    sis: crate::driver::SlowlyIncreasingSteerState,
    /// The chassis CoM's lateral acceleration (chassis frame) after the last step, m/s².
    lateral_accel_m_s2: f64,
    controller: SpeedController,
    travel_m: f64,
    prev_vel: DVec3,
    prev_seat_vel: DVec3,
    seat_local: DVec3,
    rear_axle_x_m: f64,
    wheelbase_m: f64,
    steered: Vec<bool>,
    start_time_s: f64,
    /// Each wheel's circumferential speed after the last step, m/s.
    rim_speed_m_s: Vec<f64>,
}

/// Dynamic relaxation rate of the settle, 1/s: about critical for a sedan's body heave
/// on top of its dampers; a faster rate overdamps the body and slows the settle (1.5 s
/// against 2.7 s undamped and 2.9 s at 20 1/s for the sedan on ISO class B, minimum
/// time aside).
pub const SETTLE_RELAXATION_RATE_1_S: f64 = 10.0;

/// How a settle ended ([`settle_until_still`]).
pub struct Settled {
    /// The last step's output.
    pub last: crate::vehicle::StepOutput,
    /// Whether every wheel's travel rate stayed below the threshold for the last 0.5 s.
    pub still: bool,
    /// Settled time, s.
    pub time_s: f64,
    /// Per corner, the range of wheel travel (bump +) and of the damper's piston position
    /// over the settle's last 0.5 s, m: `[(travel min, max), (piston min, max)]`.
    pub ranges_m: Vec<[(f64, f64); 2]>,
}

/// Settle `world` at standstill on `road`, wheels unbraked, tyres on floating pads, the
/// chassis held from moving across the ground or yawing (the car stays where it was put,
/// as on a rig) and every velocity relaxed (see [`VehicleWorld::set_settle_hold`]): at
/// least `min_s`, then on until every wheel's travel rate has stayed below 0.05 mm/s for
/// 0.5 s (at most 30 s more). Returns the last step's output, whether the wheels came to
/// rest, and where they moved in the last 0.5 s (for [`statics::check_rest_state`]); the
/// hold and the pads are released.
///
/// Held, the car finds its free equilibrium at its start; unheld on an uneven road, its
/// free-rolling wheels let it roll to the bottom of the local dip and oscillate there
/// (the sedan on ISO class B took 16 s to settle, 0.1 m/s fore-aft at 3 s).
pub(crate) fn settle_until_still(
    world: &mut VehicleWorld,
    road: &dyn Road,
    min_s: f64,
) -> Result<Settled, VehicleError> {
    let dt = world.world.integration_parameters.dt;
    // A braked wheel's patch cannot move along the road, and gripping tyres resist the
    // track change: with anti-dive/anti-squat geometry or a roll centre above the ground
    // the tyres would hold the suspension off its free equilibrium (a K&C rig's floating
    // pads exist for this).
    let inputs = vec![CornerInputs::default(); world.corner_ids().len()];
    world.set_floating_pads(true);
    world.set_settle_hold(true, SETTLE_RELAXATION_RATE_1_S);
    let min_steps = (min_s / dt).round() as usize;
    let max_steps = min_steps.max(1) + (30.0 / dt).round() as usize;
    let window = ((0.5 / dt).round() as usize).max(1);
    let mut quiet = 0usize;
    let mut last = None;
    // (travel, piston) of each corner over the last `window` steps.
    let mut recent: std::collections::VecDeque<Vec<(f64, f64)>> =
        std::collections::VecDeque::with_capacity(window + 1);
    for i in 0..max_steps {
        let o = world.step(
            Ground::Road {
                road,
                travel_m: 0.0,
            },
            &inputs,
        );
        let o = match o {
            Ok(o) => o,
            Err(e) => {
                world.set_settle_hold(false, 0.0);
                world.set_floating_pads(false);
                return Err(e);
            }
        };
        let still = o
            .corners
            .iter()
            .all(|c| c.suspension_velocity_m_s.abs() < 5e-5);
        quiet = if still { quiet + 1 } else { 0 };
        recent.push_back(
            o.corners
                .iter()
                .map(|c| (c.suspension_travel_m, c.damper_position_m))
                .collect(),
        );
        if recent.len() > window {
            recent.pop_front();
        }
        last = Some(o);
        if i + 1 >= min_steps && quiet as f64 * dt >= 0.5 {
            break;
        }
    }
    world.set_settle_hold(false, 0.0);
    world.set_floating_pads(false);
    let last = last.expect("at least one settling step");
    let ranges_m = (0..last.corners.len())
        .map(|k| {
            let span = |f: fn(&(f64, f64)) -> f64| {
                recent
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                        (lo.min(f(&r[k])), hi.max(f(&r[k])))
                    })
            };
            [span(|r| r.0), span(|r| r.1)]
        })
        .collect();
    Ok(Settled {
        still: quiet as f64 * dt >= 0.5,
        time_s: last.time_s,
        last,
        ranges_m,
    })
}

/// Front and rear axle x in the chassis frame, m.
pub fn axle_positions(vehicle: &VehicleConfig) -> (f64, f64) {
    let zero = vehicle.urdf.zero_poses(Pose::identity());
    let cx = zero[&vehicle.chassis_link].translation.x;
    let xs: Vec<(bool, f64)> = vehicle
        .corners
        .iter()
        .map(|c| {
            (
                c.id.is_front(),
                zero[vehicle.carrier_link(c)].translation.x - cx,
            )
        })
        .collect();
    let avg = |front: bool| {
        let v: Vec<f64> = xs
            .iter()
            .filter(|(f, _)| *f == front)
            .map(|x| x.1)
            .collect();
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    (avg(true), avg(false))
}

impl Run {
    /// Build, settle for `settle_s` at standstill, and set off at the program's speed.
    pub fn start(setup: &RunSetup) -> Result<Self, VehicleError> {
        let s = &setup.scenario;
        let v = &setup.vehicle;
        check_program_fits_vehicle(s, v)?;
        guard::check_step_stability(v, &setup.dampers, s.dt_s)?;
        let pose = start_pose(v, &setup.road, 0.0);
        let mut world = VehicleWorld::new(v.clone(), setup.dampers.clone(), pose, s.dt_s);
        // The car settles where it was put, at its free ride height (see
        // `settle_until_still`): one that set off still bouncing would turn the
        // anti-geometry's fore-aft patch motion into a tyre-force pulse.
        let rest = settle_until_still(&mut world, &setup.road, s.settle_s)?;
        for note in statics::check_rest_state(v, &setup.dampers, &rest)?.all() {
            eprintln!("note: {} with {}: {note}", s.name, setup.damper_name);
        }
        world.set_damper_heat(s.damper_heat);
        world.set_contact_mode(s.tire_contact);
        if s.ideal_sensors {
            world.set_ideal_sensors(true);
        }
        let v0 = s.speed.target_m_s(0.0);
        if !v.is_guided() {
            world.set_forward_speed(v0);
        }
        let (xf, xr) = axle_positions(v);
        let start_time_s = world.time_s;
        let seat_local = DVec3::from_array(v.driver_seat_m);
        let b = world.chassis();
        let prev_vel = b.linvel();
        let prev_seat_vel = chassis_point_velocity(b, seat_local).1;
        let steered = v
            .corners
            .iter()
            .map(|c| c.steering_joint.is_some())
            .collect();
        Ok(Self {
            program: s.steering.resolve(v.width_m),
            follower: FollowerState::default(),
            fishhook: crate::driver::FishhookState::default(),
            sis: crate::driver::SlowlyIncreasingSteerState::default(),
            lateral_accel_m_s2: 0.0,
            controller: {
                // Feed-forward of the rolling resistance at the start speed.
                let t = &v.corners[0].tire;
                let mut c = SpeedController::for_vehicle(v.total_mass_kg(), t.unloaded_radius_m);
                if v0 > 0.0 {
                    c.preload(
                        t.rolling_resistance_coefficient
                            * v.total_mass_kg()
                            * 9.81
                            * t.unloaded_radius_m,
                    );
                }
                c
            },
            travel_m: 0.0,
            prev_vel,
            prev_seat_vel,
            seat_local,
            rear_axle_x_m: xr,
            wheelbase_m: xf - xr,
            rim_speed_m_s: vec![0.0; v.corners.len()],
            steered,
            start_time_s,
            world,
        })
    }

    /// Time since the start of the run, s.
    pub fn time_s(&self) -> f64 {
        self.world.time_s - self.start_time_s
    }

    /// Is the steering program's manoeuvre over (a slowly increasing steer past its hold)?
    /// The run ends there ([`RunEnd::ManoeuvreEnded`]).
    pub fn manoeuvre_finished(&self) -> bool {
        match &self.program {
            SteeringProgram::SlowlyIncreasingSteer(p) => p.finished(&self.sis, self.time_s()),
            _ => false,
        }
    }

    /// The slowly increasing steer's state (its ramp end), if that is the program.
    pub fn slowly_increasing_steer(&self) -> Option<&crate::driver::SlowlyIncreasingSteerState> {
        matches!(self.program, SteeringProgram::SlowlyIncreasingSteer(_)).then_some(&self.sis)
    }

    /// One step of driver + vehicle.
    pub fn step(&mut self, setup: &RunSetup) -> Result<Sample, VehicleError> {
        let dt = setup.scenario.dt_s;
        let t = self.time_s();
        let v = &setup.vehicle;
        let target = setup.scenario.speed.target_m_s(t);
        let b = self.world.chassis();
        let rot = *b.rotation();
        let heading = rot * DVec3::X;
        let speed = b.linvel().dot(heading);
        let (_, _, yaw) = self.world.attitude_rad();
        let sw = match &self.program {
            SteeringProgram::Path {
                path,
                preview_s,
                min_lookahead_m,
                follower,
            } => {
                let delta = match follower {
                    PathFollower::PurePursuit => {
                        let rear = *b.position() * DVec3::new(self.rear_axle_x_m, 0.0, 0.0);
                        pure_pursuit_rad(
                            path,
                            &mut self.follower,
                            (rear.x, rear.y),
                            yaw,
                            speed.max(1.0),
                            self.wheelbase_m,
                            *preview_s,
                            *min_lookahead_m,
                        )
                    }
                    PathFollower::Preview { gain_1_s } => {
                        let front = *b.position()
                            * DVec3::new(self.rear_axle_x_m + self.wheelbase_m, 0.0, 0.0);
                        preview_stanley_rad(
                            path,
                            &mut self.follower,
                            (front.x, front.y),
                            yaw,
                            speed.max(1.0),
                            self.wheelbase_m,
                            *preview_s,
                            *gain_1_s,
                        )
                    }
                };
                (delta * v.steering_ratio).clamp(-8.0, 8.0)
            }
            SteeringProgram::Fishhook(f) => {
                let roll_rate = (rot.inverse() * b.angvel()).x;
                f.angle_rad(&mut self.fishhook, t, roll_rate)
            }
            SteeringProgram::SlowlyIncreasingSteer(p) => {
                p.angle_rad(&mut self.sis, t, self.lateral_accel_m_s2, dt)
            }
            p => p.open_loop_rad(t).unwrap_or(0.0),
        };
        let mut inputs = vec![CornerInputs::default(); self.steered.len()];
        if !v.is_guided() {
            let torque = if setup.scenario.speed.coasting(t) {
                0.0
            } else {
                self.controller.update(target, speed, dt)
            };
            let n_driven = v.driven.len().max(1) as f64;
            let max_torque = v.drive_torque_limit_nm(speed);
            for (i, c) in v.corners.iter().enumerate() {
                if torque > 0.0 && v.driven.contains(&c.id) {
                    inputs[i].drive_torque_nm = torque.min(max_torque) / n_driven
                        * drive_limit_factor(self.rim_speed_m_s[i], target);
                } else if torque < 0.0 {
                    let share = if c.id.is_front() {
                        v.brake_front_share
                    } else {
                        1.0 - v.brake_front_share
                    };
                    inputs[i].brake_torque_nm = (-torque).min(v.max_brake_torque_nm) * share / 2.0;
                }
            }
        }
        for (i, s) in self.steered.iter().enumerate() {
            if *s {
                inputs[i].steer_rad = sw / v.steering_ratio;
            }
        }
        if v.is_guided() {
            self.travel_m += target * dt;
        }
        let out = self.world.step(
            Ground::Road {
                road: &setup.road,
                travel_m: self.travel_m,
            },
            &inputs,
        )?;
        let b = self.world.chassis();
        let rot = *b.rotation();
        let vel = b.linvel();
        let (_, seat_vel) = chassis_point_velocity(b, self.seat_local);
        let acc = (vel - self.prev_vel) / dt;
        let seat_acc = (seat_vel - self.prev_seat_vel) / dt;
        self.prev_vel = vel;
        self.prev_seat_vel = seat_vel;
        let inv = rot.inverse();
        self.lateral_accel_m_s2 = (inv * acc).y;
        let (roll, pitch, yaw) = self.world.attitude_rad();
        let mut pos = b.translation().to_array();
        pos[0] += self.travel_m;
        Ok(Sample {
            time_s: self.time_s(),
            position_m: pos,
            attitude_rad: [roll, pitch, yaw],
            velocity_body_m_s: (inv * vel).to_array(),
            rates_body_rad_s: (inv * b.angvel()).to_array(),
            accel_body_m_s2: (inv * acc).to_array(),
            seat_accel_body_m_s2: (inv * seat_acc).to_array(),
            steering_wheel_rad: sw,
            target_speed_m_s: target,
            path_deviation_m: self.follower.deviation_m,
            corners: {
                for (k, c) in out.corners.iter().enumerate() {
                    self.rim_speed_m_s[k] =
                        c.wheel_spin_rad_s * v.corners[k].tire.unloaded_radius_m;
                }
                out.corners
            },
        })
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunEnd {
    /// It ran its whole duration.
    Completed,
    /// The vehicle rolled over (a result, not an error); the run stopped there.
    Rollover {
        /// Time since the start of the run, s.
        time_s: f64,
        /// Roll angle then, °.
        roll_deg: f64,
        /// The static tipping angle it passed, °.
        tipping_angle_deg: f64,
    },
    /// The steering program's manoeuvre was over before the duration (a slowly
    /// increasing steer `hold_s` after its ramp ended); the run stopped there.
    ManoeuvreEnded {
        /// Time since the start of the run, s.
        time_s: f64,
        /// When the steering ramp ended, s.
        ramp_end_s: f64,
        /// Did the lateral acceleration end the ramp (else the angle limit)?
        by_lateral_accel: bool,
    },
}

/// The powertrain's speed limit on a driven wheel: full drive torque until the wheel's
/// circumferential speed exceeds the target speed by 20 % + 5 m/s, none 5 m/s beyond. It
/// stands in for the engine's rev limit (there is no powertrain model): without it a
/// driven wheel lifted off the ground (a fishhook, a rollover) spins up without bound under
/// the speed controller's torque, as no real car's does.
pub fn drive_limit_factor(rim_speed_m_s: f64, target_m_s: f64) -> f64 {
    let start = 1.2 * target_m_s.abs() + 5.0;
    ((start + 5.0 - rim_speed_m_s) / 5.0).clamp(0.0, 1.0)
}

/// Result of a run: the metrics accumulated at the full rate and a bounded record of the
/// samples (memory independent of the duration).
pub struct RunResult {
    /// Streaming metrics.
    pub metrics: MetricsAccumulator,
    /// Bounded, evenly thinned record of the samples.
    pub record: SampleRecord,
    /// How the run ended.
    pub end: RunEnd,
    /// Steps run (the metrics window may start later).
    pub steps_run: usize,
    /// Wall time of the stepping loop, s.
    pub wall_time_s: f64,
    /// Run info.
    pub info: RunInfo,
    /// Rapier solver iterations of the run.
    pub solver_iterations: usize,
    /// The largest joint constraint violation of the run and its joint, m.
    pub max_joint_error_m: (String, f64),
}

impl RunResult {
    /// Simulated time of the run (shorter than asked for after a rollover), s.
    pub fn metrics_duration_s(&self) -> f64 {
        self.steps_run as f64 * self.info.dt_s
    }
}

/// Height of the vehicle's centre of mass above the ground at design, m: the mass-weighted
/// height of all links above the mean contact-patch height (wheel centres less unloaded
/// radii). `None` without links of mass.
pub fn cg_height_m(vehicle: &VehicleConfig) -> Option<f64> {
    let zero = vehicle.urdf.zero_poses(Pose::identity());
    let n = vehicle.corners.len().max(1) as f64;
    let ground = vehicle
        .corners
        .iter()
        .map(|c| zero[vehicle.carrier_link(c)].translation.z - c.tire.unloaded_radius_m)
        .sum::<f64>()
        / n;
    let (mut m, mut mz) = (0.0, 0.0);
    for (name, link) in &vehicle.urdf.links {
        let p = zero[name] * link.com_m;
        m += link.mass_kg;
        mz += link.mass_kg * p.z;
    }
    (m > 0.0).then(|| (mz / m - ground).max(1e-3))
}

/// Static tipping angle of a free vehicle, rad: atan(track / (2 · CoM height)) at design,
/// from the wheel centres' spread and [`cg_height_m`]. `None` for a guided model or one
/// without left and right wheels.
pub fn tipping_angle_rad(vehicle: &VehicleConfig) -> Option<f64> {
    if vehicle.is_guided() || vehicle.corners.len() < 2 {
        return None;
    }
    let zero = vehicle.urdf.zero_poses(Pose::identity());
    let ys: Vec<f64> = vehicle
        .corners
        .iter()
        .map(|c| zero[vehicle.carrier_link(c)].translation.y)
        .collect();
    let track = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - ys.iter().cloned().fold(f64::INFINITY, f64::min);
    let h = cg_height_m(vehicle)?;
    (track > 0.0).then(|| (0.5 * track / h).atan())
}

/// Run `setup` to the end (or to a rollover), feeding `observers`; `progress` shows a bar.
/// Every step is checked for divergence ([`guard::Guard`]).
pub fn run(
    setup: &RunSetup,
    observers: &mut [&mut dyn Observer],
    progress: bool,
) -> anyhow::Result<RunResult> {
    let mut r = Run::start(setup)?;
    let n = (setup.scenario.duration_s / setup.scenario.dt_s).round() as usize;
    let info = RunInfo {
        scenario: setup.scenario.name.clone(),
        damper: setup.damper_name.clone(),
        corners: r.world.corner_ids(),
        bypass_spans_m: setup.dampers.iter().map(|d| d.bypass_span_m()).collect(),
        dt_s: setup.scenario.dt_s,
        duration_s: setup.scenario.duration_s,
        semi_active: r.world.is_semi_active(),
    };
    for o in observers.iter_mut() {
        o.observe_init(&info, &r.world, &setup.road)?;
    }
    // In simulated time (tenths of a second), with the oil temperature on a thermal run.
    let thermal = setup.dampers.iter().any(|d| d.thermal().is_some());
    let label = format!("{} / {}", setup.scenario.name, setup.damper_name);
    let bar = if progress && n >= 2000 {
        let b = indicatif::ProgressBar::new((setup.scenario.duration_s * 10.0).round() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:40}] {prefix} of simulated time ({eta} left)",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b.set_message(label.clone());
        Some(b)
    } else {
        None
    };
    let guard = guard::Guard::new(
        &setup.vehicle,
        &setup.dampers,
        setup.scenario.speed.max_m_s(),
    );
    let tipping = tipping_angle_rad(&setup.vehicle);
    let mut metrics = MetricsAccumulator::new(setup.scenario.dt_s, info.bypass_spans_m.clone());
    let mut record = SampleRecord::default();
    let mut end = RunEnd::Completed;
    let mut steps_run = 0;
    let mut max_joint_error = (String::new(), 0.0f64);
    let t0 = Instant::now();
    // The speed program followed? A free vehicle's speed off its target by more than
    // 10 % + 1 m/s for over 2 s while the program controls it (not coasting) is reported.
    let mut off_since: Option<f64> = None;
    let mut speed_missed: Option<(f64, f64, f64)> = None;
    for i in 0..n {
        steps_run += 1;
        let s = r.step(setup)?;
        if !setup.vehicle.is_guided() && !setup.scenario.speed.coasting(s.time_s) {
            let (v, target) = (s.velocity_body_m_s[0], s.target_speed_m_s);
            if (v - target).abs() > 0.1 * target.abs() + 1.0 {
                let since = *off_since.get_or_insert(s.time_s);
                if s.time_s - since > 2.0 && speed_missed.is_none() {
                    speed_missed = Some((s.time_s, v, target));
                }
            } else {
                off_since = None;
            }
        }
        let (joint, err) = guard.check(&s, &r.world)?;
        if err > max_joint_error.1 {
            max_joint_error = (joint, err);
        }
        for o in observers.iter_mut() {
            o.observe_step(&s, &r.world)?;
        }
        if s.time_s >= setup.scenario.metrics_start_s {
            metrics.push(&s);
            record.push(&s);
        }
        if let Some(b) = &bar
            && i.is_multiple_of(500)
        {
            b.set_position((s.time_s * 10.0).max(0.0) as u64);
            b.set_prefix(format!(
                "{:.1} s / {:.1} s",
                s.time_s, setup.scenario.duration_s
            ));
            if thermal {
                let hottest = s
                    .corners
                    .iter()
                    .filter_map(|c| c.damper_thermal.map(|t| t.temperature_c))
                    .fold(f64::NEG_INFINITY, f64::max);
                if hottest.is_finite() {
                    b.set_message(format!("{label} · oil {hottest:.1} °C (hottest damper)"));
                }
            }
        }
        if let Some(tip) = tipping
            && s.attitude_rad[0].abs() > tip
        {
            end = RunEnd::Rollover {
                time_s: s.time_s,
                roll_deg: s.attitude_rad[0].to_degrees(),
                tipping_angle_deg: tip.to_degrees(),
            };
            break;
        }
        if r.manoeuvre_finished() {
            let st = r.slowly_increasing_steer().copied().unwrap_or_default();
            end = RunEnd::ManoeuvreEnded {
                time_s: s.time_s,
                ramp_end_s: st.ramp_end_s.unwrap_or(s.time_s),
                by_lateral_accel: st.ended_by_lateral_accel,
            };
            break;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some((t, v, target)) = speed_missed {
        eprintln!(
            "warning: {} with {}: the speed program was not followed: at t = {t:.2} s the vehicle ran at {:.1} km/h against the program's {:.1} km/h for more than 2 s (drive or brakes at their limits, or the tyres' grip; max_drive_torque_nm = {}){}",
            setup.scenario.name,
            setup.damper_name,
            v * 3.6,
            target * 3.6,
            setup.vehicle.max_drive_torque_nm,
            setup
                .vehicle
                .max_drive_power_w
                .map(|p| format!(", max_drive_power_kw = {}", p * 1e-3))
                .unwrap_or_default()
        );
    }
    for o in observers.iter_mut() {
        o.observe_final(&setup.road)?;
    }
    Ok(RunResult {
        metrics,
        record,
        end,
        steps_run,
        wall_time_s: wall,
        info,
        solver_iterations: r.world.world.integration_parameters.num_solver_iterations,
        max_joint_error_m: max_joint_error,
    })
}

/// Steps between two samples written at `rate_hz` by a run stepping every `dt_s`: the
/// rate is honoured exactly or refused (a sample is a step's state, not an interpolation),
/// with the nearest rates the step can give.
pub fn decimation(rate_hz: f64, dt_s: f64) -> Result<usize, String> {
    let steps = 1.0 / (rate_hz * dt_s);
    let k = steps.round();
    if k >= 1.0 && (steps - k).abs() <= 1e-6 * k {
        return Ok(k as usize);
    }
    let step_rate = 1.0 / dt_s;
    let near: Vec<String> = [steps.floor(), steps.ceil()]
        .iter()
        .filter(|k| **k >= 1.0)
        .map(|k| format!("{} Hz", fmt_rate(step_rate / k)))
        .collect();
    Err(format!(
        "samples are written every whole number of steps: at the step rate {} Hz (dt_s = {} \
         ms) the nearest rates are {}; or choose a step whose rate {} Hz divides",
        fmt_rate(step_rate),
        dt_s * 1e3,
        near.join(" and "),
        fmt_rate(rate_hz)
    ))
}

fn fmt_rate(hz: f64) -> String {
    let r = (hz * 1e3).round() / 1e3;
    format!("{r}")
}

/// CSV column names of a run's time series.
pub fn columns(corners: &[CornerId]) -> Vec<String> {
    let mut c: Vec<String> = [
        "time_s",
        "x_m",
        "y_m",
        "z_m",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "vx_m_s",
        "vy_m_s",
        "vz_m_s",
        "roll_rate_deg_s",
        "pitch_rate_deg_s",
        "yaw_rate_deg_s",
        "ax_m_s2",
        "ay_m_s2",
        "az_m_s2",
        "seat_ax_m_s2",
        "seat_ay_m_s2",
        "seat_az_m_s2",
        "steering_wheel_deg",
        "target_speed_m_s",
        "path_deviation_m",
        "sideslip_deg",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for id in corners {
        for s in CORNER_COLUMNS {
            c.push(format!("{}_{s}", id.as_str()));
        }
    }
    c
}

/// Per-corner column suffixes, in the order of [`row`].
pub const CORNER_COLUMNS: [&str; 20] = [
    "suspension_travel_m",
    "damper_position_m",
    "damper_velocity_m_s",
    "damper_force_n",
    "bypass_open_fraction",
    "rebound_chamber_pressure_pa",
    "compression_chamber_pressure_pa",
    "spring_force_n",
    "tire_fx_n",
    "tire_fy_n",
    "tire_fz_n",
    "slip_ratio",
    "slip_angle_deg",
    "wheel_spin_rad_s",
    "road_height_m",
    "damper_power_w",
    "oil_temp_c",
    "damper_cavitating",
    "damper_heat_rejected_j",
    "damper_energy_dissipated_j",
];

/// Per-corner column suffixes of a semi-active run's controllers, after every
/// [`CORNER_COLUMNS`] (`<corner>_valve_command`, …), in the order of [`row_into`].
pub const CONTROL_COLUMNS: [&str; 8] = [
    "valve_command",
    "valve_open_fraction",
    "valve_area_m2",
    "demanded_force_n",
    "achieved_force_n",
    "est_body_velocity_m_s",
    "est_body_accel_m_s2",
    "est_damper_velocity_m_s",
];

/// The controllers' column names of a semi-active run, corner by corner.
pub fn control_columns(corners: &[CornerId]) -> Vec<String> {
    corners
        .iter()
        .flat_map(|id| CONTROL_COLUMNS.map(|s| format!("{}_{s}", id.as_str())))
        .collect()
}

/// One CSV row of a sample.
pub fn row(s: &Sample) -> Vec<f64> {
    let mut r = Vec::new();
    row_into(s, &mut r);
    r
}

/// [`row`] into `r` (cleared first), reusing its storage.
pub fn row_into(s: &Sample, r: &mut Vec<f64>) {
    let d = 180.0 / std::f64::consts::PI;
    r.clear();
    r.push(s.time_s);
    r.extend(s.position_m);
    r.extend(s.attitude_rad.iter().map(|a| a * d));
    r.extend(s.velocity_body_m_s);
    r.extend(s.rates_body_rad_s.iter().map(|a| a * d));
    r.extend(s.accel_body_m_s2);
    r.extend(s.seat_accel_body_m_s2);
    r.extend([
        s.steering_wheel_rad * d,
        s.target_speed_m_s,
        s.path_deviation_m,
        s.sideslip_rad() * d,
    ]);
    for c in &s.corners {
        r.extend([
            c.suspension_travel_m,
            c.damper_position_m,
            c.damper_velocity_m_s,
            c.damper.force_n,
            c.damper.bypass_open_fraction,
            c.damper.rebound_chamber_pressure_pa,
            c.damper.compression_chamber_pressure_pa,
            c.spring_force_n,
            c.tire.fx_n,
            c.tire.fy_n,
            c.tire.fz_n,
            c.tire.kappa,
            c.tire.alpha_rad * d,
            c.wheel_spin_rad_s,
            c.road_height_m,
            c.damper_power_w,
            c.damper_thermal
                .map_or(c.damper.oil_temperature_c, |t| t.temperature_c),
            c.damper.cavitating,
            c.damper_thermal.map_or(0.0, |t| t.heat_rejected_j),
            c.damper_thermal.map_or(0.0, |t| t.energy_dissipated_j),
        ]);
    }
    for c in &s.corners {
        if let Some(k) = &c.control {
            r.extend([
                k.valve_command,
                k.valve_open_fraction,
                k.valve_area_m2,
                k.demanded_force_n,
                k.achieved_force_n,
                k.est_body_velocity_m_s,
                k.est_body_accel_m_s2,
                k.est_damper_velocity_m_s,
            ]);
        }
    }
}

/// Writes the time series CSV at a decimated rate, under a temporary name until
/// [`CsvObserver::commit`] (see [`crate::output`]).
pub struct CsvObserver {
    /// Every write error names the file ([`crate::output::NamedWriter`]).
    writer: std::io::BufWriter<crate::output::NamedWriter<std::fs::File>>,
    staged: crate::output::Staged,
    every: usize,
    count: usize,
    /// The row being written (values, then text), kept between steps.
    values: Vec<f64>,
    line: Vec<u8>,
}

impl CsvObserver {
    /// Write to `path` at exactly `rate_hz`, which must divide the step rate ([`decimation`]).
    pub fn new(path: &Path, rate_hz: f64, dt_s: f64) -> anyhow::Result<Self> {
        let staged = crate::output::Staged::new(path);
        let file = std::fs::File::create(staged.tmp_path())
            .map_err(|e| crate::output::write_error(path, &e.into()))?;
        Ok(Self {
            writer: std::io::BufWriter::with_capacity(
                1 << 16,
                crate::output::NamedWriter::new(file, path),
            ),
            staged,
            every: decimation(rate_hz, dt_s)
                .map_err(|why| anyhow::anyhow!("time series at {rate_hz} Hz: {why}"))?,
            count: 0,
            values: Vec::new(),
            line: Vec::new(),
        })
    }

    /// Flush and move the finished file into place.
    pub fn commit(mut self) -> anyhow::Result<()> {
        // The writer's errors name the file already.
        self.writer.flush()?;
        let Self { writer, staged, .. } = self;
        // A rename, not an fsync: the file is complete when it appears (an interrupted
        // command leaves only the temporary), at no cost to the run.
        drop(writer.into_inner().map_err(|e| e.into_error())?);
        staged.commit()
    }
}

impl Observer for CsvObserver {
    fn observe_init(
        &mut self,
        info: &RunInfo,
        _w: &VehicleWorld,
        _r: &dyn Road,
    ) -> anyhow::Result<()> {
        // Column names are identifiers (no separators or quotes): written as they are.
        let mut cols = columns(&info.corners);
        if info.semi_active {
            cols.extend(control_columns(&info.corners));
        }
        writeln!(self.writer, "{}", cols.join(","))?;
        Ok(())
    }
    fn observe_step(&mut self, s: &Sample, _w: &VehicleWorld) -> anyhow::Result<()> {
        if self.count.is_multiple_of(self.every) {
            // Shortest round-trip text by ryu, as the csv crate writes floats, without its
            // per-field quoting scan (numbers never need quotes).
            row_into(s, &mut self.values);
            self.line.clear();
            let mut buf = ryu::Buffer::new();
            for (i, v) in self.values.iter().enumerate() {
                if i > 0 {
                    self.line.push(b',');
                }
                self.line.extend_from_slice(buf.format(*v).as_bytes());
            }
            self.line.push(b'\n');
            self.writer.write_all(&self.line)?;
        }
        self.count += 1;
        Ok(())
    }
    fn observe_final(&mut self, _road: &dyn crate::road::Road) -> anyhow::Result<()> {
        self.writer.flush()?;
        Ok(())
    }
}

/// `passive_hard`/`passive_soft`/`vsa` of the shipped file.
pub fn vsa_variant(mode: BypassMode) -> DamperSpec {
    DamperSpec::Vsa {
        path: crate::damper::shipped_path(crate::damper::DEFAULT_VSA_FILE),
        mode,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CSV writer puts column names out unquoted: none may need quoting.
    #[test]
    fn column_names_need_no_quoting() {
        let all = [CornerId::Fl, CornerId::Fr, CornerId::Rl, CornerId::Rr];
        let cols = columns(&all);
        let s = Sample {
            corners: vec![CornerOutput::default(); 4],
            ..Sample::default()
        };
        assert_eq!(cols.len(), row(&s).len(), "one value per column");
        for c in &cols {
            assert!(
                !c.is_empty() && !c.contains([',', '"', '\n', '\r']),
                "column {c:?} would need quoting"
            );
        }
    }
}
