//! Aerodynamic drag and lift of a vehicle body (pure: no rapier types).
//!
//! The quasi-steady force law of road-vehicle aerodynamics (Hucho, *Aerodynamics of Road
//! Vehicles*, 4th ed. 1998, ch. 4; Wong, *Theory of Ground Vehicles*, 4th ed. 2008, §3.2;
//! as Chrono's `ChChassis::SetAerodynamicDrag`): with the dynamic pressure q = ½·ρ·v²,
//! - drag D = q·Cd·A against the air speed v (no wind: the body's horizontal velocity);
//! - lift at each axle L_f = q·C_Lf·A, L_r = q·C_Lr·A (SAE J1594's axle lift
//!   coefficients, which carry the pitching moment: C_Lf = C_L/2 + C_M, C_Lr = C_L/2 − C_M),
//!   positive upward, so lift takes load off the axle's tyres and downforce
//!   (negative coefficients) adds it.
//!
//! Not modelled: wind, side force, yaw and roll moments, the ride-height and pitch
//! dependence of the coefficients (a body at its design attitude).

/// Density of dry air at 20 °C and 101.325 kPa, kg/m³ (ISO 2533 standard atmosphere
/// density 1.225 kg/m³ is at 15 °C; ρ = p/(R·T) = 101 325 / (287.05 · 293.15) = 1.204).
pub const AIR_DENSITY_20C_KG_M3: f64 = 1.204;

/// A body's aerodynamic coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aero {
    /// Drag coefficient Cd (dimensionless; passenger cars 0.25–0.40).
    pub drag_coefficient: f64,
    /// Frontal (reference) area A, m².
    pub frontal_area_m2: f64,
    /// Front-axle lift coefficient C_Lf (positive: lift, negative: downforce).
    pub lift_coefficient_front: f64,
    /// Rear-axle lift coefficient C_Lr.
    pub lift_coefficient_rear: f64,
    /// Air density ρ, kg/m³ (default [`AIR_DENSITY_20C_KG_M3`]).
    pub air_density_kg_m3: f64,
}

/// Aerodynamic forces at one air speed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AeroForces {
    /// Drag (always ≥ 0, against the air speed), N.
    pub drag_n: f64,
    /// Lift at the front axle (up positive), N.
    pub lift_front_n: f64,
    /// Lift at the rear axle (up positive), N.
    pub lift_rear_n: f64,
}

impl Aero {
    /// Dynamic pressure q = ½·ρ·v² at air speed `v_m_s`, Pa.
    pub fn dynamic_pressure_pa(&self, v_m_s: f64) -> f64 {
        0.5 * self.air_density_kg_m3 * v_m_s * v_m_s
    }

    /// Drag and axle lifts at air speed `v_m_s` (its magnitude: the forces do not depend
    /// on the direction of travel).
    pub fn forces(&self, v_m_s: f64) -> AeroForces {
        let qa = self.dynamic_pressure_pa(v_m_s) * self.frontal_area_m2;
        AeroForces {
            drag_n: qa * self.drag_coefficient,
            lift_front_n: qa * self.lift_coefficient_front,
            lift_rear_n: qa * self.lift_coefficient_rear,
        }
    }

    /// The speed at which drag alone equals a tractive force `force_n`, m/s: the top speed
    /// the drive can hold against drag (`rolling_n` of rolling resistance taken off first).
    pub fn speed_for_drag_m_s(&self, force_n: f64, rolling_n: f64) -> f64 {
        let k = 0.5 * self.air_density_kg_m3 * self.drag_coefficient * self.frontal_area_m2;
        if k <= 0.0 {
            return f64::INFINITY;
        }
        ((force_n - rolling_n).max(0.0) / k).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e90() -> Aero {
        Aero {
            drag_coefficient: 0.26,
            frontal_area_m2: 2.2,
            lift_coefficient_front: 0.1,
            lift_coefficient_rear: -0.05,
            air_density_kg_m3: AIR_DENSITY_20C_KG_M3,
        }
    }

    #[test]
    fn drag_at_100_kph_is_half_rho_cd_a_v_squared() {
        // 100 km/h = 27.78 m/s: q = 0.5 · 1.204 · 771.6 = 464.5 Pa; D = q · 0.26 · 2.2.
        let f = e90().forces(100.0 / 3.6);
        let q = 0.5 * 1.204 * (100.0f64 / 3.6).powi(2);
        assert!((f.drag_n - q * 0.26 * 2.2).abs() < 1e-9);
        assert!((f.drag_n - 265.7).abs() < 0.1, "{}", f.drag_n);
        assert!((f.lift_front_n - q * 0.1 * 2.2).abs() < 1e-9);
        assert!((f.lift_rear_n + q * 0.05 * 2.2).abs() < 1e-9);
    }

    #[test]
    fn forces_grow_with_the_square_of_speed_and_ignore_its_sign() {
        let a = e90();
        let (f1, f2) = (a.forces(20.0), a.forces(-40.0));
        assert!((f2.drag_n / f1.drag_n - 4.0).abs() < 1e-12);
        assert!(f2.drag_n > 0.0);
        assert!(a.forces(0.0).drag_n.abs() < 1e-12);
    }

    #[test]
    fn top_speed_against_drag_inverts_the_drag_law() {
        let a = e90();
        let v = a.speed_for_drag_m_s(2000.0, 400.0);
        assert!((a.forces(v).drag_n - 1600.0).abs() < 1e-6);
        assert!(a.speed_for_drag_m_s(100.0, 400.0).abs() < 1e-12);
    }
}
