//! The contact-loss shaping function `ρ` of eqs. (21)-(23), smooth (no switching).
//!
//! # Reading of eqs. (21)-(22) and of ψ
//!
//! Sec. III-F calls ψ "a shifted variable w.r.t. ‖Δp‖" and interpolates
//! `½[1 + cos(π (ψ − ‖Δp‖)/d_max)]` over `ψ ∈ [‖Δp‖, ‖Δp‖ + d_max]`, so what matters is the
//! shift `s = ψ − ‖Δp‖ ∈ [0, d_max]`: ρ is 1 at `s = 0` and 0 at `s = d_max`. Fig. 6 and
//! Fig. 10 say what `s` measures: after an unexpected contact loss the force part keeps
//! pushing the end effector towards, and then past, the impedance set-point, and the force part
//! must fade out within `d_max` beyond it. We therefore read `s` as **how far the end effector
//! has moved past the set-point along the direction in which the robot pushes**:
//!
//! ```text
//! s_t = f_dᵀ Δp / ‖f_d‖,     Δp = p_s − p            (translational, [m])
//! s_r = m_dᵀ r  / ‖m_d‖,     r = Δφ u = Log(k_s ⊗ k⁻¹)  (rotational, [rad])
//! ρ_t = fade(s_t, d_max),    ρ_r = fade(s_r, φ_max)
//! fade(s, w) = 1 (s ≤ 0),  ½[1 + cos(π s / w)] (0 < s < w),  0 (s ≥ w)
//! ```
//!
//! so ψ = ‖Δp‖ + s_t (resp. Δφ + s_r) in the paper's notation. For a motion along the force
//! axis past the set-point, `s_t = ‖Δp‖`.
//!
//! **Sign of f_d.** Here `F_d = (f_d, m_d)` is the desired `F_ext` (the wrench on the robot,
//! as in eq. (8) and Fig. 7, see the crate docs); the robot pushes with `−f_d`. Eq. (21) is
//! written with the force *applied* by the robot: its "1 if f_dᵀΔp ≥ 0" is our `s_t ≤ 0`.
//! (With eq. (8)'s `f_d` taken literally, (21) would switch the force part off in the
//! paper's own simulation, where the set-point lies beyond the wall and `f_d,z = +5 N` points
//! away from it.) Same for (22) with `m_d`.
//!
//! **Why not the literal piecewise form.** Using `‖Δp‖` itself as the interpolation variable
//! on the half-space `f_dᵀΔp < 0` jumps across the plane `f_dᵀΔp = 0` whenever `Δp` has a
//! component tangential to `f_d` (e.g. while the set-point moves along a table in Fig. 9): ρ
//! would drop from 1 to `½[1 + cos(π‖Δp‖/d_max)]` there. The signed distance `s_t` is linear
//! in `p`, and `fade` is C¹ (its slope is 0 at both ends), so `ρ_t` is C¹ in `p` everywhere and
//! equals the paper's values exactly: 1 on the whole half-space the paper sets to 1, 0 beyond
//! `d_max`.
//!
//! **Frames and the rotational part.** The paper's `Δk = k⁻¹ k_s` has its vector part in the
//! end-effector frame; `m_d` is in the base frame, so we use `k_s ⊗ k⁻¹ = k Δk k⁻¹` (same angle
//! `Δφ = 2 arccos|Δk₀|`, the shorter rotation, axis rotated into the base frame). For
//! `Δφ ∈ (0, π)`, `Δk₀ Δk_v = ½ sin(Δφ) u` has the sign of `r`, so "1 if m_dᵀΔk₀Δk_v ≥ 0" is
//! again our `s_r ≤ 0`. `ρ_r` is C¹ on `Δφ < π`. At the cut locus `Δφ = π` (the rotations by π
//! about `u` and `−u` coincide, so "past the set-point" is undefined) no ρ that is 1 on the
//! whole "before" side and 0 past `φ_max` can be continuous; there we follow (22) literally
//! (`Δk₀ = 0`, so ρ_r = 1).
//!
//! **Zero desired wrench.** The direction `f_d/‖f_d‖` is regularised as
//! `f_d/√(‖f_d‖² + ε_f²)` ([`ContactShapingParams::force_epsilon`]): the exact direction for
//! `‖f_d‖ ≫ ε_f`, fading to `s_t → 0` (ρ_t → 1, the paper's value for `f_d = 0`) so that ρ is
//! also C¹ in `f_d`.
//!
//! **Bad and extreme data.** A non-finite input gives `s = +∞`, hence `ρ = 0` (the force part
//! off), from the per-part functions ([`ContactShaping::translational`], …) as from
//! [`ContactShaping::shaping`], which also names the [`Fault`]. A huge or tiny finite `f_d`
//! (or `m_d`) keeps its exact direction: it is rescaled by a power of two before `‖f_d‖²` is
//! formed, which would otherwise overflow for `‖f_d‖ ≳ 10¹⁵⁴` (giving `s = 0`, `ρ = 1`
//! whatever the motion) or underflow.

use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};

use crate::error::ControlError;
use crate::faults::{Fault, all_finite};
use crate::validate;

/// Parameters of [`ContactShaping`].
///
/// # Default
///
/// The paper gives no values; the defaults are `d_max = 0.05 m`, `φ_max = 0.25 rad` (≈ 14°),
/// `ε_f = 1e-3 N`, `ε_m = 1e-4 N·m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactShapingParams {
    /// Translational robustness region `d_max > 0` \[m\] (eq. (21)).
    pub d_max: f64,
    /// Rotational robustness region `φ_max ∈ (0, π]` \[rad\] (eq. (22));
    /// `φ_max = 2 arccos(k₀,max)`.
    pub phi_max: f64,
    /// Regularisation `ε_f ≥ 0` of the force direction \[N\] (module docs).
    pub force_epsilon: f64,
    /// Regularisation `ε_m ≥ 0` of the moment direction [N·m].
    pub moment_epsilon: f64,
}

impl Default for ContactShapingParams {
    fn default() -> Self {
        Self {
            d_max: 0.05,
            phi_max: 0.25,
            force_epsilon: 1e-3,
            moment_epsilon: 1e-4,
        }
    }
}

/// The value of `ρ` for one tick, with the shaping variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaping {
    /// `ρ_t ∈ [0, 1]` (eq. (21)).
    pub translational: f64,
    /// `ρ_r ∈ [0, 1]` (eq. (22)).
    pub rotational: f64,
    /// `s_t = ψ − ‖Δp‖` \[m\]: distance past the set-point along the push direction.
    pub translational_overshoot: f64,
    /// `s_r = ψ − Δφ` \[rad\]: rotation past the set-point about the push direction.
    pub rotational_overshoot: f64,
    /// `Some` when an input was not finite; the affected part is then 0 (force part off).
    pub fault: Option<Fault>,
}

impl Shaping {
    /// `ρ = (ρ_t, ρ_t, ρ_t, ρ_r, ρ_r, ρ_r)`.
    #[must_use]
    pub fn vector(&self) -> Vector6<f64> {
        let (t, r) = (self.translational, self.rotational);
        Vector6::new(t, t, t, r, r, r)
    }

    /// `ω_ρ = ρ ⊙ ω`, component-wise (eq. (23)).
    #[must_use]
    pub fn apply(&self, omega: &Vector6<f64>) -> Vector6<f64> {
        self.vector().component_mul(omega)
    }
}

/// The raised-cosine fade of eqs. (21)-(22) in the shift `s = ψ − ‖Δp‖`:
/// 1 for `s ≤ 0`, `½[1 + cos(π s / width)]` for `0 < s < width`, 0 for `s ≥ width`.
///
/// C¹ with `|fade'| ≤ π/(2 width)` and Lipschitz derivative (constant `π²/(2 width²)`).
/// NaN in gives NaN out.
#[must_use]
pub fn fade(s: f64, width: f64) -> f64 {
    if s <= 0.0 {
        1.0
    } else if s >= width {
        0.0
    } else {
        0.5 * (1.0 + (std::f64::consts::PI * s / width).cos())
    }
}

/// Contact-loss shaping function `ρ`, eqs. (21)-(23) (immutable; see the module docs).
///
/// # Allocation
///
/// None.
///
/// # Example
///
/// ```
/// use nalgebra::{Isometry3, Vector6};
/// use phorce_control::{ContactShaping, ContactShapingParams};
///
/// let rho = ContactShaping::try_new(ContactShapingParams::default()).unwrap();
/// let f_d = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0); // desired F_ext: wall pushes up
/// let setpoint = Isometry3::translation(0.0, 0.0, 0.50);
/// // In contact above the set-point: force part fully on.
/// let on = rho.shaping(&Isometry3::translation(0.0, 0.0, 0.63), &setpoint, &f_d);
/// assert_eq!(on.translational, 1.0);
/// // Contact lost, 6 cm below the set-point (d_max = 5 cm): force part off.
/// let off = rho.shaping(&Isometry3::translation(0.0, 0.0, 0.44), &setpoint, &f_d);
/// assert_eq!(off.translational, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactShaping {
    d_max: f64,
    phi_max: f64,
    eps_f: f64,
    eps_m: f64,
}

impl ContactShaping {
    /// Validates the parameters.
    ///
    /// # Errors
    ///
    /// [`ControlError::OutOfRange`] naming `shaping.d_max` (`(0, inf)`), `shaping.phi_max`
    /// (`(0, pi]`), `shaping.force_epsilon` or `shaping.moment_epsilon` (`[0, inf)`).
    pub fn try_new(params: ContactShapingParams) -> Result<Self, ControlError> {
        validate::positive_finite("shaping.d_max", params.d_max)?;
        validate::in_half_open(
            "shaping.phi_max",
            params.phi_max,
            0.0,
            std::f64::consts::PI,
            "(0, pi]",
        )?;
        validate::non_negative_finite("shaping.force_epsilon", params.force_epsilon)?;
        validate::non_negative_finite("shaping.moment_epsilon", params.moment_epsilon)?;
        Ok(Self {
            d_max: params.d_max,
            phi_max: params.phi_max,
            eps_f: params.force_epsilon,
            eps_m: params.moment_epsilon,
        })
    }

    /// `d_max` \[m\].
    #[must_use]
    pub fn d_max(&self) -> f64 {
        self.d_max
    }

    /// `φ_max` \[rad\].
    #[must_use]
    pub fn phi_max(&self) -> f64 {
        self.phi_max
    }

    /// `s_t = f_dᵀΔp / √(‖f_d‖² + ε_f²)` \[m\] with `Δp = p_s − p` and `f_d` the desired
    /// `F_ext` force (0 when `f_d = 0`); `+∞` (force part off) when `Δp` or `f_d` is not
    /// finite, the value [`ContactShaping::shaping`] reports with its fault.
    #[must_use]
    pub fn translational_overshoot(&self, delta_p: &Vector3<f64>, f_d: &Vector3<f64>) -> f64 {
        directional(delta_p, f_d, self.eps_f)
    }

    /// `s_r = m_dᵀ r / √(‖m_d‖² + ε_m²)` \[rad\], `r` the rotation vector of the shorter rotation
    /// `k_s ⊗ k⁻¹` (base frame); 0 at the cut locus `Δφ = π` (module docs); `+∞` (force
    /// part off) when a quaternion or `m_d` is not finite.
    #[must_use]
    pub fn rotational_overshoot(
        &self,
        orientation: &UnitQuaternion<f64>,
        setpoint: &UnitQuaternion<f64>,
        m_d: &Vector3<f64>,
    ) -> f64 {
        // A non-finite quaternion makes every component of the product NaN or ±∞ (each
        // involves every component of both factors), so `r` is not finite and `directional`
        // returns +∞.
        let r = shorter_rotation_vector(&(setpoint * orientation.inverse()));
        directional(&r, m_d, self.eps_m)
    }

    /// `ρ_t` (eq. (21)) from `Δp = p_s − p` and `f_d`; 0 when an input is not finite.
    #[must_use]
    pub fn translational(&self, delta_p: &Vector3<f64>, f_d: &Vector3<f64>) -> f64 {
        fade(self.translational_overshoot(delta_p, f_d), self.d_max)
    }

    /// `ρ_r` (eq. (22)) from the orientation `k`, the set-point `k_s` and `m_d`; 0 when an
    /// input is not finite.
    #[must_use]
    pub fn rotational(
        &self,
        orientation: &UnitQuaternion<f64>,
        setpoint: &UnitQuaternion<f64>,
        m_d: &Vector3<f64>,
    ) -> f64 {
        fade(
            self.rotational_overshoot(orientation, setpoint, m_d),
            self.phi_max,
        )
    }

    /// Both parts of `ρ` from the pose, the impedance set-point and the desired wrench `F_d`
    /// (desired `F_ext`, eq. (8) convention).
    ///
    /// # Bad data
    ///
    /// If the position part of the inputs is not finite, `ρ_t = 0`; if the orientation part is
    /// not finite, `ρ_r = 0` (the force part is switched off, never trusted); `fault` says why.
    #[must_use]
    pub fn shaping(
        &self,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
        desired: &Vector6<f64>,
    ) -> Shaping {
        let f_d = desired.fixed_rows::<3>(0).into_owned();
        let m_d = desired.fixed_rows::<3>(3).into_owned();
        let mut fault = None;
        let kin_t = all_finite(pose.translation.vector.as_slice());
        let kin_r = all_finite(pose.rotation.coords.as_slice());
        let ref_t =
            all_finite(setpoint.translation.vector.as_slice()) && all_finite(f_d.as_slice());
        let ref_r = all_finite(setpoint.rotation.coords.as_slice()) && all_finite(m_d.as_slice());
        if !(kin_t && kin_r) {
            fault = Some(Fault::NonFiniteKinematics);
        } else if !(ref_t && ref_r) {
            fault = Some(Fault::NonFiniteReference);
        }
        // A non-finite input gives s = +∞, hence ρ = fade(+∞) = 0, in the part it feeds.
        let s_t = self.translational_overshoot(
            &(setpoint.translation.vector - pose.translation.vector),
            &f_d,
        );
        let s_r = self.rotational_overshoot(&pose.rotation, &setpoint.rotation, &m_d);
        Shaping {
            translational: fade(s_t, self.d_max),
            rotational: fade(s_r, self.phi_max),
            translational_overshoot: s_t,
            rotational_overshoot: s_r,
            fault,
        }
    }
}

/// `2⁶⁰⁰`, the factor that brings a tiny direction vector back into the normal range.
const SCALE_UP: f64 = f64::from_bits((1023 + 600) << 52);
/// `2⁻⁶⁰⁰`, the factor that brings a huge direction vector back into the normal range.
const SCALE_DOWN: f64 = f64::from_bits((1023 - 600) << 52);
/// `2⁵⁰⁰`: below this (and above its inverse) `‖b‖² + ε²` neither overflows nor underflows.
const SCALE_LIMIT: f64 = f64::from_bits((1023 + 500) << 52);

/// `aᵀb / √(‖b‖² + ε²)`: 0 when `b = 0` and `ε = 0`; `+∞` when `a` or `b` is not finite or
/// `aᵀb` is NaN (so that [`fade`] gives `ρ = 0`, the safe value of [`ContactShaping::shaping`]).
///
/// `b` and `ε` are first scaled by a power of two `σ` chosen from `m = max(‖b‖_∞, ε)`
/// (`σ = 2⁻⁶⁰⁰` for `m > 2⁵⁰⁰`, `2⁶⁰⁰` for `m < 2⁻⁵⁰⁰`, else 1). The quotient is homogeneous of
/// degree 0 in `(b, ε)`, and scaling by a power of two is exact, so the value is the same as
/// unscaled wherever the unscaled form does not overflow (`‖b‖ ≳ 10¹⁵⁴` would give `∞` in the
/// denominator and `s = 0`, i.e. `ρ = 1` whatever the motion) or underflow.
fn directional(a: &Vector3<f64>, b: &Vector3<f64>, eps: f64) -> f64 {
    if !(all_finite(a.as_slice()) && all_finite(b.as_slice())) {
        return f64::INFINITY;
    }
    let sigma = rescaling(b.amax().max(eps));
    let (b, eps) = (b * sigma, eps * sigma);
    let denom = (b.norm_squared() + eps * eps).sqrt();
    let s = if denom > 0.0 { a.dot(&b) / denom } else { 0.0 };
    // A finite `a` so large that `aᵀb` overflows with both signs (`‖a‖ ≳ 10¹⁵⁴` for the
    // unscaled `b`) gives NaN: the overshoot is unknown, so the part is switched off.
    if s.is_nan() { f64::INFINITY } else { s }
}

/// The power of two `σ` that brings `m = max(‖b‖_∞, ε)` into `[2⁻⁵⁰⁰, 2⁵⁰⁰]` if it is outside
/// (see [`directional`]); 1 inside, where `‖b‖² + ε²` is computed without overflow or underflow.
fn rescaling(m: f64) -> f64 {
    if m > SCALE_LIMIT {
        SCALE_DOWN
    } else if m * SCALE_LIMIT < 1.0 {
        SCALE_UP
    } else {
        1.0
    }
}

/// Rotation vector `Δφ u` of the shorter rotation represented by `q` (`Δφ ∈ [0, π]`); zero at
/// exactly `Δφ = π` (`q₀ = 0`), where the paper's `Δk₀ Δk_v` vanishes.
fn shorter_rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    if w == 0.0 {
        return Vector3::zeros();
    }
    let n = v.norm();
    if n < 1e-9 {
        // θ/n = 2 atan(n/w)/n = 2(1 + n²/6 + O(n⁴)) with w = √(1 − n²): relative error of 2v
        // below 2e-19, far under one rounding (and no 0/0 at n = 0).
        return v * 2.0;
    }
    let theta = 2.0 * n.atan2(w);
    v * (theta / n)
}

#[cfg(test)]
mod tests;
