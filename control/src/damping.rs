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
//! by construction (and definite when `K_x ≻ 0`); for `A ≻ 0` it is the unique PSD solution
//! of `D_x A D_x = 4ζ² K_x`.
//!
//! # One eigendecomposition
//!
//! The generalised eigenproblem needs only one symmetric eigendecomposition if `Q` is built
//! from a Cholesky factor instead of `Λ^½` (Golub & Van Loan, *Matrix Computations*, 4th ed.,
//! sec. 8.7.2): with `A = L Lᵀ`, `Λ = L⁻ᵀ L⁻¹`, and `C = Lᵀ K_x L = V K₀ Vᵀ`, take
//! `Q = Vᵀ L⁻¹`. Then `Λ = QᵀQ`, `K_x = Qᵀ K₀ Q` and
//!
//! ```text
//! D_x = 2ζ Qᵀ K₀^½ Q = 2ζ P Pᵀ,    P = L⁻ᵀ V K₀^¼.
//! ```
//!
//! This is the same matrix as the `Λ^½` form: `L = A^½ W` with `W` orthogonal (polar
//! decomposition), so `C = Wᵀ (A^½ K_x A^½) W` has the same modal stiffnesses `k₀ᵢ`, and
//! `L⁻ᵀ C^½ L⁻¹ = Λ^½ (A^½ K_x A^½)^½ Λ^½`, also when negative modal stiffnesses (an
//! indefinite `K_x`, or round-off) are set to zero. It costs two 6×6 Cholesky factorisations,
//! triangular solves and one eigendecomposition instead of two eigendecompositions, and the
//! eigendecomposition is a fixed-size 6×6 tridiagonal-QL solver (EISPACK `tred2`/`tql2`).
//!
//! # Warm start (what is computed each tick)
//!
//! Only `C^½` is needed, not the modal coordinates themselves: `D_x = 2ζ L⁻ᵀ C^½ L⁻¹`. The
//! [`DampingScratch`] carries the eigenvectors `V` of the previous design, and a warm-started
//! Jacobi solver (`jacobi.rs`) brings `Vᵀ C V` to a relative off-diagonal of 1e-5, usually in
//! one sweep at 1 kHz, then takes `C^½ = V X Vᵀ` with `X` the square root of the nearly
//! diagonal matrix to second order (exact to round-off, diagonally dominant, so PSD), and
//! `D_x = 2ζ P X Pᵀ` with `P = L⁻ᵀ V`: still PSD by construction, as a congruence of a PSD
//! matrix. A first design, or one far from the previous (unrelated inputs), starts afresh with
//! the QL solver. The result does not depend on the history beyond round-off (1e-14 of
//! `‖D_x‖`): the warm start changes the cost, not the design.
//!
//! # Regularisation near singular configurations
//!
//! `A = J M⁻¹ Jᵀ` is computed as the Gram matrix `YᵀY` with `Y = L⁻¹Jᵀ` (`M = LLᵀ`), so it is
//! symmetric PSD even for a rank-deficient `J`. Its eigenvalues are raised to a floor `s_min`
//! ([`CriticalDampingParams::min_inverse_inertia`]): `s̄ᵢ = max(sᵢ, s_min)`. This caps the
//! eigenvalues of the Cartesian inertia at `1/s_min`, leaves `Λ` exact where `J` is well
//! conditioned, is continuous in `A`, and keeps `D_x` finite at (and beyond) singularities.
//! The status reports when the floor was active. Whether it is active is decided without an
//! eigendecomposition: every `sᵢ > s_min` exactly when the Cholesky factorisation of
//! `A − s_min I` succeeds; only then is the one-eigendecomposition design used. Otherwise the
//! eigendecomposition `A = U S Uᵀ` gives `Ā = U S̄ Uᵀ` and its factor `L = U S̄^½`, and `D_x`
//! follows from the same formula (any `L` with `L Lᵀ = Ā` does: `L = Ā^½ W`, `W` orthogonal).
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
    Cholesky, DefaultAllocator, Dim, Matrix6, OMatrix, U6, Vector6, allocator::Allocator,
};

use crate::error::ControlError;
use crate::faults::{Fault, all_finite};
use crate::validate;

/// The allocator bounds of the joint-space damping design, bundled (one bound to write), with
/// `f64` buffers that can be sent and shared between threads (implied where the bound is, as
/// for `phorce_dynamics::JointAllocator`).
///
/// Implemented for `DefaultAllocator` for every `D: Dim` (`Const<N>` and `Dyn`).
pub trait DampingAllocator<D: Dim>:
    Allocator<U6, D, Buffer<f64>: Send + Sync>
    + Allocator<D, D, Buffer<f64>: Send + Sync>
    + Allocator<D, U6, Buffer<f64>: Send + Sync>
{
}

impl<D: Dim, A> DampingAllocator<D> for A where
    A: Allocator<U6, D, Buffer<f64>: Send + Sync>
        + Allocator<D, D, Buffer<f64>: Send + Sync>
        + Allocator<D, U6, Buffer<f64>: Send + Sync>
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

/// Caller-owned workspace of [`CriticalDamping::design_into`], preallocated once. It also
/// carries the eigenbases of the previous design (the warm start of the module docs): reuse one
/// scratch per controller along its trajectory.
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
    warm: WarmStart,
}

/// The eigenbases carried from one design to the next (module docs, "Warm start"): one per
/// 6×6 problem, since each path diagonalises a different matrix.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct WarmStart {
    /// Of `C = Lᵀ K_x L` (the exact path).
    exact: jacobi::WarmBasis,
    /// Of `A = J M⁻¹ Jᵀ` (the regularised path).
    inverse_inertia: jacobi::WarmBasis,
    /// Of `C̄ = S̄^½ Uᵀ K_x U S̄^½` (the regularised path).
    regularised: jacobi::WarmBasis,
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
            warm: WarmStart::default(),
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
        self.design_from_gram(stiffness, &scratch.y, &mut scratch.warm, out)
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
        self.design_from_gram(stiffness, &scratch.y, &mut scratch.warm, out)
    }

    /// The 6×6 core: designs `D_x` from `K_x` and the inverse Cartesian inertia
    /// `A = J M⁻¹ Jᵀ = Λ⁻¹` (symmetric PSD; its symmetric part is used), into `out`.
    ///
    /// For callers who already have `Λ⁻¹` (e.g. from an operational-space algorithm). Without
    /// a scratch there is no warm start: each call solves its eigenproblems cold.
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
        self.design_core(stiffness, &a, &mut WarmStart::default(), out)
    }

    fn design_from_gram<D: Dim>(
        &self,
        stiffness: &Matrix6<f64>,
        y: &OMatrix<f64, D, U6>,
        warm: &mut WarmStart,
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
        self.design_core(stiffness, &a, warm, out)
    }

    /// `D_x` from `K_x` and `A = Λ⁻¹` (module docs): the one-eigendecomposition design when no
    /// eigenvalue of `A` is below the floor, the floored double diagonalisation otherwise.
    fn design_core(
        &self,
        stiffness: &Matrix6<f64>,
        a: &Matrix6<f64>,
        warm: &mut WarmStart,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus {
        if !all_finite(stiffness.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteReference));
        }
        // A − s_min I ≻ 0 (its Cholesky succeeds) ⇔ every eigenvalue of A is above the floor,
        // so the floor is inactive and Λ = A⁻¹ is exact.
        let mut shifted = *a;
        for i in 0..6 {
            shifted[(i, i)] -= self.floor;
        }
        if cholesky_lower_in_place(&mut shifted).is_ok() {
            let mut l = *a;
            if cholesky_lower_in_place(&mut l).is_ok() {
                return self.design_exact(stiffness, &l, &mut warm.exact, out);
            }
        }
        self.design_regularised(stiffness, a, warm, out)
    }

    /// `D = 2ζ L⁻ᵀ (Lᵀ K L)^½ L⁻¹` with `A = L Lᵀ` (module docs, "one eigendecomposition");
    /// `l` holds `L` in its lower triangle (the strict upper triangle is ignored). The square
    /// root is `V X Vᵀ` from the warm-started Jacobi solver, so `D = 2ζ P X Pᵀ` with
    /// `P = L⁻ᵀ V`.
    fn design_exact(
        &self,
        stiffness: &Matrix6<f64>,
        l: &Matrix6<f64>,
        warm: &mut jacobi::WarmBasis,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus {
        let k = (stiffness + stiffness.transpose()) * 0.5;
        // T = K L (L lower triangular: column j of L is zero above row j).
        let mut t = Matrix6::zeros();
        for j in 0..6 {
            for r in 0..6 {
                let mut acc = 0.0;
                for m in j..6 {
                    acc += k[(r, m)] * l[(m, j)];
                }
                t[(r, j)] = acc;
            }
        }
        // C = Lᵀ T, lower triangle, mirrored (exactly symmetric).
        let mut c = Matrix6::zeros();
        for j in 0..6 {
            for i in j..6 {
                let mut acc = 0.0;
                for m in i..6 {
                    acc += l[(m, i)] * t[(m, j)];
                }
                c[(i, j)] = acc;
                c[(j, i)] = acc;
            }
        }
        let Some((x, v)) = warm.sqrt6(&c) else {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        };
        // P = L⁻ᵀ V by back substitution with the upper-triangular Lᵀ.
        let mut p = v;
        for j in 0..6 {
            for i in (0..6).rev() {
                let mut acc = p[(i, j)];
                for m in i + 1..6 {
                    acc -= l[(m, i)] * p[(m, j)];
                }
                p[(i, j)] = acc / l[(i, i)];
            }
        }
        self.finish(&p, &x, out, DampingStatus::Exact)
    }

    /// `D = 2ζ P X Pᵀ` (`P = L⁻ᵀ V` and `C^½ = V X Vᵀ`, module docs) into `out`, returning
    /// `status`, or keeps `out` if the result is not finite. `X` is symmetric, diagonally
    /// dominant with a non-negative diagonal (PSD), so `D` is PSD as a congruence of it; a PSD
    /// `K_x` gives `C ⪰ 0`, and the negative modal stiffnesses that round-off (or an
    /// indefinite `K_x`) can produce get no damping rather than a NaN square root.
    fn finish(
        &self,
        p: &Matrix6<f64>,
        x: &Matrix6<f64>,
        out: &mut Matrix6<f64>,
        status: DampingStatus,
    ) -> DampingStatus {
        let px = p * x;
        let two_zeta = 2.0 * self.zeta;
        let mut d = Matrix6::zeros();
        // Lower triangle, mirrored: exactly symmetric.
        for j in 0..6 {
            for i in j..6 {
                let mut acc = 0.0;
                for m in 0..6 {
                    acc += px[(i, m)] * p[(j, m)];
                }
                d[(i, j)] = two_zeta * acc;
                d[(j, i)] = two_zeta * acc;
            }
        }
        if !all_finite(d.as_slice()) {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        }
        *out = d;
        status
    }

    /// `D = 2ζ Λ̄^½ (Ā^½ K Ā^½)^½ Λ̄^½` with the floored eigenvalues of `A` (module docs),
    /// computed as `2ζ L⁻ᵀ (Lᵀ K L)^½ L⁻¹` with the factor `L = U S̄^½` of `Ā`: two
    /// eigendecompositions, used only when the floor may be active (near singularities).
    fn design_regularised(
        &self,
        stiffness: &Matrix6<f64>,
        a: &Matrix6<f64>,
        warm: &mut WarmStart,
        out: &mut Matrix6<f64>,
    ) -> DampingStatus {
        let Some(eig_a) = warm.inverse_inertia.symmetric_eigen6(a) else {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        };
        let mut count = 0;
        let mut min_eigenvalue = f64::INFINITY;
        let mut sqrt_s = Vector6::zeros();
        for i in 0..6 {
            let s = eig_a.0[i];
            min_eigenvalue = min_eigenvalue.min(s);
            let s_bar = if s < self.floor {
                count += 1;
                self.floor
            } else {
                s
            };
            sqrt_s[i] = s_bar.sqrt();
        }
        // Ā = L Lᵀ with the (non-triangular) factor L = U S̄^½: C = Lᵀ K L = S̄^½ Uᵀ K U S̄^½,
        // and P = L⁻ᵀ V = U S̄^-½ V (module docs: any factor of Ā gives the same D_x).
        let u = &eig_a.1;
        let k = (stiffness + stiffness.transpose()) * 0.5;
        let ku = k * u;
        let mut c = Matrix6::zeros();
        for j in 0..6 {
            for i in j..6 {
                let mut acc = 0.0;
                for m in 0..6 {
                    acc += u[(m, i)] * ku[(m, j)];
                }
                let x = acc * sqrt_s[i] * sqrt_s[j];
                c[(i, j)] = x;
                c[(j, i)] = x;
            }
        }
        let Some((x, v)) = warm.regularised.sqrt6(&c) else {
            return keep(out, DampingStatus::Kept(Fault::NonFiniteOutput));
        };
        let mut w = v;
        for i in 0..6 {
            for j in 0..6 {
                w[(i, j)] /= sqrt_s[i];
            }
        }
        let p = u * w;
        let status = if count == 0 {
            DampingStatus::Exact
        } else {
            DampingStatus::Regularised {
                min_eigenvalue,
                count,
            }
        };
        self.finish(&p, &x, out, status)
    }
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

/// Cholesky `M = L Lᵀ` in place (lower triangle, strict upper zeroed), the kernel of
/// `phorce-dynamics`; the error is the index of the first pivot that is not finite and
/// positive.
fn cholesky_lower_in_place<D: Dim>(m: &mut OMatrix<f64, D, D>) -> Result<(), usize>
where
    DefaultAllocator: Allocator<D, D>,
{
    match phorce_dynamics::cholesky_in_place(m) {
        Ok(()) => Ok(()),
        Err(phorce_dynamics::DynamicsError::NotPositiveDefinite { index, .. }) => Err(index),
        // The kernel reports no other error; treat any as a failure at the first pivot.
        Err(_) => Err(0),
    }
}

mod eigen;
mod jacobi;
#[cfg(test)]
mod tests;
