//! A fixed-size 6×6 symmetric eigen-solver for the per-tick damping design.
//!
//! # Math
//!
//! Householder reduction to tridiagonal form with accumulation of the transformations
//! (`tred2`), then the implicit QL algorithm with Wilkinson-type shifts (`tql2`), as in EISPACK
//! (Smith et al., *Matrix Eigensystem Routines — EISPACK Guide*, 1976) and its public-domain
//! Java transcription JAMA (`EigenvalueDecomposition`, Hicklin, Moler, Webb et al.), which
//! follow Bowdler, Martin, Reinsch & Wilkinson, *Numer. Math.* 11 (1968). For `A = Aᵀ` it
//! returns `A = V diag(λ) Vᵀ` with `V` orthogonal; the eigenvalues are not sorted.
//!
//! It is the same algorithm family as nalgebra's `SymmetricEigen` (tridiagonalisation and
//! implicit symmetric QR/QL), written on plain 6×6 arrays: the damping design needs one
//! decomposition per controller tick, and on the 1 kHz path this is several times faster
//! than the generic implementation.
//!
//! # Allocation
//!
//! None (stack arrays).

use nalgebra::{Matrix6, Vector6};

/// QL iterations allowed per eigenvalue (2 or 3 are typical; a non-converging input, e.g.
/// with non-finite entries, returns `None` instead of stalling the control loop).
const MAX_ITERATIONS: usize = 60;

/// `A = V diag(λ) Vᵀ` for a symmetric `a` (only its lower triangle is read): `(λ, V)`, or `None`
/// if the QL iteration does not converge.
pub(crate) fn symmetric_eigen6(a: &Matrix6<f64>) -> Option<(Vector6<f64>, Matrix6<f64>)> {
    const N: usize = 6;
    // v[row][col], initialised with the matrix (symmetric, so rows and columns agree).
    let mut v = symmetric_from_lower(a);
    let mut d = [0.0f64; N];
    let mut e = [0.0f64; N];
    tred2(&mut v, &mut d, &mut e);
    let mut vt = [[0.0f64; N]; N];
    for (r, row) in v.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            vt[c][r] = *x;
        }
    }
    tql2(&mut vt, &mut d, &mut e)?;
    // Column-major storage: column j of V is vt[j].
    Some((
        Vector6::from_column_slice(&d),
        Matrix6::from_fn(|r, c| vt[c][r]),
    ))
}

/// `a` symmetrised from its lower triangle, as a 6×6 array (`m[j][i] = m[i][j] = a_ij`, `i ≥ j`).
pub(super) fn symmetric_from_lower(a: &Matrix6<f64>) -> [[f64; 6]; 6] {
    let mut m = [[0.0f64; 6]; 6];
    for (j, col) in a.column_iter().enumerate() {
        for i in j..6 {
            m[j][i] = col[i];
            m[i][j] = col[i];
        }
    }
    m
}

/// Householder tridiagonalisation: on return `d` is the diagonal, `e[1..]` the subdiagonal
/// and `v` the accumulated orthogonal transformation.
fn tred2(v: &mut [[f64; 6]; 6], d: &mut [f64; 6], e: &mut [f64; 6]) {
    const N: usize = 6;
    *d = v[N - 1];
    for i in (1..N).rev() {
        // Scale to avoid under/overflow.
        let scale: f64 = d[..i].iter().map(|x| x.abs()).sum();
        let mut h = 0.0;
        if scale == 0.0 {
            e[i] = d[i - 1];
            for j in 0..i {
                d[j] = v[i - 1][j];
                v[i][j] = 0.0;
                v[j][i] = 0.0;
            }
        } else {
            // The Householder vector.
            let inv_scale = 1.0 / scale;
            for dk in &mut d[..i] {
                *dk *= inv_scale;
                h += *dk * *dk;
            }
            let mut f = d[i - 1];
            let mut g = h.sqrt();
            if f > 0.0 {
                g = -g;
            }
            e[i] = scale * g;
            h -= f * g;
            d[i - 1] = f - g;
            e[..i].fill(0.0);
            // Apply the similarity transformation to the remaining columns.
            for j in 0..i {
                f = d[j];
                v[j][i] = f;
                g = e[j] + v[j][j] * f;
                for k in j + 1..i {
                    g += v[k][j] * d[k];
                    e[k] += v[k][j] * f;
                }
                e[j] = g;
            }
            f = 0.0;
            let inv_h = 1.0 / h;
            for j in 0..i {
                e[j] *= inv_h;
                f += e[j] * d[j];
            }
            let hh = f / (h + h);
            for j in 0..i {
                e[j] -= hh * d[j];
            }
            for j in 0..i {
                f = d[j];
                g = e[j];
                for k in j..i {
                    v[k][j] -= f * e[k] + g * d[k];
                }
                d[j] = v[i - 1][j];
                v[i][j] = 0.0;
            }
        }
        d[i] = h;
    }
    // Accumulate the transformations.
    for i in 0..N - 1 {
        v[N - 1][i] = v[i][i];
        v[i][i] = 1.0;
        let h = d[i + 1];
        if h != 0.0 {
            let inv_h = 1.0 / h;
            for k in 0..=i {
                d[k] = v[k][i + 1] * inv_h;
            }
            for j in 0..=i {
                let mut g = 0.0;
                for k in 0..=i {
                    g += v[k][i + 1] * v[k][j];
                }
                for k in 0..=i {
                    v[k][j] -= g * d[k];
                }
            }
        }
        for row in v.iter_mut().take(i + 1) {
            row[i + 1] = 0.0;
        }
    }
    for j in 0..N {
        d[j] = v[N - 1][j];
        v[N - 1][j] = 0.0;
    }
    v[N - 1][N - 1] = 1.0;
    e[0] = 0.0;
}

/// Implicit QL on the tridiagonal `(d, e)`, accumulating the rotations into `vt`, the
/// transpose of the transformation (`vt[j]` is column `j`).
fn tql2(vt: &mut [[f64; 6]; 6], d: &mut [f64; 6], e: &mut [f64; 6]) -> Option<()> {
    const N: usize = 6;
    for i in 1..N {
        e[i - 1] = e[i];
    }
    e[N - 1] = 0.0;
    let mut f = 0.0;
    let mut tst1: f64 = 0.0;
    let eps = f64::EPSILON;
    for l in 0..N {
        // Find a small subdiagonal element.
        tst1 = tst1.max(d[l].abs() + e[l].abs());
        let mut m = l;
        while m < N - 1 && e[m].abs() > eps * tst1 {
            m += 1;
        }
        // If m == l, d[l] is an eigenvalue; otherwise iterate.
        if m > l {
            let mut iterations = 0;
            loop {
                iterations += 1;
                if iterations > MAX_ITERATIONS {
                    return None;
                }
                // The implicit shift.
                let mut g = d[l];
                let mut p = (d[l + 1] - g) / (2.0 * e[l]);
                let mut r = (p * p + 1.0).sqrt();
                if p < 0.0 {
                    r = -r;
                }
                d[l] = e[l] / (p + r);
                d[l + 1] = e[l] * (p + r);
                let dl1 = d[l + 1];
                let mut h = g - d[l];
                for di in &mut d[l + 2..] {
                    *di -= h;
                }
                f += h;
                // The implicit QL transformation.
                p = d[m];
                let mut c = 1.0;
                let mut c2 = c;
                let mut c3 = c;
                let el1 = e[l + 1];
                let mut s = 0.0;
                let mut s2 = 0.0;
                for i in (l..m).rev() {
                    c3 = c2;
                    c2 = c;
                    s2 = s;
                    g = c * e[i];
                    h = c * p;
                    r = (p * p + e[i] * e[i]).sqrt();
                    e[i + 1] = s * r;
                    let inv_r = 1.0 / r;
                    s = e[i] * inv_r;
                    c = p * inv_r;
                    p = c * d[i] - s * g;
                    d[i + 1] = h + s * (c * g + s * d[i]);
                    // Accumulate the rotation on columns i and i + 1 (rows of the transposed
                    // `vt`: contiguous, so the update vectorises).
                    let (left, right) = vt.split_at_mut(i + 1);
                    let (vi, vi1) = (&mut left[i], &mut right[0]);
                    for k in 0..N {
                        let x = vi1[k];
                        vi1[k] = s * vi[k] + c * x;
                        vi[k] = c * vi[k] - s * x;
                    }
                }
                p = -s * s2 * c3 * el1 * e[l] / dl1;
                e[l] = s * p;
                d[l] = c * p;
                // Also stops on NaN (caught by the finiteness check below).
                if e[l].abs() <= eps * tst1 || e[l].is_nan() {
                    break;
                }
            }
        }
        d[l] += f;
        e[l] = 0.0;
    }
    if d.iter().all(|x| x.is_finite()) {
        Some(())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A V = V diag(λ)` and `VᵀV = I` to round-off on random, diagonal, repeated-eigenvalue,
    /// rank-deficient and zero matrices; eigenvalues equal nalgebra's (sorted).
    ///
    /// Tolerance: 1e-13 of `‖A‖max` (backward stable, n = 6).
    #[test]
    fn decomposes_symmetric_matrices_to_round_off() {
        let seed = 0x6e16_u64;
        let mut rng = phorce_core::rng::SplitMix64::new(seed);
        let mut uniform = move || rng.uniform(-1.0, 1.0);
        let mut cases: Vec<Matrix6<f64>> = Vec::new();
        for _ in 0..200 {
            let r = Matrix6::from_fn(|_, _| uniform());
            cases.push(r + r.transpose());
            cases.push(r * r.transpose() * 1e3);
        }
        let q = Matrix6::from_fn(|r, c| ((r * 6 + c) as f64 * 0.37).cos())
            .qr()
            .q();
        cases.push(Matrix6::zeros());
        cases.push(Matrix6::identity() * 3.0);
        cases.push(Matrix6::from_diagonal(&Vector6::new(
            1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0,
        )));
        cases.push(
            q * Matrix6::from_diagonal(&Vector6::new(5.0, 5.0, 1.0, 0.0, 0.0, -2.0))
                * q.transpose(),
        );
        let r = Matrix6::from_fn(|_, _| uniform());
        cases.push(r.columns(0, 2) * r.columns(0, 2).transpose());
        for (n, a) in cases.iter().enumerate() {
            let (lambda, v) = symmetric_eigen6(a).expect("converges");
            let scale = a.amax().max(1e-300);
            let residual = (a * v - v * Matrix6::from_diagonal(&lambda)).amax();
            assert!(
                residual <= 1e-13 * scale,
                "case {n}: |AV − VΛ| = {residual:e}"
            );
            let orthogonality = (v.transpose() * v - Matrix6::identity()).amax();
            assert!(
                orthogonality <= 1e-13,
                "case {n}: |VᵀV − I| = {orthogonality:e}"
            );
            let mut ours: Vec<f64> = lambda.iter().copied().collect();
            let mut theirs: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
            ours.sort_by(f64::total_cmp);
            theirs.sort_by(f64::total_cmp);
            for (x, y) in ours.iter().zip(&theirs) {
                assert!((x - y).abs() <= 1e-13 * scale, "case {n}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn non_finite_input_returns_none() {
        let mut a = Matrix6::identity();
        a[(3, 1)] = f64::NAN;
        assert!(symmetric_eigen6(&a).is_none());
        a[(3, 1)] = f64::INFINITY;
        assert!(symmetric_eigen6(&a).is_none());
    }
}
