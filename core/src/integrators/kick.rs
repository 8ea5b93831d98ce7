//! The explicit method of [`super::Imex`]'s kick.

/// The explicit Runge–Kutta method by which [`super::Imex`] integrates the remainder `f_B`
/// of the split field over the step (the kick `B(h)`, at frozen positions).
///
/// Strang splitting is second order when each part is integrated to at least second order
/// (Hairer, Lubich & Wanner, *Geometric Numerical Integration*, 2006, sec. II.5, and
/// sec. III.5 for the order via the BCH formula), so a second-order kick keeps the step's
/// order; a higher-order kick only makes the error of `B` alone smaller, while the
/// splitting's own error stays `O(h³)` per step. Both methods here use only the last
/// stage's slope at each stage (`Y_s = Y₀ + c_s h k_{s−1}`), which is what
/// [`Kick::tableau`] describes.
///
/// | kick | stages (field evaluations) | order | real stability edge | imaginary edge |
/// |---|---|---|---|---|
/// | [`Kick::Heun`] (default) | 2 | 2 | `hλ = −2` | none (`|R(iy)|² = 1 + y⁴/4`) |
/// | [`Kick::Rk4`] | 4 | 4 | `hλ ≈ −2.785` | `|hλ| ≤ 2√2` |
///
/// On the paper's simulation at 1 ms (`tests/imex.rs`, against RK4 at 50 µs) the two kicks
/// give the same accuracy (1.84 and 1.85 µm, 1.01 and 1.02 mN): the splitting's error
/// dominates, and Heun's kick costs half the evaluations. Where the kick integrates a fast
/// velocity-dependent force (a stiff damped contact, `ch` of order 0.1 or more) Heun's
/// `R(z)` departs from `e^z` as `z³/6` and RK4's is the better kick (the scenario runner
/// chooses so: `phorce::runner::stability::imex_kick`).
///
/// # Example
/// ```
/// use phorce_core::integrators::{Imex, Kick};
/// assert_eq!(Imex::default().kick(), Kick::Heun);
/// assert_eq!(Kick::Rk4.stages(), 4);
/// // On ẇ = λw + g: w ← R(z) w + h φ(z) g, z = hλ.
/// let (r, phi) = Kick::Heun.amplification(-1.0);
/// assert_eq!((r, phi), (0.5, 0.5));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Kick {
    /// Heun's method, the explicit trapezoidal rule (Hairer, Nørsett & Wanner, *Solving ODEs
    /// I*, sec. II.1): `k₁ = f(Y₀)`, `k₂ = f(Y₀ + h k₁)`, `Y = Y₀ + (h/2)(k₁ + k₂)`.
    #[default]
    Heun,
    /// The classical fourth-order Runge–Kutta method (Kutta 1901; Hairer, Nørsett & Wanner,
    /// sec. II.1).
    Rk4,
}

/// Heun's nodes and weights.
const HEUN: ([f64; 2], [f64; 2]) = ([0.0, 1.0], [0.5, 0.5]);

/// RK4's nodes and weights.
const RK4: ([f64; 4], [f64; 4]) = (
    [0.0, 0.5, 0.5, 1.0],
    [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
);

impl Kick {
    /// The nodes `c` and weights `b` of the method, whose stage `s` is at
    /// `Y₀ + c_s h k_{s−1}` (`k₋₁ = 0`) and time `t + c_s h`, and whose step is
    /// `Y₀ + h Σ_s b_s k_s`.
    pub fn tableau(self) -> (&'static [f64], &'static [f64]) {
        match self {
            Self::Heun => (&HEUN.0, &HEUN.1),
            Self::Rk4 => (&RK4.0, &RK4.1),
        }
    }

    /// The method's name in reports (`heun`, `rk4`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Heun => "heun",
            Self::Rk4 => "rk4",
        }
    }

    /// The number of stages: the field evaluations of one kick.
    pub fn stages(self) -> usize {
        self.tableau().0.len()
    }

    /// On the scalar `ẇ = λw + g` (`g` constant), one kick of size `h` is
    /// `w ← R(z) w + h φ(z) g` with `z = hλ`: returns `(R(z), φ(z))`, the stability function
    /// and the weight on a constant forcing (Heun: `R = 1 + z + z²/2`, `φ = 1 + z/2`; RK4:
    /// `R = 1 + z + z²/2 + z³/6 + z⁴/24`, `φ = 1 + z/2 + z²/6 + z³/24`), from the tableau.
    pub fn amplification(self, z: f64) -> (f64, f64) {
        // Stage s: Y_s = w + c_s h k_{s−1}, k_s = λY_s + g; track Y and k as affine in
        // (w, h g): Y = a w + b h g, h k = z Y + h g.
        let (c, b) = self.tableau();
        let (mut r, mut phi) = (1.0, 0.0);
        let (mut hk_w, mut hk_g) = (0.0, 0.0);
        for (cs, bs) in c.iter().zip(b) {
            let (y_w, y_g) = (1.0 + cs * hk_w, cs * hk_g);
            hk_w = z * y_w;
            hk_g = z * y_g + 1.0;
            r += bs * hk_w;
            phi += bs * hk_g;
        }
        (r, phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stability functions and forcing weights from the tableaus against their closed
    /// forms (Taylor polynomials of `e^z` and of `(e^z − 1)/z`).
    #[test]
    fn the_amplification_is_the_closed_form_of_each_method() {
        for z in [-3.0, -2.0, -1.0, -0.25, 0.0, 0.5] {
            let (r, phi) = Kick::Heun.amplification(z);
            assert!((r - (1.0 + z + z * z / 2.0)).abs() < 1e-15, "z = {z}");
            assert!((phi - (1.0 + z / 2.0)).abs() < 1e-15, "z = {z}");
            let (r, phi) = Kick::Rk4.amplification(z);
            let r4 = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
            let phi4 = 1.0 + z / 2.0 + z * z / 6.0 + z.powi(3) / 24.0;
            assert!((r - r4).abs() < 1e-14, "z = {z}: {r} vs {r4}");
            assert!((phi - phi4).abs() < 1e-14, "z = {z}: {phi} vs {phi4}");
        }
        assert_eq!(Kick::Heun.stages(), 2);
        assert_eq!(Kick::Rk4.stages(), 4);
        assert_eq!((Kick::Heun.name(), Kick::Rk4.name()), ("heun", "rk4"));
        for kick in [Kick::Heun, Kick::Rk4] {
            let (c, b) = kick.tableau();
            assert_eq!(c.len(), b.len());
            assert!(
                (b.iter().sum::<f64>() - 1.0).abs() < 1e-15,
                "{kick:?}: consistent"
            );
        }
    }
}
