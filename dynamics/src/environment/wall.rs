//! A one-sided spring-damper wall: a half-space that pushes but never pulls.

use super::penalty::one_sided;
use super::validate::{finite_vector, non_negative, positive, unit_vector};
use super::{Contact, Environment};
use crate::error::DynamicsError;
use nalgebra::{Isometry3, Vector3, Vector6};

/// A one-sided spring-damper half-space (a wall, a floor, a table without edges).
///
/// # Math
/// With a point `p_w` on the surface and the outward unit normal `n` (pointing out of the
/// solid, towards free space), the penetration of the contact frame's origin `p` is
/// `δ = max(0, −nᵀ(p − p_w))`, and the normal force on the robot is
/// `f = max(0, kδ + dδ̇) n` while `δ > 0` (zero otherwise): the wall never pulls, and damps
/// only while penetrated. Storage `S = ½kδ²`; dissipation `dδ̇²`, or, while the clip is
/// active, the stored energy that vanishes (`−kδδ̇ > 0`), so `Ṡ = −fᵀv − diss` holds exactly
/// (derivation in the `penalty` module). No moment.
///
/// # Units
/// `k` in N/m, `d` in N·s/m.
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Vector3, Vector6};
/// use phorce_dynamics::environment::{Environment, Wall};
///
/// // The floor z = 0, pushing up.
/// let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 50.0).unwrap();
/// let c = floor.contact(&Isometry3::translation(0.0, 0.0, -0.001), &Vector6::zeros());
/// assert!(c.in_contact);
/// assert!((c.force().z - 10.0).abs() < 1e-12);
/// assert!((c.storage - 0.5 * 1e4 * 1e-6).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    point: Vector3<f64>,
    normal: Vector3<f64>,
    stiffness: f64,
    damping: f64,
}

impl Wall {
    /// A wall through `point` with outward normal `normal` (normalised here), stiffness `k`
    /// and damping `d`.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `wall.point`, `wall.normal` (not finite or
    /// zero), `wall.stiffness` (not finite and positive) or `wall.damping` (not finite and
    /// non-negative).
    pub fn try_new(
        point: Vector3<f64>,
        normal: Vector3<f64>,
        stiffness: f64,
        damping: f64,
    ) -> Result<Self, DynamicsError> {
        Ok(Self {
            point: finite_vector("wall.point", &point)?,
            normal: unit_vector("wall.normal", &normal)?,
            stiffness: positive("wall.stiffness", stiffness)?,
            damping: non_negative("wall.damping", damping)?,
        })
    }

    /// A point on the surface \[m\].
    pub fn point(&self) -> Vector3<f64> {
        self.point
    }

    /// The outward unit normal.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    /// The stiffness \[N/m\].
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The damping \[N·s/m\].
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// The penetration `δ = max(0, −nᵀ(p − p_w))` of the point `p` \[m\].
    pub fn penetration(&self, p: &Vector3<f64>) -> f64 {
        (-self.normal.dot(&(p - self.point))).max(0.0)
    }
}

impl Environment for Wall {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        let p = pose.translation.vector;
        let v = twist.fixed_rows::<3>(0).into_owned();
        one_sided(
            self.penetration(&p),
            &self.normal,
            &v,
            self.stiffness,
            self.damping,
        )
    }

    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        (self.penetration(&pose.translation.vector) > 0.0).then_some(self.normal)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{arb_motion, check_balance};
    use super::*;
    use proptest::prelude::*;

    fn wall() -> Wall {
        Wall::try_new(
            Vector3::new(0.1, -0.2, 0.3),
            Vector3::new(0.2, 0.1, 1.0),
            5e3,
            40.0,
        )
        .unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0x3a11), ..ProptestConfig::default() })]

        /// Ṡ = −wᵀẋ − d by finite differences, d ≥ 0, and the wall never pulls.
        #[test]
        fn power_balance_and_never_pulls((pose, twist) in arb_motion(Vector3::new(0.1, -0.2, 0.3), 0.01)) {
            let w = wall();
            let c = w.contact(&pose, &twist);
            prop_assert!(c.dissipation >= 0.0);
            prop_assert!(w.normal().dot(&c.force()) >= 0.0, "the wall pulls: {:?}", c);
            prop_assert!(c.force().cross(&w.normal()).norm() <= 1e-12 * (1.0 + c.force().norm()));
            prop_assert_eq!(c.moment(), Vector3::zeros());
            // |d²S/dt²| ≤ k (nᵀv)² along the straight-line motion (S is ½kδ², δ piecewise linear).
            let v = twist.fixed_rows::<3>(0).norm();
            check_balance(&w, &pose, &twist, w.stiffness() * v * v)?;
        }
    }

    #[test]
    fn damping_only_while_penetrating() {
        let w = wall();
        let outside = Isometry3::translation(0.1, -0.2, 0.4);
        let c = w.contact(&outside, &Vector6::new(0.0, 0.0, -3.0, 0.0, 0.0, 0.0));
        assert_eq!(c, Contact::NONE);
        assert_eq!(w.surface_normal(&outside), None);
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = Wall::try_new(Vector3::zeros(), Vector3::zeros(), 1.0, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid wall.normal[0] = 0: must be a non-zero direction (its norm is given)"
        );
        let e = Wall::try_new(Vector3::zeros(), Vector3::z(), -1.0, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid wall.stiffness[0] = -1: must be finite and positive"
        );
        let e = Wall::try_new(Vector3::zeros(), Vector3::z(), 1.0, f64::NAN).unwrap_err();
        assert!(e.to_string().starts_with("invalid wall.damping[0] = NaN"));
        let e = Wall::try_new(
            Vector3::new(0.0, f64::INFINITY, 0.0),
            Vector3::z(),
            1.0,
            0.0,
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("invalid wall.point[1] = inf"));
    }
}
