//! `phorce audit FILE.toml | NAME`: audit a scenario's controller and run for passivity.
//!
//! Three audits, each an outcome (a report), never an error:
//!
//! 1. **instantaneous** — the scenario's controller in its continuous form, as a
//!    port-Hamiltonian block ("block IV" without the motor, Sec. III-E), on random states,
//!    measured wrenches, PID integrals and tank energies around the scenario's start
//!    (phorce-verify's `audit_controller`): `Ṡ ≤ yᵀu` at its joint port;
//! 2. **structural** — the robot's `M(q)` symmetric positive definite and `Ṁ − 2C` skew at
//!    the start configuration;
//! 3. **the plant's blocks** — the robot (links, joint springs and motors as composed by
//!    phorce-dynamics) on random states within the joint limits, and the scenario's
//!    environment on random poses and twists near the contact (instantaneous audits);
//! 4. **trajectory** — the scenario's main run: the plant's energy books, the tank's ledger
//!    (an overdraft names the limit it broke, `tank.max_joint_speed`, and its value), and the
//!    controller side's books `Δ(S_I + T) + W_c − W_s ≤ tol` with the small explicit
//!    tolerance [`CONTROLLER_BOOKS_TOLERANCE`]. Sampling is not excused: the energy the held
//!    spring and damper create between samples (booked exactly per interval by the runner)
//!    is inside the residual, and is reported as its own figure ("sampling creates"). A
//!    sampled controller passes when something pays for it: its tank (the unified
//!    controller's tank is charged what sampling creates, `phorce_tanks::SampledTank`, so
//!    the held efforts and the tank are passive together at the sample level) or its own
//!    held damping, absorbing more than sampling creates (the energy form of Colgate &
//!    Schenkel's `b > KT/2`, see `phorce_verify::lti::colgate_schenkel`). When the books
//!    fail and the unpaid part of sampling's energy is at least half the excess, the line
//!    names sampling as the source.
//!
//! **A controller of your own** ([`crate::runner::run_with`], any
//! [`SampledController`](crate::runner::SampledController)) gets audit 4 as `phorce audit`
//! runs it, from [`trajectory`] on its run: the controller side's books (the same
//! `books.controller_passive`, tolerance and figures), sampling, the plant's books and, when
//! it reports a ledger, its tank's. It does not get audit 1: the instantaneous audit needs
//! the controller's continuous form as a port-Hamiltonian block, which the runner's
//! interface does not ask for (audit it yourself with `phorce_verify`'s
//! `InstantaneousAudit`, as `examples/audit_your_controller.rs` does); audits 2 and 3 are
//! the plant's and do not depend on the controller (`phorce audit` on the scenario runs them).
//!
//! `--cases` below [`MIN_CASES`] is refused (exit 2). The output is written to stdout as one
//! block; a closed stdout (`phorce audit … | head`) ends the output quietly, the exit code
//! unchanged.
//!
//! Exit code 0 when every audit passes, 1 when one finds a violation, 2 on bad input.

use std::fmt::Write as _;
use std::path::PathBuf;

use nalgebra::{Isometry3, SVector, Translation3, Vector3, Vector6};
use phorce_control::{ControlledRobot, UnifiedController};
use phorce_dynamics::RobotData;
use phorce_dynamics::blocks::{FlexibleJointDiagram, RigidBodyBlock};
use phorce_dynamics::environment::{ENVIRONMENT_STATE_DIM, EnvironmentBlock};
use phorce_verify::controller::{ControllerCaseRanges, audit_controller, reference_near};
use phorce_verify::instantaneous::{InstantaneousAudit, InstantaneousReport};
use phorce_verify::proptest::prelude::*;
use phorce_verify::strategies::{JointLimits, JointState, joint_state, unit_quaternion};
use phorce_verify::structural::{coriolis_skew, mass_matrix};
use serde_json::json;

use super::{CliError, load};
use crate::report;
use crate::runner::{self, RunSpec, setup};
use crate::say;

/// The fewest random cases `--cases` accepts: the controller audit's deterministic corner
/// cases run first whatever the count, and the random ones must be enough for the plant's
/// audits (a quarter of them, at least 16 each) to mean something; fewer is refused with
/// exit code 2.
pub const MIN_CASES: u32 = 64;

pub use crate::runner::metrics::CONTROLLER_BOOKS_TOLERANCE;

/// Arguments of `phorce audit`.
#[derive(Debug, clap::Args)]
pub struct AuditArgs {
    /// The scenario: a file (TOML), a built-in name (`phorce list`), or NAME for
    /// scenarios/NAME.toml.
    pub scenario: String,
    /// Change one value of the scenario, e.g. `--set tank.lower_limit=0.5` (repeatable;
    /// validated as the file; recorded in audit.json as `overrides`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The output directory (the audit writes DIR/NAME/audit.json, NAME being the scenario's name).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Random cases of the instantaneous audit (at least 64; the corner cases run first).
    #[arg(long, default_value_t = 256)]
    pub cases: u32,
    /// Seed of the random cases.
    #[arg(long, default_value_t = 0x5eed)]
    pub seed: u64,
}

/// One line of the table for an instantaneous report.
fn summary(r: &InstantaneousReport) -> String {
    match &r.counterexample {
        Some(c) => format!(
            "counterexample after {} cases: {} (Ḣ = {:.4e} W, yᵀu = {:.4e} W, margin {:.3e} W)",
            r.cases, c.kind, c.hdot, c.supplied, c.margin
        ),
        None if r.unjudged > 0 => format!(
            "{} cases ({} at storage kinks not judged), smallest margin {:.3e} W",
            r.cases, r.unjudged, r.min_margin
        ),
        None => format!("{} cases, smallest margin {:.3e} W", r.cases, r.min_margin),
    }
}

/// One line of the audit table.
#[derive(Clone, Debug, PartialEq)]
pub struct AuditLine {
    /// What was audited (`trajectory (controller side)`, ...).
    pub audit: &'static str,
    /// Whether it passed.
    pub pass: bool,
    /// The figures behind the verdict.
    pub detail: String,
}

/// The trajectory audit of one run's books (audit 4 of the [module docs](self)): its lines
/// and the figures of the controller side.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryAudit {
    /// The controller side (`Δ(S_I + T) + W_c − W_s ≤ tol`), sampling (informational), the
    /// plant's books, and the tank's ledger when the run has one.
    pub lines: Vec<AuditLine>,
    /// The controller side's tolerance [`CONTROLLER_BOOKS_TOLERANCE`] at the run's scale \[J\].
    pub controller_books_tolerance_j: f64,
    /// What sampling created \[J\].
    pub sampling_created_j: f64,
    /// What a tank paid of it \[J\].
    pub sampling_paid_j: f64,
}

impl TrajectoryAudit {
    /// Whether every line passed.
    pub fn passive(&self) -> bool {
        self.lines.iter().all(|l| l.pass)
    }
}

/// Audits the books of `out`, a run of scenario `s` (the built-in controller's or a user's
/// from [`crate::runner::run_with`]): the same trajectory lines `phorce audit` prints.
pub fn trajectory(s: &crate::scenario::ScenarioFile, out: &runner::RunOutput) -> TrajectoryAudit {
    let mut lines = Vec::new();
    let b = &out.metrics.books;
    let ctrl_scale = b.controller_storage_change_j.abs()
        + b.controller_port_work_j.abs()
        + b.setpoint_work_j.abs();
    let ctrl_tol = CONTROLLER_BOOKS_TOLERANCE.at(ctrl_scale);
    let ctrl_pass = b.controller_residual_j <= ctrl_tol;
    let sampling = b.sampling_created_j;
    let paid = b.sampling_paid_j;
    let unpaid = sampling - paid;
    let absorbed = unpaid - b.controller_residual_j;
    lines.push(AuditLine {
    audit: "trajectory (controller side)",
    pass: ctrl_pass,
    detail: if ctrl_pass {
        format!(
            "Δ(S_I+T) + W_c − W_s = {:.4e} J ≤ {:.1e} J",
            b.controller_residual_j, ctrl_tol
        )
    } else if unpaid >= 0.5 * b.controller_residual_j {
        format!(
            "Δ(S_I+T) + W_c − W_s = {:.4e} J > {:.1e} J: sampling creates {:.4e} J, {:.4e} J of it unpaid by a tank ({:.0} % of the excess), more than the controller absorbs ({:.4e} J): the sampled controller is active at this rate (its damping does not cover the held spring's KT/2)",
            b.controller_residual_j,
            ctrl_tol,
            sampling,
            unpaid,
            100.0 * unpaid / b.controller_residual_j,
            absorbed
        )
    } else {
        format!(
            "Δ(S_I+T) + W_c − W_s = {:.4e} J > {:.1e} J: the controller creates energy beyond the {:.4e} J of sampling its tank did not pay",
            b.controller_residual_j, ctrl_tol, unpaid
        )
    },
});
    lines.push(AuditLine {
    audit: "trajectory (sampling, informational)",
    pass: true,
    detail: format!(
        "sampling creates {:.4e} J (zero-order hold of the spring and of the damping), the tank pays {:.4e} J, the rest is booked as generated; the controller absorbs {:.4e} J, the plant dissipates {:.4e} J",
        sampling,
        paid,
        absorbed,
        b.joint_dissipation_j + b.environment_dissipation_j
    ),
});
    // The plant's books close to the integrator's accuracy, not to round-off: RK4 at the
    // scenarios' 50 µs leaves ~1e-10 of the energy turned over; the imex splitting at 1 ms
    // leaves 1.6e-6, set at impacts whose onset inside a step it does not locate (5.3e-7 at
    // 0.5 ms; tests/imex.rs), so its tolerance is ten times RK4's.
    let rel = match s.simulation.integrator {
        crate::scenario::schema::Integrator::Rk4 => 1e-6,
        crate::scenario::schema::Integrator::Imex => 1e-5,
    };
    let plant_ok = b.plant_residual_j.abs() <= rel * b.plant_scale_j.max(1.0);
    lines.push(AuditLine {
        audit: "trajectory (plant books)",
        pass: plant_ok,
        detail: format!(
            "residual {:.3e} J of {:.3e} J",
            b.plant_residual_j, b.plant_scale_j
        ),
    });
    if let Some(t) = &out.metrics.tank {
        let closes = t.ledger_residual_j.abs() <= 1e-9 * (1.0 + t.from_dissipation_j.abs());
        let mut detail = format!(
            "residual {:.2e} J, overdraft {:.2e} J",
            t.ledger_residual_j, t.overdraft_j
        );
        if t.bound_violations > 0 {
            let _ = write!(
                detail,
                "; {} intervals exceeded tank.max_joint_speed = {} rad/s",
                t.bound_violations, s.tank.max_joint_speed
            );
        }
        if t.unpaid_sampling_j > 0.0 {
            let _ = write!(
                detail,
                "; the empty tank could not pay {:.3e} J of what sampling created",
                t.unpaid_sampling_j
            );
        }
        if t.overdraft_j > 0.0 {
            let _ = write!(
                detail,
                ": the tank delivered {:.3e} J beyond its reservation (raise tank.max_joint_speed or slow the motion)",
                t.overdraft_j
            );
        }
        if !closes {
            let _ = write!(detail, ": the ledger does not close");
        }
        lines.push(AuditLine {
            audit: "trajectory (tank ledger)",
            pass: closes && t.overdraft_j == 0.0,
            detail,
        });
    }
    TrajectoryAudit {
        lines,
        controller_books_tolerance_j: ctrl_tol,
        sampling_created_j: sampling,
        sampling_paid_j: paid,
    }
}

/// Runs `phorce audit`; returns whether every audit passed.
///
/// # Errors
/// [`CliError::BadInput`] for an unknown scenario, an invalid file or `--set`, or a scenario
/// that cannot be set up; [`CliError::WriteFailed`] for an unwritable `--out` (checked
/// before any work).
pub fn run(args: &AuditArgs) -> Result<bool, CliError> {
    if args.cases < MIN_CASES {
        return Err(CliError::BadInput(format!(
            "--cases {}: an audit needs at least {MIN_CASES} random cases (a pass on fewer means little)",
            args.cases
        )));
    }
    let loaded = load::scenario(&args.scenario, &args.set)?;
    let dir = args.out.join(&loaded.file.name);
    report::ensure_writable(&dir).map_err(CliError::WriteFailed)?;
    let s = &loaded.file;
    let failed = |e: &dyn std::fmt::Display| CliError::BadInput(format!("{}: {e}", loaded.shown));
    if let Some(urdf) = &s.robot.urdf {
        // The audit's plant and trajectory checks are written for the shipped LWR-III.
        return Err(CliError::BadInput(format!(
            "{}: robot.urdf = \"{urdf}\": phorce audit audits the shipped LWR-III only \
             (leave robot.urdf out); `phorce run` runs any robot",
            loaded.shown
        )));
    }
    let (rigid, flexible) = setup::lwr3().map_err(|e| failed(&e))?;
    let variant = setup::variant(&s.controller.variant);
    let params = setup::params(s, variant, false, s.tank.lower_limit);
    let robot = if s.robot.joints == crate::scenario::schema::Joints::Flexible {
        ControlledRobot::Flexible(flexible.clone())
    } else {
        ControlledRobot::Rigid(rigid.clone())
    };
    let controller = UnifiedController::try_new(robot, &s.robot.frame, params)
        .map_err(|e| CliError::BadInput(format!("{}: controller: {e}", s.name)))?;
    let q0: SVector<f64, 7> = SVector::from_iterator(s.robot.q0_deg.iter().map(|d| d.to_radians()));
    let desired = Vector3::from(s.task.desired_force);
    let wrench = Vector6::new(desired.x, desired.y, desired.z, 0.0, 0.0, 0.0);
    let mut lines = Vec::new();

    // 1. Instantaneous.
    let reference = reference_near(&controller, &q0, Vector3::new(0.0, 0.0, -0.05), wrench)
        .map_err(|e| failed(&e))?;
    let ranges = ControllerCaseRanges::around(q0.as_slice(), &controller);
    let inst = audit_controller(&controller, &reference, &ranges, args.cases, args.seed)
        .map_err(|e| failed(&e))?;
    lines.push(AuditLine {
        audit: "instantaneous (controller block)",
        pass: inst.verdict.is_pass(),
        detail: summary(&inst),
    });

    // 2. Structural.
    let mut data = RobotData::new(&rigid);
    let m = mass_matrix(&rigid, &mut data, &q0).map_err(|e| failed(&e))?;
    let v = SVector::<f64, 7>::from_element(0.3);
    let c = coriolis_skew(&rigid, &mut data, &q0, &v).map_err(|e| failed(&e))?;
    lines.push(AuditLine {
        audit: "structural M(q0) SPD",
        pass: m.verdict.is_pass(),
        detail: format!(
            "eigenvalues in [{:.3e}, {:.3e}]",
            m.min_eigenvalue, m.max_eigenvalue
        ),
    });
    lines.push(AuditLine {
        audit: "structural Ṁ − 2C skew",
        pass: c.verdict.is_pass(),
        detail: format!(
            "max |A + Aᵀ| = {:.3e} (tolerance {:.1e})",
            c.asymmetry, c.tolerance
        ),
    });

    // 3. The plant's blocks: the robot (links, joint springs, motors) and the environment.
    let fail = |e: phorce_verify::VerifyError| failed(&e);
    let plant_cases = (args.cases / 4).max(16);
    let robot_report = if s.robot.joints == crate::scenario::schema::Joints::Flexible {
        let fj = FlexibleJointDiagram::try_new(&flexible).map_err(|e| failed(&e))?;
        let n = fj.joints();
        let limits = JointLimits::from_model(&rigid, std::f64::consts::PI, 2.0).map_err(fail)?;
        let layout = FlexibleJointDiagram::try_new(&flexible).map_err(|e| failed(&e))?;
        let cases = (
            joint_state(&limits),
            prop::collection::vec(-0.02..0.02f64, n),
            prop::collection::vec(-2.0..2.0f64, n),
            phorce_verify::strategies::mixed(n, 100.0),
        )
            .prop_map(
                move |(st, phi, thd, tau): (JointState, Vec<f64>, Vec<f64>, Vec<f64>)| {
                    let theta: Vec<f64> = st.q.iter().zip(&phi).map(|(q, p)| q + p).collect();
                    let mut x = vec![0.0; 5 * n];
                    layout.state_into(st.q.as_slice(), st.v.as_slice(), &theta, &thd, &mut x);
                    (x, tau)
                },
            );
        InstantaneousAudit::new(&fj.diagram)
            .with_name("flexible-joint robot")
            .with_cases(plant_cases)
            .with_seed(args.seed)
            .with_balance(true)
            .run(cases)
            .map_err(fail)?
    } else {
        let robot = RigidBodyBlock::new(rigid.clone());
        let limits = JointLimits::from_model(&rigid, std::f64::consts::PI, 2.0).map_err(fail)?;
        let cases = (
            joint_state(&limits),
            phorce_verify::strategies::mixed(7, 100.0),
        )
            .prop_map(|(st, tau)| (st.stacked(), tau));
        InstantaneousAudit::new(&robot)
            .with_name("rigid robot")
            .with_cases(plant_cases)
            .with_seed(args.seed)
            .with_balance(true)
            .run(cases)
            .map_err(fail)?
    };
    lines.push(AuditLine {
        audit: "instantaneous (robot plant)",
        pass: robot_report.verdict.is_pass(),
        detail: summary(&robot_report),
    });
    let env = crate::runner::world::build(&s.environment)
        .map_err(|e| CliError::BadInput(format!("{}: environment: {e}", s.name)))?;
    let env_block = EnvironmentBlock::new(env);
    let p0 = reference.setpoint.translation.vector;
    let env_cases = (
        prop::array::uniform3(-0.1..0.1f64),
        unit_quaternion(),
        phorce_verify::strategies::mixed(6, 1.0),
    )
        .prop_map(move |(dp, rot, twist)| {
            let pose = Isometry3::from_parts(Translation3::from(p0 + Vector3::from(dp)), rot);
            let mut x = vec![0.0; ENVIRONMENT_STATE_DIM];
            EnvironmentBlock::<Box<dyn phorce_dynamics::environment::Environment>>::state_from_pose(
                &pose, &mut x,
            );
            (x, twist)
        });
    // The exact storage gradient instead of finite differences: the one-sided contact's
    // storage is C¹ but not C² at the surface and on the rounded edge, where a
    // finite-difference rate has no valid error bound. The scenario environments (wall, table,
    // friction) store energy as a function of the contact point's position only, and
    // ∂H/∂p = −f (the elastic force on the robot, the contact at zero twist).
    let grad_env = crate::runner::world::build(&s.environment)
        .map_err(|e| CliError::BadInput(format!("{}: environment: {e}", s.name)))?;
    let gradient = move |x: &[f64], g: &mut [f64]| {
        type Env = EnvironmentBlock<Box<dyn phorce_dynamics::environment::Environment>>;
        let c = grad_env.contact(&Env::pose_from_state(x), &Vector6::zeros());
        g.fill(0.0);
        for i in 0..3 {
            g[i] = -c.wrench[i];
        }
    };
    let env_report = InstantaneousAudit::new(&env_block)
        .with_name("environment")
        .with_gradient(&gradient)
        .with_cases(plant_cases)
        .with_seed(args.seed)
        .with_balance(true)
        .run(env_cases)
        .map_err(fail)?;
    lines.push(AuditLine {
        audit: "instantaneous (environment)",
        pass: env_report.verdict.is_pass(),
        detail: summary(&env_report),
    });

    // 4. Trajectory: the main run's books. A run the step check refuses because its sampled
    // loop grows (one period's spectral radius above 1: the held impedance creates energy
    // faster than anything absorbs it) is the audit's finding, not bad input: a violation
    // that names sampling.
    let trajectory = 'trajectory: {
        let out = match runner::run(&RunSpec::main(s), &mut |_| {}) {
            Ok(out) => out,
            Err(runner::RunError::SampledLoop {
                rate,
                radius,
                damping,
            }) => {
                lines.push(AuditLine {
                audit: "trajectory (controller side)",
                pass: false,
                detail: format!(
                    "not run: sampling creates energy faster than the loop absorbs it (the held impedance loop's one-period map at {rate} Hz has spectral radius {radius:.6} > 1; largest discrete damping D h/m = {damping:.3e}): the sampled controller is active at this rate"
                ),
            });
                break 'trajectory None;
            }
            Err(e) => return Err(failed(&e)),
        };
        let t = trajectory(s, &out);
        lines.extend(t.lines);
        Some((
            json!(out.metrics.books),
            t.controller_books_tolerance_j,
            t.sampling_created_j,
            t.sampling_paid_j,
        ))
    };

    // Report.
    let passive = lines.iter().all(|l| l.pass);
    let mut table = format!("audit of `{}` (controller `{}`)\n", s.name, variant.name());
    for l in &lines {
        let _ = writeln!(
            table,
            "  {:<34} {:<9} {}",
            l.audit,
            if l.pass { "pass" } else { "VIOLATION" },
            l.detail
        );
    }
    let _ = writeln!(
        table,
        "verdict: {}",
        if passive { "passive" } else { "NOT passive" }
    );
    super::output::text(&table);
    for r in [&inst, &robot_report, &env_report] {
        if r.counterexample.is_some() {
            say!("\n{r}");
        }
    }
    let mut json = report::summary::scenario_provenance(&loaded);
    json.extend(
        json!({
            "scenario": s.name,
            "controller": variant.name(),
            "passive": passive,
            "audits": lines.iter().map(|l| json!({
                "audit": l.audit, "pass": l.pass, "detail": l.detail
            })).collect::<Vec<_>>(),
            "instantaneous": {
                "verdict": inst.verdict.to_string(),
                "cases": inst.cases,
                "seed": inst.seed,
                "min_margin_w": inst.min_margin,
                "counterexample": inst.counterexample.as_ref().map(|c| json!({
                    "kind": c.kind.to_string(), "corner_case": c.corner,
                    "x": c.x, "state_labels": c.state_labels,
                    "u": c.u, "input_labels": c.input_labels,
                    "hdot_w": c.hdot, "supplied_w": c.supplied,
                    "dissipation_w": c.dissipation, "margin_w": c.margin,
                    "tolerance_w": c.tolerance,
                })),
            },
            "books": trajectory.as_ref().map(|t| &t.0),
            "controller_books_tolerance_j": trajectory.as_ref().map(|t| t.1),
            "sampling_created_j": trajectory.as_ref().map(|t| t.2),
            "sampling_paid_j": trajectory.as_ref().map(|t| t.3),
        })
        .as_object()
        .cloned()
        .unwrap_or_default(),
    );
    let path = dir.join("audit.json");
    report::summary::write_json(&path, &json).map_err(CliError::WriteFailed)?;
    say!("wrote {}", path.display());
    Ok(passive)
}
