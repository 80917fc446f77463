//! The flow laws, the gas spring and cavitation of the VSA, each against a reference that
//! does not share the model's code: Bernoulli's bound on a jet, the laminar slit and
//! Bernoulli limits of the two-term law, continuity between the elements, the polytropic
//! gas law written out by hand, and the absolute-pressure floor.

mod common;

use common::{params, vsa};
use vsasim::damper::{
    ATMOSPHERIC_PRESSURE_PA, BypassMode, Damper, ELEMENT_NAMES, OilSpec, Restriction, VsaDamper,
};

fn idx(name: &str) -> usize {
    ELEMENT_NAMES.iter().position(|n| *n == name).unwrap()
}

/// Reference: Bernoulli. A pressure drop Δp can accelerate oil at most to √(2Δp/ρ), so
/// no restriction's mean velocity Q/A may exceed it — over the whole operating map
/// (every mode, positions across both groove ends and far outside, ±1 mm/s to ±3 m/s,
/// −20 to 140 °C).
#[test]
fn no_element_passes_more_flow_than_its_pressure_drop_can_drive() {
    let mut checked = 0usize;
    let mut worst: f64 = 0.0;
    for mode in [
        BypassMode::PositionSensitive,
        BypassMode::Closed,
        BypassMode::AlwaysOpen,
    ] {
        for temp in [-20.0, 20.0, 80.0, 140.0] {
            let d = vsa(mode, temp);
            let rho = d.oil().density_kg_m3;
            for ix in 0..=40 {
                let x = -0.04 + 0.08 * f64::from(ix) / 40.0;
                for iv in 0..=60 {
                    let s = 1e-3 * (3.0f64 / 1e-3).powf(f64::from(iv) / 60.0);
                    for v in [s, -s] {
                        let els = d.element_flows(x, v).unwrap();
                        for (k, e) in els.iter().enumerate() {
                            if e.flow_m3_s <= 0.0 {
                                continue;
                            }
                            assert!(e.area_m2 > 0.0 && e.dp_pa > 0.0, "{}", ELEMENT_NAMES[k]);
                            let u = e.flow_m3_s / e.area_m2;
                            let u_max = (2.0 * e.dp_pa / rho).sqrt();
                            worst = worst.max(u / u_max);
                            assert!(
                                u <= u_max * (1.0 + 1e-9),
                                "{mode:?} {temp} °C x {x} v {v}: {} jet {u:.1} m/s > {u_max:.1} m/s",
                                ELEMENT_NAMES[k]
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
    }
    println!("{checked} element states checked; highest u / sqrt(2 dp / rho) = {worst:.3}");
    assert!(checked > 10_000);
}

/// Reference: continuity. Flows through series elements are equal, parallel ones add
/// to the displaced volume, and parallel paths share their pressure drop.
#[test]
fn element_flows_obey_continuity_and_share_parallel_drops() {
    let d = vsa(BypassMode::PositionSensitive, 20.0);
    let p = params();
    let a_h = std::f64::consts::PI * p.piston_diameter_m.powi(2) / 4.0;
    let a_g = std::f64::consts::PI * p.rod_diameter_m.powi(2) / 4.0;
    for v in [0.02, 0.1, 0.3, 0.52, 1.0, 2.0] {
        for x in [0.0, 0.012, 0.03] {
            let e = d.element_flows(x, v).unwrap();
            let q2 = (a_h - a_g) * v;
            let rel = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-12);
            let (o, n, g, b) = (
                e[idx("rebound_orifice")],
                e[idx("rebound_notch")],
                e[idx("rebound_valve_gap")],
                e[idx("bypass")],
            );
            assert!(rel(o.flow_m3_s + b.flow_m3_s, q2), "x {x} v {v}");
            assert!(rel(n.flow_m3_s + g.flow_m3_s, o.flow_m3_s));
            if b.flow_m3_s > 0.0 {
                assert!((b.dp_pa - (o.dp_pa + n.dp_pa)).abs() <= 1e-6 * b.dp_pa);
            }
            assert!(rel(e[idx("suction_orifice")].flow_m3_s, a_g * v));
            assert!(rel(e[idx("suction_valve_gap")].flow_m3_s, a_g * v));
            // Compression: the same checks for the intake path and the base valve.
            let e = d.element_flows(x, -v).unwrap();
            let (io, ig, b) = (
                e[idx("intake_orifice")],
                e[idx("intake_valve_gap")],
                e[idx("bypass")],
            );
            assert!(rel(io.flow_m3_s + b.flow_m3_s, q2));
            assert!(rel(ig.flow_m3_s, io.flow_m3_s));
            let (co, cn, cg) = (
                e[idx("compression_orifice")],
                e[idx("compression_notch")],
                e[idx("compression_valve_gap")],
            );
            assert!(rel(co.flow_m3_s, a_g * v));
            assert!(rel(cn.flow_m3_s + cg.flow_m3_s, a_g * v));
            // The rebound-side elements carry nothing in compression.
            assert!(e[idx("rebound_orifice")].flow_m3_s <= 0.0);
        }
    }
}

/// Reference: the two limits of the two-term slit law. At small Δp it is the laminar
/// parallel-plate law Q = b h³ Δp / (12 μ L); at large Δp Bernoulli with the loss
/// coefficient, Q = b h √(2Δp / (ζ ρ)).
#[test]
fn slit_law_tends_to_the_laminar_and_the_bernoulli_limits() {
    let oil = OilSpec {
        kinematic_viscosity_40c_m2_s: 15e-6,
        kinematic_viscosity_100c_m2_s: 3.8e-6,
        density_15c_kg_m3: 860.0,
        thermal_expansion_per_k: 6.5e-4,
    }
    .at(20.0);
    let (b, h, l, zeta) = (2e-3, 0.3e-3, 1.5e-3, 1.5);
    let r = Restriction::slit(b, h, l, zeta, &oil);
    let dp = 1.0;
    let laminar = b * h.powi(3) * dp / (12.0 * oil.dynamic_viscosity_pa_s * l);
    assert!((r.flow_m3_s(dp) / laminar - 1.0).abs() < 1e-3);
    let dp = 1e12;
    let bernoulli = b * h * (2.0 * dp / (zeta * oil.density_kg_m3)).sqrt();
    assert!((r.flow_m3_s(dp) / bernoulli - 1.0).abs() < 1e-2);
    // The flow law and the drop law are inverses.
    for dp in [1e2, 1e4, 1e6, 3e6, 1e7] {
        assert!((r.pressure_drop_pa(r.flow_m3_s(dp)) / dp - 1.0).abs() < 1e-12);
    }
}

/// Reference: the polytropic gas law p V^n = const, written out here from the file's
/// values. The rod's push-out grows as it enters (bump) and falls as it leaves.
#[test]
fn gas_spring_follows_the_polytropic_law() {
    let p = params();
    let d = VsaDamper::new(p.clone(), BypassMode::Closed, 20.0);
    let a_g = std::f64::consts::PI * p.rod_diameter_m.powi(2) / 4.0;
    let g = p.gas;
    for dx in [-0.05, -0.02, 0.0, 0.03, 0.05] {
        let x = g.reference_position_m + dx;
        let vol = g.volume_m3 + a_g * dx;
        let p_abs = (g.charge_pressure_pa + ATMOSPHERIC_PRESSURE_PA)
            * (g.volume_m3 / vol).powf(g.polytropic_index);
        let push_out = (p_abs - ATMOSPHERIC_PRESSURE_PA) * a_g;
        let f = d.evaluate(x, 0.0).gas_force_n;
        assert!(
            (-f / push_out - 1.0).abs() < 1e-12,
            "dx {dx}: {f} vs {push_out}"
        );
    }
    let mid = -d.evaluate(g.reference_position_m, 0.0).gas_force_n;
    let bump = -d.evaluate(g.reference_position_m - 0.05, 0.0).gas_force_n;
    println!("push-out: {mid:.1} N at mid-stroke, {bump:.1} N 50 mm into bump");
    assert!(bump > 1.3 * mid);
    // Hot: the oil's expansion shrinks the gas and the gas heats with it (ideal gas).
    for temp in [-20.0, 20.0, 80.0, 135.0] {
        let x = g.reference_position_m - 0.02;
        let expansion = p.thermal_oil_volume_m3()
            * p.oil.thermal_expansion_per_k
            * (temp - g.charge_temperature_c);
        let vol = g.volume_m3 + a_g * (x - g.reference_position_m) - expansion;
        let p_abs = (g.charge_pressure_pa + ATMOSPHERIC_PRESSURE_PA)
            * (g.volume_m3 / vol).powf(g.polytropic_index)
            * (temp + 273.15)
            / (g.charge_temperature_c + 273.15);
        let push_out = (p_abs - ATMOSPHERIC_PRESSURE_PA) * a_g;
        let f = -d.evaluate_at_temperature(x, 0.0, temp).gas_force_n;
        println!("{temp} °C: push-out {f:.1} N");
        assert!(
            (f / push_out - 1.0).abs() < 1e-12,
            "{temp} °C: {f} vs {push_out}"
        );
    }
}

/// Reference: no liquid sustains a negative absolute pressure. With the reservoir at
/// atmospheric pressure (P0 = 0 gauge) a fast rebound stroke draws the compression
/// chamber down to the cavitation pressure: the model must hold it there and say so.
#[test]
fn zero_gas_charge_cavitates_instead_of_negative_absolute_pressure() {
    let mut p = params();
    p.gas.charge_pressure_pa = 0.0;
    let p_cav = p.cavitation_pressure_abs_pa;
    let d = VsaDamper::new(p, BypassMode::Closed, 20.0);
    let mut seen = false;
    for iv in 1..=300 {
        let v = 0.01 * f64::from(iv);
        for v in [v, -v] {
            let s = d.evaluate(0.0, v);
            assert!(s.rebound_chamber_abs_pressure_pa >= p_cav - 1e-6, "v {v}");
            assert!(
                s.compression_chamber_abs_pressure_pa >= p_cav - 1e-6,
                "v {v}"
            );
            if s.cavitating > 0.0 {
                seen = true;
                // The chamber being refilled sits at the floor.
                let floor = if v > 0.0 {
                    s.compression_chamber_abs_pressure_pa
                } else {
                    s.rebound_chamber_abs_pressure_pa
                };
                assert!((floor - p_cav).abs() < 1e-6);
            }
        }
    }
    assert!(seen, "P0 = 0 never cavitates up to 3 m/s");
    // The shipped 0.4 MPa charge does not cavitate in the dyno's range.
    let d = vsa(BypassMode::Closed, 20.0);
    for iv in 1..=150 {
        let v = 0.01 * f64::from(iv);
        assert!(d.evaluate(0.0, v).cavitating <= 0.0, "v {v}");
        assert!(d.evaluate(0.0, -v).cavitating <= 0.0, "v {v}");
    }
}

/// Warmer oil is thinner: the damping force falls monotonically from −10 to 80 °C, by
/// far less than a laminar-only valving would (the kinetic terms do not depend on μ).
#[test]
fn damping_force_falls_with_oil_temperature() {
    let f = |t: f64| {
        let d = vsa(BypassMode::Closed, t);
        let s = d.evaluate(-0.03, 0.52);
        s.force_n - s.gas_force_n
    };
    let forces: Vec<f64> = [-10.0, 20.0, 50.0, 80.0].iter().map(|&t| f(t)).collect();
    println!("hard rebound at 0.52 m/s, -10/20/50/80 °C: {forces:?}");
    assert!(forces.windows(2).all(|w| w[0] > w[1]));
    // The viscosity falls 5-fold from 20 to 80 °C. With laminar-only notches this force
    // fell 42 % (1596 → 926 N); valving whose opened valve and ports are orifice-like keeps
    // most of it (Dixon 2007, ch. 5: a few % to ~15 % over such a range).
    assert!(forces[3] > 0.8 * forces[1]);
}

/// Reference: continuity with a cavitating rebound chamber. A stiff intake valve (heavy
/// preload) starves the rebound chamber in compression: it is held at the cavitation
/// pressure, and the compression chamber's whole displaced volume A_h·|v| leaves through
/// the intake and the base valve together (the base valve carries more than the rod
/// volume). The tabulated path (which hands this case to the exact model) agrees.
#[test]
fn a_starved_rebound_chamber_sends_the_balance_through_the_base_valve() {
    let mut p = params();
    p.intake_valve.disc.preload_n = 400.0;
    p.gas.charge_pressure_pa = 0.0;
    let a_h = std::f64::consts::PI * p.piston_diameter_m.powi(2) / 4.0;
    let a_g = std::f64::consts::PI * p.rod_diameter_m.powi(2) / 4.0;
    let p_cav = p.cavitation_pressure_abs_pa;
    let d = VsaDamper::new(p, BypassMode::Closed, 20.0);
    let table = vsasim::damper::TabulatedVsa::new(d.clone(), vsasim::damper::TableGrid::default());
    let mut seen = false;
    for v in [0.05, 0.2, 0.5, 1.0, 2.0] {
        let s = d.evaluate(0.0, -v);
        if s.cavitating <= 0.0 {
            continue;
        }
        seen = true;
        assert!((s.rebound_chamber_abs_pressure_pa - p_cav).abs() < 1e-6);
        let e = d.element_flows(0.0, -v).unwrap();
        let q_i = e[idx("intake_orifice")].flow_m3_s;
        let q_b = e[idx("compression_orifice")].flow_m3_s;
        assert!(q_i < (a_h - a_g) * v);
        assert!(q_b > a_g * v);
        assert!(((q_i + q_b) / (a_h * v) - 1.0).abs() < 1e-8, "v {v}");
        let t = table.evaluate(0.0, -v);
        assert!((t.force_n - s.force_n).abs() < 1e-9 * s.force_n.abs().max(1.0));
    }
    assert!(seen, "the starved intake never cavitates");
}
