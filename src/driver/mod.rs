//! Driver: speed control and steering programs (open loop and a closed-loop path
//! follower), and the reference paths of the standard manoeuvres. Pure computation.

use serde::Deserialize;

/// Speed program.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedProgram {
    /// Hold a speed.
    Hold {
        /// Target speed, km/h.
        speed_kph: f64,
    },
    /// Hold a speed, then release the throttle at `release_s` and coast (no drive, no
    /// brake: FMVSS 126's "throttle off" at the start of the steer).
    Coast {
        /// Speed held until the release, km/h.
        speed_kph: f64,
        /// Throttle release, s.
        release_s: f64,
    },
    /// Ramp linearly from one speed to another.
    Ramp {
        /// Initial speed, km/h.
        from_kph: f64,
        /// Final speed, km/h.
        to_kph: f64,
        /// Ramp start, s.
        start_s: f64,
        /// Rate, m/s² (sign from the speeds).
        rate_m_s2: f64,
    },
}

impl SpeedProgram {
    /// Target speed at `t_s`, m/s.
    pub fn target_m_s(&self, t_s: f64) -> f64 {
        match *self {
            Self::Hold { speed_kph } | Self::Coast { speed_kph, .. } => speed_kph / 3.6,
            Self::Ramp {
                from_kph,
                to_kph,
                start_s,
                rate_m_s2,
            } => {
                let (a, b) = (from_kph / 3.6, to_kph / 3.6);
                let dt = (t_s - start_s).max(0.0);
                if b >= a {
                    (a + rate_m_s2.abs() * dt).min(b)
                } else {
                    (a - rate_m_s2.abs() * dt).max(b)
                }
            }
        }
    }

    /// The highest speed of the program, m/s.
    pub fn max_m_s(&self) -> f64 {
        match *self {
            Self::Hold { speed_kph } | Self::Coast { speed_kph, .. } => speed_kph / 3.6,
            Self::Ramp {
                from_kph, to_kph, ..
            } => from_kph.max(to_kph) / 3.6,
        }
    }

    /// Is the throttle released (no speed control) at `t_s`?
    pub fn coasting(&self, t_s: f64) -> bool {
        matches!(*self, Self::Coast { release_s, .. } if t_s >= release_s)
    }

    /// Initial speed, m/s.
    pub fn initial_m_s(&self) -> f64 {
        self.target_m_s(f64::NEG_INFINITY.max(-1e9))
    }
}

/// PI speed controller producing a total wheel torque demand, N·m (negative = brake).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedController {
    /// Proportional gain, N·m per m/s.
    pub kp_nm_per_m_s: f64,
    /// Integral gain, N·m per m.
    pub ki_nm_per_m: f64,
    integral_m: f64,
}

impl SpeedController {
    /// Gains scaled to a vehicle: a speed error of 1 m/s asks for 0.3 g of tractive force,
    /// the integral acts over about 2 s.
    pub fn for_vehicle(mass_kg: f64, wheel_radius_m: f64) -> Self {
        let kp = 0.3 * 9.81 * mass_kg * wheel_radius_m;
        Self {
            kp_nm_per_m_s: kp,
            ki_nm_per_m: kp / 2.0,
            integral_m: 0.0,
        }
    }

    /// Start with the integral holding `torque_nm` (the steady torque of the speed to
    /// hold), so that the run does not begin with the controller winding up.
    pub fn preload(&mut self, torque_nm: f64) {
        if self.ki_nm_per_m > 0.0 {
            self.integral_m = (torque_nm / self.ki_nm_per_m).clamp(-5.0, 5.0);
        }
    }

    /// Torque demand for `target` and `actual` speeds over a step `dt_s`.
    pub fn update(&mut self, target_m_s: f64, actual_m_s: f64, dt_s: f64) -> f64 {
        let e = target_m_s - actual_m_s;
        self.integral_m = (self.integral_m + e * dt_s).clamp(-5.0, 5.0);
        self.kp_nm_per_m_s * e + self.ki_nm_per_m * self.integral_m
    }
}

/// A path: polyline of (x, y) points, m.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Name.
    pub name: String,
    /// Points, at most 0.5 m apart.
    pub points: Vec<(f64, f64)>,
    /// Cumulative arc length at each point, m.
    pub s_m: Vec<f64>,
}

impl Path {
    /// Path through `points` (resampled to arc length).
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        let mut s = vec![0.0];
        for w in points.windows(2) {
            let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
            s.push(s.last().unwrap() + d);
        }
        Self {
            name: name.into(),
            points,
            s_m: s,
        }
    }

    /// Lane-change style path along x: `y(x)` given as piecewise-constant offsets with
    /// smooth (cosine) transitions. `segments` = (x_end, y) of each constant part; the
    /// transition between part i and i+1 spans from x_end(i) to the start of part i+1.
    pub fn from_offsets(name: &str, parts: &[(f64, f64, f64)], extend_m: f64) -> Self {
        // parts: (x_start, x_end, y)
        let x_end = parts.last().map_or(0.0, |p| p.1) + extend_m;
        let y_of = |x: f64| -> f64 {
            for (i, p) in parts.iter().enumerate() {
                if x <= p.1 {
                    if x >= p.0 || i == 0 {
                        return p.2;
                    }
                    let q = parts[i - 1];
                    let t = (x - q.1) / (p.0 - q.1);
                    return q.2 + (p.2 - q.2) * 0.5 * (1.0 - (std::f64::consts::PI * t).cos());
                }
            }
            parts.last().map_or(0.0, |p| p.2)
        };
        let n = (x_end / 0.25).ceil() as usize;
        let pts = (0..=n).map(|i| {
            let x = -50.0 + (x_end + 50.0) * i as f64 / n as f64;
            (x, y_of(x))
        });
        Self::new(name, pts.collect())
    }

    /// ISO 3888-1 double lane change (sections 15/30/25/25/15/15 m, offset 3.5 m), path
    /// through the lane centres with cosine transitions.
    pub fn iso3888_1() -> Self {
        Self::from_offsets(
            "iso3888_1",
            &[(0.0, 15.0, 0.0), (45.0, 70.0, 3.5), (95.0, 110.0, 0.0)],
            60.0,
        )
    }

    /// ISO 3888-2 obstacle avoidance for a vehicle of width `b`: entry lane 12 m wide
    /// 1.1b + 0.25, gap 13.5 m, side lane 11 m wide b + 1 with a 1 m lateral gap, gap
    /// 12.5 m, exit lane 12 m wide max(1.3b + 0.25, 3) aligned with the entry's right edge.
    /// The reference path is for the body's reference point (the CoM), laid so that the
    /// whole plan-view footprint stays inside the lanes (`metrics::course`): it holds the
    /// entry lane's centre to x = 10 m, reaches the side lane with its right side 0.31 m
    /// clear of the lane's right edge from x = 28 to 34 m (the side lane spans 25.5–36.5 m:
    /// the body's front and rear overhang it), and the exit lane's centre from x = 52 m,
    /// cosine transitions between. Chosen by a kinematic search (body yaw along the path)
    /// over hold ends and offsets for the least peak curvature that keeps a passenger car's
    /// footprint (1.7 m ahead of and behind its CoM) 0.05 m inside every edge; the path it
    /// replaced left the entry lane's centre at 6 m and ran the body over the side lane's
    /// right edge.
    pub fn iso3888_2(vehicle_width_m: f64) -> Self {
        let b = vehicle_width_m;
        let w1 = 1.1 * b + 0.25;
        let w5 = (1.3 * b + 0.25).max(3.0);
        let exit_center = -0.5 * w1 + 0.5 * w5;
        let side = 0.5 * w1 + 1.0 + 0.5 * b + 0.31;
        Self::from_offsets(
            "iso3888_2",
            &[
                (0.0, 10.0, 0.0),
                (28.0, 34.0, side),
                (52.0, 61.0, exit_center),
            ],
            60.0,
        )
    }

    /// Lane edges of ISO 3888-2 for a vehicle of width `b`: (x_from, x_to, y_right, y_left).
    pub fn iso3888_2_lanes(vehicle_width_m: f64) -> [(f64, f64, f64, f64); 3] {
        let b = vehicle_width_m;
        let w1 = 1.1 * b + 0.25;
        let w3 = b + 1.0;
        let w5 = (1.3 * b + 0.25).max(3.0);
        let side_right = 0.5 * w1 + 1.0;
        [
            (0.0, 12.0, -0.5 * w1, 0.5 * w1),
            (25.5, 36.5, side_right, side_right + w3),
            (49.0, 61.0, -0.5 * w1, -0.5 * w1 + w5),
        ]
    }

    /// A straight of `approach_m`, then a left 90° bend of `radius_m` entered and left
    /// through clothoids (curvature ramps) of length 0.4·R, as roads are built, then a
    /// straight.
    pub fn corner_90(approach_m: f64, radius_m: f64) -> Self {
        Self::bend(
            "corner_90",
            approach_m,
            radius_m,
            std::f64::consts::FRAC_PI_2,
            150.0,
        )
    }

    /// A straight of `approach_m`, a clothoid of 0.4·R into a left circle of `radius_m`,
    /// then the circle for `arc_m` of arc length (the ISO 4138 constant-radius test, a
    /// long bend).
    pub fn circle(approach_m: f64, radius_m: f64, arc_m: f64) -> Self {
        let lt = 0.4 * radius_m;
        Self::bend("circle", approach_m, radius_m, (arc_m + lt) / radius_m, 0.0)
    }

    /// A straight of `approach_m`, a left bend of `radius_m` turning `angle_rad` (entered
    /// and left through clothoids of 0.4·R, included in the angle), `exit_m` of straight.
    fn bend(name: &str, approach_m: f64, radius_m: f64, angle_rad: f64, exit_m: f64) -> Self {
        let lt = 0.4 * radius_m;
        let arc = radius_m * (angle_rad - lt / radius_m);
        let kappa = |s: f64| -> f64 {
            let s = s - approach_m;
            if s <= 0.0 {
                0.0
            } else if s < lt {
                s / lt / radius_m
            } else if s < lt + arc {
                1.0 / radius_m
            } else if s < 2.0 * lt + arc {
                (2.0 * lt + arc - s) / lt / radius_m
            } else {
                0.0
            }
        };
        let ds = 0.05;
        let total = approach_m + 2.0 * lt + arc + exit_m;
        let (mut x, mut y, mut th) = (-50.0, 0.0, 0.0);
        let mut pts = vec![(x, y)];
        let mut s = -50.0;
        let mut k = 0;
        while s < total {
            th += kappa(s + 0.5 * ds) * ds;
            x += th.cos() * ds;
            y += th.sin() * ds;
            s += ds;
            k += 1;
            if k % 5 == 0 {
                pts.push((x, y));
            }
        }
        Self::new(name, pts)
    }

    /// A straight lane along +x at y = 0, from 50 m behind the start to 100 km ahead, a
    /// point every metre (the driver of a ride test holding the car in its lane: without
    /// one, a rough road random-walks the heading, and a 10 min run ends 385 m to the side).
    pub fn straight() -> Self {
        Self::new(
            "straight",
            (-50..=100_000).map(|x| (f64::from(x), 0.0)).collect(),
        )
    }

    /// Closest point: (index of segment start, lateral deviation to the left of the path, m).
    pub fn nearest(&self, x: f64, y: f64, hint: usize) -> (usize, f64) {
        // From 2 m of arc behind the hint (a car moves centimetres per step) or 40
        // segments, whichever is nearer.
        let hint = hint.min(self.points.len() - 1);
        let back = self.s_m[hint] - 2.0;
        let lo = (hint.saturating_sub(40)..hint)
            .find(|&i| self.s_m[i] >= back)
            .unwrap_or(hint);
        let hi = (hint + 400).min(self.points.len() - 1);
        let mut best = (lo, f64::INFINITY, 0.0);
        for i in lo..hi {
            // Past 10 m of arc beyond the closest so far the path does not come back for a
            // car near it (the tightest shipped path, a 15 m radius, returns after 47 m):
            // stop there instead of at 400 segments.
            if self.s_m[i] > self.s_m[best.0] + 10.0 && best.1.is_finite() {
                break;
            }
            let (a, b) = (self.points[i], self.points[i + 1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let t = self.segment_foot(i, x, y);
            let (px, py) = (a.0 + t * dx, a.1 + t * dy);
            let d2 = (x - px).powi(2) + (y - py).powi(2);
            if d2 < best.1 {
                let side = (dx * (y - a.1) - dy * (x - a.0)).signum();
                best = (i, d2, side * d2.sqrt());
            }
        }
        (best.0, best.2)
    }

    /// Heading of the path's segment `i`, rad.
    pub fn heading_rad(&self, i: usize) -> f64 {
        let i = i.min(self.points.len() - 2);
        let (a, b) = (self.points[i], self.points[i + 1]);
        (b.1 - a.1).atan2(b.0 - a.0)
    }

    /// Where the foot of (x, y) lies on segment `i`, as a fraction of it in [0, 1].
    fn segment_foot(&self, i: usize, x: f64, y: f64) -> f64 {
        let (a, b) = (self.points[i], self.points[i + 1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        (((x - a.0) * dx + (y - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0)
    }

    /// Arc length of the foot of (x, y) on segment `i` (clamped to the segment), m.
    pub fn arc_on_segment_m(&self, i: usize, x: f64, y: f64) -> f64 {
        let i = i.min(self.points.len() - 2);
        self.s_m[i] + self.segment_foot(i, x, y) * (self.s_m[i + 1] - self.s_m[i])
    }

    /// Heading of the path at arc length `s_m`, rad, continuous along the path: each
    /// vertex carries the mean of its two segments' headings and the heading runs linearly
    /// between vertices. The segments' own headings are piecewise constant, and a driver
    /// fed them sees its heading error jump by a segment's turn at every path point (a
    /// sawtooth steering chatter at the rate the car passes points).
    pub fn heading_at_arc_rad(&self, s_m: f64) -> f64 {
        let n = self.points.len();
        let j = self.s_m.partition_point(|&v| v <= s_m).clamp(1, n - 1) - 1;
        let vertex = |k: usize| {
            let h = self.heading_rad(k.min(n - 2));
            if k == 0 || k >= n - 1 {
                h
            } else {
                let before = self.heading_rad(k - 1);
                before + 0.5 * wrap_pi(h - before)
            }
        };
        let (h0, h1) = (vertex(j), vertex(j + 1));
        let len = self.s_m[j + 1] - self.s_m[j];
        let f = ((s_m - self.s_m[j]) / len).clamp(0.0, 1.0);
        wrap_pi(h0 + f * wrap_pi(h1 - h0))
    }

    /// Curvature of the path at arc length `s_m` (left positive), 1/m: the heading change
    /// over ±1 m of arc.
    pub fn curvature_at_arc(&self, s_m: f64) -> f64 {
        wrap_pi(self.heading_at_arc_rad(s_m + 1.0) - self.heading_at_arc_rad(s_m - 1.0)) / 2.0
    }

    /// The point `ahead_m` of arc length beyond segment `i`.
    pub fn point_ahead(&self, i: usize, ahead_m: f64) -> (f64, f64) {
        let target = self.s_m[i] + ahead_m;
        let j = self
            .s_m
            .partition_point(|&s| s < target)
            .min(self.points.len() - 1);
        self.points[j]
    }
}

/// Steering program; angles at the steering wheel.
#[derive(Debug, Clone, PartialEq)]
pub enum SteeringProgram {
    /// Straight ahead.
    None,
    /// ISO 7401 step steer (and J-turn): ramp at `rate` to `angle`, hold.
    Step {
        /// Start, s.
        start_s: f64,
        /// Final steering-wheel angle, rad (positive left).
        angle_rad: f64,
        /// Steering rate, rad/s.
        rate_rad_s: f64,
    },
    /// Steering-wheel ramp at constant rate up to a limit.
    Ramp {
        /// Start, s.
        start_s: f64,
        /// Rate, rad/s.
        rate_rad_s: f64,
        /// Largest angle, rad.
        max_rad: f64,
    },
    /// Sine steer for a number of cycles.
    Sine {
        /// Start, s.
        start_s: f64,
        /// Amplitude, rad.
        amplitude_rad: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Number of cycles.
        cycles: f64,
    },
    /// Sine with dwell (FMVSS 126 style): a sine, held at its second peak for `dwell_s`.
    SineWithDwell {
        /// Start, s.
        start_s: f64,
        /// Amplitude, rad.
        amplitude_rad: f64,
        /// Frequency, Hz.
        frequency_hz: f64,
        /// Dwell at the second peak, s.
        dwell_s: f64,
    },
    /// NHTSA fishhook with roll-rate feedback ([`Fishhook`]).
    Fishhook(Fishhook),
    /// FMVSS 126 slowly increasing steer, ended by the lateral acceleration
    /// ([`SlowlyIncreasingSteer`]).
    SlowlyIncreasingSteer(SlowlyIncreasingSteer),
    /// Closed-loop follower of a path.
    Path {
        /// The path.
        path: Path,
        /// Preview time, s (look-ahead = max(preview × speed, minimum)).
        preview_s: f64,
        /// Minimum look-ahead, m.
        min_lookahead_m: f64,
        /// Which follower.
        follower: PathFollower,
    },
}

/// How a path is followed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathFollower {
    /// Pure pursuit ([`pure_pursuit_rad`]).
    PurePursuit,
    /// Curvature preview with Stanley feedback ([`preview_stanley_rad`]).
    Preview {
        /// Lateral-error gain, 1/s.
        gain_1_s: f64,
    },
}

impl SteeringProgram {
    /// Open-loop steering-wheel angle at `t_s`, rad (`None` for the path follower).
    pub fn open_loop_rad(&self, t_s: f64) -> Option<f64> {
        use std::f64::consts::PI;
        Some(match *self {
            Self::None => 0.0,
            Self::Step {
                start_s,
                angle_rad,
                rate_rad_s,
            } => {
                let t = (t_s - start_s).max(0.0);
                (rate_rad_s * t).min(angle_rad.abs()).copysign(angle_rad)
            }
            Self::Ramp {
                start_s,
                rate_rad_s,
                max_rad,
            } => (rate_rad_s * (t_s - start_s).max(0.0)).clamp(-max_rad.abs(), max_rad.abs()),
            Self::Sine {
                start_s,
                amplitude_rad,
                frequency_hz,
                cycles,
            } => {
                let t = t_s - start_s;
                if t < 0.0 || t > cycles / frequency_hz {
                    0.0
                } else {
                    amplitude_rad * (2.0 * PI * frequency_hz * t).sin()
                }
            }
            Self::SineWithDwell {
                start_s,
                amplitude_rad,
                frequency_hz,
                dwell_s,
            } => {
                let t = t_s - start_s;
                let t_peak2 = 0.75 / frequency_hz;
                if t < 0.0 {
                    0.0
                } else if t < t_peak2 {
                    amplitude_rad * (2.0 * PI * frequency_hz * t).sin()
                } else if t < t_peak2 + dwell_s {
                    -amplitude_rad
                } else if t < 1.0 / frequency_hz + dwell_s {
                    amplitude_rad * (2.0 * PI * frequency_hz * (t - dwell_s)).sin()
                } else {
                    0.0
                }
            }
            Self::Path { .. } | Self::Fishhook(_) | Self::SlowlyIncreasingSteer(_) => return None,
        })
    }
}

/// The NHTSA fishhook (rollover resistance, 49 CFR 575 / NHTSA 2002 test procedure) with
/// roll-rate feedback: steer at `rate` to `amplitude` (left), hold until the roll rate has
/// fallen to `roll_rate_threshold` (the roll angle at its first peak), steer at `rate` to
/// −`amplitude`, hold `hold_s`, return to zero at `rate`. The dwell is bounded by
/// `max_dwell_s` (a vehicle that never settles still reverses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fishhook {
    /// Start, s.
    pub start_s: f64,
    /// Steering-wheel amplitude, rad.
    pub amplitude_rad: f64,
    /// Steering rate, rad/s.
    pub rate_rad_s: f64,
    /// Roll rate (magnitude) that ends the dwell, rad/s.
    pub roll_rate_threshold_rad_s: f64,
    /// Hold after the reversal, s.
    pub hold_s: f64,
    /// Longest dwell before the reversal, s.
    pub max_dwell_s: f64,
}

/// Where a fishhook is.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FishhookState {
    /// When the dwell ended and the reversal began, s (`None` before).
    pub reversal_s: Option<f64>,
    /// When the first ramp reached the amplitude, s.
    dwell_start_s: Option<f64>,
    /// Largest roll rate seen in the dwell (the feedback waits for it to pass), rad/s.
    peak_roll_rate_rad_s: f64,
}

impl Fishhook {
    /// Steering-wheel angle at `t_s` given the body's roll rate now, rad.
    pub fn angle_rad(&self, state: &mut FishhookState, t_s: f64, roll_rate_rad_s: f64) -> f64 {
        let a = self.amplitude_rad;
        let ramp = a.abs() / self.rate_rad_s;
        let t = t_s - self.start_s;
        if t < 0.0 {
            return 0.0;
        }
        let Some(tr) = state.reversal_s else {
            if t < ramp {
                return self.rate_rad_s * t * a.signum();
            }
            let t_dwell = *state.dwell_start_s.get_or_insert(t_s);
            let p = roll_rate_rad_s.abs();
            state.peak_roll_rate_rad_s = state.peak_roll_rate_rad_s.max(p);
            let settled = state.peak_roll_rate_rad_s > self.roll_rate_threshold_rad_s
                && p <= self.roll_rate_threshold_rad_s;
            if settled || t_s - t_dwell >= self.max_dwell_s {
                state.reversal_s = Some(t_s);
            }
            return a;
        };
        let u = t_s - tr;
        let swing = 2.0 * ramp;
        if u < swing {
            a - self.rate_rad_s * u * a.signum()
        } else if u < swing + self.hold_s {
            -a
        } else {
            let v = u - swing - self.hold_s;
            (-a.abs() + self.rate_rad_s * v).min(0.0) * a.signum()
        }
    }
}

/// Slowly increasing steer (FMVSS 126 S7.6): from `start_s` the steering wheel turns at
/// `rate_rad_s` (positive left, counterclockwise; negative right) until the lateral
/// acceleration reaches `until_lateral_accel_m_s2` in the direction of the steer, or the
/// angle reaches `max_rad`; the angle is then held, and the manoeuvre is over
/// `hold_s` later ([`SlowlyIncreasingSteer::finished`]: the run ends there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlowlyIncreasingSteer {
    /// Start of the ramp, s.
    pub start_s: f64,
    /// Steering-wheel rate, rad/s; its sign is the direction (positive left).
    pub rate_rad_s: f64,
    /// Largest steering-wheel angle (magnitude), rad.
    pub max_rad: f64,
    /// Lateral acceleration (magnitude, in the direction of the steer) that ends the ramp,
    /// m/s²; `None`: the ramp runs to `max_rad`.
    pub until_lateral_accel_m_s2: Option<f64>,
    /// Hold after the ramp ends, s.
    pub hold_s: f64,
}

/// Where a slowly increasing steer is.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SlowlyIncreasingSteerState {
    /// When the ramp ended, s (`None` while it runs).
    pub ramp_end_s: Option<f64>,
    /// The angle held since, rad.
    pub held_rad: f64,
    /// Did the lateral acceleration end the ramp (else the angle limit)?
    pub ended_by_lateral_accel: bool,
    /// The lateral acceleration the driver reacts to: the body's, low-pass filtered, m/s².
    lateral_accel_m_s2: f64,
}

/// Cut-off of the first-order low-pass through which the slowly increasing steer sees the
/// lateral acceleration, Hz: the 6 Hz of FMVSS 126 S7.11.3, so that step-to-step ripple of
/// the kinematic acceleration does not end the ramp early.
pub const SIS_FEEDBACK_CUTOFF_HZ: f64 = 6.0;

impl SlowlyIncreasingSteer {
    /// Steering-wheel angle at `t_s` given the body's lateral acceleration after the last
    /// step (`dt_s` earlier), rad.
    pub fn angle_rad(
        &self,
        state: &mut SlowlyIncreasingSteerState,
        t_s: f64,
        lateral_accel_m_s2: f64,
        dt_s: f64,
    ) -> f64 {
        let w = 2.0 * std::f64::consts::PI * SIS_FEEDBACK_CUTOFF_HZ * dt_s;
        state.lateral_accel_m_s2 += (lateral_accel_m_s2 - state.lateral_accel_m_s2) * w / (1.0 + w);
        if state.ramp_end_s.is_some() {
            return state.held_rad;
        }
        let t = (t_s - self.start_s).max(0.0);
        let sign = self.rate_rad_s.signum();
        let angle = self.rate_rad_s.abs() * t;
        let by_accel = self
            .until_lateral_accel_m_s2
            .is_some_and(|a| t > 0.0 && sign * state.lateral_accel_m_s2 >= a);
        if by_accel || angle >= self.max_rad {
            state.ramp_end_s = Some(t_s);
            state.held_rad = sign * angle.min(self.max_rad);
            state.ended_by_lateral_accel = by_accel;
            return state.held_rad;
        }
        sign * angle
    }

    /// Is the manoeuvre over at `t_s` (the ramp ended and the hold passed)?
    pub fn finished(&self, state: &SlowlyIncreasingSteerState, t_s: f64) -> bool {
        state.ramp_end_s.is_some_and(|t| t_s >= t + self.hold_s)
    }
}

/// State of the closed-loop follower.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FollowerState {
    /// Index hint into the path.
    pub index: usize,
    /// Lateral deviation of the reference point from the path (left positive), m.
    pub deviation_m: f64,
}

/// An angle wrapped into [−π, π), rad.
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::PI;
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// A preview driver for bends: the path's curvature `preview_s` ahead fed forward as the
/// Ackermann angle atan(L·κ), and the front axle's heading and lateral errors fed back as
/// Stanley's law does (Thrun et al., "Stanley: the robot that won the DARPA Grand
/// Challenge", J. Field Robotics 2006): δ = atan(L κ) + (ψ_path − ψ) − atan(k e / v),
/// e the front axle's lateral offset left of the path, k `gain_1_s`. Pure pursuit alone
/// steers only on the geometry ahead: entering a bend it turns in early and overshoots,
/// and the body's roll swings with it inside a constant-radius bend.
#[allow(clippy::too_many_arguments)]
pub fn preview_stanley_rad(
    path: &Path,
    state: &mut FollowerState,
    front_axle_xy: (f64, f64),
    yaw_rad: f64,
    speed_m_s: f64,
    wheelbase_m: f64,
    preview_s: f64,
    gain_1_s: f64,
) -> f64 {
    let (i, dev) = path.nearest(front_axle_xy.0, front_axle_xy.1, state.index);
    state.index = i;
    state.deviation_m = dev;
    let s = path.arc_on_segment_m(i, front_axle_xy.0, front_axle_xy.1);
    let kappa = path.curvature_at_arc(s + preview_s * speed_m_s);
    let e_psi = wrap_pi(path.heading_at_arc_rad(s) - yaw_rad);
    (wheelbase_m * kappa).atan() + e_psi - (gain_1_s * dev / speed_m_s.max(1.0)).atan()
}

/// Pure pursuit (Coulter 1992): road-wheel angle `δ = atan(2 L sin η / L_d)` towards the
/// path point `L_d` ahead of the point nearest the rear axle.
#[allow(clippy::too_many_arguments)]
pub fn pure_pursuit_rad(
    path: &Path,
    state: &mut FollowerState,
    rear_axle_xy: (f64, f64),
    yaw_rad: f64,
    speed_m_s: f64,
    wheelbase_m: f64,
    preview_s: f64,
    min_lookahead_m: f64,
) -> f64 {
    let (i, dev) = path.nearest(rear_axle_xy.0, rear_axle_xy.1, state.index);
    state.index = i;
    state.deviation_m = dev;
    let ld = (preview_s * speed_m_s).max(min_lookahead_m);
    let (tx, ty) = path.point_ahead(i, ld);
    let eta = (ty - rear_axle_xy.1).atan2(tx - rear_axle_xy.0) - yaw_rad;
    (2.0 * wheelbase_m * eta.sin() / ld).atan()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: a circle of radius 15 m (the tightest shipped bend) through points 1 m
    /// apart, whose exact tangent at arc length s is s/R + π/2. The interpolated heading
    /// follows it within a hundredth of a segment's turn between the points (the
    /// segments' own headings are off by up to half a turn, 1.9°), moves by no more than
    /// its share of a turn per centimetre (no jump at the points), and the curvature is 1/R.
    #[test]
    fn the_path_heading_is_continuous_and_follows_a_circle() {
        let r = 15.0;
        let pts: Vec<(f64, f64)> = (0..=60)
            .map(|k| {
                let a = f64::from(k) / r;
                (r * a.cos(), r * a.sin())
            })
            .collect();
        let path = Path::new("circle", pts);
        let turn = 1.0 / r;
        let mut prev = path.heading_at_arc_rad(2.0);
        for k in 201..5800 {
            let s = f64::from(k) * 0.01;
            let h = path.heading_at_arc_rad(s);
            // The points sit on the circle, so arc length along the chords is a hair
            // shorter than along the arc: compare at the chord position's angle.
            let j = path.s_m.partition_point(|&v| v <= s) - 1;
            let f = (s - path.s_m[j]) / (path.s_m[j + 1] - path.s_m[j]);
            let exact = (j as f64 + f) / r + std::f64::consts::FRAC_PI_2;
            assert!(
                wrap_pi(h - exact).abs() < 0.01 * turn,
                "s {s}: {h} against {exact}"
            );
            assert!(
                wrap_pi(h - prev).abs() < 0.011 * turn * 1.001,
                "jump at s {s}"
            );
            prev = h;
            let kappa = path.curvature_at_arc(s);
            assert!((kappa * r - 1.0).abs() < 1e-3, "s {s}: κ {kappa}");
        }
    }

    /// The slowly increasing steer ramps at its rate in its direction, holds the angle
    /// from the step where the (filtered) lateral acceleration reaches its threshold, and
    /// is over `hold_s` later; without a threshold it stops at the angle limit.
    #[test]
    fn slowly_increasing_steer_stops_at_the_lateral_acceleration() {
        let d = std::f64::consts::PI / 180.0;
        let p = SlowlyIncreasingSteer {
            start_s: 1.0,
            rate_rad_s: -13.5 * d,
            max_rad: 270.0 * d,
            until_lateral_accel_m_s2: Some(4.9),
            hold_s: 0.5,
        };
        let mut st = SlowlyIncreasingSteerState::default();
        let dt = 1e-3;
        let mut t = 0.0;
        let mut sw = 0.0;
        // A vehicle whose lateral acceleration follows the angle: 0.2 m/s² per degree.
        while !p.finished(&st, t) && t < 20.0 {
            sw = p.angle_rad(&mut st, t, 0.2 * sw / d, dt);
            if t < 1.0 {
                assert!(sw.abs() < 1e-15);
            }
            t += dt;
        }
        let end = st.ramp_end_s.expect("ended");
        assert!(st.ended_by_lateral_accel);
        // 4.9 m/s² at 24.5°, reached 1.8 s after the start; the feedback's lag (26.5 ms)
        // lets the angle run a little further.
        assert!((sw / d + 24.5).abs() < 0.6, "held {}", sw / d);
        assert!((end - 1.0 - 24.5 / 13.5).abs() < 0.05, "ended {end}");
        assert!((t - end - 0.5).abs() < 2.0 * dt);
        let q = SlowlyIncreasingSteer {
            until_lateral_accel_m_s2: None,
            max_rad: 10.0 * d,
            ..p
        };
        let mut st = SlowlyIncreasingSteerState::default();
        let a = q.angle_rad(&mut st, 5.0, 100.0, dt);
        assert!((a + 10.0 * d).abs() < 1e-12 && !st.ended_by_lateral_accel);
    }

    /// The NHTSA sequence, step by step: ramp, dwell ended by the roll-rate feedback, swing
    /// to the other side at the same rate, hold, return.
    #[test]
    fn fishhook_reverses_when_the_roll_rate_falls_back() {
        let f = Fishhook {
            start_s: 1.0,
            amplitude_rad: 2.0,
            rate_rad_s: 10.0,
            roll_rate_threshold_rad_s: 0.026,
            hold_s: 3.0,
            max_dwell_s: 2.0,
        };
        let mut st = FishhookState::default();
        assert!((f.angle_rad(&mut st, 0.5, 0.0) - 0.0).abs() < 1e-12);
        assert!((f.angle_rad(&mut st, 1.1, 0.0) - 1.0).abs() < 1e-12);
        // Dwell: the roll rate rises past the threshold, then falls back below it.
        assert!((f.angle_rad(&mut st, 1.3, 0.2) - 2.0).abs() < 1e-12);
        assert!((f.angle_rad(&mut st, 1.4, 0.1) - 2.0).abs() < 1e-12);
        assert!(st.reversal_s.is_none());
        assert!((f.angle_rad(&mut st, 1.5, 0.02) - 2.0).abs() < 1e-12);
        assert_eq!(st.reversal_s, Some(1.5));
        assert!((f.angle_rad(&mut st, 1.6, 0.0) - 1.0).abs() < 1e-12);
        assert!((f.angle_rad(&mut st, 2.0, 0.0) + 2.0).abs() < 1e-12);
        assert!((f.angle_rad(&mut st, 4.5, 0.0) + 2.0).abs() < 1e-12);
        assert!((f.angle_rad(&mut st, 5.0, 0.0) + 1.0).abs() < 1e-12);
        assert!((f.angle_rad(&mut st, 6.0, 0.0) - 0.0).abs() < 1e-12);
        // Without a settling roll rate the dwell ends after max_dwell_s.
        let mut st = FishhookState::default();
        f.angle_rad(&mut st, 1.25, 0.5);
        f.angle_rad(&mut st, 3.25, 0.5);
        assert_eq!(st.reversal_s, Some(3.25));
    }
}
