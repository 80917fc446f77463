//! Native reader and evaluator for OpenCRG 1.x road files (`*.crg`).
//!
//! OpenCRG describes a road surface as a regular grid of heights in road coordinates
//! (u along a reference line, v to the left of it) plus a reference line in the x-y
//! plane, an optional longitudinal slope (which integrates to a reference-line height)
//! and an optional banking. This module reads such a file without the C library and
//! evaluates `z(x, y)` the way the C library's `crgEvalxy2z` does for a data set loaded
//! by `crgLoaderReadFile` with the file's options (by default border modes "keep last
//! value" in u and v).
//!
//! **Placement.** By default ([`CrgModifiers::Library`]) the road is placed as
//! applications of the C library place it, which call `crgCheck` and
//! `crgDataSetModifiersApply` after loading: the library's default modifiers (NaNs keep
//! the last value; the start of the right edge, u and v fraction 0, moved to x = y = z = 0
//! with heading 0) or, if the file has a `$ROAD_CRG_MODS` block, that block alone (see
//! `crg_mods.rs` for every modifier and the order they apply in). So ASAM's
//! `handmade_straight.crg`, whose reference line runs along y = 0 with the road from
//! v = -1.5 to 1.5, lies between y = 0 and 3 m. [`CrgModifiers::None`] keeps the file's
//! own x-y-z frame.
//!
//! # Evaluation
//!
//! 1. **x, y → u, v** as `crgEvalxy2uv`: find the reference-line segment P1→P2 whose
//!    normal strip holds the point (walking with the C library's two dot-product rules),
//!    then `v` = signed distance to the line P1P2 (positive to the left) and
//!    `u = u₀ + (i−1)·Δu + Δu·ta/(ta+tb)` with the C library's mitred `ta`, `tb`.
//!    Before the first or after the last point, u and v come from the straight
//!    continuation of the line along its start/end heading.
//! 2. **u, v → z** as `crgEvaluv2z`: **bilinear interpolation** on the grid (uniform in
//!    u, the long sections' v positions in v; z is stored as f32 like the C library),
//!    plus the reference-line height (START_Z plus the Euler-integrated slope,
//!    interpolated linearly in u), plus `banking(u) · clamp(v, v_min, v_max)` (banking
//!    interpolated linearly in u). Outside the grid the last cross section / long
//!    section is kept (border mode 2), or zero (mode 1), plus the border offsets.
//!
//! **Search cost.** The start segment of the walk comes from a uniform grid of square
//! cells over the road's bounding box (cells of about the road's half width plus 2 m,
//! at most 2²⁰ of them). Each cell lists the runs of consecutive segments passing within
//! that margin; within a run, a few projection jumps (`i += ⌊t⌋` with `t` the position
//! along segment `i` in segment lengths) land on the right segment of a straight or
//! gently curved road, and the C walking rules then finish in one or two steps. So a
//! query costs O(1) (a few tens of ns) without any per-query state (a cached last
//! index would need `&mut self`). A point outside every cell (far from the road) falls
//! back to the C library's coarse scan (every 10th point), O(n).
//!
//! **NaN grid values** (`*` fields in ASCII, NaN bit patterns in binary) are first
//! treated by the modifiers' `grid_nan_mode` (by default: the value to the right, else
//! to the left, as the C library); any left (mode 0, no `grid_nan_mode`, no modifiers)
//! are replaced by the nearest valid value along v in the same cross section (on a tie,
//! the one to the right, i.e. lower v); a cross section without any valid value copies
//! the nearest cross section in u that has one. So for a point next to a NaN region
//! [`CrgRoad::height_m`] interpolates between valid values, and NaN never escapes from
//! it (the C library returns NaN where NaNs are left). [`CrgRoad::nan_count`] says how
//! many values the file had.
//!
//! # Supported
//!
//! * Header blocks `$CT`, `$ROAD_CRG`, `$ROAD_CRG_OPTS`, `$ROAD_CRG_MODS`,
//!   `$KD_Definition` (`$ROAD_CRG_MPRO` is skipped), and `$ROAD_CRG_FILE` references
//!   (the name may span lines; `$VAR` expands; a relative name is looked up next to the
//!   including file, then in the current directory as the format says; the including
//!   file's `$ROAD_CRG_OPTS` block replaces the referenced file's whole
//!   block, its `$ROAD_CRG` keys override single keys, `$ROAD_CRG_MODS` blocks combine
//!   as the C loader reads them), closed by any line starting with
//!   `$`, comment lines starting with `*`, inline comments after `!`; data after the
//!   `$$$$…` line.
//! * Data formats `#:LRFI` (ASCII, 10 characters per value, 8 per line), `#:LDFI`
//!   (ASCII, 20 characters, 4 per line), `#:KRBI` (big-endian f32) and `#:KDBI`
//!   (big-endian f64), rows wrapped over several lines in ASCII; `**unused**` reads 0,
//!   any other field containing `*` is NaN.
//! * Channels `D:reference line phi,rad`, `D:reference line slope,m/m`,
//!   `D:reference line banking,m/m`, `D:long section <k>,m` (equidistant from
//!   LONG_SECTION_V_RIGHT by LONG_SECTION_V_INCREMENT; without LONG_SECTION_V_RIGHT or
//!   _LEFT the first at v = 0, as the C library places them, where the MATLAB tools
//!   centre them on the reference line) or
//!   `D:long section at v = <pos>,m` (any order, sorted by v). `U:` lines are ignored.
//! * Reference line: straight along START_PHI, or integrated from phi (explicit Euler
//!   from START_X/Y, or, with END_X/END_Y, the C library's backward + blended forward
//!   pass that ends exactly there); reference-line z from slope likewise (with END_Z the
//!   C blend). The phi and slope values of row 0 are ignored, as in the C library.
//! * Options: `border_mode_u/v` = 1 (zero) or 2 (keep, the default),
//!   `border_offset_u/v`, `refline_continuation = 0`; search, warning, log and check
//!   options are accepted and ignored (they do not change heights).
//!
//! # Not supported (load error naming the key or block)
//!
//! * Border modes 0 (none), 3 (repeat) and 4 (reflect), `border_smooth_ubeg/uend`,
//!   `refline_continuation = 1` (closed tracks: the search never wraps from the end of
//!   the reference line to its start).
//! * explicit `reference line x/y/u` channels; the long
//!   binary formats `LRBI`/`LDBI`.
//!
//! Deviations from the C library where it is buggy (as the MATLAB reference does):
//! the v range (banking clamp, borders) is that of the long sections; END_PHI defaults
//! to the last phi value; the phi-integrated line starts at START_X/Y; every `D:` line is
//! a column.

use std::path::{Path, PathBuf};

use crate::input::InputError;

#[path = "crg_mods.rs"]
mod mods;
pub use mods::CrgModifiers;

/// Interval and fraction on a uniform axis of `n ≥ 2` nodes from the fractional index
/// `f`, as the C library: before the start the first node (fraction 0), past the end the
/// last interval at fraction 1.
#[inline]
fn uniform_index(f: f64, n: usize) -> (usize, f64) {
    if f.is_nan() || f < 0.0 {
        return (0, 0.0);
    }
    let i = f as usize;
    if i >= n - 1 {
        (n - 2, 1.0)
    } else {
        (i, f - i as f64)
    }
}

/// Largest grid (cross sections × long sections) a file may hold.
pub const MAX_GRID_VALUES: usize = 200_000_000;

/// Largest file read, bytes (2·10⁸ LDFI values take 4 GB).
const MAX_FILE_BYTES: u64 = 4_200_000_000;

/// Most cells of the search grid.
const MAX_CELLS: f64 = (1u64 << 20) as f64;

/// Height outside the grid in u or v (`border_mode_u/v`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BorderMode {
    /// 1: zero (plus the border offset).
    Zero,
    /// 2: keep the last value (plus the border offset); the default.
    Keep,
}

/// A loaded OpenCRG road; see the module documentation.
pub struct CrgRoad {
    path: PathBuf,
    u_first: f64,
    u_inc: f64,
    nu: usize,
    /// Long-section positions, ascending (index 0 = rightmost).
    v: Vec<f64>,
    /// `(v0, dv)` when the long sections are numbered (equidistant).
    v_uniform: Option<(f64, f64)>,
    /// Heights, cross section by cross section: `z[iu * nv + iv]`, NaN-free.
    z: Vec<f32>,
    nan_count: usize,
    /// Reference-line points.
    px: Vec<f64>,
    py: Vec<f64>,
    first: [f64; 2],
    last: [f64; 2],
    phi_first: f64,
    phi_last: f64,
    cs_first: [f64; 2],
    cs_last: [f64; 2],
    /// Reference-line z per cross section, or the constant START_Z.
    ref_z: Profile,
    /// Banking per cross section, a constant, or none.
    bank: Option<Profile>,
    border_u: (BorderMode, f64),
    border_v: (BorderMode, f64),
    grid: SearchGrid,
    /// Heading per cross section as the C library's phi channel (index 0 = START_PHI;
    /// empty without a phi channel), for [`CrgRoad::heading_uv`].
    phi: Vec<f64>,
    /// The modifiers applied (key, value), empty with [`CrgModifiers::None`].
    modifiers: Vec<(&'static str, f64)>,
    fallback_z: f64,
}

#[derive(Debug, Clone)]
enum Profile {
    Const(f64),
    PerRow(Vec<f64>),
}

impl Profile {
    #[inline]
    fn at(&self, iu: usize, fu: f64) -> f64 {
        match self {
            Self::Const(c) => *c,
            Self::PerRow(p) => p[iu] + fu * (p[iu + 1] - p[iu]),
        }
    }
}

impl std::fmt::Debug for CrgRoad {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CrgRoad")
            .field("path", &self.path)
            .field("u", &(self.u_first, self.u_last(), self.u_inc))
            .field("nu", &self.nu)
            .field("nv", &self.v.len())
            .field("v", &(self.v[0], self.v[self.v.len() - 1]))
            .field("nan_count", &self.nan_count)
            .finish_non_exhaustive()
    }
}

impl CrgRoad {
    /// Read and prepare a CRG file, placed as applications of the C library place it
    /// ([`CrgModifiers::Library`]).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        Self::load_with(path, CrgModifiers::Library)
    }

    /// Read and prepare a CRG file with the modifiers chosen.
    pub fn load_with(path: &Path, modifiers: CrgModifiers) -> Result<Self, InputError> {
        let bytes = crate::input::read_bytes_limited(path, MAX_FILE_BYTES)?;
        Self::parse_with(&bytes, path, modifiers)
    }

    /// Parse the contents of a CRG file ([`CrgModifiers::Library`]); `path` names it in
    /// errors.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, InputError> {
        Self::parse_with(bytes, path, CrgModifiers::Library)
    }

    /// Parse the contents of a CRG file with the modifiers chosen.
    pub fn parse_with(
        bytes: &[u8],
        path: &Path,
        modifiers: CrgModifiers,
    ) -> Result<Self, InputError> {
        let e = Err_ { path };
        let mut h = parse_header(bytes, &e)?;
        let Some(include) = h.include.take() else {
            return build(bytes, h, &e, modifiers, path);
        };
        let (h, data, data_path) = resolve_includes(h, include, path, 0)?;
        build(&data, h, &Err_ { path: &data_path }, modifiers, path)
    }

    /// Surface height at world (x, y), m: x, y → u, v on the reference line, then
    /// [`Self::height_uv`]. Never NaN: NaN grid values were replaced by the nearest valid
    /// value along v at load time; a non-finite query gives the height at the start of
    /// the reference line.
    pub fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        if !(x_m.is_finite() && y_m.is_finite()) {
            return self.fallback_z;
        }
        let (u, v) = self.xy_to_uv(x_m, y_m);
        let z = self.height_uv(u, v);
        if z.is_finite() { z } else { self.fallback_z }
    }

    /// Height at road coordinates (u, v), m, as `crgEvaluv2z` without smoothing (after
    /// the modifiers chosen at load): bilinear in the grid, plus the reference-line z and `banking · v`
    /// (v clamped to the long sections), both linear in u. Outside the grid in u or v
    /// the border mode decides: keep the last cross section / long section and add the
    /// border offsets, or (zero) the offsets alone; NaN for a NaN coordinate.
    pub fn height_uv(&self, u: f64, v: f64) -> f64 {
        if u.is_nan() || v.is_nan() {
            return f64::NAN;
        }
        let nv = self.v.len();
        let mut offset = 0.0;
        let mut grid = true;
        let mut bank_on = true;
        // --- u: uniform.
        let in_u = u >= self.u_first && u <= self.u_last();
        if !in_u {
            offset += self.border_u.1;
            if self.border_u.0 == BorderMode::Zero {
                grid = false;
                bank_on = false;
            }
        }
        let (iu, fu) = uniform_index((u - self.u_first) / self.u_inc, self.nu);
        // --- v: uniform (numbered long sections) or by search.
        let (v_lo, v_hi) = (self.v[0], self.v[nv - 1]);
        let mut in_v = v >= v_lo && v <= v_hi;
        let (iv, fv) = match self.v_uniform {
            Some((v0, dv)) => {
                if !in_v {
                    offset += self.border_v.1;
                    if self.border_v.0 == BorderMode::Zero {
                        grid = false;
                    }
                }
                uniform_index((v - v0) / dv, nv)
            }
            None => {
                let mut vp = v;
                if !in_v {
                    // The C library's tolerance at the borders (1e-8 m) still counts as
                    // outside (the offset applies) but evaluates at the border.
                    if (vp - v_lo).abs() < 1e-8 {
                        vp = v_lo;
                    } else if (vp - v_hi).abs() < 1e-8 {
                        vp = v_hi;
                    } else if self.border_v.0 == BorderMode::Zero {
                        grid = false;
                    }
                    offset += self.border_v.1;
                }
                self.v_index(vp)
            }
        };
        let mut z = 0.0;
        if grid {
            let at = |i: usize, k: usize| f64::from(self.z[i * nv + k]);
            let z00 = at(iu, iv);
            let z10 = at(iu + 1, iv) - z00;
            let z01 = at(iu, iv + 1) - z00;
            let z11 = at(iu + 1, iv + 1) - z00 - z10 - z01;
            z = (z11 * fv + z10) * fu + z01 * fv + z00;
        }
        let fu = fu.clamp(0.0, 1.0);
        z += self.ref_z.at(iu, fu);
        if bank_on && let Some(b) = &self.bank {
            z += b.at(iu, fu) * v.clamp(v_lo, v_hi);
        }
        if !in_u {
            in_v = true; // the u border decides, as in the C library
            if self.border_u.0 == BorderMode::Zero {
                return offset;
            }
            z += offset;
        }
        if !in_v {
            if self.border_v.0 == BorderMode::Zero {
                return offset;
            }
            z += offset;
        }
        z
    }

    /// Interval of `v` among the (non-uniform) long-section positions and the fraction in
    /// it, clamped to [0, 1] (binary search, as the C library's).
    fn v_index(&self, v: f64) -> (usize, f64) {
        let nv = self.v.len();
        let i = self.v.partition_point(|&p| p <= v).clamp(1, nv - 1) - 1;
        let f = (v - self.v[i]) / (self.v[i + 1] - self.v[i]);
        (i, f.clamp(0.0, 1.0))
    }

    /// World (x, y) of road coordinates (u, v), as `crgEvaluv2xy`: on the reference-line
    /// segment, between the mitred normals at its ends; before the start and after the
    /// end, the straight continuation along the start/end heading.
    pub fn uv_to_xy(&self, u: f64, v: f64) -> (f64, f64) {
        let n = self.px.len();
        let frac0 = (u - self.u_first) / self.u_inc;
        let index = if frac0 < 0.0 {
            0
        } else {
            (frac0 as usize).min(n - 2)
        };
        let frac = frac0 - index as f64;
        if frac < 0.0 {
            let du = frac * self.u_inc;
            let [c, s] = self.cs_first;
            return (
                self.first[0] + du * c - v * s,
                self.first[1] + du * s + v * c,
            );
        }
        if frac > 1.0 {
            let du = (frac - 1.0) * self.u_inc;
            let [c, s] = self.cs_last;
            return (self.last[0] + du * c - v * s, self.last[1] + du * s + v * c);
        }
        let p = |i: usize| [self.px[i], self.py[i]];
        let normal = |a: [f64; 2], b: [f64; 2]| {
            let n = [-(b[1] - a[1]), b[0] - a[0]];
            let l = n[0].hypot(n[1]);
            if l < 1e-10 { n } else { [n[0] / l, n[1] / l] }
        };
        let (p1, p2) = (p(index), p(index + 1));
        let n12 = normal(p1, p2);
        let mitre = |m: [f64; 2]| {
            let d = m[0] * n12[0] + m[1] * n12[1];
            if d.abs() > 1e-10 {
                [m[0] / d, m[1] / d]
            } else {
                m
            }
        };
        let n1 = mitre(if index > 0 {
            normal(p(index - 1), p2)
        } else {
            n12
        });
        let n2 = mitre(if index < n - 2 {
            normal(p1, p(index + 2))
        } else {
            n12
        });
        let a = [p1[0] + v * n1[0], p1[1] + v * n1[1]];
        let b = [p2[0] + v * n2[0], p2[1] + v * n2[1]];
        (a[0] + frac * (b[0] - a[0]), a[1] + frac * (b[1] - a[1]))
    }

    /// Road coordinates (u, v) of world (x, y), as `crgEvalxy2uv` (see the module doc
    /// for the search).
    pub fn xy_to_uv(&self, x: f64, y: f64) -> (f64, f64) {
        self.uv_at(x, y, self.locate(x, y))
    }

    /// The reference-line segment (its end index) that (x, y) belongs to.
    fn locate(&self, x: f64, y: f64) -> usize {
        let runs = self.grid.runs(x, y);
        if runs.is_empty() {
            self.walk(x, y, self.coarse_start(x, y))
        } else if runs.len() == 1 {
            self.walk(x, y, self.jump(x, y, runs[0]) + 1)
        } else {
            let mut best = (f64::INFINITY, 1);
            for &r in runs {
                let i_m = self.walk(x, y, self.jump(x, y, r) + 1);
                let d = self.segment_dist2(x, y, i_m);
                if d < best.0 {
                    best = (d, i_m);
                }
            }
            best.1
        }
    }

    /// C coarse scan: the closest of every 10th point and the last one (at least 1).
    fn coarse_start(&self, x: f64, y: f64) -> usize {
        let n = self.px.len();
        let d2 = |i: usize| (x - self.px[i]).powi(2) + (y - self.py[i]).powi(2);
        let mut best = (d2(0), 0);
        let mut i = 0;
        loop {
            let d = d2(i);
            if d < best.0 {
                best = (d, i);
            }
            if i + 10 < n {
                i += 10;
            } else if i < n - 1 {
                i = n - 1;
            } else {
                break;
            }
        }
        best.1.max(1)
    }

    /// Segment (start index) of run `[a, b)` the point projects onto, by jumps.
    fn jump(&self, x: f64, y: f64, [a, b]: [u32; 2]) -> usize {
        let (a, b) = (a as usize, b as usize - 1);
        let mut i = (a + b) / 2;
        for _ in 0..12 {
            let dx = self.px[i + 1] - self.px[i];
            let dy = self.py[i + 1] - self.py[i];
            let t = ((x - self.px[i]) * dx + (y - self.py[i]) * dy) / (dx * dx + dy * dy);
            if !t.is_finite() || (0.0..1.0).contains(&t) {
                break;
            }
            let j = (i as f64 + t.floor()).clamp(a as f64, b as f64) as usize;
            if j == i {
                break;
            }
            i = j;
        }
        i
    }

    /// The C library's two walking loops from P2 index `i_m` (≥ 1); returns the final one.
    fn walk(&self, x: f64, y: f64, mut i_m: usize) -> usize {
        let n = self.px.len();
        let (px, py) = (&self.px, &self.py);
        i_m = i_m.clamp(1, n - 1);
        loop {
            let ip1 = (i_m + 1).min(n - 1);
            let d =
                (x - px[i_m]) * (px[ip1] - px[i_m - 1]) + (y - py[i_m]) * (py[ip1] - py[i_m - 1]);
            if d > 0.0 && i_m < n - 1 {
                i_m += 1;
            } else {
                break;
            }
        }
        loop {
            let i0 = i_m.saturating_sub(2);
            let d = (x - px[i_m - 1]) * (px[i_m] - px[i0]) + (y - py[i_m - 1]) * (py[i_m] - py[i0]);
            if d < 0.0 && i_m > 1 {
                i_m -= 1;
            } else {
                break;
            }
        }
        i_m
    }

    fn segment_dist2(&self, x: f64, y: f64, i_m: usize) -> f64 {
        let (x1, y1, x2, y2) = (
            self.px[i_m - 1],
            self.py[i_m - 1],
            self.px[i_m],
            self.py[i_m],
        );
        let (dx, dy) = (x2 - x1, y2 - y1);
        let t = (((x - x1) * dx + (y - y1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        let t = if t.is_nan() { 0.0 } else { t };
        (x - x1 - t * dx).powi(2) + (y - y1 - t * dy).powi(2)
    }

    /// u, v for the segment ending at `i_m`, as the end of `crgEvalxy2uv`.
    fn uv_at(&self, x: f64, y: f64, i_m: usize) -> (f64, f64) {
        let n = self.px.len();
        let (px, py) = (&self.px, &self.py);
        let i0 = i_m.saturating_sub(2);
        let (x0, y0) = (px[i0], py[i0]);
        let (x1, y1) = (px[i_m - 1], py[i_m - 1]);
        let (x2, y2) = (px[i_m], py[i_m]);
        let i3 = (i_m + 1).min(n - 1);
        let (x3, y3) = (px[i3], py[i3]);
        let (xxx1, yyy1) = (x - x1, y - y1);
        let (x2x0, y2y0) = (x2 - x0, y2 - y0);
        let (x2x1, y2y1) = (x2 - x1, y2 - y1);
        let (x3x1, y3y1) = (x3 - x1, y3 - y1);
        let mut v = (x2x1 * yyy1 - y2y1 * xxx1) / (x2x1 * x2x1 + y2y1 * y2y1).sqrt();
        let d_prod = xxx1 * x2x0 + yyy1 * y2y0;
        let ta = d_prod / (x2x0 * x2x1 + y2y0 * y2y1);
        let tb = (x3x1 * (x2 - x) + y3y1 * (y2 - y)) / (x3x1 * x2x1 + y3y1 * y2y1);
        let du = ta / (ta + tb) * self.u_inc;
        let mut u = (i_m - 1) as f64 * self.u_inc + du + self.u_first;
        if u < self.u_first {
            let (dx, dy) = (x - self.first[0], y - self.first[1]);
            let [c, s] = self.cs_first;
            u = self.u_first + dx * c + dy * s;
            v = dy * c - dx * s;
        } else if u > self.u_last() {
            let (dx, dy) = (x - self.last[0], y - self.last[1]);
            let [c, s] = self.cs_last;
            u = self.u_last() + dx * c + dy * s;
            v = dy * c - dx * s;
        }
        (u, v)
    }

    /// u of the first and last cross section, m.
    pub fn u_range(&self) -> (f64, f64) {
        (self.u_first, self.u_last())
    }

    fn u_last(&self) -> f64 {
        self.u_first + (self.nu - 1) as f64 * self.u_inc
    }

    /// v of the rightmost and leftmost long section, m.
    pub fn v_range(&self) -> (f64, f64) {
        (self.v[0], self.v[self.v.len() - 1])
    }

    /// Long-section positions, ascending, m.
    pub fn v_positions(&self) -> &[f64] {
        &self.v
    }

    /// Number of cross sections (grid rows along u).
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// u increment, m.
    pub fn u_increment(&self) -> f64 {
        self.u_inc
    }

    /// Reference-line points (x, y), m, one per cross section.
    pub fn reference_line(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.px.iter().copied().zip(self.py.iter().copied())
    }

    /// Heading at the start and at the end of the reference line, rad.
    pub fn heading_range(&self) -> (f64, f64) {
        (self.phi_first, self.phi_last)
    }

    /// Number of NaN grid values in the file (treated by the modifiers' `grid_nan_mode`
    /// or filled at load time).
    pub fn nan_count(&self) -> usize {
        self.nan_count
    }

    /// The modifiers applied (key in `$ROAD_CRG_MODS` spelling, value) after the C
    /// library's check completed them; empty with [`CrgModifiers::None`] or an empty
    /// `$ROAD_CRG_MODS` block.
    pub fn modifiers(&self) -> &[(&'static str, f64)] {
        &self.modifiers
    }

    /// Heading of the reference line at u, rad, as `crgEvaluv2pk` gives it: the phi of
    /// the cross section at or before u (not interpolated), START_PHI within 0.5 m of
    /// the start and END_PHI within 0.5 m of the end or without a phi channel.
    pub fn heading_uv(&self, u: f64) -> f64 {
        let frac = (u - self.u_first) / self.u_inc;
        let index = if frac < 0.0 || frac.is_nan() {
            0
        } else {
            (frac as usize).min(self.nu - 2)
        };
        let n_u = ((0.5 / self.u_inc) as usize).max(1);
        if n_u > index {
            self.phi_first
        } else if index + n_u >= self.phi.len() {
            self.phi_last
        } else {
            self.phi[index]
        }
    }

    /// Turn the road by `angle` about `center` (as the C library's `rotatePoint`), then
    /// shift it by `d` (x, y, z): `crgDataApplyTransformations`' last step.
    fn transform(&mut self, center: [f64; 2], angle: f64, d: [f64; 3]) {
        for p in &mut self.phi {
            *p += angle;
        }
        self.phi_first += angle;
        self.phi_last += angle;
        self.cs_first = [self.phi_first.cos(), self.phi_first.sin()];
        self.cs_last = [self.phi_last.cos(), self.phi_last.sin()];
        for p in [&mut self.first, &mut self.last] {
            mods::rotate_point(p, center, angle);
            *p = [p[0] + d[0], p[1] + d[1]];
        }
        for (x, y) in self.px.iter_mut().zip(self.py.iter_mut()) {
            let mut p = [*x, *y];
            mods::rotate_point(&mut p, center, angle);
            (*x, *y) = (p[0] + d[0], p[1] + d[1]);
        }
        match &mut self.ref_z {
            Profile::Const(c) => *c += d[2],
            Profile::PerRow(z) => z.iter_mut().for_each(|z| *z += d[2]),
        }
        let nv = self.v.len();
        let margin = self.v[0].abs().max(self.v[nv - 1].abs()) + 2.0;
        self.grid = SearchGrid::build(&self.px, &self.py, margin);
    }

    /// The file this road was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl super::Road for CrgRoad {
    fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        CrgRoad::height_m(self, x_m, y_m)
    }
}

// ---------------------------------------------------------------------------------------
// Search grid

/// Uniform cells over the road's bounding box; each lists runs `[a, b)` of consecutive
/// reference-line segments (segment i = point i → i+1) passing within the margin.
struct SearchGrid {
    x0: f64,
    y0: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// CSR offsets into `runs`, `nx * ny + 1` entries.
    offsets: Vec<u32>,
    runs: Vec<[u32; 2]>,
}

impl SearchGrid {
    fn build(px: &[f64], py: &[f64], margin: f64) -> Self {
        let min = |p: &[f64]| p.iter().copied().fold(f64::INFINITY, f64::min);
        let max = |p: &[f64]| p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (x0, y0) = (min(px) - margin, min(py) - margin);
        let (w, h) = (max(px) + margin - x0, max(py) + margin - y0);
        let cell = margin.max((w * h / MAX_CELLS).sqrt());
        let nx = (w / cell).ceil().max(1.0) as usize;
        let ny = (h / cell).ceil().max(1.0) as usize;
        let inv_cell = 1.0 / cell;
        let cells = nx * ny;
        let cell_of = |x: f64, y: f64| {
            (
                (((x - x0) * inv_cell) as usize).min(nx - 1),
                (((y - y0) * inv_cell) as usize).min(ny - 1),
            )
        };
        // Two passes: count runs per cell, then fill (a run continues while the previous
        // segment was in the same cell).
        let mut last = vec![u32::MAX; cells];
        let mut count = vec![0u32; cells + 1];
        let mut visit = |f: &mut dyn FnMut(usize, u32, bool)| {
            last.fill(u32::MAX);
            for i in 0..px.len() - 1 {
                let (ax, ay) =
                    cell_of(px[i].min(px[i + 1]) - margin, py[i].min(py[i + 1]) - margin);
                let (bx, by) =
                    cell_of(px[i].max(px[i + 1]) + margin, py[i].max(py[i + 1]) + margin);
                for cy in ay..=by {
                    for cx in ax..=bx {
                        let c = cy * nx + cx;
                        let seg = i as u32;
                        let cont = i > 0 && last[c] == seg - 1;
                        last[c] = seg;
                        f(c, seg, cont);
                    }
                }
            }
        };
        visit(&mut |c, _, cont| {
            if !cont {
                count[c + 1] += 1;
            }
        });
        for c in 0..cells {
            count[c + 1] += count[c];
        }
        let offsets = count;
        let mut runs = vec![[0u32; 2]; offsets[cells] as usize];
        let mut fill: Vec<u32> = offsets[..cells].to_vec();
        visit(&mut |c, seg, cont| {
            if cont {
                runs[fill[c] as usize - 1][1] = seg + 1;
            } else {
                runs[fill[c] as usize] = [seg, seg + 1];
                fill[c] += 1;
            }
        });
        Self {
            x0,
            y0,
            inv_cell,
            nx,
            ny,
            offsets,
            runs,
        }
    }

    #[inline]
    fn runs(&self, x: f64, y: f64) -> &[[u32; 2]] {
        let fx = (x - self.x0) * self.inv_cell;
        let fy = (y - self.y0) * self.inv_cell;
        let inside = (0.0..self.nx as f64).contains(&fx) && (0.0..self.ny as f64).contains(&fy);
        if !inside {
            return &[];
        }
        let c = fy as usize * self.nx + fx as usize;
        &self.runs[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
}

// ---------------------------------------------------------------------------------------
// Errors

/// Builds the file's errors.
struct Err_<'a> {
    path: &'a Path,
}

impl Err_<'_> {
    fn parse(&self, message: String) -> InputError {
        InputError::Parse {
            path: self.path.to_path_buf(),
            message,
        }
    }
    fn invalid(&self, key: String, value: impl std::fmt::Display, reason: &str) -> InputError {
        InputError::Invalid {
            path: self.path.to_path_buf(),
            key,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Header

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    None,
    Ct,
    Road,
    Opts,
    Mods,
    Kd,
    Skip,
    File,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Lrfi,
    Ldfi,
    Krbi,
    Kdbi,
}

impl Format {
    fn width(self) -> usize {
        match self {
            Self::Lrfi => 10,
            Self::Ldfi => 20,
            Self::Krbi => 4,
            Self::Kdbi => 8,
        }
    }
    fn ascii(self) -> bool {
        matches!(self, Self::Lrfi | Self::Ldfi)
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Channel {
    Phi,
    Slope,
    Bank,
    LongAt(f64),
    LongNo(usize),
}

/// A value with the header line it came from.
#[derive(Debug, Clone, Copy)]
struct At {
    value: f64,
    line: usize,
}

const ROAD_KEYS: &[&str] = &[
    "REFERENCE_LINE_START_U",
    "REFERENCE_LINE_END_U",
    "REFERENCE_LINE_INCREMENT",
    "REFERENCE_LINE_START_X",
    "REFERENCE_LINE_START_Y",
    "REFERENCE_LINE_END_X",
    "REFERENCE_LINE_END_Y",
    "REFERENCE_LINE_START_PHI",
    "REFERENCE_LINE_END_PHI",
    "REFERENCE_LINE_START_Z",
    "REFERENCE_LINE_END_Z",
    "REFERENCE_LINE_START_S",
    "REFERENCE_LINE_END_S",
    "REFERENCE_LINE_START_B",
    "REFERENCE_LINE_END_B",
    "LONG_SECTION_V_RIGHT",
    "LONG_SECTION_V_LEFT",
    "LONG_SECTION_V_INCREMENT",
    // Informative only (map offsets, WGS84 positions).
    "REFERENCE_LINE_OFFSET_X",
    "REFERENCE_LINE_OFFSET_Y",
    "REFERENCE_LINE_OFFSET_Z",
    "REFERENCE_LINE_OFFSET_PHI",
    "REFERENCE_LINE_START_LON",
    "REFERENCE_LINE_START_LAT",
    "REFERENCE_LINE_START_ALT",
    "REFERENCE_LINE_END_LON",
    "REFERENCE_LINE_END_LAT",
    "REFERENCE_LINE_END_ALT",
];

/// Options that do not change heights (search hints, messages, consistency checks).
const IGNORED_OPTS: &[&str] = &[
    "REFLINE_SEARCH_FAR",
    "REFLINE_SEARCH_CLOSE",
    "REFLINE_SEARCH_U",
    "REFLINE_SEARCH_UFRAC",
    "WARN_MSGS",
    "WARN_CURV_LOCAL",
    "WARN_CURV_GLOBAL",
    "LOG_MSGS",
    "LOG_EVAL",
    "LOG_EVAL_FREQ",
    "LOG_HIST",
    "LOG_HIST_FREQ",
    "LOG_STAT",
    "LOG_STAT_FREQ",
    "CHECK_EPS",
    "CHECK_INC",
    "CHECK_TOL",
];

struct Header {
    road: std::collections::HashMap<&'static str, At>,
    format: Format,
    /// Channels in column order, with their `D:` line.
    channels: Vec<(Channel, usize)>,
    border_u: (BorderMode, f64),
    border_v: (BorderMode, f64),
    /// `$ROAD_CRG_MODS` blocks (with those of referenced files after resolving).
    mods: mods::FileMods,
    /// The file named by a `$ROAD_CRG_FILE` block (its lines joined) and the block's line.
    include: Option<(String, usize)>,
    /// Whether the file has a `$ROAD_CRG_OPTS` block (an including file's block replaces
    /// the included file's whole block).
    has_opts: bool,
    /// Byte offset and line number where the data start.
    data_start: usize,
    data_line: usize,
}

impl Header {
    fn get(&self, k: &str) -> Option<f64> {
        self.road.get(k).map(|a| a.value)
    }
}

/// Next line from `pos`: (text without terminator, position after one `\n`, `\r\n` or
/// `\r`).
fn next_line(buf: &[u8], pos: usize) -> Option<(&[u8], usize)> {
    if pos >= buf.len() {
        return None;
    }
    let rest = &buf[pos..];
    Some(match rest.iter().position(|&b| b == b'\n' || b == b'\r') {
        None => (rest, buf.len()),
        Some(i) => {
            let skip = if rest[i] == b'\r' && rest.get(i + 1) == Some(&b'\n') {
                2
            } else {
                1
            };
            (&rest[..i], pos + i + skip)
        }
    })
}

/// ISO-8859-1 to a string.
fn latin1(b: &[u8]) -> String {
    b.iter().map(|&c| c as char).collect()
}

fn strip_comment(s: &str) -> &str {
    s.split('!').next().unwrap_or("")
}

/// A header number: the whole text (Fortran `D` exponents allowed) must be a finite f64.
fn number(s: &str) -> Option<f64> {
    let t = s.trim().replace(['d', 'D'], "e");
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn parse_header(buf: &[u8], e: &Err_) -> Result<Header, InputError> {
    let mut h = Header {
        road: Default::default(),
        format: Format::Krbi,
        channels: Vec::new(),
        border_u: (BorderMode::Keep, 0.0),
        border_v: (BorderMode::Keep, 0.0),
        mods: mods::FileMods::default(),
        include: None,
        has_opts: false,
        data_start: 0,
        data_line: 0,
    };
    let mut section = Section::None;
    let mut pos = 0;
    let mut line_no = 0;
    loop {
        let Some((raw, next)) = next_line(buf, pos) else {
            if h.include.is_some() {
                // An including file may end after its header blocks.
                return Ok(h);
            }
            return Err(e.parse(format!(
                "no data section: the header ends at line {line_no} without the `$$$$…` line \
                 that starts the data"
            )));
        };
        line_no += 1;
        pos = next;
        let line = latin1(raw);
        let t = line.trim();
        let at = |m: String| e.parse(format!("line {line_no}: {m}"));
        if section == Section::Ct && !line.starts_with('$') {
            continue;
        }
        // In a $ROAD_CRG_FILE block only a `$` in the first column ends the block, as the C
        // library reads it (`tagIsEndOfSection`): an indented `$NAME/…` is a file name that
        // starts with an environment variable (replaced by its value, see `include_path`).
        if section == Section::File && !line.starts_with('$') && t.starts_with('$') {
            if let Some((name, _)) = &mut h.include {
                name.push_str(strip_comment(t).trim());
            }
            continue;
        }
        if let Some(tag) = t.strip_prefix('$') {
            if tag.starts_with("$$$") {
                h.data_start = pos;
                h.data_line = line_no + 1;
                break;
            }
            let tag = strip_comment(tag).trim();
            section = if tag.is_empty() || tag.chars().all(|c| "*-=#~".contains(c)) {
                Section::None
            } else {
                match tag.to_ascii_uppercase().as_str() {
                    "CT" => Section::Ct,
                    "ROAD_CRG" => Section::Road,
                    "ROAD_CRG_OPTS" => {
                        h.has_opts = true;
                        Section::Opts
                    }
                    "ROAD_CRG_MODS" => {
                        h.mods.start_block();
                        Section::Mods
                    }
                    "ROAD_CRG_MPRO" => Section::Skip,
                    "KD_DEFINITION" => Section::Kd,
                    "ROAD_CRG_FILE" => {
                        if h.include.is_some() {
                            return Err(e.invalid(
                                format!("line {line_no}"),
                                "$ROAD_CRG_FILE",
                                "a second file reference (a CRG file includes at most one)",
                            ));
                        }
                        h.include = Some((String::new(), line_no));
                        h.mods.mark_include();
                        Section::File
                    }
                    _ if section == Section::File => {
                        return Err(e.invalid(
                            format!("line {line_no} $ROAD_CRG_FILE"),
                            format!("${tag}"),
                            "a `$` in the first column ends the $ROAD_CRG_FILE block (the \
                             OpenCRG C library reads the line so, and is then left with no \
                             file name), so a file name cannot start with an environment \
                             variable there; indent the line by a space (` $NAME/file.crg`): \
                             the variable is then replaced by its value from the environment, \
                             as the library does",
                        ));
                    }
                    _ => {
                        return Err(e.invalid(
                            format!("line {line_no}"),
                            format!("${tag}"),
                            "unknown block (expected $CT, $ROAD_CRG, $ROAD_CRG_OPTS, \
                             $ROAD_CRG_MODS, $ROAD_CRG_MPRO, $ROAD_CRG_FILE, $KD_Definition, \
                             or a `$` line closing a block)",
                        ));
                    }
                }
            };
            continue;
        }
        if t.is_empty() || t.starts_with('*') || section == Section::Skip {
            continue;
        }
        let key_value = || -> Result<(String, String), InputError> {
            let body = strip_comment(t);
            let (k, v) = body
                .split_once('=')
                .ok_or_else(|| at(format!("expected `KEY = value`, got `{t}`")))?;
            Ok((k.trim().to_ascii_uppercase(), v.trim().to_string()))
        };
        let num = |k: &str, v: &str| {
            number(v).ok_or_else(|| {
                e.invalid(
                    format!("line {line_no} `{k}`"),
                    format!("\"{v}\""),
                    "not a finite number",
                )
            })
        };
        match section {
            Section::None => {
                return Err(at(format!(
                    "`{t}` outside any block (a block starts with a `$` keyword line)"
                )));
            }
            Section::Ct | Section::Skip => {}
            Section::File => {
                // The name may be split over several lines; blanks, `*` and `!` end it.
                if let Some((name, _)) = &mut h.include {
                    name.push_str(strip_comment(t).trim());
                }
            }
            Section::Road => {
                let (k, v) = key_value()?;
                let Some(&key) = ROAD_KEYS.iter().find(|&&r| r == k) else {
                    return Err(e.invalid(
                        format!("line {line_no} `{k}`"),
                        v,
                        "unknown $ROAD_CRG key",
                    ));
                };
                let value = num(&k, &v)?;
                h.road.insert(
                    key,
                    At {
                        value,
                        line: line_no,
                    },
                );
            }
            Section::Opts => {
                let (k, v) = key_value()?;
                let value = num(&k, &v)?;
                let key = || format!("line {line_no} `{k}`");
                let mode = |value: f64| match value {
                    x if (x - 1.0).abs() < 1e-9 => Ok(BorderMode::Zero),
                    x if (x - 2.0).abs() < 1e-9 => Ok(BorderMode::Keep),
                    x if [0.0, 3.0, 4.0].iter().any(|m| (x - m).abs() < 1e-9) => Err(e.invalid(
                        key(),
                        value,
                        "border modes 0 (none), 3 (repeat) and 4 (reflect) are not \
                             supported by this reader: use 1 (zero) or 2 (keep last value)",
                    )),
                    _ => Err(e.invalid(key(), value, "a border mode is 0, 1, 2, 3 or 4")),
                };
                match k.as_str() {
                    "BORDER_MODE_U" => h.border_u.0 = mode(value)?,
                    "BORDER_MODE_V" => h.border_v.0 = mode(value)?,
                    "BORDER_OFFSET_U" => h.border_u.1 = value,
                    "BORDER_OFFSET_V" => h.border_v.1 = value,
                    "REFLINE_CONTINUATION" if value.abs() < 1e-9 => {}
                    "REFLINE_CONTINUATION" | "BORDER_SMOOTH_UBEG" | "BORDER_SMOOTH_UEND" => {
                        return Err(e.invalid(
                            key(),
                            value,
                            "not supported by this reader (closed-track continuation and \
                             border smoothing are not implemented)",
                        ));
                    }
                    _ if IGNORED_OPTS.contains(&k.as_str()) => {}
                    _ => return Err(e.invalid(key(), v, "unknown $ROAD_CRG_OPTS key")),
                }
            }
            Section::Mods => {
                let (k, v) = key_value()?;
                h.mods
                    .push(mods::parse_entry(&k, &v, line_no, e.path)?, e.path)?;
            }
            Section::Kd => {
                if let Some(f) = t.strip_prefix("#:") {
                    let code: String = strip_comment(f).trim().to_ascii_uppercase();
                    h.format = match code.as_str() {
                        "LRFI" => Format::Lrfi,
                        "LDFI" => Format::Ldfi,
                        "KRBI" => Format::Krbi,
                        "KDBI" => Format::Kdbi,
                        _ => {
                            return Err(e.invalid(
                                format!("line {line_no} data format"),
                                format!("#:{code}"),
                                "supported formats are LRFI, LDFI (ASCII) and KRBI, KDBI \
                                 (binary)",
                            ));
                        }
                    };
                } else if t.starts_with("U:") || t.starts_with("u:") {
                    // Virtual channel for viewers; not a column.
                } else if let Some(d) = t.strip_prefix("D:").or_else(|| t.strip_prefix("d:")) {
                    h.channels.push((channel(d, line_no, e)?, line_no));
                } else {
                    return Err(at(format!(
                        "`{t}` in $KD_Definition (expected `#:format`, `U:…` or `D:…`)"
                    )));
                }
            }
        }
    }
    Ok(h)
}

/// Most nested `$ROAD_CRG_FILE` references.
const MAX_INCLUDE_DEPTH: usize = 8;

/// Follow the `$ROAD_CRG_FILE` reference of header `outer` (of the file `path`): load the
/// referenced file (itself possibly a reference, up to [`MAX_INCLUDE_DEPTH`]) and lay the
/// including file's blocks over its header: a `$ROAD_CRG_OPTS` or `$ROAD_CRG_MODS`
/// block replaces the referenced file's whole block (an empty one clears it, as the
/// format's own example says), `$ROAD_CRG` keys override single keys. Returns the header,
/// the bytes holding the data, and that file's path (which data errors name).
fn resolve_includes(
    outer: Header,
    (name, line): (String, usize),
    path: &Path,
    depth: usize,
) -> Result<(Header, Vec<u8>, PathBuf), InputError> {
    let e = Err_ { path };
    let at = format!("line {line} $ROAD_CRG_FILE");
    if !outer.channels.is_empty() || outer.data_start != 0 {
        return Err(e.invalid(
            at,
            name,
            "a file with a $ROAD_CRG_FILE reference holds header blocks only: its \
             $KD_Definition and data come from the referenced file",
        ));
    }
    if depth >= MAX_INCLUDE_DEPTH {
        return Err(e.invalid(
            at,
            name,
            &format!("more than {MAX_INCLUDE_DEPTH} nested file references (a cycle?)"),
        ));
    }
    let target =
        include_path(&name, path).map_err(|reason| e.invalid(at.clone(), &name, &reason))?;
    // A name through an environment variable is shown with what it expanded to.
    let shown = if name.contains('$') {
        format!("{name} (expanded: {})", target.display())
    } else {
        target.display().to_string()
    };
    let bytes = crate::input::read_bytes_limited(&target, MAX_FILE_BYTES)
        .map_err(|err| e.invalid(at.clone(), &shown, &err.to_string()))?;
    let mut inner = parse_header(&bytes, &Err_ { path: &target })?;
    let (mut h, data, data_path) = match inner.include.take() {
        Some(next) => resolve_includes(inner, next, &target, depth + 1)?,
        None => (inner, bytes, target),
    };
    if outer.has_opts {
        h.border_u = outer.border_u;
        h.border_v = outer.border_v;
    }
    h.mods = mods::FileMods::nest(outer.mods, h.mods);
    h.road.extend(outer.road);
    Ok((h, data, data_path))
}

/// The file a `$ROAD_CRG_FILE` block names: `$NAME` up to the next `/` is replaced by the
/// environment variable; a relative path is looked up next to the including file first,
/// then (as the format prescribes) in the current directory.
fn include_path(name: &str, including: &Path) -> Result<PathBuf, String> {
    if name.is_empty() {
        return Err("the block names no file".into());
    }
    let mut expanded = String::new();
    let mut rest = name;
    while let Some(i) = rest.find('$') {
        expanded.push_str(&rest[..i]);
        let var_end = rest[i + 1..].find('/').map_or(rest.len(), |j| i + 1 + j);
        let var = &rest[i + 1..var_end];
        let value =
            std::env::var(var).map_err(|_| format!("environment variable `{var}` is not set"))?;
        expanded.push_str(&value);
        rest = &rest[var_end..];
    }
    expanded.push_str(rest);
    let p = PathBuf::from(&expanded);
    if p.is_absolute() {
        return Ok(p);
    }
    // Found if anything is there: the one input reader then says what it is, if it is not
    // a regular file.
    let beside = including.parent().unwrap_or(Path::new("")).join(&p);
    if beside.exists() {
        return Ok(beside);
    }
    if p.exists() {
        return Ok(p);
    }
    Err(format!(
        "no such file next to the including file ({}) or in the current directory",
        beside.display()
    ))
}

/// One `D:` channel definition (text after `D:`).
fn channel(d: &str, line_no: usize, e: &Err_) -> Result<Channel, InputError> {
    let body = strip_comment(d);
    let (name, rest) = body.split_once(',').ok_or_else(|| {
        e.parse(format!(
            "line {line_no}: channel `D:{}` has no unit (expected `name,unit`)",
            body.trim()
        ))
    })?;
    let unit = rest
        .split(',')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    let name_l = name
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_ascii_lowercase();
    let key = format!("line {line_no} `D:{}`", name.trim());
    let (ch, want) = if let Some(r) = name_l.strip_prefix("long section at v") {
        let r = r.trim_start();
        let p = r.strip_prefix('=').and_then(number).ok_or_else(|| {
            e.invalid(
                key.clone(),
                format!("\"{}\"", name.trim()),
                "expected `long section at v = <number>`",
            )
        })?;
        (Channel::LongAt(p), "m")
    } else if let Some(r) = name_l.strip_prefix("long section") {
        let k = number(r)
            .filter(|k| *k >= 1.0 && k.fract().abs() < 1e-12 && *k < 1e9)
            .ok_or_else(|| {
                e.invalid(
                    key.clone(),
                    format!("\"{}\"", r.trim()),
                    "a long section number is an integer from 1",
                )
            })?;
        (Channel::LongNo(k as usize), "m")
    } else {
        match name_l.as_str() {
            "reference line phi" => (Channel::Phi, "rad"),
            "reference line slope" => (Channel::Slope, "m/m"),
            "reference line banking" => (Channel::Bank, "m/m"),
            "reference line x" | "reference line y" | "reference line u" => {
                return Err(e.invalid(
                    key,
                    name.trim(),
                    "explicit reference-line x/y/u channels are not supported by this \
                     reader (use a phi channel)",
                ));
            }
            _ => {
                return Err(e.invalid(
                    key,
                    name.trim(),
                    "unknown channel (expected reference line phi/slope/banking, \
                     long section <k>, or long section at v = <pos>)",
                ));
            }
        }
    };
    if unit != want {
        return Err(e.invalid(
            key,
            format!("\"{unit}\""),
            &format!("the unit of this channel must be `{want}` (no unit conversion)"),
        ));
    }
    Ok(ch)
}

// ---------------------------------------------------------------------------------------
// Data and preparation

/// Where each column goes.
#[derive(Clone, Copy)]
enum Target {
    Phi,
    Slope,
    Bank,
    Z(usize),
}

/// Build the road from the resolved header `h` and the data in `buf` (the file `e`
/// names); `top` is the file loaded, which modifier errors name.
fn build(
    buf: &[u8],
    h: Header,
    e: &Err_,
    modifiers: CrgModifiers,
    top: &Path,
) -> Result<CrgRoad, InputError> {
    // Checked before the data are read: a bad modifier is reported first.
    let mods = match modifiers {
        CrgModifiers::Library => Some(h.mods.resolve(top)?),
        CrgModifiers::None => None,
    };
    // --- channels
    let nch = h.channels.len();
    if nch == 0 {
        return Err(e.parse("$KD_Definition defines no `D:` channel".into()));
    }
    let mut longs: Vec<(f64, usize, usize)> = Vec::new(); // (key, column, line)
    let (mut numbered, mut explicit) = (false, false);
    let mut refs: [Option<usize>; 3] = [None; 3];
    for (col, &(ch, line)) in h.channels.iter().enumerate() {
        let slot = match ch {
            Channel::Phi => Some(0),
            Channel::Slope => Some(1),
            Channel::Bank => Some(2),
            Channel::LongAt(p) => {
                explicit = true;
                longs.push((p, col, line));
                None
            }
            Channel::LongNo(k) => {
                numbered = true;
                longs.push((k as f64, col, line));
                None
            }
        };
        if let Some(s) = slot {
            if refs[s].is_some() {
                return Err(e.parse(format!("line {line}: the channel is defined twice")));
            }
            refs[s] = Some(col);
        }
    }
    if numbered && explicit {
        return Err(e.parse(
            "$KD_Definition mixes `long section <k>` and `long section at v = …` channels".into(),
        ));
    }
    let nv = longs.len();
    if nv < 2 {
        return Err(e.parse(format!(
            "$KD_Definition defines {nv} long section(s); at least 2 are needed"
        )));
    }
    longs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut v: Vec<f64>;
    let mut v_uniform = None;
    if explicit {
        for w in longs.windows(2) {
            if w[1].0 - w[0].0 < 1e-6 {
                return Err(e.invalid(
                    format!("line {} `D:long section at v`", w[1].2),
                    w[1].0,
                    "two long sections closer than 1e-6 m (each v must appear once)",
                ));
            }
        }
        v = longs.iter().map(|l| l.0).collect();
    } else {
        for (i, l) in longs.iter().enumerate() {
            if (l.0 - (i + 1) as f64).abs() > 1e-9 {
                return Err(e.invalid(
                    format!("line {} `D:long section`", l.2),
                    l.0,
                    &format!("long sections must be numbered 1..{nv} without gaps or repeats"),
                ));
            }
        }
        let right = h.get("LONG_SECTION_V_RIGHT");
        let left = h.get("LONG_SECTION_V_LEFT");
        let inc = match (h.get("LONG_SECTION_V_INCREMENT"), right, left) {
            (Some(i), _, _) => i,
            (None, Some(r), Some(l)) => (l - r) / (nv - 1) as f64,
            _ => 0.01,
        };
        if inc.is_nan() || inc <= 0.0 {
            return Err(e.invalid("LONG_SECTION_V_INCREMENT".into(), inc, "must be positive"));
        }
        let v0 = match (right, left) {
            (Some(r), _) => r,
            (None, Some(l)) => l - (nv - 1) as f64 * inc,
            // As the C library (`prepareFromIndexDef`, whose centring line is commented
            // out): the first long section at v = 0. The MATLAB tools centre them.
            (None, None) => 0.0,
        };
        v = (0..nv).map(|i| v0 + i as f64 * inc).collect();
        v_uniform = Some((v0, inc));
    }
    let mut targets = vec![Target::Phi; nch];
    for (iv, l) in longs.iter().enumerate() {
        targets[l.1] = Target::Z(iv);
    }
    for (s, t) in [Target::Phi, Target::Slope, Target::Bank]
        .into_iter()
        .enumerate()
    {
        if let Some(c) = refs[s] {
            targets[c] = t;
        }
    }

    // --- u axis
    let u_first = h.get("REFERENCE_LINE_START_U").unwrap_or(0.0);
    let mut u_inc = h.get("REFERENCE_LINE_INCREMENT").unwrap_or(0.01);
    if u_inc.is_nan() || u_inc < 1e-6 {
        let line = h.road.get("REFERENCE_LINE_INCREMENT").map_or(0, |a| a.line);
        return Err(e.invalid(
            format!("line {line} `REFERENCE_LINE_INCREMENT`"),
            u_inc,
            "must be at least 1e-6 m",
        ));
    }
    let nu_header = h.road.get("REFERENCE_LINE_END_U").map(|end| {
        let n = ((end.value - u_first) / u_inc).round();
        (n, *end)
    });
    if let Some((n, end)) = nu_header
        && (n.is_nan() || n < 1.0 || (n + 1.0) * nv as f64 > MAX_GRID_VALUES as f64)
    {
        return Err(e.invalid(
            format!("line {} `REFERENCE_LINE_END_U`", end.line),
            end.value,
            &format!(
                "gives {} cross sections × {nv} long sections: need at least 2 cross \
                 sections and at most {MAX_GRID_VALUES} grid values",
                n + 1.0
            ),
        ));
    }

    // --- data
    let mut rows = Rows {
        nv,
        z: Vec::new(),
        phi: Vec::new(),
        slope: Vec::new(),
        bank: Vec::new(),
        nan: 0,
    };
    let nu = if h.format.ascii() {
        read_ascii(buf, &h, &targets, &mut rows, e)?
    } else {
        read_binary(
            buf,
            &h,
            &targets,
            nu_header.map(|x| x.0 as usize + 1),
            &mut rows,
            e,
        )?
    };
    if nu < 2 {
        return Err(e.parse(format!(
            "the data section holds {nu} cross section(s); at least 2 are needed"
        )));
    }
    if let Some((n, end)) = nu_header
        && n as usize + 1 != nu
    {
        return Err(e.invalid(
            format!("line {} `REFERENCE_LINE_END_U`", end.line),
            end.value,
            &format!(
                "gives {} cross sections from START_U and INCREMENT but the data hold {nu}",
                n + 1.0
            ),
        ));
    }

    // --- header values the modifiers may change
    let g = |k: &str| h.get(k);
    let has_phi = refs[0].is_some();
    let phi_first =
        g("REFERENCE_LINE_START_PHI").unwrap_or(if has_phi { rows.phi[1] } else { 0.0 });
    let mut phi_last =
        g("REFERENCE_LINE_END_PHI").unwrap_or(if has_phi { rows.phi[nu - 1] } else { phi_first });
    if has_phi {
        rows.phi[0] = phi_first; // as the C library's channel (the file's value is ignored)
    }
    let mut end_xy = g("REFERENCE_LINE_END_X").zip(g("REFERENCE_LINE_END_Y"));
    let mut z_end = g("REFERENCE_LINE_END_Z");
    let mut s_start = g("REFERENCE_LINE_START_S").unwrap_or(0.0);
    let mut b_start = g("REFERENCE_LINE_START_B").unwrap_or(0.0);
    let mut b_end = g("REFERENCE_LINE_END_B").unwrap_or(0.0);
    let mut c_v = mods::c_v_range(
        g("LONG_SECTION_V_RIGHT"),
        g("LONG_SECTION_V_LEFT"),
        explicit.then_some(&v[..]),
    );

    // --- modifiers: scales and NaN handling (before the line is integrated)
    if let Some(m) = &mods {
        let (mut xy_valid, mut z_valid) = (end_xy.is_some(), z_end.is_some());
        m.scale_and_fill(mods::Channels {
            z: &mut rows.z,
            nv,
            slope: &mut rows.slope,
            s_start: &mut s_start,
            bank: &mut rows.bank,
            b_start: &mut b_start,
            b_end: &mut b_end,
            u_inc: &mut u_inc,
            v: &mut v,
            v_uniform: &mut v_uniform,
            c_v: &mut c_v,
            phi: &mut rows.phi,
            phi_first,
            phi_last: &mut phi_last,
            end_xy: &mut xy_valid,
            end_z: &mut z_valid,
        });
        if !xy_valid {
            end_xy = None;
        }
        if !z_valid {
            z_end = None;
        }
    }

    // --- NaN filling (what the modifiers left)
    let nan_count = rows.nan;
    if rows.z.iter().any(|z| z.is_nan()) {
        fill_nans(&mut rows.z, nu, &v).map_err(|()| {
            e.parse("every grid value is NaN (`*` fields or NaN bit patterns)".into())
        })?;
    }

    // --- reference line
    let x0 = g("REFERENCE_LINE_START_X").unwrap_or(0.0);
    let y0 = g("REFERENCE_LINE_START_Y").unwrap_or(0.0);
    let mut px = vec![0.0; nu];
    let mut py = vec![0.0; nu];
    if !has_phi {
        let (c, s) = (phi_first.cos(), phi_first.sin());
        for i in 0..nu {
            px[i] = x0 + i as f64 * u_inc * c;
            py[i] = y0 + i as f64 * u_inc * s;
        }
    } else {
        let phi = &rows.phi;
        if let Some((xe, ye)) = end_xy {
            // Backward from the end, then forward blended towards it (the C library).
            px[nu - 1] = xe;
            py[nu - 1] = ye;
            for i in (1..nu).rev() {
                px[i - 1] = px[i] - u_inc * phi[i].cos();
                py[i - 1] = py[i] - u_inc * phi[i].sin();
            }
            px[0] = x0;
            py[0] = y0;
            for i in 0..nu - 1 {
                let f = (i + 1) as f64 / (nu - 1) as f64;
                px[i + 1] = (1.0 - f) * (px[i] + u_inc * phi[i + 1].cos()) + f * px[i + 1];
                py[i + 1] = (1.0 - f) * (py[i] + u_inc * phi[i + 1].sin()) + f * py[i + 1];
            }
        } else {
            px[0] = x0;
            py[0] = y0;
            for i in 0..nu - 1 {
                px[i + 1] = px[i] + u_inc * phi[i + 1].cos();
                py[i + 1] = py[i] + u_inc * phi[i + 1].sin();
            }
        }
    }
    let last = match (has_phi, end_xy) {
        (false, Some((xe, ye))) => [xe, ye],
        _ => [px[nu - 1], py[nu - 1]],
    };

    // --- reference-line z
    let z_start = g("REFERENCE_LINE_START_Z").unwrap_or(0.0);
    let ref_z = if refs[1].is_some() || s_start.abs() > 0.0 {
        let s = |i: usize| {
            if refs[1].is_some() {
                rows.slope[i]
            } else {
                s_start
            }
        };
        let mut z = vec![0.0; nu];
        if let Some(z_end) = z_end {
            z[nu - 1] = z_end;
            for i in (1..nu).rev() {
                z[i - 1] = z[i] - s(i) * u_inc;
            }
            z[0] = z_start;
            for i in 0..nu.saturating_sub(2) {
                let f = i as f64 / (nu - 1) as f64;
                z[i + 1] = (1.0 - f) * (z[i] + s(i + 1) * u_inc) + f * z[i + 1];
            }
        } else {
            z[0] = z_start;
            for i in 0..nu - 1 {
                z[i + 1] = z[i] + s(i + 1) * u_inc;
            }
        }
        Profile::PerRow(z)
    } else {
        Profile::Const(z_start)
    };
    let bank = if refs[2].is_some() {
        Some(Profile::PerRow(std::mem::take(&mut rows.bank)))
    } else if b_start.abs() > 0.0 || b_end.abs() > 0.0 {
        Some(Profile::Const(b_start))
    } else {
        None
    };

    check_value_ranges(e, &rows.z, &ref_z, bank.as_ref())?;
    let margin = v[0].abs().max(v[nv - 1].abs()) + 2.0;
    let grid = SearchGrid::build(&px, &py, margin);
    let mut road = CrgRoad {
        path: e.path.to_path_buf(),
        u_first,
        u_inc,
        nu,
        v,
        v_uniform,
        z: rows.z,
        nan_count,
        px,
        py,
        first: [x0, y0],
        last,
        phi_first,
        phi_last,
        cs_first: [phi_first.cos(), phi_first.sin()],
        cs_last: [phi_last.cos(), phi_last.sin()],
        ref_z,
        bank,
        border_u: h.border_u,
        border_v: h.border_v,
        grid,
        phi: if has_phi { rows.phi } else { Vec::new() },
        modifiers: mods.as_ref().map_or_else(Vec::new, |m| m.entries()),
        fallback_z: 0.0,
    };
    // --- modifiers: the road moved to its reference point or by its offsets
    if let Some(m) = &mods {
        m.place(&mut road, c_v);
    }
    let z0 = road.height_uv(u_first, 0.0);
    road.fallback_z = if z0.is_finite() { z0 } else { 0.0 };
    Ok(road)
}

/// Heights and banking in their physical ranges once decoded: grid values and the
/// reference line's heights within [`super::MAX_ROAD_HEIGHT_M`], banking within
/// [`super::MAX_ROAD_SLOPE`] (NaN grid values are missing data, handled elsewhere).
fn check_value_ranges(
    e: &Err_<'_>,
    z: &[f32],
    ref_z: &Profile,
    bank: Option<&Profile>,
) -> Result<(), InputError> {
    let values = |p: &Profile| match p {
        Profile::Const(c) => vec![*c],
        Profile::PerRow(v) => v.clone(),
    };
    if let Some(bad) = z
        .iter()
        .map(|&x| f64::from(x))
        .find(|x| x.is_finite() && x.abs() > super::MAX_ROAD_HEIGHT_M)
        .or_else(|| z.iter().map(|&x| f64::from(x)).find(|x| x.is_infinite()))
    {
        return Err(e.invalid(
            "grid value (long section height)".into(),
            bad,
            &format!(
                "a road height of magnitude at most {} m",
                super::MAX_ROAD_HEIGHT_M
            ),
        ));
    }
    if let Some(bad) = values(ref_z)
        .into_iter()
        .find(|x| x.is_infinite() || x.abs() > super::MAX_ROAD_HEIGHT_M)
    {
        return Err(e.invalid(
            "reference line z (start z and slope)".into(),
            bad,
            &format!(
                "a road height of magnitude at most {} m",
                super::MAX_ROAD_HEIGHT_M
            ),
        ));
    }
    if let Some(b) = bank
        && let Some(bad) = values(b)
            .into_iter()
            .find(|x| x.is_infinite() || x.abs() > super::MAX_ROAD_SLOPE)
    {
        return Err(e.invalid(
            "reference line banking".into(),
            bad,
            &format!(
                "a banking of magnitude at most {} m/m (45°)",
                super::MAX_ROAD_SLOPE
            ),
        ));
    }
    Ok(())
}

/// Decoded columns.
struct Rows {
    nv: usize,
    z: Vec<f32>,
    phi: Vec<f64>,
    slope: Vec<f64>,
    bank: Vec<f64>,
    nan: usize,
}

impl Rows {
    /// Make room for `nu` cross sections; an error beyond [`MAX_GRID_VALUES`].
    fn reserve(&mut self, nu: usize, targets: &[Target], e: &Err_) -> Result<(), InputError> {
        if nu.saturating_mul(self.nv) > MAX_GRID_VALUES {
            return Err(e.parse(format!(
                "{nu} cross sections × {} long sections exceed {MAX_GRID_VALUES} grid values",
                self.nv
            )));
        }
        self.z.resize(nu * self.nv, 0.0);
        for t in targets {
            match t {
                Target::Phi => self.phi.resize(nu, 0.0),
                Target::Slope => self.slope.resize(nu, 0.0),
                Target::Bank => self.bank.resize(nu, 0.0),
                Target::Z(_) => {}
            }
        }
        Ok(())
    }

    /// Store one value; `loc` describes where it is for errors.
    fn put(
        &mut self,
        row: usize,
        t: Target,
        x: f64,
        loc: &dyn Fn() -> String,
        e: &Err_,
    ) -> Result<(), InputError> {
        let name = match t {
            Target::Phi => "reference line phi",
            Target::Slope => "reference line slope",
            Target::Bank => "reference line banking",
            Target::Z(_) => "long section",
        };
        let ignored = row == 0 && matches!(t, Target::Phi | Target::Slope);
        if !(ignored || x.is_finite() || x.is_nan() && matches!(t, Target::Z(_))) {
            return Err(e.invalid(
                loc(),
                x,
                &format!(
                    "{name} of cross section {row} is not finite (NaN is allowed only in \
                     long sections)"
                ),
            ));
        }
        match t {
            Target::Phi => self.phi[row] = x,
            Target::Slope => self.slope[row] = x,
            Target::Bank => self.bank[row] = x,
            Target::Z(iv) => {
                let z = x as f32;
                if z.is_nan() {
                    self.nan += 1;
                } else if !z.is_finite() {
                    return Err(e.invalid(loc(), x, "a height must be finite (and fit an f32)"));
                }
                self.z[row * self.nv + iv] = z;
            }
        }
        Ok(())
    }
}

/// ASCII LRFI/LDFI: each record starts on a new line; 8 (or 4) fixed-width fields per
/// line. Returns the number of records.
fn read_ascii(
    buf: &[u8],
    h: &Header,
    targets: &[Target],
    rows: &mut Rows,
    e: &Err_,
) -> Result<usize, InputError> {
    let w = h.format.width();
    let per_line = 80 / w;
    let nch = targets.len();
    let lines_per_rec = nch.div_ceil(per_line);
    // Collect non-blank lines (line number, text).
    let mut lines: Vec<(usize, &[u8])> = Vec::new();
    let mut pos = h.data_start;
    let mut line_no = h.data_line;
    while let Some((l, next)) = next_line(buf, pos) {
        if l.iter().any(|b| !b.is_ascii_whitespace()) {
            lines.push((line_no, l));
        }
        pos = next;
        line_no += 1;
    }
    let nu = lines.len() / lines_per_rec;
    if !lines.len().is_multiple_of(lines_per_rec) {
        let (ln, _) = lines[lines.len() - 1];
        return Err(e.parse(format!(
            "line {ln}: truncated data: {} data lines are not a whole number of records of \
             {lines_per_rec} line(s) ({nch} channels, {per_line} values per line)",
            lines.len()
        )));
    }
    rows.reserve(nu, targets, e)?;
    for row in 0..nu {
        for k in 0..lines_per_rec {
            let (ln, l) = lines[row * lines_per_rec + k];
            let first = k * per_line;
            let count = per_line.min(nch - first);
            if l[(count * w).min(l.len())..]
                .iter()
                .any(|b| !b.is_ascii_whitespace())
            {
                return Err(e.parse(format!(
                    "line {ln}: more than {count} values of {w} characters (expected {nch} \
                     channels, {per_line} per line)"
                )));
            }
            for j in 0..count {
                let col = first + j;
                let a = (j * w).min(l.len());
                let b = ((j + 1) * w).min(l.len());
                let field = latin1(&l[a..b]);
                let loc = || format!("line {ln} column {} (value {})", a + 1, col + 1);
                let x = if field == "**unused**" {
                    0.0
                } else if field.contains('*') {
                    f64::NAN
                } else if field.trim().is_empty() {
                    return Err(e.parse(format!(
                        "line {ln}: value {} (columns {}..{}) is missing: the line is \
                         truncated or has too few fields",
                        col + 1,
                        j * w + 1,
                        (j + 1) * w
                    )));
                } else {
                    number(&field)
                        .ok_or_else(|| e.invalid(loc(), format!("\"{field}\""), "not a number"))?
                };
                rows.put(row, targets[col], x, &loc, e)?;
            }
        }
    }
    Ok(nu)
}

/// Binary KRBI/KDBI: records packed back to back; the block may be padded with NaNs.
fn read_binary(
    buf: &[u8],
    h: &Header,
    targets: &[Target],
    nu_header: Option<usize>,
    rows: &mut Rows,
    e: &Err_,
) -> Result<usize, InputError> {
    let w = h.format.width();
    let nch = targets.len();
    let rec = w * nch;
    let data = &buf[h.data_start.min(buf.len())..];
    let value = |off: usize| -> f64 {
        let b = &data[off..off + w];
        if w == 4 {
            f64::from(f32::from_be_bytes([b[0], b[1], b[2], b[3]]))
        } else {
            f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
        }
    };
    let available = data.len() / rec;
    let nu = match nu_header {
        Some(n) => {
            if n > available {
                return Err(e.parse(format!(
                    "byte {}: truncated data: REFERENCE_LINE_END_U gives {n} records of {rec} \
                     bytes ({} bytes) but only {} bytes follow the header",
                    h.data_start + data.len(),
                    n * rec,
                    data.len()
                )));
            }
            n
        }
        None => {
            // Drop trailing all-NaN records (padding).
            let mut n = available;
            while n > 0 && (0..nch).all(|c| value((n - 1) * rec + c * w).is_nan()) {
                n -= 1;
            }
            n
        }
    };
    rows.reserve(nu, targets, e)?;
    for row in 0..nu {
        for (c, &t) in targets.iter().enumerate() {
            let off = row * rec + c * w;
            let loc = || {
                format!(
                    "byte {} (cross section {row}, channel {})",
                    h.data_start + off,
                    c + 1
                )
            };
            rows.put(row, t, value(off), &loc, e)?;
        }
    }
    Ok(nu)
}

/// Replace NaNs by the nearest valid value along v in the same cross section (ties: the
/// lower v); cross sections without any valid value copy the nearest one in u.
fn fill_nans(z: &mut [f32], nu: usize, v: &[f64]) -> Result<(), ()> {
    let nv = v.len();
    let mut empty = vec![false; nu];
    let mut left = vec![usize::MAX; nv];
    for (r, row) in z.chunks_exact_mut(nv).enumerate() {
        if !row.iter().any(|x| x.is_nan()) {
            continue;
        }
        let mut prev = usize::MAX;
        for (i, x) in row.iter().enumerate() {
            if !x.is_nan() {
                prev = i;
            }
            left[i] = prev;
        }
        if prev == usize::MAX {
            empty[r] = true;
            continue;
        }
        let mut next = usize::MAX;
        for i in (0..nv).rev() {
            if !row[i].is_nan() {
                next = i;
                continue;
            }
            let l = left[i];
            let pick = match (l, next) {
                (usize::MAX, n) => n,
                (l, usize::MAX) => l,
                (l, n) => {
                    if v[n] - v[i] < v[i] - v[l] {
                        n
                    } else {
                        l
                    }
                }
            };
            row[i] = row[pick];
        }
    }
    if empty.iter().all(|&x| x) {
        return Err(());
    }
    if empty.iter().any(|&x| x) {
        let valid: Vec<usize> = (0..nu).filter(|&r| !empty[r]).collect();
        for r in (0..nu).filter(|&r| empty[r]) {
            let k = valid.partition_point(|&q| q < r);
            let src = match (k.checked_sub(1).map(|i| valid[i]), valid.get(k)) {
                (Some(a), Some(&b)) => {
                    if b - r < r - a {
                        b
                    } else {
                        a
                    }
                }
                (Some(a), None) => a,
                (None, Some(&b)) => b,
                (None, None) => unreachable!("some row is valid"),
            };
            let (s, d) = (src * nv, r * nv);
            z.copy_within(s..s + nv, d);
        }
    }
    Ok(())
}
