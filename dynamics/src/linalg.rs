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
/// # Panics
///
/// If `a` is not square (a programmer error).
///
/// # Allocation
///
/// None.
pub fn cholesky_in_place<D: Dim>(a: &mut OMatrix<f64, D, D>) -> Result<(), DynamicsError>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = a.nrows();
    assert_eq!(a.ncols(), n, "cholesky_in_place: a is not square");
    // Left-looking, column by column on the column-major storage: column j takes the axpy
    // updates of the columns k < j (contiguous, so they vectorise), then one square root and
    // one reciprocal (multiplications instead of n − j − 1 divisions on the latency chain).
    let s = a.as_mut_slice();
    for j in 0..n {
        let (done, rest) = s.split_at_mut(j * n);
        let col_j = &mut rest[j..n];
        for k in 0..j {
            let col_k = &done[k * n + j..k * n + n];
            let l_jk = col_k[0];
            for (x, l) in col_j.iter_mut().zip(col_k) {
                *x -= l * l_jk;
            }
        }
        let d = col_j[0];
        if !(d > 0.0 && d.is_finite()) {
            return Err(DynamicsError::NotPositiveDefinite { index: j, pivot: d });
        }
        let l_jj = d.sqrt();
        let inv = 1.0 / l_jj;
        col_j[0] = l_jj;
        for x in &mut col_j[1..] {
            *x *= inv;
        }
        rest[..j].fill(0.0);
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
    // Each pivot's reciprocal does not depend on the substitution chain, so its division
    // runs beside it instead of on it (the chain is then multiply-adds only).
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s * (1.0 / l[(i, i)]);
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s * (1.0 / l[(i, i)]);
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

    /// `L Lᵀ = A` to round-off on random SPD matrices of sizes 1 to 9, `L` lower triangular
    /// with a positive diagonal and a zero strict upper triangle, the upper triangle of `A`
    /// not read, and `Const` equal to `Dyn` bit for bit. Tolerance: `n ε ‖A‖max` per entry
    /// (backward stability of Cholesky, Higham 2002, thm. 10.3), with a factor 4 of margin.
    #[test]
    fn factors_random_spd_matrices_to_round_off() {
        let seed = 0xc401_u64;
        let mut rng = phorce_core::rng::SplitMix64::new(seed);
        let mut uniform = move || rng.uniform(-1.0, 1.0);
        for n in 1..=9 {
            for _ in 0..20 {
                let b = DMatrix::from_fn(n, n, |_, _| uniform());
                let a = &b * b.transpose() + DMatrix::identity(n, n) * 0.1;
                let mut l = a.clone();
                // Garbage in the strict upper triangle must not be read.
                for j in 1..n {
                    for i in 0..j {
                        l[(i, j)] = f64::NAN;
                    }
                }
                cholesky_in_place(&mut l).unwrap();
                for j in 0..n {
                    assert!(l[(j, j)] > 0.0);
                    for i in 0..j {
                        assert_eq!(l[(i, j)], 0.0);
                    }
                }
                let err = (&l * l.transpose() - &a).amax();
                let tol = 4.0 * n as f64 * f64::EPSILON * a.amax();
                assert!(err <= tol, "n = {n}: |L Lᵀ − A| = {err:e} > {tol:e}");
                if n == 7 {
                    let mut lc = nalgebra::SMatrix::<f64, 7, 7>::from_column_slice(a.as_slice());
                    cholesky_in_place(&mut lc).unwrap();
                    assert_eq!(lc.as_slice(), l.as_slice());
                }
            }
        }
    }
}
