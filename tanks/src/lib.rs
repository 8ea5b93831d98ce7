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
//!
//! # Example
//!
//! Size a tank for Table I's force task, run one 1 kHz tick of the sampled tank, and read
//! the force part's wrench back through the gyrator of eq. (18):
//!
//! ```
//! use nalgebra::{Matrix3, Vector3, Vector6, U6};
//! use phorce_core::port::{Cartesian, Flow};
//! use phorce_tanks::{
//!     ContactStatics, DisplacementBound, SampledInput, SampledTank, TankConfig, TankCoupling,
//!     TankStatus, TaskEnergy,
//! };
//!
//! let statics = ContactStatics::try_new(
//!     Matrix3::from_diagonal_element(1500.0), // K_x, translational [N/m]
//!     Matrix3::from_diagonal_element(250.0),  // K_w [N/m]
//!     Vector3::new(-0.39, 0.0, 0.5),          // p_s [m]
//!     Vector3::new(0.0, 0.0, 0.65),           // p_w0 [m]
//! )?;
//! let f_d = Vector3::new(0.0, 0.0, 5.0);
//! assert_eq!(format!("{:.3}", TaskEnergy::paper_eq25(&statics, &f_d)?.energy()), "4.232");
//! let task = TaskEnergy::physical_estimate(&statics, &f_d)?; // 10.31 J
//! let config = TankConfig::from_task_energy(1e-3, 20.0, &task, 1.2)?;
//!
//! // |v| <= 0.5 m/s, |ω| <= 1 rad/s at 1 kHz.
//! let max_twist = Vector6::new(0.5, 0.5, 0.5, 1.0, 1.0, 1.0);
//! let bound = DisplacementBound::<U6>::from_flow_limits(max_twist, 1e-3)?;
//! let tank = SampledTank::try_new(config, bound, 2.0)?;
//! let mut state = tank.initial_state();
//! let request = Vector6::new(0.0, 0.0, 190.0, 0.0, 0.0, 0.0); // the PID wrench of eq. (14)
//! let report = tank.tick(
//!     &mut state,
//!     &SampledInput { displacement: &Vector6::zeros(), dissipated: 0.0, sampling: 0.0, request: &request },
//! );
//! assert_eq!(report.status, TankStatus::Nominal);
//!
//! let coupling = TankCoupling::<Cartesian>::new();
//! let mut omega = Vector6::zeros();
//! coupling.granted_modulus_into(&request, report.scale, state.x_t(), &mut omega);
//! let (u_fi, _u_t) = coupling.efforts(&omega, &Flow::<Cartesian>::zeros(), state.x_t());
//! assert!((u_fi.as_vector() - state.output()).norm() < 1e-12);
//! # Ok::<(), phorce_tanks::TankError>(())
//! ```

mod bound;
mod config;
mod continuous;
mod coupling;
mod error;
mod ledger;
mod sampled;
mod status;
mod task_energy;

pub use bound::{AccelerationBound, DisplacementBound, held_work};
pub use config::{Detach, TankConfig};
pub use continuous::{
    ContinuousEval, ContinuousInput, ContinuousTank, ContinuousTankState, energy_of_state, gamma,
    state_of_energy,
};
pub use coupling::TankCoupling;
pub use error::TankError;
pub use ledger::{CompensatedSum, Ledger};
pub use sampled::{Release, SampledInput, SampledTank, SampledTankState};
pub use status::{TankStatus, TickReport};
pub use task_energy::{ContactStatics, TaskEnergy, TaskEnergyMethod};
