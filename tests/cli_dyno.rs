//! The bench commands end to end: files, headers, and the numbers they print agree with
//! the library.

mod common;

use std::path::Path;
use std::process::Command;

fn vsasim(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_vsasim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "vsasim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string()
}

fn rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn fv_writes_the_curve_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    vsasim(&[
        "dyno",
        "fv",
        "vsa",
        "--mode",
        "hard",
        "--velocities-m-s",
        "0.1,0.52",
        "--out",
        d,
    ]);
    let csv = dir.path().join("fv.csv");
    assert_eq!(
        header(&csv),
        "velocity_m_s,rebound_force_n,compression_force_n"
    );
    let r = rows(&csv);
    assert_eq!(r.len(), 2);
    assert!(r[1][1] > r[0][1] && r[1][2] > r[0][2]);
    assert!(dir.path().join("fv.png").metadata().unwrap().len() > 1000);
    vsasim(&[
        "dyno",
        "fv",
        "passive_soft",
        "--mode",
        "soft",
        "--oil-temp-c",
        "60",
        "--out",
        d,
    ]);
    assert_eq!(rows(&csv).len(), 11);
}

#[test]
fn fs_writes_time_series_with_diagnostics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    vsasim(&[
        "dyno",
        "fs",
        "vsa",
        "--stroke-mm",
        "80",
        "--frequency-hz",
        "2",
        "--out",
        d,
    ]);
    let csv = dir.path().join("fs.csv");
    let h = header(&csv);
    assert!(
        h.starts_with("time_s,displacement_m,velocity_m_s,force_n,"),
        "{h}"
    );
    for col in [
        "rebound_chamber_pressure_pa",
        "bypass_flow_m3_s",
        "bypass_open_fraction",
        "piston_valve_opening_m",
    ] {
        assert!(h.contains(col), "{col} missing from {h}");
    }
    let r = rows(&csv);
    // Over an 80 mm stroke the piston crosses the groove ends: the open fraction spans 0 to ~1.
    let k = h
        .split(',')
        .position(|c| c == "bypass_open_fraction")
        .unwrap();
    let phi: Vec<f64> = r.iter().map(|x| x[k]).collect();
    assert!(phi.iter().any(|&p| p <= 0.0) && phi.iter().any(|&p| p > 0.9));
    // Every flow element's flow, drop and area, and Bernoulli's bound on each jet
    // (mean velocity ≤ √(2Δp/ρ), ρ of the shipped oil at the dyno's 20 °C).
    let cols: Vec<&str> = h.split(',').collect();
    let rho = common::params().oil.density_kg_m3(20.0);
    let mut flowing = 0;
    for e in vsasim::damper::ELEMENT_NAMES {
        let at = |suffix: &str| {
            let name = format!("{e}_{suffix}");
            cols.iter()
                .position(|c| *c == name)
                .unwrap_or_else(|| panic!("{name} missing from fs.csv"))
        };
        let (q, dp, a) = (at("flow_m3_s"), at("dp_pa"), at("area_m2"));
        for row in &r {
            if row[q] > 0.0 {
                flowing += 1;
                let u = row[q] / row[a];
                assert!(
                    u <= (2.0 * row[dp] / rho).sqrt() * (1.0 + 1e-6),
                    "{e}: {row:?}"
                );
            }
        }
    }
    assert!(flowing > 100);
}

#[test]
fn sensitivity_and_map_and_shim() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    vsasim(&[
        "dyno",
        "sensitivity",
        "vsa",
        "--groove-diameter-mm",
        "0.8,1.2,1.6",
        "--out",
        d,
    ]);
    assert_eq!(
        header(&dir.path().join("sensitivity.csv")),
        "groove_diameter_mm,velocity_m_s,rebound_force_n,compression_force_n"
    );
    assert_eq!(
        header(&dir.path().join("valve_opening.csv")),
        "groove_diameter_mm,rebound_valve_opening_velocity_m_s,compression_valve_opening_velocity_m_s"
    );
    assert_eq!(rows(&dir.path().join("valve_opening.csv")).len(), 3);
    vsasim(&[
        "dyno",
        "map",
        "vsa",
        "--positions",
        "11",
        "--velocities",
        "5",
        "--out",
        d,
    ]);
    assert_eq!(
        header(&dir.path().join("map.csv")),
        "position_m,velocity_m_s,force_n"
    );
    assert_eq!(rows(&dir.path().join("map.csv")).len(), 55);
    let json = vsasim(&[
        "shim",
        "--inner-radius-mm",
        "3.5",
        "--outer-radius-mm",
        "7.25",
        "--thickness-mm",
        "0.217",
        "--pressure-mpa",
        "1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let w = v["outer_deflection_m"].as_f64().unwrap();
    let s = v["max_radial_stress_pa"].as_f64().unwrap();
    assert!(w > 0.0 && s > 0.0 && v["profile"].as_array().unwrap().len() > 2);
}

#[test]
fn paper_reproduces_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let out = vsasim(&["dyno", "paper", "--out", d]);
    assert!(out.contains("Fig. 6 at 0.52 m/s"), "{out}");
    for f in [
        "fig5a_fs_outside_40mm",
        "fig5b_fs_inside_30mm",
        "fig5c_fs_across_80mm",
        "fig6_fv",
        "fig7_sensitivity",
        "fig7_valve_opening",
        "topology_fv",
    ] {
        assert!(dir.path().join(format!("{f}.csv")).exists(), "{f}.csv");
    }
    for f in [
        "fig5a_fs_outside_40mm",
        "fig6_fv",
        "fig7_sensitivity_force",
        "fig7_sensitivity_fv",
        "topology_fv",
    ] {
        assert!(
            dir.path()
                .join(format!("{f}.png"))
                .metadata()
                .unwrap()
                .len()
                > 1000,
            "{f}.png"
        );
    }
}

/// `dyno fv --command`: one curve per valve command, `command` the leading column; the
/// shut valve's curve is `dyno fv passive_hard`'s (the semi-active damper's hardest end
/// is that damper), and the rebound force falls as the valve opens. A damper without a
/// controllable valve refuses the flag.
#[test]
fn fv_family_over_the_valve_command() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("sa"), dir.path().join("hard"));
    let vs = "0.1,0.52";
    vsasim(&[
        "dyno",
        "fv",
        "semi_active:skyhook",
        "--mode",
        "hard",
        "--command",
        "0,0.5,1",
        "--velocities-m-s",
        vs,
        "--out",
        a.to_str().unwrap(),
    ]);
    vsasim(&[
        "dyno",
        "fv",
        "passive_hard",
        "--mode",
        "hard",
        "--velocities-m-s",
        vs,
        "--out",
        b.to_str().unwrap(),
    ]);
    let rows = |p: &Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    assert_eq!(
        header(&a.join("fv.csv")),
        "command,velocity_m_s,rebound_force_n,compression_force_n"
    );
    let (sa, hard) = (rows(&a.join("fv.csv")), rows(&b.join("fv.csv")));
    assert_eq!(sa.len(), 6);
    for (s, h) in sa[..2].iter().zip(&hard) {
        assert!(
            (s[2] - h[1]).abs() < 1e-6 && (s[3] - h[2]).abs() < 1e-6,
            "{s:?} {h:?}"
        );
    }
    // Rebound at 0.52 m/s: command 0, 0.5, 1.
    assert!(sa[1][2] > sa[3][2] && sa[3][2] > sa[5][2], "{sa:?}");
    let out = Command::new(env!("CARGO_BIN_EXE_vsasim"))
        .args([
            "dyno",
            "fv",
            "vsa",
            "--mode",
            "hard",
            "--command",
            "0.5",
            "--out",
        ])
        .arg(dir.path().join("x"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no controllable valve"));
}
