//! The audit of a scenario, as `phorce audit` runs it and a sweep collects it
//! (`collect.audit = true`): its controller and its run audited for passivity, a typed
//! [`Audit`] (the verdict, one [`AuditLine`] per audit with its figures, the instantaneous
//! reports and the trajectory's books) that the CLI prints and writes as `audit.json`.
//!
//! The robot is the runner's ([`crate::runner::setup::robot`]): the shipped LWR-III or a
//! `robot.urdf`, flexible joints or rigid joints with the drives' armature, any number of
//! joints (`Const<7>` or `Dyn`, one code path).
//!
//! Four groups of audits, each a verdict, never an error:
//!
//! 1. **instantaneous** — the scenario's controller in its continuous form, as a
//!    port-Hamiltonian block ("block IV" without the motor, Sec. III-E), on random states,
//!    measured wrenches, PID integrals and tank energies around the scenario's start
//!    (phorce-verify's `audit_controller`): `Ṡ ≤ yᵀu` at its joint port;
//! 2. **structural** — the links' `M(q)` (without armature) symmetric positive definite and
//!    `Ṁ − 2C` skew at the start configuration;
//! 3. **the plant's blocks** — the robot (links, joint springs and motors as composed by
//!    phorce-dynamics; rigid links with their armature on `M(q)`'s diagonal, as the runner's
//!    plant) on random states within the joint limits, and the scenario's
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
//! The verdict ([`AuditVerdict`]) is `Violation` when an audit found one, else `Inconclusive`
//! when an audit judged no case (phorce-verify's [`Verdict::Inconclusive`]), else `Passive`.

use std::fmt::Write as _;

use nalgebra::{
    Const, DefaultAllocator, Dyn, Isometry3, OMatrix, OVector, Translation3, U1, U6, Vector3,
    Vector6,
};
use phorce_control::{UnifiedController, UnifiedState};
use phorce_dynamics::RobotData;
use phorce_dynamics::blocks::{FlexibleJointDiagram, RigidBodyBlock};
use phorce_dynamics::environment::{ENVIRONMENT_STATE_DIM, EnvironmentBlock};
use phorce_verify::Verdict;
use phorce_verify::controller::{ControllerCaseRanges, audit_controller, reference_near};
use phorce_verify::instantaneous::{InstantaneousAudit, InstantaneousReport};
use phorce_verify::proptest::prelude::*;
use phorce_verify::strategies::{JointLimits, JointState, joint_state, unit_quaternion};
use phorce_verify::structural::{coriolis_skew, mass_matrix};
use serde_json::{Value, json};

use crate::runner::{self, RunAllocator, RunDim, RunOutput, RunSpec, setup};
use crate::scenario::ScenarioFile;

pub use crate::runner::metrics::CONTROLLER_BOOKS_TOLERANCE;

/// The fewest random cases an audit accepts: the controller audit's deterministic corner
/// cases run first whatever the count, and the random ones must be enough for the plant's
/// audits (a quarter of them, at least 16 each) to mean something.
pub const MIN_CASES: u32 = 64;

/// The random cases and their seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AuditOptions {
    /// Random cases of the controller's instantaneous audit (at least [`MIN_CASES`]); the
    /// plant's audits take a quarter of them, at least 16 each.
    pub cases: u32,
    /// Seed of the random cases.
    pub seed: u64,
}

impl Default for AuditOptions {
    /// `phorce audit`'s defaults: 256 cases, seed `0x5eed`.
    fn default() -> Self {
        Self {
            cases: 256,
            seed: 0x5eed,
        }
    }
}

/// The audit's verdict on the scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AuditVerdict {
    /// Every audit passed.
    Passive,
    /// An audit found a violation (its line says which and by how much).
    Violation,
    /// No audit found a violation, and one judged no case.
    Inconclusive,
}

impl AuditVerdict {
    /// `passive`, `violation` or `inconclusive` (as a sweep's table writes it).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Passive => "passive",
            Self::Violation => "violation",
            Self::Inconclusive => "inconclusive",
        }
    }
}

/// One audit's line: its name, its verdict, its figures in words.
#[derive(Debug, Clone, PartialEq)]
pub struct AuditLine {
    /// The audit (`instantaneous (controller block)`, `trajectory (controller side)`, ...).
    pub audit: &'static str,
    /// Its verdict.
    pub verdict: Verdict,
    /// Its figures (margins, residuals, tolerances).
    pub detail: String,
}

/// The trajectory audit's figures (the main run's books).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The run's energy books (`summary.json`'s `books`).
    pub books: Value,
    /// The controller side's tolerance at this run's scale \[J\].
    pub controller_books_tolerance_j: f64,
    /// The energy sampling created \[J\].
    pub sampling_created_j: f64,
    /// The part of it a tank paid \[J\].
    pub sampling_paid_j: f64,
}

/// The trajectory audit of one run (audit 4 of the [module docs](self)): its lines and its
/// figures. [`trajectory`] makes it from any run, the built-in controller's or a user's
/// ([`crate::runner::run_with`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryAudit {
    /// The controller side (`Δ(S_I + T) + W_c − W_s ≤ tol`), sampling (informational), the
    /// plant's books, and the tank's ledger when the run has one.
    pub lines: Vec<AuditLine>,
    /// The figures behind them.
    pub figures: Trajectory,
}

impl TrajectoryAudit {
    /// Whether every line passed.
    pub fn passive(&self) -> bool {
        self.lines.iter().all(|l| l.verdict.is_pass())
    }
}

/// The audit of a scenario (see the module docs).
#[derive(Debug, Clone)]
pub struct Audit {
    /// The scenario's name.
    pub scenario: String,
    /// The controller variant's name.
    pub controller: String,
    /// The verdict.
    pub verdict: AuditVerdict,
    /// One line per audit, in the order run.
    pub lines: Vec<AuditLine>,
    /// The controller's instantaneous audit.
    pub instantaneous: InstantaneousReport,
    /// The robot plant's instantaneous audit.
    pub robot: InstantaneousReport,
    /// The environment's instantaneous audit.
    pub environment: InstantaneousReport,
    /// The trajectory's figures; `None` when the run was refused because its sampled loop
    /// grows (a violation, on its line).
    pub trajectory: Option<Trajectory>,
}

impl Audit {
    /// The lines that did not pass, by name.
    pub fn failed(&self) -> Vec<&'static str> {
        self.lines
            .iter()
            .filter(|l| !l.verdict.is_pass())
            .map(|l| l.audit)
            .collect()
    }

    /// The figures a sweep collects under `audit.` (`verdict`, `passive`, `failed`: the
    /// audits that did not pass joined by `; `, `reason`: the first one's detail,
    /// `instantaneous_min_margin_w`).
    pub fn figures(&self) -> Value {
        let failed = self.failed();
        json!({
            "verdict": self.verdict.as_str(),
            "passive": self.verdict == AuditVerdict::Passive,
            "failed": failed.join("; "),
            "reason": self
                .lines
                .iter()
                .find(|l| !l.verdict.is_pass())
                .map(|l| format!("{}: {}", l.audit, l.detail)),
            "instantaneous_min_margin_w": self.instantaneous.min_margin,
        })
    }
}

/// Why a scenario could not be audited.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum AuditError {
    /// Fewer random cases than [`MIN_CASES`].
    #[error(
        "--cases {0}: an audit needs at least {MIN_CASES} random cases (a pass on fewer means little)"
    )]
    TooFewCases(u32),
    /// The controller, the plant, the environment or the run could not be set up.
    #[error("{0}")]
    Setup(String),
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

fn judged(pass: bool) -> Verdict {
    if pass {
        Verdict::Pass
    } else {
        Verdict::Violation
    }
}

/// Audits scenario `s` (see the module docs). The trajectory audit reads `run`, the main run
/// of `s` (`RunSpec::main(s)`) when the caller has it, else runs it.
///
/// Any robot the runner simulates: the robot is the runner's ([`setup::robot`]: the shipped
/// LWR-III or a `robot.urdf`, rigid joints with their armature or flexible joints), in
/// `Const<7>` for seven joints and `Dyn` for any other number (one code path, as the
/// runner's).
///
/// # Errors
/// [`AuditError::TooFewCases`], [`AuditError::Setup`] for a scenario whose robot, controller,
/// plant or run cannot be set up.
pub fn audit(
    s: &ScenarioFile,
    opts: &AuditOptions,
    run: Option<&RunOutput>,
) -> Result<Audit, AuditError> {
    if opts.cases < MIN_CASES {
        return Err(AuditError::TooFewCases(opts.cases));
    }
    let joints = setup::resolved(s)
        .map_err(|e| AuditError::Setup(e.to_string()))?
        .joints;
    if joints == 7 {
        audit_in::<Const<7>>(s, opts, run)
    } else {
        audit_in::<Dyn>(s, opts, run)
    }
}

/// [`audit`] over `D` joints.
#[allow(clippy::too_many_lines)]
fn audit_in<D: RunDim>(
    s: &ScenarioFile,
    opts: &AuditOptions,
    run: Option<&RunOutput>,
) -> Result<Audit, AuditError>
where
    DefaultAllocator: RunAllocator<D>,
    OVector<f64, D>: Send + Sync,
    OMatrix<f64, D, D>: Send + Sync,
    OMatrix<f64, U6, D>: Send + Sync,
    UnifiedController<D>: Send + Sync,
    UnifiedState<D>: Send,
{
    let failed = |e: &dyn std::fmt::Display| AuditError::Setup(e.to_string());
    let robot = setup::robot::<D>(s).map_err(|e| failed(&e))?;
    let rigid = &robot.rigid;
    let variant = setup::variant(&s.controller.variant);
    let params = setup::params(s, variant, false, s.tank.lower_limit);
    let controlled = robot.controlled().map_err(|e| failed(&e))?;
    let controller = UnifiedController::try_new(controlled, &s.robot.frame, params)
        .map_err(|e| AuditError::Setup(format!("{}: controller: {e}", s.name)))?;
    let x0 = setup::initial_state_of(s, &robot).map_err(|e| failed(&e))?;
    let q0 = &x0.q;
    let n = q0.len();
    let desired = Vector3::from(s.task.desired_force);
    let wrench = Vector6::new(desired.x, desired.y, desired.z, 0.0, 0.0, 0.0);
    let mut lines = Vec::new();

    // 1. Instantaneous.
    let reference = reference_near(&controller, q0, Vector3::new(0.0, 0.0, -0.05), wrench)
        .map_err(|e| failed(&e))?;
    let ranges = ControllerCaseRanges::around(q0.as_slice(), &controller);
    let inst = audit_controller(&controller, &reference, &ranges, opts.cases, opts.seed)
        .map_err(|e| failed(&e))?;
    lines.push(AuditLine {
        audit: "instantaneous (controller block)",
        verdict: inst.verdict,
        detail: summary(&inst),
    });

    // 2. Structural.
    let mut data = RobotData::new(rigid);
    let m = mass_matrix(rigid, &mut data, q0).map_err(|e| failed(&e))?;
    let v = OVector::<f64, D>::from_element_generic(q0.shape_generic().0, U1, 0.3);
    let c = coriolis_skew(rigid, &mut data, q0, &v).map_err(|e| failed(&e))?;
    lines.push(AuditLine {
        audit: "structural M(q0) SPD",
        verdict: m.verdict,
        detail: format!(
            "eigenvalues in [{:.3e}, {:.3e}]",
            m.min_eigenvalue, m.max_eigenvalue
        ),
    });
    lines.push(AuditLine {
        audit: "structural Ṁ − 2C skew",
        verdict: c.verdict,
        detail: format!(
            "max |A + Aᵀ| = {:.3e} (tolerance {:.1e})",
            c.asymmetry, c.tolerance
        ),
    });

    // 3. The plant's blocks: the robot (links, joint springs, motors) and the environment.
    let fail = |e: phorce_verify::VerifyError| failed(&e);
    let plant_cases = (opts.cases / 4).max(16);
    let limits = JointLimits::from_model(rigid, std::f64::consts::PI, 2.0).map_err(fail)?;
    let robot_report = if let Some(flexible) = robot.flexible_joints() {
        let fj = FlexibleJointDiagram::try_new(flexible).map_err(|e| failed(&e))?;
        let layout = FlexibleJointDiagram::try_new(flexible).map_err(|e| failed(&e))?;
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
            .with_seed(opts.seed)
            .with_balance(true)
            .run(cases)
            .map_err(fail)?
    } else {
        // The runner's rigid plant: the links with the drives' armature on M(q)'s diagonal.
        let mut body = RigidBodyBlock::new(rigid.clone());
        if let Some(a) = robot.rigid_armature() {
            body = body.with_armature(a).map_err(|e| failed(&e))?;
        }
        let cases = (
            joint_state(&limits),
            phorce_verify::strategies::mixed(n, 100.0),
        )
            .prop_map(|(st, tau)| (st.stacked(), tau));
        InstantaneousAudit::new(&body)
            .with_name("rigid robot")
            .with_cases(plant_cases)
            .with_seed(opts.seed)
            .with_balance(true)
            .run(cases)
            .map_err(fail)?
    };
    lines.push(AuditLine {
        audit: "instantaneous (robot plant)",
        verdict: robot_report.verdict,
        detail: summary(&robot_report),
    });
    let env = crate::runner::world::build(&s.environment)
        .map_err(|e| AuditError::Setup(format!("environment: {e}")))?;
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
        .map_err(|e| AuditError::Setup(format!("environment: {e}")))?;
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
        .with_seed(opts.seed)
        .with_balance(true)
        .run(env_cases)
        .map_err(fail)?;
    lines.push(AuditLine {
        audit: "instantaneous (environment)",
        verdict: env_report.verdict,
        detail: summary(&env_report),
    });

    // 4. Trajectory: the main run's books. A run the step check refuses because its sampled
    // loop grows (one period's spectral radius above 1: the held impedance creates energy
    // faster than anything absorbs it) is the audit's finding, not bad input: a violation
    // that names sampling.
    let trajectory = 'trajectory: {
        let ran;
        let out = match run {
            Some(out) => out,
            None => match runner::run(&RunSpec::main(s), &mut |_| {}) {
                Ok(out) => {
                    ran = out;
                    &ran
                }
                Err(runner::RunError::SampledLoop {
                    rate,
                    radius,
                    damping,
                }) => {
                    lines.push(AuditLine {
                audit: "trajectory (controller side)",
                verdict: Verdict::Violation,
                detail: format!(
                    "not run: sampling creates energy faster than the loop absorbs it (the held impedance loop's one-period map at {rate} Hz has spectral radius {radius:.6} > 1; largest discrete damping D h/m = {damping:.3e}): the sampled controller is active at this rate"
                ),
            });
                    break 'trajectory None;
                }
                Err(e) => return Err(failed(&e)),
            },
        };
        let t = trajectory(s, out);
        lines.extend(t.lines);
        Some(t.figures)
    };

    let verdict = if lines.iter().any(|l| l.verdict.is_violation()) {
        AuditVerdict::Violation
    } else if lines.iter().all(|l| l.verdict.is_pass()) {
        AuditVerdict::Passive
    } else {
        AuditVerdict::Inconclusive
    };
    Ok(Audit {
        scenario: s.name.clone(),
        controller: variant.name().to_string(),
        verdict,
        lines,
        instantaneous: inst,
        robot: robot_report,
        environment: env_report,
        trajectory,
    })
}

/// Audits the books of `out`, a run of scenario `s` (the built-in controller's or a user's
/// from [`crate::runner::run_with`]): audit 4 of the [module docs](self), the trajectory
/// lines `phorce audit` prints.
pub fn trajectory(s: &ScenarioFile, out: &RunOutput) -> TrajectoryAudit {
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
        verdict: judged(ctrl_pass),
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
        verdict: Verdict::Pass,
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
        verdict: judged(plant_ok),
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
            verdict: judged(closes && t.overdraft_j == 0.0),
            detail,
        });
    }
    TrajectoryAudit {
        lines,
        figures: Trajectory {
            books: json!(b),
            controller_books_tolerance_j: ctrl_tol,
            sampling_created_j: sampling,
            sampling_paid_j: paid,
        },
    }
}
