//! The KYP inequality for a given storage matrix.

use core::fmt;

use faer::Mat;

use super::LinearSystem;
use crate::dense::{max_abs, symmetric_eigenvalues};
use crate::error::{VerifyError, check_len};
use crate::verdict::Verdict;

/// The outcome of [`kyp_certificate`].
#[derive(Clone, Debug, PartialEq)]
pub struct KypReport {
    /// Pass when `P ⪰ 0` and the KYP matrix is negative semi-definite, within the tolerance.
    pub verdict: Verdict,
    /// The largest eigenvalue of the KYP matrix (should be `≤ 0`).
    pub max_eigenvalue: f64,
    /// The smallest eigenvalue of `P` (should be `≥ 0`).
    pub min_storage_eigenvalue: f64,
    /// The tolerance applied to both.
    pub tolerance: f64,
}

impl fmt::Display for KypReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "KYP certificate: {} (λ_max of the KYP matrix {:.6e}, λ_min(P) {:.6e}, tolerance {:.3e})",
            self.verdict, self.max_eigenvalue, self.min_storage_eigenvalue, self.tolerance
        )
    }
}

/// Checks that the quadratic storage `V = ½ xᵀPx` proves the passivity of `sys`:
///
/// ```text
/// P ⪰ 0,    K = [ AᵀP + PA    PB − Cᵀ   ]  ⪯ 0,
///               [ BᵀP − C    −(D + Dᵀ)  ]
/// ```
///
/// because `V̇ − yᵀu = ½ [x; u]ᵀ K [x; u]` (the KYP lemma in its dissipation-inequality form;
/// Willems 1972, sec. 5; Khalil 2002, lemma 6.3). A pass is a certificate; a failure says
/// only that *this* `P` does not work. For a linearised port-Hamiltonian block
/// `A = (J − R)Q`, `B = G`, `C = GᵀQ`, `D = 0` with `Q = ∇²H`, and `P = Q` gives
/// `K = diag(−2QRQ, 0)`: the certificate holds exactly, so [`super::storage_hessian`] of a
/// correct block passes and a block whose outputs do not match its storage fails.
///
/// The tolerance is `1e-7 · max(1, max|Kᵢⱼ|, max|Pᵢⱼ|)`: `P` from second differences is exact
/// to about `ε|H|/h² ≈ 10⁻⁸` relative, `A, B, C` to `10⁻¹³`.
///
/// # Errors
/// [`VerifyError::WrongSize`] when `P` is not `n×n` or the system is not square.
pub fn kyp_certificate(sys: &LinearSystem, p: &Mat<f64>) -> Result<KypReport, VerifyError> {
    let (n, m) = (sys.states(), sys.inputs());
    check_len(
        "outputs (a passivity test needs as many as inputs)",
        m,
        sys.outputs(),
    )?;
    check_len("rows of P", n, p.nrows())?;
    check_len("columns of P", n, p.ncols())?;
    let atp = sys.a.transpose() * p;
    let pb = p * &sys.b;
    let mut k = Mat::<f64>::zeros(n + m, n + m);
    for i in 0..n {
        for j in 0..n {
            k[(i, j)] = atp[(i, j)] + atp[(j, i)];
        }
        for j in 0..m {
            let v = pb[(i, j)] - sys.c[(j, i)];
            k[(i, n + j)] = v;
            k[(n + j, i)] = v;
        }
    }
    for i in 0..m {
        for j in 0..m {
            k[(n + i, n + j)] = -(sys.d[(i, j)] + sys.d[(j, i)]);
        }
    }
    let tolerance = 1e-7 * 1f64.max(max_abs(&k)).max(max_abs(p));
    let ek = symmetric_eigenvalues(&k, "the KYP matrix")?;
    let ep = symmetric_eigenvalues(p, "P")?;
    let max_eigenvalue = ek.last().copied().unwrap_or(0.0);
    let min_storage_eigenvalue = ep.first().copied().unwrap_or(0.0);
    let pass = max_eigenvalue <= tolerance && min_storage_eigenvalue >= -tolerance;
    Ok(KypReport {
        verdict: if pass {
            Verdict::Pass
        } else {
            Verdict::Violation
        },
        max_eigenvalue,
        min_storage_eigenvalue,
        tolerance,
    })
}
