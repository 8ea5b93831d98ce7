//! The storage rate `Ḣ = ∇H(x)·ẋ` of a block that exposes only its storage `H(x)`.
//!
//! # Math
//! Along the direction of motion, `ψ(τ) = H(x + τ ẋ)` gives `Ḣ = ψ'(0)`. The fourth-order
//! central difference
//!
//! ```text
//! D(h) = [ψ(−2h) − 8ψ(−h) + 8ψ(h) − ψ(2h)] / 12h = ψ'(0) − h⁴ψ⁽⁵⁾/30 + O(h⁶)
//! ```
//!
//! (Fornberg, "Generation of finite difference formulas on arbitrarily spaced grids", Math.
//! Comp. 51, 1988, table 1) is evaluated at `h`, `2h` and — unless the first two agree to
//! round-off (six storage evaluations then, eight otherwise) — `4h`. For a storage that is smooth
//! on the stencil, `D(h) − ψ'(0) ≈ c h⁴`, so `e₁ = |D(h) − D(2h)| ≈ 15|c|h⁴` and
//! `e₂ = |D(2h) − D(4h)| ≈ 16 e₁`; the Richardson value `(16 D(h) − D(2h))/15` (sixth order)
//! is returned with the error bound
//!
//! ```text
//! e = e₁/15 + 2·δ/h,    δ = STORAGE_ULPS · ε · max |ψ(τᵢ)|,
//! ```
//!
//! whose first term bounds the truncation error of `D(h)` (hence, asymptotically, of the
//! extrapolated value), and whose second term bounds the round-off: the weights of the
//! extrapolated formula sum in absolute value to `(16·1.5 + 0.75)/15 /h = 1.65/h < 2/h`, and
//! each storage value is assumed exact to `δ` — [`STORAGE_ULPS`] units in the last place of
//! the largest storage value seen (a storage evaluated by a few dozen floating-point
//! operations without catastrophic cancellation; a storage with cancellation needs a larger
//! absolute tolerance in the audit).
//!
//! # Kinks
//! At a kink of the storage inside the stencil (a one-sided contact spring: `ψ''` jumps) the
//! differences leave their smooth regime and `e₁/15` is no bound (with a contact surface
//! between the stencil's points it can be hundreds of times too small). The smooth regime is recognised by
//! `12 e₁ ≤ e₂ ≤ 21 e₁` (order 4 within ±20 %; corrections are `O(h²) ≈ 10⁻⁶` relative) or
//! by differences at round-off (`e₁ ≤ 4δ/h`). Otherwise [`Rate::kink`] is set and the
//! unextrapolated `D(h)` is returned with a bound that holds for any `C¹` storage with
//! bounded `ψ''`: since the formula is exact on linear functions, `ψ(τ) = ψ(0) + ψ'(0)τ +
//! R(τ)` with `|R(τ)| ≤ Mτ²/2` gives `|D(h) − ψ'(0)| ≤ (4Mh² + 8Mh²)/(12h) = Mh`,
//! `M = sup |ψ''|` on `[−2h, 2h]`. `M` is estimated by the largest second divided difference
//! of the samples in `[−4h, 4h]` (each equals `ψ''` somewhere in its span, so the estimate
//! can fall short of the supremum: it is taken three times), and the bound is
//! `3M̂h + e₁ + 2δ/h`. That bound is honest but wide (of the size of the rate itself near a
//! contact), so an audit does not count a kinked case as a pass: it counts it as unjudged
//! unless it fails beyond the bound. A storage not even `C¹` (a kink of `H`) gets a
//! meaningless `M̂ ~ 1/h`, so a wide bound, so the same.
//!
//! # Step: per component
//! The step on component `i` is `h|ẋᵢ|`; it is chosen so that no component moves by more
//! than `ε^{1/5}` of its own scale `sᵢ = max(|xᵢ|, 1)`:
//!
//! ```text
//! h = ε^{1/5} / maxᵢ(|ẋᵢ|/sᵢ)       (ε^{1/5} ≈ 7.4e-4),
//! ```
//!
//! which balances `h⁴` against `ε/h` for a storage whose derivatives are of the size of the
//! storage on the scale of each component. A component far from the origin (a set-point at
//! 1 km, a tank level of 10⁶ J) sets only its own step, not those of the others, and a
//! component that does not move sets none. A quadratic storage has `ψ⁽⁵⁾ = 0`, so only the
//! round-off term remains.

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
    /// True when the differences are not in their smooth regime (a kink of the storage near
    /// `x`): [`error`](Self::error) is then the conservative kink bound (see the
    /// [module docs](self)), and an audit judges the case only if it fails beyond it.
    pub kink: bool,
}

/// The directional derivative `∇H(x)·dx` of `block`'s storage by finite differences (see the
/// [module docs](self)); `work` must hold at least `x.len()` values.
///
/// # Panics
/// If `dx` or `work` is shorter than `x`.
///
/// # Allocation
/// None for a block that needs no workspace ([`Block::workspace`]); one that does evaluates
/// its plain [`Block::storage`] in a temporary workspace (see its docs): for such a block,
/// call [`storage_rate_of`] with its [`Block::storage_in`] and a workspace created once.
pub fn storage_rate(block: &dyn Block, x: &[f64], dx: &[f64], work: &mut [f64]) -> Rate {
    storage_rate_of(&|v: &[f64]| block.storage(v), x, dx, work)
}

/// [`storage_rate`] of any storage function `h`.
///
/// # Panics
/// If `dx` or `work` is shorter than `x`.
pub fn storage_rate_of(h: &dyn Fn(&[f64]) -> f64, x: &[f64], dx: &[f64], work: &mut [f64]) -> Rate {
    let n = x.len();
    let dx = &dx[..n];
    let mut reach = 0.0_f64;
    let mut finite = true;
    for (xi, vi) in x.iter().zip(dx) {
        finite &= vi.is_finite() && xi.is_finite();
        reach = reach.max(vi.abs() / xi.abs().max(1.0));
    }
    if !finite {
        return Rate {
            value: f64::NAN,
            error: 0.0,
            kink: false,
        };
    }
    if reach == 0.0 {
        return Rate {
            value: 0.0,
            error: 0.0,
            kink: false,
        };
    }
    let step = f64::EPSILON.powf(0.2) / reach;
    let work = &mut work[..n];
    let mut psi = |tau: f64| {
        for i in 0..n {
            work[i] = x[i] + tau * dx[i];
        }
        h(work)
    };
    let (m1, p1) = (psi(-step), psi(step));
    let (m2, p2) = (psi(-2.0 * step), psi(2.0 * step));
    let (m4, p4) = (psi(-4.0 * step), psi(4.0 * step));
    let d1 = (m2 - 8.0 * m1 + 8.0 * p1 - p2) / (12.0 * step);
    let d2 = (m4 - 8.0 * m2 + 8.0 * p2 - p4) / (24.0 * step);
    let biggest = [m1, p1, m2, p2, m4, p4]
        .iter()
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    let round_off = 2.0 * STORAGE_ULPS * f64::EPSILON * biggest / step;
    let e1 = (d1 - d2).abs();
    let smooth = |e1: f64, round_off: f64| Rate {
        value: (16.0 * d1 - d2) / 15.0,
        error: e1 / 15.0 + round_off,
        kink: false,
    };
    if e1 <= 2.0 * round_off {
        // At round-off: the third level is not needed (six evaluations).
        return smooth(e1, round_off);
    }
    let (m8, p8) = (psi(-8.0 * step), psi(8.0 * step));
    let d4 = (m8 - 8.0 * m4 + 8.0 * p4 - p8) / (48.0 * step);
    let round_off =
        round_off.max(2.0 * STORAGE_ULPS * f64::EPSILON * m8.abs().max(p8.abs()) / step);
    let e2 = (d2 - d4).abs();
    if 12.0 * e1 <= e2 && e2 <= 21.0 * e1 {
        return smooth(e1, round_off);
    }
    // Not the smooth regime: |D(h) − ψ'(0)| ≤ M h with M = sup |ψ''| on [−2h, 2h], estimated
    // by second divided differences of the samples within [−4h, 4h] (times 3).
    let pts = [
        (-4.0, m4),
        (-2.0, m2),
        (-1.0, m1),
        (1.0, p1),
        (2.0, p2),
        (4.0, p4),
    ];
    let mut curvature = 0.0_f64;
    for w in pts.windows(3) {
        let ((a, fa), (b, fb), (c, fc)) = (w[0], w[1], w[2]);
        let dd = ((fc - fb) / (c - b) - (fb - fa) / (b - a)) / (c - a);
        curvature = curvature.max(2.0 * dd.abs() / (step * step));
    }
    Rate {
        value: d1,
        error: 3.0 * curvature * step + e1 + round_off,
        kink: true,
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

    /// `H = 1 − cos q₀ + ½q₁²`: a pendulum angle and a large second component.
    fn pendulum(x: &[f64]) -> f64 {
        1.0 - x[0].cos() + 0.5 * x[1] * x[1]
    }

    #[test]
    fn a_large_component_does_not_ruin_the_others() {
        // q₁ = 1e6 (a set-point far away): the angle's step stays at its own scale. With a
        // step of ε^{1/5}‖x‖ = 740 rad on the angle the difference would be meaningless.
        let mut w = [0.0; 2];
        for &(q1, dq1) in &[(1e6, 0.0), (1e6, 1e-3), (-3e4, 2.0)] {
            let (q0, dq0) = (0.7, 3.0);
            let r = storage_rate_of(&pendulum, &[q0, q1], &[dq0, dq1], &mut w);
            let exact = q0.sin() * dq0 + q1 * dq1;
            assert!(!r.kink, "{r:?}");
            assert!((r.value - exact).abs() <= r.error, "{r:?} vs {exact}");
            // Round-off of a storage of size ½q₁² over a step of the angle's scale:
            // 2·64ε·½q₁²/h with h = 7.4e-4/3 when the angle moves fastest.
            let floor = 2.0 * STORAGE_ULPS * f64::EPSILON * 0.5 * q1 * q1 * (3.0 / 7.4e-4);
            assert!(
                r.error <= 1e-9 * (1.0 + exact.abs()) + 1.01 * floor,
                "{r:?}"
            );
        }
        // The stationary large component alone: exactly a zero contribution, the angle's
        // rate to 1e-9 when the large component is not in the storage's round-off.
        let r = storage_rate_of(
            &|x: &[f64]| 1.0 - x[0].cos() + 1e-3 * x[1],
            &[0.7, 1e9],
            &[3.0, 0.0],
            &mut w,
        );
        // The round-off of a storage of 1e6 J over the angle's step 7.4e-4/3:
        // 2·64ε·1e6·3/7.4e-4 = 1.15e-4.
        assert!(
            (r.value - 0.7f64.sin() * 3.0).abs() <= r.error && r.error < 1.2e-4,
            "{r:?}"
        );
    }

    #[test]
    fn at_a_kink_the_wide_bound_holds() {
        // A one-sided contact spring H = ½k max(q, 0)² is C¹ with a jump of k in H'' at 0;
        // H' = k max(q, 0). Positions from inside the stencil (|q| < 8h|q̇|) to outside it.
        let k = 250.0;
        let contact = |x: &[f64]| 0.5 * k * x[0].max(0.0).powi(2);
        let mut w = [0.0];
        let (mut judged, mut refused) = (0, 0);
        for i in -40..=40 {
            let q = i as f64 * 1e-4;
            let dq = 0.8;
            let r = storage_rate_of(&contact, &[q], &[dq], &mut w);
            let exact = k * q.max(0.0) * dq;
            if r.kink {
                refused += 1;
                // The kink bound is a bound, too.
                assert!(
                    (r.value - exact).abs() <= r.error,
                    "q = {q}: {r:?} vs {exact}"
                );
            } else {
                judged += 1;
                assert!(
                    (r.value - exact).abs() <= r.error,
                    "q = {q}: {r:?} vs {exact}"
                );
            }
        }
        // The stencil reaches ±4h|q̇| = ±3e-3: outside it every case is smooth.
        assert!(
            judged >= 20 && refused >= 10,
            "{judged} judged, {refused} kinked"
        );
        // A kink of H itself (|q|): flagged, and the (wide) bound still holds.
        let r = storage_rate_of(&|x: &[f64]| x[0].abs(), &[1e-5], &[1.0], &mut w);
        assert!(r.kink && (r.value - 1.0).abs() <= r.error, "{r:?}");
    }

    #[test]
    fn zero_rate_is_exact() {
        let m = Mass::scalar(2.0);
        let r = storage_rate(&m, &[1.0], &[0.0], &mut [0.0]);
        assert_eq!(
            r,
            Rate {
                value: 0.0,
                error: 0.0,
                kink: false
            }
        );
    }
}
