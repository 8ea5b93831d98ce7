//! Damping designs for the Cartesian impedance: constant, or critical damping designed each
//! tick from the Cartesian inertia (Sec. III-A, ref. \[14\] of the paper).
//!
//! # Math (double diagonalisation)
//!
//! Albu-Schäffer, Ott, Frese & Hirzinger, *Cartesian impedance control of redundant robots:
//! recent results with the DLR-light-weight-arms*, ICRA 2003: with the Cartesian inertia
//! `Λ(q) = (J M⁻¹ Jᵀ)⁻¹` and the stiffness `K_x`, find a non-singular `Q` with
//!
//! ```text
//! Λ = Qᵀ Q,    K_x = Qᵀ K₀ Q,    K₀ = diag(k₀ᵢ)    (generalised eigenproblem K_x v = k₀ Λ v)
//! D_x = 2 Qᵀ diag(ζ √k₀ᵢ) Q
//! ```
//!
//! so that in the modal coordinates `z = Q x̃` the linearised closed loop
//! `Λ ẍ + D_x ẋ + K_x x̃ = 0` is `z̈ᵢ + 2ζ√k₀ᵢ żᵢ + k₀ᵢ zᵢ = 0`: every mode is damped with the
//! ratio `ζ` (critically for `ζ = 1`). We build `Q` without ever inverting a near-singular
//! matrix: with `A = J M⁻¹ Jᵀ = Λ⁻¹ = U S Uᵀ`, `Λ^½ = U S^-½ Uᵀ`, and
//! `A^½ K_x A^½ = V K₀ Vᵀ`, take `Q = Vᵀ Λ^½`. Then
//!
//! ```text
//! D_x = 2ζ Λ^½ (A^½ K_x A^½)^½ Λ^½,     equivalently   D_x A D_x = 4ζ² K_x
//! ```
//!
//! (the matrix form of the scalar `d = 2ζ√(kλ)`). `D_x` is symmetric positive semi-definite
//! by construction (and definite when `K_x ≻ 0`).
//!
//! # Regularisation near singular configurations
//!
//! `A = J M⁻¹ Jᵀ` is computed as the Gram matrix `YᵀY` with `Y = L⁻¹Jᵀ` (`M = LLᵀ`), so it is
//! symmetric PSD even for a rank-deficient `J`. Its eigenvalues are raised to a floor `s_min`
//! ([`CriticalDampingParams::min_inverse_inertia`]): `s̄ᵢ = max(sᵢ, s_min)`. This caps the
//! eigenvalues of the Cartesian inertia at `1/s_min`, leaves `Λ` exact where `J` is well
//! conditioned, is continuous in `A`, and keeps `D_x` finite at (and beyond) singularities.
//! The status reports when the floor was active.
//!
//! # Why not the factorisation design
//!
//! The same paper also proposes `D_x = Λ^½ D_ζ K^½ + K^½ D_ζ Λ^½`. For `Λ^½` and `K^½` that
//! do not commute this symmetrised product need not be positive semi-definite (e.g.
//! `A = [[1, 0], [0, 0]]`, `B = [[1, 1], [1, 1]]` give `AB + BA = [[2, 1], [1, 0]]`, with a
//! negative eigenvalue, and small PD perturbations keep it so), and an indefinite `D_x` would
//! generate energy. Double diagonalisation is PSD by construction, so it is the only
//! configuration-dependent design offered.

use nalgebra::{
    Cholesky, DefaultAllocator, Dim, Matrix6, OMatrix, SymmetricEigen, U6, Vector6,
    allocator::Allocator,
};

use crate::error::ControlError;
use crate::faults::{Fault, all_finite};
use crate::validate;

/// The allocator bounds of the joint-space damping design, bundled (one bound to write).
///
/// Implemented for `DefaultAllocator` for every `D: Dim` (`Const<N>` and `Dyn`).
pub trait DampingAllocator<D: Dim>: Allocator<U6, D> + Allocator<D, D> + Allocator<D, U6> {}

impl<D: Dim, A> DampingAllocator<D> for A where
    A: Allocator<U6, D> + Allocator<D, D> + Allocator<D, U6>
{
}

/// A constant damping matrix `D_x` (symmetric positive semi-definite, validated once).
///
/// # Units
///
/// N·s/m (translational block), N·m·s/rad (rotational block), base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantDamping {
    d: Matrix6<f64>,
}

impl ConstantDamping {
    /// Validates `d` (finite, symmetric, PSD) and stores its exactly symmetric part.
    ///
    /// # Errors
    ///
    /// [`ControlError::NonFinite`], [`ControlError::NotSymmetric`] or
    /// [`ControlError::NotPositiveSemiDefinite`] naming `damping.constant`.
    pub fn try_new(d: Matrix6<f64>) -> Result<Self, ControlError> {
        Ok(Self {
            d: validate::psd("damping.constant", &d)?,
        })
    }

    /// A diagonal constant damping, `D_x = diag(d)`.
    ///
    /// # Errors
    ///
    /// As [`Self::try_new`].
    pub fn diagonal(d: Vector6<f64>) -> Result<Self, ControlError> {
        Self::try_new(Matrix6::from_diagonal(&d))
    }

    /// The damping matrix `D_x`.
    #[must_use]
    pub fn matrix(&self) -> &Matrix6<f64> {
        &self.d
    }
}

/// Parameters of [`CriticalDamping`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalDampingParams {
    /// Modal damping ratio `ζ ≥ 0` (1 = critical damping). Default 1.
    pub damping_ratio: f64,
    /// Floor `s_min > 0` on the eigenvalues of `J M⁻¹ Jᵀ` [1/kg, 1/(kg·m²)], i.e. the cap
    /// `1/s_min` on the eigenvalues of `Λ`. Default `1e-4` (inertia capped at 1e4 kg,
    /// three orders of magnitude above a 7-DoF light-weight arm's Cartesian inertia, so the
    /// floor only acts close to a singularity).
    pub min_inverse_inertia: f64,
}

impl Default for CriticalDampingParams {
    fn default() -> Self {
        Self {
            damping_ratio: 1.0,
            min_inverse_inertia: 1e-4,
        }
    }
}

/// Outcome of one damping design (a status, never an error).
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DampingStatus {
    /// `D_x` designed from the exact Cartesian inertia.
    Exact,
    /// `J M⁻¹ Jᵀ` had `count` eigenvalues below the floor (smallest `min_eigenvalue`); they
    /// were raised to the floor before the design (near-singular configuration).
    Regularised {
        /// The smallest eigenvalue of `J M⁻¹ Jᵀ` before regularisation.
        min_eigenvalue: f64,
        /// How many eigenvalues were raised to the floor.
        count: usize,
    },
    /// The mass matrix is not positive definite (Cholesky pivot `pivot` is `≤ 0`); `out` was
    /// left unchanged (it keeps the previous tick's design).
    MassNotPositiveDefinite {
        /// Index of the failing pivot.
        pivot: usize,
    },
    /// An input (or the result) was not finite, or an eigen-solver did not converge; `out`
    /// was left unchanged (it keeps the previous tick's design).
    Kept(Fault),
}

impl DampingStatus {
    /// `true` when `out` holds a fresh design (exact or regularised).
    #[must_use]
    pub fn is_designed(&self) -> bool {
        matches!(self, Self::Exact | Self::Regularised { .. })
    }
}

/// Caller-owned workspace of [`CriticalDamping::design_into`], preallocated once.
///
/// # Allocation
///
/// `new` allocates for `Dyn` (once); the design then never allocates.
#[derive(Debug, Clone)]
pub struct DampingScratch<D: Dim>
where
    DefaultAllocator: DampingAllocator<D>,
{
    factor: OMatrix<f64, D, D>,
    y: OMatrix<f64, D, U6>,
}

impl<D: Dim> DampingScratch<D>
where
    DefaultAllocator: DampingAllocator<D>,
{
    /// A workspace for `n` joints (`Const::<7>` or `Dyn(n)`).
    #[must_use]
    pub fn new(n: D) -> Self {
        Self {
            factor: OMatrix::zeros_generic(n, n),
            y: OMatrix::zeros_generic(n, U6),
        }
    }
}

/// Critical (or `ζ`-ratio) damping designed each tick by double diagonalisation.
///
/// See the module docs for the math and the regularisation.
///
/// # Bad data
///
/// Non-finite `K_x`, `J` or `M`, a non-positive-definite `M`, or a non-converging
/// eigen-solver leave `out` unchanged (the previous tick's design; initialise it, e.g. with a
/// [`ConstantDamping`], before the first tick) and return the reason. If `out` itself is not
/// finite it is replaced by zero in that case. `out` is never set to a non-finite value.
///
/// # Allocation
///
/// None: 6×6 work is fixed-size, joint-space work is in the [`DampingScratch`].
///
/// # Example
///
/// ```
/// use nalgebra::{Matrix6, Matrix6x3, Matrix3, U3};
/// use phorce_control::{CriticalDamping, CriticalDampingParams, DampingScratch};
///
/// let design = CriticalDamping::try_new(CriticalDampingParams::default()).unwrap();
/// let k = Matrix6::from_diagonal_element(100.0);
/// let j = Matrix6x3::<f64>::identity(); // a 3-joint robot: rank 3 < 6, regularised
/// let m = Matrix3::from_diagonal_element(2.0);
/// let mut scratch = DampingScratch::new(U3);
/// let mut d = Matrix6::zeros();
/// let status = design.design_into(&k, &j, &m, &mut scratch, &mut d);
/// assert!(status.is_designed());
/// assert!((d[(0, 0)] - 2.0 * (100.0f64 * 2.0).sqrt()).abs() < 1e-9);
/// assert!(d.iter().all(|x| x.is_finite()));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalDamping {
    zeta: f64,
    floor: f64,
}

impl CriticalDamping {
    /// Validates the parameters.
    ///
    /// # Errors
    ///
    /// [`ControlError::OutOfRange`] naming `damping.damping_ratio` (must be in `[0, inf)`) or
    /// `damping.min_inverse_inertia` (must be in `(0, inf)`).
    pub fn try_new(params: CriticalDampingParams) -> Result<Self, ControlError> {
        validate::non_negative_finite("damping.damping_ratio", params.damping_ratio)?;
        validate::positive_finite("damping.min_inverse_inertia", params.min_inverse_inertia)?;
        Ok(Self {
            zeta: params.damping_ratio,
            floor: params.min_inverse_inertia,
        })
    }

    /// The damping ratio `ζ`.
    #[must_use]
    pub fn damping_ratio(&self) -> f64 {
        self.zeta
    }

    /// The floor on the eigenvalues of `J M⁻¹ Jᵀ`.
    #[must_use]
    pub fn min_inverse_inertia(&self) -> f64 {
        self.floor
    }

    /// Designs `D_x` from the stiffness `K_x`, the task Jacobian `J` (6×n) and the mass matrix
    /// `M` (n×n, symmetric positive definite; only its lower triangle is read), into `out`.
    ///
    /// # Panics
    ///
    /// If the sizes of `J`, `M` and the scratch disagree (programmer error; `Dyn` only).
    pub fn design_into<D: Dim>(
        &self,
        stiffness: &Matrix6<f64>,
        jacobian: &OMatrix<f64, U6, D>,
        mass: &OMatrix<f64, D, D>,
        scratch: &mut DampingScratch<D>,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus
    where
        DefaultAllocator: DampingAllocator<D>,
    {
        check_sizes(jacobian, mass.nrows(), scratch);
        assert_eq!(
            mass.ncols(),
            mass.nrows(),
            "wrong size for mass: expected a square matrix, got {}x{}",
            mass.nrows(),
            mass.ncols()
        );
        if !all_finite(mass.as_slice()) || !all_finite(jacobian.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteKinematics));
        }
        scratch.factor.copy_from(mass);
        if let Err(pivot) = cholesky_lower_in_place(&mut scratch.factor) {
            return keep(out, DampingStatus::MassNotPositiveDefinite { pivot });
        }
        jacobian.transpose_to(&mut scratch.y);
        // L is non-singular (all pivots > 0), so the solve cannot fail.
        let _ = scratch.factor.solve_lower_triangular_mut(&mut scratch.y);
        self.design_from_gram(stiffness, &scratch.y, out)
    }

    /// As [`Self::design_into`], with a precomputed Cholesky factorisation of `M`.
    ///
    /// # Panics
    ///
    /// If the sizes of `J`, the factor and the scratch disagree (programmer error).
    pub fn design_with_cholesky_into<D: Dim>(
        &self,
        stiffness: &Matrix6<f64>,
        jacobian: &OMatrix<f64, U6, D>,
        mass_cholesky: &Cholesky<f64, D>,
        scratch: &mut DampingScratch<D>,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus
    where
        DefaultAllocator: DampingAllocator<D>,
    {
        let l = mass_cholesky.l_dirty();
        check_sizes(jacobian, l.nrows(), scratch);
        if !all_finite(jacobian.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteKinematics));
        }
        for i in 0..l.nrows() {
            let p = l[(i, i)];
            if !(p.is_finite() && p > 0.0) {
                return keep(out, DampingStatus::MassNotPositiveDefinite { pivot: i });
            }
        }
        jacobian.transpose_to(&mut scratch.y);
        let _ = l.solve_lower_triangular_mut(&mut scratch.y);
        self.design_from_gram(stiffness, &scratch.y, out)
    }

    /// The 6×6 core: designs `D_x` from `K_x` and the inverse Cartesian inertia
    /// `A = J M⁻¹ Jᵀ = Λ⁻¹` (symmetric PSD; its symmetric part is used), into `out`.
    ///
    /// For callers who already have `Λ⁻¹` (e.g. from an operational-space algorithm).
    pub fn design_from_inverse_inertia_into(
        &self,
        stiffness: &Matrix6<f64>,
        inverse_inertia: &Matrix6<f64>,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus {
        if !all_finite(inverse_inertia.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteKinematics));
        }
        let a = (inverse_inertia + inverse_inertia.transpose()) * 0.5;
        self.design_core(stiffness, &a, out)
    }

    fn design_from_gram<D: Dim>(
        &self,
        stiffness: &Matrix6<f64>,
        y: &OMatrix<f64, D, U6>,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus
    where
        DefaultAllocator: DampingAllocator<D>,
    {
        let mut a = Matrix6::zeros();
        y.tr_mul_to(y, &mut a);
        if !all_finite(a.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        }
        let a = (a + a.transpose()) * 0.5;
        self.design_core(stiffness, &a, out)
    }

    /// `D = 2ζ Λ^½ (A^½ K A^½)^½ Λ^½` with the floored eigenvalues of `A` (module docs).
    fn design_core(
        &self,
        stiffness: &Matrix6<f64>,
        a: &Matrix6<f64>,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus {
        if !all_finite(stiffness.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteReference));
        }
        let Some(eig_a) = symmetric_eigen(a) else {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        };
        let mut count = 0;
        let mut min_eigenvalue = f64::INFINITY;
        let mut sqrt_s = Vector6::zeros();
        let mut inv_sqrt_s = Vector6::zeros();
        for i in 0..6 {
            let s = eig_a.eigenvalues[i];
            min_eigenvalue = min_eigenvalue.min(s);
            let s_bar = if s < self.floor {
                count += 1;
                self.floor
            } else {
                s
            };
            sqrt_s[i] = s_bar.sqrt();
            inv_sqrt_s[i] = 1.0 / sqrt_s[i];
        }
        let u = &eig_a.eigenvectors;
        let sqrt_a = u * Matrix6::from_diagonal(&sqrt_s) * u.transpose();
        let sqrt_lambda = u * Matrix6::from_diagonal(&inv_sqrt_s) * u.transpose();
        let k = (stiffness + stiffness.transpose()) * 0.5;
        let b = sqrt_a * k * sqrt_a;
        let b = (b + b.transpose()) * 0.5;
        let Some(eig_b) = symmetric_eigen(&b) else {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        };
        // A PSD K_x gives B ⪰ 0; round-off (or an indefinite K_x) can produce slightly negative
        // modal stiffnesses, which get no damping rather than a NaN square root.
        let sqrt_k0 = eig_b.eigenvalues.map(|k0| k0.max(0.0).sqrt());
        let v = &eig_b.eigenvectors;
        let sqrt_b = v * Matrix6::from_diagonal(&sqrt_k0) * v.transpose();
        let d = sqrt_lambda * sqrt_b * sqrt_lambda * (2.0 * self.zeta);
        let d = (d + d.transpose()) * 0.5;
        if !all_finite(d.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        }
        *out = d;
        if count == 0 {
            DampingStatus::Exact
        } else {
            DampingStatus::Regularised {
                min_eigenvalue,
                count,
            }
        }
    }
}

/// Symmetric eigen-decomposition with a bounded number of iterations (`None` if it does not
/// converge, so a pathological input cannot stall the control loop).
fn symmetric_eigen(m: &Matrix6<f64>) -> Option<SymmetricEigen<f64, nalgebra::U6>> {
    SymmetricEigen::try_new(*m, f64::EPSILON, 1000)
}

/// Leaves `out` as it is (replacing a non-finite `out` by zero) and returns `status`.
fn keep(out: &mut Matrix6<f64>, status: DampingStatus) -> DampingStatus {
    if !all_finite(out.as_slice()) {
        out.fill(0.0);
    }
    status
}

fn check_sizes<D: Dim>(jacobian: &OMatrix<f64, U6, D>, n: usize, scratch: &DampingScratch<D>)
where
    DefaultAllocator: DampingAllocator<D>,
{
    assert_eq!(
        n,
        jacobian.ncols(),
        "wrong size for mass: expected n = {} (columns of the Jacobian), got {}",
        jacobian.ncols(),
        n
    );
    assert_eq!(
        scratch.y.nrows(),
        n,
        "wrong size for scratch: expected n = {}, got {}",
        n,
        scratch.y.nrows()
    );
}

/// In-place Cholesky `M = L Lᵀ` on the lower triangle of `m` (the strict upper triangle is
/// left as garbage). Returns the index of the first pivot that is not finite and positive.
///
/// # Allocation
///
/// None.
fn cholesky_lower_in_place<D: Dim>(m: &mut OMatrix<f64, D, D>) -> Result<(), usize>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = m.nrows();
    for j in 0..n {
        for k in 0..j {
            let ljk = m[(j, k)];
            for i in j..n {
                let lik = m[(i, k)];
                m[(i, j)] -= lik * ljk;
            }
        }
        let pivot = m[(j, j)];
        if !(pivot.is_finite() && pivot > 0.0) {
            return Err(j);
        }
        let d = pivot.sqrt();
        m[(j, j)] = d;
        for i in j + 1..n {
            m[(i, j)] /= d;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{DMatrix, Dyn, Matrix6x3, SMatrix, U7};

    type Matrix7 = SMatrix<f64, 7, 7>;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};

    fn design(zeta: f64) -> CriticalDamping {
        CriticalDamping::try_new(CriticalDampingParams {
            damping_ratio: zeta,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn validation_names_fields() {
        let err = CriticalDamping::try_new(CriticalDampingParams {
            damping_ratio: -1.0,
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "damping.damping_ratio must be in [0, inf) (got -1)"
        );
        let err = CriticalDamping::try_new(CriticalDampingParams {
            min_inverse_inertia: 0.0,
            ..Default::default()
        })
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "damping.min_inverse_inertia must be in (0, inf) (got 0)"
        );
        let mut d = Matrix6::identity();
        d[(5, 5)] = -2.0;
        assert!(matches!(
            ConstantDamping::try_new(d),
            Err(ControlError::NotPositiveSemiDefinite {
                field: "damping.constant",
                ..
            })
        ));
        assert!(ConstantDamping::diagonal(Vector6::zeros()).is_ok());
    }

    /// Diagonal Λ and K: D is diagonal with D_ii = 2ζ√(k_i Λ_i). J = I, M = Λ gives
    /// J M⁻¹ Jᵀ = Λ⁻¹. Tolerance: two 6×6 eigen-decompositions, ~1e-14 relative.
    #[test]
    fn diagonal_case_is_two_zeta_sqrt_k_lambda() {
        let lambda = Vector6::new(3.0, 5.0, 8.0, 0.1, 0.05, 0.02);
        let k = Vector6::new(1500.0, 1000.0, 800.0, 200.0, 150.0, 100.0);
        for zeta in [1.0, 0.7] {
            let mut d = Matrix6::zeros();
            let status = design(zeta).design_into(
                &Matrix6::from_diagonal(&k),
                &Matrix6::identity(),
                &Matrix6::from_diagonal(&lambda),
                &mut DampingScratch::new(U6),
                &mut d,
            );
            assert_eq!(status, DampingStatus::Exact);
            let expected = k.zip_map(&lambda, |k, l| 2.0 * zeta * (k * l).sqrt());
            assert_relative_eq!(
                d,
                Matrix6::from_diagonal(&expected),
                epsilon = 1e-10 * 200.0
            );
        }
    }

    #[test]
    fn cholesky_path_agrees_with_mass_path_and_dyn_with_const() {
        let j = SMatrix::<f64, 6, 7>::from_fn(|r, c| ((r * 7 + c) as f64 * 0.37).sin());
        let l = Matrix7::from_fn(|r, c| {
            if r >= c {
                0.2 + ((r + 2 * c) as f64).cos().abs()
            } else {
                0.0
            }
        });
        let m = l * l.transpose();
        let k = Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0));
        let dd = design(1.0);
        let mut d1 = Matrix6::zeros();
        let mut d2 = Matrix6::zeros();
        let mut d3 = Matrix6::zeros();
        dd.design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut d1);
        let chol = Cholesky::new(m).unwrap();
        dd.design_with_cholesky_into(&k, &j, &chol, &mut DampingScratch::new(U7), &mut d2);
        let jd = OMatrix::<f64, U6, Dyn>::from_column_slice_generic(U6, Dyn(7), j.as_slice());
        let md = DMatrix::from_column_slice(7, 7, m.as_slice());
        dd.design_into(&k, &jd, &md, &mut DampingScratch::new(Dyn(7)), &mut d3);
        assert_relative_eq!(d1, d2, max_relative = 1e-10);
        assert_relative_eq!(d1, d3, max_relative = 1e-10);
    }

    #[test]
    fn singular_jacobians_give_finite_psd_damping() {
        let k = Matrix6::from_diagonal_element(1000.0);
        let m = Matrix7::identity();
        let dd = design(1.0);
        let mut scratch = DampingScratch::new(U7);
        // Zero Jacobian (every direction singular), and a rank-3 Jacobian.
        let mut rank3 = SMatrix::<f64, 6, 7>::zeros();
        rank3[(0, 0)] = 1.0;
        rank3[(1, 1)] = 1.0;
        rank3[(2, 2)] = 1.0;
        for j in [SMatrix::<f64, 6, 7>::zeros(), rank3] {
            let mut d = Matrix6::zeros();
            let status = dd.design_into(&k, &j, &m, &mut scratch, &mut d);
            assert!(
                matches!(status, DampingStatus::Regularised { .. }),
                "{status:?}"
            );
            assert!(all_finite(d.as_slice()));
            assert!(d.symmetric_eigenvalues().min() >= 0.0);
            // Floored directions: d = 2√(k / s_min) = 2√(1000 / 1e-4).
            assert_relative_eq!(
                d[(5, 5)],
                2.0 * (1000.0f64 / 1e-4).sqrt(),
                max_relative = 1e-9
            );
        }
    }

    #[test]
    fn bad_data_keeps_previous_design() {
        let k = Matrix6::from_diagonal_element(1000.0);
        let dd = design(1.0);
        let mut scratch = DampingScratch::new(U6);
        let previous = Matrix6::from_diagonal_element(7.0);
        let mut d = previous;
        let mut m = Matrix6::identity();
        m[(3, 3)] = -1.0;
        let s = dd.design_into(&k, &Matrix6::identity(), &m, &mut scratch, &mut d);
        assert_eq!(s, DampingStatus::MassNotPositiveDefinite { pivot: 3 });
        assert_eq!(d, previous);
        let mut j = Matrix6::identity();
        j[(2, 4)] = f64::NAN;
        let s = dd.design_into(&k, &j, &Matrix6::identity(), &mut scratch, &mut d);
        assert_eq!(s, DampingStatus::Kept(Fault::NonFiniteKinematics));
        assert_eq!(d, previous);
        let mut bad_k = k;
        bad_k[(0, 0)] = f64::INFINITY;
        let s = dd.design_into(
            &bad_k,
            &Matrix6::identity(),
            &Matrix6::identity(),
            &mut scratch,
            &mut d,
        );
        assert_eq!(s, DampingStatus::Kept(Fault::NonFiniteReference));
        // A non-finite previous design is replaced by zero, never kept.
        d[(1, 1)] = f64::NAN;
        dd.design_into(
            &bad_k,
            &Matrix6::identity(),
            &Matrix6::identity(),
            &mut scratch,
            &mut d,
        );
        assert_eq!(d, Matrix6::zeros());
    }

    #[test]
    fn three_joint_example_regularises() {
        let j = Matrix6x3::<f64>::identity();
        let mut d = Matrix6::zeros();
        let s = design(1.0).design_into(
            &Matrix6::from_diagonal_element(100.0),
            &j,
            &nalgebra::Matrix3::from_diagonal_element(2.0),
            &mut DampingScratch::new(nalgebra::U3),
            &mut d,
        );
        assert!(matches!(s, DampingStatus::Regularised { count: 3, .. }));
    }

    fn config() -> Config {
        Config {
            cases: 128,
            rng_seed: RngSeed::Fixed(0xda_3b1e),
            failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
                "proptest-regressions",
            ))),
            ..Config::default()
        }
    }

    proptest! {
        #![proptest_config(config())]

        /// Random SPD M (= LLᵀ + 0.1 I), random J (entries in [-1, 1]), K SPD: D is symmetric
        /// PSD and, when no regularisation was needed, D A D = 4ζ²K (double diagonalisation).
        ///
        /// Tolerances: eigen-solver and products in f64 with cond(A) ≤ ~1e8 for unregularised
        /// cases; relative 1e-6 of ‖K‖ for the identity, PSD to -1e-9·‖D‖.
        #[test]
        fn random_design_is_psd_and_satisfies_dad(
            jv in proptest::collection::vec(-1.0f64..1.0, 42),
            lv in proptest::collection::vec(-1.0f64..1.0, 49),
            kd in proptest::collection::vec(10.0f64..2000.0, 6),
            zeta in 0.2f64..2.0,
        ) {
            let j = SMatrix::<f64, 6, 7>::from_column_slice(&jv);
            let l = Matrix7::from_column_slice(&lv);
            let m = l * l.transpose() + Matrix7::identity() * 0.1;
            let r = SMatrix::<f64, 6, 6>::from_fn(|a, b| ((a * 6 + b) as f64 * kd[0]).sin());
            let k = Matrix6::from_diagonal(&Vector6::from_column_slice(&kd)) + r * r.transpose();
            let mut d = Matrix6::zeros();
            let status = design(zeta).design_into(&k, &j, &m, &mut DampingScratch::new(U7), &mut d);
            prop_assert!(status.is_designed());
            prop_assert!(all_finite(d.as_slice()));
            prop_assert!((d - d.transpose()).amax() == 0.0);
            prop_assert!(d.symmetric_eigenvalues().min() >= -1e-9 * d.amax());
            if status == DampingStatus::Exact {
                let a = j * m.try_inverse().unwrap() * j.transpose();
                let lhs = d * a * d;
                prop_assert!((lhs - k * (4.0 * zeta * zeta)).amax() <= 1e-6 * k.amax() * 4.0 * zeta * zeta,
                    "DAD = {lhs}, 4ζ²K = {}", k * (4.0 * zeta * zeta));
            }
        }
    }
}
