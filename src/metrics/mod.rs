//! Comfort (ISO 2631-1), handling, road-holding and suspension metrics. Pure
//! computation on sampled signals: no rapier types.

pub mod course;
pub mod filter;
pub mod fmvss126;
mod weighting;

pub use filter::{
    HANDLING_CUTOFF_HZ, linear_fit, welch_psd, zero_phase_butterworth, zero_phase_lowpass,
};
pub use weighting::{Weighting, WeightingFilter};

use serde::Serialize;

/// ISO 2631-1 measures of one weighted acceleration signal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ComfortMeasures {
    /// Weighted r.m.s. acceleration a_w, m/s².
    pub aw: f64,
    /// Vibration dose value, m/s^1.75.
    pub vdv: f64,
    /// Maximum transient vibration value (largest 1 s running r.m.s.), m/s².
    pub mtvv: f64,
    /// Crest factor: peak |a_w| / a_w.
    pub crest_factor: f64,
}

/// Weight `x` (sampled at `fs_hz`) with `w` and compute a_w, VDV, MTVV (rectangular 1 s
/// running window) and crest factor.
pub fn comfort(x: &[f64], fs_hz: f64, w: Weighting) -> ComfortMeasures {
    let mut acc = ComfortAccumulator::new(w, fs_hz);
    for &v in x {
        acc.push(v);
    }
    acc.finish()
}

/// ISO 2631-1 measures computed sample by sample, in memory that does not grow with the
/// signal's length (the weighting filter's state and one second of squared values for the
/// MTVV window).
#[derive(Debug, Clone)]
pub struct ComfortAccumulator {
    filter: WeightingFilter,
    dt_s: f64,
    n: usize,
    sum2: f64,
    sum4: f64,
    peak: f64,
    window: std::collections::VecDeque<f64>,
    window_len: usize,
    window_sum: f64,
    best_window_sum: f64,
}

impl ComfortAccumulator {
    /// An empty accumulator for weighting `w` at sample rate `fs_hz`.
    pub fn new(w: Weighting, fs_hz: f64) -> Self {
        let window_len = (fs_hz.round() as usize).max(1);
        Self {
            filter: WeightingFilter::new(w, fs_hz),
            dt_s: 1.0 / fs_hz,
            n: 0,
            sum2: 0.0,
            sum4: 0.0,
            peak: 0.0,
            window: std::collections::VecDeque::with_capacity(window_len.min(1 << 16)),
            window_len,
            window_sum: 0.0,
            best_window_sum: 0.0,
        }
    }

    /// Add one unweighted sample.
    pub fn push(&mut self, x: f64) {
        let y = self.filter.process(x);
        let y2 = y * y;
        self.n += 1;
        self.sum2 += y2;
        self.sum4 += y2 * y2;
        self.peak = self.peak.max(y.abs());
        self.window_sum += y2;
        self.window.push_back(y2);
        if self.window.len() > self.window_len {
            let old = self.window.pop_front().unwrap_or(0.0);
            self.window_sum -= old;
        }
        if self.window.len() == self.window_len {
            self.best_window_sum = self.best_window_sum.max(self.window_sum);
        }
    }

    /// The measures of everything pushed so far (a signal shorter than the MTVV window
    /// takes its whole length as the window).
    pub fn finish(&self) -> ComfortMeasures {
        if self.n == 0 {
            return ComfortMeasures::default();
        }
        let aw = (self.sum2 / self.n as f64).sqrt();
        let vdv = (self.sum4 * self.dt_s).powf(0.25);
        let (best, len) = if self.n < self.window_len {
            (self.window_sum, self.n)
        } else {
            (self.best_window_sum, self.window_len)
        };
        let mtvv = (best.max(0.0) / len as f64).sqrt();
        ComfortMeasures {
            aw,
            vdv,
            mtvv,
            crest_factor: if aw > 0.0 { self.peak / aw } else { 0.0 },
        }
    }
}

/// Running statistics of one signal (Welford's update for the variance), constant memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalStats {
    n: usize,
    mean: f64,
    m2: f64,
    sum2: f64,
    min: f64,
    max: f64,
}

impl Default for SignalStats {
    fn default() -> Self {
        Self {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            sum2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl SignalStats {
    /// Add a sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.sum2 += x * x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }
    /// Number of samples.
    pub fn count(&self) -> usize {
        self.n
    }
    /// Mean (0 when empty).
    pub fn mean(&self) -> f64 {
        self.mean
    }
    /// r.m.s. about zero.
    pub fn rms(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.sum2 / self.n as f64).sqrt()
        }
    }
    /// Standard deviation (r.m.s. about the mean).
    pub fn std(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            (self.m2.max(0.0) / self.n as f64).sqrt()
        }
    }
    /// Smallest sample (+inf when empty).
    pub fn min(&self) -> f64 {
        self.min
    }
    /// Largest sample (−inf when empty).
    pub fn max(&self) -> f64 {
        self.max
    }
    /// Largest absolute value (0 when empty).
    pub fn peak_abs(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.max.abs().max(self.min.abs())
        }
    }
}

/// r.m.s. of a signal.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    }
}

/// Mean of a signal.
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Largest absolute value.
pub fn peak_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// ISO 7401 step-steer key figures of a response `r(t)` to a steering step reaching 50 %
/// of its final value at `t0_s`. Steady state: the mean over the last second. The peak is
/// the response's first local peak after t0 ([`first_local_peak`], crests within
/// [`STEP_PEAK_HALF_WINDOW_S`] of a larger value not counting), not its largest value: a
/// response that rises without a peak has no peak response time (NaN) and no overshoot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StepResponse {
    /// Steady-state value.
    pub steady: f64,
    /// Time from t0 to 90 % of the steady value (the crossing interpolated between samples), s.
    pub response_time_s: f64,
    /// Time from t0 to the first peak, s (NaN without one).
    pub peak_response_time_s: f64,
    /// (peak − steady) / steady, % (0 without a peak).
    pub overshoot_pct: f64,
}

/// Crests of a step response within this of a larger value are not its peak, s.
pub const STEP_PEAK_HALF_WINDOW_S: f64 = 0.05;

/// Step-response key figures (see [`StepResponse`]).
pub fn step_response(t: &[f64], r: &[f64], t0_s: f64) -> StepResponse {
    let t_end = t.last().copied().unwrap_or(0.0);
    let last: Vec<f64> = t
        .iter()
        .zip(r)
        .filter(|(ti, _)| **ti >= t_end - 1.0)
        .map(|(_, v)| *v)
        .collect();
    let steady = mean(&last);
    let sign = steady.signum();
    let signed: Vec<f64> = r.iter().map(|v| v * sign).collect();
    // The crossing of 90 %, interpolated linearly between the samples either side (so that
    // the time does not move by a sample interval with the step).
    let level = 0.9 * steady.abs();
    let resp = (0..t.len())
        .find(|&i| t[i] >= t0_s && signed[i] >= level)
        .map_or(f64::NAN, |i| {
            let crossing = if i > 0 && t[i - 1] >= t0_s && signed[i] > signed[i - 1] {
                let f = (level - signed[i - 1]) / (signed[i] - signed[i - 1]);
                t[i - 1] + f * (t[i] - t[i - 1])
            } else {
                t[i]
            };
            crossing - t0_s
        });
    let peak = first_local_peak(t, &signed, t0_s, t_end, STEP_PEAK_HALF_WINDOW_S);
    StepResponse {
        steady,
        response_time_s: resp,
        peak_response_time_s: peak.map_or(f64::NAN, |(tp, _)| tp - t0_s),
        overshoot_pct: match peak {
            Some((_, p)) if steady != 0.0 => (p - steady.abs()) / steady.abs() * 100.0,
            _ => 0.0,
        },
    }
}

/// The first local peak of `y(t)` within `[from_s, to_s]`: the first sample that is
/// positive and the largest within `±half_window_s` of itself (so that ripple narrower
/// than the window does not count as a peak, and a later, larger lobe does not replace the
/// first). `(t, y)` of the peak; `None` if there is none in the interval (a signal still
/// rising at `to_s` has no peak there). `t` ascending. FMVSS 126 S7.11 divides its yaw-rate ratios by
/// "the first local peak yaw rate produced by the reversal of the steering wheel".
pub fn first_local_peak(
    t: &[f64],
    y: &[f64],
    from_s: f64,
    to_s: f64,
    half_window_s: f64,
) -> Option<(f64, f64)> {
    let n = t.len().min(y.len());
    let t = &t[..n];
    (t.partition_point(|&v| v < from_s)..t.partition_point(|&v| v <= to_s))
        .filter(|&i| y[i] > 0.0)
        .find(|&i| {
            let hi = t[i] + half_window_s;
            // The window must lie inside the record on the far side, else "largest
            // within it" is not known yet. The times are ascending: the window's samples
            // are a contiguous run either side of `i`.
            t[n - 1] >= hi
                && t[..i]
                    .iter()
                    .rev()
                    .take_while(|&&v| v >= t[i] - half_window_s)
                    .zip(y[..i].iter().rev())
                    .all(|(_, &yj)| yj <= y[i])
                && t[i + 1..]
                    .iter()
                    .take_while(|&&v| v <= hi)
                    .zip(&y[i + 1..])
                    .all(|(_, &yj)| yj < y[i])
        })
        .map(|i| (t[i], y[i]))
}

/// Overshoot of a sustained response (e.g. roll in a bend), %: the peak of |x| against
/// the sustained level, the median of |x| over the samples where it exceeds half its peak
/// (the plateau is most of them; the rise, the overshoot hump and a bend's exit are not,
/// so they do not pull the level as a window at the exit would).
pub fn sustained_overshoot_pct(x: &[f64]) -> f64 {
    let peak = peak_abs(x);
    if peak <= 0.0 {
        return 0.0;
    }
    let mut above: Vec<f64> = x
        .iter()
        .map(|v| v.abs())
        .filter(|v| *v > 0.5 * peak)
        .collect();
    if above.is_empty() {
        return 0.0;
    }
    above.sort_by(f64::total_cmp);
    let sustained = above[above.len() / 2];
    (peak - sustained) / sustained * 100.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A second-order step response against its closed form (Ogata, Modern Control
    /// Engineering, §5-3): overshoot exp(−πζ/√(1−ζ²)), peak time π/ω_d; the 90 % rise time
    /// found by bisection on the closed form. Overdamped: no peak, no overshoot.
    #[test]
    fn step_response_matches_the_second_order_closed_form() {
        let (wn, t0) = (2.0 * std::f64::consts::PI * 1.5, 1.0);
        let resp = |zeta: f64, t: f64| -> f64 {
            if t < t0 {
                return 0.0;
            }
            let s = t - t0;
            if zeta < 1.0 {
                let wd = wn * (1.0 - zeta * zeta).sqrt();
                1.0 - (-zeta * wn * s).exp()
                    * ((wd * s).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * s).sin())
            } else {
                let r = (zeta * zeta - 1.0).sqrt();
                let (p1, p2) = (wn * (zeta - r), wn * (zeta + r));
                1.0 - (p2 * (-p1 * s).exp() - p1 * (-p2 * s).exp()) / (p2 - p1)
            }
        };
        let dt = 1e-3;
        let t: Vec<f64> = (0..=8000).map(|i| i as f64 * dt).collect();
        let zeta = 0.4;
        let r: Vec<f64> = t.iter().map(|&t| 2.5 * resp(zeta, t)).collect();
        let sr = step_response(&t, &r, t0);
        let wd = wn * (1.0f64 - zeta * zeta).sqrt();
        let os = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!((sr.steady - 2.5).abs() < 1e-6, "{sr:?}");
        assert!((sr.overshoot_pct - os).abs() < 1e-3, "{sr:?} vs {os}");
        assert!(
            (sr.peak_response_time_s - std::f64::consts::PI / wd).abs() < 1e-3,
            "{sr:?}"
        );
        let (mut lo, mut hi) = (t0, t0 + std::f64::consts::PI / wd);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if resp(zeta, mid) < 0.9 {
                lo = mid
            } else {
                hi = mid
            }
        }
        assert!(
            (sr.response_time_s - (hi - t0)).abs() < 1.5e-3,
            "{sr:?} vs {}",
            hi - t0
        );
        // Overdamped: it rises without a peak.
        let r: Vec<f64> = t.iter().map(|&t| -resp(1.5, t)).collect();
        let sr = step_response(&t, &r, t0);
        assert!(sr.peak_response_time_s.is_nan(), "{sr:?}");
        assert!(sr.overshoot_pct.abs() < f64::EPSILON, "{sr:?}");
        assert!(sr.steady < -0.99 && sr.response_time_s > 0.0, "{sr:?}");
    }

    /// Two lobes, the second larger, with ripple on the first's flank: the first lobe's
    /// crest is found (analytically at t = 1 s for sin(πt/2), amplitude 1), not the
    /// second's (amplitude 1.3 at t = 3 s) nor a ripple crest.
    #[test]
    fn first_local_peak_is_the_first_lobe_not_the_largest() {
        let dt = 1e-3;
        let t: Vec<f64> = (0..=4000).map(|i| i as f64 * dt).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                let lobe = if t <= 2.0 {
                    (std::f64::consts::PI * t / 2.0).sin()
                } else {
                    1.3 * (std::f64::consts::PI * (t - 2.0) / 2.0).sin()
                };
                // Ripple of 20 ms period, 0.5 % amplitude, on the rise only: steep enough
                // to make crests of its own (1.6 /s against the lobe's ≥ 0.5 /s there).
                let ripple = if t < 0.8 {
                    0.005 * (2.0 * std::f64::consts::PI * t / 0.02).sin()
                } else {
                    0.0
                };
                lobe + ripple
            })
            .collect();
        let (tp, yp) = first_local_peak(&t, &y, 0.1, 3.9, 0.05).unwrap();
        assert!((tp - 1.0).abs() < 2e-3, "{tp}");
        assert!((yp - 1.0).abs() < 1e-6, "{yp}");
        // The global maximum is the second lobe's: a different answer.
        let (tm, _) = t.iter().zip(&y).fold(
            (0.0, f64::MIN),
            |a, (t, y)| if *y > a.1 { (*t, *y) } else { a },
        );
        assert!((tm - 3.0).abs() < 2e-3, "{tm}");
        // A window narrower than the ripple takes a ripple crest on the rise.
        let (t_ripple, _) = first_local_peak(&t, &y, 0.1, 3.9, 0.002).unwrap();
        assert!(t_ripple < 0.8, "{t_ripple}");
        // Still rising at the end of the interval: no peak.
        assert_eq!(first_local_peak(&t, &y, 0.1, 0.9, 0.05), None);
    }

    /// A bend's roll by construction: a ramp to a 1.2 hump, a 3 s plateau at 1.0, the
    /// exit ramp to zero: 20 % overshoot whatever the exit (a window at the exit read the
    /// falling roll as the plateau).
    #[test]
    fn overshoot_against_the_plateau() {
        let dt = 1e-3;
        let x: Vec<f64> = (0..7000)
            .map(|i| {
                let t = i as f64 * dt;
                match t {
                    t if t < 1.0 => 1.2 * t,
                    t if t < 1.5 => 1.2 - 0.4 * (t - 1.0),
                    t if t < 5.0 => 1.0,
                    t if t < 6.0 => 1.0 - (t - 5.0),
                    _ => 0.0,
                }
            })
            .collect();
        let o = sustained_overshoot_pct(&x);
        assert!((o - 20.0).abs() < 0.5, "{o}");
        assert!(sustained_overshoot_pct(&[0.0; 10]).abs() < 1e-12);
    }
}
