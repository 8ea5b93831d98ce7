//! The native module `phorce._native` of the `phorce` Python package (PyO3, abi3 for CPython
//! 3.10 and newer): a thin binding layer over the Rust crates, NumPy `float64` arrays in and
//! out.
//!
//! - `Model`: a robot from a URDF, its kinematics and dynamics (FK, Jacobians, `M`,
//!   `C`, `g`, RNEA, ABA) as in `phorce model --samples`;
//! - `Controller`: the unified controller of `phorce-control` (eq. (17) of
//!   Schindlbeck & Haddadin, ICRA 2015, with the tank of eqs. (12)-(16)), one `tick` per
//!   controller period;
//! - `Schedule`: the runner's phase schedule (set-point and `F_d` over time);
//! - `run_json` and `audit_json` (behind `phorce.run` and `phorce.audit`): the scenario
//!   runner and the passivity audits of the `phorce` command;
//! - `sweep_plan`, `sweep_open`, `sweep_batch`, `sweep_store`, `sweep_finish` (behind
//!   `phorce.sweep`): a parameter sweep's plan, batches of its runs, and its table.
//!
//! # Errors
//! Bad input raises `phorce.errors.BadInputError` (a `ValueError`) with the message the CLI
//! prints for the same input; a run that fails raises `RunFailedError`; a Rust panic is caught
//! at the boundary and raised as `InternalError`, never a crash of the interpreter.

mod array;
mod controller;
mod errors;
mod model;
mod run;
mod schedule;
mod sweep;

use pyo3::prelude::*;

/// The Panda description shipped in `models/panda.urdf` (see `models/README.md`), embedded so
/// that an installed package needs no repository checkout.
const PANDA_URDF: &str = include_str!("../../models/panda.urdf");

/// The module `phorce._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<schedule::Schedule>()?;
    m.add_function(wrap_pyfunction!(run::run_json, m)?)?;
    m.add_function(wrap_pyfunction!(run::audit_json, m)?)?;
    m.add_function(wrap_pyfunction!(run::scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_open, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_batch, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_store, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_finish, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PANDA_URDF", PANDA_URDF)?;
    Ok(())
}
