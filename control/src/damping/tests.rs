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
