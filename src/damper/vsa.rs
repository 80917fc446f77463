//! The variable shock absorber of Li et al. (2018): a twin-tube damper whose piston valve
//! system works in parallel with bypass grooves in the inner tube while the piston is
//! inside the grooved span. Quasi-static: oil incompressible, valves without inertia, so
//! the force is a function of piston position and velocity (and oil temperature).
//!
//! Conventions (the paper's): velocity `v > 0` in rebound (extension). Pressures are gauge
//! (relative to the atmosphere acting on the rod end). Force positive in tension, i.e.
//! `F·v > 0` for the dissipative part.
//!
//! Rebound (`v > 0`): `Q2 = (A_h − A_g)·v` leaves the rebound chamber through the piston
//! valve chain (rebound orifice, then rebound valve: notch with valve gap) in parallel
//! with the bypass; `Q1 = A_g·v` is drawn from the reservoir through the foot valve's
//! suction chain (orifice, then double-land check valve). Chamber pressures:
//! `p_c = P0 − P1`, `p_r = p_c + P2`.
//!
//! Compression (`v < 0`): `Q3 = (A_h − A_g)·|v|` goes to the rebound chamber through the
//! piston intake chain (orifice, double-land check valve) in parallel with the bypass;
//! `Q4 = A_g·|v|` goes to the reservoir through the base compression chain (orifice, then
//! compression valve: notch with the shim gap). `p_c = P0 + P4`, `p_r = p_c − P3`.
//!
//! Force on the rod, both strokes: `F = p_r·(A_h − A_g) − p_c·A_h + F_r`, which is the
//! paper's eq. 34 and the negative of its eq. 49 (the paper reports compression force as
//! a positive push). The gas alone gives `−P0·A_g`, the rod's static push-out force.

use super::flow::{BypassGrooves, DoubleLandCheckValve, NotchedValve, Orifice, ValveTopology};
use super::oil::{OilSpec, OilState};
use super::solve::{PRESSURE_ATOL_PA, PRESSURE_RTOL, brent};
use super::{Damper, DamperState};

/// Rod friction: Coulomb force smoothed through zero velocity as
/// `F_r = F_c · tanh(v / v_s)`, continuous and odd, reaching 76 % of `F_c` at `v = v_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodFriction {
    /// Coulomb (sliding) friction of rod seal and piston band, N.
    pub coulomb_force_n: f64,
    /// Smoothing velocity `v_s`, m/s.
    pub smoothing_velocity_m_s: f64,
}

impl RodFriction {
    /// Friction force at `velocity_m_s`, N, in the damper's sign convention.
    #[inline]
    pub fn force_n(&self, velocity_m_s: f64) -> f64 {
        self.coulomb_force_n * (velocity_m_s / self.smoothing_velocity_m_s).tanh()
    }
}

/// Every parameter of the VSA, validated, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct VsaParams {
    /// Piston diameter, m (Table 1: 27 mm).
    pub piston_diameter_m: f64,
    /// Rod diameter, m (Table 1: 18 mm).
    pub rod_diameter_m: f64,
    /// Usable piston travel, (lowest, highest) position in the damper frame, m
    /// (`geometry.stroke_mm`, `geometry.stroke_center_mm`).
    pub travel_range_m: (f64, f64),
    /// Bypass grooves (Table 1: 2 × 1.5 mm × 1.0 mm × 40 mm).
    pub bypass: BypassGrooves,
    /// Oil.
    pub oil: OilSpec,
    /// Reservoir gas pressure P0 (gauge), Pa.
    pub gas_pressure_pa: f64,
    /// Rod friction.
    pub friction: RodFriction,
    /// Piston rebound orifice (Table 1: 3 × ø1.5 mm).
    pub rebound_orifice: Orifice,
    /// Piston rebound valve (notch 1 × 2 mm, Table 1) on a coil spring.
    pub rebound_valve: NotchedValve,
    /// Piston intake orifice (Table 1: 6 × ø3 mm).
    pub intake_orifice: Orifice,
    /// Piston intake check valve (preload 4.0 N, Table 1).
    pub intake_valve: DoubleLandCheckValve,
    /// Base compression orifice (Table 1: 4 × ø1.5 mm).
    pub compression_orifice: Orifice,
    /// Base compression valve (notch 3 × 2 mm, shim r_a 3.5, r_b 7.25, t 0.217 mm; Table 1).
    pub compression_valve: NotchedValve,
    /// Base suction orifice (Table 1: 6 × ø3 mm).
    pub suction_orifice: Orifice,
    /// Base suction check valve (preload 4.5 N, Table 1).
    pub suction_valve: DoubleLandCheckValve,
    /// How notch and valve gap combine.
    pub topology: ValveTopology,
}

/// How the bypass grooves act: the VSA itself and its two passive baselines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BypassMode {
    /// The VSA: bypass open fraction from the piston position.
    PositionSensitive,
    /// `passive_hard`: the same damper without grooves.
    Closed,
    /// `passive_soft`: the grooves always fully open.
    AlwaysOpen,
}

impl BypassMode {
    /// The name used on the command line and in reports.
    pub fn damper_name(self) -> &'static str {
        match self {
            Self::PositionSensitive => "vsa",
            Self::Closed => "passive_hard",
            Self::AlwaysOpen => "passive_soft",
        }
    }
}

/// The VSA model at one oil temperature.
#[derive(Debug, Clone)]
pub struct VsaDamper {
    name: String,
    params: VsaParams,
    mode: BypassMode,
    oil: OilState,
    piston_area_m2: f64,
    rod_area_m2: f64,
}

/// Solution of one piston valve path (valve chain in parallel with the bypass).
#[derive(Debug, Clone, Copy, Default)]
struct PathSolution {
    /// Pressure drop across the piston, Pa.
    dp_pa: f64,
    /// Flow through the valve chain, m³/s.
    q_valve_m3_s: f64,
    /// Flow through the bypass, m³/s.
    q_bypass_m3_s: f64,
    /// Valve opening, m.
    opening_m: f64,
}

/// A valve whose flow is an explicit monotone function of its pressure drop.
trait ValveLaw {
    fn flow(&self, dp_pa: f64, oil: &OilState) -> f64;
    fn opening(&self, dp_pa: f64) -> f64;
    /// A pressure at which the valve alone passes at least `q`.
    fn upper_bound(&self, q: f64, oil: &OilState) -> f64;
}

impl ValveLaw for NotchedValve {
    #[inline]
    fn flow(&self, dp_pa: f64, oil: &OilState) -> f64 {
        self.flow_m3_s(dp_pa, oil)
    }
    #[inline]
    fn opening(&self, dp_pa: f64) -> f64 {
        self.opening.opening_m(dp_pa)
    }
    fn upper_bound(&self, q: f64, oil: &OilState) -> f64 {
        q / self.notch_conductance(oil)
    }
}

impl ValveLaw for DoubleLandCheckValve {
    #[inline]
    fn flow(&self, dp_pa: f64, oil: &OilState) -> f64 {
        self.flow_m3_s(dp_pa, oil)
    }
    #[inline]
    fn opening(&self, dp_pa: f64) -> f64 {
        self.gap_m(dp_pa)
    }
    fn upper_bound(&self, q: f64, oil: &OilState) -> f64 {
        self.pressure_upper_bound_pa(q, oil)
    }
}

/// Orifice then valve in series, the chain in parallel with `bypass` (the SPCPL of
/// section 2), for a total flow `q`. Solved for the valve's own pressure drop `p_v`, in
/// which every flow is explicit: `Q(p_v) = q_v(p_v) + q_b(p_v + ΔP_orifice(q_v(p_v)))`
/// rises monotonically, so Brent's method on `[0, upper bound]` finds the unique split to
/// the relative pressure tolerance [`PRESSURE_RTOL`].
fn solve_path<V: ValveLaw>(
    q: f64,
    orifice: &Orifice,
    valve: &V,
    bypass: Option<&Orifice>,
    oil: &OilState,
) -> PathSolution {
    if q <= 0.0 {
        return PathSolution::default();
    }
    // Padded so that rounding cannot leave the residual at `hi` a hair below zero.
    let hi = valve.upper_bound(q, oil) * (1.0 + 1e-9) + 1e-3;
    let p_v = match bypass {
        None => brent(
            |p| valve.flow(p, oil) - q,
            0.0,
            hi,
            PRESSURE_RTOL,
            PRESSURE_ATOL_PA,
        ),
        Some(b) => brent(
            |p| {
                let qv = valve.flow(p, oil);
                qv + b.flow_m3_s(p + orifice.pressure_drop_pa(qv, oil), oil) - q
            },
            0.0,
            hi,
            PRESSURE_RTOL,
            PRESSURE_ATOL_PA,
        ),
    };
    let q_valve = match bypass {
        None => q,
        Some(_) => valve.flow(p_v, oil).min(q),
    };
    PathSolution {
        dp_pa: p_v + orifice.pressure_drop_pa(q_valve, oil),
        q_valve_m3_s: q_valve,
        q_bypass_m3_s: q - q_valve,
        opening_m: valve.opening(p_v),
    }
}

/// The paper's literal series form for a notched valve chain: split the flow `q` between
/// the chain and the bypass so that both drops are equal (eq. 8), bracketing the chain
/// flow in `[0, q]`.
fn solve_path_series_literal(
    q: f64,
    orifice: &Orifice,
    valve: &NotchedValve,
    bypass: Option<&Orifice>,
    oil: &OilState,
) -> PathSolution {
    if q <= 0.0 {
        return PathSolution::default();
    }
    let chain = |qv: f64| {
        let (dp, f) = valve.series_literal_drop_pa(qv, oil);
        (dp + orifice.pressure_drop_pa(qv, oil), f)
    };
    let q_valve = match bypass {
        None => q,
        Some(b) => brent(
            |qv| chain(qv).0 - b.pressure_drop_pa(q - qv, oil),
            0.0,
            q,
            1e-12,
            0.0,
        ),
    };
    let (dp, f) = chain(q_valve);
    PathSolution {
        dp_pa: dp,
        q_valve_m3_s: q_valve,
        q_bypass_m3_s: q - q_valve,
        opening_m: f,
    }
}

impl VsaDamper {
    /// The damper with its bypass acting as `mode`, with oil at `oil_temperature_c`.
    pub fn new(params: VsaParams, mode: BypassMode, oil_temperature_c: f64) -> Self {
        let piston_area_m2 = std::f64::consts::PI * params.piston_diameter_m.powi(2) / 4.0;
        let rod_area_m2 = std::f64::consts::PI * params.rod_diameter_m.powi(2) / 4.0;
        Self {
            name: mode.damper_name().to_string(),
            oil: params.oil.at(oil_temperature_c),
            params,
            mode,
            piston_area_m2,
            rod_area_m2,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &VsaParams {
        &self.params
    }

    /// The bypass mode.
    pub fn mode(&self) -> BypassMode {
        self.mode
    }

    /// Oil state used by the flow equations.
    pub fn oil(&self) -> &OilState {
        &self.oil
    }

    /// Piston area A_h, m².
    pub fn piston_area_m2(&self) -> f64 {
        self.piston_area_m2
    }

    /// Rod area A_g, m².
    pub fn rod_area_m2(&self) -> f64 {
        self.rod_area_m2
    }

    /// Same damper, another name (for reports).
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Bypass open fraction at `position_m` for this damper's mode.
    #[inline]
    pub fn bypass_open_fraction(&self, position_m: f64) -> f64 {
        match self.mode {
            BypassMode::PositionSensitive => self.params.bypass.open_fraction(position_m),
            BypassMode::Closed => 0.0,
            BypassMode::AlwaysOpen => 1.0,
        }
    }

    /// Evaluate at a given bypass open fraction instead of a position (the tabulated fast
    /// path and the sensitivity study use this).
    pub fn evaluate_at_open_fraction(&self, phi: f64, velocity_m_s: f64) -> DamperState {
        let p = &self.params;
        let oil = &self.oil;
        let annulus = self.piston_area_m2 - self.rod_area_m2;
        let bypass = (phi > 0.0).then(|| p.bypass.orifice(phi));
        let speed = velocity_m_s.abs();
        let mut st = DamperState {
            bypass_open_fraction: phi,
            ..DamperState::default()
        };
        let (p_reb, p_cmp);
        if velocity_m_s > 0.0 {
            let q2 = annulus * speed;
            let q1 = self.rod_area_m2 * speed;
            let foot = solve_path(q1, &p.suction_orifice, &p.suction_valve, None, oil);
            let piston = match p.topology {
                ValveTopology::Parallel => solve_path(
                    q2,
                    &p.rebound_orifice,
                    &p.rebound_valve,
                    bypass.as_ref(),
                    oil,
                ),
                ValveTopology::SeriesLiteral => solve_path_series_literal(
                    q2,
                    &p.rebound_orifice,
                    &p.rebound_valve,
                    bypass.as_ref(),
                    oil,
                ),
            };
            p_cmp = p.gas_pressure_pa - foot.dp_pa;
            p_reb = p_cmp + piston.dp_pa;
            st.piston_valve_flow_m3_s = piston.q_valve_m3_s;
            st.bypass_flow_m3_s = piston.q_bypass_m3_s;
            st.foot_valve_flow_m3_s = q1;
            st.piston_valve_opening_m = piston.opening_m;
            st.foot_valve_opening_m = foot.opening_m;
        } else if velocity_m_s < 0.0 {
            let q3 = annulus * speed;
            let q4 = self.rod_area_m2 * speed;
            let piston = solve_path(q3, &p.intake_orifice, &p.intake_valve, bypass.as_ref(), oil);
            let foot = match p.topology {
                ValveTopology::Parallel => {
                    solve_path(q4, &p.compression_orifice, &p.compression_valve, None, oil)
                }
                ValveTopology::SeriesLiteral => solve_path_series_literal(
                    q4,
                    &p.compression_orifice,
                    &p.compression_valve,
                    None,
                    oil,
                ),
            };
            p_cmp = p.gas_pressure_pa + foot.dp_pa;
            p_reb = p_cmp - piston.dp_pa;
            st.piston_valve_flow_m3_s = -piston.q_valve_m3_s;
            st.bypass_flow_m3_s = -piston.q_bypass_m3_s;
            st.foot_valve_flow_m3_s = -q4;
            st.piston_valve_opening_m = piston.opening_m;
            st.foot_valve_opening_m = foot.opening_m;
        } else {
            p_cmp = p.gas_pressure_pa;
            p_reb = p.gas_pressure_pa;
        }
        st.rebound_chamber_pressure_pa = p_reb;
        st.compression_chamber_pressure_pa = p_cmp;
        st.reservoir_pressure_pa = p.gas_pressure_pa;
        st.gas_force_n = -p.gas_pressure_pa * self.rod_area_m2;
        st.friction_force_n = p.friction.force_n(velocity_m_s);
        st.force_n = p_reb * annulus - p_cmp * self.piston_area_m2 + st.friction_force_n;
        st
    }

    /// Hydraulic force without gas and friction, N (what the tabulated path stores).
    pub fn hydraulic_force_n(&self, phi: f64, velocity_m_s: f64) -> f64 {
        let s = self.evaluate_at_open_fraction(phi, velocity_m_s);
        s.force_n - s.gas_force_n - s.friction_force_n
    }

    /// Rod friction.
    pub fn friction(&self) -> &RodFriction {
        &self.params.friction
    }

    /// Lowest piston speed at which the rebound valve (`rebound = true`) or the base
    /// compression valve starts to open, at bypass open fraction `phi`, m/s. `None` if it
    /// stays shut up to 5 m/s.
    pub fn valve_opening_velocity_m_s(&self, phi: f64, rebound: bool) -> Option<f64> {
        let sign = if rebound { 1.0 } else { -1.0 };
        let opening = |v: f64| {
            let s = self.evaluate_at_open_fraction(phi, sign * v);
            if rebound {
                s.piston_valve_opening_m
            } else {
                s.foot_valve_opening_m
            }
        };
        let (mut lo, mut hi) = (0.0, 5.0);
        if opening(hi) <= 0.0 {
            return None;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if opening(mid) > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        Some(hi)
    }
}

impl Damper for VsaDamper {
    fn name(&self) -> &str {
        &self.name
    }

    #[inline]
    fn evaluate(&self, position_m: f64, velocity_m_s: f64) -> DamperState {
        self.evaluate_at_open_fraction(self.bypass_open_fraction(position_m), velocity_m_s)
    }

    fn travel_range_m(&self) -> Option<(f64, f64)> {
        Some(self.params.travel_range_m)
    }

    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        match self.mode {
            BypassMode::PositionSensitive => {
                let b = &self.params.bypass;
                let h = b.open_half_span_m();
                Some((b.center_position_m - h, b.center_position_m + h))
            }
            _ => None,
        }
    }
}
