//! One simulated second of the facade's scenario runner (`phorce::runner::run`), the closed
//! loop of the paper's simulation: `scenarios/paper-sim-a.toml` (flexible-joint LWR III against
//! the wall, the unified controller with tank at 1 kHz, RK4 physics at the scenario's 50 µs,
//! recording at 200 Hz), its force phase cut to 1 s:
//! `simulation/scenario_second/lwr3/const` (the runner uses `Const<7>`), and the same with
//! `simulation.integrator = "imex"` at one plant step per 1 ms controller period
//! (`physics_step = 1e-3`): `simulation/scenario_second_imex/lwr3/const` (its linear part
//! formed every `simulation.imex_reuse` = 10 steps, the default), and with it formed at every
//! step: `simulation/scenario_second_imex_every_step/lwr3/const`.
//!
//! The runner allocates its recording and metrics per run (not per tick); this times the
//! whole run as a user of `phorce run` gets it.

use criterion::{Criterion, criterion_group, criterion_main};
use phorce::runner::{RunSpec, run};
use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::Integrator;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn scenario(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-sim-a.toml");
    let file = ScenarioFile::load(&path).expect("scenarios/paper-sim-a.toml loads");
    let mut phases = file.phases.clone();
    phases.truncate(1);
    phases[0].duration = 1.0;
    let mut spec = RunSpec::main(&file);
    spec.phases = &phases;
    let out = run(&spec, &mut |_| {}).expect("the scenario runs");
    assert!(
        out.metrics.diverged_at_s.is_none(),
        "paper-sim-a diverged in its first second"
    );
    let mut imex_file = file.clone();
    imex_file.simulation.integrator = Integrator::Imex;
    imex_file.simulation.physics_step = 1e-3;
    let mut imex = RunSpec::main(&imex_file);
    imex.phases = &phases;
    let out = run(&imex, &mut |_| {}).expect("the scenario runs with imex");
    assert!(
        out.metrics.diverged_at_s.is_none() && out.metrics.physics_step_s == 1e-3,
        "paper-sim-a with imex at 1 ms diverged or was subdivided"
    );
    // The same with the linear part formed at every step (`simulation.imex_reuse = 1`).
    let mut every_file = imex_file.clone();
    every_file.simulation.imex_reuse = core::num::NonZeroUsize::MIN;
    let mut every = RunSpec::main(&every_file);
    every.phases = &phases;
    let mut group = c.benchmark_group("simulation");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    group.bench_function("scenario_second/lwr3/const", |b| {
        b.iter(|| black_box(run(black_box(&spec), &mut |_| {}).map(|o| o.final_state)))
    });
    group.bench_function("scenario_second_imex/lwr3/const", |b| {
        b.iter(|| black_box(run(black_box(&imex), &mut |_| {}).map(|o| o.final_state)))
    });
    group.bench_function("scenario_second_imex_every_step/lwr3/const", |b| {
        b.iter(|| black_box(run(black_box(&every), &mut |_| {}).map(|o| o.final_state)))
    });
    group.finish();
}

criterion_group!(benches, scenario);
criterion_main!(benches);
