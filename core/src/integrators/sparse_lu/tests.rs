//! The unit tests of [`super`] (`sparse_lu.rs`).

use super::*;
use crate::rng::SplitMix64;

/// `A x` for the column-major `n × n` matrix `a`.
fn mul(a: &[f64], n: usize, x: &[f64]) -> Vec<f64> {
    (0..n)
        .map(|i| (0..n).map(|j| a[j * n + i] * x[j]).sum())
        .collect()
}

/// The dense partial-pivoting solution of `A z = b` (the reference).
fn dense(a: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    let (mut f, mut perm, mut z, mut w) = (a.to_vec(), vec![0; n], b.to_vec(), vec![0.0; n]);
    lu_in_place(&mut f, n, &mut perm).expect("the reference matrix is regular");
    lu_solve(&f, n, &perm, &mut z, &mut w);
    z
}

fn sparse(a: &[f64], n: usize, pattern: &[bool], b: &[f64]) -> Result<Vec<f64>, usize> {
    let mut lu = SparseLu::with_capacity(n);
    lu.analyse(pattern);
    lu.factor_with(|pos, _| a[pos])?;
    let mut z = b.to_vec();
    lu.solve(&mut z);
    Ok(z)
}

/// A random `n × n` pattern of density `density` and a matrix on it: the identity plus
/// entries in `[−s, s]` (a large `s` makes static pivots fail their test).
fn random(rng: &mut SplitMix64, n: usize, density: f64, s: f64) -> (Vec<bool>, Vec<f64>) {
    let mut pattern = vec![false; n * n];
    let mut a = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            if i == j || rng.unit() < density {
                pattern[j * n + i] = true;
                a[j * n + i] = f64::from(u8::from(i == j)) + rng.uniform(-s, s);
            }
        }
    }
    (pattern, a)
}

/// The largest `|x − y|` relative to `max |y|`.
fn rel(x: &[f64], y: &[f64]) -> f64 {
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    x.iter()
        .zip(y)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale
}

#[test]
fn agrees_with_the_dense_lu_on_random_sparse_patterns() {
    let mut rng = SplitMix64::new(13);
    let mut fallbacks = 0;
    for trial in 0..400 {
        let n = 1 + trial % 14;
        let density = [0.05, 0.15, 0.4][trial % 3];
        let s = [0.3, 3.0][trial % 2];
        let (pattern, a) = random(&mut rng, n, density, s);
        let x: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let b = mul(&a, n, &x);
        let mut lu = SparseLu::with_capacity(n);
        lu.analyse(&pattern);
        lu.factor_with(|pos, _| a[pos]).expect("regular");
        fallbacks += usize::from(lu.fallback);
        let mut z = b.clone();
        lu.solve(&mut z);
        let reference = dense(&a, n, &b);
        // Both are backward stable with growth bounded (threshold or partial pivoting);
        // the residual of each is of order n ε ‖A‖‖x‖, and the two solutions differ by
        // the condition number times that. Small random matrices around I with entries
        // up to 3 have condition numbers below ~10⁴: 14 · 2.2e-16 · 10⁴ · 10 < 1e-9.
        let cond_free = rel(&mul(&a, n, &z), &b);
        assert!(cond_free < 1e-12, "trial {trial}: residual {cond_free:e}");
        assert!(
            rel(&z, &reference) < 1e-9,
            "trial {trial}: {z:?} vs {reference:?}"
        );
    }
    // Both paths ran: the large entries make some static pivots fail their test.
    assert!(fallbacks > 0 && fallbacks < 400, "{fallbacks} fallbacks");
}

#[test]
fn a_pattern_entry_that_is_zero_in_the_matrix_is_kept() {
    // The pattern of a 4-chain with feedback; the matrix has a zero at the structural
    // (3, 0) entry and at (1, 2), whose fill would matter if it were not zero.
    let n = 4;
    let mut pattern = vec![false; n * n];
    for &(i, j) in &[(0, 1), (1, 2), (2, 3), (3, 0), (1, 0)] {
        pattern[j * n + i] = true;
    }
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        a[i * n + i] = 2.0 + i as f64;
    }
    for &(i, j, v) in &[
        (0, 1, 1.0),
        (1, 2, 0.0),
        (2, 3, -1.5),
        (3, 0, 0.0),
        (1, 0, 0.5),
    ] {
        a[j * n + i] = v;
    }
    let x = [1.0, -2.0, 0.5, 3.0];
    let b = mul(&a, n, &x);
    let z = sparse(&a, n, &pattern, &b).unwrap();
    assert!(rel(&z, &dense(&a, n, &b)) < 1e-15, "{z:?}");
    // The same factorisation object, refactored with those entries nonzero.
    let mut lu = SparseLu::with_capacity(n);
    lu.analyse(&pattern);
    lu.factor_with(|pos, _| a[pos]).unwrap();
    a[2 * n + 1] = 0.7;
    a[3] = -0.9;
    lu.factor_with(|pos, _| a[pos]).unwrap();
    let b = mul(&a, n, &x);
    let mut z = b.clone();
    lu.solve(&mut z);
    assert!(rel(&z, &x) < 1e-14, "{z:?}");
}

#[test]
fn a_failed_static_pivot_falls_back_to_the_dense_lu() {
    // A 3-cycle whose first (cheapest, lowest-index) pivot is 1e-12 next to entries 1:
    // both tests fail, and the dense LU pivots.
    let n = 3;
    let a = [1e-12, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0];
    let pattern: Vec<bool> = a.iter().map(|v| *v != 0.0).collect();
    let mut lu = SparseLu::with_capacity(n);
    lu.analyse(&pattern);
    assert_eq!(lu.order.first(), Some(&0));
    lu.factor_with(|pos, _| a[pos]).unwrap();
    assert!(lu.fallback);
    let x = [0.25, -1.0, 2.0];
    let mut z = mul(&a, n, &x);
    lu.solve(&mut z);
    assert!(rel(&z, &x) < 1e-12, "{z:?}");
}

#[test]
fn eliminates_the_kinematic_rows_first_and_leaves_the_coupled_block_dense() {
    // q̇ = v, v̇ = −M⁻¹K q − c v with a full 3 × 3 coupling: the q are eliminated first
    // (empty columns), the v form the dense block.
    let (m, n) = (3, 6);
    let mut pattern = vec![false; n * n];
    for i in 0..m {
        pattern[(m + i) * n + i] = true;
        for j in 0..m {
            pattern[j * n + m + i] = true;
            pattern[(m + j) * n + m + i] = true;
        }
    }
    let mut lu = SparseLu::with_capacity(n);
    lu.analyse(&pattern);
    assert_eq!(lu.order, [0, 1, 2]);
    assert_eq!(lu.dense, [3, 4, 5]);
}

/// Dense blocks of 2 to 12 states (solved padded to eight up to eight, by the general
/// LU beyond) behind sparse pivots: the solution to the round-off of a system of
/// condition below ~10 (`12 · 2.2e-16 · 10 · 10` < 1e-12).
#[test]
fn dense_blocks_of_any_size_solve_as_the_dense_lu() {
    let mut rng = SplitMix64::new(41);
    for m in 2..=12 {
        // Two kinematic states per dense state (`q̇ = v`-like rows) ahead of a full block.
        let n = 3 * m;
        let mut pattern = vec![false; n * n];
        let mut a = vec![0.0; n * n];
        for j in 0..n {
            pattern[j * n + j] = true;
            a[j * n + j] = 1.0;
        }
        for k in 0..m {
            for (i, j) in [(k, 2 * m + k), (m + k, 2 * m + k)] {
                pattern[j * n + i] = true;
                a[j * n + i] = rng.uniform(-0.5, 0.5);
            }
            for l in 0..m {
                let (i, j) = (2 * m + k, 2 * m + l);
                pattern[j * n + i] = true;
                a[j * n + i] += rng.uniform(-0.3, 0.3);
            }
        }
        let mut lu = SparseLu::with_capacity(n);
        lu.analyse(&pattern);
        assert_eq!(lu.dense.len(), m, "m = {m}");
        lu.factor_with(|pos, _| a[pos]).expect("regular");
        assert!(!lu.fallback);
        let x: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let b = mul(&a, n, &x);
        let mut z = b.clone();
        lu.solve(&mut z);
        assert!(rel(&z, &x) < 1e-12, "m = {m}: {:e}", rel(&z, &x));
    }
}

/// The Markowitz order by recounting the remaining submatrix at every step (the
/// definition): the pivots and the dense block.
fn markowitz_by_recounting(pattern: &[bool], n: usize) -> (Vec<usize>, Vec<usize>) {
    let mut filled = pattern.to_vec();
    for i in 0..n {
        filled[i * n + i] = true;
    }
    let (mut done, mut order) = (vec![false; n], Vec::new());
    let mut remaining = n;
    while remaining > 0 {
        let (mut nnz, mut best, mut best_cost) = (0, usize::MAX, usize::MAX);
        for p in (0..n).filter(|&p| !done[p]) {
            let live = |k: &usize| !done[*k];
            let r = (0..n).filter(live).filter(|&k| filled[k * n + p]).count();
            let c = (0..n).filter(live).filter(|&k| filled[p * n + k]).count();
            nnz += r;
            if (r - 1) * (c - 1) < best_cost {
                (best, best_cost) = (p, (r - 1) * (c - 1));
            }
        }
        if remaining > 1 && nnz == remaining * remaining {
            break;
        }
        done[best] = true;
        remaining -= 1;
        order.push(best);
        let live = (0..n).filter(|&k| !done[k]);
        let cols: Vec<usize> = live.clone().filter(|&j| filled[j * n + best]).collect();
        let rows: Vec<usize> = live.filter(|&i| filled[best * n + i]).collect();
        for &j in &cols {
            for &i in &rows {
                filled[j * n + i] = true;
            }
        }
    }
    (order, (0..n).filter(|&p| !done[p]).collect())
}

/// The counts kept through the elimination choose the order of the definition.
#[test]
fn the_kept_counts_choose_the_recounted_order() {
    let mut rng = SplitMix64::new(31);
    for trial in 0..300 {
        let n = 1 + trial % 16;
        let density = [0.05, 0.15, 0.3][trial % 3];
        let (pattern, _) = random(&mut rng, n, density, 1.0);
        let mut lu = SparseLu::with_capacity(n);
        lu.analyse(&pattern);
        let (order, dense) = markowitz_by_recounting(&pattern, n);
        assert_eq!((&lu.order, &lu.dense), (&order, &dense), "trial {trial}");
    }
}

#[test]
fn a_singular_matrix_is_reported() {
    let n = 3;
    // Rows 1 and 2 equal.
    let a = [1.0, 0.0, 0.0, 2.0, 1.0, 1.0, 0.0, 3.0, 3.0];
    let pattern: Vec<bool> = a.iter().map(|v| *v != 0.0).collect();
    assert!(sparse(&a, n, &pattern, &[1.0, 1.0, 1.0]).is_err());
    // A zero row.
    let a = [1.0, 0.0, 0.0, 2.0, 0.0, 1.0, 0.0, 0.0, 3.0];
    let pattern = vec![true; 9];
    assert!(sparse(&a, n, &pattern, &[1.0, 1.0, 1.0]).is_err());
}
