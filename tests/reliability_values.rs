//! Issue 25 §3, "nothing silently ignored or absurd": one test per class of input that used
//! to be ignored, accepted although physically impossible, or reported vaguely. Each runs
//! the binary on a copy of the shipped files with one thing changed and checks that the
//! run is refused (no panic) with a message naming the file, key or flag and the reason,
//! or, for elements the model does not read, that it runs and names them.

mod common;
use common::{root, vsasim};
use std::path::{Path, PathBuf};

/// Run the binary, expect a clean refusal (exit 1, no panic), return stderr.
fn refused(args: &[&str]) -> String {
    let o = vsasim(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "vsasim {args:?} succeeded:\n{err}");
    assert!(
        !err.contains("panicked"),
        "vsasim {args:?} panicked:\n{err}"
    );
    err
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let t = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &t);
        } else {
            std::fs::copy(e.path(), t).unwrap();
        }
    }
}

/// A copy of `vehicles/` in a temporary directory, with `edit` applied to one file.
fn vehicles_with(file: &str, edit: impl Fn(String) -> String) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&root().join("vehicles"), &dir.path().join("vehicles"));
    let p = dir.path().join("vehicles").join(file);
    let text = std::fs::read_to_string(&p).unwrap();
    let changed = edit(text.clone());
    assert_ne!(changed, text, "the edit of {file} changed nothing");
    std::fs::write(&p, changed).unwrap();
    let v = dir.path().join("vehicles");
    (dir, v)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn keys_given_to_a_kind_that_takes_none_are_refused() {
    // `[steering] kind = "none"` with the step's keys still there.
    let e = refused(&[
        "run",
        "scenarios/step_steer_80kph.toml",
        "--set",
        "steering.kind=none",
        "--out",
        s(&tempfile::tempdir().unwrap().path().join("o")),
    ]);
    assert!(e.contains("angle_deg") && e.contains("steering"), "{e}");
    // `[surface] kind = "flat"` with an ISO surface's class and seed.
    let d = tempfile::tempdir().unwrap();
    let road = d.path().join("flat.toml");
    std::fs::write(
        &road,
        "name = \"flat\"\n[surface]\nkind = \"flat\"\nclass = \"C\"\nseed = 3\n",
    )
    .unwrap();
    let e = refused(&[
        "road",
        s(&road),
        "--length-m",
        "10",
        "--out",
        s(&d.path().join("o")),
    ]);
    assert!(e.contains("class") && e.contains("surface"), "{e}");
}

#[test]
fn a_tir_key_given_twice_with_two_values_is_refused() {
    let (_d, v) = vehicles_with("tires/pacejka_205_60r15.tir", |t| {
        t.replace(
            "PKY1                     = -14.95",
            "PKY1                     = -14.95\nPKY1 = -10.0",
        )
    });
    let out = tempfile::tempdir().unwrap();
    let e = refused(&[
        "tire",
        "curves",
        s(&v.join("tires/pacejka_205_60r15.tir")),
        "--loads-n",
        "4000",
        "--slip-angles-deg",
        "0,5",
        "--slip-ratios",
        "0,0.1",
        "--out",
        s(out.path()),
    ]);
    assert!(e.contains("PKY1") && e.contains("given again"), "{e}");
}

#[test]
fn a_lateral_force_in_the_wrong_direction_pky1_positive_is_refused() {
    let (_d, v) = vehicles_with("tires/pacejka_205_60r15.tir", |t| {
        t.replace(
            "PKY1                     = -14.95",
            "PKY1                     = 14.95",
        )
    });
    let out = tempfile::tempdir().unwrap();
    let e = refused(&[
        "tire",
        "curves",
        s(&v.join("tires/pacejka_205_60r15.tir")),
        "--loads-n",
        "4000",
        "--slip-angles-deg",
        "0,5",
        "--slip-ratios",
        "0,0.1",
        "--out",
        s(out.path()),
    ]);
    assert!(e.contains("pky1") && e.contains("negative"), "{e}");
}

#[test]
fn urdf_mimic_is_refused_and_unread_elements_are_named() {
    let (_d, v) = vehicles_with("compact_sedan/compact_sedan.urdf", |t| {
        let at = t.find("<joint name=\"fr_steer\"").unwrap();
        let close = at + t[at..].find("</joint>").unwrap();
        format!(
            "{}<mimic joint=\"fl_steer\" multiplier=\"1\"/>\n{}",
            &t[..close],
            &t[close..]
        )
    });
    let e = refused(&["vehicle", "info", s(&v.join("compact_sedan/vehicle.toml"))]);
    assert!(e.contains("fr_steer") && e.contains("<mimic>"), "{e}");
    // A <transmission> block (ROS control): read by nothing, named on stderr.
    let (_d, v) = vehicles_with("compact_sedan/compact_sedan.urdf", |t| {
        t.replace(
            "</robot>",
            "  <transmission name=\"t\"><type>x</type></transmission>\n</robot>",
        )
    });
    let o = vsasim(&["vehicle", "info", s(&v.join("compact_sedan/vehicle.toml"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("<transmission>") && err.contains("not used"),
        "{err}"
    );
}

#[test]
fn a_suspension_axis_against_the_corners_geometry_is_refused() {
    // The quarter car's slider along x: its "bump travel" would be fore-aft.
    let (_d, v) = vehicles_with("quarter_car/quarter_car.urdf", |t| {
        let at = t.find("<joint name=\"fl_suspension\"").unwrap();
        let axis = at + t[at..].find("<axis xyz=\"0 0 1\"/>").unwrap();
        format!(
            "{}<axis xyz=\"1 0 0\"/>{}",
            &t[..axis],
            &t[axis + "<axis xyz=\"0 0 1\"/>".len()..]
        )
    });
    let e = refused(&["vehicle", "info", s(&v.join("quarter_car/vehicle.toml"))]);
    assert!(e.contains("fl_suspension") && e.contains("vertical"), "{e}");
}

#[test]
fn a_steering_program_on_the_quarter_car_is_refused() {
    let out = tempfile::tempdir().unwrap();
    let e = refused(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "steering.kind=step",
        "--set",
        "steering.start_s=1",
        "--set",
        "steering.angle_deg=20",
        "--set",
        "steering.rate_deg_s=100",
        "--out",
        s(&out.path().join("o")),
    ]);
    assert!(
        e.contains("cannot steer") && e.contains("quarter_car"),
        "{e}"
    );
    assert!(!out.path().join("o/metrics.json").exists());
}

#[test]
fn impossible_static_states_are_refused() {
    // A load case whose centre of mass lies 10 m ahead of the car.
    let (d, v) = vehicles_with("compact_sedan/vehicle.toml", |t| {
        t + "\n[load_cases.anvil]\nitems = [{ name = \"anvil\", mass_kg = 3000.0, cg_m = [10.0, 0.0, 0.0] }]\n"
    });
    let sc = d.path().join("s.toml");
    std::fs::write(
        &sc,
        format!(
            "vehicle = {:?}\nroad = {:?}\nduration_s = 1.0\nload_case = \"anvil\"\n[speed]\nkind = \"hold\"\nspeed_kph = 50.0\n",
            v.join("compact_sedan/vehicle.toml"),
            root().join("roads/flat.toml")
        ),
    )
    .unwrap();
    let e = refused(&["run", s(&sc), "--out", s(&d.path().join("o"))]);
    assert!(
        e.contains("centre of mass") && e.contains("ahead of"),
        "{e}"
    );
    // A 5 t quarter car on a 4 kN tyre.
    let (_d, v) = vehicles_with("quarter_car/quarter_car.urdf", |t| {
        t.replace("<mass value=\"362.5\"/>", "<mass value=\"5000\"/>")
    });
    let e = refused(&["vehicle", "info", s(&v.join("quarter_car/vehicle.toml"))]);
    assert!(e.contains("nominal load") && e.contains("4000 N"), "{e}");
    // A sedan of a few kilograms: its wheels barely touch the road.
    let (_d, v) = vehicles_with("compact_sedan/compact_sedan.urdf", |t| {
        // Every link's mass over 300, at least 0.5 kg (a wheel carrier must carry 1 kg):
        // 10.8 kg in all.
        let mut out = String::new();
        let mut rest = t.as_str();
        while let Some(i) = rest.find("<mass value=\"") {
            let (head, tail) = rest.split_at(i + "<mass value=\"".len());
            let end = tail.find('"').unwrap();
            let m: f64 = tail[..end].parse().unwrap();
            out += head;
            out += &format!("{}", (m / 300.0).max(0.5));
            rest = &tail[end..];
        }
        out + rest
    });
    let e = refused(&["vehicle", "info", s(&v.join("compact_sedan/vehicle.toml"))]);
    assert!(e.contains("barely touches"), "{e}");
}

#[test]
fn a_speed_program_the_drive_cannot_hold_is_refused() {
    let (d, v) = vehicles_with("compact_sedan/vehicle.toml", |t| {
        t.replace("max_drive_torque_nm = 3500.0", "max_drive_torque_nm = 0.0")
    });
    let sc = d.path().join("s.toml");
    std::fs::write(
        &sc,
        format!(
            "vehicle = {:?}\nroad = {:?}\nduration_s = 5.0\n[speed]\nkind = \"hold\"\nspeed_kph = 100.0\n",
            v.join("compact_sedan/vehicle.toml"),
            root().join("roads/flat.toml")
        ),
    )
    .unwrap();
    let e = refused(&["run", s(&sc), "--out", s(&d.path().join("o"))]);
    assert!(
        e.contains("speed.speed_kph") && e.contains("cannot hold"),
        "{e}"
    );
}

fn road_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("r.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn road_heights_without_a_physical_range_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let sample = |road: &Path| {
        refused(&[
            "road",
            s(road),
            "--length-m",
            "10",
            "--out",
            s(&d.path().join("o")),
        ])
    };
    let e = sample(&road_file(
        d.path(),
        "name = \"s\"\n[surface]\nkind = \"sine\"\namplitude_m = 1e9\nwavelength_m = 10.0\n",
    ));
    assert!(e.contains("amplitude_m"), "{e}");
    // A gentle amplitude on a short wavelength: a 60° flank.
    let e = sample(&road_file(
        d.path(),
        "name = \"s\"\n[surface]\nkind = \"sine\"\namplitude_m = 0.5\nwavelength_m = 1.8\n",
    ));
    assert!(e.contains("flank"), "{e}");
    let csv = d.path().join("p.csv");
    std::fs::write(&csv, "x_m,z_left_m,z_right_m\n0,0,0\n1,1e6,0\n2,0,0\n").unwrap();
    let e = sample(&road_file(
        d.path(),
        "name = \"c\"\n[surface]\nkind = \"csv\"\nfile = \"p.csv\"\n",
    ));
    assert!(e.contains("z_left_m") && e.contains("metres"), "{e}");
    // Twenty 0.4 m steps one after another: an 8 m wall.
    let mut t = String::from("name = \"w\"\n[surface]\nkind = \"flat\"\n");
    for i in 0..20 {
        t += &format!(
            "[[obstacles]]\nstart_m = {}\nshape = \"step\"\nheight_m = 0.4\ntransition_m = 0.05\n",
            10.0 + 0.1 * f64::from(i)
        );
    }
    let e = sample(&road_file(d.path(), &t));
    assert!(e.contains("together") && e.contains("obstacles[1]"), "{e}");
    // A step up and a step down later return to the road: accepted.
    let ok = "name = \"p\"\n[surface]\nkind = \"flat\"\n[[obstacles]]\nstart_m = 5\nshape = \"step\"\nheight_m = 0.4\ntransition_m = 0.1\n[[obstacles]]\nstart_m = 8\nshape = \"step\"\nheight_m = -0.4\ntransition_m = 0.1\n";
    let o = vsasim(&[
        "road",
        s(&road_file(d.path(), ok)),
        "--length-m",
        "10",
        "--out",
        s(&d.path().join("o2")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn shim_comfort_and_rig_values_without_a_physical_range_are_refused() {
    let shim = |t: &str, p: &str| {
        refused(&[
            "shim",
            "--inner-radius-mm",
            "5",
            "--outer-radius-mm",
            "15",
            "--thickness-mm",
            t,
            "--pressure-mpa",
            p,
        ])
    };
    assert!(shim("1e-300", "1").contains("--thickness-mm"));
    // 50 MPa on a 0.2 mm shim: hundreds of millimetres of "deflection".
    assert!(shim("0.2", "50").contains("small-deflection"));
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("a.csv");
    let mut t = String::from("time_s,a\n");
    for i in 0..1000 {
        t += &format!(
            "{},{}\n",
            f64::from(i) * 0.001,
            if i == 500 { 1e200 } else { 0.1 }
        );
    }
    std::fs::write(&csv, t).unwrap();
    let e = refused(&[
        "metrics",
        "comfort",
        "--input",
        s(&csv),
        "--column",
        "a",
        "--weighting",
        "wk",
    ]);
    assert!(e.contains("1000 g"), "{e}");
    let e = refused(&[
        "rig",
        "vehicles/quarter_car",
        "--frequencies-hz",
        "1,10",
        "--amplitude-mm",
        "1e-9",
        "--out",
        s(&d.path().join("rig")),
    ]);
    assert!(
        e.contains("--amplitude-mm") && e.contains("residual"),
        "{e}"
    );
}

#[test]
fn vague_errors_are_made_clear() {
    let d = tempfile::tempdir().unwrap();
    // An empty vehicle path.
    let sc = d.path().join("e.toml");
    std::fs::write(
        &sc,
        "vehicle = \"\"\nroad = \"../roads/flat.toml\"\nduration_s = 1.0\n[speed]\nkind = \"hold\"\nspeed_kph = 10.0\n",
    )
    .unwrap();
    let e = refused(&["run", s(&sc), "--out", s(&d.path().join("o"))]);
    assert!(e.contains("`vehicle`") && e.contains("empty path"), "{e}");
    // A --set value of the wrong type names the flag and the key, not the table.
    let e = refused(&[
        "run",
        "scenarios/quarter_car_bump.toml",
        "--set",
        "speed.speed_kph=fast",
        "--out",
        s(&d.path().join("o")),
    ]);
    assert!(
        e.contains("--set speed.speed_kph=fast") && e.contains("`speed.speed_kph`"),
        "{e}"
    );
    // Two dampers of one file name from different directories.
    for (sub, c) in [("a", 2000), ("b", 3000)] {
        std::fs::create_dir_all(d.path().join(sub)).unwrap();
        std::fs::write(
            d.path().join(sub).join("soft.toml"),
            format!("kind = \"linear\"\ncoefficient_n_s_m = {c}.0\n"),
        )
        .unwrap();
    }
    let dampers = format!(
        "{},{}",
        d.path().join("a/soft.toml").display(),
        d.path().join("b/soft.toml").display()
    );
    let e = refused(&[
        "compare",
        "scenarios/quarter_car_bump.toml",
        "--dampers",
        &dampers,
        "--out",
        s(&d.path().join("c")),
    ]);
    assert!(e.contains("different files with one name"), "{e}");
    // kc past the linkage's reach names the axle, the travel and the reach.
    let e = refused(&[
        "kc",
        "vehicles/compact_sedan/vehicle.toml",
        "--travel-mm",
        "200",
        "--out",
        s(&d.path().join("kc")),
    ]);
    assert!(
        e.contains("kinematics.") && e.contains("200 mm") && e.contains("solves from"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------
// Issue 25, second round: a rest state outside the strokes, `dyno sensitivity` of a damper
// without VSA hydraulics, byte-order marks and invisible characters, errors that echo
// unrelated files.

/// A scenario of `quarter_car_bump`'s road and speed for the vehicle file `vehicle`.
fn scenario_for(dir: &Path, vehicle: &Path) -> PathBuf {
    let sc = dir.join("s.toml");
    std::fs::write(
        &sc,
        format!(
            "vehicle = {:?}\nroad = {:?}\nduration_s = 0.3\n[speed]\nkind = \"hold\"\nspeed_kph = 10.0\n",
            vehicle,
            root().join("roads/flat.toml")
        ),
    )
    .unwrap();
    sc
}

/// A spring preloaded with 100 kN drives the quarter car's wheel into its rebound stop:
/// with the VSA's damping it comes to rest on the stop's elastomer (a note), with a weak
/// linear damper it chatters at the stop's near-solid end and never comes to rest, its
/// damper beyond the end of its travel. That run used to start anyway and "diverge" at
/// its first step; it is refused with the corner, the damper, the position, the stroke
/// and what to change, by `run` and `vehicle info` alike.
#[test]
fn a_vehicle_that_cannot_rest_inside_its_strokes_is_refused() {
    let preload = |t: String| t.replace("spring_preload_n = 3641.5", "spring_preload_n = 100000.0");
    // A 3 mm rebound stop, the shortest accepted: the preload drives the wheel through it
    // (with the settle's relaxation a 10 mm stop holds, on a note, as the VSA's below).
    let (d, v) = vehicles_with("quarter_car/vehicle.toml", |t| {
        preload(t)
            .replace("damper = \"vsa\"", "damper = \"linear:1000\"")
            .replace(
                "rebound_stop_travel_m = 0.010",
                "rebound_stop_travel_m = 0.003",
            )
    });
    let vehicle = v.join("quarter_car/vehicle.toml");
    let sc = scenario_for(d.path(), &vehicle);
    for e in [
        refused(&["run", s(&sc), "--out", s(&d.path().join("o"))]),
        refused(&["vehicle", "info", s(&vehicle)]),
    ] {
        assert!(
            e.contains("quarter_car/vehicle.toml")
                && e.contains("corners.fl")
                && e.contains("linear_1000")
                && e.contains("did not come to rest")
                && e.contains("spring_preload_n"),
            "{e}"
        );
    }
    assert!(!d.path().join("o/metrics.json").exists());
    // The VSA holds it on the rebound stop, clear of solid: a run, with a note.
    let (d, v) = vehicles_with("quarter_car/vehicle.toml", preload);
    let sc = scenario_for(d.path(), &v.join("quarter_car/vehicle.toml"));
    let o = vsasim(&["run", s(&sc), "--out", s(&d.path().join("o"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("corner fl hangs on its rebound stop at rest"),
        "{err}"
    );
    // The shipped vehicles rest inside their strokes and clear of their stops.
    for v in ["quarter_car", "compact_sedan"] {
        let o = vsasim(&["vehicle", "info", &format!("vehicles/{v}")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success() && !err.contains("note:"), "{v}: {err}");
    }
}

#[test]
fn dyno_sensitivity_of_a_damper_without_vsa_hydraulics_says_which_it_takes() {
    let d = tempfile::tempdir().unwrap();
    let lin = d.path().join("lin.toml");
    std::fs::write(&lin, "kind = \"linear\"\ncoefficient_n_s_m = 1000.0\n").unwrap();
    let fv = d.path().join("fv.csv");
    std::fs::write(&fv, "velocity_m_s,force_n\n-1,-900\n0,0\n1,1700\n").unwrap();
    let sens = |damper: &str| {
        refused(&[
            "dyno",
            "sensitivity",
            damper,
            "--groove-diameter-mm",
            "3",
            "--out",
            s(&d.path().join("o")),
        ])
    };
    for (damper, what) in [
        ("linear:1000", "a linear damper"),
        (s(&fv), "a force–velocity table"),
        (s(&lin), "kind = \"linear\""),
    ] {
        let e = sens(damper);
        assert!(
            e.contains(&format!("dyno sensitivity {damper}"))
                && e.contains(what)
                && e.contains("hydraulic parameters")
                && e.contains("vsa, passive_soft, passive_hard")
                && e.contains("MODE:FILE.toml")
                && !e.contains("Linear("),
            "{damper}: {e}"
        );
    }
    let e = sens("semi_active:skyhook");
    assert!(e.contains("vsa_li2018.toml"), "{e}");
    // The VSA itself runs.
    let o = vsasim(&[
        "dyno",
        "sensitivity",
        "passive_soft",
        "--groove-diameter-mm",
        "3",
        "--out",
        s(&d.path().join("ok")),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

/// Every text input read with a UTF-8 byte-order mark at its start (as Windows editors
/// write them) loads as without one, and gives the same outputs: scenario, vehicle, URDF,
/// tyre TOML and `.tir`, VSA file, road TOML, CSV road, OpenCRG, road points, F–V table,
/// comfort CSV. (Decided once, in `input::read_bytes_limited`.)
#[test]
fn a_byte_order_mark_is_accepted_by_every_text_input() {
    let d = tempfile::tempdir().unwrap();
    for dir in ["vehicles", "roads", "scenarios"] {
        copy_dir(&root().join(dir), &d.path().join(dir));
    }
    let t = d.path();
    std::fs::write(
        t.join("roads/csv.toml"),
        "name = \"c\"\n[surface]\nkind = \"csv\"\nfile = \"p.csv\"\n",
    )
    .unwrap();
    let mut csv = String::from("x_m,z_left_m,z_right_m\n");
    for i in 0..50 {
        csv += &format!("{i},{:.4},0\n", 0.01 * (f64::from(i) * 0.3).sin());
    }
    std::fs::write(t.join("roads/p.csv"), csv).unwrap();
    std::fs::write(t.join("points.csv"), "x_m,y_m\n1,0\n2.5,0.5\n").unwrap();
    std::fs::write(
        t.join("fv.csv"),
        "velocity_m_s,force_n\n-1,-900\n0,0\n1,1700\n",
    )
    .unwrap();
    let mut acc = String::from("time_s,a\n");
    for i in 0..2000 {
        acc += &format!("{},{}\n", f64::from(i) * 1e-3, 0.1 * f64::from(i % 7));
    }
    std::fs::write(t.join("acc.csv"), acc).unwrap();
    let vsa = format!("vsa:{}", s(&t.join("vehicles/dampers/vsa_li2018.toml")));
    let commands: Vec<(&str, Vec<String>, &str)> = vec![
        (
            "run",
            vec![
                "run".into(),
                s(&t.join("scenarios/quarter_car_bump.toml")).into(),
                "--set".into(),
                "duration_s=0.3".into(),
                "--damper".into(),
                vsa.clone(),
            ],
            "timeseries.csv",
        ),
        (
            "vehicle info",
            vec![
                "vehicle".into(),
                "info".into(),
                s(&t.join("vehicles/compact_sedan")).into(),
                "--json".into(),
            ],
            "",
        ),
        (
            "tire curves",
            vec![
                "tire".into(),
                "curves".into(),
                s(&t.join("vehicles/tires/pacejka_205_60r15.tir")).into(),
                "--loads-n".into(),
                "4000".into(),
                "--slip-angles-deg".into(),
                "0,2,4".into(),
                "--slip-ratios".into(),
                "0,0.1".into(),
            ],
            "lateral.csv",
        ),
        (
            "OpenCRG road",
            vec![
                "road".into(),
                s(&t.join("roads/crg_example.toml")).into(),
                "--length-m".into(),
                "20".into(),
            ],
            "road.csv",
        ),
        (
            "CSV road and points",
            vec![
                "road".into(),
                s(&t.join("roads/csv.toml")).into(),
                "--points".into(),
                s(&t.join("points.csv")).into(),
            ],
            "heights.csv",
        ),
        (
            "F–V table",
            vec![
                "dyno".into(),
                "fv".into(),
                s(&t.join("fv.csv")).into(),
                "--mode".into(),
                "hard".into(),
            ],
            "fv.csv",
        ),
        (
            "comfort CSV",
            vec![
                "metrics".into(),
                "comfort".into(),
                "--input".into(),
                s(&t.join("acc.csv")).into(),
                "--column".into(),
                "a".into(),
                "--weighting".into(),
                "wk".into(),
                "--json".into(),
            ],
            "",
        ),
    ];
    // Each command's output (its stdout, or the file it writes), without and with BOMs.
    let outputs = |tag: &str| -> Vec<String> {
        commands
            .iter()
            .map(|(what, args, file)| {
                let out = t.join(format!("out_{tag}_{}", what.replace(' ', "_")));
                let mut args: Vec<&str> = args.iter().map(String::as_str).collect();
                let out_s = out.to_str().unwrap().to_string();
                if !file.is_empty() {
                    args.extend(["--out", &out_s]);
                }
                let o = vsasim(&args);
                assert!(
                    o.status.success(),
                    "{what} ({tag}): {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                if file.is_empty() {
                    // Paths in the JSON differ by nothing: the same tree.
                    String::from_utf8(o.stdout).unwrap()
                } else {
                    std::fs::read_to_string(out.join(file)).unwrap()
                }
            })
            .collect()
    };
    let plain = outputs("plain");
    let mut with_bom = 0;
    fn prepend_bom(dir: &Path, n: &mut usize) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                prepend_bom(&p, n);
            } else if p.extension().is_some_and(|x| {
                ["toml", "urdf", "tir", "crg", "csv"].contains(&x.to_str().unwrap())
            }) {
                let mut b = BOM.to_vec();
                b.extend(std::fs::read(&p).unwrap());
                std::fs::write(&p, b).unwrap();
                *n += 1;
            }
        }
    }
    for dir in ["vehicles", "roads", "scenarios"] {
        prepend_bom(&t.join(dir), &mut with_bom);
    }
    for f in ["points.csv", "fv.csv", "acc.csv"] {
        let mut b = BOM.to_vec();
        b.extend(std::fs::read(t.join(f)).unwrap());
        std::fs::write(t.join(f), b).unwrap();
    }
    assert!(with_bom > 20, "{with_bom} files");
    let bom = outputs("bom");
    for (((what, _, _), a), b) in commands.iter().zip(&plain).zip(&bom) {
        assert_eq!(a, b, "{what}: the output changed with a BOM");
    }
}

/// An invisible character elsewhere than at a file's start (a BOM inside a number, a
/// no-break space copied with the digits) is named with its code point and column, in a
/// file or on the command line, instead of "not a number" showing nothing wrong.
#[test]
fn invisible_characters_are_named_with_their_column() {
    let d = tempfile::tempdir().unwrap();
    let points = d.path().join("points.csv");
    std::fs::write(&points, "x_m,y_m\n1,0\n\u{feff}2,0\n").unwrap();
    let e = refused(&[
        "road",
        "roads/flat.toml",
        "--points",
        s(&points),
        "--out",
        s(&d.path().join("o")),
    ]);
    assert!(
        e.contains("line 3") && e.contains("U+FEFF") && e.contains("column 1"),
        "{e}"
    );
    let csv = d.path().join("p.csv");
    std::fs::write(
        &csv,
        "x_m,z_left_m,z_right_m\n0,0,0\n1,0\u{a0}.01,0\n2,0,0\n",
    )
    .unwrap();
    let road = road_file(
        d.path(),
        "name = \"c\"\n[surface]\nkind = \"csv\"\nfile = \"p.csv\"\n",
    );
    let e = refused(&[
        "road",
        s(&road),
        "--length-m",
        "2",
        "--out",
        s(&d.path().join("o")),
    ]);
    assert!(
        e.contains("z_left_m") && e.contains("U+00A0") && e.contains("no-break space"),
        "{e}"
    );
    // A TOML number.
    let sc = d.path().join("s.toml");
    std::fs::write(
        &sc,
        std::fs::read_to_string(root().join("scenarios/quarter_car_bump.toml"))
            .unwrap()
            .replacen("duration_s = ", "duration_s = \u{200b}", 1),
    )
    .unwrap();
    let e = refused(&["run", s(&sc), "--out", s(&d.path().join("o"))]);
    assert!(
        e.contains("U+200B") && e.contains("zero-width space"),
        "{e}"
    );
    // A command-line value: refused before parsing, with the flag it belongs to.
    let e = refused(&[
        "road",
        "roads/flat.toml",
        "--length-m",
        "\u{feff}10",
        "--out",
        s(&d.path().join("o")),
    ]);
    assert!(
        e.contains("--length-m") && e.contains("U+FEFF") && e.contains("column 1"),
        "{e}"
    );
}

/// An error shows at most a bounded excerpt of its input, and none of a file that is
/// clearly not what was asked for: a 400 kB single-line file, an unrelated text file given
/// as a scenario, a binary, a 400 kB value of the wrong type.
#[test]
fn errors_never_echo_an_unrelated_file() {
    let d = tempfile::tempdir().unwrap();
    let run = |text: &[u8]| {
        let p = d.path().join("s.toml");
        std::fs::write(&p, text).unwrap();
        refused(&["run", s(&p), "--out", s(&d.path().join("o"))])
    };
    let long = "a".repeat(400_000);
    let e = run(format!("name = \"x\" {long}\n").as_bytes());
    assert!(e.len() < 1000 && e.contains("line 1, column 12"), "{e}");
    let e = run(format!("duration_s = \"{long}\"\n").as_bytes());
    assert!(e.len() < 1000 && e.contains("duration_s"), "{e}");
    // A password file given as a scenario: where and why, not its contents.
    let e = run(b"root:x:0:0:root:/root:/bin/bash\nuser:x:1000:1000::/home/user:/bin/sh\n");
    assert!(
        e.contains("does not begin as TOML") && !e.contains("root:x") && !e.contains("/bin/"),
        "{e}"
    );
    // A binary: said to be one, none of it shown.
    let mut elf = b"\x7fELF\x02\x01\x01\0\0\0\0\0\0\0\0\0secret_symbol".to_vec();
    elf.extend([0xffu8; 64]);
    let e = run(&elf);
    assert!(
        e.contains("not a text file") && !e.contains("ELF") && !e.contains("secret"),
        "{e}"
    );
    // Control characters in a shown line are written visibly, not sent to the terminal.
    let e = run(b"a = 1\nb = \x1b[31m2\n");
    assert!(!e.contains('\x1b') && e.contains("<U+001B>"), "{e}");
}
