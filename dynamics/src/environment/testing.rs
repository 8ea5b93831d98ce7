//! Test helpers: random motions and the finite-difference power-balance check.

use super::Environment;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Finite-difference step \[s\] of [`check_balance`].
pub(crate) const H: f64 = 1e-7;

/// A random pose within `spread` (per axis) of `center`, any orientation, and a random twist
/// (|v_i| ≤ 1 m/s, |ω_i| ≤ 2 rad/s).
pub(crate) fn arb_motion(
    center: Vector3<f64>,
    spread: f64,
) -> impl Strategy<Value = (Isometry3<f64>, Vector6<f64>)> {
    (
        prop::array::uniform3(-spread..=spread),
        prop::array::uniform3(-std::f64::consts::PI..=std::f64::consts::PI),
        prop::array::uniform3(-1.0..=1.0_f64),
        prop::array::uniform3(-2.0..=2.0_f64),
    )
        .prop_map(move |(dp, rv, v, w)| {
            let pose = Isometry3::from_parts(
                Translation3::from(center + Vector3::from(dp)),
                UnitQuaternion::from_scaled_axis(Vector3::from(rv)),
            );
            (pose, Vector6::new(v[0], v[1], v[2], w[0], w[1], w[2]))
        })
}

/// The pose reached from `pose` after moving with the constant twist `twist` for `t` seconds:
/// `p + v t`, `exp([ω] t) R` (the angular velocity is in the base frame).
pub(crate) fn moved(pose: &Isometry3<f64>, twist: &Vector6<f64>, t: f64) -> Isometry3<f64> {
    let v = twist.fixed_rows::<3>(0).into_owned();
    let w = twist.fixed_rows::<3>(3).into_owned();
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + v * t),
        UnitQuaternion::from_scaled_axis(w * t) * pose.rotation,
    )
}

/// Checks `Ṡ = −wᵀẋ − d` at `(pose, twist)`, with `Ṡ` from the central difference with step
/// [`H`] along [`moved`].
///
/// Tolerance: for a storage whose rate along the motion is Lipschitz with constant
/// `second_derivative_bound` (a bound on `|d²S/dt²|`), the central difference is within
/// `L·H/2` of `Ṡ`; evaluating `S` rounds with a relative error of a few `ε`, amplified by
/// `1/H` in the difference; the predicted rate rounds like its terms.
pub(crate) fn check_balance<E: Environment + ?Sized>(
    env: &E,
    pose: &Isometry3<f64>,
    twist: &Vector6<f64>,
    second_derivative_bound: f64,
) -> Result<(), TestCaseError> {
    let c = env.contact(pose, twist);
    let s_plus = env.contact(&moved(pose, twist, H), twist).storage;
    let s_minus = env.contact(&moved(pose, twist, -H), twist).storage;
    let fd = (s_plus - s_minus) / (2.0 * H);
    let power = c.power_in(twist);
    let predicted = power - c.dissipation;
    let eps = f64::EPSILON;
    let tol = 0.5 * second_derivative_bound * H
        + 8.0 * eps * (s_plus.abs() + s_minus.abs() + c.storage.abs()) / H
        + 64.0 * eps * (power.abs() + c.dissipation.abs() + c.wrench.norm() * twist.norm())
        + 1e-12;
    prop_assert!(
        (fd - predicted).abs() <= tol,
        "power balance: Ṡ by finite differences {fd:e}, −wᵀẋ − d = {predicted:e} (−wᵀẋ = {power:e}, d = {:e}), tolerance {tol:e}, contact {c:?}",
        c.dissipation
    );
    prop_assert!(c.dissipation >= 0.0, "negative dissipation {c:?}");
    prop_assert!(c.storage >= 0.0, "negative storage {c:?}");
    Ok(())
}
