//! Parameter checks shared by the environments' constructors.

use crate::error::DynamicsError;
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};

/// `value` must be finite and `> 0`.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, DynamicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            index: 0,
            value,
            reason: "must be finite and positive",
        })
    }
}

/// `value` must be finite and `≥ 0`.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, DynamicsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            index: 0,
            value,
            reason: "must be finite and non-negative",
        })
    }
}

/// `value` must be finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, DynamicsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            index: 0,
            value,
            reason: "must be finite",
        })
    }
}

/// Every component of `v` must be finite.
pub(crate) fn finite_vector(
    name: &'static str,
    v: &Vector3<f64>,
) -> Result<Vector3<f64>, DynamicsError> {
    for (index, &value) in v.iter().enumerate() {
        if !value.is_finite() {
            return Err(DynamicsError::InvalidParameter {
                name,
                index,
                value,
                reason: "must be finite",
            });
        }
    }
    Ok(*v)
}

/// `v` normalised; it must be finite and non-zero.
pub(crate) fn unit_vector(
    name: &'static str,
    v: &Vector3<f64>,
) -> Result<Vector3<f64>, DynamicsError> {
    finite_vector(name, v)?;
    let n = v.norm();
    if n > 1e-12 {
        Ok(v / n)
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            index: 0,
            value: n,
            reason: "must be a non-zero direction (its norm is given)",
        })
    }
}

/// Checks that a square matrix (column-major `values`, `n × n`) is finite and symmetric to a
/// relative `1e-9`, and that its smallest eigenvalue is `> 0` (`strict`) or `≥ −1e-12·‖A‖`.
fn symmetric_definite(
    name: &'static str,
    values: &[f64],
    n: usize,
    min_eigenvalue: f64,
    strict: bool,
) -> Result<(), DynamicsError> {
    let mut scale = 0.0_f64;
    for (index, &value) in values.iter().enumerate() {
        if !value.is_finite() {
            return Err(DynamicsError::InvalidParameter {
                name,
                index,
                value,
                reason: "must be finite",
            });
        }
        scale = scale.max(value.abs());
    }
    for c in 0..n {
        for r in 0..c {
            let (a, b) = (values[c * n + r], values[r * n + c]);
            if (a - b).abs() > 1e-9 * scale {
                return Err(DynamicsError::InvalidParameter {
                    name,
                    index: c * n + r,
                    value: a - b,
                    reason: "must be symmetric (the asymmetry A[r,c] − A[c,r] is given, index column-major)",
                });
            }
        }
    }
    let ok = if strict {
        min_eigenvalue > 0.0
    } else {
        min_eigenvalue >= -1e-12 * scale
    };
    if ok {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            index: 0,
            value: min_eigenvalue,
            reason: if strict {
                "must be positive definite (its smallest eigenvalue is given)"
            } else {
                "must be positive semi-definite (its smallest eigenvalue is given)"
            },
        })
    }
}

/// A symmetric positive definite 3×3 matrix (symmetrised exactly).
pub(crate) fn spd3(name: &'static str, m: &Matrix3<f64>) -> Result<Matrix3<f64>, DynamicsError> {
    let min = if m.iter().all(|v| v.is_finite()) {
        SymmetricEigen::new(0.5 * (m + m.transpose()))
            .eigenvalues
            .min()
    } else {
        f64::NAN
    };
    symmetric_definite(name, m.as_slice(), 3, min, true)?;
    Ok(0.5 * (m + m.transpose()))
}

/// A symmetric positive semi-definite 6×6 matrix (symmetrised exactly).
pub(crate) fn psd6(name: &'static str, m: &Matrix6<f64>) -> Result<Matrix6<f64>, DynamicsError> {
    let min = if m.iter().all(|v| v.is_finite()) {
        SymmetricEigen::new(0.5 * (m + m.transpose()))
            .eigenvalues
            .min()
    } else {
        f64::NAN
    };
    symmetric_definite(name, m.as_slice(), 6, min, false)?;
    Ok(0.5 * (m + m.transpose()))
}
