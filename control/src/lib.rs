//! # phorce-control
//!
//! The control laws of Schindlbeck & Haddadin, *Unified Passivity-Based Cartesian
//! Force/Impedance Control for Rigid and Flexible Joint Robots via Task-Energy Tanks*
//! (ICRA 2015), as pure, composable pieces working on kinematic quantities handed in by the
//! caller (pose, twist, Jacobian, mass matrix):
//!
//! | paper | here |
//! |---|---|
//! | eqs. (5)-(7) Cartesian impedance | [`CartesianImpedance`] (SO(3) quaternion potential) |
//! | damping design of `D_x` (Sec. III-A, \[14\]) | [`ConstantDamping`], [`CriticalDamping`] |
//! | eq. (8) PID force tracking | [`ForcePid`] + [`ForcePidState`] |
//! | eqs. (21)-(23) shaping function `ρ` | [`ContactShaping`] |
//! | eq. (9) with (17), (23): the unified controller | [`UnifiedController`] (rigid and flexible joint, sampled and continuous forms, all the variants of Table II) |
//! | footnote 6 (not in the paper): a null-space posture term | [`blocks::NullSpacePosture`] (Ott 2008, ch. 3) |
//!
//! The laws above work on kinematic quantities handed in by the caller; the unified
//! controller is a wiring of them, of the blocks of [`blocks`] (the `J_θ` transformer, the
//! damper, the derivative switch, the tank and its gyrator) and of the robot model of
//! `phorce-dynamics`, on a per-tick [`RobotContext`] the caller owns (module [`unified`]).
//!
//! # Conventions
//!
//! - Wrench `F = (f, m)` and twist `ẋ = (v, ω)` in the base frame, linear part first; power
//!   is `Fᵀẋ` \[W\]. `v` is the velocity of the end-effector origin, `ω` the angular velocity
//!   expressed in the base frame.
//! - A pose is an `Isometry3<f64>` (`p`, unit quaternion `k` of the rotation base ← end
//!   effector).
//! - `F_ext` is the wrench the environment exerts **on the robot** (`τ_ext = Jᵀ F_ext`,
//!   eq. (1)) and `F_d` is the desired value of `F_ext` (eq. (8); Fig. 7 regulates
//!   `f_ext,z − f_d,z` to zero with `f_d,z = +5 N` while pushing down on a wall).
//! - Configuration is validated once (`try_new` → [`ControlError`]); the control path never
//!   returns an error, never panics on data and never allocates (see [`faults`]).
#![deny(missing_docs)]

pub mod blocks;
pub mod context;
pub mod damping;
pub mod error;
pub mod faults;
pub mod force_pid;
pub mod impedance;
pub mod shaping;
pub mod unified;
mod validate;

pub use context::{ContextUpdate, RobotContext};
pub use damping::{
    ConstantDamping, CriticalDamping, CriticalDampingParams, DampingAllocator, DampingScratch,
    DampingStatus,
};
pub use error::ControlError;
pub use faults::{Fault, FaultCounters};
pub use force_pid::{ForcePid, ForcePidParams, ForcePidState, ForcePidTerms};
pub use impedance::{
    CartesianImpedance, CartesianImpedanceParams, ImpedanceWrench, PoseError,
    jacobian_transpose_into,
};
pub use shaping::{ContactShaping, ContactShapingParams, Shaping, fade};
pub use unified::{
    ContinuousInput, ContinuousOutput, ControlledRobot, ControllerBlock, ControllerWorkspace,
    DampingParams, ForceRoute, Measurement, MotorSide, Reference, RigidWithArmature, TankParams,
    TickReport, UnifiedController, UnifiedParams, UnifiedState, Variant, VelocityMode, Wiring,
};
