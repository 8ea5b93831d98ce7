//! The blocks the unified controller is wired from, and the roles a block can be swapped into.
//!
//! The unified controller of Schindlbeck & Haddadin (ICRA 2015, eq. (9) with (17) and (23)) is
//! a wiring of blocks with typed ports, joined through power-preserving interconnections:
//!
//! | block | law | ports |
//! |---|---|---|
//! | [`crate::RobotContext`] | `q̄(θ)`, `x(θ)`, `J_θ`, `g(q̄)`, `M(q̄) + B` (shared, per tick) | — |
//! | [`TaskTransformer`] | `J_θ`: `ẋ = J_θ θ̇`, `τ = J_θᵀ F` (a modulated transformer) | `Joint<D>` ↔ [`Cartesian`](phorce_core::port::Cartesian) |
//! | [`crate::CartesianImpedance`] | the elastic wrench `F_K = −∂S_I/∂x` (eq. (5), SO(3) potential) | `Cartesian` |
//! | [`DampingDesign`] | `D_x`: constant, or critical by double diagonalisation | — (a parameter of the damper) |
//! | [`Damper`] ([`LinearDamper`]) | `−D_x ẋ`, dissipating `ẋᵀD_xẋ` toward the tank | `Cartesian` |
//! | [`crate::ForcePid`] | the PID force terms of eq. (8) | `Cartesian` (signal `F_ext`) |
//! | [`crate::ContactShaping`] | `ρ` of eqs. (21)-(23) | — (modulates the force port) |
//! | [`DerivativeSwitch`] ([`PassivitySwitch`]) | `γ` of eq. (16) | — (routes `K_d(Ḟ_d − Ḟ_ext)`) |
//! | [`TankBlock`] (`SampledTank`) | the energy tank, eqs. (12)-(15), sampled | [`Scalar`](phorce_core::port::Scalar) |
//! | [`phorce_tanks::TankCoupling`] | the modulated gyrator of eq. (18) | `Joint<D>` ↔ `Scalar` |
//! | [`NullSpacePosture`] | joint posture stiffness and damping in the task's null space (Ott 2008, ch. 3), not in the paper (its footnote 6) | `Joint<D>` |
//! | [`VariableStiffness`] | a spring with `K(t)`, each change's `ΔS_I` paid from (or returned to) a tank ([`TankEnergy`]; Ferraguti et al. 2013), not in the paper | `Cartesian` |
//!
//! [`crate::unified::Wiring`] says which of them a controller has: Table II's variants are
//! wirings defined in one place ([`crate::Variant::wiring`]). The roles [`Damper`],
//! [`DerivativeSwitch`] and [`TankBlock`] are traits: a controller built by
//! [`crate::UnifiedController::try_new`] holds the paper's blocks, and
//! [`crate::UnifiedController::with_damper`], [`crate::UnifiedController::with_derivative_switch`]
//! and [`crate::UnifiedController::with_tank`] swap in another block (a user's own, or, in the
//! audits' tests, a deliberately broken one). No production path branches on a defect.

mod damper;
mod design;
mod null_space;
mod switch;
mod tank;
mod transformer;
mod variable_stiffness;

pub use damper::{Damper, DamperOutput, LinearDamper};
pub use design::DampingDesign;
pub use null_space::{NullSpaceParams, NullSpacePosture, NullSpaceScratch};
pub use switch::{DerivativeSwitch, PassivitySwitch};
pub use tank::TankBlock;
pub(crate) use tank::TankSlot;
pub use transformer::TaskTransformer;
pub use variable_stiffness::{
    StiffnessUpdate, TankEnergy, TankReserve, VariableStiffness, VariableStiffnessParams,
    VariableStiffnessState,
};
