//! A general bilateral spring-damper between the contact frame and an anchor pose.

use super::validate::{psd6, spd3};
use super::{Contact, Environment};
use crate::error::DynamicsError;
use nalgebra::{Isometry3, Matrix3, Matrix6, Vector3, Vector6};

/// A bilateral translational and rotational spring-damper that ties the contact frame to an
/// anchor pose `X_A` (e.g. a compliant fixture, a hand-guiding human, a soft object held).
///
/// # Math
/// With the position error in the anchor frame `Δp = R_Aᵀ(p − p_A)` and the relative
/// orientation `Q_e = Q_A⁻¹ Q = (η, ε)` (unit quaternion, vector part `ε` in the anchor
/// frame), the storage is
///
/// ```text
/// S = ½ Δpᵀ K_t Δp + 2 εᵀ K_r ε
/// ```
///
/// (for `K_r = k I`, `2kεᵀε = k(1 − cos ϑ)`, the classic quaternion potential of Fjellstad &
/// Fossen 1994 / Natale, *Interaction Control of Robot Manipulators*, 2003, sec. 2.3). It is
/// even in `Q_e`, so it is a function on SO(3). With `ω_A = R_Aᵀω`, the quaternion kinematics
/// `ε̇ = ½(ηI − [ε]×) ω_A` give `Ṡ = Δpᵀ K_t v_A + (2(ηI + [ε]×)K_r ε)ᵀ ω_A`, so the exact
/// gradient wrench on the robot is, in the anchor frame,
///
/// ```text
/// f_A = −K_t Δp,    m_A = −2(ηI + [ε]×) K_r ε,    w_A = (f_A, m_A) − D ẋ_A,
/// ```
///
/// rotated to the base frame, with the damping `D` acting on the twist in the anchor frame
/// `ẋ_A`. The dissipation is `ẋ_AᵀDẋ_A ≥ 0` and `Ṡ = −wᵀẋ − ẋ_AᵀDẋ_A` holds exactly. The
/// moment is about the contact frame's origin; the force acts there.
///
/// # Frames
/// `K_t`, `K_r` and `D` are expressed in the anchor frame.
///
/// # Units
/// `K_t` in N/m, `K_r` in N·m/rad (`2εᵀK_rε ≈ ½ϑᵀK_rϑ` for small rotation vectors ϑ), `D`
/// in N·s/m, N·m·s/rad (and mixed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringDamper {
    anchor: Isometry3<f64>,
    translational: Matrix3<f64>,
    rotational: Matrix3<f64>,
    damping: Matrix6<f64>,
}

impl SpringDamper {
    /// A spring-damper to `anchor` with translational stiffness `k_t`, rotational stiffness
    /// `k_r` (both symmetric positive definite) and damping `d` (symmetric positive
    /// semi-definite), all in the anchor frame.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `spring_damper.anchor` (not finite),
    /// `spring_damper.translational_stiffness`, `spring_damper.rotational_stiffness` (not
    /// finite, symmetric and positive definite) or `spring_damper.damping` (not finite,
    /// symmetric and positive semi-definite); the index is column-major.
    pub fn try_new(
        anchor: Isometry3<f64>,
        k_t: Matrix3<f64>,
        k_r: Matrix3<f64>,
        d: Matrix6<f64>,
    ) -> Result<Self, DynamicsError> {
        let parts = anchor
            .translation
            .vector
            .iter()
            .chain(anchor.rotation.coords.iter());
        for (index, &value) in parts.enumerate() {
            if !value.is_finite() {
                return Err(DynamicsError::InvalidParameter {
                    name: "spring_damper.anchor",
                    index,
                    value,
                    reason: "must be finite (index: x, y, z, then quaternion i, j, k, w)",
                });
            }
        }
        Ok(Self {
            anchor,
            translational: spd3("spring_damper.translational_stiffness", &k_t)?,
            rotational: spd3("spring_damper.rotational_stiffness", &k_r)?,
            damping: psd6("spring_damper.damping", &d)?,
        })
    }

    /// An isotropic spring-damper: `K_t = k_t I`, `K_r = k_r I`, `D = diag(d_t I, d_r I)`.
    ///
    /// # Errors
    /// As [`SpringDamper::try_new`].
    pub fn isotropic(
        anchor: Isometry3<f64>,
        k_t: f64,
        k_r: f64,
        d_t: f64,
        d_r: f64,
    ) -> Result<Self, DynamicsError> {
        let d = Matrix6::from_diagonal(&Vector6::new(d_t, d_t, d_t, d_r, d_r, d_r));
        Self::try_new(
            anchor,
            Matrix3::identity() * k_t,
            Matrix3::identity() * k_r,
            d,
        )
    }

    /// The anchor pose.
    pub fn anchor(&self) -> &Isometry3<f64> {
        &self.anchor
    }

    /// `K_t` (anchor frame) \[N/m\].
    pub fn translational_stiffness(&self) -> &Matrix3<f64> {
        &self.translational
    }

    /// `K_r` (anchor frame) \[N·m/rad\].
    pub fn rotational_stiffness(&self) -> &Matrix3<f64> {
        &self.rotational
    }

    /// `D` (anchor frame).
    pub fn damping(&self) -> &Matrix6<f64> {
        &self.damping
    }
}

impl Environment for SpringDamper {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        let r_a = self.anchor.rotation;
        let dp = r_a
            .inverse_transform_vector(&(pose.translation.vector - self.anchor.translation.vector));
        let q_e = r_a.inverse() * pose.rotation;
        let eta = q_e.scalar();
        let eps: Vector3<f64> = q_e.vector().into_owned();
        let k_eps = self.rotational * eps;
        let f_a = -(self.translational * dp);
        let m_a = -2.0 * (eta * k_eps + eps.cross(&k_eps));
        let v_a = r_a.inverse_transform_vector(&twist.fixed_rows::<3>(0).into_owned());
        let w_a = r_a.inverse_transform_vector(&twist.fixed_rows::<3>(3).into_owned());
        let twist_a = Vector6::new(v_a.x, v_a.y, v_a.z, w_a.x, w_a.y, w_a.z);
        let damped = self.damping * twist_a;
        let f = r_a.transform_vector(&(f_a - damped.fixed_rows::<3>(0)));
        let m = r_a.transform_vector(&(m_a - damped.fixed_rows::<3>(3)));
        Contact {
            wrench: Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z),
            storage: 0.5 * dp.dot(&(self.translational * dp)) + 2.0 * eps.dot(&k_eps),
            dissipation: twist_a.dot(&damped).max(0.0),
            in_contact: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{arb_motion, check_balance};
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    fn spring() -> SpringDamper {
        let anchor = Isometry3::from_parts(
            Translation3::new(0.3, -0.1, 0.5),
            UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1),
        );
        let k_t = Matrix3::new(800.0, 50.0, -20.0, 50.0, 600.0, 10.0, -20.0, 10.0, 400.0);
        let k_r = Matrix3::new(30.0, 5.0, 0.0, 5.0, 20.0, -3.0, 0.0, -3.0, 10.0);
        let mut d = Matrix6::from_diagonal(&Vector6::new(40.0, 30.0, 20.0, 2.0, 1.5, 1.0));
        d[(0, 4)] = 0.5;
        d[(4, 0)] = 0.5;
        SpringDamper::try_new(anchor, k_t, k_r, d).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5d), ..ProptestConfig::default() })]

        /// S is smooth; along the motion `|S̈| ≤ ‖K_t‖|v|² + 4‖K_r‖|ω|²·(1 + 1) + ...`: bound
        /// generously by `(‖K_t‖ + 8‖K_r‖)(|v| + |ω| + |Δp|)²`.
        #[test]
        fn power_balance((pose, twist) in arb_motion(Vector3::new(0.3, -0.1, 0.5), 0.3)) {
            let s = spring();
            let kt = s.translational_stiffness().norm();
            let kr = s.rotational_stiffness().norm();
            let dp = (pose.translation.vector - s.anchor().translation.vector).norm();
            let scale = twist.norm() + dp;
            check_balance(&s, &pose, &twist, (kt + 8.0 * kr) * scale * scale)?;
        }
    }

    #[test]
    fn rest_at_the_anchor_and_invariant_to_the_quaternion_sign() {
        let s = spring();
        let c = s.contact(s.anchor(), &Vector6::zeros());
        assert!(c.storage.abs() < 1e-24 && c.wrench.norm() < 1e-12);
        // A small rotation about the anchor's x axis: S ≈ ½ k_r,xx ϑ², m ≈ −K ϑ.
        let th = 1e-4;
        let x_a = s.anchor().rotation * Vector3::x();
        let pose = Isometry3::from_parts(
            s.anchor().translation,
            UnitQuaternion::from_scaled_axis(x_a * th) * s.anchor().rotation,
        );
        let c = s.contact(&pose, &Vector6::zeros());
        assert!((c.storage - 0.5 * 30.0 * th * th).abs() < 1e-10 * th * th * 1e3);
        let expected = -(s.anchor().rotation * (s.rotational_stiffness() * Vector3::x() * th));
        // Second-order terms: [ε]×K_rε with |ε| ≈ ϑ/2.
        assert!((c.moment() - expected).norm() < 30.0 * th * th);
        // Q and −Q are the same rotation: same storage and wrench.
        let flipped = Isometry3::from_parts(
            pose.translation,
            UnitQuaternion::new_unchecked(-pose.rotation.into_inner()),
        );
        let c2 = s.contact(&flipped, &Vector6::zeros());
        assert!((c2.storage - c.storage).abs() < 1e-18);
        assert!((c2.wrench - c.wrench).norm() < 1e-15);
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = SpringDamper::try_new(
            Isometry3::identity(),
            -Matrix3::identity(),
            Matrix3::identity(),
            Matrix6::zeros(),
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid spring_damper.translational_stiffness[0] = -1: must be positive definite (its smallest eigenvalue is given)"
        );
        let mut d = Matrix6::zeros();
        d[(0, 1)] = 1.0;
        let e = SpringDamper::try_new(
            Isometry3::identity(),
            Matrix3::identity(),
            Matrix3::identity(),
            d,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("invalid spring_damper.damping[6] = 1: must be symmetric"),
            "{e}"
        );
    }
}
