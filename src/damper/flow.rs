//! Flow elements of the damper's hydraulic network (eqs. 2–4, 23–25, 27–30, 38–40, 45–47
//! of Li et al. 2018), each with a law valid over its whole range: a laminar (viscous)
//! resistance in series with a kinetic (jet) loss,
//!
//! `Δp = R_l·Q + K·Q²`,
//!
//! `R_l` from the element's viscous flow length (Hagen–Poiseuille for a port, the
//! parallel-plate slit for notches and valve gaps, Shah & London's rectangular duct for a
//! bypass groove) and `K = ρ/(2·(C·A)²)` from its open area and a loss coefficient that
//! counts the entry contraction and the exit jet (the jet's kinetic energy is lost
//! downstream). At low Reynolds numbers the laminar term dominates, at high ones the
//! kinetic term; the sum is the classic two-term law of short passages (Merritt, Hydraulic
//! Control Systems, 1967, §3.3; Idelchik, Handbook of Hydraulic Resistance, 2008, ch. 4).
//! Because every kinetic coefficient is at least `ρ/(2A²)`, no element passes more flow
//! than its pressure drop can drive: the mean velocity `Q/A ≤ √(2Δp/ρ)`.
//!
//! Flows and drops are taken positive in the direction the stroke drives the oil; every
//! flow is an explicit, monotone function of the pressure drop.

use super::oil::OilState;
use super::plate::PlateSolution;

/// A two-term restriction `Δp = R_l·Q + K·Q²` at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restriction {
    /// Laminar resistance `R_l`, Pa·s/m³.
    pub laminar_pa_s_m3: f64,
    /// Kinetic coefficient `K`, Pa·s²/m⁶.
    pub kinetic_pa_s2_m6: f64,
}

impl Restriction {
    /// Pressure drop for flow `q_m3_s ≥ 0`, Pa.
    #[inline]
    pub fn pressure_drop_pa(&self, q_m3_s: f64) -> f64 {
        q_m3_s * (self.laminar_pa_s_m3 + self.kinetic_pa_s2_m6 * q_m3_s)
    }

    /// Flow for pressure drop `dp_pa` (0 for `dp_pa ≤ 0`), m³/s: the positive root of
    /// `K·Q² + R_l·Q − Δp = 0`, written `2Δp / (R_l + √(R_l² + 4KΔp))` so that it stays
    /// exact when either term vanishes.
    #[inline]
    pub fn flow_m3_s(&self, dp_pa: f64) -> f64 {
        if dp_pa <= 0.0 {
            return 0.0;
        }
        let r = self.laminar_pa_s_m3;
        let den = r + (r * r + 4.0 * self.kinetic_pa_s2_m6 * dp_pa).sqrt();
        if den > 0.0 && den.is_finite() {
            2.0 * dp_pa / den
        } else {
            0.0
        }
    }

    /// A slit of width `b`, height `h` and flow length `L` (parallel plates,
    /// `R_l = 12μL/(b h³)`), with loss coefficient `ζ` on the slit's mean velocity
    /// (`K = ζ ρ / (2 (b h)²)`).
    #[inline]
    pub fn slit(width_m: f64, height_m: f64, length_m: f64, loss: f64, oil: &OilState) -> Self {
        let area = width_m * height_m;
        Self {
            laminar_pa_s_m3: 12.0 * oil.dynamic_viscosity_pa_s * length_m
                / (width_m * height_m.powi(3)),
            kinetic_pa_s2_m6: loss * 0.5 * oil.density_kg_m3 / (area * area),
        }
    }
}

/// Sharp-edged port (nozzle) flow of `N` holes: the paper's `ΔP = ρ/2 · (Q / (C·A))²`
/// plus the Hagen–Poiseuille loss of the holes' length, `R_l = 128 μ l / (N π d⁴)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orifice {
    /// Total flow area of all holes, m².
    pub area_m2: f64,
    /// Discharge coefficient (the paper's "pressure loss coefficient"), in (0, 1].
    pub discharge_coefficient: f64,
    /// Laminar resistance per unit dynamic viscosity, `R_l / μ`, 1/m³ (0: a sharp hole).
    pub laminar_per_viscosity_1_m3: f64,
}

impl Orifice {
    /// `N` round holes of diameter `d` and length `l`.
    pub fn holes(count: u32, diameter_m: f64, length_m: f64, discharge_coefficient: f64) -> Self {
        let n = f64::from(count);
        Self {
            area_m2: n * std::f64::consts::PI * diameter_m * diameter_m / 4.0,
            discharge_coefficient,
            laminar_per_viscosity_1_m3: 128.0 * length_m
                / (n * std::f64::consts::PI * diameter_m.powi(4)),
        }
    }

    /// The two-term law in `oil`.
    #[inline]
    pub fn restriction(&self, oil: &OilState) -> Restriction {
        let ca = self.discharge_coefficient * self.area_m2;
        Restriction {
            laminar_pa_s_m3: self.laminar_per_viscosity_1_m3 * oil.dynamic_viscosity_pa_s,
            kinetic_pa_s2_m6: 0.5 * oil.density_kg_m3 / (ca * ca),
        }
    }

    /// Pressure drop for flow `q_m3_s`, Pa.
    #[inline]
    pub fn pressure_drop_pa(&self, q_m3_s: f64, oil: &OilState) -> f64 {
        if self.area_m2 <= 0.0 {
            return if q_m3_s > 0.0 { f64::INFINITY } else { 0.0 };
        }
        self.restriction(oil).pressure_drop_pa(q_m3_s)
    }

    /// Flow for pressure drop `dp_pa`, m³/s.
    #[inline]
    pub fn flow_m3_s(&self, dp_pa: f64, oil: &OilState) -> f64 {
        if self.area_m2 <= 0.0 {
            return 0.0;
        }
        self.restriction(oil).flow_m3_s(dp_pa)
    }
}

/// Flow through a slit of width `b`, height `h` and length `L` at pressure drop `dp_pa`:
/// laminar `12μL/(b h³)` with the entry/exit loss `loss` (see [`Restriction::slit`]).
#[inline]
pub fn slit_flow_m3_s(
    width_m: f64,
    height_m: f64,
    length_m: f64,
    loss: f64,
    dp_pa: f64,
    oil: &OilState,
) -> f64 {
    if width_m <= 0.0 || height_m <= 0.0 {
        return 0.0;
    }
    Restriction::slit(width_m, height_m, length_m, loss, oil).flow_m3_s(dp_pa)
}

/// A valve plate held shut by a preloaded spring: `ΔP·A = f·K + F` (eqs. 4, 25, 30, 40).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringLoadedDisc {
    /// Area the pressure acts on, m².
    pub force_area_m2: f64,
    /// Spring rate, N/m.
    pub spring_rate_n_m: f64,
    /// Spring preload, N.
    pub preload_n: f64,
}

impl SpringLoadedDisc {
    /// Opening (lift) at pressure drop `dp_pa`, m; zero below the crack pressure.
    #[inline]
    pub fn opening_m(&self, dp_pa: f64) -> f64 {
        ((dp_pa * self.force_area_m2 - self.preload_n) / self.spring_rate_n_m).max(0.0)
    }

    /// Pressure at which the valve starts to lift, Pa.
    pub fn crack_pressure_pa(&self) -> f64 {
        self.preload_n / self.force_area_m2
    }

    /// Pressure drop that gives opening `f_m` (inverse of [`Self::opening_m`] above crack).
    pub fn pressure_for_opening_pa(&self, f_m: f64) -> f64 {
        (self.preload_n + self.spring_rate_n_m * f_m) / self.force_area_m2
    }
}

/// Disc check valve over a double-land seat (the suction valve of the foot valve and the
/// intake valve of the piston, eqs. 24–25 and 39–40): flow through both lands in parallel,
/// `Q = 2π·(r_in/L_in + r_out/L_out)·f³·ΔP / (12·μ)`, with the lift `f` of a
/// spring-loaded disc plus a residual seat clearance `f0` (flatness, leakage) that keeps
/// the flow law continuous through zero flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleLandCheckValve {
    /// Inner land radius, m.
    pub inner_land_radius_m: f64,
    /// Inner land width along the flow, m.
    pub inner_land_width_m: f64,
    /// Outer land radius, m.
    pub outer_land_radius_m: f64,
    /// Outer land width along the flow, m.
    pub outer_land_width_m: f64,
    /// The disc and its spring.
    pub disc: SpringLoadedDisc,
    /// Residual gap of the closed valve, m.
    pub seat_clearance_m: f64,
    /// Entry + exit loss coefficient of each land's slit.
    pub slit_loss: f64,
}

impl DoubleLandCheckValve {
    /// The valve in one oil state: both lands' coefficients computed once.
    #[inline]
    pub fn prepare(&self, oil: &OilState) -> PreparedCheckValve {
        let tau = 2.0 * std::f64::consts::PI;
        PreparedCheckValve {
            inner: VariableSlit::new(
                tau * self.inner_land_radius_m,
                self.inner_land_width_m,
                self.slit_loss,
                oil,
            ),
            outer: VariableSlit::new(
                tau * self.outer_land_radius_m,
                self.outer_land_width_m,
                self.slit_loss,
                oil,
            ),
            disc: self.disc,
            seat_clearance_m: self.seat_clearance_m,
        }
    }

    /// Gap height at `dp_pa`, m.
    #[inline]
    pub fn gap_m(&self, dp_pa: f64) -> f64 {
        self.seat_clearance_m + self.disc.opening_m(dp_pa)
    }

    /// Open flow area (both lands) at `dp_pa`, m².
    pub fn area_m2(&self, dp_pa: f64) -> f64 {
        2.0 * std::f64::consts::PI
            * (self.inner_land_radius_m + self.outer_land_radius_m)
            * self.gap_m(dp_pa)
    }

    /// Flow at pressure drop `dp_pa`, m³/s: both lands in parallel.
    #[inline]
    pub fn flow_m3_s(&self, dp_pa: f64, oil: &OilState) -> f64 {
        self.prepare(oil).flow_m3_s(dp_pa)
    }

    /// A pressure that surely passes `q_m3_s` (the inner land at the bare clearance alone
    /// would), for bracketing.
    pub fn pressure_upper_bound_pa(&self, q_m3_s: f64, oil: &OilState) -> f64 {
        self.prepare(oil).pressure_upper_bound_pa(q_m3_s)
    }
}

/// A slit of fixed width and flow length whose height varies (a valve gap), in one oil
/// state: `R_l = a/h³`, `K = c/h²` (the law of [`Restriction::slit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariableSlit {
    laminar_h3: f64,
    kinetic_h2: f64,
}

impl VariableSlit {
    /// Width `b`, flow length `L`, loss coefficient `ζ`, in `oil`.
    pub fn new(width_m: f64, length_m: f64, loss: f64, oil: &OilState) -> Self {
        Self {
            laminar_h3: 12.0 * oil.dynamic_viscosity_pa_s * length_m / width_m,
            kinetic_h2: loss * 0.5 * oil.density_kg_m3 / (width_m * width_m),
        }
    }

    /// The slit at height `h_m`.
    #[inline]
    pub fn at(&self, h_m: f64) -> Restriction {
        Restriction {
            laminar_pa_s_m3: self.laminar_h3 / (h_m * h_m * h_m),
            kinetic_pa_s2_m6: self.kinetic_h2 / (h_m * h_m),
        }
    }
}

/// A [`DoubleLandCheckValve`] in one oil state (what the solver evaluates many times).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedCheckValve {
    inner: VariableSlit,
    outer: VariableSlit,
    disc: SpringLoadedDisc,
    seat_clearance_m: f64,
}

impl PreparedCheckValve {
    /// Gap height at `dp_pa`, m.
    #[inline]
    pub fn gap_m(&self, dp_pa: f64) -> f64 {
        self.seat_clearance_m + self.disc.opening_m(dp_pa)
    }

    /// Flow at pressure drop `dp_pa`, m³/s: both lands in parallel.
    #[inline]
    pub fn flow_m3_s(&self, dp_pa: f64) -> f64 {
        let g = self.gap_m(dp_pa);
        self.inner.at(g).flow_m3_s(dp_pa) + self.outer.at(g).flow_m3_s(dp_pa)
    }

    /// A pressure that surely passes `q_m3_s`: the inner land at the bare clearance.
    pub fn pressure_upper_bound_pa(&self, q_m3_s: f64) -> f64 {
        self.inner
            .at(self.seat_clearance_m)
            .pressure_drop_pa(q_m3_s)
    }
}

/// What holds a main valve shut and sets its opening.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ValveOpening {
    /// A disc on a preloaded coil spring (the piston's rebound valve).
    Spring(SpringLoadedDisc),
    /// A shim (annular plate) clamped at its inner radius and seated at `seat_radius_m`
    /// with a pre-deflection (seat preload): opening = `w(seat)·ΔP − preload`, `w` from
    /// [`PlateSolution`] (eq. 48).
    Shim {
        /// The solved plate.
        plate: PlateSolution,
        /// Radius at which the shim lifts off its seat, m.
        seat_radius_m: f64,
        /// Pre-deflection of the shim on its seat, m.
        preload_deflection_m: f64,
    },
}

impl ValveOpening {
    /// The opening law above crack as `f = a·ΔP − b`: (a in m/Pa, b in m). Both kinds
    /// are linear in the pressure.
    pub fn linear_law(&self) -> (f64, f64) {
        match self {
            Self::Spring(d) => (
                d.force_area_m2 / d.spring_rate_n_m,
                d.preload_n / d.spring_rate_n_m,
            ),
            Self::Shim {
                plate,
                seat_radius_m,
                preload_deflection_m,
            } => (
                plate.deflection_per_pa(*seat_radius_m),
                *preload_deflection_m,
            ),
        }
    }

    /// Opening at pressure drop `dp_pa`, m.
    #[inline]
    pub fn opening_m(&self, dp_pa: f64) -> f64 {
        match self {
            Self::Spring(d) => d.opening_m(dp_pa),
            Self::Shim {
                plate,
                seat_radius_m,
                preload_deflection_m,
            } => (plate.deflection_per_pa(*seat_radius_m) * dp_pa - preload_deflection_m).max(0.0),
        }
    }

    /// Pressure at which the valve starts to open, Pa.
    pub fn crack_pressure_pa(&self) -> f64 {
        match self {
            Self::Spring(d) => d.crack_pressure_pa(),
            Self::Shim {
                plate,
                seat_radius_m,
                preload_deflection_m,
            } => preload_deflection_m / plate.deflection_per_pa(*seat_radius_m),
        }
    }

    /// Pressure for a given opening above crack, Pa.
    pub fn pressure_for_opening_pa(&self, f_m: f64) -> f64 {
        match self {
            Self::Spring(d) => d.pressure_for_opening_pa(f_m),
            Self::Shim {
                plate,
                seat_radius_m,
                preload_deflection_m,
            } => (f_m + preload_deflection_m) / plate.deflection_per_pa(*seat_radius_m),
        }
    }
}

/// How the bleed notch and the opened valve gap combine (point 1 of the reading notes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValveTopology {
    /// Default. Notch and valve gap are parallel paths across the same valve: they see the
    /// same pressure drop and their flows add. Continuous at valve opening.
    #[default]
    Parallel,
    /// The paper's printed form (eqs. 26–30, 44–47): notch drop and gap drop summed, each
    /// carrying the full flow, the gap drop counted from the moment the notch drop reaches
    /// the crack pressure. Kept for comparison: the force jumps at valve opening.
    SeriesLiteral,
}

/// A main valve with a bleed notch: the piston rebound valve (P22, P23) or the base
/// compression valve (P42, P43).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotchedValve {
    /// Total notch width (number × width), m.
    pub notch_width_m: f64,
    /// Notch height, m.
    pub notch_height_m: f64,
    /// Land (embossing) width: flow length of notch and gap, m.
    pub land_width_m: f64,
    /// Circumference along which the valve gap opens, m.
    pub gap_circumference_m: f64,
    /// What sets the opening.
    pub opening: ValveOpening,
    /// Entry + exit loss coefficient of notch and gap slits.
    pub slit_loss: f64,
}

impl NotchedValve {
    /// The bleed notch alone.
    #[inline]
    pub fn notch(&self, oil: &OilState) -> Restriction {
        Restriction::slit(
            self.notch_width_m,
            self.notch_height_m,
            self.land_width_m,
            self.slit_loss,
            oil,
        )
    }

    /// Open area of the notch, m².
    pub fn notch_area_m2(&self) -> f64 {
        self.notch_width_m * self.notch_height_m
    }

    /// The valve in one oil state: notch, gap and opening law computed once.
    #[inline]
    pub fn prepare(&self, oil: &OilState) -> PreparedNotchedValve {
        let (opening_per_pa, opening_offset_m) = self.opening.linear_law();
        PreparedNotchedValve {
            notch: self.notch(oil),
            gap: VariableSlit::new(
                self.gap_circumference_m,
                self.land_width_m,
                self.slit_loss,
                oil,
            ),
            opening_per_pa,
            opening_offset_m,
        }
    }

    #[inline]
    fn gap_flow_at_opening(&self, f_m: f64, dp_pa: f64, oil: &OilState) -> f64 {
        slit_flow_m3_s(
            self.gap_circumference_m,
            f_m,
            self.land_width_m,
            self.slit_loss,
            dp_pa,
            oil,
        )
    }

    /// Parallel topology: flow through notch and gap at pressure drop `dp_pa`, m³/s.
    #[inline]
    pub fn flow_m3_s(&self, dp_pa: f64, oil: &OilState) -> f64 {
        self.prepare(oil).flow_m3_s(dp_pa)
    }

    /// Series-literal topology: pressure drop for flow `q_m3_s`, and the opening.
    pub fn series_literal_drop_pa(&self, q_m3_s: f64, oil: &OilState) -> (f64, f64) {
        let notch_dp = self.notch(oil).pressure_drop_pa(q_m3_s);
        let crack = self.opening.crack_pressure_pa();
        if notch_dp < crack {
            return (notch_dp, 0.0);
        }
        // Gap drop P_g with q = gap flow at opening f(P_g): parametrise by the opening f,
        // along which q(f) rises monotonically from zero.
        let q_of_f =
            |f: f64| self.gap_flow_at_opening(f, self.opening.pressure_for_opening_pa(f), oil);
        let mut hi = 1e-5;
        while q_of_f(hi) < q_m3_s {
            hi *= 2.0;
        }
        let f = super::solve::brent(|f| q_of_f(f) - q_m3_s, 0.0, hi, 1e-12, 1e-15);
        (notch_dp + self.opening.pressure_for_opening_pa(f), f)
    }
}

/// A [`NotchedValve`] in one oil state (what the solver evaluates many times).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedNotchedValve {
    notch: Restriction,
    gap: VariableSlit,
    /// Opening `f = max(a·Δp − b, 0)`.
    opening_per_pa: f64,
    opening_offset_m: f64,
}

impl PreparedNotchedValve {
    /// Valve opening at `dp_pa`, m.
    #[inline]
    pub fn opening_m(&self, dp_pa: f64) -> f64 {
        (self.opening_per_pa * dp_pa - self.opening_offset_m).max(0.0)
    }

    /// Parallel topology: flow through notch and gap at `dp_pa`, m³/s.
    #[inline]
    pub fn flow_m3_s(&self, dp_pa: f64) -> f64 {
        let f = self.opening_m(dp_pa);
        let gap = if f > 0.0 {
            self.gap.at(f).flow_m3_s(dp_pa)
        } else {
            0.0
        };
        self.notch.flow_m3_s(dp_pa) + gap
    }

    /// A pressure that surely passes `q_m3_s`: the notch alone.
    pub fn pressure_upper_bound_pa(&self, q_m3_s: f64) -> f64 {
        self.notch.pressure_drop_pa(q_m3_s)
    }
}

/// The bypass grooves in the inner tube wall (eqs. 7, 32, 42): nozzle flow through the
/// grooves' section, scaled by the open fraction that the piston position sets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BypassGrooves {
    /// Number of grooves.
    pub count: u32,
    /// Width of one groove (around the tube), m.
    pub width_m: f64,
    /// Flow section of one groove, m² (width × depth unless a diameter overrides it).
    pub section_m2: f64,
    /// Length of the groove along the tube, m.
    pub length_m: f64,
    /// Piston position at which the piston land is centred in the grooved span, m.
    pub center_position_m: f64,
    /// Width of the piston land (seal band) that covers the groove, m.
    pub piston_land_width_m: f64,
    /// Discharge coefficient of the metering ports (entry contraction; the jet's exit
    /// loss is the kinetic term itself).
    pub discharge_coefficient: f64,
}

impl BypassGrooves {
    /// Open fraction (0 = no bypass, 1 = full groove section) at piston `position_m`.
    ///
    /// Transition model: the groove connects the two chambers only while it reaches past
    /// both edges of the piston land. Past each edge the groove mouth is uncovered over a
    /// length `s` (spool-valve metering), giving a port of area `width·s` in series with
    /// the groove section `A`; three orifices in series with one discharge coefficient
    /// give `A_eff = A / sqrt(1 + (A/(w·s_1))² + (A/(w·s_2))²)`. The fraction rises
    /// continuously from 0 as a land edge uncovers a groove end, reaching 90 % about two
    /// groove depths in. Outside the span it is exactly zero.
    #[inline]
    pub fn open_fraction(&self, position_m: f64) -> f64 {
        let half_land = 0.5 * self.piston_land_width_m;
        let x = position_m - self.center_position_m;
        let s_ext = 0.5 * self.length_m - (x + half_land);
        let s_cmp = (x - half_land) + 0.5 * self.length_m;
        if s_ext <= 0.0 || s_cmp <= 0.0 {
            return 0.0;
        }
        let r1 = self.section_m2 / (self.width_m * s_ext);
        let r2 = self.section_m2 / (self.width_m * s_cmp);
        1.0 / (1.0 + r1 * r1 + r2 * r2).sqrt()
    }

    /// Half-width of the positions (about the centre) at which any bypass flows, m.
    pub fn open_half_span_m(&self) -> f64 {
        0.5 * (self.length_m - self.piston_land_width_m)
    }

    /// Total full flow area of all grooves, m².
    pub fn total_section_m2(&self) -> f64 {
        f64::from(self.count) * self.section_m2
    }

    /// Depth of one groove, m.
    pub fn depth_m(&self) -> f64 {
        self.section_m2 / self.width_m
    }

    /// Laminar resistance of all grooves per unit viscosity, 1/m³: fully developed flow
    /// along the part of the groove that runs under the piston band (the friction length
    /// is the band width; the rest of the groove is open chamber on either side), with
    /// Shah & London's `f·Re` of a rectangular duct (Laminar Flow Forced Convection in
    /// Ducts, 1978, eq. 341): `R_l = f Re · μ L / (2 D_h² A)` per groove.
    pub fn laminar_per_viscosity_1_m3(&self) -> f64 {
        let (w, d) = (self.width_m, self.depth_m());
        let alpha = w.min(d) / w.max(d);
        let f_re = 96.0
            * (1.0 - 1.3553 * alpha + 1.9467 * alpha.powi(2) - 1.7012 * alpha.powi(3)
                + 0.9564 * alpha.powi(4)
                - 0.2537 * alpha.powi(5));
        let dh = 2.0 * w * d / (w + d);
        f_re * self.piston_land_width_m / (2.0 * dh * dh * self.total_section_m2())
    }

    /// The grooves as one orifice at open fraction `phi`: the metering ports' area in the
    /// kinetic term, the band-length friction in the laminar term.
    #[inline]
    pub fn orifice(&self, phi: f64) -> Orifice {
        Orifice {
            area_m2: phi * self.total_section_m2(),
            discharge_coefficient: self.discharge_coefficient,
            laminar_per_viscosity_1_m3: self.laminar_per_viscosity_1_m3(),
        }
    }
}

/// The controllable valve of a semi-active VSA (`[control_valve]` in the damper file): a
/// port across the piston, in parallel with the piston valves and the bypass grooves, whose
/// open area a solenoid sets between `min_area_m2` and `max_area_m2` (the principle of a
/// CDC damper's proportional valve: "the cross-sectional area of the communication between
/// the two chambers" is varied electronically). Two-term law: the kinetic loss of a sharp
/// port of the commanded area and discharge coefficient `C`, plus the Hagen–Poiseuille
/// loss of a round port of the same area over the land length `l`,
/// `R_l/μ = 128 l/(π d⁴) = 8π l / A²`.
///
/// The command `u` is the valve's open fraction, 0 to 1: `A = A_min + u·(A_max − A_min)`;
/// `u = 0` is the hardest setting, `u = 1` the softest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlValve {
    /// Flow area at command 0 (the valve's leak; 0 = shut), m².
    pub min_area_m2: f64,
    /// Flow area at command 1, m².
    pub max_area_m2: f64,
    /// Discharge coefficient of the port, in (0, 1].
    pub discharge_coefficient: f64,
    /// Flow length of the metering land, m.
    pub land_length_m: f64,
}

impl ControlValve {
    /// Open area at command `u` (clamped to 0…1), m².
    #[inline]
    pub fn area_m2(&self, command: f64) -> f64 {
        self.min_area_m2 + command.clamp(0.0, 1.0) * (self.max_area_m2 - self.min_area_m2)
    }

    /// The valve at command `u` as an orifice (`None` when its area is zero: shut).
    #[inline]
    pub fn orifice(&self, command: f64) -> Option<Orifice> {
        let a = self.area_m2(command);
        (a > 0.0).then(|| Orifice {
            area_m2: a,
            discharge_coefficient: self.discharge_coefficient,
            laminar_per_viscosity_1_m3: 8.0 * std::f64::consts::PI * self.land_length_m / (a * a),
        })
    }
}
