//! The multi-body vehicle against independent references: hand statics, the analytic
//! linear 2-DOF quarter car, an independent RK4 integration of its ODE, and the linear
//! bicycle model.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rapier3d_f64::glamx::DVec3;
use vsasim::damper::{Damper, DamperSpec, Linear};
use vsasim::road::RoadModel;
use vsasim::sim::statics::{RigExcitation, rig, settle_statics};
use vsasim::sim::{RunSetup, Scenario, run, start_pose};
use vsasim::vehicle::{CornerInputs, Ground, VehicleConfig, VehicleWorld};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn vehicle(name: &str) -> VehicleConfig {
    VehicleConfig::load(&root().join(format!("vehicles/{name}/vehicle.toml"))).unwrap()
}

const G: f64 = 9.81;

#[test]
fn static_corner_loads_match_hand_statics() {
    // Hand statics: axle loads from the sprung CoM position (moments about each axle),
    // plus each corner's unsprung weight; spring force = (sprung corner load less the
    // damper's gas force (0.4 MPa × rod area) through its motion ratio) / spring motion ratio.
    let cfg = vehicle("compact_sedan");
    let s = settle_statics(&cfg, None, 3.0).unwrap();
    let (ms, l, a) = (1442.0, 2.757, 1.371);
    let gas = 0.4e6 * std::f64::consts::PI * 0.018f64.powi(2) / 4.0;
    for (id, c) in &s.corners {
        let front = id.starts_with('f');
        let sprung = ms * G * if front { (l - a) / l } else { a / l } / 2.0;
        let load = sprung + 37.0 * G;
        assert!(
            (c.static_load_n / load - 1.0).abs() < 2e-3,
            "{id}: {} N vs hand {load} N",
            c.static_load_n
        );
        let (mr, mr_s) = (c.motion_ratio, c.spring_motion_ratio);
        let k = if front { 29800.0 } else { 114_900.0 };
        let spring_deflection = (sprung - gas * mr) / mr_s / k;
        assert!(
            (c.static_spring_deflection_m - spring_deflection).abs() < 1e-3,
            "{id}: spring {} vs {spring_deflection}",
            c.static_spring_deflection_m
        );
        assert!(
            c.piston_offset_from_groove_center_mm.abs() < 1.0,
            "{id}: piston {} mm off the groove centre",
            c.piston_offset_from_groove_center_mm
        );
    }
    assert!((s.wheelbase_m - l).abs() < 1e-9);
    let qc = settle_statics(&vehicle("quarter_car"), None, 3.0).unwrap();
    assert!((qc.corners["fl"].static_load_n / ((362.5 + 37.0) * G) - 1.0).abs() < 1e-3);
}

/// Linear 2-DOF quarter car (references.md): `D(s) = ms mu s⁴ + (ms+mu) cs s³ +
/// (ms kt + (ms+mu) ks) s² + cs kt s + ks kt`; `z_s/z_r = kt (cs s + ks)/D`,
/// `(z_s − z_u)/z_r = −kt ms s²/D`.
fn analytic(f: f64, ms: f64, mu: f64, ks: f64, cs: f64, kt: f64) -> (f64, f64, f64) {
    use rustfft::num_complex::Complex;
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
    let d = s.powi(4) * (ms * mu)
        + s.powi(3) * ((ms + mu) * cs)
        + s * s * (ms * kt + (ms + mu) * ks)
        + s * (cs * kt)
        + ks * kt;
    let zs = (s * cs + ks) * kt / d;
    let travel = -(s * s) * (kt * ms) / d;
    let zu = zs - travel;
    ((s * s * zs).norm(), travel.norm(), ((zu - 1.0) * kt).norm())
}

fn linear_quarter_car() -> (VehicleConfig, Vec<Arc<dyn Damper>>) {
    let mut cfg = vehicle("quarter_car");
    cfg.corners[0].tire.vertical_damping_n_s_m = 0.0;
    let d: Arc<dyn Damper> = Arc::new(Linear {
        name: "linear".into(),
        coefficient_n_s_m: 1500.0,
    });
    (cfg, vec![d])
}

#[test]
fn quarter_car_rig_matches_the_analytic_2dof_response() {
    let (cfg, dampers) = linear_quarter_car();
    let mr: f64 = 0.95;
    let (ms, mu, ks, cs, kt) = (362.5, 37.0, 29800.0 * mr * mr, 1500.0 * mr * mr, 2.1e5);
    let freqs = [0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 11.0];
    let pts = rig(
        &cfg,
        dampers,
        RigExcitation::Corner(0),
        &freqs,
        0.002,
        0.001,
    )
    .unwrap();
    for p in &pts {
        let (acc, travel, load) = analytic(p.frequency_hz, ms, mu, ks, cs, kt);
        // 3 % up to 8 Hz; 5 % at wheel hop, where the one-step lag of the explicitly
        // applied suspension and tyre forces (1 ms against a 90 ms period) shows.
        let tol = if p.frequency_hz <= 8.0 { 0.03 } else { 0.05 };
        assert!(
            (p.body_accel_gain_per_s2 / acc - 1.0).abs() < tol,
            "{} Hz: body accel {} vs {acc}",
            p.frequency_hz,
            p.body_accel_gain_per_s2
        );
        assert!(
            (p.suspension_travel_gain / travel - 1.0).abs() < tol,
            "{} Hz: travel {} vs {travel}",
            p.frequency_hz,
            p.suspension_travel_gain
        );
        assert!(
            (p.tire_load_gain_n_per_m / load - 1.0).abs() < tol,
            "{} Hz: tyre load {} vs {load}",
            p.frequency_hz,
            p.tire_load_gain_n_per_m
        );
    }
    // The invariant point: at ω = sqrt(kt/mu) the body-acceleration gain is kt/ms
    // whatever the suspension damping.
    let f_inv = (kt / mu).sqrt() / (2.0 * std::f64::consts::PI);
    for c in [800.0, 3000.0] {
        let (cfg, _) = linear_quarter_car();
        let d: Arc<dyn Damper> = Arc::new(Linear {
            name: "l".into(),
            coefficient_n_s_m: c,
        });
        let p = rig(
            &cfg,
            vec![d],
            RigExcitation::Corner(0),
            &[f_inv],
            0.002,
            0.001,
        )
        .unwrap()[0];
        assert!(
            (p.body_accel_gain_per_s2 / (kt / ms) - 1.0).abs() < 0.04,
            "c = {c}: {} vs {}",
            p.body_accel_gain_per_s2,
            kt / ms
        );
    }
}

#[test]
fn free_decay_matches_an_rk4_integration_of_the_linear_ode() {
    let (cfg, dampers) = linear_quarter_car();
    let road = RoadModel::flat();
    let dt = 0.001;
    let mut w = VehicleWorld::new(
        cfg,
        dampers,
        start_pose(&vehicle("quarter_car"), &road, 0.0),
        dt,
    );
    let hold = [CornerInputs::default()];
    for _ in 0..4000 {
        w.step(Ground::Posts(&[0.0]), &hold).unwrap();
    }
    let zs0 = w.chassis().translation().z;
    let zu0 = w.wheel_centers()[0].z;
    // Lift the sprung mass by 20 mm, at rest, and let go.
    let h = w.chassis_handle();
    let p = w.world.bodies[h].translation() + DVec3::new(0.0, 0.0, 0.02);
    w.world.bodies[h].set_translation(p, true);
    let mr: f64 = 0.95;
    let (ms, mu, ks, cs, kt) = (362.5, 37.0, 29800.0 * mr * mr, 1500.0 * mr * mr, 2.1e5);
    let f = |y: [f64; 4]| {
        let fs = -ks * (y[0] - y[1]) - cs * (y[2] - y[3]);
        [y[2], y[3], fs / ms, (-fs - kt * y[1]) / mu]
    };
    let mut y = [0.02, 0.0, 0.0, 0.0];
    let mut worst: f64 = 0.0;
    for _ in 0..3000 {
        w.step(Ground::Posts(&[0.0]), &hold).unwrap();
        let k1 = f(y);
        let add = |a: [f64; 4], k: [f64; 4], s: f64| {
            [
                a[0] + s * k[0],
                a[1] + s * k[1],
                a[2] + s * k[2],
                a[3] + s * k[3],
            ]
        };
        let k2 = f(add(y, k1, dt / 2.0));
        let k3 = f(add(y, k2, dt / 2.0));
        let k4 = f(add(y, k3, dt));
        for i in 0..4 {
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let zs = w.chassis().translation().z - zs0;
        let zu = w.wheel_centers()[0].z - zu0;
        worst = worst.max((zs - y[0]).abs()).max((zu - y[1]).abs());
    }
    assert!(
        worst < 0.03 * 0.02,
        "largest deviation from the RK4 solution {worst} m"
    );
}

#[test]
fn low_lateral_acceleration_yaw_gain_matches_the_bicycle_model() {
    // Linear bicycle model: r/δ = (v/L) / (1 + K v²), K = (m/L²)(l_r/C_f − l_f/C_r), with
    // the axle cornering stiffnesses of the tyre at the static loads.
    let mut sc = Scenario::load(
        &root().join("scenarios/step_steer_80kph.toml"),
        &[
            "speed.speed_kph=54".into(),
            "steering.angle_deg=8".into(),
            "steering.rate_deg_s=100".into(),
            "duration_s=6".into(),
        ],
    )
    .unwrap();
    sc.csv_rate_hz = 10.0;
    let mut setup = RunSetup::load(sc, None).unwrap();
    // The bicycle model has no longitudinal forces: without drag there is no drive force
    // at the rear tyres to hold the speed (with the sedan's [aero], 100 N at 54 km/h, the
    // yaw rate is 0.9 % lower: combined slip and the drag's pitch moment).
    setup.vehicle.aero = None;
    let r = run(&setup, &mut [], false).unwrap();
    let last = r.record.samples().last().unwrap();
    let cfg = &setup.vehicle;
    let st = settle_statics(cfg, None, 2.0).unwrap();
    let tire = &cfg.corners[0].tire;
    let cf = 2.0 * tire.cornering_stiffness(st.corners["fl"].static_load_n);
    let cr = 2.0 * tire.cornering_stiffness(st.corners["rl"].static_load_n);
    let (l, lf) = (st.wheelbase_m, st.cg_behind_front_axle_m);
    let lr = l - lf;
    let m = st.total_mass_kg;
    let k = m / (l * l) * (lr / cf - lf / cr);
    let v = last.velocity_body_m_s[0];
    let delta = 8f64.to_radians() / cfg.steering_ratio;
    let expected = v / l / (1.0 + k * v * v) * delta;
    let yaw_rate = last.rates_body_rad_s[2];
    assert!(
        last.accel_body_m_s2[1].abs() < 3.0,
        "lateral acceleration {} is not small",
        last.accel_body_m_s2[1]
    );
    assert!(
        (yaw_rate / expected - 1.0).abs() < 0.10,
        "yaw rate {yaw_rate} vs bicycle model {expected} rad/s"
    );
}

#[test]
fn same_seed_same_result() {
    let load = || {
        let sc = Scenario::load(
            &root().join("scenarios/comfort_iso_b_60kph.toml"),
            &["duration_s=2".into(), "settle_s=0.5".into()],
        )
        .unwrap();
        RunSetup::load(sc, Some("passive_hard")).unwrap()
    };
    let (a, b) = (load(), load());
    let ra = run(&a, &mut [], false).unwrap();
    let rb = run(&b, &mut [], false).unwrap();
    assert_eq!(
        ra.record.samples(),
        rb.record.samples(),
        "two runs of the same scenario differ"
    );
    let _ = DamperSpec::Linear(0.0);
}

/// Regression (issue 8): runs set off with the wheels spinning at v/R0 — the unloaded
/// radius — while the loaded tyre rolls on R0 − δ/3: a 2 % slip that braked every wheel
/// with ~0.5 kN and gave 1.2 m/s² of chassis deceleration in the first 0.3 s, and a speed
/// controller starting from zero torque. Now the wheels start at the settled effective
/// rolling radius and the controller with the rolling-resistance torque.
#[test]
fn a_flat_straight_run_starts_without_a_force_pulse() {
    let sc = Scenario::load(
        &root().join("scenarios/comfort_iso_b_60kph.toml"),
        &[
            "road=../roads/flat.toml".into(),
            "duration_s=1".into(),
            "settle_s=1.0".into(),
        ],
    )
    .unwrap();
    let setup = RunSetup::load(sc, None).unwrap();
    let mut r = vsasim::sim::Run::start(&setup).unwrap();
    let (mut ax, mut fx) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        let s = r.step(&setup).unwrap();
        ax = ax.max(s.accel_body_m_s2[0].abs());
        for c in &s.corners {
            fx = fx.max(c.tire.fx_n.abs());
        }
    }
    // Rolling resistance alone is 0.01 × Fz ≈ 40–60 N per wheel.
    assert!(ax < 0.1, "start-up deceleration {ax} m/s²");
    assert!(fx < 150.0, "start-up tyre force {fx} N");
}

/// The quarter car on an ISO 8608 class C road at 60 km/h against the analytic random
/// response of the linear 2-DOF model: `σ_a² = ∫ |s² z_s/z_r|² G_d(f/V)/V df` over the
/// road's band (Wong, Theory of Ground Vehicles, ch. 7; the spectral integral of the
/// transfer function above). The wheel rides the line y = 0, midway between where a
/// two-track road had its tracks: on that road it came out ~20 % low; on the 2-D surface
/// every line has the class PSD.
#[test]
fn quarter_car_on_a_random_road_matches_the_analytic_spectral_integral() {
    let sc = Scenario::load(
        &root().join("scenarios/quarter_car_iso_c.toml"),
        &["duration_s=200".into(), "tire_contact=\"point\"".into()],
    )
    .unwrap();
    let mut setup = RunSetup::load(sc, None).unwrap();
    let (cfg, dampers) = linear_quarter_car();
    setup.vehicle = cfg;
    setup.dampers = dampers;
    let mut r = vsasim::sim::Run::start(&setup).unwrap();
    let steps = (setup.scenario.duration_s / setup.scenario.dt_s) as usize;
    let skip = steps / 20;
    let mut acc = Vec::with_capacity(steps);
    for i in 0..steps {
        let s = r.step(&setup).unwrap();
        if i >= skip {
            acc.push(s.accel_body_m_s2[2]);
        }
    }
    let mean = acc.iter().sum::<f64>() / acc.len() as f64;
    let sigma = (acc.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / acc.len() as f64).sqrt();
    let mr: f64 = 0.95;
    let (ms, mu, ks, cs, kt) = (362.5, 37.0, 29800.0 * mr * mr, 1500.0 * mr * mr, 2.1e5);
    let v = 60.0 / 3.6;
    let class = vsasim::road::Iso8608Class::C;
    // Trapezoid on a log grid over 0.01–10 cycles/m.
    let (n_lo, n_hi, k) = (0.01f64, 10.0f64, 4000);
    let mut var = 0.0;
    let mut prev: Option<(f64, f64)> = None;
    for i in 0..=k {
        let n = n_lo * (n_hi / n_lo).powf(i as f64 / k as f64);
        let f = n * v;
        let h = analytic(f, ms, mu, ks, cs, kt).0;
        let y = h * h * class.psd_m3(n) / v;
        if let Some((f0, y0)) = prev {
            var += 0.5 * (y + y0) * (f - f0);
        }
        prev = Some((f, y));
    }
    let want = var.sqrt();
    assert!(
        (sigma / want - 1.0).abs() < 0.1,
        "r.m.s. body acceleration {sigma:.3} m/s² vs the spectral integral {want:.3} m/s²"
    );
}
