//! A warm-started cyclic Jacobi eigen-solver for 6×6 symmetric matrices that change little
//! from one controller tick to the next.
//!
//! # Math
//!
//! Jacobi's method (Jacobi 1846; Golub & Van Loan, *Matrix Computations*, 4th ed., sec. 8.5)
//! diagonalises `W = Vᵀ A V` by plane rotations `W ← Jᵀ W J`, each of which zeroes one
//! off-diagonal pair `w_pq`, and accumulates `V ← V J`. With
//!
//! ```text
//! θ = (w_qq − w_pp) / (2 w_pq),   t = sign(θ) / (|θ| + √(θ² + 1)),   c = 1/√(1 + t²),  s = t c
//! w_pp ← w_pp − t w_pq,   w_qq ← w_qq + t w_pq,   w_pq ← 0
//! col_p ← c col_p − s col_q,   col_q ← s col_p + c col_q      (for W and V)
//! ```
//!
//! (Rutishauser's stable update, the smaller of the two rotation angles). A sweep visits all
//! 15 pairs; cyclic Jacobi converges quadratically once the off-diagonal part is small, also
//! for repeated eigenvalues (Golub & Van Loan, thm. 8.5.3 and the remarks after it).
//!
//! # Why warm-started
//!
//! Along a 1 kHz trajectory the matrix of the damping design changes by about 1e-3 (relative)
//! per tick, so the previous tick's eigenvectors `V⁻` almost diagonalise the new one:
//! `W = V⁻ᵀ A V⁻` has off-diagonal entries of order 1e-3 of its diagonal, and the quadratic
//! convergence then needs two or three sweeps to round-off, and one or two for the square
//! root ([`WarmBasis::sqrt6`]), which finishes with a second-order correction instead of
//! further sweeps. When `W` is far from diagonal (the first solve, a jump of the inputs,
//! unrelated inputs; [`COLD_START`]) the EISPACK QL solver of `super::eigen` starts afresh,
//! which is cheaper than the six to ten sweeps of a cold Jacobi.
//!
//! # Parallel ordering
//!
//! The pairs are visited in the round-robin ("chess tournament") order of Brent & Luk (1985):
//! five rounds of three disjoint pairs. The rotations of one round touch disjoint rows and
//! columns, so they commute and their angles can all be computed from the same `W`: their
//! square roots and divisions (the latency chain of the method) overlap.
//!
//! # Convergence test
//!
//! A pair is rotated only if `|w_pq| > ε √(|w_pp w_qq|)` (the relative criterion of Demmel &
//! Veselić, *SIAM J. Matrix Anal. Appl.* 13, 1992, which gives relatively accurate eigenvalues
//! of positive definite matrices) and `|w_pq|` is above `ε` times the largest diagonal entry
//! (an absolute floor, for zero eigenvalues); the iteration stops after a sweep that rotated no
//! pair.
//!
//! # Orthogonality
//!
//! Each rotation is orthogonal to a few ulps, so the carried basis loses orthogonality as a
//! random walk (about `ε √(rotations)`): [`WarmBasis`] re-orthonormalises it by modified
//! Gram–Schmidt every [`REORTHONORMALISE_EVERY`] solves, so that the drift cannot accumulate
//! over a long run (the tracking test holds `‖VᵀV − I‖ ≤ 1e-13` over 3000 solves, past
//! eleven re-orthonormalisations).
//!
//! # Allocation
//!
//! None (stack arrays).

use nalgebra::{Matrix6, Vector6};

const N: usize = 6;

/// Sweeps allowed before giving up (a cold start of a 6×6 needs at most about ten; a
/// non-converging input, e.g. with non-finite entries, returns `None`).
const MAX_SWEEPS: usize = 30;

/// Solves between two re-orthonormalisations of the carried basis.
pub(crate) const REORTHONORMALISE_EVERY: u32 = 256;

/// The five rounds of three disjoint pairs (every one of the 15 pairs `p < q` once).
const ROUNDS: [[(usize, usize); 3]; 5] = [
    [(0, 1), (2, 5), (3, 4)],
    [(0, 2), (1, 3), (4, 5)],
    [(0, 3), (2, 4), (1, 5)],
    [(0, 4), (3, 5), (1, 2)],
    [(0, 5), (1, 4), (2, 3)],
];

/// The eigenvectors of the previous solve, carried from tick to tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WarmBasis {
    /// Columns of `V` (`v[j]` is eigenvector `j`).
    v: [[f64; N]; N],
    /// Solves since the last re-orthonormalisation.
    solves: u32,
}

impl Default for WarmBasis {
    fn default() -> Self {
        let mut v = [[0.0; N]; N];
        for (j, col) in v.iter_mut().enumerate() {
            col[j] = 1.0;
        }
        Self { v, solves: 0 }
    }
}

impl WarmBasis {
    /// Forgets the carried basis (the next solve starts from the identity).
    pub(crate) fn reset(&mut self) {
        *self = Self::default();
    }

    /// `A = V diag(λ) Vᵀ` for a symmetric `a` (only its lower triangle is read), starting from
    /// the carried basis and leaving the new one in `self`: `(λ, V)`, or `None` (and the basis
    /// reset) if the input is not finite or the sweeps do not converge.
    pub(crate) fn symmetric_eigen6(
        &mut self,
        a: &Matrix6<f64>,
    ) -> Option<(Vector6<f64>, Matrix6<f64>)> {
        let w = self.diagonalise(a, f64::EPSILON)?;
        Some((Vector6::from_fn(|i, _| w[i][i]), self.basis()))
    }

    /// The principal square root of a symmetric positive semi-definite `a` (lower triangle
    /// read) in the carried basis: `(X, V)` with `a^½ = V X Vᵀ`, `X` symmetric and diagonally
    /// dominant with a non-negative diagonal (so positive semi-definite by Gershgorin's
    /// theorem), or `None` (and the basis reset) if the input is not finite or the sweeps do
    /// not converge.
    ///
    /// # Math
    ///
    /// The sweeps stop once every pair satisfies `|w_pq| ≤ τ √(w_pp w_qq)` with
    /// `τ = `[`SQRT_TOLERANCE`]: `W = Vᵀ a V = Λ + E` with `E` off-diagonal and relatively
    /// small. Then `W^½ = S + F + G + O(τ³)` with `S = Λ^½ = diag(sᵢ)` and the first- and
    /// second-order terms of the Sylvester equations `S F + F S = E`, `S G + G S = −F²`
    /// (the Fréchet derivative of the square root; Higham, *Functions of Matrices*, 2008,
    /// sec. 6.1):
    ///
    /// ```text
    /// F_ij = E_ij / (sᵢ + sⱼ),    G_ij = −(F²)_ij / (sᵢ + sⱼ)
    /// ```
    ///
    /// The denominators are sums, not differences: repeated and clustered eigenvalues are no
    /// difficulty (unlike its eigenvectors, the square root of a PSD matrix is well
    /// conditioned), and the relative criterion bounds `|F_ij| ≤ τ min(sᵢ, sⱼ)`. With
    /// `τ = 1e-5` the neglected terms are below 1e-15 of `W`, as exact as a full
    /// eigendecomposition, while a warm start along a 1 kHz trajectory needs one sweep instead
    /// of three. Should `X` not be diagonally dominant (it always is for `τ ≤ 1e-5`; the test
    /// is a guard), the sweeps continue to full convergence and `X = S`.
    pub(crate) fn sqrt6(&mut self, a: &Matrix6<f64>) -> Option<(Matrix6<f64>, Matrix6<f64>)> {
        let w = self.diagonalise(a, SQRT_TOLERANCE)?;
        let s: [f64; N] = std::array::from_fn(|i| w[i][i].max(0.0).sqrt());
        // F (symmetric, zero diagonal), then X = S + F + G with G = −F² ⊘ (sᵢ + sⱼ).
        let mut f = [[0.0f64; N]; N];
        for j in 0..N {
            for i in j + 1..N {
                let denom = s[i] + s[j];
                let x = if denom > 0.0 { w[j][i] / denom } else { 0.0 };
                f[j][i] = x;
                f[i][j] = x;
            }
        }
        let mut x = [[0.0f64; N]; N];
        for j in 0..N {
            for i in j..N {
                let mut f2 = 0.0;
                for k in 0..N {
                    f2 += f[k][i] * f[j][k];
                }
                let denom = s[i] + s[j];
                let g = if denom > 0.0 { -f2 / denom } else { 0.0 };
                let v = if i == j { s[i] + g } else { f[j][i] + g };
                x[j][i] = v;
                x[i][j] = v;
            }
        }
        let dominant = (0..N).all(|i| {
            let off: f64 = (0..N).filter(|&j| j != i).map(|j| x[j][i].abs()).sum();
            x[i][i] >= off
        });
        if !dominant {
            // The guard: full convergence, then the diagonal alone (PSD by construction).
            let w = self.diagonalise(a, f64::EPSILON)?;
            let s = Vector6::from_fn(|i, _| w[i][i].max(0.0).sqrt());
            return Some((Matrix6::from_diagonal(&s), self.basis()));
        }
        Some((Matrix6::from_fn(|r, c| x[c][r]), self.basis()))
    }

    /// The carried basis as a matrix (columns = eigenvectors).
    fn basis(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|r, c| self.v[c][r])
    }

    /// `W = Vᵀ a V` (`a` symmetrised from its lower triangle) swept until every pair satisfies
    /// `|w_pq| ≤ tol √|w_pp w_qq|` or `|w_pq| ≤ ε max|w_ii|`; `None` (basis reset) if the
    /// result is not finite or the sweeps do not converge.
    fn diagonalise(&mut self, a: &Matrix6<f64>, tol: f64) -> Option<[[f64; N]; N]> {
        self.solves += 1;
        if self.solves >= REORTHONORMALISE_EVERY {
            self.solves = 0;
            if !reorthonormalise(&mut self.v) {
                self.reset();
            }
        }
        let sym = super::eigen::symmetric_from_lower(a);
        let mut av = [[0.0f64; N]; N];
        for (j, out) in av.iter_mut().enumerate() {
            for (k, col) in sym.iter().enumerate() {
                let x = self.v[j][k];
                for i in 0..N {
                    out[i] += col[i] * x;
                }
            }
        }
        let mut w = [[0.0f64; N]; N];
        for j in 0..N {
            for i in j..N {
                let mut acc = 0.0;
                for k in 0..N {
                    acc += self.v[i][k] * av[j][k];
                }
                w[j][i] = acc;
                w[i][j] = acc;
            }
        }
        if off_diagonality(&w) > COLD_START {
            // Far from the carried basis (first solve, a jump, unrelated inputs): the direct
            // tridiagonal QL solver is cheaper than the four to ten sweeps Jacobi would need.
            let Some((lambda, v)) = super::eigen::symmetric_eigen6(a) else {
                self.reset();
                return None;
            };
            w = [[0.0; N]; N];
            for i in 0..N {
                w[i][i] = lambda[i];
                for r in 0..N {
                    self.v[i][r] = v[(r, i)];
                }
            }
            self.solves = 0;
            return Some(w);
        }
        let converged = sweeps(&mut w, &mut self.v, tol);
        if !converged || !w.iter().flatten().all(|x| x.is_finite()) {
            self.reset();
            return None;
        }
        Some(w)
    }
}

/// The largest off-diagonal entry of `W = Vᵀ A V`, relative to its largest diagonal entry, up
/// to which the carried basis counts as a warm start: the first sweep's rotation angles are
/// then about `|w_pq| / |w_qq − w_pp|`, small except inside clusters (which one rotation
/// settles), and two sweeps usually suffice. Beyond it (first solve, a jump, unrelated
/// inputs) the tridiagonal QL solver is cheaper than the four to ten sweeps of Jacobi.
const COLD_START: f64 = 1e-2;

/// `max |w_pq| / max |w_ii|` (infinite for non-finite entries).
fn off_diagonality(w: &[[f64; N]; N]) -> f64 {
    let mut diagonal = 0.0f64;
    let mut off = 0.0f64;
    for j in 0..N {
        diagonal = diagonal.max(w[j][j].abs());
        for i in j + 1..N {
            off = off.max(w[j][i].abs());
        }
    }
    let r = off / diagonal;
    // 0/0 (the zero matrix) is diagonal; NaN anywhere counts as infinitely far.
    if off == 0.0 {
        0.0
    } else if r.is_nan() || !diagonal.is_finite() || w.iter().flatten().any(|x| x.is_nan()) {
        f64::INFINITY
    } else {
        r
    }
}

/// The relative off-diagonal tolerance `τ` of [`WarmBasis::sqrt6`].
pub(crate) const SQRT_TOLERANCE: f64 = 1e-5;

/// Jacobi sweeps on `w` (columns, symmetric, both triangles kept), accumulating into `v`,
/// rotating the pairs with `|w_pq| > tol √|w_pp w_qq|` (and above `ε max|w_ii|`); `true` once
/// no pair is left to rotate.
fn sweeps(w: &mut [[f64; N]; N], v: &mut [[f64; N]; N], tol: f64) -> bool {
    for _ in 0..MAX_SWEEPS {
        let mut root = [0.0f64; N];
        let mut largest = 0.0f64;
        for i in 0..N {
            root[i] = w[i][i].abs().sqrt();
            largest = largest.max(w[i][i].abs());
        }
        let floor = f64::EPSILON * largest;
        let mut rotated = false;
        for round in &ROUNDS {
            // The angles of the round's three disjoint pairs, from the same W.
            let mut rotations = [(0.0f64, 0.0f64, 0.0f64); 3];
            let mut active = [false; 3];
            for (k, &(p, q)) in round.iter().enumerate() {
                let apq = w[q][p];
                let threshold = (tol * root[p] * root[q]).max(floor);
                // Written so that NaN is not rotated (and fails the finiteness check).
                if apq.abs() > threshold {
                    let theta = (w[q][q] - w[p][p]) / (2.0 * apq);
                    rotations[k] = rotation(theta);
                    active[k] = true;
                }
            }
            for (k, &(p, q)) in round.iter().enumerate() {
                if !active[k] {
                    continue;
                }
                rotated = true;
                let (c, s, t) = rotations[k];
                let (apq, dp, dq) = (w[q][p], w[p][p], w[q][q]);
                // W J: columns p and q.
                let (wp, wq) = pair(w, p, q);
                for i in 0..N {
                    let (x, y) = (wp[i], wq[i]);
                    wp[i] = c * x - s * y;
                    wq[i] = s * x + c * y;
                }
                // Jᵀ (W J) changes only rows p and q: by symmetry they are the new columns,
                // except for the 2×2 block, which is set exactly.
                let (cp, cq) = (w[p], w[q]);
                for i in 0..N {
                    w[i][p] = cp[i];
                    w[i][q] = cq[i];
                }
                w[p][p] = dp - t * apq;
                w[q][q] = dq + t * apq;
                w[p][q] = 0.0;
                w[q][p] = 0.0;
                // V J.
                let (vp, vq) = pair(v, p, q);
                for i in 0..N {
                    let (x, y) = (vp[i], vq[i]);
                    vp[i] = c * x - s * y;
                    vq[i] = s * x + c * y;
                }
            }
        }
        if !rotated {
            return true;
        }
    }
    false
}

/// `(c, s, t)` of the rotation that zeroes `w_pq`, from `θ = (w_qq − w_pp) / (2 w_pq)`.
///
/// For `|θ| > 10³` (an angle below 5e-4 rad, the common case of a warm start) the square roots
/// are replaced by their series: `√(θ² + 1) = |θ| + 1/(2|θ|) − …` gives
/// `t = 2θ / (4θ² + 1)` with a relative error below `1/(16 θ⁴) ≤ 7e-14` (so `w_pq` is reduced
/// by that factor instead of zeroed, which the next sweep finishes), and
/// `c = 1/√(1 + t²) = 1 − t²/2 + 3t⁴/8` to `t⁶ < 2e-20`: `c² + s² = 1` to round-off either way.
#[inline(always)]
fn rotation(theta: f64) -> (f64, f64, f64) {
    if theta.abs() > 1e3 {
        let t = 2.0 * theta / (4.0 * theta * theta + 1.0);
        let t2 = t * t;
        let c = 1.0 - t2 * (0.5 - 0.375 * t2);
        (c, t * c, t)
    } else {
        let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
        let c = 1.0 / (t * t + 1.0).sqrt();
        (c, t * c, t)
    }
}

/// Mutable references to columns `p < q` of `m`.
fn pair(m: &mut [[f64; N]; N], p: usize, q: usize) -> (&mut [f64; N], &mut [f64; N]) {
    let (left, right) = m.split_at_mut(q);
    (&mut left[p], &mut right[0])
}

/// Modified Gram–Schmidt on the columns of `v`; `false` if a column is (numerically) zero.
fn reorthonormalise(v: &mut [[f64; N]; N]) -> bool {
    for j in 0..N {
        for k in 0..j {
            let dot: f64 = (0..N).map(|i| v[k][i] * v[j][i]).sum();
            for i in 0..N {
                v[j][i] -= dot * v[k][i];
            }
        }
        let norm: f64 = v[j].iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.5) {
            return false;
        }
        for x in &mut v[j] {
            *x /= norm;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(rng: &mut phorce_core::rng::SplitMix64) -> f64 {
        rng.uniform(-1.0, 1.0)
    }

    /// `|AV − VΛ|` relative to `‖A‖max` and `|VᵀV − I|`.
    fn residuals(a: &Matrix6<f64>, lambda: &Vector6<f64>, v: &Matrix6<f64>) -> (f64, f64) {
        let scale = a.amax().max(1e-300);
        let r = (a * v - v * Matrix6::from_diagonal(lambda)).amax() / scale;
        let o = (v.transpose() * v - Matrix6::identity()).amax();
        (r, o)
    }

    #[test]
    fn the_rounds_visit_every_pair_once_and_disjointly() {
        let mut seen = [[0u8; N]; N];
        for round in &ROUNDS {
            let mut used = [false; N];
            for &(p, q) in round {
                assert!(p < q);
                assert!(!used[p] && !used[q], "round {round:?} is not disjoint");
                used[p] = true;
                used[q] = true;
                seen[p][q] += 1;
            }
        }
        for p in 0..N {
            for q in p + 1..N {
                assert_eq!(seen[p][q], 1, "pair ({p}, {q})");
            }
        }
    }

    /// Cold (from the identity, so through the QL solver) on random, PSD, rank-deficient,
    /// repeated and zero matrices:
    /// `A V = V Λ` and `VᵀV = I` to 1e-13 (backward stable, n = 6), eigenvalues as nalgebra's.
    #[test]
    fn cold_solves_decompose_to_round_off() {
        let mut seed = phorce_core::rng::SplitMix64::new(0x1ac0);
        let mut cases: Vec<Matrix6<f64>> = Vec::new();
        for _ in 0..200 {
            let r = Matrix6::from_fn(|_, _| uniform(&mut seed));
            cases.push(r + r.transpose());
            cases.push(r * r.transpose() * 1e3);
        }
        let r = Matrix6::from_fn(|_, _| uniform(&mut seed));
        cases.push(r.columns(0, 2) * r.columns(0, 2).transpose());
        cases.push(Matrix6::zeros());
        cases.push(Matrix6::identity() * 3.0);
        // Graded: eigenvalues from 1e-8 to 1e4 (a near-singular J M⁻¹ Jᵀ).
        let q = Matrix6::from_fn(|r, c| ((r * 6 + c) as f64 * 0.37).cos())
            .qr()
            .q();
        cases.push(
            q * Matrix6::from_diagonal(&Vector6::new(1e4, 1e2, 1.0, 1e-2, 1e-6, 1e-8))
                * q.transpose(),
        );
        for (n, a) in cases.iter().enumerate() {
            let mut basis = WarmBasis::default();
            let (lambda, v) = basis.symmetric_eigen6(a).expect("converges");
            let (r, o) = residuals(a, &lambda, &v);
            assert!(r <= 1e-13, "case {n}: |AV − VΛ| = {r:e}");
            assert!(o <= 1e-13, "case {n}: |VᵀV − I| = {o:e}");
            let mut ours: Vec<f64> = lambda.iter().copied().collect();
            let mut theirs: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
            ours.sort_by(f64::total_cmp);
            theirs.sort_by(f64::total_cmp);
            for (x, y) in ours.iter().zip(&theirs) {
                assert!((x - y).abs() <= 1e-13 * a.amax(), "case {n}: {x} vs {y}");
            }
        }
    }

    /// Tracking a smooth path of matrices (with a crossing of two eigenvalues and a repeated
    /// pair) over 3000 solves, past several re-orthonormalisations: every solve to round-off.
    #[test]
    fn warm_solves_track_a_smooth_path_to_round_off() {
        let q0 = Matrix6::from_fn(|r, c| ((r * 6 + c) as f64 * 0.37).cos())
            .qr()
            .q();
        let mut basis = WarmBasis::default();
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            // A slowly rotating basis and eigenvalues 2 and 3 that cross at t = 1.
            let g = Matrix6::from_fn(|r, c| (t * (r as f64 + 1.0) + c as f64).sin() * 0.3);
            let rot = (g - g.transpose()).exp();
            let u = rot * q0;
            let d = Vector6::new(1.0 + t, 3.0, 5.0, 5.0, 40.0, 300.0 * (1.0 + 0.1 * t.sin()));
            let a = u * Matrix6::from_diagonal(&d) * u.transpose();
            let (lambda, v) = basis.symmetric_eigen6(&a).expect("converges");
            let (r, o) = residuals(&a, &lambda, &v);
            assert!(r <= 1e-13, "solve {k}: |AV − VΛ| = {r:e}");
            assert!(o <= 1e-13, "solve {k}: |VᵀV − I| = {o:e}");
        }
    }

    #[test]
    fn non_finite_input_returns_none_and_resets_the_basis() {
        let mut basis = WarmBasis::default();
        let a = Matrix6::from_fn(|r, c| 1.0 / (1.0 + r as f64 + c as f64));
        basis.symmetric_eigen6(&a).expect("converges");
        assert_ne!(basis, WarmBasis::default());
        for bad in [f64::NAN, f64::INFINITY] {
            let mut b = a;
            b[(3, 1)] = bad;
            assert!(basis.symmetric_eigen6(&b).is_none());
            assert_eq!(basis.v, WarmBasis::default().v);
        }
    }

    /// The square root along the smooth path of the tracking test and cold on random PSD
    /// matrices: `(V X Vᵀ)² = A` to 3e-14 of `‖A‖max`, `X` symmetric, diagonally dominant,
    /// and equal to the square root from nalgebra's eigendecomposition to 1e-13.
    /// Tolerance: about 130 ε, the rounding of six products of 6-term sums (`W`, `X`, and the
    /// test's own `V X Vᵀ` and its square), each `≲ 6 ε ‖A‖₂`, with `‖A‖₂ ≤ 6 ‖A‖max`;
    /// observed up to 1.1e-14 (the second-order remainder, `τ³`, is below 1e-15).
    #[test]
    fn square_roots_are_exact_warm_and_cold() {
        let check = |a: &Matrix6<f64>, basis: &mut WarmBasis, what: &str| {
            let (x, v) = basis.sqrt6(a).expect("converges");
            let root = v * x * v.transpose();
            let r = (root * root - a).amax() / a.amax();
            assert!(r <= 3e-14, "{what}: |X² − A| = {r:e}");
            assert_eq!(x, x.transpose(), "{what}");
            for i in 0..N {
                let off: f64 = (0..N).filter(|&j| j != i).map(|j| x[(i, j)].abs()).sum();
                assert!(x[(i, i)] >= off, "{what}: row {i} not dominant");
            }
            let e = a.symmetric_eigen();
            let reference = e.eigenvectors
                * Matrix6::from_diagonal(&e.eigenvalues.map(|l| l.max(0.0).sqrt()))
                * e.eigenvectors.transpose();
            let d = (root - reference).amax() / reference.amax();
            assert!(
                d <= 1e-13,
                "{what}: differs from the eigendecomposition by {d:e}"
            );
        };
        let q0 = Matrix6::from_fn(|r, c| ((r * 6 + c) as f64 * 0.37).cos())
            .qr()
            .q();
        let mut basis = WarmBasis::default();
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            let g = Matrix6::from_fn(|r, c| (t * (r as f64 + 1.0) + c as f64).sin() * 0.3);
            let u = (g - g.transpose()).exp() * q0;
            let d = Vector6::new(1.0 + t, 3.0, 5.0, 5.0, 40.0, 4000.0);
            let a = u * Matrix6::from_diagonal(&d) * u.transpose();
            check(&a, &mut basis, &format!("warm {k}"));
        }
        let mut seed = phorce_core::rng::SplitMix64::new(0x5e);
        for k in 0..200 {
            let r = Matrix6::from_fn(|_, _| uniform(&mut seed));
            let a = r * r.transpose() + Matrix6::identity() * 1e-3;
            check(&a, &mut WarmBasis::default(), &format!("cold {k}"));
        }
    }
}
