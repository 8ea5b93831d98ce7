//! The null-space posture block: joint stiffness and damping toward a posture, projected
//! through the dynamically consistent null-space projector so that it does not act on the task.

use nalgebra::{DefaultAllocator, Dim, Matrix6, OMatrix, OVector, U6, Vector6};

use crate::Fault;
use crate::context::RobotContext;
use crate::error::ControlError;
use crate::faults::all_finite;
use crate::unified::{ControlledRobot, UnifiedAllocator};

/// Parameters of [`NullSpacePosture`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NullSpaceParams {
    /// Joint stiffness `K_n` toward the posture, the same on every joint [N·m/rad].
    pub stiffness: f64,
    /// Joint damping `D_n`, the same on every joint [N·m·s/rad].
    pub damping: f64,
    /// Regularisation `ε` of the task-space inverse inertia `J M⁻¹ Jᵀ + εI` before its
    /// inversion (near a singularity `Λ = (J M⁻¹ Jᵀ)⁻¹` is unbounded) [1/kg].
    pub regularisation: f64,
}

impl Default for NullSpaceParams {
    /// `K_n = 20 N·m/rad`, `D_n = 4 N·m·s/rad`, `ε = 10⁻³`.
    fn default() -> Self {
        Self {
            stiffness: 20.0,
            damping: 4.0,
            regularisation: 1e-3,
        }
    }
}

/// The null-space posture block (Ott, *Cartesian Impedance Control of Redundant and
/// Flexible-Joint Robots*, Springer 2008, ch. 3, "null space stiffness" with the dynamically
/// consistent projector).
///
/// # Math
/// With the controlled coordinates `θ` (link `q` for a rigid robot, motor `θ` for a flexible
/// one), the posture `θ₀`, the inertia `M` of [`RobotContext::inertia`] (`M(q̄) + B` for
/// flexible joints) and `J = J_θ`:
///
/// ```text
/// τ₀ = −K_n (θ − θ₀) − D_n θ̇
/// τ_n = (I − Jᵀ Λ J M⁻¹) τ₀,   Λ = (J M⁻¹ Jᵀ + εI)⁻¹
/// ```
///
/// `Jᵀ Λ J M⁻¹` is the transpose of the dynamically consistent generalised inverse's projector
/// (Khatib 1987; Ott 2008, eq. (3.13)): `J M⁻¹ τ_n = 0` (for `ε = 0`), the torque accelerates
/// the robot only in the task's null space. The storage is `S_n = ½K_n‖θ − θ₀‖²`. The projected
/// field is not the gradient of `S_n`, so the block is not passive on its own; the unified
/// controller routes `τ_n` through the energy tank with the force part (its work is booked by
/// the tank like the force part's, eq. (12)), which keeps the composition passive
/// ([`crate::UnifiedController`]).
///
/// # Ports
/// One [`Joint<D>`](phorce_core::port::Joint) port: reads `θ`, `θ̇`, returns `τ_n`.
///
/// # Allocation
/// None (the scratch is the caller's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NullSpacePosture {
    params: NullSpaceParams,
}

/// Caller-owned scratch of [`NullSpacePosture::torque_into`].
#[derive(Clone, Debug)]
pub struct NullSpaceScratch<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    tau0: OVector<f64, D>,
    /// `M⁻¹ Jᵀ`.
    y: OMatrix<f64, D, U6>,
}

impl<D: Dim> NullSpaceScratch<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// Scratch for `n` joints (allocates once).
    pub fn new(n: D) -> Self {
        Self {
            tau0: OVector::<f64, D>::zeros_generic(n, nalgebra::U1),
            y: OMatrix::<f64, D, U6>::zeros_generic(n, U6),
        }
    }
}

impl NullSpacePosture {
    /// The block with `params`.
    ///
    /// # Errors
    /// [`ControlError::NonFinite`] or [`ControlError::OutOfRange`] for a stiffness or damping
    /// that is not finite and `≥ 0`, or a regularisation that is not finite and `> 0`.
    pub fn try_new(params: NullSpaceParams) -> Result<Self, ControlError> {
        crate::validate::non_negative_finite("null_space.stiffness", params.stiffness)?;
        crate::validate::non_negative_finite("null_space.damping", params.damping)?;
        crate::validate::positive_finite("null_space.regularisation", params.regularisation)?;
        Ok(Self { params })
    }

    /// The parameters.
    pub fn params(&self) -> &NullSpaceParams {
        &self.params
    }

    /// The storage `S_n = ½K_n‖θ − θ₀‖²` \[J\].
    pub fn storage<D: Dim>(&self, posture: &OVector<f64, D>, position: &OVector<f64, D>) -> f64
    where
        DefaultAllocator: UnifiedAllocator<D>,
    {
        // A loop, not `(position - posture).norm_squared()`: no temporary for `Dyn`.
        let mut sq = 0.0;
        for i in 0..position.len() {
            let e = position[i] - posture[i];
            sq += e * e;
        }
        0.5 * self.params.stiffness * sq
    }

    /// `τ_n` at the context's configuration (after [`RobotContext::update`]) into `tau`.
    ///
    /// # Errors (data)
    /// No `Err`: when the inertia has no Cholesky factor or the result is not finite, `tau` is
    /// zero and the fault is returned.
    pub fn torque_into<D: Dim>(
        &self,
        robot: &ControlledRobot<D>,
        context: &mut RobotContext<D>,
        scratch: &mut NullSpaceScratch<D>,
        posture: &OVector<f64, D>,
        position: &OVector<f64, D>,
        velocity: &OVector<f64, D>,
        tau: &mut OVector<f64, D>,
    ) -> Option<Fault>
    where
        DefaultAllocator: UnifiedAllocator<D>,
    {
        let p = &self.params;
        let n = position.len();
        for i in 0..n {
            scratch.tau0[i] = -p.stiffness * (position[i] - posture[i]) - p.damping * velocity[i];
        }
        if context.inertia_cholesky(robot).is_none() {
            tau.fill(0.0);
            return Some(Fault::NonFiniteKinematics);
        }
        // Y = M⁻¹ Jᵀ, column by column: L Lᵀ y = J row.
        let (l, j) = (&context.cholesky, &context.jacobian);
        for c in 0..6 {
            for r in 0..n {
                let mut acc = j[(c, r)];
                for k in 0..r {
                    acc -= l[(r, k)] * scratch.y[(k, c)];
                }
                scratch.y[(r, c)] = acc / l[(r, r)];
            }
            for r in (0..n).rev() {
                let mut acc = scratch.y[(r, c)];
                for k in r + 1..n {
                    acc -= l[(k, r)] * scratch.y[(k, c)];
                }
                scratch.y[(r, c)] = acc / l[(r, r)];
            }
        }
        // Λ⁻¹ + εI = J Y + εI (6×6, symmetric positive definite), and v = J M⁻¹ τ₀ = Yᵀ τ₀.
        let mut a = Matrix6::<f64>::zeros();
        let mut v = Vector6::<f64>::zeros();
        for r in 0..6 {
            for c in 0..6 {
                let mut acc = 0.0;
                for k in 0..n {
                    acc += j[(r, k)] * scratch.y[(k, c)];
                }
                a[(r, c)] = acc;
            }
            a[(r, r)] += p.regularisation;
            let mut acc = 0.0;
            for k in 0..n {
                acc += scratch.y[(k, r)] * scratch.tau0[k];
            }
            v[r] = acc;
        }
        let Some(chol) = a.cholesky() else {
            tau.fill(0.0);
            return Some(Fault::NonFiniteKinematics);
        };
        let w = chol.solve(&v);
        // τ_n = τ₀ − Jᵀ Λ J M⁻¹ τ₀.
        tau.copy_from(&scratch.tau0);
        for k in 0..n {
            let mut acc = 0.0;
            for r in 0..6 {
                acc += j[(r, k)] * w[r];
            }
            tau[k] -= acc;
        }
        if all_finite(tau.as_slice()) {
            None
        } else {
            tau.fill(0.0);
            Some(Fault::NonFiniteOutput)
        }
    }
}
