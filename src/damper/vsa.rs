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

use super::flow::{
    BypassGrooves, ControlValve, DoubleLandCheckValve, NotchedValve, Orifice, PreparedCheckValve,
    PreparedNotchedValve, Restriction, ValveTopology,
};
use super::oil::{OilSpec, OilState};
use super::solve::{PRESSURE_ATOL_PA, PRESSURE_RTOL, brent};
use super::thermal::ThermalSpec;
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

/// Piston speed below which the model treats the piston as at rest, m/s.
const MIN_SPEED_M_S: f64 = 1e-12;

/// Atmospheric pressure on the rod end, Pa (ISO 2533 standard atmosphere at sea level):
/// converts the model's gauge pressures to absolute ones.
pub const ATMOSPHERIC_PRESSURE_PA: f64 = 101_325.0;

/// The reservoir's gas spring: gas (nitrogen) of volume `V0` at gauge pressure `P0` with
/// the piston at the reference position and the damper at the charge temperature,
/// compressed polytropically by the rod and by the oil's thermal expansion, and heated
/// with the damper (one lump: gas, oil and tubes at one temperature):
/// `p_abs = p0_abs · (V0/V)^n · T/T_charge`, `V = V0 + A_g·(x − x_ref) − V_oil·β·(T − T_charge)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasSpring {
    /// Charge pressure P0 (gauge) at the reference position and charge temperature, Pa.
    pub charge_pressure_pa: f64,
    /// Gas volume at the reference position and charge temperature, m³.
    pub volume_m3: f64,
    /// Polytropic index (1 isothermal, 1.4 adiabatic nitrogen).
    pub polytropic_index: f64,
    /// Piston position at which the gas is at P0 (mid-stroke), m.
    pub reference_position_m: f64,
    /// Temperature at which the damper was charged, °C.
    pub charge_temperature_c: f64,
    /// Oil volume whose thermal expansion goes into the reservoir, m³.
    pub oil_volume_m3: f64,
    /// The oil's volumetric expansion coefficient, 1/K.
    pub oil_expansion_per_k: f64,
}

impl GasSpring {
    /// Gauge gas pressure with the piston at `position_m` (clamped to `travel_m`) at the
    /// charge temperature, for rod area `rod_area_m2`, Pa.
    #[inline]
    pub fn pressure_pa(&self, position_m: f64, rod_area_m2: f64, travel_m: (f64, f64)) -> f64 {
        self.pressure_at_pa(position_m, self.charge_temperature_c, rod_area_m2, travel_m)
    }

    /// Gauge gas pressure at `position_m` (clamped to `travel_m`) with the damper at
    /// `temperature_c`, Pa.
    #[inline]
    pub fn pressure_at_pa(
        &self,
        position_m: f64,
        temperature_c: f64,
        rod_area_m2: f64,
        travel_m: (f64, f64),
    ) -> f64 {
        let x = position_m.clamp(travel_m.0, travel_m.1);
        let dx = x - self.expansion_shift_m(temperature_c, rod_area_m2);
        self.pressure_at_charge_temperature_abs_pa(dx, rod_area_m2)
            * self.temperature_ratio(temperature_c)
            - ATMOSPHERIC_PRESSURE_PA
    }

    /// The oil's expansion from the charge temperature as an equivalent rod position
    /// shift, m (the gas shrinks as if the rod had entered this far).
    #[inline]
    pub fn expansion_shift_m(&self, temperature_c: f64, rod_area_m2: f64) -> f64 {
        self.oil_volume_m3 * self.oil_expansion_per_k * (temperature_c - self.charge_temperature_c)
            / rod_area_m2
    }

    /// Gas temperature over the charge temperature (absolute).
    #[inline]
    pub fn temperature_ratio(&self, temperature_c: f64) -> f64 {
        (temperature_c + 273.15) / (self.charge_temperature_c + 273.15)
    }

    /// Absolute pressure at the charge temperature with the rod at `x_m` (no clamp), Pa.
    #[inline]
    pub fn pressure_at_charge_temperature_abs_pa(&self, x_m: f64, rod_area_m2: f64) -> f64 {
        let v = self.volume_m3 + rod_area_m2 * (x_m - self.reference_position_m);
        (self.charge_pressure_pa + ATMOSPHERIC_PRESSURE_PA)
            * (self.volume_m3 / v).powf(self.polytropic_index)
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
    /// Reservoir gas spring (charge P0 at the reference position).
    pub gas: GasSpring,
    /// Absolute pressure below which the oil releases gas and vapour (cavitates), Pa.
    pub cavitation_pressure_abs_pa: f64,
    /// Lumped thermal model of oil and tubes.
    pub thermal: super::thermal::ThermalSpec,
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
    /// The controllable valve (`[control_valve]`), used by the semi-active variant only
    /// ([`VsaDamper::semi_active`]); `vsa`, `passive_hard` and `passive_soft` are the
    /// paper's damper without it.
    pub control_valve: Option<ControlValveSpec>,
}

/// The controllable valve of the semi-active variant and how its grooves act.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlValveSpec {
    /// The valve.
    pub valve: ControlValve,
    /// The bypass grooves beside it (`grooves` key: `closed` by default, so that the
    /// valve spans the range from `passive_hard` to about `passive_soft`).
    pub grooves: BypassMode,
}

impl VsaParams {
    /// The oil volume whose expansion goes into the reservoir, m³.
    pub fn thermal_oil_volume_m3(&self) -> f64 {
        self.gas.oil_volume_m3
    }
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
    /// The controllable valve, when this is the semi-active variant.
    valve: Option<ControlValve>,
}

/// Restrictions in parallel across the piston beside its valve chain (the grooves and the
/// controllable valve), at one oil state: at most two.
#[derive(Debug, Clone, Copy, Default)]
struct ParallelBypass {
    r: [Option<Restriction>; 2],
}

impl ParallelBypass {
    fn new(orifices: [Option<Orifice>; 2], oil: &OilState) -> Self {
        Self {
            r: orifices.map(|o| o.filter(|o| o.area_m2 > 0.0).map(|o| o.restriction(oil))),
        }
    }
    fn is_open(&self) -> bool {
        self.r.iter().any(Option::is_some)
    }
    #[inline]
    fn flow_m3_s(&self, dp_pa: f64) -> f64 {
        self.r.iter().flatten().map(|r| r.flow_m3_s(dp_pa)).sum()
    }
    /// The one open restriction, when exactly one is open.
    fn single(&self) -> Option<Restriction> {
        match self.r {
            [Some(r), None] | [None, Some(r)] => Some(r),
            _ => None,
        }
    }
}

/// Solution of one valve path (orifice then valve, the chain in parallel with the bypass).
#[derive(Debug, Clone, Copy, Default)]
struct PathSolution {
    /// Pressure drop across the path, Pa.
    dp_pa: f64,
    /// Pressure drop across the valve alone, Pa.
    valve_dp_pa: f64,
    /// Flow through the valve chain, m³/s.
    q_valve_m3_s: f64,
    /// Flow through the bypass, m³/s.
    q_bypass_m3_s: f64,
    /// Valve opening, m.
    opening_m: f64,
}

/// Names of the flow elements, in the order of [`VsaDamper::element_flows`]; `dyno fs`
/// writes `<name>_flow_m3_s`, `<name>_dp_pa` and `<name>_area_m2` for each.
pub const ELEMENT_NAMES: [&str; 11] = [
    "rebound_orifice",
    "rebound_notch",
    "rebound_valve_gap",
    "bypass",
    "intake_orifice",
    "intake_valve_gap",
    "compression_orifice",
    "compression_notch",
    "compression_valve_gap",
    "suction_orifice",
    "suction_valve_gap",
];

/// One flow element at one instant: flow (in the stroke's direction), pressure drop and
/// open flow area. An element the stroke does not use is all zero.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ElementFlow {
    /// Flow, m³/s (≥ 0).
    pub flow_m3_s: f64,
    /// Pressure drop, Pa (≥ 0).
    pub dp_pa: f64,
    /// Open flow area, m².
    pub area_m2: f64,
}

/// A valve whose flow is an explicit monotone function of its pressure drop, with its
/// oil-dependent coefficients computed once per solve (the laws live in `flow.rs`).
trait ValveLaw {
    type Prepared: PreparedValve;
    fn prepare_for(&self, oil: &OilState) -> Self::Prepared;
}

trait PreparedValve {
    fn flow(&self, dp_pa: f64) -> f64;
    fn opening(&self, dp_pa: f64) -> f64;
    /// A pressure at which the valve alone passes at least `q`.
    fn upper_bound(&self, q: f64) -> f64;
}

impl ValveLaw for NotchedValve {
    type Prepared = PreparedNotchedValve;
    fn prepare_for(&self, oil: &OilState) -> PreparedNotchedValve {
        self.prepare(oil)
    }
}

impl PreparedValve for PreparedNotchedValve {
    #[inline]
    fn flow(&self, dp_pa: f64) -> f64 {
        self.flow_m3_s(dp_pa)
    }
    #[inline]
    fn opening(&self, dp_pa: f64) -> f64 {
        self.opening_m(dp_pa)
    }
    fn upper_bound(&self, q: f64) -> f64 {
        self.pressure_upper_bound_pa(q)
    }
}

impl ValveLaw for DoubleLandCheckValve {
    type Prepared = PreparedCheckValve;
    fn prepare_for(&self, oil: &OilState) -> PreparedCheckValve {
        self.prepare(oil)
    }
}

impl PreparedValve for PreparedCheckValve {
    #[inline]
    fn flow(&self, dp_pa: f64) -> f64 {
        self.flow_m3_s(dp_pa)
    }
    #[inline]
    fn opening(&self, dp_pa: f64) -> f64 {
        self.gap_m(dp_pa)
    }
    fn upper_bound(&self, q: f64) -> f64 {
        self.pressure_upper_bound_pa(q)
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
    bypass: Option<&ParallelBypass>,
    oil: &OilState,
) -> PathSolution {
    if q <= 0.0 {
        return PathSolution::default();
    }
    let valve = valve.prepare_for(oil);
    let orifice = orifice.restriction(oil);
    // Padded so that rounding cannot leave the residual at `hi` a hair below zero.
    let hi = valve.upper_bound(q) * (1.0 + 1e-9) + 1e-3;
    let b = bypass.filter(|b| b.is_open());
    let residual = |p: f64| {
        let qv = valve.flow(p);
        match &b {
            None => qv - q,
            Some(b) => qv + b.flow_m3_s(p + orifice.pressure_drop_pa(qv)) - q,
        }
    };
    // Narrow the closed-form bracket geometrically first (it can lie orders of magnitude
    // above the root once a valve opens): Brent then starts within a factor of 2.
    let (mut lo, mut up) = (0.0, hi);
    let mut p = 1e3_f64.min(0.25 * hi);
    while p < hi {
        if residual(p) >= 0.0 {
            up = p;
            break;
        }
        lo = p;
        p *= 2.0;
    }
    let p_v = brent(residual, lo, up, PRESSURE_RTOL, PRESSURE_ATOL_PA);
    let q_valve = match b {
        None => q,
        Some(_) => valve.flow(p_v).min(q),
    };
    PathSolution {
        dp_pa: p_v + orifice.pressure_drop_pa(q_valve),
        valve_dp_pa: p_v,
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
    bypass: Option<&ParallelBypass>,
    oil: &OilState,
) -> PathSolution {
    if q <= 0.0 {
        return PathSolution::default();
    }
    let chain = |qv: f64| {
        let (dp, f) = valve.series_literal_drop_pa(qv, oil);
        (dp + orifice.pressure_drop_pa(qv, oil), dp, f)
    };
    // The chain's flow q_v and the bypass' flow at the chain's drop add up to q:
    // q_v + Q_bypass(ΔP_chain(q_v)) − q rises monotonically in q_v on [0, q].
    let q_valve = match bypass.filter(|b| b.is_open()) {
        None => q,
        Some(b) => match b.single() {
            // One restriction: its drop at the rest of the flow (the paper's eq. 8).
            Some(r) => brent(
                |qv| chain(qv).0 - r.pressure_drop_pa(q - qv),
                0.0,
                q,
                1e-12,
                0.0,
            ),
            None => brent(|qv| qv + b.flow_m3_s(chain(qv).0) - q, 0.0, q, 1e-12, 0.0),
        },
    };
    let (dp, valve_dp, f) = chain(q_valve);
    PathSolution {
        dp_pa: dp,
        valve_dp_pa: valve_dp,
        q_valve_m3_s: q_valve,
        q_bypass_m3_s: q - q_valve,
        opening_m: f,
    }
}

/// Elements of a notched valve chain: (orifice, notch, gap).
fn notched_elements(
    s: &PathSolution,
    orifice: &Orifice,
    valve: &NotchedValve,
    topology: ValveTopology,
    oil: &OilState,
) -> [ElementFlow; 3] {
    if s.q_valve_m3_s <= 0.0 {
        return [ElementFlow::default(); 3];
    }
    let orifice_el = ElementFlow {
        flow_m3_s: s.q_valve_m3_s,
        dp_pa: s.dp_pa - s.valve_dp_pa,
        area_m2: orifice.area_m2,
    };
    let gap_area = valve.gap_circumference_m * s.opening_m;
    let (notch, gap) = match topology {
        ValveTopology::Parallel => {
            // With the gap shut the notch carries everything (the split's rounding must
            // not leave a phantom flow through a closed gap).
            let qn = if gap_area > 0.0 {
                valve
                    .notch(oil)
                    .flow_m3_s(s.valve_dp_pa)
                    .min(s.q_valve_m3_s)
            } else {
                s.q_valve_m3_s
            };
            (
                ElementFlow {
                    flow_m3_s: qn,
                    // Shut gap: the notch's own law at its flow (equal to the solved drop
                    // to the solver's tolerance, and exact at vanishing flows).
                    dp_pa: if gap_area > 0.0 {
                        s.valve_dp_pa
                    } else {
                        valve.notch(oil).pressure_drop_pa(qn)
                    },
                    area_m2: valve.notch_area_m2(),
                },
                ElementFlow {
                    flow_m3_s: s.q_valve_m3_s - qn,
                    dp_pa: if gap_area > 0.0 { s.valve_dp_pa } else { 0.0 },
                    area_m2: gap_area,
                },
            )
        }
        ValveTopology::SeriesLiteral => {
            let notch_dp = valve.notch(oil).pressure_drop_pa(s.q_valve_m3_s);
            let open = gap_area > 0.0;
            (
                ElementFlow {
                    flow_m3_s: s.q_valve_m3_s,
                    dp_pa: notch_dp,
                    area_m2: valve.notch_area_m2(),
                },
                ElementFlow {
                    flow_m3_s: if open { s.q_valve_m3_s } else { 0.0 },
                    dp_pa: if open { s.valve_dp_pa - notch_dp } else { 0.0 },
                    area_m2: gap_area,
                },
            )
        }
    };
    [orifice_el, notch, gap]
}

/// Elements of a check-valve chain: (orifice, valve gap).
fn check_elements(
    s: &PathSolution,
    orifice: &Orifice,
    valve: &DoubleLandCheckValve,
) -> [ElementFlow; 2] {
    if s.q_valve_m3_s <= 0.0 {
        return [ElementFlow::default(); 2];
    }
    [
        ElementFlow {
            flow_m3_s: s.q_valve_m3_s,
            dp_pa: s.dp_pa - s.valve_dp_pa,
            area_m2: orifice.area_m2,
        },
        ElementFlow {
            flow_m3_s: s.q_valve_m3_s,
            dp_pa: s.valve_dp_pa,
            area_m2: valve.area_m2(s.valve_dp_pa),
        },
    ]
}

/// Everything one evaluation finds.
#[derive(Debug, Clone, Copy)]
pub struct VsaSolution {
    /// Force and diagnostics.
    pub state: DamperState,
    /// Every flow element, in the order of [`ELEMENT_NAMES`].
    pub elements: [ElementFlow; 11],
    /// Hydraulic force without cavitation, gas and friction, N.
    pub hydraulic_force_n: f64,
    /// The drop that lowers the chamber being refilled below the gas pressure, Pa: in
    /// rebound the suction chain's drop `P1` (compression chamber), in compression
    /// `P3 − P4` (the rebound chamber sits `P3 − P4` below the gas). Cavitation clamps
    /// that chamber.
    pub cavitation_drop_pa: f64,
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
            valve: None,
        }
    }

    /// The semi-active variant: the file's `[control_valve]` across the piston, its
    /// grooves acting as that section says. Named `semi_active`.
    pub fn semi_active(params: VsaParams, oil_temperature_c: f64) -> Result<Self, String> {
        let spec = params.control_valve.ok_or(
            "the damper file has no [control_valve] section: a semi-active damper needs one",
        )?;
        let mut d = Self::new(params, spec.grooves, oil_temperature_c);
        d.valve = Some(spec.valve);
        d.name = "semi_active".into();
        Ok(d)
    }

    /// The controllable valve, for the semi-active variant.
    pub fn control_valve(&self) -> Option<&ControlValve> {
        self.valve.as_ref()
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

    /// Gauge gas pressure with the piston at `position_m` and the damper at its own oil
    /// temperature, Pa.
    #[inline]
    pub fn gas_pressure_pa(&self, position_m: f64) -> f64 {
        self.gas_pressure_at_pa(position_m, self.oil.temperature_c)
    }

    /// Gauge gas pressure with the piston at `position_m` and the damper at
    /// `temperature_c`, Pa.
    #[inline]
    pub fn gas_pressure_at_pa(&self, position_m: f64, temperature_c: f64) -> f64 {
        self.params.gas.pressure_at_pa(
            position_m,
            temperature_c,
            self.rod_area_m2,
            self.params.travel_range_m,
        )
    }

    /// Evaluate at a given bypass open fraction instead of a position (the tabulated fast
    /// path and the sensitivity study use this), with the gas at its charge pressure.
    pub fn evaluate_at_open_fraction(&self, phi: f64, velocity_m_s: f64) -> DamperState {
        self.solve(
            phi,
            self.params.gas.charge_pressure_pa,
            velocity_m_s,
            &self.oil,
        )
        .state
    }

    /// Oil state at `temperature_c`.
    pub fn oil_at(&self, temperature_c: f64) -> OilState {
        self.params.oil.at(temperature_c)
    }

    /// The full solution at `position_m`, `velocity_m_s` and oil `oil`.
    pub fn solve_at(&self, position_m: f64, velocity_m_s: f64, oil: &OilState) -> VsaSolution {
        self.solve(
            self.bypass_open_fraction(position_m),
            self.gas_pressure_at_pa(position_m, oil.temperature_c),
            velocity_m_s,
            oil,
        )
    }

    /// The model: both strokes, bypass open fraction `phi`, gauge gas pressure `p_gas`;
    /// the controllable valve (if any) at command 0, its minimum area.
    pub fn solve(&self, phi: f64, p_gas: f64, velocity_m_s: f64, oil: &OilState) -> VsaSolution {
        self.solve_commanded(phi, 0.0, p_gas, velocity_m_s, oil)
    }

    /// The model with the controllable valve at `command` (0 = minimum area … 1 = maximum;
    /// ignored without a valve): it joins the grooves in parallel with the piston valve
    /// chain, in the same split.
    pub fn solve_commanded(
        &self,
        phi: f64,
        command: f64,
        p_gas: f64,
        velocity_m_s: f64,
        oil: &OilState,
    ) -> VsaSolution {
        let p = &self.params;
        let annulus = self.piston_area_m2 - self.rod_area_m2;
        let bypass = (phi > 0.0).then(|| p.bypass.orifice(phi));
        let cv = self.valve.and_then(|v| v.orifice(command));
        let parallel = ParallelBypass::new([bypass, cv], oil);
        let groove_r = bypass.map(|b| b.restriction(oil));
        let speed = velocity_m_s.abs();
        let p_cav = p.cavitation_pressure_abs_pa - ATMOSPHERIC_PRESSURE_PA;
        let mut st = DamperState {
            bypass_open_fraction: phi,
            oil_temperature_c: oil.temperature_c,
            ..DamperState::default()
        };
        let mut el = [ElementFlow::default(); 11];
        let (p_reb, p_cmp, f_h, cav_drop);
        // The grooves' share of the parallel flow at the path's drop (the rest is the
        // controllable valve's).
        let groove_q = |s: &PathSolution| match (&groove_r, cv) {
            (None, _) => 0.0,
            (Some(_), None) => s.q_bypass_m3_s,
            (Some(r), Some(_)) => r.flow_m3_s(s.dp_pa).min(s.q_bypass_m3_s),
        };
        let bypass_el = |s: &PathSolution| {
            let q = groove_q(s);
            ElementFlow {
                flow_m3_s: q,
                dp_pa: if q > 0.0 { s.dp_pa } else { 0.0 },
                area_m2: bypass.map_or(0.0, |b| b.area_m2),
            }
        };
        st.control_valve_area_m2 = cv.map_or(0.0, |o| o.area_m2);
        // Below a picometre per second the piston is at rest: the flows there (< 1e-15
        // m³/s) are far below what the solver's 1e-6 Pa tolerance resolves.
        if speed < MIN_SPEED_M_S {
            p_cmp = p_gas;
            p_reb = p_gas;
            f_h = 0.0;
            cav_drop = 0.0;
        } else if velocity_m_s > 0.0 {
            let q2 = annulus * speed;
            let q1 = self.rod_area_m2 * speed;
            let mut foot = solve_path(q1, &p.suction_orifice, &p.suction_valve, None, oil);
            let piston = match p.topology {
                ValveTopology::Parallel => solve_path(
                    q2,
                    &p.rebound_orifice,
                    &p.rebound_valve,
                    Some(&parallel),
                    oil,
                ),
                ValveTopology::SeriesLiteral => solve_path_series_literal(
                    q2,
                    &p.rebound_orifice,
                    &p.rebound_valve,
                    Some(&parallel),
                    oil,
                ),
            };
            f_h = piston.dp_pa * annulus + foot.dp_pa * self.rod_area_m2;
            cav_drop = foot.dp_pa;
            // The compression chamber is refilled through the foot valve; it cannot fall
            // below the cavitation pressure (the oil releases gas instead). The rebound
            // chamber stays full, so the piston still passes q2; the foot valve passes
            // only what the available drop p_gas − p_cav drives, and a void grows.
            let unclamped = p_gas - foot.dp_pa;
            let mut q_foot = q1;
            if unclamped < p_cav {
                st.cavitating = 1.0;
                let available = p_gas - p_cav;
                q_foot = if available > 0.0 {
                    brent(
                        |q| {
                            solve_path(q, &p.suction_orifice, &p.suction_valve, None, oil).dp_pa
                                - available
                        },
                        0.0,
                        q1,
                        1e-10,
                        0.0,
                    )
                } else {
                    0.0
                };
                foot = solve_path(q_foot, &p.suction_orifice, &p.suction_valve, None, oil);
            }
            p_cmp = unclamped.max(p_cav);
            p_reb = p_cmp + piston.dp_pa;
            let [o, n, g] = notched_elements(
                &piston,
                &p.rebound_orifice,
                &p.rebound_valve,
                p.topology,
                oil,
            );
            (el[0], el[1], el[2], el[3]) = (o, n, g, bypass_el(&piston));
            let [so, sg] = check_elements(&foot, &p.suction_orifice, &p.suction_valve);
            (el[9], el[10]) = (so, sg);
            st.piston_valve_flow_m3_s = piston.q_valve_m3_s;
            st.bypass_flow_m3_s = groove_q(&piston);
            st.control_valve_flow_m3_s = piston.q_bypass_m3_s - st.bypass_flow_m3_s;
            st.foot_valve_flow_m3_s = q_foot;
            st.piston_valve_opening_m = piston.opening_m;
            st.foot_valve_opening_m = foot.opening_m;
        } else if velocity_m_s < 0.0 {
            let q3 = annulus * speed;
            let q4 = self.rod_area_m2 * speed;
            let intake =
                |q: f64| solve_path(q, &p.intake_orifice, &p.intake_valve, Some(&parallel), oil);
            let base = |q: f64| match p.topology {
                ValveTopology::Parallel => {
                    solve_path(q, &p.compression_orifice, &p.compression_valve, None, oil)
                }
                ValveTopology::SeriesLiteral => solve_path_series_literal(
                    q,
                    &p.compression_orifice,
                    &p.compression_valve,
                    None,
                    oil,
                ),
            };
            let mut piston = intake(q3);
            let mut foot = base(q4);
            f_h = -piston.dp_pa * annulus - foot.dp_pa * self.rod_area_m2;
            cav_drop = piston.dp_pa - foot.dp_pa;
            // The rebound chamber is refilled through the piston's intake path; it cannot
            // fall below the cavitation pressure. When it would, it is held there, the
            // intake passes only q_i < q3 (what p_cmp − p_cav drives) and the rest of the
            // compression chamber's A_h·|v| leaves through the base valve:
            // p_cav + ΔP_intake(q_i) = p_gas + ΔP_base(A_h|v| − q_i), increasing in q_i,
            // bracketed by [0, q3].
            let unclamped = p_gas + foot.dp_pa - piston.dp_pa;
            let mut q_base = q4;
            if unclamped < p_cav {
                st.cavitating = 1.0;
                let q_total = self.piston_area_m2 * speed;
                let q_i = brent(
                    |qi| p_cav + intake(qi).dp_pa - (p_gas + base(q_total - qi).dp_pa),
                    0.0,
                    q3,
                    1e-10,
                    0.0,
                );
                piston = intake(q_i);
                q_base = q_total - q_i;
                foot = base(q_base);
            }
            p_cmp = p_gas + foot.dp_pa;
            p_reb = (p_cmp - piston.dp_pa).max(p_cav);
            let [io, ig] = check_elements(&piston, &p.intake_orifice, &p.intake_valve);
            (el[4], el[5], el[3]) = (io, ig, bypass_el(&piston));
            let [o, n, g] = notched_elements(
                &foot,
                &p.compression_orifice,
                &p.compression_valve,
                p.topology,
                oil,
            );
            (el[6], el[7], el[8]) = (o, n, g);
            st.piston_valve_flow_m3_s = -piston.q_valve_m3_s;
            st.bypass_flow_m3_s = -groove_q(&piston);
            st.control_valve_flow_m3_s = -(piston.q_bypass_m3_s - groove_q(&piston));
            st.foot_valve_flow_m3_s = -q_base;
            st.piston_valve_opening_m = piston.opening_m;
            st.foot_valve_opening_m = foot.opening_m;
        } else {
            p_cmp = p_gas;
            p_reb = p_gas;
            f_h = 0.0;
            cav_drop = 0.0;
        }
        st.rebound_chamber_pressure_pa = p_reb;
        st.compression_chamber_pressure_pa = p_cmp;
        st.rebound_chamber_abs_pressure_pa = p_reb + ATMOSPHERIC_PRESSURE_PA;
        st.compression_chamber_abs_pressure_pa = p_cmp + ATMOSPHERIC_PRESSURE_PA;
        st.reservoir_pressure_pa = p_gas;
        st.gas_force_n = -p_gas * self.rod_area_m2;
        st.friction_force_n = p.friction.force_n(velocity_m_s);
        st.force_n = p_reb * annulus - p_cmp * self.piston_area_m2 + st.friction_force_n;
        VsaSolution {
            state: st,
            elements: el,
            hydraulic_force_n: f_h,
            cavitation_drop_pa: cav_drop,
        }
    }

    /// Hydraulic force without gas, friction and cavitation, N (what the tabulated path
    /// stores), at this damper's oil temperature.
    pub fn hydraulic_force_n(&self, phi: f64, velocity_m_s: f64) -> f64 {
        self.solve(
            phi,
            self.params.gas.charge_pressure_pa,
            velocity_m_s,
            &self.oil,
        )
        .hydraulic_force_n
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
        self.solve_at(position_m, velocity_m_s, &self.oil).state
    }

    fn evaluate_at_temperature(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
    ) -> DamperState {
        self.solve_at(position_m, velocity_m_s, &self.oil_at(oil_temperature_c))
            .state
    }

    fn evaluate_commanded(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
        command: f64,
    ) -> DamperState {
        let oil = self.oil_at(oil_temperature_c);
        self.solve_commanded(
            self.bypass_open_fraction(position_m),
            command,
            self.gas_pressure_at_pa(position_m, oil.temperature_c),
            velocity_m_s,
            &oil,
        )
        .state
    }

    fn has_control_valve(&self) -> bool {
        self.valve.is_some()
    }

    /// Brent's method on the command (the hydraulic force falls monotonically as the
    /// valve opens).
    fn command_for_force_n(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
        force_n: f64,
    ) -> f64 {
        if self.valve.is_none() {
            return 0.0;
        }
        let demand = force_n * velocity_m_s.signum();
        if velocity_m_s.abs() < MIN_SPEED_M_S || demand <= 0.0 {
            return 1.0;
        }
        let oil = self.oil_at(oil_temperature_c);
        let phi = self.bypass_open_fraction(position_m);
        let p_gas = self.params.gas.charge_pressure_pa;
        let f = |u: f64| {
            self.solve_commanded(phi, u, p_gas, velocity_m_s, &oil)
                .hydraulic_force_n
                .abs()
                - demand
        };
        if f(0.0) <= 0.0 {
            return 0.0;
        }
        if f(1.0) >= 0.0 {
            return 1.0;
        }
        brent(f, 0.0, 1.0, 1e-9, 1e-9)
    }

    fn thermal(&self) -> Option<ThermalSpec> {
        Some(self.params.thermal)
    }

    fn element_flows(&self, position_m: f64, velocity_m_s: f64) -> Option<[ElementFlow; 11]> {
        Some(self.solve_at(position_m, velocity_m_s, &self.oil).elements)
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
