//! ISO 8608 random roads as a 2-D surface.
//!
//! Displacement PSD of every longitudinal line `G_d(n) = G_d(n0)·(n/n0)^(−w)`,
//! `n0 = 0.1` cycles/m, `w = 2`, with `G_d(n0)` the geometric mean of the class (A 16e-6 …
//! H 262144e-6 m³; ISO 8608:2016, Table 1 — the class *means*, not the class bounds that
//! several public tables print), inside the stated spatial band (default 0.01–10 cycles/m).
//!
//! Lateral structure: the isotropic surface with this PSD (Kamash & Robson 1978;
//! Bogsjö 2007) has, between two lines `d` apart, the coherence `ρ(n, d) = x·K1(x)`,
//! `x = 2π n d`. The surface is synthesised on a lattice of lines `Δy = 0.1 m` apart,
//! periodic across y with period `W` (default 4 m): at each spatial frequency the
//! lines' cross-spectral matrix `G_d(n)·ρ(n, d_jl)` (with `d_jl` the wrap-around distance)
//! is circulant, so it is diagonalised by a lateral DFT whose eigenvalues are the DFT of
//! `ρ` over the lattice; a tile of the surface is one inverse 2-D FFT of random-phase
//! amplitudes `sqrt(2·G_d(n)·Δn·λ_m/M)`. Every lattice line then has the class
//! PSD and every pair of lines closer than `W/2` the isotropic coherence (exact in
//! expectation; eigenvalues that the wrap-around makes slightly negative are clipped and
//! the rest rescaled to keep the line variance — `max_clipped_fraction` reports how much).
//!
//! Between lattice lines a linear blend alone would lose power where the lines are not
//! coherent (at a mid-line `(1 + ρ)/2` of it: −45 % at 10 cycles/m). So each gap carries an
//! independent fill line with PSD `G_d(n)·(1 − ρ(n, Δy))`, added with weight
//! `sqrt(2t(1−t))` at the fraction `t` across the gap: the blend's PSD
//! `(1−t)² + t² + 2t(1−t)ρ` plus the fill's `2t(1−t)(1−ρ)` is exactly `G_d(n)` on every
//! line, and the surface stays continuous. Along x the lattice is sampled every 1 cm and
//! interpolated linearly. A query is O(1): six samples.
//!
//! Along x the surface is built in tiles, lazily, where it is first queried, so that its
//! cost and memory do not grow with the road's length. A tile is a periodic realisation two
//! periods of the band's lowest frequency long (200 m at 0.01 cycles/m), drawn from its own
//! random stream (`seed`, tile index). Tiles overlap by half and are cross-faded with
//! `cos θ`/`sin θ` weights, `θ` from 0 to π/2 over the half: the variance is exactly the
//! tiles', and two points `τ` apart keep the tile's covariance times `cos(πτ/L)` (`L` the
//! tile length) while they share both tiles — the PSD smeared by ±1/(2L), 0.0025 cycles/m,
//! which moves the class PSD by under 1 % above 0.05 cycles/m (tested in
//! `tests/road_spectra.rs`). With a `length_m` the tiles repeat after it (rounded up to
//! whole half-tiles, at least two); without, never. The overlap-add of windowed random
//! tiles is the usual way to synthesise an unbounded stationary field in pieces; it is
//! written here because no crate synthesises 2-D road surfaces.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::{FftPlanner, num_complex::Complex};

/// Reference spatial frequency n0, cycles/m.
pub const N0_CYCLES_PER_M: f64 = 0.1;

/// ISO 8608 roughness class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
pub enum Iso8608Class {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl Iso8608Class {
    /// Geometric mean of the class, `G_d(n0)`, m³.
    pub fn gd_n0_m3(self) -> f64 {
        let k = self as i32;
        16e-6 * 4f64.powi(k)
    }

    /// Displacement PSD of the class at `n` cycles/m (w = 2), m³.
    pub fn psd_m3(self, n_cycles_per_m: f64) -> f64 {
        self.gd_n0_m3() * (n_cycles_per_m / N0_CYCLES_PER_M).powi(-2)
    }
}

/// Modified Bessel function of the second kind, order 1 (Abramowitz & Stegun 9.8.3,
/// 9.8.7, 9.8.8; |error| < 2.2e-7 relative). Written by hand: no maintained crate
/// offers K1 without pulling a large numerics stack.
pub fn bessel_k1(x: f64) -> f64 {
    if x <= 2.0 {
        let t = (x / 3.75).powi(2);
        let i1 = x
            * (0.5
                + t * (0.87890594
                    + t * (0.51498869
                        + t * (0.15084934
                            + t * (0.02658733 + t * (0.00301532 + t * 0.00032411))))));
        let y = x * x / 4.0;
        (x / 2.0).ln() * i1
            + (1.0 / x)
                * (1.0
                    + y * (0.15443144
                        + y * (-0.67278579
                            + y * (-0.18156897
                                + y * (-0.01919402 + y * (-0.00110404 + y * -0.00004686))))))
    } else {
        let y = 2.0 / x;
        (-x).exp() / x.sqrt()
            * (1.25331414
                + y * (0.23498619
                    + y * (-0.03655620
                        + y * (0.01504268
                            + y * (-0.00780353 + y * (0.00325614 + y * -0.00068245))))))
    }
}

/// Coherence of two lines `d` apart on an isotropic `w = 2` road at spatial frequency
/// `n`: `x·K1(x)`, `x = 2π n d` (1 at long wavelengths, 0 at short).
pub fn isotropic_coherence(n_cycles_per_m: f64, separation_m: f64) -> f64 {
    let x = 2.0 * std::f64::consts::PI * n_cycles_per_m * separation_m.abs();
    if x < 1e-12 {
        1.0
    } else if x > 700.0 {
        0.0
    } else {
        x * bessel_k1(x)
    }
}

/// A lazily synthesised ISO 8608 surface: tiles built as the roads' users reach them, kept
/// in a small cache shared by every clone (cloning is cheap and shares the cache).
///
/// Memory does not grow with the road's length: at most [`TILE_CACHE`] tiles and
/// [`SEGMENT_CACHE`] blended segments are held (about 40 MB at the default 4 m × 0.01
/// cycles/m), plus two segments per querying thread.
#[derive(Clone)]
pub struct Iso8608Surface {
    /// Class.
    pub class: Iso8608Class,
    /// Seed of the tiles' random spectra.
    pub seed: u64,
    /// Spatial band, cycles/m.
    pub band_cycles_per_m: (f64, f64),
    /// Lateral period W, m (coherence is isotropic for separations below W/2).
    pub lateral_period_m: f64,
    /// Largest fraction of a frequency's lateral spectrum clipped (negative eigenvalues).
    pub max_clipped_fraction: f64,
    /// Samples along x per hop (half a tile).
    hop: usize,
    inv_hop: f64,
    /// Hops in one period along x, or `None`: the surface never repeats.
    period_hops: Option<i64>,
    lines: usize,
    inv_lines: f64,
    shared: Arc<Shared>,
}

impl std::fmt::Debug for Iso8608Surface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Iso8608Surface")
            .field("class", &self.class)
            .field("seed", &self.seed)
            .field("band_cycles_per_m", &self.band_cycles_per_m)
            .field("lateral_period_m", &self.lateral_period_m)
            .field("tile_length_m", &self.tile_length_m())
            .field("period_m", &self.period_m())
            .finish()
    }
}

/// Tiles kept (each `2 × lines` rows of one tile length, f32).
pub const TILE_CACHE: usize = 2;
/// Blended segments kept (each `2 × lines` rows of one hop, f32).
pub const SEGMENT_CACHE: usize = 4;

/// What every tile is drawn from, and the cache of tiles and segments.
struct Shared {
    /// Identity of this surface (and its clones) in the threads' segment caches.
    uid: u64,
    /// First spectral bin of the band (bins `k_lo..k_lo + amp.len() / lines`).
    k_lo: usize,
    /// Per bin, per lateral mode: the coefficient's amplitude `sqrt(2·G_d(n)·Δn·λ_m/M)`.
    amp: Vec<f64>,
    /// Per bin: the fill line's amplitude `sqrt(2·G_d(n)·Δn·(1 − ρ(n, Δy)))`.
    fill_amp: Vec<f64>,
    /// `cos` and `sin` of `π i / (2·hop)`, `i = 0 … hop`: the tiles' cross-fade.
    fade: Vec<(f32, f32)>,
    along: Arc<dyn rustfft::Fft<f64>>,
    across: Arc<dyn rustfft::Fft<f64>>,
    cache: std::sync::Mutex<Cache>,
    /// Where tiles are cached on disk ([`super::tile_cache`]; `None`: not cached).
    disk_dir: Option<PathBuf>,
    /// This surface's key in that cache ([`disk_key`]).
    disk_key: u64,
    /// A look-ahead segment is being built on another thread.
    prefetching: std::sync::atomic::AtomicBool,
}

#[derive(Default)]
struct Cache {
    /// Most recently used last.
    tiles: Vec<(i64, Arc<Vec<f32>>)>,
    segments: Vec<(i64, Arc<Segment>)>,
    /// The spectrum of the tile being built, kept for the next.
    work: Vec<Complex<f64>>,
}

/// One hop of the blended surface: `2 × lines` rows (lattice lines, then fill lines) of
/// `hop + 1` heights (the last one is the next segment's first, for interpolation).
struct Segment {
    stride: usize,
    data: Vec<f32>,
}

/// The key of a surface's tiles in the disk cache: everything a tile's heights depend on
/// (its index aside): the seed, the grid and every amplitude.
fn disk_key(
    seed: u64,
    lines: usize,
    hop: usize,
    k_lo: usize,
    amp: &[f64],
    fill_amp: &[f64],
) -> u64 {
    let words = [
        seed,
        lines as u64,
        hop as u64,
        k_lo as u64,
        fill_amp.len() as u64,
    ]
    .into_iter()
    .chain(amp.iter().chain(fill_amp).map(|a| a.to_bits()));
    super::tile_cache::key(words)
}

static NEXT_UID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A thread's two most recent segments (surface uid, segment index).
type Recent = [Option<(u64, i64, Arc<Segment>)>; 2];

thread_local! {
    static RECENT: std::cell::RefCell<Recent> = const { std::cell::RefCell::new([None, None]) };
}

impl Iso8608Surface {
    /// Grid spacing along x, m.
    pub const DX_M: f64 = 0.01;
    /// Lattice spacing across y, m.
    pub const DY_M: f64 = 0.1;

    /// Length of a tile along x for the band's lowest frequency `band_min`: two of its
    /// periods, rounded up to a size of small prime factors, m.
    pub fn tile_length_for(band_min_cycles_per_m: f64) -> f64 {
        2.0 * Self::hop_samples(band_min_cycles_per_m) as f64 * Self::DX_M
    }

    fn hop_samples(band_min: f64) -> usize {
        let want = ((1.0 / (band_min * Self::DX_M)).ceil() as usize).max(64);
        // The next number of the form 2^a·5^b (FFT-friendly; 10 000 at 0.01 cycles/m).
        let mut best = usize::MAX;
        let mut p5 = 1usize;
        while p5 < 2 * want {
            let mut v = p5;
            while v < want {
                v *= 2;
            }
            best = best.min(v);
            p5 *= 5;
        }
        best
    }

    /// Bytes the surface holds at most, for a check before building one: the cached
    /// tiles and segments, and while a tile is built on the querying thread and another on
    /// the look-ahead thread at once, their spectra and new rows, the new segment and the
    /// two each of those threads keeps after the cache has let them go.
    pub fn cache_bytes(band_min_cycles_per_m: f64, lateral_period_m: f64) -> f64 {
        let hop = Self::hop_samples(band_min_cycles_per_m) as f64;
        let lines = (lateral_period_m / Self::DY_M).round().max(4.0);
        // f32 rows (lattice and fill lines): a tile of 2·hop samples, a segment of hop.
        let tile = 2.0 * lines * 2.0 * hop * 4.0;
        let segment = 2.0 * lines * (hop + 1.0) * 4.0;
        // The complex f64 spectrum a tile is built in (16 B per sample).
        let spectrum = lines * 2.0 * hop * 16.0;
        let building = 2.0;
        (TILE_CACHE as f64 + building) * tile
            + (SEGMENT_CACHE as f64 + 1.0 + 2.0 * building) * segment
            + building * spectrum
    }

    /// A surface of class `class` from `seed`, over `band` cycles/m, with `lateral_period_m`
    /// across; along x it repeats after `length_m` rounded up to whole hops (at least two)
    /// or, with `None`, never. Nothing is synthesised until it is queried.
    pub fn generate(
        class: Iso8608Class,
        seed: u64,
        length_m: Option<f64>,
        band: (f64, f64),
        lateral_period_m: f64,
    ) -> Self {
        let hop = Self::hop_samples(band.0);
        let p = 2 * hop;
        let lines = ((lateral_period_m / Self::DY_M).round() as usize).max(4);
        let period_hops = length_m.map(|l| ((l / (hop as f64 * Self::DX_M)).ceil() as i64).max(2));
        let dn = 1.0 / (p as f64 * Self::DX_M);
        let k_lo = ((band.0 / dn).ceil() as usize).max(1);
        let k_hi = ((band.1 / dn).floor() as usize).min(p / 2 - 1);
        let mut planner = FftPlanner::<f64>::new();
        let lateral = planner.plan_fft_forward(lines);
        let mut row = vec![Complex::new(0.0, 0.0); lines];
        let mut max_clip: f64 = 0.0;
        let bins = (k_hi + 1).saturating_sub(k_lo);
        let mut amp = Vec::with_capacity(bins * lines);
        let mut fill_amp = Vec::with_capacity(bins);
        for k in k_lo..k_lo + bins {
            let n = k as f64 * dn;
            for (j, r) in row.iter_mut().enumerate() {
                let d = j.min(lines - j) as f64 * Self::DY_M;
                *r = Complex::new(isotropic_coherence(n, d), 0.0);
            }
            lateral.process(&mut row);
            let total: f64 = row.iter().map(|c| c.re).sum();
            let clipped: f64 = row.iter().map(|c| (-c.re).max(0.0)).sum();
            let kept = total + clipped;
            max_clip = max_clip.max(clipped / kept);
            let a = (2.0 * class.psd_m3(n) * dn).sqrt();
            for r in &row {
                // Rescaled so that the eigenvalues still sum to `lines` (unit line variance).
                let lam = r.re.max(0.0) * lines as f64 / kept;
                amp.push(a * (lam / lines as f64).sqrt());
            }
            fill_amp.push(a * (1.0 - isotropic_coherence(n, Self::DY_M)).max(0.0).sqrt());
        }
        let fade = (0..=hop)
            .map(|i| {
                let (s, c) = (0.5 * std::f64::consts::PI * i as f64 / hop as f64).sin_cos();
                (c as f32, s as f32)
            })
            .collect();
        let key = disk_key(seed, lines, hop, k_lo, &amp, &fill_amp);
        let disk_dir = super::tile_cache::dir().map(Path::to_path_buf);
        Self {
            class,
            seed,
            band_cycles_per_m: band,
            lateral_period_m: lines as f64 * Self::DY_M,
            max_clipped_fraction: max_clip,
            hop,
            inv_hop: 1.0 / hop as f64,
            period_hops,
            lines,
            inv_lines: 1.0 / lines as f64,
            shared: Arc::new(Shared {
                uid: NEXT_UID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
                k_lo,
                amp,
                fill_amp,
                fade,
                along: planner.plan_fft_inverse(p),
                across: planner.plan_fft_inverse(lines),
                disk_dir,
                disk_key: key,
                cache: std::sync::Mutex::new(Cache::default()),
                prefetching: std::sync::atomic::AtomicBool::new(false),
            }),
        }
    }

    /// The same surface with its tiles cached in `dir` (`None`: not cached) instead of
    /// the directory the environment names; for a surface none of whose tiles has been
    /// built yet (a fresh one, not a clone).
    pub fn with_tile_cache_dir(mut self, dir: Option<&Path>) -> Self {
        if let Some(sh) = Arc::get_mut(&mut self.shared) {
            sh.disk_dir = dir.map(Path::to_path_buf);
        }
        self
    }

    /// Length of one tile along x, m (two periods of the band's lowest frequency).
    pub fn tile_length_m(&self) -> f64 {
        2.0 * self.hop as f64 * Self::DX_M
    }

    /// Period along x, m (`None`: the surface never repeats).
    pub fn period_m(&self) -> Option<f64> {
        self.period_hops
            .map(|h| h as f64 * self.hop as f64 * Self::DX_M)
    }

    /// Number of samples along x in one period (one tile if the surface never repeats).
    pub fn samples_x(&self) -> usize {
        self.period_hops.map_or(2, |h| h as usize) * self.hop
    }

    /// Tile `t` (reduced to the period): `2 × lines` rows of `2·hop` heights from
    /// `(t − 1)·hop` to `(t + 1)·hop`, one periodic realisation drawn from its own random
    /// stream. Each row is the lattice line's (real part) and the fill line's (imaginary
    /// part) inverse DFT of random-phase spectral coefficients.
    fn build_tile(&self, t: i64, work: &mut Vec<Complex<f64>>) -> Vec<f32> {
        let sh = &self.shared;
        let (lines, p) = (self.lines, 2 * self.hop);
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(t as u64);
        // Random phase, fixed amplitude (the harmonic-sum synthesis of ISO 8608 Annex C and
        // Cebon 1999): the field's covariance is exact and its PSD estimates scatter less
        // than a Gaussian-amplitude field's.
        // A uniformly random unit phasor, by rejection from the square onto the disc (no
        // trigonometry; 4/π draws of a pair on average), times `a`.
        let phase = |rng: &mut ChaCha8Rng, a: f64| loop {
            let (x, y) = (
                2.0 * rng.random::<f64>() - 1.0,
                2.0 * rng.random::<f64>() - 1.0,
            );
            let r2 = x * x + y * y;
            if r2 <= 1.0 && r2 > 1e-12 {
                let s = a / r2.sqrt();
                break Complex::new(x * s, y * s);
            }
        };
        // The spectrum's storage is kept between tiles (no fresh pages to fault in).
        work.clear();
        work.resize(lines * p, Complex::new(0.0, 0.0));
        let spec = work;
        let mut row = vec![Complex::new(0.0, 0.0); lines];
        let i = Complex::new(0.0, 1.0);
        for (b, fill) in sh.fill_amp.iter().enumerate() {
            let k = sh.k_lo + b;
            for (m, r) in row.iter_mut().enumerate() {
                *r = phase(&mut rng, sh.amp[b * lines + m]);
            }
            // Lateral modes → each lattice line's coefficient at this bin.
            sh.across.process(&mut row);
            for (j, &c) in row.iter().enumerate() {
                let d = phase(&mut rng, *fill);
                // Two real lines in one complex transform: X[k] = (c + i·d)/2 and
                // X[p − k] = (c̄ + i·d̄)/2 give Re = lattice line, Im = fill line.
                spec[j * p + k] = (c + i * d) * 0.5;
                spec[j * p + p - k] = (c.conj() + i * d.conj()) * 0.5;
            }
        }
        let mut scratch = vec![Complex::new(0.0, 0.0); sh.along.get_inplace_scratch_len()];
        sh.along.process_with_scratch(spec, &mut scratch);
        let mut out = vec![0.0f32; 2 * lines * p];
        let (lattice, fill) = out.split_at_mut(lines * p);
        for ((z, l), f) in spec.iter().zip(lattice.iter_mut()).zip(fill.iter_mut()) {
            *l = z.re as f32;
            *f = z.im as f32;
        }
        out
    }

    /// Index of a tile or segment reduced to the period.
    #[inline]
    fn reduce(&self, s: i64) -> i64 {
        match self.period_hops {
            Some(n) => s.rem_euclid(n),
            None => s,
        }
    }

    /// Segment `s` (from `s·hop` to `(s + 1)·hop`), from the shared cache or built from its
    /// two tiles: `cos θ · tile_s + sin θ · tile_{s+1}`, `θ = π/2 · (x − s·hop)/hop`. The
    /// tiles are independent, so the variance is the tiles' (`cos² + sin² = 1`), and a
    /// pair of points `τ` apart within a segment keeps the covariance `cos(πτ/2L)` of the
    /// tile's (`L` the tile length): the PSD smeared by ±1/(2L), 0.0025 cycles/m at the
    /// default band.
    fn segment(&self, s: i64) -> Arc<Segment> {
        let seg = self.segment_now(s);
        // The next segment ahead is built on another thread while the car drives this one
        // (a run keeps one core busy; the tile's FFTs would otherwise stall its step). The
        // result is the same whoever builds it.
        let next = self.reduce(s + 1);
        let sh = &self.shared;
        if sh
            .prefetching
            .swap(true, std::sync::atomic::Ordering::AcqRel)
        {
            return seg;
        }
        let cached = sh
            .cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .segments
            .iter()
            .any(|(i, _)| *i == next);
        if cached {
            sh.prefetching
                .store(false, std::sync::atomic::Ordering::Release);
        } else {
            let me = self.clone();
            let spawned = std::thread::Builder::new()
                .name("iso8608-tiles".into())
                .spawn(move || {
                    me.segment_now(next);
                    me.shared
                        .prefetching
                        .store(false, std::sync::atomic::Ordering::Release);
                });
            if spawned.is_err() {
                // No thread to be had: the segment is built when it is reached.
                sh.prefetching
                    .store(false, std::sync::atomic::Ordering::Release);
            }
        }
        seg
    }

    /// Build the segments over `x_lo_m … x_hi_m` on another thread (nothing if none can
    /// be had: they are then built where they are first queried). The segment holding
    /// `max(x_lo, min(0, x_hi))` comes first: a run's first query is at its start.
    pub fn prefetch(&self, x_lo_m: f64, x_hi_m: f64) {
        let seg = |x: f64| floor_i64(x / (self.hop as f64 * Self::DX_M));
        let (lo, hi) = (seg(x_lo_m), seg(x_hi_m));
        if hi < lo {
            return;
        }
        let first = seg(0.0f64.clamp(x_lo_m, x_hi_m));
        let me = self.clone();
        let _ = std::thread::Builder::new()
            .name("iso8608-prefetch".into())
            .spawn(move || {
                me.segment_now(me.reduce(first));
                for s in (lo..=hi).filter(|&s| s != first) {
                    me.segment_now(me.reduce(s));
                }
            });
    }

    /// [`Self::segment`] without the look-ahead.
    fn segment_now(&self, s: i64) -> Arc<Segment> {
        let sh = &self.shared;
        let mut cache = sh.cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(pos) = cache.segments.iter().position(|(i, _)| *i == s) {
            let e = cache.segments.remove(pos);
            let seg = e.1.clone();
            cache.segments.push(e);
            return seg;
        }
        let tile = |t: i64, cache: &mut Cache| {
            let t = self.reduce(t);
            if let Some(pos) = cache.tiles.iter().position(|(i, _)| *i == t) {
                let e = cache.tiles.remove(pos);
                let tile = e.1.clone();
                cache.tiles.push(e);
                return tile;
            }
            let len = 2 * self.lines * 2 * self.hop;
            let key = self.shared.disk_key;
            let tile = Arc::new(match &self.shared.disk_dir {
                Some(dir) => {
                    super::tile_cache::load(dir, key, t, len).unwrap_or_else(|| {
                        let built = self.build_tile(t, &mut cache.work);
                        // A cache that cannot be written is no error: the tile is built again
                        // next time.
                        let _ = super::tile_cache::store(dir, key, t, &built);
                        built
                    })
                }
                None => self.build_tile(t, &mut cache.work),
            });
            if cache.tiles.len() >= TILE_CACHE {
                cache.tiles.remove(0);
            }
            cache.tiles.push((t, tile.clone()));
            tile
        };
        let a = tile(s, &mut cache);
        let b = tile(s + 1, &mut cache);
        let (hop, p, stride) = (self.hop, 2 * self.hop, self.hop + 1);
        let mut data = Vec::with_capacity(2 * self.lines * stride);
        for r in 0..2 * self.lines {
            let (ra, rb) = (&a[r * p..(r + 1) * p], &b[r * p..(r + 1) * p]);
            // Tile s covers this segment with its second half, tile s + 1 with its first;
            // at i = hop tile s's index wraps to 0 (its weight is 0 there).
            data.extend(
                sh.fade[..hop]
                    .iter()
                    .zip(&ra[hop..])
                    .zip(&rb[..hop])
                    .map(|((&(c, sn), &za), &zb)| c * za + sn * zb),
            );
            let (c, sn) = sh.fade[hop];
            data.push(c * ra[0] + sn * rb[hop]);
        }
        let seg = Arc::new(Segment { stride, data });
        if cache.segments.len() >= SEGMENT_CACHE {
            cache.segments.remove(0);
        }
        cache.segments.push((s, seg.clone()));
        seg
    }

    /// `f` on segment `s` (reduced), through the thread's two most recent segments.
    #[inline]
    fn with_segment<R>(&self, s: i64, f: impl FnOnce(&Segment) -> R) -> R {
        let uid = self.shared.uid;
        RECENT.with_borrow_mut(|recent| {
            for e in recent.iter().flatten() {
                if e.0 == uid && e.1 == s {
                    return f(&e.2);
                }
            }
            let seg = self.segment(s);
            recent.swap(0, 1);
            recent[0] = Some((uid, s, seg));
            f(&recent[0].as_ref().expect("just stored").2)
        })
    }

    /// Height at (x, y), m.
    #[inline]
    pub fn height_m(&self, x: f64, y: f64) -> f64 {
        let u = x * (1.0 / Self::DX_M);
        let w = wrap(y * (1.0 / Self::DY_M), self.lines as f64, self.inv_lines);
        let s = floor_i64(u * self.inv_hop);
        let local = u - s as f64 * self.hop as f64;
        self.with_segment(self.reduce(s), |seg| self.at_grid(seg, local, w))
    }

    /// Heights at `s_k = k·ds` along the line `origin + s·dir`, for `k = k0, k0 + 1, …`
    /// (one per element of `out`), m: [`Self::height_m`] at each, one segment look-up per
    /// run of samples in the same segment.
    pub fn heights_along(
        &self,
        origin: [f64; 2],
        dir: [f64; 2],
        k0: i64,
        ds_m: f64,
        out: &mut [f64],
    ) {
        let nl = self.lines as f64;
        let hop = self.hop as f64;
        let n = out.len();
        // Grid coordinates of the first sample and their increments: the samples are walked,
        // not located one by one (a segment look-up per run of samples in one segment).
        let s0 = k0 as f64 * ds_m;
        let u0 = (origin[0] + s0 * dir[0]) * (1.0 / Self::DX_M);
        let w0 = wrap(
            (origin[1] + s0 * dir[1]) * (1.0 / Self::DY_M),
            nl,
            self.inv_lines,
        );
        let du = ds_m * dir[0] * (1.0 / Self::DX_M);
        let dw = ds_m * dir[1] * (1.0 / Self::DY_M);
        if (n as f64) * dw.abs() >= 0.5 * nl {
            // Across more than half the lateral period: locate each sample.
            for (z, (x, y)) in out
                .iter_mut()
                .zip(super::points_along(origin, dir, k0, ds_m, n))
            {
                *z = self.height_m(x, y);
            }
            return;
        }
        let mut i = 0;
        while i < n {
            let u = u0 + i as f64 * du;
            let s = floor_i64(u * self.inv_hop);
            let base = s as f64 * hop;
            let first = i;
            self.with_segment(self.reduce(s), |seg| {
                while i < n {
                    let u = u0 + i as f64 * du;
                    let local = u - base;
                    // The run's first sample is always taken (rounding can put it a hair
                    // outside its segment, at `hop` or just below 0: `at_grid` clamps it),
                    // so every pass advances.
                    if i > first && !(0.0..hop).contains(&local) {
                        break;
                    }
                    let mut w = w0 + i as f64 * dw;
                    if w >= nl {
                        w -= nl;
                    } else if w < 0.0 {
                        w += nl;
                    }
                    out[i] = self.at_grid(seg, local, w);
                    i += 1;
                }
            });
        }
    }

    /// Height at `local = x/Δx − s·hop ∈ [0, hop)` within a segment and `w = y/Δy ∈ [0,
    /// lines)`, m: linear along x; across y, linear between the two lattice lines plus the
    /// fill line's share `√(2t(1−t))` (the variance deficit of the linear blend made up).
    #[inline(always)]
    fn at_grid(&self, seg: &Segment, local: f64, w: f64) -> f64 {
        let i0 = (local.max(0.0) as usize).min(self.hop - 1);
        let s = local - i0 as f64;
        let j0 = (w as usize).min(self.lines - 1);
        let t = w - j0 as f64;
        let j1 = if j0 + 1 == self.lines { 0 } else { j0 + 1 };
        let n = seg.stride;
        let d = &seg.data;
        let (l0, l1, f0) = (j0 * n, j1 * n, (self.lines + j0) * n);
        let gap = (2.0 * t * (1.0 - t)).sqrt();
        let at = |i: usize| {
            (1.0 - t) * f64::from(d[l0 + i]) + t * f64::from(d[l1 + i]) + gap * f64::from(d[f0 + i])
        };
        let a = at(i0);
        a + s * (at(i0 + 1) - a)
    }
}

/// `floor(v)` as an integer, by truncation (see [`wrap`]).
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v { t - 1 } else { t }
}

/// `v` wrapped into `[0, n)` (`inv_n = 1/n`): a periodic grid coordinate. Floor by
/// truncation (`f64::floor` and `rem_euclid` are library calls on baseline x86-64, several
/// times dearer); exact for |v/n| < 2^52, beyond any road.
#[inline]
fn wrap(v: f64, n: f64, inv_n: f64) -> f64 {
    let q = v * inv_n;
    let t = q as i64 as f64;
    let fl = if t > q { t - 1.0 } else { t };
    let r = v - fl * n;
    // Rounding can leave `r` a hair outside `[0, n)`.
    if r >= n {
        r - n
    } else if r < 0.0 {
        r + n
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_k1_matches_tables() {
        // Abramowitz & Stegun Table 9.8 / standard values.
        for (x, k1) in [
            (0.1, 9.853844780),
            (0.5, 1.656441120),
            (1.0, 0.6019072302),
            (2.0, 0.1398658818),
            (5.0, 0.004044613445),
        ] {
            assert!(
                (bessel_k1(x) / k1 - 1.0).abs() < 1e-6,
                "K1({x}) = {} vs {k1}",
                bessel_k1(x)
            );
        }
    }

    #[test]
    fn class_means() {
        assert!((Iso8608Class::A.gd_n0_m3() - 16e-6).abs() < 1e-18);
        assert!((Iso8608Class::C.gd_n0_m3() - 256e-6).abs() < 1e-18);
        assert!((Iso8608Class::H.gd_n0_m3() - 262144e-6).abs() < 1e-12);
    }

    /// The grid walk against a fresh location of every sample, on lines that cross the
    /// period's seam in x and the lattice's in y, in both directions.
    #[test]
    fn heights_along_a_line_match_single_queries() {
        let s = Iso8608Surface::generate(Iso8608Class::C, 5, Some(20.0), (0.01, 10.0), 2.0);
        let mut out = [0.0; 97];
        for (origin, dir, k0) in [
            ([19.7, 0.93], [0.999_f64.sqrt(), 0.001_f64.sqrt()], -40),
            ([0.1, -0.05], [-0.8, 0.6], -10),
            ([-3.2, 1.98], [0.6, -0.8], 5),
            ([1.0e4, 0.0], [1.0, 0.0], 1_000_000),
        ] {
            s.heights_along(origin, dir, k0, 0.01, &mut out);
            for (i, z) in out.iter().enumerate() {
                let sk = (k0 + i as i64) as f64 * 0.01;
                let z1 = s.height_m(origin[0] + sk * dir[0], origin[1] + sk * dir[1]);
                // Rounding in the walked coordinate moves a sample by ~1e-15 m; on a
                // lattice line the fill share √(2t(1−t)) is steep, so allow 1 nm.
                assert!(
                    (z - z1).abs() < 1e-9,
                    "{origin:?} {dir:?} sample {i}: {z} vs {z1}"
                );
            }
        }
    }

    #[test]
    fn surface_is_continuous_and_periodic() {
        let s = Iso8608Surface::generate(Iso8608Class::C, 3, Some(50.0), (0.01, 10.0), 4.0);
        // Across a lattice line and a gap the height changes by little over 1 mm.
        for &(x, y) in &[(3.21, 0.1), (7.0, 0.25), (12.345, -1.0)] {
            let dz = (s.height_m(x, y + 1e-4) - s.height_m(x, y - 1e-4)).abs();
            assert!(dz < 2e-4, "jump {dz} at ({x}, {y})");
        }
        // 50 m rounds up to two half-tiles of 100 m: the period is 200 m.
        let period = s.period_m().expect("a length was given");
        assert!((period - 200.0).abs() < 1e-9, "{period}");
        assert!((s.height_m(1.234, 0.37) - s.height_m(1.234 + period, 4.37)).abs() < 1e-6);
        assert!((s.height_m(-7.5, 0.37) - s.height_m(-7.5 + 3.0 * period, 0.37)).abs() < 1e-6);
    }

    /// A run of samples that starts exactly on a seam (where `x/Δx/hop` rounds below the
    /// whole number) is read, not looped over: every sample at every offset near the seams.
    #[test]
    fn runs_of_samples_across_seams_end() {
        let s = Iso8608Surface::generate(Iso8608Class::C, 2, None, (0.01, 10.0), 4.0);
        let hop_m = 0.5 * s.tile_length_m();
        let mut out = [0.0; 64];
        for seam in -3..4i64 {
            for k in -70..70 {
                let x0 = seam as f64 * hop_m + k as f64 * 1e-3;
                for ds in [0.01, 0.0137, 1e-3] {
                    s.heights_along([x0, 0.0], [1.0, 0.0], 0, ds, &mut out);
                    for (i, z) in out.iter().enumerate() {
                        let z1 = s.height_m(x0 + i as f64 * ds, 0.0);
                        assert!((z - z1).abs() < 1e-9, "seam {seam} k {k} ds {ds} i {i}");
                    }
                }
            }
        }
    }

    /// At the seams between segments (every half-tile) the cross-fade is continuous: the
    /// step across a seam is no larger than between any two neighbouring samples.
    #[test]
    fn seams_between_tiles_are_continuous() {
        let s = Iso8608Surface::generate(Iso8608Class::D, 9, None, (0.01, 10.0), 4.0);
        let hop_m = 0.5 * s.tile_length_m();
        let mut worst_step: f64 = 0.0;
        for i in 0..20_000 {
            let x = 37.0 + i as f64 * Iso8608Surface::DX_M;
            worst_step = worst_step.max((s.height_m(x + 0.01, 0.3) - s.height_m(x, 0.3)).abs());
        }
        for seam in -2..6 {
            let x = seam as f64 * hop_m;
            let step = (s.height_m(x + 1e-6, 0.3) - s.height_m(x - 1e-6, 0.3)).abs();
            assert!(step < 1e-5, "seam at {x} m: step {step}");
            let across = (s.height_m(x + 0.005, 0.3) - s.height_m(x - 0.005, 0.3)).abs();
            assert!(
                across <= 2.0 * worst_step,
                "seam at {x} m: {across} vs {worst_step}"
            );
        }
    }

    /// The surface is a function of its parameters only: the same heights whatever order
    /// the tiles are built in, whichever thread asks, and in a fresh surface whose cache
    /// has seen nothing.
    #[test]
    fn heights_do_not_depend_on_the_order_of_queries() {
        let xs: Vec<f64> = (0..400).map(|i| -150.0 + 2.37 * i as f64).collect();
        let forward = Iso8608Surface::generate(Iso8608Class::B, 4, None, (0.01, 10.0), 4.0);
        let a: Vec<f64> = xs.iter().map(|&x| forward.height_m(x, -0.6)).collect();
        let backward = Iso8608Surface::generate(Iso8608Class::B, 4, None, (0.01, 10.0), 4.0);
        let mut b: Vec<f64> = xs
            .iter()
            .rev()
            .map(|&x| backward.height_m(x, -0.6))
            .collect();
        b.reverse();
        assert_eq!(a, b);
        let shared = forward.clone();
        let c = std::thread::spawn(move || {
            xs.iter()
                .map(|&x| shared.height_m(x, -0.6))
                .collect::<Vec<f64>>()
        })
        .join()
        .expect("thread");
        assert_eq!(a, c);
    }
}
