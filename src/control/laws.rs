//! The control laws: from the measured (or estimated) motion of one corner to the force
//! the damper should make, or straight to one end of its range.
//!
//! Signals, per corner, in the damper's conventions (`crate::damper`): `body_velocity_m_s`
//! and `body_accel_m_s2` are the sprung mass's vertical velocity and acceleration at the
//! corner (up positive); `damper_velocity_m_s` is the damper's extension rate (rebound
//! positive), `motion_ratio` the damper's travel per wheel travel, so that the relative
//! velocity body − wheel is `ż_s − ż_u = v_d / MR`. A demanded force is the damper's
//! axial tension (positive resisting extension); gains are per wheel (the force the law
//! asks at the wheel is the damper's force times MR, as the suspension's virtual work
//! gives).

/// What the controller knows of a corner at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measured {
    /// Sprung-mass vertical velocity at the corner, m/s (up positive).
    pub body_velocity_m_s: f64,
    /// Sprung-mass vertical acceleration at the corner, m/s² (up positive).
    pub body_accel_m_s2: f64,
    /// Damper extension rate, m/s (rebound positive).
    pub damper_velocity_m_s: f64,
    /// Piston position in the damper frame, m.
    pub damper_position_m: f64,
    /// Damper travel per wheel travel (> 0).
    pub motion_ratio: f64,
}

impl Measured {
    /// Relative velocity body − wheel, m/s (`v_d / MR`).
    pub fn relative_velocity_m_s(&self) -> f64 {
        self.damper_velocity_m_s / self.motion_ratio
    }
    /// Unsprung (wheel) vertical velocity, m/s: `ż_s − v_d / MR`.
    pub fn wheel_velocity_m_s(&self) -> f64 {
        self.body_velocity_m_s - self.relative_velocity_m_s()
    }
}

/// What a law asks of the damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Demand {
    /// An axial force, N (tension positive); the valve is set to the command whose force
    /// at the current motion is this, clipped to the valve's range.
    Force(f64),
    /// The hardest setting (on–off laws' "on", `c_max`).
    Hardest,
    /// The softest setting (on–off laws' "off", `c_min`).
    Softest,
    /// A fixed valve command, 0 (hardest) to 1 (softest).
    Command(f64),
}

/// Continuous (clipped) or two-state form of a law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The demanded force of the ideal law where the damper can make it (the force and
    /// the relative velocity agree in sign), else the softest setting: "clipped".
    Continuous,
    /// The hardest setting where the ideal law's force and the damper's dissipation agree
    /// in sign, the softest elsewhere.
    OnOff,
}

/// The semi-active control laws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Skyhook (Karnopp, Crosby & Harwood, "Vibration control using semi-active force
    /// generators", ASME J. Eng. Ind. 96(2), 1974): the damper imitates a damper `c_sky`
    /// between the body and the sky, `F_wheel = c_sky·ż_s`, possible while
    /// `ż_s·(ż_s − ż_u) > 0`.
    Skyhook {
        /// Continuous (clipped) or on–off.
        variant: Variant,
        /// Skyhook coefficient at the wheel, N·s/m.
        c_sky_n_s_m: f64,
    },
    /// Groundhook (Valášek et al. 1997; the skyhook's mirror for the wheel): a damper
    /// `c_gh` between the wheel and the ground, `F_wheel = −c_gh·ż_u` (on the wheel),
    /// possible while `−ż_u·(ż_s − ż_u) > 0`.
    Groundhook {
        /// Continuous (clipped) or on–off.
        variant: Variant,
        /// Groundhook coefficient at the wheel, N·s/m.
        c_gh_n_s_m: f64,
    },
    /// Acceleration-driven damping (Savaresi, Silani & Bittanti, "Acceleration-Driven-
    /// Damper (ADD): an optimal control algorithm for comfort-oriented semiactive
    /// suspensions", ASME JDSMC 127(2), 2005): hardest while `z̈_s·(ż_s − ż_u) > 0`,
    /// softest otherwise.
    Add,
    /// Mixed skyhook–ADD (Savaresi & Spelta, "Mixed sky-hook and ADD: approaching the
    /// filtering limits of a semi-active suspension", ASME JDSMC 129(4), 2007): the
    /// skyhook's on–off rule where `z̈_s² − α²·ż_s² ≤ 0` (the motion is slower than α), the
    /// ADD's where it is faster.
    Mixed {
        /// The switching frequency α, rad/s.
        alpha_rad_s: f64,
    },
    /// A fixed command.
    Constant {
        /// Valve command, 0 (hardest) to 1 (softest).
        command: f64,
    },
}

impl Law {
    /// The law's name (`skyhook`, `groundhook`, `add`, `mixed`, `constant`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Skyhook { .. } => "skyhook",
            Self::Groundhook { .. } => "groundhook",
            Self::Add => "add",
            Self::Mixed { .. } => "mixed",
            Self::Constant { .. } => "constant",
        }
    }

    /// What the law asks of the damper for the motion `m`.
    pub fn demand(&self, m: &Measured) -> Demand {
        let v_rel = m.relative_velocity_m_s();
        let on_off = |on: bool| if on { Demand::Hardest } else { Demand::Softest };
        match *self {
            Self::Skyhook {
                variant,
                c_sky_n_s_m,
            } => {
                let possible = m.body_velocity_m_s * v_rel > 0.0;
                match variant {
                    Variant::OnOff => on_off(possible),
                    Variant::Continuous if possible => {
                        Demand::Force(c_sky_n_s_m * m.body_velocity_m_s / m.motion_ratio)
                    }
                    Variant::Continuous => Demand::Softest,
                }
            }
            Self::Groundhook {
                variant,
                c_gh_n_s_m,
            } => {
                let z_u = m.wheel_velocity_m_s();
                let possible = -z_u * v_rel > 0.0;
                match variant {
                    Variant::OnOff => on_off(possible),
                    // Tension pulls the wheel up: F_wheel = −c_gh·ż_u is a tension of
                    // −c_gh·ż_u / MR.
                    Variant::Continuous if possible => {
                        Demand::Force(-c_gh_n_s_m * z_u / m.motion_ratio)
                    }
                    Variant::Continuous => Demand::Softest,
                }
            }
            Self::Add => on_off(m.body_accel_m_s2 * v_rel > 0.0),
            Self::Mixed { alpha_rad_s } => {
                let (a, v) = (m.body_accel_m_s2, m.body_velocity_m_s);
                if a * a - alpha_rad_s * alpha_rad_s * v * v <= 0.0 {
                    on_off(v * v_rel > 0.0)
                } else {
                    on_off(a * v_rel > 0.0)
                }
            }
            Self::Constant { command } => Demand::Command(command),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(zs: f64, a: f64, vd: f64) -> Measured {
        Measured {
            body_velocity_m_s: zs,
            body_accel_m_s2: a,
            damper_velocity_m_s: vd,
            damper_position_m: 0.0,
            motion_ratio: 0.5,
        }
    }

    /// Karnopp's rule: the skyhook force where the damper can make it (body rising while
    /// the damper extends: tension), nothing (softest) where it would have to push.
    #[test]
    fn skyhook_clips_to_the_dissipative_quadrants() {
        let law = Law::Skyhook {
            variant: Variant::Continuous,
            c_sky_n_s_m: 1000.0,
        };
        // ż_s = 0.2 up, extending: F_wheel = 200 N, at the damper 200 / 0.5 = 400 N.
        assert_eq!(law.demand(&m(0.2, 0.0, 0.1)), Demand::Force(400.0));
        assert_eq!(law.demand(&m(0.2, 0.0, -0.1)), Demand::Softest);
        assert_eq!(law.demand(&m(-0.2, 0.0, -0.1)), Demand::Force(-400.0));
    }

    /// Groundhook: wheel moving down (ż_u < 0) while the damper extends (body − wheel
    /// growing): a tension pulls the wheel up, against its motion.
    #[test]
    fn groundhook_acts_on_the_wheel() {
        let law = Law::Groundhook {
            variant: Variant::Continuous,
            c_gh_n_s_m: 1000.0,
        };
        // ż_s = 0, v_d = 0.1 → v_rel = 0.2, ż_u = −0.2: F_wheel = 200 N, 400 N at the damper.
        assert_eq!(law.demand(&m(0.0, 0.0, 0.1)), Demand::Force(400.0));
        // Body rising faster than the wheel with the wheel also rising: not possible.
        let mut up = m(0.5, 0.0, 0.1);
        up.motion_ratio = 1.0;
        assert_eq!(law.demand(&up), Demand::Softest);
    }

    /// The mixed law is the skyhook's on–off rule for slow motion and ADD's for fast.
    #[test]
    fn mixed_switches_on_the_frequency_of_the_motion() {
        let law = Law::Mixed { alpha_rad_s: 10.0 };
        // Slow: |a| = 1 < α|v| = 5 → skyhook: v·v_rel > 0 → hardest, though a·v_rel < 0.
        assert_eq!(law.demand(&m(0.5, -1.0, 0.1)), Demand::Hardest);
        assert_eq!(Law::Add.demand(&m(0.5, -1.0, 0.1)), Demand::Softest);
        // Fast: |a| = 20 > 5 → ADD: a·v_rel < 0 → softest.
        assert_eq!(law.demand(&m(0.5, -20.0, 0.1)), Demand::Softest);
    }
}
