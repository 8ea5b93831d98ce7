//! Construction-time checks shared by the laws (crate-private).
//!
//! These run once, in `try_new`; they may allocate (a `DMatrix` for the eigenvalue check).

use nalgebra::{DMatrix, SMatrix, SVector};

use crate::error::ControlError;

/// Relative tolerance on `|a_ij - a_ji|` (scaled by `max(1, max |a_ij|)`) below which a matrix
/// counts as symmetric. 1e-9 admits matrices assembled by floating-point arithmetic (rotated
/// diagonals, products), whose asymmetry is a few ulps of the largest entry, and refuses any
/// matrix that is asymmetric by design.
pub(crate) const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// Checks that every entry is finite.
pub(crate) fn finite(field: &'static str, values: &[f64]) -> Result<(), ControlError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ControlError::NonFinite {
            field,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Checks a finite symmetric matrix and returns its symmetric part and smallest eigenvalue.
fn symmetric_min_eigenvalue<const N: usize>(
    field: &'static str,
    m: &SMatrix<f64, N, N>,
) -> Result<(SMatrix<f64, N, N>, f64), ControlError> {
    finite(field, m.as_slice())?;
    let scale = m.amax().max(1.0);
    let asymmetry = (m - m.transpose()).amax();
    if asymmetry > SYMMETRY_TOLERANCE * scale {
        return Err(ControlError::NotSymmetric { field, asymmetry });
    }
    let sym = (m + m.transpose()) * 0.5;
    let min = DMatrix::from_column_slice(N, N, sym.as_slice())
        .symmetric_eigenvalues()
        .min();
    Ok((sym, min))
}

/// Checks that `m` is symmetric positive definite; returns its exactly symmetric part.
pub(crate) fn spd<const N: usize>(
    field: &'static str,
    m: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, N, N>, ControlError> {
    let (sym, min_eigenvalue) = symmetric_min_eigenvalue(field, m)?;
    if min_eigenvalue > 0.0 {
        Ok(sym)
    } else {
        Err(ControlError::NotPositiveDefinite {
            field,
            min_eigenvalue,
        })
    }
}

/// Checks that `m` is symmetric positive semi-definite; returns its exactly symmetric part.
///
/// A smallest eigenvalue down to `-1e-12 * max(1, max |m_ij|)` counts as zero (round-off of
/// the eigen-solver on an exactly singular PSD matrix).
pub(crate) fn psd<const N: usize>(
    field: &'static str,
    m: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, N, N>, ControlError> {
    let (sym, min_eigenvalue) = symmetric_min_eigenvalue(field, m)?;
    if min_eigenvalue >= -1e-12 * m.amax().max(1.0) {
        Ok(sym)
    } else {
        Err(ControlError::NotPositiveSemiDefinite {
            field,
            min_eigenvalue,
        })
    }
}

/// Checks that every component is finite and non-negative (a diagonal PSD gain).
pub(crate) fn non_negative<const N: usize>(
    field: &'static str,
    v: &SVector<f64, N>,
) -> Result<(), ControlError> {
    finite(field, v.as_slice())?;
    match v.iter().position(|x| *x < 0.0) {
        Some(index) => Err(ControlError::Negative {
            field,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Checks `lo < x <= hi` (NaN is refused).
pub(crate) fn in_half_open(
    field: &'static str,
    x: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ControlError> {
    if x.is_nan() || x <= lo || x > hi {
        Err(ControlError::OutOfRange {
            field,
            expected,
            value: x,
        })
    } else {
        Ok(())
    }
}

/// Checks `0 < x < inf`.
pub(crate) fn positive_finite(field: &'static str, x: f64) -> Result<(), ControlError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(ControlError::OutOfRange {
            field,
            expected: "(0, inf)",
            value: x,
        })
    }
}

/// Checks `0 <= x < inf`.
pub(crate) fn non_negative_finite(field: &'static str, x: f64) -> Result<(), ControlError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(ControlError::OutOfRange {
            field,
            expected: "[0, inf)",
            value: x,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn spd_refuses_indefinite_and_names_field() {
        let m = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 2.0, -3.0));
        let err = spd("x.k", &m).unwrap_err();
        assert_eq!(
            err.to_string(),
            "x.k must be symmetric positive definite (smallest eigenvalue -3)"
        );
    }

    #[test]
    fn spd_refuses_asymmetric() {
        let mut m = Matrix3::identity();
        m[(0, 1)] = 0.5;
        assert!(matches!(
            spd("x.k", &m),
            Err(ControlError::NotSymmetric { field: "x.k", .. })
        ));
    }

    #[test]
    fn psd_accepts_singular_refuses_negative() {
        let m = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 0.0, 2.0));
        assert!(psd("d", &m).is_ok());
        assert!(spd("d", &m).is_err());
        let m = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, -1e-3, 2.0));
        assert!(matches!(
            psd("d", &m),
            Err(ControlError::NotPositiveSemiDefinite { .. })
        ));
    }

    #[test]
    fn finite_reports_index() {
        let err = finite("g", &[1.0, f64::NAN]).unwrap_err();
        assert!(matches!(err, ControlError::NonFinite { index: 1, .. }));
        assert_eq!(err.to_string(), "g must be finite (component 1 is NaN)");
    }

    #[test]
    fn ranges() {
        let pi = std::f64::consts::PI;
        assert!(in_half_open("phi", pi, 0.0, pi, "(0, pi]").is_ok());
        assert!(in_half_open("phi", 0.0, 0.0, pi, "(0, pi]").is_err());
        assert!(in_half_open("phi", 3.2, 0.0, pi, "(0, pi]").is_err());
        assert!(in_half_open("phi", f64::NAN, 0.0, pi, "(0, pi]").is_err());
        assert!(positive_finite("d", f64::INFINITY).is_err());
        assert!(non_negative_finite("d", 0.0).is_ok());
    }
}
