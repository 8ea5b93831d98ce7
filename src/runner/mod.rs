//! The scenario runner: the plant, a diagram of `phorce-dynamics` blocks ([`diagram`])
//! integrated through `Simulation` at a fixed physics step by core's RK4 (or, with
//! `simulation.integrator = "imex"`, core's IMEX Strang splitting on the same diagram), the unified
//! controller sampled at its rate with zero-order hold, the phase schedule, the `F_ext`
//! sensor (ideal or a first-order low-pass as the paper's observer), and a recording of every
//! signal and every block's energy (the plant's from its energy ledger).
//!
//! The controller is any [`SampledController`] ([`controller`]: the interface and its
//! contract): [`run`] runs the built-in unified controller of the scenario through it,
//! [`run_with`] a controller you compose, on the same plant, schedule, sensor and books (one
//! code path, generic over the controller: no `dyn` on the tick).
//!
//! # Math
//! Per controller period `h_c` (the plant takes `h_c / h` RK4 steps of `h` meanwhile):
//! read `θ, θ̇` and the sensed wrench, tick the controller, hold `τ_m`, integrate. The
//! sensor is `y_k = y_{k−1} + (1 − e^{−2π f_c h_c})(F_k − y_{k−1})` (exact discretisation of a
//! first-order low-pass for a sample-held input). While a phase leaves the force loop open,
//! the controller sees `F_ext = F_d = 0` (its PID is idle; the impedance acts alone).
//!
//! Books: the plant's storage change against the motor work `Σ τ_mᵀΔθ` (exact under ZOH),
//! the pushes' work and the dissipations; the controller side's `S_I + T` against the work it
//! delivers at its port besides gravity compensation,
//! `W_c = Σ (τ_m − g(q̄_k))ᵀΔθ` with `g(q̄_k) = K(θ_k − q̄_k)` (Sec. III-A), the
//! sampled counterpart of eq. (20): passivity asks `Δ(S_I + T) + W_c ≤ 0` up to the
//! zero-order-hold error of the sampled impedance.
//!
//! # Allocation
//! Setup allocates (models, controller state, the recording's capacity); the per-step loop
//! allocates nothing.

pub mod controller;
pub mod diagram;
pub mod faults;
pub mod metrics;
pub mod record;
pub mod schedule;
pub mod setup;
pub mod stability;
pub mod suite;
pub mod world;

use nalgebra::{
    Const, DVector, DefaultAllocator, Dim, Dyn, Isometry3, Matrix3, Matrix6, OVector, U1, Vector3,
    Vector6,
};
use phorce_control::unified::UnifiedAllocator;
use phorce_control::{
    ControlledRobot, CriticalDamping, DampingParams, DampingStatus, Measurement, Reference,
    UnifiedController, UnifiedParams, Variant,
};
use phorce_dynamics::{FlexibleJointModel, FrameId, RobotModel};

use crate::scenario::schema::Integrator;
pub use controller::SampledController;
use diagram::{JointState, PlantDiagram};
pub use metrics::RunMetrics;
use record::Recording;
use schedule::Schedule;

use crate::scenario::schema::{
    DisturbanceSpec, EnvironmentSpec, PhaseSpec, ScenarioFile, TankSpec,
};

/// Why a run could not be set up (a diverging simulation is an outcome, not an error).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The robot model could not be built.
    #[error("robot model: {0}")]
    Model(String),
    /// The controller refused its parameters.
    #[error("controller: {0}")]
    Controller(String),
    /// The tank's initial energy could not be derived.
    #[error("{0}")]
    Tank(String),
    /// The physics step is beyond the integrator's stability limit for the plant (RK4's on the
    /// whole plant; for `imex`, that of its explicit part) and the scenario says
    /// `simulation.step_policy = "refuse"`.
    #[error(
        "simulation.physics_step = {requested} s is beyond the plant's stability limit \
         {limit:.3e} s at q0 (fastest mode |λ| = {fastest:.3e} 1/s, 10 % margin); use a \
         step of at most {limit:.3e} s that divides the controller period, or \
         simulation.step_policy = \"subdivide\""
    )]
    PhysicsStep {
        /// The step asked for \[s\].
        requested: f64,
        /// The stable limit \[s\].
        limit: f64,
        /// The fastest mode's modulus [1/s].
        fastest: f64,
    },
    /// The sampled controller's impedance loop is unstable at `q0`: its discrete damping
    /// `D h/m` (of the fastest task-space mode) is too large for the controller period, a
    /// limit that no physics step lifts (`runner::stability::sampled_loop`).
    #[error(
        "controller.rate_hz = {rate} Hz: the sampled impedance loop is unstable at q0 (spectral \
         radius {radius:.3} of one controller period > 1; discrete damping D h/m = \
         {damping:.2} of its fastest task-space mode, stable below 2): the end effector's \
         inertia is too light for these gains at this rate; raise controller.rate_hz, lower \
         controller.translational_stiffness / rotational_stiffness or the damping, or give the \
         rigid drives their armature (robot.armature)"
    )]
    SampledLoop {
        /// The controller rate \[Hz\].
        rate: f64,
        /// The spectral radius of one period.
        radius: f64,
        /// The largest discrete damping `D h/m`.
        damping: f64,
    },
    /// Subdividing the physics step to the plant's stability limit would take more than
    /// [`crate::scenario::MAX_SUBSTEPS_PER_PERIOD`] steps per controller period (a run that
    /// would look hung).
    #[error(
        "simulation.physics_step: the plant's stability limit {limit:.3e} s at q0 (fastest \
         mode |λ| = {fastest:.3e} 1/s) would subdivide each controller period into {substeps} \
         physics steps, more than the {max:.0e} allowed: lower the stiffest parameter (the \
         environment's stiffness or damping, the joint damping) or raise controller.rate_hz"
    )]
    Subdivision {
        /// The steps per controller period the subdivision would take.
        substeps: f64,
        /// The stable limit \[s\].
        limit: f64,
        /// The fastest mode's modulus [1/s].
        fastest: f64,
        /// The most steps per period allowed.
        max: f64,
    },
}

/// One run of a scenario: which controller, environment, phases and pushes.
#[derive(Clone, Debug)]
pub struct RunSpec<'a> {
    /// The run's name (`paper-sim-a`, `contact-loss/no-rho`, `table-ii/free-motion/force`).
    pub name: String,
    /// The scenario (robot, gains, tank, sensor, simulation).
    pub scenario: &'a ScenarioFile,
    /// The controller variant.
    pub variant: Variant,
    /// Switch `ρ` off.
    pub without_shaping: bool,
    /// The environment.
    pub environment: &'a EnvironmentSpec,
    /// The phases.
    pub phases: &'a [PhaseSpec],
    /// The pushes.
    pub disturbances: &'a [DisturbanceSpec],
    /// Override of the physics step \[s\] (for the step-halving accuracy check).
    pub physics_step: Option<f64>,
    /// Override of the initial set-point \[m\].
    pub initial_setpoint: Option<[f64; 3]>,
    /// Start at rest where impedance control alone settles after this long \[s\].
    pub settle_with_impedance: Option<f64>,
    /// Override of `tank.initial_from_task_energy`.
    pub initial_from_task_energy: Option<String>,
    /// The tank (the scenario's `[tank]`, or a variant's replacement).
    pub tank: &'a TankSpec,
}

impl<'a> RunSpec<'a> {
    /// The main run of a scenario.
    pub fn main(s: &'a ScenarioFile) -> Self {
        Self {
            name: s.name.clone(),
            scenario: s,
            variant: setup::variant(&s.controller.variant),
            without_shaping: false,
            environment: &s.environment,
            phases: &s.phases,
            disturbances: &s.disturbances,
            physics_step: None,
            initial_setpoint: None,
            settle_with_impedance: None,
            initial_from_task_energy: None,
            tank: &s.tank,
        }
    }

    /// The total simulated time \[s\].
    pub fn duration(&self) -> f64 {
        self.phases.iter().map(|p| p.duration).sum()
    }
}

/// The outcome of a run.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// The run's name.
    pub name: String,
    /// The recording.
    pub recording: Recording,
    /// The metrics.
    pub metrics: RunMetrics,
    /// Phase names.
    pub phase_names: Vec<String>,
    /// The robot's joint state at the end (the last finite one if the run diverged).
    pub final_state: JointState<Dyn>,
}

/// The allocator bounds of a run over `D` joints (the robot's and the controller's),
/// bundled in one trait (implemented by `DefaultAllocator` for every dimension that has
/// them).
pub trait RunAllocator<D: Dim>: UnifiedAllocator<D> {}

impl<D: Dim> RunAllocator<D> for DefaultAllocator where DefaultAllocator: UnifiedAllocator<D> {}

/// A joint dimension the runner runs: `Const<7>` (the LWR-III, the Panda) and `Dyn` (any
/// other number of joints). One code path; the dimension only picks the storage. Both
/// integrators (`rk4`, `imex`) run the same plant diagram for either.
pub trait RunDim: Dim
where
    DefaultAllocator: RunAllocator<Self>,
{
}

impl RunDim for Const<7> {}

impl RunDim for Dyn {}

fn push_at(ds: &[DisturbanceSpec], t: f64) -> Vector3<f64> {
    let mut f = Vector3::zeros();
    for d in ds {
        if t >= d.start && t < d.start + d.duration {
            f += Vector3::from(d.force);
        }
    }
    f
}

/// Runs `spec`, calling `progress(fraction)` now and then.
///
/// # Errors
/// [`RunError`] when the models or the controller cannot be built; a simulation that
/// diverges stops early and says so in [`RunMetrics::diverged_at_s`].
pub fn run(spec: &RunSpec<'_>, progress: &mut dyn FnMut(f64)) -> Result<RunOutput, RunError> {
    if setup::resolved(spec.scenario)?.joints == 7 {
        run_in::<Const<7>, _>(spec, builtin, progress, &mut |_, _, _, _| {}).map(|(o, _)| o)
    } else {
        run_in::<Dyn, _>(spec, builtin, progress, &mut |_, _, _, _| {}).map(|(o, _)| o)
    }
}

/// What a controller factory of [`run_with`] gets: the robot model the plant is built from,
/// the regulated frame, the controller period and the parameters the built-in controller
/// would take from the scenario (its gains, and the tank with the initial energy the
/// scenario's `[tank]` resolves to).
#[derive(Debug)]
pub struct ControllerSetup<'a, D: Dim>
where
    DefaultAllocator: RunAllocator<D>,
{
    /// The scenario.
    pub scenario: &'a ScenarioFile,
    /// The robot as the controller sees it (rigid or flexible joints), the plant's model.
    pub robot: &'a ControlledRobot<D>,
    /// The regulated frame's name (`robot.frame`).
    pub frame: &'a str,
    /// The controller period `h_c = 1 / controller.rate_hz` \[s\].
    pub period: f64,
    /// The built-in unified controller's parameters for this run (`tank.initial_energy` is
    /// the resolved initial tank energy \[J\]).
    pub params: &'a UnifiedParams,
}

/// The built-in controller of a run: the unified controller of `setup.params`.
fn builtin<D: RunDim>(setup: &ControllerSetup<'_, D>) -> Result<UnifiedController<D>, RunError>
where
    DefaultAllocator: RunAllocator<D>,
{
    UnifiedController::try_new(setup.robot.clone(), setup.frame, *setup.params)
        .map_err(|e| RunError::Controller(e.to_string()))
}

/// Runs `spec` with a controller of your own: `make` builds it from the run's
/// [`ControllerSetup`], the runner runs it through [`SampledController`] on the scenario's
/// plant, schedule, sensor, faults and pushes, and returns the same [`RunOutput`] (recording,
/// metrics with the energy books and `books.controller_passive`) as a built-in run. Write it
/// with [`crate::report::write_run`]; audit its books with
/// [`crate::audit::trajectory`]. `spec.variant` and `spec.without_shaping` only shape
/// the parameters handed to `make` (and the settling pre-run of `settle_with_impedance`,
/// which runs the built-in impedance controller).
///
/// `D` is the robot's joint dimension: `Const<7>` for the LWR-III and the Panda, `Dyn` for
/// any robot.
///
/// # Errors
/// As [`run`]; [`RunError::Model`] when the scenario's robot does not have `D`'s number of
/// joints; whatever `make` returns.
pub fn run_with<D, C, F>(
    spec: &RunSpec<'_>,
    make: F,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, RunError>
where
    D: RunDim,
    C: SampledController<D>,
    F: FnOnce(&ControllerSetup<'_, D>) -> Result<C, RunError>,
    DefaultAllocator: RunAllocator<D>,
{
    let joints = setup::resolved(spec.scenario)?.joints;
    if let Some(n) = D::try_to_usize()
        && n != joints
    {
        return Err(RunError::Model(format!(
            "the controller is for {n} joints, the scenario's robot has {joints}"
        )));
    }
    run_in::<D, C>(spec, make, progress, &mut |_, _, _, _| {}).map(|(o, _)| o)
}

/// What [`run_observed`] shows its observer after every controller tick: the controller, the
/// tick's measurement and reference, and the motor torque it returned.
pub type TickObserver<'o, D = Const<7>, C = UnifiedController<D>> =
    dyn FnMut(&C, &Measurement<'_, D>, &Reference, &OVector<f64, D>) + 'o;

/// As [`run`] for a seven-joint robot, calling `observer` after every controller tick of the
/// run (not of its settling pre-run): the hook of the controller fixture's recorder
/// (`control/tests/fixtures/README.md`).
///
/// # Errors
/// As [`run`]; [`RunError::Model`] when the robot does not have seven joints.
pub fn run_observed(
    spec: &RunSpec<'_>,
    progress: &mut dyn FnMut(f64),
    observer: &mut TickObserver<'_>,
) -> Result<RunOutput, RunError> {
    run_in::<Const<7>, _>(spec, builtin, progress, observer).map(|(o, _)| o)
}

/// The sampled impedance loop at `q0` ([`stability::sampled_loop`]): the plant's task-space
/// inertia from `M(q0)` plus the rotors (flexible joints) or the armature (rigid drives), and
/// the controller's critical damping designed, as the controller designs it
/// ([`setup::Robot::controlled`]), from the same inertia.
fn sampled_loop<D: Dim>(
    rigid: &RobotModel<D>,
    flexible: Option<&FlexibleJointModel<D>>,
    armature: Option<&[f64]>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    (k_t, k_r, damping): (Matrix3<f64>, Matrix3<f64>, DampingParams),
    period: f64,
) -> Option<stability::SampledLoop>
where
    DefaultAllocator: RunAllocator<D>,
{
    let rotors = flexible.map(|f| f.motor_inertia().as_slice());
    let added = rotors.or(armature);
    let plant = stability::task_inverse_inertia(rigid, frame, q0, added)?;
    let mut k_x = Matrix6::zeros();
    k_x.fixed_view_mut::<3, 3>(0, 0).copy_from(&k_t);
    k_x.fixed_view_mut::<3, 3>(3, 3).copy_from(&k_r);
    let d_x = match damping {
        DampingParams::Constant(d) => d,
        DampingParams::Critical(p) => {
            let mut d = Matrix6::zeros();
            CriticalDamping::try_new(p)
                .ok()?
                .design_from_inverse_inertia_into(&k_x, &plant, &mut d)
                .is_designed()
                .then_some(d)?
        }
    };
    stability::sampled_loop(&plant, &k_x, &d_x, period)
}

/// The run over `D` joints (one code path for `Const<7>` and `Dyn`, for the built-in
/// controller and a user's), with its final state.
#[allow(clippy::too_many_lines)]
fn run_in<D: RunDim, C: SampledController<D>>(
    spec: &RunSpec<'_>,
    make: impl FnOnce(&ControllerSetup<'_, D>) -> Result<C, RunError>,
    progress: &mut dyn FnMut(f64),
    observer: &mut TickObserver<'_, D, C>,
) -> Result<(RunOutput, JointState<D>), RunError>
where
    DefaultAllocator: RunAllocator<D>,
{
    let s = spec.scenario;
    let robot = setup::robot::<D>(s)?;
    let rigid = &robot.rigid;
    let flexible = robot.flexible_joints();
    let is_flexible = flexible.is_some();
    let armature = robot.rigid_armature();
    let mut x = setup::initial_state_of(s, &robot)?;
    let n = x.q.len();
    let dim = x.q.shape_generic().0;
    if let Some(settle) = spec.settle_with_impedance {
        // Settle with impedance control alone (force loop open) and start from there, at rest.
        let hold = [PhaseSpec {
            name: "settle".into(),
            duration: settle,
            force: false,
            setpoint_to: None,
            setpoint_velocity: None,
            circle: None,
        }];
        let pre = RunSpec {
            name: format!("{}/settle", spec.name),
            variant: Variant::ImpedanceOnly,
            phases: &hold,
            disturbances: &[],
            settle_with_impedance: None,
            ..spec.clone()
        };
        let (_, settled) = run_in::<D, _>(&pre, builtin::<D>, &mut |_| {}, &mut |_, _, _, _| {})?;
        x = settled;
        x.qd.fill(0.0);
        x.theta_d.fill(0.0);
    }
    let pose0 = setup::pose_at(rigid, &s.robot.frame, &x.q)?;
    let p0 = pose0.translation.vector;
    let setpoint0 = spec
        .initial_setpoint
        .or(s.task.initial_setpoint)
        .map_or(p0, Vector3::from);
    let energies = setup::task_energies(s, spec.environment, &setpoint0);
    let from_task = spec
        .initial_from_task_energy
        .as_deref()
        .or(spec.tank.initial_from_task_energy.as_deref());
    let initial_energy = match (spec.tank.initial_energy, from_task) {
        (Some(e), _) if spec.initial_from_task_energy.is_none() => e,
        (_, Some(m)) => {
            let (paper, physical) = energies.ok_or_else(|| {
                RunError::Tank("tank.initial_from_task_energy needs a contact environment".into())
            })?;
            let e = if m == "paper-eq25" { paper } else { physical };
            spec.tank.lower_limit + e.energy()
        }
        (Some(e), None) => e,
        (None, None) => spec.tank.lower_limit,
    };
    let params = setup::params_with_tank(
        s,
        spec.tank,
        spec.variant,
        spec.without_shaping,
        initial_energy,
    );
    // What the sampled-loop check needs of the controller (its parameters move into it).
    let gains = (
        params.impedance.translational_stiffness,
        params.impedance.rotational_stiffness,
        params.damping,
    );
    let controlled = robot.controlled()?;
    let ctrl = make(&ControllerSetup {
        scenario: s,
        robot: &controlled,
        frame: &s.robot.frame,
        period: 1.0 / s.controller.rate_hz,
        params: &params,
    })?;
    let mut state = ctrl.new_state();
    let has_spring = ctrl.has_spring();
    let has_tank = ctrl.has_tank();
    let frame = rigid
        .frame_id(&s.robot.frame)
        .map_err(|e| RunError::Model(e.to_string()))?;
    let surface = world::build(spec.environment).map_err(RunError::Model)?;

    let schedule = Schedule::new(
        spec.phases,
        setpoint0,
        Vector3::from(s.task.desired_force),
        s.task.force_ramp,
    );
    let rate = s.controller.rate_hz;
    let period = 1.0 / rate;
    let requested = spec.physics_step.unwrap_or(s.simulation.physics_step);
    let env = spec.environment;
    let contact = if env.kind == "free" {
        (0.0, 0.0)
    } else {
        (env.stiffness, env.damping)
    };
    let integrator = s.simulation.integrator;
    let normal = Vector3::new(0.0, 0.0, 1.0);
    // Under imex, the kick for the explicit part's contact mode at the requested step, and
    // the limit with that kick (a subdivided step only makes Heun's error smaller).
    let mode = match integrator {
        Integrator::Imex => stability::contact_mode(rigid, armature, frame, &x.q, contact, normal),
        Integrator::Rk4 => None,
    };
    let kick = mode.map(|m| stability::imex_kick(m, requested));
    let limit = match (mode, kick) {
        (Some(m), Some(k)) => Some(stability::imex_limit(m, k)),
        _ => stability::step_limit_of_robot(
            integrator, rigid, flexible, armature, frame, &x.q, contact, normal,
        ),
    };
    let sampled = if has_spring {
        sampled_loop(rigid, flexible, armature, frame, &x.q, gains, period)
    } else {
        None
    };
    if let Some(l) = &sampled
        && l.spectral_radius > 1.0 + 1e-9
    {
        return Err(RunError::SampledLoop {
            rate,
            radius: l.spectral_radius,
            damping: l.discrete_damping,
        });
    }
    let mut substeps = (period / requested).round().max(1.0) as usize;
    let mut subdivided = false;
    if let Some(l) = &limit
        && period / substeps as f64 > l.h_max
    {
        if s.simulation.step_policy == "refuse" {
            return Err(RunError::PhysicsStep {
                requested,
                limit: l.h_max,
                fastest: l.fastest.norm(),
            });
        }
        let n = (period / l.h_max).ceil();
        if n.is_nan() || n > crate::scenario::MAX_SUBSTEPS_PER_PERIOD {
            return Err(RunError::Subdivision {
                substeps: n,
                limit: l.h_max,
                fastest: l.fastest.norm(),
                max: crate::scenario::MAX_SUBSTEPS_PER_PERIOD,
            });
        }
        substeps = n as usize;
        subdivided = true;
    }
    let h = period / substeps as f64;
    let mut plant = PlantDiagram::of_robot(
        &robot,
        frame,
        surface,
        !spec.disturbances.is_empty(),
        &x,
        h,
        integrator,
    )?;
    plant.set_imex_reuse(s.simulation.imex_reuse);
    if let Some(k) = kick {
        plant.set_imex_kick(k);
    }
    let step = metrics::StepCheck {
        requested_s: requested,
        limit_s: limit.as_ref().map(|l| l.h_max),
        fastest_mode_per_s: limit.as_ref().map(|l| l.fastest.norm()),
        subdivided,
        integrator: match integrator {
            Integrator::Rk4 => "rk4",
            Integrator::Imex => "imex",
        },
        imex_kick: kick.map(|k| k.name()),
        sampled_loop_spectral_radius: sampled.as_ref().map(|l| l.spectral_radius),
        sampled_loop_discrete_damping: sampled.as_ref().map(|l| l.discrete_damping),
    };
    let mut injector = faults::Injector::new(&s.faults);
    let mut safety = s.safety.as_ref().map(|sf| metrics::SafetyMetrics {
        fault: sf.fault.clone(),
        start_s: sf.start,
        bound_m: sf.bound_m,
        all_finite: true,
        ..metrics::SafetyMetrics::default()
    });
    let mut start_position: Option<Vector3<f64>> = None;
    let mut min_eig = f64::INFINITY;
    let ticks = (schedule.duration() / period).round() as usize;
    let every = (rate / s.simulation.record_rate_hz).round().max(1.0) as usize;
    let layout = record::Layout::new(n, is_flexible);
    let c = layout.clone();
    let mut row = vec![0.0; layout.len()];
    let mut rec = Recording::with_capacity(
        layout,
        schedule.names().map(str::to_owned).collect(),
        ticks / every + 2,
    );
    let filter_gain = s
        .sensor
        .lowpass_hz
        .map_or(1.0, |f| 1.0 - (-std::f64::consts::TAU * f * period).exp());

    // Joint-space workspaces, allocated once (the loop allocates nothing, also for `Dyn`).
    let zeros = || OVector::<f64, D>::zeros_generic(dim, U1);
    let mut tau = zeros();
    let mut g_held = zeros();
    let mut theta_before = zeros();
    let mut dtheta = zeros();
    let mut tmp = zeros();
    let mut filtered = Vector6::<f64>::zeros();
    let mut motor_work = 0.0;
    let mut port_work = 0.0;
    let mut setpoint_work = 0.0;
    // The zero-order-hold excess of the held impedance spring over each interval, exactly:
    // e_k = S_I(x_{k+1}, s_k) − S_I(x_k, s_k) + τ_el,kᵀΔθ_k, the storage the spring lost less
    // the work its held torque τ_el,k = J_θᵀF_K did (zero for a continuous spring). Where a
    // tick took a safe path (its torque is not the law's) the interval falls back to the
    // second-order estimate ½ΔxᵀK_xΔx, which leaves out the force × kinematic curvature.
    let mut zoh_error = 0.0;
    let mut prev_pose: Option<Isometry3<f64>> = None;
    // (x_k, s_k, τ_el,kᵀΔθ_k or NaN after a safe path) of the interval just integrated.
    let mut held_spring: Option<(Isometry3<f64>, Isometry3<f64>, f64)> = None;
    let k_t = s.controller.translational_stiffness;
    let k_r = s.controller.rotational_stiffness;
    let mut diverged_at = None;
    let mut e_plant0 = None;
    let mut storage0 = 0.0;
    let report_every = (ticks / 50).max(1);
    let orientation = pose0.rotation;
    // The tank's depleted ticks (its ledger's count) so far, and those with the force part
    // switched on (the phase's `force`): the ticks on which the empty tank withheld it.
    let mut depleted_so_far = 0;
    let mut depleted_in_force = 0;

    for k in 0..=ticks {
        let t = k as f64 * period;
        if !injector.is_empty() {
            plant.set_environment_active(injector.environment_present(t));
        }
        plant.joints_into(&mut x);
        let view = plant.view();
        let push = push_at(spec.disturbances, t);
        let mut sensed = view.contact.wrench;
        sensed[0] += push.x;
        sensed[1] += push.y;
        sensed[2] += push.z;
        filtered += (sensed - filtered) * filter_gain;
        let mut r = schedule.at(t);
        r.setpoint += injector.setpoint_offset(t);
        let reference = Reference {
            setpoint: Isometry3::from_parts(r.setpoint.into(), orientation),
            wrench: r.wrench,
            wrench_rate: r.wrench_rate,
        };
        // The sensor faults act on what the controller sees while it reads the sensor.
        let mut seen = if r.force { filtered } else { Vector6::zeros() };
        if r.force {
            injector.sensor(t, &mut seen);
        }
        let measurement = Measurement {
            position: &x.theta,
            velocity: &x.theta_d,
            wrench: &seen,
        };
        let rep = ctrl.tick(&mut state, &measurement, &reference, &mut tau);
        observer(&ctrl, &measurement, &reference, &tau);
        // Gravity compensation held over the interval (the motor side's g(q̄_k) for flexible
        // joints, g(q_k) for rigid ones).
        ctrl.gravity_compensation_into(&state, &measurement, &mut g_held);
        let s_i = if has_spring {
            rep.impedance_storage
        } else {
            0.0
        };
        let tank_energy = rep.tank_energy;
        let (tank_in, tank_out, depleted) = ctrl.tank_ledger(&state).map_or((0.0, 0.0, 0), |l| {
            (l.total_in(), l.total_out(), l.depleted_ticks)
        });
        if r.force && depleted > depleted_so_far {
            depleted_in_force += depleted - depleted_so_far;
        }
        depleted_so_far = depleted;
        if k % every == 0 || k == ticks {
            let en = plant.energy();
            if e_plant0.is_none() {
                e_plant0 = Some(en.total());
                storage0 = s_i
                    + if tank_energy.is_finite() {
                        tank_energy
                    } else {
                        0.0
                    };
            }
            // The force error is against the task's f_d also while the loop is open.
            let fd_task = if r.force {
                r.wrench
            } else {
                schedule.desired()
            };
            let orientation_error =
                (reference.setpoint.rotation * rep.pose.rotation.inverse()).scaled_axis();
            row[c.t] = t;
            row[c.phase] = r.phase as f64;
            for i in 0..n {
                row[c.q + i] = x.q[i];
                row[c.qd + i] = x.qd[i];
                row[c.tau + i] = tau[i];
                if let Some(th) = c.theta {
                    row[th + i] = x.theta[i];
                }
            }
            for i in 0..3 {
                row[c.x + i] = view.position[i];
                row[c.setpoint + i] = r.setpoint[i];
                row[c.orientation_error + i] = orientation_error[i];
                row[c.f_ext + i] = sensed[i];
                row[c.f_meas + i] = filtered[i];
                row[c.f_d + i] = r.wrench[i];
                row[c.f_err + i] = filtered[i] - fd_task[i];
            }
            row[c.tank] = tank_energy;
            row[c.rho] = rep.rho.0;
            row[c.alpha] = rep.alpha;
            row[c.beta] = rep.beta;
            row[c.gamma] = rep.gamma;
            row[c.s_i] = s_i;
            row[c.link_kinetic] = en.link_kinetic;
            row[c.gravity] = en.gravity;
            if let (Some(sp), Some(mo), Some(jd)) = (c.spring, c.motor, c.joint_dissipation) {
                row[sp] = en.joint_spring;
                row[mo] = en.motor_kinetic;
                row[jd] = plant.joint_dissipation();
            }
            row[c.environment] = en.environment;
            row[c.environment_dissipation] = plant.environment_dissipation();
            row[c.motor_work] = motor_work;
            row[c.port_work] = port_work;
            row[c.push_work] = plant.push_work();
            row[c.tank_in] = tank_in;
            row[c.tank_out] = tank_out;
            row[c.contact] = if view.contact.in_contact { 1.0 } else { 0.0 };
            row[c.setpoint_work] = setpoint_work;
            rec.push(&row);
        }
        // What the held spring created over the interval just integrated (booked before the
        // last tick's break: the controller's tick at k = ticks booked that interval too).
        if let (Some(pp), true) = (prev_pose, has_spring) {
            match held_spring {
                Some((x_k, s_k, work)) if work.is_finite() => {
                    // An interval on which the held spring gave out less than its storage
                    // lost (e_k < 0: S_I is not convex in θ there, e.g. near a singularity)
                    // created nothing; it is not netted against the others, as the tank
                    // credits nothing for it either (phorce_tanks::SampledTank).
                    let e_k = ctrl.previous_spring_storage(&state, &rep.pose, &s_k)
                        - ctrl.previous_spring_storage(&state, &x_k, &s_k)
                        + work;
                    zoh_error += e_k.max(0.0);
                }
                _ => {
                    let dp = rep.pose.translation.vector - pp.translation.vector;
                    let dr = (rep.pose.rotation * pp.rotation.inverse()).scaled_axis();
                    for i in 0..3 {
                        zoh_error += 0.5 * (k_t[i] * dp[i] * dp[i] + k_r[i] * dr[i] * dr[i]);
                    }
                }
            }
        }
        if k == ticks {
            break;
        }
        if k % report_every == 0 {
            progress(k as f64 / ticks as f64);
        }
        if has_spring {
            // Storage the moving set-point puts into the spring at the held pose.
            let next = schedule.at(t + period).setpoint + injector.setpoint_offset(t + period);
            let next = Isometry3::from_parts(next.into(), orientation);
            setpoint_work += ctrl.spring_storage(&state, &rep.pose, &next)
                - ctrl.spring_storage(&state, &rep.pose, &reference.setpoint);
        }
        prev_pose = Some(rep.pose);
        theta_before.copy_from(&x.theta);
        // A step that would leave the state non-finite is refused by the simulation (the
        // state stays the last finite one): the run has diverged.
        let mut finite = true;
        for j in 0..substeps {
            let push = push_at(spec.disturbances, t + j as f64 * h);
            if plant.step(&tau, &push).is_err() {
                finite = false;
                break;
            }
        }
        plant.joints_into(&mut x);
        if let Some(sf) = safety.as_mut().filter(|sf| t + 1e-12 >= sf.start_s) {
            // Counted from the fault's start: what the safe paths did about it.
            sf.all_finite &= finite && tau.iter().all(|v| v.is_finite());
            sf.controller_fault_ticks += u64::from(rep.fault.is_some());
            sf.tank_detached_ticks += u64::from(has_tank && rep.alpha == 0.0);
            sf.tank_rationed_ticks += u64::from(has_tank && rep.tank_scale < 1.0);
            sf.shaping_active_ticks += u64::from(r.force && rep.rho.0 < 0.999);
            match rep.damping {
                DampingStatus::Regularised { min_eigenvalue, .. } => {
                    sf.damping_regularised_ticks += 1;
                    min_eig = min_eig.min(min_eigenvalue);
                }
                DampingStatus::Exact => {}
                _ => sf.damping_kept_ticks += 1,
            }
            let p_start = *start_position.get_or_insert(view.position);
            sf.max_displacement_m = sf.max_displacement_m.max((view.position - p_start).norm());
        }
        dtheta.copy_from(&x.theta);
        dtheta -= &theta_before;
        if has_spring {
            // τ_m = g + J_θᵀF_K + τ_dissipative + τ_force (the tick's composition, eq. (17)).
            tmp.copy_from(&tau);
            tmp -= &g_held;
            tmp -= ctrl.held_dissipative_torque(&state);
            tmp -= ctrl.held_force_torque(&state);
            let work = if rep.fault.is_none() {
                tmp.dot(&dtheta)
            } else {
                f64::NAN
            };
            held_spring = Some((rep.pose, reference.setpoint, work));
        }
        motor_work += tau.dot(&dtheta);
        tmp.copy_from(&tau);
        tmp -= &g_held;
        port_work += tmp.dot(&dtheta);
        let far = (view.position - p0).norm() > 1.5;
        if !finite || far {
            diverged_at = Some(t);
            break;
        }
    }
    progress(1.0);
    if let Some(sf) = safety.as_mut() {
        // The displacement at the final state too (the loop checks before each period).
        let end = plant.view().position;
        if let Some(p) = start_position {
            sf.max_displacement_m = sf.max_displacement_m.max((end - p).norm());
            sf.start_position_m = [p.x, p.y, p.z];
        }
        sf.all_finite &= diverged_at.is_none();
        sf.within_bound = sf.all_finite && sf.max_displacement_m <= sf.bound_m;
        sf.min_inverse_inertia_eigenvalue = min_eig.is_finite().then_some(min_eig);
        sf.safe_behaviour = safe_behaviours(sf, &injector.counts(), &step, h, substeps);
    }
    let tank_ledger = ctrl.tank_ledger(&state).copied();
    let books = metrics::Books {
        controller: ctrl.name().to_owned(),
        has_tank,
        plant_initial: e_plant0.unwrap_or(0.0),
        controller_initial: storage0,
        zoh_error,
        tank_initial: initial_energy,
        tank_ledger,
        derivative_work: ctrl.derivative_work(&state),
        depleted_in_force,
        faults: ctrl.faults(&state),
        safety,
        step,
    };
    let metrics = metrics::compute(&rec, &schedule, spec, p0, energies, &books, diverged_at, h);
    plant.joints_into(&mut x);
    let dynamic = |v: &OVector<f64, D>| DVector::from_column_slice(v.as_slice());
    let final_state = JointState::<Dyn> {
        q: dynamic(&x.q),
        qd: dynamic(&x.qd),
        theta: dynamic(&x.theta),
        theta_d: dynamic(&x.theta_d),
    };
    Ok((
        RunOutput {
            name: spec.name.clone(),
            recording: rec,
            metrics,
            phase_names: schedule.names().map(str::to_owned).collect(),
            final_state,
        },
        x,
    ))
}

/// The safe behaviours that acted in a fault run, each with its measured count.
fn safe_behaviours(
    sf: &metrics::SafetyMetrics,
    counts: &faults::InjectionCounts,
    step: &metrics::StepCheck,
    h: f64,
    substeps: usize,
) -> Vec<String> {
    let mut out = Vec::new();
    if step.subdivided {
        out.push(format!(
            "physics step {} s beyond the {} stability limit {:.3e} s: subdivided into {substeps} steps of {h:.3e} s per controller period",
            step.requested_s,
            step.integrator,
            step.limit_s.unwrap_or(f64::NAN),
        ));
    }
    if counts.nan_ticks > 0 {
        out.push(format!(
            "non-finite wrench on {} ticks: the controller took its bad-data path on {} ticks (force part off, impedance and tank only)",
            counts.nan_ticks, sf.controller_fault_ticks
        ));
    } else if sf.controller_fault_ticks > 0 {
        out.push(format!(
            "bad-data safe path on {} ticks",
            sf.controller_fault_ticks
        ));
    }
    // Each remaining safe path, when it acted: its tick count and what it did.
    let eig = sf.min_inverse_inertia_eigenvalue.unwrap_or(f64::NAN);
    let counted: [(u64, &dyn Fn(u64) -> String); 9] = [
        (counts.stale_ticks, &|n| {
            format!(
                "stale wrench on {n} ticks: the force part acts on the frozen value, the energy it can inject is the tank's"
            )
        }),
        (counts.spike_ticks, &|n| {
            format!("spike on {n} ticks: the force part's energy is drawn from the tank")
        }),
        (counts.noise_ticks, &|n| {
            format!("noise or drift on {n} ticks: the force part's energy is drawn from the tank")
        }),
        (counts.contact_removed_ticks, &|n| {
            format!("environment removed for {n} ticks")
        }),
        (sf.tank_detached_ticks, &|n| {
            format!("tank at T_l on {n} ticks: force part detached (alpha = 0, eq. (15))")
        }),
        (sf.tank_rationed_ticks, &|n| {
            format!(
                "tank rationed the force part on {n} ticks (it could not cover the interval's worst case)"
            )
        }),
        (sf.shaping_active_ticks, &|n| {
            format!("contact-loss shaping rho < 1 on {n} ticks (eqs. (21)-(23)): force part faded")
        }),
        (sf.damping_regularised_ticks, &|n| {
            format!(
                "near-singular J M^-1 J^T on {n} ticks (smallest eigenvalue {eig:.3e}): damping design regularised"
            )
        }),
        (sf.damping_kept_ticks, &|n| {
            format!("damping design kept the previous D_x on {n} ticks")
        }),
    ];
    out.extend(
        counted
            .iter()
            .filter(|(n, _)| *n > 0)
            .map(|(n, text)| text(*n)),
    );
    out
}
