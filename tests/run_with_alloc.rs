//! The runner's loop through its controller interface allocates nothing per tick (its own
//! test binary: the counting allocator is this binary's global allocator).

use nalgebra::Const;
use phorce::control::UnifiedController;
use phorce::runner::{ControllerSetup, RunError, RunSpec, run_with};
use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::PhaseSpec;
use phorce_core::testing::{CountingAllocator, allocations};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// The allocations of a whole `run_with` of `duration` seconds of paper-sim-a.
fn allocations_of_a_run(s: &ScenarioFile, duration: f64) -> usize {
    let phases = [PhaseSpec {
        name: "regulate".into(),
        duration,
        force: true,
        setpoint_to: None,
        setpoint_velocity: None,
        circle: None,
    }];
    let spec = RunSpec {
        phases: &phases,
        ..RunSpec::main(s)
    };
    allocations(|| {
        let out = run_with(
            &spec,
            |setup: &ControllerSetup<'_, Const<7>>| {
                UnifiedController::try_new(setup.robot.clone(), setup.frame, *setup.params)
                    .map_err(|e| RunError::Controller(e.to_string()))
            },
            &mut |_| {},
        )
        .unwrap();
        assert!(out.metrics.diverged_at_s.is_none());
    })
}

/// A run of 0.35 s (350 ticks, 71 recorded rows) and one of 0.6 s (600 ticks, 121 rows)
/// make the same number of allocations up to the run's explanation strings: setup and the
/// metrics' vectors do not depend on the length (the recording's capacity is reserved once;
/// the metrics' vectors over all rows grow through the same capacities, both row counts lying
/// in (64, 128]), but the summary's explanations (`books.sampling_explained`,
/// `tank.bound_violations_explained`, `regulated_reason`) are formatted once per run only
/// when that run's books call for them, which depends on where the run stops (one
/// `format!` each; measured at 98c6594: 6471 allocations for the short run, 6470 for the long,
/// a difference of one, attributed to these strings, not traced). The bound allows two per
/// explanation. Any allocation in the loop —
/// per tick of the controller, the books or the plant — would show as 250 more.
#[test]
fn a_longer_run_makes_no_more_allocations() {
    let s = ScenarioFile::from_toml_str(
        include_str!("../scenarios/paper-sim-a.toml"),
        "paper-sim-a.toml",
    )
    .unwrap();
    let short = allocations_of_a_run(&s, 0.35);
    let long = allocations_of_a_run(&s, 0.6);
    assert!(short > 0, "the counting allocator is not installed");
    // Three explanations of at most two allocations each (see above).
    const EXPLANATIONS: usize = 6;
    assert!(
        short.abs_diff(long) <= EXPLANATIONS,
        "{short} allocations in 350 ticks, {long} in 600"
    );
}
