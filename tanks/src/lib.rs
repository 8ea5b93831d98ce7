//! # phorce-tanks
//!
//! Energy tanks for passivity-based control (Schindlbeck & Haddadin, ICRA 2015): the
//! continuous tank of eqs. (12)-(16), a sampled tank that is passive *exactly* under a
//! zero-order-hold controller, a ledger of every joule, and the task-energy estimates of
//! section III-G used to initialise a tank.
//!
//! - [`ContinuousTank`] (`continuous`): state `x_t`, `T = ½ x_t²`, the gates `β` (13),
//!   `α` (15), `γ` (16), the modulus `ω` (14) and `ẋ_t` (12), for analysis and continuous
//!   simulation.
//! - [`SampledTank`] (`sampled`): stores `T`, books `w_kᵀ Δx_k` (the exact energy a held effort
//!   exchanges over an interval), and reserves the worst case of the next interval from a
//!   caller-provided displacement bound, so that `Σ delivered ≤ T_0 + Σ booked in` holds at
//!   every tick, for any period. The module docs give the argument.
//! - [`Ledger`]: energy in from dissipation, out to the force part, refused at `T^u`, withheld
//!   at `T_l`, with compensated sums.
//! - [`TankStatus`] / [`TickReport`]: a depleted, full or overdrawn tank is an outcome, never an
//!   `Err` and never a silent clamp.
//! - [`TaskEnergy`] (`task_energy`): the paper's eq. (25) (4.232 J on Table I) and the
//!   quasi-static work of the force part (10.31 J on Table I); [`TankConfig::from_task_energy`]
//!   initialises a tank from either.
//! - [`TankCoupling`] (`coupling`): the force part's port and the tank's scalar port joined by
//!   `phorce_core`'s modulated gyrator with `Ω = ω` (eq. (18)); power-conserving, and the
//!   force part's only source of energy.
//! - [`TankError`]: configuration refused once, at construction, naming the field.
//!
//! The crate knows nothing of robots: the force part's port is any nalgebra dimension `D`
//! (`U6` for a Cartesian wrench/twist, `Const<N>` or `Dyn` for joints).

mod bound;
mod config;
mod continuous;
mod coupling;
mod error;
mod ledger;
mod sampled;
mod status;
mod task_energy;

pub use bound::{DisplacementBound, held_work};
pub use config::TankConfig;
pub use continuous::{
    ContinuousEval, ContinuousInput, ContinuousTank, ContinuousTankState, energy_of_state, gamma,
    state_of_energy,
};
pub use coupling::TankCoupling;
pub use error::TankError;
pub use ledger::{CompensatedSum, Ledger};
pub use sampled::{SampledInput, SampledTank, SampledTankState};
pub use status::{TankStatus, TickReport};
pub use task_energy::{ContactStatics, TaskEnergy, TaskEnergyMethod};
