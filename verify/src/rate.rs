//! The storage rate `Ḣ = ∇H(x)·ẋ` of a block that exposes only its storage `H(x)`.
//!
//! # Math
//! Along the unit direction `v̂ = ẋ/‖ẋ‖`, `ψ(τ) = H(x + τ v̂)` gives `Ḣ = ‖ẋ‖ ψ'(0)`. The
//! fourth-order central difference
//!
//! ```text
//! D(h) = [ψ(−2h) − 8ψ(−h) + 8ψ(h) − ψ(2h)] / 12h = ψ'(0) − h⁴ψ⁽⁵⁾/30 + O(h⁶)
//! ```
//!
//! (Fornberg, "Generation of finite difference formulas on arbitrarily spaced grids", Math.
//! Comp. 51, 1988, table 1) is evaluated at `h` and `2h`. Their difference measures the
//! truncation error, `D(2h) − D(h) ≈ 15·h⁴ψ⁽⁵⁾/30`, so the Richardson value
//! `(16 D(h) − D(2h))/15` (sixth order) is returned with the error bound
//!
//! ```text
//! e = |D(h) − D(2h)|/15 + 2·δ/h,    δ = STORAGE_ULPS · ε · max |ψ(τᵢ)|,
//! ```
//!
//! whose first term bounds the truncation error of `D(h)` (hence, asymptotically, of the
//! extrapolated value), and whose second term bounds the round-off: the weights of the
//! extrapolated formula sum in absolute value to `(16·1.5 + 0.75)/15 /h = 1.65/h < 2/h`, and
//! each storage value is assumed exact to `δ` — [`STORAGE_ULPS`] units in the last place of
//! the largest storage value seen (a storage evaluated by a few dozen floating-point
//! operations without catastrophic cancellation; a storage with cancellation needs a larger
//! absolute tolerance in the audit). Both terms are multiplied by `‖ẋ‖`.
//!
//! The step is `h = ε^{1/5} · max(‖x‖₂, 1)` (`ε^{1/5} ≈ 7.4e-4`): it balances `h⁴` against
//! `ε/h` for a storage whose derivatives are of the size of the storage on the scale of the
//! state, and it is scaled to `‖x‖` so that large states are not differenced below their own
//! resolution. A quadratic storage has `ψ⁽⁵⁾ = 0`, so only the round-off term remains.
//!
//! # Assumptions
//! `H` must be defined and smooth on the segment `x ± 4h v̂`. Near a kink (a one-sided
//! contact spring) the error estimate grows and the audit becomes conservative (it passes more
//! cases); audit such blocks with an exact gradient instead.

use phorce_core::block::Block;

/// The assumed accuracy of a storage evaluation, in units in the last place of its magnitude.
pub const STORAGE_ULPS: f64 = 64.0;

/// A rate with its error bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rate {
    /// The estimated value \[W\].
    pub value: f64,
    /// A bound on its numerical error \[W\].
    pub error: f64,
}

/// The directional derivative `∇H(x)·dx` of `block`'s storage by finite differences (see the
/// [module docs](self)); `work` must hold at least `x.len()` values.
///
/// # Panics
/// If `dx` or `work` is shorter than `x`.
///
/// # Allocation
/// None.
pub fn storage_rate(block: &dyn Block, x: &[f64], dx: &[f64], work: &mut [f64]) -> Rate {
    let n = x.len();
    let speed = dx[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
    if speed == 0.0 || !speed.is_finite() {
        let value = if speed == 0.0 { 0.0 } else { f64::NAN };
        return Rate { value, error: 0.0 };
    }
    let xnorm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let h = f64::EPSILON.powf(0.2) * xnorm.max(1.0);
    let work = &mut work[..n];
    let mut psi = |tau: f64| {
        for i in 0..n {
            work[i] = x[i] + tau * (dx[i] / speed);
        }
        block.storage(work)
    };
    let (m1, p1) = (psi(-h), psi(h));
    let (m2, p2) = (psi(-2.0 * h), psi(2.0 * h));
    let (m4, p4) = (psi(-4.0 * h), psi(4.0 * h));
    let d1 = (m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * h);
    let d2 = (m4 - 8.0 * m2 + 8.0 * p2 - p4) / (24.0 * h);
    let value = (16.0 * d1 - d2) / 15.0;
    let biggest = [m1, p1, m2, p2, m4, p4]
        .iter()
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    let delta = STORAGE_ULPS * f64::EPSILON * biggest;
    let error = (d1 - d2).abs() / 15.0 + 2.0 * delta / h;
    Rate {
        value: speed * value,
        error: speed * error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use phorce_core::primitives::{Mass, Spring};

    #[test]
    fn quadratic_storage_is_differenced_to_round_off() {
        let k = Spring::scalar(40.0);
        let mut w = [0.0];
        // H = 20 q², Ḣ = 40 q q̇ = 40 · 0.3 · (−2) = −24.
        let r = storage_rate(&k, &[0.3], &[-2.0], &mut w);
        assert!((r.value + 24.0).abs() <= r.error.max(1e-12), "{r:?}");
        assert!(r.error < 1e-9, "{r:?}");
    }

    #[test]
    fn error_bound_covers_a_non_polynomial_storage() {
        // A pendulum-like storage H = 1 − cos q₀ + q₁²/2.
        struct Pend;
        impl Block for Pend {
            fn ports(&self) -> &[phorce_core::port::PortSpec] {
                &[]
            }
            fn state_dim(&self) -> usize {
                2
            }
            fn storage(&self, x: &[f64]) -> f64 {
                1.0 - x[0].cos() + 0.5 * x[1] * x[1]
            }
            fn output(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64], _: &mut [f64]) {}
            fn derivative(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64], _: &mut [f64]) {}
            fn dissipation(&self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) -> f64 {
                0.0
            }
        }
        let mut w = [0.0; 2];
        for &(q, p, dq, dp) in &[(0.7, -1.2, 3.0, 0.5), (2.5, 10.0, -1e-3, 4.0)] {
            let r = storage_rate(&Pend, &[q, p], &[dq, dp], &mut w);
            let exact = q.sin() * dq + p * dp;
            assert!((r.value - exact).abs() <= r.error, "{r:?} vs {exact}");
            assert!(r.error < 1e-8 * (1.0 + exact.abs()), "{r:?}");
        }
    }

    #[test]
    fn zero_rate_is_exact() {
        let m = Mass::scalar(2.0);
        let r = storage_rate(&m, &[1.0], &[0.0], &mut [0.0]);
        assert_eq!(
            r,
            Rate {
                value: 0.0,
                error: 0.0
            }
        );
    }
}
