//! Metrics, comparison and recording commands end to end.

use std::process::Command;

mod common;
use common::{json_file, ok, root, vsasim};

#[test]
fn metrics_comfort_on_a_measured_tone() {
    // A 4 Hz, 1 m/s² tone sampled at 500 Hz: a_w = Wk(4 Hz)/√2 with Wk(4) = 0.967
    // (ISO 2631-1 Table 3).
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("tone.csv");
    let mut s = String::from("time_s,acc_z\n");
    for i in 0..30_000 {
        let t = i as f64 / 500.0;
        s += &format!("{t},{}\n", (2.0 * std::f64::consts::PI * 4.0 * t).sin());
    }
    std::fs::write(&p, s).unwrap();
    let out = ok(&[
        "metrics",
        "comfort",
        "--input",
        p.to_str().unwrap(),
        "--column",
        "acc_z",
        "--weighting",
        "wk",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let aw = v["aw"].as_f64().unwrap();
    assert!((aw / (0.967 / 2f64.sqrt()) - 1.0).abs() < 0.02, "{v}");
    for k in ["vdv", "mtvv", "crest_factor"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    let bad = vsasim(&[
        "metrics",
        "comfort",
        "--input",
        p.to_str().unwrap(),
        "--column",
        "nope",
        "--weighting",
        "wk",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("nope"));
}

#[test]
fn run_metrics_are_grouped_and_a_recording_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let rrd = dir.path().join("run.rrd");
    ok(&[
        "run",
        "scenarios/step_steer_80kph.toml",
        "--set",
        // 2.5 s after the step: the step-steer figures need 2 s to a steady state.
        "duration_s=3.5",
        "--out",
        out.to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    let m = json_file(&out.join("metrics.json"));
    for p in [
        "/comfort/aw_z_m_s2",
        "/comfort/vdv_z_m_s1_75",
        "/handling/peak_roll_deg",
        "/handling/peak_roll_rate_deg_s",
        "/handling/peak_lateral_accel_m_s2",
        "/handling/step_steer/yaw_rate_response_time_s",
        "/road_holding/rms_dynamic_tire_load_ratio",
        "/road_holding/corners/fl/min_tire_load_n",
        "/suspension/corners/fr/fraction_in_bypass_span",
        "/damper/corners/rr/energy_dissipated_j",
        "/duration_s",
        "/wall_time_s",
        "/real_time_factor",
    ] {
        assert!(
            m.pointer(p)
                .and_then(|v| v.as_f64())
                .is_some_and(f64::is_finite),
            "{p} missing in metrics.json"
        );
    }
    let bytes = std::fs::read(&rrd).unwrap();
    assert!(
        bytes.len() > 10_000,
        "recording is only {} bytes",
        bytes.len()
    );
}

/// Issue 24: one entity per quantity (so that a signal dragged into a new view brings only
/// its kind) at no more bytes per run than the three grouped entities of before: the
/// shipped speed-bump run was 4,812,819 bytes on the build before the split (8073ef0^),
/// 5.72 MB after it. If this fails, a change made a run's recording larger: find what
/// grew (every chunk and every blueprint component costs ~1 kB; see
/// docs/metrics_and_telemetry.md, "Bytes") before raising the limit.
#[test]
fn a_single_run_records_no_more_bytes_than_before_the_entity_split() {
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("r.rrd");
    ok(&[
        "run",
        "scenarios/speed_bump_30kph.toml",
        // The step of the build it is compared with (the scenario now ships 1.25 ms).
        "--set",
        "dt_s=0.001",
        "--out",
        dir.path().to_str().unwrap(),
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    let bytes = rrd.metadata().unwrap().len();
    assert!(
        (4_000_000..=4_812_819).contains(&bytes),
        "the speed-bump run's recording is {bytes} bytes (at most 4,812,819)"
    );
}

#[test]
fn a_second_run_replaces_the_recording_and_leaves_nothing_behind() {
    // The old file is moved aside and deleted in the background (see telemetry::Recorder).
    let dir = tempfile::tempdir().unwrap();
    let rrd = dir.path().join("same.rrd");
    let mut sizes = Vec::new();
    for duration in ["duration_s=0.5", "duration_s=1.5"] {
        ok(&[
            "run",
            "scenarios/quarter_car_bump.toml",
            "--set",
            duration,
            "--out",
            dir.path().join("run").to_str().unwrap(),
            "--rrd",
            rrd.to_str().unwrap(),
        ]);
        let bytes = std::fs::read(&rrd).unwrap();
        assert_eq!(&bytes[..4], b"RRF2", "not an .rrd stream header");
        sizes.push(bytes.len());
    }
    assert!(
        sizes[1] > sizes[0],
        "the second (longer) run's recording is not larger: {sizes:?}"
    );
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut expected = vec!["run".to_string(), "same.rrd".to_string()];
    let mut got = names.clone();
    got.sort();
    expected.sort();
    assert_eq!(got, expected, "left behind: {names:?}");
}

#[test]
fn spawn_without_a_viewer_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vsasim"))
        .args([
            "run",
            "scenarios/quarter_car_bump.toml",
            "--set",
            "duration_s=0.5",
            "--out",
            dir.path().to_str().unwrap(),
            "--spawn",
        ])
        .current_dir(root())
        .env("PATH", dir.path())
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("--spawn") && e.contains("Rerun viewer") && !e.contains("panicked"),
        "{e}"
    );
}

#[test]
fn compare_writes_json_markdown_plots_and_one_recording() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let rrd = dir.path().join("all.rrd");
    let md = ok(&[
        "compare",
        "scenarios/speed_bump_30kph.toml",
        "--set",
        "duration_s=3",
        "--dampers",
        "vsa,passive_soft,passive_hard",
        "--out",
        d,
        "--rrd",
        rrd.to_str().unwrap(),
    ]);
    assert!(md.contains("vsa vs passive_soft"), "{md}");
    let c = json_file(&dir.path().join("comparison.json"));
    for name in ["vsa", "passive_soft", "passive_hard"] {
        assert!(
            c["runs"][name]["metrics"]["comfort"]["aw_z_m_s2"]
                .as_f64()
                .unwrap()
                > 0.0,
            "{name}"
        );
    }
    assert!(dir.path().join("comparison.md").exists());
    for png in ["metrics_bars.png", "seat_accel_z.png", "roll.png"] {
        assert!(
            dir.path().join(png).metadata().unwrap().len() > 1000,
            "{png}"
        );
    }
    assert!(std::fs::read_dir(dir.path()).unwrap().any(|e| {
        e.unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with("damper_position_")
    }));
    assert!(rrd.metadata().unwrap().len() > 10_000);
}

#[test]
fn headline_comfort_vsa_rides_like_passive_soft() {
    // README headline (shorter run): on comfort_iso_b_60kph the VSA's seat a_w is within
    // 10 % of passive_soft and clearly below passive_hard.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    ok(&[
        "compare",
        "scenarios/comfort_iso_b_60kph.toml",
        "--set",
        "duration_s=12",
        "--out",
        d,
    ]);
    let c = json_file(&dir.path().join("comparison.json"));
    let aw = |n: &str| {
        c["runs"][n]["metrics"]["comfort"]["aw_z_m_s2"]
            .as_f64()
            .unwrap()
    };
    assert!(
        (aw("vsa") / aw("passive_soft") - 1.0).abs() < 0.10,
        "vsa {} soft {}",
        aw("vsa"),
        aw("passive_soft")
    );
    assert!(
        aw("vsa") < 0.85 * aw("passive_hard"),
        "vsa {} hard {}",
        aw("vsa"),
        aw("passive_hard")
    );
}

/// `compare --suite handling` runs every handling manoeuvre of the suite (shortened here)
/// and writes one comparison per scenario and the suite table naming each of them.
#[test]
fn the_handling_suite_runs_every_manoeuvre() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("suite");
    let scenarios = root().join("scenarios");
    ok(&[
        "compare",
        "--suite",
        "handling",
        "--scenarios-dir",
        scenarios.to_str().unwrap(),
        "--set",
        "duration_s=2.5",
        "--set",
        "settle_s=0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let md = std::fs::read_to_string(out.join("suite.md")).unwrap();
    let js = json_file(&out.join("suite.json"));
    for (name, _) in vsasim::cli::compare::HANDLING_SUITE {
        assert!(
            md.contains(&format!("## {name}")),
            "{name} missing from suite.md"
        );
        assert!(js[name]["vsa_pistons_at_peak_roll"].is_string(), "{name}");
        assert!(out.join(name).join("comparison.json").is_file(), "{name}");
        // A manoeuvre gets its handling outputs (issue 24): the standard's KPIs with
        // their criteria, and the handling signals' PNGs.
        let cj = json_file(&out.join(name).join("comparison.json"));
        assert!(cj["handling_kpis"].is_object(), "{name}: no handling KPIs");
        for png in [
            "yaw_rate.png",
            "lateral_accel.png",
            "sideslip.png",
            "steering.png",
        ] {
            assert!(out.join(name).join(png).is_file(), "{name}: no {png}");
        }
    }
    // No seat-acceleration PSD for a manoeuvre on a flat road; one on a rough road.
    assert!(
        !out.join("steady_state_circle_iso4138/seat_accel_psd.png")
            .exists()
    );
    assert!(out.join("bumpy_bend_iso_c/seat_accel_psd.png").is_file());
    let ffmvss = json_file(&out.join("sine_with_dwell_fmvss126/comparison.json"));
    let ratio = &ffmvss["handling_kpis"]["/handling/sine_with_dwell/yaw_rate_ratio_at_1_00_s_pct"];
    assert!(
        ratio["criterion"].as_str().unwrap().contains("S5.2.1"),
        "{ratio}"
    );
    // A recording is per scenario: asking the suite for one is a clear error.
    let o = vsasim(&[
        "compare",
        "--suite",
        "handling",
        "--rrd",
        dir.path().join("x.rrd").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("per scenario"));
}

/// The FMVSS 126 sine-with-dwell numbers against the raw yaw-rate trace of the same run:
/// the yaw rate 1.00 s after the completion of steer and the countersteer's peak, read off
/// `timeseries.csv` (1 kHz, unfiltered) by hand, and the ratio as the standard defines it
/// (S5.2.1: the rate at the instant over the first local peak of the countersteer's yaw
/// rate, S7.11). The metrics take them
/// after ISO 15037-1's 10 Hz low-pass, so they may differ from the raw trace by a little.
#[test]
fn sine_with_dwell_rates_match_the_raw_trace() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("swd");
    let sc = root().join("scenarios/sine_with_dwell_fmvss126.toml");
    ok(&[
        "run",
        sc.to_str().unwrap(),
        "--set",
        "csv_rate_hz=1000",
        "--out",
        out.to_str().unwrap(),
    ]);
    let m = json_file(&out.join("metrics.json"));
    let swd = &m["handling"]["sine_with_dwell"];
    let f = |k: &str| swd[k].as_f64().unwrap_or_else(|| panic!("{k}: {swd}"));
    let (t_cos, peak, rate_1, ratio_1) = (
        f("completion_of_steer_s"),
        f("peak_yaw_rate_deg_s"),
        f("yaw_rate_at_1_00_s_deg_s"),
        f("yaw_rate_ratio_at_1_00_s_pct"),
    );
    // Steer starts at 1.0 s, 0.7 Hz, 0.5 s dwell: completion 1 + 1/0.7 + 0.5 s.
    assert!((t_cos - (1.0 + 1.0 / 0.7 + 0.5)).abs() < 1e-9, "{t_cos}");
    assert!((ratio_1 - 100.0 * rate_1 / peak).abs() < 1e-9, "{swd}");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (it, iy) = (col("time_s"), col("yaw_rate_deg_s"));
    let trace: Vec<(f64, f64)> = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[it], v[iy])
        })
        .collect();
    // Positive amplitude steers left first: the countersteer yaws right (negative).
    let raw_at = |t: f64| {
        trace
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap()
            .1
    };
    // The first local peak of the countersteer's yaw rate (S7.11), read independently of
    // the metrics' filter and peak rule: the raw trace smoothed by a 21-sample (21 ms)
    // centred moving average, and its first crest (rise then fall) above 10 °/s after the
    // steering reversal.
    let neg: Vec<(f64, f64)> = trace.iter().map(|(t, r)| (*t, -r)).collect();
    let smooth: Vec<f64> = (0..neg.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(10), (i + 10).min(neg.len() - 1));
            neg[a..=b].iter().map(|p| p.1).sum::<f64>() / (b - a + 1) as f64
        })
        .collect();
    let crest = (1..neg.len() - 1)
        .find(|&i| {
            neg[i].0 >= 1.0 + 0.5 / 0.7
                && smooth[i] > 10.0
                && smooth[i] > smooth[i - 1]
                && smooth[i] >= smooth[i + 1]
        })
        .expect("the countersteer's yaw rate has a crest");
    let (raw_peak_t, raw_peak) = (neg[crest].0, smooth[crest]);
    let peak_t = f("peak_yaw_rate_time_s");
    assert!(
        (peak_t - raw_peak_t).abs() < 0.03,
        "peak at {peak_t} s vs raw crest at {raw_peak_t} s"
    );
    // It is the first crest, not the largest yaw rate after the reversal.
    assert!(
        f("max_yaw_rate_after_reversal_deg_s") >= peak - 1e-9,
        "{swd}"
    );
    // Beginning of steer (S7.11): the wheel at 5° of the 110° sine's first quarter.
    let bos = f("beginning_of_steer_s");
    let expect_bos = 1.0 + (5.0f64 / 110.0).asin() / (2.0 * std::f64::consts::PI * 0.7);
    assert!((bos - expect_bos).abs() < 1e-3, "{bos} vs {expect_bos}");
    assert!(
        (rate_1 - (-raw_at(t_cos + 1.0))).abs() < 1.0,
        "rate {rate_1} vs raw {}",
        -raw_at(t_cos + 1.0)
    );
    assert!(
        (peak - raw_peak).abs() < 0.03 * raw_peak,
        "peak {peak} vs raw {raw_peak}"
    );
    assert!(peak > 10.0 && rate_1 > 0.0, "a countersteer yaws: {swd}");
}
