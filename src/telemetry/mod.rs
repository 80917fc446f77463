//! Rerun telemetry: a run observer that collects chassis and damper signals every step
//! into blocks of rows and hands each full block to a sender thread, which logs it to
//! Rerun as columns (`send_columns`) on a `sim_time` timeline (wall-clock log time off).
//! On a machine with a spare core the serialisation then overlaps the simulation. The
//! recording also holds the vehicle's URDF geometry, the road, tyre force arrows, the
//! metrics, and a blueprint that opens in a useful layout.
//!
//! Entity paths (`<run>`: the damper name of the run; one layout for `run` and `compare`):
//! `runs/<run>/vehicle/<body>` (pose of every rigid body, named after its URDF link;
//! `.../vehicle/chassis` is the chassis), `runs/<run>/vehicle/<body>/<link>_visual_<i>` (the
//! URDF visual geometry), `runs/<run>/vehicle/<chassis>/dampers`,
//! `runs/<run>/vehicle/tire_forces` (per corner the force and its road-plane part, see
//! [`tire_arrows`]), `runs/<run>/road/surface` (a mesh of the road around the driven path),
//! `plots/<group>/<quantity>/<run>` (one entity per quantity and run, a series per signal
//! and corner; see [`Group`]), `plots/groove_span_mm/<run>`, `metrics/<run>`,
//! `metrics/comparison`. Every plot entity carries, statically, the CSV column of each of
//! its series (`vsasim.csv_columns`, `vsasim.csv_scale`), which `tests/rerun/check_rrd.py`
//! uses to compare every series with `timeseries.csv`. The recording has a name and
//! properties (scenario, vehicle, road, dampers, vsasim version and git hash).

pub mod blueprint;
pub mod layout;
mod viewer;

pub use layout::LayoutSpec;

use std::path::PathBuf;
use std::sync::mpsc;
use std::thread::JoinHandle;

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::road::Road;
use crate::sim::{Observer, RunInfo, Sample};
use crate::vehicle::CornerOutput;
use crate::vehicle::VehicleWorld;
use crate::vehicle::urdf::LinkGeometry;

/// Where recordings go.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordingTarget {
    /// Save to this `.rrd` file.
    pub rrd: Option<PathBuf>,
    /// Start a Rerun viewer and stream to it.
    pub spawn: bool,
    /// Stream to a running viewer at this URL.
    pub connect: Option<String>,
}

impl RecordingTarget {
    /// Anything to record?
    pub fn any(&self) -> bool {
        self.rrd.is_some() || self.spawn || self.connect.is_some()
    }
}

struct Visual {
    entity: String,
    origin: ([f32; 3], [f32; 4]),
    geometry: LinkGeometry,
    rgba: Option<[f64; 4]>,
}

/// Open recording streams (one per sink), shared by the runs that log into them.
#[derive(Clone)]
pub struct Recorder {
    streams: Vec<RecordingStream>,
    /// What each stream goes to, in the order of `streams`.
    sinks: Vec<Sink>,
    /// The `.rrd` file being written under its temporary name, renamed into place by
    /// [`Recorder::flush`].
    staged: std::sync::Arc<std::sync::Mutex<Option<crate::output::Staged>>>,
    /// Removal of the recording file this one replaces, running in the background.
    replaced: std::sync::Arc<std::sync::Mutex<Replaced>>,
}

/// The background deletion of a replaced recording; waited for by `flush` or on drop.
struct Replaced(Option<JoinHandle<()>>);

impl Replaced {
    fn wait(&mut self) {
        if let Some(h) = self.0.take()
            && h.join().is_err()
        {
            eprintln!("warning: deleting the replaced recording failed");
        }
    }
}

impl Drop for Replaced {
    fn drop(&mut self) {
        self.wait();
    }
}

impl Recorder {
    /// Open the sinks of `target` for one recording.
    pub fn open(target: &RecordingTarget, recording_id: &str) -> anyhow::Result<Self> {
        // Move an existing recording aside and delete it off the main thread: truncating a
        // file of tens of MB whose pages are still being written back (the previous run's)
        // blocks for tens of ms.
        if let Some(p) = &target.rrd {
            // Never replace a directory, FIFO or device node (as root, `--rrd /dev/null`
            // would otherwise replace /dev/null); and clear what an interrupted run left.
            crate::output::check_output_place("--rrd", p)?;
            crate::output::clear_stale_partials(p);
        }
        let replaced = match &target.rrd {
            Some(p) if p.is_file() => {
                let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
                let aside = p.with_file_name(format!(
                    ".{}.replaced-{}",
                    name.unwrap_or_default(),
                    std::process::id()
                ));
                std::fs::rename(p, &aside).map_err(|e| {
                    anyhow::anyhow!("cannot replace the recording {}: {e}", p.display())
                })?;
                Some(
                    std::thread::Builder::new()
                        .name("rrd-replaced".into())
                        .spawn(move || {
                            if let Err(e) = std::fs::remove_file(&aside) {
                                eprintln!("warning: could not delete {}: {e}", aside.display());
                            }
                        })?,
                )
            }
            _ => None,
        };
        let staged = target.rrd.as_deref().map(crate::output::Staged::new);
        let (sinks, streams) = streams(target, staged.as_ref(), recording_id)?
            .into_iter()
            .unzip();
        Ok(Self {
            streams,
            sinks,
            staged: std::sync::Arc::new(std::sync::Mutex::new(staged)),
            replaced: std::sync::Arc::new(std::sync::Mutex::new(Replaced(replaced))),
        })
    }

    /// Send the layout (see [`layout`]): the first one, before the runs (`last` false), to
    /// live viewers only; the last one, with the data's axis ranges, to every sink. A
    /// blueprint of ~50 views is some hundreds of kB, which a file need not hold twice.
    pub fn send_blueprint(&self, spec: &LayoutSpec, last: bool) -> anyhow::Result<()> {
        let root = layout::layout(spec);
        let (entity, corners) = layout::camera_target(spec);
        for (rec, sink) in self.streams.iter().zip(&self.sinks) {
            if !last && *sink == Sink::File {
                continue;
            }
            // What the camera tracks: the viewer follows the centre of an entity's bounding
            // box and sets the chase distance from its size, so two invisible points on the
            // tracked car span the cars to keep in view.
            rec.log_static(
                entity.as_str(),
                &rerun::Points3D::new(corners)
                    .with_radii([0.001f32])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(0, 0, 0, 0)]),
            )?;
            blueprint::send(rec, &root)?;
        }
        Ok(())
    }

    /// Name the recording and set its properties (shown by the viewer's recording panel,
    /// read by `rerun rrd` tools): `properties` as `key = value` text under `vsasim`.
    pub fn send_properties(
        &self,
        name: &str,
        properties: &[(&'static str, String)],
    ) -> anyhow::Result<()> {
        let mut values = rerun::AnyValues::default();
        for (k, v) in properties {
            values = values.with_component::<rerun::components::Text>(*k, [v.as_str()]);
        }
        for rec in &self.streams {
            rec.send_recording_name(name)?;
            rec.send_property("vsasim", &values)?;
        }
        Ok(())
    }

    /// Log a markdown text (e.g. the comparison table) at `entity`.
    pub fn log_text(&self, entity: &str, markdown: &str) -> anyhow::Result<()> {
        for rec in &self.streams {
            rec.log_static(entity, &rerun::TextDocument::from_markdown(markdown))?;
        }
        Ok(())
    }

    /// Wait until everything is written, move the `.rrd` file into place (and wait for the
    /// replaced recording's deletion). A viewer that cannot be reached (`--spawn`,
    /// `--connect`) is reported as a warning: the run's other outputs do not depend on it.
    pub fn flush(&self) -> anyhow::Result<()> {
        for (rec, sink) in self.streams.iter().zip(&self.sinks) {
            match sink {
                Sink::File => rec.flush_blocking().map_err(|e| {
                    let dest = self
                        .staged
                        .lock()
                        .ok()
                        .and_then(|s| s.as_ref().map(|s| s.dest().to_path_buf()))
                        .unwrap_or_default();
                    crate::output::write_error(
                        &dest,
                        &anyhow::anyhow!("the recording's writer stopped ({e})"),
                    )
                })?,
                Sink::Viewer(what) => {
                    if let Err(e) = rec.flush_with_timeout(viewer::FLUSH) {
                        eprintln!(
                            "warning: {what}: the recording could not be delivered ({e}); the run's files are written all the same"
                        );
                    }
                }
            }
        }
        if let Some(staged) = self.staged.lock().ok().and_then(|mut s| s.take()) {
            staged.commit()?;
        }
        if let Ok(mut r) = self.replaced.lock() {
            r.wait();
        }
        Ok(())
    }
}

/// Colours of the runs, in run order: the PNGs' ([`crate::plot::RUN_COLORS`]).
pub use crate::plot::RUN_COLORS;

/// The colour of run `index`.
pub fn run_color(index: usize) -> [u8; 3] {
    RUN_COLORS[index % RUN_COLORS.len()]
}

/// The line width of run `index` in the plots, points: runs of different widths (the first
/// narrowest), so that a run drawn over a nearly identical one (the VSA and passive_soft
/// inside the grooves) leaves the other visible at its edges. Set on the run's plot
/// entities themselves, not per view.
pub fn run_line_width(index: usize) -> f32 {
    1.0 + 0.75 * index as f32
}

/// Largest rate of the 3-D scene (body poses, tyre arrows), Hz. The viewer draws at most
/// ~60 frames per second, and the motions drawn (body, wheel hop at 10–15 Hz) are resolved
/// at 100 Hz; the plots keep the full recording rate.
pub const SCENE_RATE_HZ: f64 = 50.0;

/// How a series' value is read from a step: the same expression as its CSV column (the
/// recording and `timeseries.csv` agree to the last bit, `tests/rerun/check_rrd.py`).
#[derive(Clone, Copy)]
pub(crate) enum Read {
    /// From each corner's output.
    Corner(fn(&CornerOutput) -> f64),
    /// From the sample (chassis, driver).
    Chassis(fn(&Sample) -> f64),
    /// From each corner's semi-active controller.
    Control(fn(&crate::control::ControlOutput) -> f64),
    /// Each corner's damping fade (see [`FADE_VELOCITY_M_S`]); no CSV column.
    Fade,
}

/// One plotted signal.
pub(crate) struct Signal {
    /// CSV column (`{c}` is the corner id, if per corner); empty if it has none.
    pub(crate) csv: &'static str,
    /// Scale from the CSV column to the plotted unit.
    pub(crate) scale: f64,
    /// Short name (legend, view lookup).
    pub(crate) name: &'static str,
    /// The smallest axis span a plot of it gets (in the plotted unit), so that a signal
    /// that barely moves (roll on a straight road) is not magnified into what looks like a
    /// response.
    pub(crate) min_span: f64,
    pub(crate) read: Read,
}

/// How often a group is recorded.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Rate {
    /// At the recording rate.
    Full,
    /// At most at [`BODY_RATE_HZ`] (the body's attitude: roll, pitch, sideslip, steering).
    Body,
    /// At [`SLOW_RATE_HZ`] (oil temperature, heat, fade: they change over minutes; the
    /// forward speed), shown over the whole run.
    Slow,
}

/// A group of plotted signals: one entity under `plots/` per run, of one quantity and
/// unit — a per-corner signal (a series per corner), or a few chassis signals of one unit
/// — so that an entity dragged into a new view brings only its own kind. Every entity
/// costs a 16-byte row id and an 8-byte time stamp per row; the slow signals' lower rate
/// and the recording's row budget ([`MAX_DEFAULT_ROWS`]) pay for them. The views pick
/// their series out of a group (the others transparent and unnamed) and set their own axis
/// range.
pub(crate) struct Group {
    /// Entity path under `plots/` (before `/<run>`).
    pub(crate) path: &'static str,
    pub(crate) signals: &'static [Signal],
    /// One series per signal and corner (signal-major), else one per signal.
    pub(crate) per_corner: bool,
    pub(crate) rate: Rate,
    /// The runs that record it.
    pub(crate) needs: Needs,
}

/// Which runs record a group.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Needs {
    /// Every run.
    All,
    /// Runs with a hydraulic damper (chamber pressures, bypass): a passive force law has
    /// none, and its constant zeros would cost as much as a signal.
    Hydraulic,
    /// Semi-active runs (the controllers' signals).
    SemiActive,
}

/// What a run's dampers provide, for the groups it records.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct RunKind {
    /// A hydraulic damper model (pressures, bypass fraction).
    pub hydraulic: bool,
    /// Semi-active (a controller per corner).
    pub semi_active: bool,
}

impl RunKind {
    /// Of these dampers.
    pub fn of(dampers: &[std::sync::Arc<dyn crate::damper::Damper>]) -> Self {
        Self {
            hydraulic: dampers
                .iter()
                .any(|d| d.bypass_span_m().is_some() || d.element_flows(0.0, 0.1).is_some()),
            semi_active: dampers.iter().any(|d| d.semi_active().is_some()),
        }
    }

    /// Does a run of this kind record `g`?
    pub(crate) fn records(&self, g: &Group) -> bool {
        match g.needs {
            Needs::All => true,
            Needs::Hydraulic => self.hydraulic,
            Needs::SemiActive => self.semi_active,
        }
    }
}

impl Group {
    /// Number of series for `corners` corners.
    pub(crate) fn series(&self, corners: usize) -> usize {
        self.signals.len() * if self.per_corner { corners } else { 1 }
    }

    /// The smallest axis span of series `series` for `corners` corners.
    pub(crate) fn min_span(&self, series: usize, corners: usize) -> f64 {
        let per = if self.per_corner { corners.max(1) } else { 1 };
        self.signals.get(series / per).map_or(0.0, |s| s.min_span)
    }

    /// Index of signal `name` (of corner `corner` for a per-corner group) among the series.
    pub(crate) fn index(&self, name: &str, corner: usize, corners: usize) -> usize {
        let i = self
            .signals
            .iter()
            .position(|s| s.name == name)
            .unwrap_or_else(|| panic!("no signal {name} in plots/{}", self.path));
        if self.per_corner {
            i * corners + corner
        } else {
            i
        }
    }

    /// Append this group's row of `s` (in series order) to `out`; `fade` per corner.
    fn push_row(&self, s: &Sample, fade: &[f64], out: &mut Vec<f64>) {
        for sig in self.signals {
            let k = sig.scale;
            match sig.read {
                Read::Corner(f) => out.extend(s.corners.iter().map(|c| f(c) * k)),
                Read::Chassis(f) => out.push(f(s) * k),
                Read::Control(f) => out.extend(
                    s.corners
                        .iter()
                        .map(|c| c.control.as_ref().map_or(f64::NAN, f) * k),
                ),
                Read::Fade => out.extend(fade.iter().map(|x| x * k)),
            }
        }
    }
}

/// Degrees per radian, as the CSV converts.
const DEG: f64 = 180.0 / std::f64::consts::PI;

macro_rules! corner_group {
    ($name:ident, $path:literal, $csv:literal, $scale:expr, $short:literal, $span:expr, $read:expr) => {
        pub(crate) const $name: Group = Group {
            path: $path,
            signals: &[Signal {
                csv: $csv,
                scale: $scale,
                name: $short,
                min_span: $span,
                read: Read::Corner($read),
            }],
            per_corner: true,
            rate: Rate::Full,
            needs: Needs::All,
        };
    };
}

corner_group!(
    POSITION,
    "damper/position_mm",
    "{c}_damper_position_m",
    1e3,
    "position_mm",
    5.0,
    |c| c.damper_position_m
);
corner_group!(
    VELOCITY,
    "damper/velocity_m_s",
    "{c}_damper_velocity_m_s",
    1.0,
    "velocity_m_s",
    0.05,
    |c| c.damper_velocity_m_s
);
corner_group!(
    FORCE,
    "damper/force_n",
    "{c}_damper_force_n",
    1.0,
    "force_n",
    100.0,
    |c| c.damper.force_n
);

/// A per-corner signal.
const fn corner_signal(
    csv: &'static str,
    scale: f64,
    name: &'static str,
    min_span: f64,
    read: fn(&CornerOutput) -> f64,
) -> Signal {
    Signal {
        csv,
        scale,
        name,
        min_span,
        read: Read::Corner(read),
    }
}

/// The bypass open fraction (hydraulic dampers).
pub(crate) const BYPASS: Group = Group {
    path: "damper/bypass_open_fraction",
    signals: &[corner_signal(
        "{c}_bypass_open_fraction",
        1.0,
        "bypass_open_fraction",
        0.2,
        |c| c.damper.bypass_open_fraction,
    )],
    per_corner: true,
    rate: Rate::Full,
    needs: Needs::Hydraulic,
};

/// Rebound and compression chamber pressures, MPa (hydraulic dampers).
pub(crate) const PRESSURE: Group = Group {
    path: "damper/pressure_mpa",
    signals: &[
        corner_signal(
            "{c}_rebound_chamber_pressure_pa",
            1e-6,
            "rebound_pressure_mpa",
            0.2,
            |c| c.damper.rebound_chamber_pressure_pa,
        ),
        corner_signal(
            "{c}_compression_chamber_pressure_pa",
            1e-6,
            "compression_pressure_mpa",
            0.2,
            |c| c.damper.compression_chamber_pressure_pa,
        ),
    ],
    per_corner: true,
    rate: Rate::Full,
    needs: Needs::Hydraulic,
};

/// The tyre's two slips per corner: longitudinal slip ratio [-] and slip angle [deg] (one
/// entity: every entity costs 24 bytes a row, and the two are read together).
pub(crate) const SLIP: Group = Group {
    path: "tire/slip",
    signals: &[
        corner_signal("{c}_slip_ratio", 1.0, "slip_ratio", 0.01, |c| c.tire.kappa),
        corner_signal("{c}_slip_angle_deg", 1.0, "slip_angle_deg", 0.2, |c| {
            c.tire.alpha_rad * DEG
        }),
    ],
    per_corner: true,
    rate: Rate::Full,
    needs: Needs::All,
};

/// Tyre forces Fz, Fx, Fy per corner, N.
pub(crate) const TIRE_FORCE: Group = Group {
    path: "tire/force_n",
    signals: &[
        corner_signal("{c}_tire_fz_n", 1.0, "fz_n", 200.0, |c| c.tire.fz_n),
        corner_signal("{c}_tire_fx_n", 1.0, "fx_n", 100.0, |c| c.tire.fx_n),
        corner_signal("{c}_tire_fy_n", 1.0, "fy_n", 100.0, |c| c.tire.fy_n),
    ],
    per_corner: true,
    rate: Rate::Full,
    needs: Needs::All,
};

macro_rules! chassis_signal {
    ($csv:literal, $short:literal, $span:expr, $read:expr) => {
        Signal {
            csv: $csv,
            scale: 1.0,
            name: $short,
            min_span: $span,
            read: Read::Chassis($read),
        }
    };
}

macro_rules! chassis_group {
    ($name:ident, $path:literal, [$($sig:expr),+ $(,)?]) => {
        pub(crate) const $name: Group = Group {
            path: $path,
            signals: &[$($sig),+],
            per_corner: false,
            rate: Rate::Full,
            needs: Needs::All,
        };
    };
}

chassis_group!(
    ACCEL,
    "chassis/accel_m_s2",
    [
        chassis_signal!("ax_m_s2", "ax_m_s2", 0.2, |s| s.accel_body_m_s2[0]),
        chassis_signal!("ay_m_s2", "ay_m_s2", 0.2, |s| s.accel_body_m_s2[1]),
        chassis_signal!("az_m_s2", "az_m_s2", 0.2, |s| s.accel_body_m_s2[2]),
        chassis_signal!("seat_az_m_s2", "seat_az_m_s2", 0.2, |s| s
            .seat_accel_body_m_s2[2]),
    ]
);
/// The body's attitude and the steering, at most at [`BODY_RATE_HZ`].
pub(crate) const ANGLE: Group = Group {
    path: "chassis/angle_deg",
    signals: &[
        chassis_signal!("roll_deg", "roll_deg", 0.2, |s| s.attitude_rad[0] * DEG),
        chassis_signal!("pitch_deg", "pitch_deg", 0.2, |s| s.attitude_rad[1] * DEG),
        chassis_signal!("sideslip_deg", "sideslip_deg", 0.2, |s| s.sideslip_rad()
            * DEG),
        chassis_signal!("steering_wheel_deg", "steering_wheel_deg", 2.0, |s| s
            .steering_wheel_rad
            * DEG),
    ],
    per_corner: false,
    rate: Rate::Body,
    needs: Needs::All,
};
chassis_group!(
    YAW_RATE,
    "chassis/yaw_rate_deg_s",
    [chassis_signal!(
        "yaw_rate_deg_s",
        "yaw_rate_deg_s",
        1.0,
        |s| s.rates_body_rad_s[2] * DEG
    ),]
);
/// Forward speed, at [`SLOW_RATE_HZ`]: the car's inertia makes it change over seconds, and
/// a single-series entity at the full rate costs 36 bytes a row for 8 of value.
pub(crate) const SPEED: Group = Group {
    path: "chassis/speed_m_s",
    signals: &[chassis_signal!("vx_m_s", "speed_m_s", 1.0, |s| s.velocity_body_m_s[0])],
    per_corner: false,
    rate: Rate::Slow,
    needs: Needs::All,
};

/// Oil temperature, per corner, at [`SLOW_RATE_HZ`].
pub(crate) const OIL_TEMP: Group = Group {
    path: "thermal/oil_temp_c",
    signals: &[Signal {
        csv: "{c}_oil_temp_c",
        scale: 1.0,
        name: "oil_temp_c",
        min_span: 2.0,
        read: Read::Corner(|c| {
            c.damper_thermal
                .map_or(c.damper.oil_temperature_c, |t| t.temperature_c)
        }),
    }],
    per_corner: true,
    rate: Rate::Slow,
    needs: Needs::All,
};

/// Energy dissipated in each damper and heat given to the air so far, kJ.
pub(crate) const HEAT: Group = Group {
    path: "thermal/energy_kj",
    signals: &[
        Signal {
            csv: "{c}_damper_energy_dissipated_j",
            scale: 1e-3,
            name: "energy_dissipated_kj",
            min_span: 1.0,
            read: Read::Corner(|c| c.damper_thermal.map_or(0.0, |t| t.energy_dissipated_j)),
        },
        Signal {
            csv: "{c}_damper_heat_rejected_j",
            scale: 1e-3,
            name: "heat_rejected_kj",
            min_span: 1.0,
            read: Read::Corner(|c| c.damper_thermal.map_or(0.0, |t| t.heat_rejected_j)),
        },
    ],
    per_corner: true,
    rate: Rate::Slow,
    needs: Needs::All,
};

/// Damping fade per corner (see [`FADE_VELOCITY_M_S`]).
pub(crate) const FADE: Group = Group {
    path: "thermal/damping_fade",
    signals: &[Signal {
        csv: "",
        scale: 1.0,
        name: "damping_fade",
        min_span: 0.05,
        read: Read::Fade,
    }],
    per_corner: true,
    rate: Rate::Slow,
    needs: Needs::All,
};

macro_rules! control_group {
    ($name:ident, $path:literal, $csv:literal, $short:literal, $span:expr, $read:expr) => {
        pub(crate) const $name: Group = Group {
            path: $path,
            signals: &[Signal {
                csv: $csv,
                scale: 1.0,
                name: $short,
                min_span: $span,
                read: Read::Control($read),
            }],
            per_corner: true,
            rate: Rate::Full,
            needs: Needs::SemiActive,
        };
    };
}

control_group!(
    VALVE_COMMAND,
    "control/valve_command",
    "{c}_valve_command",
    "valve_command",
    0.2,
    |k| k.valve_command
);
control_group!(
    VALVE_OPEN,
    "control/valve_open_fraction",
    "{c}_valve_open_fraction",
    "valve_open_fraction",
    0.2,
    |k| k.valve_open_fraction
);
control_group!(
    DEMANDED,
    "control/demanded_force_n",
    "{c}_demanded_force_n",
    "demanded_force_n",
    100.0,
    |k| k.demanded_force_n
);
control_group!(
    ACHIEVED,
    "control/achieved_force_n",
    "{c}_achieved_force_n",
    "achieved_force_n",
    100.0,
    |k| k.achieved_force_n
);
control_group!(
    EST_BODY_V,
    "control/est_body_velocity_m_s",
    "{c}_est_body_velocity_m_s",
    "est_body_velocity_m_s",
    0.05,
    |k| k.est_body_velocity_m_s
);
control_group!(
    EST_DAMPER_V,
    "control/est_damper_velocity_m_s",
    "{c}_est_damper_velocity_m_s",
    "est_damper_velocity_m_s",
    0.05,
    |k| k.est_damper_velocity_m_s
);

/// Every group a recording may hold, in the order of a block's scalar columns (a run
/// records those that apply to it, [`groups_for`]).
pub(crate) const GROUPS: [&Group; 20] = [
    &POSITION,
    &VELOCITY,
    &FORCE,
    &BYPASS,
    &PRESSURE,
    &TIRE_FORCE,
    &SLIP,
    &ACCEL,
    &ANGLE,
    &YAW_RATE,
    &SPEED,
    &OIL_TEMP,
    &HEAT,
    &FADE,
    &VALVE_COMMAND,
    &VALVE_OPEN,
    &DEMANDED,
    &ACHIEVED,
    &EST_BODY_V,
    &EST_DAMPER_V,
];

/// The groups a run of `kind` records.
pub(crate) fn groups_for(kind: RunKind) -> Vec<&'static Group> {
    GROUPS.iter().copied().filter(|g| kind.records(g)).collect()
}

/// The group that holds signal `name`.
pub(crate) fn group_of(name: &str) -> &'static Group {
    GROUPS
        .iter()
        .copied()
        .find(|g| g.signals.iter().any(|s| s.name == name))
        .unwrap_or_else(|| panic!("no plotted signal {name}"))
}

/// Rate of the slow signals (oil temperature, heat, damping fade, forward speed), Hz.
pub const SLOW_RATE_HZ: f64 = 10.0;

/// Largest rate of the body's attitude (roll, pitch, sideslip) and the steering-wheel
/// angle, Hz (the CSV's default rate). They are angles of a body of 1.4 t with its modes
/// at 1–2 Hz, and a driver's input: drawn through their 200 Hz samples they differ from
/// the step-rate data by at most 1.3 % of their range in the comfort, speed-bump and
/// sine-with-dwell runs, 5 % at the pothole's sideslip spike (0.015°); the yaw rate, which
/// a pothole jolts (35 % at 200 Hz), stays at the full rate. A run recorded more slowly
/// (`--rrd-rate-hz`, long runs) records them at its rate.
pub const BODY_RATE_HZ: f64 = 200.0;

/// Damper velocity of the damping fade, m/s (extension): the fade is the damper's force at
/// this velocity less its force at rest (the gas spring's), at the piston position of the
/// run's first recorded row and the oil temperature of the moment, over the same at the
/// first recorded temperature (1: none; [`fade_force_n`]).
pub const FADE_VELOCITY_M_S: f64 = 0.3;

/// The damping force of the fade: the force at [`FADE_VELOCITY_M_S`] less the force at
/// rest (the gas spring's, at the same temperature), at piston position `x_m` and oil
/// temperature `temp_c`, N.
pub fn fade_force_n(d: &dyn crate::damper::Damper, x_m: f64, temp_c: f64) -> f64 {
    (d.evaluate_at_temperature(x_m, FADE_VELOCITY_M_S, temp_c)
        .force_n
        - d.evaluate_at_temperature(x_m, 0.0, temp_c).force_n)
        .abs()
}

/// Default most rows of a run's recording: a longer run is recorded every n-th step,
/// the n that keeps it within this (about 30–40 MB a run; `--rrd-rate-hz` overrides).
pub const MAX_DEFAULT_ROWS: usize = 60_000;

/// Rows of one block.
#[derive(Default)]
struct Block {
    /// Times of the plot rows.
    times: Vec<f64>,
    /// Times of the body groups' rows ([`BODY_RATE_HZ`]).
    body_times: Vec<f64>,
    /// Times of the slow groups' rows.
    slow_times: Vec<f64>,
    /// Per plot entity, its series' values row after row.
    scalars: Vec<Vec<f64>>,
    /// Times of the scene rows.
    scene_times: Vec<f64>,
    poses: Vec<Vec<([f32; 3], [f32; 4])>>,
    /// Tyre force arrows, the corners' arrows row after row.
    arrows: Vec<([f32; 3], [f32; 3])>,
    /// Dampers (top mount, lower mount) and their colour, the corners' row after row.
    dampers: Vec<([[f32; 3]; 2], rerun::Color)>,
}

impl Block {
    /// Empty every column, keeping its allocation.
    fn clear(&mut self) {
        self.times.clear();
        self.body_times.clear();
        self.slow_times.clear();
        self.scalars.iter_mut().for_each(Vec::clear);
        self.scene_times.clear();
        self.poses.iter_mut().for_each(Vec::clear);
        self.arrows.clear();
        self.dampers.clear();
    }
}

/// Entity layout of one run in a recording.
#[derive(Clone)]
struct Layout {
    /// `runs/<name>/`.
    scene: String,
    /// The run's name, the last element of its plot entities.
    leaf: String,
    links: Vec<String>,
    /// Body and fixed offset of each of `links`, looked up once.
    link_bodies: Vec<(
        rapier3d_f64::prelude::RigidBodyHandle,
        rapier3d_f64::math::Pose,
    )>,
    corners: Vec<String>,
    /// The chassis link (the dampers are drawn in its frame).
    chassis_link: String,
    /// The groups recorded, one per scalar column.
    groups: Vec<&'static Group>,
    /// Plot entity (under `plots/`) and number of series it holds, one per scalar column.
    scalar_paths: Vec<(String, usize)>,
}

impl Layout {
    fn plot(&self, p: &str) -> String {
        plot_entity(p, &self.leaf)
    }
}

/// `value` as a markdown JSON code block (a run's metrics in a recording's text view).
pub fn json_markdown(value: &serde_json::Value) -> anyhow::Result<String> {
    Ok(format!(
        "```json\n{}\n```\n",
        serde_json::to_string_pretty(value)?
    ))
}

/// The entity-path element of run `name`: its characters other than ASCII letters, digits,
/// `_` and `-` replaced by `_` (a damper name such as `linear:2500` or
/// `passive_hard:dampers/x.toml` is not one path element). Legends and labels keep the name.
pub fn run_key(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The entity of plotted quantity `path` of run `run` (a [`run_key`]).
pub fn plot_entity(path: &str, run: &str) -> String {
    format!("plots/{path}/{run}")
}

/// The dampers' entity under scene `scene` (`runs/<run>/`): a child of the chassis link's,
/// drawn in its frame.
fn dampers_entity(scene: &str, chassis_link: &str) -> String {
    format!("{scene}vehicle/{chassis_link}/dampers")
}

/// The 3-D scene root of run `run`.
pub fn scene_root(run: &str) -> String {
    format!("runs/{run}")
}

/// Rows per block handed to the sender thread: every block is a chunk per entity, and a
/// chunk costs ~1.5 kB of a file whatever it holds (its schema, its row in the file's
/// manifest), ~25 kB a block for a full car's ~20 entities: 1.3 % of a block of 2000 rows,
/// 0.3 % of one of 10,000. The simulation runs at ~50× real time, so a live viewer still
/// gets a block about every 0.2 s of wall time.
/// Measured with `cargo bench --bench recording`: 500-row blocks cost clearly more time
/// (Rerun encodes every chunk with its own schema), 2000–10000 rows were within the noise
/// of each other.
pub const BLOCK_ROWS: usize = 10_000;

fn send_block(rec: &RecordingStream, l: &Layout, b: &Block) -> anyhow::Result<()> {
    if !b.scene_times.is_empty() {
        let column =
            rerun::TimeColumn::new_duration_secs("sim_time", b.scene_times.iter().copied());
        for (i, link) in l.links.iter().enumerate() {
            let e = format!("{}vehicle/{link}", l.scene);
            let tr = rerun::Transform3D::update_fields()
                .with_many_translation(b.poses[i].iter().map(|p| p.0))
                .with_many_quaternion(b.poses[i].iter().map(|p| rerun::Quaternion::from_xyzw(p.1)));
            rec.send_columns(e.as_str(), [column.clone()], tr.columns_of_unit_batches()?)?;
        }
        if !l.corners.is_empty() {
            // One entity, one arrow per corner and row.
            let e = format!("{}vehicle/tire_forces", l.scene);
            let a = rerun::Arrows3D::update_fields()
                .with_origins(b.arrows.iter().map(|a| a.0))
                .with_vectors(b.arrows.iter().map(|a| a.1));
            rec.send_columns(
                e.as_str(),
                [column.clone()],
                a.columns(std::iter::repeat_n(
                    2 * l.corners.len(),
                    b.scene_times.len(),
                ))?,
            )?;
            let e = dampers_entity(l.scene.as_str(), &l.chassis_link);
            let d = rerun::LineStrips3D::update_fields()
                .with_strips(b.dampers.iter().map(|d| d.0))
                .with_colors(b.dampers.iter().map(|d| d.1));
            rec.send_columns(
                e.as_str(),
                [column.clone()],
                d.columns(std::iter::repeat_n(l.corners.len(), b.scene_times.len()))?,
            )?;
        }
    }
    // One time column per block; its buffer is shared by every entity's chunk.
    send_scalars(rec, l, Rate::Full, &b.times, &b.scalars)?;
    send_scalars(rec, l, Rate::Body, &b.body_times, &b.scalars)
}

/// Send the rows of the groups of rate `rate`: `times`, and per group (in the layout's
/// order) its series' values row after row (the other groups' ignored).
fn send_scalars(
    rec: &RecordingStream,
    l: &Layout,
    rate: Rate,
    times: &[f64],
    scalars: &[Vec<f64>],
) -> anyhow::Result<()> {
    if times.is_empty() {
        return Ok(());
    }
    let column = rerun::TimeColumn::new_duration_secs("sim_time", times.iter().copied());
    for (((p, n), v), g) in l.scalar_paths.iter().zip(scalars).zip(&l.groups) {
        if g.rate != rate {
            continue;
        }
        rec.send_columns(
            l.plot(p).as_str(),
            [column.clone()],
            rerun::Scalars::new(v.iter().copied()).columns(std::iter::repeat_n(*n, times.len()))?,
        )?;
    }
    Ok(())
}

/// Most rows of the slow groups gathered before they are sent ([`SLOW_RATE_HZ`]: 10 s).
/// A block of [`BLOCK_ROWS`] holds only a few of their rows, and every chunk costs ~2 kB
/// of a file whatever it holds, so they are gathered across blocks.
pub const SLOW_BLOCK_ROWS: usize = 100;

/// The slow groups' rows, gathered across blocks by the sender thread.
#[derive(Default)]
struct SlowRows {
    times: Vec<f64>,
    /// Per group (the layout's order), its values row after row; empty for the others.
    scalars: Vec<Vec<f64>>,
}

impl SlowRows {
    /// Take the slow rows of `b`.
    fn append(&mut self, l: &Layout, b: &Block) {
        self.scalars.resize_with(b.scalars.len(), Vec::new);
        self.times.extend_from_slice(&b.slow_times);
        for ((mine, theirs), g) in self.scalars.iter_mut().zip(&b.scalars).zip(&l.groups) {
            if g.rate == Rate::Slow {
                mine.extend_from_slice(theirs);
            }
        }
    }

    /// Send what is gathered to `recs` and start again.
    fn send(&mut self, recs: &[RecordingStream], l: &Layout) -> anyhow::Result<()> {
        for rec in recs {
            send_scalars(rec, l, Rate::Slow, &self.times, &self.scalars)?;
        }
        self.times.clear();
        self.scalars.iter_mut().for_each(Vec::clear);
        Ok(())
    }
}

/// A run observer that records into a [`Recorder`].
pub struct RunTrace {
    /// Damper name of the run.
    pub name: String,
    /// Its entity-path element ([`run_key`]).
    key: String,
    color: [u8; 3],
    /// Its plot line width ([`run_line_width`]).
    line_width: f32,
    every: usize,
    scene_every: usize,
    /// Every how many steps the body groups are recorded (set from the step at init).
    body_every: usize,
    /// Every how many steps the slow groups are recorded (set from the step at init).
    slow_every: usize,
    count: usize,
    /// Per corner, the damper's mounts in the chassis link's frame (top, lower at design)
    /// and its travel per unit wheel travel; the chassis link.
    damper_mounts: Vec<([f64; 3], [f64; 3], f64)>,
    chassis_link: String,
    /// Events of the run (time, level, text), sent as a `TextLog` at `events/<run>`.
    events: Vec<(f64, &'static str, String)>,
    /// The groove exits and entries, listed with the events (thinned to fit, see
    /// [`thin_groove_events`]).
    groove_events: Vec<GrooveEvent>,
    /// Per corner: inside the grooves (bypass open), wheel off the ground, and the time of
    /// the last groove event (a piston near a groove end would otherwise log one per
    /// oscillation).
    corner_events: Vec<CornerEventState>,
    /// Largest |roll| so far and its time.
    peak_roll: (f64, f64),
    /// Dampers per corner (for the damping fade), and each corner's reference: piston
    /// position, oil temperature and force at the first slow row.
    dampers: Vec<std::sync::Arc<dyn crate::damper::Damper>>,
    fade_ref: Option<Vec<(f64, f64, f64)>>,
    fade: Vec<f64>,
    recorder: Recorder,
    layout: Option<Layout>,
    offset_y: f32,
    /// Where this trace draws the road mesh: sideways offsets from its own scene, m, one
    /// copy each (a comparison draws the first run's road once, under every car); empty:
    /// none.
    road_copies_y_m: Vec<f32>,
    block: Block,
    rows: usize,
    /// The driven path (x, y, heading), a point every [`PATH_STEP_M`], for the road surface.
    path: Vec<[f64; 3]>,
    /// Smallest and largest value of every series of every plot entity (in the order of
    /// the layout's `scalar_paths`), for the plots' axis ranges.
    ranges: Vec<Vec<(f64, f64)>>,
    /// Start and end of each corner's groove span, mm (logged at the end of the run).
    groove_mm: Option<Vec<f64>>,
    /// First and last recorded time, s.
    recorded_s: Option<(f64, f64)>,
    worker: Option<(mpsc::SyncSender<Block>, JoinHandle<anyhow::Result<()>>)>,
    /// Blocks the sender thread has finished with, for reuse (no fresh pages per block).
    spent: Option<mpsc::Receiver<Block>>,
}

/// A groove exit or entry of one corner's piston (listed at least
/// [`GROOVE_EVENT_GAP_S`] after the corner's last one).
#[derive(Clone, Debug, PartialEq)]
struct GrooveEvent {
    time_s: f64,
    corner: String,
    /// Back in the grooves (true) or out of them.
    inside: bool,
    position_mm: f64,
    /// Crossings of this corner since its last listed event that are not listed.
    unlisted_before: usize,
}

impl GrooveEvent {
    fn text(&self) -> String {
        let what = if self.inside {
            "piston back in the grooves (soft)"
        } else {
            "piston out of the grooves (hard)"
        };
        let text = format!("{}: {what}, at {:.1} mm", self.corner, self.position_mm);
        match self.unlisted_before {
            0 => text,
            1 => format!("{text} (1 crossing since the last listed one not listed)"),
            n => format!("{text} ({n} crossings since the last listed one not listed)"),
        }
    }
}

/// The groove events to list within `budget`: all of them if they fit, else each corner's
/// at least `gap` apart for the smallest `gap` of [`GROOVE_EVENT_GAP_S`] × 2^k that fits, the
/// crossings in between counted on the next listed one (so the list spans the whole run:
/// a 10-minute warm-up on a rough road is not cut off after its first seconds). Returns
/// the events and the gap used (None: all listed).
fn thin_groove_events(events: &[GrooveEvent], budget: usize) -> (Vec<GrooveEvent>, Option<f64>) {
    if events.len() <= budget {
        return (events.to_vec(), None);
    }
    let mut gap = GROOVE_EVENT_GAP_S;
    loop {
        gap *= 2.0;
        let mut last: std::collections::HashMap<&str, (f64, usize)> = Default::default();
        let mut kept = Vec::new();
        for e in events {
            let (t_last, pending) = last
                .entry(e.corner.as_str())
                .or_insert((f64::NEG_INFINITY, 0));
            if e.time_s - *t_last >= gap {
                kept.push(GrooveEvent {
                    unlisted_before: e.unlisted_before + *pending,
                    ..e.clone()
                });
                *t_last = e.time_s;
                *pending = 0;
            } else {
                *pending += 1 + e.unlisted_before;
            }
        }
        if kept.len() <= budget || gap > 1e9 {
            return (kept, Some(gap));
        }
    }
}

/// Per-corner state of the event detector.
struct CornerEventState {
    /// Inside the grooves (None: the damper has no bypass).
    in_groove: Option<bool>,
    lifted: bool,
    last_groove_event_s: f64,
    /// Groove crossings not listed since the last listed one.
    suppressed: usize,
}

/// A wheel has lifted at or below this tyre load, N.
pub const WHEEL_LIFT_N: f64 = 1.0;
/// A lifted wheel is back on the ground above this load, N.
pub const WHEEL_LAND_N: f64 = 50.0;
/// Least time between listed groove events of one corner, s (a rough road moves a piston
/// across a groove end many times a second).
pub const GROOVE_EVENT_GAP_S: f64 = 0.5;
/// Most events listed per run, about (past it, the list is thinned evenly through the
/// run; see [`thin_groove_events`]).
pub const MAX_EVENTS: usize = 400;

/// The instants of the standards, from a run's metrics: pointer and event text.
pub const METRIC_INSTANTS: &[(&str, &str)] = &[
    (
        "/handling/sine_with_dwell/beginning_of_steer_s",
        "FMVSS 126: beginning of steer (BOS)",
    ),
    (
        "/handling/sine_with_dwell/completion_of_steer_s",
        "FMVSS 126: completion of steer (COS); yaw-rate ratios at COS + 1.00 s and + 1.75 s",
    ),
    (
        "/handling/sine_with_dwell/peak_yaw_rate_time_s",
        "FMVSS 126: first peak of yaw rate",
    ),
    (
        "/handling/step_steer/t0_s",
        "ISO 7401: steering at 50 % of its step (t0)",
    ),
    (
        "/handling/fishhook/reversal_s",
        "NHTSA fishhook: steering reversal",
    ),
    (
        "/road_holding/corners/fl/first_wheel_lift_s",
        "fl: first wheel lift",
    ),
    (
        "/road_holding/corners/fr/first_wheel_lift_s",
        "fr: first wheel lift",
    ),
    (
        "/road_holding/corners/rl/first_wheel_lift_s",
        "rl: first wheel lift",
    ),
    (
        "/road_holding/corners/rr/first_wheel_lift_s",
        "rr: first wheel lift",
    ),
];

/// Spacing of the recorded driven path, m.
const PATH_STEP_M: f64 = 0.1;

impl RunTrace {
    /// Record run `name` (its colour: run `index`) into `recorder`: the plots every
    /// `every`-th step, the 3-D scene at most at [`SCENE_RATE_HZ`] (`scene_every`-th step,
    /// see [`scene_every`]); the scene under `runs/<name>/`, shifted sideways by `offset_y`
    /// metres, the plot entities ending in `/<name>`.
    pub fn new(
        name: impl Into<String>,
        index: usize,
        every: usize,
        scene_every: usize,
        recorder: Recorder,
        offset_y: f32,
    ) -> Self {
        let name: String = name.into();
        let every = every.max(1);
        Self {
            key: run_key(&name),
            name,
            color: run_color(index),
            line_width: run_line_width(index),
            every,
            scene_every: scene_every.max(every),
            body_every: every,
            slow_every: 1,
            count: 0,
            dampers: Vec::new(),
            events: Vec::new(),
            groove_events: Vec::new(),
            corner_events: Vec::new(),
            peak_roll: (0.0, 0.0),
            damper_mounts: Vec::new(),
            chassis_link: String::new(),
            fade_ref: None,
            fade: Vec::new(),
            recorder,
            layout: None,
            offset_y,
            road_copies_y_m: vec![0.0],
            block: Block::default(),
            rows: 0,
            path: Vec::new(),
            ranges: Vec::new(),
            groove_mm: None,
            recorded_s: None,
            worker: None,
            spent: None,
        }
    }

    /// Draw the road once for several runs of one scenario: under this run's car and
    /// under each of the cars `offsets_y_m` to the side (relative to this run's scene,
    /// m); an empty list draws none. Saves a mesh per run (about 0.8 MB for 30 s).
    pub fn with_road_copies(mut self, offsets_y_m: Vec<f32>) -> Self {
        self.road_copies_y_m = offsets_y_m;
        self
    }

    /// Add the instants a standard defines, read from the run's `metrics` (beginning and
    /// completion of steer, peak yaw rate, step-steer start, fishhook reversal, first
    /// wheel lifts), as events.
    pub fn add_metric_events(&mut self, metrics: &serde_json::Value) {
        for (pointer, what) in METRIC_INSTANTS {
            if let Some(t) = metrics.pointer(pointer).and_then(serde_json::Value::as_f64) {
                self.events.push((t, "INFO", (*what).to_string()));
            }
        }
        for side in ["left", "right"] {
            let p = format!("/handling/two_wheel_lift/{side}/first_lift_s");
            if let Some(t) = metrics.pointer(&p).and_then(serde_json::Value::as_f64) {
                self.events
                    .push((t, "WARN", format!("two-wheel lift: {side} side")));
            }
        }
        if let Some(v) = metrics
            .pointer("/handling/iso3888_2/cones_hit")
            .and_then(serde_json::Value::as_u64)
            .filter(|&n| n > 0)
        {
            self.events.push((
                self.recorded_s.map_or(0.0, |r| r.1),
                "WARN",
                format!("ISO 3888-2: {v} cone lane edge(s) hit (see metrics.json handling.iso3888_2.violations)"),
            ));
        }
    }

    /// Detect this step's events: groove exits and entries, wheel lift and landing, the
    /// peak roll.
    fn detect_events(&mut self, s: &Sample) {
        if self.corner_events.len() != s.corners.len() {
            self.corner_events = s
                .corners
                .iter()
                .map(|c| CornerEventState {
                    in_groove: c
                        .damper
                        .bypass_open_fraction
                        .is_finite()
                        .then_some(c.damper.bypass_open_fraction >= 0.5),
                    lifted: c.tire.fz_n <= WHEEL_LIFT_N,
                    last_groove_event_s: f64::NEG_INFINITY,
                    suppressed: 0,
                })
                .collect();
        }
        let roll = s.attitude_rad[0].to_degrees();
        if roll.abs() > self.peak_roll.0.abs() {
            self.peak_roll = (roll, s.time_s);
        }
        let ids = self
            .layout
            .as_ref()
            .map(|l| l.corners.clone())
            .unwrap_or_default();
        for ((c, e), id) in s.corners.iter().zip(&mut self.corner_events).zip(&ids) {
            let f = c.damper.bypass_open_fraction;
            if let Some(inside) = e.in_groove {
                // Hysteresis: out below a quarter open, in above three quarters.
                let now = if inside { f >= 0.25 } else { f > 0.75 };
                if now != inside {
                    e.in_groove = Some(now);
                    if s.time_s - e.last_groove_event_s >= GROOVE_EVENT_GAP_S {
                        self.groove_events.push(GrooveEvent {
                            time_s: s.time_s,
                            corner: id.clone(),
                            inside: now,
                            position_mm: c.damper_position_m * 1e3,
                            unlisted_before: std::mem::take(&mut e.suppressed),
                        });
                        e.last_groove_event_s = s.time_s;
                    } else {
                        e.suppressed += 1;
                    }
                }
            }
            let lifted = if e.lifted {
                c.tire.fz_n < WHEEL_LAND_N
            } else {
                c.tire.fz_n <= WHEEL_LIFT_N
            };
            if lifted != e.lifted {
                e.lifted = lifted;
                self.events.push((
                    s.time_s,
                    if lifted { "WARN" } else { "INFO" },
                    if lifted {
                        format!("{id}: wheel lifts off")
                    } else {
                        format!("{id}: wheel back on the ground")
                    },
                ));
            }
        }
    }

    /// Send the events (time order) as a `TextLog` at `events/<run>`.
    fn send_events(&mut self) -> anyhow::Result<()> {
        if self.peak_roll.0 != 0.0 {
            self.events.push((
                self.peak_roll.1,
                "INFO",
                format!("peak roll {:.2}°", self.peak_roll.0),
            ));
        }
        // The other events (wheel lift, the standards' instants) first; the groove events
        // share what is left of the list.
        self.events.sort_by(|a, b| a.0.total_cmp(&b.0));
        if self.events.len() > MAX_EVENTS {
            // Evenly through the run, not its first part.
            let n = self.events.len();
            let k = n.div_ceil(MAX_EVENTS - 1);
            let first = self.events.first().map_or(0.0, |e| e.0);
            self.events = std::mem::take(&mut self.events)
                .into_iter()
                .step_by(k)
                .collect();
            self.events.push((
                first,
                "WARN",
                format!("{n} wheel-lift and other events: every {k}th listed"),
            ));
        }
        let budget = MAX_EVENTS
            .saturating_sub(self.events.len())
            .max(MAX_EVENTS / 2);
        let (grooves, gap) = thin_groove_events(&self.groove_events, budget);
        if let Some(gap) = gap {
            let n: usize = self
                .groove_events
                .iter()
                .map(|e| 1 + e.unlisted_before)
                .sum();
            self.events.push((
                self.groove_events.first().map_or(0.0, |e| e.time_s),
                "INFO",
                format!(
                    "{n} groove crossings: each corner's listed at least {gap} s apart, the ones between counted on the next"
                ),
            ));
        }
        self.events
            .extend(grooves.iter().map(|e| (e.time_s, "INFO", e.text())));
        self.events.sort_by(|a, b| a.0.total_cmp(&b.0));
        if self.events.is_empty() {
            return Ok(());
        }
        let e = format!("events/{}", self.key);
        let times =
            rerun::TimeColumn::new_duration_secs("sim_time", self.events.iter().map(|e| e.0));
        let log = rerun::TextLog::update_fields()
            .with_many_text(
                self.events
                    .iter()
                    .map(|e| format!("{}: {}", self.name, e.2)),
            )
            .with_many_level(self.events.iter().map(|e| e.1));
        for rec in &self.recorder.streams {
            rec.send_columns(
                e.as_str(),
                [times.clone()],
                log.clone().columns_of_unit_batches()?,
            )?;
        }
        Ok(())
    }

    /// Number of recorded rows.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// No rows recorded?
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    fn new_block(&self) -> Block {
        if let Some(mut b) = self.spent.as_ref().and_then(|r| r.try_recv().ok()) {
            b.clear();
            return b;
        }
        let l = self.layout.as_ref().expect("initialised");
        let cap = BLOCK_ROWS;
        let scene_cap = cap / (self.scene_every / self.every).max(1) + 1;
        Block {
            times: Vec::with_capacity(cap),
            body_times: Vec::new(),
            slow_times: Vec::new(),
            scalars: l
                .scalar_paths
                .iter()
                .map(|(_, n)| Vec::with_capacity(cap * n))
                .collect(),
            scene_times: Vec::with_capacity(scene_cap),
            poses: vec![Vec::with_capacity(scene_cap); l.links.len()],
            arrows: Vec::with_capacity(scene_cap * 2 * l.corners.len()),
            dampers: Vec::with_capacity(scene_cap * l.corners.len()),
        }
    }

    /// Each corner's damping fade at this step (see [`FADE_VELOCITY_M_S`]); the first call
    /// sets the references.
    fn update_fade(&mut self, s: &Sample) {
        let temp = |c: &CornerOutput| {
            c.damper_thermal
                .map_or(c.damper.oil_temperature_c, |t| t.temperature_c)
        };
        let force = |d: &dyn crate::damper::Damper, x: f64, t: f64| fade_force_n(d, x, t);
        let refs = self.fade_ref.get_or_insert_with(|| {
            s.corners
                .iter()
                .zip(&self.dampers)
                .map(|(c, d)| {
                    let (x, t) = (c.damper_position_m, temp(c));
                    (x, t, force(d.as_ref(), x, t))
                })
                .collect()
        });
        for ((f, (c, d)), r) in self
            .fade
            .iter_mut()
            .zip(s.corners.iter().zip(&self.dampers))
            .zip(refs.iter())
        {
            // At the reference position: the oil's effect alone, not the grooves'.
            let now = force(d.as_ref(), r.0, temp(c));
            *f = if r.2 > 0.0 { now / r.2 } else { f64::NAN };
        }
    }

    fn hand_over(&mut self) -> anyhow::Result<()> {
        let fresh = self.new_block();
        let full = std::mem::replace(&mut self.block, fresh);
        if let Some((tx, _)) = &self.worker {
            tx.send(full)
                .map_err(|_| anyhow::anyhow!("the recording thread stopped"))?;
        }
        Ok(())
    }

    /// Log the run's metrics text (`metrics/<key>`, markdown, e.g. [`json_markdown`]) and
    /// wait for the sender thread; returns the value ranges of the recorded series. The
    /// recording is complete once its [`Recorder`] is flushed, which the recorder's owner
    /// does once for all its runs.
    pub fn finish(mut self, metrics_markdown: &str) -> anyhow::Result<SeriesRanges> {
        if let Some((tx, h)) = self.worker.take() {
            drop(tx);
            h.join()
                .map_err(|_| anyhow::anyhow!("the recording thread panicked"))??;
        }
        self.send_events()?;
        let e = format!("metrics/{}", self.key);
        for rec in &self.recorder.streams {
            rec.log_static(
                e.as_str(),
                &rerun::TextDocument::from_markdown(metrics_markdown),
            )?;
        }
        let mut out = SeriesRanges::new();
        if let Some(l) = &self.layout {
            for ((p, _), r) in l.scalar_paths.iter().zip(&self.ranges) {
                out.insert(p.clone(), r.clone());
            }
        }
        Ok(out)
    }

    /// The road surface around the driven path (and 10 m before, 30 m beyond it): a mesh
    /// strip ±[`ROAD_HALF_WIDTH_M`] wide,
    /// sampled from the road itself (roughness and obstacles included), coloured by height.
    fn log_road(&self, road: &dyn Road) -> anyhow::Result<()> {
        if self.path.len() < 2 || self.road_copies_y_m.is_empty() {
            return Ok(());
        }
        // Stations at least 0.3 m apart (short obstacles stay visible), at most ~2500.
        let stride = self.path.len().div_ceil(2500).max(3);
        let driven: Vec<[f64; 3]> = self
            .path
            .iter()
            .step_by(stride)
            .chain(self.path.last())
            .copied()
            .collect();
        // And the road on: 10 m before the start and 30 m past the end, straight on.
        let along = |p: [f64; 3], d: f64| [p[0] + d * p[2].cos(), p[1] + d * p[2].sin(), p[2]];
        let (first, last) = (driven[0], driven[driven.len() - 1]);
        let stations: Vec<[f64; 3]> = (1..=20)
            .rev()
            .map(|i| along(first, -0.5 * i as f64))
            .chain(driven)
            .chain((1..=60).map(|i| along(last, 0.5 * i as f64)))
            .collect();
        // Obstacles shorter than the stations' spacing (a 20 mm cleat between stations
        // 0.3 m apart) get stations of their own: where the road between two stations
        // has an edge (a step of more than 8 mm within 1 cm), stations every 2 cm (at
        // most 20,000 added).
        let stations = refine_stations(road, stations, 0.008, 0.02, 20_000);
        let n_lat = (2.0 * ROAD_HALF_WIDTH_M / 0.4).round() as usize + 1;
        let mut pos: Vec<[f32; 3]> = Vec::with_capacity(stations.len() * n_lat);
        let mut heights = Vec::with_capacity(stations.len() * n_lat);
        for p in &stations {
            let (s, c) = p[2].sin_cos();
            for j in 0..n_lat {
                let d =
                    -ROAD_HALF_WIDTH_M + 2.0 * ROAD_HALF_WIDTH_M * j as f64 / (n_lat - 1) as f64;
                let (x, y) = (p[0] - s * d, p[1] + c * d);
                let z = road.height_m(x, y);
                heights.push(z);
                pos.push([x as f32, y as f32, z as f32]);
            }
        }
        // Colour: height relative to the road's local level (the mean over ±10 m of path
        // across the strip), ±3 standard deviations of that (at least ±5 mm), from blue
        // (low) over grey to orange (high): roughness and obstacles show, the long
        // undulation does not drown them.
        let row_mean: Vec<f64> = heights
            .chunks(n_lat)
            .map(|r| r.iter().sum::<f64>() / r.len() as f64)
            .collect();
        let mut cum = vec![0.0; stations.len() + 1];
        let mut s_m = vec![0.0; stations.len()];
        for i in 0..stations.len() {
            cum[i + 1] = cum[i] + row_mean[i];
            if i > 0 {
                let (a, b) = (stations[i - 1], stations[i]);
                s_m[i] = s_m[i - 1] + (b[0] - a[0]).hypot(b[1] - a[1]);
            }
        }
        let level: Vec<f64> = (0..stations.len())
            .map(|i| {
                let lo = s_m.partition_point(|&s| s < s_m[i] - 10.0);
                let hi = s_m.partition_point(|&s| s <= s_m[i] + 10.0);
                (cum[hi] - cum[lo]) / (hi - lo) as f64
            })
            .collect();
        let dev: Vec<f64> = heights
            .iter()
            .enumerate()
            .map(|(k, h)| h - level[k / n_lat])
            .collect();
        let sd = (dev.iter().map(|d| d * d).sum::<f64>() / dev.len() as f64).sqrt();
        let span = (3.0 * sd).max(0.005);
        let colors: Vec<rerun::Color> = dev
            .iter()
            .map(|d| {
                let u = (d / span).clamp(-1.0, 1.0);
                let (lo, mid, hi) = (
                    [40.0, 90.0, 160.0],
                    [95.0, 95.0, 95.0],
                    [200.0, 120.0, 40.0],
                );
                let (a, b, t) = if u < 0.0 { (mid, lo, -u) } else { (mid, hi, u) };
                let m = |k: usize| (a[k] + (b[k] - a[k]) * t) as u8;
                rerun::Color::from_rgb(m(0), m(1), m(2))
            })
            .collect();
        let mut tris: Vec<[u32; 3]> = Vec::with_capacity(2 * stations.len() * n_lat);
        for i in 0..stations.len() - 1 {
            for j in 0..n_lat - 1 {
                let a = (i * n_lat + j) as u32;
                let b = a + n_lat as u32;
                tris.push([a, b, a + 1]);
                tris.push([a + 1, b, b + 1]);
            }
        }
        // The colour scale's legend: three labelled dots at the road's start, beside it.
        let legend = {
            let p = stations[0];
            let (sn, cs) = p[2].sin_cos();
            let d = ROAD_HALF_WIDTH_M + 0.5;
            let at = |k: f64| {
                let (x, y) = (p[0] - sn * d + cs * k, p[1] + cs * d + sn * k);
                [x as f32, y as f32, (road.height_m(x, y) + 0.3) as f32]
            };
            let mm = span * 1e3;
            rerun::Points3D::new([at(0.0), at(1.5), at(3.0)])
                .with_colors([
                    rerun::Color::from_rgb(40, 90, 160),
                    rerun::Color::from_rgb(95, 95, 95),
                    rerun::Color::from_rgb(200, 120, 40),
                ])
                .with_radii([0.15f32])
                .with_labels([
                    format!("road {mm:.0} mm below its local level"),
                    "road at its local level (mean over ±10 m)".to_string(),
                    format!("road {mm:.0} mm above"),
                ])
                .with_show_labels(true)
        };
        let e = format!("{}/road/surface", scene_root(&self.key));
        for rec in &self.recorder.streams {
            rec.log_static(
                e.as_str(),
                &rerun::Mesh3D::new(pos.clone())
                    .with_triangle_indices(tris.clone())
                    .with_vertex_colors(colors.clone()),
            )?;
            rec.log_static(
                format!("{}/road/legend", scene_root(&self.key)).as_str(),
                &legend,
            )?;
            if self.road_copies_y_m != [0.0] {
                rec.log_static(
                    e.as_str(),
                    &rerun::InstancePoses3D::new()
                        .with_translations(self.road_copies_y_m.iter().map(|&y| [0.0, y, 0.0])),
                )?;
            }
        }
        Ok(())
    }
}

/// `stations` (x, y, heading) with more between two neighbours wherever the road between
/// them (probed every half `step_m`) has an edge, a height step of more than `tol_m`
/// between neighbouring probes (an obstacle): stations every `step_m` there, at most
/// `max_added` in all.
pub(crate) fn refine_stations(
    road: &dyn Road,
    stations: Vec<[f64; 3]>,
    tol_m: f64,
    step_m: f64,
    max_added: usize,
) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(stations.len());
    let mut added = 0;
    for w in stations.windows(2) {
        let (a, b) = (w[0], w[1]);
        out.push(a);
        let ha = road.height_m(a[0], a[1]);
        let at = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2]];
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        // Probes every half step: an obstacle as short as the step is not missed.
        let probes = ((2.0 * len / step_m).ceil() as usize).clamp(1, 1000);
        // An edge: a height step of more than `tol_m` between neighbouring probes (a slope
        // of 0.8 at 2 cm steps; random roads and humps are far gentler at that scale).
        let mut prev = ha;
        let bumpy = (1..=probes).any(|i| {
            let p = at(i as f64 / probes as f64);
            let h = road.height_m(p[0], p[1]);
            let edge = (h - prev).abs() > tol_m;
            prev = h;
            edge
        });
        if bumpy && len > step_m {
            let n = ((len / step_m) as usize).min(max_added.saturating_sub(added));
            for i in 1..n {
                out.push(at(i as f64 / n as f64));
            }
            added += n.saturating_sub(1);
        }
    }
    out.extend(stations.last());
    out
}

/// Half width of the drawn road strip, m (a track of up to ~1.6 m and a margin).
pub const ROAD_HALF_WIDTH_M: f64 = 2.4;

/// Every how many steps the 3-D scene is recorded, for plots recorded every `every` steps
/// at step `dt_s` (a multiple of `every`, at most [`SCENE_RATE_HZ`]).
pub fn scene_every(every: usize, dt_s: f64) -> usize {
    rate_every(every, dt_s, SCENE_RATE_HZ)
}

/// Every how many steps something is recorded at most at `max_hz`, for plots recorded
/// every `every` steps at step `dt_s`: a multiple of `every`.
pub fn rate_every(every: usize, dt_s: f64, max_hz: f64) -> usize {
    let every = every.max(1);
    let k = (1.0 / (max_hz * dt_s * every as f64)).ceil().max(1.0) as usize;
    every * k
}

impl Observer for RunTrace {
    fn observe_init(
        &mut self,
        info: &RunInfo,
        world: &VehicleWorld,
        _road: &dyn Road,
    ) -> anyhow::Result<()> {
        let urdf = &world.config.urdf;
        let model = &world.model;
        let chassis_body = model.bodies[&world.config.chassis_link];
        // One pose per rigid body (links merged into a body keep their fixed offset, which
        // goes into the static transform of their visuals).
        let mut links: Vec<String> = urdf.links.keys().cloned().collect();
        links.sort();
        let owner_of = |l: &str| {
            model
                .owners
                .iter()
                .find(|o| model.bodies[*o] == model.bodies[l])
                .cloned()
                .unwrap_or_else(|| l.to_string())
        };
        let mut visuals = Vec::new();
        for l in &links {
            let owner = owner_of(l);
            let offset = model.link_offsets[l];
            let on_chassis = model.bodies[l] == chassis_body;
            for (i, v) in urdf.links[l].visuals.iter().enumerate() {
                visuals.push((
                    Visual {
                        entity: format!("{owner}/{l}_visual_{i}"),
                        origin: pose32(&(offset * v.origin)),
                        geometry: v.geometry.clone(),
                        rgba: v.rgba,
                    },
                    on_chassis,
                ));
            }
        }
        let mut owners: Vec<String> = model
            .owners
            .iter()
            .filter(|o| world.world.bodies[model.bodies[*o]].is_dynamic())
            .cloned()
            .collect();
        owners.sort();
        let corners: Vec<String> = info
            .corners
            .iter()
            .map(|c| c.as_str().to_string())
            .collect();
        let kind = RunKind::of(&world.dampers());
        let groups = groups_for(kind);
        let scalar_paths: Vec<(String, usize)> = groups
            .iter()
            .map(|g| (g.path.to_string(), g.series(corners.len())))
            .collect();
        self.slow_every = ((1.0 / (SLOW_RATE_HZ * info.dt_s)).round() as usize).max(1);
        self.body_every = rate_every(self.every, info.dt_s, BODY_RATE_HZ);
        self.dampers = world.dampers();
        self.chassis_link = world.config.chassis_link.clone();
        self.damper_mounts = damper_mounts(world);
        self.fade = vec![1.0; corners.len()];
        let link_bodies = owners
            .iter()
            .map(|l| {
                world
                    .link_body(l)
                    .ok_or_else(|| anyhow::anyhow!("recording: no rigid body carries link {l}"))
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let layout = Layout {
            scene: format!("{}/", scene_root(&self.key)),
            leaf: self.key.clone(),
            links: owners,
            link_bodies,
            corners: corners.clone(),
            chassis_link: world.config.chassis_link.clone(),
            groups: groups.clone(),
            scalar_paths,
        };
        let [r, g, b] = self.color;
        let run_color = rerun::Color::from_rgb(r, g, b);
        let mut groove = None;
        for rec in &self.recorder.streams {
            let mut labelled = false;
            rec.log_static(
                scene_root(&self.key).as_str(),
                &rerun::Transform3D::from_translation([0.0, self.offset_y, 0.0]),
            )?;
            for (v, on_chassis) in &visuals {
                let e = format!("{}vehicle/{}", layout.scene, v.entity);
                let pose = rerun::Transform3D::from_translation_rotation(
                    v.origin.0,
                    rerun::Quaternion::from_xyzw(v.origin.1),
                );
                // The body in the run's colour, the first box labelled with the run's name.
                let c = if *on_chassis {
                    run_color
                } else {
                    color(v.rgba)
                };
                let shape: Option<Box<dyn rerun::AsComponents>> = match &v.geometry {
                    LinkGeometry::Box { size_m } => {
                        let mut bx = rerun::Boxes3D::from_sizes([[
                            size_m[0] as f32,
                            size_m[1] as f32,
                            size_m[2] as f32,
                        ]])
                        .with_colors([c]);
                        if *on_chassis && !labelled {
                            bx = bx.with_labels([self.name.as_str()]).with_show_labels(true);
                            labelled = true;
                        }
                        Some(Box::new(bx))
                    }
                    // Wheels (and other cylinders) see-through: the tyre force arrows stand
                    // inside them, from the contact point.
                    LinkGeometry::Cylinder { radius_m, length_m }
                    | LinkGeometry::Capsule { radius_m, length_m } => Some(Box::new(
                        rerun::Cylinders3D::from_lengths_and_radii(
                            [*length_m as f32],
                            [*radius_m as f32],
                        )
                        .with_colors([see_through(c)]),
                    )),
                    LinkGeometry::Sphere { radius_m } => Some(Box::new(
                        rerun::Ellipsoids3D::from_radii([*radius_m as f32]).with_colors([c]),
                    )),
                    LinkGeometry::Mesh { .. } => None,
                };
                // Pose and shape in one row: one chunk per visual (a chunk costs ~2 kB of
                // a file whatever it holds).
                let mut row: Vec<&dyn rerun::AsComponents> = vec![&pose];
                row.extend(shape.as_deref());
                rec.log_static(e.as_str(), &row)?;
            }
            // The tyre forces: per corner the force (white) and its road-plane part
            // (magenta), logged with the poses.
            let [fr, fg, fb] = TIRE_FORCE_COLOR;
            let [pr, pg, pb] = TIRE_PLANE_FORCE_COLOR;
            let n = corners.len();
            rec.log_static(
                format!("{}vehicle/tire_forces", layout.scene).as_str(),
                &rerun::Arrows3D::update_fields()
                    .with_colors(
                        std::iter::repeat_n(rerun::Color::from_rgb(fr, fg, fb), n)
                            .chain(std::iter::repeat_n(rerun::Color::from_rgb(pr, pg, pb), n)),
                    )
                    .with_radii([TIRE_ARROW_RADIUS_M]),
            )?;
            // The dampers: a thick line between the mounts, its colour the bypass's state
            // (see [`bypass_color`]), logged with the poses.
            rec.log_static(
                dampers_entity(&layout.scene, &self.chassis_link).as_str(),
                &rerun::LineStrips3D::update_fields().with_radii([0.03f32]),
            )?;
            // Per plot entity: legend names, the run's colour, and which CSV column each
            // series is (tests/rerun/check_rrd.py checks every series against the CSV).
            for g in &groups {
                let mut cols = Vec::new();
                let mut scales = Vec::new();
                let mut names = Vec::new();
                for sig in g.signals {
                    let (csv, scale, signal) = (sig.csv, sig.scale, sig.name);
                    let targets: Vec<Option<&String>> = if g.per_corner {
                        corners.iter().map(Some).collect()
                    } else {
                        vec![None]
                    };
                    for c in targets {
                        match c {
                            Some(c) => {
                                cols.push(csv.replace("{c}", c));
                                names.push(format!("{} {c} {signal}", self.name));
                            }
                            None => {
                                cols.push(csv.to_string());
                                names.push(format!("{} {signal}", self.name));
                            }
                        }
                        scales.push(scale);
                    }
                }
                log_series_meta(
                    rec,
                    &layout.plot(g.path),
                    &names,
                    (run_color, self.line_width),
                    &cols,
                    &scales,
                )?;
            }
            // The groove span, start and end per corner: two rows (run start and end) draw
            // it as horizontal lines on the piston-position plots.
            if info.bypass_spans_m.iter().any(Option::is_some) {
                let e = layout.plot("groove_span_mm");
                let mut vals = Vec::new();
                let mut names = Vec::new();
                for (c, s) in corners.iter().zip(&info.bypass_spans_m) {
                    let (lo, hi) = s.map_or((f64::NAN, f64::NAN), |(a, b)| (a * 1e3, b * 1e3));
                    vals.extend([lo, hi]);
                    names.extend([format!("groove start {c}"), format!("groove end {c}")]);
                }
                rec.log_static(
                    e.as_str(),
                    &rerun::SeriesLines::new()
                        .with_names(names)
                        .with_colors([rerun::Color::from_rgb(150, 150, 150)])
                        .with_widths([1.0f32]),
                )?;
                // The two rows at the first and last recorded step, once the run is over
                // (a run that ends early, e.g. in a rollover, ends its lines there too).
                groove = Some(vals);
            }
        }
        self.groove_mm = groove;
        // Bounded: if the recording falls behind, the run waits for it instead of holding
        // every unsent block in memory (at most one waiting, one being sent, one filled).
        let (tx, rx) = mpsc::sync_channel::<Block>(1);
        let (tx_spent, rx_spent) = mpsc::channel::<Block>();
        let streams = self.recorder.streams.clone();
        let l = layout.clone();
        let handle = std::thread::Builder::new()
            .name("rerun-sender".into())
            .spawn(move || -> anyhow::Result<()> {
                let mut slow = SlowRows::default();
                for block in rx {
                    for rec in &streams {
                        send_block(rec, &l, &block)?;
                    }
                    slow.append(&l, &block);
                    if slow.times.len() >= SLOW_BLOCK_ROWS {
                        slow.send(&streams, &l)?;
                    }
                    // The recorder may already be finished; then the block is just dropped.
                    let _ = tx_spent.send(block);
                }
                slow.send(&streams, &l)
            })?;
        self.worker = Some((tx, handle));
        self.spent = Some(rx_spent);
        self.ranges = layout
            .scalar_paths
            .iter()
            .map(|(_, n)| vec![(f64::INFINITY, f64::NEG_INFINITY); *n])
            .collect();
        self.layout = Some(layout);
        self.block = self.new_block();
        Ok(())
    }

    fn observe_step(&mut self, s: &Sample, world: &VehicleWorld) -> anyhow::Result<()> {
        self.count += 1;
        let step = self.count - 1;
        let far = self
            .path
            .last()
            .is_none_or(|p| (s.position_m[0] - p[0]).hypot(s.position_m[1] - p[1]) >= PATH_STEP_M);
        if far {
            self.path
                .push([s.position_m[0], s.position_m[1], s.attitude_rad[2]]);
        }
        self.detect_events(s);
        let slow = step.is_multiple_of(self.slow_every);
        let plot = step.is_multiple_of(self.every);
        if !slow && !plot {
            return Ok(());
        }
        if slow {
            self.update_fade(s);
        }
        let layout = self.layout.as_ref().expect("initialised");
        let b = &mut self.block;
        if slow {
            b.slow_times.push(s.time_s);
        }
        if plot {
            self.recorded_s = Some((self.recorded_s.map_or(s.time_s, |r| r.0), s.time_s));
            b.times.push(s.time_s);
        }
        // A multiple of `every`: a body row is also a plot row.
        let body = step.is_multiple_of(self.body_every);
        if body {
            b.body_times.push(s.time_s);
        }
        // In the order of the layout's groups and of each group's signals (signal-major).
        for ((g, v), r) in layout
            .groups
            .iter()
            .zip(&mut b.scalars)
            .zip(&mut self.ranges)
        {
            let due = match g.rate {
                Rate::Full => plot,
                Rate::Body => body,
                Rate::Slow => slow,
            };
            if !due {
                continue;
            }
            g.push_row(s, &self.fade, v);
            debug_assert!(
                v.len() % r.len().max(1) == 0,
                "every group's row is complete"
            );
            let last = &v[v.len() - r.len()..];
            for (r, &x) in r.iter_mut().zip(last) {
                if x.is_finite() {
                    *r = (r.0.min(x), r.1.max(x));
                }
            }
        }
        if !plot {
            return Ok(());
        }
        if step.is_multiple_of(self.scene_every) {
            b.scene_times.push(s.time_s);
            for (i, (body, offset)) in layout.link_bodies.iter().enumerate() {
                b.poses[i].push(pose32(&(world.body_pose(*body) * *offset)));
            }
            // Per row: every corner's force, then every corner's road-plane part.
            let arrows: Vec<[TireArrow; 2]> = s.corners.iter().map(tire_arrows).collect();
            b.arrows.extend(arrows.iter().map(|a| a[0]));
            b.arrows.extend(arrows.iter().map(|a| a[1]));
            if let Some(chassis) = world.link_pose(&self.chassis_link) {
                // In the chassis link's frame (the entity is its child): the top mounts stay
                // put, and a row repeats most of the previous one's bytes.
                for (c, m) in s.corners.iter().zip(&self.damper_mounts) {
                    let f = |p: [f64; 3]| p.map(|x| x as f32);
                    let top = f(m.0);
                    // The lower mount moves with the wheel (its travel times the damper's
                    // motion ratio, along the chassis' vertical); a slider corner's is
                    // the wheel centre.
                    let lower = if m.2 > 0.0 {
                        let l = m.1;
                        f([l[0], l[1], l[2] + c.suspension_travel_m * m.2])
                    } else {
                        let q =
                            chassis.inverse() * rapier3d_f64::glamx::DVec3::from(c.wheel_center_m);
                        f([q.x, q.y, q.z])
                    };
                    b.dampers
                        .push(([top, lower], bypass_color(c.damper.bypass_open_fraction)));
                }
            }
        }
        self.rows += 1;
        if self.block.times.len() >= BLOCK_ROWS {
            self.hand_over()?;
        }
        Ok(())
    }

    fn observe_final(&mut self, road: &dyn Road) -> anyhow::Result<()> {
        if self.layout.is_some() {
            self.hand_over()?;
            self.log_road(road)?;
            // The driven path, for the top-down view.
            if self.path.len() >= 2 {
                let pts: Vec<[f32; 3]> = self
                    .path
                    .iter()
                    .map(|p| {
                        [
                            p[0] as f32,
                            p[1] as f32,
                            (road.height_m(p[0], p[1]) + 0.05) as f32,
                        ]
                    })
                    .collect();
                let [r, g, b] = self.color;
                for rec in &self.recorder.streams {
                    rec.log_static(
                        format!("{}/path", scene_root(&self.key)).as_str(),
                        &rerun::LineStrips3D::new([pts.clone()])
                            .with_colors([rerun::Color::from_rgb(r, g, b)])
                            .with_radii([0.02f32]),
                    )?;
                }
            }
            if let (Some(vals), Some((t0, t1)), Some(l)) =
                (&self.groove_mm, self.recorded_s, &self.layout)
            {
                let e = l.plot("groove_span_mm");
                let rows: Vec<f64> = vals.iter().chain(vals).copied().collect();
                for rec in &self.recorder.streams {
                    rec.send_columns(
                        e.as_str(),
                        [rerun::TimeColumn::new_duration_secs("sim_time", [t0, t1])],
                        rerun::Scalars::new(rows.iter().copied())
                            .columns([vals.len(), vals.len()])?,
                    )?;
                }
            }
        }
        Ok(())
    }
}

/// The colour of a damper drawn with bypass open fraction `f`: green when open (in the
/// grooves, soft) through yellow to red when shut (beyond them, hard); grey for a damper
/// without a bypass (NaN).
pub fn bypass_color(f: f64) -> rerun::Color {
    if !f.is_finite() {
        return rerun::Color::from_rgb(170, 170, 170);
    }
    let f = f.clamp(0.0, 1.0);
    let (r, g) = if f < 0.5 {
        (220.0, 60.0 + 2.0 * f * 150.0)
    } else {
        (220.0 - (f - 0.5) * 2.0 * 180.0, 210.0)
    };
    rerun::Color::from_rgb(r as u8, g as u8, 40)
}

/// Each corner's damper mounts in the chassis link's frame (the hardpoints shifted by the
/// hardpoint frame's origin in it): the top mount and the lower mount at design, and the
/// damper's travel per unit wheel travel (0 for a corner without hardpoints, whose damper
/// is drawn from 0.3 m above the wheel centre down to it).
fn damper_mounts(world: &VehicleWorld) -> Vec<([f64; 3], [f64; 3], f64)> {
    let chassis = world.link_pose(&world.config.chassis_link);
    let centers = world.wheel_centers();
    world
        .config
        .corners
        .iter()
        .enumerate()
        .map(|(i, c)| match &c.linkage {
            Some(l) => {
                // Hardpoints are in the vehicle frame (Chrono's: the front axle's centre at
                // wheel-centre height); the entity is in the chassis link's frame.
                let o = world.config.kinematics_origin_m;
                let (t, b) = (l.damper.chassis, l.damper.lower);
                (
                    [t.x + o[0], t.y + o[1], t.z + o[2]],
                    [b.x + o[0], b.y + o[1], b.z + o[2]],
                    c.motion_ratio.abs(),
                )
            }
            None => {
                let wc = centers.get(i).copied().unwrap_or_default();
                let local = chassis.map_or(wc, |p| p.inverse() * wc);
                (
                    [local.x, local.y, local.z + 0.3],
                    [local.x, local.y, local.z],
                    0.0,
                )
            }
        })
        .collect()
}

/// Scale of the tyre force arrows: newtons per metre of arrow (a 4 kN wheel load is 0.4 m,
/// a tenth of the car's length; a 1 g corner's 8 kN outer load 0.8 m).
pub const ARROW_N_PER_M: f64 = 10_000.0;

/// The scale of the tyre force arrows as a reviewer reads it (the 3-D view's title).
pub const ARROW_SCALE_LABEL: &str = "tyre forces: 1 m = 10 kN";

/// Colour of a tyre's force arrow: white, which no car (the runs' colours), damper (green
/// to red), road (grey, blue, orange) or the dark background is.
pub const TIRE_FORCE_COLOR: [u8; 3] = [255, 255, 255];

/// Colour of the arrow of a tyre force's road-plane part (longitudinal and lateral):
/// magenta, apart from the force's white and from the road.
pub const TIRE_PLANE_FORCE_COLOR: [u8; 3] = [255, 60, 255];

/// Radius of the tyre force arrows' shafts, m (5 cm: thicker than the dampers' 3 cm lines).
pub const TIRE_ARROW_RADIUS_M: f32 = 0.05;

/// Height of the road-plane arrow above the contact point, m: a shaft's radius and a
/// margin, so that the road mesh (linear between stations) does not bury it.
pub const TIRE_PLANE_ARROW_LIFT_M: f64 = 0.06;

/// An arrow: origin and vector, world, m.
pub type TireArrow = ([f32; 3], [f32; 3]);

/// A corner's two tyre force arrows ([`ARROW_N_PER_M`]): the tyre's force on the wheel
/// from its contact point, and the force's part in the road plane (longitudinal and
/// lateral, the turn's or the braking's) from [`TIRE_PLANE_ARROW_LIFT_M`] above the contact
/// point.
pub fn tire_arrows(c: &CornerOutput) -> [TireArrow; 2] {
    let v = |x: [f64; 3]| x.map(|x| (x / ARROW_N_PER_M) as f32);
    let p = c.contact_point_m;
    let f = c.tire_force_w_n;
    // The road's normal: from the contact point to the wheel centre (the contact point is
    // the wheel centre moved along the normal onto the road).
    let d = [0, 1, 2].map(|i| c.wheel_center_m[i] - p[i]);
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let n = if len > 1e-9 {
        d.map(|x| x / len)
    } else {
        [0.0, 0.0, 1.0]
    };
    let fn_ = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
    let plane = [0, 1, 2].map(|i| f[i] - fn_ * n[i]);
    let lifted = [0, 1, 2].map(|i| p[i] + TIRE_PLANE_ARROW_LIFT_M * n[i]);
    [
        (p.map(|x| x as f32), v(f)),
        (lifted.map(|x| x as f32), v(plane)),
    ]
}

/// Static series styling and CSV provenance of one plot entity.
fn log_series_meta(
    rec: &RecordingStream,
    entity: &str,
    names: &[String],
    (color, width): (rerun::Color, f32),
    csv_columns: &[String],
    csv_scales: &[f64],
) -> anyhow::Result<()> {
    // One row, one chunk (a chunk costs ~2 kB of a file whatever it holds).
    let style = rerun::SeriesLines::new()
        .with_names(names.iter().map(String::as_str))
        .with_colors(std::iter::repeat_n(color, names.len()))
        .with_widths(std::iter::repeat_n(width, names.len()));
    let provenance = rerun::AnyValues::default()
        .with_component::<rerun::components::Text>(
            "vsasim.csv_columns",
            csv_columns.iter().map(String::as_str),
        )
        .with_component::<rerun::components::Scalar>(
            "vsasim.csv_scale",
            csv_scales.iter().copied(),
        );
    rec.log_static(entity, &[&style as &dyn rerun::AsComponents, &provenance])?;
    Ok(())
}

fn pose32(p: &rapier3d_f64::math::Pose) -> ([f32; 3], [f32; 4]) {
    let t = p.translation;
    let q = p.rotation;
    (
        [t.x as f32, t.y as f32, t.z as f32],
        [q.x as f32, q.y as f32, q.z as f32, q.w as f32],
    )
}

/// `c` at most [`WHEEL_ALPHA`] opaque.
fn see_through(c: rerun::Color) -> rerun::Color {
    let [r, g, b, a] = c.to_array();
    rerun::Color::from_unmultiplied_rgba(r, g, b, a.min(WHEEL_ALPHA))
}

/// Opacity of the wheels (of 255): the tyre force arrows inside them show through.
pub const WHEEL_ALPHA: u8 = 90;

fn color(rgba: Option<[f64; 4]>) -> rerun::Color {
    let c = rgba.unwrap_or([0.6, 0.6, 0.6, 1.0]);
    rerun::Color::from_unmultiplied_rgba(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
        (c[3] * 255.0) as u8,
    )
}

/// Where a stream goes.
#[derive(Debug, Clone, PartialEq)]
enum Sink {
    /// The `.rrd` file.
    File,
    /// A viewer (`--spawn` or `--connect URL`), named as the flag.
    Viewer(String),
}

/// Does a server at gRPC `url` answer an HTTP/2 handshake (2 s per address)? An
/// unreachable or silent viewer is reported and skipped; one that stops answering during
/// the run is bounded by the viewer sink (see `viewer`).
fn viewer_reachable(url: &str) -> anyhow::Result<bool> {
    use std::net::ToSocketAddrs;
    let authority = url
        .split_once("://")
        .map_or(url, |(_, rest)| rest)
        .split('/')
        .next()
        .unwrap_or_default();
    let addrs: Vec<std::net::SocketAddr> = match authority.to_socket_addrs() {
        Ok(a) => a.collect(),
        Err(e) => anyhow::bail!("--connect {url}: cannot resolve `{authority}`: {e}"),
    };
    let ok = addrs.iter().any(viewer::answers_http2);
    if !ok {
        eprintln!(
            "warning: --connect {url}: no viewer answers at {authority} (nothing listens, or it does not answer an HTTP/2 handshake within 2 s); not streaming (the run's files are written all the same)"
        );
    }
    Ok(ok)
}

fn streams(
    target: &RecordingTarget,
    staged: Option<&crate::output::Staged>,
    recording_id: &str,
) -> anyhow::Result<Vec<(Sink, RecordingStream)>> {
    let b = || RecordingStreamBuilder::new("vsasim").recording_id(recording_id.to_string());
    let mut out = Vec::new();
    if let (Some(p), Some(staged)) = (&target.rrd, staged) {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
        }
        out.push((
            Sink::File,
            b().save(staged.tmp_path())
                .map_err(|e| anyhow::anyhow!("cannot write the recording {}: {e}", p.display()))?,
        ));
    }
    // Viewers are streamed to through the bounded sink (`viewer`): no wait on them,
    // during the run or at its end, is unbounded.
    let to_viewer = |url: &str, what: &str| -> anyhow::Result<RecordingStream> {
        let sink = viewer::BoundedViewerSink::new(url, what)?;
        b().set_sinks(vec![Box::new(sink) as Box<dyn rerun::sink::LogSink>])
            .map_err(|e| anyhow::anyhow!("{what}: {e}"))
    };
    if target.spawn {
        let port = rerun::spawn(&rerun::SpawnOptions::default()).map_err(|e| {
            anyhow::anyhow!("--spawn: could not start the Rerun viewer ({e}). Install one of the matching version, e.g. `pip install rerun-sdk==0.36.*` (it provides the `rerun` command), or use --rrd FILE and open it later")
        })?.port;
        out.push((
            Sink::Viewer("--spawn".into()),
            to_viewer(&format!("rerun+http://127.0.0.1:{port}/proxy"), "--spawn")?,
        ));
    }
    if let Some(url) = &target.connect
        && viewer_reachable(url)?
    {
        let what = format!("--connect {url}");
        out.push((Sink::Viewer(what.clone()), to_viewer(url, &what)?));
    }
    for (_, r) in &out {
        r.set_log_time_enabled(false);
    }
    Ok(out)
}

/// Per plot quantity (its path under `plots/`), the smallest and largest value of each
/// series over a run.
pub type SeriesRanges = std::collections::BTreeMap<String, Vec<(f64, f64)>>;

/// Merge the ranges of another run into `into`.
pub fn merge_ranges(into: &mut SeriesRanges, other: &SeriesRanges) {
    for (k, v) in other {
        let e = into
            .entry(k.clone())
            .or_insert_with(|| vec![(f64::INFINITY, f64::NEG_INFINITY); v.len()]);
        for (a, b) in e.iter_mut().zip(v) {
            *a = (a.0.min(b.0), a.1.max(b.1));
        }
    }
}

/// The extent (x min, x max, y min, y max) of the driven paths of `runs` (samples per
/// run, in run order), each shifted by its scene's sideways offset, m.
pub fn path_bounds_m<'a>(runs: impl IntoIterator<Item = &'a [Sample]>) -> Option<[f64; 4]> {
    let mut b: Option<[f64; 4]> = None;
    for (i, samples) in runs.into_iter().enumerate() {
        let dy = f64::from(run_offset_y_m(i));
        for s in samples {
            let (x, y) = (s.position_m[0], s.position_m[1] + dy);
            let e = b.get_or_insert([x, x, y, y]);
            *e = [e[0].min(x), e[1].max(x), e[2].min(y), e[3].max(y)];
        }
    }
    b
}

/// Sideways offset of run `index`'s scene in a recording, m (cars side by side, 5 m apart).
pub fn run_offset_y_m(index: usize) -> f32 {
    5.0 * index as f32
}

/// The recording properties of a run or comparison.
pub fn recording_properties(
    scenario: &crate::sim::Scenario,
    dampers: &[String],
) -> Vec<(&'static str, String)> {
    vec![
        ("scenario", scenario.name.clone()),
        ("scenario_file", scenario.path.display().to_string()),
        ("description", scenario.description.clone()),
        ("vehicle", scenario.vehicle.display().to_string()),
        ("road", scenario.road.display().to_string()),
        ("dampers", dampers.join(", ")),
        ("duration_s", format!("{}", scenario.duration_s)),
        ("dt_s", format!("{}", scenario.dt_s)),
        ("vsasim_version", env!("CARGO_PKG_VERSION").to_string()),
        ("git_hash", env!("VSASIM_GIT_HASH").to_string()),
    ]
}

impl LayoutSpec {
    /// The layout of these runs (one run, or a comparison in run order), with the text at
    /// entity `summary` beside the scene.
    pub fn for_runs(setups: &[&crate::sim::RunSetup], summary: &str) -> Self {
        let corners = setups
            .first()
            .map(|s| {
                s.vehicle
                    .corners
                    .iter()
                    .map(|c| c.id.as_str().to_string())
                    .collect()
            })
            .unwrap_or_default();
        Self {
            runs: setups.iter().map(|s| run_key(&s.damper_name)).collect(),
            labels: setups.iter().map(|s| s.damper_name.clone()).collect(),
            corners,
            groove_run: setups
                .iter()
                .find(|s| s.dampers.iter().any(|d| d.bypass_span_m().is_some()))
                .map(|s| run_key(&s.damper_name)),
            duration_s: setups.first().map_or(0.0, |s| s.scenario.duration_s),
            summary: summary.to_string(),
            offsets_y_m: (0..setups.len()).map(run_offset_y_m).collect(),
            groove_spans_mm: setups
                .iter()
                .find(|s| s.dampers.iter().any(|d| d.bypass_span_m().is_some()))
                .map(|s| {
                    s.dampers
                        .iter()
                        .map(|d| d.bypass_span_m().map(|(a, b)| (a * 1e3, b * 1e3)))
                        .collect()
                })
                .unwrap_or_default(),
            chassis_link: setups
                .first()
                .map_or_else(|| "chassis".into(), |s| s.vehicle.chassis_link.clone()),
            kinds: setups.iter().map(|s| RunKind::of(&s.dampers)).collect(),
            overview_corner: 0,
            path_bounds_m: None,
            flat_handling: setups.first().is_some_and(|s| {
                s.road.is_flat()
                    && !matches!(
                        s.scenario.steering,
                        crate::sim::SteeringSpec::Open(crate::driver::SteeringProgram::None)
                    )
            }),
            vehicle_half_m: setups
                .first()
                .and_then(|s| {
                    let link = s.vehicle.urdf.links.get(&s.vehicle.chassis_link)?;
                    link.visuals
                        .iter()
                        .filter_map(|v| match v.geometry {
                            LinkGeometry::Box { size_m } => Some(size_m),
                            _ => None,
                        })
                        .max_by(|a, b| (a[0] * a[1]).total_cmp(&(b[0] * b[1])))
                        .map(|b| b.map(|x| (0.5 * x) as f32))
                })
                .unwrap_or([2.2, 0.9, 0.3]),
            ranges: SeriesRanges::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{ARROW_N_PER_M, TIRE_PLANE_ARROW_LIFT_M, refine_stations, tire_arrows};
    use crate::road::Road;
    use crate::vehicle::CornerOutput;

    fn close(a: [f32; 3], b: [f64; 3]) -> bool {
        a.iter()
            .zip(b)
            .all(|(a, b)| (f64::from(*a) - b).abs() < 1e-6)
    }

    /// Issue 24: the arrows start at the contact patch, a 4 kN load is 0.4 m, and a
    /// turn's lateral force shows both in the force's lean and as its own arrow along the
    /// road, also on a slope (the road-plane part is perpendicular to the road's normal).
    #[test]
    fn tire_arrows_start_at_the_contact_patch_with_the_force_and_its_road_plane_part() {
        let c = CornerOutput {
            wheel_center_m: [10.0, 2.0, 0.31],
            contact_point_m: [10.0, 2.0, 0.0],
            tire_force_w_n: [500.0, 2500.0, 4000.0],
            ..CornerOutput::default()
        };
        let [force, plane] = tire_arrows(&c);
        assert!(close(force.0, [10.0, 2.0, 0.0]), "{force:?}");
        assert!(close(force.1, [0.05, 0.25, 0.4]), "{force:?}");
        assert!(
            (ARROW_N_PER_M - 10_000.0).abs() < 1e-9,
            "the scale the title names"
        );
        assert!(
            close(plane.0, [10.0, 2.0, TIRE_PLANE_ARROW_LIFT_M]),
            "{plane:?}"
        );
        assert!(close(plane.1, [0.05, 0.25, 0.0]), "{plane:?}");
        // A road sloping 10° about the x axis: the normal leans to -y.
        let (s, co) = 10f64.to_radians().sin_cos();
        let n = [0.0, -s, co];
        let sloped = CornerOutput {
            wheel_center_m: [0.31 * n[0], 0.31 * n[1], 0.31 * n[2]],
            contact_point_m: [0.0; 3],
            tire_force_w_n: [0.0, 1000.0 * co + 4000.0 * n[1], 1000.0 * s + 4000.0 * n[2]],
            ..CornerOutput::default()
        };
        let [_, plane] = tire_arrows(&sloped);
        let along_n: f64 = plane.1.iter().zip(n).map(|(a, b)| f64::from(*a) * b).sum();
        assert!(along_n.abs() < 1e-6, "{plane:?}");
        let len = plane
            .1
            .iter()
            .map(|x| f64::from(*x).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((len - 0.1).abs() < 1e-6, "the 1 kN lateral force: {len}");
    }

    /// The shipped 20 mm cleat lies between two stations 0.3 m apart (19.8 and 20.1 m);
    /// refined, the mesh has stations on it (issue 24: it was absent), and a flat stretch
    /// gets none.
    #[test]
    fn a_short_obstacle_gets_stations_of_its_own() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let road = crate::road::load_road(&root.join("roads/cleat_20mm.toml")).unwrap();
        let stations: Vec<[f64; 3]> = (0..100).map(|i| [0.3 * i as f64, 0.0, 0.0]).collect();
        let on = |s: &[[f64; 3]]| {
            s.iter()
                .filter(|p| road.height_m(p[0], p[1]) > 0.019)
                .count()
        };
        assert_eq!(on(&stations), 0, "the coarse stations miss the cleat");
        let refined = refine_stations(&road, stations.clone(), 0.008, 0.02, 20_000);
        assert!(on(&refined) >= 1, "no station on the cleat");
        // Only the stretch around the cleat is refined (15 stations 2 cm apart over 0.3 m).
        assert!(refined.len() <= stations.len() + 16, "{}", refined.len());
        assert!(refined.windows(2).all(|w| w[1][0] > w[0][0]), "in order");
    }
}

#[cfg(test)]
mod damper_drawing_tests {
    use crate::damper::DamperSpec;
    use crate::road::RoadModel;
    use crate::sim::{build_dampers, start_pose};
    use crate::vehicle::{VehicleConfig, VehicleWorld};

    /// Issue 24: each damper is drawn at the wheel it serves. The hardpoints are in the
    /// vehicle frame (front axle centre), the drawing in the chassis link's (the CoM,
    /// 1.37 m behind it on the sedan): the mounts must be shifted, or every damper stands
    /// a wheelbase's fraction behind its wheel (it stood 1.37 m back, on the road behind
    /// the car). Reference: the URDF's wheel centres, which the hardpoints do not derive.
    #[test]
    fn the_dampers_are_drawn_at_their_wheels_in_the_chassis_frame() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for vehicle in ["compact_sedan", "quarter_car"] {
            let cfg = VehicleConfig::load(&root.join(format!("vehicles/{vehicle}/vehicle.toml")))
                .unwrap();
            let dampers = build_dampers(&cfg, Some(&DamperSpec::Linear(3000.0)), false).unwrap();
            let road = RoadModel::flat();
            let world = VehicleWorld::new(cfg.clone(), dampers, start_pose(&cfg, &road, 0.0), 1e-3);
            let chassis = world.link_pose(&cfg.chassis_link).unwrap();
            let mounts = super::damper_mounts(&world);
            assert_eq!(mounts.len(), cfg.corners.len());
            for (i, (wc, (top, lower, _))) in world.wheel_centers().iter().zip(&mounts).enumerate()
            {
                let wc = chassis.inverse() * *wc;
                let horizontal =
                    |p: [f64; 3]| ((p[0] - wc.x).powi(2) + (p[1] - wc.y).powi(2)).sqrt();
                // A strut's lower mount sits on the upright, a wishbone's damper on the
                // lower arm: within 0.25 m of the wheel centre in plan view; the top
                // mount above the lower one, and within 0.4 m in plan view (struts lean).
                assert!(
                    horizontal(*lower) < 0.25,
                    "{vehicle} corner {i}: lower mount {lower:?}, wheel centre {wc:?}"
                );
                assert!(
                    horizontal(*top) < 0.4 && top[2] > lower[2] + 0.1,
                    "{vehicle} corner {i}: top mount {top:?}, lower {lower:?}, wheel {wc:?}"
                );
            }
        }
    }
}

#[cfg(test)]
mod event_tests {
    use super::{GROOVE_EVENT_GAP_S, GrooveEvent, thin_groove_events};

    fn crossings(events: &[GrooveEvent]) -> usize {
        events.iter().map(|e| 1 + e.unlisted_before).sum()
    }

    /// Issue 24: a long run's groove events are thinned through the whole run, not cut
    /// off after its first 400 (the warm-up's list ended at 6 s of 600): within the
    /// budget, each corner's listed events at least the gap apart, the last one near the
    /// run's end, and every crossing counted once (listed or counted on a listed one).
    #[test]
    fn groove_events_are_thinned_through_the_whole_run_and_every_crossing_is_counted() {
        let mut events = Vec::new();
        for k in 0..1200 {
            for (i, corner) in ["fl", "fr", "rl", "rr"].iter().enumerate() {
                events.push(GrooveEvent {
                    time_s: k as f64 * GROOVE_EVENT_GAP_S + 0.01 * i as f64,
                    corner: (*corner).to_string(),
                    inside: k % 2 == 0,
                    position_mm: 15.0,
                    unlisted_before: k % 3,
                });
            }
        }
        let (all, gap) = thin_groove_events(&events, events.len());
        assert_eq!((all.len(), gap), (events.len(), None));
        let (kept, gap) = thin_groove_events(&events, 300);
        let gap = gap.unwrap();
        assert!(kept.len() <= 300 && kept.len() > 150, "{} kept", kept.len());
        let last = kept.iter().map(|e| e.time_s).fold(0.0, f64::max);
        assert!(last > 600.0 - 2.0 * gap, "the list ends at {last} s of 600");
        for corner in ["fl", "fr", "rl", "rr"] {
            let t: Vec<f64> = kept
                .iter()
                .filter(|e| e.corner == corner)
                .map(|e| e.time_s)
                .collect();
            assert!(t.windows(2).all(|w| w[1] - w[0] >= gap - 1e-9));
        }
        // Crossings after a corner's last listed event are not on any listed one.
        let tail: usize = ["fl", "fr", "rl", "rr"]
            .iter()
            .map(|c| {
                let t_last = kept
                    .iter()
                    .filter(|e| e.corner == *c)
                    .map(|e| e.time_s)
                    .fold(f64::NEG_INFINITY, f64::max);
                crossings(
                    &events
                        .iter()
                        .filter(|e| e.corner == *c && e.time_s > t_last)
                        .cloned()
                        .collect::<Vec<_>>(),
                )
            })
            .sum();
        assert_eq!(crossings(&kept) + tail, crossings(&events));
        let second = kept.iter().find(|e| e.time_s >= gap).unwrap();
        assert!(
            second
                .text()
                .contains("crossings since the last listed one not listed")
        );
    }
}
