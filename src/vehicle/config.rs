//! Vehicle description files (`vehicles/<name>/vehicle.toml`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::VehicleError;
use super::urdf::{UrdfJointKind, UrdfModel};
use crate::damper::DamperSpec;
use crate::input::InputError;
use crate::tire::TireParams;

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
    max_brake_torque_nm: f64,
    #[serde(default = "half")]
    brake_front_share: f64,
    width_m: f64,
    #[serde(default)]
    anti_roll_bar_front_n_m: f64,
    #[serde(default)]
    anti_roll_bar_rear_n_m: f64,
    corners: BTreeMap<String, RawCorner>,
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
    motion_ratio: f64,
    spring_rate_n_m: f64,
    spring_preload_n: f64,
    bump_stop_clearance_m: f64,
    rebound_stop_clearance_m: f64,
    stop_rate_n_m: f64,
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
    /// Damper (and spring) travel per unit wheel travel.
    pub motion_ratio: f64,
    /// Spring rate at the spring, N/m.
    pub spring_rate_n_m: f64,
    /// Spring force at the design position (joint zero), N.
    pub spring_preload_n: f64,
    /// Wheel travel in bump before the bump stop engages, m.
    pub bump_stop_clearance_m: f64,
    /// Wheel travel in rebound before the rebound stop engages, m.
    pub rebound_stop_clearance_m: f64,
    /// Stiffness of the stops at the wheel, N/m.
    pub stop_rate_n_m: f64,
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
    /// Largest total brake torque, N·m.
    pub max_brake_torque_nm: f64,
    /// Front share of brake torque.
    pub brake_front_share: f64,
    /// Overall width, m (for the ISO 3888 lanes).
    pub width_m: f64,
    /// Front anti-roll bar as a wheel rate per unit left–right travel difference, N/m.
    pub anti_roll_bar_front_n_m: f64,
    /// Rear anti-roll bar, N/m.
    pub anti_roll_bar_rear_n_m: f64,
    /// Corners in fl, fr, rl, rr order.
    pub corners: Vec<CornerConfig>,
}

impl VehicleConfig {
    /// Load `vehicle.toml` and its URDF, dampers and tyres.
    pub fn load(path: &Path) -> Result<Self, VehicleError> {
        let text = crate::input::read_text(path)?;
        let raw: RawVehicle = toml::from_str(&text).map_err(|e| {
            VehicleError::Input(InputError::Parse {
                path: path.to_path_buf(),
                message: e.to_string().trim_end().into(),
            })
        })?;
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
        let mut corners = Vec::new();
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
            let mr = pos(&k("motion_ratio"), c.motion_ratio)?;
            if mr > 2.0 {
                return Err(bad(
                    &k("motion_ratio"),
                    mr.to_string(),
                    "a motion ratio above 2 is not a road-vehicle suspension",
                ));
            }
            let damper: DamperSpec = match c.damper.parse::<DamperSpec>() {
                Ok(DamperSpec::File(p)) if p.is_relative() => DamperSpec::File(dir.join(p)),
                Ok(DamperSpec::Vsa { path, mode })
                    if c.damper.contains(':') && path.is_relative() =>
                {
                    DamperSpec::Vsa {
                        path: dir.join(path),
                        mode,
                    }
                }
                Ok(s) => s,
                Err(e) => {
                    return Err(bad(
                        &k("damper"),
                        format!("\"{}\"", c.damper),
                        &e.to_string(),
                    ));
                }
            };
            let tire_path = dir.join(&c.tire);
            let tire = TireParams::load(&tire_path)?;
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
                spring_rate_n_m: pos(&k("spring_rate_n_m"), c.spring_rate_n_m)?,
                spring_preload_n: nonneg(&k("spring_preload_n"), c.spring_preload_n)?,
                bump_stop_clearance_m: pos(&k("bump_stop_clearance_m"), c.bump_stop_clearance_m)?,
                rebound_stop_clearance_m: pos(
                    &k("rebound_stop_clearance_m"),
                    c.rebound_stop_clearance_m,
                )?,
                stop_rate_n_m: pos(&k("stop_rate_n_m"), c.stop_rate_n_m)?,
                damper,
                piston_offset_m: offset * 1e-3,
                tire,
                tire_path,
            });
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
        Ok(Self {
            path: path.to_path_buf(),
            name: raw.name,
            description: raw.description,
            sources: raw.sources,
            chassis_link: raw.chassis_link,
            driver_seat_m: raw.driver_seat_m,
            steering_ratio: pos("steering_ratio", raw.steering_ratio)?,
            driven,
            max_drive_torque_nm: nonneg("max_drive_torque_nm", raw.max_drive_torque_nm)?,
            max_brake_torque_nm: nonneg("max_brake_torque_nm", raw.max_brake_torque_nm)?,
            brake_front_share: share,
            width_m: pos("width_m", raw.width_m)?,
            anti_roll_bar_front_n_m: nonneg(
                "anti_roll_bar_front_n_m",
                raw.anti_roll_bar_front_n_m,
            )?,
            anti_roll_bar_rear_n_m: nonneg("anti_roll_bar_rear_n_m", raw.anti_roll_bar_rear_n_m)?,
            corners,
            urdf,
        })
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

    /// Does the chassis hang on a guide joint from a fixed root (quarter car)?
    pub fn is_guided(&self) -> bool {
        self.urdf.root != self.chassis_link
    }
}
