//! # phorce
//!
//! Passivity-based robot interaction control as typed port-Hamiltonian blocks.
//!
//! This facade re-exports the workspace crates under short names:
//!
//! | module | crate | what it holds |
//! |---|---|---|
//! | [`core`] | `phorce-core` | ports, port-Hamiltonian blocks, Dirac structures, composition, integrators, energy bookkeeping |
//! | [`dynamics`] | `phorce-dynamics` | robot models from URDF, rigid-body algorithms, flexible joints, environments |
//! | [`control`] | `phorce-control` | Cartesian impedance, force PID, the unified law, contact-loss shaping |
//! | [`tanks`] | `phorce-tanks` | energy tanks, the tank coupling, task energy |
//! | [`verify`] | `phorce-verify` | passivity audits |
//!
//! The `phorce` command (`src/main.rs`) is built on these.

pub use phorce_control as control;
pub use phorce_core as core;
pub use phorce_dynamics as dynamics;
pub use phorce_tanks as tanks;
pub use phorce_verify as verify;

#[doc(hidden)]
pub mod cli;

pub mod report;
pub mod runner;
pub mod scenario;
