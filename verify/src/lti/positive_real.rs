//! Positive-realness and the input-feedforward passivity index by Hamiltonian level sets
//! (documented on [`positive_real`]).
use core::fmt;

use faer::Mat;
use faer::prelude::Solve;

use super::LinearSystem;
use crate::dense::symmetric_eigenvalues;
use crate::error::{VerifyError, check_len};
use crate::verdict::{Tolerance, Verdict};

/// Options of [`positive_real`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositiveRealOptions {
    /// The shift `σ₀ = shift · ω_ref` for marginally stable systems (default `1e-4`).
    pub shift: f64,
    /// The tolerance on `ν` (relative to the size of `G`, see [`positive_real`]; default
    /// `1e-6` relative, `1e-12` absolute).
    pub tolerance: Tolerance,
    /// The smallest reference frequency \[rad/s\] (default 1).
    pub reference_frequency: f64,
    /// The number of log-spaced frequencies of the initial grid (default 64), over
    /// `[10⁻⁴, 10⁴] · ω_ref`, with the moduli of the eigenvalues of `A` added.
    pub grid_points: usize,
    /// The largest number of level-set iterations (default 50).
    pub max_iterations: usize,
}

impl Default for PositiveRealOptions {
    fn default() -> Self {
        Self {
            shift: 1e-4,
            tolerance: Tolerance::new(1e-6, 1e-12),
            reference_frequency: 1.0,
            grid_points: 64,
            max_iterations: 50,
        }
    }
}

/// Why a linear system is not positive real.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LtiViolation {
    /// `A` has an eigenvalue with `Re λ > σ₀/2`.
    UnstableMode {
        /// Its real part \[1/s\].
        re: f64,
        /// Its imaginary part \[rad/s\].
        im: f64,
    },
    /// `½λ_min(G(σ + jω) + G(σ + jω)*) < −tol` at this frequency.
    NegativeHermitianPart {
        /// The witness frequency `ω` \[rad/s\] (`∞` for `D + Dᵀ` indefinite).
        frequency: f64,
        /// `½λ_min` there.
        value: f64,
    },
}

/// The outcome of [`positive_real`].
#[derive(Clone, Debug, PartialEq)]
pub struct PositiveRealReport {
    /// The verdict.
    pub verdict: Verdict,
    /// The input-feedforward passivity index: the smallest `½λ_min(Φ(ω))` found (an upper
    /// bound on `ν*`, attained at [`worst_frequency`](Self::worst_frequency)). `NaN` for an
    /// unstable system.
    pub index: f64,
    /// A certified lower bound on `ν*`, when the last level set had no crossing.
    pub certified_lower_bound: Option<f64>,
    /// The frequency of the smallest value \[rad/s\] (`∞` when it is `D + Dᵀ`'s).
    pub worst_frequency: f64,
    /// `max Re λ(A)`.
    pub spectral_abscissa: f64,
    /// The line `Re s = σ` the test ran on.
    pub shift: f64,
    /// The tolerance on `ν`.
    pub tolerance: f64,
    /// The level-set iterations used.
    pub iterations: usize,
    /// Why it fails, for a violation.
    pub violation: Option<LtiViolation>,
}

impl fmt::Display for PositiveRealReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "positive-real test: {}; passivity index ν = {:.6e} at ω = {:.6e} rad/s",
            self.verdict, self.index, self.worst_frequency
        )?;
        if let Some(lb) = self.certified_lower_bound {
            write!(f, " (certified ν ≥ {lb:.6e})")?;
        }
        write!(
            f,
            "; spectral abscissa {:.3e}, shift σ = {:.3e}, tolerance {:.3e}, {} iterations",
            self.spectral_abscissa, self.shift, self.tolerance, self.iterations
        )?;
        if let Some(v) = &self.violation {
            match v {
                LtiViolation::UnstableMode { re, im } => {
                    write!(f, "; unstable mode λ = {re:.6e} + {im:.6e} j")?
                }
                LtiViolation::NegativeHermitianPart { frequency, value } => {
                    if frequency.is_infinite() {
                        write!(f, "; ½λ_min(D + Dᵀ) = {value:.6e} < 0 (as ω → ∞)")?
                    } else {
                        write!(
                            f,
                            "; ½λ_min(G + G*) = {value:.6e} < 0 at s = σ + j{frequency:.6e}"
                        )?
                    }
                }
            }
        }
        Ok(())
    }
}

fn frobenius(m: &Mat<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s += m[(i, j)] * m[(i, j)];
        }
    }
    s.sqrt()
}

/// `½ λ_min(G(σ + jω) + G(σ + jω)*)`, with the Hermitian matrix embedded as the real
/// symmetric `[Φ_r, −Φ_i; Φ_i, Φ_r]` (same eigenvalues, each twice).
fn half_min_eig(sys: &LinearSystem, sigma: f64, omega: f64) -> Result<f64, VerifyError> {
    let (gr, gi) = sys.frequency_response(sigma, omega);
    let m = gr.nrows();
    let mut e = Mat::<f64>::zeros(2 * m, 2 * m);
    for i in 0..m {
        for j in 0..m {
            let pr = gr[(i, j)] + gr[(j, i)];
            let pi = gi[(i, j)] - gi[(j, i)];
            e[(i, j)] = pr;
            e[(m + i, m + j)] = pr;
            e[(i, m + j)] = -pi;
            e[(m + i, j)] = pi;
        }
    }
    let ev = symmetric_eigenvalues(&e, "G(jω) + G(jω)*")?;
    Ok(0.5 * ev[0])
}

/// The non-negative imaginary parts of the (numerically) imaginary eigenvalues of `M(ν)`.
fn crossings(
    sys: &LinearSystem,
    sigma: f64,
    nu: f64,
    omega_ref: f64,
) -> Result<Vec<f64>, VerifyError> {
    let (n, m) = (sys.states(), sys.inputs());
    let mut r = Mat::<f64>::zeros(m, m);
    for i in 0..m {
        for j in 0..m {
            r[(i, j)] = sys.d[(i, j)] + sys.d[(j, i)];
        }
        r[(i, i)] -= 2.0 * nu;
    }
    let lu = r.partial_piv_lu();
    let mut rc = sys.c.clone(); // R⁻¹C
    lu.solve_in_place(&mut rc);
    let mut rbt = sys.b.transpose().to_owned(); // R⁻¹Bᵀ
    lu.solve_in_place(&mut rbt);
    let f = &sys.a - &sys.b * &rc; // A − B R⁻¹ C (before the shift)
    let g = &sys.b * &rbt;
    let h = sys.c.transpose() * &rc;
    let mut ham = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            ham[(i, j)] = f[(i, j)];
            ham[(i, n + j)] = -g[(i, j)];
            ham[(n + i, j)] = h[(i, j)];
            ham[(n + i, n + j)] = -f[(j, i)];
        }
        ham[(i, i)] -= sigma;
        ham[(n + i, n + i)] += sigma;
    }
    let ev = ham.eigenvalues().map_err(|_| VerifyError::Numerical {
        what: "the eigenvalues of the Hamiltonian matrix".into(),
    })?;
    let mut w: Vec<f64> = ev
        .iter()
        .filter(|z| z.im >= 0.0 && z.re.abs() <= 1e-7 * (z.re.hypot(z.im)).max(omega_ref))
        .map(|z| z.im)
        .collect();
    w.sort_by(f64::total_cmp);
    Ok(w)
}

/// Tests whether the square linear system `sys` is positive real and computes its
/// input-feedforward passivity index.
///
///
/// # Method
/// Let `Φ(ω) = G(σ + jω) + G(σ + jω)*` on a line `Re s = σ ≥ 0` and
/// `ν(ω) = ½ λ_min(Φ(ω))`; the index is `ν* = inf_ω ν(ω)` (`ω ≥ 0` suffices: for a real system
/// `Φ(−ω)` is the conjugate of `Φ(ω)`). For a level `ν < ν_∞ := ½ λ_min(D + Dᵀ)` put
/// `R = D + Dᵀ − 2νI ≻ 0`, `A_σ = A − σI` and
///
/// ```text
/// M(ν) = [ A_σ − B R⁻¹ C        −B R⁻¹ Bᵀ          ]
///        [ Cᵀ R⁻¹ C            −(A_σ − B R⁻¹ C)ᵀ   ].
/// ```
///
/// `det Φ_ν(s) = det R · det(sI − M(ν)) / det(sI − A_Φ)` for the realisation
/// `A_Φ = diag(A_σ, −A_σᵀ)` of `Φ_ν = G_σ(s) + G_σ(−s)ᵀ − 2νI`, so when `A_σ` is Hurwitz
/// (no eigenvalue of `A_Φ` on the imaginary axis) `Φ(ω) − 2νI` is singular exactly at the
/// frequencies `ω` with `jω` an eigenvalue of `M(ν)` (Boyd, Balakrishnan & Kabamba, "A
/// bisection method for computing the H∞ norm of a transfer matrix and related problems",
/// Math. Control Signals Systems 2, 1989; for passivity: Grivet-Talocia, "Passivity
/// enforcement via perturbation of Hamiltonian matrices", IEEE TCAS-I 51, 2004). Since
/// `Φ(∞) = D + Dᵀ ≻ 2νI`, continuity gives: **no imaginary eigenvalue of `M(ν)` ⇔
/// `Φ(ω) ≻ 2νI` for all `ω`**, i.e. `ν* ≥ ν` is certified.
///
/// The algorithm (the level-set iteration of Boyd–Balakrishnan for a minimum instead of a
/// maximum): start from `ν̄ = min(ν_∞, min over a frequency grid of ν(ω))`, which is an upper
/// bound attained at a witness frequency. Test the level `ν̄ − tol`: without imaginary
/// eigenvalues, `ν* ∈ [ν̄ − tol, ν̄]` is certified; otherwise the imaginary eigenvalues
/// `jωᵢ` are the crossings of the level, the midpoints of consecutive crossings hold values
/// below it, and `ν̄` decreases to the smallest value found there. The iteration converges
/// quadratically (as the BBK/Bruinsma–Steinbuch H∞ algorithms).
///
/// Verdicts: **Violation** when `ν̄ < −tol` (a witness: at `s = σ + jω_w` with `σ ≥ 0`,
/// `Re G(s) ⪰ 0` fails, so `G` is not positive real) or when `A` has an eigenvalue with
/// `Re λ > σ₀/2` (unstable); **Pass** when the level `ν̄ − tol ≥ −2 tol` is certified;
/// **Inconclusive** otherwise (the iteration did not settle within `max_iterations`).
///
/// # Marginally stable systems: the shift
/// Lossless elements (a mass, an undamped spring–mass) put eigenvalues of `A` on the
/// imaginary axis, where the Hamiltonian test does not apply. If `A` has an eigenvalue with
/// `Re λ ≥ −σ₀`, `σ₀ = shift · ω_ref`, the test runs on the line `σ = σ₀` (so `A_σ` is
/// Hurwitz); otherwise on the imaginary axis (`σ = 0`). `G` positive real implies
/// `Re G(s) ⪰ 0` on `Re s = σ₀`, so a violation found there is a violation of `G`. The
/// converse holds on `Re s ≥ σ₀` (minimum principle for the harmonic `Re xᴴG(s)x` of a
/// proper `G`), and a violation of `G` on the imaginary axis of depth `δ` persists on the line
/// up to `O(σ₀ |dΦ/dσ|)`: the shifted test misses only violations confined to the strip
/// `0 < Re s < σ₀`, which for the default `shift = 1e-4` means behaviour on time scales
/// `10⁴` times slower than `1/ω_ref`. At a simple pole `jω₀` with residue `K` the shifted
/// Hermitian part is `≈ 2σ₀ Kₕ/(σ₀² + (ω − ω₀)²)`: positive for the Hermitian `K ⪰ 0` of a
/// passive system, and `≈ 2λ_min(Kₕ)/σ₀`, hugely negative, for a non-passive residue.
///
/// # Assumptions and limits
/// - The realisation is tested as given: an unstable mode that is uncontrollable or
///   unobservable is still reported as a violation (conservative; reduce the realisation).
/// - Square systems only (`p = m`): passivity pairs each output with an input.
/// - Eigenvalues count as imaginary when `|Re λ| ≤ 10⁻⁷ · max(|λ|, ω_ref)`; tangential
///   crossings within that band may cost iterations (then Inconclusive), never a false Pass.
/// - For `D + Dᵀ` singular (strictly proper `G`, the common case of linearised mechanical
///   blocks) the first level is `−tol`, i.e. the test is the Hamiltonian test of the
///   regularised `G + tol·I`: `R = 2 tol I` makes `M` of size `‖B‖‖C‖/tol`, which costs
///   `log₁₀(scale/tol)` digits of eigenvalue accuracy (6 with the defaults).
/// - `tol = relative · (‖D‖_F + ‖B‖_F ‖C‖_F / ω_ref) + absolute`: the size of `G` away from
///   resonances, with `ω_ref = max(ρ(A), reference_frequency)`.
///
/// # Errors
/// [`VerifyError::WrongSize`] for a non-square system, [`VerifyError::InvalidParameter`] for
/// bad options, [`VerifyError::Numerical`] if an eigen-solver fails. A system that is not
/// positive real is **not** an error: it is a report with [`Verdict::Violation`].
///
/// # Example
/// ```
/// use faer::mat;
/// use phorce_verify::lti::{LinearSystem, PositiveRealOptions, positive_real};
/// // G(s) = 1/(s + 1) + 0.1: Re G(jω) = 1/(1 + ω²) + 0.1 ≥ 0.1, the index is 0.1 (ω → ∞).
/// let g = LinearSystem::new(mat![[-1.0]], mat![[1.0]], mat![[1.0]], mat![[0.1]]).unwrap();
/// let r = positive_real(&g, &PositiveRealOptions::default()).unwrap();
/// assert!(r.verdict.is_pass() && (r.index - 0.1).abs() < 1e-6, "{r}");
/// ```
pub fn positive_real(
    sys: &LinearSystem,
    opts: &PositiveRealOptions,
) -> Result<PositiveRealReport, VerifyError> {
    let (n, m) = (sys.states(), sys.inputs());
    check_len(
        "outputs (a passivity test needs as many as inputs)",
        m,
        sys.outputs(),
    )?;
    opts.tolerance.check()?;
    for (name, v) in [
        ("shift", opts.shift),
        ("reference_frequency", opts.reference_frequency),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(VerifyError::InvalidParameter {
                name: name.into(),
                requirement: "must be finite and > 0".into(),
                value: v,
            });
        }
    }
    let eig = if n > 0 {
        sys.a.eigenvalues().map_err(|_| VerifyError::Numerical {
            what: "the eigenvalues of A".into(),
        })?
    } else {
        Vec::new()
    };
    let alpha = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    let rho = eig.iter().map(|z| z.re.hypot(z.im)).fold(0.0, f64::max);
    let omega_ref = rho.max(opts.reference_frequency);
    let sigma0 = opts.shift * omega_ref;
    let tol = opts
        .tolerance
        .at(frobenius(&sys.d) + frobenius(&sys.b) * frobenius(&sys.c) / omega_ref);
    let mut report = PositiveRealReport {
        verdict: Verdict::Violation,
        index: f64::NAN,
        certified_lower_bound: None,
        worst_frequency: f64::NAN,
        spectral_abscissa: alpha,
        shift: 0.0,
        tolerance: tol,
        iterations: 0,
        violation: None,
    };
    if let Some(z) = eig.iter().find(|z| z.re > 0.5 * sigma0) {
        report.violation = Some(LtiViolation::UnstableMode { re: z.re, im: z.im });
        return Ok(report);
    }
    let sigma = if alpha >= -sigma0 { sigma0 } else { 0.0 };
    report.shift = sigma;
    // ν_∞ = ½ λ_min(D + Dᵀ).
    let mut dd = Mat::<f64>::zeros(m, m);
    for i in 0..m {
        for j in 0..m {
            dd[(i, j)] = sys.d[(i, j)] + sys.d[(j, i)];
        }
    }
    let nu_inf = 0.5
        * symmetric_eigenvalues(&dd, "D + Dᵀ")?
            .first()
            .copied()
            .unwrap_or(0.0);
    let (mut best, mut best_w) = (nu_inf, f64::INFINITY);
    if n > 0 {
        let mut grid: Vec<f64> = vec![0.0];
        let k = opts.grid_points.max(2);
        for i in 0..k {
            let e = -4.0 + 8.0 * i as f64 / (k - 1) as f64;
            grid.push(omega_ref * 10f64.powf(e));
        }
        grid.extend(eig.iter().map(|z| z.im.abs()));
        grid.extend(eig.iter().map(|z| z.re.hypot(z.im)));
        for w in grid {
            let v = half_min_eig(sys, sigma, w)?;
            if v < best {
                (best, best_w) = (v, w);
            }
        }
        loop {
            if report.iterations >= opts.max_iterations {
                break;
            }
            report.iterations += 1;
            let level = best - tol;
            let w = crossings(sys, sigma, level, omega_ref)?;
            if w.is_empty() {
                report.certified_lower_bound = Some(level);
                break;
            }
            let mut probes: Vec<f64> = w.clone();
            probes.push(0.5 * w[0]);
            probes.extend(w.windows(2).map(|p| 0.5 * (p[0] + p[1])));
            let before = best;
            for p in probes {
                let v = half_min_eig(sys, sigma, p)?;
                if v < best {
                    (best, best_w) = (v, p);
                }
            }
            if best > before - 0.25 * tol {
                // The crossings did not reveal a lower value: a tangency within round-off.
                break;
            }
        }
    } else {
        report.certified_lower_bound = Some(nu_inf);
    }
    report.index = best;
    report.worst_frequency = best_w;
    report.verdict = if best < -tol {
        report.violation = Some(LtiViolation::NegativeHermitianPart {
            frequency: best_w,
            value: best,
        });
        Verdict::Violation
    } else if report
        .certified_lower_bound
        .is_some_and(|lb| lb >= -2.0 * tol)
    {
        Verdict::Pass
    } else {
        Verdict::Inconclusive
    };
    Ok(report)
}
