//! Reliability: no silent wrong answer. Divergent and extreme runs end with an error that
//! names where and why; bad values and broken structures in every kind of input are
//! rejected with file, key and value; outputs are atomic; memory does not grow with the
//! run's duration. References: the explicit-integration stability bound (unit-tested in
//! `sim::guard` against the iterated recursion), and the inputs' physical ranges.

use std::path::{Path, PathBuf};
use std::process::Command;

use vsasim::sim::report::run_metrics;
use vsasim::sim::{RunSetup, SampleRecord, Scenario, run};

mod common;
use common::root;

fn vsasim_in(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vsasim"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Run from the repository root; expect failure; return stderr.
fn fails(args: &[&str]) -> String {
    let o = common::vsasim(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "vsasim {args:?} succeeded: {err}");
    assert!(!err.contains("panicked"), "vsasim {args:?} panicked: {err}");
    err
}

fn tmp_out() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A copy of the shipped vehicles, roads and scenarios, to break.
fn tree() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for sub in ["vehicles", "roads", "scenarios"] {
        let status = Command::new("cp")
            .args(["-r"])
            .arg(root().join(sub))
            .arg(d.path())
            .status()
            .unwrap();
        assert!(status.success());
    }
    d
}

fn edit(path: &Path, from: &str, to: &str) {
    let s = std::fs::read_to_string(path).unwrap();
    assert!(s.contains(from), "{} has no `{from}`", path.display());
    std::fs::write(path, s.replacen(from, to, 1)).unwrap();
}

fn sedan_error(t: &Path) -> String {
    let o = vsasim_in(
        t,
        &["vehicle", "info", "vehicles/compact_sedan/vehicle.toml"],
    );
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "the broken vehicle loaded");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn a_damper_too_stiff_for_the_step_is_an_error_that_says_which_key() {
    let out = tmp_out();
    let err = fails(&[
        "run",
        "scenarios/speed_bump_30kph.toml",
        "--damper",
        "linear:1e12",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(err.contains("is too large for the wheel-hop mode"), "{err}");
    assert!(err.contains("set dt_s ≤"), "{err}");
    assert!(!out.path().join("metrics.json").exists());
}

#[test]
fn a_tyre_too_stiff_for_the_step_is_an_error_that_names_the_tyre_file() {
    let t = tree();
    edit(
        &t.path().join("vehicles/tires/bmw_e90_tmeasy_front.toml"),
        "vertical_stiffness_n_m = 310526.319544",
        "vertical_stiffness_n_m = 1.9e7",
    );
    let o = vsasim_in(
        t.path(),
        &[
            "run",
            "scenarios/speed_bump_30kph.toml",
            "--set",
            "dt_s=0.005",
            "--out",
            "o",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("bmw_e90_tmeasy_front.toml"), "{err}");
    assert!(err.contains("vertical_stiffness_n_m"), "{err}");
}

#[test]
fn extreme_speeds_and_steps_are_rejected_with_their_range() {
    let out = tmp_out();
    let o = out.path().to_str().unwrap();
    let err = fails(&[
        "run",
        "scenarios/comfort_iso_b_60kph.toml",
        "--set",
        "speed.speed_kph=1e6",
        "--out",
        o,
    ]);
    assert!(
        err.contains("speed.speed_kph") && err.contains("1000000"),
        "{err}"
    );
    let err = fails(&[
        "run",
        "scenarios/comfort_iso_b_60kph.toml",
        "--set",
        "dt_s=1e-9",
        "--out",
        o,
    ]);
    assert!(err.contains("dt_s"), "{err}");
    let err = fails(&[
        "run",
        "scenarios/comfort_iso_b_60kph.toml",
        "--set",
        "duration_s=nan",
        "--out",
        o,
    ]);
    assert!(
        err.contains("duration_s") && err.contains("finite"),
        "{err}"
    );
}

#[test]
fn set_rejects_trailing_content() {
    let out = tmp_out();
    let o = out.path().to_str().unwrap();
    for bad in [
        "duration_s=5 # comment",
        "duration_s=5 6",
        "duration_s=5\nsettle_s=-1",
        "road=../roads/flat.toml x",
        ".duration_s=5",
    ] {
        let err = fails(&[
            "run",
            "scenarios/comfort_iso_b_60kph.toml",
            "--set",
            bad,
            "--out",
            o,
        ]);
        assert!(err.contains("--set"), "{bad:?}: {err}");
    }
}

/// The quarter car after one step, its sample, and its guard.
fn quarter_car_one_step() -> (
    vsasim::sim::Run,
    vsasim::sim::Sample,
    vsasim::sim::guard::Guard,
) {
    let sc = Scenario::load(
        &root().join("scenarios/quarter_car_bump.toml"),
        &["duration_s=0.05".into(), "settle_s=0.05".into()],
    )
    .unwrap();
    let setup = RunSetup::load(sc, None).unwrap();
    let mut r = vsasim::sim::Run::start(&setup).unwrap();
    let s = r.step(&setup).unwrap();
    let guard = vsasim::sim::guard::Guard::new(
        &setup.vehicle,
        &setup.dampers,
        setup.scenario.speed.max_m_s(),
    );
    (r, s, guard)
}

#[test]
fn the_guard_stops_a_run_whose_state_is_implausible() {
    // A healthy world and a sample that no physical run produces: each bound trips with
    // its signal named.
    let (r, s, guard) = quarter_car_one_step();
    guard.check(&s, &r.world).unwrap();
    type Spoil = fn(&mut vsasim::sim::Sample);
    let cases: [(Spoil, &str); 6] = [
        (|b| b.accel_body_m_s2[2] = 1e72, "chassis acceleration"),
        (|b| b.velocity_body_m_s[0] = 1e3, "chassis speed"),
        (
            |b| b.corners[0].suspension_force_n = 1e8,
            "fl suspension force",
        ),
        (|b| b.corners[0].tire.fz_n = 3e6, "fl tyre Fz"),
        (
            |b| b.corners[0].wheel_spin_rad_s = 1e15,
            "wheel circumferential speed",
        ),
        (
            |b| b.corners[0].suspension_travel_m = 0.5,
            "suspension travel",
        ),
    ];
    for (spoil, signal) in cases {
        let mut bad = s.clone();
        spoil(&mut bad);
        let e = guard.check(&bad, &r.world).unwrap_err().to_string();
        assert!(e.contains(signal) && e.contains("diverged"), "{e}");
    }
}

#[test]
fn meaningless_metrics_are_null_with_a_reason() {
    let sc = Scenario::load(
        // Straight ahead without a driver's steering (the comfort runs hold their lane).
        &root().join("scenarios/speed_bump_30kph.toml"),
        &["duration_s=2".into(), "settle_s=0.5".into()],
    )
    .unwrap();
    let setup = RunSetup::load(sc, None).unwrap();
    let r = run(&setup, &mut [], false).unwrap();
    let m = run_metrics(&setup, &r);
    assert!(
        m["handling"]["roll_overshoot_pct"].is_null(),
        "{}",
        m["handling"]
    );
    assert!(
        m["handling"]["null_reasons"]["roll_overshoot_pct"]
            .as_str()
            .is_some_and(|s| s.contains("no steering")),
        "{}",
        m["handling"]
    );
    assert_eq!(m["handling"]["rollover"]["occurred"], false);
}

#[test]
fn a_rollover_is_reported_and_ends_the_run_without_step_steer_figures() {
    // The sedan on a high-grip road (friction 2: peak lateral force above its static
    // stability factor t/2h ≈ 1.3) with a large fast step steer tips over.
    let t = tree();
    std::fs::write(
        t.path().join("roads/grip.toml"),
        "name = \"grip\"\nfriction = 2.0\n[surface]\nkind = \"flat\"\n",
    )
    .unwrap();
    let sc = Scenario::load(
        &t.path().join("scenarios/step_steer_80kph.toml"),
        &[
            "road=../roads/grip.toml".into(),
            "steering.angle_deg=300".into(),
            "steering.rate_deg_s=900".into(),
            "duration_s=6".into(),
        ],
    )
    .unwrap();
    let setup = RunSetup::load(sc, None).unwrap();
    let r = run(&setup, &mut [], false).unwrap();
    let m = run_metrics(&setup, &r);
    let ro = &m["handling"]["rollover"];
    assert_eq!(ro["occurred"], true, "{}", m["handling"]);
    let t_roll = ro["time_s"].as_f64().unwrap();
    assert!(t_roll < 6.0);
    assert!(ro["roll_deg"].as_f64().unwrap().abs() > ro["tipping_angle_deg"].as_f64().unwrap());
    assert!(m["handling"]["step_steer"].is_null());
    assert!(
        m["handling"]["null_reasons"]["step_steer"]
            .as_str()
            .unwrap()
            .contains("rolled over")
    );
    // Wheel lift of the inner side came first.
    let lifts: Vec<f64> = ["left", "right"]
        .iter()
        .filter_map(|s| m["handling"]["two_wheel_lift"][s]["first_lift_s"].as_f64())
        .collect();
    assert!(
        !lifts.is_empty() && lifts.iter().all(|l| *l <= t_roll),
        "{}",
        m["handling"]
    );
    assert!((m["duration_s"].as_f64().unwrap() - t_roll).abs() < 0.01);
}

#[test]
fn a_failed_run_leaves_no_outputs_of_an_earlier_run_behind() {
    let out = tmp_out();
    let o = out.path().to_str().unwrap();
    common::ok(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "duration_s=0.5",
        "--out",
        o,
    ]);
    assert_eq!(
        files_in(out.path()),
        vec!["damper_fv_fl.png", "metrics.json", "timeseries.csv"]
    );
    std::fs::write(out.path().join("notes.txt"), "mine").unwrap();
    let err = fails(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--damper",
        "linear:1e12",
        "--out",
        o,
    ]);
    assert!(err.contains("too large"), "{err}");
    // Neither the earlier metrics nor a half-written time series; the user's file stays.
    assert_eq!(files_in(out.path()), vec!["notes.txt"]);
}

#[test]
fn an_interrupted_run_leaves_only_partial_files_and_the_next_run_clears_them() {
    let out = tmp_out();
    let o = out.path().to_str().unwrap();
    common::ok(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "duration_s=0.5",
        "--out",
        o,
    ]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_vsasim"))
        .args([
            "run",
            "scenarios/quarter_car_iso_c.toml",
            "--set",
            "duration_s=600",
            "--set",
            "dt_s=0.001",
            "--set",
            "csv_rate_hz=1000",
            "--out",
            o,
        ])
        .current_dir(root())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the run is under way (its time series has started), then kill it.
    // `.partial.PID-SEQ.timeseries.csv` (output::partial_path).
    let prefix = format!(".partial.{}-", child.id());
    let partial_size = || {
        std::fs::read_dir(out.path())
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(&prefix) && n.ends_with(".timeseries.csv")
            })
            .filter_map(|e| e.metadata().ok().map(|m| m.len()))
            .max()
            .unwrap_or(0)
    };
    for _ in 0..200 {
        if partial_size() > 100_000 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let left = files_in(out.path());
    assert!(!left.contains(&"metrics.json".to_string()), "{left:?}");
    assert!(!left.contains(&"timeseries.csv".to_string()), "{left:?}");
    // Partial files, and the killed process's lock (stale: the next run takes it over).
    assert!(
        left.iter()
            .all(|f| f.starts_with(".partial.") || f == ".vsasim.lock"),
        "{left:?}"
    );
    common::ok(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "duration_s=0.5",
        "--out",
        o,
    ]);
    assert_eq!(
        files_in(out.path()),
        vec!["damper_fv_fl.png", "metrics.json", "timeseries.csv"]
    );
}

#[test]
fn an_unwritable_output_is_named_before_the_run() {
    let out = tmp_out();
    let file = out.path().join("a_file");
    std::fs::write(&file, "x").unwrap();
    let target = file.join("sub");
    let err = fails(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--out",
        target.to_str().unwrap(),
    ]);
    assert!(err.contains("a_file"), "{err}");
}

#[test]
fn an_unreachable_viewer_does_not_lose_the_metrics() {
    let out = tmp_out();
    let o = out.path().to_str().unwrap();
    let r = common::vsasim(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "duration_s=0.3",
        "--connect",
        "rerun+http://127.0.0.1:9/proxy",
        "--out",
        o,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(out.path().join("metrics.json").exists());
}

#[test]
fn memory_is_bounded_whatever_the_duration() {
    // A 60 s quarter-car run at 1 ms: 60,000 steps streamed into the metrics, the
    // record capped.
    let sc = Scenario::load(
        &root().join("scenarios/quarter_car_iso_c.toml"),
        &["duration_s=60".into(), "dt_s=0.001".into()],
    )
    .unwrap();
    let setup = RunSetup::load(sc, None).unwrap();
    let r = run(&setup, &mut [], false).unwrap();
    assert!(r.record.samples().len() <= SampleRecord::DEFAULT_CAPACITY);
    // The metrics window starts 0.5 s in (metrics_start_s).
    assert_eq!(r.record.seen(), 59_500);
    let m = run_metrics(&setup, &r);
    assert_eq!(m["steps"], 60_000);
    assert_eq!(m["metrics_steps"], 59_500);
    assert!(m["comfort"]["aw_z_m_s2"].as_f64().unwrap() > 0.1);
}

#[test]
fn broken_vehicle_structures_are_named() {
    let cases: &[(&str, &str, &str, &str)] = &[
        // (file, from, to, expected in the error)
        (
            "vehicles/compact_sedan/vehicle.toml",
            "suspension_joint = \"fr_suspension\"",
            "suspension_joint = \"fl_suspension\"",
            "already used by corner",
        ),
        (
            "vehicles/compact_sedan/vehicle.toml",
            "driven_wheels = [",
            "driven_wheels = [\"rl\", ",
            "listed twice",
        ),
        (
            "vehicles/compact_sedan/compact_sedan.urdf",
            "<parent link=\"fl_carrier\"/>\n    <child link=\"fl_knuckle\"/>",
            "<parent link=\"fl_wheel\"/>\n    <child link=\"fl_knuckle\"/>",
            "cycle",
        ),
        (
            "vehicles/compact_sedan/compact_sedan.urdf",
            "<parent link=\"chassis\"/>\n    <child link=\"fl_carrier\"/>",
            "<parent link=\"chassis\"/>\n    <child link=\"fl_carrier\"/>\n    <origin xyz=\"nan 0 0\"/>",
            "origin",
        ),
    ];
    for (file, from, to, want) in cases {
        let t = tree();
        edit(&t.path().join(file), from, to);
        let err = sedan_error(t.path());
        assert!(err.contains(want), "{file}: {from} → {to}: {err}");
    }
}

#[test]
fn a_chassis_without_mass_is_an_error() {
    let t = tree();
    let p = t.path().join("vehicles/compact_sedan/compact_sedan.urdf");
    let s = std::fs::read_to_string(&p).unwrap();
    // The chassis' mass is the first <mass value=...> in the file.
    let i = s.find("<mass value=\"").unwrap() + "<mass value=\"".len();
    let j = i + s[i..].find('"').unwrap();
    std::fs::write(&p, format!("{}0{}", &s[..i], &s[j..])).unwrap();
    let err = sedan_error(t.path());
    assert!(err.contains("chassis") && err.contains("mass"), "{err}");
}

#[test]
fn zero_wheelbase_is_an_error() {
    let t = tree();
    let p = t.path().join("vehicles/compact_sedan/compact_sedan.urdf");
    let s = std::fs::read_to_string(&p).unwrap();
    // Move every rear suspension joint's origin to x = the front's: find their x values.
    let front_x = s
        .split("name=\"fl_suspension\"")
        .nth(1)
        .and_then(|r| r.split("xyz=\"").nth(1))
        .and_then(|r| r.split(' ').next())
        .unwrap()
        .to_string();
    let mut out = String::new();
    for (k, part) in s.split("<joint name=\"").enumerate() {
        if k > 0 {
            out += "<joint name=\"";
        }
        if part.starts_with("rl_suspension") || part.starts_with("rr_suspension") {
            let a = part.find("xyz=\"").unwrap() + 5;
            let b = a + part[a..].find(' ').unwrap();
            out += &format!("{}{front_x}{}", &part[..a], &part[b..]);
        } else {
            out += part;
        }
    }
    std::fs::write(&p, out).unwrap();
    let err = sedan_error(t.path());
    assert!(err.contains("wheelbase"), "{err}");
}

#[test]
fn a_section_file_with_its_own_friction_or_obstacles_is_rejected() {
    let t = tree();
    let r = t.path().join("roads");
    std::fs::write(
        r.join("part.toml"),
        "friction = 0.3\n[surface]\nkind = \"flat\"\n",
    )
    .unwrap();
    std::fs::write(
        r.join("sections.toml"),
        "[surface]\nkind = \"sections\"\n[[surface.sections]]\nstart_m = 0.0\nfile = \"part.toml\"\n",
    )
    .unwrap();
    let o = vsasim_in(
        t.path(),
        &[
            "road",
            "roads/sections.toml",
            "--length-m",
            "10",
            "--out",
            "o",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("part.toml") && err.contains("friction"),
        "{err}"
    );
}

#[test]
fn bench_and_rig_ranges_are_checked_with_their_limit() {
    let out = tmp_out();
    let o = out.path().to_str().unwrap();
    let err = fails(&[
        "dyno",
        "fv",
        "vsa",
        "--mode",
        "hard",
        "--stroke-mm",
        "200",
        "--out",
        o,
    ]);
    assert!(err.contains("beyond the damper's travel"), "{err}");
    let err = fails(&[
        "dyno",
        "fs",
        "vsa",
        "--stroke-mm",
        "30",
        "--frequency-hz",
        "400",
        "--out",
        o,
    ]);
    assert!(err.contains("--frequency-hz"), "{err}");
    let err = fails(&[
        "rig",
        "vehicles/quarter_car",
        "--frequencies-hz",
        "1,600",
        "--out",
        o,
    ]);
    assert!(err.contains("600") && err.contains("50 Hz"), "{err}");
    let err = fails(&[
        "rig",
        "vehicles/quarter_car",
        "--frequencies-hz",
        "1",
        "--amplitude-mm",
        "200",
        "--out",
        o,
    ]);
    assert!(err.contains("travel to its nearest stop"), "{err}");
}

#[test]
fn compare_rejects_the_same_damper_twice() {
    let out = tmp_out();
    let err = fails(&[
        "compare",
        "scenarios/quarter_car_bump.toml",
        "--dampers",
        "vsa,passive_hard,vsa",
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert!(err.contains("named twice"), "{err}");
}

#[test]
fn built_in_dampers_do_not_depend_on_the_current_directory() {
    // A directory holding a broken file where the built-in `vsa` lives in the project.
    let d = tempfile::tempdir().unwrap();
    let fake: PathBuf = d.path().join("vehicles/dampers");
    std::fs::create_dir_all(&fake).unwrap();
    std::fs::write(
        fake.join("vsa_li2018.toml"),
        "kind = \"vsa\"\nbroken = true\n",
    )
    .unwrap();
    let o = vsasim_in(
        d.path(),
        &["dyno", "fv", "vsa", "--mode", "hard", "--out", "o"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_guard_sees_joint_separation_and_energy_growth_in_the_world() {
    // The world itself spoiled: the carrier torn off its joint, then flung at 45 m/s
    // (37 kg: 37 kJ against the bound of 50 J per kg of the 400 kg quarter car).
    use rapier3d_f64::glamx::DVec3;
    let (mut r, s, guard) = quarter_car_one_step();
    let (carrier, _) = r.world.link_body("fl_carrier").unwrap();
    let b = &mut r.world.world.bodies[carrier];
    let p = b.translation();
    b.set_translation(p + DVec3::new(0.0, 0.1, 0.0), true);
    let e = guard.check(&s, &r.world).unwrap_err().to_string();
    assert!(e.contains("constraint violation"), "{e}");
    let b = &mut r.world.world.bodies[carrier];
    b.set_translation(p, true);
    b.set_linvel(DVec3::new(0.0, 0.0, 45.0), true);
    let e = guard.check(&s, &r.world).unwrap_err().to_string();
    assert!(e.contains("kinetic energy relative to the chassis"), "{e}");
}
