//! One damper force evaluation: the exact hydraulic solve and the tabulated fast path, at
//! the damper's own oil temperature and at any temperature (the thermal runs' path).
//! Run with `cargo bench --bench damper`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use vsasim::damper::{BypassMode, Damper, TableGrid, TabulatedVsa, VsaDamper, load_vsa_params};

fn vsa() -> VsaDamper {
    let p = load_vsa_params(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("vehicles/dampers/vsa_li2018.toml"),
    )
    .unwrap();
    VsaDamper::new(p, BypassMode::PositionSensitive, 20.0)
}

fn bench(c: &mut Criterion) {
    let exact = vsa();
    let table = TabulatedVsa::new(exact.clone(), TableGrid::default());
    // The table a thermal run builds (temperature axis -20..160 °C), all nodes touched.
    let hot = TabulatedVsa::new(
        exact.clone(),
        TableGrid {
            temperature_range_c: Some((-20.0, 160.0)),
            ..TableGrid::default()
        },
    );
    for t in (-20..=160).step_by(5) {
        black_box(hot.evaluate_at_temperature(0.0, 0.3, f64::from(t)));
    }
    // (position, velocity): hard rebound, soft rebound (SPCPL split), soft compression,
    // groove-end transition.
    let cases = [
        ("hard_rebound_0.52", 0.04, 0.52),
        ("soft_rebound_0.52", 0.0, 0.52),
        ("soft_compression_0.3", 0.0, -0.3),
        ("groove_end_0.2", 0.0165, 0.2),
    ];
    let mut g = c.benchmark_group("damper_force");
    for (name, x, v) in cases {
        g.bench_function(format!("exact/{name}"), |b| {
            b.iter(|| exact.force_n(black_box(x), black_box(v)))
        });
        g.bench_function(format!("table/{name}"), |b| {
            b.iter(|| table.force_n(black_box(x), black_box(v)))
        });
        g.bench_function(format!("exact_at_temperature/{name}"), |b| {
            b.iter(|| {
                exact
                    .evaluate_at_temperature(black_box(x), black_box(v), black_box(57.3))
                    .force_n
            })
        });
        g.bench_function(format!("table_at_temperature/{name}"), |b| {
            b.iter(|| {
                hot.evaluate_at_temperature(black_box(x), black_box(v), black_box(57.3))
                    .force_n
            })
        });
    }
    g.finish();
    c.bench_function("table_build_one_temperature_node", |b| {
        b.iter(|| TabulatedVsa::new(black_box(exact.clone()), TableGrid::default()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
