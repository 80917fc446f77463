//! `vsasim tire curves`: a steady-state tyre test rig (pure-slip sweeps and the friction
//! ellipse) for a TOML or `.tir` tyre.

use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::write_csv;
use crate::output::OutputDir;
use crate::plot::{Series, line_plot};
use crate::tire::{Slip, TireParams, tir};

#[derive(Debug, Subcommand)]
pub enum TireCommand {
    /// Steady-state pure-slip curves: `lateral.csv` (fz_n, slip_angle_deg, fy_n, mz_nm at
    /// κ = 0) and `longitudinal.csv` (fz_n, slip_ratio, fx_n at α = 0), with Fy–α, Mz–α
    /// and Fx–κ plots per load and the friction ellipse (combined slip) at the load
    /// nearest FNOMIN. Forces and moments in the file's own axes, TYDEX/ISO W-axis:
    /// x along the wheel heading, y left, z up; slip angle positive for a wheel moving to
    /// its left (tan α = Vy/|Vx|), slip ratio positive driving; with the usual data
    /// (PKY1 < 0) a positive slip angle gives a negative Fy and a positive Mz.
    Curves(CurvesArgs),
}

#[derive(Debug, Args)]
pub struct CurvesArgs {
    /// Tyre file: TOML (vehicles/tires/*.toml, MF 5.2 or TMeasy) or a `.tir` property
    /// file (MF 5.2).
    tire: PathBuf,
    /// Vertical loads, N (comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    loads_n: Vec<f64>,
    /// Slip angles, degrees (comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    slip_angles_deg: Vec<f64>,
    /// Slip ratios (comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    slip_ratios: Vec<f64>,
    /// Inclination (camber) angle, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    camber_deg: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(c: &TireCommand) -> anyhow::Result<()> {
    let TireCommand::Curves(a) = c;
    curves(a)
}

fn check(list: &[f64], flag: &str, lo: f64, hi: f64, what: &str) -> anyhow::Result<()> {
    if list.is_empty() {
        anyhow::bail!("{flag}: give at least one value");
    }
    if list.len() > 10_000 {
        anyhow::bail!("{flag}: {} values; at most 10,000", list.len());
    }
    for &v in list {
        if !v.is_finite() || v < lo || v > hi {
            anyhow::bail!("{flag} {v}: {what} (allowed {lo} to {hi})");
        }
    }
    Ok(())
}

fn curves(a: &CurvesArgs) -> anyhow::Result<()> {
    let is_tir = a
        .tire
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("tir"));
    let (p, report, ranges) = if is_tir {
        let t = tir::load(&a.tire)?;
        (t.params, t.report, Some(t.ranges))
    } else {
        (TireParams::load(&a.tire)?, Vec::new(), None)
    };
    check(
        &a.loads_n,
        "--loads-n",
        1.0,
        1e6,
        "a vertical load in newtons, positive",
    )?;
    check(
        &a.slip_angles_deg,
        "--slip-angles-deg",
        -89.0,
        89.0,
        "a slip angle in degrees",
    )?;
    check(
        &a.slip_ratios,
        "--slip-ratios",
        -1.0,
        10.0,
        "a slip ratio (−1 locked wheel)",
    )?;
    check(
        &[a.camber_deg],
        "--camber-deg",
        -30.0,
        30.0,
        "an inclination angle in degrees",
    )?;
    crate::input::check_output_points(
        "--loads-n × (--slip-angles-deg + --slip-ratios)",
        a.loads_n.len() as f64 * (a.slip_angles_deg.len() + a.slip_ratios.len()) as f64,
        "rows of lateral.csv and longitudinal.csv",
    )?;
    for w in &report {
        eprintln!("note: {}: {w}", a.tire.display());
    }
    if let Some(r) = ranges {
        let warn = |name: &str, vals: &[f64], range: Option<(f64, f64)>, scale: f64| {
            if let Some((lo, hi)) = range {
                let out: Vec<f64> = vals
                    .iter()
                    .copied()
                    .filter(|v| *v * scale < lo - 1e-12 || *v * scale > hi + 1e-12)
                    .collect();
                if !out.is_empty() {
                    eprintln!(
                        "warning: {name} {out:?} outside the file's fitted range {:.4}…{:.4} \
                         (extrapolated)",
                        lo / scale,
                        hi / scale
                    );
                }
            }
        };
        let deg = std::f64::consts::PI / 180.0;
        warn("--loads-n", &a.loads_n, r.fz_n, 1.0);
        warn("--slip-angles-deg", &a.slip_angles_deg, r.alpha_rad, deg);
        warn("--slip-ratios", &a.slip_ratios, r.kappa, 1.0);
        warn("--camber-deg", &[a.camber_deg], r.gamma_rad, deg);
    }
    let gamma = a.camber_deg.to_radians();
    let at = |fz: f64, kappa: f64, alpha_deg: f64| Slip {
        fz_n: fz,
        kappa,
        alpha_rad: alpha_deg.to_radians(),
        gamma_rad: gamma,
        mu: 1.0,
    };
    let mut lateral = Vec::new();
    let mut longitudinal = Vec::new();
    let (mut fy_series, mut mz_series, mut fx_series) = (Vec::new(), Vec::new(), Vec::new());
    for &fz in &a.loads_n {
        let (mut fy_pts, mut mz_pts, mut fx_pts) = (Vec::new(), Vec::new(), Vec::new());
        for &al in &a.slip_angles_deg {
            let s = at(fz, 0.0, al);
            let (fy, mz) = p.pure_lateral(&s);
            lateral.push(vec![fz, al, fy, mz]);
            fy_pts.push((al, fy));
            mz_pts.push((al, mz));
        }
        for &k in &a.slip_ratios {
            let fx = p.pure_longitudinal(&at(fz, k, 0.0));
            longitudinal.push(vec![fz, k, fx]);
            fx_pts.push((k, fx));
        }
        let sort = |v: &mut Vec<(f64, f64)>| v.sort_by(|a, b| a.0.total_cmp(&b.0));
        sort(&mut fy_pts);
        sort(&mut mz_pts);
        sort(&mut fx_pts);
        let label = format!("Fz = {fz:.0} N");
        fy_series.push(Series::new(label.clone(), fy_pts));
        mz_series.push(Series::new(label.clone(), mz_pts));
        fx_series.push(Series::new(label, fx_pts));
    }
    let out = OutputDir::prepare(
        &a.out,
        &[
            "lateral.csv",
            "longitudinal.csv",
            "fy_alpha.png",
            "mz_alpha.png",
            "fx_kappa.png",
            "friction_ellipse.png",
        ],
        &[],
    )?;
    let dir = out.dir();
    write_csv(
        &dir.join("lateral.csv"),
        &["fz_n", "slip_angle_deg", "fy_n", "mz_nm"],
        lateral.iter().cloned(),
    )?;
    write_csv(
        &dir.join("longitudinal.csv"),
        &["fz_n", "slip_ratio", "fx_n"],
        longitudinal.iter().cloned(),
    )?;
    let cam = if a.camber_deg == 0.0 {
        String::new()
    } else {
        format!(", γ = {}°", a.camber_deg)
    };
    line_plot(
        &dir.join("fy_alpha.png"),
        &format!("Lateral force, pure slip (κ = 0{cam})"),
        "slip angle α [deg]",
        "Fy [N] (W-axis)",
        &fy_series,
        &[],
    )?;
    line_plot(
        &dir.join("mz_alpha.png"),
        &format!("Aligning moment, pure slip (κ = 0{cam})"),
        "slip angle α [deg]",
        "Mz [N·m] (W-axis)",
        &mz_series,
        &[],
    )?;
    line_plot(
        &dir.join("fx_kappa.png"),
        &format!("Longitudinal force, pure slip (α = 0{cam})"),
        "slip ratio κ [-]",
        "Fx [N]",
        &fx_series,
        &[],
    )?;
    // Friction ellipse at the load nearest FNOMIN: Fx–Fy for α sweeps at fixed κ and κ
    // sweeps at fixed α (combined slip).
    let fz = a
        .loads_n
        .iter()
        .copied()
        .min_by(|x, y| {
            (x - p.nominal_load_n)
                .abs()
                .total_cmp(&(y - p.nominal_load_n).abs())
        })
        .unwrap_or(p.nominal_load_n);
    let mut ellipse = Vec::new();
    for al in [1.0, 2.0, 4.0, 8.0, 12.0] {
        let pts = (-40..=40)
            .map(|i| {
                let f = p.forces_combined(&at(fz, f64::from(i) * 0.01, al));
                (f.fy_n, f.fx_n)
            })
            .collect();
        ellipse.push(Series::new(format!("α = {al}°, κ −0.4…0.4"), pts));
    }
    for k in [0.02, 0.05, 0.1, -0.05] {
        let pts = (-60..=60)
            .map(|i| {
                let f = p.forces_combined(&at(fz, k, f64::from(i) * 0.25));
                (f.fy_n, f.fx_n)
            })
            .collect();
        ellipse.push(Series::new(format!("κ = {k}, α −15…15°"), pts));
    }
    line_plot(
        &dir.join("friction_ellipse.png"),
        &format!("Friction ellipse, combined slip, Fz = {fz:.0} N{cam}"),
        "Fy [N]",
        "Fx [N]",
        &ellipse,
        &[],
    )?;
    println!(
        "{}: {} lateral and {} longitudinal points at {} loads; wrote {}",
        p.description,
        lateral.len(),
        longitudinal.len(),
        a.loads_n.len(),
        dir.display()
    );
    Ok(())
}
