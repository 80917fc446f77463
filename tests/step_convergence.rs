//! The shipped time steps against 0.25 ms: one scenario of each kind (ride on a rough road,
//! an obstacle, a steering manoeuvre, a long thermal run) runs at its file's `dt_s` and at
//! 0.25 ms, and every headline KPI must agree within the tolerance the steps were chosen
//! by (1 % for the ISO 2631 comfort figures, 0.5 % for the rest). The reference is the
//! same model at a step four to eight times finer: a convergence check, not a comparison
//! with the code's own numbers (`docs/vehicle_model.md`, "The step").

mod common;
use common::{json_file, vsasim};

fn shipped_dt_ms(scenario: &str) -> f64 {
    let text = std::fs::read_to_string(format!("scenarios/{scenario}.toml")).unwrap();
    let table: toml::Table = toml::from_str(&text).unwrap();
    1e3 * table
        .get("dt_s")
        .and_then(toml::Value::as_float)
        .unwrap_or_else(|| panic!("{scenario} ships no dt_s"))
}

fn check(scenario: &str, extra: &[&str]) {
    let dt = shipped_dt_ms(scenario);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let steps = format!("0.25,{dt}");
    let path = format!("scenarios/{scenario}.toml");
    let mut args = vec!["converge", &path, "--steps-ms", &steps, "--out", out];
    args.extend_from_slice(extra);
    let o = vsasim(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let studies = json_file(&dir.path().join("convergence.json"));
    let s = &studies[0];
    let kpis = s["kpis"].as_array().unwrap();
    assert!(!kpis.is_empty(), "{scenario}: no KPI compared");
    for k in kpis {
        let d = k["deviations"][1].as_f64().unwrap();
        let tol = match k["tolerance"].as_str().unwrap() {
            "comfort" => 0.01,
            _ => 0.005,
        };
        assert!(
            d.abs() <= tol,
            "{scenario} at {dt} ms: {} deviates {:+.3} % from 0.25 ms (tolerance {} %)",
            k["name"],
            100.0 * d,
            100.0 * tol
        );
    }
    assert_eq!(s["passes"][1], serde_json::Value::Bool(true));
}

#[test]
fn ride_on_a_rough_road_at_its_shipped_step() {
    check("comfort_iso_b_60kph", &[]);
}

#[test]
fn an_obstacle_at_its_shipped_step() {
    check("speed_bump_30kph", &[]);
}

#[test]
fn a_steering_manoeuvre_at_its_shipped_step() {
    check("step_steer_iso7401_80kph", &[]);
}

#[test]
fn a_thermal_run_at_its_shipped_step() {
    // Its first two minutes: long enough to be a thermal run, short enough for a test.
    check("damper_warmup_iso_d_50kph", &["--set", "duration_s=120"]);
}
