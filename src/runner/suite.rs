//! The runs of one scenario file: the main run, its variants (e.g. without `ρ`) and, for a
//! comparison matrix, every controller on every situation; run on std threads.

use std::sync::Mutex;

use super::{RunError, RunOutput, RunSpec, run, setup};
use crate::scenario::ScenarioFile;

/// All runs of `s`.
pub fn specs(s: &ScenarioFile) -> Vec<RunSpec<'_>> {
    if let Some(m) = &s.matrix {
        let mut out = Vec::new();
        for sit in &m.situations {
            for c in &m.controllers {
                out.push(RunSpec {
                    name: format!("{}/{}/{}", s.name, sit.name, c),
                    scenario: s,
                    variant: setup::variant(c),
                    // The force-control baseline of Table II is plain force control: no ρ.
                    without_shaping: c == "force",
                    environment: &sit.environment,
                    phases: &sit.phases,
                    disturbances: &sit.disturbances,
                    physics_step: None,
                    initial_setpoint: sit.initial_setpoint,
                    settle_with_impedance: None,
                    initial_from_task_energy: None,
                    tank: &s.tank,
                });
            }
        }
        return out;
    }
    let mut out = vec![RunSpec::main(s)];
    for v in &s.variants {
        let mut r = RunSpec::main(s);
        r.name = format!("{}/{}", s.name, v.name);
        r.without_shaping = v.without_shaping;
        r.settle_with_impedance = v.settle_with_impedance;
        r.initial_from_task_energy = v.initial_from_task_energy.clone();
        if let Some(t) = &v.tank {
            r.tank = t;
        }
        out.push(r);
    }
    out
}

/// Runs `specs` on up to `threads` std threads, reporting `(index, fraction)` progress.
/// Results are in the order of `specs`.
///
/// # Errors
/// The first [`RunError`].
pub fn run_all(
    specs: &[RunSpec<'_>],
    threads: usize,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Vec<RunOutput>, RunError> {
    let next = Mutex::new(0_usize);
    let results: Mutex<Vec<Option<Result<RunOutput, RunError>>>> =
        Mutex::new((0..specs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, specs.len().max(1)) {
            scope.spawn(|| {
                loop {
                    let i = {
                        let Ok(mut n) = next.lock() else { return };
                        let i = *n;
                        *n += 1;
                        i
                    };
                    if i >= specs.len() {
                        return;
                    }
                    let r = run(&specs[i], &mut |f| progress(i, f));
                    if let Ok(mut res) = results.lock() {
                        res[i] = Some(r);
                    }
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_default();
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(RunError::Model("a worker thread stopped".into()))))
        .collect()
}
