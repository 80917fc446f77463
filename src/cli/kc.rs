//! `vsasim kc`: a kinematics & compliance report of a vehicle's suspension hardpoints, as a
//! K&C rig gives it (kinematics only: no bushing compliance is modelled).

use std::path::PathBuf;

use clap::Args;
use serde_json::{Map, Value, json};

use super::write_csv;
use crate::kinematics::{CornerState, roll_centre_height_m, side_view_angle_rad};
use crate::vehicle::{CornerId, SuspensionGeometry, VehicleConfig};

#[derive(Debug, Args)]
pub struct KcArgs {
    /// Vehicle file (vehicles/<name>/vehicle.toml) or directory.
    vehicle: PathBuf,
    /// Wheel travel either side of design, mm.
    #[arg(long, default_value_t = 80.0)]
    travel_mm: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// Points of a travel sweep.
const SWEEP_STEPS: usize = 40;

/// Where two lines in the front view (each from a contact point through an instant
/// centre) cross: the roll centre of an axle whose sides move differently, (y, z).
fn crossing(a: &CornerState, b: &CornerState) -> Option<(f64, f64)> {
    let (p, q) = (
        (a.contact_m.y, a.contact_m.z),
        (b.contact_m.y, b.contact_m.z),
    );
    let (da, db) = (
        (a.front_view_ic_m.0 - p.0, a.front_view_ic_m.1 - p.1),
        (b.front_view_ic_m.0 - q.0, b.front_view_ic_m.1 - q.1),
    );
    let det = da.0 * (-db.1) + db.0 * da.1;
    if !det.is_finite() || det.abs() < 1e-15 {
        return None;
    }
    let t = ((q.0 - p.0) * (-db.1) + db.0 * (q.1 - p.1)) / det;
    Some((p.0 + t * da.0, p.1 + t * da.1))
}

pub fn run_cmd(a: &KcArgs) -> anyhow::Result<()> {
    if !(a.travel_mm.is_finite() && a.travel_mm > 0.0 && a.travel_mm <= 200.0) {
        anyhow::bail!(
            "--travel-mm {}: a K&C sweep spans 0 to 200 mm either side of design",
            a.travel_mm
        );
    }
    let path = if a.vehicle.is_dir() {
        a.vehicle.join("vehicle.toml")
    } else {
        a.vehicle.clone()
    };
    let cfg = VehicleConfig::load(&path)?;
    let axles: Vec<(&str, &SuspensionGeometry)> = [
        ("front", cfg.kinematics_front.as_ref()),
        ("rear", cfg.kinematics_rear.as_ref()),
    ]
    .into_iter()
    .filter_map(|(n, g)| g.map(|g| (n, g)))
    .collect();
    if axles.is_empty() {
        anyhow::bail!(
            "{}: no [kinematics.front] or [kinematics.rear] hardpoints: the corners are plain sliders, whose K&C is trivial (roll centre on the ground, no camber or toe change)",
            path.display()
        );
    }
    let out = crate::output::OutputDir::prepare(&a.out, &["kc.json"], &["kc_"])?;
    let out = out.dir();
    let travel = a.travel_mm * 1e-3;
    let cg = crate::sim::cg_height_m(&cfg);
    let mut axles_json = Map::new();
    let mut corners_json = Map::new();
    let mut front_x = f64::NAN;
    let mut rear_x = f64::NAN;
    let mut design: Vec<(String, CornerState)> = Vec::new();
    for (axle, geom) in &axles {
        let front = *axle == "front";
        let ids = if front {
            [CornerId::Fl, CornerId::Fr]
        } else {
            [CornerId::Rl, CornerId::Rr]
        };
        let corner = |id: CornerId| cfg.corners.iter().find(|c| c.id == id);
        let Some(left_cfg) = corner(ids[0]) else {
            anyhow::bail!(
                "{}: kinematics.{axle} given but no corner {}",
                path.display(),
                ids[0].as_str()
            );
        };
        let radius = left_cfg.tire.unloaded_radius_m;
        let (l, r) = (geom.linkage(true), geom.linkage(false));
        // A sweep past the linkage's reach names the axle, the travel asked for and how
        // far the linkage does solve (in 1 mm steps from design).
        let reach = |e: &dyn std::fmt::Display, lk: &crate::kinematics::Linkage| {
            let pose = crate::kinematics::CarrierPose::default();
            let mut far = [0.0f64; 2];
            for (k, sign) in [1.0, -1.0].iter().enumerate() {
                let mut s = 0.0;
                while s < travel && lk.solve(sign * (s + 1e-3), &pose).is_ok() {
                    s += 1e-3;
                }
                far[k] = s;
            }
            anyhow::anyhow!(
                "{}: kinematics.{axle} ({} hardpoints) swept to ±{:.0} mm of wheel travel (--travel-mm): {e}; this linkage solves from {:.0} mm (rebound) to +{:.0} mm (bump): lower --travel-mm",
                path.display(),
                geom.kind(),
                travel * 1e3,
                -far[1] * 1e3,
                far[0] * 1e3
            )
        };
        let sweep_l = l
            .sweep(travel, SWEEP_STEPS, radius)
            .map_err(|e| reach(&e, &l))?;
        let sweep_r = r
            .sweep(travel, SWEEP_STEPS, radius)
            .map_err(|e| reach(&e, &r))?;
        let mid = SWEEP_STEPS / 2;
        let (d_l, d_r) = (sweep_l[mid], sweep_r[mid]);
        let ground = d_l.wheel_center_m.z - radius;
        let track = d_l.contact_m.y - d_r.contact_m.y;
        if front {
            front_x = d_l.wheel_center_m.x;
        } else {
            rear_x = d_l.wheel_center_m.x;
        }
        let mut wheel_rates: Vec<(CornerId, f64)> = Vec::new();
        // Per corner: curves against travel, parallel (both sides together).
        for (id, sw, d) in [(ids[0], &sweep_l, d_l), (ids[1], &sweep_r, d_r)] {
            let k_spring = corner(id).map_or(0.0, |c| c.spring_rate_n_m);
            let preload = corner(id).map_or(0.0, |c| c.spring_preload_n);
            // Installed wheel rate at each travel: the spring's force there (preload at
            // design plus k × compression) turning with the motion ratio's slope.
            let rate_at = |i: usize| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(sw.len() - 1));
                let dmr = (sw[b].spring_motion_ratio - sw[a].spring_motion_ratio)
                    / (sw[b].travel_m - sw[a].travel_m);
                let force = preload + k_spring * (d.spring_length_m - sw[i].spring_length_m);
                crate::kinematics::wheel_rate_n_m(k_spring, force, sw[i].spring_motion_ratio, dmr)
            };
            wheel_rates.push((id, rate_at(mid)));
            let rows = sw.iter().enumerate().map(|(i, s)| {
                vec![
                    s.travel_m * 1e3,
                    s.wheel_center_m.x,
                    s.wheel_center_m.y,
                    s.wheel_center_m.z,
                    s.camber_rad.to_degrees(),
                    s.toe_rad.to_degrees(),
                    2.0 * (s.contact_m.y.abs() - d.contact_m.y.abs()) * 1e3,
                    s.spring_motion_ratio,
                    s.damper_motion_ratio,
                    rate_at(i),
                ]
            });
            write_csv(
                &out.join(format!("kc_{}.csv", id.as_str())),
                &[
                    "travel_mm",
                    "wheel_center_x_m",
                    "wheel_center_y_m",
                    "wheel_center_z_m",
                    "camber_deg",
                    "toe_in_deg",
                    "track_change_mm",
                    "spring_motion_ratio",
                    "damper_motion_ratio",
                    "wheel_rate_n_m",
                ],
                rows,
            )?;
            let i0 = mid - 1;
            let i1 = mid + 1;
            let ds = sw[i1].travel_m - sw[i0].travel_m;
            corners_json.insert(
                id.as_str().into(),
                json!({
                    "camber_gain_deg_per_m": (sw[i1].camber_rad - sw[i0].camber_rad).to_degrees() / ds,
                    "bump_steer_deg_per_m": (sw[i1].toe_rad - sw[i0].toe_rad).to_degrees() / ds,
                    "camber_deg": d.camber_rad.to_degrees(),
                    "toe_in_deg": d.toe_rad.to_degrees(),
                    "spring_motion_ratio": d.spring_motion_ratio,
                    "damper_motion_ratio": d.damper_motion_ratio,
                    "wheel_rate_n_m": rate_at(mid),
                    "wheel_rate_springs_only_n_m": k_spring * d.spring_motion_ratio.powi(2),
                    "wheel_center_m": [d.wheel_center_m.x, d.wheel_center_m.y, d.wheel_center_m.z],
                    "instant_axis": d.instant_axis().map(|(p, u)| {
                        let w = d.angular_rate_rad_per_m;
                        let v = d.wheel_center_rate;
                        json!({
                            "point_m": [p.x, p.y, p.z],
                            "direction": [u.x, u.y, u.z],
                            "rotation_per_travel_rad_per_m": w.norm(),
                            // Translation along the axis per radian: a revolute joint about
                            // this axis reproduces the wheel's motion only when it is small.
                            "pitch_m_per_rad": w.dot(&v) / w.norm_squared(),
                            "pitch_fraction_of_wheel_velocity": w.dot(&v).abs() / (w.norm() * v.norm()),
                        })
                    }),
                }),
            );
            design.push((id.as_str().to_string(), d));
        }
        // Roll centre: parallel travel (heave) and opposite travel (roll), from the two
        // sides' contact-point-to-instant-centre lines.
        let mut rc_rows = Vec::new();
        for i in 0..=SWEEP_STEPS {
            let parallel = crossing(&sweep_l[i], &sweep_r[i]).map_or(f64::NAN, |p| p.1 - ground);
            let opposite = crossing(&sweep_l[i], &sweep_r[SWEEP_STEPS - i]);
            rc_rows.push(vec![
                sweep_l[i].travel_m * 1e3,
                parallel,
                opposite.map_or(f64::NAN, |p| p.1 - ground),
                opposite.map_or(f64::NAN, |p| p.0),
            ]);
        }
        write_csv(
            &out.join(format!("kc_roll_centre_{axle}.csv")),
            &[
                "travel_mm",
                "parallel_roll_centre_height_m",
                "opposite_roll_centre_height_m",
                "opposite_roll_centre_y_m",
            ],
            rc_rows.iter().cloned(),
        )?;
        let k_w = |id: CornerId| {
            wheel_rates
                .iter()
                .find(|(i, _)| *i == id)
                .map_or(0.0, |(_, k)| *k)
        };
        let k_arb = if front {
            cfg.anti_roll_bar_front_n_m
        } else {
            cfg.anti_roll_bar_rear_n_m
        };
        // Roll φ moves the wheels ±(t/2)φ: springs give (k_l + k_r)(t/2)² per radian, the
        // bar (F = k_arb (q_l − q_r) at each wheel) k_arb t².
        let k_springs = (k_w(ids[0]) + k_w(ids[1])) * (0.5 * track).powi(2);
        let k_bar = k_arb * track * track;
        axles_json.insert(
            (*axle).into(),
            json!({
                "kind": geom.kind(),
                "roll_centre_height_m": roll_centre_height_m(&d_l, ground),
                "track_m": track,
                "roll_stiffness_springs_n_m_per_rad": k_springs,
                "roll_stiffness_anti_roll_bar_n_m_per_rad": k_bar,
                "roll_stiffness_n_m_per_rad": k_springs + k_bar,
                "ground_z_m": ground,
                "side_view_ic_m": [d_l.side_view_ic_m.0, d_l.side_view_ic_m.1],
            }),
        );
        // Plots.
        let series = |f: &dyn Fn(&CornerState) -> f64, name: &str, sw: &[CornerState]| {
            crate::plot::Series::new(name, sw.iter().map(|s| (s.travel_m * 1e3, f(s))).collect())
        };
        for (file, title, ylabel, f) in [
            (
                "camber",
                "camber",
                "camber [°] (negative: top inboard)",
                (|s: &CornerState| s.camber_rad.to_degrees()) as fn(&CornerState) -> f64,
            ),
            (
                "toe",
                "toe (bump steer)",
                "toe-in [°]",
                |s: &CornerState| s.toe_rad.to_degrees(),
            ),
            (
                "motion_ratio",
                "spring motion ratio",
                "−d(spring length)/d(travel)",
                |s: &CornerState| s.spring_motion_ratio,
            ),
            (
                "wheel_center_y",
                "wheel-centre lateral position",
                "y [m]",
                |s: &CornerState| s.wheel_center_m.y.abs(),
            ),
        ] {
            crate::plot::line_plot(
                &out.join(format!("kc_{axle}_{file}.png")),
                &format!(
                    "{} axle ({}): {title} against wheel travel",
                    axle,
                    geom.kind()
                ),
                "wheel travel [mm] (bump +)",
                ylabel,
                &[
                    series(&f, ids[0].as_str(), &sweep_l),
                    series(&f, ids[1].as_str(), &sweep_r),
                ],
                &[],
            )?;
        }
        // The parallel-travel curve only: under opposite travel the two lines of a low roll
        // centre are nearly parallel and their crossing leaves the track (it is in the CSV).
        crate::plot::line_plot(
            &out.join(format!("kc_{axle}_roll_centre.png")),
            &format!("{axle} axle: roll-centre height, parallel wheel travel"),
            "wheel travel [mm] (both wheels, bump +)",
            "roll-centre height above ground [mm]",
            &[crate::plot::Series::new(
                "roll centre",
                rc_rows
                    .iter()
                    .filter(|r| r[1].is_finite())
                    .map(|r| (r[0], r[1] * 1e3))
                    .collect(),
            )],
            &[],
        )?;
    }
    // Pitch: anti-dive (front, outboard brakes: contact point), anti-lift (rear braking,
    // contact point) and anti-squat (rear drive through an inboard differential: wheel
    // centre), Milliken & Milliken, Race Car Vehicle Dynamics, ch. 17, with the CoM height
    // and wheelbase of this vehicle.
    let wheelbase = front_x - rear_x;
    let share = cfg.brake_front_share;
    let mut pitch = Map::new();
    if let (Some(h), true) = (cg, wheelbase.is_finite() && wheelbase > 0.0) {
        pitch.insert("cg_height_m".into(), json!(h));
        pitch.insert("wheelbase_m".into(), json!(wheelbase));
        for (id, d) in &design {
            if id == "fl" {
                let th = side_view_angle_rad(d, (d.contact_m.x, d.contact_m.z), true);
                pitch.insert(
                    "anti_dive_front_pct".into(),
                    json!(th.tan() * wheelbase / h * share * 100.0),
                );
            }
            if id == "rl" {
                let th = side_view_angle_rad(d, (d.contact_m.x, d.contact_m.z), false);
                pitch.insert(
                    "anti_lift_rear_pct".into(),
                    json!(th.tan() * wheelbase / h * (1.0 - share) * 100.0),
                );
                let tc = side_view_angle_rad(d, (d.wheel_center_m.x, d.wheel_center_m.z), false);
                pitch.insert(
                    "anti_squat_rear_pct".into(),
                    json!(tc.tan() * wheelbase / h * 100.0),
                );
            }
        }
    }
    let summary = json!({
        "vehicle": cfg.name,
        "travel_mm": a.travel_mm,
        "axles": Value::Object(axles_json),
        "corners": Value::Object(corners_json),
        "pitch": Value::Object(pitch),
        "conventions": "vehicle frame ISO 8855 (x forward, y left, z up), m; travel = wheel-centre vertical displacement, bump +; camber negative with the top inboard; toe-in positive; roll stiffness at the wheels from springs and anti-roll bars, tyres excluded; kinematics only (no compliance)",
    });
    crate::output::write_json(&out.join("kc.json"), &summary)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        for (axle, v) in summary["axles"].as_object().into_iter().flatten() {
            println!(
                "{axle:>5} ({}): roll centre {:.1} mm above ground, track {:.3} m, roll stiffness {:.0} N·m/rad",
                v["kind"].as_str().unwrap_or(""),
                v["roll_centre_height_m"].as_f64().unwrap_or(f64::NAN) * 1e3,
                v["track_m"].as_f64().unwrap_or(f64::NAN),
                v["roll_stiffness_n_m_per_rad"].as_f64().unwrap_or(f64::NAN)
            );
        }
        for (id, v) in summary["corners"].as_object().into_iter().flatten() {
            println!(
                "{id:>5}: camber gain {:.1} °/m, bump steer {:.2} °/m, spring motion ratio {:.3}",
                v["camber_gain_deg_per_m"].as_f64().unwrap_or(f64::NAN),
                v["bump_steer_deg_per_m"].as_f64().unwrap_or(f64::NAN),
                v["spring_motion_ratio"].as_f64().unwrap_or(f64::NAN)
            );
        }
        println!("wrote kc.json, kc_*.csv and kc_*.png to {}", out.display());
    }
    Ok(())
}
