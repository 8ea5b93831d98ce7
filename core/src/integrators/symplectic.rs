//! Semi-implicit (symplectic) Euler.

use crate::block::{Block, StateKind, Workspace};
use crate::error::CoreError;
use crate::ledger::LedgerRow;

use super::Integrator;

/// Semi-implicit Euler (Hairer, Lubich & Wanner, *Geometric Numerical Integration*, 2006,
/// §I.1.2, eq. (1.9)): momenta first, then displacements with the new momenta.
///
/// # Math
/// With the state split by [`Block::state_kinds`] into momenta `p` and displacements `q`:
/// `p⁺ = p + h f_p(q, p)`, `q⁺ = q + h f_q(q, p⁺)`. For a separable mechanical system this is
/// symplectic: the energy error stays bounded (`O(h)`) and does not drift. Energies are booked
/// at the start of the step with weight `h` (first order, like the method).
#[derive(Clone, Debug, Default)]
pub struct SemiImplicitEuler {
    kinds: Vec<StateKind>,
    dx: Vec<f64>,
}

impl Integrator for SemiImplicitEuler {
    fn prepare(&mut self, system: &dyn Block) {
        let n = system.state_dim();
        self.kinds = vec![StateKind::Momentum; n];
        system.state_kinds(&mut self.kinds);
        self.dx = vec![0.0; n];
    }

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
    ) -> Result<(), CoreError> {
        if let Some(r) = rows {
            system.observe_in(t, x, u, h, scratch, r, 0, ws);
        }
        system.derivative_in(t, x, u, &mut self.dx, scratch, ws);
        for i in 0..x.len() {
            if self.kinds[i] == StateKind::Momentum {
                x[i] += h * self.dx[i];
            }
        }
        system.derivative_in(t, x, u, &mut self.dx, scratch, ws);
        for i in 0..x.len() {
            if self.kinds[i] == StateKind::Displacement {
                x[i] += h * self.dx[i];
            }
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        "semi-implicit-euler"
    }
}
