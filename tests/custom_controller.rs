//! The runner's controller interface (`phorce::runner::SampledController`) and its entry
//! point for a user's controller (`run_with`): the built-in controller through `run_with` is
//! the built-in run, and a user's controller that injects energy is caught by the books and
//! the trajectory audit, by exactly the work it injected.

use std::cell::Cell;
use std::rc::Rc;

use nalgebra::{Const, Isometry3, SVector};
use phorce::audit;
use phorce::control::{
    ControlledRobot, Measurement, Reference, RobotContext, TickReport, UnifiedController,
    VelocityMode,
};
use phorce::dynamics::{FixedPointOptions, FrameId};
use phorce::runner::{ControllerSetup, RunError, RunSpec, SampledController, run, run_with};
use phorce::scenario::ScenarioFile;
use phorce::scenario::schema::PhaseSpec;
use phorce::tanks::Ledger;

type N7 = Const<7>;
type V7 = SVector<f64, 7>;

fn paper_sim_a() -> ScenarioFile {
    ScenarioFile::from_toml_str(
        include_str!("../scenarios/paper-sim-a.toml"),
        "paper-sim-a.toml",
    )
    .unwrap()
}

fn phase(duration: f64) -> [PhaseSpec; 1] {
    [PhaseSpec {
        name: "regulate".into(),
        duration,
        force: true,
        setpoint_to: None,
        setpoint_velocity: None,
        circle: None,
    }]
}

/// The built-in controller built by the user's closure from the [`ControllerSetup`] and run
/// by `run_with` gives the built-in run bit for bit (the same recording, the same books):
/// `run_with` is the runner's one path, not a second one.
#[test]
fn the_builtin_controller_through_run_with_is_the_builtin_run() {
    let s = paper_sim_a();
    let phases = phase(0.3);
    let spec = RunSpec {
        phases: &phases,
        ..RunSpec::main(&s)
    };
    let builtin = run(&spec, &mut |_| {}).unwrap();
    let mine = run_with(
        &spec,
        |setup: &ControllerSetup<'_, N7>| {
            UnifiedController::try_new(setup.robot.clone(), setup.frame, *setup.params)
                .map_err(|e| RunError::Controller(e.to_string()))
        },
        &mut |_| {},
    )
    .unwrap();
    assert!(builtin.recording.rows().count() > 50);
    assert!(
        builtin.recording.rows().eq(mine.recording.rows()),
        "recordings differ"
    );
    let (a, b) = (&builtin.metrics.books, &mine.metrics.books);
    assert_eq!(a.controller_residual_j, b.controller_residual_j);
    assert_eq!(a.controller_port_work_j, b.controller_port_work_j);
    assert_eq!(builtin.metrics.controller, mine.metrics.controller);
    assert!(b.controller_passive);
    assert!(audit::trajectory(&s, &mine).passive());
}

/// Gravity compensation plus a constant joint torque `b`: a controller with no storage that
/// does work `Σ bᵀΔθ` on the robot (an active controller). It sums that work itself, from
/// the positions it measures, into `work` (shared with the test).
struct Bias {
    robot: ControlledRobot<N7>,
    frame: FrameId,
    bias: V7,
    work: Rc<Cell<f64>>,
}

struct BiasState {
    context: RobotContext<N7>,
    gravity: V7,
    zero: V7,
    theta: Option<V7>,
}

impl SampledController<N7> for Bias {
    type State = BiasState;

    fn name(&self) -> &str {
        "bias"
    }

    fn has_spring(&self) -> bool {
        false
    }

    fn has_tank(&self) -> bool {
        false
    }

    fn new_state(&self) -> BiasState {
        BiasState {
            context: RobotContext::new(&self.robot),
            gravity: V7::zeros(),
            zero: V7::zeros(),
            theta: None,
        }
    }

    fn tick(
        &self,
        s: &mut BiasState,
        m: &Measurement<'_, N7>,
        _: &Reference,
        tau: &mut V7,
    ) -> TickReport {
        s.context
            .update(
                &self.robot,
                self.frame,
                VelocityMode::Exact,
                FixedPointOptions::default(),
                m.position,
                m.velocity,
            )
            .unwrap();
        if let Some(before) = s.theta {
            self.work
                .set(self.work.get() + self.bias.dot(&(m.position - before)));
        }
        s.theta = Some(*m.position);
        s.gravity.copy_from(s.context.gravity());
        *tau = s.gravity + self.bias;
        TickReport {
            pose: *s.context.pose(),
            ..TickReport::default()
        }
    }

    fn gravity_compensation_into(&self, s: &BiasState, _: &Measurement<'_, N7>, g: &mut V7) {
        g.copy_from(&s.gravity);
    }

    fn held_dissipative_torque<'s>(&self, s: &'s BiasState) -> &'s V7 {
        &s.zero
    }

    fn held_force_torque<'s>(&self, s: &'s BiasState) -> &'s V7 {
        &s.zero
    }

    fn spring_storage(&self, _: &BiasState, _: &Isometry3<f64>, _: &Isometry3<f64>) -> f64 {
        0.0
    }

    fn tank_ledger<'s>(&self, _: &'s BiasState) -> Option<&'s Ledger> {
        None
    }

    fn faults(&self, _: &BiasState) -> u64 {
        0
    }
}

/// A user's active controller is caught: the runner's port work `W_c` (held torque less
/// gravity compensation, times the plant's `Δθ`) is the work the controller summed itself
/// from the positions it measured (a second method: the same intervals — the run ends at a
/// tick, so the last interval integrated is the last one the controller saw — summed apart,
/// so equal to round-off: 1e-12 relative for ~300 terms); having no storage, its books'
/// residual is that work, the books say not passive, and the trajectory audit fails on the
/// controller side.
#[test]
fn an_active_user_controller_fails_the_books_by_the_work_it_did() {
    let s = paper_sim_a();
    let phases = phase(0.3);
    let spec = RunSpec {
        name: "paper-sim-a/bias".into(),
        phases: &phases,
        ..RunSpec::main(&s)
    };
    let mut bias = V7::zeros();
    bias[0] = 2.0;
    let work = Rc::new(Cell::new(0.0));
    let out = run_with(
        &spec,
        |setup: &ControllerSetup<'_, N7>| {
            let frame = setup
                .robot
                .rigid()
                .frame_id(setup.frame)
                .map_err(|e| RunError::Model(e.to_string()))?;
            Ok(Bias {
                robot: setup.robot.clone(),
                frame,
                bias,
                work: Rc::clone(&work),
            })
        },
        &mut |_| {},
    )
    .unwrap();
    let b = &out.metrics.books;
    assert_eq!(out.metrics.controller, "bias");
    // 2 N·m on the base joint for 0.3 s: the arm turns, the bias does positive work.
    let w = work.get();
    assert!(w > 1e-3, "{w}");
    assert!(
        (b.controller_port_work_j - w).abs() <= 1e-12 * w,
        "{} vs {w}",
        b.controller_port_work_j
    );
    assert!(!b.controller_passive);
    assert!((b.controller_residual_j - w).abs() <= 1e-12 * w);
    let t = audit::trajectory(&s, &out);
    assert!(!t.passive());
    assert!(
        t.lines
            .iter()
            .any(|l| l.audit == "trajectory (controller side)" && !l.verdict.is_pass())
    );
}

/// A controller for seven joints on a scenario whose robot has another number is refused,
/// naming both.
#[test]
fn a_controller_of_the_wrong_dimension_is_refused() {
    let s = ScenarioFile::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/robots/ur5-fig7.toml"
    )))
    .unwrap();
    let err = run_with(
        &RunSpec::main(&s),
        |setup: &ControllerSetup<'_, N7>| {
            UnifiedController::try_new(setup.robot.clone(), setup.frame, *setup.params)
                .map_err(|e| RunError::Controller(e.to_string()))
        },
        &mut |_| {},
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("7 joints") && err.to_string().contains("has 6"),
        "{err}"
    );
}
