//! Unit tests of the damping designs (kept beside the code, in a child module file).
use super::*;
use approx::assert_relative_eq;
use nalgebra::{DMatrix, Dyn, Matrix6x3, SMatrix, U7};

type Matrix7 = SMatrix<f64, 7, 7>;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};

fn design(zeta: f64) -> CriticalDamping {
    CriticalDamping::try_new(CriticalDampingParams {
        damping_ratio: zeta,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn validation_names_fields() {
    let err = CriticalDamping::try_new(CriticalDampingParams {
        damping_ratio: -1.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "damping.damping_ratio must be in [0, inf) (got -1)"
    );
    let err = CriticalDamping::try_new(CriticalDampingParams {
        min_inverse_inertia: 0.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "damping.min_inverse_inertia must be in (0, inf) (got 0)"
    );
    let mut d = Matrix6::identity();
    d[(5, 5)] = -2.0;
    assert!(matches!(
        ConstantDamping::try_new(d),
        Err(ControlError::NotPositiveSemiDefinite {
            field: "damping.constant",
            ..
        })
    ));
    assert!(ConstantDamping::diagonal(Vector6::zeros()).is_ok());
}

/// Diagonal Λ and K: D is diagonal with D_ii = 2ζ√(k_i Λ_i). J = I, M = Λ gives
/// J M⁻¹ Jᵀ = Λ⁻¹. Tolerance: two 6×6 eigen-decompositions, ~1e-14 relative.
#[test]
fn diagonal_case_is_two_zeta_sqrt_k_lambda() {
    let lambda = Vector6::new(3.0, 5.0, 8.0, 0.1, 0.05, 0.02);
    let k = Vector6::new(1500.0, 1000.0, 800.0, 200.0, 150.0, 100.0);
    for zeta in [1.0, 0.7] {
        let mut d = Matrix6::zeros();
        let status = design(zeta).design_into(
            &Matrix6::from_diagonal(&k),
            &Matrix6::identity(),
            &Matrix6::from_diagonal(&lambda),
            &mut DampingScratch::new(U6),
            &mut d,
        );
        assert_eq!(status, DampingStatus::Exact);
        let expected = k.zip_map(&lambda, |k, l| 2.0 * zeta * (k * l).sqrt());
        assert_relative_eq!(
            d,
            Matrix6::from_diagonal(&expected),
            epsilon = 1e-10 * 200.0
        );
    }
}

#[test]
fn cholesky_path_agrees_with_mass_path_and_dyn_with_const() {
    let j = SMatrix::<f64, 6, 7>::from_fn(|r, c| ((r * 7 + c) as f64 * 0.37).sin());
    let l = Matrix7::from_fn(|r, c| {
        if r >= c {
            0.2 + ((r + 2 * c) as f64).cos().abs()
        } else {
            0.0
        }
    });
    let m = l * l.transpose();
    let k = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0));
    let dd = design(1.0);
    let mut d1 = Matrix6::zeros();
    let mut d2 = Matrix6::zeros();
    let mut d3 = Matrix6::zeros();
    dd.design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut d1);
    let chol = Cholesky::new(m).unwrap();
    dd.design_with_cholesky_into(&k, &j, &chol, &mut DampingScratch::new(U7), &mut d2);
    let jd = OMatrix::<f64, U6, Dyn>::from_column_slice_generic(U6, Dyn(7), j.as_slice());
    let md = DMatrix::from_column_slice(7, 7, m.as_slice());
    dd.design_into(&k, &jd, &md, &mut DampingScratch::new(Dyn(7)), &mut d3);
    assert_relative_eq!(d1, d2, max_relative = 1e-10);
    assert_relative_eq!(d1, d3, max_relative = 1e-10);
}

#[test]
fn singular_jacobians_give_finite_psd_damping() {
    let k = Matrix6::from_diagonal_element(1000.0);
    let m = Matrix7::identity();
    let dd = design(1.0);
    let mut scratch = DampingScratch::new(U7);
    // Zero Jacobian (every direction singular), and a rank-3 Jacobian.
    let mut rank3 = SMatrix::<f64, 6, 7>::zeros();
    rank3[(0, 0)] = 1.0;
    rank3[(1, 1)] = 1.0;
    rank3[(2, 2)] = 1.0;
    for j in [SMatrix::<f64, 6, 7>::zeros(), rank3] {
        let mut d = Matrix6::zeros();
        let status = dd.design_into(&k, &j, &m, &mut scratch, &mut d);
        assert!(
            matches!(status, DampingStatus::Regularised { .. }),
            "{status:?}"
        );
        assert!(all_finite(d.as_slice()));
        assert!(d.symmetric_eigenvalues().min() >= 0.0);
        // Floored directions: d = 2√(k / s_min) = 2√(1000 / 1e-4).
        assert_relative_eq!(
            d[(5, 5)],
            2.0 * (1000.0f64 / 1e-4).sqrt(),
            max_relative = 1e-9
        );
    }
}

#[test]
fn bad_data_keeps_previous_design() {
    let k = Matrix6::from_diagonal_element(1000.0);
    let dd = design(1.0);
    let mut scratch = DampingScratch::new(U6);
    let previous = Matrix6::from_diagonal_element(7.0);
    let mut d = previous;
    let mut m = Matrix6::identity();
    m[(3, 3)] = -1.0;
    let s = dd.design_into(&k, &Matrix6::identity(), &m, &mut scratch, &mut d);
    assert_eq!(s, DampingStatus::MassNotPositiveDefinite { pivot: 3 });
    assert_eq!(d, previous);
    let mut j = Matrix6::identity();
    j[(2, 4)] = f64::NAN;
    let s = dd.design_into(&k, &j, &Matrix6::identity(), &mut scratch, &mut d);
    assert_eq!(s, DampingStatus::Kept(Fault::NonFiniteKinematics));
    assert_eq!(d, previous);
    let mut bad_k = k;
    bad_k[(0, 0)] = f64::INFINITY;
    let s = dd.design_into(
        &bad_k,
        &Matrix6::identity(),
        &Matrix6::identity(),
        &mut scratch,
        &mut d,
    );
    assert_eq!(s, DampingStatus::Kept(Fault::NonFiniteReference));
    // A non-finite previous design is replaced by zero, never kept.
    d[(1, 1)] = f64::NAN;
    dd.design_into(
        &bad_k,
        &Matrix6::identity(),
        &Matrix6::identity(),
        &mut scratch,
        &mut d,
    );
    assert_eq!(d, Matrix6::zeros());
}

#[test]
fn three_joint_example_regularises() {
    let j = Matrix6x3::<f64>::identity();
    let mut d = Matrix6::zeros();
    let s = design(1.0).design_into(
        &Matrix6::from_diagonal_element(100.0),
        &j,
        &nalgebra::Matrix3::from_diagonal_element(2.0),
        &mut DampingScratch::new(nalgebra::U3),
        &mut d,
    );
    assert!(matches!(s, DampingStatus::Regularised { count: 3, .. }));
}

fn config() -> Config {
    Config {
        cases: 128,
        rng_seed: RngSeed::Fixed(0xda_3b1e),
        failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
            "proptest-regressions",
        ))),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// Random SPD M (= LLᵀ + 0.1 I), random J (entries in [-1, 1]), K SPD: D is symmetric
    /// PSD and, when no regularisation was needed, D A D = 4ζ²K (double diagonalisation).
    ///
    /// Tolerances: eigen-solver and products in f64 with cond(A) ≤ ~1e8 for unregularised
    /// cases; relative 1e-6 of ‖K‖ for the identity, PSD to -1e-9·‖D‖.
    #[test]
    fn random_design_is_psd_and_satisfies_dad(
        jv in proptest::collection::vec(-1.0f64..1.0, 42),
        lv in proptest::collection::vec(-1.0f64..1.0, 49),
        kd in proptest::collection::vec(10.0f64..2000.0, 6),
        zeta in 0.2f64..2.0,
    ) {
        let j = SMatrix::<f64, 6, 7>::from_column_slice(&jv);
        let l = Matrix7::from_column_slice(&lv);
        let m = l * l.transpose() + Matrix7::identity() * 0.1;
        let r = SMatrix::<f64, 6, 6>::from_fn(|a, b| ((a * 6 + b) as f64 * kd[0]).sin());
        let k = Matrix6::from_diagonal(&Vector6::from_column_slice(&kd)) + r * r.transpose();
        let mut d = Matrix6::zeros();
        let status = design(zeta).design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut d);
        prop_assert!(status.is_designed());
        prop_assert!(all_finite(d.as_slice()));
        prop_assert!((d - d.transpose()).amax() == 0.0);
        prop_assert!(d.symmetric_eigenvalues().min() >= -1e-9 * d.amax());
        if status == DampingStatus::Exact {
            let a = j * m.try_inverse().unwrap() * j.transpose();
            let lhs = d * a * d;
            prop_assert!((lhs - k * (4.0 * zeta * zeta)).amax() <= 1e-6 * k.amax() * 4.0 * zeta * zeta,
                "DAD = {lhs}, 4ζ²K = {}", k * (4.0 * zeta * zeta));
        }
    }
}

/// The two-eigendecomposition reference `D = 2ζ Λ^½ (A^½ K A^½)^½ Λ^½` (Albu-Schäffer et al.
/// 2003), computed directly from `A = J M⁻¹ Jᵀ` with nalgebra's dense inverse and eigen-solver,
/// independently of the design under test (for unregularised `A` only).
fn double_diagonalisation_reference(
    k: &Matrix6<f64>,
    j: &SMatrix<f64, 6, 7>,
    m: &Matrix7,
    zeta: f64,
) -> Matrix6<f64> {
    let a = j * m.try_inverse().unwrap() * j.transpose();
    let a = (a + a.transpose()) * 0.5;
    let ea = a.symmetric_eigen();
    let u = &ea.eigenvectors;
    let sqrt_a = u * Matrix6::from_diagonal(&ea.eigenvalues.map(f64::sqrt)) * u.transpose();
    let sqrt_lambda =
        u * Matrix6::from_diagonal(&ea.eigenvalues.map(|s| 1.0 / s.sqrt())) * u.transpose();
    let b = sqrt_a * k * sqrt_a;
    let eb = ((b + b.transpose()) * 0.5).symmetric_eigen();
    let v = &eb.eigenvectors;
    let sqrt_b =
        v * Matrix6::from_diagonal(&eb.eigenvalues.map(|x| x.max(0.0).sqrt())) * v.transpose();
    sqrt_lambda * sqrt_b * sqrt_lambda * (2.0 * zeta)
}

/// Regression test of the one-eigendecomposition design (Cholesky of `A`, eigendecomposition
/// of `LᵀKL`) against the two-eigendecomposition formula it replaced, on the lwr3-like
/// diagonal stiffness and on random SPD stiffnesses, at random well-conditioned `(J, M)`.
///
/// Tolerance: 1e-10 of `‖D‖max`; both sides are backward stable with `cond(A) ≤ 1e3` here, so
/// they agree to ~1e-13.
#[test]
fn one_eigendecomposition_design_matches_double_diagonalisation() {
    let seed = 0x5eed_0007_u64;
    let mut rng = phorce_core::rng::SplitMix64::new(seed);
    let mut uniform = move || rng.uniform(-1.0, 1.0);
    let mut checked = 0;
    for case in 0..400 {
        let j = SMatrix::<f64, 6, 7>::from_fn(|_, _| uniform());
        let l = Matrix7::from_fn(|_, _| uniform());
        let m = l * l.transpose() + Matrix7::identity() * 0.5;
        let k = if case % 2 == 0 {
            Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0))
        } else {
            let r = Matrix6::from_fn(|_, _| uniform());
            Matrix6::from_diagonal(&Vector6::from_fn(|_, _| 100.0 + 900.0 * (1.0 + uniform())))
                + r * r.transpose() * 100.0
        };
        let a = j * m.try_inverse().unwrap() * j.transpose();
        let s = a.symmetric_eigenvalues();
        if s.max() / s.min() > 1e3 || s.min() < 1e-3 {
            continue;
        }
        let zeta = 0.5 + 0.5 * (1.0 + uniform());
        let mut d = Matrix6::zeros();
        let status = design(zeta).design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut d);
        assert_eq!(status, DampingStatus::Exact);
        let reference = double_diagonalisation_reference(&k, &j, &m, zeta);
        let err = (d - reference).amax();
        assert!(
            err <= 1e-10 * reference.amax(),
            "case {case}: |D − D_ref| = {err:e}, |D_ref| = {:e}",
            reference.amax()
        );
        checked += 1;
    }
    assert!(checked >= 100, "only {checked} well-conditioned cases");
}

/// Near the floor the two paths meet continuously: an `A` with its smallest eigenvalue just
/// above `s_min` (one-eigendecomposition path) and just below it (floored path) give designs
/// that differ only by the tiny change of `A`.
#[test]
fn design_is_continuous_across_the_floor() {
    let dd = design(1.0);
    let k = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0));
    let q = Matrix6::from_fn(|r, c| ((r * 6 + c) as f64 * 0.71).sin())
        .qr()
        .q();
    let floor = dd.min_inverse_inertia();
    let mut designs = Vec::new();
    for s_min in [floor * (1.0 + 1e-9), floor * (1.0 - 1e-9)] {
        let s = Vector6::new(s_min, 0.3, 0.7, 2.0, 5.0, 9.0);
        let a = q * Matrix6::from_diagonal(&s) * q.transpose();
        let mut d = Matrix6::zeros();
        let status = dd.design_from_inverse_inertia_into(&k, &a, &mut d);
        designs.push((status, d));
    }
    assert_eq!(designs[0].0, DampingStatus::Exact);
    assert!(
        matches!(designs[1].0, DampingStatus::Regularised { count: 1, .. }),
        "{:?}",
        designs[1].0
    );
    let err = (designs[0].1 - designs[1].1).amax();
    assert!(err <= 1e-6 * designs[0].1.amax(), "jump {err:e}");
}

/// The regularised path against the floored two-eigendecomposition formula computed directly:
/// `Ā = U max(S, s_min) Uᵀ`, `D = 2ζ Λ̄^½ (Ā^½ K Ā^½)^½ Λ̄^½`, on rank-deficient and
/// near-singular Jacobians. Tolerance: 1e-10 of `‖D‖max` (cond(Ā) ≤ 1e5 with the floor, both
/// sides backward stable).
#[test]
fn regularised_design_matches_the_floored_double_diagonalisation() {
    let seed = 0x5eed_0008_u64;
    let mut rng = phorce_core::rng::SplitMix64::new(seed);
    let mut uniform = move || rng.uniform(-1.0, 1.0);
    let dd = design(1.0);
    let floor = dd.min_inverse_inertia();
    let mut regularised = 0;
    for case in 0..200 {
        // J of rank 3..5 plus a small full-rank part: eigenvalues of A straddle the floor.
        let rank = 3 + case % 3;
        let b = SMatrix::<f64, 6, 7>::from_fn(|_, _| uniform());
        let mut j = b;
        for r in rank..6 {
            let row = j.row(r % rank) * uniform() + j.row((r + 1) % rank) * uniform();
            j.set_row(r, &row);
        }
        j += SMatrix::<f64, 6, 7>::from_fn(|_, _| uniform())
            * 10f64.powf(-1.0 - 3.0 * (1.0 + uniform()));
        let l = Matrix7::from_fn(|_, _| uniform());
        let m = l * l.transpose() + Matrix7::identity() * 0.5;
        let k = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0));
        let mut d = Matrix6::zeros();
        let status = dd.design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut d);
        let a = j * m.try_inverse().unwrap() * j.transpose();
        let ea = ((a + a.transpose()) * 0.5).symmetric_eigen();
        let s = ea.eigenvalues.map(|s| s.max(floor));
        let u = &ea.eigenvectors;
        let sqrt_a = u * Matrix6::from_diagonal(&s.map(f64::sqrt)) * u.transpose();
        let sqrt_lambda = u * Matrix6::from_diagonal(&s.map(|s| 1.0 / s.sqrt())) * u.transpose();
        let eb = (sqrt_a * k * sqrt_a).symmetric_eigen();
        let v = &eb.eigenvectors;
        let sqrt_b =
            v * Matrix6::from_diagonal(&eb.eigenvalues.map(|x| x.max(0.0).sqrt())) * v.transpose();
        let reference = sqrt_lambda * sqrt_b * sqrt_lambda * 2.0;
        let err = (d - reference).amax();
        assert!(
            err <= 1e-10 * reference.amax(),
            "case {case} ({status:?}): |D − D_ref| = {err:e}, |D_ref| = {:e}",
            reference.amax()
        );
        if matches!(status, DampingStatus::Regularised { .. }) {
            regularised += 1;
        }
    }
    assert!(regularised >= 50, "only {regularised} regularised cases");
}

/// The warm start changes the cost, not the design: along a smooth 1 kHz path of `J`, `M`
/// (1200 ticks, into and out of the regularised region around a near rank drop of `J` at
/// t = 0.6 s), one carried scratch gives the same status as a fresh scratch at every tick, the
/// same `D_x` to `30 ε κ(Ā)` of `‖D_x‖max` (`κ(Ā)` the condition number of the floored
/// `J M⁻¹ Jᵀ`, 240 to 5e4 here: the relative sensitivity of `D_x` to `A`; observed
/// `≤ 10 ε κ`), and on the exact path `D A D = 4K` to the same tolerance (observed `≤ ε κ` warm,
/// `≤ 10 ε κ` fresh).
#[test]
fn warm_started_design_equals_a_fresh_design_along_a_path() {
    let dd = design(1.0);
    let k = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0));
    let mut carried = DampingScratch::new(U7);
    let (mut regularised, mut exact) = (0, 0);
    for tick in 0..1200 {
        let t = tick as f64 * 1e-3;
        // Diagonally dominant, its sixth row fading to 0.002 at t = 0.6 s.
        let j = SMatrix::<f64, 6, 7>::from_fn(|r, c| {
            let diagonal = if r == c { 1.0 + 0.2 * r as f64 } else { 0.0 };
            let x = diagonal + 0.2 * ((r * 7 + c) as f64 * 0.71 + 0.4 * t * (1.0 + c as f64)).sin();
            if r == 5 {
                x * (0.002 + 0.02 * (t - 0.6).abs())
            } else {
                x
            }
        });
        let b = Matrix7::from_fn(|r, c| ((r * 7 + c) as f64 * 0.29 + 0.3 * t).cos() * 0.4);
        let m = b * b.transpose() + Matrix7::identity() * 0.5;
        let (mut warm_d, mut fresh_d) = (Matrix6::zeros(), Matrix6::zeros());
        let warm = dd.design_into(&k, &j, &m, &mut carried, &mut warm_d);
        let fresh = dd.design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut fresh_d);
        match (warm, fresh) {
            (DampingStatus::Exact, DampingStatus::Exact) => exact += 1,
            (
                DampingStatus::Regularised { count: a, .. },
                DampingStatus::Regularised { count: b, .. },
            ) if a == b => regularised += 1,
            other => panic!("tick {tick}: statuses differ: {other:?}"),
        }
        let y = m
            .cholesky()
            .unwrap()
            .l()
            .solve_lower_triangular(&j.transpose())
            .unwrap();
        let s = (y.transpose() * y).symmetric_eigenvalues();
        let kappa = s.max() / s.min().max(dd.min_inverse_inertia());
        let err = (warm_d - fresh_d).amax() / fresh_d.amax();
        // Relative sensitivity of D_x to A is about κ(Ā); both solvers are backward stable.
        let tol = 30.0 * f64::EPSILON * kappa;
        assert!(
            err <= tol,
            "tick {tick}: |D_warm − D_fresh| = {err:e} of ‖D‖ (tolerance {tol:e})"
        );
        if warm == DampingStatus::Exact {
            // D A D = 4ζ² K: the warm design is as exact as the fresh one (observed: more).
            let a = y.transpose() * y;
            let residual = (warm_d * a * warm_d - k * 4.0).amax() / k.amax();
            assert!(
                residual <= tol,
                "tick {tick}: |D A D − 4K| = {residual:e} of ‖K‖"
            );
        }
    }
    // Both paths were exercised, so the comparison covers each warm basis.
    assert!(
        exact > 100 && regularised > 100,
        "exact {exact}, regularised {regularised}"
    );
}
