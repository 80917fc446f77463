//! `vsasim shim`: the annular plate solution on its own.

use clap::Args;
use serde::Serialize;

use crate::damper::AnnularPlate;

/// Arguments of `vsasim shim`.
#[derive(Debug, Args)]
pub struct ShimArgs {
    /// Clamped inner radius, mm.
    #[arg(long)]
    inner_radius_mm: f64,
    /// Free outer radius, mm.
    #[arg(long)]
    outer_radius_mm: f64,
    /// Thickness (or equivalent thickness of a stack), mm.
    #[arg(long)]
    thickness_mm: f64,
    /// Uniform pressure over the annulus, MPa.
    #[arg(long)]
    pressure_mpa: f64,
    /// Young's modulus, GPa (default: spring steel).
    #[arg(long, default_value_t = 206.0)]
    youngs_modulus_gpa: f64,
    /// Poisson's ratio (default: spring steel).
    #[arg(long, default_value_t = 0.3)]
    poisson: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct ProfilePoint {
    radius_m: f64,
    deflection_m: f64,
    radial_stress_pa: f64,
}

#[derive(Serialize)]
struct ShimReport {
    inner_radius_m: f64,
    outer_radius_m: f64,
    thickness_m: f64,
    pressure_pa: f64,
    youngs_modulus_pa: f64,
    poisson_ratio: f64,
    flexural_rigidity_n_m: f64,
    outer_deflection_m: f64,
    max_radial_stress_pa: f64,
    profile: Vec<ProfilePoint>,
}

pub fn run(a: &ShimArgs) -> anyhow::Result<()> {
    super::check_positive("--inner-radius-mm", &[a.inner_radius_mm])?;
    super::check_positive("--outer-radius-mm", &[a.outer_radius_mm])?;
    super::check_positive("--thickness-mm", &[a.thickness_mm])?;
    super::check_positive("--youngs-modulus-gpa", &[a.youngs_modulus_gpa])?;
    if a.outer_radius_mm <= a.inner_radius_mm {
        anyhow::bail!(
            "--outer-radius-mm ({}) must exceed --inner-radius-mm ({})",
            a.outer_radius_mm,
            a.inner_radius_mm
        );
    }
    if !(a.poisson.is_finite() && a.poisson > -1.0 && a.poisson < 0.5) {
        anyhow::bail!(
            "--poisson {}: Poisson's ratio must lie in (-1, 0.5)",
            a.poisson
        );
    }
    if !a.pressure_mpa.is_finite() {
        anyhow::bail!("--pressure-mpa {}: not a finite number", a.pressure_mpa);
    }
    // Physical ranges of a damper's shims (the JSON would otherwise carry 1e-300 mm plates
    // and nulls for overflowed deflections).
    for (flag, v, lo, hi, why) in [
        (
            "--thickness-mm",
            a.thickness_mm,
            0.01,
            10.0,
            "shims are about 0.05 to 1 mm thick, stacks a few mm",
        ),
        (
            "--inner-radius-mm",
            a.inner_radius_mm,
            0.5,
            200.0,
            "damper shims have radii of a few mm to about 50 mm",
        ),
        (
            "--outer-radius-mm",
            a.outer_radius_mm,
            0.5,
            200.0,
            "damper shims have radii of a few mm to about 50 mm",
        ),
        (
            "--youngs-modulus-gpa",
            a.youngs_modulus_gpa,
            1.0,
            1000.0,
            "plastics about 2 GPa, spring steel 206 GPa",
        ),
        (
            "--pressure-mpa",
            a.pressure_mpa.abs(),
            0.0,
            100.0,
            "damper pressures reach a few tens of MPa (its magnitude)",
        ),
    ] {
        if !(lo..=hi).contains(&v) {
            anyhow::bail!("{flag} {v}: must lie in [{lo}, {hi}] ({why})");
        }
    }
    let plate = AnnularPlate {
        inner_radius_m: a.inner_radius_mm * 1e-3,
        outer_radius_m: a.outer_radius_mm * 1e-3,
        thickness_m: a.thickness_mm * 1e-3,
        youngs_modulus_pa: a.youngs_modulus_gpa * 1e9,
        poisson_ratio: a.poisson,
    };
    let s = plate.solve();
    let q = a.pressure_mpa * 1e6;
    let n = 20;
    let profile = (0..=n)
        .map(|i| {
            let r = plate.inner_radius_m
                + (plate.outer_radius_m - plate.inner_radius_m) * f64::from(i) / f64::from(n);
            ProfilePoint {
                radius_m: r,
                deflection_m: s.deflection_per_pa(r) * q,
                radial_stress_pa: s.radial_stress_per_pa(r) * q,
            }
        })
        .collect();
    let report = ShimReport {
        inner_radius_m: plate.inner_radius_m,
        outer_radius_m: plate.outer_radius_m,
        thickness_m: plate.thickness_m,
        pressure_pa: q,
        youngs_modulus_pa: plate.youngs_modulus_pa,
        poisson_ratio: plate.poisson_ratio,
        flexural_rigidity_n_m: plate.flexural_rigidity_n_m(),
        outer_deflection_m: (s.outer_deflection_per_pa() * q).abs(),
        max_radial_stress_pa: (s.max_radial_stress_per_pa() * q).abs(),
        profile,
    };
    // Kirchhoff plate theory is a small-deflection theory: beyond about the thickness the
    // plate carries load as a membrane and the linear answer is wrong (a 0.2 mm shim does
    // not deflect 1e5 mm).
    if report.outer_deflection_m > report.thickness_m {
        anyhow::bail!(
            "--pressure-mpa {}: the outer edge would deflect {:.4} mm, more than the {} mm thickness: the linear (small-deflection) plate theory of this model holds for deflections below the thickness; lower the pressure or thicken the shim",
            a.pressure_mpa,
            report.outer_deflection_m * 1e3,
            a.thickness_mm
        );
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "annular plate, inner edge clamped, outer edge free, uniform pressure {:.3} MPa",
            a.pressure_mpa
        );
        println!(
            "flexural rigidity D = {:.5} N·m",
            report.flexural_rigidity_n_m
        );
        println!(
            "outer-edge deflection = {:.4} mm",
            report.outer_deflection_m * 1e3
        );
        println!(
            "max radial stress = {:.1} MPa (at the clamped edge)",
            report.max_radial_stress_pa / 1e6
        );
        println!(
            "{:>10} {:>14} {:>18}",
            "r_mm", "deflection_mm", "radial_stress_mpa"
        );
        for p in &report.profile {
            println!(
                "{:10.3} {:14.5} {:18.2}",
                p.radius_m * 1e3,
                p.deflection_m * 1e3,
                p.radial_stress_pa / 1e6
            );
        }
    }
    Ok(())
}
