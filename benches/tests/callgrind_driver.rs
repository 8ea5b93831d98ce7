//! A fixed-work driver for instruction counts (`valgrind --tool=callgrind`): one simulated
//! second of paper-sim-a (its force phase cut to 1 s, as `benches/benches/scenario.rs`) with
//! RK4 at the scenario's 50 µs or `imex` at 1 ms. Ignored: run by hand in release, e.g.
//! `cargo test --release -p phorce-benches --test callgrind_driver -- --ignored --exact one_second_imex`.

use phorce::runner::{RunSpec, run};
use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::Integrator;
use std::path::Path;

fn one_second(integrator: Integrator) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/paper-sim-a.toml");
    let mut file = ScenarioFile::load(&path).expect("scenarios/paper-sim-a.toml loads");
    if integrator == Integrator::Imex {
        file.simulation.integrator = Integrator::Imex;
        file.simulation.physics_step = 1e-3;
    }
    let mut phases = file.phases.clone();
    phases.truncate(1);
    phases[0].duration = 1.0;
    let mut spec = RunSpec::main(&file);
    spec.phases = &phases;
    let out = run(&spec, &mut |_| {}).expect("the scenario runs");
    assert!(out.metrics.diverged_at_s.is_none());
    println!("final q {:?}", out.final_state.q.as_slice());
}

#[test]
#[ignore = "a driver for callgrind, run by hand"]
fn one_second_rk4() {
    one_second(Integrator::Rk4);
}

#[test]
#[ignore = "a driver for callgrind, run by hand"]
fn one_second_imex() {
    one_second(Integrator::Imex);
}
