//! The implicit midpoint rule: the energy-consistent integrator for port-Hamiltonian blocks.

use crate::block::{Block, Workspace};
use crate::error::CoreError;
use crate::ledger::LedgerRow;

use super::Integrator;
use super::lu::{lu_in_place, lu_solve};

/// The implicit midpoint rule, solved by Newton's method.
///
/// # Math
/// `x⁺ = x + h f(t + h/2, x̄, u)` with `x̄ = (x + x⁺)/2`. For a port-Hamiltonian block with
/// quadratic storage `H`, `∇H(x̄)` is the discrete gradient of `H` over the step
/// (`H(x⁺) − H(x) = ∇H(x̄)ᵀ(x⁺ − x)` exactly), so
///
/// ```text
/// H(x⁺) − H(x) = h [ y(x̄)ᵀu − d(x̄, u) ]
/// ```
///
/// holds to round-off: the discrete energy balance of the continuous one (Kotyczka &
/// Lefèvre, "Discrete-time port-Hamiltonian systems: a definition based on symplectic
/// integration", *Systems & Control Letters* 133, 2019, §4). Energies are booked at `x̄`
/// with weight `h`, so the ledger closes to round-off too. For non-quadratic storage the
/// balance holds to `O(h³)` per step.
///
/// The nonlinear equation is solved by a Newton iteration with a finite-difference
/// Jacobian formed once per step, until the update is below a few ulps of the state.
///
/// # Errors
/// [`CoreError::NoConvergence`] when the iteration does not converge in `max_iterations`,
/// [`CoreError::SingularMatrix`] when the Newton matrix is singular.
#[derive(Clone, Debug)]
pub struct ImplicitMidpoint {
    /// The largest number of Newton iterations per step.
    pub max_iterations: usize,
    x0: Vec<f64>,
    mid: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    res: Vec<f64>,
    work: Vec<f64>,
    jac: Vec<f64>,
    perm: Vec<usize>,
}

impl Default for ImplicitMidpoint {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            x0: Vec::new(),
            mid: Vec::new(),
            f0: Vec::new(),
            f1: Vec::new(),
            res: Vec::new(),
            work: Vec::new(),
            jac: Vec::new(),
            perm: Vec::new(),
        }
    }
}

impl Integrator for ImplicitMidpoint {
    fn prepare(&mut self, system: &dyn Block) {
        let n = system.state_dim();
        for v in [
            &mut self.x0,
            &mut self.mid,
            &mut self.f0,
            &mut self.f1,
            &mut self.res,
            &mut self.work,
        ] {
            *v = vec![0.0; n];
        }
        self.jac = vec![0.0; n * n];
        self.perm = vec![0; n];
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
        let n = x.len();
        let tm = t + 0.5 * h;
        self.x0.copy_from_slice(x);
        // Predictor: explicit Euler.
        system.derivative_in(t, &self.x0, u, &mut self.f0, scratch, ws);
        for i in 0..n {
            x[i] = self.x0[i] + h * self.f0[i];
        }
        // Newton matrix I − h/2 ∂f/∂x at the predicted midpoint, by forward differences.
        for i in 0..n {
            self.mid[i] = 0.5 * (self.x0[i] + x[i]);
        }
        system.derivative_in(tm, &self.mid, u, &mut self.f0, scratch, ws);
        for j in 0..n {
            let xj = self.mid[j];
            let dj = f64::EPSILON.sqrt() * xj.abs().max(1.0);
            self.mid[j] = xj + dj;
            system.derivative_in(tm, &self.mid, u, &mut self.f1, scratch, ws);
            self.mid[j] = xj;
            for i in 0..n {
                let d = (self.f1[i] - self.f0[i]) / dj;
                self.jac[j * n + i] = if i == j { 1.0 } else { 0.0 } - 0.5 * h * d;
            }
        }
        if let Err(pivot) = lu_in_place(&mut self.jac, n, &mut self.perm) {
            return Err(CoreError::SingularMatrix {
                integrator: "implicit-midpoint",
                time: t,
                pivot,
            });
        }
        let mut last = f64::INFINITY;
        let mut converged = false;
        for _ in 0..self.max_iterations {
            for i in 0..n {
                self.mid[i] = 0.5 * (self.x0[i] + x[i]);
            }
            system.derivative_in(tm, &self.mid, u, &mut self.f0, scratch, ws);
            for i in 0..n {
                self.res[i] = -(x[i] - self.x0[i] - h * self.f0[i]);
            }
            lu_solve(&self.jac, n, &self.perm, &mut self.res, &mut self.work);
            let (mut step, mut size) = (0.0f64, 0.0f64);
            for i in 0..n {
                x[i] += self.res[i];
                step = step.max(self.res[i].abs());
                size = size.max(x[i].abs());
            }
            if !step.is_finite() {
                last = step;
                break;
            }
            // Converged at a few ulps of the state, or stagnating at round-off level.
            let ulps = f64::EPSILON * size.max(f64::MIN_POSITIVE);
            if step <= 4.0 * ulps || (step <= 1e4 * ulps && step >= last) {
                converged = true;
                break;
            }
            last = step;
        }
        if !converged {
            x.copy_from_slice(&self.x0);
            return Err(CoreError::NoConvergence {
                time: t,
                iterations: self.max_iterations,
                residual: last,
            });
        }
        if let Some(r) = rows {
            for i in 0..n {
                self.mid[i] = 0.5 * (self.x0[i] + x[i]);
            }
            system.observe_in(tm, &self.mid, u, h, scratch, r, 0, ws);
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        "implicit-midpoint"
    }
}
