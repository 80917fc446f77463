//! The steady-state roll gradient of a constant-lateral-acceleration run against the hand
//! formula built from K&C quantities (roll-centre heights, roll stiffnesses of springs and
//! bars, tyre roll stiffness in series, sprung mass and its CoM height):
//!
//! φ / a_y = m_s·h′ / (K_f + K_r − m_s·g·h′),  h′ = h_s − h_roll axis at the CoM,
//!
//! (Gillespie, Fundamentals of Vehicle Dynamics, ch. 8; Milliken, RCVD ch. 18). Here for
//! the simulated sedan, whose slider corners put the roll centres on the ground; the same
//! check is the acceptance test for the hardpoint kinematics once the simulated vehicle
//! follows them.

use std::path::Path;

use vsasim::sim::report::run_metrics;
use vsasim::sim::statics::settle_statics;
use vsasim::sim::{RunSetup, Scenario, run};
use vsasim::vehicle::VehicleConfig;

mod common;
use common::root;

/// Hand roll gradient, °/(m/s²), from K&C quantities of `cfg` (`rc` roll-centre heights
/// front and rear, m; `k` roll stiffness of springs and bars per axle, N·m/rad).
fn hand_roll_gradient(
    cfg: &VehicleConfig,
    rc: (f64, f64),
    k: (f64, f64),
    track: (f64, f64),
) -> f64 {
    let st = settle_statics(cfg, None, 2.0).unwrap();
    let m_s = st.sprung_mass_kg;
    // Sprung CoM height: the chassis link's CoM above the ground at design.
    let zero = cfg.urdf.zero_poses(rapier3d_f64::prelude::Pose::identity());
    let ch = &cfg.urdf.links[&cfg.chassis_link];
    let ground = cfg
        .corners
        .iter()
        .map(|c| zero[cfg.carrier_link(c)].translation.z - c.tire.unloaded_radius_m)
        .sum::<f64>()
        / cfg.corners.len() as f64;
    let h_s = (zero[&cfg.chassis_link] * ch.com_m).z - ground;
    let a = st.cg_behind_front_axle_m / st.wheelbase_m;
    let h_ra = rc.0 + (rc.1 - rc.0) * a;
    let h = h_s - h_ra;
    let kt = cfg.corners[0].tire.vertical_stiffness_n_m;
    let series = |ks: f64, t: f64| {
        let ktyre = kt * t * t / 2.0;
        ks * ktyre / (ks + ktyre)
    };
    let kf = series(k.0, track.0);
    let kr = series(k.1, track.1);
    (m_s * h / (kf + kr - m_s * 9.81 * h)).to_degrees()
}

fn simulated_roll_gradient(scenario_dir: &Path, angle_deg: f64) -> f64 {
    let sc = Scenario::load(
        &scenario_dir.join("scenarios/step_steer_80kph.toml"),
        &[
            format!("steering.angle_deg={angle_deg}"),
            "steering.rate_deg_s=200".into(),
            "duration_s=6".into(),
        ],
    )
    .unwrap();
    let setup = RunSetup::load(sc, Some("passive_hard")).unwrap();
    let r = run(&setup, &mut [], false).unwrap();
    let m = run_metrics(&setup, &r);
    let st = &m["handling"]["step_steer"];
    let ay = st["steady_lateral_accel_m_s2"].as_f64().unwrap();
    assert!(ay.abs() > 0.5 && ay.abs() < 7.0, "steady a_y {ay}");
    let g = st["roll_gradient_deg_per_m_s2"].as_f64().unwrap().abs();
    eprintln!("steady a_y {ay:.2} m/s², roll gradient {g:.4} °/(m/s²)");
    g
}

#[test]
fn slider_model_rolls_as_the_hand_formula_with_ground_roll_centres() {
    let cfg = VehicleConfig::load(&root().join("vehicles/compact_sedan/vehicle.toml")).unwrap();
    let t = (1.500124, 1.4986);
    let k = |front: bool| {
        let (mr, ks, karb, track) = if front {
            (0.95, 29800.0, cfg.anti_roll_bar_front_n_m, t.0)
        } else {
            (0.8, 37100.0, cfg.anti_roll_bar_rear_n_m, t.1)
        };
        2.0 * ks * mr * mr * (track / 2.0) * (track / 2.0) + karb * track * track
    };
    let hand = hand_roll_gradient(&cfg, (0.0, 0.0), (k(true), k(false)), t);
    let sim = simulated_roll_gradient(&root(), 20.0);
    eprintln!("slider sedan: simulated {sim:.4}, hand {hand:.4} °/(m/s²)");
    assert!(
        (sim / hand - 1.0).abs() < 0.10,
        "simulated {sim} vs hand {hand} °/(m/s²)"
    );
}
