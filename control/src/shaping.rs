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
    /// `F_ext` force (0 when `f_d = 0`).
    #[must_use]
    pub fn translational_overshoot(&self, delta_p: &Vector3<f64>, f_d: &Vector3<f64>) -> f64 {
        directional(delta_p, f_d, self.eps_f)
    }

    /// `s_r = m_dᵀ r / √(‖m_d‖² + ε_m²)` \[rad\], `r` the rotation vector of the shorter rotation
    /// `k_s ⊗ k⁻¹` (base frame); 0 at the cut locus `Δφ = π` (module docs).
    #[must_use]
    pub fn rotational_overshoot(
        &self,
        orientation: &UnitQuaternion<f64>,
        setpoint: &UnitQuaternion<f64>,
        m_d: &Vector3<f64>,
    ) -> f64 {
        let r = shorter_rotation_vector(&(setpoint * orientation.inverse()));
        directional(&r, m_d, self.eps_m)
    }

    /// `ρ_t` (eq. (21)) from `Δp = p_s − p` and `f_d`.
    #[must_use]
    pub fn translational(&self, delta_p: &Vector3<f64>, f_d: &Vector3<f64>) -> f64 {
        fade(self.translational_overshoot(delta_p, f_d), self.d_max)
    }

    /// `ρ_r` (eq. (22)) from the orientation `k`, the set-point `k_s` and `m_d`.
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
        let (translational, s_t) = if kin_t && ref_t {
            let s = self.translational_overshoot(
                &(setpoint.translation.vector - pose.translation.vector),
                &f_d,
            );
            (fade(s, self.d_max), s)
        } else {
            (0.0, f64::INFINITY)
        };
        let (rotational, s_r) = if kin_r && ref_r {
            let s = self.rotational_overshoot(&pose.rotation, &setpoint.rotation, &m_d);
            (fade(s, self.phi_max), s)
        } else {
            (0.0, f64::INFINITY)
        };
        Shaping {
            translational,
            rotational,
            translational_overshoot: s_t,
            rotational_overshoot: s_r,
            fault,
        }
    }
}

/// `aᵀb / √(‖b‖² + ε²)`, 0 when the denominator is 0.
fn directional(a: &Vector3<f64>, b: &Vector3<f64>, eps: f64) -> f64 {
    let denom = (b.norm_squared() + eps * eps).sqrt();
    if denom > 0.0 { a.dot(b) / denom } else { 0.0 }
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
        // θ/sin(θ/2) = 2/w·(1 + O(n²)), relative error ≤ 1e-18.
        return v * (2.0 / w);
    }
    let theta = 2.0 * n.atan2(w);
    v * (theta / n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};
    use std::f64::consts::PI;

    fn shaping() -> ContactShaping {
        ContactShaping::try_new(ContactShapingParams::default()).unwrap()
    }

    fn exact() -> ContactShaping {
        ContactShaping::try_new(ContactShapingParams {
            force_epsilon: 0.0,
            moment_epsilon: 0.0,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn validation_names_fields() {
        let e = |p: ContactShapingParams| ContactShaping::try_new(p).unwrap_err().to_string();
        assert_eq!(
            e(ContactShapingParams {
                d_max: 0.0,
                ..Default::default()
            }),
            "shaping.d_max must be in (0, inf) (got 0)"
        );
        assert_eq!(
            e(ContactShapingParams {
                phi_max: 3.5,
                ..Default::default()
            }),
            "shaping.phi_max must be in (0, pi] (got 3.5)"
        );
        assert!(
            ContactShaping::try_new(ContactShapingParams {
                phi_max: PI,
                ..Default::default()
            })
            .is_ok()
        );
        assert!(
            ContactShaping::try_new(ContactShapingParams {
                force_epsilon: -1.0,
                ..Default::default()
            })
            .is_err()
        );
    }

    #[test]
    fn fade_values() {
        assert_eq!(fade(-1.0, 0.1), 1.0);
        assert_eq!(fade(0.0, 0.1), 1.0);
        assert_relative_eq!(fade(0.05, 0.1), 0.5, epsilon = 1e-15);
        assert_eq!(fade(0.1, 0.1), 0.0);
        assert_eq!(fade(5.0, 0.1), 0.0);
    }

    #[test]
    fn paper_simulation_geometry() {
        // Table I: f_d,z = 5 N (desired F_ext), set-point 0.5 m, wall at 0.65 m.
        let rho = shaping();
        let f_d = Vector3::new(0.0, 0.0, 5.0);
        let ps = Vector3::new(-0.39, 0.0, 0.5);
        for z in [0.71, 0.63, 0.5] {
            let p = Vector3::new(-0.39, 0.0, z);
            assert_eq!(rho.translational(&(ps - p), &f_d), 1.0, "z = {z}");
        }
        let p = Vector3::new(-0.39, 0.0, 0.5 - 0.025);
        let s = rho.translational_overshoot(&(ps - p), &f_d);
        assert_relative_eq!(s, 0.025, max_relative = 1e-7); // ε_f = 1e-3 N vs 5 N
        assert_relative_eq!(rho.translational(&(ps - p), &f_d), 0.5, epsilon = 1e-6);
    }

    #[test]
    fn zero_desired_wrench_keeps_force_part() {
        for rho in [shaping(), exact()] {
            let s = rho.shaping(
                &Isometry3::translation(0.3, -0.2, 0.1),
                &Isometry3::identity(),
                &Vector6::zeros(),
            );
            assert_eq!((s.translational, s.rotational), (1.0, 1.0));
        }
    }

    #[test]
    fn cut_locus_follows_eq_22() {
        let rho = exact();
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.0, 0.0, 0.0, 1.0));
        assert_eq!(
            rho.rotational(&q, &UnitQuaternion::identity(), &Vector3::z()),
            1.0
        );
    }

    #[test]
    fn apply_is_component_wise() {
        let s = Shaping {
            translational: 0.5,
            rotational: 0.25,
            translational_overshoot: 0.0,
            rotational_overshoot: 0.0,
            fault: None,
        };
        let w = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(s.apply(&w), Vector6::new(0.5, 1.0, 1.5, 1.0, 1.25, 1.5));
    }

    #[test]
    fn non_finite_inputs_switch_the_force_part_off() {
        let rho = shaping();
        let mut pose = Isometry3::translation(0.0, 0.0, 0.6);
        pose.translation.vector.x = f64::NAN;
        let s = rho.shaping(&pose, &Isometry3::identity(), &Vector6::repeat(1.0));
        assert_eq!(s.translational, 0.0);
        assert_eq!(s.rotational, 1.0);
        assert_eq!(s.fault, Some(Fault::NonFiniteKinematics));
        let mut f = Vector6::repeat(1.0);
        f[4] = f64::INFINITY;
        let s = rho.shaping(&Isometry3::identity(), &Isometry3::identity(), &f);
        assert_eq!((s.translational, s.rotational), (1.0, 0.0));
        assert_eq!(s.fault, Some(Fault::NonFiniteReference));
    }

    /// Regression for the reading of (21): the literal piecewise form with ‖Δp‖ as the
    /// interpolation variable jumps across f_aᵀΔp = 0 when Δp has a tangential part; ours
    /// does not.
    #[test]
    fn literal_form_jumps_ours_does_not() {
        let d_max = 0.05;
        // Applied force f_a = −f_d; literal (21) with ψ − ‖Δp‖ := ‖Δp‖ on the fading side.
        let literal = |dp: Vector3<f64>, f_a: Vector3<f64>| {
            if f_a.dot(&dp) >= 0.0 {
                1.0
            } else {
                fade(dp.norm(), d_max)
            }
        };
        let f_d = Vector3::new(0.0, 0.0, 5.0);
        let lateral = Vector3::new(0.02, 0.0, 0.0);
        let dp_before = lateral + Vector3::new(0.0, 0.0, -1e-9);
        let dp_after = lateral + Vector3::new(0.0, 0.0, 1e-9);
        let jump = literal(dp_before, -f_d) - literal(dp_after, -f_d);
        assert!(jump > 0.3, "literal form jump {jump}");
        let rho = exact();
        let ours = rho.translational(&dp_before, &f_d) - rho.translational(&dp_after, &f_d);
        assert!(ours.abs() < 1e-12);
    }

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0x5_4a91),
            failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
                "proptest-regressions",
            ))),
            ..Config::default()
        }
    }

    fn unit3() -> impl Strategy<Value = Vector3<f64>> {
        (0.0..2.0 * PI, -1.0f64..1.0).prop_map(|(a, z)| {
            let r = (1.0 - z * z).sqrt();
            Vector3::new(r * a.cos(), r * a.sin(), z)
        })
    }

    /// Checks continuity and C¹ of `g` on `[t0, t1]` with a uniform grid of step δ:
    /// first differences ≤ `l1`·δ (Lipschitz ⇒ continuous), second differences ≤ `l2`·δ²
    /// (Lipschitz derivative ⇒ C¹). A jump of size J gives a first difference J ≫ l1 δ; a kink
    /// with a slope jump J' gives a second difference ≈ J' δ ≫ l2 δ².
    fn check_c1(g: impl Fn(f64) -> f64, t0: f64, t1: f64, l1: f64, l2: f64) -> Result<(), String> {
        let n = 4000;
        let delta = (t1 - t0) / n as f64;
        let v: Vec<f64> = (0..=n).map(|k| g(t0 + k as f64 * delta)).collect();
        for k in 1..n {
            let d1 = (v[k + 1] - v[k]).abs();
            let d2 = (v[k + 1] - 2.0 * v[k] + v[k - 1]).abs();
            // 1e-13 absolute: round-off of ρ (values O(1), a few operations).
            if d1 > l1 * delta + 1e-13 {
                return Err(format!(
                    "jump at t = {}: |Δρ| = {d1}",
                    t0 + k as f64 * delta
                ));
            }
            if d2 > l2 * delta * delta + 1e-13 {
                return Err(format!(
                    "kink at t = {}: |Δ²ρ| = {d2}",
                    t0 + k as f64 * delta
                ));
            }
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(config())]

        /// ρ_t along straight lines through the whole region (before the set-point, the fade,
        /// beyond d_max), with a random tangential offset: continuous and C¹.
        /// Along p(t) = p0 + t·c (|c| = 1): |ṡ| ≤ 1, s̈ = 0, so |ρ'| ≤ π/(2 d_max) and ρ' is
        /// Lipschitz with π²/(2 d_max²); bounds used with a factor 1.01 for round-off.
        #[test]
        fn translational_rho_is_c1_along_lines(
            dir in unit3(), fdir in unit3(), offset in unit3(), lat in 0.0f64..0.1,
            fmag in 0.0f64..20.0,
        ) {
            let rho = shaping();
            let f_d = fdir * fmag;
            let ps = Vector3::new(0.1, -0.2, 0.5);
            let w = rho.d_max();
            let start = ps + offset * lat - dir * (2.0 * w);
            let g = |t: f64| rho.translational(&(ps - (start + dir * t)), &f_d);
            let l1 = 1.01 * PI / (2.0 * w);
            let l2 = 1.01 * PI * PI / (2.0 * w * w);
            check_c1(g, 0.0, 4.0 * w + 2.0 * lat, l1, l2).map_err(TestCaseError::fail)?;
        }

        /// ρ_t is exactly 1 on the half-space where eq. (21) says 1 (applied force f_a = −f_d:
        /// f_aᵀΔp ≥ 0) and exactly 0 where ψ − ‖Δp‖ ≥ d_max.
        #[test]
        fn translational_rho_exact_one_and_zero(dp in unit3(), r in 0.0f64..0.3, fdir in unit3(), fmag in 0.1f64..50.0) {
            let rho = exact();
            let dp = dp * r;
            let f_d = fdir * fmag;
            let v = rho.translational(&dp, &f_d);
            if (-f_d).dot(&dp) >= 0.0 { prop_assert_eq!(v, 1.0); }
            if f_d.dot(&dp) / fmag >= rho.d_max() { prop_assert_eq!(v, 0.0); }
            prop_assert!((0.0..=1.0).contains(&v));
        }

        /// ρ_r along rotations k(t) = exp(a t)·exp(b)·k_s through the region, with a small
        /// random offset b (|b| ≤ 0.3) so the path is not through the set-point itself; the
        /// path stays at Δφ ≤ 0.3 + 0.9 < π. Bounds: |ṡ_r| ≤ |d r/dt| ≤ 1.6 and |s̈_r| ≤ 4 on
        /// this range (the Log-map derivative grows like (Δφ/2)/tan(Δφ/2) ≤ 1.6 here); l1, l2
        /// from fade's constants with these factors.
        #[test]
        fn rotational_rho_is_c1_along_rotations(
            a in unit3(), b in unit3(), bm in 0.0f64..0.3, ks in unit3(), ksa in 0.0f64..3.0,
            mdir in unit3(), mmag in 0.0f64..5.0,
        ) {
            let rho = shaping();
            let k_s = UnitQuaternion::from_scaled_axis(ks * ksa);
            let off = UnitQuaternion::from_scaled_axis(b * bm);
            let m_d = mdir * mmag;
            let w = rho.phi_max();
            let g = |t: f64| {
                let k = UnitQuaternion::from_scaled_axis(a * t) * off * k_s;
                rho.rotational(&k, &k_s, &m_d)
            };
            let l1 = PI / (2.0 * w) * 1.6;
            let l2 = PI * PI / (2.0 * w * w) * 1.6 * 1.6 + PI / (2.0 * w) * 4.0;
            check_c1(g, -0.9, 0.9, l1, l2).map_err(TestCaseError::fail)?;
        }

        /// ρ_r is exactly 1 where eq. (22) says 1 — with the applied moment m_a = −m_d and the
        /// paper's body-frame Δk = k⁻¹k_s rotated into the base frame: m_aᵀ R(Δk₀Δk_v) ≥ 0 —
        /// and exactly 0 once the rotation past the set-point reaches φ_max.
        #[test]
        fn rotational_rho_exact_one_and_zero(k in unit3(), ka in 0.0f64..3.1, ks in unit3(), ksa in 0.0f64..3.1, mdir in unit3(), mmag in 0.1f64..5.0) {
            let rho = exact();
            let k = UnitQuaternion::from_scaled_axis(k * ka);
            let k_s = UnitQuaternion::from_scaled_axis(ks * ksa);
            let m_d = mdir * mmag;
            let dk = k.inverse() * k_s;
            let paper = k * (dk.imag() * dk.w);
            let v = rho.rotational(&k, &k_s, &m_d);
            let test = (-m_d).dot(&paper);
            // Skip the round-off band around the boundary (|test| ≤ 1e-12·|m_d|).
            if test > 1e-12 * mmag { prop_assert_eq!(v, 1.0); }
            if rho.rotational_overshoot(&k, &k_s, &m_d) >= rho.phi_max() { prop_assert_eq!(v, 0.0); }
            prop_assert!((0.0..=1.0).contains(&v));
            // s_r ≤ Δφ ≤ π (the shift never exceeds the angle).
            let dphi = 2.0 * dk.w.abs().min(1.0).acos();
            prop_assert!(rho.rotational_overshoot(&k, &k_s, &m_d) <= dphi + 1e-12);
        }
    }
}
