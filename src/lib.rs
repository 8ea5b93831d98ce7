//! # phorce
//!
//! Passivity-based robot interaction control as typed port-Hamiltonian blocks: the unified
//! Cartesian force/impedance controller with energy tanks of Schindlbeck & Haddadin
//! (ICRA 2015), its plant, its runs and their energy books.
//!
//! ## Quick start
//!
//! Load a scenario (here the paper's Fig. 7(a), cut to 0.1 s with two settings as
//! `phorce run --set` would apply them), run it, and read its summary:
//!
//! ```
//! use std::path::Path;
//!
//! use phorce::runner::{self, RunSpec};
//! use phorce::scenario::{ScenarioFile, Set};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-sim-a.toml");
//! let sets = [Set::parse("phases[0].duration=0.1")?, Set::parse("variants=[]")?];
//! let scenario = ScenarioFile::load_with(&file, &sets)?;
//!
//! let run = runner::run(&RunSpec::main(&scenario), &mut |_fraction| {})?;
//! let m = &run.metrics;
//! println!(
//!     "{}: {} s simulated, final force error {:.3} N, tank at least {:.4} J",
//!     m.name,
//!     m.duration_s,
//!     m.final_force_error_n,
//!     m.min_tank_energy_j.unwrap_or(f64::NAN)
//! );
//! // The controller side's books close (eq. (20), sampled): passive.
//! assert!(m.books.controller_passive);
//! # Ok(())
//! # }
//! ```
//!
//! The command line does the same with `phorce run paper-sim-a` (outputs in
//! `out/paper-sim-a/`), and `cargo run --release` reproduces every scenario of the paper.
//!
//! ## The crates
//!
//! This facade re-exports the workspace crates under short names:
//!
//! | module | crate | what it holds |
//! |---|---|---|
//! | [`phorce::core`](phorce_core) | `phorce-core` | ports, port-Hamiltonian blocks, Dirac structures, composition, integrators, energy bookkeeping |
//! | [`phorce::dynamics`](phorce_dynamics) | `phorce-dynamics` | robot models from URDF, rigid-body algorithms, flexible joints, environments |
//! | [`phorce::control`](phorce_control) | `phorce-control` | Cartesian impedance, force PID, the unified law, contact-loss shaping |
//! | [`phorce::tanks`](phorce_tanks) | `phorce-tanks` | energy tanks, the tank coupling, task energy |
//! | [`phorce::verify`](phorce_verify) | `phorce-verify` | passivity audits |
//!
//! and holds the scenario files ([`scenario`]), the runner ([`runner`]) and the reports
//! ([`report`]). The `phorce` command (`src/main.rs`) is built on these; its exit codes are
//! 0 (success, or passive), 1 (a violation found), 2 (bad input or a failed write) and 3 (an
//! internal error).

pub use phorce_control as control;
pub use phorce_core as core;
pub use phorce_dynamics as dynamics;
pub use phorce_tanks as tanks;
pub use phorce_verify as verify;

#[doc(hidden)]
pub mod cli;

pub mod audit;
pub mod report;
pub mod runner;
pub mod scenario;
pub mod sweep;
