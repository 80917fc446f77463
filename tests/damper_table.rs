//! The tabulated fast path against the exact solve: the deviation bound over the
//! operating range (|v| up to 2.5 m/s, every piston position, every bypass mode, oil
//! temperatures between the table's nodes, and a gas charge low enough to cavitate).

mod common;

use common::{params, vsa};
use vsasim::damper::{BypassMode, Damper, TableGrid, TabulatedVsa, VsaDamper};

/// Bound on the deviation: 0.5 % of the exact damping force (gas force removed), or
/// 0.5 N where that force is below 100 N. The floor matters only near the check valves'
/// crack (below about 2 mm/s), a speed that moves with the viscosity, so that a table
/// between two temperature nodes blends two cracks; 0.5 N is 2 % of the rod friction and a
/// tenth of a dyno load cell's resolution (about 5 N on a 10 kN cell).
fn allowed_n(exact_damping_n: f64) -> f64 {
    (0.005 * exact_damping_n.abs()).max(0.5)
}

/// Worst deviation over positions and speeds, as a fraction of the bound, between the
/// exact model at `temp_c` and the table at `temp_c`.
fn worst_ratio(exact: &VsaDamper, table: &TabulatedVsa, temp_c: f64, cavitating: &mut bool) -> f64 {
    let mut worst: f64 = 0.0;
    // Positions across the groove ends (where the open fraction changes fastest) and
    // into the gas spring's range, velocities on a fine log grid off the table's nodes.
    for ix in 0..=80 {
        let x = -0.05 + 0.1 * f64::from(ix) / 80.0 + 1.3e-5;
        for iv in 0..=300 {
            let s = 1e-4 * (2.5f64 / 1e-4).powf(f64::from(iv) / 300.0) * 1.0007;
            for v in [s, -s] {
                let e = exact.evaluate_at_temperature(x, v, temp_c);
                let t = table.evaluate_at_temperature(x, v, temp_c);
                *cavitating |= e.cavitating > 0.0;
                let dev = (t.force_n - e.force_n).abs();
                let ratio = dev / allowed_n(e.force_n - e.gas_force_n);
                worst = worst.max(ratio);
                assert!(
                    ratio <= 1.0,
                    "{:?} {temp_c} °C x = {x} v = {v}: table {}, exact {}, deviation {dev} N",
                    exact.mode(),
                    t.force_n,
                    e.force_n
                );
                assert_eq!(t.cavitating > 0.0, e.cavitating > 0.0, "x = {x} v = {v}");
                // Chamber pressures rebuilt from the table: within 0.5 % of the larger
                // chamber's gauge pressure or 2 kPa.
                for (tp, ep) in [
                    (t.rebound_chamber_pressure_pa, e.rebound_chamber_pressure_pa),
                    (
                        t.compression_chamber_pressure_pa,
                        e.compression_chamber_pressure_pa,
                    ),
                ] {
                    let scale = e
                        .rebound_chamber_pressure_pa
                        .abs()
                        .max(e.compression_chamber_pressure_pa.abs());
                    assert!(
                        (tp - ep).abs() <= (0.005 * scale).max(2e3),
                        "x = {x} v = {v}: chamber {tp} vs {ep} Pa"
                    );
                }
            }
        }
    }
    worst
}

#[test]
fn table_stays_within_half_a_percent_of_the_exact_solve() {
    for mode in [
        BypassMode::PositionSensitive,
        BypassMode::Closed,
        BypassMode::AlwaysOpen,
    ] {
        for temp in [-10.0, 20.0, 80.0] {
            let exact = vsa(mode, temp);
            let table = TabulatedVsa::new(exact.clone(), TableGrid::default());
            let w = worst_ratio(&exact, &table, temp, &mut false);
            println!("{mode:?} at {temp} °C: worst deviation {w:.3} of the bound");
        }
    }
}

#[test]
fn table_interpolates_oil_temperature_between_its_nodes() {
    // The table a thermal run builds: nodes every 5 °C from -20 to 40 °C and every 10 °C
    // up to 160 °C; checked at temperatures between the nodes.
    let exact = vsa(BypassMode::PositionSensitive, 20.0);
    let table = TabulatedVsa::new(
        exact.clone(),
        TableGrid {
            temperature_range_c: Some((-20.0, 160.0)),
            ..TableGrid::default()
        },
    );
    assert_eq!(table.temperature_range_c(), (-20.0, 160.0));
    for temp in [-15.0, 4.3, 25.0, 47.0, 85.0, 125.0, 155.0] {
        let w = worst_ratio(&exact, &table, temp, &mut false);
        println!("{temp} °C: worst deviation {w:.3} of the bound");
    }
}

#[test]
fn table_reproduces_cavitation_at_zero_gas_charge() {
    // P0 = 0 (gauge): the suction chain's drop exceeds the 101 kPa the atmosphere can
    // push, the compression chamber cavitates in fast rebound; the table must clamp as
    // the exact model does.
    let mut p = params();
    p.gas.charge_pressure_pa = 0.0;
    let exact = VsaDamper::new(p, BypassMode::Closed, 20.0);
    let table = TabulatedVsa::new(exact.clone(), TableGrid::default());
    let mut cav = false;
    let w = worst_ratio(&exact, &table, 20.0, &mut cav);
    assert!(cav, "no cavitation at P0 = 0 anywhere up to 2.5 m/s");
    println!("P0 = 0: worst deviation {w:.3} of the bound");
}

/// Issue 23: the rows a run reads first are built on another thread while the vehicle
/// settles; a table read while (or after) that thread builds them gives exactly what a
/// table that builds every row where it is read gives (both the same deterministic solve,
/// each row once: the reference is the table without the prefetch).
#[test]
fn prefetched_rows_give_the_same_forces_bit_for_bit() {
    let t0 = 20.0;
    let grid = TableGrid {
        temperature_range_c: Some((-10.0, 150.0)),
        ..TableGrid::default()
    };
    let plain = TabulatedVsa::new(vsa(BypassMode::PositionSensitive, t0), grid);
    let fetched = std::sync::Arc::new(TabulatedVsa::new(
        vsa(BypassMode::PositionSensitive, t0),
        grid,
    ));
    fetched.clone().prefetch(t0);
    for i in 0..200 {
        let x = -0.03 + 0.06 * f64::from(i) / 199.0;
        for v in [-1.2, -0.31, -0.05, -0.004, 0.003, 0.07, 0.4, 1.7] {
            for t in [t0, 23.5, 61.0] {
                let (a, b) = (
                    plain.evaluate_at_temperature(x, v, t),
                    fetched.evaluate_at_temperature(x, v, t),
                );
                assert_eq!(
                    a.force_n.to_bits(),
                    b.force_n.to_bits(),
                    "x {x}, v {v}, t {t}"
                );
            }
        }
    }
}
