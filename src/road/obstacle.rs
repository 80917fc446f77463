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

impl Obstacle {
    /// Length along x past `start_m` beyond which the obstacle adds nothing (a step: its
    /// transition, after which it adds its full height), m.
    fn extent_m(&self) -> f64 {
        let l = match self.shape {
            ObstacleShape::HalfSine { length_m, .. }
            | ObstacleShape::Pothole { length_m, .. }
            | ObstacleShape::Cleat { length_m, .. } => length_m,
            ObstacleShape::SpeedHump {
                ramp_length_m,
                plateau_length_m,
                ..
            } => 2.0 * ramp_length_m + plateau_length_m,
            ObstacleShape::Step { transition_m, .. } => transition_m,
        };
        l.max(0.0)
    }
}

/// The obstacles of a road, indexed along it: a height query visits only the obstacles
/// whose extent holds its station (a static centred interval tree, O(log n + hits)), and
/// the steps it has passed through prefix sums of their heights (one per lateral range),
/// instead of every obstacle of the road.
#[derive(Debug, Clone, Default)]
pub struct Obstacles {
    list: Vec<Obstacle>,
    /// `[start, start + extent]` of each obstacle, m.
    spans: Vec<(f64, f64)>,
    nodes: Vec<Node>,
    root: Option<u32>,
    /// Passed steps, per lateral range: the stations their transitions end and the
    /// running sum of their heights.
    held: Vec<Held>,
}

#[derive(Debug, Clone)]
struct Node {
    center: f64,
    /// Spans holding `center`, by start ascending and by end descending.
    by_start: Vec<u32>,
    by_end: Vec<u32>,
    left: Option<u32>,
    right: Option<u32>,
}

/// An obstacle's lateral extent (y from, y to), m; `None` = across the whole road.
type LateralRange = Option<(f64, f64)>;

#[derive(Debug, Clone)]
struct Held {
    y_range_m: Option<(f64, f64)>,
    ends_m: Vec<f64>,
    /// `sum[i]`: the heights of the first `i` steps by end.
    sum_m: Vec<f64>,
}

impl From<Vec<Obstacle>> for Obstacles {
    fn from(list: Vec<Obstacle>) -> Self {
        let spans: Vec<(f64, f64)> = list
            .iter()
            .map(|o| (o.start_m, o.start_m + o.extent_m()))
            .collect();
        let mut nodes = Vec::new();
        let root = build((0..list.len() as u32).collect(), &spans, &mut nodes);
        let mut held: Vec<Held> = Vec::new();
        let mut steps: Vec<(f64, LateralRange, f64)> = list
            .iter()
            .zip(&spans)
            .filter_map(|(o, s)| match o.shape {
                ObstacleShape::Step { height_m, .. } => Some((s.1, o.y_range_m, height_m)),
                _ => None,
            })
            .collect();
        steps.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (end, y, h) in steps {
            let key = |r: &Option<(f64, f64)>| r.map(|(a, b)| (a.to_bits(), b.to_bits()));
            let i = match held.iter().position(|g| key(&g.y_range_m) == key(&y)) {
                Some(i) => i,
                None => {
                    held.push(Held {
                        y_range_m: y,
                        ends_m: Vec::new(),
                        sum_m: vec![0.0],
                    });
                    held.len() - 1
                }
            };
            let g = &mut held[i];
            let last = *g.sum_m.last().unwrap_or(&0.0);
            g.ends_m.push(end);
            g.sum_m.push(last + h);
        }
        Self {
            list,
            spans,
            nodes,
            root,
            held,
        }
    }
}

/// Build the subtree of the spans `items`; its index in `nodes`.
fn build(items: Vec<u32>, spans: &[(f64, f64)], nodes: &mut Vec<Node>) -> Option<u32> {
    if items.is_empty() {
        return None;
    }
    let mut mids: Vec<f64> = items
        .iter()
        .map(|&i| 0.5 * (spans[i as usize].0 + spans[i as usize].1))
        .collect();
    let k = mids.len() / 2;
    let center = *mids.select_nth_unstable_by(k, f64::total_cmp).1;
    let (mut left, mut right, mut here) = (Vec::new(), Vec::new(), Vec::new());
    for i in items {
        let (a, b) = spans[i as usize];
        if b < center {
            left.push(i);
        } else if a > center {
            right.push(i);
        } else {
            here.push(i);
        }
    }
    let mut by_start = here.clone();
    by_start.sort_by(|&i, &j| spans[i as usize].0.total_cmp(&spans[j as usize].0));
    let mut by_end = here;
    by_end.sort_by(|&i, &j| spans[j as usize].1.total_cmp(&spans[i as usize].1));
    let left = build(left, spans, nodes);
    let right = build(right, spans, nodes);
    nodes.push(Node {
        center,
        by_start,
        by_end,
        left,
        right,
    });
    Some(nodes.len() as u32 - 1)
}

impl Obstacles {
    /// No obstacles.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// The obstacles, in the road file's order.
    pub fn as_slice(&self) -> &[Obstacle] {
        &self.list
    }

    /// Height all obstacles add at (x, y), m.
    pub fn height_m(&self, x: f64, y: f64) -> f64 {
        let mut z = 0.0;
        let mut node = self.root;
        while let Some(n) = node {
            let n = &self.nodes[n as usize];
            if x < n.center {
                for &i in &n.by_start {
                    if self.spans[i as usize].0 > x {
                        break;
                    }
                    z += self.list[i as usize].height_m(x, y);
                }
                node = n.left;
            } else {
                for &i in &n.by_end {
                    if self.spans[i as usize].1 < x {
                        break;
                    }
                    z += self.list[i as usize].height_m(x, y);
                }
                node = n.right;
            }
        }
        for g in &self.held {
            if g.y_range_m.is_none_or(|(a, b)| (a..=b).contains(&y)) {
                z += g.sum_m[g.ends_m.partition_point(|&e| e < x)];
            }
        }
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index gives what summing every obstacle gives, at stations before, on, between
    /// and past obstacles of every shape, overlapping, nested and laterally limited ones.
    #[test]
    fn the_index_agrees_with_summing_every_obstacle() {
        let mut list = Vec::new();
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..400 {
            let start_m = 100.0 * next() - 10.0;
            let len = if i % 50 == 0 {
                40.0
            } else {
                2.0 * next() + 0.01
            };
            let h = 0.1 * next() - 0.05;
            let shape = match i % 5 {
                0 => ObstacleShape::HalfSine {
                    length_m: len,
                    height_m: h,
                },
                1 => ObstacleShape::SpeedHump {
                    ramp_length_m: 0.3 * len,
                    plateau_length_m: 0.4 * len,
                    height_m: h,
                },
                2 => ObstacleShape::Pothole {
                    length_m: len,
                    depth_m: h.abs(),
                    edge_length_m: 0.2 * len,
                },
                3 => ObstacleShape::Step {
                    height_m: h,
                    transition_m: 0.1 * len,
                },
                _ => ObstacleShape::Cleat {
                    length_m: len,
                    height_m: h,
                    edge_length_m: 0.1 * len,
                },
            };
            let y_range_m = match i % 3 {
                0 => None,
                1 => Some((-1.0, 0.2)),
                _ => Some((0.5 * next() - 0.5, 0.5 + next())),
            };
            list.push(Obstacle {
                start_m,
                y_range_m,
                shape,
            });
        }
        let index = Obstacles::from(list.clone());
        let mut xs: Vec<f64> = (0..3000).map(|k| -20.0 + 0.047 * k as f64).collect();
        for o in &list {
            xs.extend([o.start_m, o.start_m + o.extent_m()]);
        }
        for &x in &xs {
            for y in [-0.9, -0.3, 0.0, 0.4, 0.75, 1.2] {
                let all: f64 = list.iter().map(|o| o.height_m(x, y)).sum();
                let fast = index.height_m(x, y);
                assert!(
                    (all - fast).abs() <= 1e-12,
                    "x = {x}, y = {y}: every obstacle sums to {all}, the index gives {fast}"
                );
            }
        }
    }
}
