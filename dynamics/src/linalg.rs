//! Small allocation-free dense kernels on joint-space matrices.

use crate::error::DynamicsError;
use nalgebra::{DefaultAllocator, Dim, Matrix, OMatrix, StorageMut, U1, allocator::Allocator};

/// Cholesky factorisation `A = L Lᵀ` in place: the lower triangle of `a` becomes `L`, the
/// strict upper triangle is zeroed. Only the lower triangle of `a` is read.
///
/// # Errors
///
/// [`DynamicsError::NotPositiveDefinite`] with the failing pivot (`a` is then partly
/// overwritten).
///
/// # Allocation
///
/// None.
pub fn cholesky_in_place<D: Dim>(a: &mut OMatrix<f64, D, D>) -> Result<(), DynamicsError>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(DynamicsError::NotPositiveDefinite { index: j, pivot: d });
        }
        let l_jj = d.sqrt();
        a[(j, j)] = l_jj;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / l_jj;
        }
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place (`b` becomes `x`) with the factor of [`cholesky_in_place`].
///
/// # Panics
///
/// If `b` does not have as many rows as `l`.
///
/// # Allocation
///
/// None.
pub fn cholesky_solve_in_place<D: Dim, S>(l: &OMatrix<f64, D, D>, b: &mut Matrix<f64, D, U1, S>)
where
    S: StorageMut<f64, D, U1>,
    DefaultAllocator: Allocator<D, D>,
{
    let n = l.nrows();
    assert_eq!(
        b.nrows(),
        n,
        "cholesky_solve_in_place: b has the wrong size"
    );
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

    #[test]
    fn solves_spd_systems_and_refuses_indefinite() {
        let a = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let mut l = a;
        cholesky_in_place(&mut l).unwrap();
        let mut x = Vector3::new(1.0, -2.0, 0.5);
        cholesky_solve_in_place(&l, &mut x);
        assert!((a * x - Vector3::new(1.0, -2.0, 0.5)).norm() < 1e-14);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let err = cholesky_in_place(&mut bad).unwrap_err();
        assert!(matches!(
            err,
            DynamicsError::NotPositiveDefinite { index: 1, .. }
        ));
        let _ = DVector::<f64>::zeros(2);
    }
}
