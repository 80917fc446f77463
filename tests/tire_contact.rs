//! Tyre–road contact against independent references: the tandem cams' effective road
//! over a step against the closed-form resting height of a superellipse on a step
//! (the construction of Schmeitz 2004 / Pacejka ch. 10), the effective road on a long
//! wave equal to the road, and peak wheel loads over a cleat and a pothole below the
//! point follower's.

use std::path::{Path, PathBuf};

use vsasim::contact::TandemCams;
use vsasim::road::{Obstacle, ObstacleShape, RoadModel, Surface};
use vsasim::sim::{Run, RunSetup, Scenario};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn cams() -> TandemCams {
    // The shipped 205/60R15 at its nominal load: a_e = b_e = R0, c_e = 1.8, l_s = 0.8 a.
    let t = vsasim::tire::TireParams::load(&root().join("vehicles/tires/pacejka_205_60r15.toml"))
        .unwrap();
    t.tandem_cams(t.nominal_load_n / t.vertical_stiffness_n_m)
}

fn step_road(at_m: f64, h: f64) -> RoadModel {
    RoadModel {
        name: "step".into(),
        surface: Surface::Flat,
        // Full height from `at_m` on (the 1 µm ramp ends there).
        obstacles: vec![Obstacle {
            start_m: at_m - 1e-6,
            y_range_m: None,
            shape: ObstacleShape::Step {
                height_m: h,
                transition_m: 1e-6,
            },
        }]
        .into(),
        friction: 1.0,
    }
}

/// Closed form: a cam whose centre is `d` before a step of height `h` rests at
/// `max(0, h − rise(d))`, `rise(ξ) = b − b(1 − (ξ/a)^c)^(1/c)`; past the edge at `h`.
fn one_cam(c: &TandemCams, d: f64, h: f64) -> f64 {
    if d <= 0.0 {
        return h;
    }
    let u = (d / c.half_length_m).min(1.0);
    let rise = c.half_height_m * (1.0 - (1.0 - u.powf(c.exponent)).powf(1.0 / c.exponent));
    (h - rise).max(0.0)
}

#[test]
fn effective_road_over_a_step_matches_the_closed_form_cam_and_starts_ahead_of_it() {
    let c = cams();
    let (edge, h) = (10.0, 0.02);
    let road = step_road(edge, h);
    let half = 0.5 * c.spacing_m;
    let reach_front = edge - half - c.reach_m().min(c.half_length_m);
    let mut prev = -1.0;
    let mut first_rise = None;
    for i in 0..=600 {
        let x = edge - 0.3 + i as f64 * 0.001;
        let e = c.contact(&road, x, 0.0, [1.0, 0.0]);
        let want = 0.5 * (one_cam(&c, edge - (x + half), h) + one_cam(&c, edge - (x - half), h));
        // Road samples every 1 cm: the edge sits on a sample, the closed form is exact.
        assert!(
            (e.height_m - want).abs() < 2e-4,
            "x = {x:.3}: effective height {} vs closed form {want}",
            e.height_m
        );
        assert!(e.height_m >= prev - 1e-12, "not monotone at x = {x}");
        prev = e.height_m;
        if first_rise.is_none() && e.height_m > 1e-5 {
            first_rise = Some(x);
        }
        assert!(e.height_m <= h + 1e-12);
    }
    // The response begins ahead of the edge — by the cam's reach plus half the spacing
    // (≈ 11 cm for this tyre) — where a point contact would see nothing until the edge.
    let start = first_rise.unwrap();
    assert!(
        start < edge - 0.08,
        "response starts at {start}, edge at {edge}"
    );
    assert!(
        (start - reach_front).abs() < 0.015,
        "starts {start} vs {reach_front}"
    );
    // Its slope is bounded by the cam's, not the edge's (vertical).
    let slope_max = (0..=600)
        .map(|i| {
            let x = edge - 0.3 + i as f64 * 0.001;
            c.contact(&road, x, 0.0, [1.0, 0.0]).normal
        })
        .map(|n| (n[0] / n[2]).abs())
        .fold(0.0, f64::max);
    assert!(slope_max < 0.5, "effective slope up to {slope_max}");
}

#[test]
fn on_a_long_wave_the_effective_road_is_the_road() {
    let c = cams();
    let road = RoadModel {
        name: "sine".into(),
        surface: Surface::Sine {
            amplitude_m: 0.02,
            wavelength_m: 20.0,
        },
        obstacles: Vec::new().into(),
        friction: 1.0,
    };
    use vsasim::road::Road;
    for i in 0..200 {
        let x = i as f64 * 0.137;
        let e = c.contact(&road, x, 0.3, [1.0, 0.0]);
        let z = road.height_m(x, 0.3);
        assert!(
            (e.height_m - z).abs() < 2e-5,
            "x {x}: {} vs {z}",
            e.height_m
        );
        let n = road.normal(x, 0.3);
        assert!(
            (e.normal[0] - n[0]).abs() < 1e-3,
            "x {x}: normal {:?} vs {n:?}",
            e.normal
        );
    }
    // Heading at 30° to the road: the same along the wheel's own direction.
    let (s, co) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
    let e = c.contact(&road, 3.3, 1.0, [co, s]);
    assert!((e.height_m - road.height_m(3.3, 1.0)).abs() < 2e-5);
}

fn peak_fz(scenario: &str, contact: &str, corner: usize) -> (f64, f64) {
    let sc = Scenario::load(
        &root().join(scenario),
        &[format!("tire_contact=\"{contact}\"")],
    )
    .unwrap();
    let setup = RunSetup::load(sc, Some("passive_hard")).unwrap();
    let mut r = Run::start(&setup).unwrap();
    let steps = (setup.scenario.duration_s / setup.scenario.dt_s) as usize;
    let (mut fz, mut fx) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        let s = r.step(&setup).unwrap();
        fz = fz.max(s.corners[corner].tire.fz_n);
        fx = fx.max(s.corners[corner].tire.fx_n.abs());
    }
    (fz, fx)
}

#[test]
fn over_a_cleat_and_a_pothole_the_peak_load_stays_below_the_point_follower() {
    let (env, env_fx) = peak_fz("scenarios/quarter_car_cleat_30kph.toml", "enveloping", 0);
    let (point, point_fx) = peak_fz("scenarios/quarter_car_cleat_30kph.toml", "point", 0);
    assert!(
        env < point,
        "cleat: enveloping {env:.0} N vs point {point:.0} N"
    );
    assert!(
        env > 4000.0,
        "cleat: the cleat must still be felt ({env:.0} N)"
    );
    eprintln!(
        "cleat peak Fz: enveloping {env:.0} N, point {point:.0} N; |Fx| {env_fx:.0} / {point_fx:.0} N"
    );
    let (env, env_fx) = peak_fz("scenarios/pothole_40kph.toml", "enveloping", 0);
    let (point, point_fx) = peak_fz("scenarios/pothole_40kph.toml", "point", 0);
    eprintln!(
        "pothole peak Fz: enveloping {env:.0} N, point {point:.0} N; |Fx| {env_fx:.0} / {point_fx:.0} N"
    );
    assert!(
        env < point,
        "pothole: enveloping {env:.0} N vs point {point:.0} N"
    );
    assert!(
        env_fx < point_fx,
        "pothole: |Fx| enveloping {env_fx:.0} vs point {point_fx:.0}"
    );
}
