//! What a full-rate Rerun recording costs: the shipped comfort scenario (30 s at 1 ms, full
//! car, VSA) run exactly as `vsasim run` does — load, simulate, metrics, CSV — without and
//! with `--rrd` (every step recorded). Each iteration overwrites the previous iteration's
//! files, as re-running a command does. Run with `cargo bench --bench recording`; the
//! overhead is the ratio of the two medians.

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = root.join("scenarios/comfort_iso_b_60kph.toml");
    let dir = tempfile::tempdir().expect("temporary directory");
    let out = dir.path().join("run");
    let rrd = dir.path().join("run/comfort.rrd");
    let mut g = c.benchmark_group("run_comfort_iso_b_60kph_30s");
    g.sample_size(10);
    for (label, record) in [("csv_only", false), ("csv_and_rrd_every_step", true)] {
        let mut args = vec![
            "vsasim".into(),
            "run".into(),
            scenario.clone().into_os_string(),
            "--out".into(),
            out.clone().into_os_string(),
        ];
        if record {
            args.extend(["--rrd".into(), rrd.clone().into_os_string()]);
        }
        g.bench_function(label, |b| {
            b.iter(|| vsasim::cli::run_args(args.clone()).expect("run"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
