//! Fixed-step integrators for blocks, with energy bookkeeping at their quadrature points.
//!
//! | integrator | order | energy |
//! |---|---|---|
//! | [`Rk4`] | 4 | drifts at order 4 (`O(h⁴)` per unit time) |
//! | [`SemiImplicitEuler`] | 1 | symplectic for separable mechanical systems: bounded energy error, no drift |
//! | [`ImplicitMidpoint`] | 2 | discrete energy balance to round-off for quadratic storage |
//! | [`Imex`] | 2 | Strang splitting: the declared stiff linear part by L-stable SDIRK2 (its dissipation booked exactly), the rest by an explicit kick ([`Kick`]: Heun by default, or RK4) |
//!
//! The input `u` is held constant over a step (zero-order hold). Each integrator books the
//! supplied and dissipated energies into the ledger rows by calling [`Block::observe_in`] at its
//! own quadrature points with its own weights, so that the books agree with the integrated
//! storage to the integrator's accuracy — to round-off for [`ImplicitMidpoint`] on quadratic
//! storage.
//!
//! # Allocation
//! Buffers are sized once by [`Integrator::prepare`]; the system's workspace
//! ([`Block::workspace`]) is the caller's, passed to every step and from there to every
//! evaluation; a step allocates nothing.

mod gemv;
mod imex;
mod kick;
mod lu;
mod midpoint;
mod rk4;
mod sparse_lu;
mod structure;
mod sweep;
mod symplectic;

pub use imex::Imex;
pub use kick::Kick;
pub use midpoint::ImplicitMidpoint;
pub use rk4::Rk4;
pub use symplectic::SemiImplicitEuler;

use crate::block::{Block, Workspace};
use crate::error::CoreError;
use crate::ledger::LedgerRow;

/// A fixed-step integrator.
pub trait Integrator: Send {
    /// Sizes the integrator's buffers for `system` (called once, before the first step).
    fn prepare(&mut self, system: &dyn Block);

    /// Advances `x` from `t` to `t + h` with the input `u` held, booking energies into
    /// `rows` (the system's ledger rows) when given. `scratch` holds at least
    /// [`crate::block::observe_scratch_len`] values; `ws` is the system's workspace
    /// ([`Block::workspace`], created once by the caller and kept across steps:
    /// [`crate::simulation::Simulation`] keeps one), passed to every evaluation.
    ///
    /// # Errors
    /// [`CoreError::NoConvergence`] or [`CoreError::SingularMatrix`] from implicit schemes.
    fn step(
        &mut self,
        system: &dyn Block,
        t: f64,
        h: f64,
        x: &mut [f64],
        u: &[f64],
        scratch: &mut [f64],
        rows: Option<&mut [LedgerRow]>,
        ws: &mut Workspace,
    ) -> Result<(), CoreError>;

    /// The integrator's name, for reports.
    fn name(&self) -> &'static str;
}
