//! ADAMS / TNO `.tir` tyre property files (TeimOrbit format) for the Magic Formula 5.2
//! (MF-Tyre 5.2, Adams PAC2002; `FITTYP` 5, 6 or 21), read by hand (no maintained crate
//! reads them).
//!
//! Syntax: `[SECTION]` headers, `KEY = value $comment` lines (quoted strings, numbers,
//! empty values meaning absent), `$` and `!` comment lines, `{col col}` table headers
//! followed by numeric rows, LF or CRLF. Units from `[UNITS]` convert the dimensional
//! keys (radius, loads, stiffness, damping, speeds, the enveloping step); the MF
//! coefficients are dimensionless.
//!
//! Mapped: `[DIMENSION] UNLOADED_RADIUS`; `[VERTICAL] FNOMIN, VERTICAL_STIFFNESS,
//! VERTICAL_DAMPING`; `[MODEL] VXLOW`; every MF 5.2 coefficient of the `*_COEFFICIENTS`
//! sections and every scaling factor; `[ROLLING_COEFFICIENTS] QSY1` as the rolling
//! resistance coefficient; relaxation lengths from PTX1–3 / PTY1–2 at FNOMIN;
//! `[CONTACT_PATCH] Q_RA1, Q_RA2, ELLIPS_SHIFT, ELLIPS_LENGTH, ELLIPS_HEIGHT,
//! ELLIPS_ORDER, ELLIPS_MAX_STEP` as the enveloping cams. The operating ranges are kept
//! for the tyre rig's warnings. Everything else — keys this model does not use, sections
//! outside MF 5.2 (vendor blocks), tables — is listed in the report, never silently
//! dropped. Errors (file and line): malformed lines, non-numbers, NaN or infinite values,
//! unknown units, MF 6.x files (their equations differ), missing required keys.

use std::collections::BTreeMap;
use std::path::Path;

use super::{Enveloping, Mf52, TireError, TireParams};

/// Operating ranges stated by the file (the region its coefficients were fitted in).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TirRanges {
    /// FZMIN, FZMAX, N.
    pub fz_n: Option<(f64, f64)>,
    /// KPUMIN, KPUMAX.
    pub kappa: Option<(f64, f64)>,
    /// ALPMIN, ALPMAX, rad.
    pub alpha_rad: Option<(f64, f64)>,
    /// CAMMIN, CAMMAX, rad.
    pub gamma_rad: Option<(f64, f64)>,
}

/// A read `.tir` file.
#[derive(Debug, Clone)]
pub struct TirFile {
    /// The tyre.
    pub params: TireParams,
    /// Operating ranges.
    pub ranges: TirRanges,
    /// What was not used, or was defaulted (one line each).
    pub report: Vec<String>,
}

const KNOWN_SECTIONS: [&str; 26] = [
    "MDI_HEADER",
    "UNITS",
    "MODEL",
    "DIMENSION",
    "SHAPE",
    "VERTICAL",
    "STRUCTURAL",
    "CONTACT_PATCH",
    "INERTIA",
    "OPERATING_CONDITIONS",
    "TIRE_CONDITIONS",
    "INFLATION_PRESSURE_RANGE",
    "VERTICAL_FORCE_RANGE",
    "LONG_SLIP_RANGE",
    "SLIP_ANGLE_RANGE",
    "INCLINATION_ANGLE_RANGE",
    "SCALING_COEFFICIENTS",
    "LONGITUDINAL_COEFFICIENTS",
    "OVERTURNING_COEFFICIENTS",
    "LATERAL_COEFFICIENTS",
    "ROLLING_COEFFICIENTS",
    "ALIGNING_COEFFICIENTS",
    "TURNSLIP_COEFFICIENTS",
    "DEFLECTION_LOAD_CURVE",
    "BOTTOMING_CURVE",
    "LOADED_RADIUS_COEFFICIENTS",
];

/// Sections whose values this model reads as numbers.
const NUMERIC_SECTIONS: [&str; 13] = [
    "DIMENSION",
    "VERTICAL",
    "CONTACT_PATCH",
    "VERTICAL_FORCE_RANGE",
    "LONG_SLIP_RANGE",
    "SLIP_ANGLE_RANGE",
    "INCLINATION_ANGLE_RANGE",
    "SCALING_COEFFICIENTS",
    "LONGITUDINAL_COEFFICIENTS",
    "OVERTURNING_COEFFICIENTS",
    "LATERAL_COEFFICIENTS",
    "ROLLING_COEFFICIENTS",
    "ALIGNING_COEFFICIENTS",
];

#[derive(Debug, Clone)]
enum Value {
    Num(f64),
    Str(String),
}

#[derive(Debug, Clone)]
struct Entry {
    value: Value,
    line: usize,
}

fn perr(path: &Path, line: usize, m: impl std::fmt::Display) -> TireError {
    TireError::Parse {
        path: path.to_path_buf(),
        message: format!("line {line}: {m}"),
    }
}

/// Sections → keys → values, with a report of tables and duplicates.
type Sections = BTreeMap<String, BTreeMap<String, Entry>>;

fn lex(text: &str, path: &Path, report: &mut Vec<String>) -> Result<Sections, TireError> {
    let mut out: Sections = BTreeMap::new();
    let mut section: Option<String> = None;
    let mut table_rows: BTreeMap<String, usize> = BTreeMap::new();
    let mut seen_at: BTreeMap<String, usize> = BTreeMap::new();
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('$') || line.starts_with('!') {
            continue;
        }
        if let Some(rest) = line.strip_prefix('[') {
            let Some(end) = rest.find(']') else {
                return Err(perr(
                    path,
                    n,
                    format!("section header `{line}` has no closing `]`"),
                ));
            };
            let name = rest[..end].trim().to_ascii_uppercase();
            if name.is_empty() {
                return Err(perr(path, n, "empty section name `[]`"));
            }
            if let Some(first) = seen_at.get(&name) {
                report.push(format!(
                    "section [{name}] appears again at line {n} (first at line {first}): its keys \
                     override the earlier ones"
                ));
            } else {
                seen_at.insert(name.clone(), n);
            }
            out.entry(name.clone()).or_default();
            section = Some(name);
            continue;
        }
        let Some(sec) = section.clone() else {
            return Err(perr(
                path,
                n,
                format!("`{line}` before the first [SECTION]"),
            ));
        };
        if line.starts_with('{') {
            continue;
        }
        let Some(eq) = line.find('=') else {
            // A table row: numbers only.
            for tok in line.split_whitespace() {
                match tok.parse::<f64>() {
                    Ok(v) if v.is_finite() => {}
                    _ => {
                        return Err(perr(
                            path,
                            n,
                            format!(
                                "in [{sec}]: `{tok}` is {}",
                                crate::input::not_a_number(
                                    tok,
                                    "neither `KEY = value` nor a table number"
                                )
                            ),
                        ));
                    }
                }
            }
            *table_rows.entry(sec).or_default() += 1;
            continue;
        };
        let key = line[..eq].trim().to_ascii_uppercase();
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(perr(
                path,
                n,
                format!("`{}` is not a key name", line[..eq].trim()),
            ));
        }
        let rhs = line[eq + 1..].trim_start();
        let value = if let Some(q) = rhs.strip_prefix('\'') {
            let Some(end) = q.find('\'') else {
                return Err(perr(
                    path,
                    n,
                    format!("{key}: string value has no closing quote"),
                ));
            };
            Value::Str(q[..end].trim().to_string())
        } else {
            let v = rhs.split(['$', '!']).next().unwrap_or("").trim();
            if v.is_empty() {
                report.push(format!(
                    "[{sec}] {key} (line {n}) has no value: treated as absent"
                ));
                continue;
            }
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Value::Num(x),
                Ok(x) => {
                    return Err(perr(
                        path,
                        n,
                        format!("{key} = {x}: must be a finite number"),
                    ));
                }
                // Unquoted words are kept as strings where strings belong (some writers
                // leave out the quotes of `[UNITS]` and `[MODEL]` values) and in sections
                // this model does not read (reported as unused); a number it needs must be
                // one.
                Err(_) if !NUMERIC_SECTIONS.contains(&sec.as_str()) => Value::Str(v.to_string()),
                Err(_) => {
                    return Err(perr(
                        path,
                        n,
                        format!(
                            "{key} = `{v}`: {}",
                            crate::input::not_a_number(v, "not a number")
                        ),
                    ));
                }
            }
        };
        let keys = out.entry(sec.clone()).or_default();
        if let Some(first) = keys.get(&key) {
            // A key given twice: the same value is noted, two values are refused (which one
            // the file means is not for the reader to guess; a later one used to win
            // silently).
            let same = match (&first.value, &value) {
                (Value::Num(a), Value::Num(b)) => a.to_bits() == b.to_bits(),
                (Value::Str(a), Value::Str(b)) => a == b,
                _ => false,
            };
            if !same {
                return Err(perr(
                    path,
                    n,
                    format!(
                        "[{sec}] {key} is given again (first at line {}) with another value: remove one",
                        first.line
                    ),
                ));
            }
            report.push(format!(
                "[{sec}] {key} is given twice (lines {} and {n}) with the same value",
                first.line
            ));
            continue;
        }
        keys.insert(key, Entry { value, line: n });
    }
    for (sec, rows) in table_rows {
        report.push(format!(
            "table of [{sec}] ({rows} rows) not used by this model"
        ));
    }
    Ok(out)
}

fn unit_factor(kind: &str, unit: &str) -> Option<f64> {
    let u = unit.to_ascii_lowercase();
    Some(match (kind, u.as_str()) {
        ("LENGTH", "meter" | "meters" | "metre" | "m") => 1.0,
        ("LENGTH", "mm" | "millimeter" | "millimetre") => 1e-3,
        ("LENGTH", "cm" | "centimeter" | "centimetre") => 1e-2,
        ("LENGTH", "km" | "kilometer") => 1e3,
        ("LENGTH", "in" | "inch") => 0.0254,
        ("LENGTH", "ft" | "foot") => 0.3048,
        ("FORCE", "newton" | "n") => 1.0,
        ("FORCE", "kn" | "knewton" | "kilonewton") => 1e3,
        ("FORCE", "pound_force" | "lbf") => 4.448_221_615_260_5,
        ("FORCE", "kg_force" | "kgf") => 9.806_65,
        ("TIME", "second" | "sec" | "s") => 1.0,
        ("TIME", "milli" | "millisecond" | "ms") => 1e-3,
        ("ANGLE", "radian" | "radians" | "rad") => 1.0,
        ("ANGLE", "degree" | "degrees" | "deg") => std::f64::consts::PI / 180.0,
        ("MASS" | "PRESSURE", _) => 1.0,
        _ => return None,
    })
}

/// Read a `.tir` file.
pub fn load(path: &Path) -> Result<TirFile, TireError> {
    let bytes = crate::input::read_bytes(path)?;
    // Latin-1: every byte is a character (vendor comments are not always UTF-8).
    let text: String = bytes.iter().map(|&b| b as char).collect();
    parse(&text, path)
}

/// Parse `.tir` text; `path` names the source in errors.
pub fn parse(text: &str, path: &Path) -> Result<TirFile, TireError> {
    let mut report = Vec::new();
    let mut secs = lex(text, path, &mut report)?;
    for name in secs.keys() {
        if !KNOWN_SECTIONS.contains(&name.as_str()) {
            report.push(format!(
                "section [{name}] is not part of MF 5.2 / PAC2002: skipped ({} keys)",
                secs[name].len()
            ));
        }
    }
    let mut take = |sec: &str, key: &str| secs.get_mut(sec).and_then(|s| s.remove(key));
    let num = |e: Option<Entry>, sec: &str, key: &str| -> Result<Option<(f64, usize)>, TireError> {
        match e {
            None => Ok(None),
            Some(Entry {
                value: Value::Num(x),
                line,
            }) => Ok(Some((x, line))),
            Some(Entry {
                value: Value::Str(s),
                line,
            }) => Err(perr(
                path,
                line,
                format!("[{sec}] {key} = '{s}': expected a number"),
            )),
        }
    };
    let string = |e: Option<Entry>| match e {
        Some(Entry {
            value: Value::Str(s),
            line,
        }) => Some((s, line)),
        Some(Entry {
            value: Value::Num(x),
            line,
        }) => Some((x.to_string(), line)),
        None => None,
    };
    // Units.
    let mut unit = BTreeMap::new();
    for kind in ["LENGTH", "FORCE", "ANGLE", "MASS", "TIME", "PRESSURE"] {
        let f = match string(take("UNITS", kind)) {
            None => 1.0,
            Some((u, line)) => unit_factor(kind, &u).ok_or_else(|| {
                perr(
                    path,
                    line,
                    format!("[UNITS] {kind} = '{u}': unit not supported"),
                )
            })?,
        };
        unit.insert(kind, f);
    }
    let (len, force, time) = (unit["LENGTH"], unit["FORCE"], unit["TIME"]);
    // Model version.
    if let Some((fmt, line)) = string(take("MODEL", "PROPERTY_FILE_FORMAT")) {
        let f = fmt.to_ascii_uppercase();
        if !["PAC2002", "MF_05", "MF_52", "USER", "MF-TYRE", "MFTYRE"].contains(&f.as_str()) {
            return Err(perr(
                path,
                line,
                format!(
                    "[MODEL] PROPERTY_FILE_FORMAT = '{fmt}': only Magic Formula 5.2 files \
                     (PAC2002, MF_05, or USER with FITTYP 5/6/21) are supported"
                ),
            ));
        }
    }
    if let Some((v, line)) = num(take("MODEL", "FITTYP"), "MODEL", "FITTYP")? {
        let k = v.round() as i64;
        if !matches!(k, 5 | 6 | 21) {
            return Err(perr(
                path,
                line,
                format!(
                    "[MODEL] FITTYP = {v}: {}; supported are 5, 6 and 21 (MF 5.x / 5.2)",
                    if (60..=62).contains(&k) {
                        "an MF 6.x file, whose equations differ (camber stiffness, pressure terms)"
                    } else {
                        "not a Magic Formula 5.2 version"
                    }
                ),
            ));
        }
    }
    if let Some((side, _)) = string(take("MODEL", "TYRESIDE")) {
        report.push(format!(
            "[MODEL] TYRESIDE = '{side}': coefficients used as measured on every corner (not \
             mirrored for the other side)"
        ));
    }
    let required = |v: Option<(f64, usize)>, sec: &str, key: &str| {
        v.map(|x| x.0).ok_or_else(|| TireError::Parse {
            path: path.to_path_buf(),
            message: format!("[{sec}] {key} is missing (required)"),
        })
    };
    let r0 = required(
        num(
            take("DIMENSION", "UNLOADED_RADIUS"),
            "DIMENSION",
            "UNLOADED_RADIUS",
        )?,
        "DIMENSION",
        "UNLOADED_RADIUS",
    )? * len;
    let fnomin = required(
        num(take("VERTICAL", "FNOMIN"), "VERTICAL", "FNOMIN")?,
        "VERTICAL",
        "FNOMIN",
    )? * force;
    let kz = required(
        num(
            take("VERTICAL", "VERTICAL_STIFFNESS"),
            "VERTICAL",
            "VERTICAL_STIFFNESS",
        )?,
        "VERTICAL",
        "VERTICAL_STIFFNESS",
    )? * force
        / len;
    let cz = match num(
        take("VERTICAL", "VERTICAL_DAMPING"),
        "VERTICAL",
        "VERTICAL_DAMPING",
    )? {
        Some((c, _)) => c * force * time / len,
        None => {
            report.push("[VERTICAL] VERTICAL_DAMPING absent: 50 N·s/m used".into());
            50.0
        }
    };
    let vxlow = match num(take("MODEL", "VXLOW"), "MODEL", "VXLOW")? {
        Some((v, _)) => v * len / time,
        None => 1.0,
    };
    let mut mf = Mf52::new(fnomin, r0);
    let mut env = Enveloping::default();
    let mut ranges = TirRanges::default();
    let mut env_seen = false;
    // Enveloping keys.
    for (key, slot, scale) in [
        ("Q_RA1", &mut env.q_ra1 as &mut f64, 1.0),
        ("Q_RA2", &mut env.q_ra2, 1.0),
        ("ELLIPS_SHIFT", &mut env.ellips_shift, 1.0),
        ("ELLIPS_LENGTH", &mut env.ellips_length, 1.0),
        ("ELLIPS_HEIGHT", &mut env.ellips_height, 1.0),
        ("ELLIPS_ORDER", &mut env.ellips_order, 1.0),
        ("ELLIPS_MAX_STEP", &mut env.ellips_max_step_m, len),
    ] {
        if let Some((v, _)) = num(take("CONTACT_PATCH", key), "CONTACT_PATCH", key)? {
            *slot = v * scale;
            env_seen = true;
        }
    }
    if !env_seen {
        report.push(
            "no [CONTACT_PATCH] enveloping keys: MF-Swift's defaults used (ELLIPS_SHIFT 0.8, \
             LENGTH 1, HEIGHT 1, ORDER 1.8, MAX_STEP 0.025 m; Q_RA1 0.5, Q_RA2 1)"
                .into(),
        );
    }
    // Ranges.
    let mut pair = |sec: &str, a: &str, b: &str, f: f64| -> Result<Option<(f64, f64)>, TireError> {
        let lo = num(take(sec, a), sec, a)?;
        let hi = num(take(sec, b), sec, b)?;
        Ok(match (lo, hi) {
            (Some((lo, _)), Some((hi, _))) => Some((lo * f, hi * f)),
            _ => None,
        })
    };
    ranges.fz_n = pair("VERTICAL_FORCE_RANGE", "FZMIN", "FZMAX", force)?;
    ranges.kappa = pair("LONG_SLIP_RANGE", "KPUMIN", "KPUMAX", 1.0)?;
    ranges.alpha_rad = pair("SLIP_ANGLE_RANGE", "ALPMIN", "ALPMAX", unit["ANGLE"])?;
    ranges.gamma_rad = pair("INCLINATION_ANGLE_RANGE", "CAMMIN", "CAMMAX", unit["ANGLE"])?;
    // Coefficients.
    for sec in [
        "SCALING_COEFFICIENTS",
        "LONGITUDINAL_COEFFICIENTS",
        "OVERTURNING_COEFFICIENTS",
        "LATERAL_COEFFICIENTS",
        "ROLLING_COEFFICIENTS",
        "ALIGNING_COEFFICIENTS",
    ] {
        let keys: Vec<String> = secs
            .get(sec)
            .map(|s| s.keys().cloned().collect())
            .unwrap_or_default();
        for key in keys {
            let e = secs.get_mut(sec).and_then(|s| s.remove(&key));
            if let Some((v, line)) = num(e, sec, &key)?
                && !mf.set(&key, v)
            {
                report.push(format!(
                    "[{sec}] {key} (line {line}) is not an MF 5.2 coefficient of this model: not used"
                ));
            }
        }
    }
    let rolling = mf.qsy1.abs();
    let sigma_k = mf.sigma_kappa_m(fnomin);
    let sigma_a = mf.sigma_alpha_m(fnomin, 0.0);
    let (sk, sa) = (
        if sigma_k > 0.0 {
            sigma_k
        } else {
            report.push("no PTX1–3: longitudinal relaxation length 0.8·R0 used".into());
            0.8 * r0
        },
        if sigma_a > 0.0 {
            sigma_a
        } else {
            report.push("no PTY1–2: lateral relaxation length 1.4·R0 used".into());
            1.4 * r0
        },
    );
    // Whatever is left was not used.
    for (sec, keys) in &secs {
        if !KNOWN_SECTIONS.contains(&sec.as_str()) {
            continue;
        }
        for (key, e) in keys {
            if ["MDI_HEADER", "UNITS"].contains(&sec.as_str()) {
                continue;
            }
            report.push(format!(
                "[{sec}] {key} (line {}) not used by this model",
                e.line
            ));
        }
    }
    let description = path
        .file_name()
        .map(|f| format!("{} (.tir, MF 5.2)", f.to_string_lossy()))
        .unwrap_or_default();
    let params = TireParams {
        description,
        unloaded_radius_m: r0,
        vertical_stiffness_n_m: kz,
        vertical_damping_n_s_m: cz,
        nominal_load_n: fnomin,
        rolling_resistance_coefficient: rolling,
        relaxation_length_longitudinal_m: sk,
        relaxation_length_lateral_m: sa,
        low_speed_m_s: vxlow,
        mf,
        model: super::TireModel::MagicFormula,
        enveloping: env,
    };
    params.validate(path)?;
    Ok(TirFile {
        params,
        ranges,
        report,
    })
}
