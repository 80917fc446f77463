//! The settled static state of a vehicle (for `vsasim vehicle info`) and the shaker rig.

use std::sync::Arc;

use serde::Serialize;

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
    /// Corners by id.
    pub corners: std::collections::BTreeMap<String, CornerStatics>,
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
    // The free equilibrium, as a K&C rig finds it: wheels unbraked and the tyres on
    // floating pads. A braked wheel's patch cannot move along the road, and gripping
    // tyres resist the track change; with anti-geometry and a roll centre above the
    // ground both held the suspension away from its free ride height.
    w.set_floating_pads(true);
    let out = super::settle_until_still(&mut w, &road, settle_s)?;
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
            },
        );
    }
    let guided = cfg.is_guided();
    Ok(VehicleStatics {
        name: cfg.name.clone(),
        total_mass_kg: cfg.total_mass_kg(),
        sprung_mass_kg: cfg.urdf.links[&cfg.chassis_link].mass_kg,
        wheelbase_m: if guided { 0.0 } else { xf - xr },
        cg_behind_front_axle_m: if guided { 0.0 } else { xf - mx / m },
        cg_height_m: mz / m,
        corners,
        sources: cfg.sources.clone(),
        load_cases: Vec::new(),
    })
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
