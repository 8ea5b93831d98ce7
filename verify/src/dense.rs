//! Small dense helpers: nalgebra ↔ faer, symmetric eigenvalues.

use faer::{Mat, Side};
use nalgebra::DMatrix;

use crate::error::VerifyError;

/// A faer copy of a nalgebra matrix.
pub(crate) fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// The eigenvalues (ascending) of the symmetric part `(M + Mᵀ)/2` of a square matrix.
pub(crate) fn symmetric_eigenvalues(m: &Mat<f64>, what: &str) -> Result<Vec<f64>, VerifyError> {
    let n = m.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let s = Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    s.self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| VerifyError::Numerical {
            what: format!("the symmetric eigenvalues of {what}"),
        })
}

/// The largest absolute entry.
pub(crate) fn max_abs(m: &Mat<f64>) -> f64 {
    let mut a = 0.0_f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            a = a.max(m[(i, j)].abs());
        }
    }
    a
}
