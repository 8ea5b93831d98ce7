//! The unit tests of [`super`] (`structure.rs`).

use super::*;
use crate::rng::SplitMix64;

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// `y −= M v` by a sweep by columns over the nonzeros of `m`, in the rows `keep`.
fn column_sweep(m: &[f64], n: usize, v: &[f64], y: &mut [f64], keep: impl Fn(usize) -> bool) {
    for j in 0..n {
        for i in (0..n).filter(|&i| keep(i)) {
            if m[j * n + i] != 0.0 {
                y[i] -= m[j * n + i] * v[j];
            }
        }
    }
}

/// A random `n × n` matrix with about a third of its entries nonzero, and its structure.
fn sparse(rng: &mut SplitMix64, n: usize) -> (Vec<f64>, Structure) {
    let mut m = vec![0.0; n * n];
    for v in &mut m {
        if rng.unit() < 0.35 {
            *v = rng.uniform(-2.0, 2.0);
        }
    }
    let mut s = Structure::new(n);
    assert!(s.grow(&m, n) || m.iter().all(|v| *v == 0.0));
    (m, s)
}

/// `y − M v` and `M v` by rows are the column sweep's `y_i −= m_ij v_j` (and `+=` from
/// zero) bit for bit, and every row with entries is written.
#[test]
fn the_row_sums_are_the_column_sweep_s_bit_for_bit() {
    let mut rng = SplitMix64::new(7);
    for n in [1, 2, 3, 5, 8, 13] {
        for _ in 0..20 {
            let (m, mut s) = sparse(&mut rng, n);
            let v: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let y0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut want_sub = y0.clone();
            column_sweep(&m, n, &v, &mut want_sub, |_| true);
            let mut want_mul = vec![0.0; n];
            for j in 0..n {
                for i in 0..n {
                    if m[j * n + i] != 0.0 {
                        want_mul[i] += m[j * n + i] * v[j];
                    }
                }
            }
            let mut got = y0.clone();
            s.gather(&m);
            s.sub_mul(&v, &mut got, &mut vec![f64::NAN; 2 * n]);
            assert_eq!(bits(&got), bits(&want_sub), "n = {n}");
            let mut got = vec![f64::NAN; n];
            s.mul(&v, &mut got);
            for i in 0..n {
                if (0..n).any(|j| m[j * n + i] != 0.0) {
                    assert_eq!(got[i].to_bits(), want_mul[i].to_bits(), "n = {n}, row {i}");
                }
            }
        }
    }
}

/// The structure of a flexible-joint robot's linear part with `nj` joints (states
/// `q, v, φ, θ, ω` of `nj` each): `q̇ = v`, `v̇` coupled through `M⁻¹` to `v, φ, ω`,
/// `φ̇ = ω − v`, `θ̇ = ω`, `ω̇` on `v, φ, ω` of its own joint; random values.
fn flexible_joint_like(rng: &mut SplitMix64, nj: usize) -> (Vec<f64>, usize) {
    let n = 5 * nj;
    let (q, v, phi, th, w) = (0, nj, 2 * nj, 3 * nj, 4 * nj);
    let mut m = vec![0.0; n * n];
    let mut set = |i: usize, j: usize, rng: &mut SplitMix64| {
        m[j * n + i] = rng.uniform(-2.0, 2.0);
    };
    for k in 0..nj {
        set(q + k, v + k, rng);
        for l in 0..nj {
            for base in [v, phi, w] {
                set(v + k, base + l, rng);
            }
        }
        set(phi + k, v + k, rng);
        set(phi + k, w + k, rng);
        set(th + k, w + k, rng);
        for base in [v, phi, w] {
            set(w + k, base + k, rng);
        }
    }
    (m, n)
}

/// `xᵀ M x` is the sum over the entries by columns, then rows, of `x_i m_ij x_j`, bit
/// for bit.
#[test]
fn the_quadratic_form_sums_the_entries_by_columns() {
    let mut rng = SplitMix64::new(19);
    for n in [1, 2, 5, 9, 14] {
        for _ in 0..20 {
            let (m, mut s) = sparse(&mut rng, n);
            s.gather(&m);
            let x: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut want = 0.0;
            for j in 0..n {
                for i in 0..n {
                    if m[j * n + i] != 0.0 {
                        want += x[i] * m[j * n + i] * x[j];
                    }
                }
            }
            assert_eq!(s.quadratic(&x).to_bits(), want.to_bits(), "n = {n}");
        }
    }
}

/// A robot's structure plans into one dense run (the velocities coupled through `M⁻¹`)
/// and shifted runs (the per-joint rows), and its products are the column sweep's bit
/// for bit, over all rows and over the rows a caller keeps (the others untouched).
#[test]
fn a_robot_s_rows_plan_into_dense_and_shifted_runs() {
    let mut rng = SplitMix64::new(11);
    for nj in [1, 2, 3, 7] {
        let (m, n) = flexible_joint_like(&mut rng, nj);
        let mut s = Structure::new(n);
        s.grow(&m, n);
        s.gather(&m);
        if nj >= 2 {
            let dense = s
                .all
                .runs
                .iter()
                .filter(|r| matches!(r, Run::Dense { .. }))
                .count();
            let shifted = s
                .all
                .runs
                .iter()
                .filter(|r| matches!(r, Run::Shifted { .. }))
                .count();
            assert_eq!((dense, shifted), (1, 4), "nj = {nj}: {:?}", s.all.runs);
        }
        let v: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let y0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut want = y0.clone();
        column_sweep(&m, n, &v, &mut want, |_| true);
        let mut got = y0.clone();
        s.sub_mul(&v, &mut got, &mut vec![f64::NAN; 2 * n]);
        assert_eq!(bits(&got), bits(&want), "nj = {nj}");
        // The rows of the velocities and rotor rates only, as the kick's.
        let keep = |i: usize| (nj..3 * nj).contains(&i) || i >= 4 * nj;
        let mut plan = RowPlan::with_capacity(n);
        plan.plan(&s, keep);
        plan.gather(&m);
        let mut want = y0.clone();
        column_sweep(&m, n, &v, &mut want, keep);
        let mut got = y0.clone();
        plan.sub_mul(&v, &mut got, &mut vec![f64::NAN; 2 * n]);
        assert_eq!(bits(&got), bits(&want), "nj = {nj}, kept rows");
    }
}

/// Shifted runs of one to five terms (the passes for up to three, the loop beyond)
/// are the column sweep's bit for bit.
#[test]
fn shifted_runs_of_any_number_of_terms_sum_as_the_column_sweep() {
    let mut rng = SplitMix64::new(23);
    for terms in 1..=5 {
        let (rows, n) = (3, 4 + 2 * 5 + 3);
        let mut m = vec![0.0; n * n];
        for k in 0..rows {
            for t in 0..terms {
                m[(4 + 2 * t + k) * n + k] = rng.uniform(-2.0, 2.0);
            }
        }
        let mut s = Structure::new(n);
        s.grow(&m, n);
        s.gather(&m);
        assert!(
            matches!(s.all.runs[..], [Run::Shifted { len: 3, .. }]),
            "{terms} terms: {:?}",
            s.all.runs
        );
        let v: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut want: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let mut got = want.clone();
        column_sweep(&m, n, &v, &mut want, |_| true);
        s.sub_mul(&v, &mut got, &mut vec![f64::NAN; 2 * n]);
        assert_eq!(bits(&got), bits(&want), "{terms} terms");
    }
}

/// A dense block of rows with the same columns above sparse rows: the block is one
/// dense run, and `y −= M v` run by run is the column sweep's bit for bit.
#[test]
fn a_run_of_rows_with_the_same_columns_sums_as_the_column_sweep() {
    let mut rng = SplitMix64::new(13);
    for n in [2, 3, 6, 9, 14] {
        for _ in 0..10 {
            let block = n / 2 + 1;
            let cols: Vec<usize> = (0..n).filter(|_| rng.unit() < 0.6).collect();
            let mut m = vec![0.0; n * n];
            for i in 0..block {
                for &j in &cols {
                    m[j * n + i] = rng.uniform(-2.0, 2.0);
                }
            }
            for i in block..n {
                for j in 0..n {
                    if rng.unit() < 0.3 {
                        m[j * n + i] = rng.uniform(-2.0, 2.0);
                    }
                }
            }
            let mut s = Structure::new(n);
            s.grow(&m, n);
            s.gather(&m);
            if !cols.is_empty() {
                match s.all.runs[0] {
                    Run::Dense { rows, .. } => {
                        assert!(rows.1 - rows.0 >= block as u32, "n = {n}");
                        assert_eq!(s.all.idx[rows.0 as usize], 0);
                    }
                    other => panic!("n = {n}: the block is {other:?}"),
                }
            }
            let v: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut want: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let mut got = want.clone();
            column_sweep(&m, n, &v, &mut want, |_| true);
            s.sub_mul(&v, &mut got, &mut vec![f64::NAN; 2 * n]);
            assert_eq!(bits(&got), bits(&want), "n = {n}");
        }
    }
}

/// The structure grows with a nonzero outside it (a NaN counts, `−0.0` does not), keeps
/// an entry that turns zero, and lists its entries by columns and by rows.
#[test]
fn the_structure_grows_with_what_a_matrix_shows() {
    let n = 3;
    let mut s = Structure::new(n);
    let mut m = vec![0.0; n * n];
    assert!(!s.grow(&m, n), "nothing");
    m[n + 2] = -0.0;
    assert!(!s.grow(&m, n), "a negative zero");
    m[n + 2] = 1.5; // (2, 1)
    m[2 * n] = f64::NAN; // (0, 2)
    assert!(s.grow(&m, n));
    assert_eq!(s.nz_ij, vec![(2, 1), (0, 2)]);
    assert_eq!(s.nz_pos, vec![n + 2, 2 * n]);
    assert_eq!(s.rows, vec![(0, 0, 1), (2, 1, 2)]);
    assert_eq!(s.row_cols, vec![2, 1]);
    assert_eq!(s.row_pos, vec![2 * n, n + 2]);
    m[n + 2] = 0.0;
    assert!(!s.grow(&m, n), "an entry that turns zero stays");
    assert!(s.pattern[n + 2]);
    m[0] = 4.0;
    assert!(s.grow(&m, n));
    assert_eq!(s.nz_pos.len(), 3);
    let mut c = m.clone();
    s.clear(&mut c);
    assert!(c.iter().all(|v| *v == 0.0), "clear zeroes the structure");
}
