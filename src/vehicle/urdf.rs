//! URDF → rapier bodies and joints, with our own builder (rapier3d-urdf is f32-only and
//! ignores joint dynamics). Links keep their inertials and visual/collision geometry (for
//! telemetry); joints fixed / revolute / continuous / prismatic with axes and limits;
//! `<dynamics damping friction>` is kept and applied by the simulation each step.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rapier3d_f64::glamx::{DMat3, DQuat, DVec3, EulerRot};
use rapier3d_f64::prelude::*;

use super::VehicleError;
use crate::input::InputError;

/// Visual or collision geometry of a link, in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkGeometry {
    /// Box with full side lengths, m.
    Box {
        /// Sizes, m.
        size_m: [f64; 3],
    },
    /// Cylinder along the local z axis.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius, m.
        radius_m: f64,
    },
    /// Capsule along z.
    Capsule {
        /// Radius, m.
        radius_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// A mesh file (kept by name only).
    Mesh {
        /// File name.
        filename: String,
    },
}

/// One visual (or collision) element.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVisual {
    /// Pose in the link frame.
    pub origin: Pose,
    /// Shape.
    pub geometry: LinkGeometry,
    /// RGBA colour, if given.
    pub rgba: Option<[f64; 4]>,
}

/// A link as loaded.
#[derive(Debug, Clone)]
pub struct UrdfLink {
    /// Name.
    pub name: String,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the link frame, m.
    pub com_m: DVec3,
    /// Inertia tensor about the CoM, in link axes, kg·m².
    pub inertia: DMat3,
    /// Visual geometry.
    pub visuals: Vec<LinkVisual>,
    /// Collision geometry (kept for telemetry only; the tyres carry the contact).
    pub collisions: Vec<LinkVisual>,
}

/// Joint kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UrdfJointKind {
    /// Rigid.
    Fixed,
    /// Rotation about the axis within limits.
    Revolute,
    /// Unlimited rotation about the axis.
    Continuous,
    /// Translation along the axis within limits.
    Prismatic,
}

/// A joint as loaded.
#[derive(Debug, Clone)]
pub struct UrdfJoint {
    /// Name.
    pub name: String,
    /// Kind.
    pub kind: UrdfJointKind,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// Joint frame in the parent link frame (child frame at zero joint position).
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: DVec3,
    /// Limits (lower, upper) for revolute (rad) and prismatic (m) joints.
    pub limits: Option<(f64, f64)>,
    /// Viscous damping, N·s/m or N·m·s/rad.
    pub damping: f64,
    /// Coulomb friction, N or N·m.
    pub friction: f64,
}

/// A validated URDF model.
#[derive(Debug, Clone)]
pub struct UrdfModel {
    /// Source file.
    pub path: PathBuf,
    /// Robot name.
    pub name: String,
    /// Links by name.
    pub links: HashMap<String, UrdfLink>,
    /// Joints in parent-before-child order.
    pub joints: Vec<UrdfJoint>,
    /// Root link.
    pub root: String,
}

/// URDF elements the model reads (anything else, e.g. `<transmission>`, `<gazebo>`,
/// `<calibration>`, `<safety_controller>`, is reported, not silently dropped).
const USED_ELEMENTS: &[&str] = &[
    "robot",
    "link",
    "joint",
    "inertial",
    "origin",
    "mass",
    "inertia",
    "visual",
    "collision",
    "geometry",
    "box",
    "cylinder",
    "capsule",
    "sphere",
    "mesh",
    "material",
    "color",
    "texture",
    "parent",
    "child",
    "axis",
    "limit",
    "dynamics",
];

/// The elements of a URDF text that the model does not read, with their lines (comments,
/// processing instructions and closing tags skipped; the first of each name only).
fn unused_elements(text: &str) -> Vec<(String, usize)> {
    let mut out: Vec<(String, usize)> = Vec::new();
    let mut rest = text;
    let mut offset = 0;
    while let Some(i) = rest.find('<') {
        let after = &rest[i + 1..];
        let skip = if after.starts_with("!--") {
            after.find("-->").map_or(after.len(), |e| e + 3)
        } else if after.starts_with('!') || after.starts_with('?') || after.starts_with('/') {
            after.find('>').map_or(after.len(), |e| e + 1)
        } else {
            let name: String = after
                .chars()
                .take_while(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | ':' | '.'))
                .collect();
            if !name.is_empty()
                && !USED_ELEMENTS.contains(&name.as_str())
                && !out.iter().any(|(n, _)| *n == name)
            {
                let line = text[..offset + i].matches('\n').count() + 1;
                out.push((name.clone(), line));
            }
            name.len()
        };
        offset += i + 1 + skip;
        rest = &text[offset.min(text.len())..];
    }
    out
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Pose::from_parts(
        DVec3::new(x, y, z),
        DQuat::from_euler(EulerRot::ZYX, ya, pi, r),
    )
}

fn geometry(g: &urdf_rs::Geometry) -> LinkGeometry {
    match g {
        urdf_rs::Geometry::Box { size } => LinkGeometry::Box { size_m: size.0 },
        urdf_rs::Geometry::Cylinder { radius, length } => LinkGeometry::Cylinder {
            radius_m: *radius,
            length_m: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => LinkGeometry::Capsule {
            radius_m: *radius,
            length_m: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => LinkGeometry::Sphere { radius_m: *radius },
        urdf_rs::Geometry::Mesh { filename, .. } => LinkGeometry::Mesh {
            filename: filename.clone(),
        },
    }
}

impl UrdfModel {
    /// Read and validate a URDF file.
    pub fn load(path: &Path) -> Result<Self, VehicleError> {
        let text = crate::input::read_text(path)?;
        crate::input::check_xml_depth(path, &text)?;
        let robot = urdf_rs::read_from_string(&text).map_err(|e| {
            VehicleError::Input(InputError::Parse {
                path: path.to_path_buf(),
                // The XML parser's error does not show the text: an invisible character
                // (in a number, say) is named.
                message: match crate::input::invisible_in_text(&text) {
                    Some(n) => format!("{e} (the file holds an {n})"),
                    None => e.to_string(),
                },
            })
        })?;
        let bad = |element: String, value: String, reason: &str| {
            VehicleError::Input(InputError::BadElement {
                path: path.to_path_buf(),
                element,
                value,
                reason: reason.to_string(),
            })
        };
        let finite_origin = |element: String, o: &urdf_rs::Pose| {
            let v = [o.xyz.0, o.rpy.0].concat();
            if v.iter().all(|x| x.is_finite() && x.abs() <= 100.0) {
                Ok(())
            } else {
                Err(bad(
                    element,
                    format!("xyz {:?} rpy {:?}", o.xyz.0, o.rpy.0),
                    "must be finite, within 100 m (and rad) of its parent frame",
                ))
            }
        };
        for (name, line) in unused_elements(&text) {
            eprintln!(
                "warning: {}: line {line}: <{name}> is not used by this model (rigid links, fixed / revolute / continuous / prismatic joints with axes, limits and dynamics; geometry for display): ignored",
                path.display()
            );
        }
        let mut links = HashMap::new();
        for l in &robot.links {
            if links.contains_key(&l.name) {
                return Err(bad(
                    format!("link `{}`", l.name),
                    l.name.clone(),
                    "a link name may appear only once",
                ));
            }
            finite_origin(
                format!("link `{}` inertial/origin", l.name),
                &l.inertial.origin,
            )?;
            let m = l.inertial.mass.value;
            if m > 1e5 {
                return Err(bad(
                    format!("link `{}` inertial/mass", l.name),
                    m.to_string(),
                    "above 1e5 kg: no road-vehicle part (check the unit: kilograms)",
                ));
            }
            if !(m.is_finite() && m >= 0.0) {
                return Err(bad(
                    format!("link `{}` inertial/mass", l.name),
                    m.to_string(),
                    "mass must be finite and not negative",
                ));
            }
            let i = &l.inertial.inertia;
            let all = [i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz];
            if !all.iter().all(|v| v.is_finite() && v.abs() <= 1e6) {
                return Err(bad(
                    format!("link `{}` inertial/inertia", l.name),
                    format!("{all:?}"),
                    "every component must be finite and at most 1e6 kg·m²",
                ));
            }
            let tensor = DMat3::from_cols_array(&[
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            ]);
            if m > 0.0 {
                for (k, v) in [("ixx", i.ixx), ("iyy", i.iyy), ("izz", i.izz)] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(bad(
                            format!("link `{}` inertial/inertia {k}", l.name),
                            v.to_string(),
                            "principal moments must be positive",
                        ));
                    }
                }
                if i.ixx + i.iyy < i.izz || i.iyy + i.izz < i.ixx || i.ixx + i.izz < i.iyy {
                    return Err(bad(
                        format!("link `{}` inertial/inertia", l.name),
                        format!("{} {} {}", i.ixx, i.iyy, i.izz),
                        "violates the triangle inequality of a rigid body",
                    ));
                }
                // Positive definite (Sylvester's criterion): the off-diagonal products may not
                // outweigh the moments.
                let m2 = i.ixx * i.iyy - i.ixy * i.ixy;
                if !(m2 > 0.0 && tensor.determinant() > 0.0) {
                    return Err(bad(
                        format!("link `{}` inertial/inertia", l.name),
                        format!("{all:?}"),
                        "the inertia tensor is not positive definite (products of inertia too large for the moments)",
                    ));
                }
            }
            let origin = pose_of(&l.inertial.origin);
            let r = DMat3::from_quat(origin.rotation);
            let vis = |v: &[urdf_rs::Visual]| -> Vec<LinkVisual> {
                v.iter()
                    .map(|v| LinkVisual {
                        origin: pose_of(&v.origin),
                        geometry: geometry(&v.geometry),
                        rgba: v
                            .material
                            .as_ref()
                            .and_then(|m| m.color.as_ref())
                            .map(|c| c.rgba.0),
                    })
                    .collect()
            };
            let cols: Vec<urdf_rs::Visual> = l
                .collision
                .iter()
                .map(|c| urdf_rs::Visual {
                    name: c.name.clone(),
                    origin: c.origin.clone(),
                    geometry: c.geometry.clone(),
                    material: None,
                })
                .collect();
            links.insert(
                l.name.clone(),
                UrdfLink {
                    name: l.name.clone(),
                    mass_kg: m,
                    com_m: origin.translation,
                    inertia: r * tensor * r.transpose(),
                    visuals: vis(&l.visual),
                    collisions: vis(&cols),
                },
            );
        }
        let mut joints = Vec::new();
        let mut children = HashMap::new();
        for j in &robot.joints {
            if joints.iter().any(|o: &UrdfJoint| o.name == j.name) {
                return Err(bad(
                    format!("joint `{}`", j.name),
                    j.name.clone(),
                    "a joint name may appear only once",
                ));
            }
            if j.parent.link == j.child.link {
                return Err(bad(
                    format!("joint `{}`", j.name),
                    format!("parent = child = `{}`", j.child.link),
                    "a joint must connect two different links",
                ));
            }
            finite_origin(format!("joint `{}` origin", j.name), &j.origin)?;
            if let Some(m) = &j.mimic {
                // A mimic couples this joint to another; the model would move them
                // independently, so the coupling would be silently lost.
                return Err(bad(
                    format!("joint `{}` <mimic>", j.name),
                    format!("joint=\"{}\"", m.joint),
                    "joint coupling is not modelled (each corner's joints move on their own; steering is applied to every steering joint from the program): remove the <mimic> element",
                ));
            }
            let kind = match &j.joint_type {
                urdf_rs::JointType::Fixed => UrdfJointKind::Fixed,
                urdf_rs::JointType::Revolute => UrdfJointKind::Revolute,
                urdf_rs::JointType::Continuous => UrdfJointKind::Continuous,
                urdf_rs::JointType::Prismatic => UrdfJointKind::Prismatic,
                other => {
                    return Err(bad(
                        format!("joint `{}` type", j.name),
                        format!("{other:?}"),
                        "only fixed, revolute, continuous and prismatic joints are supported",
                    ));
                }
            };
            for (what, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(link) {
                    return Err(bad(
                        format!("joint `{}` {what}", j.name),
                        link.clone(),
                        "names a link that does not exist",
                    ));
                }
            }
            if children
                .insert(j.child.link.clone(), j.name.clone())
                .is_some()
            {
                return Err(bad(
                    format!("joint `{}` child", j.name),
                    j.child.link.clone(),
                    "a link can have only one parent joint",
                ));
            }
            let a = DVec3::from_array(j.axis.xyz.0);
            if kind != UrdfJointKind::Fixed && !(a.is_finite() && a.length() > 1e-9) {
                return Err(bad(
                    format!("joint `{}` axis", j.name),
                    format!("{:?}", j.axis.xyz.0),
                    "axis must be a non-zero vector",
                ));
            }
            let limits = match kind {
                UrdfJointKind::Revolute | UrdfJointKind::Prismatic => {
                    if !(j.limit.lower.is_finite()
                        && j.limit.upper.is_finite()
                        && j.limit.lower < j.limit.upper)
                    {
                        return Err(bad(
                            format!("joint `{}` limit", j.name),
                            format!("lower {} upper {}", j.limit.lower, j.limit.upper),
                            "needs finite lower < upper",
                        ));
                    }
                    Some((j.limit.lower, j.limit.upper))
                }
                _ => None,
            };
            let (damping, friction) = j
                .dynamics
                .as_ref()
                .map_or((0.0, 0.0), |d| (d.damping, d.friction));
            if !(damping.is_finite() && damping >= 0.0 && friction.is_finite() && friction >= 0.0) {
                return Err(bad(
                    format!("joint `{}` dynamics", j.name),
                    format!("damping {damping} friction {friction}"),
                    "must be finite and not negative",
                ));
            }
            joints.push(UrdfJoint {
                name: j.name.clone(),
                kind,
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: pose_of(&j.origin),
                axis: if kind == UrdfJointKind::Fixed {
                    DVec3::X
                } else {
                    a.normalize()
                },
                limits,
                damping,
                friction,
            });
        }
        let roots: Vec<&String> = links
            .keys()
            .filter(|l| !children.contains_key(*l))
            .collect();
        if roots.len() != 1 {
            let mut r: Vec<&str> = roots.iter().map(|s| s.as_str()).collect();
            r.sort();
            return Err(bad(
                "robot".into(),
                format!("{r:?}"),
                "the links must form one tree with a single root",
            ));
        }
        let root = roots[0].clone();
        // Order joints parent-before-child (breadth first from the root).
        let mut ordered = Vec::new();
        let mut frontier = vec![root.clone()];
        while let Some(l) = frontier.pop() {
            for j in joints.iter().filter(|j| j.parent == l) {
                ordered.push(j.clone());
                frontier.push(j.child.clone());
            }
        }
        if ordered.len() != joints.len() {
            // Links whose chain of parents never reaches the root: a cycle.
            let mut lost: Vec<String> = joints
                .iter()
                .filter(|j| !ordered.iter().any(|o| o.name == j.name))
                .map(|j| format!("`{}` ({} -> {})", j.name, j.parent, j.child))
                .collect();
            lost.sort();
            return Err(bad(
                "robot".into(),
                lost.join(", "),
                &format!(
                    "these joints form a cycle not connected to the root link `{root}`: every link must hang from the root through one chain of joints"
                ),
            ));
        }
        Ok(Self {
            path: path.to_path_buf(),
            name: robot.name,
            links,
            joints: ordered,
            root,
        })
    }

    /// World poses of every link at zero joint positions, with the root at `root_pose`.
    pub fn zero_poses(&self, root_pose: Pose) -> HashMap<String, Pose> {
        let mut poses = HashMap::new();
        poses.insert(self.root.clone(), root_pose);
        for j in &self.joints {
            let p = poses[&j.parent] * j.origin;
            poses.insert(j.child.clone(), p);
        }
        poses
    }
}

/// The rapier side of a built model.
#[derive(Debug, Clone)]
pub struct BuiltModel {
    /// Body carrying each link (merged links share their owner's body).
    pub bodies: HashMap<String, RigidBodyHandle>,
    /// Pose of each link in the frame of the body that carries it, at zero joint positions.
    pub link_offsets: HashMap<String, Pose>,
    /// Links that own a body.
    pub owners: Vec<String>,
    /// Joint handle of each joint built as a rapier joint (not merged, not fixed).
    pub joints: HashMap<String, ImpulseJointHandle>,
}

/// Insert the model into `world`, root at `root_pose`.
///
/// Links joined by fixed joints, and by the joints named in `merge` (whose motion the
/// caller handles itself: kinematic steering, wheel spin as a scalar state), are merged
/// into one rigid body with the combined mass properties (parallel-axis theorem via
/// parry's `MassProperties`). A massless root becomes a fixed body (a test rig, the
/// quarter car's guide); every other body is dynamic.
pub fn build(
    model: &UrdfModel,
    world: &mut PhysicsWorld,
    root_pose: Pose,
    merge: &[&str],
) -> BuiltModel {
    let poses = model.zero_poses(root_pose);
    let mut owner: HashMap<String, String> = HashMap::new();
    owner.insert(model.root.clone(), model.root.clone());
    for j in &model.joints {
        let merged = j.kind == UrdfJointKind::Fixed || merge.contains(&j.name.as_str());
        let o = if merged {
            owner[&j.parent].clone()
        } else {
            j.child.clone()
        };
        owner.insert(j.child.clone(), o);
    }
    let mut owners: Vec<String> = owner.values().cloned().collect();
    owners.sort();
    owners.dedup();
    let mut link_offsets = HashMap::new();
    for (l, o) in &owner {
        link_offsets.insert(l.clone(), poses[o].inverse() * poses[l]);
    }
    let mut handles = HashMap::new();
    for o in &owners {
        let mut props = MassProperties::default();
        let mut mass = 0.0;
        // Sorted, so that the floating-point sum (and hence the run) is reproducible.
        let mut members: Vec<&String> = owner
            .iter()
            .filter(|(_, lo)| *lo == o)
            .map(|(l, _)| l)
            .collect();
        members.sort();
        for l in members {
            {
                let link = &model.links[l];
                if link.mass_kg > 0.0 {
                    props +=
                        MassProperties::with_inertia_matrix(link.com_m, link.mass_kg, link.inertia)
                            .transform_by(&link_offsets[l]);
                    mass += link.mass_kg;
                }
            }
        }
        let builder = if o == &model.root && mass <= 0.0 {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let mut rb = builder.pose(poses[o]).build();
        if mass > 0.0 {
            rb.set_additional_mass_properties(props, false);
        }
        handles.insert(o.clone(), world.bodies.insert(rb));
    }
    let mut joints = HashMap::new();
    for j in &model.joints {
        if owner[&j.child] != j.child {
            continue;
        }
        let mask = match j.kind {
            UrdfJointKind::Fixed => JointAxesMask::LOCKED_FIXED_AXES,
            UrdfJointKind::Revolute | UrdfJointKind::Continuous => {
                JointAxesMask::LOCKED_REVOLUTE_AXES
            }
            UrdfJointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
        };
        let to_axis = Pose::from_rotation(DQuat::from_rotation_arc(DVec3::X, j.axis));
        let mut b = GenericJointBuilder::new(mask)
            .local_frame1(link_offsets[&j.parent] * j.origin * to_axis)
            .local_frame2(to_axis);
        if let Some((lo, hi)) = j.limits {
            let ax = if j.kind == UrdfJointKind::Prismatic {
                JointAxis::LinX
            } else {
                JointAxis::AngX
            };
            b = b.limits(ax, [lo, hi]);
        }
        let h = world.impulse_joints.insert(
            handles[&owner[&j.parent]],
            handles[&j.child],
            b.build(),
            true,
        );
        joints.insert(j.name.clone(), h);
    }
    let bodies = owner.iter().map(|(l, o)| (l.clone(), handles[o])).collect();
    BuiltModel {
        bodies,
        link_offsets,
        owners,
        joints,
    }
}
