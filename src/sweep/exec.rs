//! `sweep run`: the cases of one shard on a thread pool, each result written atomically
//! to `results/<case id>.json` the moment it finishes. What a process builds for one case
//! and another can use (a road's surface per road file and overrides, a damper's table per
//! variant, a vehicle per file, overrides and load case) is kept in [`Caches`], keyed by
//! exactly those inputs.

use std::collections::HashMap;
use std::hash::Hash;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use anyhow::Context;
use rayon::prelude::*;
use serde_json::{Value, json};

use super::plan::{Case, Plan, fnv1a, overridden_text, vsa_base};
use super::shard::Shard;
use crate::damper::{Damper, DamperSpec};
use crate::road::RoadModel;
use crate::sim::{RunSetup, Scenario};
use crate::vehicle::VehicleConfig;

/// A value built once per key and shared by every case that asks for it while it is
/// cached; at most `capacity` entries, the least recently used dropped first (a case still
/// holding one keeps it alive). Two threads asking for one key at once build it once.
pub struct Cache<K, V> {
    capacity: usize,
    entries: Mutex<Entries<K, V>>,
    builds: AtomicUsize,
    hits: AtomicUsize,
}

type Slot<V> = Arc<OnceLock<Result<V, String>>>;

struct Entries<K, V> {
    map: HashMap<K, (Slot<V>, u64)>,
    clock: u64,
}

impl<K: Eq + Hash + Clone, V: Clone> Cache<K, V> {
    /// An empty cache of at most `capacity` entries (at least 1).
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            entries: Mutex::new(Entries {
                map: HashMap::new(),
                clock: 0,
            }),
            builds: AtomicUsize::new(0),
            hits: AtomicUsize::new(0),
        }
    }

    /// The value of `key`, built by `build` if no case built it yet. A failed build is
    /// cached too (equal inputs fail equally).
    pub fn get(&self, key: &K, build: impl FnOnce() -> Result<V, String>) -> Result<V, String> {
        let slot = {
            let mut e = self.entries.lock().unwrap_or_else(|p| p.into_inner());
            e.clock += 1;
            let now = e.clock;
            if let Some((s, used)) = e.map.get_mut(key) {
                *used = now;
                self.hits.fetch_add(1, Ordering::Relaxed);
                s.clone()
            } else {
                if e.map.len() >= self.capacity
                    && let Some(old) = e
                        .map
                        .iter()
                        .min_by_key(|(_, (_, used))| *used)
                        .map(|(k, _)| k.clone())
                {
                    e.map.remove(&old);
                }
                let s: Slot<V> = Arc::new(OnceLock::new());
                e.map.insert(key.clone(), (s.clone(), now));
                s
            }
        };
        slot.get_or_init(|| {
            self.builds.fetch_add(1, Ordering::Relaxed);
            build()
        })
        .clone()
    }

    /// How many values were built.
    pub fn builds(&self) -> usize {
        self.builds.load(Ordering::Relaxed)
    }

    /// How many requests found their value already there (or being built).
    pub fn hits(&self) -> usize {
        self.hits.load(Ordering::Relaxed)
    }
}

/// What cases share in one process.
pub struct Caches {
    /// Roads by (road file, its overrides).
    pub roads: Cache<String, RoadModel>,
    /// Dampers by (spec, exact, heat).
    pub dampers: Cache<String, Arc<dyn Damper>>,
    /// Vehicles by (file, overrides, load case).
    pub vehicles: Cache<String, VehicleConfig>,
}

impl Caches {
    /// Caches for `threads` workers: a road per worker and one spare (cases run grouped by
    /// road, so a road is rarely dropped while still wanted); dampers and vehicles are small.
    pub fn new(threads: usize) -> Self {
        Self {
            roads: Cache::new(threads + 1),
            dampers: Cache::new(256),
            vehicles: Cache::new(64),
        }
    }
}

/// The results folder of a sweep directory.
pub fn results_dir(dir: &Path) -> PathBuf {
    dir.join("results")
}

/// The result file of a case.
pub fn result_path(dir: &Path, id: &str) -> PathBuf {
    results_dir(dir).join(format!("{id}.json"))
}

/// A finished case's result file, if it is there and belongs to this plan's case.
pub fn read_result(dir: &Path, case: &Case) -> Option<Value> {
    let text = crate::input::read_text(&result_path(dir, &case.id)).ok()?;
    let v: Value = serde_json::from_str(&text).ok()?;
    (v.get("fingerprint").and_then(Value::as_str) == Some(Plan::fingerprint(case).as_str()))
        .then_some(v)
}

/// Timing of one case, s.
#[derive(Debug, Clone, Copy, Default)]
pub struct CaseTiming {
    /// Loading the scenario and getting road, dampers and vehicle (builds included).
    pub setup_s: f64,
    /// Of `setup_s`: building what the caches did not hold.
    pub build_s: f64,
    /// Of `setup_s`: waiting for a value another worker was building.
    pub wait_s: f64,
    /// `sim::run` and the metrics.
    pub simulate_s: f64,
    /// Writing the result.
    pub write_s: f64,
    /// Start to end of the case in the worker.
    pub total_s: f64,
}

fn toml_str(v: &toml::Value) -> String {
    v.to_string()
}

fn canonical(pairs: &[(&str, &toml::Value)]) -> String {
    let mut v: Vec<String> = pairs
        .iter()
        .map(|(k, x)| format!("{k}={}", toml_str(x)))
        .collect();
    v.sort();
    v.join(";")
}

/// The damper file of a VSA variant (its base file with the case's `damper.*` overrides),
/// written once into `DIR/dampers/` under a name from its content.
fn variant_file(
    dir: &Path,
    base: &Path,
    overrides: &[(&str, &toml::Value)],
) -> anyhow::Result<PathBuf> {
    let text = overridden_text(base, overrides)?;
    let text = format!("# {} with {}\n{text}", base.display(), canonical(overrides));
    let p = dir
        .join("dampers")
        .join(format!("vsa_{:016x}.toml", fnv1a(text.as_bytes())));
    if crate::input::read_text(&p).ok().as_deref() != Some(text.as_str()) {
        std::fs::create_dir_all(p.parent().unwrap_or(dir))?;
        crate::output::write_bytes(&p, &text)?;
    }
    Ok(p)
}

/// Run one case with `caches`: its metrics (as `metrics.json` would hold them, less the wall
/// time and real-time factor, which go to the timing) and its timing.
/// With `timeseries`, the run's `timeseries.csv` is written to `DIR/timeseries/<id>.csv`
/// (otherwise nothing of the run is kept but its metrics).
pub fn run_case(
    dir: &Path,
    case: &Case,
    caches: &Caches,
    timeseries: bool,
) -> anyhow::Result<(Value, CaseTiming)> {
    let t0 = Instant::now();
    let mut build_s = 0.0;
    let mut in_caches_s = 0.0;
    let by = |prefix: &str| -> Vec<(&str, &toml::Value)> {
        case.assignments
            .iter()
            .filter_map(|a| {
                let v = a.value.as_ref()?;
                let rest = a.key.strip_prefix(prefix)?.strip_prefix('.')?;
                Some((
                    if prefix == "road" && rest == "seed" {
                        "surface.seed"
                    } else {
                        rest
                    },
                    v,
                ))
            })
            .collect()
    };
    let mut set = case.set.clone();
    for (k, v) in by("scenario") {
        set.push(format!("{k}={}", toml_str(v)));
    }
    let mut scenario = Scenario::load(&case.scenario_file, &set)?;
    let mut vehicle_over = by("vehicle");
    if let Some(i) = vehicle_over.iter().position(|(k, _)| *k == "load_case") {
        let (_, v) = vehicle_over.remove(i);
        scenario.load_case = Some(
            v.as_str()
                .ok_or_else(|| anyhow::anyhow!("vehicle.load_case = {v}: a load case is a name"))?
                .to_string(),
        );
    }
    // Vehicle.
    let vkey = format!(
        "{}|{}|{:?}",
        scenario.vehicle.display(),
        canonical(&vehicle_over),
        scenario.load_case
    );
    let tc = Instant::now();
    let vehicle = caches
        .vehicles
        .get(&vkey, || {
            let t = Instant::now();
            let r = (|| -> anyhow::Result<VehicleConfig> {
                let text = overridden_text(&scenario.vehicle, &vehicle_over)?;
                let mut v = VehicleConfig::parse(&text, &scenario.vehicle)?;
                if let Some(lc) = &scenario.load_case {
                    v = v.with_load_case(lc)?;
                }
                Ok(v)
            })()
            .map_err(|e| format!("{e:#}"));
            build_s += t.elapsed().as_secs_f64();
            r
        })
        .map_err(anyhow::Error::msg)?;
    in_caches_s += tc.elapsed().as_secs_f64();
    // Dampers: the case's damper name (a `damper` parameter, the study's, the scenario's),
    // with the `damper.*` overrides applied to its VSA file.
    let name = case
        .value("damper")
        .map(|v| {
            v.as_str()
                .map(str::to_string)
                .unwrap_or_else(|| v.to_string())
        })
        .or_else(|| case.damper.clone());
    let damper_over = by("damper");
    let scenario_dir = scenario
        .path
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let spec: Option<DamperSpec> = match (&name, &scenario.damper) {
        (Some(n), _) => Some(n.parse::<DamperSpec>()?),
        (None, Some(n)) => Some(n.parse::<DamperSpec>()?.relative_to(&scenario_dir)),
        (None, None) => None,
    };
    let spec = if damper_over.is_empty() {
        spec
    } else {
        let base_name = match (&name, &scenario.damper) {
            (Some(n), _) => n.clone(),
            (None, Some(n)) => n.clone(),
            (None, None) => "vsa".to_string(),
        };
        let (base, mode) = vsa_base(&base_name, &scenario_dir).map_err(anyhow::Error::msg)?;
        let file = variant_file(dir, &base, &damper_over)?;
        Some(DamperSpec::Vsa { path: file, mode })
    };
    let heat = scenario.damper_heat;
    let exact = scenario.exact_damper;
    let mut dampers = Vec::new();
    for c in &vehicle.corners {
        let s = spec.as_ref().unwrap_or(&c.damper);
        let key = format!("{s:?}|{exact}|{heat:?}");
        let tc = Instant::now();
        let d = caches
            .dampers
            .get(&key, || {
                let t = Instant::now();
                let r = crate::sim::build_damper(s, exact, &heat).map_err(|e| format!("{e:#}"));
                build_s += t.elapsed().as_secs_f64();
                r
            })
            .map_err(anyhow::Error::msg)?;
        in_caches_s += tc.elapsed().as_secs_f64();
        dampers.push(d);
    }
    vehicle.check_stroke(&dampers)?;
    let damper_name = match &spec {
        Some(DamperSpec::Vsa { path, mode }) if !damper_over.is_empty() => {
            format!("{}:{}", mode.damper_name(), path.display())
        }
        Some(s) => crate::sim::damper_label(s),
        None => crate::sim::damper_label(&vehicle.corners[0].damper),
    };
    // Road.
    let road_over = by("road");
    let rkey = format!("{}|{}", scenario.road.display(), canonical(&road_over));
    let tc = Instant::now();
    let road = caches
        .roads
        .get(&rkey, || {
            let t = Instant::now();
            let r = (|| -> anyhow::Result<RoadModel> {
                let text = overridden_text(&scenario.road, &road_over)?;
                Ok(crate::road::parse_road(&text, &scenario.road)?)
            })()
            .map_err(|e| format!("{e:#}"));
            build_s += t.elapsed().as_secs_f64();
            r
        })
        .map_err(anyhow::Error::msg)?;
    in_caches_s += tc.elapsed().as_secs_f64();
    let setup = RunSetup {
        scenario,
        vehicle,
        dampers,
        damper_name,
        road,
    };
    let setup_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let r = if timeseries {
        let p = dir.join("timeseries").join(format!("{}.csv", case.id));
        std::fs::create_dir_all(p.parent().unwrap_or(dir))?;
        let mut csv =
            crate::sim::CsvObserver::new(&p, setup.scenario.csv_rate_hz, setup.scenario.dt_s)?;
        let r = crate::sim::run(&setup, &mut [&mut csv], false)?;
        csv.commit()?;
        r
    } else {
        crate::sim::run(&setup, &mut [], false)?
    };
    let mut metrics = crate::sim::report::run_metrics(&setup, &r);
    let simulate_s = t1.elapsed().as_secs_f64();
    if let Some(m) = metrics.as_object_mut() {
        m.remove("wall_time_s");
        m.remove("real_time_factor");
    }
    Ok((
        metrics,
        CaseTiming {
            setup_s,
            build_s,
            wait_s: (in_caches_s - build_s).max(0.0),
            simulate_s,
            write_s: 0.0,
            total_s: 0.0,
        },
    ))
}

/// Options of `sweep run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Which shard.
    pub shard: Shard,
    /// Worker threads.
    pub threads: usize,
    /// Run failed cases again (finished ones are always skipped).
    pub retry_failed: bool,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
    /// Keep each case's time series (`DIR/timeseries/<id>.csv`).
    pub timeseries: bool,
}

/// What a `sweep run` did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Cases of this shard.
    pub shard_cases: usize,
    /// Of them, already finished and skipped.
    pub skipped: usize,
    /// Run now and finished.
    pub ok: usize,
    /// Run now and failed (recorded with their error).
    pub failed: usize,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Summed per-case times, s.
    pub timing: CaseTiming,
    /// Road, damper and vehicle builds.
    pub builds: (usize, usize, usize),
    /// Requests served from the caches (road, damper, vehicle).
    pub hits: (usize, usize, usize),
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// Key by which a shard's cases are ordered: the road and damper they need, so that cases
/// sharing a road run one after another on one worker.
fn locality_key(case: &Case) -> String {
    let road: Vec<String> = case
        .assignments
        .iter()
        .filter(|a| a.key.starts_with("road") || a.key.starts_with("vehicle"))
        .map(|a| format!("{}={:?}", a.key, a.value))
        .collect();
    format!("{}|{}|{}", case.scenario, road.join(";"), case.design_id)
}

/// Run the unfinished cases of `opts.shard`.
pub fn run(dir: &Path, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    let plan = Plan::load(dir)?;
    let rdir = results_dir(dir);
    std::fs::create_dir_all(&rdir).with_context(|| format!("cannot create {}", rdir.display()))?;
    let mut mine: Vec<&Case> = plan
        .cases
        .iter()
        .enumerate()
        .filter(|(k, _)| opts.shard.holds(*k))
        .map(|(_, c)| c)
        .collect();
    let shard_cases = mine.len();
    // Leftovers of an interrupted run of this shard's cases (`.partial.PID.<id>.json`; never
    // another shard's: its writer may be running).
    let ids: std::collections::HashSet<String> =
        mine.iter().map(|c| format!("{}.json", c.id)).collect();
    if let Ok(entries) = std::fs::read_dir(&rdir) {
        for e in entries.flatten() {
            let f = e.file_name().to_string_lossy().into_owned();
            let Some(rest) = f.strip_prefix(crate::output::PARTIAL_PREFIX) else {
                continue;
            };
            if rest
                .split_once('.')
                .is_some_and(|(_, name)| ids.contains(name))
            {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let before = mine.len();
    mine.retain(|c| match read_result(dir, c) {
        None => true,
        Some(v) => opts.retry_failed && v.get("status").and_then(Value::as_str) == Some("failed"),
    });
    let skipped = before - mine.len();
    mine.sort_by_cached_key(|c| locality_key(c));
    let caches = Caches::new(opts.threads);
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(mine.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} cases, {elapsed} elapsed, ETA {eta} {msg}",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        b.set_prefix(format!("{} shard {}", plan.study, opts.shard));
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let ok = AtomicUsize::new(0);
    let failed = AtomicUsize::new(0);
    let timing = Mutex::new(CaseTiming::default());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()?;
    let t0 = Instant::now();
    let write_err: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    pool.install(|| {
        mine.par_iter().with_max_len(1).for_each(|case| {
            let start = Instant::now();
            let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_case(dir, case, &caches, opts.timeseries)
            }));
            let (status, error, metrics, mut t) = match outcome {
                Ok(Ok((m, t))) => ("ok", Value::Null, m, t),
                Ok(Err(e)) => (
                    "failed",
                    json!(format!("{e:#}")),
                    Value::Null,
                    CaseTiming::default(),
                ),
                Err(p) => (
                    "failed",
                    json!(format!("the case panicked: {}", panic_message(p.as_ref()))),
                    Value::Null,
                    CaseTiming::default(),
                ),
            };
            let tw = Instant::now();
            let mut result = json!({
                "id": case.id,
                "design_id": case.design_id,
                "scenario": case.scenario,
                "fingerprint": Plan::fingerprint(case),
                "status": status,
                "error": error,
                "metrics": metrics,
            });
            t.total_s = start.elapsed().as_secs_f64();
            result["timing"] = json!({
                "setup_s": t.setup_s, "build_s": t.build_s, "wait_s": t.wait_s,
                "simulate_s": t.simulate_s,
                "total_s": t.total_s,
            });
            if let Err(e) = crate::output::write_json(&result_path(dir, &case.id), &result) {
                let mut w = write_err.lock().unwrap_or_else(|p| p.into_inner());
                w.get_or_insert(e.context(format!("case {}: cannot write its result", case.id)));
                return;
            }
            t.write_s = tw.elapsed().as_secs_f64();
            if status == "ok" {
                ok.fetch_add(1, Ordering::Relaxed);
            } else {
                failed.fetch_add(1, Ordering::Relaxed);
                bar.suspend(|| {
                    eprintln!(
                        "case {} failed: {}",
                        case.id,
                        result["error"].as_str().unwrap_or("")
                    )
                });
                bar.set_message(format!("({} failed)", failed.load(Ordering::Relaxed)));
            }
            let mut s = timing.lock().unwrap_or_else(|p| p.into_inner());
            s.setup_s += t.setup_s;
            s.build_s += t.build_s;
            s.wait_s += t.wait_s;
            s.simulate_s += t.simulate_s;
            s.write_s += t.write_s;
            s.total_s += t.total_s + t.write_s;
            bar.inc(1);
        });
    });
    bar.finish_and_clear();
    if let Some(e) = write_err.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    Ok(RunSummary {
        shard_cases,
        skipped,
        ok: ok.into_inner(),
        failed: failed.into_inner(),
        wall_s: t0.elapsed().as_secs_f64(),
        timing: timing.into_inner().unwrap_or_else(|p| p.into_inner()),
        builds: (
            caches.roads.builds(),
            caches.dampers.builds(),
            caches.vehicles.builds(),
        ),
        hits: (
            caches.roads.hits(),
            caches.dampers.hits(),
            caches.vehicles.hits(),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cache_builds_each_key_once_and_drops_the_oldest() {
        let c: Cache<u32, u32> = Cache::new(2);
        let n = AtomicUsize::new(0);
        let get = |k: u32| {
            c.get(&k, || {
                n.fetch_add(1, Ordering::Relaxed);
                Ok(k * 10)
            })
        };
        assert_eq!(get(1), Ok(10));
        assert_eq!(get(1), Ok(10));
        assert_eq!(get(2), Ok(20));
        assert_eq!(n.load(Ordering::Relaxed), 2);
        assert_eq!(get(1), Ok(10)); // 1 is now the most recent
        assert_eq!(get(3), Ok(30)); // drops 2
        assert_eq!(get(1), Ok(10));
        assert_eq!(n.load(Ordering::Relaxed), 3);
        assert_eq!(get(2), Ok(20));
        assert_eq!(n.load(Ordering::Relaxed), 4);
        assert_eq!(c.builds(), 4);
    }
}
