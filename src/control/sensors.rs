//! The sensors a semi-active car carries per corner, and the estimator that turns their
//! readings into the velocities the laws need.
//!
//! - A body accelerometer above the corner, along the body's vertical axis: it reads the
//!   specific force (acceleration minus gravity), from which the ECU subtracts 1 g; a tilt
//!   of the body therefore leaks `g·(1 − cos)` into it, as in a car.
//! - A suspension height sensor per corner, read as the damper's stroke (an arm sensor
//!   converted through the linkage's motion ratio, which the ECU knows).
//!
//! Each is sampled and held at its own rate, with a constant bias and white Gaussian
//! noise (seeded: runs repeat exactly).
//!
//! Estimator (stated, per corner, at the sensor rate `T_s`):
//! - body velocity: the acceleration, high-passed at `f_hp` (first order: removes the
//!   bias and the tilt's slow part), integrated by a leaky integrator with corner `f_li`,
//!   `v̇ = a_hp − 2π f_li v`: an integrator above `f_li` (phase error `atan(f_li/f)`, 8.7°
//!   at 1.3 Hz for 0.2 Hz);
//! - damper velocity: the height signal differentiated through a first-order low-pass at
//!   `f_d` (`s/(1 + s/(2π f_d))`, backward Euler);
//! - body acceleration: the high-passed accelerometer signal itself.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One sensor's imperfections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Standard deviation of the white noise on each sample, in the signal's unit.
    pub noise_std: f64,
    /// Constant offset, in the signal's unit.
    pub bias: f64,
}

/// The sensors and the estimator's filters of one corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSet {
    /// Body accelerometer, m/s² (default 1 kHz, 0.03 m/s² noise, 0.05 m/s² bias: a MEMS
    /// accelerometer of about 150 µg/√Hz over a 500 Hz band, a few mg of offset).
    pub accelerometer: SensorSpec,
    /// Height sensor, m of damper stroke (default 1 kHz, 0.1 mm noise, 1 mm bias: a
    /// Hall-effect angle sensor's 12-bit resolution over its ±100 mm range, and its
    /// mounting offset).
    pub height: SensorSpec,
    /// The accelerometer's high-pass corner `f_hp`, Hz (default 0.1).
    pub highpass_hz: f64,
    /// The leaky integrator's corner `f_li`, Hz (default 0.2).
    pub integrator_corner_hz: f64,
    /// The differentiator's low-pass corner `f_d`, Hz (default 30: above the wheel hop's
    /// 10–15 Hz, below the noise).
    pub differentiator_hz: f64,
    /// Seed of the noise (each corner adds its index).
    pub seed: u64,
}

impl Default for SensorSet {
    fn default() -> Self {
        Self {
            accelerometer: SensorSpec {
                sample_rate_hz: 1000.0,
                noise_std: 0.03,
                bias: 0.05,
            },
            height: SensorSpec {
                sample_rate_hz: 1000.0,
                noise_std: 1e-4,
                bias: 1e-3,
            },
            highpass_hz: 0.1,
            integrator_corner_hz: 0.2,
            differentiator_hz: 30.0,
            seed: 1,
        }
    }
}

/// The true motion of a corner at one instant (what ideal sensors give).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrueMotion {
    /// Time, s.
    pub time_s: f64,
    /// Body vertical velocity at the corner (world), m/s.
    pub body_velocity_m_s: f64,
    /// Body vertical acceleration at the corner (world), m/s².
    pub body_accel_m_s2: f64,
    /// Specific force along the body's vertical axis less 1 g (what a perfect
    /// accelerometer reads after the ECU's gravity offset), m/s².
    pub accelerometer_m_s2: f64,
    /// Damper position, m.
    pub damper_position_m: f64,
    /// Damper extension rate, m/s.
    pub damper_velocity_m_s: f64,
    /// Damper travel per wheel travel.
    pub motion_ratio: f64,
}

/// The estimator's output.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Estimate {
    /// Body vertical velocity, m/s.
    pub body_velocity_m_s: f64,
    /// Body vertical acceleration, m/s².
    pub body_accel_m_s2: f64,
    /// Damper position, m.
    pub damper_position_m: f64,
    /// Damper extension rate, m/s.
    pub damper_velocity_m_s: f64,
}

/// Sensors and estimator of one corner, running.
#[derive(Debug, Clone)]
pub struct CornerSensors {
    spec: SensorSet,
    rng: ChaCha8Rng,
    next_acc_s: Option<f64>,
    next_height_s: Option<f64>,
    /// High-pass state: previous input and output.
    hp_in: f64,
    hp_out: f64,
    velocity_m_s: f64,
    /// Last height sample and the filtered derivative.
    height_m: Option<f64>,
    rate_m_s: f64,
    /// The second normal sample of the last Box–Muller pair.
    spare: Option<f64>,
}

impl CornerSensors {
    /// The sensors of corner `index`.
    pub fn new(spec: SensorSet, index: u64) -> Self {
        Self {
            spec,
            rng: ChaCha8Rng::seed_from_u64(spec.seed.wrapping_add(index)),
            next_acc_s: None,
            next_height_s: None,
            hp_in: 0.0,
            hp_out: 0.0,
            velocity_m_s: 0.0,
            height_m: None,
            rate_m_s: 0.0,
            spare: None,
        }
    }

    /// A standard normal sample (Box–Muller, both of each pair used).
    fn gauss(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (sin, cos) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * sin);
        r * cos
    }

    /// Sample whichever sensor is due at `m.time_s` and update the estimate.
    pub fn update(&mut self, m: &TrueMotion) {
        let t = m.time_s;
        let tau = std::f64::consts::TAU;
        let a = self.spec.accelerometer;
        if self.next_acc_s.is_none_or(|n| t >= n - 1e-12) {
            let ts = 1.0 / a.sample_rate_hz;
            self.next_acc_s = Some(self.next_acc_s.map_or(t, |n| n) + ts);
            let x = m.accelerometer_m_s2 + a.bias + a.noise_std * self.gauss();
            // First-order high-pass (backward Euler): y = k (y_prev + x − x_prev).
            let k = 1.0 / (1.0 + tau * self.spec.highpass_hz * ts);
            self.hp_out = k * (self.hp_out + x - self.hp_in);
            self.hp_in = x;
            // Leaky integrator, backward Euler.
            let w = tau * self.spec.integrator_corner_hz;
            self.velocity_m_s = (self.velocity_m_s + ts * self.hp_out) / (1.0 + w * ts);
        }
        let h = self.spec.height;
        if self.next_height_s.is_none_or(|n| t >= n - 1e-12) {
            let ts = 1.0 / h.sample_rate_hz;
            self.next_height_s = Some(self.next_height_s.map_or(t, |n| n) + ts);
            let x = m.damper_position_m + h.bias + h.noise_std * self.gauss();
            if let Some(prev) = self.height_m {
                // s/(1 + s τ), backward Euler: r = (τ r_prev + (x − x_prev)) / (τ + T_s).
                let tau_d = 1.0 / (tau * self.spec.differentiator_hz);
                self.rate_m_s = (tau_d * self.rate_m_s + (x - prev)) / (tau_d + ts);
            }
            self.height_m = Some(x);
        }
    }

    /// The current estimate.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            body_velocity_m_s: self.velocity_m_s,
            body_accel_m_s2: self.hp_out,
            damper_position_m: self.height_m.unwrap_or(0.0),
            damper_velocity_m_s: self.rate_m_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The estimator against the motion it measures: a 1.5 Hz body sine of 0.1 m/s and a
    /// 5 Hz damper sine of 0.2 m/s, noise-free and unbiased. After the filters settle, the
    /// body velocity's amplitude and phase match the leaky integrator's and high-pass's
    /// closed forms, the damper velocity the differentiator's.
    #[test]
    fn estimates_follow_their_transfer_functions() {
        let spec = SensorSet {
            accelerometer: SensorSpec {
                sample_rate_hz: 1000.0,
                noise_std: 0.0,
                bias: 0.0,
            },
            height: SensorSpec {
                sample_rate_hz: 1000.0,
                noise_std: 0.0,
                bias: 0.0,
            },
            ..SensorSet::default()
        };
        let mut s = CornerSensors::new(spec, 0);
        let (fb, fd) = (1.5, 5.0);
        let (wb, wd) = (std::f64::consts::TAU * fb, std::f64::consts::TAU * fd);
        let (mut vb_err, mut vd_err, mut vb_amp, mut vd_amp) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        // Closed forms (continuous time): HP·LI on a = −0.1 wb sin... gives gain
        // |jw/(jw + w_hp)| · |1/(jw + w_li)| · wb on the velocity.
        let g = |w: f64, c: f64| w / (w * w + c * c).sqrt();
        let w_hp = std::f64::consts::TAU * spec.highpass_hz;
        let w_li = std::f64::consts::TAU * spec.integrator_corner_hz;
        let w_d = std::f64::consts::TAU * spec.differentiator_hz;
        let gain_b = g(wb, w_hp) * g(wb, w_li);
        let gain_d = 1.0 / (1.0 + (wd / w_d).powi(2)).sqrt();
        for i in 0..40_000 {
            let t = i as f64 * 1e-3;
            let m = TrueMotion {
                time_s: t,
                body_velocity_m_s: 0.1 * (wb * t).cos(),
                body_accel_m_s2: -0.1 * wb * (wb * t).sin(),
                accelerometer_m_s2: -0.1 * wb * (wb * t).sin(),
                damper_position_m: 0.2 / wd * (wd * t).sin(),
                damper_velocity_m_s: 0.2 * (wd * t).cos(),
                motion_ratio: 1.0,
            };
            s.update(&m);
            if t > 30.0 {
                let e = s.estimate();
                vb_amp = vb_amp.max(e.body_velocity_m_s.abs());
                vd_amp = vd_amp.max(e.damper_velocity_m_s.abs());
                vb_err = vb_err.max((e.body_velocity_m_s - m.body_velocity_m_s).abs());
                vd_err = vd_err.max((e.damper_velocity_m_s - m.damper_velocity_m_s).abs());
            }
        }
        assert!((vb_amp / 0.1 - gain_b).abs() < 0.01, "{vb_amp} vs {gain_b}");
        assert!((vd_amp / 0.2 - gain_d).abs() < 0.01, "{vd_amp} vs {gain_d}");
        // Phase lags of 8.7° + 3.8° and 9.5° leave errors of about 0.2 of the amplitude.
        assert!(
            vb_err < 0.25 * 0.1 && vd_err < 0.25 * 0.2,
            "{vb_err} {vd_err}"
        );
    }
}
