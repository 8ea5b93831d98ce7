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
