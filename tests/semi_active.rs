//! The semi-active VSA against independent references: the valve's range against the
//! paper's two modes, the tabulated command axis against the exact solve, the shaker rig
//! with skyhook against Karnopp's result, the laws' filtering against Savaresi & Spelta's,
//! and passivity (a semi-active damper only dissipates) over random damper states and at
//! every step of runs.

mod common;

use std::path::PathBuf;
use std::sync::Arc;

use proptest::prelude::*;
use vsasim::damper::{BypassMode, Damper, DamperSpec, TableGrid, TabulatedVsa, VsaDamper};
use vsasim::sim::statics::{RigExcitation, rig};
use vsasim::sim::{Observer, RunSetup, Sample, Scenario, build_dampers, run};
use vsasim::vehicle::{VehicleConfig, VehicleWorld};

fn quarter_car() -> VehicleConfig {
    VehicleConfig::load(&common::root().join("vehicles/quarter_car/vehicle.toml")).unwrap()
}

fn semi_active() -> VsaDamper {
    VsaDamper::semi_active(common::params(), 20.0).unwrap()
}

fn data(rel: &str) -> String {
    common::root().join(rel).display().to_string()
}

/// Body transmissibility |z_s / z_r| of the quarter car on the rig at `freqs` (10 mm
/// post amplitude), for the damper named `name`.
fn transmissibility(name: &str, freqs: &[f64]) -> Vec<f64> {
    let cfg = quarter_car();
    let spec: DamperSpec = name.parse().unwrap();
    let dampers = build_dampers(&cfg, Some(&spec), false).unwrap();
    rig(&cfg, dampers, RigExcitation::Corner(0), freqs, 0.010, 0.001)
        .unwrap()
        .iter()
        .map(|p| p.body_accel_gain_per_s2 / (std::f64::consts::TAU * p.frequency_hz).powi(2))
        .collect()
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
}

/// The valve's range is the paper's two modes by construction (`[control_valve]` of the
/// shipped file): shut, the semi-active damper is `passive_hard` to the last bit; fully
/// open (the grooves' own section and discharge coefficient, a shorter land), within
/// 12 % of `passive_soft` over the paper's 0.05–0.8 m/s. The force falls monotonically
/// as the valve opens, in both strokes and at every temperature.
#[test]
fn the_valve_spans_passive_hard_to_passive_soft() {
    let sa = semi_active();
    let hard = common::vsa(BypassMode::Closed, 20.0);
    let soft = common::vsa(BypassMode::AlwaysOpen, 20.0);
    for v in [-0.8, -0.52, -0.3, -0.1, -0.05, 0.05, 0.1, 0.3, 0.52, 0.8] {
        let x = 0.03;
        let f_hard = hard.evaluate(x, v).force_n;
        let f0 = sa.evaluate_commanded(x, v, 20.0, 0.0).force_n;
        assert!(common::close(f0, f_hard), "v = {v}: {f0} vs {f_hard}");
        let g = |d: &dyn Damper, u: f64| {
            let s = d.evaluate_commanded(x, v, 20.0, u);
            s.force_n - s.gas_force_n
        };
        let (f1, f_soft) = (g(&sa, 1.0), g(&soft, 0.0));
        assert!(
            (f1 / f_soft - 1.0).abs() < 0.12,
            "v = {v}: open valve {f1:.0} N vs passive_soft {f_soft:.0} N"
        );
        for t in [0.0, 20.0, 80.0, 140.0] {
            let mut prev = f64::INFINITY;
            for k in 0..=20 {
                let s = sa.evaluate_commanded(x, v, t, k as f64 / 20.0);
                let f = (s.force_n - s.gas_force_n - s.friction_force_n).abs();
                assert!(f <= prev * (1.0 + 1e-9), "v = {v}, T = {t}: not monotone");
                prev = f;
            }
        }
    }
}

/// The tabulated fast path's command axis against the exact solve (its own reference):
/// within 2 % + 5 N over commands, speeds to 1.5 m/s and oil from 0 to 140 °C; and the
/// inverse map returns the command whose force was asked for (table: exactly its
/// interpolation's inverse; exact model: Brent).
#[test]
fn the_command_axis_matches_the_exact_solve_and_inverts() {
    let exact = semi_active();
    let table = TabulatedVsa::new(
        exact.clone(),
        TableGrid {
            temperature_range_c: Some((0.0, 140.0)),
            ..TableGrid::default()
        },
    );
    let mut worst: f64 = 0.0;
    for &t in &[0.0, 17.0, 55.0, 140.0] {
        for &v in &[-1.5, -0.7, -0.2, -0.03, 0.01, 0.05, 0.2, 0.52, 1.3] {
            for &u in &[0.0, 0.013, 0.05, 0.11, 0.3, 0.47, 0.8, 1.0] {
                let e = exact.evaluate_commanded(0.0, v, t, u).force_n;
                let a = table.evaluate_commanded(0.0, v, t, u).force_n;
                let err = (a - e).abs();
                worst = worst.max(err / (0.02 * e.abs() + 5.0));
                assert!(
                    err < 0.02 * e.abs() + 5.0,
                    "T {t} v {v} u {u}: table {a:.1} exact {e:.1}"
                );
                // The inverse at the table's own force.
                let s = table.evaluate_commanded(0.0, v, t, u);
                let f_h = table.lookup_commanded(0.0, u, v, t).0;
                let back = table.command_for_force_n(0.0, v, t, f_h);
                let s_back = table.evaluate_commanded(0.0, v, t, back);
                assert!(
                    (s_back.force_n - s.force_n).abs() < 1e-6 * s.force_n.abs().max(1.0),
                    "T {t} v {v} u {u}: inverse gave {back}"
                );
                let se = exact.evaluate_commanded(0.0, v, t, u);
                let fe = se.force_n - se.gas_force_n - se.friction_force_n;
                let ue = exact.command_for_force_n(0.0, v, t, fe);
                let se2 = exact.evaluate_commanded(0.0, v, t, ue);
                assert!(
                    (se2.force_n - se.force_n).abs() < 1e-6 * se.force_n.abs().max(1.0),
                    "exact inverse T {t} v {v} u {u}: {ue}"
                );
            }
        }
    }
    // Demands beyond the range are clipped: the hardest for more, the softest for less
    // or for a force along the motion.
    assert!(table.command_for_force_n(0.0, 0.3, 20.0, 1e6).abs() < 1e-15);
    assert!((table.command_for_force_n(0.0, 0.3, 20.0, -10.0) - 1.0).abs() < 1e-15);
    assert!((exact.command_for_force_n(0.0, -0.3, 20.0, 5.0) - 1.0).abs() < 1e-15);
    eprintln!("worst table error: {worst:.2} of the tolerance");
}

const RIG_HZ: [f64; 14] = [
    0.8, 1.0, 1.2, 1.4, 1.6, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0,
];

fn at(freqs: &[f64], v: &[f64], f: f64) -> f64 {
    v[freqs.iter().position(|x| (x - f).abs() < 1e-9).unwrap()]
}

/// Karnopp, Crosby & Harwood (1974): a semi-active force generator following the skyhook
/// law removes the body resonance of the quarter car. Ideal skyhook (ideal sensors, an
/// instant force generator of unlimited range, c_sky 0.72 of critical): |z_s/z_r| stays
/// within 1.1 from 0.8 to 3 Hz, where passive_soft peaks above 2.4 (and passive_hard,
/// the valve's hardest, above 1.6). The real valve (its range passive_hard…soft, 2 ms +
/// 5 ms actuator, noisy sensors and the stated estimator, 500 Hz): the peak at least 25 %
/// below passive_soft's, and isolation from 4 to 8 Hz within 10 % of passive_soft's, where
/// passive_hard transmits 1.5–2 times as much (1.95 at 4 Hz, 1.5 at 8 Hz).
#[test]
fn skyhook_on_the_rig_removes_the_body_resonance() {
    let soft = transmissibility("passive_soft", &RIG_HZ);
    let hard = transmissibility("passive_hard", &RIG_HZ);
    let ideal = transmissibility(
        &format!(
            "semi_active:skyhook:{}",
            data("vehicles/dampers/semi_active/skyhook_ideal.toml")
        ),
        &RIG_HZ,
    );
    let real = transmissibility("semi_active:skyhook", &RIG_HZ);
    let band = |v: &[f64], lo: f64, hi: f64| -> Vec<f64> {
        RIG_HZ
            .iter()
            .zip(v)
            .filter(|(f, _)| (lo..=hi).contains(*f))
            .map(|(_, t)| *t)
            .collect()
    };
    eprintln!("soft  {soft:.3?}\nhard  {hard:.3?}\nideal {ideal:.3?}\nreal  {real:.3?}");
    assert!(max(&band(&soft, 0.8, 3.0)) > 2.4 && max(&band(&hard, 0.8, 3.0)) > 1.6);
    assert!(
        max(&band(&ideal, 0.8, 3.0)) < 1.1,
        "ideal skyhook peak {:.3}",
        max(&band(&ideal, 0.8, 3.0))
    );
    let (peak_real, peak_soft) = (max(&band(&real, 0.8, 3.0)), max(&band(&soft, 0.8, 3.0)));
    assert!(
        peak_real < 0.75 * peak_soft,
        "real valve peak {peak_real:.3} vs passive_soft {peak_soft:.3}"
    );
    for f in [4.0, 5.0, 6.0, 8.0] {
        let (r, s, h) = (
            at(&RIG_HZ, &real, f),
            at(&RIG_HZ, &soft, f),
            at(&RIG_HZ, &hard, f),
        );
        assert!(
            (r / s - 1.0).abs() < 0.10,
            "{f} Hz: real {r:.3} soft {s:.3}"
        );
        assert!((1.4..2.1).contains(&(h / s)), "{f} Hz: hard/soft {}", h / s);
    }
}

/// Savaresi & Spelta (ASME JDSMC 129(4), 2007, abstract): "SH provides large benefits
/// around the body resonance; otherwise performs similarly to a passive suspension;
/// instead, ADD provides large benefits beyond the body resonance", and the mixed SH–ADD
/// combines the two. Their setting: an ideal two-state damper (c_min 300, c_max 4000
/// N·s/m here), the states known. On the rig: around the body resonance (1–1.4 Hz)
/// skyhook is the best of the three and far below the passive c_min; beyond it (2–4 Hz)
/// ADD is the best, below c_min and skyhook, while skyhook stays within 15 % of c_min
/// at 4 Hz; mixed follows skyhook at the resonance (within 10 %, well below ADD) and beats
/// skyhook beyond it. With the real valve's range (ideal measurement) skyhook's
/// resonance peak is below ADD's too.
#[test]
fn add_and_mixed_filter_as_savaresi_and_spelta_show() {
    let file = data("tests/data/semi_active/ideal_on_off_300_4000.toml");
    let sh = transmissibility(&format!("semi_active:skyhook:{file}"), &RIG_HZ);
    let add = transmissibility(&format!("semi_active:add:{file}"), &RIG_HZ);
    let mixed = transmissibility(&format!("semi_active:mixed:{file}"), &RIG_HZ);
    let cmin = transmissibility(
        &format!(
            "semi_active:constant:{}",
            data("tests/data/semi_active/ideal_constant_min.toml")
        ),
        &RIG_HZ,
    );
    eprintln!("sh    {sh:.3?}\nadd   {add:.3?}\nmixed {mixed:.3?}\ncmin  {cmin:.3?}");
    for f in [1.0, 1.2, 1.4] {
        let (s, a, m, c) = (
            at(&RIG_HZ, &sh, f),
            at(&RIG_HZ, &add, f),
            at(&RIG_HZ, &mixed, f),
            at(&RIG_HZ, &cmin, f),
        );
        assert!(s < a && s < c, "{f} Hz: SH {s:.3} ADD {a:.3} c_min {c:.3}");
        assert!(m < 1.1 * s.max(1.0) && m < 0.8 * a, "{f} Hz: mixed {m:.3}");
    }
    for f in [2.0, 2.5, 3.0, 4.0] {
        let (s, a, m, c) = (
            at(&RIG_HZ, &sh, f),
            at(&RIG_HZ, &add, f),
            at(&RIG_HZ, &mixed, f),
            at(&RIG_HZ, &cmin, f),
        );
        assert!(a < s && a < c, "{f} Hz: ADD {a:.3} SH {s:.3} c_min {c:.3}");
        assert!(m < s, "{f} Hz: mixed {m:.3} SH {s:.3}");
    }
    assert!((at(&RIG_HZ, &sh, 4.0) / at(&RIG_HZ, &cmin, 4.0) - 1.0).abs() < 0.15);
    // The resonance peaks: skyhook's at most half the passive c_min's.
    assert!(max(&sh[..5]) < 0.5 * max(&cmin[..5]));
    let valve = data("vehicles/dampers/semi_active/ideal_valve.toml");
    let sh_v = transmissibility(&format!("semi_active:skyhook:{valve}"), &RIG_HZ);
    let add_v = transmissibility(&format!("semi_active:add:{valve}"), &RIG_HZ);
    assert!(max(&sh_v[..5]) < 0.9 * max(&add_v[..5]));
}

/// Checks at every step that no damper pushes with its motion: hydraulic force (gas
/// excluded) times the velocity it was computed from is never below zero (1e-9 W of
/// rounding); and that over the run the dampers took energy out (`damper_power_w`, the
/// work over each step, may dip below zero in a step the stroke reverses in).
struct Passivity {
    steps: usize,
    worst_w: f64,
    semi_active_steps: usize,
    /// Σ damper_power_w over steps and corners (× dt: J).
    energy_j: f64,
}

impl Observer for Passivity {
    fn observe_step(&mut self, s: &Sample, _w: &VehicleWorld) -> anyhow::Result<()> {
        for c in &s.corners {
            let hydraulic = c.damper.force_n - c.damper.gas_force_n;
            self.worst_w = self.worst_w.min(hydraulic * c.damper_velocity_m_s);
            self.energy_j += c.damper_power_w;
            if c.control.is_some() {
                self.semi_active_steps += 1;
            }
        }
        self.steps += 1;
        Ok(())
    }
}

fn passivity_of(scenario: &str, damper: &str, sets: &[String]) -> Passivity {
    let sc = Scenario::load(&common::root().join(scenario), sets).unwrap();
    let setup = RunSetup::load(sc, Some(damper)).unwrap();
    let mut p = Passivity {
        steps: 0,
        worst_w: 0.0,
        semi_active_steps: 0,
        energy_j: 0.0,
    };
    run(&setup, &mut [&mut p], false).unwrap();
    p
}

/// Passivity over the comfort scenario and a handling manoeuvre with every law: a
/// semi-active damper never adds energy (Karnopp 1974's premise; `references.md`: "a
/// semi-active damper can only dissipate").
#[test]
fn semi_active_dampers_never_add_energy_in_comfort_and_handling_runs() {
    for law in ["skyhook", "groundhook", "add", "mixed", "constant"] {
        for (sc, dur) in [
            ("scenarios/comfort_iso_b_60kph.toml", "3"),
            ("scenarios/bumpy_bend_iso_c.toml", "6"),
        ] {
            let p = passivity_of(
                sc,
                &format!("semi_active:{law}"),
                &[format!("duration_s={dur}"), "settle_s=0.5".into()],
            );
            assert!(p.steps > 2000 && p.semi_active_steps == 4 * p.steps);
            assert!(p.worst_w >= -1e-9, "{law} {sc}: {} W", p.worst_w);
            assert!(p.energy_j > 0.0, "{law} {sc}: Σ power {} W", p.energy_j);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Passivity at every step of random quarter-car runs: any law, road speed, real or
    /// ideal sensors, controller rate.
    #[test]
    fn passivity_at_every_step_of_random_runs(
        law in 0usize..5,
        speed_kph in 20.0f64..90.0,
        ideal in any::<bool>(),
    ) {
        let law = vsasim::control::LAW_NAMES[law];
        let p = passivity_of(
            "scenarios/quarter_car_iso_c.toml",
            &format!("semi_active:{law}"),
            &[
                "duration_s=2".into(),
                "settle_s=0.3".into(),
                format!("speed.speed_kph={speed_kph}"),
                format!("ideal_sensors={ideal}"),
            ],
        );
        prop_assert!(p.worst_w >= -1e-9, "{} W", p.worst_w);
        prop_assert!(p.energy_j > 0.0, "Σ power {} W", p.energy_j);
    }

    /// Passivity of the damper itself over its whole input range: hydraulic force
    /// (gas excluded) times velocity ≥ 0 for any position, velocity, temperature and
    /// command, exact and tabulated.
    #[test]
    fn the_semi_active_damper_only_dissipates(
        x in -0.06f64..0.06,
        v in -3.0f64..3.0,
        t in -20.0f64..150.0,
        u in 0.0f64..1.0,
    ) {
        let d = semi_active();
        let s = d.evaluate_commanded(x, v, t, u);
        prop_assert!((s.force_n - s.gas_force_n) * v >= -1e-9);
        let table = table_20c();
        let s = table.evaluate_commanded(x, v, 20.0, u);
        prop_assert!((s.force_n - s.gas_force_n) * v >= -1e-9);
    }
}

fn table_20c() -> Arc<TabulatedVsa> {
    static T: std::sync::OnceLock<Arc<TabulatedVsa>> = std::sync::OnceLock::new();
    T.get_or_init(|| Arc::new(TabulatedVsa::new(semi_active(), TableGrid::default())))
        .clone()
}

/// Damper names: `semi_active:LAW[:FILE]` parses for every law, a misspelt law is named
/// with a suggestion, and the controller file's keys are checked (file, key, value).
#[test]
fn semi_active_names_and_files_are_validated() {
    for law in vsasim::control::LAW_NAMES {
        let s: DamperSpec = format!("semi_active:{law}").parse().unwrap();
        assert!(matches!(s, DamperSpec::SemiActive { .. }));
    }
    let e = "semi_active:skyhok"
        .parse::<DamperSpec>()
        .unwrap_err()
        .to_string();
    assert!(e.contains("did you mean `skyhook`"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let f: PathBuf = dir.path().join("bad.toml");
    std::fs::write(&f, "[actuator]\ntime_constant_ms = -1.0\n").unwrap();
    let spec: DamperSpec = format!("semi_active:add:{}", f.display()).parse().unwrap();
    let e = spec.load_semi_active(20.0).err().unwrap().to_string();
    assert!(
        e.contains("bad.toml") && e.contains("actuator.time_constant_ms") && e.contains("-1"),
        "{e}"
    );
    std::fs::write(&f, "[sensors]\nnoise = 1.0\n").unwrap();
    let e = spec.load_semi_active(20.0).err().unwrap().to_string();
    assert!(e.contains("noise"), "{e}");
}
