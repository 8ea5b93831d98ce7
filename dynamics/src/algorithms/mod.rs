//! Rigid-body algorithms as free functions `f(&model, &mut data, inputs...)` that write into
//! [`crate::RobotData`] and never allocate.
//!
//! Every function checks the lengths of its vector arguments on entry and returns
//! [`crate::DynamicsError::WrongSize`] ("wrong size for v: expected nv = 7, got 6"). With
//! `Const<N>` models the check cannot fail and costs a comparison.
//!
//! References: R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008 (cited by
//! chapter and table), and the Pinocchio library's model/data organisation.

mod aba;
mod coriolis;
mod crba;
mod energy;
mod gravity_derivative;
mod jacobian;
mod kinematics;
mod rnea;

pub use aba::aba;
pub(crate) use aba::{aba_from_inertias, articulated_inertias};
pub use coriolis::coriolis_matrix;
pub use crba::{crba, crba_from_placements};
pub use energy::{
    kinetic_energy, kinetic_energy_from_placements, potential_energy,
    potential_energy_from_placements,
};
pub use gravity_derivative::gravity_derivative;
pub use jacobian::{
    ReferenceFrame, frame_jacobian, frame_jacobian_into, frame_jacobian_time_variation,
};
pub(crate) use kinematics::placements;
pub use kinematics::{
    forward_kinematics, forward_kinematics_joints, forward_kinematics_velocity,
    update_frame_placement, update_frame_placements,
};
pub use rnea::{gravity, nonlinear_effects, nonlinear_effects_from_placements, rnea};
