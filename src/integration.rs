//! How the force laws meet the integrator (no rapier types).
//!
//! Rapier steps the bodies by symplectic Euler with the external forces held over the
//! step: `v(t+dt) = v(t) + dt·F/m`, `x(t+dt) = x(t) + dt·v(t+dt)`. In that scheme a
//! velocity read from the bodies at `t` is the mean over the last step, i.e. the rate at
//! `t − dt/2`, while positions are at `t`. A spring (position) force is then second-order
//! accurate, but a damper or tyre-damping force computed from that velocity lags by half a
//! step: a first-order error in the energy every damper removes (the comfort figures moved
//! by 0.4 % per ms of step on the ISO B road).
//!
//! The velocity-dependent forces therefore use the rate at `t` extrapolated from the
//! last step's rate by half a step along the slope over the last two steps:
//! `r(t) = r₁ + (r₁ − r₃)/4`, `r₁` the last step's rate (at `t − dt/2`) and `r₃` the one
//! two steps before it (at `t − 5dt/2`) ([`StepRates::rate_at_step_end`]). It is exact on
//! a rate that changes linearly, so the damped response becomes second order in the step
//! (tested here against the damped oscillator's exact solution); one stored number per
//! rate and step. The nearer one-step slope, `r₁ + (r₁ − r₂)/2` (the second-order backward
//! difference of the positions; Groot & Warren's predicted velocity, J. Chem. Phys. 107,
//! 4423, 1997), is as accurate but doubles a rate that alternates from step to step: it
//! halves the step a stiff damping rate allows (`c·dt/m < 1` against 2), and the VSA's
//! steep slope just off zero velocity then rang at half the step rate in the static
//! settle, by micrometres, without end. Over two steps the alternation cancels, and the
//! scheme keeps the plain explicit step's stability region exactly: a mode of natural
//! frequency ω and damping rate c/m (force −c·v on mass m) stays bounded when
//! `(ω·dt)² + 2·(c/m)·dt < 4` ([`stability_value`], tested against the iterated
//! recursion).
//! The work a velocity-dependent force does over a step is that force times the *step's*
//! rate (what the integrator moves the bodies by), not times the rate at `t`.

/// Stability limit of `(ω·dt)² + 2·(c/m)·dt` ([`stability_value`]): the Jury bound of
/// the step with the extrapolated rate (and of the plain explicit step).
pub const STABILITY_LIMIT: f64 = 4.0;

/// The last three step rates of one quantity, newest first, and the rate at the step's
/// end extrapolated from them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepRates {
    rates: [Option<f64>; 3],
}

impl StepRates {
    /// Record the rate over the step just taken (`step_rate`, the body velocities'
    /// difference as rapier left them, or a position difference over the step) and
    /// return the rate at the step's end; until three steps are known, the step's own.
    pub fn rate_at_step_end(&mut self, step_rate: f64) -> f64 {
        self.rates = [Some(step_rate), self.rates[0], self.rates[1]];
        match self.rates[2] {
            Some(r3) => step_rate + 0.25 * (step_rate - r3),
            None => step_rate,
        }
    }

    /// The rate over the last step, if one was recorded.
    pub fn last_step_rate(&self) -> Option<f64> {
        self.rates[0]
    }
}

/// `(ω·dt)² + 2·(c/m)·dt`, below [`STABILITY_LIMIT`] exactly when a linear mode of natural
/// frequency `omega_rad_s` and damping rate `damping_rate_1_s` stays bounded in the step.
pub fn stability_value(omega_rad_s: f64, damping_rate_1_s: f64, dt_s: f64) -> f64 {
    (omega_rad_s * dt_s).powi(2) + 2.0 * damping_rate_1_s * dt_s
}

/// Largest step with [`stability_value`] ≤ `value`, s.
pub fn max_step_for_s(omega_rad_s: f64, damping_rate_1_s: f64, value: f64) -> f64 {
    // The positive root of a·dt² + b·dt − value, in the form without cancellation.
    let a = omega_rad_s * omega_rad_s;
    let b = 2.0 * damping_rate_1_s;
    let denominator = b + (b * b + 4.0 * a * value).sqrt();
    if denominator > 0.0 {
        2.0 * value / denominator
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The damped oscillator `x'' + 2ζω x' + ω² x = 0` from x = 1, v = 0 stepped as rapier
    /// steps a body (force held over the step), the damping from the centred rate or from
    /// the step's rate; returns the largest error against the exact solution over 2 s.
    /// The stored velocities start as the staggering reads them (the exact rate half a
    /// step, one and a half and two and a half steps before the start), as a settled
    /// run's do.
    fn oscillator_error(dt: f64, centred: bool) -> f64 {
        let (omega, zeta) = (60.0f64, 0.3f64);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let exact = |t: f64| {
            (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
        };
        let rate_exact = |t: f64| -omega * omega / wd * (-zeta * omega * t).exp() * (wd * t).sin();
        let (mut x, mut v) = (1.0f64, rate_exact(-0.5 * dt));
        let mut rates = StepRates::default();
        rates.rate_at_step_end(rate_exact(-2.5 * dt));
        rates.rate_at_step_end(rate_exact(-1.5 * dt));
        let mut worst: f64 = 0.0;
        let n = (2.0 / dt).round() as usize;
        for i in 0..n {
            let rate = if centred {
                rates.rate_at_step_end(v)
            } else {
                v
            };
            v += dt * (-omega * omega * x - 2.0 * zeta * omega * rate);
            x += dt * v;
            worst = worst.max((x - exact((i + 1) as f64 * dt)).abs());
        }
        worst
    }

    /// Reference: the exact solution of the damped oscillator. Halving the step divides
    /// the centred scheme's error by about 4 (second order) and the plain one's by about 2.
    #[test]
    fn the_centred_rate_makes_the_damped_response_second_order() {
        let (e1, e2) = (oscillator_error(2e-3, true), oscillator_error(1e-3, true));
        let (p1, p2) = (oscillator_error(2e-3, false), oscillator_error(1e-3, false));
        assert!(
            e1 / e2 > 3.5 && e1 / e2 < 4.5,
            "centred: {e1:.3e} / {e2:.3e}"
        );
        assert!(p1 / p2 > 1.7 && p1 / p2 < 2.3, "plain: {p1:.3e} / {p2:.3e}");
        assert!(e2 < 0.2 * p2, "centred {e2:.3e} against plain {p2:.3e}");
    }

    /// Reference: a linear rate (the positions' quadratic): the extrapolation is exact.
    /// A rate alternating from step to step is not amplified (the one-step slope would
    /// double it).
    #[test]
    fn the_rate_at_the_step_end_is_exact_on_a_linear_rate() {
        let (dt, rate) = (0.01, |t: f64| 2.0 - 10.0 * t);
        let t = 1.0;
        let mut r = StepRates::default();
        assert!((r.rate_at_step_end(rate(t - 2.5 * dt)) - rate(t - 2.5 * dt)).abs() < 1e-15);
        r.rate_at_step_end(rate(t - 1.5 * dt));
        assert!((r.rate_at_step_end(rate(t - 0.5 * dt)) - rate(t)).abs() < 1e-12);
        assert_eq!(r.last_step_rate(), Some(rate(t - 0.5 * dt)));
        let mut alt = StepRates::default();
        let mut last = 0.0;
        for k in 0..10 {
            last = alt.rate_at_step_end(if k % 2 == 0 { 1.0 } else { -1.0 });
        }
        assert!((last.abs() - 1.0).abs() < 1e-15, "{last}");
    }

    /// Grows without bound: the recursion iterated from a unit displacement.
    fn grows(omega: f64, rate: f64, dt: f64) -> bool {
        let (mut x, mut v, mut rates) = (1.0f64, 0.0f64, StepRates::default());
        for _ in 0..20_000 {
            let r = rates.rate_at_step_end(v);
            v += dt * (-omega * omega * x - rate * r);
            x += dt * v;
        }
        let e = x.abs() + v.abs() / omega;
        e.is_nan() || e >= 1e3
    }

    /// Reference: the recursion itself, iterated on either side of the stated bound, from
    /// an oscillator without damping to a damping rate alone (where the one-step slope
    /// would fail at half the step).
    #[test]
    fn the_stability_bound_matches_the_iterated_recursion() {
        for (omega, rate) in [
            (70.0, 20.0),
            (5000.0, 0.0),
            (300.0, 400.0),
            (10.0, 2000.0),
            (1.0, 5000.0),
        ] {
            let dt = max_step_for_s(omega, rate, STABILITY_LIMIT);
            assert!(!grows(omega, rate, 0.98 * dt), "ω {omega} c/m {rate}");
            assert!(grows(omega, rate, 1.02 * dt), "ω {omega} c/m {rate}");
            let half = max_step_for_s(omega, rate, 2.0);
            assert!((stability_value(omega, rate, half) - 2.0).abs() < 1e-9);
        }
    }
}
