//! Suspension kinematics from hardpoints: the wheel carrier (upright) of a double wishbone
//! or a MacPherson strut as a rigid body held by its links, solved for its pose at each
//! wheel travel, and the K&C quantities a rig reports — camber, toe, wheel-centre path,
//! track change, spring and damper motion ratios, front- and side-view instant centres,
//! roll-centre height, anti-dive/anti-squat. Pure geometry: no rapier types.
//!
//! Conventions (those of Adams/Car and Chrono templates): vehicle frame, ISO 8855 (x
//! forward, y left, z up), metres; hardpoints given for the left side, the right side is
//! their mirror image (y → −y). Travel is the wheel centre's vertical displacement from
//! design, positive in bump. Camber is negative with the wheel's top leaning inboard; toe is
//! positive toe-in.
//!
//! The carrier's six pose coordinates (rotation vector about the design wheel centre, and
//! translation) are found by Newton's method from six equations: five constraints and the
//! travel. A double wishbone is five ball-jointed links (two per A-arm, the tie rod): each
//! keeps its carrier point at a fixed distance from its chassis point. A MacPherson strut has
//! the lower arm (two links), the tie rod, and the strut: the strut axis, fixed in the
//! carrier, passes through the top mount (two equations). Velocities come from the same
//! equations' Jacobian (d pose / d travel).

pub mod table;

use nalgebra::{Matrix6, Rotation3, Vector3, Vector6};

pub use table::{TravelRow, TravelTable};

/// A point or vector, m.
pub type P3 = Vector3<f64>;

/// Errors of the kinematic solve.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum KinematicsError {
    /// No pose satisfies the links at this travel (the linkage locks or comes apart).
    #[error(
        "the linkage has no position at {travel_m:.4} m of wheel travel (residual {residual:.2e} m): the travel is beyond what the hardpoints allow"
    )]
    NoSolution {
        /// Wheel travel, m.
        travel_m: f64,
        /// Remaining constraint error, m.
        residual: f64,
    },
    /// The constraints do not determine the carrier's pose (singular Jacobian).
    #[error(
        "the hardpoints do not determine the wheel carrier's position (links parallel or coincident)"
    )]
    Singular,
}

/// One constraint on the carrier, with its points at design.
#[derive(Debug, Clone, PartialEq)]
enum Constraint {
    /// A ball-jointed link of fixed length between a chassis point and a carrier point.
    Link {
        chassis: P3,
        carrier: P3,
        length: f64,
    },
    /// The strut: the line through `lower` along `axis` (both fixed in the carrier) passes
    /// through the chassis point `top`; `e1`, `e2` span the plane normal to the axis.
    Strut { top: P3, lower: P3, e1: P3, e2: P3 },
}

/// Where the lower end of a spring or damper is mounted.
#[derive(Debug, Clone, PartialEq)]
pub enum MountBody {
    /// On the wheel carrier (a MacPherson strut).
    Carrier,
    /// On an arm pivoting about the chassis axis `pivot_a`–`pivot_b`, whose outer ball
    /// joint is the carrier point `outer` (a spring on the lower wishbone).
    Arm {
        /// First chassis pivot, m.
        pivot_a: P3,
        /// Second chassis pivot, m.
        pivot_b: P3,
        /// The arm's ball joint on the carrier, m.
        outer: P3,
    },
}

/// A spring or damper between a chassis point and a point on the carrier or an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Mount {
    /// Chassis end, m.
    pub chassis: P3,
    /// Lower end at design, m.
    pub lower: P3,
    /// What carries the lower end.
    pub on: MountBody,
}

/// Hardpoints of a double wishbone (left side), m.
#[derive(Debug, Clone, PartialEq)]
pub struct DoubleWishbone {
    /// Lower arm front chassis pivot.
    pub lca_front: P3,
    /// Lower arm rear chassis pivot.
    pub lca_rear: P3,
    /// Lower arm ball joint on the upright.
    pub lca_outer: P3,
    /// Upper arm front chassis pivot.
    pub uca_front: P3,
    /// Upper arm rear chassis pivot.
    pub uca_rear: P3,
    /// Upper arm ball joint on the upright.
    pub uca_outer: P3,
    /// Tie rod (toe link) inner end.
    pub tierod_inner: P3,
    /// Tie rod outer end on the upright.
    pub tierod_outer: P3,
    /// Wheel centre.
    pub wheel_center: P3,
    /// Spring chassis end and its end on the lower arm.
    pub spring: (P3, P3),
    /// Damper chassis end and its end on the lower arm.
    pub damper: (P3, P3),
}

/// Hardpoints of a MacPherson strut (left side), m.
#[derive(Debug, Clone, PartialEq)]
pub struct MacPherson {
    /// Lower arm front chassis pivot.
    pub lca_front: P3,
    /// Lower arm rear chassis pivot.
    pub lca_rear: P3,
    /// Lower arm ball joint on the upright.
    pub lca_outer: P3,
    /// Strut top mount on the body (also the spring's and damper's chassis end).
    pub strut_top: P3,
    /// Strut's lower point on the upright (spring and damper lower end).
    pub strut_lower: P3,
    /// Tie rod inner end.
    pub tierod_inner: P3,
    /// Tie rod outer end on the upright.
    pub tierod_outer: P3,
    /// Wheel centre.
    pub wheel_center: P3,
}

/// A corner's linkage: constraints, wheel, spring and damper, at design.
#[derive(Debug, Clone, PartialEq)]
pub struct Linkage {
    constraints: Vec<Constraint>,
    /// Wheel centre at design, m.
    pub wheel_center: P3,
    /// Outboard unit spin axis at design.
    pub spin_axis: P3,
    /// Spring mounting.
    pub spring: Mount,
    /// Damper mounting.
    pub damper: Mount,
    /// +1 for a left corner, −1 for a right one.
    pub side: f64,
}

/// Carrier pose relative to design: a point `p` of the carrier moves to
/// `R (p − c0) + c0 + t`, with `c0` the design wheel centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarrierPose {
    /// Rotation vector, rad.
    pub rotation: P3,
    /// Translation of the wheel centre, m.
    pub translation: P3,
}

impl Default for CarrierPose {
    fn default() -> Self {
        Self {
            rotation: P3::zeros(),
            translation: P3::zeros(),
        }
    }
}

/// The K&C quantities of one corner at one travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerState {
    /// Wheel travel, m (bump positive).
    pub travel_m: f64,
    /// Wheel centre, m.
    pub wheel_center_m: P3,
    /// Contact point (wheel plane at `radius` below the centre), m.
    pub contact_m: P3,
    /// Camber, rad (negative: top inboard).
    pub camber_rad: f64,
    /// Toe, rad (positive: toe-in).
    pub toe_rad: f64,
    /// Spring length, m.
    pub spring_length_m: f64,
    /// Damper length, m.
    pub damper_length_m: f64,
    /// Spring motion ratio −d(spring length)/d(travel).
    pub spring_motion_ratio: f64,
    /// Damper motion ratio −d(damper length)/d(travel).
    pub damper_motion_ratio: f64,
    /// Front-view instant centre (y, z), m (infinite when the carrier does not rotate
    /// about x).
    pub front_view_ic_m: (f64, f64),
    /// Side-view instant centre (x, z), m.
    pub side_view_ic_m: (f64, f64),
    /// The carrier's angular velocity per unit travel, rad/m.
    pub angular_rate_rad_per_m: P3,
    /// The wheel centre's velocity per unit travel (z component 1).
    pub wheel_center_rate: P3,
}

impl CornerState {
    /// The instantaneous screw axis of the carrier's motion, (point, unit direction): the
    /// point is the axis' nearest to the wheel centre. `None` without rotation.
    pub fn instant_axis(&self) -> Option<(P3, P3)> {
        let w = self.angular_rate_rad_per_m;
        let n2 = w.norm_squared();
        if n2 < 1e-18 {
            return None;
        }
        Some((
            self.wheel_center_m + w.cross(&self.wheel_center_rate) / n2,
            w / n2.sqrt(),
        ))
    }
}

fn rot(v: &P3) -> Rotation3<f64> {
    Rotation3::new(*v)
}

fn normal_pair(u: &P3) -> (P3, P3) {
    let helper = if u.x.abs() < 0.9 { P3::x() } else { P3::y() };
    let e1 = u.cross(&helper).normalize();
    let e2 = u.cross(&e1);
    (e1, e2)
}

fn mirror(p: &P3) -> P3 {
    P3::new(p.x, -p.y, p.z)
}

impl DoubleWishbone {
    /// The linkage of the left corner (`left`) or of its mirror image.
    pub fn linkage(&self, left: bool) -> Linkage {
        let m = |p: &P3| if left { *p } else { mirror(p) };
        let link = |c: &P3, u: &P3| Constraint::Link {
            chassis: m(c),
            carrier: m(u),
            length: (m(c) - m(u)).norm(),
        };
        let arm = MountBody::Arm {
            pivot_a: m(&self.lca_front),
            pivot_b: m(&self.lca_rear),
            outer: m(&self.lca_outer),
        };
        Linkage {
            constraints: vec![
                link(&self.lca_front, &self.lca_outer),
                link(&self.lca_rear, &self.lca_outer),
                link(&self.uca_front, &self.uca_outer),
                link(&self.uca_rear, &self.uca_outer),
                link(&self.tierod_inner, &self.tierod_outer),
            ],
            wheel_center: m(&self.wheel_center),
            spin_axis: if left { P3::y() } else { -P3::y() },
            spring: Mount {
                chassis: m(&self.spring.0),
                lower: m(&self.spring.1),
                on: arm.clone(),
            },
            damper: Mount {
                chassis: m(&self.damper.0),
                lower: m(&self.damper.1),
                on: arm,
            },
            side: if left { 1.0 } else { -1.0 },
        }
    }
}

impl MacPherson {
    /// The linkage of the left corner (`left`) or of its mirror image.
    pub fn linkage(&self, left: bool) -> Linkage {
        let m = |p: &P3| if left { *p } else { mirror(p) };
        let link = |c: &P3, u: &P3| Constraint::Link {
            chassis: m(c),
            carrier: m(u),
            length: (m(c) - m(u)).norm(),
        };
        let axis = (m(&self.strut_top) - m(&self.strut_lower)).normalize();
        let (e1, e2) = normal_pair(&axis);
        let strut = Mount {
            chassis: m(&self.strut_top),
            lower: m(&self.strut_lower),
            on: MountBody::Carrier,
        };
        Linkage {
            constraints: vec![
                link(&self.lca_front, &self.lca_outer),
                link(&self.lca_rear, &self.lca_outer),
                link(&self.tierod_inner, &self.tierod_outer),
                Constraint::Strut {
                    top: m(&self.strut_top),
                    lower: m(&self.strut_lower),
                    e1,
                    e2,
                },
            ],
            wheel_center: m(&self.wheel_center),
            spin_axis: if left { P3::y() } else { -P3::y() },
            spring: strut.clone(),
            damper: strut,
            side: if left { 1.0 } else { -1.0 },
        }
    }
}

impl Linkage {
    /// Where a carrier point `p` (design position) is at `pose`.
    pub fn carrier_point(&self, pose: &CarrierPose, p: &P3) -> P3 {
        rot(&pose.rotation) * (p - self.wheel_center) + self.wheel_center + pose.translation
    }

    fn residuals(&self, q: &Vector6<f64>, travel_m: f64) -> Vector6<f64> {
        let pose = CarrierPose {
            rotation: P3::new(q[0], q[1], q[2]),
            translation: P3::new(q[3], q[4], q[5]),
        };
        let r = rot(&pose.rotation);
        let mut out = Vector6::zeros();
        let mut k = 0;
        for c in &self.constraints {
            match c {
                Constraint::Link {
                    chassis,
                    carrier,
                    length,
                } => {
                    let d = (self.carrier_point(&pose, carrier) - chassis).norm();
                    out[k] = d - length;
                    k += 1;
                }
                Constraint::Strut { top, lower, e1, e2 } => {
                    let l = self.carrier_point(&pose, lower);
                    let d = top - l;
                    out[k] = d.dot(&(r * e1));
                    out[k + 1] = d.dot(&(r * e2));
                    k += 2;
                }
            }
        }
        out[5] = pose.translation.z - travel_m;
        out
    }

    fn jacobian(&self, q: &Vector6<f64>, travel_m: f64) -> Matrix6<f64> {
        let h = 1e-7;
        let mut j = Matrix6::zeros();
        for i in 0..6 {
            let mut a = *q;
            let mut b = *q;
            a[i] += h;
            b[i] -= h;
            let col = (self.residuals(&a, travel_m) - self.residuals(&b, travel_m)) / (2.0 * h);
            j.set_column(i, &col);
        }
        j
    }

    /// The carrier's pose at `travel_m`, by Newton's method from `guess`.
    pub fn solve(
        &self,
        travel_m: f64,
        guess: &CarrierPose,
    ) -> Result<CarrierPose, KinematicsError> {
        let mut q = Vector6::new(
            guess.rotation.x,
            guess.rotation.y,
            guess.rotation.z,
            guess.translation.x,
            guess.translation.y,
            guess.translation.z,
        );
        let mut res = f64::INFINITY;
        for _ in 0..50 {
            let r = self.residuals(&q, travel_m);
            res = r.amax();
            if res < 1e-12 {
                return Ok(CarrierPose {
                    rotation: P3::new(q[0], q[1], q[2]),
                    translation: P3::new(q[3], q[4], q[5]),
                });
            }
            let j = self.jacobian(&q, travel_m);
            let dq = j.lu().solve(&(-r)).ok_or(KinematicsError::Singular)?;
            q += dq;
            if !q.iter().all(|v| v.is_finite()) {
                break;
            }
        }
        Err(KinematicsError::NoSolution {
            travel_m,
            residual: res,
        })
    }

    /// d(pose)/d(travel) at `pose`: the Jacobian's solution for a unit change of travel.
    pub fn pose_rate(
        &self,
        pose: &CarrierPose,
        travel_m: f64,
    ) -> Result<Vector6<f64>, KinematicsError> {
        let q = Vector6::new(
            pose.rotation.x,
            pose.rotation.y,
            pose.rotation.z,
            pose.translation.x,
            pose.translation.y,
            pose.translation.z,
        );
        let j = self.jacobian(&q, travel_m);
        // ∂r/∂s = −e6 (only the travel equation depends on s).
        let mut rhs = Vector6::zeros();
        rhs[5] = 1.0;
        j.lu().solve(&rhs).ok_or(KinematicsError::Singular)
    }

    fn mount_lower(&self, m: &Mount, pose: &CarrierPose) -> P3 {
        match &m.on {
            MountBody::Carrier => self.carrier_point(pose, &m.lower),
            MountBody::Arm {
                pivot_a,
                pivot_b,
                outer,
            } => {
                // The arm's rotation about its pivot axis that takes its ball joint to the
                // carrier's: the angle between the two, seen along the axis.
                let axis = (pivot_b - pivot_a).normalize();
                let radial = |p: &P3| {
                    let d = p - pivot_a;
                    d - axis * d.dot(&axis)
                };
                let a = radial(outer);
                let b = radial(&self.carrier_point(pose, outer));
                let angle = a.cross(&b).dot(&axis).atan2(a.dot(&b));
                let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
                r * (m.lower - pivot_a) + pivot_a
            }
        }
    }

    /// Length of a spring or damper at `pose`, m.
    pub fn mount_length_m(&self, m: &Mount, pose: &CarrierPose) -> f64 {
        (self.mount_lower(m, pose) - m.chassis).norm()
    }

    /// The K&C state at `travel_m` with a tyre of `radius_m` (solved from `guess`).
    pub fn state(
        &self,
        travel_m: f64,
        radius_m: f64,
        guess: &CarrierPose,
    ) -> Result<(CornerState, CarrierPose), KinematicsError> {
        let pose = self.solve(travel_m, guess)?;
        let r = rot(&pose.rotation);
        let a = r * self.spin_axis;
        let wc = self.wheel_center + pose.translation;
        // Down the wheel plane: −z with its component along the axis removed.
        let down = -(P3::z() - a * a.z).normalize();
        let contact = wc + down * radius_m;
        let camber = -a.z.asin();
        let toe = a.x.atan2(a.y * self.side);
        // Poses a small travel either side: motion ratios and the carrier's twist (angular
        // velocity and wheel-centre velocity per unit travel) by central differences.
        let h = 1e-6;
        let (p_lo, p_hi) = (
            self.solve(travel_m - h, &pose)?,
            self.solve(travel_m + h, &pose)?,
        );
        let mr = |m: &Mount| {
            -(self.mount_length_m(m, &p_hi) - self.mount_length_m(m, &p_lo)) / (2.0 * h)
        };
        // The small rotation between them from its skew part (an acos-based axis-angle
        // loses half the digits at micro-radian angles).
        let m = (rot(&p_hi.rotation) * rot(&p_lo.rotation).inverse()).into_inner();
        let w = P3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        ) / (4.0 * h);
        let v = (p_hi.translation - p_lo.translation) / (2.0 * h);
        let front = if w.x.abs() > 1e-12 {
            (wc.y - v.z / w.x, wc.z + v.y / w.x)
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        let side = if w.y.abs() > 1e-12 {
            (wc.x + v.z / w.y, wc.z - v.x / w.y)
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        Ok((
            CornerState {
                travel_m,
                wheel_center_m: wc,
                contact_m: contact,
                camber_rad: camber,
                toe_rad: toe,
                spring_length_m: self.mount_length_m(&self.spring, &pose),
                damper_length_m: self.mount_length_m(&self.damper, &pose),
                spring_motion_ratio: mr(&self.spring),
                damper_motion_ratio: mr(&self.damper),
                front_view_ic_m: front,
                side_view_ic_m: side,
                angular_rate_rad_per_m: w,
                wheel_center_rate: v,
            },
            pose,
        ))
    }

    /// States from `-travel_m` to `+travel_m` in `n` steps (n ≥ 2), solved outward from
    /// design so each solve starts next to its answer.
    pub fn sweep(
        &self,
        travel_m: f64,
        n: usize,
        radius_m: f64,
    ) -> Result<Vec<CornerState>, KinematicsError> {
        let n = n.max(2);
        let s: Vec<f64> = (0..=n)
            .map(|i| -travel_m + 2.0 * travel_m * i as f64 / n as f64)
            .collect();
        let mid = s
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .map_or(0, |(i, _)| i);
        let mut out: Vec<Option<CornerState>> = vec![None; s.len()];
        for range in [(mid..s.len()).collect::<Vec<_>>(), (0..mid).rev().collect()] {
            let mut guess = if range.first() == Some(&mid) || mid == 0 {
                CarrierPose::default()
            } else {
                self.solve(s[mid], &CarrierPose::default())?
            };
            for i in range {
                let (st, pose) = self.state(s[i], radius_m, &guess)?;
                out[i] = Some(st);
                guess = pose;
            }
        }
        Ok(out.into_iter().flatten().collect())
    }
}

/// Installed wheel rate of a spring, N/m: −dQ/ds of its generalised force Q = −MR·F at
/// the wheel, `k·MR² + F·dMR/ds` (spring rate `k`, force `F` at this travel, motion
/// ratio and its slope). The second term, the preload turning with the geometry, is what
/// a K&C rig measures on top of k·MR² (Milliken & Milliken, RCVD ch. 16: installation
/// ratio varying with travel).
pub fn wheel_rate_n_m(spring_rate_n_m: f64, spring_force_n: f64, mr: f64, dmr_ds: f64) -> f64 {
    spring_rate_n_m * mr * mr + spring_force_n * dmr_ds
}

/// Roll-centre height above the ground of an axle with mirror-symmetric corners, m: where
/// the line from the contact point through the front-view instant centre crosses the
/// vehicle's centre plane (y = 0), above `ground_z_m`.
pub fn roll_centre_height_m(state: &CornerState, ground_z_m: f64) -> f64 {
    let (yc, zc) = (state.contact_m.y, state.contact_m.z);
    let (yi, zi) = state.front_view_ic_m;
    if !yi.is_finite() {
        // Arms parallel: the line runs parallel to them through the contact point; its
        // slope is the contact point's lateral-to-vertical motion, taken as level here.
        return zc - ground_z_m;
    }
    zc + (zi - zc) * (0.0 - yc) / (yi - yc) - ground_z_m
}

/// Side-view angle, rad, of the line from `from` (x, z) to the side-view instant centre,
/// positive when the centre lies above `from` on the vehicle's inboard side (behind a
/// front wheel, ahead of a rear one): the anti-dive (front) or anti-lift/anti-squat (rear)
/// angle of Milliken & Milliken, Race Car Vehicle Dynamics, ch. 17.
pub fn side_view_angle_rad(state: &CornerState, from: (f64, f64), front: bool) -> f64 {
    let (xi, zi) = state.side_view_ic_m;
    if !xi.is_finite() {
        return 0.0;
    }
    let dx = if front { from.0 - xi } else { xi - from.0 };
    (zi - from.1).atan2(dx)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A short-long-arm front-view double wishbone whose pivot axes run along x: the
    /// graphical construction applies exactly.
    fn planar() -> DoubleWishbone {
        DoubleWishbone {
            lca_front: P3::new(0.2, 0.30, -0.08),
            lca_rear: P3::new(-0.2, 0.30, -0.08),
            lca_outer: P3::new(0.0, 0.70, -0.12),
            uca_front: P3::new(0.15, 0.45, 0.15),
            uca_rear: P3::new(-0.15, 0.45, 0.15),
            uca_outer: P3::new(0.0, 0.66, 0.16),
            tierod_inner: P3::new(-0.15, 0.32, -0.02),
            tierod_outer: P3::new(-0.15, 0.68, -0.02),
            wheel_center: P3::new(0.0, 0.75, 0.0),
            spring: (P3::new(0.0, 0.45, 0.35), P3::new(0.0, 0.55, -0.11)),
            damper: (P3::new(0.0, 0.45, 0.35), P3::new(0.0, 0.55, -0.11)),
        }
    }

    /// Reference: the graphical instant-centre construction — in the front view the
    /// upright's instant centre is where the lines through each arm's pivot and ball joint
    /// meet (Milliken, RCVD, ch. 17).
    #[test]
    fn the_front_view_instant_centre_is_where_the_arm_lines_meet() {
        let l = planar().linkage(true);
        let (st, _) = l.state(0.0, 0.3, &CarrierPose::default()).unwrap();
        let dw = planar();
        let line = |a: &P3, b: &P3| (a.y, a.z, b.y - a.y, b.z - a.z);
        let (y1, z1, dy1, dz1) = line(&dw.lca_front, &dw.lca_outer);
        let (y2, z2, dy2, dz2) = line(&dw.uca_front, &dw.uca_outer);
        // y1 + t dy1 = y2 + u dy2, z1 + t dz1 = z2 + u dz2
        let det = dy1 * (-dz2) - (-dy2) * dz1;
        let t = ((y2 - y1) * (-dz2) - (-dy2) * (z2 - z1)) / det;
        let (yi, zi) = (y1 + t * dy1, z1 + t * dz1);
        assert!(
            (st.front_view_ic_m.0 - yi).abs() < 1e-4,
            "{:?} vs {yi}",
            st.front_view_ic_m
        );
        assert!(
            (st.front_view_ic_m.1 - zi).abs() < 1e-4,
            "{:?} vs {zi}",
            st.front_view_ic_m
        );
        // And the roll centre by hand from that instant centre.
        let ground = -0.3;
        let (yc, zc) = (st.contact_m.y, st.contact_m.z);
        let rc = zc + (zi - zc) * (-yc) / (yi - yc) - ground;
        assert!((roll_centre_height_m(&st, ground) - rc).abs() < 1e-4);
    }

    /// Reference: a second numerical method — integrating the pose rate
    /// d(pose)/d(travel) with RK4 from design — gives the same wheel path as Newton's
    /// solve at each travel.
    #[test]
    fn newton_positions_match_the_integrated_velocity_field() {
        for l in [planar().linkage(true), planar().linkage(false)] {
            let n = 80;
            let s_end = 0.08;
            let h = s_end / n as f64;
            let mut q = Vector6::zeros();
            let f = |q: &Vector6<f64>, s: f64| {
                let p = CarrierPose {
                    rotation: P3::new(q[0], q[1], q[2]),
                    translation: P3::new(q[3], q[4], q[5]),
                };
                l.pose_rate(&p, s).unwrap()
            };
            for i in 0..n {
                let s = i as f64 * h;
                let k1 = f(&q, s);
                let k2 = f(&(q + k1 * (h / 2.0)), s + h / 2.0);
                let k3 = f(&(q + k2 * (h / 2.0)), s + h / 2.0);
                let k4 = f(&(q + k3 * h), s + h);
                q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            }
            let p = l.solve(s_end, &CarrierPose::default()).unwrap();
            let qn = Vector6::new(
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.translation.x,
                p.translation.y,
                p.translation.z,
            );
            assert!((q - qn).amax() < 1e-6, "{q} vs {qn}");
        }
    }

    #[test]
    fn design_position_has_zero_travel_and_a_mirror_image_right_side() {
        let dw = planar();
        let (l, r) = (dw.linkage(true), dw.linkage(false));
        let (sl, _) = l.state(0.03, 0.3, &CarrierPose::default()).unwrap();
        let (sr, _) = r.state(0.03, 0.3, &CarrierPose::default()).unwrap();
        assert!((sl.camber_rad - sr.camber_rad).abs() < 1e-9);
        assert!((sl.toe_rad - sr.toe_rad).abs() < 1e-9);
        assert!((sl.wheel_center_m.y + sr.wheel_center_m.y).abs() < 1e-9);
        // A short upper arm gains negative camber in bump.
        let (s0, _) = l.state(0.0, 0.3, &CarrierPose::default()).unwrap();
        assert!(sl.camber_rad < s0.camber_rad);
        assert!(s0.camber_rad.abs() < 1e-12 && s0.toe_rad.abs() < 1e-12);
    }

    /// Reference: the graphical construction for a strut — the front-view instant centre
    /// lies where the lower arm's line meets the perpendicular to the strut axis through the
    /// top mount (Reimpell, Stoll & Betzler, The Automotive Chassis, 2nd ed., §3.5).
    #[test]
    fn a_strut_instant_centre_is_on_the_normal_through_the_top_mount() {
        let m = MacPherson {
            lca_front: P3::new(0.2, 0.35, -0.09),
            lca_rear: P3::new(-0.2, 0.35, -0.09),
            lca_outer: P3::new(0.0, 0.70, -0.12),
            strut_top: P3::new(0.0, 0.55, 0.50),
            strut_lower: P3::new(0.0, 0.63, 0.0),
            tierod_inner: P3::new(-0.15, 0.30, -0.02),
            tierod_outer: P3::new(-0.15, 0.66, -0.02),
            wheel_center: P3::new(0.0, 0.75, 0.0),
        };
        let l = m.linkage(true);
        let (st, _) = l.state(0.0, 0.3, &CarrierPose::default()).unwrap();
        // Lower arm line: through (0.35, −0.09) and (0.70, −0.12).
        let (ya, za, dya, dza) = (0.35, -0.09, 0.35, -0.03);
        // Normal to the strut axis (dy, dz) = (−0.08, 0.50) through the top (0.55, 0.50).
        let (yb, zb, dyb, dzb) = (0.55, 0.50, 0.50, 0.08);
        let det = dya * (-dzb) + dyb * dza;
        let t = ((yb - ya) * (-dzb) + dyb * (zb - za)) / det;
        let (yi, zi) = (ya + t * dya, za + t * dza);
        assert!(
            (st.front_view_ic_m.0 - yi).abs() < 1e-4,
            "{:?} vs ({yi}, {zi})",
            st.front_view_ic_m
        );
        assert!(
            (st.front_view_ic_m.1 - zi).abs() < 1e-4,
            "{:?} vs ({yi}, {zi})",
            st.front_view_ic_m
        );
        // The strut's motion ratio: its length shortens by the axis' share of the lower
        // point's velocity.
        assert!(st.spring_motion_ratio > 0.8 && st.spring_motion_ratio < 1.0);
    }

    #[test]
    fn a_travel_the_links_cannot_reach_is_an_error() {
        let l = planar().linkage(true);
        assert!(matches!(
            l.solve(1.0, &CarrierPose::default()),
            Err(KinematicsError::NoSolution { .. }) | Err(KinematicsError::Singular)
        ));
    }
}
