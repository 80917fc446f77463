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
//! The velocity-dependent forces therefore use the rate at `t` by the second-order
//! backward difference of the positions, `(3x(t) − 4x(t−dt) + x(t−2dt)) / (2dt)`, which is
//! the last step's rate plus half its change ([`rate_at_step_end`]): the "predicted
//! velocity" of Groot & Warren's modified velocity Verlet (J. Chem. Phys. 107, 4423, 1997,
//! λ = 1/2) for dissipative forces. It costs one stored number per rate, and makes the
//! damped response second order in the step (tested here against the damped oscillator's
//! exact solution).
//!
//! The extrapolation narrows the scheme's stability region: a mode of natural frequency ω
//! and damping rate c/m (force −c·v on mass m) stays bounded exactly when
//! `(ω·dt)² + 4·(c/m)·dt < 4` ([`stability_value`]; plain explicit damping: `+ 2·(c/m)·dt`).
//! The work a velocity-dependent force does over a step is that force times the *step's*
//! rate (what the integrator moves the bodies by), not times the rate at `t`.

/// Weight of the last step's change in the rate extrapolated to the step's end (1/2: the
/// second-order backward difference).
pub const RATE_CENTRING: f64 = 0.5;

/// Stability limit of `(ω·dt)² + 4·(c/m)·dt` ([`stability_value`]): the Jury bound of the
/// step with the centred rate.
pub const STABILITY_LIMIT: f64 = 4.0;

/// The rate at the end of the last step from the rate over it (`step_rate`, the body
/// velocities' difference as rapier left them) and the rate over the step before it
/// (`None` on the first step: the step's own rate).
pub fn rate_at_step_end(step_rate: f64, previous_step_rate: Option<f64>) -> f64 {
    match previous_step_rate {
        Some(p) => step_rate + RATE_CENTRING * (step_rate - p),
        None => step_rate,
    }
}

/// `(ω·dt)² + 2·(1 + 2·RATE_CENTRING)·(c/m)·dt`, below [`STABILITY_LIMIT`] exactly when a
/// linear mode of natural frequency `omega_rad_s` and damping rate `damping_rate_1_s`
/// stays bounded in the step.
pub fn stability_value(omega_rad_s: f64, damping_rate_1_s: f64, dt_s: f64) -> f64 {
    (omega_rad_s * dt_s).powi(2) + 2.0 * (1.0 + 2.0 * RATE_CENTRING) * damping_rate_1_s * dt_s
}

/// Largest step with [`stability_value`] ≤ `value`, s.
pub fn max_step_for_s(omega_rad_s: f64, damping_rate_1_s: f64, value: f64) -> f64 {
    let a = omega_rad_s * omega_rad_s;
    let b = 2.0 * (1.0 + 2.0 * RATE_CENTRING) * damping_rate_1_s;
    if a <= 0.0 {
        return if b > 0.0 { value / b } else { f64::INFINITY };
    }
    (-b + (b * b + 4.0 * a * value).sqrt()) / (2.0 * a)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The damped oscillator `x'' + 2ζω x' + ω² x = 0` from x = 1, v = 0 stepped as rapier
    /// steps a body (force held over the step), the damping from the centred rate or from
    /// the step's rate; returns the largest error against the exact solution over 2 s.
    /// The stored velocities start as the staggering reads them (the exact rate half a
    /// step, and one and a half steps, before the start), as a settled run's do.
    fn oscillator_error(dt: f64, centred: bool) -> f64 {
        let (omega, zeta) = (60.0f64, 0.3f64);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let exact = |t: f64| {
            (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
        };
        let rate_exact = |t: f64| -omega * omega / wd * (-zeta * omega * t).exp() * (wd * t).sin();
        let (mut x, mut v) = (1.0f64, rate_exact(-0.5 * dt));
        let mut prev = Some(rate_exact(-1.5 * dt));
        let mut worst: f64 = 0.0;
        let n = (2.0 / dt).round() as usize;
        for i in 0..n {
            let rate = if centred {
                rate_at_step_end(v, prev.replace(v))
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

    /// Reference: the second-order backward difference is exact on a quadratic.
    #[test]
    fn the_rate_at_the_step_end_is_exact_on_a_quadratic() {
        let (dt, x) = (0.01, |t: f64| 3.0 + 2.0 * t - 5.0 * t * t);
        let t = 1.0;
        let r1 = (x(t) - x(t - dt)) / dt;
        let r0 = (x(t - dt) - x(t - 2.0 * dt)) / dt;
        assert!((rate_at_step_end(r1, Some(r0)) - (2.0 - 10.0 * t)).abs() < 1e-9);
        assert!((rate_at_step_end(r1, None) - r1).abs() < 1e-15);
    }

    /// Grows without bound: the recursion iterated from a unit displacement.
    fn grows(omega: f64, rate: f64, dt: f64) -> bool {
        let (mut x, mut v, mut prev) = (1.0f64, 0.0f64, None);
        for _ in 0..20_000 {
            let r = rate_at_step_end(v, prev.replace(v));
            v += dt * (-omega * omega * x - rate * r);
            x += dt * v;
        }
        let e = x.abs() + v.abs() / omega;
        e.is_nan() || e >= 1e3
    }

    /// Reference: the recursion itself, iterated on either side of the stated bound.
    #[test]
    fn the_stability_bound_matches_the_iterated_recursion() {
        for (omega, rate) in [(70.0, 20.0), (5000.0, 0.0), (300.0, 400.0), (10.0, 2000.0)] {
            let dt = max_step_for_s(omega, rate, STABILITY_LIMIT);
            assert!(!grows(omega, rate, 0.98 * dt), "ω {omega} c/m {rate}");
            assert!(grows(omega, rate, 1.02 * dt), "ω {omega} c/m {rate}");
            let half = max_step_for_s(omega, rate, 2.0);
            assert!((stability_value(omega, rate, half) - 2.0).abs() < 1e-9);
        }
    }
}
