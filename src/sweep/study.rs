//! Study files (`studies/*.toml`): which scenarios, which parameters over which values, which
//! design, which objectives. Raw serde structs become a validated [`Study`] here; nothing is
//! run.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::input::InputError;

/// Where a parameter's key points: the first segment of its path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The base damper's parameter file (`damper.bypass_groove.length_mm`), or the damper
    /// itself (`damper` = a damper name).
    Damper,
    /// The scenario's vehicle file (`vehicle.front.spring_rate_n_m`), or its load case
    /// (`vehicle.load_case`).
    Vehicle,
    /// The scenario's road file (`road.surface.seed`; `road.seed` is short for it).
    Road,
    /// The scenario file itself, as `--set` would (`scenario.speed.speed_kph`).
    Scenario,
}

/// The key prefixes a parameter may start with.
pub const TARGETS: [&str; 4] = ["damper", "vehicle", "road", "scenario"];

impl Target {
    /// Split `damper.bypass_groove.length_mm` into (Damper, `bypass_groove.length_mm`).
    /// `road.seed` becomes `surface.seed`; `damper` alone is the damper name (empty rest).
    fn split(key: &str) -> Option<(Self, String)> {
        let (head, rest) = key.split_once('.').unwrap_or((key, ""));
        let t = match head {
            "damper" => Self::Damper,
            "vehicle" => Self::Vehicle,
            "road" => Self::Road,
            "scenario" => Self::Scenario,
            _ => return None,
        };
        let rest = match (t, rest) {
            (Self::Road, "seed") => "surface.seed".to_string(),
            (Self::Damper, "") => String::new(),
            (_, "") => return None,
            (_, r) => r.to_string(),
        };
        Some((t, rest))
    }
}

/// Design parameters are what the study chooses between (the Pareto front is over their
/// values); conditions are what every design is judged under (load cases, road seeds),
/// always crossed in full with every design and aggregated over in the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Varied by the design (default).
    #[default]
    Design,
    /// Crossed with every design.
    Condition,
}

/// Whether an objective is better small or large.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    /// Smaller is better.
    Minimize,
    /// Larger is better.
    Maximize,
}

/// How an objective's values over a design's conditions become one figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    /// The mean (default).
    #[default]
    Mean,
    /// The largest.
    Max,
    /// The smallest.
    Min,
    /// The worst for the objective's sense (max when minimising, min when maximising).
    Worst,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    #[serde(default)]
    scenarios: Vec<RawScenarioRef>,
    #[serde(default)]
    suite: Option<String>,
    #[serde(default)]
    scenarios_dir: Option<String>,
    #[serde(default)]
    damper: Option<String>,
    #[serde(default)]
    set: toml::Table,
    design: RawDesign,
    #[serde(default)]
    parameters: Vec<RawParameter>,
    #[serde(default)]
    objectives: Vec<RawObjective>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum RawScenarioRef {
    Path(String),
    Table {
        path: String,
        #[serde(default)]
        set: toml::Table,
    },
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum RawDesign {
    /// Every combination (an empty struct variant: a unit one would ignore keys given to it).
    FullFactorial {},
    LatinHypercube {
        samples: usize,
        seed: u64,
    },
    List {
        cases: Vec<toml::Table>,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    key: String,
    #[serde(default)]
    values: Option<Vec<toml::Value>>,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
    #[serde(default)]
    levels: Option<usize>,
    #[serde(default)]
    role: Role,
    #[serde(default)]
    linked: Vec<RawLinked>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLinked {
    key: String,
    #[serde(default = "one")]
    factor: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObjective {
    #[serde(default)]
    name: Option<String>,
    key: String,
    #[serde(default)]
    scenario: Option<String>,
    sense: Sense,
    #[serde(default)]
    aggregate: Aggregate,
}

/// What values a parameter takes.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// These values, in this order.
    Values(Vec<toml::Value>),
    /// A continuous range (`levels` evenly spaced points in a full factorial; sampled
    /// within in a Latin hypercube).
    Range {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
        /// Points for a full factorial.
        levels: Option<usize>,
    },
    /// Given per case by an explicit list design.
    Listed,
}

/// One varied parameter.
#[derive(Debug, Clone)]
pub struct Parameter {
    /// The key as the study writes it (`damper.bypass_groove.length_mm`).
    pub key: String,
    /// What it addresses.
    pub target: Target,
    /// The key inside the addressed file (`bypass_groove.length_mm`; empty for `damper`).
    pub file_key: String,
    /// Its values.
    pub domain: Domain,
    /// Design parameter or condition.
    pub role: Role,
    /// Keys set with it, each to `factor` × its value (numbers only): one design variable
    /// that moves several keys, e.g. the groove centre in the damper and the piston's
    /// offset from it in the vehicle, so that the groove moves and the stroke stays.
    pub linked: Vec<Linked>,
}

/// A key set with a parameter.
#[derive(Debug, Clone)]
pub struct Linked {
    /// The study's key.
    pub key: String,
    /// What it addresses.
    pub target: Target,
    /// The key inside that file.
    pub file_key: String,
    /// Its value is this times the parameter's.
    pub factor: f64,
}

/// How the design parameters' values are chosen.
#[derive(Debug, Clone)]
pub enum Design {
    /// Every combination of every design parameter's values.
    FullFactorial,
    /// `samples` points, each parameter's range cut into `samples` strata, one point per
    /// stratum, strata paired by independent random permutations (seeded ChaCha8).
    LatinHypercube {
        /// Number of designs.
        samples: usize,
        /// Random seed.
        seed: u64,
    },
    /// The designs as listed: one table of key = value per design.
    List(Vec<toml::Table>),
}

/// One objective.
#[derive(Debug, Clone)]
pub struct Objective {
    /// Column name in the results.
    pub name: String,
    /// Dotted key into `metrics.json` (`comfort.aw_z_m_s2`).
    pub key: String,
    /// The scenario (file stem) whose runs give it.
    pub scenario: String,
    /// Better small or large.
    pub sense: Sense,
    /// Over a design's conditions.
    pub aggregate: Aggregate,
}

/// A scenario of the study, with overrides of its own.
#[derive(Debug, Clone)]
pub struct StudyScenario {
    /// The scenario file.
    pub path: PathBuf,
    /// Its name (file stem): how objectives and results name it.
    pub name: String,
    /// Scenario overrides (`key=value`) for this scenario's cases, after the study's.
    pub set: Vec<String>,
}

/// A validated study.
#[derive(Debug, Clone)]
pub struct Study {
    /// The study file.
    pub path: PathBuf,
    /// Name (default: the file stem).
    pub name: String,
    /// Description.
    pub description: String,
    /// Scenarios, each run for every design and condition.
    pub scenarios: Vec<StudyScenario>,
    /// Base damper on every corner (a damper name); `None`: each vehicle's own.
    pub damper: Option<String>,
    /// Design parameters, then conditions, in file order within each.
    pub parameters: Vec<Parameter>,
    /// The design.
    pub design: Design,
    /// Objectives.
    pub objectives: Vec<Objective>,
}

fn invalid(path: &Path, key: &str, value: impl ToString, reason: impl Into<String>) -> InputError {
    InputError::Invalid {
        path: path.to_path_buf(),
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// `key=value` strings of a TOML table of overrides (dotted keys or nested tables).
fn set_strings(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => set_strings(inner, &key, out),
            v => out.push(format!("{key}={v}")),
        }
    }
}

/// Most designs one study may plan: beyond, a sweep is a mistake (a unit, a level count).
pub const MAX_CASES: usize = 100_000;

impl Study {
    /// Load and validate a study file.
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let text = crate::input::read_text(path)?;
        let raw: RawStudy = crate::input::parse_toml(path, &text)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "study".into())
        });
        let mut common = Vec::new();
        set_strings(&raw.set, "", &mut common);
        let mut scenarios = Vec::new();
        let mut add = |p: PathBuf, own: &toml::Table| -> Result<(), InputError> {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !p.is_file() {
                return Err(invalid(
                    path,
                    "scenarios",
                    format!("\"{}\"", p.display()),
                    "no such scenario file (paths are relative to the study file)",
                ));
            }
            if scenarios.iter().any(|s: &StudyScenario| s.name == stem) {
                return Err(invalid(
                    path,
                    "scenarios",
                    format!("\"{}\"", p.display()),
                    format!("scenario `{stem}` is named twice"),
                ));
            }
            let mut set = common.clone();
            set_strings(own, "", &mut set);
            scenarios.push(StudyScenario {
                path: p,
                name: stem,
                set,
            });
            Ok(())
        };
        for s in &raw.scenarios {
            match s {
                RawScenarioRef::Path(p) => add(dir.join(p), &toml::Table::new())?,
                RawScenarioRef::Table { path: p, set } => add(dir.join(p), set)?,
            }
        }
        if let Some(suite) = &raw.suite {
            if suite != "handling" {
                let hint = crate::input::did_you_mean(suite, &["handling"])
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                return Err(invalid(
                    path,
                    "suite",
                    format!("\"{suite}\""),
                    format!("the only suite is \"handling\"{hint}"),
                ));
            }
            let sdir = dir.join(raw.scenarios_dir.as_deref().unwrap_or("../scenarios"));
            for (n, _) in crate::cli::compare::HANDLING_SUITE {
                add(sdir.join(format!("{n}.toml")), &toml::Table::new())?;
            }
        }
        if scenarios.is_empty() {
            return Err(invalid(
                path,
                "scenarios",
                "[]",
                "a study needs at least one scenario (`scenarios = [...]` or `suite = \"handling\"`)",
            ));
        }
        let mut parameters = Vec::new();
        for (i, p) in raw.parameters.iter().enumerate() {
            let k = format!("parameters[{i}]");
            let (target, file_key) = Target::split(&p.key).ok_or_else(|| {
                let head = p.key.split('.').next().unwrap_or("");
                let hint = crate::input::did_you_mean(head, &TARGETS)
                    .map(|c| format!(" (did you mean `{c}.…`?)"))
                    .unwrap_or_default();
                invalid(
                    path,
                    &format!("{k}.key"),
                    format!("\"{}\"", p.key),
                    format!(
                        "a parameter's key starts with damper., vehicle., road. or scenario. and names a key of that file{hint}"
                    ),
                )
            })?;
            if parameters.iter().any(|q: &Parameter| q.key == p.key) {
                return Err(invalid(
                    path,
                    &format!("{k}.key"),
                    format!("\"{}\"", p.key),
                    "this key is varied twice",
                ));
            }
            let listed = matches!(raw.design, RawDesign::List { .. }) && p.role == Role::Design;
            let domain = match (&p.values, p.min, p.max) {
                (Some(v), None, None) => {
                    if v.is_empty() {
                        return Err(invalid(path, &format!("{k}.values"), "[]", "no values"));
                    }
                    for (j, x) in v.iter().enumerate() {
                        if matches!(x, toml::Value::Table(_) | toml::Value::Array(_)) {
                            return Err(invalid(
                                path,
                                &format!("{k}.values[{j}]"),
                                x,
                                "a value is a number, a string or a boolean",
                            ));
                        }
                    }
                    Domain::Values(v.clone())
                }
                (None, Some(lo), Some(hi)) => {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(invalid(
                            path,
                            &format!("{k}.min"),
                            format!("{lo}..{hi}"),
                            "a range needs finite min < max",
                        ));
                    }
                    if let Some(n) = p.levels
                        && !(2..=1000).contains(&n)
                    {
                        return Err(invalid(
                            path,
                            &format!("{k}.levels"),
                            n,
                            "2 to 1000 evenly spaced levels",
                        ));
                    }
                    Domain::Range {
                        min: lo,
                        max: hi,
                        levels: p.levels,
                    }
                }
                (None, None, None) if listed => Domain::Listed,
                _ => {
                    return Err(invalid(
                        path,
                        &k,
                        format!("\"{}\"", p.key),
                        if listed {
                            "give `values`, `min` and `max`, or nothing (the list design's cases give the values)"
                        } else {
                            "give either `values = [...]` or `min` and `max` (with `levels` for a full factorial)"
                        },
                    ));
                }
            };
            if p.role == Role::Condition && !matches!(domain, Domain::Values(_)) {
                return Err(invalid(
                    path,
                    &format!("{k}.values"),
                    format!("\"{}\"", p.key),
                    "a condition lists its values (`values = [...]`): every design meets each",
                ));
            }
            if matches!(raw.design, RawDesign::FullFactorial {})
                && matches!(domain, Domain::Range { levels: None, .. })
            {
                return Err(invalid(
                    path,
                    &format!("{k}.levels"),
                    format!("\"{}\"", p.key),
                    "a full factorial needs `levels` for a range (or `values = [...]`)",
                ));
            }
            let mut linked = Vec::new();
            for (j, l) in p.linked.iter().enumerate() {
                let lk = format!("{k}.linked[{j}]");
                let (t, fk) = Target::split(&l.key).ok_or_else(|| {
                    invalid(
                        path,
                        &format!("{lk}.key"),
                        format!("\"{}\"", l.key),
                        "a linked key starts with damper., vehicle., road. or scenario.",
                    )
                })?;
                if !l.factor.is_finite() {
                    return Err(invalid(
                        path,
                        &format!("{lk}.factor"),
                        l.factor,
                        "a finite number",
                    ));
                }
                if l.key == p.key || (t == Target::Damper && fk.is_empty()) {
                    return Err(invalid(
                        path,
                        &format!("{lk}.key"),
                        format!("\"{}\"", l.key),
                        "a linked key is another numeric key of a file",
                    ));
                }
                if let Domain::Values(v) = &domain
                    && v.iter()
                        .any(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).is_none())
                {
                    return Err(invalid(
                        path,
                        &format!("{k}.values"),
                        format!("\"{}\"", p.key),
                        "a parameter with linked keys takes numbers",
                    ));
                }
                linked.push(Linked {
                    key: l.key.clone(),
                    target: t,
                    file_key: fk,
                    factor: l.factor,
                });
            }
            parameters.push(Parameter {
                key: p.key.clone(),
                target,
                file_key,
                domain,
                role: p.role,
                linked,
            });
        }
        parameters.sort_by_key(|p| p.role == Role::Condition);
        let design = match raw.design {
            RawDesign::FullFactorial {} => Design::FullFactorial,
            RawDesign::LatinHypercube { samples, seed } => {
                if !(1..=MAX_CASES).contains(&samples) {
                    return Err(invalid(
                        path,
                        "design.samples",
                        samples,
                        format!("1 to {MAX_CASES} designs"),
                    ));
                }
                Design::LatinHypercube { samples, seed }
            }
            RawDesign::List { cases } => {
                if cases.is_empty() {
                    return Err(invalid(path, "design.cases", "[]", "no cases listed"));
                }
                let design_keys: Vec<&str> = parameters
                    .iter()
                    .filter(|p| p.role == Role::Design)
                    .map(|p| p.key.as_str())
                    .collect();
                for (i, c) in cases.iter().enumerate() {
                    for k in c.keys() {
                        if !design_keys.contains(&k.as_str()) {
                            let hint = crate::input::did_you_mean(k, &design_keys)
                                .map(|c| format!(" (did you mean `{c}`?)"))
                                .unwrap_or_default();
                            return Err(invalid(
                                path,
                                &format!("design.cases[{i}]"),
                                format!("\"{k}\""),
                                format!(
                                    "not a design parameter of this study{hint}; its design parameters: {}",
                                    design_keys.join(", ")
                                ),
                            ));
                        }
                    }
                    for k in &design_keys {
                        if !c.contains_key(*k) {
                            return Err(invalid(
                                path,
                                &format!("design.cases[{i}]"),
                                format!("\"{k}\""),
                                "every listed case gives every design parameter",
                            ));
                        }
                    }
                }
                Design::List(cases)
            }
        };
        let names: Vec<&str> = scenarios.iter().map(|s| s.name.as_str()).collect();
        let mut objectives: Vec<Objective> = Vec::new();
        for (i, o) in raw.objectives.iter().enumerate() {
            let k = format!("objectives[{i}]");
            let scenario = match &o.scenario {
                Some(s) if names.contains(&s.as_str()) => s.clone(),
                Some(s) => {
                    let hint = crate::input::did_you_mean(s, &names)
                        .map(|c| format!(" (did you mean `{c}`?)"))
                        .unwrap_or_default();
                    return Err(invalid(
                        path,
                        &format!("{k}.scenario"),
                        format!("\"{s}\""),
                        format!(
                            "not a scenario of this study{hint}; its scenarios: {}",
                            names.join(", ")
                        ),
                    ));
                }
                None if names.len() == 1 => names[0].to_string(),
                None => {
                    return Err(invalid(
                        path,
                        &format!("{k}.scenario"),
                        "(none)",
                        format!(
                            "the study has {} scenarios: name the one whose runs give this objective",
                            names.len()
                        ),
                    ));
                }
            };
            if o.key.trim().is_empty() || o.key.split('.').any(str::is_empty) {
                return Err(invalid(
                    path,
                    &format!("{k}.key"),
                    format!("\"{}\"", o.key),
                    "a dotted key into metrics.json, e.g. comfort.aw_z_m_s2",
                ));
            }
            let name = o.name.clone().unwrap_or_else(|| {
                if names.len() == 1 {
                    o.key.replace('.', "_")
                } else {
                    format!("{}:{}", scenario, o.key.replace('.', "_"))
                }
            });
            if objectives.iter().any(|x| x.name == name)
                || parameters.iter().any(|p| p.key == name)
                || ["case_id", "design_id", "scenario", "status", "error"].contains(&name.as_str())
            {
                return Err(invalid(
                    path,
                    &format!("{k}.name"),
                    format!("\"{name}\""),
                    "names a column twice (another objective, a parameter or a fixed column)",
                ));
            }
            objectives.push(Objective {
                name,
                key: o.key.clone(),
                scenario,
                sense: o.sense,
                aggregate: o.aggregate,
            });
        }
        if objectives.is_empty() {
            return Err(invalid(
                path,
                "objectives",
                "[]",
                "a study needs at least one objective ([[objectives]] key = \"comfort.aw_z_m_s2\", sense = \"minimize\")",
            ));
        }
        Ok(Self {
            path: path.to_path_buf(),
            name,
            description: raw.description,
            scenarios,
            damper: raw.damper,
            parameters,
            design,
            objectives,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_split_into_their_file() {
        assert_eq!(
            Target::split("damper.bypass_groove.length_mm"),
            Some((Target::Damper, "bypass_groove.length_mm".into()))
        );
        assert_eq!(
            Target::split("road.seed"),
            Some((Target::Road, "surface.seed".into()))
        );
        assert_eq!(
            Target::split("damper"),
            Some((Target::Damper, String::new()))
        );
        assert_eq!(Target::split("vehicle"), None);
        assert_eq!(Target::split("dampr.x"), None);
    }
}
