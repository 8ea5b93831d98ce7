//! A small in-place LU factorisation with partial pivoting, on caller-owned buffers.

/// Factorises the column-major `n × n` matrix `a` in place (`PA = LU`, unit lower `L`),
/// recording the row permutation in `perm`. Returns the index of a zero pivot, if any.
///
/// Golub & Van Loan, *Matrix Computations*, 4th ed., Algorithm 3.4.1.
pub(crate) fn lu_in_place(a: &mut [f64], n: usize, perm: &mut [usize]) -> Result<(), usize> {
    for (i, p) in perm.iter_mut().enumerate().take(n) {
        *p = i;
    }
    let scale = a
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for k in 0..n {
        let (mut piv, mut best) = (k, a[k * n + k].abs());
        for i in k + 1..n {
            let v = a[k * n + i].abs();
            if v > best {
                piv = i;
                best = v;
            }
        }
        if best <= 1e-300 * scale || !best.is_finite() {
            return Err(k);
        }
        if piv != k {
            perm.swap(k, piv);
            for j in 0..n {
                a.swap(j * n + k, j * n + piv);
            }
        }
        let d = a[k * n + k];
        for i in k + 1..n {
            a[k * n + i] /= d;
        }
        for j in k + 1..n {
            let f = a[j * n + k];
            if f != 0.0 {
                for i in k + 1..n {
                    a[j * n + i] -= a[k * n + i] * f;
                }
            }
        }
    }
    Ok(())
}

/// Solves `A z = b` in place in `b` with the factors of [`lu_in_place`]; `work` holds `n`
/// values.
pub(crate) fn lu_solve(a: &[f64], n: usize, perm: &[usize], b: &mut [f64], work: &mut [f64]) {
    for i in 0..n {
        work[i] = b[perm[i]];
    }
    for j in 0..n {
        let z = work[j];
        for i in j + 1..n {
            work[i] -= a[j * n + i] * z;
        }
    }
    for j in (0..n).rev() {
        work[j] /= a[j * n + j];
        let z = work[j];
        for i in 0..j {
            work[i] -= a[j * n + i] * z;
        }
    }
    b[..n].copy_from_slice(&work[..n]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_permuted_system() {
        // Column-major [[0, 2, 1], [1, 1, 0], [3, 0, 1]].
        let m = [0.0, 1.0, 3.0, 2.0, 1.0, 0.0, 1.0, 0.0, 1.0];
        let mut a = m;
        let mut perm = [0; 3];
        lu_in_place(&mut a, 3, &mut perm).unwrap();
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (0..3).map(|j| m[j * 3 + i] * x[j]).sum();
        }
        let mut w = [0.0; 3];
        lu_solve(&a, 3, &perm, &mut b, &mut w);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn reports_a_singular_pivot() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        let mut perm = [0; 2];
        assert_eq!(lu_in_place(&mut a, 2, &mut perm), Err(1));
    }
}
