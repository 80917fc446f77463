//! Vehicle commands end to end: every shipped scenario runs, outputs carry the promised
//! keys and columns, wheels stay above the road over obstacles, bad files are reported.

use std::path::PathBuf;

mod common;
use common::{json_file, ok, root, vsasim};

use vsasim::sim::{RunSetup, Scenario, run};

#[test]
fn every_shipped_scenario_runs_and_writes_metrics_and_timeseries() {
    let dir = tempfile::tempdir().unwrap();
    let mut names: Vec<PathBuf> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 6);
    for s in names {
        let out = dir.path().join(s.file_stem().unwrap());
        ok(&[
            "run",
            s.to_str().unwrap(),
            "--set",
            "duration_s=1.5",
            "--set",
            "settle_s=0.5",
            "--out",
            out.to_str().unwrap(),
        ]);
        let m = json_file(&out.join("metrics.json"));
        for k in ["duration_s", "wall_time_s", "real_time_factor"] {
            assert!(m[k].as_f64().unwrap() > 0.0, "{}: {k}", s.display());
        }
        let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
        let header = ts.lines().next().unwrap();
        for col in [
            "time_s",
            "x_m",
            "roll_deg",
            "pitch_deg",
            "yaw_rate_deg_s",
            "az_m_s2",
            "fl_suspension_travel_m",
            "fl_damper_position_m",
            "fl_damper_velocity_m_s",
            "fl_damper_force_n",
            "fl_bypass_open_fraction",
            "fl_tire_fx_n",
            "fl_tire_fy_n",
            "fl_tire_fz_n",
            "fl_slip_ratio",
            "fl_slip_angle_deg",
            "fl_oil_temp_c",
            "fl_damper_cavitating",
        ] {
            assert!(
                header.split(',').any(|h| h == col),
                "{}: column {col} missing",
                s.display()
            );
        }
        // Every row the scenario's CSV rate asks for over the 1.5 s run.
        let rate = m["csv_rate_hz"].as_f64().unwrap_or(200.0);
        assert!(
            ts.lines().count() as f64 >= 1.5 * rate * 0.9,
            "{}: {} rows",
            s.display(),
            ts.lines().count()
        );
    }
}

#[test]
fn wheels_stay_above_the_road_over_bumps_and_potholes() {
    let cases = [
        ("scenarios/speed_bump_30kph.toml", vec![]),
        ("scenarios/quarter_car_bump.toml", vec![]),
        (
            "scenarios/speed_bump_30kph.toml",
            vec![
                "road=../roads/pothole.toml".to_string(),
                "speed.speed_kph=40".to_string(),
                "duration_s=4".to_string(),
                // The pothole scenario's step: its enveloping contact diverges at the
                // speed bump's 1.25 ms (docs/vehicle_model.md, "The step size").
                "dt_s=0.001".to_string(),
            ],
        ),
    ];
    for (path, sets) in cases {
        let sc = Scenario::load(&root().join(path), &sets).unwrap();
        let setup = RunSetup::load(sc, None).unwrap();
        let r = run(&setup, &mut [], false).unwrap();
        let r0 = setup.vehicle.corners[0].tire.unloaded_radius_m;
        let mut min_clear = f64::INFINITY;
        let mut max_load: f64 = 0.0;
        for s in r.record.samples() {
            for c in &s.corners {
                min_clear = min_clear.min(c.wheel_center_m[2] - c.road_height_m);
                max_load = max_load.max(c.tire.fz_n);
            }
        }
        // The tyre deflects (here by at most a third of its radius); the wheel never
        // passes through the surface.
        assert!(
            min_clear > 0.66 * r0,
            "{path} {sets:?}: wheel centre {min_clear} m above the road"
        );
        assert!(max_load > 4000.0, "{path}: the obstacle was not felt");
    }
}

#[test]
fn vehicle_info_json_has_the_statics() {
    let v: serde_json::Value = serde_json::from_str(&ok(&[
        "vehicle",
        "info",
        "vehicles/compact_sedan",
        "--json",
    ]))
    .unwrap();
    for k in [
        "total_mass_kg",
        "sprung_mass_kg",
        "wheelbase_m",
        "cg_behind_front_axle_m",
    ] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    for c in ["fl", "fr", "rl", "rr"] {
        for k in [
            "static_load_n",
            "unsprung_mass_kg",
            "wheel_rate_n_m",
            "motion_ratio",
            "tire_vertical_stiffness_n_m",
            "static_spring_deflection_m",
        ] {
            assert!(v["corners"][c][k].as_f64().unwrap() > 0.0, "{c}.{k}");
        }
        assert!(v["corners"][c]["piston_offset_from_groove_center_mm"].is_number());
    }
}

#[test]
fn road_and_rig_commands_write_their_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    ok(&[
        "road",
        "roads/iso8608_c.toml",
        "--length-m",
        "100",
        "--out",
        d,
    ]);
    let road = std::fs::read_to_string(dir.path().join("road.csv")).unwrap();
    assert_eq!(road.lines().next().unwrap(), "x_m,z_left_m,z_right_m");
    assert_eq!(road.lines().count(), 2002);
    ok(&[
        "rig",
        "vehicles/compact_sedan",
        "--corner",
        "all",
        "--damper",
        "linear:1500",
        "--frequencies-hz",
        "1.2,10",
        "--out",
        d,
    ]);
    let rig = std::fs::read_to_string(dir.path().join("rig.csv")).unwrap();
    assert_eq!(
        rig.lines().next().unwrap(),
        "frequency_hz,body_accel_gain_per_s2,suspension_travel_gain,tire_load_gain_n_per_m"
    );
    assert_eq!(rig.lines().count(), 3);
}

#[test]
fn bad_vehicle_files_name_the_file_element_and_value() {
    let dir = tempfile::tempdir().unwrap();
    let src = root().join("vehicles/compact_sedan");
    let copy = |urdf: &str, toml: &str| {
        std::fs::write(dir.path().join("compact_sedan.urdf"), urdf).unwrap();
        std::fs::write(dir.path().join("vehicle.toml"), toml).unwrap();
        std::fs::create_dir_all(dir.path().join("../tires")).ok();
    };
    let urdf = std::fs::read_to_string(src.join("compact_sedan.urdf")).unwrap();
    let toml = std::fs::read_to_string(src.join("vehicle.toml"))
        .unwrap()
        .replace(
            "../tires/",
            &format!("{}/", root().join("vehicles/tires").display()),
        );
    let cases = [
        (
            urdf.replace("<mass value=\"1442.0\"/>", "<mass value=\"-5\"/>"),
            toml.clone(),
            "mass",
        ),
        (
            urdf.replace(
                "<parent link=\"fl_carrier\"/>",
                "<parent link=\"nowhere\"/>",
            ),
            toml.clone(),
            "nowhere",
        ),
        (
            urdf.clone(),
            toml.replace(
                "suspension_joint = \"fl_suspension\"",
                "suspension_joint = \"fl_missing\"",
            ),
            "fl_missing",
        ),
        (
            urdf.clone(),
            toml.replace(
                "spring_rate_n_m = 29800.0",
                "motion_ratio = 0.95\nspring_rate_n_m = 29800.0",
            ),
            "motion_ratio",
        ),
        (
            urdf.clone(),
            toml.replace(
                "steering_joint = \"fl_steer\"",
                "steering_joint = \"fl_spin\"",
            ),
            "fl_spin",
        ),
        (
            "<robot name=\"x\"><link name=\"a\"></robot>".to_string(),
            toml.clone(),
            "compact_sedan.urdf",
        ),
    ];
    for (u, t, needle) in cases {
        copy(&u, &t);
        let o = vsasim(&[
            "vehicle",
            "info",
            dir.path().join("vehicle.toml").to_str().unwrap(),
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{needle}: {e}");
        assert!(
            e.contains(needle) && !e.contains("panicked"),
            "{needle}: {e}"
        );
    }
}

/// Reference: the lever rule and virtual work on the linkage. A symmetric payload Δm at
/// distance a behind the front axle loads each front wheel by Δm·g·(L − a)/(2L) and each
/// rear one by Δm·g·a/(2L). The wheel sinks to the travel s where the suspension's
/// generalised force Q(s) = MR_s(s)·(P + k·(L_s0 − L_s(s))) − MR_d(s)·F_d(s) (spring
/// preload P; F_d the damper's static force at zero speed, tension positive: its gas
/// spring squeezed by the rod) has grown by that load, solved here on the linkage's
/// own table (the preload turning with the motion ratio stiffens the front by 13 % over
/// k·MR²); the piston moves by the damper length's change. Anti-roll bars do not act in a
/// symmetric case; the tyre's deflection does not move the piston.
#[test]
fn load_cases_move_the_pistons_as_virtual_work_on_the_linkage_says() {
    let out = ok(&["vehicle", "info", "vehicles/compact_sedan", "--json"]);
    let s: serde_json::Value = serde_json::from_str(&out).unwrap();
    let cfg =
        vsasim::vehicle::VehicleConfig::load(&root().join("vehicles/compact_sedan/vehicle.toml"))
            .unwrap();
    let case = cfg
        .load_cases
        .iter()
        .find(|c| c.name == "two_adults")
        .unwrap();
    let lc = s["load_cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "two_adults")
        .unwrap();
    let l = s["wheelbase_m"].as_f64().unwrap();
    // The chassis frame's origin is the sprung CoM (1.371 m behind the front axle).
    let cg_x = s["cg_behind_front_axle_m"].as_f64().unwrap();
    let dampers = vsasim::sim::build_dampers(&cfg, None, true).unwrap();
    for (id, front) in [("fl", true), ("rl", false)] {
        let ci = cfg
            .corners
            .iter()
            .position(|c| c.id.as_str() == id)
            .unwrap();
        let c = &cfg.corners[ci];
        let damper = &dampers[ci];
        let centre = damper
            .bypass_span_m()
            .map_or(0.0, |(lo, hi)| 0.5 * (lo + hi));
        let t = c
            .travel_table
            .as_ref()
            .expect("the sedan follows its hardpoints");
        let mut load = 0.0;
        for it in &case.items {
            // Behind the front axle: the sprung CoM's distance less the item's x (forward +).
            let a = cg_x - it.cg_m[0];
            let share = if front { (l - a) / l } else { a / l };
            load += it.mass_kg * 9.81 * share / 2.0;
        }
        let d = t.at(0.0);
        let q = |s: f64| {
            let r = t.at(s);
            r.spring_motion_ratio
                * (c.spring_preload_n + c.spring_rate_n_m * (d.spring_length_m - r.spring_length_m))
                - r.damper_motion_ratio
                    * damper
                        .evaluate(
                            centre + c.piston_offset_m + r.damper_length_m - d.damper_length_m,
                            0.0,
                        )
                        .force_n
        };
        // Bisection for Q(s) − Q(0) = load on [0, 60 mm].
        let (mut lo, mut hi) = (0.0, 0.06);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if q(mid) - q(0.0) < load {
                lo = mid
            } else {
                hi = mid
            }
        }
        let expected_mm = (t.at(lo).damper_length_m - d.damper_length_m) * 1e3;
        // From the unladen car's own rest position (0.4 mm off design at the rear).
        let got = lc["piston_offset_from_groove_center_mm"][id]
            .as_f64()
            .unwrap()
            - s["corners"][id]["piston_offset_from_groove_center_mm"]
                .as_f64()
                .unwrap();
        println!(
            "{id}: piston {got:.2} mm, virtual work {expected_mm:.2} mm (travel {:.2} mm)",
            lo * 1e3
        );
        assert!(
            // Measured 1.0 % (front) and 2.0 % (rear): the reference leaves out that the
            // carrier moves on a straight joint, not the linkage's curved path.
            (got / expected_mm - 1.0).abs() < 0.03,
            "{id}: {got} vs {expected_mm}"
        );
    }
    // A run names its load case; an unknown one is an error that lists the file's.
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("r");
    ok(&[
        "run",
        "scenarios/comfort_iso_b_60kph.toml",
        "--load-case",
        "fully_laden",
        "--set",
        "duration_s=1",
        "--out",
        o.to_str().unwrap(),
    ]);
    let m = json_file(&o.join("metrics.json"));
    assert_eq!(m["load_case"], "fully_laden");
    let bad = vsasim(&[
        "run",
        "scenarios/comfort_iso_b_60kph.toml",
        "--load-case",
        "roof_box",
        "--out",
        o.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("roof_box") && err.contains("two_adults"),
        "{err}"
    );
}

/// `road --points` queries any road at arbitrary (x, y); on the wheel tracks it must give
/// the two-track export's heights (the same road, two ways of asking), and a malformed
/// points file is an error naming the file and the line.
#[test]
fn road_points_query_matches_the_track_export_and_rejects_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("tracks");
    ok(&[
        "road",
        "roads/iso8608_c.toml",
        "--length-m",
        "20",
        "--track-width-m",
        "1.5",
        "--out",
        d.to_str().unwrap(),
    ]);
    let tracks: Vec<Vec<f64>> = std::fs::read_to_string(d.join("road.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let pts = dir.path().join("points.csv");
    let mut text = String::from("x_m,y_m\n");
    for r in tracks.iter().step_by(7) {
        text.push_str(&format!("{},0.75\n{},-0.75\n", r[0], r[0]));
    }
    std::fs::write(&pts, text).unwrap();
    let q = dir.path().join("q");
    ok(&[
        "road",
        "roads/iso8608_c.toml",
        "--points",
        pts.to_str().unwrap(),
        "--out",
        q.to_str().unwrap(),
    ]);
    let heights: Vec<Vec<f64>> = std::fs::read_to_string(q.join("heights.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    for (k, r) in tracks.iter().step_by(7).enumerate() {
        let (left, right) = (&heights[2 * k], &heights[2 * k + 1]);
        assert!((left[0] - r[0]).abs() < 1e-12 && (left[1] - 0.75).abs() < 1e-12);
        assert!(
            (left[2] - r[1]).abs() < 1e-12,
            "x {}: {} vs {}",
            r[0],
            left[2],
            r[1]
        );
        assert!(
            (right[2] - r[2]).abs() < 1e-12,
            "x {}: {} vs {}",
            r[0],
            right[2],
            r[2]
        );
    }
    for (bad, what) in [
        ("x_m,y_m\n1.0,nan\n", "line 2"),
        ("x_m,z_m\n1.0,2.0\n", "y_m"),
        ("x_m,y_m\n1.0,2.0\n3.0\n", "line 3"),
    ] {
        std::fs::write(&pts, bad).unwrap();
        let o = vsasim(&[
            "road",
            "roads/iso8608_c.toml",
            "--points",
            pts.to_str().unwrap(),
            "--out",
            q.to_str().unwrap(),
        ]);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("points.csv") && err.contains(what), "{err}");
    }
}
