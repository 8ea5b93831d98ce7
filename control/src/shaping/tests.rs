//! Unit and property tests of the shaping function (kept beside the code, in a child module file).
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
    // Off the midpoint (where ½(1 + cos) and other mixes of the same numbers agree):
    // ½(1 + cos(π/4)) = (2 + √2)/4 and ½(1 + cos(3π/4)) = (2 − √2)/4.
    let r2 = 2f64.sqrt();
    assert_relative_eq!(fade(0.025, 0.1), (2.0 + r2) / 4.0, epsilon = 1e-15);
    assert_relative_eq!(fade(0.075, 0.1), (2.0 - r2) / 4.0, epsilon = 1e-15);
    assert!(fade(f64::NAN, 0.1).is_nan());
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

/// The unit axis `(1, 2, −2)/3` and a set-point orientation off the identity: the closed
/// forms below hold for any, and a generic choice keeps components from cancelling.
fn axis() -> Vector3<f64> {
    Vector3::new(1.0, 2.0, -2.0) / 3.0
}

fn setpoint_rotation() -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.5))
}

/// The orientation reached from `k_s` by a rotation of `−θ` about `u` (base frame):
/// `k = exp(−θu) ⊗ k_s`, so `k_s ⊗ k⁻¹ = exp(θu)` and, for `|θ| < π`, the rotation past the
/// set-point is exactly `r = θu` (module docs).
fn rotated_back(theta: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis()), -theta)
        * setpoint_rotation()
}

/// `s_r = m_dᵀ r / ‖m_d‖` with `r = θu` (closed form, ε_m = 0), for angles across the whole
/// open range `(−π, π)`, and `ρ_r = fade(s_r, φ_max)` with fade's closed form.
#[test]
fn rotational_overshoot_matches_the_closed_form() {
    let rho = exact();
    let k_s = setpoint_rotation();
    let m_d = Vector3::new(0.0, 0.0, -3.0); // m̂ = −ẑ, u·m̂ = 2/3
    for theta in [-2.9, -0.7, -1e-3, 1e-3, 0.1, 0.2, 0.3, 1.0, 2.5, 3.0] {
        let k = rotated_back(theta);
        let s = rho.rotational_overshoot(&k, &k_s, &m_d);
        assert_relative_eq!(s, theta * 2.0 / 3.0, max_relative = 1e-12, epsilon = 1e-15);
        let expected = if s <= 0.0 {
            1.0
        } else if s >= 0.25 {
            0.0
        } else {
            0.5 * (1.0 + (PI * theta * 2.0 / 3.0 / 0.25).cos())
        };
        assert_relative_eq!(rho.rotational(&k, &k_s, &m_d), expected, epsilon = 1e-12);
    }
    // A moment orthogonal to the rotation axis sees no overshoot at all.
    let m_perp = axis().cross(&Vector3::x()) * 2.0;
    assert_relative_eq!(
        rho.rotational_overshoot(&rotated_back(1.0), &k_s, &m_perp),
        0.0,
        epsilon = 1e-15
    );
}

/// Beyond π the shorter rotation is the other way round: a rotation by 3.5 rad about `u` is
/// one by `−(2π − 3.5)` about `u`; and `q` and `−q` (the same rotation) give the same value.
#[test]
fn rotation_beyond_pi_takes_the_shorter_way() {
    let rho = exact();
    let k_s = setpoint_rotation();
    let m_d = -Vector3::z();
    let k = rotated_back(3.5);
    assert!(
        (k_s * k.inverse()).w < 0.0,
        "the case with a negative scalar part"
    );
    let expected = -(2.0 * PI - 3.5) * 2.0 / 3.0;
    assert_relative_eq!(
        rho.rotational_overshoot(&k, &k_s, &m_d),
        expected,
        max_relative = 1e-12
    );
    let q = k.into_inner();
    let minus_k = UnitQuaternion::new_unchecked(-q);
    assert_relative_eq!(
        rho.rotational_overshoot(&minus_k, &k_s, &m_d),
        expected,
        max_relative = 1e-12
    );
}

/// At the set-point the rotation is exactly zero (the series branch: `0/0` otherwise), and a
/// rotation of 1e-10 rad is resolved to full relative precision.
#[test]
fn tiny_rotations_are_exact() {
    let rho = exact();
    let k_s = setpoint_rotation();
    let m_d = -Vector3::z();
    assert_eq!(rho.rotational_overshoot(&k_s, &k_s, &m_d), 0.0);
    assert_eq!(rho.rotational(&k_s, &k_s, &m_d), 1.0);
    let theta = 1e-10;
    let k = rotated_back(theta);
    // Tolerance: k_s ⊗ k⁻¹ is formed from O(1) components with ~1e-16 absolute round-off,
    // i.e. ~2e-7 relative on a vector part of 5e-11.
    assert_relative_eq!(
        rho.rotational_overshoot(&k, &k_s, &m_d),
        theta * 2.0 / 3.0,
        max_relative = 1e-6
    );
}

/// The regularisation: `s = aᵀb / √(‖b‖² + ε²)`. With `‖b‖ = ε` the overshoot is `1/√2` of
/// the exact one; with `‖f_d‖ = ε_f/10`, `s = Δp_z · 0.1/√1.01` (hand-simplified).
#[test]
fn regularisation_scales_the_overshoot() {
    let rho = shaping();
    let eps_f = ContactShapingParams::default().force_epsilon;
    let eps_m = ContactShapingParams::default().moment_epsilon;
    let dp = Vector3::new(0.01, 0.02, 0.03);
    let s = rho.translational_overshoot(&dp, &Vector3::new(0.0, 0.0, eps_f));
    assert_relative_eq!(s, 0.03 / 2f64.sqrt(), max_relative = 1e-14);
    let s = rho.translational_overshoot(&dp, &Vector3::new(0.0, 0.0, eps_f / 10.0));
    assert_relative_eq!(s, 0.03 * 0.1 / 1.01f64.sqrt(), max_relative = 1e-14);
    assert_relative_eq!(
        rho.translational(&dp, &Vector3::new(0.0, 0.0, eps_f / 10.0)),
        0.5 * (1.0 + (PI * s / 0.05).cos()),
        epsilon = 1e-15
    );
    let k_s = setpoint_rotation();
    let k = rotated_back(0.3);
    let s = rho.rotational_overshoot(&k, &k_s, &(Vector3::z() * -eps_m));
    assert_relative_eq!(s, 0.3 * 2.0 / 3.0 / 2f64.sqrt(), max_relative = 1e-12);
}

/// Bad data in the per-part functions: `s = +∞` and `ρ = 0` (force part off), never NaN.
#[test]
fn non_finite_inputs_to_the_parts_switch_them_off() {
    let rho = shaping();
    let dp = Vector3::new(0.0, 0.0, 0.01);
    let k_s = setpoint_rotation();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let f = Vector3::new(0.0, bad, 5.0);
        assert_eq!(rho.translational_overshoot(&dp, &f), f64::INFINITY);
        assert_eq!(rho.translational(&dp, &f), 0.0);
        assert_eq!(
            rho.translational(&Vector3::new(bad, 0.0, 0.0), &Vector3::repeat(1.0)),
            0.0
        );
        assert_eq!(rho.rotational(&k_s, &k_s, &f), 0.0);
        // w = ±∞ with a finite vector part: against the identity, Log would give r = 0.
        let k_bad = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(bad, 0.0, 0.0, 1.0));
        for other in [k_s, UnitQuaternion::identity()] {
            assert_eq!(rho.rotational(&k_bad, &other, &Vector3::z()), 0.0);
            assert_eq!(rho.rotational(&other, &k_bad, &Vector3::z()), 0.0);
        }
    }
}

/// Huge and tiny finite desired forces keep their exact direction (‖f_d‖² would overflow to
/// ∞, giving s = 0 and ρ = 1 for any motion, or underflow to 0); a Δp so large that fᵀΔp
/// overflows with both signs has no known overshoot and switches the part off.
#[test]
fn extreme_finite_forces_keep_their_direction() {
    let dp = Vector3::new(0.0, 0.0, 0.03);
    for rho in [shaping(), exact()] {
        // 1.1·2⁵⁰¹: just past the rescaling threshold, where a weaker rescaling would leave
        // ‖f_d‖² subnormal, with ~32 of its 53 bits.
        for mag in [1.1 * 2f64.powi(501), 1e200, 1e300, f64::MAX] {
            let s = rho.translational_overshoot(&dp, &Vector3::new(0.0, 0.0, mag));
            assert_relative_eq!(s, 0.03, max_relative = 1e-15);
            // ½(1 + cos(0.6π)).
            assert_relative_eq!(
                rho.translational(&dp, &Vector3::new(0.0, 0.0, mag)),
                0.5 * (1.0 + (0.6 * PI).cos()),
                epsilon = 1e-15
            );
        }
        assert_eq!(
            rho.translational(
                &Vector3::new(1e300, -1e300, 0.0),
                &Vector3::new(1e10, 1e10, 0.0)
            ),
            0.0
        );
    }
    // Tiny: with ε_f = 0 the exact direction, with ε_f = 1e-3 N a vanishing overshoot.
    for mag in [1.1 * 2f64.powi(-501), 1e-200, 5e-324] {
        let f = Vector3::new(0.0, 0.0, mag);
        assert_relative_eq!(
            exact().translational_overshoot(&dp, &f),
            0.03,
            max_relative = 1e-15
        );
        // s = 0.03·|f|/√(|f|² + ε_f²) ≤ 0.03·|f|/ε_f = 30·|f| (0.1 % for the rounding of
        // products that may be subnormal).
        let s = shaping().translational_overshoot(&dp, &f);
        assert!((0.0..=30.0 * mag * 1.001).contains(&s), "{mag}: {s}");
    }
}

/// The composed `shaping` carries both overshoots to the closed forms: Δp = p_s − p along
/// the force, the rotation past the set-point along the moment.
#[test]
fn shaping_reports_both_overshoots() {
    let rho = exact();
    let k_s = setpoint_rotation();
    let setpoint = Isometry3::from_parts(Vector3::new(0.1, 0.2, 0.5).into(), k_s);
    let pose = Isometry3::from_parts(Vector3::new(0.13, 0.2, 0.48).into(), rotated_back(0.15));
    let desired = Vector6::new(3.0, 0.0, 4.0, 0.0, 0.0, -2.0);
    let s = rho.shaping(&pose, &setpoint, &desired);
    // Δp = (−0.03, 0, 0.02), f̂ = (0.6, 0, 0.8): s_t = −0.018 + 0.016 = −0.002.
    assert_relative_eq!(s.translational_overshoot, -0.002, epsilon = 1e-15);
    assert_eq!(s.translational, 1.0);
    assert_relative_eq!(s.rotational_overshoot, 0.1, max_relative = 1e-12);
    assert_relative_eq!(
        s.rotational,
        0.5 * (1.0 + (PI * 0.1 / 0.25).cos()),
        epsilon = 1e-12
    );
    assert_eq!(s.fault, None);
    assert_eq!(
        s.vector(),
        Vector6::new(1.0, 1.0, 1.0, s.rotational, s.rotational, s.rotational)
    );
}

/// Each kind of bad input switches off exactly the part it feeds and names its fault.
#[test]
fn each_non_finite_input_switches_off_its_part() {
    let rho = shaping();
    let good = Isometry3::translation(0.0, 0.0, 0.6);
    let sp = Isometry3::identity();
    let f = Vector6::repeat(1.0);
    let mut bad_f = f;
    bad_f[1] = f64::NAN;
    let mut bad_sp_t = sp;
    bad_sp_t.translation.vector.z = f64::INFINITY;
    let mut bad_sp_r = sp;
    bad_sp_r.rotation =
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    let mut bad_pose_r = good;
    bad_pose_r.rotation = bad_sp_r.rotation;
    let cases = [
        (good, sp, bad_f, (0.0, 1.0), Fault::NonFiniteReference),
        (good, bad_sp_t, f, (0.0, 1.0), Fault::NonFiniteReference),
        (good, bad_sp_r, f, (1.0, 0.0), Fault::NonFiniteReference),
        (bad_pose_r, sp, f, (1.0, 0.0), Fault::NonFiniteKinematics),
    ];
    for (pose, setpoint, desired, (t, r), fault) in cases {
        let s = rho.shaping(&pose, &setpoint, &desired);
        assert_eq!((s.translational, s.rotational), (t, r), "{fault:?}");
        assert_eq!(s.fault, Some(fault));
        if t == 0.0 {
            assert_eq!(s.translational_overshoot, f64::INFINITY);
        } else {
            assert_eq!(s.rotational_overshoot, f64::INFINITY);
        }
    }
}
