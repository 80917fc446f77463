//! Step convergence: a scenario's headline KPIs against the integration step, and the
//! largest step whose KPIs stay within tolerance of the finest step's (pure: reads the runs'
//! `metrics.json` values, runs nothing).

use serde_json::Value;

/// How far a KPI may move from the finest step's value, relative.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Tolerance {
    /// ISO 2631 comfort figures (r.m.s. and their running and fourth-power forms): 1 %.
    Comfort,
    /// Everything else: 0.5 %.
    Other,
}

impl Tolerance {
    /// The relative tolerance.
    pub fn relative(self) -> f64 {
        match self {
            Self::Comfort => 0.01,
            Self::Other => 0.005,
        }
    }
}

/// What a scenario measures, and so which KPIs are its headline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// A rough road: r.m.s. comfort, road holding, damper energy.
    Ride,
    /// Obstacles: peak comfort figures, the lowest tyre load, the damper's peak force.
    Obstacle,
    /// A steering manoeuvre: peaks of roll, yaw, lateral acceleration and sideslip, and the
    /// step-steer figures.
    Handling,
    /// A long run: the oil's temperature rise.
    Thermal,
}

/// A headline KPI: where it is in `metrics.json`, its kind, and the magnitude below which
/// it is too small for a relative comparison to mean anything (a peak roll of 0.02° on a
/// straight road is noise, not a figure).
#[derive(Debug, Clone, Copy)]
pub struct Kpi {
    /// Name in the tables.
    pub name: &'static str,
    /// The scenarios it is a headline of.
    pub group: Group,
    /// How the value is read from `metrics.json`.
    pub read: Read,
    /// Tolerance class.
    pub tolerance: Tolerance,
    /// Smallest magnitude (of the finest step's value) that is compared, in the KPI's unit.
    pub floor: f64,
}

/// How a KPI is read.
#[derive(Debug, Clone, Copy)]
pub enum Read {
    /// A JSON pointer.
    Pointer(&'static str),
    /// The largest of a per-corner field, `damper.corners.*.FIELD`.
    CornerMax(&'static str, &'static str),
    /// The largest oil-temperature rise over the run, `oil_temp_max_c − oil_temp_start_c`.
    OilRise,
}

/// The headline KPIs, by kind: comfort, road holding, handling, damper, thermal.
pub const KPIS: &[Kpi] = &[
    Kpi {
        name: "comfort a_w,z [m/s²]",
        group: Group::Ride,
        read: Read::Pointer("/comfort/aw_z_m_s2"),
        tolerance: Tolerance::Comfort,
        floor: 0.01,
    },
    Kpi {
        name: "comfort VTV [m/s²]",
        group: Group::Ride,
        read: Read::Pointer("/comfort/vibration_total_value_m_s2"),
        tolerance: Tolerance::Comfort,
        floor: 0.01,
    },
    Kpi {
        name: "comfort MTVV z [m/s²]",
        group: Group::Obstacle,
        read: Read::Pointer("/comfort/mtvv_z_m_s2"),
        tolerance: Tolerance::Comfort,
        floor: 0.01,
    },
    Kpi {
        name: "comfort VDV z [m/s^1.75]",
        group: Group::Obstacle,
        read: Read::Pointer("/comfort/vdv_z_m_s1_75"),
        tolerance: Tolerance::Comfort,
        floor: 0.01,
    },
    Kpi {
        name: "road holding r.m.s. dynamic load ratio",
        group: Group::Ride,
        read: Read::Pointer("/road_holding/rms_dynamic_tire_load_ratio"),
        tolerance: Tolerance::Other,
        floor: 0.01,
    },
    Kpi {
        name: "road holding min tyre load [N]",
        group: Group::Obstacle,
        read: Read::Pointer("/road_holding/min_tire_load_n"),
        tolerance: Tolerance::Other,
        floor: 100.0,
    },
    Kpi {
        name: "peak roll [deg]",
        group: Group::Handling,
        read: Read::Pointer("/handling/peak_roll_deg"),
        tolerance: Tolerance::Other,
        floor: 0.5,
    },
    Kpi {
        name: "peak roll rate [deg/s]",
        group: Group::Handling,
        read: Read::Pointer("/handling/peak_roll_rate_deg_s"),
        tolerance: Tolerance::Other,
        floor: 2.0,
    },
    Kpi {
        name: "peak yaw rate [deg/s]",
        group: Group::Handling,
        read: Read::Pointer("/handling/peak_yaw_rate_deg_s"),
        tolerance: Tolerance::Other,
        floor: 2.0,
    },
    Kpi {
        name: "peak lateral acceleration [m/s²]",
        group: Group::Handling,
        read: Read::Pointer("/handling/peak_lateral_accel_m_s2"),
        tolerance: Tolerance::Other,
        floor: 1.0,
    },
    Kpi {
        name: "peak sideslip [deg]",
        group: Group::Handling,
        read: Read::Pointer("/handling/peak_sideslip_deg"),
        tolerance: Tolerance::Other,
        floor: 0.5,
    },
    Kpi {
        name: "step steer yaw-rate response time [s]",
        group: Group::Handling,
        read: Read::Pointer("/handling/step_steer/yaw_rate_response_time_s"),
        tolerance: Tolerance::Other,
        floor: 0.01,
    },
    Kpi {
        name: "step steer lateral-acceleration response time [s]",
        group: Group::Handling,
        read: Read::Pointer("/handling/step_steer/lateral_accel_response_time_s"),
        tolerance: Tolerance::Other,
        floor: 0.01,
    },
    Kpi {
        name: "step steer steady yaw-rate gain [1/s]",
        group: Group::Handling,
        read: Read::Pointer("/handling/step_steer/steady_yaw_rate_gain_1_s"),
        tolerance: Tolerance::Other,
        floor: 0.01,
    },
    Kpi {
        name: "step steer roll gradient [deg/(m/s²)]",
        group: Group::Handling,
        read: Read::Pointer("/handling/step_steer/roll_gradient_deg_per_m_s2"),
        tolerance: Tolerance::Other,
        floor: 0.01,
    },
    Kpi {
        name: "damper peak force [N]",
        group: Group::Obstacle,
        read: Read::CornerMax("damper", "peak_force_n"),
        tolerance: Tolerance::Other,
        floor: 100.0,
    },
    Kpi {
        name: "damper energy [J]",
        group: Group::Ride,
        read: Read::Pointer("/damper/total_energy_dissipated_j"),
        tolerance: Tolerance::Other,
        floor: 10.0,
    },
    Kpi {
        name: "oil temperature rise [K]",
        group: Group::Thermal,
        read: Read::OilRise,
        tolerance: Tolerance::Other,
        floor: 1.0,
    },
];

impl Kpi {
    /// The KPI's value in a run's metrics, if the run has it.
    pub fn value(&self, metrics: &Value) -> Option<f64> {
        match self.read {
            Read::Pointer(p) => metrics.pointer(p).and_then(Value::as_f64),
            Read::CornerMax(table, field) => metrics
                .pointer(&format!("/{table}/corners"))?
                .as_object()?
                .values()
                .filter_map(|c| c.get(field).and_then(Value::as_f64))
                .reduce(f64::max),
            Read::OilRise => metrics
                .pointer("/damper/corners")?
                .as_object()?
                .values()
                .filter_map(|c| {
                    Some(c.get("oil_temp_max_c")?.as_f64()? - c.get("oil_temp_start_c")?.as_f64()?)
                })
                .reduce(f64::max),
        }
    }
}

/// One step's run: its step and its metrics, or why it failed (the stability check, a
/// diverged run).
#[derive(Debug, Clone)]
pub struct StepRun {
    /// Step, s.
    pub dt_s: f64,
    /// The run's `metrics.json`, or its error.
    pub metrics: Result<Value, String>,
}

/// A KPI across the steps.
#[derive(Debug, Clone, serde::Serialize)]
pub struct KpiRow {
    /// KPI name.
    pub name: String,
    /// Tolerance class.
    pub tolerance: Tolerance,
    /// Value at each step (as [`Study::steps_s`]; `None` where the run failed).
    pub values: Vec<Option<f64>>,
    /// Relative deviation from the finest step's value at each step.
    pub deviations: Vec<Option<f64>>,
}

/// A scenario's convergence study.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Study {
    /// Scenario name.
    pub scenario: String,
    /// What it measures.
    pub groups: Vec<Group>,
    /// The steps, s, finest first.
    pub steps_s: Vec<f64>,
    /// Errors of the steps whose run failed (index, message).
    pub failures: Vec<(usize, String)>,
    /// The KPIs compared (those the finest run has above their floor).
    pub kpis: Vec<KpiRow>,
    /// Whether each step passes: every KPI within its tolerance and the run accepted.
    pub passes: Vec<bool>,
    /// The largest step that passes, with every finer step passing too, s.
    pub largest_converged_s: Option<f64>,
}

/// Compare `runs` (any order) against the finest one, on the KPIs of `groups`.
pub fn study(scenario: &str, groups: &[Group], mut runs: Vec<StepRun>) -> Study {
    runs.sort_by(|a, b| a.dt_s.total_cmp(&b.dt_s));
    let steps_s: Vec<f64> = runs.iter().map(|r| r.dt_s).collect();
    let failures: Vec<(usize, String)> = runs
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.metrics.as_ref().err().map(|e| (i, e.clone())))
        .collect();
    let reference = runs.first().and_then(|r| r.metrics.as_ref().ok());
    let mut kpis = Vec::new();
    if let Some(reference) = reference {
        for k in KPIS.iter().filter(|k| groups.contains(&k.group)) {
            let Some(v0) = k.value(reference) else {
                continue;
            };
            if !(v0.is_finite() && v0.abs() >= k.floor) {
                continue;
            }
            let values: Vec<Option<f64>> = runs
                .iter()
                .map(|r| r.metrics.as_ref().ok().and_then(|m| k.value(m)))
                .collect();
            let deviations = values
                .iter()
                .map(|v| v.map(|v| (v - v0) / v0.abs()))
                .collect();
            kpis.push(KpiRow {
                name: k.name.into(),
                tolerance: k.tolerance,
                values,
                deviations,
            });
        }
    }
    let passes: Vec<bool> = (0..runs.len())
        .map(|i| {
            runs[i].metrics.is_ok()
                && kpis
                    .iter()
                    .all(|k| k.deviations[i].is_some_and(|d| d.abs() <= k.tolerance.relative()))
        })
        .collect();
    let largest_converged_s = passes
        .iter()
        .take_while(|p| **p)
        .count()
        .checked_sub(1)
        .map(|i| steps_s[i]);
    Study {
        scenario: scenario.into(),
        groups: groups.to_vec(),
        steps_s,
        failures,
        kpis,
        passes,
        largest_converged_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(dt_s: f64, aw: f64, roll: f64) -> StepRun {
        StepRun {
            dt_s,
            metrics: Ok(serde_json::json!({
                "comfort": {"aw_z_m_s2": aw},
                "handling": {"peak_roll_deg": roll, "peak_sideslip_deg": 0.01},
            })),
        }
    }

    #[test]
    fn the_largest_passing_step_with_every_finer_one_passing() {
        let s = study(
            "x",
            &[Group::Ride, Group::Handling],
            vec![
                run(0.004, 0.50 * 1.02, 3.0),
                run(0.001, 0.50 * 1.009, 3.0 * 1.004),
                run(0.00025, 0.50, 3.0),
                run(0.002, 0.50 * 1.001, 3.0 * 1.006),
            ],
        );
        assert_eq!(s.steps_s, vec![0.00025, 0.001, 0.002, 0.004]);
        // Comfort within 1 %, roll within 0.5 %: 1 ms passes, 2 ms fails on roll.
        assert_eq!(s.passes, vec![true, true, false, false]);
        assert_eq!(s.largest_converged_s, Some(0.001));
        // The sideslip of 0.01° is below its floor: not compared.
        assert_eq!(s.kpis.len(), 2);
    }

    #[test]
    fn a_failed_run_does_not_pass() {
        let mut runs = vec![run(0.00025, 0.5, 3.0), run(0.001, 0.5, 3.0)];
        runs.push(StepRun {
            dt_s: 0.0005,
            metrics: Err("step too large".into()),
        });
        let s = study("x", &[Group::Ride, Group::Handling], runs);
        assert_eq!(s.passes, vec![true, false, true]);
        assert_eq!(s.largest_converged_s, Some(0.00025));
    }
}
