//! The VSA hydraulic model: the paper's parameters, its stated trends (section 7), and
//! physical laws the model must obey whatever its parameters (continuity, monotonicity,
//! dissipation, energy balance over a loop).

mod common;

use common::{close, params, vsa};
use proptest::prelude::*;
use vsasim::bench::{
    self, BenchMode, SineTest, fv_curve, groove_sensitivity, mode_center_m, run_cycle,
};
use vsasim::damper::{BypassMode, Damper, DamperState, ValveOpening, ValveTopology, VsaDamper};

const PI: f64 = std::f64::consts::PI;

#[test]
fn table_1_values_load_exactly() {
    let p = params();
    assert!(close(p.piston_diameter_m, 27e-3));
    assert!(close(p.rod_diameter_m, 18e-3));
    assert_eq!(p.bypass.count, 2);
    assert!(close(p.bypass.width_m, 1.5e-3));
    assert!(close(p.bypass.section_m2, 1.5e-3 * 1.0e-3));
    assert!(close(p.bypass.length_m, 40e-3));
    let holes = |n: f64, d: f64| n * PI * d * d / 4.0;
    assert!(close(p.rebound_orifice.area_m2, holes(3.0, 1.5e-3)));
    assert!(close(p.compression_orifice.area_m2, holes(4.0, 1.5e-3)));
    assert!(close(p.suction_orifice.area_m2, holes(6.0, 3e-3)));
    assert!(close(p.intake_orifice.area_m2, holes(6.0, 3e-3)));
    assert!(close(p.rebound_valve.notch_width_m, 1.0 * 2e-3));
    assert!(close(p.compression_valve.notch_width_m, 3.0 * 2e-3));
    assert!(close(p.suction_valve.disc.preload_n, 4.5));
    assert!(close(p.intake_valve.disc.preload_n, 4.0));
    let ValveOpening::Shim { plate, .. } = p.compression_valve.opening else {
        panic!("compression valve is a shim")
    };
    assert!(close(plate.plate().inner_radius_m, 3.5e-3));
    assert!(close(plate.plate().outer_radius_m, 7.25e-3));
    assert!(close(plate.plate().thickness_m, 0.217e-3));
    assert_eq!(p.topology, ValveTopology::Parallel);
}

fn hard_center(d: &dyn Damper, stroke: f64) -> f64 {
    mode_center_m(d, BenchMode::Hard, stroke).unwrap()
}

#[test]
fn hard_mode_lies_in_the_passenger_car_envelope_at_0_52_m_s() {
    let d = vsa(BypassMode::PositionSensitive, 20.0);
    let p = fv_curve(&d, hard_center(&d, 0.04), 0.04, &[0.52])[0];
    assert!(
        (1300.0..=2000.0).contains(&p.rebound_force_n),
        "rebound {p:?}"
    );
    assert!(
        (550.0..=900.0).contains(&p.compression_force_n),
        "compression {p:?}"
    );
}

#[test]
fn rebound_exceeds_compression_in_hard_mode_and_soft_is_below_hard() {
    let d = vsa(BypassMode::PositionSensitive, 20.0);
    let vs = bench::DEFAULT_VELOCITIES_M_S;
    let hard = fv_curve(&d, hard_center(&d, 0.04), 0.04, &vs);
    let soft = fv_curve(&d, 0.0, 0.03, &vs);
    for (h, s) in hard.iter().zip(&soft) {
        assert!(h.rebound_force_n > h.compression_force_n, "{h:?}");
        assert!(
            s.rebound_force_n < h.rebound_force_n,
            "soft {s:?} hard {h:?}"
        );
        assert!(
            s.compression_force_n <= h.compression_force_n + 1e-9,
            "soft {s:?} hard {h:?}"
        );
    }
    // The passive baselines bracket the VSA exactly where they should.
    let ph = vsa(BypassMode::Closed, 20.0);
    let ps = vsa(BypassMode::AlwaysOpen, 20.0);
    for v in [0.1, 0.5, -0.1, -0.5] {
        assert!(
            close(ph.force_n(0.1, v), d.force_n(0.1, v)),
            "outside the span the VSA is passive_hard"
        );
        assert!(ps.force_n(0.0, v).abs() < ph.force_n(0.0, v).abs() + 1e-9);
    }
}

/// Damping force (gas force removed) at (x, v).
fn damping(d: &VsaDamper, x: f64, v: f64) -> f64 {
    let s = d.evaluate(x, v);
    s.force_n - s.gas_force_n
}

#[test]
fn force_is_monotone_in_velocity_at_every_position() {
    for mode in [
        BypassMode::PositionSensitive,
        BypassMode::Closed,
        BypassMode::AlwaysOpen,
    ] {
        let d = vsa(mode, 20.0);
        for x in [-0.03, -0.0165, -0.0155, 0.0, 0.015, 0.0168, 0.05] {
            let mut prev = f64::NEG_INFINITY;
            for i in -1500..=1500 {
                let v = f64::from(i) * 1e-3;
                let f = damping(&d, x, v);
                assert!(
                    f >= prev,
                    "{mode:?} x = {x}: F({v}) = {f} < previous {prev}"
                );
                prev = f;
            }
        }
    }
}

/// Largest force step between neighbouring samples of `f` on `[a, b]`, and, for the
/// interval where it occurs, the step left after refining that interval 40 times by
/// bisection (a continuous function's step shrinks to nothing, a jump stays).
fn worst_step(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> (f64, f64) {
    let h = (b - a) / n as f64;
    let (mut worst, mut at) = (0.0, a);
    for i in 0..n {
        let x = a + h * i as f64;
        let s = (f(x + h) - f(x)).abs();
        if s > worst {
            worst = s;
            at = x;
        }
    }
    let (mut lo, mut hi) = (at, at + h);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) - f(lo)).abs() >= (f(hi) - f(mid)).abs() {
            hi = mid
        } else {
            lo = mid
        }
    }
    (worst, (f(hi) - f(lo)).abs())
}

#[test]
fn default_topology_is_continuous_at_valve_opening_and_groove_ends() {
    let d = vsa(BypassMode::PositionSensitive, 20.0);
    for x in [0.0, 0.1, 0.0165] {
        let (step, refined) = worst_step(|v| d.force_n(x, v), -1.0, 1.0, 20_000);
        assert!(
            step < 20.0 && refined < 1e-3,
            "x = {x}: step {step} N per 0.1 mm/s, refined {refined} N"
        );
    }
    for v in [0.05, 0.3, 0.8, -0.3, -0.8] {
        let (step, refined) = worst_step(|x| d.force_n(x, v), -0.05, 0.05, 20_000);
        assert!(
            step < 20.0 && refined < 1e-3,
            "v = {v}: step {step} N per 5 um, refined {refined} N"
        );
    }
}

#[test]
fn literal_series_topology_jumps_at_valve_opening() {
    // The paper's printed series sum (notes, point 1): the force jumps by at least the
    // crack pressure times the area the moment the valve opens.
    let mut p = params();
    p.topology = ValveTopology::SeriesLiteral;
    let d = VsaDamper::new(p, BypassMode::Closed, 20.0);
    let (_, refined) = worst_step(|v| d.force_n(0.1, v), 0.0, 0.4, 4000);
    assert!(refined > 500.0, "expected a jump, refined step {refined} N");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    /// A passive hydraulic damper can only dissipate: with the (conservative) gas force
    /// removed, force and velocity have the same sign, everywhere.
    #[test]
    fn dissipative_everywhere(x in -0.1f64..0.1, v in -2.5f64..2.5, t in -20.0f64..100.0, mode in 0usize..3) {
        let mode = [BypassMode::PositionSensitive, BypassMode::Closed, BypassMode::AlwaysOpen][mode];
        let d = vsa(mode, t);
        let s = d.evaluate(x, v);
        prop_assert!(s.force_n.is_finite());
        prop_assert!((s.force_n - s.gas_force_n) * v >= 0.0, "F = {}, gas {}, v = {}", s.force_n, s.gas_force_n, v);
        let dp = s.rebound_chamber_pressure_pa - s.compression_chamber_pressure_pa;
        prop_assert!(dp * v >= 0.0, "piston pressure drop {dp} against flow at v = {v}");
    }
}

#[test]
fn section_7_groove_diameter_trends() {
    let d = vsa(BypassMode::PositionSensitive, 20.0);
    let ds: Vec<f64> = [0.8, 1.0, 1.2, 1.4, 1.6, 1.8]
        .iter()
        .map(|x| x * 1e-3)
        .collect();
    let vs = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.52, 0.8];
    let (rows, openings) = groove_sensitivity(&d, &ds, 0.03, &vs).unwrap();
    let at = |di: usize, vi: usize| rows[di * vs.len() + vi].point;
    for (vi, v) in vs.iter().enumerate() {
        for di in 1..ds.len() {
            // 1) a larger groove lowers the damping force ...
            assert!(at(di, vi).rebound_force_n < at(di - 1, vi).rebound_force_n);
            assert!(at(di, vi).compression_force_n <= at(di - 1, vi).compression_force_n + 1e-9);
        }
        // ... and rebound more than compression.
        let drop_r = at(0, vi).rebound_force_n - at(ds.len() - 1, vi).rebound_force_n;
        let drop_c = at(0, vi).compression_force_n - at(ds.len() - 1, vi).compression_force_n;
        assert!(
            drop_r > drop_c,
            "v = {v}: rebound drop {drop_r}, compression drop {drop_c}"
        );
    }
    // 2) the effect grows with piston velocity: strictly while the rebound valve of the
    // smallest groove is still shut; beyond that the opened valve, not the groove, sets
    // the force and the absolute effect levels off (reported in docs/damper_model.md), yet
    // it stays well above its low-speed value over the paper's whole 50–800 mm/s range.
    let effect = |vi: usize| at(0, vi).rebound_force_n - at(ds.len() - 1, vi).rebound_force_n;
    let v_open = openings[0].rebound_m_s.unwrap();
    for vi in 1..vs.len() {
        if vs[vi] <= v_open {
            assert!(
                effect(vi) > effect(vi - 1),
                "effect at {} m/s not above {} m/s",
                vs[vi],
                vs[vi - 1]
            );
        }
        assert!(
            effect(vi) > 2.0 * effect(0),
            "effect at {} m/s not above twice that at {} m/s",
            vs[vi],
            vs[0]
        );
    }
    // ... a larger groove opens the rebound valve at a higher velocity, while the
    // compression valve's opening velocity hardly changes.
    for w in openings.windows(2) {
        assert!(w[1].rebound_m_s.unwrap() > w[0].rebound_m_s.unwrap());
    }
    let c0 = openings[0].compression_m_s.unwrap();
    let c1 = openings[openings.len() - 1].compression_m_s.unwrap();
    assert!(
        (c1 / c0 - 1.0).abs() < 0.02,
        "compression valve opening {c0} -> {c1} m/s"
    );
}

#[test]
fn force_stroke_loops_are_closed_smooth_and_balance_energy() {
    let d = vsa(BypassMode::PositionSensitive, 20.0);
    for (center, stroke) in [(hard_center(&d, 0.04), 0.04), (0.0, 0.03), (0.0, 0.08)] {
        let test = SineTest::for_peak_velocity(center, stroke, 0.52);
        let cycle = run_cycle(&d, &test, 4000);
        let (first, last) = (cycle[0], cycle[cycle.len() - 1]);
        assert!(
            (first.state.force_n - last.state.force_n).abs() < 1e-6,
            "loop not closed"
        );
        assert!((first.displacement_m - last.displacement_m).abs() < 1e-12);
        let range = cycle
            .iter()
            .map(|s| s.state.force_n)
            .fold(f64::NEG_INFINITY, f64::max)
            - cycle
                .iter()
                .map(|s| s.state.force_n)
                .fold(f64::INFINITY, f64::min);
        let worst = cycle
            .windows(2)
            .map(|w| (w[1].state.force_n - w[0].state.force_n).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 0.03 * range,
            "stroke {stroke}: a step of {worst} N in a loop spanning {range} N"
        );
        // Energy: the loop area ∮F dx equals ∫F·v dt (two quadratures of the same work),
        // and the gas force, being conservative, does no net work over the cycle.
        // ∮F dx by the trapezoid rule, for the force picked by `f`.
        let loop_work = |f: &dyn Fn(&DamperState) -> f64| -> f64 {
            cycle
                .windows(2)
                .map(|w| {
                    0.5 * (f(&w[0].state) + f(&w[1].state))
                        * (w[1].displacement_m - w[0].displacement_m)
                })
                .sum()
        };
        let area = loop_work(&|s| s.force_n);
        let power: f64 = cycle
            .windows(2)
            .map(|w| {
                0.5 * (w[0].state.force_n * w[0].velocity_m_s
                    + w[1].state.force_n * w[1].velocity_m_s)
                    * (w[1].time_s - w[0].time_s)
            })
            .sum();
        assert!(
            (area / power - 1.0).abs() < 5e-3,
            "loop area {area} J vs power integral {power} J"
        );
        let gas = loop_work(&|s| s.gas_force_n);
        assert!(gas.abs() < 1e-9 * area.abs());
        assert!(power > 0.0);
    }
}

#[test]
fn colder_oil_damps_harder_at_low_speed() {
    // Laminar bleed flow scales with 1/μ; viscosity rises as the oil cools (ASTM D341).
    let cold = vsa(BypassMode::Closed, -10.0);
    let hot = vsa(BypassMode::Closed, 80.0);
    for v in [0.02, 0.05, -0.02, -0.05] {
        assert!(cold.hydraulic_force_n(0.0, v).abs() > hot.hydraulic_force_n(0.0, v).abs());
    }
}

#[test]
fn spcpl_split_satisfies_both_branch_laws() {
    // Eq. 8: the valve chain and the bypass see one pressure drop, and their flows add
    // up to the piston flow (eq. 1, 21).
    let d = vsa(BypassMode::AlwaysOpen, 20.0);
    let p = d.params();
    let oil = *d.oil();
    for v in [0.05, 0.3, 0.9] {
        let s = d.evaluate(0.0, v);
        let annulus = d.piston_area_m2() - d.rod_area_m2();
        assert!((s.piston_valve_flow_m3_s + s.bypass_flow_m3_s - annulus * v).abs() < 1e-12);
        let dp_piston = s.rebound_chamber_pressure_pa - s.compression_chamber_pressure_pa;
        let dp_bypass = p
            .bypass
            .orifice(1.0)
            .pressure_drop_pa(s.bypass_flow_m3_s, &oil);
        assert!(
            (dp_bypass / dp_piston - 1.0).abs() < 1e-8,
            "v = {v}: bypass {dp_bypass} vs piston {dp_piston}"
        );
    }
}
