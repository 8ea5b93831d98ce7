//! # phorce-core
//!
//! Ports, port-Hamiltonian blocks, Dirac structures, composition, integrators and energy
//! bookkeeping. This crate knows nothing of robots: `phorce-dynamics`, `phorce-control` and
//! `phorce-tanks` build on it.
//!
//! # Conventions (for the whole of phorce)
//!
//! - **Ports.** A port is a pair of power-conjugate variables, an effort `e` and a flow `f`;
//!   the power *entering a block* through the port is `eᵀf` \[W\]. Every block documents the
//!   sign of each of its ports. Efforts and flows are distinct types ([`port::Effort`],
//!   [`port::Flow`]), and port spaces are types ([`port::Joint`], [`port::Cartesian`],
//!   [`port::Scalar`]): wiring ports of different spaces does not compile. Crossing spaces
//!   needs an explicit power-preserving element ([`dirac::Transformer`], [`dirac::Gyrator`]).
//! - **Cartesian values** are in the base frame, linear part first: wrench `(f, m)`, twist
//!   `(v, ω)`.
//! - **Blocks.** A port-Hamiltonian block is `ẋ = (J − R)∂H/∂x + G u`, `y = Gᵀ∂H/∂x` with
//!   `J = −Jᵀ`, `R = Rᵀ ⪰ 0` ([`block::PortHamiltonian`]). Every block, in that form or not,
//!   exposes storage, outputs, dynamics and a dissipation rate ([`block::Block`]), with the
//!   power balance `Ḣ = yᵀu − d`.
//! - **Causality.** At each port a block receives one variable and returns the other
//!   ([`port::Causality`]); inputs `u` and outputs `y` stack the port values in port order,
//!   so `yᵀu` is the power entering the block.
//! - **Composition is closed.** Blocks wired through Dirac structures
//!   ([`diagram::DiagramBuilder`]) form a [`diagram::Diagram`], which is a [`block::Block`]
//!   whose storage is the sum of its parts'.
//! - **Units** are SI; angles in radians.
//!
//! # Where to start
//! `examples/mass_spring_damper.rs` composes a mass, a spring, a damper and a force source
//! through a 1-junction, simulates it and prints the energy balance.

#![deny(missing_docs)]

pub mod block;
pub mod diagram;
pub mod dirac;
pub mod error;
pub mod integrators;
pub mod ledger;
pub mod port;
pub mod primitives;
pub mod rng;
pub mod sampled;
pub mod simulation;
pub mod testing;

pub use error::CoreError;
