//! The TOML schema of a scenario file (serde), one struct per table.
//!
//! Every table refuses unknown keys, so a misspelt key is reported with its line and column.
//! Units are SI; angles in degrees only where a key ends in `_deg`. The semantic checks are
//! in `super::validate`.

use core::num::NonZeroUsize;
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// The scenario's name (also its output directory `out/<name>/`).
    pub name: String,
    /// One paragraph: what the scenario reproduces, and the judgement calls it makes.
    #[serde(default)]
    pub description: String,
    /// The robot.
    pub robot: RobotSpec,
    /// The controller.
    pub controller: ControllerSpec,
    /// The energy tank.
    pub tank: TankSpec,
    /// The environment.
    pub environment: EnvironmentSpec,
    /// How the controller sees `F_ext`.
    #[serde(default)]
    pub sensor: SensorSpec,
    /// The task: desired force, and the statics for the task-energy estimates.
    pub task: TaskSpec,
    /// Physics step, recording rate.
    pub simulation: SimulationSpec,
    /// The phase schedule, in order.
    pub phases: Vec<PhaseSpec>,
    /// External pushes applied at the end effector (e.g. to measure compliance).
    #[serde(default)]
    pub disturbances: Vec<DisturbanceSpec>,
    /// Extra runs of the same scenario with some settings changed (e.g. without `ρ`).
    #[serde(default)]
    pub variants: Vec<VariantSpec>,
    /// A comparison matrix (Table II): controllers × situations.
    #[serde(default)]
    pub matrix: Option<MatrixSpec>,
    /// Injected faults: sensor dropouts, spikes and noise, set-point jumps, contact loss.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// What a fault scenario tests and the bound on the end effector's motion it promises.
    #[serde(default)]
    pub safety: Option<SafetySpec>,
}

/// The robot.
///
/// Paths (`urdf`, `flexible.file`, `armature.file`) are relative to the scenario file that
/// names them (for an overlay's base, the base's file); after loading they are relative to
/// the working directory. The files are read and checked when the scenario is loaded
/// ([`super::robot`]): a frame that does not exist, a wrong number of joints, a NaN or a
/// non-positive-definite inertia is refused there, naming the file and the field.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The shipped model used when `urdf` is not given; `lwr3` (`models/lwr3.urdf`, with
    /// `models/lwr3_flexible.json` for flexible joints).
    #[serde(default = "default_model")]
    pub model: String,
    /// A URDF file describing the robot (any serial chain of revolute and prismatic joints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<String>,
    /// `flexible` (eqs. (2)-(4)) or `rigid` (eq. (1)). (`kind` is accepted as the old name.)
    #[serde(alias = "kind")]
    pub joints: Joints,
    /// The controlled frame (a link or a fixed-joint frame of the URDF).
    #[serde(default = "default_frame")]
    pub frame: String,
    /// Initial joint positions \[deg\] (the plant starts at rest, motors at the static
    /// equilibrium `θ = q + K⁻¹g(q)`), one per joint.
    pub q0_deg: Vec<f64>,
    /// The flexible joints' stiffness, motor inertia and damping (`joints = "flexible"`;
    /// the LWR-III's `models/lwr3_flexible.json` by default for the shipped model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flexible: Option<FlexibleSpec>,
    /// The rigid joints' armature, the drives' reflected rotor inertia added to `M(q)`'s
    /// diagonal (`joints = "rigid"`; none by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub armature: Option<ArmatureSpec>,
    /// The robot files as read and checked at load time (not part of the file).
    #[serde(skip)]
    pub resolved: Option<std::sync::Arc<super::robot::ResolvedRobot>>,
}

/// Rigid or flexible joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Joints {
    /// Rigid joints (eq. (1)), with an optional armature.
    Rigid,
    /// Flexible joints (eqs. (2)-(4)): links, joint springs and dampers, rotors.
    Flexible,
}

impl Joints {
    /// The name as written in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rigid => "rigid",
            Self::Flexible => "flexible",
        }
    }
}

/// Flexible-joint data: a file (`{"joints": [{"name", "stiffness", "motor_inertia",
/// "damping"}]}`, matched by joint name, as `models/lwr3_flexible.json`) or the values inline,
/// one per joint in the URDF's joint order.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FlexibleSpec {
    /// The JSON file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Joint stiffness `K` \[N·m/rad\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<Vec<f64>>,
    /// Reflected motor inertia `B` \[kg·m²\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor_inertia: Option<Vec<f64>>,
    /// Joint damping `D` \[N·m·s/rad\] (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Vec<f64>>,
}

/// Armature data: a file (`{"joints": [{"name", "armature"}]}`, matched by joint name) or
/// the values inline, one per joint in the URDF's joint order \[kg·m²\].
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArmatureSpec {
    /// The JSON file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The values \[kg·m²\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

fn default_model() -> String {
    "lwr3".into()
}

fn default_frame() -> String {
    "lwr3_ee".into()
}

/// The controller (Table I's gains).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// `impedance`, `force`, `unified-no-tank` or `unified`.
    pub variant: String,
    /// Controller rate \[Hz\] (zero-order hold).
    pub rate_hz: f64,
    /// Diagonal of the translational stiffness [N/m].
    pub translational_stiffness: [f64; 3],
    /// Diagonal of the rotational stiffness [N·m/rad].
    pub rotational_stiffness: [f64; 3],
    /// `D_x`: `critical` (damping design) or a constant diagonal in `damping_diagonal`.
    #[serde(default = "default_damping")]
    pub damping: String,
    /// Damping ratio of the critical design.
    #[serde(default = "one")]
    pub damping_ratio: f64,
    /// Constant `D_x` diagonal [N·s/m, N·m·s/rad] when `damping = "constant"`.
    #[serde(default)]
    pub damping_diagonal: Option<[f64; 6]>,
    /// The force PID.
    pub force: ForceSpec,
    /// The shaping function `ρ`; absent for `ρ ≡ 1`.
    #[serde(default)]
    pub shaping: Option<ShapingSpec>,
    /// The null-space posture block (not in the paper; Ott 2008, ch. 3), or none.
    #[serde(default)]
    pub null_space: Option<NullSpaceSpec>,
}

/// `[controller.null_space]`: joint stiffness and damping toward the start posture, projected
/// into the task's null space (`phorce_control::blocks::NullSpacePosture`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NullSpaceSpec {
    /// `K_n` [N·m/rad], every joint.
    pub stiffness: f64,
    /// `D_n` [N·m·s/rad], every joint.
    pub damping: f64,
}

fn default_damping() -> String {
    "critical".into()
}

fn one() -> f64 {
    1.0
}

/// The force PID of eq. (8), diagonal gains applied to all six components.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ForceSpec {
    /// `K_p` [-].
    pub kp: f64,
    /// `K_d` \[s\] (Table I's `K'_d`).
    pub kd: f64,
    /// `K_i` [1/s].
    pub ki: f64,
    /// Anti-windup limit on `|h_i|` [N·s].
    pub integral_limit: f64,
    /// Cut-off of the derivative filter \[Hz\].
    pub derivative_cutoff_hz: f64,
}

/// The shaping function of eqs. (21)-(23).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ShapingSpec {
    /// `d_max` \[m\].
    pub d_max: f64,
    /// `φ_max` \[rad\].
    pub phi_max: f64,
}

/// The tank (eqs. (12)-(16)).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TankSpec {
    /// `T_l` \[J\].
    pub lower_limit: f64,
    /// `T^u` \[J\].
    pub upper_limit: f64,
    /// `T(0)` \[J\], or absent when `initial_from_task_energy` is set.
    #[serde(default)]
    pub initial_energy: Option<f64>,
    /// Initialise `T(0) = T_l + E_T` with the task energy `paper-eq25` or `physical`.
    #[serde(default)]
    pub initial_from_task_energy: Option<String>,
    /// Worst-case speed bound of the sampled tank's reservation [rad/s] (every interval when
    /// `max_joint_acceleration` is absent, else the first one only).
    #[serde(default = "default_speed")]
    pub max_joint_speed: f64,
    /// Acceleration bound [rad/s²] from which each interval's reservation is derived with the
    /// joint speeds measured at the tick (`|Δθᵢ| ≤ |θ̇ᵢ| h + ½ a h²`); absent: `max_joint_speed`.
    #[serde(default)]
    pub max_joint_acceleration: Option<f64>,
    /// The reading of the tank law below `T_l`: `eq12` (eq. (12) as printed, the default) or
    /// `paper-fig4` (detached from the force part and the damping inflow below `T_l`, for the
    /// task; `initial_energy < lower_limit` allowed). See `phorce_tanks::Detach`.
    #[serde(default = "default_detach")]
    pub detach: String,
    /// The release near `T_l`: `graded` (the default) or `hard-switch` (eq. (15) as printed).
    #[serde(default = "default_release")]
    pub release: String,
}

fn default_detach() -> String {
    "eq12".into()
}

fn default_release() -> String {
    "graded".into()
}

fn default_speed() -> f64 {
    3.0
}

/// The environment: a horizontal surface (wall or table) or free space.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// `wall` (infinite plane, normal +z), `table` (top with an edge at `edge_x`) or `free`.
    pub kind: String,
    /// Height of the surface \[m\].
    #[serde(default)]
    pub height: f64,
    /// Normal stiffness [N/m].
    #[serde(default)]
    pub stiffness: f64,
    /// Normal damping [N·s/m].
    #[serde(default)]
    pub damping: f64,
    /// Table only: the edge, the table top is `x ≤ edge_x` \[m\].
    #[serde(default)]
    pub edge_x: Option<f64>,
    /// Table only: radius of the rounded edge \[m\].
    #[serde(default)]
    pub edge_radius: Option<f64>,
    /// Coulomb friction coefficient `μ` (smoothed), 0 for none.
    #[serde(default)]
    pub friction_coulomb: f64,
    /// Viscous tangential friction [N·s/m], 0 for none.
    #[serde(default)]
    pub friction_viscous: f64,
    /// Velocity scale of the Coulomb smoothing `tanh(v/v_s)` [m/s].
    #[serde(default = "default_vs")]
    pub friction_smoothing: f64,
}

fn default_vs() -> f64 {
    1e-3
}

/// How the controller sees `F_ext`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// First-order low-pass cut-off \[Hz\] (the paper's observer, 10 Hz); absent: ideal.
    #[serde(default)]
    pub lowpass_hz: Option<f64>,
}

/// The task.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The desired contact force `f_d` (the desired `F_ext`, on the robot) \[N\].
    pub desired_force: [f64; 3],
    /// Time over which `F_d` ramps up when a phase switches the force loop on \[s\].
    #[serde(default)]
    pub force_ramp: f64,
    /// The impedance set-point position at `t = 0` \[m\]; absent: the end effector's position
    /// at `q0`. The orientation set-point is always the end effector's orientation at `q0`.
    #[serde(default)]
    pub initial_setpoint: Option<[f64; 3]>,
}

/// The simulation.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// The plant's fixed integration step \[s\]; must divide the controller period.
    pub physics_step: f64,
    /// Recording rate \[Hz\] (a divisor of the controller rate).
    #[serde(default = "default_record")]
    pub record_rate_hz: f64,
    /// What the runner does when `physics_step` is beyond the integrator's stability limit for the plant:
    /// `subdivide` (default: take the largest stable step that divides the controller
    /// period, and say so) or `refuse` (the run is not started).
    #[serde(default = "default_step_policy")]
    pub step_policy: String,
    /// How the plant is integrated: `rk4` (default) or `imex` (see [`Integrator`]).
    #[serde(default)]
    pub integrator: Integrator,
    /// With `imex`: every how many plant steps the stiff linear part (`L` with `M(q)⁻¹`,
    /// the storage Hessian) is formed and factored, reused in between (a lagged Jacobian;
    /// `phorce_core::integrators::Imex::with_reuse`). A positive integer; 1 forms it at every
    /// step. Ignored by `rk4`.
    #[serde(default = "default_imex_reuse")]
    pub imex_reuse: NonZeroUsize,
}

/// The plant's integrator (`simulation.integrator`).
///
/// - `rk4` (default): classical RK4 on the whole state, every mode explicit. The flexible
///   LWR-III's joint dampers on the light wrist give a real mode near `−4.5e4 1/s`, so RK4
///   needs steps of about 50 µs.
/// - `imex`: core's Strang splitting (Strang 1968, `phorce_core::integrators::Imex`) of the
///   same plant diagram into the stiff linear part its blocks declare (joint springs and
///   dampers, rotors, the links' inertia with the mass matrix frozen), solved implicitly by
///   the two-stage L-stable SDIRK of order 2 (Alexander 1977) with everything else held at
///   the step's start, and the rest (the change over the step of gravity, Coriolis,
///   environment and pushes) as an explicit kick at frozen positions (Heun's method, or RK4
///   where the contact's damping needs it: `runner::stability::imex_kick`, reported as
///   `physics_step.imex_kick`): `A(h/2) B(h) A(h/2)`,
///   second order, 1-2 steps per 1 ms controller period (`physics_step = 1e-3` or `5e-4`).
///   On `paper-sim-a` at 1 ms it stays within a few µm and mN of RK4 at 50 µs
///   (`tests/imex.rs`). The step check then covers the explicit part only (the contact
///   mode), for rigid and flexible robots. The linear part is formed every
///   `simulation.imex_reuse` steps (10 by default) and reused in between.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Classical RK4 on the whole state.
    #[default]
    Rk4,
    /// Strang splitting: the declared stiff linear part implicit, explicit RK4 for the rest.
    Imex,
}

fn default_record() -> f64 {
    200.0
}

/// The default of `simulation.imex_reuse`.
pub const DEFAULT_IMEX_REUSE: NonZeroUsize = NonZeroUsize::new(10).unwrap();

fn default_imex_reuse() -> NonZeroUsize {
    DEFAULT_IMEX_REUSE
}

fn default_step_policy() -> String {
    "subdivide".into()
}

/// One injected fault: what the controller's wrench input, the set-point or the environment
/// does over `[start, start + duration)`.
///
/// Kinds (each reads only its own keys; the others must be absent):
/// - `sensor-dropout`: the controller sees `NaN` (`mode = "nan"`) or the last value before
///   `start` (`mode = "stale"`);
/// - `sensor-spike`: `wrench` is added to what the controller sees;
/// - `sensor-noise`: white Gaussian noise of standard deviation `noise_std` plus a drift
///   `drift_rate · (t − start)` is added (`seed` makes it reproducible);
/// - `setpoint-jump`: the impedance set-point jumps by `offset` at `start` and stays there;
/// - `contact-loss`: the environment is removed (the surface is taken away) and comes back
///   at `start + duration` (sudden re-contact).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// `sensor-dropout`, `sensor-spike`, `sensor-noise`, `setpoint-jump` or `contact-loss`.
    pub kind: String,
    /// Start \[s\].
    pub start: f64,
    /// Duration \[s\]; absent: until the end of the run.
    #[serde(default)]
    pub duration: Option<f64>,
    /// `sensor-dropout`: `nan` or `stale`.
    #[serde(default)]
    pub mode: Option<String>,
    /// `sensor-spike`: the added wrench [N, N·m].
    #[serde(default)]
    pub wrench: Option<[f64; 6]>,
    /// `sensor-noise`: standard deviation per component [N, N·m].
    #[serde(default)]
    pub noise_std: Option<[f64; 6]>,
    /// `sensor-noise`: drift rate per component [N/s, N·m/s].
    #[serde(default)]
    pub drift_rate: Option<[f64; 6]>,
    /// `sensor-noise`: seed of the noise generator.
    #[serde(default)]
    pub seed: u64,
    /// `setpoint-jump`: the jump of the set-point position \[m\].
    #[serde(default)]
    pub offset: Option<[f64; 3]>,
}

/// What a fault scenario tests, and what it promises.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// The fault class (`sensor-dropout-nan`, `sensor-spike`, `stiff-environment`, ...).
    pub fault: String,
    /// When the fault starts \[s\]: the end effector's displacement is measured from its
    /// position at this instant.
    pub start: f64,
    /// The documented bound on that displacement over the rest of the run \[m\]
    /// (`docs/safety.md` derives each).
    pub bound_m: f64,
}

/// One phase of the schedule.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSpec {
    /// The phase's name (`1`, `2`, `3`, `4a`, ...).
    pub name: String,
    /// Its duration \[s\].
    pub duration: f64,
    /// Whether the force loop is closed (otherwise the controller sees `F_ext = F_d = 0`).
    #[serde(default)]
    pub force: bool,
    /// Move the set-point to this position over the phase (cosine blend) \[m\].
    #[serde(default)]
    pub setpoint_to: Option<[f64; 3]>,
    /// Move the set-point at this constant velocity [m/s].
    #[serde(default)]
    pub setpoint_velocity: Option<[f64; 3]>,
    /// Move the set-point on a circle in the x-y plane starting where it is.
    #[serde(default)]
    pub circle: Option<CircleSpec>,
}

/// Circular set-point motion in the x-y plane.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CircleSpec {
    /// Radius \[m\].
    pub radius: f64,
    /// Period of one revolution \[s\].
    pub period: f64,
}

/// A push on the end effector.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Start \[s\].
    pub start: f64,
    /// Duration \[s\].
    pub duration: f64,
    /// Force on the robot \[N\].
    pub force: [f64; 3],
}

/// An extra run with some settings changed.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSpec {
    /// Suffix of the run's name (`<scenario>/<name>`).
    pub name: String,
    /// Switch the shaping function off (`ρ ≡ 1`).
    #[serde(default)]
    pub without_shaping: bool,
    /// Start at rest where impedance control alone settles: simulate this long \[s\] with
    /// the impedance controller first (not recorded, no tank), then start the run there.
    #[serde(default)]
    pub settle_with_impedance: Option<f64>,
    /// Override of `tank.initial_from_task_energy` (`paper-eq25` or `physical`).
    #[serde(default)]
    pub initial_from_task_energy: Option<String>,
    /// A whole `[tank]` table replacing the scenario's for this run (e.g. the other reading).
    #[serde(default)]
    pub tank: Option<TankSpec>,
}

/// Table II: the same situations under several controllers.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MatrixSpec {
    /// Controller variants (as `controller.variant`).
    pub controllers: Vec<String>,
    /// The situations.
    pub situations: Vec<SituationSpec>,
}

/// One situation of the comparison: its own environment, phases and pushes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SituationSpec {
    /// Its name.
    pub name: String,
    /// What it tests.
    #[serde(default)]
    pub description: String,
    /// The environment.
    pub environment: EnvironmentSpec,
    /// The phases.
    pub phases: Vec<PhaseSpec>,
    /// Pushes.
    #[serde(default)]
    pub disturbances: Vec<DisturbanceSpec>,
    /// Override of `task.initial_setpoint` for this situation \[m\].
    #[serde(default)]
    pub initial_setpoint: Option<[f64; 3]>,
}
