//! The classical fourth-order Runge–Kutta method.

use crate::block::{Block, Workspace};
use crate::error::CoreError;
use crate::ledger::LedgerRow;

use super::Integrator;

/// The classical Runge–Kutta method of order 4 (Hairer, Nørsett & Wanner, *Solving Ordinary
/// Differential Equations I*, 1993, §II.1, Table 1.2).
///
/// # Math
/// `k₁ = f(t, x)`, `k₂ = f(t + h/2, x + h/2 k₁)`, `k₃ = f(t + h/2, x + h/2 k₂)`,
/// `k₄ = f(t + h, x + h k₃)`, `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`. Energies are booked at
/// the four stages with the weights `h/6, h/3, h/3, h/6`. On an undamped oscillator the energy
/// drifts by `≈ (ωh)⁶/72` per step (the stability function `|R(iωh)|²`), i.e. at order 4
/// per unit time.
#[derive(Clone, Debug, Default)]
pub struct Rk4 {
    k: [Vec<f64>; 4],
    stage: Vec<f64>,
}

impl Integrator for Rk4 {
    fn prepare(&mut self, system: &dyn Block) {
        let n = system.state_dim();
        for k in &mut self.k {
            *k = vec![0.0; n];
        }
        self.stage = vec![0.0; n];
    }

    fn step(
        &mut self,
        system: &dyn Block,
        t: f64,
        h: f64,
        x: &mut [f64],
        u: &[f64],
        scratch: &mut [f64],
        mut rows: Option<&mut [LedgerRow]>,
        ws: &mut Workspace,
    ) -> Result<(), CoreError> {
        const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        const W: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];
        let Self { k, stage } = self;
        for s in 0..4 {
            if s == 0 {
                stage.copy_from_slice(x);
            } else {
                let kp = &k[s - 1];
                for i in 0..x.len() {
                    stage[i] = x[i] + C[s] * h * kp[i];
                }
            }
            let ts = t + C[s] * h;
            match rows.as_deref_mut() {
                Some(r) => {
                    system.derivative_observed_in(
                        ts,
                        stage,
                        u,
                        &mut k[s],
                        W[s] * h,
                        scratch,
                        r,
                        0,
                        ws,
                    );
                }
                None => system.derivative_in(ts, stage, u, &mut k[s], scratch, ws),
            }
        }
        for i in 0..x.len() {
            x[i] += h * (W[0] * k[0][i] + W[1] * k[1][i] + W[2] * k[2][i] + W[3] * k[3][i]);
        }
        Ok(())
    }

    fn name(&self) -> &'static str {
        "rk4"
    }
}
