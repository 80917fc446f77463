//! Roads as queries: height, normal and friction at a point (x forward along the road,
//! y to the left, z up; ISO 8855). Pure computation, no rapier types.
//!
//! A road is a base surface (flat, sine, ISO 8608 random, CSV profile, or sections of
//! these along x) plus discrete obstacles added on top (half-sine bump, speed hump,
//! pothole, step, cleat). An ISO 8608 road is a 2-D random surface (every longitudinal
//! line has the class PSD, lines have the isotropic coherence); a measured CSV profile is
//! two wheel tracks, interpolated linearly across y between them and held constant
//! outside.

mod config;
mod crg;
mod iso8608;
mod obstacle;
pub mod tile_cache;

/// Largest magnitude of a road height a file may give, m: roads lie within a few
/// kilometres of sea level (the highest paved road is at about 5.8 km); a height of 1e6 m
/// is a unit or format mistake, not a road (CSV profiles, OpenCRG grids and reference
/// lines).
pub const MAX_ROAD_HEIGHT_M: f64 = 1e4;

/// Largest magnitude of a road's slope (a banking, a sine's steepest flank, a reference
/// line's grade), m/m: 1 is 45°, beyond any road.
pub const MAX_ROAD_SLOPE: f64 = 1.0;

/// Largest height a stack of overlapping obstacles may reach together, m (as one obstacle).
pub const MAX_OBSTACLE_HEIGHT_M: f64 = 0.5;

pub use config::{RoadError, load_csv_profile, load_road, parse_road};
pub use crg::{CrgModifiers, CrgRoad};
pub use iso8608::{Iso8608Class, Iso8608Surface, bessel_k1, isotropic_coherence};
pub use obstacle::{Obstacle, ObstacleShape, Obstacles};

/// The points `origin + s_k·dir`, `s_k = (k0 + i)·ds_m` for `i = 0 … n − 1`, as (x, y), m:
/// the run of samples of [`Road::heights_along`].
pub(crate) fn points_along(
    origin: [f64; 2],
    dir: [f64; 2],
    k0: i64,
    ds_m: f64,
    n: usize,
) -> impl Iterator<Item = (f64, f64)> {
    (0..n).map(move |i| {
        let s = (k0 + i as i64) as f64 * ds_m;
        (origin[0] + s * dir[0], origin[1] + s * dir[1])
    })
}

/// A road surface.
pub trait Road: Send + Sync {
    /// Surface height at (x, y), m.
    fn height_m(&self, x_m: f64, y_m: f64) -> f64;

    /// Heights at `s_k = k·ds` along the line `origin + s·dir` (`dir` a unit horizontal
    /// vector), for `k = k0, k0 + 1, …`, one per element of `out`, m: the run of samples the
    /// enveloping contact reads. The default asks [`Road::height_m`] for each; a gridded
    /// surface walks its grid instead.
    fn heights_along(&self, origin: [f64; 2], dir: [f64; 2], k0: i64, ds_m: f64, out: &mut [f64]) {
        let n = out.len();
        for (z, (x, y)) in out.iter_mut().zip(points_along(origin, dir, k0, ds_m, n)) {
            *z = self.height_m(x, y);
        }
    }

    /// Tyre–road friction coefficient at (x, y) (scales the tyre's peak forces).
    fn friction(&self, _x_m: f64, _y_m: f64) -> f64 {
        1.0
    }

    /// Unit surface normal at (x, y), from central differences of the height over
    /// ±`NORMAL_STEP_M`.
    fn normal(&self, x_m: f64, y_m: f64) -> [f64; 3] {
        let h = NORMAL_STEP_M;
        let dzdx = (self.height_m(x_m + h, y_m) - self.height_m(x_m - h, y_m)) / (2.0 * h);
        let dzdy = (self.height_m(x_m, y_m + h) - self.height_m(x_m, y_m - h)) / (2.0 * h);
        let n = (1.0 + dzdx * dzdx + dzdy * dzdy).sqrt();
        [-dzdx / n, -dzdy / n, 1.0 / n]
    }
}

/// Half-step of the finite differences for the normal, m (about a tyre contact length
/// scale would smooth more; 1 cm keeps obstacle edges sharp).
pub const NORMAL_STEP_M: f64 = 0.01;

/// Base surface of a road.
#[derive(Debug, Clone)]
pub enum Surface {
    /// Flat at z = 0.
    Flat,
    /// Longitudinal sine `A sin(2π x/λ)`, the same on both tracks.
    Sine {
        /// Amplitude, m.
        amplitude_m: f64,
        /// Wavelength, m.
        wavelength_m: f64,
    },
    /// ISO 8608 random road, a 2-D isotropic surface.
    Iso8608(Box<Iso8608Surface>),
    /// Measured or generated profile, two tracks, linear interpolation.
    Profile(TrackProfile),
    /// Sections along x: each surface from its start to the next one's start.
    Sections(Vec<(f64, Surface)>),
    /// An OpenCRG road file (grid in road coordinates along its own reference line).
    Crg(std::sync::Arc<CrgRoad>),
}

/// A two-track profile sampled along x.
#[derive(Debug, Clone)]
pub struct TrackProfile {
    /// Stations, m, increasing.
    pub x_m: Vec<f64>,
    /// Left-track heights, m.
    pub z_left_m: Vec<f64>,
    /// Right-track heights, m.
    pub z_right_m: Vec<f64>,
    /// Lateral distance between the two tracks, m.
    pub track_width_m: f64,
}

impl TrackProfile {
    fn at(&self, x: f64, y: f64) -> f64 {
        let n = self.x_m.len();
        let i = self.x_m.partition_point(|&xi| xi <= x).clamp(1, n - 1);
        let t = ((x - self.x_m[i - 1]) / (self.x_m[i] - self.x_m[i - 1])).clamp(0.0, 1.0);
        let l = self.z_left_m[i - 1] + t * (self.z_left_m[i] - self.z_left_m[i - 1]);
        let r = self.z_right_m[i - 1] + t * (self.z_right_m[i] - self.z_right_m[i - 1]);
        across(l, r, y, self.track_width_m)
    }
}

/// Linear interpolation across y between a left track at +B/2 and a right one at −B/2,
/// constant outside.
#[inline]
pub fn across(z_left: f64, z_right: f64, y_m: f64, track_width_m: f64) -> f64 {
    let s = (y_m / track_width_m + 0.5).clamp(0.0, 1.0);
    z_right + s * (z_left - z_right)
}

impl Surface {
    fn height(&self, x: f64, y: f64) -> f64 {
        match self {
            Self::Flat => 0.0,
            Self::Sine {
                amplitude_m,
                wavelength_m,
            } => amplitude_m * (2.0 * std::f64::consts::PI * x / wavelength_m).sin(),
            Self::Iso8608(p) => p.height_m(x, y),
            Self::Profile(p) => p.at(x, y),
            Self::Sections(s) => {
                let i = s.partition_point(|(start, _)| *start <= x).max(1);
                s[i - 1].1.height(x, y)
            }
            Self::Crg(c) => c.height_m(x, y),
        }
    }

    fn heights_along(&self, origin: [f64; 2], dir: [f64; 2], k0: i64, ds: f64, out: &mut [f64]) {
        match self {
            Self::Flat => out.fill(0.0),
            Self::Iso8608(p) => p.heights_along(origin, dir, k0, ds, out),
            _ => {
                let n = out.len();
                for (z, (x, y)) in out.iter_mut().zip(points_along(origin, dir, k0, ds, n)) {
                    *z = self.height(x, y);
                }
            }
        }
    }
}

/// A complete road: a surface, obstacles on it, and a friction coefficient.
#[derive(Debug, Clone)]
pub struct RoadModel {
    /// Name for reports.
    pub name: String,
    /// Base surface.
    pub surface: Surface,
    /// Obstacles added to the surface height, indexed along the road.
    pub obstacles: Obstacles,
    /// Friction coefficient everywhere.
    pub friction: f64,
}

impl RoadModel {
    /// Start building, on another thread, the parts of a lazily synthesised surface that
    /// lie between `x_lo_m` and `x_hi_m` (where a run begins), so that they are ready
    /// when the vehicle first stands on them, the rest of the set-up running meanwhile.
    /// The surface is the same whoever builds it.
    pub fn prefetch(&self, x_lo_m: f64, x_hi_m: f64) {
        fn walk(s: &Surface, lo: f64, hi: f64) {
            match s {
                Surface::Iso8608(iso) => iso.prefetch(lo, hi),
                Surface::Sections(v) => {
                    for (i, (start, sub)) in v.iter().enumerate() {
                        let end = v.get(i + 1).map_or(f64::INFINITY, |n| n.0);
                        if *start < hi && end > lo {
                            walk(sub, lo.max(*start), hi.min(end));
                        }
                    }
                }
                _ => {}
            }
        }
        walk(&self.surface, x_lo_m, x_hi_m);
    }

    /// A flat road with friction 1.
    pub fn flat() -> Self {
        Self {
            name: "flat".into(),
            surface: Surface::Flat,
            obstacles: Obstacles::default(),
            friction: 1.0,
        }
    }

    /// Flat everywhere: a flat surface without obstacles (no ride input).
    pub fn is_flat(&self) -> bool {
        matches!(self.surface, Surface::Flat) && self.obstacles.is_empty()
    }
}

impl Road for RoadModel {
    fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        self.surface.height(x_m, y_m) + self.obstacles.height_m(x_m, y_m)
    }

    fn heights_along(&self, origin: [f64; 2], dir: [f64; 2], k0: i64, ds_m: f64, out: &mut [f64]) {
        self.surface.heights_along(origin, dir, k0, ds_m, out);
        if !self.obstacles.is_empty() {
            let n = out.len();
            for (z, (x, y)) in out.iter_mut().zip(points_along(origin, dir, k0, ds_m, n)) {
                *z += self.obstacles.height_m(x, y);
            }
        }
    }

    fn friction(&self, _x_m: f64, _y_m: f64) -> f64 {
        self.friction
    }
}

/// Sample the left and right wheel tracks (`±B/2`) over `[0, length]` every `dx`.
pub fn sample_tracks(
    road: &dyn Road,
    length_m: f64,
    track_width_m: f64,
    dx_m: f64,
) -> Vec<[f64; 3]> {
    let n = (length_m / dx_m).round() as usize;
    (0..=n)
        .map(|i| {
            let x = i as f64 * dx_m;
            [
                x,
                road.height_m(x, 0.5 * track_width_m),
                road.height_m(x, -0.5 * track_width_m),
            ]
        })
        .collect()
}
