//! Cartesian impedance: the pure law of eqs. (5)-(7), with a proper potential on SO(3).
//!
//! [`CartesianImpedance`] holds the validated stiffness; it is immutable and every method takes
//! `&self`. Damping matrices come from [`crate::damping`] (constant, or critical damping
//! designed each tick) and are passed in per call, so one law serves both designs.

use nalgebra::{
    DefaultAllocator, Dim, Isometry3, Matrix3, Matrix6, OMatrix, OVector, U6, UnitQuaternion,
    Vector3, Vector6, allocator::Allocator,
};

use crate::error::ControlError;
use crate::faults::{Fault, all_finite};
use crate::validate;

/// Parameters of [`CartesianImpedance`]: the translational and rotational stiffness.
///
/// # Frames
///
/// Both matrices are expressed in the base (world) frame `W`, like every wrench and twist of
/// this crate. A rotational stiffness `K_r^S` given in the set-point frame `S` is
/// `K_r = R_WS K_r^S R_WSᵀ` in `W` (for an isotropic `K_r = k I` the frame does not matter).
///
/// # Units
///
/// `translational_stiffness` in N/m, `rotational_stiffness` in N·m/rad.
///
/// # Default
///
/// Table I of the paper (simulation and experiments):
/// `K_x = diag{1500, 1500, 1500, 200, 200, 200}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianImpedanceParams {
    /// Translational stiffness `K_t` (3×3, symmetric positive definite) [N/m].
    pub translational_stiffness: Matrix3<f64>,
    /// Rotational stiffness `K_r` (3×3, symmetric positive definite) [N·m/rad].
    pub rotational_stiffness: Matrix3<f64>,
}

impl Default for CartesianImpedanceParams {
    fn default() -> Self {
        Self {
            translational_stiffness: Matrix3::from_diagonal_element(1500.0),
            rotational_stiffness: Matrix3::from_diagonal_element(200.0),
        }
    }
}

/// The pose error `x̃ = x − x_s` of eq. (6), on `R³ × SO(3)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseError {
    /// `p̃ = p − p_s` \[m\], base frame.
    pub position: Vector3<f64>,
    /// `k_e = k ⊗ k_s⁻¹`: the rotation that takes the set-point orientation to the current one,
    /// expressed in the base frame (`R_e = R_WE R_WSᵀ`). Its sign (double cover) is irrelevant
    /// to every quantity computed from it.
    pub rotation: UnitQuaternion<f64>,
}

/// The wrench of the impedance law, split into its elastic and damping parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpedanceWrench {
    /// Elastic wrench `F_K = −∂S_I/∂x` (the generalisation of `−K_x x̃`) [N, N·m], base frame.
    pub elastic: Vector6<f64>,
    /// Damping wrench `F_D = −D_x ẋ` [N, N·m], base frame.
    pub damping: Vector6<f64>,
    /// `Some` when an input was not finite and the affected part was set to zero.
    pub fault: Option<Fault>,
}

impl ImpedanceWrench {
    /// The impedance wrench `F_I = F_K + F_D = −(K_x x̃ + D_x ẋ)` (the bracket of eq. (5)).
    #[must_use]
    pub fn total(&self) -> Vector6<f64> {
        self.elastic + self.damping
    }
}

/// Cartesian impedance law, eqs. (5)-(7), for rigid and flexible-joint robots.
///
/// # Math
///
/// With the pose `x = (p, k)` (position, unit quaternion `k` of `R_WE`) and the set-point
/// `x_s = (p_s, k_s)`, the storage (impedance potential, `S_I` of eq. (11)) is
///
/// ```text
/// S_I = ½ p̃ᵀ K_t p̃ + 2 εᵀ K_r ε,     p̃ = p − p_s,   k_e = k ⊗ k_s⁻¹ = (η, ε)
/// ```
///
/// The rotational term is the quaternion potential of Caccavale, Natale, Siciliano & Villani
/// (IEEE RAM 1999) and Ott (2008, ch. 2). It is a function on SO(3) (invariant under
/// `k_e → −k_e`), `≥ 0`, and zero only at `R = R_s` for `K_r ≻ 0`; for small errors
/// `2εᵀK_rε ≈ ½ θᵀK_rθ` with `θ` the rotation vector, i.e. eq. (11)'s `½ x̃ᵀK_x x̃`.
///
/// The elastic wrench is the exact negative gradient. With `ω` the angular velocity in `W`,
/// `k̇_e = ½ (0, ω) ⊗ k_e`, so `ε̇ = ½ (η ω + ω × ε)` and
///
/// ```text
/// f_K = −K_t p̃
/// m_K = −2 (η I + [ε]×) K_r ε
/// dS_I/dt = −(f_K · v + m_K · ω)        (exact, for any K_r ≻ 0 and any rotation)
/// ```
///
/// `m_K` is also invariant under `k_e → −k_e` (both factors change sign), so no hemisphere
/// choice is needed. The damping wrench is `F_D = −D_x ẋ` with `ẋᵀ D_x ẋ ≥ 0` the dissipated
/// power (eq. (11)). The joint torque is `τ_mi = J(q)ᵀ (F_K + F_D)` (eq. (5)), see
/// [`jacobian_transpose_into`].
///
/// # Ports
///
/// Cartesian: effort = the wrench applied to the end effector, flow = the twist `ẋ`.
///
/// # Frames
///
/// Pose, set-point, twist `(v, ω)` and wrench `(f, m)` in the base frame `W`, linear part
/// first; `v` is the velocity of the end-effector origin.
///
/// # Flexible joints
///
/// For eqs. (5)-(7) pass the pose and Jacobian evaluated at the static link position
/// `q̄(θ)`; the law itself is the same. (The exact `θ`-gradient uses the Jacobian
/// `J(q̄) ∂q̄/∂θ` in place of `J(q̄)`.)
///
/// # Allocation
///
/// None (fixed-size 3- and 6-dimensional work).
///
/// # Example
///
/// ```
/// use nalgebra::{Isometry3, Matrix6, Vector3, Vector6};
/// use phorce_control::{CartesianImpedance, CartesianImpedanceParams};
///
/// let law = CartesianImpedance::try_new(CartesianImpedanceParams::default()).unwrap();
/// let setpoint = Isometry3::translation(-0.39, 0.0, 0.5);
/// let pose = Isometry3::translation(-0.39, 0.0, 0.71);
/// let damping = Matrix6::from_diagonal_element(50.0);
/// let w = law.wrench(&pose, &setpoint, &Vector6::zeros(), &damping);
/// assert!((w.total().z + 1500.0 * 0.21).abs() < 1e-9); // pulls down towards the set-point
/// assert!((law.storage(&pose, &setpoint) - 0.5 * 1500.0 * 0.21 * 0.21).abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianImpedance {
    k_t: Matrix3<f64>,
    k_r: Matrix3<f64>,
}

impl CartesianImpedance {
    /// Validates the parameters and builds the law.
    ///
    /// # Errors
    ///
    /// [`ControlError::NonFinite`], [`ControlError::NotSymmetric`] or
    /// [`ControlError::NotPositiveDefinite`] naming `impedance.translational_stiffness` or
    /// `impedance.rotational_stiffness`.
    pub fn try_new(params: CartesianImpedanceParams) -> Result<Self, ControlError> {
        let k_t = validate::spd(
            "impedance.translational_stiffness",
            &params.translational_stiffness,
        )?;
        let k_r = validate::spd(
            "impedance.rotational_stiffness",
            &params.rotational_stiffness,
        )?;
        Ok(Self { k_t, k_r })
    }

    /// The translational stiffness `K_t` [N/m] (exactly symmetric).
    #[must_use]
    pub fn translational_stiffness(&self) -> &Matrix3<f64> {
        &self.k_t
    }

    /// The rotational stiffness `K_r` [N·m/rad] (exactly symmetric).
    #[must_use]
    pub fn rotational_stiffness(&self) -> &Matrix3<f64> {
        &self.k_r
    }

    /// The 6×6 stiffness `K_x = diag(K_t, K_r)`: the Hessian of `S_I` at the set-point, which
    /// is what the damping design of [`crate::CriticalDamping`] takes.
    #[must_use]
    pub fn stiffness(&self) -> Matrix6<f64> {
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.k_t);
        k.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.k_r);
        k
    }

    /// The pose error `x̃ = x − x_s` (eq. (6)).
    #[must_use]
    pub fn pose_error(pose: &Isometry3<f64>, setpoint: &Isometry3<f64>) -> PoseError {
        PoseError {
            position: pose.translation.vector - setpoint.translation.vector,
            rotation: pose.rotation * setpoint.rotation.inverse(),
        }
    }

    /// The impedance storage `S_I(x̃) ≥ 0` \[J\] (see the type's `# Math`).
    ///
    /// Returns NaN only if an input is NaN (this is a report, not a control output).
    #[must_use]
    pub fn storage(&self, pose: &Isometry3<f64>, setpoint: &Isometry3<f64>) -> f64 {
        let e = Self::pose_error(pose, setpoint);
        let eps = e.rotation.imag();
        0.5 * e.position.dot(&(self.k_t * e.position)) + 2.0 * eps.dot(&(self.k_r * eps))
    }

    /// The elastic wrench `F_K = −∂S_I/∂x = (−K_t p̃, −2(ηI + [ε]×)K_r ε)` [N, N·m], base frame.
    ///
    /// Not checked for finiteness (see [`Self::wrench`] for the guarded variant).
    #[must_use]
    pub fn elastic_wrench(&self, pose: &Isometry3<f64>, setpoint: &Isometry3<f64>) -> Vector6<f64> {
        let e = Self::pose_error(pose, setpoint);
        let eta = e.rotation.scalar();
        let eps = e.rotation.imag();
        let k_eps = self.k_r * eps;
        let force = -(self.k_t * e.position);
        let moment = -2.0 * (k_eps * eta + eps.cross(&k_eps));
        Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
    }

    /// The damping wrench `F_D = −D_x ẋ` [N, N·m], base frame.
    #[must_use]
    pub fn damping_wrench(damping: &Matrix6<f64>, twist: &Vector6<f64>) -> Vector6<f64> {
        -(damping * twist)
    }

    /// The power dissipated by the damper, `ẋᵀ D_x ẋ ≥ 0` \[W\] (the first term fed to the tank
    /// in eq. (12)).
    #[must_use]
    pub fn dissipation(damping: &Matrix6<f64>, twist: &Vector6<f64>) -> f64 {
        twist.dot(&(damping * twist))
    }

    /// The impedance wrench, elastic and damping parts, with the bad-data safe path.
    ///
    /// `twist` is `ẋ` (eq. (7)) for the paper's law; pass `ẋ − ẋ_s` to damp the velocity
    /// relative to a moving set-point instead. `damping` is `D_x`, e.g. from
    /// [`crate::ConstantDamping`] or [`crate::CriticalDamping`].
    ///
    /// # Errors (data)
    ///
    /// No `Err`: if the pose or set-point is not finite, `elastic` is zero; if the twist or the
    /// damping is not finite, `damping` is zero; if a finite input overflows, that part is
    /// zero. `fault` then says why (the elastic part's fault first). The outputs are always
    /// finite.
    #[must_use]
    pub fn wrench(
        &self,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
        twist: &Vector6<f64>,
        damping: &Matrix6<f64>,
    ) -> ImpedanceWrench {
        let (elastic, elastic_fault) = self.elastic_checked(pose, setpoint);
        let (damp, damping_fault) = Self::damping_checked(damping, twist);
        ImpedanceWrench {
            elastic,
            damping: damp,
            fault: elastic_fault.or(damping_fault),
        }
    }

    /// The elastic wrench with the bad-data safe path of [`Self::wrench`]: zero and
    /// [`Fault::NonFiniteKinematics`] for a non-finite pose, [`Fault::NonFiniteReference`] for a
    /// non-finite set-point, [`Fault::NonFiniteOutput`] if a finite input overflows.
    #[must_use]
    pub fn elastic_checked(
        &self,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
    ) -> (Vector6<f64>, Option<Fault>) {
        let pose_ok = isometry_finite(pose);
        if !(pose_ok && isometry_finite(setpoint)) {
            let fault = if pose_ok {
                Fault::NonFiniteReference
            } else {
                Fault::NonFiniteKinematics
            };
            return (Vector6::zeros(), Some(fault));
        }
        let elastic = self.elastic_wrench(pose, setpoint);
        if all_finite(elastic.as_slice()) {
            (elastic, None)
        } else {
            (Vector6::zeros(), Some(Fault::NonFiniteOutput))
        }
    }

    /// The damping wrench `−D_x ẋ` with the bad-data safe path of [`Self::wrench`]: zero and
    /// [`Fault::NonFiniteKinematics`] for a non-finite twist or damping,
    /// [`Fault::NonFiniteOutput`] if a finite input overflows.
    #[must_use]
    pub fn damping_checked(
        damping: &Matrix6<f64>,
        twist: &Vector6<f64>,
    ) -> (Vector6<f64>, Option<Fault>) {
        if !(all_finite(twist.as_slice()) && all_finite(damping.as_slice())) {
            return (Vector6::zeros(), Some(Fault::NonFiniteKinematics));
        }
        let damp = Self::damping_wrench(damping, twist);
        if all_finite(damp.as_slice()) {
            (damp, None)
        } else {
            (Vector6::zeros(), Some(Fault::NonFiniteOutput))
        }
    }
}

/// `true` when the translation and the quaternion of `x` are finite.
fn isometry_finite(x: &Isometry3<f64>) -> bool {
    all_finite(x.translation.vector.as_slice()) && all_finite(x.rotation.coords.as_slice())
}

/// Maps a Cartesian wrench to joint torques, `τ = J(q)ᵀ F` (the power-preserving transformer
/// of eqs. (5), (8), (9)), writing into `out`.
///
/// # Panics
///
/// If `out.len() != jacobian.ncols()` (programmer error; only possible for `Dyn`).
///
/// # Allocation
///
/// None, for `Const<N>` and for a preallocated `Dyn` output.
pub fn jacobian_transpose_into<D: Dim>(
    jacobian: &OMatrix<f64, U6, D>,
    wrench: &Vector6<f64>,
    out: &mut OVector<f64, D>,
) where
    DefaultAllocator: Allocator<U6, D> + Allocator<D>,
{
    assert_eq!(
        out.nrows(),
        jacobian.ncols(),
        "wrong size for out: expected n = {} (columns of the Jacobian), got {}",
        jacobian.ncols(),
        out.nrows()
    );
    jacobian.tr_mul_to(wrench, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix6x3, SMatrix, Translation3, Vector3};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};

    fn law() -> CartesianImpedance {
        CartesianImpedance::try_new(CartesianImpedanceParams {
            translational_stiffness: Matrix3::new(
                1500.0, 100.0, -50.0, 100.0, 1200.0, 30.0, -50.0, 30.0, 900.0,
            ),
            rotational_stiffness: Matrix3::new(
                200.0, 20.0, 5.0, 20.0, 150.0, -10.0, 5.0, -10.0, 80.0,
            ),
        })
        .unwrap()
    }

    fn pose(p: Vector3<f64>, r: Vector3<f64>) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(p), UnitQuaternion::from_scaled_axis(r))
    }

    /// Pose after moving for time `t` with the constant base-frame twist `(v, w)`:
    /// `p(t) = p + v t`, `R(t) = exp([w] t) R` (exact flow of `ṗ = v`, `Ṙ = [w]× R`).
    fn flow(x: &Isometry3<f64>, v: &Vector3<f64>, w: &Vector3<f64>, t: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(x.translation.vector + v * t),
            UnitQuaternion::from_scaled_axis(w * t) * x.rotation,
        )
    }

    #[test]
    fn refuses_bad_stiffness_with_named_field() {
        let p = CartesianImpedanceParams {
            rotational_stiffness: Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0)),
            ..Default::default()
        };
        let err = CartesianImpedance::try_new(p).unwrap_err();
        assert_eq!(
            err.to_string(),
            "impedance.rotational_stiffness must be symmetric positive definite (smallest eigenvalue 0)"
        );
        let mut k = Matrix3::identity();
        k[(2, 0)] = f64::NAN;
        let p = CartesianImpedanceParams {
            translational_stiffness: k,
            ..Default::default()
        };
        assert!(matches!(
            CartesianImpedance::try_new(p),
            Err(ControlError::NonFinite {
                field: "impedance.translational_stiffness",
                index: 2,
                ..
            })
        ));
    }

    #[test]
    fn default_is_table_one() {
        let k = CartesianImpedance::try_new(Default::default())
            .unwrap()
            .stiffness();
        assert_eq!(
            k,
            Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0))
        );
    }

    #[test]
    fn small_rotation_matches_linear_spring() {
        // For a rotation vector θ, m = −2(ηI+[ε]×)K_r ε = −K_r θ + O(|θ|²): with |θ| = 1e-4
        // the relative error is ~|θ| = 1e-4.
        let law = law();
        let theta = Vector3::new(1e-4, -0.5e-4, 0.7e-4);
        let m = law
            .elastic_wrench(&pose(Vector3::zeros(), theta), &Isometry3::identity())
            .fixed_rows::<3>(3)
            .into_owned();
        assert_relative_eq!(m, -(law.k_r * theta), max_relative = 2e-4);
    }

    #[test]
    fn double_cover_sign_is_irrelevant() {
        let law = law();
        let x = pose(Vector3::new(0.1, 0.2, -0.3), Vector3::new(1.0, 2.0, -0.5));
        let mut flipped = x;
        flipped.rotation = UnitQuaternion::new_unchecked(-x.rotation.into_inner());
        let s = Isometry3::identity();
        assert_relative_eq!(
            law.storage(&x, &s),
            law.storage(&flipped, &s),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            law.elastic_wrench(&x, &s),
            law.elastic_wrench(&flipped, &s),
            epsilon = 1e-12
        );
    }

    #[test]
    fn non_finite_inputs_give_zero_parts_and_a_fault() {
        let law = law();
        let s = Isometry3::identity();
        let mut bad = pose(Vector3::new(0.1, 0.0, 0.0), Vector3::zeros());
        bad.translation.vector.y = f64::NAN;
        let d = Matrix6::identity();
        let tw = Vector6::repeat(1.0);
        let w = law.wrench(&bad, &s, &tw, &d);
        assert_eq!(w.elastic, Vector6::zeros());
        assert_eq!(w.damping, -tw);
        assert_eq!(w.fault, Some(Fault::NonFiniteKinematics));
        let w = law.wrench(&s, &bad, &tw, &d);
        assert_eq!(w.fault, Some(Fault::NonFiniteReference));
        let mut tw_bad = tw;
        tw_bad[4] = f64::INFINITY;
        let w = law.wrench(&s, &s, &tw_bad, &d);
        assert_eq!(w.damping, Vector6::zeros());
        assert!(all_finite(w.total().as_slice()));
        // Overflow of finite data: zero, flagged.
        let huge = Matrix6::from_diagonal_element(1e300);
        let w = law.wrench(&s, &s, &Vector6::repeat(1e300), &huge);
        assert_eq!(w.damping, Vector6::zeros());
        assert_eq!(w.fault, Some(Fault::NonFiniteOutput));
    }

    #[test]
    fn jacobian_transpose_maps_wrench() {
        let j = SMatrix::<f64, 6, 3>::from_fn(|r, c| (r * 3 + c) as f64);
        let f = Vector6::new(1.0, -1.0, 2.0, 0.5, 0.0, 3.0);
        let mut tau = Vector3::zeros();
        jacobian_transpose_into(&j, &f, &mut tau);
        assert_eq!(tau, j.transpose() * f);
        let _unused: Matrix6x3<f64> = j;
    }

    fn config() -> Config {
        Config {
            cases: 256,
            rng_seed: RngSeed::Fixed(0x1e5_1a2c),
            failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
                "proptest-regressions",
            ))),
            ..Config::default()
        }
    }

    fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
        (-r..r, -r..r, -r..r).prop_map(|(a, b, c)| Vector3::new(a, b, c))
    }

    proptest! {
        #![proptest_config(config())]

        /// dS_I/dt along any motion equals minus the power of the elastic wrench.
        ///
        /// Central difference with step h = 1e-5 s: truncation error h²/6·|S'''|, with
        /// |S'''| ≲ 8·‖K‖·(|v|+|ω|)³·(1+|p̃|) ≈ 8·2e3·8·2 ≈ 3e5 here → ≲ 5e-6 W; round-off
        /// ≈ 1e-16·S/h with S ≲ 2e3 J → ≲ 2e-8 W. Tolerance 1e-5 W absolute plus 1e-7
        /// relative to the power scale ‖F_K‖·‖ẋ‖.
        ///
        /// The rotational stiffness is a random SPD matrix (‖K_r‖ ≲ 2e3), to show the identity
        /// holds for any K_r, not only isotropic or diagonal ones.
        #[test]
        fn storage_rate_is_minus_elastic_power(
            p in vec3(0.5), r in vec3(3.0), ps in vec3(0.5), rs in vec3(3.0),
            v in vec3(1.0), w in vec3(1.0),
            lr in proptest::collection::vec(-1.0f64..1.0, 9), dr in vec3(300.0),
        ) {
            let l = Matrix3::from_column_slice(&lr);
            let k_r = l * l.transpose() * 200.0 + Matrix3::from_diagonal(&dr.map(|x| x.abs() + 1.0));
            let law = CartesianImpedance::try_new(CartesianImpedanceParams {
                translational_stiffness: law().k_t,
                rotational_stiffness: k_r,
            })
            .unwrap();
            let x = pose(p, r);
            let s = pose(ps, rs);
            let h = 1e-5;
            let ds = (law.storage(&flow(&x, &v, &w, h), &s)
                - law.storage(&flow(&x, &v, &w, -h), &s)) / (2.0 * h);
            let f = law.elastic_wrench(&x, &s);
            let twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
            let power = f.dot(&twist);
            let scale = f.norm() * twist.norm();
            prop_assert!((ds + power).abs() <= 1e-5 + 1e-7 * scale,
                "dS/dt = {ds}, -F·xdot = {}", -power);
        }

        /// S_I ≥ 0, and S_I = 0 only at the set-point (up to the double cover): the lower bound
        /// below is positive whenever p̃ ≠ 0 or ε ≠ 0 (R ≠ R_s).
        ///
        /// S_I ≥ λ_min(K_t)/2·|p̃|² + 2 λ_min(K_r)·|ε|² (λ_min ≈ 65 here): the lower bound is
        /// checked with a relative slack of 1e-9 for round-off.
        #[test]
        fn storage_is_positive_definite(p in vec3(0.5), r in vec3(3.0), ps in vec3(0.5), rs in vec3(3.0)) {
            let law = law();
            let x = pose(p, r);
            let s = pose(ps, rs);
            let e = CartesianImpedance::pose_error(&x, &s);
            let lt = law.k_t.symmetric_eigenvalues().min();
            let lr = law.k_r.symmetric_eigenvalues().min();
            let bound = 0.5 * lt * e.position.norm_squared() + 2.0 * lr * e.rotation.imag().norm_squared();
            let v = law.storage(&x, &s);
            prop_assert!(v >= bound * (1.0 - 1e-9));
            // At the set-point k ⊗ k⁻¹ is the identity up to a few ulps (|ε| ≲ 1e-15), so
            // S_I ≲ 2·‖K_r‖·1e-30 and ‖F_K‖ ≲ 4·‖K_r‖·1e-15.
            prop_assert!(law.storage(&s, &s) <= 1e-24);
            prop_assert!(law.elastic_wrench(&s, &s).norm() <= 1e-11);
            prop_assert!(law.storage(&x, &x) <= 1e-24);
        }
    }
}
