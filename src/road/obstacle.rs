//! Discrete obstacles, added to a road surface.

/// Shape of an obstacle along x (starting at `start_m`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleShape {
    /// `h·sin(π s/L)` over `0 ≤ s ≤ L`.
    HalfSine {
        /// Length along x, m.
        length_m: f64,
        /// Height, m (negative for a dip).
        height_m: f64,
    },
    /// Speed hump: cosine ramps up and down with a flat top (plateau).
    SpeedHump {
        /// Length of each ramp, m.
        ramp_length_m: f64,
        /// Length of the flat top, m.
        plateau_length_m: f64,
        /// Height, m.
        height_m: f64,
    },
    /// Pothole: a depression with cosine edges of `edge_length_m` and a flat bottom.
    Pothole {
        /// Total length, m.
        length_m: f64,
        /// Depth, m (positive).
        depth_m: f64,
        /// Length of each edge transition, m.
        edge_length_m: f64,
    },
    /// Step up (or down, negative height) over a short cosine transition, held after.
    Step {
        /// Height change, m.
        height_m: f64,
        /// Transition length, m.
        transition_m: f64,
    },
    /// Cleat: a rectangular bar with short cosine edges.
    Cleat {
        /// Length along x, m.
        length_m: f64,
        /// Height, m.
        height_m: f64,
        /// Length of each edge transition, m.
        edge_length_m: f64,
    },
}

/// An obstacle placed on the road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Where it starts along x, m.
    pub start_m: f64,
    /// Lateral extent (y from, y to), m; `None` = across the whole road.
    pub y_range_m: Option<(f64, f64)>,
    /// Shape.
    pub shape: ObstacleShape,
}

/// Smooth step from 0 to 1 over `[0, w]` (half cosine).
fn ramp(s: f64, w: f64) -> f64 {
    if s <= 0.0 {
        0.0
    } else if s >= w {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * s / w).cos())
    }
}

impl ObstacleShape {
    /// Length along x from the start (infinite for a step, which holds its height after),
    /// and the peak height's magnitude, m.
    pub fn extent_and_peak_m(&self) -> (f64, f64) {
        match *self {
            Self::HalfSine { length_m, height_m } => (length_m, height_m.abs()),
            Self::SpeedHump {
                ramp_length_m,
                plateau_length_m,
                height_m,
            } => (2.0 * ramp_length_m + plateau_length_m, height_m.abs()),
            Self::Pothole {
                length_m, depth_m, ..
            } => (length_m, depth_m.abs()),
            Self::Step { height_m, .. } => (f64::INFINITY, height_m.abs()),
            Self::Cleat {
                length_m, height_m, ..
            } => (length_m, height_m.abs()),
        }
    }
}

impl Obstacle {
    /// Height added at (x, y), m.
    pub fn height_m(&self, x: f64, y: f64) -> f64 {
        if let Some((a, b)) = self.y_range_m
            && (y < a || y > b)
        {
            return 0.0;
        }
        let s = x - self.start_m;
        match self.shape {
            ObstacleShape::HalfSine { length_m, height_m } => {
                if (0.0..=length_m).contains(&s) {
                    height_m * (std::f64::consts::PI * s / length_m).sin()
                } else {
                    0.0
                }
            }
            ObstacleShape::SpeedHump {
                ramp_length_m,
                plateau_length_m,
                height_m,
            } => {
                let down = 2.0 * ramp_length_m + plateau_length_m - s;
                height_m * ramp(s, ramp_length_m).min(ramp(down, ramp_length_m))
            }
            ObstacleShape::Pothole {
                length_m,
                depth_m,
                edge_length_m,
            } => -depth_m * ramp(s, edge_length_m).min(ramp(length_m - s, edge_length_m)),
            ObstacleShape::Step {
                height_m,
                transition_m,
            } => height_m * ramp(s, transition_m),
            ObstacleShape::Cleat {
                length_m,
                height_m,
                edge_length_m,
            } => height_m * ramp(s, edge_length_m).min(ramp(length_m - s, edge_length_m)),
        }
    }
}
