//! One simulation step of the full car and of the quarter car (VSA tabulated on every
//! corner, 1 ms), on an ISO 8608 class B road; and, for the budget, rapier's own step of
//! the full car's bodies and joints with no vsasim physics around it (the floor any
//! vsasim step stands on); and three reference rapier worlds built here, to say what the
//! floor is made of: one body alone, one body with four bodies on prismatic impulse joints,
//! and the same four on multibody (reduced-coordinate) joints. Run with
//! `cargo bench --bench vehicle`. `full_car_step_semi_active_*`: the full car with
//! semi-active dampers, their controllers, sensors and actuators.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rapier3d_f64::prelude::*;
use vsasim::sim::{Run, RunSetup, Scenario};

/// Which joints hold the four wheel bodies of a reference world.
#[derive(Clone, Copy)]
enum Joints {
    None,
    Impulse,
    Multibody,
}

/// A 1400 kg body and, unless `Joints::None`, four 40 kg bodies at the corners of a car on
/// vertical prismatic joints; 1 ms, 1 solver iteration, no colliders (as vsasim's world).
fn reference_world(joints: Joints) -> PhysicsWorld {
    let mut w = PhysicsWorld {
        gravity: Vector::new(0.0, 0.0, -9.81),
        ..PhysicsWorld::default()
    };
    w.integration_parameters.dt = 1e-3;
    w.integration_parameters.num_solver_iterations = 1;
    let chassis = w.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, 0.5))
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                1400.0,
                Vector::new(500.0, 2000.0, 2200.0),
            ))
            .build(),
    );
    if matches!(joints, Joints::None) {
        return w;
    }
    for (x, y) in [(1.4, 0.78), (1.4, -0.78), (-1.4, 0.78), (-1.4, -0.78)] {
        let wheel = w.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(x, y, 0.3))
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    40.0,
                    Vector::new(1.0, 1.5, 1.0),
                ))
                .build(),
        );
        let j = PrismaticJointBuilder::new(Vector::Z)
            .local_anchor1(Vector::new(x, y, -0.2))
            .local_anchor2(Vector::ZERO);
        if matches!(joints, Joints::Multibody) {
            w.multibody_joints.insert(chassis, wheel, j, true);
        } else {
            w.impulse_joints.insert(chassis, wheel, j, true);
        }
    }
    w
}

fn setup(name: &str) -> RunSetup {
    setup_with(name, None)
}

fn setup_with(name: &str, damper: Option<&str>) -> RunSetup {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sc = Scenario::load(
        &root.join(format!("scenarios/{name}.toml")),
        &["settle_s=0.5".into()],
    )
    .unwrap();
    RunSetup::load(sc, damper).unwrap()
}

fn bench(c: &mut Criterion) {
    for (label, name) in [
        ("full_car_step", "comfort_iso_b_60kph"),
        ("quarter_car_step", "quarter_car_iso_c"),
    ] {
        let s = setup(name);
        let mut run = Run::start(&s).unwrap();
        c.bench_function(label, |b| b.iter(|| black_box(run.step(&s).unwrap())));
    }
    // The full car with semi-active dampers (the VSA's valve as a table axis, per corner
    // the sensors, the estimator, the controller at 500 Hz and the actuator): against
    // `full_car_step` (the position-sensitive VSA), the cost of the control stage.
    for (label, damper) in [
        ("full_car_step_semi_active_skyhook", "semi_active:skyhook"),
        ("full_car_step_semi_active_mixed", "semi_active:mixed"),
    ] {
        let s = setup_with("comfort_iso_b_60kph", Some(damper));
        let mut run = Run::start(&s).unwrap();
        c.bench_function(label, |b| b.iter(|| black_box(run.step(&s).unwrap())));
    }
    // The same rapier world (5 bodies, 4 prismatic joints with limits, 1 solver iteration),
    // stepped bare: no road, tyre, damper or bookkeeping; no gravity, so that the bodies
    // stay where a run has them.
    let s = setup("comfort_iso_b_60kph");
    let mut run = Run::start(&s).unwrap();
    let world = &mut run.world.world;
    world.gravity *= 0.0;
    c.bench_function("full_car_rapier_step_only", |b| {
        b.iter(|| {
            world.step();
            black_box(world.bodies.len())
        })
    });
    // Under gravity, with no forces: the bodies fall together, the joints stay loaded by
    // nothing but their own error (the solver's work per step is the same).
    for (label, joints) in [
        ("rapier_reference_one_body", Joints::None),
        ("rapier_reference_4_prismatic_impulse", Joints::Impulse),
        ("rapier_reference_4_prismatic_multibody", Joints::Multibody),
    ] {
        let mut w = reference_world(joints);
        c.bench_function(label, |b| {
            b.iter(|| {
                w.step();
                black_box(w.bodies.len())
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
