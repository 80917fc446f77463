//! The metrics of a run, grouped as `comfort`, `handling`, `road_holding`, `suspension`,
//! `damper`, with per-corner values under `corners`.

use serde_json::{Map, Value, json};

use super::{RunEnd, RunResult, RunSetup, Sample, SteeringSpec};
use crate::driver::SteeringProgram;
use crate::metrics::{
    ComfortAccumulator, ComfortMeasures, SignalStats, Weighting, mean, step_response,
    sustained_overshoot_pct,
};
use crate::vehicle::CornerId;

fn cm(m: &ComfortMeasures) -> Value {
    json!({"aw_m_s2": m.aw, "vdv_m_s1_75": m.vdv, "mtvv_m_s2": m.mtvv, "crest_factor": m.crest_factor})
}

/// Samples whose tyre load is at most this are counted as wheel lift, N.
pub const WHEEL_LIFT_LOAD_N: f64 = 1.0;

/// Per-corner accumulators.
#[derive(Debug, Clone, Default)]
struct CornerAcc {
    fz: SignalStats,
    lift_steps: usize,
    first_lift_s: Option<f64>,
    travel: SignalStats,
    phi: SignalStats,
    pos: SignalStats,
    in_span_steps: usize,
    energy_j: f64,
    force: SignalStats,
    vel: SignalStats,
    /// Oil temperature at the window's first and last sample, its maximum, and the heat
    /// rejected so far at both ends (thermal model on).
    oil: Option<OilAcc>,
}

#[derive(Debug, Clone, Copy)]
struct OilAcc {
    start_c: f64,
    end_c: f64,
    max_c: f64,
    rejected_start_j: f64,
    rejected_end_j: f64,
}

/// Everything the metrics need, accumulated sample by sample at the full step rate in
/// memory that does not grow with the run's duration. The few measures that need a history
/// (step-response times, sustained-roll overshoot) take it from the bounded
/// [`super::SampleRecord`].
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    dt_s: f64,
    seat: [ComfortAccumulator; 3],
    cg: [ComfortAccumulator; 3],
    rot: [ComfortAccumulator; 3],
    motion_sickness: ComfortAccumulator,
    prev_rates: Option<[f64; 3]>,
    roll_deg: SignalStats,
    pitch_deg: SignalStats,
    roll_rate_deg_s: SignalStats,
    yaw_rate_deg_s: SignalStats,
    ay: SignalStats,
    beta_deg: SignalStats,
    path_dev: SignalStats,
    ltr_max: f64,
    corners: Vec<CornerAcc>,
    spans: Vec<Option<(f64, f64)>>,
    side_lift_steps: [usize; 2],
    side_first_lift_s: [Option<f64>; 2],
    steps: usize,
}

fn comfort_set(fs: f64) -> [ComfortAccumulator; 3] {
    [
        ComfortAccumulator::new(Weighting::Wd, fs),
        ComfortAccumulator::new(Weighting::Wd, fs),
        ComfortAccumulator::new(Weighting::Wk, fs),
    ]
}

impl MetricsAccumulator {
    /// An empty accumulator for a run of step `dt_s` whose corners' dampers have these
    /// bypass spans.
    pub fn new(dt_s: f64, spans: Vec<Option<(f64, f64)>>) -> Self {
        let fs = 1.0 / dt_s;
        Self {
            dt_s,
            seat: comfort_set(fs),
            cg: comfort_set(fs),
            rot: std::array::from_fn(|_| ComfortAccumulator::new(Weighting::We, fs)),
            motion_sickness: ComfortAccumulator::new(Weighting::Wf, fs),
            prev_rates: None,
            roll_deg: SignalStats::default(),
            pitch_deg: SignalStats::default(),
            roll_rate_deg_s: SignalStats::default(),
            yaw_rate_deg_s: SignalStats::default(),
            ay: SignalStats::default(),
            beta_deg: SignalStats::default(),
            path_dev: SignalStats::default(),
            ltr_max: 0.0,
            corners: vec![CornerAcc::default(); spans.len()],
            spans,
            side_lift_steps: [0; 2],
            side_first_lift_s: [None; 2],
            steps: 0,
        }
    }

    /// Add one sample.
    pub fn push(&mut self, x: &Sample) {
        let dt = self.dt_s;
        let deg = 180.0 / std::f64::consts::PI;
        self.steps += 1;
        for i in 0..3 {
            self.seat[i].push(x.seat_accel_body_m_s2[i]);
            self.cg[i].push(x.accel_body_m_s2[i]);
        }
        self.motion_sickness.push(x.seat_accel_body_m_s2[2]);
        // Rotational accelerations by differencing the body rates.
        let rates = x.rates_body_rad_s;
        for i in 0..3 {
            let a = self.prev_rates.map_or(0.0, |p| (rates[i] - p[i]) / dt);
            self.rot[i].push(a);
        }
        self.prev_rates = Some(rates);
        self.roll_deg.push(x.attitude_rad[0] * deg);
        self.pitch_deg.push(x.attitude_rad[1] * deg);
        self.roll_rate_deg_s.push(rates[0] * deg);
        self.yaw_rate_deg_s.push(rates[2] * deg);
        self.ay.push(x.accel_body_m_s2[1]);
        self.beta_deg.push(x.sideslip_rad() * deg);
        self.path_dev.push(x.path_deviation_m);
        if x.corners.len() == 4 {
            let fz: Vec<f64> = x.corners.iter().map(|c| c.tire.fz_n).collect();
            let tot: f64 = fz.iter().sum();
            if tot > 0.0 {
                self.ltr_max = self
                    .ltr_max
                    .max(((fz[0] + fz[2]) - (fz[1] + fz[3])).abs() / tot);
            }
            // Both wheels of one side (left: fl, rl; right: fr, rr) off the ground.
            for (side, (a, b)) in [(0, 2), (1, 3)].into_iter().enumerate() {
                if fz[a] <= WHEEL_LIFT_LOAD_N && fz[b] <= WHEEL_LIFT_LOAD_N {
                    self.side_lift_steps[side] += 1;
                    self.side_first_lift_s[side].get_or_insert(x.time_s);
                }
            }
        }
        for (k, c) in x.corners.iter().enumerate() {
            let Some(a) = self.corners.get_mut(k) else {
                continue;
            };
            a.fz.push(c.tire.fz_n);
            if c.tire.fz_n <= WHEEL_LIFT_LOAD_N {
                a.lift_steps += 1;
                a.first_lift_s.get_or_insert(x.time_s);
            }
            a.travel.push(c.suspension_travel_m);
            a.phi.push(c.damper.bypass_open_fraction);
            a.pos.push(c.damper_position_m);
            if let Some((lo, hi)) = self.spans[k]
                && c.damper_position_m > lo
                && c.damper_position_m < hi
            {
                a.in_span_steps += 1;
            }
            a.energy_j += c.damper_power_w * dt;
            if let Some(t) = c.damper_thermal {
                let o = a.oil.get_or_insert(OilAcc {
                    // The state after the window's first step (its energy is counted in
                    // `energy_j`: the window's balance is off by one step's heat).
                    start_c: t.temperature_c,
                    end_c: t.temperature_c,
                    max_c: t.temperature_c,
                    rejected_start_j: t.heat_rejected_j,
                    rejected_end_j: t.heat_rejected_j,
                });
                o.end_c = t.temperature_c;
                o.max_c = o.max_c.max(t.temperature_c);
                o.rejected_end_j = t.heat_rejected_j;
            }
            a.force.push(c.damper.force_n);
            a.vel.push(c.damper_velocity_m_s);
        }
    }
}

fn comfort_json(acc: &[ComfortAccumulator; 3], rot: &[ComfortAccumulator; 3]) -> Value {
    let [x, y, z] = [acc[0].finish(), acc[1].finish(), acc[2].finish()];
    let r: Vec<ComfortMeasures> = rot.iter().map(|a| a.finish()).collect();
    let av = (x.aw.powi(2) + y.aw.powi(2) + z.aw.powi(2)).sqrt();
    let av_rot =
        (av * av + (0.63 * r[0].aw).powi(2) + (0.4 * r[1].aw).powi(2) + (0.2 * r[2].aw).powi(2))
            .sqrt();
    json!({
        "x": cm(&x), "y": cm(&y), "z": cm(&z),
        "roll": cm(&r[0]), "pitch": cm(&r[1]), "yaw": cm(&r[2]),
        "vibration_total_value_m_s2": av,
        "vibration_total_value_with_rotation_m_s2": av_rot,
    })
}

/// A metric that means nothing for this run: `null` in the group, its reason under the
/// group's `null_reasons`.
fn not_applicable(group: &mut Map<String, Value>, key: &str, reason: impl Into<String>) {
    group.insert(key.into(), Value::Null);
    let reasons = group
        .entry("null_reasons")
        .or_insert_with(|| Value::Object(Map::new()));
    if let Value::Object(m) = reasons {
        m.insert(key.into(), Value::String(reason.into()));
    }
}

/// Peak |roll| below which a run has no sustained roll to overshoot, °.
pub const MIN_SUSTAINED_ROLL_DEG: f64 = 0.5;

/// All metrics of a run.
pub fn run_metrics(setup: &RunSetup, r: &RunResult) -> Value {
    let a = &r.metrics;
    let dt = setup.scenario.dt_s;
    let simulated_s = a.steps as f64 * dt;
    if a.steps == 0 {
        // The run ended (a rollover) before its metrics window began.
        let mut m = Map::new();
        for (k, v) in [
            ("scenario", json!(setup.scenario.name)),
            ("damper", json!(setup.damper_name)),
            ("vehicle", json!(setup.vehicle.name)),
            ("road", json!(setup.road.name)),
            ("duration_s", json!(r.metrics_duration_s())),
            ("requested_duration_s", json!(setup.scenario.duration_s)),
            ("dt_s", json!(dt)),
            ("steps", json!(r.steps_run)),
            ("metrics_steps", json!(0)),
            ("wall_time_s", json!(r.wall_time_s)),
        ] {
            m.insert(k.into(), v);
        }
        let why = format!(
            "the run ended at t = {:.3} s, before its metrics window began at {:.3} s (metrics_start_s)",
            r.metrics_duration_s(),
            setup.scenario.metrics_start_s
        );
        for g in [
            "comfort",
            "handling",
            "road_holding",
            "suspension",
            "damper",
        ] {
            not_applicable(&mut m, g, why.clone());
        }
        if let RunEnd::Rollover { time_s, .. } = r.end {
            m.insert("rollover_time_s".into(), json!(time_s));
        }
        return Value::Object(m);
    }
    let deg = 180.0 / std::f64::consts::PI;
    let seat_c = comfort_json(&a.seat, &a.rot);
    let cg_c = comfort_json(&a.cg, &a.rot);
    let comfort_group = json!({
        "aw_z_m_s2": seat_c["z"]["aw_m_s2"],
        "vdv_z_m_s1_75": seat_c["z"]["vdv_m_s1_75"],
        "mtvv_z_m_s2": seat_c["z"]["mtvv_m_s2"],
        "crest_factor_z": seat_c["z"]["crest_factor"],
        "aw_x_m_s2": seat_c["x"]["aw_m_s2"],
        "aw_y_m_s2": seat_c["y"]["aw_m_s2"],
        "vibration_total_value_m_s2": seat_c["vibration_total_value_m_s2"],
        "motion_sickness_aw_z_m_s2": a.motion_sickness.finish().aw,
        "seat": seat_c,
        "cg": cg_c,
        "point": "driver seat (body frame, kinematic acceleration without gravity)",
    });
    // The history-based measures come from the bounded record.
    let rec = r.record.samples();
    let t: Vec<f64> = rec.iter().map(|x| x.time_s).collect();
    let roll: Vec<f64> = rec.iter().map(|x| x.attitude_rad[0] * deg).collect();
    let steering_none = matches!(
        setup.scenario.steering,
        SteeringSpec::Open(SteeringProgram::None)
    );
    let mut handling = Map::new();
    // ISO 15037-1: handling signals low-pass filtered without phase shift before their
    // peaks are taken (from the record, at its interval).
    let rec_dt = if t.len() > 1 { t[1] - t[0] } else { dt };
    let filtered = |f: &dyn Fn(&Sample) -> f64| {
        let x: Vec<f64> = rec.iter().map(f).collect();
        crate::metrics::zero_phase_lowpass(&x, rec_dt, crate::metrics::HANDLING_CUTOFF_HZ)
    };
    let ay_f = filtered(&|x| x.accel_body_m_s2[1]);
    let yaw_rate_f = filtered(&|x| x.rates_body_rad_s[2] * deg);
    let roll_rate_f = filtered(&|x| x.rates_body_rad_s[0] * deg);
    let peak = |x: &[f64], unfiltered: f64| {
        if x.is_empty() {
            unfiltered
        } else {
            crate::metrics::peak_abs(x)
        }
    };
    handling.insert(
        "signal_filter".into(),
        json!(format!(
            "lateral acceleration, yaw rate and roll rate low-pass filtered before peaks and gradients, as ISO 15037-1 asks; the filter is vsasim's choice: 2nd-order Butterworth, {} Hz, forward and backward (zero phase)",
            crate::metrics::HANDLING_CUTOFF_HZ
        )),
    );
    handling.insert("peak_roll_deg".into(), json!(a.roll_deg.peak_abs()));
    handling.insert(
        "peak_roll_rate_deg_s".into(),
        json!(peak(&roll_rate_f, a.roll_rate_deg_s.peak_abs())),
    );
    if steering_none {
        not_applicable(
            &mut handling,
            "roll_overshoot_pct",
            "no steering input: the run has no sustained roll to overshoot",
        );
    } else if a.roll_deg.peak_abs() < MIN_SUSTAINED_ROLL_DEG {
        not_applicable(
            &mut handling,
            "roll_overshoot_pct",
            format!(
                "peak |roll| {:.2}° is below {MIN_SUSTAINED_ROLL_DEG}°: no sustained roll to overshoot",
                a.roll_deg.peak_abs()
            ),
        );
    } else {
        handling.insert(
            "roll_overshoot_pct".into(),
            json!(sustained_overshoot_pct(&roll)),
        );
    }
    handling.insert("peak_pitch_deg".into(), json!(a.pitch_deg.peak_abs()));
    handling.insert(
        "peak_lateral_accel_m_s2".into(),
        json!(peak(&ay_f, a.ay.peak_abs())),
    );
    handling.insert(
        "peak_yaw_rate_deg_s".into(),
        json!(peak(&yaw_rate_f, a.yaw_rate_deg_s.peak_abs())),
    );
    handling.insert("peak_sideslip_deg".into(), json!(a.beta_deg.peak_abs()));
    handling.insert("peak_lateral_load_transfer_ratio".into(), json!(a.ltr_max));
    if matches!(setup.scenario.steering, SteeringSpec::Path { .. }) {
        handling.insert("max_path_deviation_m".into(), json!(a.path_dev.peak_abs()));
        handling.insert("rms_path_deviation_m".into(), json!(a.path_dev.rms()));
    }
    let rollover = match r.end {
        RunEnd::Rollover {
            time_s,
            roll_deg,
            tipping_angle_deg,
        } => json!({
            "occurred": true,
            "time_s": time_s,
            "roll_deg": roll_deg,
            "tipping_angle_deg": tipping_angle_deg,
            "criterion": "|roll| beyond the static tipping angle atan(track / (2 · CoM height)); the run ends there",
        }),
        RunEnd::Completed | RunEnd::ManoeuvreEnded { .. } => json!({"occurred": false}),
    };
    handling.insert("rollover".into(), rollover);
    let sides = ["left", "right"];
    let mut two_wheel = Map::new();
    for (i, side) in sides.iter().enumerate() {
        two_wheel.insert(
            (*side).into(),
            json!({
                "lift_time_s": a.side_lift_steps[i] as f64 * dt,
                "first_lift_s": a.side_first_lift_s[i],
            }),
        );
    }
    handling.insert("two_wheel_lift".into(), Value::Object(two_wheel));
    if let SteeringSpec::Open(SteeringProgram::SlowlyIncreasingSteer(p)) = &setup.scenario.steering
    {
        handling.insert(
            "slowly_increasing_steer".into(),
            slowly_increasing_steer(p, r, rec, &t),
        );
    }
    if let SteeringSpec::Open(SteeringProgram::Step {
        start_s,
        angle_rad,
        rate_rad_s,
    }) = setup.scenario.steering
    {
        let t0 = start_s + 0.5 * angle_rad.abs() / rate_rad_s;
        if let RunEnd::Rollover { time_s, .. } = r.end {
            not_applicable(
                &mut handling,
                "step_steer",
                format!("the vehicle rolled over at t = {time_s:.3} s: no steady state"),
            );
        } else if start_s < setup.scenario.metrics_start_s + 0.1 {
            not_applicable(
                &mut handling,
                "step_steer",
                format!(
                    "the steering step at t = {start_s:.2} s starts before (or within 0.1 s of) the metrics window at {:.2} s: set metrics_start_s below the step",
                    setup.scenario.metrics_start_s
                ),
            );
        } else if t.last().copied().unwrap_or(0.0) < t0 + 2.0 {
            not_applicable(
                &mut handling,
                "step_steer",
                format!(
                    "the run ends {:.2} s after the step's mid-point: at least 2 s are needed to reach a steady state",
                    t.last().copied().unwrap_or(0.0) - t0
                ),
            );
        } else {
            // The filtered signals, as every handling peak here (ISO 15037-1): the lateral
            // acceleration is a 1 ms difference of the velocity, and its ripple would move
            // the peak and the 90 % crossing.
            let yr = step_response(&t, &yaw_rate_f, t0);
            let la = step_response(&t, &ay_f, t0);
            let sw = angle_rad * deg;
            let stride_steps = r.record.stride();
            let last_s = (1.0 / (dt * stride_steps as f64)).round() as usize;
            let mut st = Map::new();
            st.insert("t0_s".into(), json!(t0));
            st.insert("record_interval_s".into(), json!(dt * stride_steps as f64));
            for (key, v) in [
                ("yaw_rate_response_time_s", yr.response_time_s),
                ("yaw_rate_peak_response_time_s", yr.peak_response_time_s),
                ("lateral_accel_response_time_s", la.response_time_s),
            ] {
                if v.is_finite() {
                    st.insert(key.into(), json!(v));
                } else {
                    not_applicable(
                        &mut st,
                        key,
                        "the response never reached 90 % of its steady value after the step, or rose to it without a peak",
                    );
                }
            }
            st.insert("yaw_rate_overshoot_pct".into(), json!(yr.overshoot_pct));
            st.insert("steady_yaw_rate_gain_1_s".into(), json!(yr.steady / sw));
            st.insert(
                "steady_lateral_accel_gain_m_s2_per_deg".into(),
                json!(la.steady / sw),
            );
            st.insert("steady_lateral_accel_m_s2".into(), json!(la.steady));
            if la.steady.abs() < 0.1 {
                not_applicable(
                    &mut st,
                    "roll_gradient_deg_per_m_s2",
                    format!(
                        "steady lateral acceleration {:.3} m/s² is too small for a gradient",
                        la.steady
                    ),
                );
            } else {
                st.insert(
                    "roll_gradient_deg_per_m_s2".into(),
                    json!(mean(&roll[roll.len().saturating_sub(last_s)..]) / la.steady),
                );
            }
            handling.insert("step_steer".into(), Value::Object(st));
        }
    }
    handling_transients(setup, rec, &ay_f, &yaw_rate_f, &mut handling);
    if let SteeringSpec::Path { path, .. } = &setup.scenario.steering
        && path == "iso3888_2"
    {
        handling.insert("iso3888_2".into(), iso3888_2_course(setup, rec));
    }
    if let SteeringSpec::Path { path, .. } = &setup.scenario.steering
        && path == "circle"
    {
        let (xf, xr) = super::axle_positions(&setup.vehicle);
        let wheelbase = xf - xr;
        let ratio = setup.vehicle.steering_ratio;
        match steady_state_circle(rec, &ay_f, &yaw_rate_f, wheelbase, ratio) {
            Ok(m) => {
                handling.insert(
                    "roll_gradient_deg_per_m_s2".into(),
                    json!(m["roll_gradient_deg_per_m_s2"]),
                );
                handling.insert(
                    "understeer_gradient_deg_per_m_s2".into(),
                    json!(m["understeer_gradient_deg_per_m_s2"]),
                );
                handling.insert("steady_state_circle".into(), Value::Object(m));
            }
            Err(why) => {
                for k in [
                    "roll_gradient_deg_per_m_s2",
                    "understeer_gradient_deg_per_m_s2",
                ] {
                    not_applicable(&mut handling, k, why.clone());
                }
            }
        }
    }
    // Road holding, suspension, damper, per corner.
    let (mut rh, mut su, mut da) = (Map::new(), Map::new(), Map::new());
    let (mut ratios, mut min_load, mut lift_time) = (Vec::new(), f64::INFINITY, 0.0f64);
    for (k, id) in r.info.corners.iter().enumerate() {
        let c = &a.corners[k];
        let fz0 = c.fz.mean();
        let dyn_rms = c.fz.std();
        let lift = c.lift_steps as f64 * dt;
        ratios.push(dyn_rms / fz0.max(1.0));
        min_load = min_load.min(c.fz.min());
        lift_time = lift_time.max(lift);
        rh.insert(
            id.as_str().into(),
            json!({
                "rms_dynamic_tire_load_ratio": dyn_rms / fz0.max(1.0),
                "mean_tire_load_n": fz0,
                "min_tire_load_n": c.fz.min(),
                "wheel_lift_time_s": lift,
                "first_wheel_lift_s": c.first_lift_s,
            }),
        );
        let in_span = if r.info.bypass_spans_m[k].is_some() {
            c.in_span_steps as f64 / a.steps.max(1) as f64
        } else {
            0.0
        };
        su.insert(
            id.as_str().into(),
            json!({
                "max_bump_travel_m": c.travel.max(),
                "max_rebound_travel_m": -c.travel.min(),
                "rms_travel_m": c.travel.std(),
                "fraction_in_bypass_span": in_span,
                "mean_bypass_open_fraction": c.phi.mean(),
                "damper_position_min_m": c.pos.min(),
                "damper_position_max_m": c.pos.max(),
            }),
        );
        let mut dj = json!({
            "energy_dissipated_j": c.energy_j,
            "peak_force_n": c.force.peak_abs(),
            "rms_velocity_m_s": c.vel.rms(),
            "peak_velocity_m_s": c.vel.peak_abs(),
        });
        if let (Some(o), Some(th)) = (c.oil, setup.dampers.get(k).and_then(|d| d.thermal())) {
            let m = dj.as_object_mut().expect("object");
            m.insert("oil_temp_start_c".into(), json!(o.start_c));
            m.insert("oil_temp_end_c".into(), json!(o.end_c));
            m.insert("oil_temp_max_c".into(), json!(o.max_c));
            m.insert(
                "heat_rejected_j".into(),
                json!(o.rejected_end_j - o.rejected_start_j),
            );
            m.insert(
                "heat_capacity_j_per_k".into(),
                json!(th.heat_capacity_j_per_k),
            );
            m.insert(
                "thermal_window".into(),
                json!("oil temperatures, energy and heat over the metrics window, from its first sample (after that step) to its last"),
            );
        }
        da.insert(id.as_str().into(), dj);
    }
    let total_energy: f64 = a.corners.iter().map(|c| c.energy_j).sum();
    json!({
        "scenario": setup.scenario.name,
        "damper": setup.damper_name,
        "vehicle": setup.vehicle.name,
        "load_case": setup.vehicle.applied_load_case.as_deref().unwrap_or("none"),
        "csv_rate_hz": setup.scenario.csv_rate_hz,
        "road": setup.road.name,
        "duration_s": r.metrics_duration_s(),
        "metrics_window_s": [setup.scenario.metrics_start_s, setup.scenario.metrics_start_s + simulated_s],
        "metrics_window": "the metrics cover this window of the run (after settling and the start-up transient; scenario key metrics_start_s)",
        "requested_duration_s": setup.scenario.duration_s,
        "dt_s": dt,
        "steps": r.steps_run,
        "metrics_steps": a.steps,
        "wall_time_s": r.wall_time_s,
        "real_time_factor": r.metrics_duration_s() / r.wall_time_s,
        "solver": {
            "iterations": r.solver_iterations,
            "max_joint_error_m": r.max_joint_error_m.1,
            "worst_joint": r.max_joint_error_m.0,
        },
        "comfort": comfort_group,
        "handling": Value::Object(handling),
        "road_holding": {
            "rms_dynamic_tire_load_ratio": mean(&ratios),
            "min_tire_load_n": min_load,
            "wheel_lift_time_s": lift_time,
            "wheel_lift_load_threshold_n": WHEEL_LIFT_LOAD_N,
            "corners": Value::Object(rh),
        },
        "suspension": {"corners": Value::Object(su)},
        "damper": {"total_energy_dissipated_j": total_energy, "corners": Value::Object(da)},
    })
}

/// ISO 3888-2 driven validly or not: the body's plan-view footprint (overall width; the
/// vehicle file's length and front overhang, or the tyres' front and rear edges without
/// them) against the cones of each lane ([`crate::metrics::course`]), the entry speed
/// (as the front passes the course's start) and the exit speed (as the rear leaves it).
/// A run that displaces a cone, or does not finish the course, is not a valid run: its
/// other figures are no ISO 3888-2 result.
fn iso3888_2_course(setup: &RunSetup, rec: &[Sample]) -> Value {
    use crate::metrics::course::{Footprint, edge_violations};
    let v = &setup.vehicle;
    let (xf, xr) = super::axle_positions(v);
    let radius = |front: bool| {
        v.corners
            .iter()
            .find(|c| c.id.is_front() == front)
            .map_or(0.0, |c| c.tire.unloaded_radius_m)
    };
    let (front_m, rear_m, source) = match (v.length_m, v.front_overhang_m) {
        (Some(l), Some(o)) => (xf + o, l - (xf + o), "length_m and front_overhang_m"),
        _ => (
            xf + radius(true),
            -xr + radius(false),
            "the tyres' front and rear edges (no length_m in the vehicle file)",
        ),
    };
    let fp = Footprint {
        front_m,
        rear_m,
        half_width_m: 0.5 * v.width_m,
    };
    let lanes = crate::driver::Path::iso3888_2_lanes(v.width_m);
    let course_end = lanes.iter().map(|l| l.1).fold(0.0, f64::max);
    let course_start = lanes.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
    let hits = edge_violations(
        &lanes,
        &fp,
        rec.iter().map(|s| {
            (
                s.time_s,
                s.position_m[0],
                s.position_m[1],
                s.attitude_rad[2],
            )
        }),
    );
    let speed_kph = |s: &Sample| s.velocity_body_m_s[0] * 3.6;
    let entry = rec
        .iter()
        .find(|s| s.position_m[0] + front_m >= course_start);
    let exit = rec.iter().find(|s| s.position_m[0] - rear_m >= course_end);
    let names = ["entry lane", "side lane", "exit lane"];
    let largest = hits.iter().map(|h| h.depth_m).fold(0.0, f64::max);
    json!({
        "valid": hits.is_empty() && exit.is_some(),
        "completed": exit.is_some(),
        "cones_hit": hits.len(),
        "largest_boundary_violation_m": largest,
        "violations": hits.iter().map(|h| json!({
            "lane": names.get(h.lane).copied().unwrap_or("lane"),
            "edge": if h.left { "left" } else { "right" },
            "depth_m": h.depth_m,
            "x_m": h.x_m,
            "time_s": h.time_s,
        })).collect::<Vec<_>>(),
        "entry_speed_kph": entry.map(speed_kph),
        "exit_speed_kph": exit.map(speed_kph),
        "footprint_m": {"front": front_m, "rear": rear_m, "width": v.width_m, "from": source},
        "lanes_m": lanes.iter().map(|l| json!({"x_from": l.0, "x_to": l.1, "y_right": l.2, "y_left": l.3})).collect::<Vec<_>>(),
        "rule": "a lane edge counts as hit (its cones displaced) where any corner of the body's footprint lies over the lane's stretch and beyond the edge; valid = no edge hit and the course completed",
    })
}

/// Lateral-acceleration range of the ISO 4138 gradients, m/s²: the linear range of a
/// passenger car (the gradients are slopes at small lateral acceleration).
const CIRCLE_FIT_RANGE_M_S2: (f64, f64) = (1.0, 4.0);

/// ISO 4138 steady-state circular driving, constant radius, slowly rising speed: the roll
/// gradient dφ/da_y and the understeer gradient d(δ − L·r/v)/da_y (δ the road-wheel angle,
/// steering-wheel angle over the steering ratio; L·r/v the Ackermann angle of the driven
/// curvature), both fitted by least squares over the samples whose filtered |a_y| lies in
/// [`CIRCLE_FIT_RANGE_M_S2`]; and the sideslip gradient.
fn steady_state_circle(
    rec: &[Sample],
    ay_f: &[f64],
    yaw_rate_f_deg_s: &[f64],
    wheelbase_m: f64,
    steering_ratio: f64,
) -> Result<Map<String, Value>, String> {
    let deg = 180.0 / std::f64::consts::PI;
    let (lo, hi) = CIRCLE_FIT_RANGE_M_S2;
    let (mut ay, mut roll, mut us, mut beta) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, x) in rec.iter().enumerate() {
        let a = ay_f[i].abs();
        let v = x.velocity_body_m_s[0];
        if !(lo..=hi).contains(&a) || v < 1.0 {
            continue;
        }
        let sign = ay_f[i].signum();
        let r = yaw_rate_f_deg_s[i] / deg;
        let delta = x.steering_wheel_rad / steering_ratio;
        ay.push(a);
        roll.push(x.attitude_rad[0] * deg * sign);
        us.push((delta - wheelbase_m * r / v) * deg * sign);
        beta.push(x.velocity_body_m_s[1].atan2(v) * deg * sign);
    }
    let covered = ay
        .iter()
        .fold((f64::INFINITY, 0.0f64), |m, &v| (m.0.min(v), m.1.max(v)));
    if ay.len() < 50 || covered.1 - covered.0 < 0.5 * (hi - lo) {
        return Err(format!(
            "the run's filtered lateral acceleration covers {:.2} to {:.2} m/s² in {} samples: the fit needs most of {lo} to {hi} m/s² (raise the speed ramp's end or lengthen the run)",
            covered.0,
            covered.1,
            ay.len()
        ));
    }
    let fit = |y: &[f64]| crate::metrics::linear_fit(&ay, y).map_or(f64::NAN, |(b, _)| b);
    let mut m = Map::new();
    m.insert("roll_gradient_deg_per_m_s2".into(), json!(fit(&roll).abs()));
    m.insert("understeer_gradient_deg_per_m_s2".into(), json!(fit(&us)));
    m.insert("sideslip_gradient_deg_per_m_s2".into(), json!(fit(&beta)));
    m.insert(
        "fit_lateral_accel_m_s2".into(),
        json!([covered.0, covered.1]),
    );
    m.insert("fit_samples".into(), json!(ay.len()));
    m.insert(
        "method".into(),
        json!("ISO 4138 constant radius, slowly rising speed; least-squares slopes against the filtered lateral acceleration; understeer = road-wheel angle (steering-wheel angle / steering ratio) less the Ackermann angle L r / v, positive understeer"),
    );
    Ok(m)
}

/// Lateral acceleration above which a side counts as the loaded (outer) one, m/s².
const LOADED_SIDE_MIN_AY_M_S2: f64 = 1.0;

/// NHTSA's wheel-lift criterion: both wheels of a side 2 in (50.8 mm) off the ground.
const WHEEL_LIFT_CRITERION_M: f64 = 0.0508;

/// Measures every manoeuvre reports from the record (r.m.s. lateral load transfer, the
/// loaded side's minimum tyre load, wheel lift heights), and those its standard names:
/// FMVSS 126 S7.6.1 for one slowly increasing steer run: how the ramp ended and A from
/// the regression of the lateral acceleration on the steering-wheel angle
/// ([`crate::metrics::fmvss126::sis_fit`]), from the record.
fn slowly_increasing_steer(
    p: &crate::driver::SlowlyIncreasingSteer,
    r: &RunResult,
    rec: &[Sample],
    t: &[f64],
) -> Value {
    let deg = 180.0 / std::f64::consts::PI;
    let mut m = Map::new();
    m.insert(
        "direction".into(),
        json!(if p.rate_rad_s < 0.0 { "right" } else { "left" }),
    );
    m.insert("rate_deg_s".into(), json!(p.rate_rad_s * deg));
    match r.end {
        RunEnd::ManoeuvreEnded {
            ramp_end_s,
            by_lateral_accel,
            ..
        } => {
            m.insert("ramp_end_s".into(), json!(ramp_end_s));
            m.insert(
                "ramp_ended_by".into(),
                json!(if by_lateral_accel {
                    "lateral_acceleration"
                } else {
                    "angle_limit"
                }),
            );
        }
        RunEnd::Rollover { time_s, .. } => not_applicable(
            &mut m,
            "ramp_end_s",
            format!("the vehicle rolled over at t = {time_s:.3} s, during the ramp"),
        ),
        RunEnd::Completed => not_applicable(
            &mut m,
            "ramp_end_s",
            "the run reached duration_s before the ramp ended: the ramp had not reached its lateral acceleration nor its angle limit",
        ),
    }
    m.insert(
        "final_steering_wheel_deg".into(),
        json!(rec.last().map(|x| x.steering_wheel_rad * deg)),
    );
    let swa: Vec<f64> = rec.iter().map(|x| x.steering_wheel_rad * deg).collect();
    let ay: Vec<f64> = rec.iter().map(|x| x.accel_body_m_s2[1]).collect();
    match crate::metrics::fmvss126::sis_fit(t, &swa, &ay, p.rate_rad_s) {
        Ok(f) => {
            m.insert("a_deg".into(), json!(f.a_deg));
            m.insert("fit".into(), json!(f));
        }
        Err(e) => not_applicable(&mut m, "a_deg", e.to_string()),
    }
    m.insert(
        "method".into(),
        json!(format!(
            "FMVSS 126 S7.6.1: A is the steering-wheel angle that produces {} g, from a least-squares line of the lateral acceleration (CoM, chassis frame) against the steering-wheel angle over the samples between {} g and {} g before the acceleration first leaves that band (NHTSA TP-126), both filtered by a {}-pole phaseless Butterworth filter (order {} forward and backward) at {} Hz (angle, S7.11.1) and {} Hz (acceleration, S7.11.3); rounded to 0.1 deg, signed as the steer (positive left)",
            crate::metrics::fmvss126::A_LATERAL_ACCEL_G,
            crate::metrics::fmvss126::SIS_FIT_BAND_G.0,
            crate::metrics::fmvss126::SIS_FIT_BAND_G.1,
            2 * crate::metrics::fmvss126::BUTTERWORTH_ORDER,
            crate::metrics::fmvss126::BUTTERWORTH_ORDER,
            crate::metrics::fmvss126::SWA_CUTOFF_HZ,
            crate::metrics::fmvss126::ACCEL_CUTOFF_HZ,
        )),
    );
    Value::Object(m)
}

/// FMVSS 126's yaw-rate ratios and lateral displacement for a sine with dwell, the
/// fishhook's reversal time and two-wheel lift.
fn handling_transients(
    setup: &RunSetup,
    rec: &[Sample],
    ay_f: &[f64],
    yaw_rate_f: &[f64],
    handling: &mut Map<String, Value>,
) {
    let ids: Vec<_> = setup.vehicle.corners.iter().map(|c| c.id).collect();
    let left = |i: usize| matches!(ids[i], CornerId::Fl | CornerId::Rl);
    if ids.len() == 4 && !rec.is_empty() {
        let (mut ltr2, mut min_loaded) = (0.0, f64::INFINITY);
        let mut lift = [0.0f64; 4];
        let mut side_lift = [0.0f64; 2];
        for (k, x) in rec.iter().enumerate() {
            let fz = |i: usize| x.corners[i].tire.fz_n;
            let (l, r): (f64, f64) = (0..4).fold((0.0, 0.0), |(l, r), i| {
                if left(i) {
                    (l + fz(i), r)
                } else {
                    (l, r + fz(i))
                }
            });
            let ltr = if l + r > 0.0 { (r - l) / (l + r) } else { 0.0 };
            ltr2 += ltr * ltr;
            if ay_f[k].abs() > LOADED_SIDE_MIN_AY_M_S2 {
                // Left turn (a_y > 0): the right side is the outer, loaded one.
                for i in (0..4).filter(|&i| left(i) == (ay_f[k] < 0.0)) {
                    min_loaded = min_loaded.min(fz(i));
                }
            }
            let mut h = [0.0f64; 4];
            for (i, c) in x.corners.iter().enumerate() {
                let r0 = setup.vehicle.corners[i].tire.unloaded_radius_m;
                h[i] = (c.wheel_center_m[2] - c.road_height_m - r0).max(0.0);
                lift[i] = lift[i].max(h[i]);
            }
            for (side, is_left) in [(0, true), (1, false)] {
                let both = (0..4)
                    .filter(|&i| left(i) == is_left)
                    .map(|i| h[i])
                    .fold(f64::INFINITY, f64::min);
                side_lift[side] = side_lift[side].max(both);
            }
        }
        handling.insert(
            "rms_lateral_load_transfer_ratio".into(),
            json!((ltr2 / rec.len() as f64).sqrt()),
        );
        if min_loaded.is_finite() {
            handling.insert("min_loaded_side_tyre_load_n".into(), json!(min_loaded));
        } else {
            not_applicable(
                handling,
                "min_loaded_side_tyre_load_n",
                format!("|a_y| never exceeds {LOADED_SIDE_MIN_AY_M_S2} m/s²: no loaded side"),
            );
        }
        let mut wl = Map::new();
        for (i, id) in ids.iter().enumerate() {
            wl.insert(id.as_str().into(), json!(lift[i]));
        }
        handling.insert("max_wheel_lift_m".into(), Value::Object(wl));
        handling.insert(
            "max_two_wheel_lift_m".into(),
            json!({"left": side_lift[0], "right": side_lift[1]}),
        );
        handling.insert(
            "two_wheel_lift_over_50_8mm".into(),
            json!(side_lift.iter().any(|&v| v >= WHEEL_LIFT_CRITERION_M)),
        );
    }
    let t: Vec<f64> = rec.iter().map(|x| x.time_s).collect();
    let at = |time: f64, y: &[f64]| -> Option<f64> {
        let j = t.partition_point(|&v| v < time);
        (j > 0 && j < t.len()).then(|| {
            let f = (time - t[j - 1]) / (t[j] - t[j - 1]);
            y[j - 1] + (y[j] - y[j - 1]) * f
        })
    };
    match &setup.scenario.steering {
        SteeringSpec::Open(SteeringProgram::SineWithDwell {
            start_s,
            amplitude_rad,
            frequency_hz,
            dwell_s,
        }) => {
            // FMVSS 126 S5.2: yaw-rate ratios at 1.0 s and 1.75 s after the completion of
            // steer against the first local peak of the countersteer's yaw rate; lateral
            // displacement of the CoM 1.07 s after the beginning of steer.
            let t_cos = start_s + 1.0 / frequency_hz + dwell_s;
            // S7.11: the beginning of steer is where the steering-wheel angle reaches 5°
            // (on the sine's first quarter), not the command's start.
            let bos_deg = 5.0f64;
            let amp_deg = amplitude_rad.abs().to_degrees();
            let t_bos = if amp_deg > bos_deg {
                start_s + (bos_deg / amp_deg).asin() / (2.0 * std::f64::consts::PI * frequency_hz)
            } else {
                *start_s
            };
            let sign = -amplitude_rad.signum();
            // The ratios' denominator: "the first local peak yaw rate produced by the
            // reversal of the steering wheel" (S7.11), not the largest yaw rate after it;
            // a car that spins may pass the first peak later (the largest is kept beside
            // it). Crests within 50 ms of a larger value are not peaks.
            let countersteer: Vec<f64> = yaw_rate_f.iter().map(|r| r * sign).collect();
            let from = start_s + 0.5 / frequency_hz;
            let first =
                crate::metrics::first_local_peak(&t, &countersteer, from, t_cos + 1.0, 0.05);
            let largest = t
                .iter()
                .zip(&countersteer)
                .filter(|(ti, _)| **ti >= from && **ti <= t_cos + 1.0)
                .map(|(_, r)| *r)
                .fold(0.0f64, f64::max);
            let peak = first.map_or(0.0, |p| p.1);
            let mut m = Map::new();
            m.insert("beginning_of_steer_s".into(), json!(t_bos));
            m.insert("completion_of_steer_s".into(), json!(t_cos));
            m.insert("peak_yaw_rate_deg_s".into(), json!(peak));
            m.insert("peak_yaw_rate_time_s".into(), json!(first.map(|p| p.0)));
            m.insert("max_yaw_rate_after_reversal_deg_s".into(), json!(largest));
            for (key, rate_key, dt) in [
                (
                    "yaw_rate_ratio_at_1_00_s_pct",
                    "yaw_rate_at_1_00_s_deg_s",
                    1.0,
                ),
                (
                    "yaw_rate_ratio_at_1_75_s_pct",
                    "yaw_rate_at_1_75_s_deg_s",
                    1.75,
                ),
            ] {
                match at(t_cos + dt, yaw_rate_f) {
                    Some(r) if peak > 0.0 => {
                        m.insert(key.into(), json!(100.0 * r * sign / peak));
                        // The ratio's numerator on its own, in the countersteer's sense: a
                        // ratio moves with its denominator too (the peak), and a car that
                        // spins keeps this near the peak whatever the ratio says of it.
                        m.insert(rate_key.into(), json!(r * sign));
                    }
                    _ => not_applicable(
                        &mut m,
                        key,
                        "the run ends before that instant, or the countersteer's yaw rate has no local peak by 1 s after the completion of steer",
                    ),
                }
            }
            let y0: Vec<f64> = rec.iter().map(|x| x.position_m[1]).collect();
            match (at(t_bos, &y0), at(t_bos + 1.07, &y0)) {
                (Some(a), Some(b)) => {
                    m.insert(
                        "lateral_displacement_at_1_07_s_m".into(),
                        json!((b - a) * amplitude_rad.signum()),
                    );
                }
                _ => not_applicable(
                    &mut m,
                    "lateral_displacement_at_1_07_s_m",
                    "the run ends before 1.07 s after the beginning of steer",
                ),
            }
            m.insert(
                "criteria".into(),
                json!("FMVSS 126: ratio at 1.00 s <= 35 %, at 1.75 s <= 20 %, lateral displacement >= 1.83 m (GVWR <= 3500 kg)"),
            );
            handling.insert("sine_with_dwell".into(), Value::Object(m));
        }
        SteeringSpec::Open(SteeringProgram::Fishhook(f)) => {
            // The reversal instant: where the steering wheel leaves the amplitude.
            let rev = rec
                .iter()
                .skip_while(|x| (x.steering_wheel_rad - f.amplitude_rad).abs() > 1e-9)
                .find(|x| (x.steering_wheel_rad - f.amplitude_rad).abs() > 1e-9)
                .map(|x| x.time_s);
            let mut m = Map::new();
            match rev {
                Some(tr) => {
                    m.insert("reversal_s".into(), json!(tr));
                    m.insert(
                        "dwell_s".into(),
                        json!(tr - f.start_s - f.amplitude_rad.abs() / f.rate_rad_s),
                    );
                }
                None => not_applicable(&mut m, "reversal_s", "the run ends before the reversal"),
            }
            m.insert(
                "criteria".into(),
                json!("NHTSA fishhook: two-wheel lift when both wheels of a side are at least 50.8 mm (2 in) off the ground (handling.two_wheel_lift_over_50_8mm)"),
            );
            handling.insert("fishhook".into(), Value::Object(m));
        }
        _ => {}
    }
}
