//! The dampers' thermal state in vehicle runs, against conservation of energy: with
//! convection off, the heat stored in oil and tubes, C·ΔT, equals the work the damper
//! absorbed, each step's force times its displacement from the time series, less the gas spring's (conservative) work,
//! written out here from the polytropic law. With convection on, the heat the model
//! books as rejected equals Newton cooling integrated from its own temperature history.

mod common;

use common::{json_file, ok, params};
use vsasim::damper::ATMOSPHERIC_PRESSURE_PA;

fn csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn adiabatic_damper_stores_the_work_it_absorbs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    ok(&[
        "run",
        "scenarios/quarter_car_iso_c.toml",
        "--set",
        "damper_convection=false",
        "--set",
        "dt_s=0.001",
        "--set",
        "csv_rate_hz=1000",
        "--set",
        "duration_s=20",
        "--out",
        out,
    ]);
    let (h, rows) = csv(&dir.path().join("timeseries.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (f, x, temp) = (
        col("fl_damper_force_n"),
        col("fl_damper_position_m"),
        col("fl_oil_temp_c"),
    );
    // Work absorbed: each step's force over the displacement it was held for (the CSV
    // holds every step at 1 kHz), which is what the integrator took out of the motion.
    let work: f64 = rows.windows(2).map(|w| w[0][f] * (w[1][x] - w[0][x])).sum();
    // The gas spring's work, from the polytropic law: ∫ F_gas dx = −∫ p_gauge A_g dx.
    let p = params();
    let a_g = std::f64::consts::PI * p.rod_diameter_m.powi(2) / 4.0;
    let g = p.gas;
    // The gas also heats with the oil and is shrunk by its expansion (ideal gas).
    let p_gauge = |x: f64, temp: f64| {
        let vol = g.volume_m3 + a_g * (x - g.reference_position_m)
            - p.thermal_oil_volume_m3()
                * p.oil.thermal_expansion_per_k
                * (temp - g.charge_temperature_c);
        (g.charge_pressure_pa + ATMOSPHERIC_PRESSURE_PA)
            * (g.volume_m3 / vol).powf(g.polytropic_index)
            * (temp + 273.15)
            / (g.charge_temperature_c + 273.15)
            - ATMOSPHERIC_PRESSURE_PA
    };
    // Each row's force used the temperature at its step's start (the row before's).
    let gas_work: f64 = rows
        .windows(3)
        .map(|w| -p_gauge(w[1][x], w[0][temp]) * a_g * (w[2][x] - w[1][x]))
        .sum::<f64>()
        - p_gauge(rows[0][x], 20.0) * a_g * (rows[1][x] - rows[0][x]);
    let dissipated = work - gas_work;
    let m = json_file(&dir.path().join("metrics.json"));
    let c = &m["damper"]["corners"]["fl"];
    let cap = c["heat_capacity_j_per_k"].as_f64().unwrap();
    let stored = cap * (rows.last().unwrap()[temp] - 20.0);
    println!(
        "absorbed {work:.1} J, gas {gas_work:.2} J, dissipated {dissipated:.1} J, stored C·ΔT {stored:.1} J"
    );
    assert!(dissipated > 100.0);
    assert!((stored / dissipated - 1.0).abs() < 0.005);
    // Adiabatic: nothing rejected, and the metrics window's balance holds.
    assert!(c["heat_rejected_j"].as_f64().unwrap().abs() < 1e-9);
    let window_store =
        cap * (c["oil_temp_end_c"].as_f64().unwrap() - c["oil_temp_start_c"].as_f64().unwrap());
    let e = c["energy_dissipated_j"].as_f64().unwrap();
    assert!(
        (window_store / e - 1.0).abs() < 0.005,
        "{window_store} vs {e}"
    );
}

#[test]
fn convection_rejects_what_newton_cooling_integrates() {
    // Reference: the heat the tube gives the air, ∫ G(v)·(T − T_amb) dt, integrated here
    // from the time series with the damper file's conductance at the travel speed. The
    // model books the rejected heat as what dissipation did not store (P·dt − C·ΔT).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    ok(&[
        "run",
        "scenarios/quarter_car_iso_c.toml",
        "--set",
        "oil_temp_start_c=70",
        "--set",
        "ambient_temp_c=10",
        "--set",
        "dt_s=0.001",
        "--set",
        "csv_rate_hz=1000",
        "--set",
        "duration_s=20",
        "--out",
        out,
    ]);
    let (h, rows) = csv(&dir.path().join("timeseries.csv"));
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, temp, speed, rej) = (
        col("time_s"),
        col("fl_oil_temp_c"),
        col("target_speed_m_s"),
        col("fl_damper_heat_rejected_j"),
    );
    let spec = params().thermal;
    let dt = rows[1][t] - rows[0][t];
    // The step's conductance acts on the temperature at its start: the previous row's.
    let mut newton = 0.0;
    let mut prev_t = 70.0;
    for r in &rows {
        let g = spec.conductance_w_k(r[speed]);
        let t_mid = 0.5 * (prev_t + r[temp]);
        newton += g * (t_mid - 10.0) * dt;
        prev_t = r[temp];
    }
    let booked = rows.last().unwrap()[rej];
    println!("rejected: model {booked:.1} J, Newton cooling from the series {newton:.1} J");
    assert!(booked > 1000.0);
    assert!((booked / newton - 1.0).abs() < 0.01, "{booked} vs {newton}");
    // Hot oil at speed in cool air: it cools, never above its start.
    let m = json_file(&dir.path().join("metrics.json"));
    assert!(
        m["damper"]["corners"]["fl"]["oil_temp_max_c"]
            .as_f64()
            .unwrap()
            <= 70.0 + 1e-9
    );
}
