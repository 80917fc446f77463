//! The ISO 8608 road surface against the standard's PSD and the isotropic coherence, by an
//! independent estimator (Welch's averaged periodogram, Hann window, 50 % overlap), on lines
//! at arbitrary lateral positions: on the synthesis lattice, between its lines, on and
//! between the wheel tracks.

use rustfft::{FftPlanner, num_complex::Complex};
use vsasim::road::{Iso8608Class, Iso8608Surface, isotropic_coherence};

/// One-sided PSD and cross-spectrum estimates of two signals sampled every `dx`.
fn welch(a: &[f64], b: &[f64], dx: f64, seg: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let fft = FftPlanner::new().plan_fft_forward(seg);
    let w: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / seg as f64).cos())
        .collect();
    let u: f64 = w.iter().map(|x| x * x).sum::<f64>();
    let (mut saa, mut sbb, mut sab) = (vec![0.0; seg / 2], vec![0.0; seg / 2], vec![0.0; seg / 2]);
    let mut count = 0.0;
    let mut start = 0;
    while start + seg <= a.len() {
        let mut fa: Vec<Complex<f64>> = (0..seg)
            .map(|i| Complex::new(a[start + i] * w[i], 0.0))
            .collect();
        let mut fb: Vec<Complex<f64>> = (0..seg)
            .map(|i| Complex::new(b[start + i] * w[i], 0.0))
            .collect();
        fft.process(&mut fa);
        fft.process(&mut fb);
        for k in 1..seg / 2 {
            saa[k] += fa[k].norm_sqr();
            sbb[k] += fb[k].norm_sqr();
            sab[k] += (fa[k] * fb[k].conj()).re;
        }
        count += 1.0;
        start += seg / 2;
    }
    let scale = 2.0 * dx / (u * count);
    let n: Vec<f64> = (0..seg / 2).map(|k| k as f64 / (seg as f64 * dx)).collect();
    (
        n,
        saa.iter().map(|x| x * scale).collect(),
        sbb.iter().map(|x| x * scale).collect(),
        sab.iter().map(|x| x * scale).collect(),
    )
}

/// The line at lateral position `y`, sampled on the surface's 1 cm grid.
fn line(s: &Iso8608Surface, y: f64) -> Vec<f64> {
    (0..s.samples_x())
        .map(|i| s.height_m(i as f64 * Iso8608Surface::DX_M, y))
        .collect()
}

/// Least-squares line through log G vs log(n/n0) over `band`: (waviness, G_d(n0)).
fn fit(n: &[f64], g: &[f64], band: (f64, f64)) -> (f64, f64) {
    let pts: Vec<(f64, f64)> = n
        .iter()
        .zip(g)
        .filter(|(n, _)| (band.0..band.1).contains(*n))
        .map(|(n, g)| ((n / 0.1).ln(), g.ln()))
        .collect();
    let m = pts.len() as f64;
    let (sx, sy) = (
        pts.iter().map(|p| p.0).sum::<f64>(),
        pts.iter().map(|p| p.1).sum::<f64>(),
    );
    let sxx = pts.iter().map(|p| p.0 * p.0).sum::<f64>();
    let sxy = pts.iter().map(|p| p.0 * p.1).sum::<f64>();
    let slope = (m * sxy - sx * sy) / (m * sxx - sx * sx);
    let intercept = (sy - slope * sx) / m;
    (-slope, intercept.exp())
}

/// Lateral positions: on the 0.1 m lattice (0, ±0.7), a quarter and a half between its
/// lines (0.025, 0.05), on and between the tracks of a 1.5 m car, off any pattern.
const LINES_Y_M: [f64; 7] = [0.0, 0.025, 0.05, 0.75, -0.75, 0.33, -1.234];

#[test]
fn every_line_has_the_class_psd() {
    for (class, seed) in [
        (Iso8608Class::B, 1),
        (Iso8608Class::C, 7),
        (Iso8608Class::D, 3),
    ] {
        let s = Iso8608Surface::generate(class, seed, Some(4000.0), (0.01, 10.0), 4.0);
        let want = class.gd_n0_m3();
        for y in LINES_Y_M {
            let z = line(&s, y);
            let (n, g, _, _) = welch(&z, &z, Iso8608Surface::DX_M, 1 << 15);
            // ISO 8608 Table 1 geometric means (×1e-6 m³): B 64, C 256, D 1024; w = 2.
            let (w, g0) = fit(&n, &g, (0.05, 5.0));
            assert!((w - 2.0).abs() < 0.1, "{class:?} y = {y}: waviness {w}");
            assert!(
                (g0 / want - 1.0).abs() < 0.2,
                "{class:?} y = {y}: G_d(n0) {g0:e} vs class mean {want:e}"
            );
            // Band by band, up to the band's top: no power lost between lattice lines
            // (a linear blend alone would give (1 + ρ)/2 of it, 0.55 at 5–10 cycles/m).
            // The lowest band is near the tiles' length (200 m, two periods of 0.01
            // cycles/m), where the cross-fade smears the PSD by ±0.0025 cycles/m and the
            // estimate scatters most (about 8 % over 4 km): a wider bound there.
            for (band, tol) in [
                ((0.02, 0.05), 0.25),
                ((0.05, 0.2), 0.15),
                ((0.5, 1.0), 0.15),
                ((2.0, 4.0), 0.15),
                ((5.0, 9.5), 0.15),
            ] {
                let idx: Vec<usize> = (0..n.len())
                    .filter(|&k| n[k] >= band.0 && n[k] < band.1)
                    .collect();
                let ratio = idx.iter().map(|&k| g[k]).sum::<f64>()
                    / idx.iter().map(|&k| class.psd_m3(n[k])).sum::<f64>();
                assert!(
                    (ratio - 1.0).abs() < tol,
                    "{class:?} y = {y} band {band:?}: PSD / class {ratio:.3}"
                );
            }
        }
    }
}

#[test]
fn coherence_between_any_two_lines_follows_the_isotropic_model() {
    let s = Iso8608Surface::generate(Iso8608Class::C, 11, Some(4000.0), (0.01, 10.0), 4.0);
    // Pairs: the two tracks of a 1.5 m car (on lattice lines and not), half-way points,
    // a quarter-car line and a track, 0.5 m between two mid-gap lines, 1.8 m.
    for (ya, yb) in [
        (0.75f64, -0.75f64),
        (0.8, -0.7),
        (0.0, 0.75),
        (0.05, 0.55),
        (0.33, 1.31),
        (-0.925, 0.875),
    ] {
        let d = (ya - yb).abs();
        let (a, b) = (line(&s, ya), line(&s, yb));
        let (n, ga, gb, gab) = welch(&a, &b, Iso8608Surface::DX_M, 1 << 13);
        for band in [(0.03, 0.06), (0.1, 0.2), (0.3, 0.5), (1.0, 2.0)] {
            let idx: Vec<usize> = (0..n.len())
                .filter(|&k| n[k] >= band.0 && n[k] < band.1)
                .collect();
            let ratio = idx.iter().map(|&k| gab[k]).sum::<f64>()
                / idx.iter().map(|&k| (ga[k] * gb[k]).sqrt()).sum::<f64>();
            let want = idx
                .iter()
                .map(|&k| isotropic_coherence(n[k], d))
                .sum::<f64>()
                / idx.len() as f64;
            assert!(
                (ratio - want).abs() < 0.1,
                "y {ya} / {yb} (d = {d} m) band {band:?}: measured {ratio:.3}, \
                 isotropic x·K1(x) {want:.3}"
            );
        }
    }
    // The wrap-around clips little of the lateral spectra (about 2 % at 0.03–0.1 cycles/m,
    // where lines 2 m apart are 90 % coherent).
    assert!(s.max_clipped_fraction < 0.03, "{}", s.max_clipped_fraction);
}

#[test]
fn same_seed_same_surface_other_seed_other_surface() {
    let a = Iso8608Surface::generate(Iso8608Class::B, 5, Some(500.0), (0.01, 10.0), 4.0);
    let b = Iso8608Surface::generate(Iso8608Class::B, 5, Some(500.0), (0.01, 10.0), 4.0);
    let c = Iso8608Surface::generate(Iso8608Class::B, 6, Some(500.0), (0.01, 10.0), 4.0);
    assert_eq!(line(&a, 0.3), line(&b, 0.3));
    assert_ne!(line(&a, 0.3), line(&c, 0.3));
}

/// Issue 23: tiles read back from the disk cache give the surface built without it, bit
/// for bit (the reference: a surface that synthesises every tile itself), and a second
/// surface of other parameters does not read the first one's tiles.
#[test]
fn the_disk_cache_gives_the_synthesised_surface_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let make = |class, seed, cache: Option<&std::path::Path>| {
        Iso8608Surface::generate(class, seed, None, (0.01, 10.0), 4.0).with_tile_cache_dir(cache)
    };
    let points: Vec<(f64, f64)> = (0..400)
        .map(|i| (-150.0 + 1.37 * f64::from(i), -1.9 + 0.0097 * f64::from(i)))
        .collect();
    let heights = |s: &Iso8608Surface| -> Vec<u64> {
        points
            .iter()
            .map(|&(x, y)| s.height_m(x, y).to_bits())
            .collect()
    };
    let reference = heights(&make(Iso8608Class::C, 21, None));
    // Cold: builds and stores its tiles; warm: reads them.
    assert_eq!(
        heights(&make(Iso8608Class::C, 21, Some(dir.path()))),
        reference
    );
    let stored = std::fs::read_dir(dir.path()).unwrap().count();
    assert!(stored >= 3, "{stored} tiles stored");
    assert_eq!(
        heights(&make(Iso8608Class::C, 21, Some(dir.path()))),
        reference
    );
    // Another seed and another class: their own tiles, not the first surface's.
    for (class, seed) in [(Iso8608Class::C, 22), (Iso8608Class::D, 21)] {
        let own = heights(&make(class, seed, None));
        assert_ne!(own, reference);
        assert_eq!(heights(&make(class, seed, Some(dir.path()))), own);
    }
}
