//! The simulation world of one vehicle.
//!
//! Rigid bodies: the chassis and one body per wheel carrier. The steering knuckle and the
//! wheel are merged into the carrier's body (their mass and inertia included): steering is
//! kinematic (it turns the wheel's axle about the URDF steering axis) and the wheel's spin
//! about its axle is a scalar state integrated here, with its gyroscopic moment applied to
//! the carrier. This keeps the rapier model to the joints that matter for ride and
//! handling (the four prismatic suspension joints), which is what makes the step cheap.
//!
//! One step is a fixed pipeline of named stages ([`VehicleWorld::step`] reads as this list):
//! 1. `set_steering`: the road-wheel angle of each steered corner;
//! 2. `suspension_forces`: per corner (for a semi-active damper, after its
//!    `semi_active_control`: the sensors read the corner's motion, the controller at its
//!    own rate sets the valve command, the actuator moves the valve; [`crate::control`]),
//!    the prismatic joint's travel and rate give the
//!    wheel travel, and with it the spring, bump/rebound-stop and damper forces as
//!    generalised forces along the travel (motion ratios constant for a slider, from the
//!    linkage's table for a corner that follows its hardpoints, whose joint runs along the
//!    design wheel-centre path and whose wheel pose follows the table), the jounce bumper
//!    and rebound stop ([`super::stops`]), equal and opposite between chassis and carrier
//!    along the joint axis;
//! 3. `anti_roll_bars`: forces from the left–right travel difference of each axle;
//!    then `aerodynamics`: drag and axle lift on the chassis ([`crate::aero`], from the
//!    vehicle's `[aero]`);
//! 4. `tyre_contact`: the wheel centre and the ground under it (a pure function of the road
//!    and the wheel position, [`crate::contact`]);
//! 5. `tyre_and_wheel`: radial deflection, slips, the tyre forces on the carrier, the wheel
//!    spin with drive, brake, bearing and tyre torques; for a corner that follows its
//!    linkage, the generalised force of the tyre's wrench and the drive shaft's torque on
//!    the travel as the linkage's virtual work (drive through the wheel centre's path,
//!    outboard brakes through the contact point's: anti-squat, anti-dive, anti-lift, and
//!    the roll centre's jacking, by construction);
//! 6. `joint_dynamics`: URDF `<dynamics>` damping and friction of the other moving joints;
//! 7. `integrate`: rapier's step, the non-finite check, forces and torques cleared
//!    (`reset_forces` *and* `reset_torques`: the first does not clear torques from
//!    `add_force_at_point`).

use std::sync::Arc;

use rapier3d_f64::glamx::{DQuat, DVec2, DVec3, EulerRot};
use rapier3d_f64::prelude::*;

use super::VehicleError;
use super::config::{CornerId, VehicleConfig};
use super::urdf::{BuiltModel, UrdfJointKind, build};
use crate::contact::Contact;
use crate::damper::{Damper, DamperState, ThermalSpec, ThermalState};
use crate::kinematics::{P3, TravelTable};
use crate::road::Road;
use crate::tire::{self, ContactKinematics, TireForces, TireState};

fn v3(p: &P3) -> DVec3 {
    DVec3::new(p.x, p.y, p.z)
}

/// What the tyres stand on.
#[derive(Clone, Copy)]
pub enum Ground<'a> {
    /// A road; `travel_m` is added to x for a guided (quarter-car) model that does not move
    /// forward itself.
    Road {
        /// The road.
        road: &'a dyn Road,
        /// Extra distance along x, m.
        travel_m: f64,
    },
    /// Flat posts under each corner (shaker rig), heights in corner order, m.
    Posts(&'a [f64]),
}

/// Per-corner driver inputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CornerInputs {
    /// Road-wheel steering angle, rad (positive left).
    pub steer_rad: f64,
    /// Drive torque on the wheel, N·m.
    pub drive_torque_nm: f64,
    /// Brake torque magnitude, N·m.
    pub brake_torque_nm: f64,
}

/// Per-corner outputs of a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CornerOutput {
    /// Wheel travel, m: the wheel centre's vertical displacement from design in the
    /// chassis frame (positive in bump/compression).
    pub suspension_travel_m: f64,
    /// Its rate, m/s.
    pub suspension_velocity_m_s: f64,
    /// Damper piston position in the damper frame, m.
    pub damper_position_m: f64,
    /// Damper velocity (positive extension), m/s.
    pub damper_velocity_m_s: f64,
    /// Damper state (force, pressures, flows, bypass fraction).
    pub damper: DamperState,
    /// Spring force (at the spring, compression positive), N.
    pub spring_force_n: f64,
    /// Stop force at the wheel, N (positive pushing the wheel down).
    pub stop_force_n: f64,
    /// Total suspension force along the wheel travel (the generalised force of spring,
    /// damper and stops on the wheel, positive pushing it up), N.
    pub suspension_force_n: f64,
    /// What the linkage adds to the tyre's generalised force on the travel beyond the part
    /// the carrier's straight joint passes (the contact point's path against the joint's,
    /// the drive torque, the paths' change with travel), N at the wheel; 0 for a slider
    /// corner.
    pub linkage_force_n: f64,
    /// Tyre forces and slips.
    pub tire: TireForces,
    /// Wheel spin rate, rad/s.
    pub wheel_spin_rad_s: f64,
    /// Road height under the wheel, m.
    pub road_height_m: f64,
    /// Wheel centre position, world, m.
    pub wheel_center_m: [f64; 3],
    /// Where the tyre's force acts: the contact point under the wheel centre (of the
    /// enveloping contact, if any), world, m.
    pub contact_point_m: [f64; 3],
    /// The tyre's force on the wheel, world, N: `tire.fx_n` along the wheel's heading and
    /// `tire.fy_n` across it (both in the road plane), `tire.fz_n` along the road's normal.
    pub tire_force_w_n: [f64; 3],
    /// Power the damper took out of the motion over the last step, W: the hydraulic force
    /// held over that step times the step's stroke rate (the work the integrator did, so
    /// that heat and energy balance; [`crate::integration`]). The force opposes the
    /// velocity it is computed from (`damper_velocity_m_s`), but a step in which the
    /// stroke reverses can return a little work.
    pub damper_power_w: f64,
    /// The semi-active controller's step (valve command and area, demanded and achieved
    /// force, its estimates); `None` for a passive damper.
    pub control: Option<crate::control::ControlOutput>,
    /// The damper's thermal state after the step (oil temperature, energy and heat so
    /// far); `None` for dampers without a thermal model or with it off.
    pub damper_thermal: Option<ThermalState>,
}

/// Outputs of a step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepOutput {
    /// Time at the end of the step, s.
    pub time_s: f64,
    /// Corners in fl, fr, rl, rr order (only those the vehicle has).
    pub corners: Vec<CornerOutput>,
}

struct JointFrame {
    body1: RigidBodyHandle,
    body2: RigidBodyHandle,
    frame1: Pose,
}

impl JointFrame {
    /// World joint frame on body 1: (origin, free axis).
    fn world(&self, bodies: &RigidBodySet) -> (DVec3, DVec3) {
        let f = *bodies[self.body1].position() * self.frame1;
        (f.translation, f.rotation * DVec3::X)
    }
}

/// A steering joint, merged: its frame in the carrier body and its axis.
struct Steer {
    origin: Pose,
    axis: DVec3,
    /// The URDF joint's limits (lower, upper), rad: the rack's ends, where the road-wheel
    /// angle stops whatever the program asks.
    limits_rad: Option<(f64, f64)>,
}

/// A wheel, merged into the carrier body: its joint frame in the carrier body, axle in
/// that frame, spin inertia and the spin state.
struct Wheel {
    frame: Pose,
    axle: DVec3,
    spin_inertia_kg_m2: f64,
    bearing_damping: f64,
    bearing_friction: f64,
    spin_rad_s: f64,
}

/// A corner that follows its linkage: the carrier slides along a straight joint in the
/// direction of the design wheel centre's path, and the linkage's table gives, at the
/// travel, the spring and damper lengths and motion ratios (forces), the carrier's
/// rotation and wheel-centre displacement (the wheel's pose for the tyre) and their rates
/// (the virtual work of the tyre's wrench on the travel).
struct KinematicCorner {
    table: TravelTable,
    /// Wheel-centre vertical travel per unit joint travel.
    travel_per_joint: f64,
    /// The joint direction in the vehicle frame (unit).
    axis_vehicle: DVec3,
    /// Spring and damper lengths at design, m.
    design_spring_m: f64,
    design_damper_m: f64,
    /// Vehicle frame → carrier body frame.
    to_carrier: DQuat,
    /// The design wheel centre in the carrier body frame, m.
    center_body: DVec3,
}

struct Corner {
    id: CornerId,
    suspension: JointFrame,
    kinematic: Option<KinematicCorner>,
    /// The wheel's pose in the carrier body from the linkage at the current travel
    /// (identity for a slider corner).
    linkage_pose: Pose,
    /// The wheel joint frame in the carrier body at the current travel and steering
    /// ([`Corner::wheel_frame`]), set by the suspension stage.
    wheel_pose: Option<Pose>,
    steer: Option<Steer>,
    wheel: Option<Wheel>,
    steer_rad: f64,
    damper: Arc<dyn Damper>,
    damper_center_m: f64,
    cfg_index: usize,
    tire_state: TireState,
    /// The tyre's effective rolling radius at the last step with load, m.
    rolling_radius_m: f64,
    /// The damper's lumped thermal model and state, when it has one and it is on.
    thermal: Option<(ThermalSpec, ThermalState)>,
    /// The semi-active damper's controller, sensors and actuator.
    control: Option<crate::control::CornerController>,
    /// The chassis' velocity at the suspension's anchor at the last step (the
    /// accelerometer's motion), world, m/s.
    prev_anchor_velocity_w: Option<DVec3>,
    /// The suspension joint's rates over the last steps (for the rate at the step's end)
    /// and the damper's dissipative force at the last step (for the work it did over it).
    joint_rates: crate::integration::StepRates,
    prev_damper_force_n: Option<f64>,
    /// The damper's own oil temperature (without the heat model), °C.
    own_oil_c: f64,
}

/// How the dampers' oil temperature evolves in a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamperHeat {
    /// Ambient air temperature, °C.
    pub ambient_c: f64,
    /// Oil temperature at the start, °C.
    pub initial_oil_c: f64,
    /// `false`: the oil stays at its initial temperature (the dampers' heat is not
    /// modelled).
    pub enabled: bool,
    /// `false`: no heat leaves the damper (adiabatic; for energy-balance checks).
    pub convection: bool,
}

impl Corner {
    /// Wheel joint frame in the carrier body at the travel and steering angle of the last
    /// suspension stage.
    fn wheel_frame(&self) -> Option<Pose> {
        self.wheel_pose
    }

    /// Wheel joint frame in the carrier body from the linkage pose and steering angle.
    fn compute_wheel_frame(&self) -> Option<Pose> {
        let w = self.wheel.as_ref()?;
        Some(
            self.linkage_pose
                * match &self.steer {
                    Some(s) => {
                        s.origin
                            * Pose::from_rotation(DQuat::from_axis_angle(s.axis, self.steer_rad))
                            * s.origin.inverse()
                            * w.frame
                    }
                    None => w.frame,
                },
        )
    }
}

/// What an anti-roll bar needs of a corner: travel, joint axis, carrier point, chassis
/// body, carrier body.
type ArbCorner = (f64, DVec3, DVec3, RigidBodyHandle, RigidBodyHandle);

struct ExtraJoint {
    frame: JointFrame,
    prismatic: bool,
    damping: f64,
    friction: f64,
}

/// A vehicle in a rapier world.
pub struct VehicleWorld {
    /// The rapier world.
    pub world: PhysicsWorld,
    /// The vehicle.
    pub config: VehicleConfig,
    /// Bodies and joints by URDF name.
    pub model: BuiltModel,
    chassis: RigidBodyHandle,
    corners: Vec<Corner>,
    extras: Vec<ExtraJoint>,
    /// Simulated time, s.
    pub time_s: f64,
    body_names: Vec<(RigidBodyHandle, String)>,
    /// Every rapier joint by URDF name, in name order (for the constraint check).
    joint_list: Vec<(String, ImpulseJointHandle)>,
    /// Damper heat, when on.
    heat: Option<DamperHeat>,
    /// The road's travel under the model at the last step, m.
    prev_travel_m: Option<f64>,
    /// Tyre–road contact model.
    contact_mode: ContactMode,
    /// The tyres stand on floating pads: no in-plane tyre force (settling at standstill).
    floating_pads: bool,
}

/// Which tyre–road contact a run uses ([`crate::contact`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactMode {
    /// Road height and normal under the wheel centre (cheap; smooth roads).
    Point,
    /// Schmeitz's tandem elliptical cams with the tyre's own parameters.
    #[default]
    Enveloping,
}

/// Rapier solver iterations used for the vehicle (joint accuracy against cost; see the
/// speed notes in `docs/vehicle_model.md`).
pub const SOLVER_ITERATIONS: usize = 1;

fn solver_iterations() -> usize {
    std::env::var("VSASIM_SOLVER_ITERATIONS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SOLVER_ITERATIONS)
}

impl VehicleWorld {
    /// Build the vehicle with its chassis frame at `chassis_pose`, dampers as given per
    /// corner (fl, fr, rl, rr order of the config's corners).
    pub fn new(
        config: VehicleConfig,
        dampers: Vec<Arc<dyn Damper>>,
        chassis_pose: Pose,
        dt_s: f64,
    ) -> Self {
        let mut world = PhysicsWorld {
            gravity: DVec3::new(0.0, 0.0, -9.81),
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = dt_s;
        world.integration_parameters.num_solver_iterations = solver_iterations();
        let merge: Vec<&str> = config
            .corners
            .iter()
            .flat_map(|c| [c.steering_joint.as_deref(), c.wheel_joint.as_deref()])
            .flatten()
            .collect();
        let zero = config.urdf.zero_poses(Pose::identity());
        let root_pose = chassis_pose * zero[&config.chassis_link].inverse();
        // A corner that follows its linkage slides along the design wheel centre's path
        // (where the carrier's mass is, so that its weight and inertia load the travel as
        // the linkage's would); its suspension joint's axis is set from the hardpoints.
        // The tyre's forces and torques reach the travel through the linkage's virtual
        // work (`tyre_and_wheel`), whatever the joint's direction.
        let tables: Vec<Option<TravelTable>> = config
            .corners
            .iter()
            .map(|c| c.travel_table.clone())
            .collect();
        let mut urdf = config.urdf.clone();
        let chassis_rot = zero[&config.chassis_link].rotation;
        for (c, t) in config.corners.iter().zip(&tables) {
            if let Some(t) = t {
                let a = t.design().wheel_center_rate.normalize();
                let j = urdf
                    .joints
                    .iter_mut()
                    .find(|j| j.name == c.suspension_joint)
                    .expect("validated joint");
                let joint_rot = (zero[&j.parent] * j.origin).rotation;
                j.axis = joint_rot.inverse() * (chassis_rot * DVec3::new(a.x, a.y, a.z));
            }
        }
        let model = build(&urdf, &mut world, root_pose, &merge);
        let joint = |name: &str| {
            config
                .urdf
                .joints
                .iter()
                .find(|j| j.name == name)
                .expect("validated joint")
        };
        let frame_of = |name: &str| -> JointFrame {
            let j = joint(name);
            JointFrame {
                body1: model.bodies[&j.parent],
                body2: model.bodies[&j.child],
                frame1: world
                    .impulse_joints
                    .get(model.joints[name])
                    .expect("joint")
                    .data
                    .local_frame1,
            }
        };
        let mut tables = tables.into_iter();
        let mut corners: Vec<Corner> = config
            .corners
            .iter()
            .zip(dampers)
            .enumerate()
            .map(|(i, (c, damper))| {
                let center = damper
                    .bypass_span_m()
                    .map_or(0.0, |(lo, hi)| 0.5 * (lo + hi));
                let steer = c.steering_joint.as_deref().map(|s| {
                    let j = joint(s);
                    Steer {
                        origin: model.link_offsets[&j.parent] * j.origin,
                        axis: j.axis,
                        limits_rad: j.limits,
                    }
                });
                let wheel = c.wheel_joint.as_deref().map(|w| {
                    let j = joint(w);
                    let link = &config.urdf.links[&j.child];
                    Wheel {
                        frame: model.link_offsets[&j.parent] * j.origin,
                        axle: j.axis,
                        spin_inertia_kg_m2: j.axis.dot(link.inertia * j.axis).max(1e-3),
                        bearing_damping: j.damping,
                        bearing_friction: j.friction,
                        spin_rad_s: 0.0,
                    }
                });
                let suspension = frame_of(&c.suspension_joint);
                let kinematic = tables.next().flatten().map(|table| {
                    let a = table.design().wheel_center_rate.normalize();
                    let d = *table.design();
                    let lo = model.link_offsets[&config.chassis_link].rotation;
                    let vehicle_to_world =
                        world.bodies[model.bodies[&config.chassis_link]].rotation() * lo;
                    let carrier = *world.bodies[suspension.body2].rotation();
                    KinematicCorner {
                        travel_per_joint: a.z,
                        axis_vehicle: DVec3::new(a.x, a.y, a.z),
                        design_spring_m: d.spring_length_m,
                        design_damper_m: d.damper_length_m,
                        to_carrier: carrier.inverse() * vehicle_to_world,
                        center_body: wheel.as_ref().map_or(DVec3::ZERO, |w| w.frame.translation),
                        table,
                    }
                });
                Corner {
                    id: c.id,
                    suspension,
                    kinematic,
                    linkage_pose: Pose::identity(),
                    wheel_pose: None,
                    steer,
                    wheel,
                    steer_rad: 0.0,
                    damper: damper.clone(),
                    damper_center_m: center,
                    cfg_index: i,
                    tire_state: TireState::default(),
                    rolling_radius_m: c.tire.unloaded_radius_m,
                    thermal: None,
                    control: damper
                        .semi_active()
                        .map(|s| crate::control::CornerController::new(s, i as u64)),
                    prev_anchor_velocity_w: None,
                    joint_rates: crate::integration::StepRates::default(),
                    prev_damper_force_n: None,
                    own_oil_c: damper.evaluate(center, 0.0).oil_temperature_c,
                }
            })
            .collect();
        for c in &mut corners {
            c.wheel_pose = c.compute_wheel_frame();
        }
        let extras = config
            .urdf
            .joints
            .iter()
            .filter(|j| {
                model.joints.contains_key(&j.name)
                    && j.kind != UrdfJointKind::Fixed
                    && (j.damping > 0.0 || j.friction > 0.0)
            })
            .filter(|j| !config.corners.iter().any(|c| c.suspension_joint == j.name))
            .map(|j| ExtraJoint {
                frame: frame_of(&j.name),
                prismatic: j.kind == UrdfJointKind::Prismatic,
                damping: j.damping,
                friction: j.friction,
            })
            .collect();
        let chassis = model.bodies[&config.chassis_link];
        let body_names = model
            .owners
            .iter()
            .map(|n| (model.bodies[n], n.clone()))
            .collect();
        let mut joint_list: Vec<(String, ImpulseJointHandle)> =
            model.joints.iter().map(|(n, h)| (n.clone(), *h)).collect();
        joint_list.sort_by(|a, b| a.0.cmp(&b.0));
        Self {
            world,
            config,
            model,
            chassis,
            corners,
            extras,
            time_s: 0.0,
            body_names,
            joint_list,
            heat: None,
            prev_travel_m: None,
            contact_mode: ContactMode::default(),
            floating_pads: false,
        }
    }

    /// Semi-active dampers' controllers see the true motion (`ideal_sensors = true`)
    /// instead of their sensors' estimate.
    pub fn set_ideal_sensors(&mut self, ideal: bool) {
        for c in &mut self.corners {
            if let Some(ctl) = &mut c.control {
                ctl.set_ideal_sensors(ideal);
            }
        }
    }

    /// Does any corner carry a semi-active controller?
    pub fn is_semi_active(&self) -> bool {
        self.corners.iter().any(|c| c.control.is_some())
    }

    /// Chassis body.
    pub fn chassis(&self) -> &RigidBody {
        &self.world.bodies[self.chassis]
    }

    /// Chassis body handle.
    pub fn chassis_handle(&self) -> RigidBodyHandle {
        self.chassis
    }

    /// Corner ids in order.
    pub fn corner_ids(&self) -> Vec<CornerId> {
        self.corners.iter().map(|c| c.id).collect()
    }

    /// The dampers in corner order.
    pub fn dampers(&self) -> Vec<Arc<dyn Damper>> {
        self.corners.iter().map(|c| c.damper.clone()).collect()
    }

    /// Set every body's linear velocity to `v` along world x and the wheels rolling without
    /// slip at their effective rolling radius.
    pub fn set_forward_speed(&mut self, v_m_s: f64) {
        let handles: Vec<RigidBodyHandle> = self.world.bodies.iter().map(|(h, _)| h).collect();
        for h in handles {
            let b = &mut self.world.bodies[h];
            if b.is_dynamic() {
                b.set_linvel(DVec3::new(v_m_s, 0.0, 0.0), true);
                b.set_angvel(DVec3::ZERO, true);
            }
        }
        // Rolling at the effective rolling radius of the settled tyre: no slip, so no
        // start-up force pulse (at the unloaded radius the 2 % slip is about 1.7 kN).
        for c in &mut self.corners {
            c.tire_state.u_m = 0.0;
            c.tire_state.v_m = 0.0;
            if let Some(w) = &mut c.wheel {
                w.spin_rad_s = v_m_s / c.rolling_radius_m;
            }
        }
    }

    /// Pose of a URDF link in the world (merged links follow their body; steering and
    /// wheel spin are not shown in the link pose).
    pub fn link_pose(&self, link: &str) -> Option<Pose> {
        let (h, offset) = self.link_body(link)?;
        Some(self.body_pose(h) * offset)
    }

    /// The rigid body carrying a URDF link and the link's fixed pose in that body, for
    /// callers that look the same link up every step (then [`Self::body_pose`] `* offset`).
    pub fn link_body(&self, link: &str) -> Option<(RigidBodyHandle, Pose)> {
        let h = self.model.bodies.get(link)?;
        Some((*h, self.model.link_offsets[link]))
    }

    /// World pose of a rigid body of this vehicle.
    pub fn body_pose(&self, body: RigidBodyHandle) -> Pose {
        *self.world.bodies[body].position()
    }

    /// Wheel centre of each corner, world, m.
    pub fn wheel_centers(&self) -> Vec<DVec3> {
        self.corners
            .iter()
            .map(|c| {
                let b = &self.world.bodies[c.suspension.body2];
                match c.wheel_frame() {
                    Some(f) => *b.position() * f.translation,
                    None => b.translation(),
                }
            })
            .collect()
    }

    /// Advance one step. `inputs` in corner order. The step is a fixed pipeline (see the
    /// module docs): steering → suspension forces → anti-roll bars → tyre contact → tyre
    /// forces and wheel spin → joint dynamics → integration and checks.
    pub fn step(
        &mut self,
        ground: Ground<'_>,
        inputs: &[CornerInputs],
    ) -> Result<StepOutput, VehicleError> {
        let dt = self.world.integration_parameters.dt;
        let input = |ci: usize| inputs.get(ci).copied().unwrap_or_default();
        self.set_steering(inputs);
        let mut corners = Vec::with_capacity(self.corners.len());
        let mut arb: [Option<ArbCorner>; 4] = [None; 4];
        for ci in 0..self.corners.len() {
            let (co, a) = self.suspension_forces(ci);
            arb[self.corners[ci].id as usize] = Some(a);
            corners.push(co);
        }
        self.anti_roll_bars(&arb);
        // Air speed past the dampers: the chassis' own, plus the road's travel under a
        // guided (quarter-car) model that does not move forward itself.
        let travel = match ground {
            Ground::Road { travel_m, .. } => travel_m,
            Ground::Posts(_) => 0.0,
        };
        let travel_speed = (travel - self.prev_travel_m.replace(travel).unwrap_or(travel)) / dt;
        let speed = self.world.bodies[self.chassis].linvel().length() + travel_speed.abs();
        self.aerodynamics(travel_speed);
        self.damper_heat(&mut corners, speed, dt);
        for (ci, co) in corners.iter_mut().enumerate() {
            let (center, contact) = self.tyre_contact(ci, ground);
            self.tyre_and_wheel(ci, center, &contact, input(ci), dt, co);
        }
        self.joint_dynamics();
        self.integrate()?;
        Ok(StepOutput {
            time_s: self.time_s,
            corners,
        })
    }

    /// Hold the vehicle for its settle (or let it go): the chassis kept from translating
    /// across the ground and from yawing (world x, y and z-rotation locked, as a car tied
    /// to a rig's posts while its pads float), and every body's absolute velocity damped
    /// at `relaxation_rate_1_s` (dynamic relaxation). Rapier applies the damping implicitly
    /// (`v /= 1 + d·dt`), so it adds no step limit, and it vanishes at rest: the state the
    /// settle ends in is the undamped model's equilibrium at the place it started.
    pub fn set_settle_hold(&mut self, on: bool, relaxation_rate_1_s: f64) {
        let rate = if on { relaxation_rate_1_s } else { 0.0 };
        for (_, b) in self.world.bodies.iter_mut() {
            b.set_linear_damping(rate);
            b.set_angular_damping(rate);
        }
        let chassis = &mut self.world.bodies[self.chassis];
        chassis.set_enabled_translations(!on, !on, true, true);
        chassis.set_enabled_rotations(true, true, !on, true);
    }

    /// Stage 1: the road-wheel angle of each steered corner.
    fn set_steering(&mut self, inputs: &[CornerInputs]) {
        for (ci, c) in self.corners.iter_mut().enumerate() {
            if let Some(s) = &c.steer {
                let asked = inputs.get(ci).map_or(0.0, |i| i.steer_rad);
                c.steer_rad = match s.limits_rad {
                    Some((lo, hi)) => asked.clamp(lo, hi),
                    None => asked,
                };
            }
        }
    }

    /// Stage 2: a corner's spring, stop and damper forces from the suspension joint's
    /// travel and rate, applied between chassis and carrier along the joint axis; returns
    /// the corner's output so far and what the anti-roll bar needs.
    fn suspension_forces(&mut self, ci: usize) -> (CornerOutput, ArbCorner) {
        let dt = self.world.integration_parameters.dt;
        let time_s = self.time_s;
        let bodies = &mut self.world.bodies;
        let c = &mut self.corners[ci];
        let cfg = &self.config.corners[c.cfg_index];
        let (anchor, axis) = c.suspension.world(bodies);
        let (b1, b2) = (c.suspension.body1, c.suspension.body2);
        let p2 = bodies[b2].translation();
        let q = (p2 - anchor).dot(axis);
        let w1 = bodies[b1].angvel();
        // The relative velocity of the joint's two frames (body 2's at its origin, where
        // the URDF puts the child frame): not `linvel()`, the centre-of-mass velocity.
        let qd_step = (bodies[b2].velocity_at_point(p2) - bodies[b1].velocity_at_point(anchor))
            .dot(axis)
            + (p2 - anchor).dot(w1.cross(axis));
        // `qd_step` is the rate over the last step (t − dt/2 in the symplectic Euler's
        // staggering); the forces need the rate at t, where the travel is.
        let qd = c.joint_rates.rate_at_step_end(qd_step);
        // Wheel travel s (vertical, bump +), its rate, and what the spring and damper see:
        // their lengths from design and their motion ratios (constant for a slider; from
        // the linkage's table for a corner that follows its hardpoints).
        let (s, sd, per_joint, spring_stroke, damper_stroke, mr_s, mr_d) = match &c.kinematic {
            None => {
                let mr = cfg.motion_ratio;
                (q, qd, 1.0, mr * q, mr * q, mr, mr)
            }
            Some(k) => {
                let s = q * k.travel_per_joint;
                let row = k.table.at(s);
                let r = k.to_carrier
                    * DQuat::from_scaled_axis(v3(&row.rotation_rad))
                    * k.to_carrier.inverse();
                let shift = k.to_carrier * (v3(&row.wheel_center_offset_m) - k.axis_vehicle * q);
                c.linkage_pose = Pose::from_parts(k.center_body + shift - r * k.center_body, r);
                (
                    s,
                    qd * k.travel_per_joint,
                    k.travel_per_joint,
                    k.design_spring_m - row.spring_length_m,
                    k.design_damper_m - row.damper_length_m,
                    row.spring_motion_ratio,
                    row.damper_motion_ratio,
                )
            }
        };
        c.wheel_pose = c.compute_wheel_frame();
        let x_d = c.damper_center_m + cfg.piston_offset_m - damper_stroke;
        let v_d = -mr_d * sd;
        let v_d_step = -mr_d * qd_step * per_joint;
        let (ds, control) = match &mut c.control {
            // Stage 2a, `semi_active_control`: the corner's true motion to the sensors;
            // the controller's valve position sets the damper's force.
            Some(ctl) => {
                let v_anchor = bodies[b1].velocity_at_point(anchor);
                let acc = c
                    .prev_anchor_velocity_w
                    .map_or(DVec3::ZERO, |p| (v_anchor - p) / dt);
                c.prev_anchor_velocity_w = Some(v_anchor);
                let up_b = *bodies[b1].rotation() * DVec3::Z;
                let g = 9.81;
                let motion = crate::control::TrueMotion {
                    time_s,
                    body_velocity_m_s: v_anchor.z,
                    body_accel_m_s2: acc.z,
                    accelerometer_m_s2: (acc + DVec3::Z * g).dot(up_b) - g,
                    damper_position_m: x_d,
                    damper_velocity_m_s: v_d,
                    motion_ratio: mr_d,
                };
                let t = c
                    .thermal
                    .as_ref()
                    .map_or(c.own_oil_c, |(_, t)| t.temperature_c);
                let (ds, out) = ctl.step(&motion, dt, &*c.damper, t);
                (ds, Some(out))
            }
            None => (
                match &c.thermal {
                    Some((_, t)) => c.damper.evaluate_at_temperature(x_d, v_d, t.temperature_c),
                    None => c.damper.evaluate(x_d, v_d),
                },
                None,
            ),
        };
        let spring = cfg.spring_preload_n + cfg.spring_rate_n_m * spring_stroke;
        let stop = cfg.stops.force_n(s);
        // The generalised force along the wheel travel (virtual work: a length L(s) with
        // tension T does T·(−dL/ds) per unit travel), then along the joint.
        let f_travel = mr_d * ds.force_n - mr_s * spring - stop;
        let f_axis = f_travel * per_joint;
        bodies[b2].add_force_at_point(axis * f_axis, p2, true);
        bodies[b1].add_force_at_point(-axis * f_axis, p2, true);
        let hydraulic_n = ds.force_n - ds.gas_force_n;
        let co = CornerOutput {
            suspension_travel_m: s,
            suspension_velocity_m_s: sd,
            damper_position_m: x_d,
            damper_velocity_m_s: v_d,
            damper: ds,
            spring_force_n: spring,
            stop_force_n: stop,
            suspension_force_n: f_travel,
            // The work the last step's force did over the last step: what the integrator
            // took out of the motion (the force at t times the rate at t would count the
            // rate's correction as work).
            damper_power_w: c
                .prev_damper_force_n
                .replace(hydraulic_n)
                .map_or(hydraulic_n * v_d, |f| f * v_d_step),
            control,
            ..CornerOutput::default()
        };
        (co, (s, axis * per_joint, p2, b1, b2))
    }

    /// Stage 3a: the dampers' oil temperature: each step's dissipated power heats oil and
    /// tubes, convection to the air (with the vehicle's speed) cools them
    /// ([`crate::damper::ThermalState`]); the next step's damper forces use it.
    fn damper_heat(&mut self, corners: &mut [CornerOutput], speed: f64, dt: f64) {
        let Some(heat) = self.heat else {
            return;
        };
        for (c, co) in self.corners.iter_mut().zip(corners.iter_mut()) {
            if let Some((spec, state)) = &mut c.thermal {
                let g = if heat.convection {
                    spec.conductance_w_k(speed)
                } else {
                    0.0
                };
                state.step(spec, co.damper_power_w, heat.ambient_c, g, dt);
                co.damper_thermal = Some(*state);
            }
        }
    }

    /// Stand the tyres on floating pads (`true`): no in-plane tyre forces, the contact
    /// patches free to move in the road plane, as a K&C rig settles a car. A car settled
    /// at standstill on gripping tyres is held off its free ride height by the tyres'
    /// scrub stiffness wherever the contact point moves sideways or fore-aft with travel
    /// (roll centre above ground, anti-geometry), and springs to it when it sets off.
    pub fn set_floating_pads(&mut self, on: bool) {
        self.floating_pads = on;
    }

    /// Choose the tyre–road contact model (default enveloping).
    pub fn set_contact_mode(&mut self, mode: ContactMode) {
        self.contact_mode = mode;
    }

    /// Set how the dampers' oil temperature evolves, from the start state.
    pub fn set_damper_heat(&mut self, heat: DamperHeat) {
        self.heat = heat.enabled.then_some(heat);
        for c in &mut self.corners {
            c.thermal = if heat.enabled {
                c.damper
                    .thermal()
                    .map(|spec| (spec, ThermalState::new(heat.initial_oil_c)))
            } else {
                None
            };
        }
    }

    /// Stage 3a: aerodynamic drag and axle lift ([`crate::aero`]) on the chassis, at the air
    /// speed of its horizontal velocity (no wind; plus `travel_speed_m_s` along x for a
    /// guided model, whose road moves under it): drag at the chassis' centre of mass
    /// against that velocity (as Chrono's `ChChassis::SetAerodynamicDrag`), each axle's
    /// lift along the chassis' up axis at the mean position of the axle's wheel carriers,
    /// so that it takes exactly that force off the axle's tyres in a steady state.
    fn aerodynamics(&mut self, travel_speed_m_s: f64) {
        let Some(aero) = self.config.aero else {
            return;
        };
        let bodies = &mut self.world.bodies;
        let v = bodies[self.chassis].linvel() + DVec3::X * travel_speed_m_s;
        let v_air = DVec3::new(v.x, v.y, 0.0);
        let speed = v_air.length();
        if speed <= 0.0 {
            return;
        }
        let f = aero.forces(speed);
        let up = *bodies[self.chassis].rotation() * DVec3::Z;
        let axle = |front: bool| {
            let pts: Vec<DVec3> = self
                .corners
                .iter()
                .filter(|c| c.id.is_front() == front)
                .map(|c| bodies[c.suspension.body2].translation())
                .collect();
            (!pts.is_empty()).then(|| pts.iter().copied().sum::<DVec3>() / pts.len() as f64)
        };
        let (pf, pr) = (axle(true), axle(false));
        let ch = &mut bodies[self.chassis];
        ch.add_force(-v_air / speed * f.drag_n, true);
        for (p, lift) in [(pf, f.lift_front_n), (pr, f.lift_rear_n)] {
            if let Some(p) = p {
                ch.add_force_at_point(up * lift, p, true);
            }
        }
    }

    /// Stage 3: anti-roll bars: F = k (s_left − s_right) on the wheel travels pushes the
    /// more compressed wheel down and the other up, reacted by the chassis (along each
    /// joint as a generalised force).
    fn anti_roll_bars(&mut self, arb: &[Option<ArbCorner>; 4]) {
        let bodies = &mut self.world.bodies;
        for (l, r, k) in [
            (0, 1, self.config.anti_roll_bar_front_n_m),
            (2, 3, self.config.anti_roll_bar_rear_n_m),
        ] {
            if let (Some(a), Some(b), true) = (arb[l], arb[r], k > 0.0) {
                let f = k * (a.0 - b.0);
                for (s, sign) in [(a, -1.0), (b, 1.0)] {
                    bodies[s.4].add_force_at_point(s.1 * (sign * f), s.2, true);
                    bodies[s.3].add_force_at_point(s.1 * (-sign * f), s.2, true);
                }
            }
        }
    }

    /// Stage 4: the wheel centre (world) and the ground under it ([`crate::contact`]):
    /// the point under the centre, or the tandem cams along the wheel's heading, sized by
    /// the tyre's deflection over the point contact.
    fn tyre_contact(&self, ci: usize, ground: Ground<'_>) -> (DVec3, Contact) {
        let c = &self.corners[ci];
        let b = &self.world.bodies[c.suspension.body2];
        let center = c
            .wheel_frame()
            .map_or(b.translation(), |f| *b.position() * f.translation);
        let contact = match ground {
            Ground::Road { road, travel_m } => {
                let (x, y) = (center.x + travel_m, center.y);
                match self.contact_mode {
                    ContactMode::Point => crate::contact::point_contact(road, x, y),
                    ContactMode::Enveloping => {
                        let tire = &self.config.corners[c.cfg_index].tire;
                        let axle = match (&c.wheel, c.wheel_frame()) {
                            (Some(w), Some(f)) => b.rotation() * (f.rotation * w.axle),
                            _ => DVec3::Y,
                        };
                        let fwd = axle.cross(DVec3::Z);
                        let h = DVec2::new(fwd.x, fwd.y).normalize_or(DVec2::X);
                        // The vertical deflection over the road under the centre only
                        // sizes the cams' spacing (the contact length).
                        let deflection = tire.unloaded_radius_m - (center.z - road.height_m(x, y));
                        tire.tandem_cams(deflection).contact(road, x, y, [h.x, h.y])
                    }
                }
            }
            Ground::Posts(z) => Contact::flat(z[ci]),
        };
        (center, contact)
    }

    /// Stage 5: tyre forces from the contact, applied to the carrier (lateral and normal at
    /// the contact point, longitudinal at the wheel centre, whose moment about the axle
    /// drives the spin); the wheel spin integrates drive, brake (with stiction), bearing
    /// friction, rolling resistance and tyre torque; brake and bearing torques react on the
    /// carrier, drive on the chassis; the spinning wheel's gyroscopic moment acts on the
    /// carrier.
    fn tyre_and_wheel(
        &mut self,
        ci: usize,
        center: DVec3,
        ground: &Contact,
        inp: CornerInputs,
        dt: f64,
        co: &mut CornerOutput,
    ) {
        let chassis = self.chassis;
        let bodies = &mut self.world.bodies;
        let c = &mut self.corners[ci];
        let cfg = &self.config.corners[c.cfg_index];
        let b2 = c.suspension.body2;
        let carrier = *bodies[b2].position();
        let wf = c.wheel_frame();
        let h = ground.height_m;
        let n = DVec3::from_array(ground.normal);
        let p = &cfg.tire;
        let height = ground.distance_m(center.to_array());
        let deflection = p.unloaded_radius_m - height;
        // The wheel moves with the linkage, not with the carrier's straight joint: its
        // velocity and spin add the linkage's motion relative to the joint's (the same
        // Jacobian that turns the tyre's wrench into the travel's force below, so the
        // tyre's power on the travel is its force times the velocity it slips with).
        // (joint axis, wheel-centre rate, angular rate, travel per joint travel), world.
        let linkage = c.kinematic.as_ref().map(|k| {
            let (_, axis) = c.suspension.world(bodies);
            let row = k.table.at(co.suspension_travel_m);
            let to_world = carrier.rotation * k.to_carrier;
            (
                axis,
                to_world * v3(&row.wheel_center_rate),
                to_world * v3(&row.angular_rate_rad_per_m),
                k.travel_per_joint,
            )
        });
        let (dv, dw) = match linkage {
            Some((axis, v_rate, w_rate, per_joint)) => {
                // The travel's rate over the last step, as the body velocities it adds to
                // (not the rate at the step's end the damper uses).
                let sd = c.joint_rates.last_step_rate().unwrap_or(0.0) * per_joint;
                (v_rate * sd - axis * (sd / per_joint), w_rate * sd)
            }
            None => (DVec3::ZERO, DVec3::ZERO),
        };
        let v_c = bodies[b2].velocity_at_point(center) + dv;
        let w_c = bodies[b2].angvel() + dw;
        let axle = match (&c.wheel, wf) {
            (Some(w), Some(f)) => carrier.rotation * (f.rotation * w.axle),
            _ => DVec3::ZERO,
        };
        let e_x = axle.cross(n).normalize_or_zero();
        let e_y = n.cross(e_x);
        let spin_abs = c
            .wheel
            .as_ref()
            .map_or(0.0, |w| w.spin_rad_s + w_c.dot(axle));
        // Longitudinal slip from the wheel centre and the spin (which includes the
        // carrier's rotation about the axle); lateral slip at the contact point, which the
        // body's roll rate moves sideways by p·h.
        let contact = DVec3::from_array(ground.point_m(center.to_array()));
        let v_contact = bodies[b2].velocity_at_point(contact) + dv + dw.cross(contact - center);
        let kin = ContactKinematics {
            deflection_m: deflection,
            vx_m_s: v_c.dot(e_x),
            vy_m_s: v_contact.dot(e_y),
            spin_rad_s: spin_abs,
            friction: ground.friction,
            // ISO inclination: the axle (pointing left) tipping up at its left end tilts
            // the wheel top to the right, γ > 0.
            camber_rad: axle.dot(n).clamp(-1.0, 1.0).asin(),
        };
        let mut tf = tire::step(p, &mut c.tire_state, &kin, dt);
        if self.floating_pads {
            // As on a K&C rig's floating pads: the patch moves freely in the road plane
            // (the carcass keeps no in-plane deflection; its radial one stays).
            c.tire_state.u_m = 0.0;
            c.tire_state.v_m = 0.0;
            tf.fx_n = 0.0;
            tf.fy_n = 0.0;
            tf.mz_nm = 0.0;
        }
        if tf.fz_n > 0.0 {
            c.rolling_radius_m = tf.rolling_radius_m;
        }
        // The external wrench on carrier and wheel for the travel's virtual work: the tyre's
        // force at the contact point, its moments, the drive shaft's torque on the wheel
        // (reacted by the chassis: an inboard differential) and the spinning wheel's
        // gyroscopic moment. Brake and bearing torques act between wheel and carrier
        // (outboard brakes): they do no work on the travel.
        let (force, torque) = match &mut c.wheel {
            Some(w) => {
                bodies[b2].add_force_at_point(e_y * tf.fy_n + n * tf.fz_n, contact, true);
                bodies[b2].add_force_at_point(e_x * tf.fx_n, center, true);
                bodies[b2].add_torque(n * tf.mz_nm, true);
                let i_s = w.spin_inertia_kg_m2;
                let free = inp.drive_torque_nm + tf.rolling_moment_nm
                    - w.bearing_damping * w.spin_rad_s
                    - tf.fx_n * height;
                let resist = inp.brake_torque_nm + w.bearing_friction;
                let omega_free = w.spin_rad_s + dt * free / i_s;
                let cap = dt * resist / i_s;
                let (omega_new, t_resist) = if omega_free.abs() <= cap {
                    (0.0, -omega_free * i_s / dt)
                } else {
                    (
                        omega_free - cap.copysign(omega_free),
                        -resist.copysign(omega_free),
                    )
                };
                w.spin_rad_s = omega_new;
                let gyro = -w_c.cross(axle * (i_s * w.spin_rad_s));
                bodies[b2].add_torque(
                    axle * (-t_resist + w.bearing_damping * w.spin_rad_s) + gyro,
                    true,
                );
                bodies[chassis].add_torque(-axle * inp.drive_torque_nm, true);
                co.wheel_spin_rad_s = w.spin_rad_s;
                (
                    e_x * tf.fx_n + e_y * tf.fy_n + n * tf.fz_n,
                    n * tf.mz_nm + axle * (inp.drive_torque_nm + tf.rolling_moment_nm) + gyro,
                )
            }
            None => {
                tf.fx_n = 0.0;
                tf.fy_n = 0.0;
                tf.rolling_moment_nm = 0.0;
                tf.mz_nm = 0.0;
                bodies[b2].add_force_at_point(n * tf.fz_n, contact, true);
                (n * tf.fz_n, DVec3::ZERO)
            }
        };
        if let Some((axis, v_rate, w_rate, per_joint)) = linkage {
            // The linkage's share of the wrench (virtual work): a corner that follows its
            // hardpoints moves its wheel centre at v_c and turns its carrier at ω per unit
            // travel, so the wrench's generalised force on the travel is
            // Q = F·(v_c + ω × (p − c)) + T·ω. The carrier's straight joint passes the
            // force along its axis, F·a, and reacts the rest; the difference is added
            // along the joint, equal and opposite on chassis and carrier (an internal
            // force: the car's total wrench is unchanged). Drive then loads the
            // suspension through the wheel centre's path (anti-squat), braking through
            // the contact point's (anti-dive, anti-lift), as a linkage does.
            let q_travel = force.dot(v_rate + w_rate.cross(contact - center)) + torque.dot(w_rate);
            let extra = q_travel * per_joint - force.dot(axis);
            let p2 = bodies[b2].translation();
            bodies[b2].add_force_at_point(axis * extra, p2, true);
            bodies[c.suspension.body1].add_force_at_point(-axis * extra, p2, true);
            co.linkage_force_n = extra / per_joint;
        }
        co.tire = tf;
        co.road_height_m = h;
        co.wheel_center_m = center.to_array();
        co.contact_point_m = contact.to_array();
        co.tire_force_w_n = force.to_array();
    }

    /// Stage 6: URDF `<dynamics>` damping and friction of the other moving joints.
    fn joint_dynamics(&mut self) {
        let bodies = &mut self.world.bodies;
        for e in &self.extras {
            let (anchor, axis) = e.frame.world(bodies);
            let (b1, b2) = (e.frame.body1, e.frame.body2);
            if e.prismatic {
                let rate = (bodies[b2].linvel() - bodies[b1].velocity_at_point(anchor)).dot(axis);
                let f = -e.damping * rate - e.friction * (rate / 1e-3).tanh();
                let p2 = bodies[b2].translation();
                bodies[b2].add_force_at_point(axis * f, p2, true);
                bodies[b1].add_force_at_point(-axis * f, p2, true);
            } else {
                let rate = (bodies[b2].angvel() - bodies[b1].angvel()).dot(axis);
                let t = -e.damping * rate - e.friction * (rate / 1e-2).tanh();
                bodies[b2].add_torque(axis * t, true);
                bodies[b1].add_torque(-axis * t, true);
            }
        }
    }

    /// Stage 7: rapier integrates one step; every body's state and every wheel spin is
    /// checked for non-finite values; forces and torques are cleared (`reset_forces` *and*
    /// `reset_torques`: the first does not clear torques from `add_force_at_point`).
    fn integrate(&mut self) -> Result<(), VehicleError> {
        self.world.step();
        self.time_s += self.world.integration_parameters.dt;
        for (h, name) in &self.body_names {
            let b = &mut self.world.bodies[*h];
            if !(b.translation().is_finite() && b.linvel().is_finite() && b.angvel().is_finite()) {
                return Err(VehicleError::NonFinite {
                    body: name.clone(),
                    time_s: self.time_s,
                });
            }
            b.reset_forces(false);
            b.reset_torques(false);
        }
        for c in &self.corners {
            if c.wheel.as_ref().is_some_and(|w| !w.spin_rad_s.is_finite()) {
                return Err(VehicleError::NonFinite {
                    body: format!("{} wheel spin", c.id.as_str()),
                    time_s: self.time_s,
                });
            }
        }
        Ok(())
    }

    /// The largest joint constraint violation: distance between the two bodies' joint
    /// frames along the joint's locked linear directions, with the joint's name, m.
    pub fn max_joint_error_m(&self) -> (&str, f64) {
        let mut worst = ("", 0.0f64);
        for (name, h) in &self.joint_list {
            let Some(j) = self.world.impulse_joints.get(*h) else {
                continue;
            };
            let b1 = &self.world.bodies[j.body1()];
            let b2 = &self.world.bodies[j.body2()];
            let f1 = *b1.position() * j.data.local_frame1;
            let f2 = *b2.position() * j.data.local_frame2;
            let d = f1.rotation.inverse() * (f2.translation - f1.translation);
            let locked = j.data.locked_axes;
            let mut e2 = 0.0;
            for (axis, c) in [
                (JointAxesMask::LIN_X, d.x),
                (JointAxesMask::LIN_Y, d.y),
                (JointAxesMask::LIN_Z, d.z),
            ] {
                if locked.contains(axis) {
                    e2 += c * c;
                }
            }
            let e = e2.sqrt();
            if e > worst.1 {
                worst = (name.as_str(), e);
            }
        }
        worst
    }

    /// Kinetic energy of the vehicle's bodies relative to the chassis' rigid motion (each
    /// body's translation against the chassis velocity at its centre of mass, plus every
    /// body's rotational energy), J. Steady driving keeps it near zero; wheel hop and body
    /// shake raise it; a diverging step makes it grow without bound.
    pub fn relative_kinetic_energy_j(&self) -> f64 {
        let c = &self.world.bodies[self.chassis];
        let mut e = 0.0;
        for (h, _) in &self.body_names {
            let b = &self.world.bodies[*h];
            if !b.is_dynamic() {
                continue;
            }
            let m = b.mass();
            let v = b.linvel();
            let rotational = b.kinetic_energy() - 0.5 * m * v.length_squared();
            let rel = if *h == self.chassis {
                0.0
            } else {
                0.5 * m * (v - c.velocity_at_point(b.center_of_mass())).length_squared()
            };
            e += rel + rotational.max(0.0);
        }
        e
    }

    /// Chassis attitude (roll, pitch, yaw), rad (ZYX Euler angles, ISO 8855).
    pub fn attitude_rad(&self) -> (f64, f64, f64) {
        let (yaw, pitch, roll) = self.chassis().rotation().to_euler(EulerRot::ZYX);
        (roll, pitch, yaw)
    }
}
