//! Primitive blocks for tests and teaching: masses and inertias, springs, dampers, sources,
//! and the bond that joins two junctions.
//!
//! Each is generic over its port space `S`, with its dimension fixed by the space (`new`) or
//! given at run time for `Dyn` spaces (`with_dim`). Parameters are checked at construction
//! (`try_*` constructors return [`crate::CoreError::InvalidParameter`]; the others panic with
//! the same message, for literals in examples and tests).

mod bond;
mod damper;
mod mass;
mod source;
mod spring;

pub use bond::Bond;
pub use damper::Damper;
pub use mass::{Inertia, Mass};
pub use source::{EffortSource, FlowSource};
pub use spring::Spring;

use crate::error::CoreError;

/// Checks `value > 0` and finite.
pub(crate) fn positive(name: &str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::InvalidParameter {
            name: name.into(),
            requirement: "must be finite and > 0".into(),
            value,
        })
    }
}

/// Checks `value ≥ 0` and finite.
pub(crate) fn non_negative(name: &str, value: f64) -> Result<f64, CoreError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CoreError::InvalidParameter {
            name: name.into(),
            requirement: "must be finite and >= 0".into(),
            value,
        })
    }
}

/// Checks that a square matrix is symmetric and positive definite (`strict`) or positive
/// semi-definite; returns the smallest eigenvalue in the error.
pub(crate) fn check_spd(
    name: &str,
    m: &nalgebra::DMatrix<f64>,
    strict: bool,
) -> Result<(), CoreError> {
    let n = m.nrows();
    let bad = |requirement: &str, value: f64| CoreError::InvalidParameter {
        name: name.into(),
        requirement: requirement.into(),
        value,
    };
    if m.ncols() != n {
        return Err(bad("must be square; number of columns", m.ncols() as f64));
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(bad("must be finite; found", f64::NAN));
    }
    let asym = (m - m.transpose()).abs().max();
    if asym > 1e-12 * m.abs().max().max(1.0) {
        return Err(bad("must be symmetric; largest asymmetry", asym));
    }
    let min = m.clone().symmetric_eigenvalues().min();
    if (strict && min <= 0.0) || (!strict && min < -1e-12 * m.abs().max().max(1.0)) {
        let req = if strict {
            "must be positive definite; smallest eigenvalue"
        } else {
            "must be positive semi-definite; smallest eigenvalue"
        };
        return Err(bad(req, min));
    }
    Ok(())
}

/// `½ xᵀQx` for a symmetric `Q` (the storage of an inertia with `Q = M⁻¹`, of a spring with
/// `Q = K`).
pub(crate) fn quadratic_storage(q: &nalgebra::DMatrix<f64>, x: &[f64]) -> f64 {
    let n = q.nrows();
    let mut h = 0.0;
    for i in 0..n {
        for j in 0..n {
            h += x[i] * q[(i, j)] * x[j];
        }
    }
    0.5 * h
}

/// `∂(½ xᵀQx)/∂x = Qx` into `dh`.
pub(crate) fn quadratic_gradient(
    q: &nalgebra::DMatrix<f64>,
    x: &[f64],
    mut dh: nalgebra::DVectorViewMut<'_, f64>,
) {
    let n = q.nrows();
    for i in 0..n {
        dh[i] = (0..n).map(|j| q[(i, j)] * x[j]).sum();
    }
}
