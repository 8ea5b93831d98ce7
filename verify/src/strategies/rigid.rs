//! Rigid-body quantities: orientations, wrenches, twists.

use nalgebra::{Quaternion, UnitQuaternion, Vector6};
use phorce_core::port::{Cartesian, Effort, Flow};
use proptest::prelude::*;

use super::check_range;
use crate::error::VerifyError;

/// Unit quaternions uniformly distributed on S³ (the Haar measure of SO(3), each rotation
/// twice), by Shoemake's subgroup algorithm ("Uniform random rotations", *Graphics Gems III*,
/// 1992): for `u₁, u₂, u₃` uniform in `[0, 1]`,
/// `q = (√(1−u₁) sin 2πu₂, √(1−u₁) cos 2πu₂, √u₁ sin 2πu₃, √u₁ cos 2πu₃)`.
///
/// Shrinks toward the identity: `u₁ = 1 − v₁` is drawn through `v₁` (uniform like `u₁`), and
/// proptest shrinks `v₁`, `u₂`, `u₃` toward 0, where `q = (w = 1, 0, 0, 0)`.
pub fn unit_quaternion() -> impl Strategy<Value = UnitQuaternion<f64>> + Clone {
    (0.0..=1.0f64, 0.0..=1.0f64, 0.0..=1.0f64).prop_map(|(v1, u2, u3)| {
        let u1 = 1.0 - v1;
        let tau = core::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        // nalgebra's Quaternion::new takes (w, i, j, k).
        let q = Quaternion::new(
            b * (tau * u3).cos(),
            a * (tau * u2).sin(),
            a * (tau * u2).cos(),
            b * (tau * u3).sin(),
        );
        UnitQuaternion::new_normalize(q)
    })
}

fn six(linear: f64, angular: f64) -> impl Strategy<Value = Vector6<f64>> + Clone {
    // Mixed in the unit box, then scaled per half: sparse and axis-aligned cases keep their
    // structure across the linear and angular parts.
    super::mixed(6, 1.0).prop_map(move |v| {
        Vector6::new(
            v[0] * linear,
            v[1] * linear,
            v[2] * linear,
            v[3] * angular,
            v[4] * angular,
            v[5] * angular,
        )
    })
}

/// Wrenches `(f, m)` (base frame, force first) with components in `±force` \[N\] and
/// `±moment` \[N·m\] ([`super::mixed`]: uniform, sparse, axis-aligned, extreme, boundary).
///
/// # Errors
/// [`VerifyError::InvalidParameter`] unless both scales are finite and `≥ 0`.
pub fn wrench(
    force: f64,
    moment: f64,
) -> Result<impl Strategy<Value = Effort<Cartesian>> + Clone, VerifyError> {
    check_range("wrench force scale", 0.0, force, true)?;
    check_range("wrench moment scale", 0.0, moment, true)?;
    Ok(six(force, moment).prop_map(Effort::new))
}

/// Twists `(v, ω)` (base frame, linear first) with components in `±linear` \[m/s\] and
/// `±angular` \[rad/s\] ([`super::mixed`]).
///
/// # Errors
/// [`VerifyError::InvalidParameter`] unless both scales are finite and `≥ 0`.
pub fn twist(
    linear: f64,
    angular: f64,
) -> Result<impl Strategy<Value = Flow<Cartesian>> + Clone, VerifyError> {
    check_range("twist linear scale", 0.0, linear, true)?;
    check_range("twist angular scale", 0.0, angular, true)?;
    Ok(six(linear, angular).prop_map(Flow::new))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::ValueTree;
    use proptest::test_runner::{Config, RngSeed, TestRunner};

    #[test]
    fn quaternions_are_unit_and_cover_the_sphere() {
        let mut runner = TestRunner::new(Config {
            rng_seed: RngSeed::Fixed(11),
            ..Config::default()
        });
        let s = unit_quaternion();
        let n = 4000;
        let mut mean = [0.0; 4];
        let mut second = 0.0;
        for _ in 0..n {
            let q = s.new_tree(&mut runner).unwrap().current();
            assert!((q.norm() - 1.0).abs() < 1e-12);
            let c = q.coords;
            for k in 0..4 {
                mean[k] += c[k] / n as f64;
            }
            second += c[0] * c[0] / n as f64;
        }
        // Uniform on S³: E[q] = 0 and E[q_k²] = 1/4; the sample standard deviations are
        // 1/(2√n) ≈ 0.008 and ≈ 0.003, so 5σ bounds are 0.04 and 0.015.
        for m in mean {
            assert!(m.abs() < 0.04, "{mean:?}");
        }
        assert!((second - 0.25).abs() < 0.015, "{second}");
    }

    #[test]
    fn quaternions_shrink_to_the_identity() {
        let mut runner = TestRunner::new(Config {
            rng_seed: RngSeed::Fixed(5),
            ..Config::default()
        });
        let mut tree = unit_quaternion().new_tree(&mut runner).unwrap();
        // Shrink as far as proptest goes when every simplification is accepted.
        while tree.simplify() {}
        let q = tree.current();
        assert!((q.w - 1.0).abs() < 1e-12 && q.angle() < 1e-6, "{q:?}");
    }

    #[test]
    fn wrench_components_respect_scales() {
        let mut runner = TestRunner::deterministic();
        let w = wrench(10.0, 1.0).unwrap();
        for _ in 0..100 {
            let v = w.new_tree(&mut runner).unwrap().current().into_vector();
            assert!(v.fixed_rows::<3>(0).amax() <= 10.0 && v.fixed_rows::<3>(3).amax() <= 1.0);
        }
        assert!(twist(-1.0, 1.0).is_err());
    }
}
