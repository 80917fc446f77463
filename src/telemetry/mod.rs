//! Rerun telemetry: a run observer that collects chassis and damper signals every step
//! into blocks of rows and hands each full block to a sender thread, which logs it to
//! Rerun as columns (`send_columns`) on a `sim_time` timeline (wall-clock log time off).
//! On a machine with a spare core the serialisation then overlaps the simulation. The
//! recording also holds the vehicle's URDF geometry, the road, tyre force arrows, the
//! metrics, and a blueprint that opens in a useful layout.
//!
//! Entity paths: `vehicle/<body>` (pose each step of every rigid body, named after its URDF
//! link; `vehicle/chassis` is the chassis), `vehicle/<body>/<link>_visual_<i>` (the URDF
//! visual geometry of every link carried by that body), `vehicle/tire_forces` (one arrow
//! per corner), `road/left_track`, `road/right_track`, `plots/<corner>/damper/{position_mm,
//! velocity_m_s, force_n, bypass_open_fraction, chamber_pressure_mpa}`,
//! `plots/<corner>/damper/groove_span/{start_mm, end_mm}`, `plots/<corner>/tire/{force_n,
//! slip_ratio, slip_angle_deg}`, `plots/chassis/{accel_m_s2, attitude_deg, yaw_deg,
//! yaw_rate_deg_s, speed_m_s}`, `plots/seat/az_m_s2`, `plots/driver/steering_wheel_deg`,
//! `metrics`. Signals of one unit read together share an entity as named series
//! (`chamber_pressure_mpa`: rebound, compression; `tire/force_n`: fx, fy, fz;
//! `accel_m_s2`: x, y, z; `attitude_deg`: roll, pitch), because every entity costs a row id
//! and a time stamp per row. A comparison puts each run's 3-D scene under `runs/<damper>/`
//! and adds the damper's name as the last element of every plot path
//! (`plots/fl/damper/force_n/vsa`), so one time-series view overlays all runs.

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

    /// Send the layout: one scene rooted at `scene_origin`, plots per corner.
    pub fn send_blueprint(&self, corners: &[String], scene_origin: &str) -> anyhow::Result<()> {
        for rec in &self.streams {
            blueprint(corners, scene_origin).send(
                rec,
                rerun::blueprint::BlueprintActivation {
                    make_active: true,
                    make_default: true,
                },
            )?;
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
                    if let Err(e) = rec.flush_with_timeout(std::time::Duration::from_secs(20)) {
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

/// Rows of one block.
#[derive(Default)]
struct Block {
    times: Vec<f64>,
    poses: Vec<Vec<([f32; 3], [f32; 4])>>,
    /// Per plot entity, its series' values row after row.
    scalars: Vec<Vec<f64>>,
    /// Tyre force arrows, the corners' arrows row after row.
    arrows: Vec<([f32; 3], [f32; 3])>,
}

impl Block {
    /// Empty every column, keeping its allocation.
    fn clear(&mut self) {
        self.times.clear();
        self.poses.iter_mut().for_each(Vec::clear);
        self.scalars.iter_mut().for_each(Vec::clear);
        self.arrows.clear();
    }
}

/// Entity layout of one run in a recording.
#[derive(Clone)]
struct Layout {
    scene: String,
    leaf: Option<String>,
    links: Vec<String>,
    /// Body and fixed offset of each of `links`, looked up once.
    link_bodies: Vec<(
        rapier3d_f64::prelude::RigidBodyHandle,
        rapier3d_f64::math::Pose,
    )>,
    corners: Vec<String>,
    /// Plot entity (under `plots/`) and number of series it holds, one per scalar column.
    scalar_paths: Vec<(String, usize)>,
    spans: Vec<Option<(f64, f64)>>,
}

impl Layout {
    fn plot(&self, p: &str) -> String {
        match &self.leaf {
            Some(l) => format!("{p}/{l}"),
            None => p.to_string(),
        }
    }
}

/// Rows per block handed to the sender thread.
/// Measured with `cargo bench --bench recording`: 500-row blocks cost clearly more (Rerun
/// encodes every chunk with its own schema), 2000–10000 rows were within the noise of each
/// other with 2000 a little ahead (less work left after the last step).
pub const BLOCK_ROWS: usize = 2000;

fn send_block(rec: &RecordingStream, l: &Layout, b: &Block) -> anyhow::Result<()> {
    if b.times.is_empty() {
        return Ok(());
    }
    // One time column per block; its buffer is shared by every entity's chunk.
    let column = rerun::TimeColumn::new_duration_secs("sim_time", b.times.iter().copied());
    let time = || column.clone();
    for (i, link) in l.links.iter().enumerate() {
        let e = format!("{}vehicle/{link}", l.scene);
        let tr = rerun::Transform3D::update_fields()
            .with_many_translation(b.poses[i].iter().map(|p| p.0))
            .with_many_quaternion(b.poses[i].iter().map(|p| rerun::Quaternion::from_xyzw(p.1)));
        rec.send_columns(e.as_str(), [time()], tr.columns_of_unit_batches()?)?;
    }
    let rows = b.times.len();
    if !l.corners.is_empty() {
        // One entity, one arrow per corner and row.
        let e = format!("{}vehicle/tire_forces", l.scene);
        let a = rerun::Arrows3D::update_fields()
            .with_origins(b.arrows.iter().map(|a| a.0))
            .with_vectors(b.arrows.iter().map(|a| a.1));
        rec.send_columns(
            e.as_str(),
            [time()],
            a.columns(std::iter::repeat_n(l.corners.len(), rows))?,
        )?;
    }
    for ((p, n), v) in l.scalar_paths.iter().zip(&b.scalars) {
        rec.send_columns(
            l.plot(p).as_str(),
            [time()],
            rerun::Scalars::new(v.iter().copied()).columns(std::iter::repeat_n(*n, rows))?,
        )?;
    }
    // The groove span is constant: two points per block draw the same line.
    let ends = [b.times[0], b.times[b.times.len() - 1]];
    for (i, c) in l.corners.iter().enumerate() {
        if let Some((lo, hi)) = l.spans[i] {
            for (name, v) in [("start_mm", lo), ("end_mm", hi)] {
                let e = l.plot(&format!("plots/{c}/damper/groove_span/{name}"));
                let t = rerun::TimeColumn::new_duration_secs("sim_time", ends);
                rec.send_columns(
                    e.as_str(),
                    [t],
                    rerun::Scalars::new([v * 1e3, v * 1e3]).columns_of_unit_batches()?,
                )?;
            }
        }
    }
    Ok(())
}

/// A run observer that records into a [`Recorder`].
pub struct RunTrace {
    /// Damper name of the run.
    pub name: String,
    every: usize,
    count: usize,
    recorder: Recorder,
    layout: Option<Layout>,
    scene: String,
    leaf: Option<String>,
    offset_y: f32,
    block: Block,
    rows: usize,
    worker: Option<(mpsc::SyncSender<Block>, JoinHandle<anyhow::Result<()>>)>,
    /// Blocks the sender thread has finished with, for reuse (no fresh pages per block).
    spent: Option<mpsc::Receiver<Block>>,
}

impl RunTrace {
    /// Record every `every`-th step of a run into `recorder`; the 3-D scene under `scene`
    /// (e.g. `runs/vsa/`, or empty), plot paths ending in `leaf` if given, the scene
    /// shifted sideways by `offset_y` metres.
    pub fn new(
        name: impl Into<String>,
        every: usize,
        recorder: Recorder,
        scene: &str,
        leaf: Option<&str>,
        offset_y: f32,
    ) -> Self {
        Self {
            name: name.into(),
            every: every.max(1),
            count: 0,
            recorder,
            layout: None,
            scene: scene.to_string(),
            leaf: leaf.map(str::to_string),
            offset_y,
            block: Block::default(),
            rows: 0,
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
        Block {
            times: Vec::with_capacity(cap),
            poses: vec![Vec::with_capacity(cap); l.links.len()],
            scalars: l
                .scalar_paths
                .iter()
                .map(|(_, n)| Vec::with_capacity(cap * n))
                .collect(),
            arrows: Vec::with_capacity(cap * l.corners.len()),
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

    /// Log the run's metrics and wait for the sender thread. The recording is complete once
    /// its [`Recorder`] is flushed, which the recorder's owner does once for all its runs.
    pub fn finish(mut self, metrics: &serde_json::Value) -> anyhow::Result<()> {
        if let Some((tx, h)) = self.worker.take() {
            drop(tx);
            h.join()
                .map_err(|_| anyhow::anyhow!("the recording thread panicked"))??;
        }
        let e = match &self.leaf {
            Some(l) => format!("metrics/{l}"),
            None => "metrics".into(),
        };
        for rec in &self.recorder.streams {
            rec.log_static(
                e.as_str(),
                &rerun::TextDocument::from_markdown(format!(
                    "```json\n{}\n```",
                    serde_json::to_string_pretty(metrics)?
                )),
            )?;
        }
        Ok(())
    }
}

impl Observer for RunTrace {
    fn observe_init(
        &mut self,
        info: &RunInfo,
        world: &VehicleWorld,
        road: &dyn Road,
    ) -> anyhow::Result<()> {
        let urdf = &world.config.urdf;
        let model = &world.model;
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
            for (i, v) in urdf.links[l].visuals.iter().enumerate() {
                visuals.push(Visual {
                    entity: format!("{owner}/{l}_visual_{i}"),
                    origin: pose32(&(offset * v.origin)),
                    geometry: v.geometry.clone(),
                    rgba: v.rgba,
                });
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
        let mut series: Vec<(String, &[&str])> = Vec::new();
        for c in &corners {
            for (s, names) in CORNER_SERIES {
                series.push((format!("plots/{c}/{s}"), names));
            }
        }
        for (s, names) in CHASSIS_SERIES {
            series.push((format!("plots/{s}"), names));
        }
        let scalar_paths = series
            .iter()
            .map(|(p, names)| (p.clone(), names.len().max(1)))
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
            scene: self.scene.clone(),
            leaf: self.leaf.clone(),
            links: owners,
            link_bodies,
            corners,
            scalar_paths,
            spans: info.bypass_spans_m.clone(),
        };
        // Static content now: geometry, road, scene offset.
        let length = 40.0 + 50.0 * info.duration_s;
        let tracks: Vec<Vec<[f32; 3]>> = [0.75, -0.75]
            .iter()
            .map(|&y| {
                (0..=((length + 20.0) / 0.25) as usize)
                    .map(|i| {
                        let x = -20.0 + 0.25 * i as f64;
                        [x as f32, y as f32, road.height_m(x, y) as f32]
                    })
                    .collect()
            })
            .collect();
        for rec in &self.recorder.streams {
            if !self.scene.is_empty() {
                rec.log_static(
                    self.scene.trim_end_matches('/'),
                    &rerun::Transform3D::from_translation([0.0, self.offset_y, 0.0]),
                )?;
            }
            for v in &visuals {
                let e = format!("{}vehicle/{}", self.scene, v.entity);
                rec.log_static(
                    e.as_str(),
                    &rerun::Transform3D::from_translation_rotation(
                        v.origin.0,
                        rerun::Quaternion::from_xyzw(v.origin.1),
                    ),
                )?;
                let c = color(v.rgba);
                match &v.geometry {
                    LinkGeometry::Box { size_m } => rec.log_static(
                        e.as_str(),
                        &rerun::Boxes3D::from_sizes([[
                            size_m[0] as f32,
                            size_m[1] as f32,
                            size_m[2] as f32,
                        ]])
                        .with_colors([c]),
                    )?,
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
            for (p, names) in series.iter().filter(|(_, n)| !n.is_empty()) {
                let names = names.iter().map(|n| match &self.leaf {
                    Some(l) => format!("{n} ({l})"),
                    None => n.to_string(),
                });
                rec.log_static(
                    layout.plot(p).as_str(),
                    &rerun::SeriesLines::new().with_names(names),
                )?;
            }
            for (name, t) in ["left_track", "right_track"].iter().zip(&tracks) {
                rec.log_static(
                    format!("{}road/{name}", self.scene).as_str(),
                    &rerun::LineStrips3D::new([t.clone()])
                        .with_colors([rerun::Color::from_rgb(90, 90, 90)]),
                )?;
            }
        }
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
        self.layout = Some(layout);
        self.block = self.new_block();
        Ok(())
    }

    fn observe_step(&mut self, s: &Sample, world: &VehicleWorld) -> anyhow::Result<()> {
        self.count += 1;
        if !(self.count - 1).is_multiple_of(self.every) {
            return Ok(());
        }
        let layout = self.layout.as_ref().expect("initialised");
        let b = &mut self.block;
        b.times.push(s.time_s);
        for (i, (body, offset)) in layout.link_bodies.iter().enumerate() {
            b.poses[i].push(pose32(&(world.body_pose(*body) * *offset)));
        }
        // In the order of CORNER_SERIES, per corner, then CHASSIS_SERIES.
        let mut k = 0;
        let mut put = |vals: &[f64]| {
            b.scalars[k].extend_from_slice(vals);
            k += 1;
        };
        for c in &s.corners {
            let d = &c.damper;
            put(&[c.damper_position_m * 1e3]);
            put(&[c.damper_velocity_m_s]);
            put(&[d.force_n]);
            put(&[d.bypass_open_fraction]);
            put(&[
                d.rebound_chamber_pressure_pa * 1e-6,
                d.compression_chamber_pressure_pa * 1e-6,
            ]);
            put(&[c.tire.fx_n, c.tire.fy_n, c.tire.fz_n]);
            put(&[c.tire.kappa]);
            put(&[c.tire.alpha_rad.to_degrees()]);
        }
        put(&s.accel_body_m_s2);
        put(&[
            s.attitude_rad[0].to_degrees(),
            s.attitude_rad[1].to_degrees(),
        ]);
        put(&[s.attitude_rad[2].to_degrees()]);
        put(&[s.rates_body_rad_s[2].to_degrees()]);
        put(&[s.velocity_body_m_s[0]]);
        put(&[s.seat_accel_body_m_s2[2]]);
        put(&[s.steering_wheel_rad.to_degrees()]);
        debug_assert_eq!(k, b.scalars.len());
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
                    (fx / 5000.0) as f32,
                    (fy / 5000.0) as f32,
                    (c.tire.fz_n / 5000.0) as f32,
                ],
            ));
        }
        self.rows += 1;
        if self.block.times.len() >= BLOCK_ROWS {
            self.hand_over()?;
        }
        Ok(())
    }

    fn observe_final(&mut self) -> anyhow::Result<()> {
        if self.layout.is_some() {
            self.hand_over()?;
        }
        Ok(())
    }
}

fn pose32(p: &rapier3d_f64::math::Pose) -> ([f32; 3], [f32; 4]) {
    let t = p.translation;
    let q = p.rotation;
    (
        [t.x as f32, t.y as f32, t.z as f32],
        [q.x as f32, q.y as f32, q.z as f32, q.w as f32],
    )
}

/// Plot entities of each corner and the names of their series (none: one series). Signals
/// of one unit that are read together share an entity: every entity costs a row id and a
/// time stamp per row in the recording, which dominate its size at full rate.
const CORNER_SERIES: [(&str, &[&str]); 8] = [
    ("damper/position_mm", &[]),
    ("damper/velocity_m_s", &[]),
    ("damper/force_n", &[]),
    ("damper/bypass_open_fraction", &[]),
    ("damper/chamber_pressure_mpa", &["rebound", "compression"]),
    ("tire/force_n", &["fx", "fy", "fz"]),
    ("tire/slip_ratio", &[]),
    ("tire/slip_angle_deg", &[]),
];

/// Plot entities of the chassis, seat and driver (body-frame accelerations, kinematic).
const CHASSIS_SERIES: [(&str, &[&str]); 7] = [
    ("chassis/accel_m_s2", &["x", "y", "z"]),
    ("chassis/attitude_deg", &["roll", "pitch"]),
    ("chassis/yaw_deg", &[]),
    ("chassis/yaw_rate_deg_s", &[]),
    ("chassis/speed_m_s", &[]),
    ("seat/az_m_s2", &[]),
    ("driver/steering_wheel_deg", &[]),
];

fn color(rgba: Option<[f64; 4]>) -> rerun::Color {
    let c = rgba.unwrap_or([0.6, 0.6, 0.6, 1.0]);
    rerun::Color::from_unmultiplied_rgba(
        (c[0] * 255.0) as u8,
        (c[1] * 255.0) as u8,
        (c[2] * 255.0) as u8,
        (c[3] * 255.0) as u8,
    )
}

fn blueprint(corners: &[String], scene_origin: &str) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::{
        ContainerLike, Grid, Horizontal, Spatial3DView, TimeSeriesView, Vertical,
    };
    let mut plots: Vec<ContainerLike> = Vec::new();
    for c in corners {
        plots.push(
            TimeSeriesView::new(format!("{c} piston vs groove span [mm]"))
                .with_origin(format!("plots/{c}/damper"))
                .with_contents([
                    format!("+ plots/{c}/damper/position_mm/**"),
                    format!("+ plots/{c}/damper/groove_span/**"),
                ])
                .into(),
        );
        plots.push(
            TimeSeriesView::new(format!("{c} damper force [N]"))
                .with_origin(format!("plots/{c}/damper/force_n"))
                .into(),
        );
        plots.push(
            TimeSeriesView::new(format!("{c} tyre forces fx, fy, fz (load) [N]"))
                .with_origin(format!("plots/{c}/tire/force_n"))
                .into(),
        );
    }
    let chassis: Vec<ContainerLike> = vec![
        TimeSeriesView::new("roll and pitch [deg]")
            .with_origin("plots/chassis/attitude_deg")
            .into(),
        TimeSeriesView::new("seat vertical acceleration [m/s²]")
            .with_origin("plots/seat/az_m_s2")
            .into(),
        TimeSeriesView::new("chassis acceleration x, y, z [m/s²]")
            .with_origin("plots/chassis/accel_m_s2")
            .into(),
    ];
    rerun::blueprint::Blueprint::new(Horizontal::new([
        Vertical::new([
            Spatial3DView::new("vehicle")
                .with_origin(scene_origin)
                .into(),
            Grid::new(chassis).into(),
        ])
        .into(),
        Grid::new(plots).into(),
    ]))
}

/// Where a stream goes.
#[derive(Debug, Clone, PartialEq)]
enum Sink {
    /// The `.rrd` file.
    File,
    /// A viewer (`--spawn` or `--connect URL`), named as the flag.
    Viewer(String),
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
    if target.spawn {
        out.push((Sink::Viewer("--spawn".into()), b().spawn().map_err(|e| {
            anyhow::anyhow!("--spawn: could not start the Rerun viewer ({e}). Install one of the matching version, e.g. `pip install rerun-sdk==0.36.*` (it provides the `rerun` command), or use --rrd FILE and open it later")
        })?));
    }
    if let Some(url) = &target.connect {
        out.push((
            Sink::Viewer(format!("--connect {url}")),
            b().connect_grpc_opts(url.clone())
                .map_err(|e| anyhow::anyhow!("--connect {url}: {e}"))?,
        ));
    }
    for (_, r) in &out {
        r.set_log_time_enabled(false);
    }
    Ok(out)
}
