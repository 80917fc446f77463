//! `vsasim run`, `vsasim road`, `vsasim vehicle info`, `vsasim rig`.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::{check_positive, write_csv};
use crate::damper::DamperSpec;
use crate::output::OutputDir;
use crate::road::{Road, load_road, sample_tracks};
use crate::sim::statics::{RigExcitation, rig};
use crate::sim::{CsvObserver, Observer, RunSetup, Scenario, build_dampers, run};
use crate::vehicle::{CornerId, VehicleConfig};

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Scenario file (scenarios/*.toml).
    scenario: PathBuf,
    /// Damper on every corner: vsa, passive_soft, passive_hard, linear:N_S_PER_M, or a file.
    #[arg(long)]
    damper: Option<String>,
    /// Load case of the vehicle (a `[load_cases.NAME]` of its vehicle.toml), overriding
    /// the scenario's `load_case`.
    #[arg(long)]
    load_case: Option<String>,
    /// Override a scenario key, e.g. --set duration_s=5 --set speed.speed_kph=40.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    telemetry: super::telemetry::TelemetryArgs,
}

#[derive(Debug, Args)]
pub struct RoadArgs {
    /// Road file (roads/*.toml).
    road: PathBuf,
    /// Length to sample along the two wheel tracks, m (not with --points).
    #[arg(long, required_unless_present = "points", conflicts_with = "points")]
    length_m: Option<f64>,
    /// Query the road at the points of a CSV file with columns `x_m,y_m` (any road kind):
    /// writes `heights.csv` (`x_m,y_m,z_m`).
    #[arg(long)]
    points: Option<PathBuf>,
    /// Distance between the left and right wheel tracks, m.
    #[arg(long, default_value_t = 1.5)]
    track_width_m: f64,
    /// Sample spacing, m.
    #[arg(long, default_value_t = 0.05)]
    step_m: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum VehicleCommand {
    /// Masses and the settled static state.
    Info(InfoArgs),
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Vehicle file (vehicles/<name>/vehicle.toml) or directory.
    vehicle: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct RigArgs {
    /// Vehicle file or directory.
    vehicle: PathBuf,
    /// Excited corner (fl, fr, rl, rr) or all (heave).
    #[arg(long, default_value = "fl")]
    corner: String,
    /// Damper on every corner (default: the vehicle's own).
    #[arg(long)]
    damper: Option<String>,
    /// Frequencies, Hz, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    frequencies_hz: Vec<f64>,
    /// Post amplitude, mm.
    #[arg(long, default_value_t = 5.0)]
    amplitude_mm: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

fn vehicle_path(p: &std::path::Path) -> PathBuf {
    if p.is_dir() {
        p.join("vehicle.toml")
    } else {
        p.to_path_buf()
    }
}

/// What `run` writes into its output directory (removed first, see [`OutputDir::prepare`]).
pub const RUN_OUTPUTS: [&str; 4] = [
    "metrics.json",
    "timeseries.csv",
    "oil_temperature.png",
    "damping_fade.png",
];
/// Per-corner plots of `run`, by prefix.
pub const RUN_OUTPUT_PREFIXES: [&str; 1] = ["damper_fv_"];

pub fn run_cmd(a: &RunArgs) -> anyhow::Result<()> {
    let mut scenario = Scenario::load(&a.scenario, &a.set)?;
    // Read once, for the flag's check and the run.
    let vehicle = VehicleConfig::load(&scenario.vehicle)?;
    if let Some(case) = &a.load_case {
        super::check_load_case_flag(&vehicle, case)?;
        scenario.load_case = Some(case.clone());
    }
    let setup = RunSetup::with_vehicle(scenario, &vehicle, None, a.damper.as_deref())?;
    let record_every = a
        .telemetry
        .every(setup.scenario.dt_s, setup.scenario.duration_s)?;
    if let Some(rrd) = &a.telemetry.target().rrd {
        crate::output::check_extra_output(
            "--rrd",
            rrd,
            &a.out,
            &RUN_OUTPUTS,
            &RUN_OUTPUT_PREFIXES,
        )?;
    }
    let out = OutputDir::prepare(&a.out, &RUN_OUTPUTS, &RUN_OUTPUT_PREFIXES)?;
    let mut csv = CsvObserver::new(
        &out.join("timeseries.csv"),
        setup.scenario.csv_rate_hz,
        setup.scenario.dt_s,
    )?;
    let recording = a.telemetry.wants_recording();
    let mut recorder = None;
    let mut layout = crate::telemetry::LayoutSpec::for_runs(
        &[&setup],
        &format!("metrics/{}", crate::telemetry::run_key(&setup.damper_name)),
    );
    let mut trace = if recording {
        let rec = crate::telemetry::Recorder::open(
            &a.telemetry.target(),
            &format!("{}-{}", setup.scenario.name, setup.damper_name),
        )?;
        recorder = Some(rec.clone());
        rec.send_properties(
            &format!("{} — {}", setup.scenario.name, setup.damper_name),
            &crate::telemetry::recording_properties(
                &setup.scenario,
                std::slice::from_ref(&setup.damper_name),
            ),
        )?;
        rec.send_blueprint(&layout, false)?;
        Some(crate::telemetry::RunTrace::new(
            setup.damper_name.clone(),
            0,
            record_every,
            crate::telemetry::scene_every(record_every, setup.scenario.dt_s),
            rec,
            crate::telemetry::run_offset_y_m(0),
        ))
    } else {
        None
    };
    let mut obs: Vec<&mut dyn Observer> = vec![&mut csv];
    if let Some(t) = trace.as_mut() {
        obs.push(t);
    }
    let r = run(&setup, &mut obs, true)?;
    let metrics = crate::sim::report::run_metrics(&setup, &r);
    if let Some(mut t) = trace {
        t.add_metric_events(&metrics);
        // The metrics view: the headline figures, then all of metrics.json.
        let mut md = format!(
            "# {} — {}\n\n{}\n\n| metric | value |\n|---|---:|\n",
            setup.scenario.name, setup.damper_name, setup.scenario.description
        );
        for (p, label) in super::compare::KEY_METRICS {
            if let Some(v) = metrics.pointer(p).and_then(serde_json::Value::as_f64) {
                md += &format!("| {label} | {} |\n", super::compare::sig3(v));
            }
        }
        md += &format!(
            "\nAll metrics (metrics.json):\n\n{}",
            crate::telemetry::json_markdown(&metrics)?
        );
        layout.ranges = t.finish(&md)?;
        layout.path_bounds_m = crate::telemetry::path_bounds_m([r.record.samples()]);
        // The layout again, now with axis ranges from the data (replaces the first one).
        if let Some(rec) = &recorder {
            rec.send_blueprint(&layout, true)?;
        }
    }
    // The time series and the recording first, the metrics last: a metrics.json means the
    // run finished and everything beside it is this run's.
    csv.commit()?;
    if let Some(r) = &recorder {
        r.flush()?;
    }
    run_plots(&setup, &r, &out)?;
    crate::output::write_json(&out.join("metrics.json"), &metrics)?;
    if let crate::sim::RunEnd::Rollover {
        time_s, roll_deg, ..
    } = r.end
    {
        println!(
            "{} with {}: the vehicle rolled over at t = {time_s:.3} s (roll {roll_deg:.1}°); the run stopped there",
            setup.scenario.name, setup.damper_name
        );
    }
    let simulated = r.metrics_duration_s();
    println!(
        "{} with {}: {:.1} s simulated in {:.2} s wall ({:.0}x real time); wrote {}",
        setup.scenario.name,
        setup.damper_name,
        simulated,
        r.wall_time_s,
        simulated / r.wall_time_s,
        out.dir().display()
    );
    Ok(())
}

/// The PNGs a run's scenario calls for: every run, each corner's damper force against
/// velocity coloured by the bypass's state (`damper_fv_<corner>.png`); a thermal run (of
/// at least [`crate::telemetry::layout::THERMAL_RUN_S`]), the oil temperature and the
/// damping fade against time.
fn run_plots(setup: &RunSetup, r: &crate::sim::RunResult, out: &OutputDir) -> anyhow::Result<()> {
    use crate::plot::{Band, Series};
    let samples = r.record.samples();
    if samples.is_empty() {
        return Ok(());
    }
    let ids: Vec<String> = r
        .info
        .corners
        .iter()
        .map(|c| c.as_str().to_string())
        .collect();
    let title = format!("{} — {}", setup.scenario.name, setup.damper_name);
    // F–V: at most ~20,000 points per corner.
    let every = (samples.len() / 20_000).max(1);
    for (k, id) in ids.iter().enumerate() {
        let mut open = Vec::new();
        let mut part = Vec::new();
        let mut shut = Vec::new();
        let mut plain = Vec::new();
        for s in samples.iter().step_by(every) {
            let c = &s.corners[k];
            let p = (c.damper_velocity_m_s, c.damper.force_n);
            let f = c.damper.bypass_open_fraction;
            match f {
                f if !f.is_finite() => plain.push(p),
                f if f >= 0.75 => open.push(p),
                f if f > 0.25 => part.push(p),
                _ => shut.push(p),
            }
        }
        let mut clouds = Vec::new();
        for (label, pts, rgb) in [
            ("bypass open (in the grooves, soft)", open, [40u8, 170, 60]),
            ("bypass partly open", part, [220, 170, 0]),
            (
                "bypass shut (beyond the grooves, hard)",
                shut,
                [214, 39, 40],
            ),
            ("damper without a bypass", plain, [90, 90, 90]),
        ] {
            if !pts.is_empty() {
                clouds.push(Series::fixed(label, pts, rgb));
            }
        }
        crate::plot::scatter_plot(
            &out.join(format!("damper_fv_{id}.png")),
            &format!("{title}: {id} damper force against velocity, the run's every sample"),
            "damper velocity [m/s] (extension +)",
            "damper force [N] (tension +)",
            &clouds,
            &[],
        )?;
    }
    let thermal = samples
        .iter()
        .any(|s| s.corners.iter().any(|c| c.damper_thermal.is_some()));
    // A run about the oil's warming (every run carries its temperature as a state).
    if !thermal || setup.scenario.duration_s < crate::telemetry::layout::THERMAL_RUN_S {
        return Ok(());
    }
    let temp = |c: &crate::vehicle::CornerOutput| {
        c.damper_thermal
            .map_or(c.damper.oil_temperature_c, |t| t.temperature_c)
    };
    let every = (samples.len() / 4000).max(1);
    let minutes = |s: &crate::sim::Sample| s.time_s / 60.0;
    let oil: Vec<Series> = ids
        .iter()
        .enumerate()
        .map(|(k, id)| {
            Series::new(
                id.clone(),
                samples
                    .iter()
                    .step_by(every)
                    .map(|s| (minutes(s), temp(&s.corners[k])))
                    .collect(),
            )
        })
        .collect();
    let seals = [Band::y(
        crate::sim::MAX_OIL_TEMP_C - 10.0,
        crate::sim::MAX_OIL_TEMP_C,
        format!(
            "within 10 °C of the seals' {} °C (the run stops there)",
            crate::sim::MAX_OIL_TEMP_C
        ),
    )];
    crate::plot::line_plot(
        &out.join("oil_temperature.png"),
        &format!("{title}: damper oil temperature"),
        "time [min]",
        "oil temperature [°C]",
        &oil,
        &seals,
    )?;
    // Fade: the damper's force at the telemetry's reference velocity, at the piston's
    // first recorded position, at the oil's temperature of the moment, over the same at
    // the first recorded temperature.
    let v = crate::telemetry::FADE_VELOCITY_M_S;
    let fade: Vec<Series> = ids
        .iter()
        .enumerate()
        .map(|(k, id)| {
            let d = &setup.dampers[k];
            let c0 = &samples[0].corners[k];
            let x0 = c0.damper_position_m;
            let f0 = crate::telemetry::fade_force_n(d.as_ref(), x0, temp(c0));
            Series::new(
                id.clone(),
                samples
                    .iter()
                    .step_by(every.max(samples.len() / 600))
                    .map(|s| {
                        let f = crate::telemetry::fade_force_n(d.as_ref(), x0, temp(&s.corners[k]));
                        (minutes(s), if f0 > 0.0 { f / f0 } else { f64::NAN })
                    })
                    .collect(),
            )
        })
        .collect();
    crate::plot::line_plot(
        &out.join("damping_fade.png"),
        &format!("{title}: damping fade (damping force at {v} m/s extension over the cold oil's)"),
        "time [min]",
        "damping force / the cold oil's [-] (gas force excluded)",
        &fade,
        &[],
    )?;
    Ok(())
}

/// `road --points`: the road's height at every (x, y) of a CSV file.
fn road_points(a: &RoadArgs, points: &std::path::Path) -> anyhow::Result<()> {
    let road = load_road(&a.road)?;
    let text = crate::input::read_text(points)?;
    let mut lines = text.lines().enumerate();
    let bad =
        |line: usize, what: String| anyhow::anyhow!("{}: line {line}: {what}", points.display());
    let (_, header) = lines
        .next()
        .ok_or_else(|| bad(1, "empty file: expected a header `x_m,y_m`".into()))?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let at = |name: &str| {
        cols.iter().position(|c| *c == name).ok_or_else(|| {
            bad(
                1,
                format!(
                    "no column `{name}` in the header `{}` (expected x_m,y_m){}",
                    crate::input::shown(header),
                    crate::input::invisible_note(header)
                        .map(|n| format!("; the header holds an {n}"))
                        .unwrap_or_default()
                ),
            )
        })
    };
    let (ix, iy) = (at("x_m")?, at("y_m")?);
    let mut rows = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != cols.len() {
            return Err(bad(
                i + 1,
                format!("{} values where the header has {}", f.len(), cols.len()),
            ));
        }
        let num = |k: usize, name: &str| -> anyhow::Result<f64> {
            match f[k].parse::<f64>() {
                Ok(v) if v.is_finite() && v.abs() <= 1e7 => Ok(v),
                Ok(v) => Err(bad(
                    i + 1,
                    format!("{name} = {v}: a position must be finite and within 10,000 km"),
                )),
                Err(_) => Err(bad(
                    i + 1,
                    format!(
                        "{name} = `{}`: {}",
                        crate::input::shown(f[k]),
                        crate::input::not_a_number(f[k], "not a number")
                    ),
                )),
            }
        };
        let (x, y) = (num(ix, "x_m")?, num(iy, "y_m")?);
        rows.push(vec![x, y, road.height_m(x, y)]);
        if rows.len() > 10_000_000 {
            return Err(bad(i + 1, "more than 1e7 points".into()));
        }
    }
    if rows.is_empty() {
        return Err(bad(2, "no points after the header".into()));
    }
    let out = OutputDir::prepare(&a.out, &["heights.csv"], &[])?;
    let path = out.dir().join("heights.csv");
    write_csv(&path, &["x_m", "y_m", "z_m"], rows.iter().cloned())?;
    println!(
        "{}: {} points of {}; wrote {}",
        road.name,
        rows.len(),
        points.display(),
        path.display()
    );
    Ok(())
}

pub fn road_cmd(a: &RoadArgs) -> anyhow::Result<()> {
    if let Some(p) = &a.points {
        return road_points(a, p);
    }
    let length_m = a
        .length_m
        .expect("clap requires --length-m without --points");
    check_positive("--length-m", &[length_m])?;
    check_positive("--track-width-m", &[a.track_width_m])?;
    check_positive("--step-m", &[a.step_m])?;
    crate::input::check_output_points(
        "--length-m / --step-m",
        length_m / a.step_m,
        "rows of road.csv (use a larger step)",
    )?;
    if !(0.5..=3.0).contains(&a.track_width_m) {
        anyhow::bail!(
            "--track-width-m {}: road vehicles have 0.5 to 3 m between their wheel tracks",
            a.track_width_m
        );
    }
    let road = load_road(&a.road)?;
    let out = OutputDir::prepare(&a.out, &["road.csv", "road.png"], &[])?;
    let out = out.dir();
    let rows = sample_tracks(&road, length_m, a.track_width_m, a.step_m);
    let path = out.join("road.csv");
    write_csv(
        &path,
        &["x_m", "z_left_m", "z_right_m"],
        rows.iter().map(|r| r.to_vec()),
    )?;
    let l: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1] * 1e3)).collect();
    let rr: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[2] * 1e3)).collect();
    crate::plot::line_plot(
        &out.join("road.png"),
        &format!("Road: {}", road.name),
        "x [m]",
        "height [mm]",
        &[
            crate::plot::Series::new("left track", l),
            crate::plot::Series::new("right track", rr),
        ],
        &[],
    )?;
    let rms = |k: usize| (rows.iter().map(|r| r[k] * r[k]).sum::<f64>() / rows.len() as f64).sqrt();
    println!(
        "{}: {} samples over {} m, r.m.s. left {:.2} mm, right {:.2} mm; wrote {}",
        road.name,
        rows.len(),
        length_m,
        rms(1) * 1e3,
        rms(2) * 1e3,
        path.display()
    );
    Ok(())
}

pub fn vehicle_cmd(c: &VehicleCommand) -> anyhow::Result<()> {
    let VehicleCommand::Info(a) = c;
    let cfg = VehicleConfig::load(&vehicle_path(&a.vehicle))?;
    let s = crate::sim::statics::settle_statics_with_load_cases(&cfg, None, 3.0)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!("{} ({})", cfg.name, cfg.description);
        println!(
            "total mass {:.1} kg, sprung {:.1} kg, wheelbase {:.3} m, CoM {:.3} m behind the front axle, {:.3} m high",
            s.total_mass_kg,
            s.sprung_mass_kg,
            s.wheelbase_m,
            s.cg_behind_front_axle_m,
            s.cg_height_m
        );
        println!(
            "{:>4} {:>10} {:>10} {:>12} {:>6} {:>12} {:>12} {:>14} {:>10}",
            "",
            "load [N]",
            "unspr [kg]",
            "wheel [N/m]",
            "MR",
            "tyre [N/m]",
            "spring [mm]",
            "piston [mm]",
            "stops [N]"
        );
        for (id, c) in &s.corners {
            println!(
                "{id:>4} {:10.1} {:10.1} {:12.0} {:6.2} {:12.0} {:12.1} {:14.2} {:10.0}",
                c.static_load_n,
                c.unsprung_mass_kg,
                c.wheel_rate_n_m,
                c.motion_ratio,
                c.tire_vertical_stiffness_n_m,
                c.static_spring_deflection_m * 1e3,
                c.piston_offset_from_groove_center_mm,
                c.static_stop_force_n
            );
        }
        if let Some(r) = &s.ride {
            println!(
                "ride (springs in series with tyres): front {:.2} Hz, rear {:.2} Hz; sprung-mass modes: bounce {:.2} Hz (centre {:.2} m behind the front axle), pitch {:.2} Hz (centre {:.2} m)",
                r.front_ride_hz,
                r.rear_ride_hz,
                r.heave_hz,
                r.heave_centre_behind_front_axle_m,
                r.pitch_hz,
                r.pitch_centre_behind_front_axle_m
            );
        }
        if !s.load_cases.is_empty() {
            let ids: Vec<&String> = s.corners.keys().collect();
            println!(
                "load cases (payload on the file's masses): piston offset from the groove centre [mm], + extension; the bypass is open within ±{} mm",
                open_half_span_mm(&cfg)
            );
            print!("{:>14} {:>9} {:>9} {:>7}", "", "payload", "mass", "CoM x");
            for id in &ids {
                print!(" {id:>7}");
            }
            println!();
            for lc in &s.load_cases {
                print!(
                    "{:>14} {:7.0}kg {:7.0}kg {:6.3}m",
                    lc.name, lc.payload_kg, lc.total_mass_kg, lc.cg_behind_front_axle_m
                );
                for id in &ids {
                    print!(" {:7.1}", lc.piston_offset_from_groove_center_mm[*id]);
                }
                if lc.resting_on_stops.is_empty() {
                    println!("  clear of the stops");
                } else {
                    let on: Vec<String> = lc
                        .resting_on_stops
                        .iter()
                        .map(|id| format!("{id} {:.0} N", lc.static_stop_force_n[id]))
                        .collect();
                    println!("  RESTS ON A STOP: {}", on.join(", "));
                }
            }
        }
    }
    Ok(())
}

/// Half-width of the bypass-open piston positions of the vehicle's first damper, mm, as
/// text ("?" for a damper without grooves).
fn open_half_span_mm(cfg: &VehicleConfig) -> String {
    build_dampers(cfg, None, false)
        .ok()
        .and_then(|d| d.first().and_then(|d| d.bypass_span_m()))
        .map_or("?".into(), |(lo, hi)| {
            format!("{:.0}", 0.5 * (hi - lo) * 1e3)
        })
}

/// Smallest post amplitude of the rig, mm.
const RIG_MIN_AMPLITUDE_MM: f64 = 0.1;

pub fn rig_cmd(a: &RigArgs) -> anyhow::Result<()> {
    check_positive("--frequencies-hz", &a.frequencies_hz)?;
    check_positive("--amplitude-mm", &[a.amplitude_mm])?;
    if a.amplitude_mm < RIG_MIN_AMPLITUDE_MM {
        anyhow::bail!(
            "--amplitude-mm {}: below {RIG_MIN_AMPLITUDE_MM} mm the response is the solver's residual over the amplitude, not a gain (rigs excite 0.5 to 10 mm)",
            a.amplitude_mm
        );
    }
    let cfg = VehicleConfig::load(&vehicle_path(&a.vehicle))?;
    let exc = if a.corner == "all" {
        RigExcitation::All
    } else {
        let id = CornerId::parse(&a.corner).ok_or_else(|| {
            anyhow::anyhow!("--corner {}: expected fl, fr, rl, rr or all", a.corner)
        })?;
        RigExcitation::Corner(cfg.corners.iter().position(|c| c.id == id).ok_or_else(|| {
            anyhow::anyhow!("--corner {}: {} has no such corner", a.corner, cfg.name)
        })?)
    };
    // The rig steps at 1 ms: at least 20 steps per cycle, and at least 0.1 Hz (the rig
    // runs eight cycles per frequency).
    let rig_dt_s = 0.001;
    let f_max = 1.0 / (20.0 * rig_dt_s);
    if let Some(f) = a
        .frequencies_hz
        .iter()
        .find(|f| !(0.1..=f_max).contains(*f))
    {
        anyhow::bail!(
            "--frequencies-hz {f}: the rig runs from 0.1 Hz to {f_max} Hz (its 1 ms step needs 20 steps per cycle; the step rate's half, 500 Hz, is the hard limit)"
        );
    }
    let excited: Vec<&crate::vehicle::CornerConfig> = match &exc {
        RigExcitation::All => cfg.corners.iter().collect(),
        RigExcitation::Corner(i) => vec![&cfg.corners[*i]],
    };
    for c in excited {
        let limit_mm = 1e3 * c.stops.bump.clearance_m.min(c.stops.rebound.clearance_m);
        if a.amplitude_mm > limit_mm {
            anyhow::bail!(
                "--amplitude-mm {}: corner {} has {:.0} mm of travel to its nearest stop; the rig measures the linear response inside the stops",
                a.amplitude_mm,
                c.id.as_str(),
                limit_mm
            );
        }
    }
    let spec = match &a.damper {
        Some(s) => Some(s.parse::<DamperSpec>()?),
        None => None,
    };
    let dampers = build_dampers(&cfg, spec.as_ref(), false)?;
    crate::sim::guard::check_step_stability(&cfg, &dampers, rig_dt_s)?;
    // Checked writable (and cleared of an earlier rig's files) before the rig runs.
    let out_dir = OutputDir::prepare(
        &a.out,
        &["rig.csv", "rig_body_accel.png", "rig_tire_load.png"],
        &[],
    )?;
    let out_dir = out_dir.dir();
    let pts = rig(
        &cfg,
        dampers,
        exc,
        &a.frequencies_hz,
        a.amplitude_mm * 1e-3,
        rig_dt_s,
    )?;
    // A gain is linear only while the tyre stays on its post: the dynamic load's amplitude
    // must stay below the static load, or the tyre leaves the post each cycle.
    let statics = crate::sim::statics::settle_statics(&cfg, spec.as_ref(), 3.0)?;
    let static_n = statics
        .corners
        .values()
        .map(|c| c.static_load_n)
        .fold(f64::INFINITY, f64::min);
    if let Some(p) = pts
        .iter()
        .find(|p| p.tire_load_gain_n_per_m * a.amplitude_mm * 1e-3 >= static_n)
    {
        anyhow::bail!(
            "--amplitude-mm {}: at {} Hz the dynamic tyre load's amplitude is {:.0} N, at least the static load {static_n:.0} N: the tyre leaves the post and the response is not linear; lower the amplitude (nothing written)",
            a.amplitude_mm,
            p.frequency_hz,
            p.tire_load_gain_n_per_m * a.amplitude_mm * 1e-3
        );
    }
    let out = out_dir;
    let path = out.join("rig.csv");
    write_csv(
        &path,
        &[
            "frequency_hz",
            "body_accel_gain_per_s2",
            "suspension_travel_gain",
            "tire_load_gain_n_per_m",
        ],
        pts.iter().map(|p| {
            vec![
                p.frequency_hz,
                p.body_accel_gain_per_s2,
                p.suspension_travel_gain,
                p.tire_load_gain_n_per_m,
            ]
        }),
    )?;
    let series = |f: fn(&crate::sim::statics::RigPoint) -> f64, name: &str| {
        crate::plot::Series::new(name, pts.iter().map(|p| (p.frequency_hz, f(p))).collect())
    };
    crate::plot::line_plot(
        &out.join("rig_body_accel.png"),
        "Rig: body acceleration / post displacement",
        "frequency [Hz]",
        "gain [1/s²]",
        &[series(|p| p.body_accel_gain_per_s2, "body accel")],
        &[],
    )?;
    crate::plot::line_plot(
        &out.join("rig_tire_load.png"),
        "Rig: dynamic tyre load / post displacement",
        "frequency [Hz]",
        "gain [N/m]",
        &[series(|p| p.tire_load_gain_n_per_m, "tyre load")],
        &[],
    )?;
    println!(
        "{:>8} {:>14} {:>12} {:>14}",
        "f [Hz]", "accel [1/s²]", "travel [-]", "load [N/m]"
    );
    for p in &pts {
        println!(
            "{:8.2} {:14.2} {:12.4} {:14.0}",
            p.frequency_hz,
            p.body_accel_gain_per_s2,
            p.suspension_travel_gain,
            p.tire_load_gain_n_per_m
        );
    }
    println!("wrote {}", path.display());
    Ok(())
}
