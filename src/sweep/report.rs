//! `sweep report`: every case's result merged into one table (`results.parquet`,
//! `results.csv`), each design's objectives aggregated over its conditions
//! (`designs.csv`), the Pareto-optimal designs (`pareto.csv`), `report.md` and plots
//! (objective scatter with the front, parameter sensitivities).

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use serde_json::Value;

use super::exec::read_result;
use super::plan::{Case, Plan, PlanObjective};
use super::study::{Aggregate, Role, Sense};

/// A cell of a parameter column.
#[derive(Debug, Clone, PartialEq)]
enum Cell {
    Num(f64),
    Text(String),
    Null,
}

fn cell(v: Option<&toml::Value>) -> Cell {
    match v {
        None => Cell::Null,
        Some(toml::Value::Float(f)) => Cell::Num(*f),
        Some(toml::Value::Integer(i)) => Cell::Num(*i as f64),
        Some(toml::Value::String(s)) => Cell::Text(s.clone()),
        Some(other) => Cell::Text(other.to_string()),
    }
}

/// One row of the results: a case.
struct Row<'a> {
    case: &'a Case,
    status: String,
    error: Option<String>,
    objectives: Vec<Option<f64>>,
    wall_s: Option<f64>,
    simulate_s: Option<f64>,
}

/// What the report found.
#[derive(Debug, Clone)]
pub struct ReportSummary {
    /// Cases in the plan.
    pub cases: usize,
    /// Finished.
    pub ok: usize,
    /// Failed (with their error in the table).
    pub failed: usize,
    /// Not run yet.
    pub missing: usize,
    /// Designs.
    pub designs: usize,
    /// Designs with every objective.
    pub complete_designs: usize,
    /// Pareto-optimal designs' ids.
    pub pareto: Vec<String>,
    /// Summed case wall time and simulation time, s (from the results' timing).
    pub case_time_s: (f64, f64),
    /// Files written.
    pub files: Vec<String>,
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<String>) {
    if let Value::Object(m) = v {
        for (k, x) in m {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match x {
                Value::Object(_) => flatten(&key, x, out),
                Value::Number(_) | Value::Null => out.push(key),
                _ => {}
            }
        }
    }
}

fn lookup<'a>(metrics: &'a Value, key: &str) -> Option<&'a Value> {
    let mut cur = metrics;
    for p in key.split('.') {
        cur = cur.get(p)?;
    }
    Some(cur)
}

/// Is `a` at least as good as `b` everywhere and better somewhere?
fn dominates(a: &[f64], b: &[f64], senses: &[Sense]) -> bool {
    let mut better = false;
    for ((x, y), s) in a.iter().zip(b).zip(senses) {
        let (x, y) = match s {
            Sense::Minimize => (*x, *y),
            Sense::Maximize => (-*x, -*y),
        };
        if x > y {
            return false;
        }
        if x < y {
            better = true;
        }
    }
    better
}

/// Indices of the non-dominated points (every coordinate finite).
pub fn pareto_front(points: &[Vec<f64>], senses: &[Sense]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            points[i].iter().all(|v| v.is_finite())
                && !(0..points.len()).any(|j| {
                    j != i
                        && points[j].iter().all(|v| v.is_finite())
                        && dominates(&points[j], &points[i], senses)
                })
        })
        .collect()
}

fn aggregate(vals: &[f64], how: Aggregate, sense: Sense) -> f64 {
    if vals.is_empty() {
        return f64::NAN;
    }
    let max = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = vals.iter().copied().fold(f64::INFINITY, f64::min);
    match (how, sense) {
        (Aggregate::Mean, _) => vals.iter().sum::<f64>() / vals.len() as f64,
        (Aggregate::Max, _) | (Aggregate::Worst, Sense::Minimize) => max,
        (Aggregate::Min, _) | (Aggregate::Worst, Sense::Maximize) => min,
    }
}

/// Ranks (1-based, ties averaged).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]].total_cmp(&v[idx[i]]).is_eq() {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for k in &idx[i..=j] {
            r[*k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation; `NaN` when either side does not vary.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let (rx, ry) = (ranks(x), ranks(y));
    let n = rx.len() as f64;
    let (mx, my) = (rx.iter().sum::<f64>() / n, ry.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return f64::NAN;
    }
    sxy / (sxx * syy).sqrt()
}

fn fmt_f(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

fn fmt_cell(c: &Cell) -> String {
    match c {
        Cell::Num(x) => format!("{x}"),
        Cell::Text(s) => s.clone(),
        Cell::Null => String::new(),
    }
}

fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| {
        let mut w = csv::Writer::from_path(p)?;
        w.write_record(header)?;
        for r in rows {
            w.write_record(r)?;
        }
        w.flush()?;
        Ok(())
    })
}

/// Check that every objective's key is in the metrics of its scenario's finished cases,
/// naming the closest key when it is not.
fn check_objectives(plan: &Plan, rows: &[Row], metrics: &[Option<Value>]) -> anyhow::Result<()> {
    for o in &plan.objectives {
        let ours: Vec<&Value> = rows
            .iter()
            .zip(metrics)
            .filter(|(r, _)| r.case.scenario == o.scenario && r.status == "ok")
            .filter_map(|(_, m)| m.as_ref())
            .collect();
        let Some(first) = ours.first() else {
            continue;
        };
        if ours.iter().any(|m| lookup(m, &o.key).is_some()) {
            continue;
        }
        let mut keys = Vec::new();
        flatten("", first, &mut keys);
        let refs: Vec<&str> = keys.iter().map(String::as_str).collect();
        let hint = crate::input::did_you_mean(&o.key, &refs)
            .map(|c| format!(" (did you mean `{c}`?)"))
            .unwrap_or_default();
        anyhow::bail!(
            "{}: objective `{}`: metrics.json of scenario {} has no key `{}`{hint}",
            plan.study_file.display(),
            o.name,
            o.scenario,
            o.key
        );
    }
    Ok(())
}

fn objective_value(o: &PlanObjective, case: &Case, m: Option<&Value>) -> Option<f64> {
    if case.scenario != o.scenario {
        return None;
    }
    lookup(m?, &o.key)?.as_f64()
}

/// Write the report of the sweep in `dir`.
pub fn report(dir: &Path) -> anyhow::Result<ReportSummary> {
    let plan = Plan::load(dir)?;
    let mut rows = Vec::with_capacity(plan.cases.len());
    let mut metrics = Vec::with_capacity(plan.cases.len());
    for c in &plan.cases {
        let r = read_result(dir, c);
        let status = r
            .as_ref()
            .and_then(|v| v.get("status").and_then(Value::as_str))
            .unwrap_or("missing")
            .to_string();
        let error = r
            .as_ref()
            .and_then(|v| v.get("error").and_then(Value::as_str))
            .map(str::to_string);
        let m = r
            .as_ref()
            .and_then(|v| v.get("metrics"))
            .filter(|m| m.is_object())
            .cloned();
        let time = |k: &str| {
            r.as_ref().and_then(|v| {
                v.get("timing")
                    .and_then(|t| t.get(k))
                    .and_then(Value::as_f64)
            })
        };
        rows.push(Row {
            case: c,
            objectives: plan
                .objectives
                .iter()
                .map(|o| objective_value(o, c, m.as_ref()))
                .collect(),
            status,
            error,
            wall_s: time("total_s"),
            simulate_s: time("simulate_s"),
        });
        metrics.push(m);
    }
    check_objectives(&plan, &rows, &metrics)?;
    drop(metrics);

    // The case table.
    let params = &plan.parameters;
    let cells: Vec<Vec<Cell>> = rows
        .iter()
        .map(|r| params.iter().map(|p| cell(r.case.value(&p.key))).collect())
        .collect();
    let numeric: Vec<bool> = (0..params.len())
        .map(|j| cells.iter().all(|c| !matches!(c[j], Cell::Text(_))))
        .collect();
    let mut fields = vec![
        Field::new("case_id", DataType::Utf8, false),
        Field::new("design_id", DataType::Utf8, false),
        Field::new("scenario", DataType::Utf8, false),
        Field::new("status", DataType::Utf8, false),
        Field::new("error", DataType::Utf8, true),
    ];
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.case.id.as_str()),
        )),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.case.design_id.as_str()),
        )),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.case.scenario.as_str()),
        )),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.status.as_str()),
        )),
        Arc::new(StringArray::from(
            rows.iter().map(|r| r.error.clone()).collect::<Vec<_>>(),
        )),
    ];
    for (j, p) in params.iter().enumerate() {
        if numeric[j] {
            fields.push(Field::new(&p.key, DataType::Float64, true));
            columns.push(Arc::new(Float64Array::from(
                cells
                    .iter()
                    .map(|c| match c[j] {
                        Cell::Num(x) => Some(x),
                        _ => None,
                    })
                    .collect::<Vec<_>>(),
            )));
        } else {
            fields.push(Field::new(&p.key, DataType::Utf8, true));
            columns.push(Arc::new(StringArray::from(
                cells
                    .iter()
                    .map(|c| match &c[j] {
                        Cell::Text(s) => Some(s.clone()),
                        _ => None,
                    })
                    .collect::<Vec<_>>(),
            )));
        }
    }
    for (k, o) in plan.objectives.iter().enumerate() {
        fields.push(Field::new(&o.name, DataType::Float64, true));
        columns.push(Arc::new(Float64Array::from(
            rows.iter().map(|r| r.objectives[k]).collect::<Vec<_>>(),
        )));
    }
    let mut meta = std::collections::HashMap::new();
    meta.insert("vsasim.study".to_string(), plan.study.clone());
    meta.insert(
        "vsasim.objectives".to_string(),
        serde_json::to_string(&plan.objectives)?,
    );
    meta.insert(
        "vsasim.parameters".to_string(),
        serde_json::to_string(&plan.parameters)?,
    );
    let schema = Arc::new(Schema::new(fields).with_metadata(meta));
    let batch =
        RecordBatch::try_new(schema.clone(), columns).context("building the results table")?;
    crate::output::write_with(&dir.join("results.parquet"), |p| {
        let f = std::fs::File::create(p)?;
        let mut w = parquet::arrow::ArrowWriter::try_new(f, schema.clone(), None)?;
        w.write(&batch)?;
        w.close()?;
        Ok(())
    })?;
    let mut header: Vec<String> = ["case_id", "design_id", "scenario", "status", "error"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(params.iter().map(|p| p.key.clone()));
    header.extend(plan.objectives.iter().map(|o| o.name.clone()));
    let csv_rows: Vec<Vec<String>> = rows
        .iter()
        .zip(&cells)
        .map(|(r, c)| {
            let mut v = vec![
                r.case.id.clone(),
                r.case.design_id.clone(),
                r.case.scenario.clone(),
                r.status.clone(),
                r.error.clone().unwrap_or_default(),
            ];
            v.extend(c.iter().map(fmt_cell));
            v.extend(r.objectives.iter().map(|x| fmt_f(*x)));
            v
        })
        .collect();
    write_csv(&dir.join("results.csv"), &header, &csv_rows)?;

    // Designs: each objective aggregated over the design's cases of its scenario. A design
    // with a failed or missing case of an objective's scenario has no value for it.
    let senses: Vec<Sense> = plan.objectives.iter().map(|o| o.sense).collect();
    let design_params: Vec<usize> = params
        .iter()
        .enumerate()
        .filter(|(_, p)| p.role == Role::Design)
        .map(|(j, _)| j)
        .collect();
    let mut dvals: Vec<Vec<f64>> = Vec::new();
    let mut dcounts: Vec<(usize, usize, usize)> = Vec::new();
    for d in &plan.designs {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.case.design_id == d.id).collect();
        let counts = (
            mine.len(),
            mine.iter().filter(|r| r.status == "failed").count(),
            mine.iter().filter(|r| r.status == "missing").count(),
        );
        let vals = plan
            .objectives
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let of: Vec<&&Row> = mine
                    .iter()
                    .filter(|r| r.case.scenario == o.scenario)
                    .collect();
                let v: Vec<f64> = of.iter().filter_map(|r| r.objectives[k]).collect();
                if v.len() < of.len() {
                    f64::NAN
                } else {
                    aggregate(&v, o.aggregate, o.sense)
                }
            })
            .collect();
        dvals.push(vals);
        dcounts.push(counts);
    }
    let front = pareto_front(&dvals, &senses);
    let design_value = |d: &super::plan::PlanDesign, key: &str| {
        cell(
            d.assignments
                .iter()
                .find(|a| a.key == key)
                .and_then(|a| a.value.as_ref()),
        )
    };
    let mut dheader = vec!["design_id".to_string()];
    dheader.extend(design_params.iter().map(|&j| params[j].key.clone()));
    dheader.extend(plan.objectives.iter().map(|o| {
        format!("{} ({:?})", o.name, o.aggregate)
            .to_lowercase()
            .replace(' ', "_")
    }));
    dheader.extend(["cases", "failed", "missing", "pareto_optimal"].map(String::from));
    let drow = |i: usize| {
        let d = &plan.designs[i];
        let mut v = vec![d.id.clone()];
        v.extend(
            design_params
                .iter()
                .map(|&j| fmt_cell(&design_value(d, &params[j].key))),
        );
        v.extend(dvals[i].iter().map(|x| {
            if x.is_finite() {
                format!("{x}")
            } else {
                String::new()
            }
        }));
        let (n, f, m) = dcounts[i];
        v.extend([
            n.to_string(),
            f.to_string(),
            m.to_string(),
            front.contains(&i).to_string(),
        ]);
        v
    };
    let all_rows: Vec<Vec<String>> = (0..plan.designs.len()).map(drow).collect();
    write_csv(&dir.join("designs.csv"), &dheader, &all_rows)?;
    let front_rows: Vec<Vec<String>> = front.iter().map(|&i| drow(i)).collect();
    write_csv(&dir.join("pareto.csv"), &dheader, &front_rows)?;
    let mut files: Vec<String> = [
        "results.parquet",
        "results.csv",
        "designs.csv",
        "pareto.csv",
    ]
    .map(String::from)
    .to_vec();

    // Plots: every pair of objectives (at most three pairs) with the front through it.
    let complete: Vec<usize> = (0..dvals.len())
        .filter(|&i| dvals[i].iter().all(|v| v.is_finite()))
        .collect();
    let no = plan.objectives.len();
    let mut pairs = Vec::new();
    for a in 0..no {
        for b in a + 1..no {
            pairs.push((a, b));
        }
    }
    for &(a, b) in pairs.iter().take(3) {
        let (oa, ob) = (&plan.objectives[a], &plan.objectives[b]);
        let pts: Vec<(f64, f64)> = complete
            .iter()
            .filter(|i| !front.contains(i))
            .map(|&i| (dvals[i][a], dvals[i][b]))
            .collect();
        // The front in this plane: the designs optimal in these two objectives.
        let two: Vec<Vec<f64>> = complete
            .iter()
            .map(|&i| vec![dvals[i][a], dvals[i][b]])
            .collect();
        let mut f2: Vec<(f64, f64)> = pareto_front(&two, &[oa.sense, ob.sense])
            .into_iter()
            .map(|k| (two[k][0], two[k][1]))
            .collect();
        f2.sort_by(|p, q| p.0.total_cmp(&q.0));
        let opt: Vec<(f64, f64)> = front.iter().map(|&i| (dvals[i][a], dvals[i][b])).collect();
        let name = format!("pareto_{}_{}.png", sanitize(&oa.name), sanitize(&ob.name));
        crate::plot::scatter_plot(
            &dir.join(&name),
            &format!("{}: designs ({} complete)", plan.study, complete.len()),
            &format!("{} ({:?}, {:?})", oa.name, oa.aggregate, oa.sense).to_lowercase(),
            &format!("{} ({:?}, {:?})", ob.name, ob.aggregate, ob.sense).to_lowercase(),
            &[
                crate::plot::Series::new("dominated designs", pts),
                crate::plot::Series::new("Pareto-optimal (all objectives)", opt),
            ],
            &[crate::plot::Series::new(
                "front in these two objectives",
                f2,
            )],
        )?;
        files.push(name);
    }
    // Sensitivities: Spearman's rank correlation of each numeric design parameter with each
    // objective over the complete designs.
    let numeric_design: Vec<usize> = design_params
        .iter()
        .copied()
        .filter(|&j| numeric[j])
        .collect();
    let mut sens: Vec<(String, Vec<f64>)> = Vec::new();
    if complete.len() >= 3 && !numeric_design.is_empty() {
        for (k, o) in plan.objectives.iter().enumerate() {
            let y: Vec<f64> = complete.iter().map(|&i| dvals[i][k]).collect();
            let rho = numeric_design
                .iter()
                .map(|&j| {
                    let x: Vec<f64> = complete
                        .iter()
                        .map(|&i| match design_value(&plan.designs[i], &params[j].key) {
                            Cell::Num(v) => v,
                            _ => f64::NAN,
                        })
                        .collect();
                    spearman(&x, &y)
                })
                .collect();
            sens.push((o.name.clone(), rho));
        }
        crate::plot::bar_plot(
            &dir.join("sensitivity.png"),
            &format!(
                "{}: Spearman rank correlation of objective with parameter",
                plan.study
            ),
            "rank correlation (-1 .. 1)",
            &numeric_design
                .iter()
                .map(|&j| params[j].key.clone())
                .collect::<Vec<_>>(),
            &sens,
        )?;
        files.push("sensitivity.png".into());
    }

    // report.md
    let ok = rows.iter().filter(|r| r.status == "ok").count();
    let failed = rows.iter().filter(|r| r.status == "failed").count();
    let missing = rows.iter().filter(|r| r.status == "missing").count();
    let mut md = format!(
        "# Sweep `{}`\n\n{}\n\n{} cases ({} designs): {ok} finished, {failed} failed, {missing} not run. {} designs have every objective; {} are Pareto-optimal.\n\n",
        plan.study,
        plan.description,
        rows.len(),
        plan.designs.len(),
        complete.len(),
        front.len()
    );
    md += "## Objectives\n\n| name | metrics.json key | scenario | sense | over conditions |\n|---|---|---|---|---|\n";
    for o in &plan.objectives {
        md += &format!(
            "| {} | `{}` | {} | {:?} | {:?} |\n",
            o.name, o.key, o.scenario, o.sense, o.aggregate
        )
        .to_lowercase();
    }
    md += "\n## Pareto-optimal designs\n\n| ";
    md += &dheader.join(" | ");
    md += " |\n|";
    md += &"---|".repeat(dheader.len());
    md += "\n";
    for r in &front_rows {
        md += &format!("| {} |\n", r.join(" | "));
    }
    if !sens.is_empty() {
        md += "\n## Sensitivities (Spearman rank correlation over the complete designs)\n\n| objective |";
        for &j in &numeric_design {
            md += &format!(" `{}` |", params[j].key);
        }
        md += "\n|---|";
        md += &"---:|".repeat(numeric_design.len());
        md += "\n";
        for (name, rho) in &sens {
            md += &format!("| {name} |");
            for r in rho {
                md += &format!(" {r:+.2} |");
            }
            md += "\n";
        }
    }
    if failed > 0 {
        md += "\n## Failed cases\n\n| case | error |\n|---|---|\n";
        for r in rows.iter().filter(|r| r.status == "failed") {
            md += &format!(
                "| {} | {} |\n",
                r.case.id,
                r.error
                    .as_deref()
                    .unwrap_or("")
                    .replace('|', "\\|")
                    .replace('\n', " ")
            );
        }
    }
    crate::output::write_bytes(&dir.join("report.md"), md)?;
    files.push("report.md".into());
    let case_time_s = rows.iter().fold((0.0, 0.0), |acc, r| {
        (
            acc.0 + r.wall_s.unwrap_or(0.0),
            acc.1 + r.simulate_s.unwrap_or(0.0),
        )
    });
    Ok(ReportSummary {
        cases: rows.len(),
        ok,
        failed,
        missing,
        designs: plan.designs.len(),
        complete_designs: complete.len(),
        pareto: front.iter().map(|&i| plan.designs[i].id.clone()).collect(),
        case_time_s,
        files,
    })
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_the_non_dominated() {
        let p = vec![
            vec![1.0, 5.0],
            vec![2.0, 2.0],
            vec![3.0, 3.0],
            vec![5.0, 1.0],
            vec![f64::NAN, 0.0],
        ];
        assert_eq!(
            pareto_front(&p, &[Sense::Minimize, Sense::Minimize]),
            vec![0, 1, 3]
        );
        assert_eq!(
            pareto_front(&p, &[Sense::Maximize, Sense::Maximize]),
            vec![0, 2, 3]
        );
    }

    #[test]
    fn spearman_of_monotone_data_is_one() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert!((spearman(&x, &[10.0, 20.0, 25.0, 100.0]) - 1.0).abs() < 1e-12);
        assert!((spearman(&x, &[4.0, 3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert!(spearman(&x, &[1.0, 1.0, 1.0, 1.0]).is_nan());
    }
}
