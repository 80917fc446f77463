//! The valve's actuator: the solenoid and spool between the ECU's command and the valve's
//! open fraction, as a dead time followed by a first- or second-order lag.
//!
//! Production CDC valves reach a new setting in about 10–20 ms (the project's reference
//! notes, `references.md`, "Semi-active control"; a public primary figure was not found:
//! ZF describes the valve as changing the oil flow "in milliseconds", GM's CDC updates each
//! valve every 2 ms). The default here, 2 ms of dead time and a 5 ms first-order lag,
//! reaches 90 % of a step in 2 + 5·ln 10 = 13.5 ms.

use std::collections::VecDeque;

/// The actuator's dynamics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lag {
    /// None: the valve follows the (delayed) command at once.
    Instant,
    /// First order, time constant `τ`, s.
    FirstOrder {
        /// Time constant, s.
        time_constant_s: f64,
    },
    /// Second order, `ω_n²/(s² + 2ζω_n s + ω_n²)`.
    SecondOrder {
        /// Natural frequency, Hz.
        natural_frequency_hz: f64,
        /// Damping ratio.
        damping_ratio: f64,
    },
}

/// Dead time and lag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorSpec {
    /// Dead time between command and the lag's input, s (default 0.002).
    pub dead_time_s: f64,
    /// The lag (default first order, 5 ms).
    pub lag: Lag,
}

impl Default for ActuatorSpec {
    fn default() -> Self {
        Self {
            dead_time_s: 0.002,
            lag: Lag::FirstOrder {
                time_constant_s: 0.005,
            },
        }
    }
}

impl ActuatorSpec {
    /// The ideal actuator: no dead time, no lag.
    pub fn instant() -> Self {
        Self {
            dead_time_s: 0.0,
            lag: Lag::Instant,
        }
    }
}

/// The actuator of one valve, running.
#[derive(Debug, Clone)]
pub struct Actuator {
    spec: ActuatorSpec,
    /// Commands waiting out the dead time: (time they take effect, command).
    queue: VecDeque<(f64, f64)>,
    /// The lag's input (the delayed command).
    input: f64,
    /// The valve's open fraction and its rate (second order).
    position: f64,
    rate_1_s: f64,
    /// The first-order lag's factor `1 − e^(−dt/τ)` for the last step's `dt`.
    factor: (f64, f64),
}

impl Actuator {
    /// An actuator resting at `command`.
    pub fn new(spec: ActuatorSpec, command: f64) -> Self {
        Self {
            spec,
            queue: VecDeque::with_capacity(64),
            input: command,
            position: command,
            rate_1_s: 0.0,
            factor: (f64::NAN, 0.0),
        }
    }

    /// The ECU sends `command` at `time_s`.
    pub fn command(&mut self, time_s: f64, command: f64) {
        self.queue
            .push_back((time_s + self.spec.dead_time_s, command.clamp(0.0, 1.0)));
    }

    /// Advance to `time_s` by `dt_s`: returns the valve's open fraction (0…1).
    pub fn step(&mut self, time_s: f64, dt_s: f64) -> f64 {
        while let Some(&(t, u)) = self.queue.front() {
            if t <= time_s + 1e-12 {
                self.input = u;
                self.queue.pop_front();
            } else {
                break;
            }
        }
        match self.spec.lag {
            Lag::Instant => self.position = self.input,
            Lag::FirstOrder { time_constant_s } => {
                // Exact for a held input.
                if (self.factor.0 - dt_s).abs() > 0.0 || self.factor.0.is_nan() {
                    self.factor = (dt_s, 1.0 - (-dt_s / time_constant_s).exp());
                }
                self.position += self.factor.1 * (self.input - self.position);
                // Settled: on the command itself (a billionth of the range away).
                if (self.input - self.position).abs() < 1e-9 {
                    self.position = self.input;
                }
            }
            Lag::SecondOrder {
                natural_frequency_hz,
                damping_ratio,
            } => {
                // Semi-implicit Euler in sub-steps of at most 1/20 of the period.
                let w = std::f64::consts::TAU * natural_frequency_hz;
                let n = ((dt_s * w * 20.0 / std::f64::consts::TAU).ceil() as usize).max(1);
                let h = dt_s / n as f64;
                for _ in 0..n {
                    let acc = w * w * (self.input - self.position)
                        - 2.0 * damping_ratio * w * self.rate_1_s;
                    self.rate_1_s += h * acc;
                    self.position += h * self.rate_1_s;
                }
            }
        }
        self.position = self.position.clamp(0.0, 1.0);
        self.position
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step through the default actuator: nothing during the dead time, then the
    /// first-order response 1 − e^(−t/τ), 90 % at 13.5 ms.
    #[test]
    fn step_response_is_dead_time_then_first_order() {
        let mut a = Actuator::new(ActuatorSpec::default(), 0.0);
        a.command(0.0, 1.0);
        let dt = 1e-4;
        let mut t90 = None;
        for i in 1..=400 {
            let t = i as f64 * dt;
            let u = a.step(t, dt);
            let expect = if t < 0.002 - 1e-12 {
                0.0
            } else {
                1.0 - (-(t - 0.002 + dt) / 0.005).exp()
            };
            assert!((u - expect).abs() < 0.03, "t = {t}: {u} vs {expect}");
            if t90.is_none() && u >= 0.9 {
                t90 = Some(t);
            }
        }
        let t90 = t90.expect("reaches 90 %");
        assert!((t90 - 0.0135).abs() < 3e-4, "t90 = {t90}");
    }

    /// The second-order lag settles on the command with the overshoot of its damping
    /// ratio, exp(−πζ/√(1−ζ²)) (4.3 % at ζ = 0.7).
    #[test]
    fn second_order_overshoot() {
        let spec = ActuatorSpec {
            dead_time_s: 0.0,
            lag: Lag::SecondOrder {
                natural_frequency_hz: 30.0,
                damping_ratio: 0.7,
            },
        };
        let mut a = Actuator::new(spec, 0.0);
        a.command(0.0, 0.5);
        let mut peak: f64 = 0.0;
        let mut u = 0.0;
        for i in 1..=2000 {
            u = a.step(i as f64 * 1e-4, 1e-4);
            peak = peak.max(u);
        }
        let z: f64 = 0.7;
        let os = (-std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp();
        assert!(((peak - 0.5) / 0.5 - os).abs() < 0.005, "{peak}");
        assert!((u - 0.5).abs() < 1e-3);
    }
}
