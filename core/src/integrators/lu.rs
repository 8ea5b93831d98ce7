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
        for v in &mut a[k * n + k + 1..(k + 1) * n] {
            *v /= d;
        }
        // Columns `j > k` less `a[j][k]` times the multipliers of column `k` (split off so
        // that the loops run without a bounds check per entry).
        let (head, tail) = a[..n * n].split_at_mut((k + 1) * n);
        let multipliers = &head[k * n + k + 1..];
        for col in tail.chunks_exact_mut(n) {
            let f = col[k];
            if f != 0.0 {
                for (v, m) in col[k + 1..].iter_mut().zip(multipliers) {
                    *v -= m * f;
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
        let (done, rest) = work[..n].split_at_mut(j + 1);
        let z = done[j];
        for (w, l) in rest.iter_mut().zip(&a[j * n + j + 1..(j + 1) * n]) {
            *w -= l * z;
        }
    }
    for j in (0..n).rev() {
        let (rest, done) = work[..n].split_at_mut(j);
        done[0] /= a[j * n + j];
        let z = done[0];
        for (w, u) in rest.iter_mut().zip(&a[j * n..j * n + j]) {
            *w -= u * z;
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
