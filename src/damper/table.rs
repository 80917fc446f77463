//! Tabulated fast path of the VSA for the vehicle simulation.
//!
//! The force depends on position only through the bypass open fraction `φ(x)`, which is
//! cheap and exact. The hydraulic force `F_h(φ, v)` is tabulated per stroke on a grid
//! uniform in `φ` and `sinh`-spaced in `|v|` (dense near zero, where the valves open),
//! and interpolated bilinearly (trilinearly with a temperature axis); gas force, friction
//! and the cavitation floor are added exactly. Beyond the
//! table's speed range the last segment is extended linearly. The accuracy over the
//! operating range is checked against the exact solve in `tests/damper_table.rs`. Each
//! row of speeds is solved on first use (a run reads few of them).
//!
//! A semi-active damper (one with a controllable valve) adds the valve command as a table
//! axis: [`COMMAND_POINTS`] nodes at `u_m = (m/(M−1))²` (dense near the shut valve, where
//! the force changes fastest with its area), interpolated linearly in `√u`; its grooves
//! then need only the open fractions 0 and 1 unless they are position sensitive. The
//! command that gives a demanded force is the exact inverse of that interpolation
//! ([`TabulatedVsa::command_for_force_n`]).

use std::sync::OnceLock;

use super::thermal::ThermalSpec;
use super::vsa::{ATMOSPHERIC_PRESSURE_PA, VsaDamper};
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
    /// Oil temperatures covered, (lowest, highest) °C; `None`: only the damper's own.
    pub temperature_range_c: Option<(f64, f64)>,
    /// Spacing of the temperature nodes above [`FINE_BELOW_C`], °C; below it the spacing
    /// is half this (the viscosity changes fastest in cold oil).
    pub temperature_step_c: f64,
}

/// Command nodes of a semi-active damper's table.
pub const COMMAND_POINTS: usize = 21;

/// Temperature below which the table's temperature nodes are twice as dense, °C.
pub const FINE_BELOW_C: f64 = 40.0;

impl Default for TableGrid {
    fn default() -> Self {
        Self {
            open_fraction_points: 81,
            speed_intervals: 400,
            max_speed_m_s: 3.0,
            stretch: 9.0,
            temperature_range_c: None,
            temperature_step_c: 10.0,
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
    /// Temperature nodes, °C: from `t0_c` in steps of `dt_c / 2` up to `t_fine_c`, then in
    /// steps of `dt_c`; `nt` nodes, `k_fine` of them the dense ones.
    t0_c: f64,
    dt_c: f64,
    t_fine_c: f64,
    k_fine: f64,
    nt: usize,
    /// Open-fraction nodes (the grid's, or 2 for a semi-active damper whose grooves are not
    /// position sensitive).
    np: usize,
    /// Command nodes (1 without a controllable valve).
    nc: usize,
    /// Rows `[temperature][stroke][command][phi]` (stroke 0 = rebound, 1 = compression),
    /// each the hydraulic force magnitude and the cavitation drop over the speeds. A row is
    /// built on first use, so that a run pays only for the open fractions, commands and
    /// temperatures it reaches (a comfort run on the position-sensitive VSA reads a few of
    /// its 2 × 81 rows per temperature).
    rows: Vec<OnceLock<Box<[[f64; 2]]>>>,
    /// Gauge gas pressure over the travel, [`GAS_POINTS`] nodes, linear: the polytropic
    /// power law costs more than the rest of a lookup.
    gas_pa: Vec<f64>,
    gas_x0_m: f64,
    gas_dx_m: f64,
}

/// Nodes of the gas-pressure table over the damper's travel widened by the oil's
/// expansion (about 0.1 mm apart for the shipped damper, where the smooth polytropic
/// curve's linear-interpolation error is below 1e-4 N).
const GAS_POINTS: usize = 4097;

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
        let own = exact.oil().temperature_c;
        let (lo, hi) = grid.temperature_range_c.unwrap_or((own, own));
        let dt_c = grid.temperature_step_c;
        // Dense nodes from `lo` up to the first node at or above FINE_BELOW_C (or `hi`).
        let k_fine = ((FINE_BELOW_C.min(hi) - lo) / (0.5 * dt_c)).ceil().max(0.0);
        let t_fine_c = lo + k_fine * 0.5 * dt_c;
        let nt = if hi > lo {
            k_fine as usize + ((hi - t_fine_c) / dt_c).ceil().max(0.0) as usize + 1
        } else {
            1
        };
        // The gas table holds the absolute pressure at the charge temperature against the
        // rod position shifted by the oil's expansion, over the travel widened by the
        // largest shift the table's temperatures give.
        let g = exact.params().gas;
        let a_g = exact.rod_area_m2();
        let (lo_t, hi_t) = (lo.min(own), hi.max(own));
        let shifts = [
            g.expansion_shift_m(lo_t, a_g),
            g.expansion_shift_m(hi_t, a_g),
        ];
        let (tlo, thi) = exact.params().travel_range_m;
        let lo_x = tlo - shifts[0].max(shifts[1]).max(0.0);
        let hi_x = thi - shifts[0].min(shifts[1]).min(0.0);
        let gas_dx_m = (hi_x - lo_x) / (GAS_POINTS - 1) as f64;
        let gas_pa = (0..GAS_POINTS)
            .map(|i| g.pressure_at_charge_temperature_abs_pa(lo_x + i as f64 * gas_dx_m, a_g))
            .collect();
        let nc = if exact.control_valve().is_some() {
            COMMAND_POINTS
        } else {
            1
        };
        let np = if nc > 1 && exact.mode() != super::BypassMode::PositionSensitive {
            2
        } else {
            grid.open_fraction_points
        };
        Self {
            np,
            nc,
            gas_pa,
            gas_x0_m: lo_x,
            gas_dx_m,
            exact,
            grid,
            sinh_stretch,
            speeds,
            t0_c: lo,
            dt_c,
            t_fine_c,
            k_fine,
            nt,
            rows: (0..nt * 2 * nc * np).map(|_| OnceLock::new()).collect(),
        }
    }

    /// Temperature of node `k`, °C.
    fn node_c(&self, k: usize) -> f64 {
        let k = k as f64;
        if k <= self.k_fine {
            self.t0_c + k * 0.5 * self.dt_c
        } else {
            self.t_fine_c + (k - self.k_fine) * self.dt_c
        }
    }

    /// Fractional node index of `temperature_c`, clamped to the table.
    #[inline]
    fn coordinate(&self, temperature_c: f64) -> f64 {
        if temperature_c < self.t_fine_c {
            (temperature_c - self.t0_c) / (0.5 * self.dt_c)
        } else {
            self.k_fine + (temperature_c - self.t_fine_c) / self.dt_c
        }
        .clamp(0.0, (self.nt - 1) as f64)
    }

    /// Row (`k` temperature, `stroke`, `m` command, `j` open fraction) over the speeds,
    /// built on first use.
    #[inline]
    fn row(&self, k: usize, stroke: usize, m: usize, j: usize) -> &[[f64; 2]] {
        let r = ((k * 2 + stroke) * self.nc + m) * self.np + j;
        self.rows[r].get_or_init(|| {
            let oil = self.exact.oil_at(self.node_c(k));
            let p_gas = self.exact.params().gas.charge_pressure_pa;
            let sign = if stroke == 0 { 1.0 } else { -1.0 };
            let u = self.command_node(m);
            let phi = j as f64 / (self.np - 1) as f64;
            self.speeds
                .iter()
                .map(|&s| {
                    let sol = self.exact.solve_commanded(phi, u, p_gas, sign * s, &oil);
                    [sign * sol.hydraulic_force_n, sol.cavitation_drop_pa]
                })
                .collect()
        })
    }

    /// Build, on another thread, the rows a run at `temperature_c` reads first: the two
    /// temperature nodes around it, every command and open fraction, both strokes, the
    /// open grooves (φ = 1, where the shipped VSA rests) first. A comfort run on the
    /// position-sensitive VSA reads most of these (its pistons cross the groove ends), and
    /// solving them on the stepping thread cost about a sixth of a 30 s run's wall time.
    /// A row the run reaches while it is being built is waited for ([`OnceLock`]).
    fn prefetch_rows(self: std::sync::Arc<Self>, temperature_c: f64) {
        let tu = self.coordinate(temperature_c);
        let k = (tu as usize).min(self.nt.saturating_sub(2));
        let nodes: Vec<usize> = if self.nt > 1 && tu > k as f64 {
            vec![k, k + 1]
        } else {
            vec![tu.round() as usize]
        };
        let _ = std::thread::Builder::new()
            .name("damper-rows".into())
            .spawn(move || {
                for j in (0..self.np).rev() {
                    for m in (0..self.nc).rev() {
                        for &kk in &nodes {
                            for stroke in 0..2 {
                                let _ = self.row(kk, stroke, m, j);
                            }
                        }
                    }
                }
            });
    }

    /// Command of node `m`.
    fn command_node(&self, m: usize) -> f64 {
        if self.nc > 1 {
            (m as f64 / (self.nc - 1) as f64).powi(2)
        } else {
            0.0
        }
    }

    /// The exact model behind the table.
    pub fn exact(&self) -> &VsaDamper {
        &self.exact
    }

    /// The temperatures the table covers, °C.
    pub fn temperature_range_c(&self) -> (f64, f64) {
        (self.t0_c, self.node_c(self.nt - 1))
    }

    /// Hydraulic force (no gas, friction or cavitation) and the cavitation drop at open
    /// fraction `phi`, `velocity_m_s` and oil temperature `temperature_c` (clamped to the
    /// table's range): trilinear interpolation.
    #[inline]
    pub fn lookup(&self, phi: f64, velocity_m_s: f64, temperature_c: f64) -> (f64, f64) {
        self.lookup_commanded(phi, 0.0, velocity_m_s, temperature_c)
    }

    /// The interpolation weights of a speed, open fraction and temperature: (speed index,
    /// speed weight, phi index, phi weight, stroke, temperature node, temperature weight).
    #[inline]
    fn weights(
        &self,
        phi: f64,
        velocity_m_s: f64,
        temperature_c: f64,
    ) -> (usize, f64, usize, f64, usize, usize, f64) {
        let n = self.grid.speed_intervals;
        let np = self.np;
        let s = velocity_m_s.abs();
        // asinh(y) = ln(y + √(y² + 1)) for y ≥ 0 (the library's form guards cases that
        // cannot occur here, at twice the cost).
        let y = s / self.grid.max_speed_m_s * self.sinh_stretch;
        let u = (y + (y * y + 1.0).sqrt()).ln() / self.grid.stretch * n as f64;
        let i = (u as usize).min(n - 1);
        let t = (s - self.speeds[i]) / (self.speeds[i + 1] - self.speeds[i]);
        let pu = phi.clamp(0.0, 1.0) * (np - 1) as f64;
        let j = (pu as usize).min(np - 2);
        let w = pu - j as f64;
        let stroke = usize::from(velocity_m_s < 0.0);
        let tu = self.coordinate(temperature_c);
        let k = (tu as usize).min(self.nt.saturating_sub(2));
        let wt = if self.nt > 1 { tu - k as f64 } else { 0.0 };
        (i, t, j, w, stroke, k, wt)
    }

    /// The tabulated hydraulic force magnitude and cavitation drop at command node `m`
    /// for the weights `wts` of [`Self::weights`].
    #[inline]
    fn at_command_node(
        &self,
        m: usize,
        wts: (usize, f64, usize, f64, usize, usize, f64),
    ) -> [f64; 2] {
        let (i, t, j, w, stroke, k, wt) = wts;
        let plane = |kk: usize| {
            let row = |jj: usize| {
                let data = self.row(kk, stroke, m, jj);
                let (a, b) = (data[i], data[i + 1]);
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            };
            // An open fraction on a node (the grooves shut or open beside the valve)
            // reads that row alone.
            if w <= 0.0 {
                return row(j);
            }
            if w >= 1.0 {
                return row(j + 1);
            }
            let (r0, r1) = (row(j), row(j + 1));
            [r0[0] * (1.0 - w) + r1[0] * w, r0[1] * (1.0 - w) + r1[1] * w]
        };
        let c0 = plane(k);
        if wt > 0.0 {
            let c1 = plane(k + 1);
            [c0[0] + wt * (c1[0] - c0[0]), c0[1] + wt * (c1[1] - c0[1])]
        } else {
            c0
        }
    }

    /// [`Self::lookup`] with the controllable valve at `command` (0…1; ignored without a
    /// valve): linear in `√command` between the command nodes.
    #[inline]
    pub fn lookup_commanded(
        &self,
        phi: f64,
        command: f64,
        velocity_m_s: f64,
        temperature_c: f64,
    ) -> (f64, f64) {
        if velocity_m_s.abs() <= 0.0 {
            return (0.0, 0.0);
        }
        let wts = self.weights(phi, velocity_m_s, temperature_c);
        let c = if self.nc > 1 {
            let cu = command.clamp(0.0, 1.0).sqrt() * (self.nc - 1) as f64;
            let m = (cu as usize).min(self.nc - 2);
            let wc = cu - m as f64;
            // A command on a node (the valve at either end) reads that node alone.
            if wc <= 0.0 {
                self.at_command_node(m, wts)
            } else if wc >= 1.0 {
                self.at_command_node(m + 1, wts)
            } else {
                let (a, b) = (
                    self.at_command_node(m, wts),
                    self.at_command_node(m + 1, wts),
                );
                [a[0] + wc * (b[0] - a[0]), a[1] + wc * (b[1] - a[1])]
            }
        } else {
            self.at_command_node(0, wts)
        };
        (c[0].copysign(velocity_m_s), c[1])
    }

    /// The valve command (0…1) whose tabulated hydraulic force at `position_m`,
    /// `velocity_m_s` and `temperature_c` is `force_n` (tension positive), clipped to the
    /// valve's range: the hardest setting (0) for a demand beyond it, the softest (1) for
    /// one below it or of the other sign than the velocity (a damper cannot push along
    /// its motion). The exact inverse of the table's interpolation (monotone in the
    /// command); 0 for a damper without a controllable valve.
    pub fn command_for_force_n(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        temperature_c: f64,
        force_n: f64,
    ) -> f64 {
        if self.nc < 2 {
            return 0.0;
        }
        if velocity_m_s.abs() <= 0.0 {
            return 1.0;
        }
        let demand = force_n * velocity_m_s.signum();
        if demand <= 0.0 {
            return 1.0;
        }
        let phi = self.exact.bypass_open_fraction(position_m);
        let wts = self.weights(phi, velocity_m_s, temperature_c);
        let f = |m: usize| self.at_command_node(m, wts)[0];
        let last = self.nc - 1;
        let (f_hard, f_soft) = (f(0), f(last));
        if demand >= f_hard {
            return 0.0;
        }
        if demand <= f_soft {
            return 1.0;
        }
        // Bisection over the nodes: f(lo) > demand ≥ f(hi).
        let (mut lo, mut hi, mut f_lo, mut f_hi) = (0, last, f_hard, f_soft);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            let fm = f(mid);
            if fm > demand {
                (lo, f_lo) = (mid, fm);
            } else {
                (hi, f_hi) = (mid, fm);
            }
        }
        let w = if f_lo > f_hi {
            (f_lo - demand) / (f_lo - f_hi)
        } else {
            0.0
        };
        ((lo as f64 + w) / last as f64).powi(2)
    }

    /// Hydraulic force (no gas, no friction, no cavitation) at open fraction `phi` and
    /// `velocity_m_s`, at the damper's own oil temperature.
    #[inline]
    pub fn hydraulic_force_n(&self, phi: f64, velocity_m_s: f64) -> f64 {
        self.lookup(phi, velocity_m_s, self.exact.oil().temperature_c)
            .0
    }

    /// Gauge gas pressure at `position_m` (clamped to the travel) with the damper at
    /// `temperature_c`, Pa.
    #[inline]
    pub fn gas_pressure_pa(&self, position_m: f64, temperature_c: f64) -> f64 {
        let ex = &self.exact;
        let g = &ex.params().gas;
        let (tlo, thi) = ex.params().travel_range_m;
        let x = position_m.clamp(tlo, thi) - g.expansion_shift_m(temperature_c, ex.rod_area_m2());
        let u = ((x - self.gas_x0_m) / self.gas_dx_m).clamp(0.0, (GAS_POINTS - 1) as f64);
        let i = (u as usize).min(GAS_POINTS - 2);
        let w = u - i as f64;
        let p_abs = self.gas_pa[i] + w * (self.gas_pa[i + 1] - self.gas_pa[i]);
        p_abs * g.temperature_ratio(temperature_c) - ATMOSPHERIC_PRESSURE_PA
    }

    /// Force and state from the table at oil temperature `temperature_c`.
    #[inline]
    fn evaluate_table(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        temperature_c: f64,
        command: f64,
    ) -> DamperState {
        let ex = &self.exact;
        let phi = ex.bypass_open_fraction(position_m);
        let p_gas = self.gas_pressure_pa(position_m, temperature_c);
        let a_g = ex.rod_area_m2();
        let gas = -p_gas * a_g;
        let friction = ex.friction().force_n(velocity_m_s);
        let (f_h, drop) = self.lookup_commanded(phi, command, velocity_m_s, temperature_c);
        // Cavitation (see `VsaDamper::solve`): the chamber being refilled is held at p_cav.
        let p_cav = ex.params().cavitation_pressure_abs_pa - ATMOSPHERIC_PRESSURE_PA;
        let deficit = p_cav - (p_gas - drop);
        if velocity_m_s < 0.0 && deficit > 0.0 {
            // The rebound chamber cavitates in compression: the base valve then carries
            // more than the rod volume, a solve the table does not hold (rare: the
            // shipped valving never does it). The exact model answers.
            let mut st = ex
                .solve_commanded(phi, command, p_gas, velocity_m_s, &ex.oil_at(temperature_c))
                .state;
            st.bypass_open_fraction = phi;
            return st;
        }
        // Rebound: the compression chamber held at p_cav lowers the force by A_g·deficit.
        let cav = if velocity_m_s > 0.0 && deficit > 0.0 {
            -a_g * deficit
        } else {
            0.0
        };
        // The chamber pressures follow from the two tabulated numbers. Rebound:
        // F_h = P2·(A_h − A_g) + P1·A_g with P1 the drop, p_c = max(p_gas − P1, p_cav),
        // p_r = p_c + P2. Compression: F_h = −P3·(A_h − A_g) − P4·A_g with P3 − P4 the
        // drop, so P4 = −(F_h + drop·(A_h − A_g))/A_h, p_c = p_gas + P4, p_r = p_gas − drop.
        let a_h = ex.piston_area_m2();
        let annulus = a_h - a_g;
        let (p_cmp, p_reb) = if velocity_m_s > 0.0 {
            let p_c = (p_gas - drop).max(p_cav);
            (p_c, p_c + (f_h - drop * a_g) / annulus)
        } else if velocity_m_s < 0.0 {
            (p_gas - (f_h + drop * annulus) / a_h, p_gas - drop)
        } else {
            (p_gas, p_gas)
        };
        DamperState {
            force_n: f_h + cav + gas + friction,
            gas_force_n: gas,
            friction_force_n: friction,
            rebound_chamber_pressure_pa: p_reb,
            compression_chamber_pressure_pa: p_cmp,
            rebound_chamber_abs_pressure_pa: p_reb + ATMOSPHERIC_PRESSURE_PA,
            compression_chamber_abs_pressure_pa: p_cmp + ATMOSPHERIC_PRESSURE_PA,
            reservoir_pressure_pa: p_gas,
            bypass_open_fraction: phi,
            cavitating: f64::from(u8::from(cav != 0.0)),
            oil_temperature_c: temperature_c,
            control_valve_area_m2: ex.control_valve().map_or(0.0, |v| v.area_m2(command)),
            ..DamperState::default()
        }
    }
}

impl Damper for TabulatedVsa {
    fn name(&self) -> &str {
        self.exact.name()
    }

    fn prefetch(self: std::sync::Arc<Self>, temperature_c: f64) {
        self.prefetch_rows(temperature_c);
    }

    #[inline]
    fn evaluate(&self, position_m: f64, velocity_m_s: f64) -> DamperState {
        self.evaluate_table(
            position_m,
            velocity_m_s,
            self.exact.oil().temperature_c,
            0.0,
        )
    }

    #[inline]
    fn evaluate_at_temperature(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
    ) -> DamperState {
        self.evaluate_table(position_m, velocity_m_s, oil_temperature_c, 0.0)
    }

    #[inline]
    fn evaluate_commanded(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
        command: f64,
    ) -> DamperState {
        self.evaluate_table(position_m, velocity_m_s, oil_temperature_c, command)
    }

    fn has_control_valve(&self) -> bool {
        self.nc > 1
    }

    fn command_for_force_n(
        &self,
        position_m: f64,
        velocity_m_s: f64,
        oil_temperature_c: f64,
        force_n: f64,
    ) -> f64 {
        TabulatedVsa::command_for_force_n(
            self,
            position_m,
            velocity_m_s,
            oil_temperature_c,
            force_n,
        )
    }

    fn thermal(&self) -> Option<ThermalSpec> {
        self.exact.thermal()
    }

    fn bypass_span_m(&self) -> Option<(f64, f64)> {
        self.exact.bypass_span_m()
    }

    fn travel_range_m(&self) -> Option<(f64, f64)> {
        self.exact.travel_range_m()
    }
}
