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
//! URDF visual geometry), `runs/<run>/vehicle/tire_forces` (one arrow per corner),
//! `runs/<run>/road/surface` (a mesh of the road around the driven path),
//! `plots/{damper, tire, chassis}/<run>` (one entity per signal group and run, a series per
//! signal and corner; see [`Group`]), `plots/groove_span_mm/<run>`, `metrics/<run>`,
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
                    .with_radii([0.0f32])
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
                Sink::File => rec
                    .flush_blocking()
                    .map_err(|e| anyhow::anyhow!("flushing the recording: {e}"))?,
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

/// Colours of the runs, in run order (Okabe–Ito, distinguishable with colour-blindness):
/// each run's car, labels, tyre arrows and plot lines carry its colour.
pub const RUN_COLORS: [[u8; 3]; 7] = [
    [230, 159, 0],
    [86, 180, 233],
    [204, 121, 167],
    [0, 158, 115],
    [213, 94, 0],
    [0, 114, 178],
    [240, 228, 66],
];

/// The colour of run `index`.
pub fn run_color(index: usize) -> [u8; 3] {
    RUN_COLORS[index % RUN_COLORS.len()]
}

/// Largest rate of the 3-D scene (body poses, tyre arrows), Hz. The viewer draws at most
/// ~60 frames per second, and the motions drawn (body, wheel hop at 10–15 Hz) are resolved
/// at 100 Hz; the plots keep the full recording rate.
pub const SCENE_RATE_HZ: f64 = 100.0;

/// A group of plotted signals: one entity under `plots/` (per run). A per-corner group holds
/// one series per signal and corner (signal-major: all corners of the first signal, then of
/// the second, …); the chassis group one per signal. Every entity costs a 16-byte row id and
/// an 8-byte time stamp per row, more than the value it carries and what dominated a
/// recording's size at full rate: three entities instead of the 45 of one per signal and
/// corner. The views pick their series out of a group (the others transparent and
/// unnamed) and set their own axis range, so signals of any unit and scale can share one.
pub(crate) struct Group {
    pub(crate) path: &'static str,
    /// Per signal: CSV column (`{c}` is the corner id, if per corner), scale from the CSV
    /// column to the plotted unit, short name, and the smallest axis span a plot of it
    /// gets (in the plotted unit), so that a signal that barely moves (roll on a straight
    /// road) is not magnified into what looks like a response.
    pub(crate) signals: &'static [(&'static str, f64, &'static str, f64)],
    pub(crate) per_corner: bool,
}

impl Group {
    /// Number of series for `corners` corners.
    pub(crate) fn series(&self, corners: usize) -> usize {
        self.signals.len() * if self.per_corner { corners } else { 1 }
    }

    /// The smallest axis span of series `series` for `corners` corners.
    pub(crate) fn min_span(&self, series: usize, corners: usize) -> f64 {
        let per = if self.per_corner { corners.max(1) } else { 1 };
        self.signals.get(series / per).map_or(0.0, |s| s.3)
    }

    /// Index of signal `name` (of corner `corner` for a per-corner group) among the series.
    pub(crate) fn index(&self, name: &str, corner: usize, corners: usize) -> usize {
        let i = self
            .signals
            .iter()
            .position(|s| s.2 == name)
            .unwrap_or_else(|| panic!("no signal {name} in plots/{}", self.path));
        if self.per_corner {
            i * corners + corner
        } else {
            i
        }
    }
}

/// The damper signals, per corner.
pub(crate) const DAMPER: Group = Group {
    path: "damper",
    signals: &[
        ("{c}_damper_position_m", 1e3, "position_mm", 5.0),
        ("{c}_damper_velocity_m_s", 1.0, "velocity_m_s", 0.05),
        ("{c}_damper_force_n", 1.0, "force_n", 100.0),
        ("{c}_bypass_open_fraction", 1.0, "bypass_open_fraction", 0.2),
        (
            "{c}_rebound_chamber_pressure_pa",
            1e-6,
            "rebound_pressure_mpa",
            0.2,
        ),
        (
            "{c}_compression_chamber_pressure_pa",
            1e-6,
            "compression_pressure_mpa",
            0.2,
        ),
        ("{c}_oil_temp_c", 1.0, "oil_temp_c", 2.0),
    ],
    per_corner: true,
};

/// The tyre signals, per corner.
pub(crate) const TIRE: Group = Group {
    path: "tire",
    signals: &[
        ("{c}_tire_fz_n", 1.0, "fz_n", 200.0),
        ("{c}_tire_fx_n", 1.0, "fx_n", 100.0),
        ("{c}_tire_fy_n", 1.0, "fy_n", 100.0),
        ("{c}_slip_ratio", 1.0, "slip_ratio", 0.01),
        ("{c}_slip_angle_deg", 1.0, "slip_angle_deg", 0.2),
    ],
    per_corner: true,
};

/// The chassis, seat and driver signals (body-frame accelerations, kinematic).
pub(crate) const CHASSIS: Group = Group {
    path: "chassis",
    signals: &[
        ("ax_m_s2", 1.0, "ax_m_s2", 0.2),
        ("ay_m_s2", 1.0, "ay_m_s2", 0.2),
        ("az_m_s2", 1.0, "az_m_s2", 0.2),
        ("seat_az_m_s2", 1.0, "seat_az_m_s2", 0.2),
        ("roll_deg", 1.0, "roll_deg", 0.2),
        ("pitch_deg", 1.0, "pitch_deg", 0.2),
        ("steering_wheel_deg", 1.0, "steering_wheel_deg", 2.0),
        ("yaw_rate_deg_s", 1.0, "yaw_rate_deg_s", 1.0),
        ("vx_m_s", 1.0, "speed_m_s", 1.0),
    ],
    per_corner: false,
};

/// Every group, in the order of a block's scalar columns.
pub(crate) const GROUPS: [&Group; 3] = [&DAMPER, &TIRE, &CHASSIS];

/// Rows of one block.
#[derive(Default)]
struct Block {
    /// Times of the plot rows.
    times: Vec<f64>,
    /// Per plot entity, its series' values row after row.
    scalars: Vec<Vec<f64>>,
    /// Times of the scene rows.
    scene_times: Vec<f64>,
    poses: Vec<Vec<([f32; 3], [f32; 4])>>,
    /// Tyre force arrows, the corners' arrows row after row.
    arrows: Vec<([f32; 3], [f32; 3])>,
}

impl Block {
    /// Empty every column, keeping its allocation.
    fn clear(&mut self) {
        self.times.clear();
        self.scalars.iter_mut().for_each(Vec::clear);
        self.scene_times.clear();
        self.poses.iter_mut().for_each(Vec::clear);
        self.arrows.clear();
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

/// The 3-D scene root of run `run`.
pub fn scene_root(run: &str) -> String {
    format!("runs/{run}")
}

/// Rows per block handed to the sender thread.
/// Measured with `cargo bench --bench recording`: 500-row blocks cost clearly more (Rerun
/// encodes every chunk with its own schema), 2000–10000 rows were within the noise of each
/// other with 2000 a little ahead (less work left after the last step).
pub const BLOCK_ROWS: usize = 2000;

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
                a.columns(std::iter::repeat_n(l.corners.len(), b.scene_times.len()))?,
            )?;
        }
    }
    if b.times.is_empty() {
        return Ok(());
    }
    // One time column per block; its buffer is shared by every entity's chunk.
    let column = rerun::TimeColumn::new_duration_secs("sim_time", b.times.iter().copied());
    let rows = b.times.len();
    for ((p, n), v) in l.scalar_paths.iter().zip(&b.scalars) {
        rec.send_columns(
            l.plot(p).as_str(),
            [column.clone()],
            rerun::Scalars::new(v.iter().copied()).columns(std::iter::repeat_n(*n, rows))?,
        )?;
    }
    Ok(())
}

/// A run observer that records into a [`Recorder`].
pub struct RunTrace {
    /// Damper name of the run.
    pub name: String,
    /// Its entity-path element ([`run_key`]).
    key: String,
    color: [u8; 3],
    every: usize,
    scene_every: usize,
    count: usize,
    recorder: Recorder,
    layout: Option<Layout>,
    offset_y: f32,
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
            every,
            scene_every: scene_every.max(every),
            count: 0,
            recorder,
            layout: None,
            offset_y,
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
            scalars: l
                .scalar_paths
                .iter()
                .map(|(_, n)| Vec::with_capacity(cap * n))
                .collect(),
            scene_times: Vec::with_capacity(scene_cap),
            poses: vec![Vec::with_capacity(scene_cap); l.links.len()],
            arrows: Vec::with_capacity(scene_cap * l.corners.len()),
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
        if self.path.len() < 2 {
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
        let e = format!("{}/road/surface", scene_root(&self.key));
        for rec in &self.recorder.streams {
            rec.log_static(
                e.as_str(),
                &rerun::Mesh3D::new(pos.clone())
                    .with_triangle_indices(tris.clone())
                    .with_vertex_colors(colors.clone()),
            )?;
        }
        Ok(())
    }
}

/// Half width of the drawn road strip, m (a track of up to ~1.6 m and a margin).
pub const ROAD_HALF_WIDTH_M: f64 = 2.4;

/// Every how many steps the 3-D scene is recorded, for plots recorded every `every` steps
/// at step `dt_s` (a multiple of `every`, at most [`SCENE_RATE_HZ`]).
pub fn scene_every(every: usize, dt_s: f64) -> usize {
    let every = every.max(1);
    let k = (1.0 / (SCENE_RATE_HZ * dt_s * every as f64))
        .ceil()
        .max(1.0) as usize;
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
        let scalar_paths: Vec<(String, usize)> = GROUPS
            .iter()
            .map(|g| (g.path.to_string(), g.series(corners.len())))
            .collect();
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
                rec.log_static(
                    e.as_str(),
                    &rerun::Transform3D::from_translation_rotation(
                        v.origin.0,
                        rerun::Quaternion::from_xyzw(v.origin.1),
                    ),
                )?;
                // The body in the run's colour, the first box labelled with the run's name.
                let c = if *on_chassis {
                    run_color
                } else {
                    color(v.rgba)
                };
                match &v.geometry {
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
                        rec.log_static(e.as_str(), &bx)?
                    }
                    LinkGeometry::Cylinder { radius_m, length_m }
                    | LinkGeometry::Capsule { radius_m, length_m } => rec.log_static(
                        e.as_str(),
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [*length_m as f32],
                            [*radius_m as f32],
                        )
                        .with_colors([c]),
                    )?,
                    LinkGeometry::Sphere { radius_m } => rec.log_static(
                        e.as_str(),
                        &rerun::Ellipsoids3D::from_radii([*radius_m as f32]).with_colors([c]),
                    )?,
                    LinkGeometry::Mesh { .. } => {}
                }
            }
            rec.log_static(
                format!("{}vehicle/tire_forces", layout.scene).as_str(),
                &rerun::Arrows3D::update_fields()
                    // A light tint of the run's colour: visible against its car body.
                    .with_colors([{
                        let tint =
                            |c: u8| u8::try_from((u16::from(c) + 3 * 255) / 4).unwrap_or(255);
                        rerun::Color::from_rgb(tint(r), tint(g), tint(b))
                    }])
                    .with_radii([0.03]),
            )?;
            // Per plot entity: legend names, the run's colour, and which CSV column each
            // series is (tests/rerun/check_rrd.py checks every series against the CSV).
            for g in GROUPS {
                let mut cols = Vec::new();
                let mut scales = Vec::new();
                let mut names = Vec::new();
                for &(csv, scale, signal, _) in g.signals {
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
                log_series_meta(rec, &layout.plot(g.path), &names, run_color, &cols, &scales)?;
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
        // every unsent block in memory.
        let (tx, rx) = mpsc::sync_channel::<Block>(4);
        let (tx_spent, rx_spent) = mpsc::channel::<Block>();
        let streams = self.recorder.streams.clone();
        let l = layout.clone();
        let handle = std::thread::Builder::new()
            .name("rerun-sender".into())
            .spawn(move || -> anyhow::Result<()> {
                for block in rx {
                    for rec in &streams {
                        send_block(rec, &l, &block)?;
                    }
                    // The recorder may already be finished; then the block is just dropped.
                    let _ = tx_spent.send(block);
                }
                Ok(())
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
        if !step.is_multiple_of(self.every) {
            return Ok(());
        }
        let layout = self.layout.as_ref().expect("initialised");
        self.recorded_s = Some((self.recorded_s.map_or(s.time_s, |r| r.0), s.time_s));
        let b = &mut self.block;
        b.times.push(s.time_s);
        // In the order of GROUPS and of each group's signals (signal-major).
        let v = &mut b.scalars;
        let cs = &s.corners;
        let d = &mut v[0];
        d.extend(cs.iter().map(|c| c.damper_position_m * 1e3));
        d.extend(cs.iter().map(|c| c.damper_velocity_m_s));
        d.extend(cs.iter().map(|c| c.damper.force_n));
        d.extend(cs.iter().map(|c| c.damper.bypass_open_fraction));
        d.extend(
            cs.iter()
                .map(|c| c.damper.rebound_chamber_pressure_pa * 1e-6),
        );
        d.extend(
            cs.iter()
                .map(|c| c.damper.compression_chamber_pressure_pa * 1e-6),
        );
        d.extend(cs.iter().map(|c| {
            c.damper_thermal
                .map_or(c.damper.oil_temperature_c, |t| t.temperature_c)
        }));
        let t = &mut v[1];
        t.extend(cs.iter().map(|c| c.tire.fz_n));
        t.extend(cs.iter().map(|c| c.tire.fx_n));
        t.extend(cs.iter().map(|c| c.tire.fy_n));
        t.extend(cs.iter().map(|c| c.tire.kappa));
        t.extend(cs.iter().map(|c| c.tire.alpha_rad.to_degrees()));
        let ch = &mut v[2];
        ch.extend_from_slice(&s.accel_body_m_s2);
        ch.push(s.seat_accel_body_m_s2[2]);
        ch.extend(
            [s.attitude_rad[0], s.attitude_rad[1], s.steering_wheel_rad].map(f64::to_degrees),
        );
        ch.push(s.rates_body_rad_s[2].to_degrees());
        ch.push(s.velocity_body_m_s[0]);
        debug_assert!(
            GROUPS
                .iter()
                .zip(&b.scalars)
                .all(|(g, v)| v.len() % g.series(cs.len()) == 0),
            "every group's row is complete"
        );
        for (r, v) in self.ranges.iter_mut().zip(&b.scalars) {
            let last = &v[v.len() - r.len()..];
            for (r, &x) in r.iter_mut().zip(last) {
                if x.is_finite() {
                    *r = (r.0.min(x), r.1.max(x));
                }
            }
        }
        if step.is_multiple_of(self.scene_every) {
            b.scene_times.push(s.time_s);
            for (i, (body, offset)) in layout.link_bodies.iter().enumerate() {
                b.poses[i].push(pose32(&(world.body_pose(*body) * *offset)));
            }
            let yaw = s.attitude_rad[2];
            for c in &s.corners {
                let o = [
                    c.wheel_center_m[0] as f32,
                    c.wheel_center_m[1] as f32,
                    c.road_height_m as f32,
                ];
                // 1 m of arrow per 5 kN; the in-plane forces turned by the heading.
                let (fx, fy) = (
                    c.tire.fx_n * yaw.cos() - c.tire.fy_n * yaw.sin(),
                    c.tire.fx_n * yaw.sin() + c.tire.fy_n * yaw.cos(),
                );
                b.arrows.push((
                    o,
                    [
                        (fx / ARROW_N_PER_M) as f32,
                        (fy / ARROW_N_PER_M) as f32,
                        (c.tire.fz_n / ARROW_N_PER_M) as f32,
                    ],
                ));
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

/// Scale of the tyre force arrows: newtons per metre of arrow (a 4 kN wheel load is 0.8 m).
pub const ARROW_N_PER_M: f64 = 5000.0;

/// Static series styling and CSV provenance of one plot entity.
fn log_series_meta(
    rec: &RecordingStream,
    entity: &str,
    names: &[String],
    color: rerun::Color,
    csv_columns: &[String],
    csv_scales: &[f64],
) -> anyhow::Result<()> {
    rec.log_static(
        entity,
        &rerun::SeriesLines::new()
            .with_names(names.iter().map(String::as_str))
            .with_colors(std::iter::repeat_n(color, names.len())),
    )?;
    rec.log_static(
        entity,
        &rerun::AnyValues::default()
            .with_component::<rerun::components::Text>(
                "vsasim.csv_columns",
                csv_columns.iter().map(String::as_str),
            )
            .with_component::<rerun::components::Scalar>(
                "vsasim.csv_scale",
                csv_scales.iter().copied(),
            ),
    )?;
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
            ranges: SeriesRanges::new(),
        }
    }
}
