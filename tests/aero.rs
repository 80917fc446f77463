//! Aerodynamic drag and lift in the full vehicle against their closed forms (Hucho,
//! *Aerodynamics of Road Vehicles*; `src/aero.rs`): the coast-down deceleration that drag
//! adds, ½·ρ·Cd·A·v² over the vehicle's translating plus rotating mass, and the axle loads
//! that lift takes off, ½·ρ·C_L·A·v² per axle. Each is measured as the difference between
//! two runs that differ only in the coefficient, so rolling resistance, tyre slip and the
//! squat of the drive do not enter the comparison.

use std::path::{Path, PathBuf};

use vsasim::sim::{Run, RunSetup, Sample, Scenario};
use vsasim::vehicle::VehicleConfig;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn sedan_text() -> String {
    std::fs::read_to_string(root().join("vehicles/compact_sedan/vehicle.toml")).unwrap()
}

/// The sedan with its `[aero]` table's values replaced.
fn sedan_with(cd: f64, clf: f64, clr: f64) -> VehicleConfig {
    let text = sedan_text();
    let start = text
        .find("\n[aero]\n")
        .expect("the sedan ships an [aero] table")
        + 1;
    let end = start + text[start..].find("\n\n").unwrap();
    let aero = format!(
        "[aero]\ndrag_coefficient = {cd}\nfrontal_area_m2 = 2.2\nlift_coefficient_front = {clf}\nlift_coefficient_rear = {clr}\nair_density_kg_m3 = 1.204"
    );
    let text = format!("{}{aero}{}", &text[..start], &text[end..]);
    VehicleConfig::parse(&text, &root().join("vehicles/compact_sedan/vehicle.toml")).unwrap()
}

/// Steps of a straight run on the flat road with `speed` (a TOML `[speed]` body).
fn samples(vehicle: VehicleConfig, speed: &str, duration_s: f64) -> Vec<Sample> {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "vehicle = {:?}\nroad = {:?}\nduration_s = {duration_s}\ndt_s = 0.001\nsettle_s = 1.0\ncsv_rate_hz = 100.0\n[speed]\n{speed}\n",
            root().join("vehicles/compact_sedan/vehicle.toml"),
            root().join("roads/flat.toml"),
        ),
    )
    .unwrap();
    let s = Scenario::load(&scenario, &[]).unwrap();
    let mut setup = RunSetup::load(s, Some("linear:3000")).unwrap();
    setup.vehicle = vehicle;
    let mut r = Run::start(&setup).unwrap();
    let n = (duration_s / 0.001).round() as usize;
    (0..n).map(|_| r.step(&setup).unwrap()).collect()
}

/// The rotating wheels' inertia as mass at the rim, kg: Σ I_spin / R².
fn rotating_mass_kg(v: &VehicleConfig) -> f64 {
    v.corners
        .iter()
        .filter_map(|c| {
            let j = v
                .urdf
                .joints
                .iter()
                .find(|j| Some(&j.name) == c.wheel_joint.as_ref())?;
            let i = j.axis.dot(v.urdf.links[&j.child].inertia * j.axis);
            Some(i / c.tire.unloaded_radius_m.powi(2))
        })
        .sum()
}

/// Speed and deceleration where the run's forward speed first falls through `v_m_s`
/// (central difference over ±0.2 s).
fn decel_at(s: &[Sample], v_m_s: f64) -> (f64, f64) {
    let i = s
        .iter()
        .position(|x| x.velocity_body_m_s[0] < v_m_s)
        .expect("the coast passes the speed");
    let k = 200;
    let (a, b) = (&s[i - k], &s[i + k]);
    (
        s[i].velocity_body_m_s[0],
        -(b.velocity_body_m_s[0] - a.velocity_body_m_s[0]) / (b.time_s - a.time_s),
    )
}

#[test]
fn coast_down_deceleration_added_by_drag_is_half_rho_cd_a_v_squared_over_mass() {
    let coast = "kind = \"coast\"\nspeed_kph = 103.0\nrelease_s = 0.2";
    let (cd, area, rho) = (0.30, 2.2, 1.204);
    let with = sedan_with(cd, 0.0, 0.0);
    let mass = with.total_mass_kg() + rotating_mass_kg(&with);
    let a_drag = samples(with, coast, 6.0);
    let a_none = samples(sedan_with(0.1, 0.0, 0.0), coast, 6.0);
    // At 100 km/h: the difference of the two runs' decelerations against (Cd − 0.1)·½ρAv²/m.
    let v = 100.0 / 3.6;
    let (v1, d1) = decel_at(&a_drag, v);
    let (v0, d0) = decel_at(&a_none, v);
    let closed = |c: f64, v: f64| 0.5 * rho * c * area * v * v / mass;
    let want = closed(cd, v1) - closed(0.1, v0);
    let got = d1 - d0;
    assert!(
        (got / want - 1.0).abs() < 0.05,
        "drag deceleration {got:.4} m/s² against the closed form {want:.4} m/s² (v = {v1:.2} / {v0:.2} m/s, m = {mass:.1} kg)"
    );
    // And the whole deceleration against drag plus the tyres' rolling resistance
    // (Crr·m·g, the coefficient of the shipped tyres): at least that, and the rest (the
    // wheel bearings' URDF <dynamics>, the static toe's scrub) a small part of it.
    let crr = sedan_with(cd, 0.0, 0.0).corners[0]
        .tire
        .rolling_resistance_coefficient;
    let m = sedan_with(cd, 0.0, 0.0).total_mass_kg();
    let total = closed(cd, v1) + crr * m * 9.81 / mass;
    assert!(
        d1 > total && d1 < 1.2 * total,
        "coast-down {d1:.4} m/s² against drag + rolling resistance {total:.4} m/s²"
    );
}

#[test]
fn axle_lift_takes_half_rho_cl_a_v_squared_off_each_axle() {
    let hold = "kind = \"hold\"\nspeed_kph = 160.0";
    let (clf, clr, area, rho) = (0.30, 0.15, 2.2, 1.204);
    let lifted = samples(sedan_with(0.26, clf, clr), hold, 4.0);
    let plain = samples(sedan_with(0.26, 0.0, 0.0), hold, 4.0);
    let window = |s: &[Sample], front: bool| {
        let w: Vec<&Sample> = s.iter().filter(|x| x.time_s >= 2.0).collect();
        let fz: f64 = w
            .iter()
            .map(|x| {
                x.corners
                    .iter()
                    .take(4)
                    .enumerate()
                    .filter(|(k, _)| (*k < 2) == front)
                    .map(|(_, c)| c.tire.fz_n)
                    .sum::<f64>()
            })
            .sum::<f64>()
            / w.len() as f64;
        let q = w
            .iter()
            .map(|x| 0.5 * rho * x.velocity_body_m_s[0].powi(2))
            .sum::<f64>()
            / w.len() as f64;
        (fz, q)
    };
    for (front, cl) in [(true, clf), (false, clr)] {
        let (fz_l, q) = window(&lifted, front);
        let (fz_p, _) = window(&plain, front);
        let want = q * cl * area;
        let got = fz_p - fz_l;
        assert!(
            (got / want - 1.0).abs() < 0.05,
            "{} axle: lift took {got:.1} N off against the closed form {want:.1} N",
            if front { "front" } else { "rear" }
        );
    }
}

#[test]
fn the_sedan_cannot_hold_400_kph_against_drag() {
    // With drag and its 141 kW at the wheels it holds about 260 km/h: a program asking 400 km/h
    // is refused up front, naming the speed it can reach.
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("fast.toml");
    std::fs::write(
        &scenario,
        format!(
            "vehicle = {:?}\nroad = {:?}\nduration_s = 2.0\n[speed]\nkind = \"hold\"\nspeed_kph = 400.0\n",
            root().join("vehicles/compact_sedan/vehicle.toml"),
            root().join("roads/flat.toml"),
        ),
    )
    .unwrap();
    let s = Scenario::load(&scenario, &[]).unwrap();
    let setup = RunSetup::load(s, Some("linear:3000")).unwrap();
    let e = Run::start(&setup).err().expect("refused").to_string();
    assert!(e.contains("speed.speed_kph") && e.contains("km/h"), "{e}");
}
