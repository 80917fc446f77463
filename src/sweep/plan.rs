//! `sweep plan`: a study becomes its list of cases, each a scenario with the exact
//! overrides of one design under one condition, written to `plan.json`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use rand::RngCore;
use serde::{Deserialize, Serialize};

use super::study::{Aggregate, Design, Domain, Objective, Role, Sense, Study, Target};
use crate::input::InputError;

/// Version of `plan.json`'s layout.
pub const PLAN_FORMAT: u32 = 1;

/// One parameter set to one value in a case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assignment {
    /// The study's key (`damper.bypass_groove.length_mm`).
    pub key: String,
    /// The value; `None` where the parameter does not apply to the case's scenario (a road
    /// seed on a road without one).
    pub value: Option<toml::Value>,
}

/// A parameter as the plan records it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanParameter {
    /// The study's key.
    pub key: String,
    /// What it addresses.
    pub target: String,
    /// The key inside that file (empty for `damper`, the damper's name).
    pub file_key: String,
    /// `design` or `condition`.
    pub role: Role,
    /// Keys set with it (`key × factor`).
    #[serde(default)]
    pub linked: Vec<String>,
}

/// An objective as the plan records it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanObjective {
    /// Column name.
    pub name: String,
    /// Dotted key into `metrics.json`.
    pub key: String,
    /// The scenario whose runs give it.
    pub scenario: String,
    /// Better small or large.
    pub sense: Sense,
    /// Over a design's conditions.
    pub aggregate: Aggregate,
}

/// One run: a scenario with its overrides.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Case {
    /// Stable id: the scenario's name and a hash of everything that defines the run, so the
    /// same case has the same id in any plan that holds it.
    pub id: String,
    /// The design it belongs to.
    pub design_id: String,
    /// Scenario name (file stem).
    pub scenario: String,
    /// Scenario file (absolute).
    pub scenario_file: PathBuf,
    /// Scenario overrides of the study (`key=value`), before the parameters'.
    pub set: Vec<String>,
    /// The base damper on every corner (the study's `damper`), if any.
    pub damper: Option<String>,
    /// Every parameter's value in this case, in the study's order.
    pub assignments: Vec<Assignment>,
}

impl Case {
    /// The value of `key` here, if set.
    pub fn value(&self, key: &str) -> Option<&toml::Value> {
        self.assignments
            .iter()
            .find(|a| a.key == key)
            .and_then(|a| a.value.as_ref())
    }
}

/// One design: the design parameters' values.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanDesign {
    /// Id (a hash of the values).
    pub id: String,
    /// The design parameters' values, in the study's order.
    pub assignments: Vec<Assignment>,
}

/// What `sweep plan` writes and `sweep run` / `sweep report` read.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plan {
    /// [`PLAN_FORMAT`].
    pub format: u32,
    /// Study name.
    pub study: String,
    /// Study description.
    pub description: String,
    /// Study file (absolute).
    pub study_file: PathBuf,
    /// Parameters, design ones first.
    pub parameters: Vec<PlanParameter>,
    /// Objectives.
    pub objectives: Vec<PlanObjective>,
    /// Designs.
    pub designs: Vec<PlanDesign>,
    /// Cases, in the order shards are dealt (case `i` goes to shard `i mod N`).
    pub cases: Vec<Case>,
}

/// 64-bit FNV-1a: a stable hash (the standard library's may change between releases).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn value_text(v: &toml::Value) -> String {
    v.to_string()
}

fn abs(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// Uniform in [0, 1) from 53 random bits.
fn unit(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A random permutation of `0..n` (Fisher–Yates, Lemire's unbiased bounded integers).
fn permutation(rng: &mut rand_chacha::ChaCha8Rng, n: usize) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let bound = (i + 1) as u64;
        let j = loop {
            let m = u128::from(rng.next_u64()) * u128::from(bound);
            let low = m as u64;
            if low >= bound.wrapping_neg() % bound {
                break (m >> 64) as usize;
            }
        };
        p.swap(i, j);
    }
    p
}

fn levels(d: &Domain) -> Vec<toml::Value> {
    match d {
        Domain::Values(v) => v.clone(),
        Domain::Range {
            min,
            max,
            levels: Some(n),
        } => (0..*n)
            .map(|i| {
                let x = if i + 1 == *n {
                    *max
                } else {
                    min + (max - min) * i as f64 / (*n - 1) as f64
                };
                toml::Value::Float(x)
            })
            .collect(),
        _ => Vec::new(),
    }
}

fn cartesian(lists: &[Vec<toml::Value>]) -> Vec<Vec<toml::Value>> {
    let mut out: Vec<Vec<toml::Value>> = vec![Vec::new()];
    for l in lists {
        let mut next = Vec::with_capacity(out.len() * l.len());
        for prefix in &out {
            for v in l {
                let mut p = prefix.clone();
                p.push(v.clone());
                next.push(p);
            }
        }
        out = next;
    }
    out
}

/// The designs' values, one vector per design, in the design parameters' order.
fn design_points(study: &Study) -> Vec<Vec<toml::Value>> {
    let params: Vec<_> = study
        .parameters
        .iter()
        .filter(|p| p.role == Role::Design)
        .collect();
    match &study.design {
        Design::FullFactorial => {
            cartesian(&params.iter().map(|p| levels(&p.domain)).collect::<Vec<_>>())
        }
        Design::LatinHypercube { samples, seed } => {
            let n = *samples;
            let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(*seed);
            let mut cols: Vec<Vec<toml::Value>> = Vec::new();
            for p in &params {
                let perm = permutation(&mut rng, n);
                let col = perm
                    .iter()
                    .map(|&k| {
                        let u = (k as f64 + unit(&mut rng)) / n as f64;
                        match &p.domain {
                            Domain::Range { min, max, .. } => {
                                toml::Value::Float(min + (max - min) * u)
                            }
                            Domain::Values(v) => {
                                v[((u * v.len() as f64) as usize).min(v.len() - 1)].clone()
                            }
                            Domain::Listed => toml::Value::Boolean(false),
                        }
                    })
                    .collect();
                cols.push(col);
            }
            (0..n)
                .map(|i| cols.iter().map(|c| c[i].clone()).collect())
                .collect()
        }
        Design::List(cases) => cases
            .iter()
            .map(|c| params.iter().map(|p| c[&p.key].clone()).collect())
            .collect(),
    }
}

fn structural(e: &InputError) -> bool {
    matches!(e, InputError::Parse { .. } | InputError::Flag { .. })
}

fn key_error(study: &Study, key: &str, value: &toml::Value, why: String) -> InputError {
    InputError::Invalid {
        path: study.path.clone(),
        key: format!("parameters `{key}`"),
        value: value_text(value),
        reason: why,
    }
}

/// The TOML table of a file with `overrides` (file keys) applied, as text.
pub fn overridden_text(
    path: &Path,
    overrides: &[(&str, &toml::Value)],
) -> Result<String, InputError> {
    let text = crate::input::read_text(path)?;
    if overrides.is_empty() {
        return Ok(text);
    }
    let mut t: toml::Table = toml::from_str(&text).map_err(|e| InputError::Parse {
        path: path.to_path_buf(),
        message: crate::input::toml_message(&text, &e),
    })?;
    for (k, v) in overrides {
        let keys = expand_key(&t, k).map_err(|m| InputError::Parse {
            path: path.to_path_buf(),
            message: format!("`{k}`: {m}"),
        })?;
        for key in keys {
            crate::sim::apply_override(&mut t, &key, &value_text(v)).map_err(|m| {
                InputError::Parse {
                    path: path.to_path_buf(),
                    message: format!("`{k}`: {m}"),
                }
            })?;
        }
    }
    toml::to_string(&t).map_err(|e| InputError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// A key with `*` segments (`corners.*.piston_offset_from_groove_center_mm`: every corner)
/// as the keys it stands for in `t`, in the file's order; a key without `*` as itself.
pub fn expand_key(t: &toml::Table, key: &str) -> Result<Vec<String>, String> {
    fn walk(t: &toml::Table, parts: &[&str], prefix: &str, out: &mut Vec<String>) {
        let join = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        let Some((head, rest)) = parts.split_first() else {
            return;
        };
        if *head != "*" {
            if rest.is_empty() {
                out.push(join(head));
            } else if let Some(toml::Value::Table(inner)) = t.get(*head) {
                walk(inner, rest, &join(head), out);
            } else if !rest.contains(&"*") {
                // A new key below a table the file does not have: let the loader judge it.
                out.push(join(&parts.join(".")));
            }
            return;
        }
        for (k, v) in t {
            if let toml::Value::Table(inner) = v {
                if rest.is_empty() {
                    continue;
                }
                walk(inner, rest, &join(k), out);
            }
        }
    }
    if !key.split('.').any(|p| p == "*") {
        return Ok(vec![key.to_string()]);
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.last() == Some(&"*") {
        return Err("a `*` stands for the tables of a level, not for the last key".into());
    }
    let mut out = Vec::new();
    walk(t, &parts, "", &mut out);
    if out.is_empty() {
        return Err("the `*` matches no table of the file".into());
    }
    Ok(out)
}

/// Does `key` (dotted, `*` for every table of a level) exist in the TOML file at `path`?
fn file_has_key(path: &Path, key: &str) -> Result<bool, InputError> {
    let text = crate::input::read_text(path)?;
    let t: toml::Table = toml::from_str(&text).map_err(|e| InputError::Parse {
        path: path.to_path_buf(),
        message: crate::input::toml_message(&text, &e),
    })?;
    let Ok(keys) = expand_key(&t, key) else {
        return Ok(false);
    };
    Ok(keys.iter().all(|k| {
        let mut cur = &t;
        let parts: Vec<&str> = k.split('.').collect();
        for (i, p) in parts.iter().enumerate() {
            match cur.get(*p) {
                Some(toml::Value::Table(inner)) if i + 1 < parts.len() => cur = inner,
                Some(_) if i + 1 == parts.len() => return true,
                _ => return false,
            }
        }
        false
    }))
}

/// A damper name with the file it names (if any) made absolute, taken relative to `dir`
/// (a study's damper file is relative to the study file).
fn absolute_damper_name(name: &str, dir: &Path) -> String {
    use crate::damper::DamperSpec;
    let Some((head, tail)) = name.split_once(':') else {
        return match name.parse::<DamperSpec>() {
            Ok(DamperSpec::File(p)) if p.is_relative() => abs(&dir.join(p)).display().to_string(),
            _ => name.to_string(),
        };
    };
    if head == "linear" || Path::new(tail).is_absolute() {
        return name.to_string();
    }
    format!("{head}:{}", abs(&dir.join(tail)).display())
}

/// The base VSA file and mode a damper name gives, for `damper.*` keys.
pub fn vsa_base(
    name: &str,
    relative_to: &Path,
) -> Result<(PathBuf, crate::damper::BypassMode), String> {
    use crate::damper::{BypassMode, DamperSpec};
    let spec: DamperSpec = name
        .parse::<DamperSpec>()
        .map_err(|e| e.to_string())?
        .relative_to(relative_to);
    match spec {
        DamperSpec::Vsa { path, mode } => Ok((path, mode)),
        DamperSpec::File(p) if p.extension().is_some_and(|e| e == "toml") => {
            Ok((p, BypassMode::PositionSensitive))
        }
        other => Err(format!(
            "damper `{name}` ({other:?}) is no VSA parameter file: damper.* keys need one"
        )),
    }
}

/// Check each parameter's key against the files of every scenario (unknown keys and wrong
/// types are errors here; values out of their physical range fail their case when it runs,
/// so that one impossible value does not stop a sweep), and find which road keys apply to
/// which scenario. Returns, per scenario, the keys that do not apply to it.
fn check_keys(study: &Study) -> anyhow::Result<Vec<Vec<String>>> {
    let mut not_applicable = Vec::new();
    for sc in &study.scenarios {
        let base = crate::sim::Scenario::load(&sc.path, &sc.set)
            .with_context(|| format!("study {}: scenario {}", study.path.display(), sc.name))?;
        let mut na = Vec::new();
        let mut checks: Vec<(super::study::Parameter, toml::Value)> = Vec::new();
        for p in &study.parameters {
            let first = match &p.domain {
                Domain::Values(v) => v[0].clone(),
                Domain::Range { min, .. } => toml::Value::Float(*min),
                Domain::Listed => match &study.design {
                    Design::List(cases) => cases[0][&p.key].clone(),
                    _ => toml::Value::Float(0.0),
                },
            };
            for l in &p.linked {
                let x = first
                    .as_float()
                    .or(first.as_integer().map(|i| i as f64))
                    .unwrap_or(0.0);
                let v = toml::Value::Float(l.factor * x);
                checks.push((
                    super::study::Parameter {
                        key: l.key.clone(),
                        target: l.target,
                        file_key: l.file_key.clone(),
                        domain: Domain::Values(vec![v.clone()]),
                        role: p.role,
                        linked: Vec::new(),
                    },
                    v,
                ));
            }
            checks.insert(checks.len() - p.linked.len(), (p.clone(), first));
        }
        for (p, first) in &checks {
            let first = first.clone();
            match p.target {
                Target::Scenario => {
                    let mut set = sc.set.clone();
                    set.push(format!("{}={}", p.file_key, value_text(&first)));
                    if let Err(e) = crate::sim::Scenario::load(&sc.path, &set)
                        && structural(&e)
                    {
                        return Err(key_error(
                            study,
                            &p.key,
                            &first,
                            format!("scenario {}: {e}", sc.name),
                        )
                        .into());
                    }
                }
                Target::Road => {
                    if !file_has_key(&base.road, &p.file_key)? {
                        if p.role == Role::Condition {
                            na.push(p.key.clone());
                        } else {
                            return Err(key_error(
                                study,
                                &p.key,
                                &first,
                                format!(
                                    "scenario {}'s road {} has no key `{}`: a design parameter must apply to every scenario (make it a condition to skip roads without it)",
                                    sc.name,
                                    base.road.display(),
                                    p.file_key
                                ),
                            )
                            .into());
                        }
                    }
                }
                Target::Vehicle if p.file_key == "load_case" => {
                    let v = crate::vehicle::VehicleConfig::load(&base.vehicle)?;
                    let names: Vec<&str> = v.load_cases.iter().map(|c| c.name.as_str()).collect();
                    let values = match &p.domain {
                        Domain::Values(v) => v.clone(),
                        _ => vec![first.clone()],
                    };
                    for x in values {
                        let s = x.as_str().unwrap_or("");
                        if !names.contains(&s) {
                            let hint = crate::input::did_you_mean(s, &names)
                                .map(|c| format!(" (did you mean `{c}`?)"))
                                .unwrap_or_default();
                            return Err(key_error(
                                study,
                                &p.key,
                                &x,
                                format!(
                                    "{} defines no load case {x}{hint}; its cases: {}",
                                    base.vehicle.display(),
                                    names.join(", ")
                                ),
                            )
                            .into());
                        }
                    }
                }
                Target::Vehicle => {
                    let text = overridden_text(&base.vehicle, &[(&p.file_key, &first)])
                        .map_err(|e| key_error(study, &p.key, &first, e.to_string()))?;
                    if let Err(crate::vehicle::VehicleError::Input(e)) =
                        crate::vehicle::VehicleConfig::parse(&text, &base.vehicle)
                        && structural(&e)
                    {
                        return Err(key_error(study, &p.key, &first, e.to_string()).into());
                    }
                }
                Target::Damper if p.file_key.is_empty() => {}
                Target::Damper => {
                    let name = study.damper.as_deref().unwrap_or("vsa");
                    let (file, _) = vsa_base(name, study.path.parent().unwrap_or(Path::new(".")))
                        .map_err(|m| key_error(study, &p.key, &first, m))?;
                    let text = overridden_text(&file, &[(&p.file_key, &first)])
                        .map_err(|e| key_error(study, &p.key, &first, e.to_string()))?;
                    if let Err(crate::damper::DamperError::Input(e)) =
                        crate::damper::parse_vsa_params(&text, &file)
                        && structural(&e)
                    {
                        return Err(key_error(study, &p.key, &first, e.to_string()).into());
                    }
                }
            }
        }
        not_applicable.push(na);
    }
    Ok(not_applicable)
}

/// The keys linked to the case's parameters, each at its factor times the value.
fn add_linked(study: &Study, assignments: &mut Vec<Assignment>) -> anyhow::Result<()> {
    let mut extra = Vec::new();
    for p in &study.parameters {
        let Some(v) = assignments
            .iter()
            .find(|a| a.key == p.key)
            .and_then(|a| a.value.as_ref())
        else {
            continue;
        };
        for l in &p.linked {
            let x = v
                .as_float()
                .or(v.as_integer().map(|i| i as f64))
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "{}: parameter `{}` = {v}: a parameter with linked keys takes numbers",
                        study.path.display(),
                        p.key
                    )
                })?;
            extra.push(Assignment {
                key: l.key.clone(),
                value: Some(toml::Value::Float(l.factor * x)),
            });
        }
    }
    assignments.extend(extra);
    Ok(())
}

/// Build the plan of a study.
pub fn plan(study: &Study) -> anyhow::Result<Plan> {
    let not_applicable = check_keys(study)?;
    let design_params: Vec<_> = study
        .parameters
        .iter()
        .filter(|p| p.role == Role::Design)
        .collect();
    let cond_params: Vec<_> = study
        .parameters
        .iter()
        .filter(|p| p.role == Role::Condition)
        .collect();
    let points = design_points(study);
    let conditions = cartesian(
        &cond_params
            .iter()
            .map(|p| levels(&p.domain))
            .collect::<Vec<_>>(),
    );
    let total = points.len() * conditions.len() * study.scenarios.len();
    if total > super::study::MAX_CASES {
        anyhow::bail!(
            "{}: {} designs × {} conditions × {} scenarios = {total} cases, more than {} (check the levels and samples)",
            study.path.display(),
            points.len(),
            conditions.len(),
            study.scenarios.len(),
            super::study::MAX_CASES
        );
    }
    let study_dir = study.path.parent().unwrap_or(Path::new("."));
    let damper = study
        .damper
        .as_ref()
        .map(|d| absolute_damper_name(d, study_dir));
    let mut designs = Vec::new();
    let mut cases: Vec<Case> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for point in &points {
        let d_assign: Vec<Assignment> = design_params
            .iter()
            .zip(point)
            .map(|(p, v)| Assignment {
                key: p.key.clone(),
                value: Some(v.clone()),
            })
            .collect();
        let d_text: String = d_assign
            .iter()
            .map(|a| {
                format!(
                    "{}={}\n",
                    a.key,
                    a.value.as_ref().map(value_text).unwrap_or_default()
                )
            })
            .collect();
        let design_id = format!("d{:012x}", fnv1a(d_text.as_bytes()) & 0xffff_ffff_ffff);
        if designs.iter().any(|d: &PlanDesign| d.id == design_id) {
            // The same design twice (a Latin hypercube over few values, a repeated list
            // entry): its cases are planned once.
            continue;
        }
        designs.push(PlanDesign {
            id: design_id.clone(),
            assignments: d_assign.clone(),
        });
        for (si, sc) in study.scenarios.iter().enumerate() {
            for cond in &conditions {
                let mut assignments = d_assign.clone();
                for (p, v) in cond_params.iter().zip(cond) {
                    let applies = !not_applicable[si].contains(&p.key);
                    assignments.push(Assignment {
                        key: p.key.clone(),
                        value: applies.then(|| v.clone()),
                    });
                }
                add_linked(study, &mut assignments)?;
                let mut fp = format!(
                    "scenario={}\nfile={}\ndamper={}\n",
                    sc.name,
                    sc.name,
                    damper.as_deref().unwrap_or("")
                );
                for s in &sc.set {
                    fp += &format!("set {s}\n");
                }
                let mut applied: BTreeMap<&str, String> = BTreeMap::new();
                for a in &assignments {
                    if let Some(v) = &a.value {
                        applied.insert(&a.key, value_text(v));
                    }
                }
                for (k, v) in &applied {
                    fp += &format!("{k}={v}\n");
                }
                let id = format!(
                    "{}-{:012x}",
                    sc.name,
                    fnv1a(fp.as_bytes()) & 0xffff_ffff_ffff
                );
                if !seen.insert(id.clone()) {
                    continue;
                }
                cases.push(Case {
                    id,
                    design_id: design_id.clone(),
                    scenario: sc.name.clone(),
                    scenario_file: abs(&sc.path),
                    set: sc.set.clone(),
                    damper: damper.clone(),
                    assignments,
                });
            }
        }
    }
    Ok(Plan {
        format: PLAN_FORMAT,
        study: study.name.clone(),
        description: study.description.clone(),
        study_file: abs(&study.path),
        parameters: study
            .parameters
            .iter()
            .map(|p| PlanParameter {
                key: p.key.clone(),
                target: format!("{:?}", p.target).to_lowercase(),
                file_key: p.file_key.clone(),
                role: p.role,
                linked: p
                    .linked
                    .iter()
                    .map(|l| format!("{} × {}", l.key, l.factor))
                    .collect(),
            })
            .collect(),
        objectives: study
            .objectives
            .iter()
            .map(|o: &Objective| PlanObjective {
                name: o.name.clone(),
                key: o.key.clone(),
                scenario: o.scenario.clone(),
                sense: o.sense,
                aggregate: o.aggregate,
            })
            .collect(),
        designs,
        cases,
    })
}

/// The plan file of a sweep directory.
pub fn plan_path(dir: &Path) -> PathBuf {
    dir.join("plan.json")
}

impl Plan {
    /// Read `DIR/plan.json`.
    pub fn load(dir: &Path) -> anyhow::Result<Self> {
        let p = plan_path(dir);
        let text = crate::input::read_text(&p).with_context(|| {
            format!(
                "{}: cannot read the sweep's plan (make one with `vsasim sweep plan STUDY --out {}`)",
                p.display(),
                dir.display()
            )
        })?;
        let plan: Plan = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a sweep plan", p.display()))?;
        if plan.format != PLAN_FORMAT {
            anyhow::bail!(
                "{}: plan format {} (this vsasim reads {PLAN_FORMAT}); plan the study again",
                p.display(),
                plan.format
            );
        }
        Ok(plan)
    }

    /// Write the plan into `dir` (created); an existing different plan is refused unless
    /// `force`, since its results would no longer match.
    pub fn write(&self, dir: &Path, force: bool) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create sweep directory {}", dir.display()))?;
        let value = serde_json::to_value(self)?;
        let p = plan_path(dir);
        if p.is_file() && !force {
            let old: serde_json::Value = crate::input::read_text(&p)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or(serde_json::Value::Null);
            if old != value {
                anyhow::bail!(
                    "{} holds another plan: use a new directory, or --force to replace it (results of cases no longer planned are then ignored)",
                    dir.display()
                );
            }
        }
        crate::output::write_json(&p, &value)
    }

    /// The case fingerprint a result must carry to count for this plan's case.
    pub fn fingerprint(case: &Case) -> String {
        let text = serde_json::to_string(case).unwrap_or_default();
        format!("{:016x}", fnv1a(text.as_bytes()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_star_stands_for_every_table_of_its_level() {
        let t: toml::Table =
            toml::from_str("[corners.fl]\nx = 1\n[corners.fr]\nx = 2\n[other]\ny = 1\n").unwrap();
        assert_eq!(
            expand_key(&t, "corners.*.x").unwrap(),
            vec!["corners.fl.x".to_string(), "corners.fr.x".to_string()]
        );
        assert_eq!(
            expand_key(&t, "other.y").unwrap(),
            vec!["other.y".to_string()]
        );
        assert!(expand_key(&t, "corners.*").is_err());
        assert!(expand_key(&t, "nothing.*.x").is_err());
    }

    #[test]
    fn permutations_are_permutations_and_seeded() {
        let mut a = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
        let mut b = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(3);
        let p = permutation(&mut a, 50);
        assert_eq!(p, permutation(&mut b, 50));
        let mut s = p.clone();
        s.sort_unstable();
        assert_eq!(s, (0..50).collect::<Vec<_>>());
    }

    #[test]
    fn levels_end_exactly_at_the_range_ends() {
        let l = levels(&Domain::Range {
            min: 0.1,
            max: 0.7,
            levels: Some(4),
        });
        assert_eq!(l.first(), Some(&toml::Value::Float(0.1)));
        assert_eq!(l.last(), Some(&toml::Value::Float(0.7)));
        assert_eq!(l.len(), 4);
    }

    #[test]
    fn cartesian_varies_the_last_fastest() {
        let v = |x: i64| toml::Value::Integer(x);
        let c = cartesian(&[vec![v(1), v(2)], vec![v(3), v(4)]]);
        assert_eq!(
            c,
            vec![
                vec![v(1), v(3)],
                vec![v(1), v(4)],
                vec![v(2), v(3)],
                vec![v(2), v(4)]
            ]
        );
    }
}
