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

/// The largest dimension of a [`SmallLu`].
pub(crate) const SMALL: usize = 8;

/// The factors of [`lu_in_place`] of dimension `n ≤ SMALL`, padded to `SMALL × SMALL` (zeros
/// off the diagonal, ones on it) so that [`SmallLu::solve`] runs with fixed bounds: its
/// loops unroll and its values stay in registers.
///
/// # Math
/// The padding adds to each of the real rows only terms `0 · 0`, whose subtraction changes
/// no value (`x − (+0) = x` for every `x`, a zero's sign included): the solution is
/// [`lu_solve`]'s bit for bit.
#[derive(Clone, Debug)]
pub(crate) struct SmallLu {
    n: usize,
    a: [f64; SMALL * SMALL],
    perm: [usize; SMALL],
}

impl Default for SmallLu {
    fn default() -> Self {
        Self {
            n: 0,
            a: [0.0; SMALL * SMALL],
            perm: [0; SMALL],
        }
    }
}

impl SmallLu {
    /// The padded copy of the factors `a` (column-major `n × n`) and `perm` of
    /// [`lu_in_place`]; `None` when `n > SMALL`.
    pub(crate) fn of(a: &[f64], n: usize, perm: &[usize]) -> Option<Self> {
        if n > SMALL {
            return None;
        }
        let mut s = Self {
            n,
            ..Self::default()
        };
        for j in 0..SMALL {
            for i in 0..SMALL {
                s.a[j * SMALL + i] = match (i < n && j < n, i == j) {
                    (true, _) => a[j * n + i],
                    (false, true) => 1.0,
                    (false, false) => 0.0,
                };
            }
        }
        s.perm[..n].copy_from_slice(&perm[..n]);
        Some(s)
    }

    /// Solves `A z = b` in place in `b[..n]`, as [`lu_solve`].
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let mut w = [0.0; SMALL];
        for (w, &p) in w.iter_mut().zip(&self.perm[..n]) {
            *w = b[p];
        }
        for j in 0..SMALL {
            let z = w[j];
            for i in j + 1..SMALL {
                w[i] -= self.a[j * SMALL + i] * z;
            }
        }
        // The padding's rows are zero again (a non-finite value in the real rows would
        // have made them NaN).
        for w in &mut w[n..] {
            *w = 0.0;
        }
        for j in (0..SMALL).rev() {
            w[j] /= self.a[j * SMALL + j];
            let z = w[j];
            for i in 0..j {
                w[i] -= self.a[j * SMALL + i] * z;
            }
        }
        b[..n].copy_from_slice(&w[..n]);
    }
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

    /// The padded solve is the general one's bit for bit, for every size up to `SMALL`.
    #[test]
    fn the_small_solve_is_the_general_one_bit_for_bit() {
        let mut rng = crate::rng::SplitMix64::new(29);
        for n in 1..=SMALL {
            for _ in 0..20 {
                let mut a: Vec<f64> = (0..n * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
                let mut perm = vec![0; n];
                lu_in_place(&mut a, n, &mut perm).expect("regular");
                let b: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
                let (mut want, mut w) = (b.clone(), vec![0.0; n]);
                lu_solve(&a, n, &perm, &mut want, &mut w);
                let mut got = b;
                SmallLu::of(&a, n, &perm).unwrap().solve(&mut got);
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "n = {n}");
            }
        }
        assert!(SmallLu::of(&[0.0; 81], 9, &[0; 9]).is_none());
    }

    #[test]
    fn reports_a_singular_pivot() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        let mut perm = [0; 2];
        assert_eq!(lu_in_place(&mut a, 2, &mut perm), Err(1));
    }
}
