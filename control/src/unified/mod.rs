//! The unified force/impedance controller with energy tank (Schindlbeck & Haddadin, ICRA 2015,
//! eq. (9) with (17) and (23)), for rigid and flexible-joint robots, composed from the laws of
//! this crate, the robot model of `phorce-dynamics` and the tank of `phorce-tanks`.
//!
//! # Math
//!
//! With the task pose `x`, its twist `ẋ = J_θ θ̇` and the Jacobian `J_θ` of the pose with
//! respect to the controlled coordinates (see below), the motor torque is
//!
//! ```text
//! τ_m = g(q̄) + J_θᵀ [ F_K − D_x ẋ − γ K_d(Ḟ_d − Ḟ_ext) + ρ ⊙ ω x_t ]            (17), (23)
//! ω x_t = −α ( K_p(F_d − F_ext) + (1 − γ) K_d(Ḟ_d − Ḟ_ext) + K_i h_i )          (14)
//! ```
//!
//! where `F_K = −∂S_I/∂x` is the elastic wrench of the impedance (eq. (5); translational spring
//! and a quaternion potential on SO(3), see [`crate::CartesianImpedance`]), `D_x` the damping
//! (constant or critical, [`crate::CriticalDamping`]), the PID terms those of eq. (8)
//! ([`crate::ForcePid`], with `h_i = ∫(F_d − F_ext)`), `γ` the switch of eq. (16) and `ρ` the
//! shaping function of eqs. (21)-(23) ([`crate::ContactShaping`]). The signs follow eq. (9);
//! eq. (14) as printed has `+(1 − γ)K_d(…)`, which does not reduce (17) to (9) for `γ = 0`:
//! the minus sign here does (a test checks it). With `α = 1`, `γ` either way and `ρ = 1` the
//! law is eq. (9). The sampled tick takes `γ_k` from the switch's
//! [`sampled_gamma`](crate::blocks::DerivativeSwitch::sampled_gamma), `0` for the paper's
//! switch: under zero-order hold eq. (16)'s sign at the tick does not make the held
//! derivative term dissipate over the interval, so it goes through the tank (reserved like
//! the rest of the force part; what it dissipates returns to the tank); the continuous form
//! keeps eq. (16).
//!
//! **Controlled coordinates.** For a rigid robot, `θ ≡ q`, `J_θ = J(q)` and the gravity
//! compensation is `g(q)`. For a flexible-joint robot (eqs. (2)-(4)) the position feedback
//! uses only the motor positions `θ`, through the static equivalent `q̄(θ)` (Sec. III-A):
//! `x = f(q̄(θ))`, gravity compensation `g(q̄(θ))`. With [`VelocityMode::Exact`] (the default)
//! `J_θ = J(q̄) ∂q̄/∂θ` with `∂q̄/∂θ = (I + K⁻¹ ∂g/∂q)⁻¹` at `q̄`, so that `ẋ = J_θ θ̇` is the
//! exact rate of `x(θ)` and `J_θᵀ F_K` the exact `θ`-gradient of the impedance potential: the
//! storage argument of Sec. III-E then holds exactly. [`VelocityMode::PaperApproximation`]
//! uses `J_θ = J(q̄)` (the paper's `ẋ ≈ J(q̄)θ̇`, eq. (7)). `g(q̄(θ))` is the `θ`-gradient of
//! `U(θ) = V_g(q̄) + ½(θ − q̄)ᵀK(θ − q̄)` (Ott 2008), which combines with the plant's gravity
//! and joint-spring potentials into a storage bounded below.
//!
//! **Energy tank.** The sampled controller (period `h`, zero-order hold) runs the sampled
//! tank of `phorce-tanks` in joint space: the tank grants the share `s_k` of the force part's
//! request `w_req = J_θᵀ(ρ ⊙ ω x_t)|_{α=1}` it can pay for, and the modulated gyrator of
//! eq. (18) ([`phorce_tanks::TankCoupling`] over [`phorce_core::dirac::Gyrator`]), with the
//! modulus `ω_k = s_k w_req / x_t,k` computed from that granted power, gives the force part its
//! effort `ω_k x_t,k` — the force part has no other source of energy. Each tick books, for the interval that just ended, the energy
//! the force part delivered (`τ_fᵀΔθ`, exact under zero-order hold) and the energy absorbed by
//! the held dissipative terms (`D_x ẋ`, and `γ_k K_d(Ḟ_d − Ḟ_ext)` if a switch routes a share
//! of the derivative around the tank), see
//! [`phorce_tanks::SampledTank`]. The continuous form of the same law, with the tank state
//! `x_t` (eq. (12)), is [`UnifiedController::evaluate_continuous`], for analysis and the
//! passivity property tests.
//!
//! # Composition
//! The controller is a wiring of the blocks of [`crate::blocks`] on the shared per-tick
//! [`crate::RobotContext`] (held in the caller's [`UnifiedState`]): the context computes `q̄`,
//! `x`, `J_θ`, `ẋ`, `g(q̄)` and (on demand) `M(q̄) + B` once; the damping design, the spring,
//! the damper, the PID, the shaping, the derivative switch, the tank and the gyrator read it.
//! [`Variant`] selects what the paper compares (Table II) as a [`Wiring`]
//! ([`Variant::wiring`], the one place where a variant becomes blocks): impedance only, force
//! control only (the hybrid baseline: gravity compensation, damping and the PID, no stiffness,
//! no tank), unified without tank (eq. (9)), unified with tank (eq. (17));
//! [`UnifiedParams::shaping`] switches `ρ` on or off. The damper, the derivative switch and
//! the tank are roles another block can take ([`UnifiedController::with_damper`],
//! [`UnifiedController::with_derivative_switch`], [`UnifiedController::with_tank`]): the
//! audits' broken controllers are such swaps, made in their tests.
//! [`UnifiedParams::null_space`] wires in the null-space posture block
//! ([`crate::blocks::NullSpacePosture`]) at the force part's joint port: through the tank when
//! the wiring has one (the tank pays for its work, so eq. (20)'s argument covers it), else
//! straight to the robot.
//!
//! # Bad data
//! A NaN or Inf in the measured wrench disables the force part for that tick (impedance-only
//! output); in the measured position or velocity, the controller holds its last
//! impedance-only torque (zero torque before its first good tick) and the tank books no
//! credit; a static equivalent that does not converge is replaced by the previous one. Every
//! such tick is counted in [`UnifiedState::faults`], and the output is always finite.

mod block;
mod continuous;
mod state;
mod tick;
mod wiring;

pub use block::{ControllerBlock, ControllerWorkspace, MotorSide};
pub use wiring::{ForceRoute, Wiring};

pub use continuous::{ContinuousInput, ContinuousOutput};
pub use state::{Measurement, Reference, TickReport, UnifiedState};

use std::sync::Arc;

use nalgebra::{DefaultAllocator, Dim, Matrix6, OVector, U1};
use phorce_dynamics::{FixedPointOptions, FlexibleJointModel, FrameId, JointAllocator, RobotModel};
use phorce_tanks::{
    AccelerationBound, Detach, DisplacementBound, Release, SampledTank, TankConfig,
};

use crate::blocks::{
    Damper, DampingDesign, DerivativeSwitch, LinearDamper, NullSpaceParams, NullSpacePosture,
    PassivitySwitch, TankBlock, TankSlot, TaskTransformer,
};
use crate::damping::DampingAllocator;
use crate::error::ControlError;
use crate::{
    CartesianImpedance, CartesianImpedanceParams, ConstantDamping, ContactShaping,
    ContactShapingParams, CriticalDamping, CriticalDampingParams, ForcePid, ForcePidParams,
};

/// The bounds the unified controller needs on the joint dimension `D`.
pub trait UnifiedAllocator<D: Dim>: JointAllocator<D> + DampingAllocator<D> {}

impl<D: Dim> UnifiedAllocator<D> for DefaultAllocator where
    DefaultAllocator: JointAllocator<D> + DampingAllocator<D>
{
}

/// Which controller of the paper's comparison (Table II) to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Variant {
    /// Cartesian impedance with gravity compensation only (eqs. (5)-(7)).
    ImpedanceOnly,
    /// Force control only: gravity compensation, Cartesian damping and the PID of eq. (8), no
    /// stiffness and no tank (the hybrid/direct force control baseline).
    ForceOnly,
    /// Impedance plus force control, eq. (9): not passive in general (Sec. III-C).
    UnifiedWithoutTank,
    /// Impedance plus force control through the energy tank, eq. (17): passive.
    #[default]
    UnifiedWithTank,
}

impl Variant {
    /// Whether the variant has the impedance spring ([`Variant::wiring`]).
    pub fn has_stiffness(self) -> bool {
        self.wiring().stiffness
    }

    /// Whether the variant has the force part ([`Variant::wiring`]).
    pub fn has_force(self) -> bool {
        self.wiring().force.is_some()
    }

    /// Whether the force part goes through the tank ([`Variant::wiring`]).
    pub fn has_tank(self) -> bool {
        self.wiring().force == Some(ForceRoute::ThroughTank)
    }

    /// A short name for reports (`impedance`, `force`, `unified-no-tank`, `unified`).
    pub fn name(self) -> &'static str {
        match self {
            Variant::ImpedanceOnly => "impedance",
            Variant::ForceOnly => "force",
            Variant::UnifiedWithoutTank => "unified-no-tank",
            Variant::UnifiedWithTank => "unified",
        }
    }
}

/// How the task velocity of a flexible-joint robot is computed from `θ̇`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum VelocityMode {
    /// `ẋ = J(q̄) ∂q̄/∂θ θ̇`: the exact rate of `x(q̄(θ))`; the storage argument holds exactly.
    #[default]
    Exact,
    /// `ẋ ≈ J(q̄) θ̇`, the paper's simplification below eq. (7), exact only as `K → ∞` (no
    /// cheaper since the Newton solve of `q̄` computes `∂q̄/∂θ` anyway; kept to reproduce the
    /// paper).
    PaperApproximation,
}

/// The damping design of `D_x`.
// A plain `Copy` parameter: a 6×6 matrix inline is cheaper than a box.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DampingParams {
    /// A constant symmetric positive semi-definite `D_x`.
    Constant(Matrix6<f64>),
    /// Critical damping designed each tick from the Cartesian inertia (double
    /// diagonalisation).
    Critical(CriticalDampingParams),
}

impl Default for DampingParams {
    fn default() -> Self {
        DampingParams::Critical(CriticalDampingParams::default())
    }
}

/// The energy tank's parameters (eqs. (12)-(16); Table I's `T_l`, `T^u`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TankParams {
    /// Lower limit `T_l` \[J\] (`> 0`).
    pub lower_limit: f64,
    /// Upper limit `T^u` \[J\].
    pub upper_limit: f64,
    /// Initial energy `T(0)` \[J\], in `[T_l, T^u]`.
    pub initial_energy: f64,
    /// Reserve factor `κ ≥ 1` of the sampled tank's worst-case reservation.
    pub reserve_factor: f64,
    /// A bound on every motor (joint) speed [rad/s] used for the worst-case reservation of
    /// the sampled tank: `|Δθᵢ| ≤ max_joint_speed · h`. A faster motion is detected and
    /// reported (`Overdrawn`), never hidden. Used for every interval when
    /// `max_joint_acceleration` is `None`, and for the first interval otherwise.
    pub max_joint_speed: f64,
    /// A bound on every motor (joint) acceleration [rad/s²]: when set, each interval's
    /// reservation is derived from the joint speeds measured at the tick,
    /// `|Δθᵢ| ≤ |θ̇ᵢ| h + ½ a h²` ([`phorce_tanks::AccelerationBound`]), instead of
    /// `max_joint_speed`.
    pub max_joint_acceleration: Option<f64>,
    /// The reading of the tank law below `T_l` ([`phorce_tanks::Detach`]): eq. (12) as
    /// printed, or the detach reading of Sec. III-D and the Fig. 4 caption (sampled form only;
    /// the continuous form of [`UnifiedController::evaluate_continuous`] is eq. (12)).
    pub detach: Detach,
    /// The release near `T_l` ([`phorce_tanks::Release`]): graded, or eq. (15)'s hard switch.
    pub release: Release,
}

impl Default for TankParams {
    /// Table I's simulation values `T_l = 10⁻³ J`, `T^u = 20 J`, starting at 1 J, `κ = 2`, and
    /// 3 rad/s (above the LWR-III's joint speed limits of about 2 rad/s).
    fn default() -> Self {
        Self {
            lower_limit: 1e-3,
            upper_limit: 20.0,
            initial_energy: 1.0,
            reserve_factor: 2.0,
            max_joint_speed: 3.0,
            max_joint_acceleration: None,
            detach: Detach::Eq12,
            release: Release::Graded,
        }
    }
}

/// Everything that configures a [`UnifiedController`]. `Default` is Table I's simulation
/// column with critical damping and `ρ` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnifiedParams {
    /// Which controller.
    pub variant: Variant,
    /// Stiffness of the impedance (eq. (5)).
    pub impedance: CartesianImpedanceParams,
    /// `D_x`.
    pub damping: DampingParams,
    /// The force PID (eq. (8)); its `period` is the controller period.
    pub force: ForcePidParams,
    /// The shaping function `ρ` (eqs. (21)-(23)), or `None` for `ρ ≡ 1`.
    pub shaping: Option<ContactShapingParams>,
    /// The tank (used by [`Variant::UnifiedWithTank`]).
    pub tank: TankParams,
    /// How `ẋ` is computed for a flexible-joint robot.
    pub velocity: VelocityMode,
    /// The solve of `q̄(θ)`: tolerance and budget of Newton's method
    /// ([`FlexibleJointModel::static_equivalent_newton`]), started from the previous tick's
    /// `q̄` extrapolated with its `∂q̄/∂θ`, and of its contraction-mapping fallback.
    pub static_equivalent: FixedPointOptions,
    /// The null-space posture block ([`crate::blocks::NullSpacePosture`], not in the paper),
    /// or `None` (the paper's controller, which leaves the null space alone: its footnote 6).
    pub null_space: Option<NullSpaceParams>,
}

impl Default for UnifiedParams {
    fn default() -> Self {
        Self {
            variant: Variant::default(),
            impedance: CartesianImpedanceParams::default(),
            damping: DampingParams::default(),
            force: ForcePidParams::default(),
            shaping: Some(ContactShapingParams::default()),
            tank: TankParams::default(),
            velocity: VelocityMode::default(),
            static_equivalent: FixedPointOptions {
                warm_start: true,
                ..FixedPointOptions::default()
            },
            null_space: None,
        }
    }
}

/// The robot the controller drives.
#[derive(Clone, Debug)]
pub enum ControlledRobot<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// A rigid robot (eq. (1)): the controller measures `q`, `q̇`; its inertia is the links'
    /// `M(q)`.
    Rigid(RobotModel<D>),
    /// A rigid robot whose drives add their reflected rotor inertia (armature) to `M(q)`'s
    /// diagonal, as the plant of a real drive has it (eq. (1) with `M(q) + diag(a)`): the
    /// controller measures `q`, `q̇`, and its inertia-based designs (critical damping, the
    /// null-space projector) use `M(q) + diag(a)`. Build it with
    /// [`ControlledRobot::rigid_with_armature`].
    RigidWithArmature(RigidWithArmature<D>),
    /// A flexible-joint robot (eqs. (2)-(4)): the controller measures `θ`, `θ̇`.
    Flexible(FlexibleJointModel<D>),
}

/// The links of a rigid robot and its drives' armature `a` \[kg·m²\] per joint (see
/// [`ControlledRobot::RigidWithArmature`]).
#[derive(Clone, Debug)]
pub struct RigidWithArmature<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    links: RobotModel<D>,
    armature: OVector<f64, D>,
}

impl<D: Dim> RigidWithArmature<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The links' model.
    pub fn links(&self) -> &RobotModel<D> {
        &self.links
    }

    /// The armature per joint \[kg·m²\].
    pub fn armature(&self) -> &OVector<f64, D> {
        &self.armature
    }
}

impl<D: Dim> ControlledRobot<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// A rigid robot `links` whose drives add `armature` \[kg·m²\] per joint to `M(q)`'s
    /// diagonal ([`ControlledRobot::RigidWithArmature`]).
    ///
    /// # Errors
    /// [`ControlError::Robot`] (`DynamicsError::WrongSize`) when `armature` does not have one
    /// entry per joint (`nv`); [`ControlError::NonFinite`], [`ControlError::Negative`] for an
    /// entry that is not finite or negative (field `robot.armature`).
    pub fn rigid_with_armature(
        links: RobotModel<D>,
        armature: &[f64],
    ) -> Result<Self, ControlError> {
        let n = links.nv();
        if armature.len() != n {
            return Err(ControlError::Robot(
                phorce_dynamics::DynamicsError::WrongSize {
                    argument: "armature",
                    dimension: "nv",
                    expected: n,
                    found: armature.len(),
                },
            ));
        }
        for (index, &value) in armature.iter().enumerate() {
            if !value.is_finite() {
                return Err(ControlError::NonFinite {
                    field: "robot.armature",
                    index,
                    value,
                });
            }
            if value < 0.0 {
                return Err(ControlError::Negative {
                    field: "robot.armature",
                    index,
                    value,
                });
            }
        }
        let armature = OVector::<f64, D>::from_column_slice_generic(links.dim(), U1, armature);
        Ok(ControlledRobot::RigidWithArmature(RigidWithArmature {
            links,
            armature,
        }))
    }

    /// The rigid-body model (of the links).
    pub fn rigid(&self) -> &RobotModel<D> {
        match self {
            ControlledRobot::Rigid(m) => m,
            ControlledRobot::RigidWithArmature(r) => &r.links,
            ControlledRobot::Flexible(f) => f.rigid(),
        }
    }

    /// Whether the joints are flexible (the controller measures the motors' `θ`, `θ̇`).
    pub fn is_flexible(&self) -> bool {
        matches!(self, ControlledRobot::Flexible(_))
    }

    /// What the controller adds to the links' `M(q̄)` diagonal for the inertia it designs
    /// with: the rotor inertias `B` of flexible joints (Sec. III-A: the motor-side
    /// controller moves link and rotor together), the armature of rigid drives, `None` for
    /// bare rigid links.
    pub fn added_inertia(&self) -> Option<&OVector<f64, D>> {
        match self {
            ControlledRobot::Rigid(_) => None,
            ControlledRobot::RigidWithArmature(r) => Some(&r.armature),
            ControlledRobot::Flexible(f) => Some(f.motor_inertia()),
        }
    }
}

/// The unified force/impedance controller (see the [module docs](self)): an immutable
/// composition of blocks ([`crate::blocks`]) wired as its [`Wiring`] says; its state lives in
/// a [`UnifiedState`].
///
/// # Ports
/// Joint port toward the motors: it receives the measured motor positions and velocities
/// (`θ`, `θ̇`; `q`, `q̇` for a rigid robot) and returns the motor torque `τ_m`; the power it
/// delivers is `τ_mᵀθ̇`. It also reads the measured wrench `F_ext` (the wrench the environment
/// exerts on the robot).
///
/// # Allocation
/// [`UnifiedState::new`] allocates once; [`UnifiedController::tick`] allocates nothing (for
/// `Const<N>` and for `Dyn`).
#[derive(Clone)]
pub struct UnifiedController<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    pub(crate) robot: ControlledRobot<D>,
    pub(crate) frame: FrameId,
    pub(crate) params: UnifiedParams,
    pub(crate) wiring: Wiring,
    pub(crate) transformer: TaskTransformer,
    pub(crate) impedance: CartesianImpedance,
    pub(crate) design: DampingDesign,
    pub(crate) damper: Arc<dyn Damper>,
    pub(crate) pid: ForcePid,
    pub(crate) shaping: Option<ContactShaping>,
    pub(crate) switch: Arc<dyn DerivativeSwitch>,
    pub(crate) tank: Option<TankSlot<D>>,
    pub(crate) tank_config: TankConfig,
    pub(crate) null_space: Option<NullSpacePosture>,
}

impl<D: Dim> UnifiedController<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// A controller for `robot`, regulating the pose of `frame`, with `params`: the paper's
    /// blocks wired as [`Variant::wiring`] says for `params.variant`.
    ///
    /// # Errors
    /// [`ControlError::Robot`] for an unknown frame (the message lists the valid ones), and
    /// the laws' and the tank's validation errors (stiffness and damping positive
    /// (semi-)definite, gains, `0 < T_l < T^u`, `d_max > 0`, `φ_max ∈ (0, π]`, ...).
    pub fn try_new(
        robot: ControlledRobot<D>,
        frame: &str,
        params: UnifiedParams,
    ) -> Result<Self, ControlError> {
        let frame = robot.rigid().frame_id(frame)?;
        let impedance = CartesianImpedance::try_new(params.impedance)?;
        let design = match params.damping {
            DampingParams::Constant(d) => DampingDesign::Constant(ConstantDamping::try_new(d)?),
            DampingParams::Critical(c) => DampingDesign::Critical(CriticalDamping::try_new(c)?),
        };
        let pid = ForcePid::try_new(params.force)?;
        let shaping = params.shaping.map(ContactShaping::try_new).transpose()?;
        let null_space = params
            .null_space
            .map(NullSpacePosture::try_new)
            .transpose()?;
        let t = params.tank;
        let tank_config =
            TankConfig::try_with_detach(t.lower_limit, t.upper_limit, t.initial_energy, t.detach)?;
        let wiring = params.variant.wiring();
        let tank = if wiring.force == Some(ForceRoute::ThroughTank) {
            if !(t.max_joint_speed.is_finite() && t.max_joint_speed > 0.0) {
                return Err(ControlError::OutOfRange {
                    field: "tank.max_joint_speed",
                    expected: "(0, inf)",
                    value: t.max_joint_speed,
                });
            }
            let n = robot.rigid().dim();
            let speeds =
                OVector::<f64, D>::from_element_generic(n, nalgebra::U1, t.max_joint_speed);
            let bound = DisplacementBound::from_flow_limits(speeds, pid.period())?;
            let mut tank =
                SampledTank::try_new(tank_config, bound, t.reserve_factor)?.with_release(t.release);
            if let Some(a) = t.max_joint_acceleration {
                let acc = OVector::<f64, D>::from_element_generic(n, nalgebra::U1, a);
                tank =
                    tank.with_measured_reserve(AccelerationBound::try_new(acc, pid.period())?)?;
            }
            Some(TankSlot::Sampled(tank))
        } else {
            None
        };
        Ok(Self {
            robot,
            frame,
            params,
            wiring,
            transformer: TaskTransformer,
            impedance,
            design,
            damper: Arc::new(LinearDamper),
            pid,
            shaping,
            switch: Arc::new(PassivitySwitch),
            tank,
            tank_config,
            null_space,
        })
    }

    /// The controller with `damper` in the damper's place (the wrench `−D_x ẋ` of eq. (5) and
    /// the power it reports to the tank as dissipated).
    pub fn with_damper(mut self, damper: Arc<dyn Damper>) -> Self {
        self.damper = damper;
        self
    }

    /// The controller with `switch` in the place of the derivative switch `γ` of eq. (16)
    /// (its [`gamma`](DerivativeSwitch::gamma) in the continuous form, its
    /// [`sampled_gamma`](DerivativeSwitch::sampled_gamma) in the sampled tick).
    ///
    /// # Errors
    /// [`ControlError::NotWired`] when the wiring does not route the force part through a
    /// tank (the switch has nothing to route).
    pub fn with_derivative_switch(
        mut self,
        switch: Arc<dyn DerivativeSwitch>,
    ) -> Result<Self, ControlError> {
        if self.tank.is_none() {
            return Err(ControlError::NotWired {
                what: "a derivative switch",
                wiring: self.params.variant.name(),
            });
        }
        self.switch = switch;
        Ok(self)
    }

    /// The controller with `tank` in the tank's place (its limits become the controller's
    /// [`UnifiedController::tank_config`]).
    ///
    /// # Errors
    /// [`ControlError::NotWired`] when the wiring has no tank.
    pub fn with_tank(
        mut self,
        tank: Arc<dyn TankBlock<D> + Send + Sync>,
    ) -> Result<Self, ControlError> {
        if self.tank.is_none() {
            return Err(ControlError::NotWired {
                what: "a tank",
                wiring: self.params.variant.name(),
            });
        }
        self.tank_config = *tank.config();
        self.tank = Some(TankSlot::Other(tank));
        Ok(self)
    }

    /// The controlled robot.
    pub fn robot(&self) -> &ControlledRobot<D> {
        &self.robot
    }

    /// The regulated frame.
    pub fn frame(&self) -> FrameId {
        self.frame
    }

    /// The parameters.
    pub fn params(&self) -> &UnifiedParams {
        &self.params
    }

    /// The variant.
    pub fn variant(&self) -> Variant {
        self.params.variant
    }

    /// Which blocks are wired.
    pub fn wiring(&self) -> Wiring {
        self.wiring
    }

    /// The names of the swappable blocks in place: `(damper, derivative switch, tank)` (the
    /// tank's `None` without a tank).
    pub fn block_names(&self) -> (&'static str, &'static str, Option<&'static str>) {
        (
            self.damper.name(),
            self.switch.name(),
            self.tank.as_ref().map(|t| t.name()),
        )
    }

    /// The controller period `h` \[s\] (the force PID's period).
    pub fn period(&self) -> f64 {
        self.pid.period()
    }

    /// The impedance law.
    pub fn impedance(&self) -> &CartesianImpedance {
        &self.impedance
    }

    /// The tank's validated limits and initial energy.
    pub fn tank_config(&self) -> &TankConfig {
        &self.tank_config
    }
}
