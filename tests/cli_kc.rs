//! `vsasim kc`: the kinematics report of the shipped sedan's hardpoints (Chrono BMW E90).
//! The solver itself is checked in `kinematics` against the graphical instant-centre
//! constructions (double wishbone, strut) and against RK4 integration of its velocity field.

mod common;
use common::{ok, vsasim};

#[test]
fn kc_reports_roll_centres_roll_stiffness_and_camber_gain() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let j: serde_json::Value = serde_json::from_str(&ok(&[
        "kc",
        "vehicles/compact_sedan",
        "--travel-mm",
        "60",
        "--json",
        "--out",
        out,
    ]))
    .unwrap();
    for p in [
        "/axles/front/roll_centre_height_m",
        "/axles/rear/roll_centre_height_m",
        "/axles/front/track_m",
        "/axles/rear/roll_stiffness_n_m_per_rad",
        "/corners/fl/camber_gain_deg_per_m",
        "/corners/rr/camber_gain_deg_per_m",
        "/pitch/anti_dive_front_pct",
    ] {
        assert!(
            j.pointer(p)
                .and_then(|v| v.as_f64())
                .is_some_and(f64::is_finite),
            "{p}: {j}"
        );
    }
    // At design (no static camber in the hardpoints) the contact points lie under the
    // wheel centres: the track is twice the wheel centre's y (Chrono: 2 × 0.750062).
    let t = j["axles"]["front"]["track_m"].as_f64().unwrap();
    assert!((t - 2.0 * 0.750062).abs() < 1e-9, "{t}");
    // Roll stiffness from springs and bar: t² (k_w,l + k_w,r)/4 + k_arb t².
    let kw = j["corners"]["fl"]["wheel_rate_n_m"].as_f64().unwrap();
    let k = j["axles"]["front"]["roll_stiffness_n_m_per_rad"]
        .as_f64()
        .unwrap();
    let arb = vsasim::vehicle::VehicleConfig::load(
        &common::root().join("vehicles/compact_sedan/vehicle.toml"),
    )
    .unwrap()
    .anti_roll_bar_front_n_m;
    let hand = t * t * (2.0 * kw) / 4.0 + arb * t * t;
    assert!((k / hand - 1.0).abs() < 1e-9, "{k} vs {hand}");
    // Left and right are mirror images.
    let (l, r) = (&j["corners"]["rl"], &j["corners"]["rr"]);
    assert!(
        (l["camber_gain_deg_per_m"].as_f64().unwrap()
            - r["camber_gain_deg_per_m"].as_f64().unwrap())
        .abs()
            < 1e-6
    );
    for f in [
        "kc.json",
        "kc_fl.csv",
        "kc_roll_centre_front.csv",
        "kc_front_camber.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
}

#[test]
fn kc_without_hardpoints_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let o = vsasim(&[
        "kc",
        "vehicles/quarter_car",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("no [kinematics.front]"), "{err}");
}
