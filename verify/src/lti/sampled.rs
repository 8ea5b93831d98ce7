//! Sampled (discrete-time) linear laws: the discrete positive-real test and the
//! Colgate–Schenkel condition of a sampled spring–damper.
//!
//! # Math
//! A discrete law `x_{k+1} = A x_k + B u_k`, `y_k = C x_k + D u_k` behind a zero-order hold
//! exchanges `T y_kᵀu_k` over the interval `[t_k, t_{k+1})` when `u_k` is the mean flow over
//! that interval (the held effort `y_k` times the displacement `T u_k`). It is passive with a
//! quadratic storage iff its transfer matrix `G(z) = C(zI − A)⁻¹B + D` is **discrete positive
//! real**: analytic for `|z| > 1` and `G(e^{jθ}) + G(e^{jθ})* ⪰ 0` for all `θ` (Hitz &
//! Anderson, "Discrete positive-real functions and their application to system stability",
//! Proc. IEE 116, 1969; the discrete positive-real lemma, Haddad & Chellaboina, *Nonlinear
//! Dynamical Systems and Control*, 2008, thm. 5.16).
//!
//! The test maps the unit disc onto the left half-plane by the Cayley (bilinear) transform
//! `z = (1 + s)/(1 − s)`, which preserves positive-realness (Anderson & Vongpanitlerd 1973,
//! sec. 5.6): with `A + I` invertible,
//!
//! ```text
//! A_c = (A + I)⁻¹(A − I),   B_c = √2 (A + I)⁻¹B,   C_c = √2 C(A + I)⁻¹,   D_c = D − C(A + I)⁻¹B
//! ```
//!
//! gives `G_c(s) = G((1 + s)/(1 − s))`, and `G_c(jω) = G(e^{jθ})` with `θ = 2 atan ω`. The
//! continuous test ([`positive_real`], shifted Hamiltonian level sets) then decides; its
//! witness frequency is reported back as the angle `θ` \[rad/sample\].
//!
//! # The sampled spring–damper (Colgate & Schenkel)
//! A virtual wall `F_k = K x_k + B (x_k − x_{k−1})/T` sampled every `T` on a device with
//! physical damping `b` is passive iff `b > KT/2 + |B|` (Colgate & Schenkel, "Passivity of a
//! class of sampled-data systems: application to haptic interfaces", J. Robotic Systems 14,
//! 1997, eq. (20)). In the discrete port above (`u_k` the mean velocity over interval `k`, so
//! `x_k = Σ_{j<k} T u_j` and `(x_k − x_{k−1})/T = u_{k−1}`), the wall is
//! `G(z) = KT/(z − 1) + B/z`, and the physical damper dissipates `∫ b v² ≥ b T u_k²` over the
//! interval (Jensen), i.e. at least a direct feedthrough `b`. So
//! `G(z) = b + KT/(z − 1) + B/z` ([`sampled_spring_damper`]) has
//! `Re G(e^{jθ}) = b − KT/2 + B cos θ`, whose minimum `b − KT/2 − |B|` is the Colgate–Schenkel
//! margin ([`colgate_schenkel`]): the two tests agree, and the `KT/2` is the energy that
//! holding the spring creates (`½K(Tu)²` per interval against `b T u²` dissipated).

use core::fmt;

use faer::Mat;
use faer::prelude::Solve;

use super::{LinearSystem, PositiveRealOptions, PositiveRealReport, positive_real};
use crate::error::{VerifyError, check_len};
use crate::lti::LtiViolation;
use crate::verdict::Verdict;

/// The continuous system `G_c(s) = G((1 + s)/(1 − s))` of a discrete `(A, B, C, D)` (see the
/// [module docs](self)).
///
/// # Errors
/// [`VerifyError::Numerical`] when `A + I` is singular (a pole at `z = −1`, the Nyquist
/// frequency, where the transform is not defined).
pub fn cayley_to_continuous(sys: &LinearSystem) -> Result<LinearSystem, VerifyError> {
    let n = sys.states();
    if n == 0 {
        return Ok(sys.clone());
    }
    let mut api = sys.a.clone();
    for i in 0..n {
        api[(i, i)] += 1.0;
    }
    let lu = api.partial_piv_lu();
    let ident = Mat::<f64>::identity(n, n);
    let inv = lu.solve(&ident);
    // A singular A + I shows as a non-finite or huge inverse: check the residual.
    let check = &api * &inv - &ident;
    let mut residual = 0.0_f64;
    let mut finite = true;
    for j in 0..n {
        for i in 0..n {
            finite &= check[(i, j)].is_finite() && inv[(i, j)].is_finite();
            residual = residual.max(check[(i, j)].abs());
        }
    }
    if !finite || residual > 1e-8 {
        return Err(VerifyError::Numerical {
            what: "the Cayley transform: A + I is singular (a pole at z = -1)".into(),
        });
    }
    let mut amm = sys.a.clone();
    for i in 0..n {
        amm[(i, i)] -= 1.0;
    }
    let r2 = core::f64::consts::SQRT_2;
    let a = &inv * &amm;
    let b = (&inv * &sys.b) * faer::Scale(r2);
    let cinv = &sys.c * &inv;
    let d = &sys.d - &cinv * &sys.b;
    let c = cinv * faer::Scale(r2);
    LinearSystem::new(a, b, c, d)
}

/// The discrete positive-real test of a sampled law `(A_d, B_d, C_d, D_d)` (see the
/// [module docs](self)): the report of [`positive_real`] on the Cayley image, with
/// [`PositiveRealReport::worst_frequency`] as the angle `θ ∈ [0, π]` \[rad/sample\] (multiply
/// by `1/T` for rad/s) and an unstable mode reported as the discrete pole `z = re + j im`
/// (`|z| > 1`).
///
/// # Errors
/// As [`positive_real`] and [`cayley_to_continuous`].
///
/// # Example
/// ```
/// use faer::mat;
/// use phorce_verify::lti::{LinearSystem, PositiveRealOptions, discrete_positive_real};
/// // G(z) = 1 + 0.5/z: Re G(e^{jθ}) = 1 + 0.5 cos θ ≥ 0.5, at θ = π.
/// let g = LinearSystem::new(mat![[0.0]], mat![[1.0]], mat![[0.5]], mat![[1.0]]).unwrap();
/// let r = discrete_positive_real(&g, &PositiveRealOptions::default()).unwrap();
/// assert!(r.verdict.is_pass() && (r.index - 0.5).abs() < 1e-6, "{r}");
/// ```
pub fn discrete_positive_real(
    sys: &LinearSystem,
    opts: &PositiveRealOptions,
) -> Result<PositiveRealReport, VerifyError> {
    check_len(
        "outputs (a passivity test needs as many as inputs)",
        sys.inputs(),
        sys.outputs(),
    )?;
    let c = cayley_to_continuous(sys)?;
    let mut r = positive_real(&c, opts)?;
    r.worst_frequency = 2.0 * r.worst_frequency.atan();
    if let Some(LtiViolation::UnstableMode { re, im }) = &mut r.violation {
        // z = (1 + s)/(1 − s).
        let (sr, si) = (*re, *im);
        let den = (1.0 - sr) * (1.0 - sr) + si * si;
        let zr = ((1.0 + sr) * (1.0 - sr) - si * si) / den;
        let zi = 2.0 * si / den;
        (*re, *im) = (zr, zi);
    }
    if let Some(LtiViolation::NegativeHermitianPart { frequency, .. }) = &mut r.violation {
        *frequency = 2.0 * frequency.atan();
    }
    Ok(r)
}

/// The discrete realisation of a sampled spring–damper on a damped device,
/// `G(z) = b + KT/(z − 1) + B/z` (see the [module docs](self)): states `(x_k, u_{k−1})`,
/// input the mean velocity `u_k` over the interval, output the held force `F_k`.
///
/// # Errors
/// [`VerifyError::InvalidParameter`] for a non-finite gain or a non-positive period.
pub fn sampled_spring_damper(
    stiffness: f64,
    virtual_damping: f64,
    physical_damping: f64,
    period: f64,
) -> Result<LinearSystem, VerifyError> {
    check_wall(stiffness, virtual_damping, physical_damping, period)?;
    let a = faer::mat![[1.0, 0.0], [0.0, 0.0]];
    let b = faer::mat![[period], [1.0]];
    let c = faer::mat![[stiffness, virtual_damping]];
    let d = faer::mat![[physical_damping]];
    LinearSystem::new(a, b, c, d)
}

fn check_wall(k: f64, bv: f64, b: f64, t: f64) -> Result<(), VerifyError> {
    for (name, v) in [
        ("stiffness", k),
        ("virtual damping", bv),
        ("physical damping", b),
    ] {
        if !v.is_finite() {
            return Err(VerifyError::InvalidParameter {
                name: name.into(),
                requirement: "must be finite".into(),
                value: v,
            });
        }
    }
    if !(t.is_finite() && t > 0.0) {
        return Err(VerifyError::InvalidParameter {
            name: "period".into(),
            requirement: "must be finite and > 0".into(),
            value: t,
        });
    }
    Ok(())
}

/// The Colgate–Schenkel test of a sampled spring–damper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledWallReport {
    /// Pass when `b > KT/2 + |B|`.
    pub verdict: Verdict,
    /// `b − KT/2 − |B|` \[N·s/m\]: the physical damping to spare.
    pub margin: f64,
    /// `KT/2` \[N·s/m\]: the damping that the held spring's sampling takes away.
    pub sampling: f64,
}

impl fmt::Display for SampledWallReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "sampled spring-damper (Colgate-Schenkel b > KT/2 + |B|): {}; margin {:.6e} N·s/m, sampling takes KT/2 = {:.6e} N·s/m",
            self.verdict, self.margin, self.sampling
        )
    }
}

/// The Colgate–Schenkel condition `b > KT/2 + |B|` for a spring `K` and a backward-difference
/// damper `B` sampled every `T` on a device with physical damping `b` (see the
/// [module docs](self)).
///
/// # Errors
/// As [`sampled_spring_damper`].
pub fn colgate_schenkel(
    stiffness: f64,
    virtual_damping: f64,
    physical_damping: f64,
    period: f64,
) -> Result<SampledWallReport, VerifyError> {
    check_wall(stiffness, virtual_damping, physical_damping, period)?;
    let sampling = 0.5 * stiffness * period;
    let margin = physical_damping - sampling - virtual_damping.abs();
    Ok(SampledWallReport {
        verdict: if margin > 0.0 {
            Verdict::Pass
        } else {
            Verdict::Violation
        },
        margin,
        sampling,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `G(z)` of a discrete system at `z = e^{jθ}`, directly: `(zI − A)X = B` in real
    /// arithmetic (the same construction as [`LinearSystem::frequency_response`]).
    fn discrete_response(sys: &LinearSystem, theta: f64) -> (f64, f64) {
        // With σ = cos θ, ω = sin θ: (σ + jω)I − A.
        let (re, im) = sys.frequency_response(theta.cos(), theta.sin());
        (re[(0, 0)], im[(0, 0)])
    }

    #[test]
    fn the_cayley_image_has_the_discrete_response_on_the_circle() {
        let sys = sampled_spring_damper(300.0, 0.4, 1.0, 1e-3).unwrap();
        let c = cayley_to_continuous(&sys).unwrap();
        for &w in &[0.01, 0.3, 1.0, 4.0, 50.0] {
            let theta = 2.0 * f64::atan(w);
            let (gr, gi) = c.frequency_response(0.0, w);
            let (dr, di) = discrete_response(&sys, theta);
            // Closed form: b + KT/(e^{jθ} − 1) + B e^{−jθ}; Re = b − KT/2 + B cos θ.
            let closed = 1.0 - 0.5 * 300.0 * 1e-3 + 0.4 * theta.cos();
            assert!((gr[(0, 0)] - dr).abs() < 1e-12 * (1.0 + dr.abs()), "{w}");
            assert!((gi[(0, 0)] - di).abs() < 1e-12 * (1.0 + di.abs()), "{w}");
            assert!((dr - closed).abs() < 1e-12, "{dr} vs {closed}");
        }
    }

    #[test]
    fn a_pole_at_minus_one_is_refused() {
        let g = LinearSystem::new(
            faer::mat![[-1.0]],
            faer::mat![[1.0]],
            faer::mat![[1.0]],
            faer::mat![[1.0]],
        )
        .unwrap();
        assert!(matches!(
            cayley_to_continuous(&g),
            Err(VerifyError::Numerical { .. })
        ));
        assert!(colgate_schenkel(1.0, 0.0, 1.0, 0.0).is_err());
        assert!(sampled_spring_damper(f64::NAN, 0.0, 1.0, 1e-3).is_err());
    }
}
