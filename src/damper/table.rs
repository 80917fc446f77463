//! Tabulated fast path of the VSA for the vehicle simulation.
//!
//! The force depends on position only through the bypass open fraction `φ(x)`, which is
//! cheap and exact. The hydraulic force `F_h(φ, v)` is tabulated per stroke on a grid
//! uniform in `φ` and `sinh`-spaced in `|v|` (dense near zero, where the valves open),
//! and interpolated bilinearly; gas force and friction are added exactly. Beyond the
//! table's speed range the last segment is extended linearly. The accuracy over the
//! operating range is checked against the exact solve in `tests/damper_table.rs`.

use super::vsa::VsaDamper;
use super::{Damper, DamperState};

/// Grid size and range of a [`TabulatedVsa`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableGrid {
    /// Points in the open fraction, including 0 and 1.
    pub open_fraction_points: usize,
    /// Intervals in speed per stroke.
    pub speed_intervals: usize,
    /// Highest tabulated speed, m/s.
    pub max_speed_m_s: f64,
    /// Grading of the speed grid (`sinh` stretch; larger = denser near zero).
    pub stretch: f64,
}

impl Default for TableGrid {
    fn default() -> Self {
        Self {
            open_fraction_points: 81,
            speed_intervals: 200,
            max_speed_m_s: 3.0,
            stretch: 10.0,
        }
    }
}

/// The VSA with its hydraulic force read from a precomputed table.
#[derive(Debug, Clone)]
pub struct TabulatedVsa {
    exact: VsaDamper,
    grid: TableGrid,
    sinh_stretch: f64,
    speeds: Vec<f64>,
    /// `[stroke][phi][speed]` flattened; stroke 0 = rebound, 1 = compression (force
    /// magnitudes).
    force: Vec<f64>,
}

impl TabulatedVsa {
    /// Tabulate `exact` on `grid`.
    pub fn new(exact: VsaDamper, grid: TableGrid) -> Self {
        let n = grid.speed_intervals;
        let sinh_stretch = grid.stretch.sinh();
        let speeds: Vec<f64> = (0..=n)
            .map(|i| {
                grid.max_speed_m_s * (grid.stretch * i as f64 / n as f64).sinh() / sinh_stretch
            })
            .collect();
        let np = grid.open_fraction_points;
        let mut force = Vec::with_capacity(2 * np * (n + 1));
        for sign in [1.0, -1.0] {
            for ip in 0..np {
                let phi = ip as f64 / (np - 1) as f64;
                for &s in &speeds {
                    force.push(sign * exact.hydraulic_force_n(phi, sign * s));
                }
            }
        }
        Self {
            exact,
            grid,
            sinh_stretch,
            speeds,
            force,
        }
    }

    /// The exact model behind the table.
    pub fn exact(&self) -> &VsaDamper {
        &self.exact
    }

    /// Hydraulic force (no gas, no friction) at open fraction `phi` and `velocity_m_s`.
    #[inline]
    pub fn hydraulic_force_n(&self, phi: f64, velocity_m_s: f64) -> f64 {
        let n = self.grid.speed_intervals;
        let np = self.grid.open_fraction_points;
        let s = velocity_m_s.abs();
        let u = (s / self.grid.max_speed_m_s * self.sinh_stretch).asinh() / self.grid.stretch
            * n as f64;
        let i = (u as usize).min(n - 1);
        let t = (s - self.speeds[i]) / (self.speeds[i + 1] - self.speeds[i]);
        let pu = phi.clamp(0.0, 1.0) * (np - 1) as f64;
        let j = (pu as usize).min(np - 2);
        let w = pu - j as f64;
        let stroke = usize::from(velocity_m_s < 0.0);
        let row = |jj: usize| {
            let base = (stroke * np + jj) * (n + 1) + i;
            let (a, b) = (self.force[base], self.force[base + 1]);
            a + t * (b - a)
        };
        let mag = row(j) * (1.0 - w) + row(j + 1) * w;
        mag.copysign(velocity_m_s) * f64::from(u8::from(s > 0.0))
    }
}

impl Damper for TabulatedVsa {
    fn name(&self) -> &str {
        self.exact.name()
    }

    #[inline]
    fn evaluate(&self, position_m: f64, velocity_m_s: f64) -> DamperState {
        let phi = self.exact.bypass_open_fraction(position_m);
        let gas = -self.exact.params().gas_pressure_pa * self.exact.rod_area_m2();
        let friction = self.exact.friction().force_n(velocity_m_s);
        DamperState {
            force_n: self.hydraulic_force_n(phi, velocity_m_s) + gas + friction,
            gas_force_n: gas,
            friction_force_n: friction,
            reservoir_pressure_pa: self.exact.params().gas_pressure_pa,
            bypass_open_fraction: phi,
            ..DamperState::default()
        }
    }

    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        self.exact.bypass_span_m()
    }

    fn travel_range_m(&self) -> Option<(f64, f64)> {
        self.exact.travel_range_m()
    }
}
