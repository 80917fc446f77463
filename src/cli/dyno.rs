//! `vsasim dyno …`: the damper bench.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};

use super::{check_positive, write_csv};
use crate::output::OutputDir;

/// What `dyno sensitivity` writes.
const SENSITIVITY_OUTPUTS: [&str; 4] = [
    "sensitivity.csv",
    "valve_opening.csv",
    "sensitivity_force.png",
    "sensitivity_fv.png",
];

/// Prepare a dyno command's output directory as `run` does (locked, its earlier outputs
/// removed, see [`OutputDir::prepare`]): the directory (held until the command ends) and
/// its path.
fn prepare(
    dir: &Path,
    outputs: &[&str],
    output_prefixes: &[&str],
) -> anyhow::Result<(OutputDir, std::path::PathBuf)> {
    let out = OutputDir::prepare(dir, outputs, output_prefixes)?;
    let path = out.dir().to_path_buf();
    Ok((out, path))
}
use crate::bench::{
    self, BenchMode, DEFAULT_VELOCITIES_M_S, FvPoint, SineTest, force_map, fv_curve,
    groove_sensitivity, linspace, mode_center_m, run_cycle,
};
use crate::damper::{
    BypassMode, Damper, DamperError, DamperSpec, DamperState, ValveTopology, VsaDamper, load_damper,
};
use crate::plot::{Band, Series, line_plot};

/// Default oil temperature of the bench, °C: damper test standards condition the damper
/// at room temperature (20 ± 2 °C in QC/T 545 and common OEM specifications).
pub const DEFAULT_OIL_TEMP_C: f64 = 20.0;

#[derive(Debug, Subcommand)]
pub enum DynoCommand {
    /// Force–velocity curve (gas-compensated peak forces) in hard or soft mode.
    Fv(FvArgs),
    /// Force–stroke loop of one sinusoidal test, with the diagnostics.
    Fs(FsArgs),
    /// Bypass groove diameter sensitivity inside the grooves (paper section 7).
    Sensitivity(SensitivityArgs),
    /// Force over a (position, velocity) grid, loadable as a 2-D damper map.
    Map(MapArgs),
    /// Reproduce the paper's Figs 5–7 (and the valve-topology comparison).
    Paper(PaperArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ModeArg {
    /// Piston outside the bypass grooves.
    Hard,
    /// Piston inside the bypass grooves.
    Soft,
}

#[derive(Debug, Args)]
pub struct Common {
    /// Damper: vsa, passive_soft, passive_hard, linear:N_S_PER_M, MODE:FILE.toml,
    /// semi_active:LAW[:FILE] (its valve set by --command), or a damper .toml / F–V .csv
    /// file.
    damper: String,
    /// Oil temperature, °C.
    #[arg(long, default_value_t = DEFAULT_OIL_TEMP_C, allow_negative_numbers = true)]
    oil_temp_c: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct FvArgs {
    #[command(flatten)]
    common: Common,
    /// Test mode: where the stroke is placed relative to the grooves.
    #[arg(long, value_enum)]
    mode: ModeArg,
    /// Mid-stroke position, mm (overrides the mode's placement).
    #[arg(long, allow_negative_numbers = true)]
    center_mm: Option<f64>,
    /// Stroke (peak to peak), mm [default: 40 in hard mode, 30 in soft mode, the paper's].
    #[arg(long)]
    stroke_mm: Option<f64>,
    /// Test velocities, m/s, comma-separated [default: 0.05–0.8].
    #[arg(long, value_delimiter = ',')]
    velocities_m_s: Option<Vec<f64>>,
    /// Valve commands of a semi-active damper (0 hardest … 1 softest), comma-separated:
    /// one F–V curve each (`fv.csv` gains a `command` column).
    #[arg(long, value_delimiter = ',')]
    command: Option<Vec<f64>>,
}

#[derive(Debug, Args)]
pub struct FsArgs {
    #[command(flatten)]
    common: Common,
    /// Stroke (peak to peak), mm.
    #[arg(long)]
    stroke_mm: f64,
    /// Frequency, Hz.
    #[arg(long)]
    frequency_hz: f64,
    /// Mid-stroke position, mm [default: the middle of the bypass span, or 0].
    #[arg(long, allow_negative_numbers = true)]
    center_mm: Option<f64>,
}

#[derive(Debug, Args)]
pub struct SensitivityArgs {
    #[command(flatten)]
    common: Common,
    /// Equivalent groove diameters, mm, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    groove_diameter_mm: Vec<f64>,
    /// Stroke inside the grooves, mm.
    #[arg(long, default_value_t = 30.0)]
    stroke_mm: f64,
    /// Test velocities, m/s, comma-separated [default: 0.05–0.8].
    #[arg(long, value_delimiter = ',')]
    velocities_m_s: Option<Vec<f64>>,
}

#[derive(Debug, Args)]
pub struct MapArgs {
    #[command(flatten)]
    common: Common,
    /// Lowest position, mm [default: 30 mm below the bypass span].
    #[arg(long, allow_negative_numbers = true)]
    position_min_mm: Option<f64>,
    /// Highest position, mm [default: 30 mm above the bypass span].
    #[arg(long, allow_negative_numbers = true)]
    position_max_mm: Option<f64>,
    /// Number of positions.
    #[arg(long, default_value_t = 101)]
    positions: usize,
    /// Largest speed, m/s (the grid spans ±this).
    #[arg(long, default_value_t = 1.5)]
    max_velocity_m_s: f64,
    /// Number of velocities.
    #[arg(long, default_value_t = 61)]
    velocities: usize,
    /// Valve commands of a semi-active damper (0 hardest … 1 softest), comma-separated:
    /// one map each (`map.csv` gains a `command` column).
    #[arg(long, value_delimiter = ',')]
    command: Option<Vec<f64>>,
}

#[derive(Debug, Args)]
pub struct PaperArgs {
    /// VSA parameter file [default: the shipped Li 2018 file].
    #[arg(long)]
    damper_file: Option<PathBuf>,
    /// Oil temperature, °C.
    #[arg(long, default_value_t = DEFAULT_OIL_TEMP_C, allow_negative_numbers = true)]
    oil_temp_c: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(c: DynoCommand) -> anyhow::Result<()> {
    match c {
        DynoCommand::Fv(a) => fv(&a),
        DynoCommand::Fs(a) => fs(&a),
        DynoCommand::Sensitivity(a) => sensitivity(&a),
        DynoCommand::Map(a) => map(&a),
        DynoCommand::Paper(a) => paper(&a),
    }
}

fn check_temp(t: f64) -> anyhow::Result<()> {
    if !(t.is_finite() && (-40.0..=150.0).contains(&t)) {
        anyhow::bail!(
            "--oil-temp-c {t}: outside the range a damper oil model covers (-40 to 150 °C)"
        );
    }
    Ok(())
}

fn load(common: &Common) -> anyhow::Result<Box<dyn Damper>> {
    check_temp(common.oil_temp_c)?;
    let spec: DamperSpec = common.damper.parse()?;
    Ok(load_damper(&spec, common.oil_temp_c)?)
}

fn load_vsa(common: &Common) -> anyhow::Result<VsaDamper> {
    check_temp(common.oil_temp_c)?;
    let spec: DamperSpec = common.damper.parse()?;
    Ok(spec.load_vsa(common.oil_temp_c)?)
}

/// The `--command` list, checked against the damper (it needs a controllable valve).
fn commands(c: &Option<Vec<f64>>, damper: &dyn Damper) -> anyhow::Result<Option<Vec<f64>>> {
    let Some(c) = c else {
        return Ok(None);
    };
    if !damper.has_control_valve() {
        anyhow::bail!(
            "--command: {} has no controllable valve (use a semi_active:LAW damper, whose file has a [control_valve])",
            damper.name()
        );
    }
    if let Some(u) = c.iter().find(|u| !(0.0..=1.0).contains(*u)) {
        anyhow::bail!(
            "--command {u}: a valve command is its open fraction, 0 (hardest) to 1 (softest)"
        );
    }
    if c.is_empty() || c.len() > 50 {
        anyhow::bail!("--command takes 1 to 50 values");
    }
    Ok(Some(c.clone()))
}

fn velocities(v: &Option<Vec<f64>>) -> anyhow::Result<Vec<f64>> {
    let v = v.clone().unwrap_or_else(|| DEFAULT_VELOCITIES_M_S.to_vec());
    check_positive("--velocities-m-s", &v)?;
    if let Some(x) = v.iter().find(|x| **x > 5.0) {
        anyhow::bail!("--velocities-m-s {x}: a damper dyno tests up to 5 m/s");
    }
    Ok(v)
}

fn fv_rows(points: &[FvPoint]) -> impl Iterator<Item = Vec<f64>> + '_ {
    points
        .iter()
        .map(|p| vec![p.velocity_m_s, p.rebound_force_n, p.compression_force_n])
}

/// F–V points as a signed curve: compression plotted negative, as the paper does.
fn fv_signed(points: &[FvPoint]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = points
        .iter()
        .rev()
        .map(|p| (-p.velocity_m_s, -p.compression_force_n))
        .collect();
    v.extend(points.iter().map(|p| (p.velocity_m_s, p.rebound_force_n)));
    v
}

fn fv(a: &FvArgs) -> anyhow::Result<()> {
    let damper = load(&a.common)?;
    let mode = match a.mode {
        ModeArg::Hard => BenchMode::Hard,
        ModeArg::Soft => BenchMode::Soft,
    };
    let stroke_mm = a.stroke_mm.unwrap_or(match mode {
        BenchMode::Hard => 40.0,
        BenchMode::Soft => 30.0,
    });
    check_positive("--stroke-mm", &[stroke_mm])?;
    let stroke = stroke_mm * 1e-3;
    let center = match a.center_mm {
        Some(c) if c.is_finite() => c * 1e-3,
        Some(c) => anyhow::bail!("--center-mm {c}: not a finite number"),
        None => mode_center_m(damper.as_ref(), mode, stroke).map_err(anyhow::Error::msg)?,
    };
    crate::damper::check_stroke(damper.as_ref(), center, stroke)
        .map_err(|e| anyhow::anyhow!("--stroke-mm {stroke_mm}: {e}"))?;
    let vs = velocities(&a.velocities_m_s)?;
    if let Some(cmds) = commands(&a.command, damper.as_ref())? {
        return fv_family(a, damper.as_ref(), center, stroke, &vs, &cmds);
    }
    let (_out_dir, out) = prepare(&a.common.out, &["fv.csv", "fv.png"], &[])?;
    let pts = fv_curve(damper.as_ref(), center, stroke, &vs);
    write_csv(
        &out.join("fv.csv"),
        &["velocity_m_s", "rebound_force_n", "compression_force_n"],
        fv_rows(&pts),
    )?;
    let label = format!(
        "{} ({:?}, centre {:.1} mm, stroke {:.0} mm)",
        damper.name(),
        a.mode,
        center * 1e3,
        stroke_mm
    );
    line_plot(
        &out.join("fv.png"),
        &format!("F–V: {label}"),
        "velocity [m/s] (compression negative)",
        "damping force [N] (gas-compensated)",
        &[Series::new(damper.name(), fv_signed(&pts))],
        &[],
    )?;
    println!(
        "F–V {label}, oil {:.0} °C; static gas force {:.1} N subtracted",
        a.common.oil_temp_c,
        bench::static_force_n(damper.as_ref(), center)
    );
    println!(
        "{:>10} {:>12} {:>14}",
        "v [m/s]", "rebound [N]", "compression [N]"
    );
    for p in &pts {
        println!(
            "{:10.3} {:12.1} {:14.1}",
            p.velocity_m_s, p.rebound_force_n, p.compression_force_n
        );
    }
    println!(
        "wrote {} and {}",
        out.join("fv.csv").display(),
        out.join("fv.png").display()
    );
    Ok(())
}

/// `dyno fv --command`: one F–V curve per valve command.
fn fv_family(
    a: &FvArgs,
    damper: &dyn Damper,
    center: f64,
    stroke: f64,
    vs: &[f64],
    cmds: &[f64],
) -> anyhow::Result<()> {
    let (_out_dir, out) = prepare(&a.common.out, &["fv.csv", "fv.png"], &[])?;
    let mut rows = Vec::new();
    let mut series = Vec::new();
    println!(
        "F–V family of {} (centre {:.1} mm, stroke {:.0} mm, oil {:.0} °C), gas-compensated",
        damper.name(),
        center * 1e3,
        stroke * 1e3,
        a.common.oil_temp_c
    );
    println!(
        "{:>8} {:>10} {:>12} {:>14}",
        "command", "v [m/s]", "rebound [N]", "compression [N]"
    );
    for &u in cmds {
        let d = crate::damper::FixedCommand {
            inner: damper,
            command: u,
            oil_temperature_c: a.common.oil_temp_c,
            name: format!("command {u}"),
        };
        let pts = fv_curve(&d, center, stroke, vs);
        for p in &pts {
            println!(
                "{u:8.3} {:10.3} {:12.1} {:14.1}",
                p.velocity_m_s, p.rebound_force_n, p.compression_force_n
            );
            rows.push(vec![
                u,
                p.velocity_m_s,
                p.rebound_force_n,
                p.compression_force_n,
            ]);
        }
        series.push(Series::new(format!("command {u}"), fv_signed(&pts)));
    }
    write_csv(
        &out.join("fv.csv"),
        &[
            "command",
            "velocity_m_s",
            "rebound_force_n",
            "compression_force_n",
        ],
        rows,
    )?;
    line_plot(
        &out.join("fv.png"),
        &format!("F–V by valve command: {}", damper.name()),
        "velocity [m/s] (compression negative)",
        "damping force [N] (gas-compensated)",
        &series,
        &[],
    )?;
    println!(
        "wrote {} and {}",
        out.join("fv.csv").display(),
        out.join("fv.png").display()
    );
    Ok(())
}

/// The loop as CSV: kinematics, force, the damper's diagnostics and, for the hydraulic
/// model, every flow element's flow, pressure drop and open area.
fn loop_csv(path: &Path, damper: &dyn Damper, cycle: &[bench::LoopSample]) -> anyhow::Result<()> {
    let mut header: Vec<String> = ["time_s", "displacement_m", "velocity_m_s", "force_n"]
        .iter()
        .chain(DamperState::DIAGNOSTIC_COLUMNS.iter())
        .map(|s| s.to_string())
        .collect();
    let with_elements = damper.element_flows(0.0, 0.0).is_some();
    if with_elements {
        for e in crate::damper::ELEMENT_NAMES {
            header.push(format!("{e}_flow_m3_s"));
            header.push(format!("{e}_dp_pa"));
            header.push(format!("{e}_area_m2"));
        }
    }
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    write_csv(
        path,
        &header,
        cycle.iter().map(|s| {
            let mut r = vec![s.time_s, s.displacement_m, s.velocity_m_s, s.state.force_n];
            r.extend(s.state.diagnostics());
            if let Some(els) = damper.element_flows(s.displacement_m, s.velocity_m_s) {
                for e in els {
                    r.extend([e.flow_m3_s, e.dp_pa, e.area_m2]);
                }
            }
            r
        }),
    )
}

fn span_band(d: &dyn Damper, scale: f64) -> Vec<Band> {
    d.bypass_span_m()
        .map(|(lo, hi)| {
            vec![Band {
                from: lo * scale,
                to: hi * scale,
                label: "bypass open".into(),
                across_y: false,
            }]
        })
        .unwrap_or_default()
}

fn fs(a: &FsArgs) -> anyhow::Result<()> {
    let damper = load(&a.common)?;
    check_positive("--stroke-mm", &[a.stroke_mm])?;
    check_positive("--frequency-hz", &[a.frequency_hz])?;
    let center = match a.center_mm {
        Some(c) if c.is_finite() => c * 1e-3,
        Some(c) => anyhow::bail!("--center-mm {c}: not a finite number"),
        None => damper
            .bypass_span_m()
            .map_or(0.0, |(lo, hi)| 0.5 * (lo + hi)),
    };
    crate::damper::check_stroke(damper.as_ref(), center, a.stroke_mm * 1e-3)
        .map_err(|e| anyhow::anyhow!("--stroke-mm {}: {e}", a.stroke_mm))?;
    let v_peak = std::f64::consts::PI * a.frequency_hz * a.stroke_mm * 1e-3;
    if a.frequency_hz > 50.0 || v_peak > 5.0 {
        anyhow::bail!(
            "--frequency-hz {}: with --stroke-mm {} the peak velocity is {v_peak:.2} m/s; a damper dyno runs up to 50 Hz and 5 m/s (the flow laws are not validated beyond)",
            a.frequency_hz,
            a.stroke_mm
        );
    }
    let test = SineTest {
        center_m: center,
        stroke_m: a.stroke_mm * 1e-3,
        frequency_hz: a.frequency_hz,
    };
    let cycle = run_cycle(damper.as_ref(), &test, bench::SAMPLES_PER_CYCLE);
    let (_out_dir, out) = prepare(&a.common.out, &["fs.csv", "fs.png"], &[])?;
    loop_csv(&out.join("fs.csv"), damper.as_ref(), &cycle)?;
    let pts: Vec<(f64, f64)> = cycle
        .iter()
        .map(|s| (s.displacement_m * 1e3, s.state.force_n))
        .collect();
    line_plot(
        &out.join("fs.png"),
        &format!(
            "F–S: {}, stroke {:.0} mm at {:.2} Hz (v_max {:.3} m/s)",
            damper.name(),
            a.stroke_mm,
            a.frequency_hz,
            test.peak_velocity_m_s()
        ),
        "piston position [mm]",
        "force [N] (tension positive)",
        &[Series::new(damper.name(), pts)],
        &span_band(damper.as_ref(), 1e3),
    )?;
    let (fmin, fmax) = bench::force_range(&cycle);
    let work: f64 = cycle
        .windows(2)
        .map(|w| {
            0.5 * (w[0].state.force_n + w[1].state.force_n)
                * (w[1].displacement_m - w[0].displacement_m)
        })
        .sum();
    println!(
        "F–S {}: centre {:.1} mm, stroke {:.1} mm, {:.2} Hz, peak velocity {:.3} m/s",
        damper.name(),
        center * 1e3,
        a.stroke_mm,
        a.frequency_hz,
        test.peak_velocity_m_s()
    );
    println!(
        "max force {fmax:.1} N, min force {fmin:.1} N, energy dissipated per cycle {:.2} J",
        work.abs()
    );
    println!(
        "wrote {} and {}",
        out.join("fs.csv").display(),
        out.join("fs.png").display()
    );
    Ok(())
}

fn sensitivity(a: &SensitivityArgs) -> anyhow::Result<()> {
    if let Ok(DamperSpec::SemiActive { law, file }) = a.common.damper.parse::<DamperSpec>() {
        let vsa_file = crate::control::load_spec(
            &law,
            file.as_deref(),
            &crate::damper::shipped_path(crate::damper::DEFAULT_VSA_FILE),
        )?
        .damper_file;
        anyhow::bail!(
            "dyno sensitivity {}: the study varies a VSA's hydraulic parameters without a controller; give the VSA parameter file this semi-active damper drives instead ({})",
            a.common.damper,
            vsa_file.display()
        );
    }
    let vsa = load_vsa(&a.common).map_err(|e| match e.downcast_ref::<DamperError>() {
        Some(DamperError::WrongKind { spec, what, .. }) => anyhow::anyhow!(
            "dyno sensitivity {spec}: the study varies the VSA's hydraulic parameters (the bypass grooves' diameter, through its model of ports, valves, grooves and oil), and {spec} is {what}, which has none; it takes {}",
            crate::damper::VSA_NAMES
        ),
        _ => e,
    })?;
    check_positive("--groove-diameter-mm", &a.groove_diameter_mm)?;
    check_positive("--stroke-mm", &[a.stroke_mm])?;
    if let Some(&d) = a.groove_diameter_mm.iter().find(|d| **d > 10.0) {
        anyhow::bail!("--groove-diameter-mm {d}: bypass grooves are at most 10 mm across");
    }
    let center = vsa.bypass_span_m().map_or(0.0, |(lo, hi)| 0.5 * (lo + hi));
    crate::damper::check_stroke(&vsa, center, a.stroke_mm * 1e-3)
        .map_err(|e| anyhow::anyhow!("--stroke-mm {}: {e}", a.stroke_mm))?;
    let vs = velocities(&a.velocities_m_s)?;
    let (_out_dir, out) = prepare(&a.common.out, &SENSITIVITY_OUTPUTS, &[])?;
    let ds: Vec<f64> = a.groove_diameter_mm.iter().map(|d| d * 1e-3).collect();
    write_sensitivity(&vsa, &ds, a.stroke_mm * 1e-3, &vs, &out, "")?;
    Ok(())
}

fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn write_sensitivity(
    vsa: &VsaDamper,
    ds: &[f64],
    stroke: f64,
    vs: &[f64],
    out: &Path,
    prefix: &str,
) -> anyhow::Result<()> {
    let (rows, openings) = groove_sensitivity(vsa, ds, stroke, vs).map_err(anyhow::Error::msg)?;
    let sens = out.join(format!("{prefix}sensitivity.csv"));
    write_csv(
        &sens,
        &[
            "groove_diameter_mm",
            "velocity_m_s",
            "rebound_force_n",
            "compression_force_n",
        ],
        rows.iter().map(|r| {
            vec![
                r.groove_diameter_m * 1e3,
                r.point.velocity_m_s,
                r.point.rebound_force_n,
                r.point.compression_force_n,
            ]
        }),
    )?;
    let vo = out.join(format!("{prefix}valve_opening.csv"));
    write_csv(
        &vo,
        &[
            "groove_diameter_mm",
            "rebound_valve_opening_velocity_m_s",
            "compression_valve_opening_velocity_m_s",
        ],
        openings.iter().map(|o| {
            vec![
                o.groove_diameter_m * 1e3,
                opt(o.rebound_m_s),
                opt(o.compression_m_s),
            ]
        }),
    )?;
    // (a) force against diameter at a few velocities; (b) F–V per diameter.
    let picks: Vec<f64> = [0.1, 0.3, 0.52, 0.8]
        .into_iter()
        .filter(|p| vs.iter().any(|v| (v - p).abs() < 1e-9))
        .collect();
    let picks = if picks.is_empty() {
        vec![vs[vs.len() - 1]]
    } else {
        picks
    };
    let mut series_a = Vec::new();
    for &pv in &picks {
        let sel = |f: fn(&FvPoint) -> f64| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| (r.point.velocity_m_s - pv).abs() < 1e-9)
                .map(|r| (r.groove_diameter_m * 1e3, f(&r.point)))
                .collect()
        };
        series_a.push(Series::new(
            format!("rebound {pv} m/s"),
            sel(|p| p.rebound_force_n),
        ));
        series_a.push(Series::new(
            format!("compression {pv} m/s"),
            sel(|p| -p.compression_force_n),
        ));
    }
    line_plot(
        &out.join(format!("{prefix}sensitivity_force.png")),
        "Bypass groove diameter vs damping force (inside the grooves)",
        "equivalent groove diameter [mm]",
        "damping force [N] (compression negative)",
        &series_a,
        &[],
    )?;
    let series_b: Vec<Series> = ds
        .iter()
        .map(|&d| {
            let pts: Vec<FvPoint> = rows
                .iter()
                .filter(|r| (r.groove_diameter_m - d).abs() < 1e-12)
                .map(|r| r.point)
                .collect();
            Series::new(format!("d = {:.2} mm", d * 1e3), fv_signed(&pts))
        })
        .collect();
    line_plot(
        &out.join(format!("{prefix}sensitivity_fv.png")),
        "F–V inside the grooves for each groove diameter",
        "velocity [m/s] (compression negative)",
        "damping force [N]",
        &series_b,
        &[],
    )?;
    println!(
        "groove diameter sensitivity (inside the grooves, stroke {:.0} mm):",
        stroke * 1e3
    );
    println!(
        "{:>8} {:>26} {:>30}",
        "d [mm]", "rebound valve opens [m/s]", "compression valve opens [m/s]"
    );
    for o in &openings {
        println!(
            "{:8.2} {:26.4} {:30.4}",
            o.groove_diameter_m * 1e3,
            opt(o.rebound_m_s),
            opt(o.compression_m_s)
        );
    }
    println!("wrote {} and {}", sens.display(), vo.display());
    Ok(())
}

fn map(a: &MapArgs) -> anyhow::Result<()> {
    let damper = load(&a.common)?;
    check_positive("--max-velocity-m-s", &[a.max_velocity_m_s])?;
    if a.positions < 2 || a.velocities < 2 {
        anyhow::bail!("--positions and --velocities need at least 2 points each");
    }
    if a.positions > 10_001 || a.velocities > 10_001 {
        anyhow::bail!("--positions and --velocities take at most 10001 points each");
    }
    if a.max_velocity_m_s > 10.0 {
        anyhow::bail!(
            "--max-velocity-m-s {}: a damper map reaches at most 10 m/s",
            a.max_velocity_m_s
        );
    }
    let (lo, hi) = damper.bypass_span_m().unwrap_or((0.0, 0.0));
    let pmin = a.position_min_mm.map_or(lo - 0.03, |v| v * 1e-3);
    let pmax = a.position_max_mm.map_or(hi + 0.03, |v| v * 1e-3);
    if !(pmin.is_finite() && pmax.is_finite() && pmax > pmin) {
        anyhow::bail!("--position-max-mm must exceed --position-min-mm");
    }
    crate::damper::check_stroke(damper.as_ref(), 0.5 * (pmin + pmax), pmax - pmin)
        .map_err(|e| anyhow::anyhow!("--position-min-mm/--position-max-mm: {e}"))?;
    let commands_n = a.command.as_ref().map_or(1, Vec::len);
    crate::input::check_output_points(
        "--positions × --velocities × --command",
        a.positions as f64 * a.velocities as f64 * commands_n as f64,
        "rows of map.csv",
    )?;
    let xs = linspace(pmin, pmax, a.positions);
    let vs = linspace(-a.max_velocity_m_s, a.max_velocity_m_s, a.velocities);
    if let Some(cmds) = commands(&a.command, damper.as_ref())? {
        let (_out_dir, out) = prepare(&a.common.out, &["map.csv", "map.png"], &[])?;
        let mut rows = Vec::new();
        let mut series = Vec::new();
        let x_mid = 0.5 * (pmin + pmax);
        for &u in &cmds {
            let d = crate::damper::FixedCommand {
                inner: damper.as_ref(),
                command: u,
                oil_temperature_c: a.common.oil_temp_c,
                name: format!("command {u}"),
            };
            rows.extend(
                force_map(&d, &xs, &vs)
                    .into_iter()
                    .map(|(x, v, f)| vec![u, x, v, f]),
            );
            series.push(Series::new(
                format!("command {u}"),
                vs.iter().map(|&v| (v, d.force_n(x_mid, v))).collect(),
            ));
        }
        let path = out.join("map.csv");
        write_csv(
            &path,
            &["command", "position_m", "velocity_m_s", "force_n"],
            rows,
        )?;
        line_plot(
            &out.join("map.png"),
            &format!(
                "Force against velocity by valve command at {:.1} mm: {}",
                x_mid * 1e3,
                damper.name()
            ),
            "velocity [m/s]",
            "force [N]",
            &series,
            &[],
        )?;
        println!(
            "map of {} at commands {:?}: {} positions × {} velocities, long format command,position_m,velocity_m_s,force_n\nwrote {}",
            damper.name(),
            cmds,
            a.positions,
            a.velocities,
            path.display()
        );
        return Ok(());
    }
    let grid = force_map(damper.as_ref(), &xs, &vs);
    let (_out_dir, out) = prepare(&a.common.out, &["map.csv", "map.png"], &[])?;
    let path = out.join("map.csv");
    write_csv(
        &path,
        &["position_m", "velocity_m_s", "force_n"],
        grid.iter().map(|&(x, v, f)| vec![x, v, f]),
    )?;
    let series: Vec<Series> = [-0.6, -0.3, -0.1, 0.1, 0.3, 0.6]
        .into_iter()
        .map(|v| {
            Series::new(
                format!("v = {v} m/s"),
                xs.iter()
                    .map(|&x| (x * 1e3, damper.force_n(x, v)))
                    .collect(),
            )
        })
        .collect();
    line_plot(
        &out.join("map.png"),
        &format!("Force against position: {}", damper.name()),
        "piston position [mm]",
        "force [N]",
        &series,
        &span_band(damper.as_ref(), 1e3),
    )?;
    println!(
        "map of {}: {} positions ({:.1} to {:.1} mm) × {} velocities (±{} m/s), long format position_m,velocity_m_s,force_n",
        damper.name(),
        a.positions,
        pmin * 1e3,
        pmax * 1e3,
        a.velocities,
        a.max_velocity_m_s
    );
    println!("wrote {}", path.display());
    Ok(())
}

fn paper(a: &PaperArgs) -> anyhow::Result<()> {
    check_temp(a.oil_temp_c)?;
    let path = a
        .damper_file
        .clone()
        .unwrap_or_else(|| crate::damper::shipped_path(crate::damper::DEFAULT_VSA_FILE));
    let spec = DamperSpec::Vsa {
        path: path.clone(),
        mode: BypassMode::PositionSensitive,
    };
    let vsa = spec.load_vsa(a.oil_temp_c)?;
    let (_out_dir, out) = prepare(&a.out, &[], &["fig5", "fig6_", "fig7_", "topology_fv."])?;
    let v_nominal = 0.52;
    println!(
        "Reproducing Li et al. (2018) Figs 5–7 with {} at {:.0} °C oil",
        path.display(),
        a.oil_temp_c
    );

    // Fig. 5: F–S loops at the nominal 0.52 m/s peak velocity.
    let (lo, hi) = vsa.bypass_span_m().context("the VSA has no bypass span")?;
    let mid = 0.5 * (lo + hi);
    let cases = [
        (
            "fig5a_fs_outside_40mm",
            0.040,
            mode_center_m(&vsa, BenchMode::Hard, 0.040).map_err(anyhow::Error::msg)?,
            "outside the grooves, 40 mm",
        ),
        (
            "fig5b_fs_inside_30mm",
            0.030,
            mid,
            "inside the grooves, 30 mm",
        ),
        (
            "fig5c_fs_across_80mm",
            0.080,
            mid,
            "across both groove ends, 80 mm",
        ),
    ];
    for (name, stroke, center, what) in cases {
        let test = SineTest::for_peak_velocity(center, stroke, v_nominal);
        let cycle = run_cycle(&vsa, &test, bench::SAMPLES_PER_CYCLE);
        loop_csv(&out.join(format!("{name}.csv")), &vsa, &cycle)?;
        let pts: Vec<(f64, f64)> = cycle
            .iter()
            .map(|s| (s.displacement_m * 1e3, s.state.force_n))
            .collect();
        line_plot(
            &out.join(format!("{name}.png")),
            &format!(
                "Fig. 5: F–S {what} ({:.2} Hz, v_max 0.52 m/s)",
                test.frequency_hz
            ),
            "piston position [mm]",
            "force [N] (tension positive)",
            &[Series::new("VSA model", pts)],
            &span_band(&vsa, 1e3),
        )?;
        let (fmin, fmax) = bench::force_range(&cycle);
        println!("  Fig. 5 {what}: force {fmin:.0} to {fmax:.0} N");
    }

    // Fig. 6: F–V in both modes.
    let vs: Vec<f64> = linspace(0.05, 0.8, 16);
    let hard = fv_curve(
        &vsa,
        mode_center_m(&vsa, BenchMode::Hard, 0.040).map_err(anyhow::Error::msg)?,
        0.040,
        &vs,
    );
    let soft = fv_curve(&vsa, mid, 0.030, &vs);
    write_csv(
        &out.join("fig6_fv.csv"),
        &[
            "velocity_m_s",
            "hard_rebound_force_n",
            "hard_compression_force_n",
            "soft_rebound_force_n",
            "soft_compression_force_n",
        ],
        hard.iter().zip(&soft).map(|(h, s)| {
            vec![
                h.velocity_m_s,
                h.rebound_force_n,
                h.compression_force_n,
                s.rebound_force_n,
                s.compression_force_n,
            ]
        }),
    )?;
    line_plot(
        &out.join("fig6_fv.png"),
        "Fig. 6: F–V, hard (outside grooves) and soft (inside) modes",
        "velocity [m/s] (compression negative)",
        "damping force [N] (gas-compensated)",
        &[
            Series::new("hard mode", fv_signed(&hard)),
            Series::new("soft mode", fv_signed(&soft)),
        ],
        &[],
    )?;
    let h052 = fv_curve(
        &vsa,
        mode_center_m(&vsa, BenchMode::Hard, 0.040).map_err(anyhow::Error::msg)?,
        0.040,
        &[v_nominal],
    )[0];
    let s052 = fv_curve(&vsa, mid, 0.030, &[v_nominal])[0];
    println!(
        "  Fig. 6 at 0.52 m/s: hard {:.0} N rebound / {:.0} N compression; soft {:.0} / {:.0} N",
        h052.rebound_force_n,
        h052.compression_force_n,
        s052.rebound_force_n,
        s052.compression_force_n
    );

    // Fig. 7: groove diameter sensitivity.
    let ds: Vec<f64> = [0.8, 1.0, 1.2, 1.4, 1.6, 1.8]
        .iter()
        .map(|d| d * 1e-3)
        .collect();
    write_sensitivity(&vsa, &ds, 0.030, &DEFAULT_VELOCITIES_M_S, &out, "fig7_")?;

    // Valve topology near valve opening: continuous parallel form against the literal one.
    let mut lit = vsa.params().clone();
    lit.topology = ValveTopology::SeriesLiteral;
    let literal = VsaDamper::new(lit, BypassMode::Closed, a.oil_temp_c);
    let parallel = VsaDamper::new(vsa.params().clone(), BypassMode::Closed, a.oil_temp_c);
    let fine = linspace(0.0, 0.4, 401);
    let curve = |d: &VsaDamper| -> Vec<(f64, f64)> {
        let mut pts: Vec<(f64, f64)> = fine
            .iter()
            .rev()
            .map(|&v| (-v, d.hydraulic_force_n(0.0, -v)))
            .collect();
        pts.extend(fine.iter().map(|&v| (v, d.hydraulic_force_n(0.0, v))));
        pts
    };
    let (cp, cl) = (curve(&parallel), curve(&literal));
    write_csv(
        &out.join("topology_fv.csv"),
        &["velocity_m_s", "parallel_force_n", "series_literal_force_n"],
        cp.iter().zip(&cl).map(|(p, l)| vec![p.0, p.1, l.1]),
    )?;
    line_plot(
        &out.join("topology_fv.png"),
        "Valve topology near valve opening (hard mode, hydraulic force)",
        "velocity [m/s]",
        "hydraulic force [N]",
        &[
            Series::new("parallel notch + gap (default)", cp.clone()),
            Series::new("paper's literal series sum", cl.clone()),
        ],
        &[],
    )?;
    let jump = cp
        .windows(2)
        .zip(cl.windows(2))
        .map(|(p, l)| ((l[1].1 - l[0].1).abs(), (p[1].1 - p[0].1).abs()))
        .fold((0.0f64, 0.0f64), |acc, x| (acc.0.max(x.0), acc.1.max(x.1)));
    println!(
        "  topology: largest force step between 1 mm/s samples: literal series {:.0} N, parallel {:.1} N",
        jump.0, jump.1
    );
    println!("wrote the figures' CSV and PNG files to {}", out.display());
    Ok(())
}
