//! Structural audits: the matrix properties passivity rests on.
//!
//! | audit | property | why |
//! |---|---|---|
//! | [`symmetric_positive_definite`], [`mass_matrix`] | `M = Mᵀ ≻ 0` | kinetic energy `½q̇ᵀMq̇` is a storage |
//! | [`skew_symmetric`], [`coriolis_skew`] | `Ṁ − 2C` skew | `q̇ᵀ(Ṁ − 2C)q̇ = 0`: the rigid robot is passive from `τ` to `q̇` (Ortega & Spong, "Adaptive motion control of rigid robots: a tutorial", Automatica 25, 1989, property 2) |
//! | [`positive_semidefinite`] | `R = Rᵀ ⪰ 0` | a port-Hamiltonian block dissipates `∇Hᵀ R ∇H ≥ 0` |
//! | [`port_hamiltonian_structure`] | `J = −Jᵀ`, `R ⪰ 0` at a state | the PH power balance |
//!
//! Each returns a [`MatrixReport`] with the worst value and a verdict. Eigenvalues are
//! computed with faer.
//!
//! # Tolerances
//! A matrix assembled in floating point is symmetric or skew to a few ulps of its largest
//! entry, and its eigenvalues are exact to about `n ε ‖M‖` (Weyl's inequality for a
//! symmetric perturbation of norm `≤ n ε ‖M‖`, Golub & Van Loan, *Matrix Computations*, 4th
//! ed., thm. 8.1.5). The default relative tolerance `1e-9 · max(1, max|Mᵢⱼ|)` admits both and
//! no matrix that is wrong by design. For `Ṁ − 2C`, `Ṁ` comes from finite differences and its
//! estimated error is added (see [`coriolis_skew`]).

use core::fmt;

use faer::Mat;
use nalgebra::{DMatrix, DMatrixViewMut, DVector, DefaultAllocator, Dim, OVector};
use phorce_core::block::PortHamiltonian;
use phorce_dynamics::{JointAllocator, RobotData, RobotModel, algorithms};

use crate::dense::{max_abs, symmetric_eigenvalues, to_faer};
use crate::error::{VerifyError, check_len};
use crate::verdict::Verdict;

/// The default relative tolerance of the structural audits.
pub const DEFAULT_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Which property a [`MatrixReport`] checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatrixProperty {
    /// Symmetric positive definite.
    PositiveDefinite,
    /// Symmetric positive semi-definite.
    PositiveSemiDefinite,
    /// Skew-symmetric.
    SkewSymmetric,
}

/// The outcome of a structural audit of one matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct MatrixReport {
    /// What was audited (e.g. `M(q)`).
    pub name: String,
    /// The property checked.
    pub property: MatrixProperty,
    /// The verdict.
    pub verdict: Verdict,
    /// For (semi-)definiteness: `max|Mᵢⱼ − Mⱼᵢ|`; for skewness: `max|Mᵢⱼ + Mⱼᵢ|`.
    pub asymmetry: f64,
    /// The smallest eigenvalue of the symmetric part (definiteness only; `NaN` otherwise).
    pub min_eigenvalue: f64,
    /// The largest eigenvalue of the symmetric part (definiteness only; `NaN` otherwise).
    pub max_eigenvalue: f64,
    /// The tolerance applied to the asymmetry and to the smallest eigenvalue.
    pub tolerance: f64,
}

impl fmt::Display for MatrixReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.property {
            MatrixProperty::SkewSymmetric => write!(
                f,
                "{} skew-symmetric: {} (max |Aᵢⱼ + Aⱼᵢ| = {:.3e}, tolerance {:.3e})",
                self.name, self.verdict, self.asymmetry, self.tolerance
            ),
            p => write!(
                f,
                "{} {}: {} (eigenvalues in [{:.6e}, {:.6e}], max |Aᵢⱼ − Aⱼᵢ| = {:.3e}, tolerance {:.3e})",
                self.name,
                if p == MatrixProperty::PositiveDefinite {
                    "symmetric positive definite"
                } else {
                    "symmetric positive semi-definite"
                },
                self.verdict,
                self.min_eigenvalue,
                self.max_eigenvalue,
                self.asymmetry,
                self.tolerance
            ),
        }
    }
}

fn square(what: &str, m: &DMatrix<f64>) -> Result<Mat<f64>, VerifyError> {
    if m.nrows() != m.ncols() {
        return Err(VerifyError::NotSquare {
            what: what.into(),
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Ok(to_faer(m))
}

fn definiteness(
    name: &str,
    m: &DMatrix<f64>,
    strict: bool,
    relative: f64,
    extra: f64,
) -> Result<MatrixReport, VerifyError> {
    let a = square(name, m)?;
    let n = a.nrows();
    let tolerance = relative * max_abs(&a).max(1.0) + extra;
    let mut asym = 0.0_f64;
    for j in 0..n {
        for i in 0..n {
            asym = asym.max((a[(i, j)] - a[(j, i)]).abs());
        }
    }
    let finite = (0..n).all(|j| (0..n).all(|i| a[(i, j)].is_finite()));
    let eig = if finite {
        symmetric_eigenvalues(&a, name)?
    } else {
        vec![f64::NAN]
    };
    let (lo, hi) = (
        eig.first().copied().unwrap_or(f64::INFINITY),
        eig.last().copied().unwrap_or(f64::NEG_INFINITY),
    );
    let ok_eig = if strict {
        lo > tolerance
    } else {
        lo >= -tolerance
    };
    let pass = finite && asym <= tolerance && (n == 0 || ok_eig);
    Ok(MatrixReport {
        name: name.into(),
        property: if strict {
            MatrixProperty::PositiveDefinite
        } else {
            MatrixProperty::PositiveSemiDefinite
        },
        verdict: if pass {
            Verdict::Pass
        } else {
            Verdict::Violation
        },
        asymmetry: asym,
        min_eigenvalue: lo,
        max_eigenvalue: hi,
        tolerance,
    })
}

/// Audits `M = Mᵀ ≻ 0`: asymmetry and `−λ_min` within the default tolerance, i.e. the
/// smallest eigenvalue must exceed the round-off level `1e-9 · max(1, max|Mᵢⱼ|)`.
///
/// # Errors
/// [`VerifyError::NotSquare`]; [`VerifyError::Numerical`] if the eigen-solver fails.
pub fn symmetric_positive_definite(
    name: &str,
    m: &DMatrix<f64>,
) -> Result<MatrixReport, VerifyError> {
    definiteness(name, m, true, DEFAULT_RELATIVE_TOLERANCE, 0.0)
}

/// Audits `R = Rᵀ ⪰ 0` (the smallest eigenvalue may be negative down to the tolerance).
///
/// # Errors
/// As [`symmetric_positive_definite`].
pub fn positive_semidefinite(name: &str, m: &DMatrix<f64>) -> Result<MatrixReport, VerifyError> {
    definiteness(name, m, false, DEFAULT_RELATIVE_TOLERANCE, 0.0)
}

fn skew_with(name: &str, m: &DMatrix<f64>, tolerance: f64) -> Result<MatrixReport, VerifyError> {
    let a = square(name, m)?;
    let n = a.nrows();
    let mut worst = 0.0_f64;
    for j in 0..n {
        for i in 0..n {
            let s = (a[(i, j)] + a[(j, i)]).abs();
            worst = if s.is_nan() { f64::NAN } else { worst.max(s) };
        }
    }
    Ok(MatrixReport {
        name: name.into(),
        property: MatrixProperty::SkewSymmetric,
        verdict: if worst <= tolerance {
            Verdict::Pass
        } else {
            Verdict::Violation
        },
        asymmetry: worst,
        min_eigenvalue: f64::NAN,
        max_eigenvalue: f64::NAN,
        tolerance,
    })
}

/// Audits `A = −Aᵀ`: `max|Aᵢⱼ + Aⱼᵢ| ≤ 1e-9 · max(1, max|Aᵢⱼ|)`.
///
/// # Errors
/// [`VerifyError::NotSquare`].
pub fn skew_symmetric(name: &str, m: &DMatrix<f64>) -> Result<MatrixReport, VerifyError> {
    let scale = m.amax().max(1.0);
    skew_with(name, m, DEFAULT_RELATIVE_TOLERANCE * scale)
}

/// Audits `M(q) = Mᵀ ≻ 0` for a robot model (CRBA).
///
/// # Errors
/// [`VerifyError::Dynamics`] for a `q` of the wrong size.
pub fn mass_matrix<D: Dim>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &OVector<f64, D>,
) -> Result<MatrixReport, VerifyError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let m = algorithms::crba(model, data, q)?;
    let m = DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    symmetric_positive_definite("M(q)", &m)
}

/// Audits that `Ṁ − 2C` is skew-symmetric at `(q, q̇)`, for a given `C` and a mass-matrix
/// function `mass(q, out)`.
///
/// # Math
/// `Ṁ = dM(q + s q̇)/ds` at `s = 0` by the fourth-order central difference with step
/// `h = ε^{1/5}/max(‖q̇‖∞, 1)·max(‖q‖∞, 1)` (so that `h q̇` is a small displacement), evaluated
/// at `h` and `2h`; the Richardson value `(16 Ṁ_h − Ṁ_{2h})/15` is used, and
/// `e = max|Ṁ_h − Ṁ_{2h}|/15 + 4 · 64 ε max|M|/h` bounds its error (see [`crate::rate`] for
/// the same construction). `Ṁ − 2C` is skew when `max|N + Nᵀ| ≤ 1e-9 · scale + 2e`, where
/// `scale = max(1, max|Ṁ|, max|2C|)`: its entries each carry the error of one entry of `Ṁ`
/// twice.
///
/// # Errors
/// [`VerifyError::WrongSize`] when the sizes of `q`, `v`, `c` or `mass`'s output differ.
pub fn mdot_minus_2c_skew<F>(
    mut mass: F,
    c: &DMatrix<f64>,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Result<MatrixReport, VerifyError>
where
    F: FnMut(&DVector<f64>, &mut DMatrix<f64>) -> Result<(), VerifyError>,
{
    let n = q.len();
    check_len("v", n, v.len())?;
    check_len("rows of C", n, c.nrows())?;
    check_len("columns of C", n, c.ncols())?;
    let h = f64::EPSILON.powf(0.2) * q.amax().max(1.0) / v.amax().max(1.0);
    let mut m = DMatrix::zeros(n, n);
    let mut at = |s: f64, out: &mut DMatrix<f64>| -> Result<(), VerifyError> {
        let qs = q + v * s;
        mass(&qs, out)?;
        check_len("rows of M", n, out.nrows())?;
        check_len("columns of M", n, out.ncols())
    };
    let mut vals = Vec::with_capacity(6);
    for s in [-h, h, -2.0 * h, 2.0 * h, -4.0 * h, 4.0 * h] {
        at(s, &mut m)?;
        vals.push(m.clone());
    }
    let d1 = (&vals[2] - &vals[0] * 8.0 + &vals[1] * 8.0 - &vals[3]) / (12.0 * h);
    let d2 = (&vals[4] - &vals[2] * 8.0 + &vals[3] * 8.0 - &vals[5]) / (24.0 * h);
    let mdot = (&d1 * 16.0 - &d2) / 15.0;
    let mmax = vals.iter().map(|m| m.amax()).fold(0.0, f64::max);
    let err = (&d1 - &d2).amax() / 15.0 + 4.0 * 64.0 * f64::EPSILON * mmax / h;
    let nmat = &mdot - c * 2.0;
    let scale = 1f64.max(mdot.amax()).max(2.0 * c.amax());
    skew_with(
        "Ṁ − 2C",
        &nmat,
        DEFAULT_RELATIVE_TOLERANCE * scale + 2.0 * err,
    )
}

/// Audits that `Ṁ − 2C` is skew at `(q, q̇)` for a robot model, with phorce-dynamics' CRBA and
/// Coriolis matrix ([`algorithms::coriolis_matrix`]). See [`mdot_minus_2c_skew`] for the
/// finite difference and its tolerance.
///
/// # Errors
/// [`VerifyError::Dynamics`] for arguments of the wrong size.
pub fn coriolis_skew<D: Dim>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &OVector<f64, D>,
    v: &OVector<f64, D>,
) -> Result<MatrixReport, VerifyError>
where
    DefaultAllocator: JointAllocator<D>,
{
    let cm = algorithms::coriolis_matrix(model, data, q, v)?;
    let c = DMatrix::from_fn(cm.nrows(), cm.ncols(), |i, j| cm[(i, j)]);
    let qd = DVector::from_iterator(q.len(), q.iter().copied());
    let vd = DVector::from_iterator(v.len(), v.iter().copied());
    let mut qg = q.clone();
    mdot_minus_2c_skew(
        |qs, out| {
            for i in 0..qs.len() {
                qg[i] = qs[i];
            }
            let m = algorithms::crba(model, data, &qg)?;
            *out = DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
            Ok(())
        },
        &c,
        &qd,
        &vd,
    )
}

/// The structural audit of a port-Hamiltonian block at one state.
#[derive(Clone, Debug, PartialEq)]
pub struct PortHamiltonianStructure {
    /// `J(x) = −J(x)ᵀ`.
    pub structure: MatrixReport,
    /// `R(x) = R(x)ᵀ ⪰ 0`.
    pub dissipation: MatrixReport,
}

impl PortHamiltonianStructure {
    /// Pass when both parts pass.
    pub fn verdict(&self) -> Verdict {
        if self.structure.verdict.is_pass() && self.dissipation.verdict.is_pass() {
            Verdict::Pass
        } else {
            Verdict::Violation
        }
    }
}

impl fmt::Display for PortHamiltonianStructure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.structure)?;
        write!(f, "{}", self.dissipation)
    }
}

/// Audits `J(x) = −Jᵀ` and `R(x) = Rᵀ ⪰ 0` of a port-Hamiltonian block at `x`.
///
/// # Errors
/// [`VerifyError::WrongSize`] for an `x` of the wrong size.
pub fn port_hamiltonian_structure(
    block: &dyn PortHamiltonian,
    x: &[f64],
) -> Result<PortHamiltonianStructure, VerifyError> {
    let n = block.state_dim();
    check_len("the state x", n, x.len())?;
    let mut j = DMatrix::zeros(n, n);
    let mut r = DMatrix::zeros(n, n);
    block.structure(x, DMatrixViewMut::from(&mut j));
    block.dissipation_matrix(x, DMatrixViewMut::from(&mut r));
    Ok(PortHamiltonianStructure {
        structure: skew_symmetric("J(x)", &j)?,
        dissipation: positive_semidefinite("R(x)", &r)?,
    })
}

/// The outcome of a structural audit over many random states.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepReport<T> {
    /// Pass when every state passes.
    pub verdict: Verdict,
    /// The number of random states audited (up to the first failure).
    pub cases: u32,
    /// The shrunk state on which the audit failed, and its report.
    pub counterexample: Option<(T, MatrixReport)>,
}

impl<T: fmt::Debug> fmt::Display for SweepReport<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "structural sweep: {} ({} states)",
            self.verdict, self.cases
        )?;
        if let Some((x, r)) = &self.counterexample {
            write!(f, "; counterexample (shrunk) {x:?}: {r}")?;
        }
        Ok(())
    }
}

/// Runs a structural `audit` on `cases` random states from `strategy` (proptest, fixed
/// `seed`, ChaCha generator) and shrinks a failing state.
///
/// # Errors
/// The first error `audit` returns; [`VerifyError::Aborted`] when the strategy rejects too
/// many states.
///
/// # Example
/// ```
/// use phorce_verify::{strategies, structural};
/// let spd = strategies::spd_matrix(4, 0.1, 10.0).unwrap();
/// let r = structural::sweep(spd, 32, 1, |m| structural::symmetric_positive_definite("K", m)).unwrap();
/// assert!(r.verdict.is_pass(), "{r}");
/// ```
pub fn sweep<S, F>(
    strategy: S,
    cases: u32,
    seed: u64,
    audit: F,
) -> Result<SweepReport<S::Value>, VerifyError>
where
    S: proptest::strategy::Strategy,
    F: Fn(&S::Value) -> Result<MatrixReport, VerifyError>,
{
    use core::cell::{Cell, RefCell};
    use proptest::test_runner::{
        Config, RngAlgorithm, RngSeed, TestCaseError, TestError, TestRunner,
    };
    let mut runner = TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        rng_algorithm: RngAlgorithm::ChaCha,
        failure_persistence: None,
        ..Config::default()
    });
    let error = RefCell::new(None);
    let evaluated = Cell::new(0u32);
    let failed_at = Cell::new(None::<u32>);
    let result = runner.run(&strategy, |x| {
        if failed_at.get().is_none() {
            evaluated.set(evaluated.get() + 1);
        }
        match audit(&x) {
            Ok(r) if r.verdict.is_pass() => Ok(()),
            Ok(_) => {
                if failed_at.get().is_none() {
                    failed_at.set(Some(evaluated.get()));
                }
                Err(TestCaseError::fail("structural violation"))
            }
            Err(e) => {
                *error.borrow_mut() = Some(e);
                Err(TestCaseError::fail("audit error"))
            }
        }
    });
    if let Some(e) = error.into_inner() {
        return Err(e);
    }
    let cases = failed_at.get().unwrap_or(evaluated.get());
    match result {
        Ok(()) => Ok(SweepReport {
            verdict: Verdict::Pass,
            cases,
            counterexample: None,
        }),
        Err(TestError::Abort(reason)) => Err(VerifyError::Aborted {
            reason: reason.to_string(),
        }),
        Err(TestError::Fail(_, x)) => {
            let r = audit(&x)?;
            Ok(SweepReport {
                verdict: Verdict::Violation,
                cases,
                counterexample: Some((x, r)),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definiteness_verdicts() {
        let spd = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        assert!(
            symmetric_positive_definite("A", &spd)
                .unwrap()
                .verdict
                .is_pass()
        );
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let r = symmetric_positive_definite("B", &indefinite).unwrap();
        assert!(r.verdict.is_violation());
        assert!((r.min_eigenvalue + 1.0).abs() < 1e-12, "{r}");
        let asym = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 0.0, 2.0]);
        assert!(
            symmetric_positive_definite("C", &asym)
                .unwrap()
                .verdict
                .is_violation()
        );
        let singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(
            positive_semidefinite("D", &singular)
                .unwrap()
                .verdict
                .is_pass()
        );
        assert!(
            symmetric_positive_definite("D", &singular)
                .unwrap()
                .verdict
                .is_violation()
        );
        assert!(matches!(
            positive_semidefinite("E", &DMatrix::zeros(2, 3)),
            Err(VerifyError::NotSquare {
                rows: 2,
                cols: 3,
                ..
            })
        ));
    }

    #[test]
    fn skew_verdicts() {
        let j = DMatrix::from_row_slice(2, 2, &[0.0, 3.0, -3.0, 0.0]);
        assert!(skew_symmetric("J", &j).unwrap().verdict.is_pass());
        let bad = DMatrix::from_row_slice(2, 2, &[0.0, 3.0, -2.0, 0.0]);
        let r = skew_symmetric("J", &bad).unwrap();
        assert!(
            r.verdict.is_violation() && (r.asymmetry - 1.0).abs() < 1e-15,
            "{r}"
        );
    }
}
