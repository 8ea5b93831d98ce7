//! Smooth tangential (Coulomb + viscous) friction on top of a normal contact.

use super::validate::{non_negative, positive};
use super::{Contact, Environment};
use crate::error::DynamicsError;
use nalgebra::{Isometry3, Vector3, Vector6};

/// A normal-contact environment `E` with smooth Coulomb and viscous friction in its tangent
/// plane.
///
/// # Math
/// With the inner contact's outward unit normal `n` ([`Environment::surface_normal`], or the
/// direction of its force when it has none), normal force `|f_n| = |nᵀf|`, and the tangential
/// velocity `v_t = v − n nᵀv`, the friction force on the robot is
///
/// ```text
/// f_t = −(μ|f_n| tanh(|v_t|/v_s) + c_v|v_t|) v̂_t = −(μ|f_n| φ(|v_t|/v_s)/v_s + c_v) v_t,
/// φ(s) = tanh(s)/s,
/// ```
///
/// a regularised Coulomb law (slip velocity `v_s`; e.g. Andersson, Söderberg & Björklund,
/// *Friction models for sliding dry, boundary and mixed lubricated contacts*, Tribology Int.
/// 2007) plus viscous friction. `φ` is even and analytic, so `f_t` is a smooth function of
/// `v_t` (no sign switch at rest); it acts only while the inner environment is in contact.
/// Friction stores nothing; `f_t ⊥ n`, so it adds the power `−f_tᵀv = −f_tᵀv_t ≥ 0` to the
/// dissipation and the balance of the inner environment carries over exactly.
///
/// # Units
/// `μ` dimensionless, `v_s` in m/s, `c_v` in N·s/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TangentialFriction<E: Environment> {
    inner: E,
    coulomb: f64,
    slip_velocity: f64,
    viscous: f64,
}

/// `tanh(s)/s`, accurate near 0 (series `1 − s²/3 + 2s⁴/15`).
fn tanh_over(s: f64) -> f64 {
    if s < 1e-3 {
        let s2 = s * s;
        1.0 - s2 / 3.0 + 2.0 * s2 * s2 / 15.0
    } else {
        s.tanh() / s
    }
}

impl<E: Environment> TangentialFriction<E> {
    /// Friction with Coulomb coefficient `mu`, slip velocity `slip_velocity` and viscous
    /// coefficient `viscous` on top of `inner`.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] naming `friction.mu`, `friction.viscous` (not
    /// finite and non-negative) or `friction.slip_velocity` (not finite and positive).
    pub fn try_new(
        inner: E,
        mu: f64,
        slip_velocity: f64,
        viscous: f64,
    ) -> Result<Self, DynamicsError> {
        Ok(Self {
            inner,
            coulomb: non_negative("friction.mu", mu)?,
            slip_velocity: positive("friction.slip_velocity", slip_velocity)?,
            viscous: non_negative("friction.viscous", viscous)?,
        })
    }

    /// The normal-contact environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The Coulomb coefficient `μ`.
    pub fn mu(&self) -> f64 {
        self.coulomb
    }

    /// The slip velocity `v_s` \[m/s\].
    pub fn slip_velocity(&self) -> f64 {
        self.slip_velocity
    }

    /// The viscous coefficient `c_v` \[N·s/m\].
    pub fn viscous(&self) -> f64 {
        self.viscous
    }
}

impl<E: Environment> Environment for TangentialFriction<E> {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        let mut c = self.inner.contact(pose, twist);
        if !c.in_contact {
            return c;
        }
        let f = c.force();
        let n = match self.inner.surface_normal(pose) {
            Some(n) => n,
            None => {
                let norm = f.norm();
                if norm.is_nan() || norm <= 0.0 {
                    return c;
                }
                f / norm
            }
        };
        let fn_abs = n.dot(&f).abs();
        let v = twist.fixed_rows::<3>(0).into_owned();
        let vt: Vector3<f64> = v - n * n.dot(&v);
        let speed = vt.norm();
        let gain = self.coulomb * fn_abs * tanh_over(speed / self.slip_velocity)
            / self.slip_velocity
            + self.viscous;
        let ft = -gain * vt;
        c.wrench[0] += ft.x;
        c.wrench[1] += ft.y;
        c.wrench[2] += ft.z;
        c.dissipation += gain * speed * speed;
        c
    }

    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        self.inner.surface_normal(pose)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{arb_motion, check_balance};
    use super::super::{Table, TableParams, Wall};
    use super::*;
    use nalgebra::Vector2;
    use proptest::prelude::*;

    fn on_floor() -> TangentialFriction<Wall> {
        let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 20.0).unwrap();
        TangentialFriction::try_new(floor, 0.4, 1e-3, 2.0).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(0xf1c7), ..ProptestConfig::default() })]

        /// The balance of the wall carries over (friction stores nothing); friction opposes
        /// slip and lies in the tangent plane, bounded by μ|f_n| + c_v|v_t|.
        #[test]
        fn balance_and_opposes_slip((pose, twist) in arb_motion(Vector3::zeros(), 0.01)) {
            let env = on_floor();
            let c = env.contact(&pose, &twist);
            let normal_only = env.inner().contact(&pose, &twist);
            let ft = c.force() - normal_only.force();
            let v = twist.fixed_rows::<3>(0).into_owned();
            let vt = Vector3::new(v.x, v.y, 0.0);
            prop_assert!(ft.z.abs() <= 1e-12);
            prop_assert!(ft.dot(&vt) <= 0.0);
            prop_assert!(ft.norm() <= env.mu() * normal_only.force().z + env.viscous() * vt.norm() + 1e-9);
            prop_assert!(c.dissipation >= normal_only.dissipation);
            let speed = v.norm();
            check_balance(&env, &pose, &twist, env.inner().stiffness() * speed * speed)?;
        }

        /// On the table's rounded edge the tangent plane turns with the normal.
        #[test]
        fn balance_on_the_table_edge((pose, twist) in arb_motion(Vector3::new(0.5, 0.0, 0.2 + 1.5e-3), 2.5e-3)) {
            let table = Table::try_new(TableParams { height: 0.2, edge_point: Vector2::new(0.5, 0.0), stiffness: 5e3, damping: 10.0, edge_radius: 5e-3, ..TableParams::default() }).unwrap();
            let env = TangentialFriction::try_new(table, 0.6, 1e-3, 1.0).unwrap();
            let c = env.contact(&pose, &twist);
            if let Some(n) = env.surface_normal(&pose) {
                let ft = c.force() - env.inner().contact(&pose, &twist).force();
                prop_assert!(ft.dot(&n).abs() <= 1e-9 * (1.0 + ft.norm()));
            }
            let speed = twist.fixed_rows::<3>(0).norm();
            check_balance(&env, &pose, &twist, 5.0 * 5e3 * speed * speed)?;
        }
    }

    /// Smooth through zero slip: the force is linear in `v_t` near rest with slope
    /// `μ|f_n|/v_s + c_v` (no switching), and saturates at `μ|f_n| + c_v|v_t|` when sliding.
    #[test]
    fn smooth_at_rest_and_coulomb_when_sliding() {
        let env = on_floor();
        let pose = Isometry3::translation(0.0, 0.0, -1e-3); // f_n = 10 N
        let slope = 0.4 * 10.0 / 1e-3 + 2.0;
        for &vx in &[-1e-7, -1e-9, 0.0, 1e-9, 1e-7] {
            let c = env.contact(&pose, &Vector6::new(vx, 0.0, 0.0, 0.0, 0.0, 0.0));
            // Deviation from linear: μ|f_n|·|v|·s²/3 with s = |v|/v_s ≤ 1e-4.
            assert!(
                (c.force().x + slope * vx).abs() <= 4e-9 * slope * vx.abs() + 1e-24,
                "vx = {vx}"
            );
        }
        let c = env.contact(&pose, &Vector6::new(0.0, 0.5, 0.0, 0.0, 0.0, 0.0));
        let expected = 0.4 * 10.0 * (500.0_f64).tanh() + 2.0 * 0.5;
        assert!((c.force().y + expected).abs() < 1e-9);
        assert!((c.dissipation - expected * 0.5).abs() < 1e-9);
        // Out of contact: no friction at all.
        let c = env.contact(
            &Isometry3::translation(0.0, 0.0, 0.1),
            &Vector6::repeat(1.0),
        );
        assert_eq!(c, Contact::NONE);
    }

    #[test]
    fn series_matches_tanh() {
        for &s in &[1e-6, 5e-4, 9.99e-4, 1e-3, 2e-3] {
            assert!((tanh_over(s) - s.tanh() / s).abs() < 1e-14, "s = {s}");
        }
        assert_eq!(tanh_over(0.0), 1.0);
    }

    #[test]
    fn bad_parameters_are_named() {
        let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 0.0).unwrap();
        let e = TangentialFriction::try_new(floor, 0.3, 0.0, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid friction.slip_velocity[0] = 0: must be finite and positive"
        );
        let e = TangentialFriction::try_new(floor, -0.3, 1e-3, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("invalid friction.mu[0] = -0.3"));
    }
}
