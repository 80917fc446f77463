//! Lumped thermal model of a damper: oil and tubes at one temperature, heated by the
//! dissipated power, cooled by convection to the ambient air.
//!
//! `C·dT/dt = P − G(v)·(T − T_amb)`, with `C` the heat capacity of the oil and the steel
//! tubes and `G = h(v)·A` the conductance of the outer tube's surface. The oil and tube are
//! taken as one lump (the oil is stirred by the flow; the tube wall is thin), as in the
//! lumped damper models of Dixon (The Shock Absorber Handbook, 2nd ed., 2007, ch. 5
//! "Heat") and Mollica & Youcef-Toumi (1997). Radiation (≈ 5 W/(m²·K) near 80 °C) is
//! folded into the still-air coefficient.
//!
//! `h(v) = h_still + h_forced`, the forced part from the Churchill–Bernstein correlation
//! for a cylinder in cross flow (Incropera & DeWitt, Fundamentals of Heat and Mass
//! Transfer, eq. 7.54), with the air at the damper moving at a fraction of the vehicle
//! speed (the wheel house shields it).
//!
//! Integration: with `P` and `G` held over a step the equation is linear, and its exact
//! solution is used (stable for any step). The heat rejected is accumulated as
//! `P·dt − C·ΔT`, so that stored + rejected = dissipated holds to rounding.

/// Air at about 30 °C (Incropera Table A.4): conductivity, kinematic viscosity, Prandtl.
const AIR_CONDUCTIVITY_W_M_K: f64 = 0.0265;
const AIR_KINEMATIC_VISCOSITY_M2_S: f64 = 1.6e-5;
const AIR_PRANDTL: f64 = 0.707;

/// Thermal description of one damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalSpec {
    /// Heat capacity of oil and tubes, J/K.
    pub heat_capacity_j_per_k: f64,
    /// Outer tube diameter, m.
    pub outer_diameter_m: f64,
    /// Outer tube surface exposed to the air, m².
    pub surface_area_m2: f64,
    /// Air speed at the damper over vehicle speed.
    pub air_speed_ratio: f64,
    /// Still-air coefficient (natural convection and radiation), W/(m²·K).
    pub still_air_w_m2_k: f64,
}

impl ThermalSpec {
    /// Heat-transfer coefficient at `vehicle_speed_m_s`, W/(m²·K).
    pub fn convection_w_m2_k(&self, vehicle_speed_m_s: f64) -> f64 {
        let u = self.air_speed_ratio * vehicle_speed_m_s.abs();
        let re = u * self.outer_diameter_m / AIR_KINEMATIC_VISCOSITY_M2_S;
        let forced = if re > 0.0 {
            let pr3 = AIR_PRANDTL.cbrt();
            let nu = 0.3
                + 0.62 * re.sqrt() * pr3 / (1.0 + (0.4 / AIR_PRANDTL).powf(2.0 / 3.0)).powf(0.25)
                    * (1.0 + (re / 282_000.0).powf(5.0 / 8.0)).powf(0.8);
            // Churchill–Bernstein tends to Nu = 0.3 (pure conduction) at Re → 0; the
            // still-air coefficient covers that limit, so only the flow's part is added.
            (nu - 0.3) * AIR_CONDUCTIVITY_W_M_K / self.outer_diameter_m
        } else {
            0.0
        };
        self.still_air_w_m2_k + forced
    }

    /// Conductance to ambient at `vehicle_speed_m_s`, W/K.
    pub fn conductance_w_k(&self, vehicle_speed_m_s: f64) -> f64 {
        self.convection_w_m2_k(vehicle_speed_m_s) * self.surface_area_m2
    }
}

/// The thermal state of one damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalState {
    /// Oil (and tube) temperature, °C.
    pub temperature_c: f64,
    /// Energy dissipated in the damper so far, J.
    pub energy_dissipated_j: f64,
    /// Heat given to the air so far, J.
    pub heat_rejected_j: f64,
}

impl ThermalState {
    /// At `temperature_c`, nothing dissipated yet.
    pub fn new(temperature_c: f64) -> Self {
        Self {
            temperature_c,
            energy_dissipated_j: 0.0,
            heat_rejected_j: 0.0,
        }
    }

    /// Advance by `dt_s` with dissipated power `power_w`, ambient `ambient_c` and
    /// conductance `conductance_w_k` (0 turns convection off).
    pub fn step(
        &mut self,
        spec: &ThermalSpec,
        power_w: f64,
        ambient_c: f64,
        conductance_w_k: f64,
        dt_s: f64,
    ) {
        let c = spec.heat_capacity_j_per_k;
        let t0 = self.temperature_c;
        let t1 = if conductance_w_k > 0.0 {
            let t_eq = ambient_c + power_w / conductance_w_k;
            t_eq + (t0 - t_eq) * (-conductance_w_k * dt_s / c).exp()
        } else {
            t0 + power_w * dt_s / c
        };
        self.temperature_c = t1;
        self.energy_dissipated_j += power_w * dt_s;
        self.heat_rejected_j += power_w * dt_s - c * (t1 - t0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ThermalSpec {
        ThermalSpec {
            heat_capacity_j_per_k: 1000.0,
            outer_diameter_m: 0.045,
            surface_area_m2: 0.04,
            air_speed_ratio: 0.5,
            still_air_w_m2_k: 10.0,
        }
    }

    #[test]
    fn exponential_step_matches_the_analytic_cooling_curve() {
        // Reference: Newton cooling, T(t) = T_amb + (T0 − T_amb)·exp(−G t / C).
        let s = spec();
        let g = s.conductance_w_k(20.0);
        let mut st = ThermalState::new(90.0);
        for _ in 0..1000 {
            st.step(&s, 0.0, 20.0, g, 0.5);
        }
        let exact = 20.0 + 70.0 * (-g * 500.0 / 1000.0).exp();
        assert!((st.temperature_c - exact).abs() < 1e-9);
        assert!((st.heat_rejected_j - 1000.0 * (90.0 - st.temperature_c)).abs() < 1e-6);
    }

    #[test]
    fn forced_convection_matches_hilpert_at_mid_reynolds_number() {
        // Independent correlation: Hilpert (Incropera Table 7.2), Re 4000–40000:
        // Nu = 0.193 Re^0.618 Pr^(1/3). The two correlations agree within about 15 %.
        let s = ThermalSpec {
            air_speed_ratio: 1.0,
            still_air_w_m2_k: 0.0,
            ..spec()
        };
        let u = 10.0;
        let re = u * s.outer_diameter_m / AIR_KINEMATIC_VISCOSITY_M2_S;
        let hilpert = 0.193 * re.powf(0.618) * AIR_PRANDTL.cbrt() * AIR_CONDUCTIVITY_W_M_K
            / s.outer_diameter_m;
        let h = s.convection_w_m2_k(u) + 0.3 * AIR_CONDUCTIVITY_W_M_K / s.outer_diameter_m;
        assert!((h / hilpert - 1.0).abs() < 0.15, "{h} vs {hilpert}");
        assert!(s.convection_w_m2_k(30.0) > s.convection_w_m2_k(10.0));
    }
}
