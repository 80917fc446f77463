//! Road files (`roads/*.toml`).
//!
//! ```toml
//! name = "ISO 8608 class B"
//! friction = 1.0
//! [surface]
//! kind = "iso8608"        # flat | sine | iso8608 | csv | crg | sections
//! class = "B"
//! seed = 1
//! # length_m = 2000.0    # optional: the surface repeats after it (default: never)
//! [[obstacles]]
//! start_m = 50.0
//! shape = "half_sine"
//! length_m = 0.5
//! height_m = 0.05
//! ```
//!
//! `kind = "csv"` reads a two-track profile (`file`, relative to the road file, with
//! columns `x_m,z_left_m,z_right_m`); `kind = "crg"` reads an OpenCRG road (`file`,
//! relative to the road file; see [`super::CrgRoad`]), placed as applications of the
//! OpenCRG C library place it (`modifiers = "library"`, the default: the library's default
//! modifiers or the file's `$ROAD_CRG_MODS` block, so by default the start of the right
//! edge lies at the origin, heading +x, at z = 0), or in the file's own x-y-z frame with
//! `modifiers = "none"`.

use std::path::Path;

use serde::Deserialize;

use super::iso8608::{Iso8608Class, Iso8608Surface};
use super::obstacle::{Obstacle, ObstacleShape};
use super::{RoadModel, Surface, TrackProfile};

/// Errors from loading a road.
pub type RoadError = crate::input::InputError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoad {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    friction: Option<f64>,
    surface: RawSurface,
    #[serde(default)]
    obstacles: Vec<toml::Table>,
}

fn default_band_min() -> f64 {
    0.01
}
fn default_band_max() -> f64 {
    10.0
}
fn default_track() -> f64 {
    1.5
}
fn default_lateral_period() -> f64 {
    4.0
}

#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum RawSurface {
    /// Flat (an empty struct variant so that `deny_unknown_fields` refuses keys given to
    /// it: serde's internally tagged unit variants ignore them).
    Flat {},
    Sine {
        amplitude_m: f64,
        wavelength_m: f64,
    },
    Iso8608 {
        class: Iso8608Class,
        seed: u64,
        #[serde(default)]
        length_m: Option<f64>,
        #[serde(default = "default_band_min")]
        band_min_cycles_per_m: f64,
        #[serde(default = "default_band_max")]
        band_max_cycles_per_m: f64,
        #[serde(default = "default_lateral_period")]
        lateral_period_m: f64,
        /// Rejected with an explanation (the two-track road it configured is gone).
        #[serde(default)]
        track_width_m: Option<f64>,
    },
    Csv {
        file: String,
        #[serde(default = "default_track")]
        track_width_m: f64,
    },
    Sections {
        sections: Vec<RawSection>,
    },
    Crg {
        file: String,
        /// `"library"` (default): placed as applications of the OpenCRG C library place
        /// it; `"none"`: the file's own frame.
        #[serde(default)]
        modifiers: super::CrgModifiers,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSection {
    start_m: f64,
    file: String,
}

/// An obstacle entry: placement keys, the rest is the tagged shape (parsed in two steps
/// because serde cannot combine `flatten` with `deny_unknown_fields`).
struct RawObstacle {
    start_m: f64,
    y_min_m: Option<f64>,
    y_max_m: Option<f64>,
    shape: ObstacleShape,
}

fn raw_obstacle(mut t: toml::Table, i: usize, path: &Path) -> Result<RawObstacle, RoadError> {
    let perr = |m: String| RoadError::Parse {
        path: path.to_path_buf(),
        message: format!("obstacles[{i}]: {m}"),
    };
    let mut num = |k: &str, required: bool| -> Result<Option<f64>, RoadError> {
        match t.remove(k) {
            None if required => Err(perr(format!("missing key `{k}`"))),
            None => Ok(None),
            Some(v) => v
                .as_float()
                .or_else(|| v.as_integer().map(|x| x as f64))
                .map(Some)
                .ok_or_else(|| perr(format!("`{k}` must be a number, got {v}"))),
        }
    };
    let start_m = num("start_m", true)?.unwrap_or_default();
    let y_min_m = num("y_min_m", false)?;
    let y_max_m = num("y_max_m", false)?;
    let shape: ObstacleShape = toml::Value::Table(t)
        .try_into()
        .map_err(|e: toml::de::Error| perr(e.to_string().trim_end().into()))?;
    Ok(RawObstacle {
        start_m,
        y_min_m,
        y_max_m,
        shape,
    })
}

fn invalid(path: &Path, key: &str, value: impl std::fmt::Display, reason: &str) -> RoadError {
    RoadError::Invalid {
        path: path.to_path_buf(),
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

fn positive(path: &Path, key: &str, v: f64) -> Result<f64, RoadError> {
    if v.is_finite() && v >= 1e-6 {
        Ok(v)
    } else if v > 0.0 {
        Err(invalid(
            path,
            key,
            v,
            "is below 1e-6 of its unit: no road feature is that small",
        ))
    } else {
        Err(invalid(path, key, v, "must be a positive number"))
    }
}

/// A positive edge length of which two fit in the obstacle's length.
fn edges_fit(path: &Path, key: &str, edge_m: f64, length_m: f64) -> Result<f64, RoadError> {
    positive(path, key, edge_m)?;
    if 2.0 * edge_m > length_m {
        return Err(invalid(path, key, edge_m, "two edges must fit in length_m"));
    }
    Ok(edge_m)
}

fn finite(path: &Path, key: &str, v: f64) -> Result<f64, RoadError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(path, key, v, "must be a finite number"))
    }
}

/// Load a road file.
pub fn load_road(path: &Path) -> Result<RoadModel, RoadError> {
    let text = crate::input::read_text(path)?;
    parse_road(&text, path)
}

/// Parse road TOML; `path` names the source and anchors relative file names.
pub fn parse_road(text: &str, path: &Path) -> Result<RoadModel, RoadError> {
    let raw: RawRoad = crate::input::parse_toml(path, text)?;
    let friction = crate::input::check_range(
        path,
        "friction",
        raw.friction.unwrap_or(1.0),
        0.05,
        2.0,
        "tyre-road friction scale: ice about 0.1, dry asphalt 1 (the tyre data's own), racing slicks up to about 1.7",
    )?;
    let surface = surface(raw.surface, path, 0, &mut Budget::default())?;
    let mut obstacles = Vec::new();
    for (i, t) in raw.obstacles.into_iter().enumerate() {
        let o = raw_obstacle(t, i, path)?;
        let k = |name: &str| format!("obstacles[{i}].{name}");
        let start = finite(path, &k("start_m"), o.start_m)?;
        let y_range = match (o.y_min_m, o.y_max_m) {
            (None, None) => None,
            (Some(a), Some(b)) if a < b => Some((a, b)),
            (a, b) => {
                return Err(invalid(
                    path,
                    &k("y_min_m"),
                    format!("{a:?}..{b:?}"),
                    "give both y_min_m < y_max_m, or neither",
                ));
            }
        };
        if let Some((a, b)) = y_range {
            for (key, y) in [("y_min_m", a), ("y_max_m", b)] {
                crate::input::check_range(
                    path,
                    &k(key),
                    y,
                    -50.0,
                    50.0,
                    "a lateral position on the road",
                )?;
            }
        }
        let height = |key: &str, h: f64| {
            crate::input::check_range(
                path,
                &k(key),
                h.abs(),
                0.0,
                0.5,
                "an obstacle of up to 0.5 m: higher is a wall, not a road",
            )
        };
        let length = |key: &str, l: f64| {
            crate::input::check_range(path, &k(key), l, 0.0, 1000.0, "up to 1 km long")
        };
        // Each value: its sign or finiteness, then its physical range.
        match o.shape {
            ObstacleShape::HalfSine { length_m, height_m } => {
                length("length_m", positive(path, &k("length_m"), length_m)?)?;
                height("height_m", finite(path, &k("height_m"), height_m)?)?;
            }
            ObstacleShape::SpeedHump {
                ramp_length_m,
                plateau_length_m,
                height_m,
            } => {
                length(
                    "ramp_length_m",
                    positive(path, &k("ramp_length_m"), ramp_length_m)?,
                )?;
                if plateau_length_m.is_nan() || plateau_length_m < 0.0 {
                    return Err(invalid(
                        path,
                        &k("plateau_length_m"),
                        plateau_length_m,
                        "must not be negative",
                    ));
                }
                length("plateau_length_m", plateau_length_m)?;
                height("height_m", positive(path, &k("height_m"), height_m)?)?;
            }
            ObstacleShape::Pothole {
                length_m,
                depth_m,
                edge_length_m,
            } => {
                length("length_m", positive(path, &k("length_m"), length_m)?)?;
                height("depth_m", positive(path, &k("depth_m"), depth_m)?)?;
                edges_fit(path, &k("edge_length_m"), edge_length_m, length_m)?;
            }
            ObstacleShape::Step {
                height_m,
                transition_m,
            } => {
                height("height_m", finite(path, &k("height_m"), height_m)?)?;
                length(
                    "transition_m",
                    positive(path, &k("transition_m"), transition_m)?,
                )?;
            }
            ObstacleShape::Cleat {
                length_m,
                height_m,
                edge_length_m,
            } => {
                length("length_m", positive(path, &k("length_m"), length_m)?)?;
                height("height_m", finite(path, &k("height_m"), height_m)?)?;
                edges_fit(path, &k("edge_length_m"), edge_length_m, length_m)?;
            }
        }
        obstacles.push(Obstacle {
            start_m: start,
            y_range_m: y_range,
            shape: o.shape,
        });
    }
    check_obstacle_stack(path, &obstacles)?;
    let name = raw.name.unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    Ok(RoadModel {
        name,
        surface,
        obstacles: obstacles.into(),
        friction,
    })
}

/// Overlapping obstacles add up: their peak heights together (magnitudes; a step's holds
/// from its start on) may not exceed [`super::MAX_OBSTACLE_HEIGHT_M`] where they overlap,
/// or obstacles stacked one on another build the wall a single one may not be. A sweep
/// over their extents in x (lateral extents are not separated: conservative).
fn check_obstacle_stack(path: &Path, obstacles: &[Obstacle]) -> Result<(), RoadError> {
    let mut events: Vec<(f64, bool, usize)> = Vec::with_capacity(2 * obstacles.len());
    for (i, o) in obstacles.iter().enumerate() {
        let len = o.shape.extent_and_peak_m().0;
        events.push((o.start_m, true, i));
        events.push((o.start_m + len, false, i));
    }
    // Ends before starts at the same x: obstacles that only touch do not stack.
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // Finite obstacles by their peaks' magnitudes; steps by their signed heights (a step
    // up and a later step down return to the road).
    let (mut bumps, mut steps) = (0.0, 0.0);
    let signed = |i: usize| match obstacles[i].shape {
        ObstacleShape::Step { height_m, .. } => Some(height_m),
        _ => None,
    };
    let mut active: Vec<usize> = Vec::new();
    for (x, start, i) in events {
        let h = obstacles[i].shape.extent_and_peak_m().1;
        if start {
            match signed(i) {
                Some(s) => steps += s,
                None => bumps += h,
            }
            active.push(i);
            let sum = bumps + f64::abs(steps);
            if sum > super::MAX_OBSTACLE_HEIGHT_M + 1e-12 {
                let names: Vec<String> = active.iter().map(|k| format!("obstacles[{k}]")).collect();
                return Err(invalid(
                    path,
                    &format!("obstacles[{i}].start_m"),
                    x,
                    &format!(
                        "{} overlap here and reach {sum:.3} m together: stacked obstacles may reach at most {} m, as one may",
                        names.join(", "),
                        super::MAX_OBSTACLE_HEIGHT_M
                    ),
                ));
            }
        } else {
            match signed(i) {
                Some(s) => steps -= s,
                None => bumps -= h,
            }
            active.retain(|k| *k != i);
        }
    }
    Ok(())
}

/// Most surfaces one road holds, every section of every nested section file counted (each
/// is built in memory).
pub const MAX_SECTIONS: usize = 256;

/// What the surfaces of one road take together (sections nest, so a per-file bound is
/// not one on the road).
#[derive(Default)]
struct Budget {
    /// Surfaces so far.
    surfaces: usize,
    /// Bytes the ISO 8608 surfaces so far may hold.
    surface_bytes: f64,
}

fn surface(
    raw: RawSurface,
    path: &Path,
    depth: usize,
    budget: &mut Budget,
) -> Result<Surface, RoadError> {
    budget.surfaces += 1;
    if budget.surfaces > MAX_SECTIONS + 1 {
        return Err(invalid(
            path,
            "surface.sections",
            format!("more than {MAX_SECTIONS} surfaces"),
            &format!(
                "a road holds at most {MAX_SECTIONS} sections, those of nested section files counted (each is built in memory)"
            ),
        ));
    }
    Ok(match raw {
        RawSurface::Flat {} => Surface::Flat,
        RawSurface::Sine {
            amplitude_m,
            wavelength_m,
        } => {
            let amplitude_m = finite(path, "surface.amplitude_m", amplitude_m)?;
            let wavelength_m = positive(path, "surface.wavelength_m", wavelength_m)?;
            crate::input::check_range(
                path,
                "surface.amplitude_m",
                amplitude_m.abs(),
                0.0,
                1.0,
                "a road's undulation of up to 1 m amplitude (its magnitude); beyond it is terrain",
            )?;
            let slope = std::f64::consts::TAU * amplitude_m.abs() / wavelength_m;
            if slope > super::MAX_ROAD_SLOPE {
                return Err(invalid(
                    path,
                    "surface.amplitude_m",
                    amplitude_m,
                    &format!(
                        "with wavelength_m = {wavelength_m} its steepest flank is {slope:.3} m/m (2π·amplitude/wavelength): at most {} (45°) on a road",
                        super::MAX_ROAD_SLOPE
                    ),
                ));
            }
            Surface::Sine {
                amplitude_m,
                wavelength_m,
            }
        }
        RawSurface::Iso8608 {
            class,
            seed,
            length_m,
            band_min_cycles_per_m,
            band_max_cycles_per_m,
            lateral_period_m,
            track_width_m,
        } => {
            if let Some(b) = track_width_m {
                return Err(invalid(
                    path,
                    "surface.track_width_m",
                    b,
                    "no longer used: an ISO 8608 road is a 2-D surface whose lines at any \
                     lateral distance have the isotropic coherence; remove the key (or set \
                     lateral_period_m, the surface's period across the road)",
                ));
            }
            let period = crate::input::check_range(
                path,
                "surface.lateral_period_m",
                lateral_period_m,
                2.0,
                20.0,
                "period of the surface across the road; coherence is isotropic for \
                 separations below half of it, so it must exceed twice the widest track",
            )?;
            let lo = positive(path, "surface.band_min_cycles_per_m", band_min_cycles_per_m)?;
            let hi = positive(path, "surface.band_max_cycles_per_m", band_max_cycles_per_m)?;
            if hi <= lo {
                return Err(invalid(
                    path,
                    "surface.band_max_cycles_per_m",
                    hi,
                    "must exceed band_min_cycles_per_m",
                ));
            }
            if hi > 0.5 / Iso8608Surface::DX_M {
                return Err(invalid(
                    path,
                    "surface.band_max_cycles_per_m",
                    hi,
                    "above the 50 cycles/m Nyquist limit of the 1 cm grid",
                ));
            }
            let len = match length_m {
                Some(l) => Some(crate::input::check_range(
                    path,
                    "surface.length_m",
                    l,
                    0.01,
                    1.0e9,
                    "length after which the surface repeats (leave it out for a surface that \
                     never repeats)",
                )?),
                None => None,
            };
            let bytes = Iso8608Surface::cache_bytes(lo, period);
            budget.surface_bytes += bytes;
            let limit = crate::input::MAX_SURFACE_BYTES;
            if budget.surface_bytes > limit {
                let others = budget.surface_bytes - bytes;
                return Err(invalid(
                    path,
                    "surface.band_min_cycles_per_m",
                    lo,
                    &format!(
                        "with lateral_period_m = {period} m the surface's tiles ({:.0} m long, \
                         two periods of band_min_cycles_per_m) would hold up to {:.0} MB{}, above \
                         {:.0} MB: raise band_min_cycles_per_m or narrow lateral_period_m",
                        Iso8608Surface::tile_length_for(lo),
                        bytes / 1e6,
                        if others > 0.0 {
                            format!(
                                " (with the road's other ISO 8608 sections' {:.0} MB)",
                                others / 1e6
                            )
                        } else {
                            String::new()
                        },
                        limit / 1e6
                    ),
                ));
            }
            Surface::Iso8608(Box::new(Iso8608Surface::generate(
                class,
                seed,
                len,
                (lo, hi),
                period,
            )))
        }
        RawSurface::Csv {
            file,
            track_width_m,
        } => {
            let csv = path.parent().unwrap_or(Path::new(".")).join(file);
            Surface::Profile(load_csv_profile(
                &csv,
                positive(path, "surface.track_width_m", track_width_m)?,
            )?)
        }
        RawSurface::Crg { file, modifiers } => {
            let crg = path.parent().unwrap_or(Path::new(".")).join(file);
            Surface::Crg(std::sync::Arc::new(super::CrgRoad::load_with(
                &crg, modifiers,
            )?))
        }
        RawSurface::Sections { sections } => {
            if depth > 4 {
                return Err(invalid(
                    path,
                    "surface.sections",
                    depth,
                    "sections nested too deep (a file includes itself?)",
                ));
            }
            if sections.len() > MAX_SECTIONS {
                return Err(invalid(
                    path,
                    "surface.sections",
                    sections.len(),
                    &format!("at most {MAX_SECTIONS} sections (each is generated in memory)"),
                ));
            }
            if sections.is_empty() {
                return Err(invalid(
                    path,
                    "surface.sections",
                    "[]",
                    "needs at least one section",
                ));
            }
            let mut out = Vec::new();
            let mut last = f64::NEG_INFINITY;
            for (i, s) in sections.into_iter().enumerate() {
                let start = finite(path, &format!("surface.sections[{i}].start_m"), s.start_m)?;
                if start <= last {
                    return Err(invalid(
                        path,
                        &format!("surface.sections[{i}].start_m"),
                        start,
                        "sections must start in increasing order",
                    ));
                }
                last = start;
                let sub = path.parent().unwrap_or(Path::new(".")).join(&s.file);
                let text = crate::input::read_text(&sub)?;
                let raw: RawRoad = crate::input::parse_toml(&sub, &text)?;
                // One friction and one obstacle list per road: a section file that sets its
                // own would be silently ignored, so it is an error.
                if let Some(f) = raw.friction {
                    return Err(invalid(
                        &sub,
                        "friction",
                        f,
                        &format!(
                            "a section file (sections[{i}] of {}) cannot set its own friction: the road has one, set it in the top-level file",
                            path.display()
                        ),
                    ));
                }
                if !raw.obstacles.is_empty() {
                    return Err(invalid(
                        &sub,
                        "obstacles",
                        format!("{} obstacles", raw.obstacles.len()),
                        &format!(
                            "a section file (sections[{i}] of {}) cannot carry obstacles: list them, in road coordinates, in the top-level file",
                            path.display()
                        ),
                    ));
                }
                out.push((start, surface(raw.surface, &sub, depth + 1, budget)?));
            }
            Surface::Sections(out)
        }
    })
}

/// Load a two-track CSV profile with columns `x_m,z_left_m,z_right_m`.
pub fn load_csv_profile(path: &Path, track_width_m: f64) -> Result<TrackProfile, RoadError> {
    let text = crate::input::read_text(path)?;
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| RoadError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?
        .clone();
    let col = |want: &str| {
        headers
            .iter()
            .position(|h| h.trim() == want)
            .ok_or_else(|| RoadError::Parse {
                path: path.to_path_buf(),
                message: format!(
                    "missing column `{want}` (need x_m,z_left_m,z_right_m){}",
                    crate::input::header_note(headers.iter())
                ),
            })
    };
    let cols = [col("x_m")?, col("z_left_m")?, col("z_right_m")?];
    let mut p = TrackProfile {
        x_m: vec![],
        z_left_m: vec![],
        z_right_m: vec![],
        track_width_m,
    };
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| RoadError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut v = [0.0; 3];
        for (j, &c) in cols.iter().enumerate() {
            let s = rec.get(c).unwrap_or("").trim();
            v[j] = s
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    invalid(
                        path,
                        &format!("row {} `{}`", row + 2, headers[c].trim()),
                        format!("\"{s}\""),
                        &crate::input::not_a_number(s, "not a finite number"),
                    )
                })?;
        }
        if let Some(&last) = p.x_m.last()
            && v[0] <= last
        {
            return Err(invalid(
                path,
                &format!("row {} `x_m`", row + 2),
                v[0],
                "x_m must increase strictly",
            ));
        }
        for (j, z) in [(1, v[1]), (2, v[2])] {
            if z.abs() > super::MAX_ROAD_HEIGHT_M {
                return Err(invalid(
                    path,
                    &format!("row {} `{}`", row + 2, headers[cols[j]].trim()),
                    z,
                    &format!(
                        "a road height of magnitude at most {} m (check the unit: metres)",
                        super::MAX_ROAD_HEIGHT_M
                    ),
                ));
            }
        }
        p.x_m.push(v[0]);
        p.z_left_m.push(v[1]);
        p.z_right_m.push(v[2]);
    }
    if p.x_m.len() < 2 {
        return Err(RoadError::Parse {
            path: path.to_path_buf(),
            message: "a profile needs at least two rows".into(),
        });
    }
    Ok(p)
}
