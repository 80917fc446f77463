//! Vehicle description files (`vehicles/<name>/vehicle.toml`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::VehicleError;
use super::urdf::{UrdfJointKind, UrdfModel};
use crate::damper::DamperSpec;
use crate::input::InputError;
use crate::tire::TireParams;
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::prelude::Pose;

/// Corner identifiers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CornerId {
    /// Front left.
    Fl,
    /// Front right.
    Fr,
    /// Rear left.
    Rl,
    /// Rear right.
    Rr,
}

impl CornerId {
    /// The short name used in files and column names.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Fl => "fl",
            Self::Fr => "fr",
            Self::Rl => "rl",
            Self::Rr => "rr",
        }
    }

    /// Parse `fl`, `fr`, `rl`, `rr`.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "fl" => Self::Fl,
            "fr" => Self::Fr,
            "rl" => Self::Rl,
            "rr" => Self::Rr,
            _ => return None,
        })
    }

    /// Front axle?
    pub fn is_front(self) -> bool {
        matches!(self, Self::Fl | Self::Fr)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    sources: Vec<String>,
    urdf: String,
    chassis_link: String,
    driver_seat_m: [f64; 3],
    steering_ratio: f64,
    #[serde(default)]
    driven_wheels: Vec<String>,
    #[serde(default)]
    max_drive_torque_nm: f64,
    #[serde(default)]
    max_drive_power_kw: Option<f64>,
    #[serde(default)]
    max_brake_torque_nm: f64,
    #[serde(default = "half")]
    brake_front_share: f64,
    width_m: f64,
    #[serde(default)]
    length_m: Option<f64>,
    #[serde(default)]
    front_overhang_m: Option<f64>,
    #[serde(default)]
    anti_roll_bar_front_n_m: f64,
    #[serde(default)]
    anti_roll_bar_rear_n_m: f64,
    corners: BTreeMap<String, RawCorner>,
    #[serde(default)]
    suspension: Option<String>,
    #[serde(default)]
    kinematics: RawKinematics,
    #[serde(default)]
    load_cases: BTreeMap<String, RawLoadCase>,
    #[serde(default)]
    aero: Option<RawAero>,
}

/// `[aero]`: drag and axle lift ([`crate::aero`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAero {
    drag_coefficient: f64,
    frontal_area_m2: f64,
    #[serde(default)]
    lift_coefficient_front: f64,
    #[serde(default)]
    lift_coefficient_rear: f64,
    #[serde(default = "air_density")]
    air_density_kg_m3: f64,
}

fn air_density() -> f64 {
    crate::aero::AIR_DENSITY_20C_KG_M3
}

/// A load case: payload items (occupants, luggage) added to the chassis.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLoadCase {
    #[serde(default)]
    description: String,
    #[serde(default)]
    items: Vec<RawPayload>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPayload {
    name: String,
    mass_kg: f64,
    /// Centre of mass in the chassis link frame, m.
    cg_m: [f64; 3],
}

/// One payload item of a load case.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// What it is (driver, passenger, luggage).
    pub name: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the chassis link frame, m.
    pub cg_m: [f64; 3],
}

/// A named load case of a vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadCase {
    /// Name (`driver_only`, `two_adults`, `fully_laden`, …).
    pub name: String,
    /// What it represents.
    pub description: String,
    /// Payload added to the chassis (point masses; their inertia about the new CoM by the
    /// parallel-axis theorem).
    pub items: Vec<Payload>,
}

impl LoadCase {
    /// Total payload, kg.
    pub fn mass_kg(&self) -> f64 {
        self.items.iter().map(|i| i.mass_kg).sum()
    }
}

/// Suspension hardpoints per axle (left side, mirrored for the right), Chrono template
/// conventions: vehicle frame, ISO 8855, metres, the axle's points offset by `location_m`.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawKinematics {
    #[serde(default)]
    front: Option<RawAxleKinematics>,
    #[serde(default)]
    rear: Option<RawAxleKinematics>,
}

#[derive(Deserialize, Clone)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum RawAxleKinematics {
    Macpherson {
        #[serde(default)]
        location_m: [f64; 3],
        lca_front: [f64; 3],
        lca_rear: [f64; 3],
        lca_outer: [f64; 3],
        strut_top: [f64; 3],
        strut_lower: [f64; 3],
        tierod_inner: [f64; 3],
        tierod_outer: [f64; 3],
        wheel_center: [f64; 3],
    },
    DoubleWishbone {
        #[serde(default)]
        location_m: [f64; 3],
        lca_front: [f64; 3],
        lca_rear: [f64; 3],
        lca_outer: [f64; 3],
        uca_front: [f64; 3],
        uca_rear: [f64; 3],
        uca_outer: [f64; 3],
        tierod_inner: [f64; 3],
        tierod_outer: [f64; 3],
        wheel_center: [f64; 3],
        spring_chassis: [f64; 3],
        spring_arm: [f64; 3],
        damper_chassis: [f64; 3],
        damper_arm: [f64; 3],
    },
}

/// One axle's suspension geometry (left side; the right is its mirror image).
#[derive(Debug, Clone, PartialEq)]
pub enum SuspensionGeometry {
    /// MacPherson strut.
    MacPherson(crate::kinematics::MacPherson),
    /// Double wishbone (spring and damper on the lower arm).
    DoubleWishbone(crate::kinematics::DoubleWishbone),
}

impl SuspensionGeometry {
    /// The linkage of the left or the right corner.
    pub fn linkage(&self, left: bool) -> crate::kinematics::Linkage {
        match self {
            Self::MacPherson(m) => m.linkage(left),
            Self::DoubleWishbone(d) => d.linkage(left),
        }
    }

    /// Template name.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::MacPherson(_) => "macpherson",
            Self::DoubleWishbone(_) => "double_wishbone",
        }
    }
}

fn axle_geometry(
    path: &Path,
    axle: &str,
    raw: &RawAxleKinematics,
) -> Result<SuspensionGeometry, VehicleError> {
    use crate::kinematics::{DoubleWishbone, MacPherson, P3};
    let at = |loc: &[f64; 3]| {
        let loc = *loc;
        move |p: &[f64; 3]| P3::new(p[0] + loc[0], p[1] + loc[1], p[2] + loc[2])
    };
    let g = match raw {
        RawAxleKinematics::Macpherson {
            location_m,
            lca_front,
            lca_rear,
            lca_outer,
            strut_top,
            strut_lower,
            tierod_inner,
            tierod_outer,
            wheel_center,
        } => {
            let p = at(location_m);
            SuspensionGeometry::MacPherson(MacPherson {
                lca_front: p(lca_front),
                lca_rear: p(lca_rear),
                lca_outer: p(lca_outer),
                strut_top: p(strut_top),
                strut_lower: p(strut_lower),
                tierod_inner: p(tierod_inner),
                tierod_outer: p(tierod_outer),
                wheel_center: p(wheel_center),
            })
        }
        RawAxleKinematics::DoubleWishbone {
            location_m,
            lca_front,
            lca_rear,
            lca_outer,
            uca_front,
            uca_rear,
            uca_outer,
            tierod_inner,
            tierod_outer,
            wheel_center,
            spring_chassis,
            spring_arm,
            damper_chassis,
            damper_arm,
        } => {
            let p = at(location_m);
            SuspensionGeometry::DoubleWishbone(DoubleWishbone {
                lca_front: p(lca_front),
                lca_rear: p(lca_rear),
                lca_outer: p(lca_outer),
                uca_front: p(uca_front),
                uca_rear: p(uca_rear),
                uca_outer: p(uca_outer),
                tierod_inner: p(tierod_inner),
                tierod_outer: p(tierod_outer),
                wheel_center: p(wheel_center),
                spring: (p(spring_chassis), p(spring_arm)),
                damper: (p(damper_chassis), p(damper_arm)),
            })
        }
    };
    // The left side's wheel centre must be on the left, and the linkage must move: solve
    // it 10 mm either side of design.
    let l = g.linkage(true);
    let bad = |value: String, reason: &str| {
        VehicleError::Input(InputError::BadElement {
            path: path.to_path_buf(),
            element: format!("kinematics.{axle}"),
            value,
            reason: reason.to_string(),
        })
    };
    if l.wheel_center.y <= 0.0 {
        return Err(bad(
            format!("wheel_center y = {}", l.wheel_center.y),
            "hardpoints are given for the left side (y > 0, ISO 8855) and mirrored for the right",
        ));
    }
    for s in [-0.01, 0.01] {
        l.solve(s, &crate::kinematics::CarrierPose::default())
            .map_err(|e| bad(format!("{} hardpoints", g.kind()), &e.to_string()))?;
    }
    Ok(g)
}

/// A corner's travel table to `reach_m` either side of design, or as far as the linkage
/// reaches (in 10 mm steps down to 20 mm; beyond the table the end motion ratios carry
/// the lengths on).
fn travel_table(
    l: &crate::kinematics::Linkage,
    reach_m: f64,
    radius_m: f64,
) -> Result<crate::kinematics::TravelTable, String> {
    let mut reach = reach_m.clamp(0.02, 0.3);
    loop {
        match crate::kinematics::TravelTable::build(l, reach, 1e-3, radius_m) {
            Ok(t) => return Ok(t),
            Err(e) if reach <= 0.02 => {
                return Err(format!(
                    "the linkage does not solve 20 mm either side of design: {e}"
                ));
            }
            Err(_) => reach = (reach - 0.01).max(0.02),
        }
    }
}

fn half() -> f64 {
    0.5
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCorner {
    suspension_joint: String,
    #[serde(default)]
    steering_joint: Option<String>,
    #[serde(default)]
    wheel_joint: Option<String>,
    #[serde(default)]
    motion_ratio: Option<f64>,
    spring_rate_n_m: f64,
    spring_preload_n: f64,
    bump_stop_clearance_m: f64,
    bump_stop_travel_m: f64,
    rebound_stop_clearance_m: f64,
    rebound_stop_travel_m: f64,
    damper: String,
    piston_offset_from_groove_center_mm: f64,
    tire: String,
}

/// One corner, validated.
#[derive(Debug, Clone)]
pub struct CornerConfig {
    /// Which corner.
    pub id: CornerId,
    /// Prismatic suspension joint (child: the wheel carrier).
    pub suspension_joint: String,
    /// Revolute steering joint, if steered.
    pub steering_joint: Option<String>,
    /// Wheel spin joint (continuous/revolute), if the wheel spins.
    pub wheel_joint: Option<String>,
    /// Damper travel per unit wheel travel (at design, for a corner that follows its
    /// linkage).
    pub motion_ratio: f64,
    /// Spring travel per unit wheel travel (at design, for a corner that follows its
    /// linkage; the damper's for a slider corner).
    pub spring_motion_ratio: f64,
    /// The corner's linkage (vehicle frame), when the simulation follows it.
    pub linkage: Option<crate::kinematics::Linkage>,
    /// The linkage tabulated over the corner's travel (to the stops and 30 mm beyond,
    /// or as far as the linkage reaches), when the simulation follows it.
    pub travel_table: Option<crate::kinematics::TravelTable>,
    /// Spring rate at the spring, N/m.
    pub spring_rate_n_m: f64,
    /// Spring force at the design position (joint zero), N.
    pub spring_preload_n: f64,
    /// The jounce bumper and the rebound stop, in wheel travel (progressive elastomer
    /// curves, [`super::stops`]).
    pub stops: super::stops::Stops,
    /// Damper.
    pub damper: DamperSpec,
    /// Damper piston position relative to the groove centre at the design position, m.
    pub piston_offset_m: f64,
    /// Tyre parameters.
    pub tire: TireParams,
    /// Tyre file.
    pub tire_path: PathBuf,
}

/// A vehicle description, validated against its URDF.
#[derive(Debug, Clone)]
pub struct VehicleConfig {
    /// Source file.
    pub path: PathBuf,
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Where the values come from.
    pub sources: Vec<String>,
    /// The URDF model.
    pub urdf: UrdfModel,
    /// Chassis link.
    pub chassis_link: String,
    /// Driver seat point in the chassis frame, m.
    pub driver_seat_m: [f64; 3],
    /// Steering-wheel angle per road-wheel angle.
    pub steering_ratio: f64,
    /// Driven corners.
    pub driven: Vec<CornerId>,
    /// Largest total drive torque, N·m.
    pub max_drive_torque_nm: f64,
    /// Largest total drive power at the wheels, W (`max_drive_power_kw`), if given: above
    /// the speed where `max_drive_torque_nm` reaches it, the drive torque falls as P/ω (an
    /// engine's power limit through its gears); without it the torque limit holds at any
    /// speed.
    pub max_drive_power_w: Option<f64>,
    /// Largest total brake torque, N·m.
    pub max_brake_torque_nm: f64,
    /// Front share of brake torque.
    pub brake_front_share: f64,
    /// Overall width, m (for the ISO 3888 lanes).
    pub width_m: f64,
    /// Overall length, m, if given (the footprint for coned courses).
    pub length_m: Option<f64>,
    /// Front overhang (front axle to the front end), m, if given.
    pub front_overhang_m: Option<f64>,
    /// Front anti-roll bar as a wheel rate per unit left–right travel difference, N/m.
    pub anti_roll_bar_front_n_m: f64,
    /// Rear anti-roll bar, N/m.
    pub anti_roll_bar_rear_n_m: f64,
    /// Suspension hardpoints of the front axle, if given.
    pub kinematics_front: Option<SuspensionGeometry>,
    /// Suspension hardpoints of the rear axle, if given.
    pub kinematics_rear: Option<SuspensionGeometry>,
    /// `true` when the simulation follows the hardpoints (key `suspension = "kinematic"`,
    /// the default when hardpoints are given), `false` for vertical sliders.
    pub kinematic_suspension: bool,
    /// Where the hardpoint frame's origin is in the chassis link frame, m (found by
    /// matching the hardpoints' wheel centres to the URDF's).
    pub kinematics_origin_m: [f64; 3],

    /// Corners in fl, fr, rl, rr order.
    pub corners: Vec<CornerConfig>,
    /// Load cases the file defines, by name.
    pub load_cases: Vec<LoadCase>,
    /// The load case applied to this configuration, if any.
    pub applied_load_case: Option<String>,
    /// Aerodynamic drag and lift (`[aero]`), if given: none without it.
    pub aero: Option<crate::aero::Aero>,
}

impl CornerConfig {
    /// Damper compression from design at wheel travel `s_m` (bump +), m: the damper's
    /// length change from the linkage's table, or the motion ratio times the travel for a
    /// slider corner (the same as the simulation's suspension stage).
    pub fn damper_compression_m(&self, s_m: f64) -> f64 {
        match &self.travel_table {
            Some(t) => t.design().damper_length_m - t.at(s_m).damper_length_m,
            None => self.motion_ratio * s_m,
        }
    }

    /// The piston position of `damper` (its own frame) at wheel travel `s_m`, m: at design
    /// the groove centre (or 0 for a damper without grooves) plus the corner's piston
    /// offset, less the damper's compression.
    pub fn piston_position_m(&self, damper: &dyn crate::damper::Damper, s_m: f64) -> f64 {
        let center = damper
            .bypass_span_m()
            .map_or(0.0, |(lo, hi)| 0.5 * (lo + hi));
        center + self.piston_offset_m - self.damper_compression_m(s_m)
    }
}

impl VehicleConfig {
    /// Check that each corner's stops hold `dampers` (in corner order) inside their
    /// strokes: where the jounce bumper and the rebound stop are solid, a damper that knows
    /// its travel must still be inside it (metal-to-metal end stops are not modelled: the
    /// elastomer stops are what end the wheel's travel). The error names the corner's keys
    /// and says how far the damper would pass its end.
    pub fn check_stroke(
        &self,
        dampers: &[std::sync::Arc<dyn crate::damper::Damper>],
    ) -> Result<(), VehicleError> {
        for (c, d) in self.corners.iter().zip(dampers) {
            let Some((lo, hi)) = d.travel_range_m() else {
                continue;
            };
            let x0 = c.piston_position_m(d.as_ref(), 0.0);
            let (s_bump, s_reb) = (c.stops.bump.solid_m(), c.stops.rebound.solid_m());
            let (x_bump, x_reb) = (
                c.piston_position_m(d.as_ref(), s_bump),
                c.piston_position_m(d.as_ref(), -s_reb),
            );
            let id = c.id.as_str();
            let fail = |keys: &str, s: f64, x: f64, end: &str, past: f64| {
                VehicleError::Input(InputError::Invalid {
                    path: self.path.clone(),
                    key: format!("corners.{id}.{keys}"),
                    value: format!("{:.1} mm", s * 1e3),
                    reason: format!(
                        "the stop is solid at {:.1} mm of wheel travel, where damper `{}` (piston at {:.1} mm at design, stroke {:.1} to {:.1} mm) would be at {:.1} mm, {:.1} mm past its {end} end: the stop must end the wheel's travel inside the damper's stroke (shorten the clearance or the travel, or move piston_offset_from_groove_center_mm)",
                        s * 1e3,
                        d.name(),
                        x0 * 1e3,
                        lo * 1e3,
                        hi * 1e3,
                        x * 1e3,
                        past * 1e3
                    ),
                })
            };
            if x_bump < lo {
                return Err(fail(
                    "bump_stop_clearance_m + bump_stop_travel_m",
                    s_bump,
                    x_bump,
                    "compressed",
                    lo - x_bump,
                ));
            }
            if x_reb > hi {
                return Err(fail(
                    "rebound_stop_clearance_m + rebound_stop_travel_m",
                    -s_reb,
                    x_reb,
                    "extended",
                    x_reb - hi,
                ));
            }
        }
        Ok(())
    }

    /// Load `vehicle.toml` and its URDF, dampers and tyres.
    pub fn load(path: &Path) -> Result<Self, VehicleError> {
        Self::parse(&crate::input::read_text(path)?, path)
    }

    /// [`VehicleConfig::load`] from the text of a `vehicle.toml` (e.g. one with a sweep's
    /// overrides applied); `path` names it in errors and anchors its relative files.
    pub fn parse(text: &str, path: &Path) -> Result<Self, VehicleError> {
        let raw: RawVehicle = crate::input::parse_toml(path, text)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let bad = |element: &str, value: String, reason: &str| {
            VehicleError::Input(InputError::BadElement {
                path: path.to_path_buf(),
                element: element.to_string(),
                value,
                reason: reason.to_string(),
            })
        };
        let pos = |element: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(element, v.to_string(), "must be a positive number"))
            }
        };
        let nonneg = |element: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(bad(element, v.to_string(), "must not be negative"))
            }
        };
        let urdf = UrdfModel::load(&dir.join(&raw.urdf))?;
        if !urdf.links.contains_key(&raw.chassis_link) {
            return Err(bad(
                "chassis_link",
                format!("\"{}\"", raw.chassis_link),
                "names a link that is not in the URDF",
            ));
        }
        if raw.corners.is_empty() {
            return Err(bad(
                "corners",
                "{}".into(),
                "a vehicle needs at least one corner",
            ));
        }
        let joint_kind =
            |element: &str, name: &str, want: &[UrdfJointKind]| -> Result<(), VehicleError> {
                match urdf.joints.iter().find(|j| j.name == name) {
                    None => Err(bad(
                        element,
                        format!("\"{name}\""),
                        "names a joint that is not in the URDF",
                    )),
                    Some(j) if !want.contains(&j.kind) => Err(bad(
                        element,
                        format!("\"{name}\""),
                        &format!("is a {:?} joint; expected {:?}", j.kind, want),
                    )),
                    Some(_) => Ok(()),
                }
            };
        let kinematics_front = raw
            .kinematics
            .front
            .as_ref()
            .map(|k| axle_geometry(path, "front", k))
            .transpose()?;
        let kinematics_rear = raw
            .kinematics
            .rear
            .as_ref()
            .map(|k| axle_geometry(path, "rear", k))
            .transpose()?;
        let has_hardpoints = kinematics_front.is_some() || kinematics_rear.is_some();
        let kinematic_suspension = match raw.suspension.as_deref() {
            None => has_hardpoints,
            Some("kinematic") if has_hardpoints => true,
            Some("kinematic") => {
                return Err(bad(
                    "suspension",
                    "\"kinematic\"".into(),
                    "needs hardpoints: a [kinematics.front] or [kinematics.rear] table",
                ));
            }
            Some("slider") => false,
            Some(other) => {
                return Err(bad(
                    "suspension",
                    format!("\"{other}\""),
                    "is \"kinematic\" (each corner follows its hardpoints) or \"slider\" (vertical sliders with constant motion ratios)",
                ));
            }
        };
        let mut corners = Vec::new();
        // (corner index, travel table reach, key) of the corners with a linkage.
        let mut pending: Vec<(usize, f64, String)> = Vec::new();
        for (id, c) in &raw.corners {
            let cid = CornerId::parse(id).ok_or_else(|| {
                bad(
                    &format!("corners.{id}"),
                    id.clone(),
                    "corner ids are fl, fr, rl, rr",
                )
            })?;
            let k = |name: &str| format!("corners.{id}.{name}");
            joint_kind(
                &k("suspension_joint"),
                &c.suspension_joint,
                &[UrdfJointKind::Prismatic],
            )?;
            if let Some(s) = &c.steering_joint {
                joint_kind(&k("steering_joint"), s, &[UrdfJointKind::Revolute])?;
            }
            if let Some(w) = &c.wheel_joint {
                joint_kind(
                    &k("wheel_joint"),
                    w,
                    &[UrdfJointKind::Continuous, UrdfJointKind::Revolute],
                )?;
            }
            let geometry = if cid.is_front() {
                kinematics_front.as_ref()
            } else {
                kinematics_rear.as_ref()
            }
            .filter(|_| kinematic_suspension);
            let tire_path = dir.join(&c.tire);
            let tire = TireParams::load(&tire_path)?;
            let (mr, spring_mr, linkage) = match (geometry, c.motion_ratio) {
                (Some(g), Some(v)) => {
                    return Err(bad(
                        &k("motion_ratio"),
                        v.to_string(),
                        &format!(
                            "the {} hardpoints give this corner's motion ratios (spring and damper lines from their mount points); remove the key, or set suspension = \"slider\"",
                            g.kind()
                        ),
                    ));
                }
                (Some(g), None) => {
                    let l = g.linkage(matches!(cid, CornerId::Fl | CornerId::Rl));
                    let (st, _) = l
                        .state(
                            0.0,
                            tire.unloaded_radius_m,
                            &crate::kinematics::CarrierPose::default(),
                        )
                        .map_err(|e| bad(&k("kinematics"), "design".into(), &e.to_string()))?;
                    for (what, v) in [
                        ("damper", st.damper_motion_ratio),
                        ("spring", st.spring_motion_ratio),
                    ] {
                        if !(0.2..=2.0).contains(&v) {
                            return Err(bad(
                                &k("kinematics"),
                                format!("{what} motion ratio {v:.3} at design"),
                                "the hardpoints must give a motion ratio in [0.2, 2] (road-vehicle suspensions)",
                            ));
                        }
                    }
                    (st.damper_motion_ratio, st.spring_motion_ratio, Some(l))
                }
                (None, None) => {
                    return Err(bad(
                        &k("motion_ratio"),
                        "(missing)".into(),
                        "a slider corner needs its motion ratio (or give the axle's hardpoints)",
                    ));
                }
                (None, Some(v)) => {
                    let mr = pos(&k("motion_ratio"), v)?;
                    if mr > 2.0 {
                        return Err(bad(
                            &k("motion_ratio"),
                            mr.to_string(),
                            "a motion ratio above 2 is not a road-vehicle suspension",
                        ));
                    }
                    (mr, mr, None)
                }
            };
            let damper: DamperSpec = match c.damper.parse::<DamperSpec>() {
                Ok(s) => s.relative_to(dir),
                Err(e) => {
                    return Err(bad(
                        &k("damper"),
                        format!("\"{}\"", c.damper),
                        &e.to_string(),
                    ));
                }
            };
            let offset = c.piston_offset_from_groove_center_mm;
            if !offset.is_finite() {
                return Err(bad(
                    &k("piston_offset_from_groove_center_mm"),
                    offset.to_string(),
                    "must be finite",
                ));
            }
            corners.push(CornerConfig {
                id: cid,
                suspension_joint: c.suspension_joint.clone(),
                steering_joint: c.steering_joint.clone(),
                wheel_joint: c.wheel_joint.clone(),
                motion_ratio: mr,
                spring_motion_ratio: spring_mr,
                // Built below, the corners' tables in parallel.
                travel_table: None,
                linkage,
                spring_rate_n_m: pos(&k("spring_rate_n_m"), c.spring_rate_n_m)?,
                spring_preload_n: nonneg(&k("spring_preload_n"), c.spring_preload_n)?,
                stops: super::stops::Stops {
                    bump: super::stops::Stop {
                        clearance_m: c.bump_stop_clearance_m,
                        travel_m: c.bump_stop_travel_m,
                    },
                    rebound: super::stops::Stop {
                        clearance_m: c.rebound_stop_clearance_m,
                        travel_m: c.rebound_stop_travel_m,
                    },
                },
                damper,
                piston_offset_m: offset * 1e-3,
                tire,
                tire_path,
            });
            if corners.last().is_some_and(|c| c.linkage.is_some()) {
                pending.push((
                    corners.len() - 1,
                    (c.bump_stop_clearance_m + c.bump_stop_travel_m)
                        .max(c.rebound_stop_clearance_m + c.rebound_stop_travel_m)
                        + 0.03,
                    k("kinematics"),
                ));
            }
        }
        // Each corner's travel table (Newton solves of its linkage, the bulk of loading a
        // vehicle) on a thread of its own.
        let built: Vec<_> = std::thread::scope(|scope| {
            let jobs: Vec<_> = pending
                .iter()
                .map(|(i, reach, _)| {
                    let c = &corners[*i];
                    scope.spawn(move || match &c.linkage {
                        Some(l) => travel_table(l, *reach, c.tire.unloaded_radius_m),
                        None => Err("no linkage".into()),
                    })
                })
                .collect();
            jobs.into_iter()
                .map(|j| j.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        });
        for ((i, _, key), t) in pending.iter().zip(built) {
            corners[*i].travel_table = Some(t.map_err(|e| bad(key, "travel".into(), &e))?);
        }
        corners.sort_by_key(|c| c.id);
        let mut driven = Vec::new();
        for w in &raw.driven_wheels {
            let id = CornerId::parse(w).filter(|id| {
                corners
                    .iter()
                    .any(|c| c.id == *id && c.wheel_joint.is_some())
            });
            driven.push(id.ok_or_else(|| {
                bad(
                    "driven_wheels",
                    format!("\"{w}\""),
                    "must name a corner with a wheel_joint",
                )
            })?);
        }
        let share = raw.brake_front_share;
        if !(0.0..=1.0).contains(&share) {
            return Err(bad(
                "brake_front_share",
                share.to_string(),
                "must lie in [0, 1]",
            ));
        }
        if raw.driver_seat_m.iter().any(|v| !v.is_finite()) {
            return Err(bad(
                "driver_seat_m",
                format!("{:?}", raw.driver_seat_m),
                "must be finite",
            ));
        }
        if let Some(w) = driven
            .iter()
            .enumerate()
            .find(|(i, w)| driven[..*i].contains(w))
            .map(|(_, w)| *w)
        {
            return Err(bad(
                "driven_wheels",
                format!("\"{}\"", w.as_str()),
                "is listed twice (each driven wheel gets its share of the torque once)",
            ));
        }
        let range = |key: &str, v: f64, lo: f64, hi: f64, why: &str| {
            crate::input::check_range(path, key, v, lo, hi, why).map_err(VehicleError::Input)
        };
        for (i, v) in raw.driver_seat_m.iter().enumerate() {
            range(
                &format!("driver_seat_m[{i}]"),
                *v,
                -5.0,
                5.0,
                "a seat within 5 m of the chassis origin",
            )?;
        }
        range(
            "steering_ratio",
            raw.steering_ratio,
            5.0,
            30.0,
            "racing cars about 10, passenger cars 12 to 20, trucks up to about 28",
        )?;
        range(
            "width_m",
            raw.width_m,
            0.5,
            3.0,
            "road vehicles are 0.5 to 3 m wide",
        )?;
        match (raw.length_m, raw.front_overhang_m) {
            (Some(l), Some(o)) => {
                range(
                    "length_m",
                    l,
                    0.5,
                    25.0,
                    "road vehicles are 0.5 to 25 m long",
                )?;
                range(
                    "front_overhang_m",
                    o,
                    0.0,
                    l,
                    "the front overhang is part of the overall length",
                )?;
            }
            (None, None) => {}
            (l, _) => {
                let (key, given) = if l.is_some() {
                    ("front_overhang_m", "length_m")
                } else {
                    ("length_m", "front_overhang_m")
                };
                return Err(bad(
                    key,
                    "missing".into(),
                    &format!("{given} is given: the footprint needs both or neither"),
                ));
            }
        }
        range(
            "max_drive_torque_nm",
            raw.max_drive_torque_nm,
            0.0,
            5e4,
            "total wheel torque of road vehicles",
        )?;
        range(
            "max_brake_torque_nm",
            raw.max_brake_torque_nm,
            0.0,
            5e4,
            "total brake torque of road vehicles",
        )?;
        range(
            "anti_roll_bar_front_n_m",
            raw.anti_roll_bar_front_n_m,
            0.0,
            2e5,
            "anti-roll bar rate at the wheels",
        )?;
        range(
            "anti_roll_bar_rear_n_m",
            raw.anti_roll_bar_rear_n_m,
            0.0,
            2e5,
            "anti-roll bar rate at the wheels",
        )?;
        for (id, c) in &raw.corners {
            let k = |name: &str| format!("corners.{id}.{name}");
            range(
                &k("spring_rate_n_m"),
                c.spring_rate_n_m,
                1e3,
                1e6,
                "coil springs of road vehicles",
            )?;
            if let Some(v) = c.motion_ratio {
                range(
                    &k("motion_ratio"),
                    v,
                    0.2,
                    2.0,
                    "damper and spring travel per wheel travel of road-vehicle suspensions",
                )?;
            }
            range(
                &k("spring_preload_n"),
                c.spring_preload_n,
                0.0,
                1e5,
                "spring preload",
            )?;
            range(
                &k("bump_stop_clearance_m"),
                c.bump_stop_clearance_m,
                0.005,
                0.3,
                "wheel travel to the bump stop",
            )?;
            range(
                &k("rebound_stop_clearance_m"),
                c.rebound_stop_clearance_m,
                0.005,
                0.3,
                "wheel travel to the rebound stop",
            )?;
            range(
                &k("bump_stop_travel_m"),
                c.bump_stop_travel_m,
                0.005,
                0.15,
                "wheel travel from the jounce bumper's first contact to solid",
            )?;
            range(
                &k("rebound_stop_travel_m"),
                c.rebound_stop_travel_m,
                0.003,
                0.15,
                "wheel travel from the rebound stop's first contact to solid",
            )?;
            range(
                &k("piston_offset_from_groove_center_mm"),
                c.piston_offset_from_groove_center_mm,
                -100.0,
                100.0,
                "a design piston position within 100 mm of the groove centre",
            )?;
        }
        let aero = match &raw.aero {
            None => None,
            Some(a) => Some(crate::aero::Aero {
                drag_coefficient: range(
                    "aero.drag_coefficient",
                    a.drag_coefficient,
                    0.1,
                    1.5,
                    "road vehicles: streamlined cars about 0.2, passenger cars 0.25 to 0.4, trucks and open-wheel racing cars up to about 1.2",
                )?,
                frontal_area_m2: range(
                    "aero.frontal_area_m2",
                    a.frontal_area_m2,
                    0.3,
                    12.0,
                    "frontal areas of road vehicles: motorcycles about 0.5 m², cars 1.8 to 3, trucks up to about 10",
                )?,
                lift_coefficient_front: range(
                    "aero.lift_coefficient_front",
                    a.lift_coefficient_front,
                    -3.0,
                    1.0,
                    "axle lift coefficients: passenger cars about -0.1 to 0.3, racing cars' downforce to about -3",
                )?,
                lift_coefficient_rear: range(
                    "aero.lift_coefficient_rear",
                    a.lift_coefficient_rear,
                    -3.0,
                    1.0,
                    "axle lift coefficients: passenger cars about -0.1 to 0.3, racing cars' downforce to about -3",
                )?,
                air_density_kg_m3: range(
                    "aero.air_density_kg_m3",
                    a.air_density_kg_m3,
                    0.5,
                    1.6,
                    "air from about 5 km altitude (0.7) to -40 °C at sea level (1.5); 1.204 at 20 °C",
                )?,
            }),
        };
        let mut load_cases = Vec::new();
        for (name, lc) in &raw.load_cases {
            let mut items = Vec::new();
            for (i, it) in lc.items.iter().enumerate() {
                let k = |f: &str| format!("load_cases.{name}.items[{i}].{f}");
                let m = crate::input::check_range(
                    path,
                    &k("mass_kg"),
                    it.mass_kg,
                    0.0,
                    5000.0,
                    "a payload item (occupant, luggage) of a road vehicle",
                )?;
                for (axis, v) in ["x", "y", "z"].iter().zip(it.cg_m) {
                    crate::input::check_range(
                        path,
                        &format!("{}[{axis}]", k("cg_m")),
                        v,
                        -10.0,
                        10.0,
                        "a position on the vehicle, chassis frame, within 10 m of its origin",
                    )?;
                }
                items.push(Payload {
                    name: it.name.clone(),
                    mass_kg: m,
                    cg_m: it.cg_m,
                });
            }
            load_cases.push(LoadCase {
                name: name.clone(),
                description: lc.description.clone(),
                items,
            });
        }
        let mut cfg = Self {
            load_cases,
            applied_load_case: None,
            aero,
            path: path.to_path_buf(),
            name: raw.name,
            description: raw.description,
            sources: raw.sources,
            chassis_link: raw.chassis_link,
            driver_seat_m: raw.driver_seat_m,
            steering_ratio: pos("steering_ratio", raw.steering_ratio)?,
            driven,
            max_drive_torque_nm: nonneg("max_drive_torque_nm", raw.max_drive_torque_nm)?,
            max_drive_power_w: match raw.max_drive_power_kw {
                Some(p) => Some(
                    crate::input::check_range(
                        path,
                        "max_drive_power_kw",
                        p,
                        1.0,
                        2000.0,
                        "power at the wheels of road vehicles, kW",
                    )? * 1e3,
                ),
                None => None,
            },
            max_brake_torque_nm: nonneg("max_brake_torque_nm", raw.max_brake_torque_nm)?,
            brake_front_share: share,
            width_m: pos("width_m", raw.width_m)?,
            length_m: raw.length_m,
            front_overhang_m: raw.front_overhang_m,
            anti_roll_bar_front_n_m: nonneg(
                "anti_roll_bar_front_n_m",
                raw.anti_roll_bar_front_n_m,
            )?,
            anti_roll_bar_rear_n_m: nonneg("anti_roll_bar_rear_n_m", raw.anti_roll_bar_rear_n_m)?,
            corners,
            urdf,
            kinematics_front,
            kinematics_rear,
            kinematic_suspension,
            kinematics_origin_m: [0.0; 3],
        };
        cfg.check_structure()?;
        cfg.kinematics_origin_m = cfg.hardpoint_origin()?;
        cfg.check_joint_limits()?;
        cfg.check_joint_axes()?;
        cfg.check_static_loads()?;
        Ok(cfg)
    }

    /// The static state a run would start from must be possible (hand statics of the rigid
    /// vehicle on level ground, before anything is built): the centre of mass inside the
    /// wheelbase and the track (else the vehicle tips over at rest, and a run reports a
    /// "rollover" at its first step), and each corner's static load between 5 % and twice
    /// its tyre's nominal load (below, the tyre model is outside its data and the wheel
    /// barely touches the road: a 5 kg sedan; above, beyond what the tyre data cover (MF
    /// and TMeasy curves are given up to about 2 Fz0): a 5 t quarter car on a 4 kN tyre).
    fn check_static_loads(&self) -> Result<(), VehicleError> {
        let zero = self.urdf.zero_poses(Pose::identity());
        let to_chassis = zero[&self.chassis_link].inverse();
        let moving: Vec<(&String, &super::urdf::UrdfLink)> = self
            .urdf
            .links
            .iter()
            .filter(|(n, _)| !self.is_guided() || **n != self.urdf.root)
            .collect();
        let m: f64 = moving.iter().map(|(_, l)| l.mass_kg).sum();
        let com = moving
            .iter()
            .map(|(n, l)| (to_chassis * zero[*n]).transform_point(l.com_m) * l.mass_kg)
            .sum::<DVec3>()
            / m.max(1e-9);
        let case = self
            .applied_load_case
            .as_ref()
            .map(|c| format!(" with load case `{c}`"))
            .unwrap_or_default();
        let bad = |key: String, value: String, reason: String| {
            VehicleError::Input(InputError::Invalid {
                path: self.path.clone(),
                key,
                value,
                reason,
            })
        };
        let pos: Vec<DVec3> = self
            .corners
            .iter()
            .map(|c| (to_chassis * zero[self.carrier_link(c)]).translation)
            .collect();
        let weight = m * 9.81;
        let mut loads = vec![weight / self.corners.len() as f64; self.corners.len()];
        let axle = |front: bool| -> Vec<usize> {
            (0..self.corners.len())
                .filter(|i| self.corners[*i].id.is_front() == front)
                .collect()
        };
        let (fr, rr) = (axle(true), axle(false));
        if !self.is_guided() && !fr.is_empty() && !rr.is_empty() {
            let mean_x = |ix: &[usize]| ix.iter().map(|i| pos[*i].x).sum::<f64>() / ix.len() as f64;
            let (xf, xr) = (mean_x(&fr), mean_x(&rr));
            let a = (com.x - xf.min(xr)) / (xf - xr).abs().max(1e-9);
            let front_share = if xf >= xr { a } else { 1.0 - a };
            if !(0.0..=1.0).contains(&front_share) {
                return Err(bad(
                    "centre of mass".into(),
                    format!("x = {:.3} m (chassis frame)", com.x),
                    format!(
                        "the vehicle's centre of mass{case} lies {} the wheelbase (front axle at x = {xf:.3} m, rear at {xr:.3} m): it would tip onto its {} at rest; check the load case's cg_m and the URDF's masses",
                        if front_share > 1.0 {
                            "ahead of"
                        } else {
                            "behind"
                        },
                        if front_share > 1.0 { "nose" } else { "tail" }
                    ),
                ));
            }
            for (ix, share) in [(&fr, front_share), (&rr, 1.0 - front_share)] {
                let axle_n = weight * share;
                match ix.as_slice() {
                    [i] => loads[*i] = axle_n,
                    [i, j] => {
                        let (yi, yj) = (pos[*i].y, pos[*j].y);
                        let b = (com.y - yj) / (yi - yj);
                        if !(0.0..=1.0).contains(&b) {
                            return Err(bad(
                                "centre of mass".into(),
                                format!("y = {:.3} m (chassis frame)", com.y),
                                format!(
                                    "the vehicle's centre of mass{case} lies outside the track (wheels at y = {yi:.3} and {yj:.3} m): it would tip onto its side at rest; check the load case's cg_m and the URDF's masses"
                                ),
                            ));
                        }
                        loads[*i] = axle_n * b;
                        loads[*j] = axle_n * (1.0 - b);
                    }
                    _ => {
                        let n = ix.len() as f64;
                        for i in ix.iter() {
                            loads[*i] = axle_n / n;
                        }
                    }
                }
            }
        }
        for (c, w) in self.corners.iter().zip(&loads) {
            let fz0 = c.tire.nominal_load_n;
            if *w < 0.05 * fz0 || *w > 2.0 * fz0 {
                return Err(bad(
                    format!("corners.{}.tire", c.id.as_str()),
                    format!("{w:.0} N static load"),
                    format!(
                        "the vehicle{case} ({m:.1} kg) puts {w:.0} N on this corner's tyre ({}), whose nominal load is {fz0:.0} N: a tyre at rest carries 5 % to 200 % of it (beyond, the tyre data do not reach{}); check the masses (kg) or choose a tyre for this load",
                        c.tire_path.display(),
                        if *w < 0.05 * fz0 {
                            " and the wheel barely touches the road"
                        } else {
                            " and the tyre is crushed"
                        }
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Each corner's joints against the corner's geometry, in the chassis frame (ISO 8855:
    /// x forward, y left, z up): a slider's suspension axis within 30° of vertical and
    /// pointing up (its travel is the wheel's bump travel); a corner that follows its
    /// hardpoints slides along their design wheel path instead, and its URDF axis must
    /// agree with that path within 30°; a steering axis (kingpin) within 30° of vertical;
    /// a wheel's spin axle within 30° of the lateral axis. A revolute wheel joint is
    /// refused: the wheel spins without limit in this model, so its limits would be lost.
    fn check_joint_axes(&self) -> Result<(), VehicleError> {
        let zero = self.urdf.zero_poses(Pose::identity());
        let chassis_rot = zero[&self.chassis_link].rotation;
        let axis_of = |name: &str| {
            self.urdf.joints.iter().find(|j| j.name == name).map(|j| {
                let frame = zero[&j.parent] * j.origin;
                (j, chassis_rot.inverse() * (frame.rotation * j.axis))
            })
        };
        let deg = |a: DVec3, b: DVec3| {
            a.normalize()
                .dot(b.normalize())
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        };
        let bad = |j: &super::urdf::UrdfJoint, what: &str, a: DVec3, reason: String| {
            VehicleError::Input(InputError::BadElement {
                path: self.urdf.path.clone(),
                element: format!("joint `{}` {what}", j.name),
                value: format!("[{:.3}, {:.3}, {:.3}] in the chassis frame", a.x, a.y, a.z),
                reason,
            })
        };
        for c in &self.corners {
            let id = c.id.as_str();
            if let Some((j, a)) = axis_of(&c.suspension_joint) {
                match &c.travel_table {
                    None => {
                        let off = deg(a, DVec3::Z);
                        if off > 30.0 {
                            return Err(bad(
                                j,
                                "axis",
                                a,
                                format!(
                                    "corner {id}'s suspension slides {off:.0}° from the chassis' vertical (z up): a slider corner's axis is its bump travel and must lie within 30° of +z (a reversed axis turns bump into rebound)"
                                ),
                            ));
                        }
                    }
                    Some(t) => {
                        let r = t.design().wheel_center_rate;
                        let path = DVec3::new(r.x, r.y, r.z);
                        let off = deg(a, path);
                        if off > 30.0 {
                            return Err(bad(
                                j,
                                "axis",
                                a,
                                format!(
                                    "corner {id} follows its hardpoints, whose design wheel path is [{:.3}, {:.3}, {:.3}]: the joint's axis is {off:.0}° from it (at most 30°; the simulation slides the carrier along the hardpoints' path)",
                                    path.x / path.length(),
                                    path.y / path.length(),
                                    path.z / path.length()
                                ),
                            ));
                        }
                    }
                }
            }
            if let Some((j, a)) = c.steering_joint.as_deref().and_then(axis_of) {
                let off = deg(a, DVec3::Z).min(deg(-a, DVec3::Z));
                if off > 30.0 {
                    return Err(bad(
                        j,
                        "axis",
                        a,
                        format!(
                            "corner {id}'s steering axis is {off:.0}° from the chassis' vertical: a kingpin axis lies within 30° of it (inclination and caster are about 5–15°)"
                        ),
                    ));
                }
            }
            if let Some((j, a)) = c.wheel_joint.as_deref().and_then(axis_of) {
                let off = deg(a, DVec3::Y).min(deg(-a, DVec3::Y));
                if off > 30.0 {
                    return Err(bad(
                        j,
                        "axis",
                        a,
                        format!(
                            "corner {id}'s wheel spins about an axle {off:.0}° from the chassis' lateral axis (y): a wheel's axle lies within 30° of it (camber and toe are a few degrees)"
                        ),
                    ));
                }
                if let (UrdfJointKind::Revolute, Some((lo, hi))) = (j.kind, j.limits) {
                    return Err(bad(
                        j,
                        "type",
                        a,
                        format!(
                            "corner {id}'s wheel joint is revolute with limits {lo} to {hi} rad, but a wheel spins without limit in this model (the limits would be ignored): make it `continuous`"
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The suspension joints' URDF limits must lie beyond the stops' solid points: a limit
    /// inside them would lock the wheel against a rigid end before the elastomer stops
    /// (travel along the joint: the travel itself for a slider, travel over the wheel
    /// centre's vertical rate per unit joint travel for a corner that follows its linkage).
    fn check_joint_limits(&self) -> Result<(), VehicleError> {
        for c in &self.corners {
            let Some(j) = self
                .urdf
                .joints
                .iter()
                .find(|j| j.name == c.suspension_joint)
            else {
                continue;
            };
            let Some((lo, hi)) = j.limits else {
                continue;
            };
            let per_joint = c
                .travel_table
                .as_ref()
                .map_or(1.0, |t| 1.0 / t.design().wheel_center_rate.norm());
            let bump_q = c.stops.bump.solid_m() / per_joint;
            let rebound_q = c.stops.rebound.solid_m() / per_joint;
            if hi < bump_q || -lo < rebound_q {
                return Err(VehicleError::Input(InputError::BadElement {
                    path: self.urdf.path.clone(),
                    element: format!("joint `{}` <limit>", j.name),
                    value: format!("lower {lo} upper {hi}"),
                    reason: format!(
                        "corner {}'s jounce bumper is solid at {:.1} mm and its rebound stop at {:.1} mm of joint travel ({}): the joint's limits must lie beyond both, or they lock the wheel before the stops do",
                        c.id.as_str(),
                        bump_q * 1e3,
                        -rebound_q * 1e3,
                        self.path.display()
                    ),
                }));
            }
        }
        Ok(())
    }

    /// This vehicle with load case `name` added to its chassis: mass, centre of mass and
    /// inertia of the chassis link combined with the payload's point masses (parallel-axis
    /// theorem). The error lists the cases the file defines.
    pub fn with_load_case(&self, name: &str) -> Result<Self, VehicleError> {
        let case = self
            .load_cases
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| {
                VehicleError::Input(InputError::BadElement {
                    path: self.path.clone(),
                    element: "load_cases".into(),
                    value: format!("\"{name}\""),
                    reason: if self.load_cases.is_empty() {
                        "this vehicle defines no load cases".into()
                    } else {
                        let names: Vec<&str> =
                            self.load_cases.iter().map(|c| c.name.as_str()).collect();
                        format!(
                            "no such load case{}; the file defines {} (a `--load-case` flag or the scenario's `load_case`)",
                            crate::input::did_you_mean(name, &names)
                                .map(|c| format!(" (did you mean `{c}`?)"))
                                .unwrap_or_default(),
                            names.join(", ")
                        )
                    },
                })
            })?;
        let mut out = self.clone();
        let link = out
            .urdf
            .links
            .get_mut(&self.chassis_link)
            .expect("validated chassis link");
        for it in &case.items {
            if it.mass_kg <= 0.0 {
                continue;
            }
            let (ma, mb) = (link.mass_kg, it.mass_kg);
            let ca = link.com_m;
            let cb = DVec3::from_array(it.cg_m);
            let m = ma + mb;
            let c = (ca * ma + cb * mb) / m;
            let shift = |mass: f64, d: DVec3| {
                rapier3d_f64::glamx::DMat3::from_diagonal(DVec3::splat(d.length_squared()) * mass)
                    - rapier3d_f64::glamx::DMat3::from_cols(d * d.x, d * d.y, d * d.z) * mass
            };
            link.inertia = link.inertia + shift(ma, ca - c) + shift(mb, cb - c);
            link.mass_kg = m;
            link.com_m = c;
        }
        out.applied_load_case = Some(name.to_string());
        out.check_static_loads()?;
        Ok(out)
    }

    /// Structural checks of the vehicle against its URDF: the chassis carries mass and is
    /// the root (free vehicle) or hangs on a prismatic guide from a massless root (quarter
    /// car); every suspension joint hangs from the chassis, every steering and wheel joint
    /// from its corner's carrier chain; no joint serves two corners; a free vehicle with
    /// front and rear or left and right corners has a positive wheelbase and track.
    fn check_structure(&self) -> Result<(), VehicleError> {
        let bad = |element: &str, value: String, reason: &str| {
            VehicleError::Input(InputError::BadElement {
                path: self.path.clone(),
                element: element.to_string(),
                value,
                reason: reason.to_string(),
            })
        };
        let urdf = &self.urdf;
        let joint = |name: &str| urdf.joints.iter().find(|j| j.name == name);
        // Links rigidly attached to `link` (itself and its fixed-joint descendants).
        let rigid_with = |link: &str| -> Vec<String> {
            let mut out = vec![link.to_string()];
            let mut i = 0;
            while i < out.len() {
                let parent = out[i].clone();
                out.extend(
                    urdf.joints
                        .iter()
                        .filter(|j| j.parent == parent && j.kind == UrdfJointKind::Fixed)
                        .map(|j| j.child.clone()),
                );
                i += 1;
            }
            out
        };
        let chassis_body = rigid_with(&self.chassis_link);
        let chassis_mass: f64 = chassis_body.iter().map(|l| urdf.links[l].mass_kg).sum();
        if chassis_mass < 1.0 {
            return Err(bad(
                "chassis_link",
                format!("\"{}\" ({chassis_mass} kg)", self.chassis_link),
                "the chassis (with the links fixed to it) must carry mass: at least 1 kg",
            ));
        }
        if self.chassis_link != urdf.root {
            let guide = urdf.joints.iter().find(|j| j.child == self.chassis_link);
            let ok = guide.is_some_and(|g| {
                g.kind == UrdfJointKind::Prismatic
                    && g.parent == urdf.root
                    && urdf.links[&urdf.root].mass_kg == 0.0
            });
            if !ok {
                let how = guide.map_or("no joint".to_string(), |g| {
                    format!("{:?} joint `{}` from `{}`", g.kind, g.name, g.parent)
                });
                return Err(bad(
                    "chassis_link",
                    format!("\"{}\" (attached by {how})", self.chassis_link),
                    &format!(
                        "a free vehicle's chassis must be the URDF root (here `{}`); a guided one (quarter car) must hang on a prismatic joint from a massless root",
                        urdf.root
                    ),
                ));
            }
        }
        let mut used: Vec<(&str, &str)> = Vec::new();
        for c in &self.corners {
            let id = c.id.as_str();
            for name in [
                Some(c.suspension_joint.as_str()),
                c.steering_joint.as_deref(),
                c.wheel_joint.as_deref(),
            ]
            .into_iter()
            .flatten()
            {
                if let Some((other, _)) = used.iter().find(|(_, n)| *n == name) {
                    return Err(bad(
                        &format!("corners.{id}"),
                        format!("joint \"{name}\""),
                        &format!("is already used by corner {other}: each joint serves one corner"),
                    ));
                }
                used.push((id, name));
            }
            let s = joint(&c.suspension_joint).expect("validated");
            let unsprung: f64 = {
                // Everything below the suspension joint.
                let mut links = vec![s.child.clone()];
                let mut i = 0;
                while i < links.len() {
                    let parent = links[i].clone();
                    links.extend(
                        urdf.joints
                            .iter()
                            .filter(|j| j.parent == parent)
                            .map(|j| j.child.clone()),
                    );
                    i += 1;
                }
                links.iter().map(|l| urdf.links[l].mass_kg).sum()
            };
            if unsprung < 1.0 {
                return Err(bad(
                    &format!("corners.{id}.suspension_joint"),
                    format!("\"{}\" ({unsprung} kg below it)", s.name),
                    "the wheel carrier, knuckle and wheel below a suspension joint must carry mass: at least 1 kg",
                ));
            }
            if !chassis_body.contains(&s.parent) {
                return Err(bad(
                    &format!("corners.{id}.suspension_joint"),
                    format!("\"{}\" (parent `{}`)", s.name, s.parent),
                    &format!(
                        "must hang from the chassis `{}` (or a link fixed to it)",
                        self.chassis_link
                    ),
                ));
            }
            let carrier = rigid_with(&s.child);
            let mut chain = carrier.clone();
            if let Some(st) = &c.steering_joint {
                let j = joint(st).expect("validated");
                if !carrier.contains(&j.parent) {
                    return Err(bad(
                        &format!("corners.{id}.steering_joint"),
                        format!("\"{st}\" (parent `{}`)", j.parent),
                        &format!("must hang from the corner's carrier `{}`", s.child),
                    ));
                }
                chain.extend(rigid_with(&j.child));
            }
            if let Some(w) = &c.wheel_joint {
                let j = joint(w).expect("validated");
                if !chain.contains(&j.parent) {
                    return Err(bad(
                        &format!("corners.{id}.wheel_joint"),
                        format!("\"{w}\" (parent `{}`)", j.parent),
                        "must hang from the corner's carrier or its steering knuckle",
                    ));
                }
            }
        }
        if !self.is_guided() {
            let zero = urdf.zero_poses(Pose::identity());
            let at = |c: &CornerConfig| zero[self.carrier_link(c)].translation;
            let mean = |f: &dyn Fn(&CornerConfig) -> bool, g: &dyn Fn(DVec3) -> f64| {
                let v: Vec<f64> = self
                    .corners
                    .iter()
                    .filter(|c| f(c))
                    .map(|c| g(at(c)))
                    .collect();
                (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
            };
            if let (Some(xf), Some(xr)) = (
                mean(&|c| c.id.is_front(), &|p| p.x),
                mean(&|c| !c.id.is_front(), &|p| p.x),
            ) && !(0.5..=10.0).contains(&(xf - xr))
            {
                return Err(bad(
                    "corners",
                    format!(
                        "wheelbase {:.3} m (front axle x {xf:.3}, rear {xr:.3})",
                        xf - xr
                    ),
                    "the front wheels must be 0.5 to 10 m ahead (+x) of the rear wheels",
                ));
            }
            let left = |c: &CornerConfig| matches!(c.id, CornerId::Fl | CornerId::Rl);
            if let (Some(yl), Some(yr)) =
                (mean(&|c| left(c), &|p| p.y), mean(&|c| !left(c), &|p| p.y))
                && !(0.5..=3.0).contains(&(yl - yr))
            {
                return Err(bad(
                    "corners",
                    format!("track {:.3} m (left y {yl:.3}, right {yr:.3})", yl - yr),
                    "the left wheels must be 0.5 to 3 m to the left (+y, ISO 8855) of the right wheels",
                ));
            }
        }
        Ok(())
    }

    /// The hardpoint frame's origin in the chassis link frame: the mean offset between the
    /// URDF's wheel centres and the hardpoints' (every corner must agree within 10 mm, or
    /// the two describe different cars).
    fn hardpoint_origin(&self) -> Result<[f64; 3], VehicleError> {
        let zero = self.urdf.zero_poses(Pose::identity());
        let chassis = zero[&self.chassis_link].inverse();
        let pairs: Vec<(&CornerConfig, DVec3)> = self
            .corners
            .iter()
            .filter_map(|c| {
                let l = c.linkage.as_ref()?;
                let link = c
                    .wheel_joint
                    .as_deref()
                    .and_then(|w| self.urdf.joints.iter().find(|j| j.name == w))
                    .map_or(self.carrier_link(c), |j| j.child.as_str());
                let urdf_wc = chassis * zero[link].translation;
                let kin = DVec3::new(l.wheel_center.x, l.wheel_center.y, l.wheel_center.z);
                Some((c, urdf_wc - kin))
            })
            .collect();
        if pairs.is_empty() {
            return Ok([0.0; 3]);
        }
        let mean = pairs.iter().map(|p| p.1).sum::<DVec3>() / pairs.len() as f64;
        for (c, d) in &pairs {
            let miss = (*d - mean).length();
            if miss > 0.010 {
                return Err(VehicleError::Input(InputError::BadElement {
                    path: self.path.clone(),
                    element: format!(
                        "kinematics.{}.wheel_center",
                        if c.id.is_front() { "front" } else { "rear" }
                    ),
                    value: format!(
                        "corner {} {:.1} mm from the URDF's wheel centre",
                        c.id.as_str(),
                        miss * 1e3
                    ),
                    reason: "with the frames aligned by the mean offset, each hardpoint wheel centre must lie within 10 mm of its URDF wheel (same wheelbase and track)".into(),
                }));
            }
        }
        Ok(mean.to_array())
    }

    /// Total mass of all links, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.urdf.links.values().map(|l| l.mass_kg).sum()
    }

    /// The wheel-carrier link of a corner: the child of its suspension joint (validated at
    /// load).
    pub fn carrier_link(&self, corner: &CornerConfig) -> &str {
        &self
            .urdf
            .joints
            .iter()
            .find(|j| j.name == corner.suspension_joint)
            .expect("suspension joint validated at load")
            .child
    }

    /// The total drive torque the powertrain gives at forward speed `speed_m_s`, N·m:
    /// `max_drive_torque_nm`, less where `max_drive_power_kw` limits it to P·R/v (R the
    /// driven wheels' radius).
    pub fn drive_torque_limit_nm(&self, speed_m_s: f64) -> f64 {
        let r = self
            .corners
            .iter()
            .filter(|c| self.driven.contains(&c.id))
            .map(|c| c.tire.unloaded_radius_m)
            .fold(0.0, f64::max);
        match self.max_drive_power_w {
            Some(p) if r > 0.0 => self
                .max_drive_torque_nm
                .min(p * r / speed_m_s.abs().max(1e-3)),
            _ => self.max_drive_torque_nm,
        }
    }

    /// Does the chassis hang on a guide joint from a fixed root (quarter car)?
    pub fn is_guided(&self) -> bool {
        self.urdf.root != self.chassis_link
    }
}
