//! Random dense matrices: symmetric positive (semi-)definite, skew-symmetric.

use nalgebra::{DMatrix, DVector};
use proptest::collection::vec as pvec;
use proptest::prelude::*;

use super::{check_range, log_uniform};
use crate::error::VerifyError;

/// A random rotation of `Rⁿ` as a product of `n(n−1)/2` Givens rotations with angles in
/// `[−π, π]` (it shrinks to the identity as the angles shrink to zero).
fn givens_product(n: usize, angles: &[f64]) -> DMatrix<f64> {
    let mut q = DMatrix::<f64>::identity(n, n);
    let mut k = 0;
    for i in 0..n {
        for j in i + 1..n {
            let (s, c) = angles[k].sin_cos();
            k += 1;
            for r in 0..n {
                let (a, b) = (q[(r, i)], q[(r, j)]);
                q[(r, i)] = c * a - s * b;
                q[(r, j)] = s * a + c * b;
            }
        }
    }
    q
}

/// `Q diag(λ) Qᵀ`, exactly symmetric.
fn rotate_diagonal(q: &DMatrix<f64>, lambda: &[f64]) -> DMatrix<f64> {
    let n = lambda.len();
    let mut m = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let v: f64 = (0..n).map(|k| q[(i, k)] * lambda[k] * q[(j, k)]).sum();
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// Symmetric positive definite `n×n` matrices with eigenvalues log-uniform in
/// `[smallest, largest]` (so the condition number is at most `largest/smallest`), rotated by
/// a random product of Givens rotations.
///
/// # Errors
/// [`VerifyError::InvalidParameter`] unless `0 < smallest ≤ largest < ∞`.
///
/// # Example
/// ```
/// use proptest::strategy::{Strategy, ValueTree};
/// use proptest::test_runner::TestRunner;
/// let s = phorce_verify::strategies::spd_matrix(3, 1.0, 100.0).unwrap();
/// let m = s.new_tree(&mut TestRunner::deterministic()).unwrap().current();
/// let eig = m.symmetric_eigenvalues();
/// assert!(eig.min() >= 1.0 - 1e-9 && eig.max() <= 100.0 + 1e-9);
/// ```
pub fn spd_matrix(
    n: usize,
    smallest: f64,
    largest: f64,
) -> Result<impl Strategy<Value = DMatrix<f64>> + Clone, VerifyError> {
    check_range("spd_matrix eigenvalues", smallest, largest, false)?;
    let angles = pvec(
        -core::f64::consts::PI..=core::f64::consts::PI,
        n * n.saturating_sub(1) / 2,
    );
    Ok((angles, pvec(0.0..=1.0, n)).prop_map(move |(a, s)| {
        let lambda: Vec<f64> = s
            .iter()
            .map(|&s| log_uniform(smallest, largest, s))
            .collect();
        rotate_diagonal(&givens_product(n, &a), &lambda)
    }))
}

/// Symmetric positive semi-definite `n×n` matrices of rank `n − zeros` for a random number of
/// zero eigenvalues in `0..=max_zeros`; the others are uniform in `[0, largest]`.
///
/// # Errors
/// [`VerifyError::InvalidParameter`] unless `largest` is finite and `≥ 0`.
pub fn psd_matrix(
    n: usize,
    max_zeros: usize,
    largest: f64,
) -> Result<impl Strategy<Value = DMatrix<f64>> + Clone, VerifyError> {
    check_range("psd_matrix largest eigenvalue", 0.0, largest, true)?;
    let angles = pvec(
        -core::f64::consts::PI..=core::f64::consts::PI,
        n * n.saturating_sub(1) / 2,
    );
    let zeros = 0..=max_zeros.min(n);
    Ok(
        (angles, pvec(0.0..=largest, n), zeros).prop_map(move |(a, mut lambda, z)| {
            for l in lambda.iter_mut().take(z) {
                *l = 0.0;
            }
            rotate_diagonal(&givens_product(n, &a), &lambda)
        }),
    )
}

/// Skew-symmetric `n×n` matrices with entries uniform in `[−magnitude, magnitude]`.
///
/// # Errors
/// [`VerifyError::InvalidParameter`] unless `magnitude` is finite and `≥ 0`.
pub fn skew_matrix(
    n: usize,
    magnitude: f64,
) -> Result<impl Strategy<Value = DMatrix<f64>> + Clone, VerifyError> {
    check_range("skew_matrix magnitude", 0.0, magnitude, true)?;
    Ok(
        pvec(-magnitude..=magnitude, n * n.saturating_sub(1) / 2).prop_map(move |v| {
            let mut m = DMatrix::zeros(n, n);
            let mut k = 0;
            for i in 0..n {
                for j in i + 1..n {
                    m[(i, j)] = v[k];
                    m[(j, i)] = -v[k];
                    k += 1;
                }
            }
            m
        }),
    )
}

/// Vectors of `n` entries in `[−magnitude, magnitude]`, uniform mixed with sparse,
/// axis-aligned, extreme and boundary cases ([`super::mixed`]).
///
/// # Errors
/// [`VerifyError::InvalidParameter`] unless `magnitude` is finite and `≥ 0`.
pub fn vector(
    n: usize,
    magnitude: f64,
) -> Result<impl Strategy<Value = DVector<f64>> + Clone, VerifyError> {
    check_range("vector magnitude", 0.0, magnitude, true)?;
    Ok(super::mixed(n, magnitude).prop_map(DVector::from_vec))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::test_runner::{Config, RngSeed, TestRunner};

    fn runner() -> TestRunner {
        TestRunner::new(Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(7),
            failure_persistence: None,
            ..Config::default()
        })
    }

    #[test]
    fn spd_eigenvalues_stay_in_range() {
        let s = spd_matrix(5, 0.5, 50.0).unwrap();
        runner()
            .run(&s, |m| {
                assert_eq!(m, m.transpose());
                let e = m.clone().symmetric_eigenvalues();
                // Rotation round-off: a few ulps of the largest eigenvalue.
                prop_assert!(e.min() >= 0.5 - 1e-12 * 50.0 && e.max() <= 50.0 * (1.0 + 1e-12));
                Ok(())
            })
            .unwrap();
    }

    #[test]
    fn psd_and_skew_have_their_structure() {
        let p = psd_matrix(4, 2, 3.0).unwrap();
        runner()
            .run(&p, |m| {
                prop_assert!(m.clone().symmetric_eigenvalues().min() >= -1e-12 * 3.0);
                Ok(())
            })
            .unwrap();
        let s = skew_matrix(4, 2.0).unwrap();
        runner()
            .run(&s, |m| {
                prop_assert_eq!(&m, &(-m.transpose()));
                Ok(())
            })
            .unwrap();
    }

    #[test]
    fn bad_ranges_are_refused() {
        assert!(spd_matrix(2, 0.0, 1.0).is_err());
        assert!(spd_matrix(2, 2.0, 1.0).is_err());
        assert!(skew_matrix(2, f64::NAN).is_err());
    }
}
