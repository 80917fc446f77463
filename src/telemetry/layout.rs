//! The layout a reviewer opens: the 3-D scene following the car and the metrics on the
//! left; on the right, tabs of a few large plots each (overview, one per corner, damper
//! internals, tyres, handling). Every plot shows one quantity, each run in its colour and
//! named by the run; per-corner plots pick their corner's series out of the corner-grouped
//! entities with per-view overrides (the other corners' series transparent and unnamed).

use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::external::re_sdk_types::datatypes;

use super::blueprint::{Container, Kind, Node, View};
use super::{Group, group_of, plot_entity, run_color, scene_root};

/// What the layout is built from.
#[derive(Debug, Clone)]
pub struct LayoutSpec {
    /// Run keys ([`super::run_key`] of the damper names), in run (colour) order.
    pub runs: Vec<String>,
    /// Run names (legends), in the same order.
    pub labels: Vec<String>,
    /// Corner ids, in the order of the corner series.
    pub corners: Vec<String>,
    /// A run that recorded the groove span (a position-sensitive damper), if any.
    pub groove_run: Option<String>,
    /// Duration of the runs, s.
    pub duration_s: f64,
    /// Entity of the text shown beside the scene (metrics, comparison table).
    pub summary: String,
    /// Sideways offset of each run's scene, m.
    pub offsets_y_m: Vec<f32>,
    /// Groove span of each corner's damper (of `groove_run`), mm.
    pub groove_spans_mm: Vec<Option<(f64, f64)>>,
    /// The chassis link (its body's entity is `runs/<run>/vehicle/<link>`).
    pub chassis_link: String,
    /// Half length, width and height of the vehicle (its chassis' largest visual box), m:
    /// the camera's box and distance are sized from it.
    pub vehicle_half_m: [f32; 3],
    /// The corner the overview shows (the one `compare`'s PNGs show: whose piston travels
    /// furthest), index into `corners`.
    pub overview_corner: usize,
    /// The driven paths' extent (x min, x max, y min, y max), m, once the runs are over:
    /// the top-down view is framed on it.
    pub path_bounds_m: Option<[f64; 4]>,
    /// A handling manoeuvre on a flat road (a steering program or a path to follow, no
    /// road input): the overview leads with yaw rate and lateral acceleration instead of
    /// the seat's vertical acceleration, which is ~0 there.
    pub flat_handling: bool,
    /// What each run records (hydraulic damper, semi-active), in run order.
    pub kinds: Vec<super::RunKind>,
    /// Value ranges of the series over the runs (empty before the runs: the viewer then
    /// ranges the axes itself, over every series of an entity, including hidden ones).
    pub ranges: super::SeriesRanges,
}

impl LayoutSpec {
    /// Does any run record signal `signal`?
    fn recorded(&self, signal: &str) -> bool {
        let g = group_of(signal);
        self.kinds.iter().any(|k| k.records(g))
    }
}

/// The axis range of series `series` of `path`, widened to include `extra`, with a margin.
fn axis_range(
    spec: &LayoutSpec,
    g: &Group,
    series: usize,
    extra: Option<(f64, f64)>,
) -> Option<[f64; 2]> {
    let (mut lo, mut hi) = spec.ranges.get(g.path)?.get(series).copied()?;
    if let Some((a, b)) = extra {
        lo = lo.min(a);
        hi = hi.max(b);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    // At least the signal's smallest span, centred on the data.
    let widen = (g.min_span(series, spec.corners.len()) - (hi - lo)).max(0.0) / 2.0;
    lo -= widen;
    hi += widen;
    let pad = (0.05 * (hi - lo))
        .max(1e-3 * lo.abs().max(hi.abs()))
        .max(1e-9);
    Some([lo - pad, hi + pad])
}

/// Runs longer than this open with a trailing window of [`WINDOW_S`] instead of the whole
/// run, s.
pub const LONG_RUN_S: f64 = 20.0;
/// Runs of at least this long are about the oil's warming: the overview shows its
/// temperature over the whole run in place of the roll angle, s.
pub const THERMAL_RUN_S: f64 = 120.0;
/// The visible time window of a long run, s.
pub const WINDOW_S: f64 = 10.0;

/// Direction from the tracked car to the camera (behind, to the right, above); its length
/// does not matter: the distance is [`chase_distance_m`].
pub const CHASE_DIRECTION: [f32; 3] = [-9.0, -8.0, 4.5];

/// How far the chase camera stands from the centre of the cars it keeps in view, m: the
/// viewer's own rule for a tracked entity (1.5 × the radius of the sphere around its
/// bounding box, `re_view_spatial::eye`), applied to the camera-target box. The viewer
/// applies that rule only if the box is loaded on the frame tracking starts (a recording
/// opened from a file is not), and otherwise keeps the blueprint's eye distance; placing
/// the blueprint's eye at this distance gives the same view either way.
pub fn chase_distance_m(box_m: &[[f32; 3]; 2]) -> f32 {
    let [lo, hi] = box_m;
    let half = |i: usize| 0.5 * (hi[i] - lo[i]);
    1.5 * (half(0).powi(2) + half(1).powi(2) + half(2).powi(2)).sqrt()
}

/// The entity the 3-D view's camera tracks (on the middle run's chassis) and the half
/// extents of the box it spans, m: the chase distance is 1.5× the box's half diagonal.
pub fn camera_target(spec: &LayoutSpec) -> (String, [[f32; 3]; 2]) {
    let mid = spec.runs.len().saturating_sub(1) / 2;
    let scene = spec
        .runs
        .get(mid)
        .map(|r| scene_root(r))
        .unwrap_or_default();
    // The box spans every car (offset sideways in the tracked car's frame), so that its
    // centre, which the camera looks at, is the middle of the row of cars.
    let y_mid = spec.offsets_y_m.get(mid).copied().unwrap_or(0.0);
    let (lo, hi) = spec
        .offsets_y_m
        .iter()
        .fold((0.0f32, 0.0f32), |(a, b), &y| {
            (a.min(y - y_mid), b.max(y - y_mid))
        });
    (
        format!("{scene}/vehicle/{}/camera_target", spec.chassis_link),
        {
            let [hx, hy, hz] = spec.vehicle_half_m;
            [
                [-1.1 * hx, lo - 1.3 * hy, -1.5 * hz],
                [1.1 * hx, hi + 1.3 * hy, 1.5 * hz],
            ]
        },
    )
}

/// The query of every run's entity of plotted quantity `path`.
fn plots_query(path: &str) -> String {
    format!("+ plots/{path}/**")
}

/// A time-series view of signal `signal` (of corner `corner`, for a per-corner group),
/// for every run that records it.
fn plot(spec: &LayoutSpec, title: String, signal: &str, corner: usize) -> View {
    plot_with(spec, title, signal, corner, None)
}

/// [`plot`], its axis range widened to include `extra`.
fn plot_with(
    spec: &LayoutSpec,
    title: String,
    signal: &str,
    corner: usize,
    extra: Option<(f64, f64)>,
) -> View {
    let g = group_of(signal);
    let path = g.path;
    let series = g.index(signal, corner, spec.corners.len());
    let n = g.series(spec.corners.len());
    // No origin (a time-series view draws no frames): its contents name the quantity's
    // entities in full, one blueprint component less per plot (~0.7 kB of a recording).
    let mut v = View::new("TimeSeries", title, "").contents(vec![plots_query(path)]);
    if let Some(r) = axis_range(spec, g, series, extra) {
        v = v.property("ScalarAxis", &bp::ScalarAxis::new().with_range(r));
    }
    // The legend: the viewer's own (shown, bottom right). Setting it costs a blueprint
    // entity per plot, ~2 kB of a recording each (130 kB of a single run's 4.8 MB).
    // A long run's fast signals open on a trailing window; the slow ones show it whole
    // (said explicitly: the viewer's own window is a minute around the time cursor).
    let ns = |s: f64| datatypes::TimeInt((s * 1e9) as i64);
    let window = if g.rate == super::Rate::Slow {
        Some((
            datatypes::TimeRangeBoundary::Infinite,
            datatypes::TimeRangeBoundary::Infinite,
        ))
    } else if spec.duration_s > LONG_RUN_S {
        Some((
            datatypes::TimeRangeBoundary::CursorRelative(ns(-WINDOW_S)),
            datatypes::TimeRangeBoundary::CursorRelative(ns(0.0)),
        ))
    } else {
        None
    };
    if let Some((start, end)) = window {
        v = v.property(
            "TimeAxis",
            &bp::TimeAxis::new()
                .with_view_range(bpc::TimeRange(datatypes::TimeRange { start, end })),
        );
    }
    for (i, run) in spec.runs.iter().enumerate() {
        if !spec.kinds.get(i).copied().unwrap_or_default().records(g) {
            continue;
        }
        let [r, g, b] = run_color(i);
        let colors = (0..n).map(|k| {
            if k == series {
                rerun::Color::from_rgb(r, g, b)
            } else {
                rerun::Color::from_unmultiplied_rgba(0, 0, 0, 0)
            }
        });
        let label = spec.labels.get(i).unwrap_or(run);
        let names = (0..n).map(|k| if k == series { label.as_str() } else { "" });
        v = v.override_entity(
            plot_entity(path, run),
            // The run's line width is its entity's own (`super::run_line_width`).
            &rerun::SeriesLines::new()
                .with_colors(colors)
                .with_names(names),
        );
    }
    v
}

/// Piston position of corner `k` with the groove span drawn as two grey lines.
fn piston(spec: &LayoutSpec, k: usize) -> View {
    let c = &spec.corners[k];
    let title = if spec.groove_run.is_some() {
        format!("{c} piston position vs groove span [mm]")
    } else {
        format!("{c} piston position [mm]")
    };
    let span = spec.groove_spans_mm.get(k).copied().flatten();
    let mut v = plot_with(spec, title, "position_mm", k, span);
    if let Some(g) = &spec.groove_run {
        let e = plot_entity("groove_span_mm", g);
        v = v
            .contents(vec![
                plots_query(group_of("position_mm").path),
                format!("+ {e}"),
            ])
            .override_entity(
                e,
                &rerun::SeriesLines::new()
                    .with_colors((0..2 * spec.corners.len()).map(|i| {
                        if i / 2 == k {
                            rerun::Color::from_rgb(170, 170, 170)
                        } else {
                            rerun::Color::from_unmultiplied_rgba(0, 0, 0, 0)
                        }
                    }))
                    .with_names(
                        (0..2 * spec.corners.len())
                            .map(|i| if i / 2 == k { "groove span" } else { "" }),
                    ),
            );
    }
    v
}

/// The overview tab's plots (two columns), of corner `first`: a ride or obstacle run's
/// seat vertical acceleration, roll, piston position and tyre load; a handling manoeuvre on
/// a flat road ([`LayoutSpec::flat_handling`]: the seat's vertical acceleration is ~0
/// there) leads with the steering-wheel angle, yaw rate, lateral acceleration and
/// sideslip, then the piston and the roll that drives it. A thermal run (≥
/// [`THERMAL_RUN_S`]) shows its oil temperature in place of the roll.
fn overview(spec: &LayoutSpec, first: usize) -> Vec<View> {
    let c = &spec.corners[first];
    let roll_or_oil = if spec.duration_s >= THERMAL_RUN_S {
        plot(
            spec,
            format!("{c} oil temperature, whole run [°C]"),
            "oil_temp_c",
            first,
        )
    } else {
        plot(spec, "roll angle [deg]".into(), "roll_deg", 0)
    };
    if spec.flat_handling {
        vec![
            plot(
                spec,
                "steering-wheel angle [deg]".into(),
                "steering_wheel_deg",
                0,
            ),
            plot(spec, "yaw rate [deg/s]".into(), "yaw_rate_deg_s", 0),
            plot(
                spec,
                "lateral acceleration (body) [m/s²]".into(),
                "ay_m_s2",
                0,
            ),
            plot(spec, "sideslip angle [deg]".into(), "sideslip_deg", 0),
            piston(spec, first),
            roll_or_oil,
        ]
    } else {
        vec![
            plot(
                spec,
                "seat vertical acceleration [m/s²]".into(),
                "seat_az_m_s2",
                0,
            ),
            roll_or_oil,
            piston(spec, first),
            plot(spec, format!("{c} tyre load Fz [N]"), "fz_n", first),
        ]
    }
}

fn grid(views: Vec<View>, columns: u32) -> Container {
    Container::new(Kind::Grid, views.into_iter().map(Node::from).collect()).columns(columns)
}

/// The whole layout.
pub fn layout(spec: &LayoutSpec) -> Node {
    let first = spec
        .overview_corner
        .min(spec.corners.len().saturating_sub(1));
    // The first rear corner of a full car (fl, fr, rl, rr), else the first corner.
    let rear = if spec.corners.len() >= 4 { 2 } else { 0 };
    let corner = |k: usize| spec.corners[k].clone();
    let mut tabs: Vec<Node> = Vec::new();
    tabs.push(grid(overview(spec, first), 2).named("overview").into());
    if spec.corners.len() > 1 {
        for k in 0..spec.corners.len() {
            let c = corner(k);
            tabs.push(
                grid(
                    vec![
                        piston(spec, k),
                        plot(spec, format!("{c} damper force [N]"), "force_n", k),
                        plot(
                            spec,
                            format!("{c} damper velocity [m/s]"),
                            "velocity_m_s",
                            k,
                        ),
                        if spec.recorded("bypass_open_fraction") {
                            plot(
                                spec,
                                format!("{c} bypass open fraction [-]"),
                                "bypass_open_fraction",
                                k,
                            )
                        } else {
                            plot(spec, format!("{c} longitudinal force Fx [N]"), "fx_n", k)
                        },
                        plot(spec, format!("{c} tyre load Fz [N]"), "fz_n", k),
                        plot(spec, format!("{c} lateral force Fy [N]"), "fy_n", k),
                    ],
                    2,
                )
                .named(c)
                .into(),
            );
        }
    }
    // Front-left and rear-left side by side, a row per signal.
    let axle_corners: Vec<usize> = if rear != first {
        vec![first, rear]
    } else {
        vec![first]
    };
    let all_corners: Vec<usize> = (0..spec.corners.len()).collect();
    let corner_tab = |name: &str, ks: &[usize], rows: &[(&str, &str)]| -> Node {
        let views = rows
            .iter()
            .filter(|(_, signal)| spec.recorded(signal))
            .flat_map(|&(title, signal)| {
                ks.iter()
                    .map(move |&k| plot(spec, format!("{} {title}", corner(k)), signal, k))
            })
            .collect();
        grid(views, ks.len() as u32).named(name).into()
    };
    tabs.push(corner_tab(
        "damper internals",
        &axle_corners,
        &[
            ("rebound chamber pressure [MPa]", "rebound_pressure_mpa"),
            (
                "compression chamber pressure [MPa]",
                "compression_pressure_mpa",
            ),
            ("bypass open fraction [-]", "bypass_open_fraction"),
            ("damper velocity [m/s]", "velocity_m_s"),
        ],
    ));
    tabs.push(corner_tab(
        "thermal (whole run)",
        &axle_corners,
        &[
            ("oil temperature [°C]", "oil_temp_c"),
            ("damping fade [-]", "damping_fade"),
            ("energy dissipated [kJ]", "energy_dissipated_kj"),
        ],
    ));
    tabs.push(corner_tab(
        "tyres",
        &all_corners,
        &[
            ("tyre load Fz [N]", "fz_n"),
            ("lateral force Fy [N]", "fy_n"),
            ("slip angle [deg]", "slip_angle_deg"),
            ("longitudinal force Fx [N]", "fx_n"),
            ("slip ratio [-]", "slip_ratio"),
        ],
    ));
    let handling = [
        ("speed [m/s]", "speed_m_s"),
        ("steering-wheel angle [deg]", "steering_wheel_deg"),
        ("yaw rate [deg/s]", "yaw_rate_deg_s"),
        ("lateral acceleration (body) [m/s²]", "ay_m_s2"),
        ("sideslip angle [deg]", "sideslip_deg"),
        ("roll angle [deg]", "roll_deg"),
    ];
    tabs.push(
        grid(
            handling
                .iter()
                .map(|&(title, signal)| plot(spec, title.into(), signal, 0))
                .collect(),
            2,
        )
        .named("handling")
        .into(),
    );
    if spec.kinds.iter().any(|k| k.semi_active) {
        tabs.push(corner_tab(
            "control",
            &axle_corners,
            &[
                ("valve command (0 hard, 1 soft) [-]", "valve_command"),
                ("valve open fraction [-]", "valve_open_fraction"),
                ("demanded force [N]", "demanded_force_n"),
                ("achieved force [N]", "achieved_force_n"),
                ("estimated body velocity [m/s]", "est_body_velocity_m_s"),
                ("estimated damper velocity [m/s]", "est_damper_velocity_m_s"),
            ],
        ));
    }
    // The camera follows the middle run's car, so that every car of a comparison is in view.
    let mid = spec.runs.len().saturating_sub(1) / 2;
    let y = spec.offsets_y_m.get(mid).copied().unwrap_or(0.0);
    let (target, target_box) = camera_target(spec);
    let look_m = [0.0, y, 0.0];
    let eye = bp::EyeControls3D::new()
        .with_kind(bpc::Eye3DKind::Orbital)
        .with_position({
            let d = CHASE_DIRECTION;
            let k =
                chase_distance_m(&target_box) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            [
                look_m[0] + k * d[0],
                look_m[1] + k * d[1],
                look_m[2] + k * d[2],
            ]
        })
        .with_look_target(look_m)
        .with_eye_up([0.0, 0.0, 1.0])
        .with_tracking_entity(target);
    let view3d = View::new(
        "3D",
        format!(
            "vehicle (camera follows the car) · {} (white; magenta: in the road plane)",
            super::ARROW_SCALE_LABEL
        ),
        "/",
    )
    .contents(vec!["+ runs/**".into()])
    .property("EyeControls3D", &eye);
    let summary = View::new(
        "TextDocument",
        if spec.runs.len() > 1 {
            "comparison"
        } else {
            "metrics"
        },
        spec.summary.clone(),
    );
    // The run's events (groove exits and entries, wheel lift, the standards' instants, the
    // peak roll): a click on one moves the time cursor there.
    let events = View::new("TextLog", "events (click to go there)", "events");
    // Top-down: the driven paths (each in its run's colour) and the road, from above.
    if let Some([x0, x1, y0, y1]) = spec.path_bounds_m {
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let extent = (x1 - x0).max(y1 - y0).max(10.0);
        let eye = bp::EyeControls3D::new()
            .with_kind(bpc::Eye3DKind::Orbital)
            .with_position([cx as f32, cy as f32, (1.2 * extent) as f32])
            .with_look_target([cx as f32, cy as f32, 0.0])
            .with_eye_up([1.0, 0.0, 0.0]);
        tabs.push(
            View::new("3D", "driven paths, top-down", "/")
                .contents(vec!["+ runs/**".into()])
                .property("EyeControls3D", &eye)
                .into(),
        );
    }
    let left = Container::new(
        Kind::Vertical,
        vec![view3d.into(), summary.into(), events.into()],
    )
    .shares(vec![0.52, 0.28, 0.20]);
    let right = Container::new(Kind::Tabs, tabs);
    Container::new(Kind::Horizontal, vec![left.into(), right.into()])
        .shares(vec![0.42, 0.58])
        .into()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(corners: &[&str], runs: &[&str]) -> LayoutSpec {
        LayoutSpec {
            runs: runs.iter().map(|r| r.to_string()).collect(),
            labels: runs.iter().map(|r| r.to_string()).collect(),
            corners: corners.iter().map(|c| c.to_string()).collect(),
            groove_run: Some(runs[0].to_string()),
            duration_s: 30.0,
            summary: "metrics/comparison".into(),
            offsets_y_m: (0..runs.len()).map(super::super::run_offset_y_m).collect(),
            groove_spans_mm: vec![Some((-17.0, 17.0)); corners.len()],
            chassis_link: "chassis".into(),
            vehicle_half_m: [2.2, 0.9, 0.3],
            overview_corner: 0,
            path_bounds_m: None,
            flat_handling: false,
            kinds: vec![
                super::super::RunKind {
                    hydraulic: true,
                    semi_active: false,
                };
                runs.len()
            ],
            ranges: Default::default(),
        }
    }

    fn count(n: &Node, class: &str) -> usize {
        match n {
            Node::View(v) => usize::from(v.class == class),
            Node::Container(c) => c.children.iter().map(|ch| count(ch, class)).sum(),
        }
    }

    #[test]
    fn every_view_names_a_signal_of_its_group_for_one_and_four_corners() {
        // Group::index panics on a signal a group does not have.
        let full = layout(&spec(
            &["fl", "fr", "rl", "rr"],
            &["vsa", "passive_soft", "passive_hard"],
        ));
        let quarter = layout(&spec(&["qc"], &["vsa"]));
        assert_eq!(count(&full, "3D"), 1);
        assert_eq!(count(&full, "TextDocument"), 1);
        assert_eq!(count(&full, "TextLog"), 1, "the events");
        // overview 4 + four corner tabs of 6 + internals 4×2 + thermal 3×2 + tyres 5×4 +
        // handling 6.
        assert_eq!(count(&full, "TimeSeries"), 4 + 24 + 8 + 6 + 20 + 6);
        // overview 4 + internals 4 + thermal 3 + tyres 5 + handling 6; no per-corner tab.
        assert_eq!(count(&quarter, "TimeSeries"), 4 + 4 + 3 + 5 + 6);
        // A semi-active run adds the control tab: 6 signals × 2 corners.
        let mut sa = spec(&["fl", "fr", "rl", "rr"], &["semi_active_skyhook"]);
        sa.kinds[0].semi_active = true;
        assert_eq!(count(&layout(&sa), "TimeSeries"), 68 + 12);
    }

    /// Issue 24: a handling manoeuvre on a flat road has no ride to show (its seat's
    /// vertical acceleration is ~0); its overview leads with the handling signals.
    #[test]
    fn a_flat_road_manoeuvres_overview_leads_with_handling() {
        let mut s = spec(&["fl", "fr", "rl", "rr"], &["vsa", "passive_soft"]);
        let shown = |s: &LayoutSpec| -> Vec<(String, String)> {
            overview(s, 0)
                .iter()
                .map(|v| (v.name().to_string(), v.queries()[0].clone()))
                .collect()
        };
        let ride = shown(&s);
        assert!(
            ride[0].0.starts_with("seat vertical acceleration"),
            "{ride:?}"
        );
        s.flat_handling = true;
        let handling = shown(&s);
        let origin = |signal: &str| plots_query(group_of(signal).path);
        for (title, signal) in [
            ("steering-wheel angle", "steering_wheel_deg"),
            ("yaw rate", "yaw_rate_deg_s"),
            ("lateral acceleration", "ay_m_s2"),
            ("sideslip angle", "sideslip_deg"),
        ] {
            assert!(
                handling
                    .iter()
                    .any(|(t, o)| t.starts_with(title) && *o == origin(signal)),
                "{title} missing: {handling:?}"
            );
        }
        assert!(
            handling.iter().all(|(t, _)| !t.contains("seat")),
            "{handling:?}"
        );
        // The yaw rate and a_y views pick exactly those series.
        let yaw = overview(&s, 0).remove(1);
        assert_eq!(yaw.overrides.len(), 2, "one pick per run");
        // The whole layout: overview 6 instead of 4.
        assert_eq!(count(&layout(&s), "TimeSeries"), 68 + 2);
    }

    /// The viewer's own time window is a minute around the time cursor: a view of a slow
    /// signal ("whole run") sets the whole timeline, a long run's fast views their trailing
    /// window, a short run's none (it is inside the viewer's).
    #[test]
    fn whole_run_views_say_so_and_long_runs_trail() {
        let mut s = spec(&["fl", "fr", "rl", "rr"], &["vsa"]);
        let has_axis = |v: &View| v.property_names().any(|n| n == "TimeAxis");
        s.duration_s = 7.0;
        assert!(has_axis(&plot(&s, "t".into(), "oil_temp_c", 0)));
        assert!(has_axis(&plot(&s, "t".into(), "speed_m_s", 0)));
        assert!(!has_axis(&plot(&s, "t".into(), "force_n", 0)));
        s.duration_s = 600.0;
        assert!(has_axis(&plot(&s, "t".into(), "force_n", 0)));
        assert!(has_axis(&plot(&s, "t".into(), "roll_deg", 0)));
    }

    #[test]
    fn damper_names_become_single_path_elements() {
        use super::super::run_key;
        assert_eq!(run_key("vsa"), "vsa");
        assert_eq!(run_key("linear:2500"), "linear_2500");
        assert_eq!(
            run_key("passive_hard:dampers/x.toml"),
            "passive_hard_dampers_x_toml"
        );
    }

    #[test]
    fn a_view_shows_only_its_series_in_the_runs_colours() {
        let s = spec(&["fl", "fr", "rl", "rr"], &["vsa", "passive_soft"]);
        let v = plot(&s, "t".into(), "fy_n", 2);
        assert_eq!(v.overrides.len(), 2, "one override per run");
        // fy of rl: signal 2 of the tyre-force group, corner 2 of 4.
        assert_eq!(group_of("fy_n").index("fy_n", 2, 4), 10);
        assert_eq!(
            group_of("sideslip_deg").index("sideslip_deg", 3, 4),
            2,
            "chassis signals are not per corner"
        );
        // A passive run records no hydraulic signals: its views leave it out.
        let mut p = spec(&["fl"], &["vsa", "passive_soft"]);
        p.kinds[1].hydraulic = false;
        assert_eq!(
            plot(&p, "t".into(), "rebound_pressure_mpa", 0)
                .overrides
                .len(),
            1
        );
        assert_eq!(plot(&p, "t".into(), "force_n", 0).overrides.len(), 2);
    }

    #[test]
    fn axis_ranges_come_from_the_data_with_a_margin_and_include_the_groove() {
        let mut s = spec(&["fl"], &["vsa"]);
        let pos = group_of("position_mm");
        s.ranges
            .insert(pos.path.into(), vec![(-5.0, 25.0); pos.series(1)]);
        let r = axis_range(&s, pos, 0, Some((-17.0, 17.0))).unwrap();
        assert!(
            (r[0] - (-17.0 - 2.1)).abs() < 1e-9 && (r[1] - (25.0 + 2.1)).abs() < 1e-9,
            "{r:?}"
        );
        assert!(
            axis_range(&s, group_of("fz_n"), 0, None).is_none(),
            "no data, no range"
        );
        // Roll that barely moves gets the smallest roll span (0.2 deg), not 1e-5 deg.
        let angle = group_of("roll_deg");
        s.ranges
            .insert(angle.path.into(), vec![(0.0, 1e-5); angle.series(1)]);
        let roll = angle.index("roll_deg", 0, 1);
        let r = axis_range(&s, angle, roll, None).unwrap();
        assert!(r[1] - r[0] >= 0.2, "{r:?}");
    }
}
