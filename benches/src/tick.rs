//! The compositions timed as a whole: the Pinocchio-comparable impedance tick of the dynamics,
//! and one tick of the Cartesian impedance controller (rigid and flexible joint) built from
//! `phorce-control`'s pieces on `phorce-dynamics`.
//!
//! Every function here writes into caller-owned workspaces allocated once ([`TickWorkspace`],
//! [`ImpedanceController::workspace`]) and allocates nothing per call for `Const<N>` and `Dyn`
//! (the counting-allocator tests of the crates cover the pieces; `benches/tests/no_alloc.rs`
//! covers these compositions).

use nalgebra::{
    Cholesky, DefaultAllocator, Dim, Isometry3, Matrix6, OMatrix, OVector, Rotation3, Translation3,
    U1, U6, UnitQuaternion, Vector6,
};
use phorce_control::{
    CartesianImpedance, CartesianImpedanceParams, CriticalDamping, CriticalDampingParams,
    DampingAllocator, DampingScratch, DampingStatus,
};
use phorce_dynamics::{
    DynamicsError, FixedPointOptions, FlexibleJointModel, FrameId, JointAllocator, RobotData,
    RobotModel, algorithms, cholesky_in_place, spatial::Se3,
};

/// The bound every composition needs: the dynamics' and the damping design's allocators.
pub trait TickAllocator<D: Dim>: JointAllocator<D> + DampingAllocator<D> {}

impl<D: Dim, A> TickAllocator<D> for A where A: JointAllocator<D> + DampingAllocator<D> {}

/// Caller-owned buffers of [`impedance_tick`], allocated once.
#[derive(Debug, Clone)]
pub struct TickWorkspace<D: Dim>
where
    DefaultAllocator: TickAllocator<D>,
{
    /// Frame Jacobian `J` (6×n, world-aligned).
    pub jacobian: OMatrix<f64, U6, D>,
    /// Cholesky factor `L` of `M = L Lᵀ`.
    pub factor: OMatrix<f64, D, D>,
    /// `L⁻¹ Jᵀ` (n×6), whose Gram matrix is `J M⁻¹ Jᵀ`.
    pub minv_jt: OMatrix<f64, D, U6>,
    /// The Cartesian inertia `Λ = (J M⁻¹ Jᵀ)⁻¹`.
    pub lambda: Matrix6<f64>,
}

impl<D: Dim> TickWorkspace<D>
where
    DefaultAllocator: TickAllocator<D>,
{
    /// Buffers for `model`.
    pub fn new<M>(model: &RobotModel<M>) -> Self
    where
        M: Dim,
        DefaultAllocator: JointAllocator<M>,
    {
        let n = D::from_usize(model.nv());
        Self {
            jacobian: OMatrix::zeros_generic(U6, n),
            factor: OMatrix::zeros_generic(n, n),
            minv_jt: OMatrix::zeros_generic(n, U6),
            lambda: Matrix6::zeros(),
        }
    }
}

/// The "impedance tick" of the Pinocchio benchmark, in the same composition: forward
/// kinematics (all frames), the world-aligned frame Jacobian from those placements, CRBA,
/// Cholesky of `M`, `Λ = (J M⁻¹ Jᵀ)⁻¹` (`J M⁻¹ Jᵀ = YᵀY` with `Y = L⁻¹Jᵀ`, then a 6×6
/// Cholesky inverse) and gravity. Returns
/// `Λ₀₀ + g₀ + p_x` (the same checksum as `bench.cpp`) and leaves `Λ` in `ws`.
///
/// # Errors
///
/// The dynamics' errors (wrong sizes, bad frame, `M` not positive definite); `Λ` is left
/// unchanged if `J M⁻¹ Jᵀ` is singular.
pub fn impedance_tick<D: Dim>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    frame: FrameId,
    q: &OVector<f64, D>,
    ws: &mut TickWorkspace<D>,
) -> Result<f64, DynamicsError>
where
    DefaultAllocator: TickAllocator<D>,
{
    use algorithms::ReferenceFrame::WorldAligned;
    algorithms::forward_kinematics(model, data, q)?;
    algorithms::frame_jacobian_into(model, data, frame, WorldAligned, &mut ws.jacobian)?;
    let mass = algorithms::crba(model, data, q)?;
    ws.factor.copy_from(mass);
    cholesky_in_place(&mut ws.factor)?;
    // A = J M⁻¹ Jᵀ as the Gram matrix YᵀY of Y = L⁻¹Jᵀ: one triangular solve instead of two,
    // and symmetric by construction (explicit loops: nalgebra's dynamic-size products may
    // allocate packing buffers).
    ws.jacobian.transpose_to(&mut ws.minv_jt);
    let n = ws.factor.nrows();
    for c in 0..6 {
        for i in 0..n {
            let mut acc = ws.minv_jt[(i, c)];
            for k in 0..i {
                acc -= ws.factor[(i, k)] * ws.minv_jt[(k, c)];
            }
            ws.minv_jt[(i, c)] = acc / ws.factor[(i, i)];
        }
    }
    let mut a = Matrix6::zeros();
    for r in 0..6 {
        for c in r..6 {
            let mut acc = 0.0;
            for k in 0..n {
                acc += ws.minv_jt[(k, r)] * ws.minv_jt[(k, c)];
            }
            a[(r, c)] = acc;
            a[(c, r)] = acc;
        }
    }
    if let Some(chol) = Cholesky::<f64, U6>::new(a) {
        ws.lambda = chol.inverse();
    }
    let p_x = data.frame_placement(frame).translation.x;
    let g0 = algorithms::gravity(model, data, q)?[0];
    Ok(ws.lambda[(0, 0)] + g0 + p_x)
}

/// The pose of an [`Se3`] as the `Isometry3` the control laws take.
#[inline]
pub fn isometry(x: &Se3) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(x.rotation);
    Isometry3::from_parts(
        Translation3::from(x.translation),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// One Cartesian impedance controller (eqs. (5)-(7) of the paper) with critical damping
/// designed every tick, composed from `phorce-control`'s [`CartesianImpedance`] and
/// [`CriticalDamping`] on `phorce-dynamics`, for a rigid or a flexible-joint robot.
///
/// This is the benches' own composition (the unified controller of `phorce-control` will own
/// the real one); it does what one tick must do and nothing twice.
#[derive(Debug, Clone)]
pub struct ImpedanceController {
    law: CartesianImpedance,
    design: CriticalDamping,
    stiffness: Matrix6<f64>,
    setpoint: Isometry3<f64>,
    frame: FrameId,
    fixed_point: FixedPointOptions,
}

/// The mutable side of [`ImpedanceController`]: dynamics data and every buffer of a tick.
#[derive(Debug, Clone)]
pub struct ControllerWorkspace<D: Dim>
where
    DefaultAllocator: TickAllocator<D>,
{
    parts: Buffers<D>,
    /// The static link position `q̄(θ)` of the last flexible tick.
    pub q_bar: OVector<f64, D>,
}

impl<D: Dim> ControllerWorkspace<D>
where
    DefaultAllocator: TickAllocator<D>,
{
    /// The commanded torque of the last tick.
    pub fn tau(&self) -> &OVector<f64, D> {
        &self.parts.tau
    }

    /// The damping `D_x` of the last tick (kept by the design on bad data).
    pub fn damping(&self) -> &Matrix6<f64> {
        &self.parts.damping
    }
}

#[derive(Debug, Clone)]
struct Buffers<D: Dim>
where
    DefaultAllocator: TickAllocator<D>,
{
    data: RobotData<D>,
    jacobian: OMatrix<f64, U6, D>,
    scratch: DampingScratch<D>,
    damping: Matrix6<f64>,
    tau: OVector<f64, D>,
}

impl ImpedanceController {
    /// Table I's stiffness and critical damping, the set-point 5 cm below (and rotated 0.1 rad
    /// from) the end-effector pose at `q_ref`.
    ///
    /// # Panics
    ///
    /// If `frame` is not a frame of `model` or `q_ref` has the wrong size (setup errors).
    pub fn new<D: Dim>(model: &RobotModel<D>, frame: FrameId, q_ref: &OVector<f64, D>) -> Self
    where
        DefaultAllocator: TickAllocator<D>,
    {
        let law = CartesianImpedance::try_new(CartesianImpedanceParams::default())
            .expect("Table I stiffness is valid");
        let design = CriticalDamping::try_new(CriticalDampingParams::default())
            .expect("default damping design is valid");
        let mut data = RobotData::new(model);
        algorithms::forward_kinematics(model, &mut data, q_ref).expect("q_ref has size nq");
        let mut setpoint = isometry(data.frame_placement(frame));
        setpoint.translation.vector.z -= 0.05;
        setpoint.rotation = UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(0.0, 0.1, 0.0))
            * setpoint.rotation;
        Self {
            stiffness: law.stiffness(),
            law,
            design,
            setpoint,
            frame,
            fixed_point: FixedPointOptions::default(),
        }
    }

    /// The impedance set-point.
    pub fn setpoint(&self) -> &Isometry3<f64> {
        &self.setpoint
    }

    /// A workspace for `model` (allocates once for `Dyn`).
    pub fn workspace<D: Dim>(&self, model: &RobotModel<D>) -> ControllerWorkspace<D>
    where
        DefaultAllocator: TickAllocator<D>,
    {
        let n = model.dim();
        ControllerWorkspace {
            parts: Buffers {
                data: RobotData::new(model),
                jacobian: OMatrix::zeros_generic(U6, n),
                scratch: DampingScratch::new(n),
                damping: Matrix6::from_diagonal_element(50.0),
                tau: OVector::zeros_generic(n, U1),
            },
            q_bar: OVector::zeros_generic(n, U1),
        }
    }

    /// One tick for a rigid robot at `(q, q̇)`: `J(q)` and the end-effector pose (one
    /// kinematics pass), `M(q)`, critical damping from `(K_x, J, M)`, the impedance wrench at
    /// the twist `J q̇`, and `τ = Jᵀ(F_K + F_D) + g(q)` into the workspace (read it with [`ControllerWorkspace::tau`]).
    ///
    /// # Errors
    ///
    /// The dynamics' size errors (none for `Const<N>`).
    pub fn rigid_tick<D: Dim>(
        &self,
        model: &RobotModel<D>,
        ws: &mut ControllerWorkspace<D>,
        q: &OVector<f64, D>,
        qd: &OVector<f64, D>,
    ) -> Result<DampingStatus, DynamicsError>
    where
        DefaultAllocator: TickAllocator<D>,
    {
        let b = &mut ws.parts;
        let status = self.cartesian_part(model, b, q, qd)?;
        let g = algorithms::gravity(model, &mut b.data, q)?;
        b.tau += g;
        Ok(status)
    }

    /// One tick for a flexible-joint robot at the motor state `(θ, θ̇)`, eqs. (5)-(7): the
    /// static link position `q̄(θ)` (fixed-point iteration), then the rigid tick's Cartesian
    /// part at `(q̄, θ̇)`, and `τ_m = J(q̄)ᵀ(F_K + F_D) + g(q̄)` into `ws.tau`.
    ///
    /// `g(q̄)` is not recomputed: at the fixed point `K(θ − q̄) = g(q̄)` (to the iteration's
    /// tolerance, 1e-14 rad times `K`), and the iteration has just evaluated it.
    ///
    /// # Errors
    ///
    /// The dynamics' errors, including a non-contracting fixed-point iteration.
    pub fn flexible_tick<D: Dim>(
        &self,
        flexible: &FlexibleJointModel<D>,
        ws: &mut ControllerWorkspace<D>,
        theta: &OVector<f64, D>,
        theta_d: &OVector<f64, D>,
    ) -> Result<DampingStatus, DynamicsError>
    where
        DefaultAllocator: TickAllocator<D>,
    {
        let model = flexible.rigid();
        let (b, q_bar) = (&mut ws.parts, &mut ws.q_bar);
        flexible.static_equivalent(&mut b.data, theta, q_bar, self.fixed_point)?;
        let status = self.cartesian_part(model, b, q_bar, theta_d)?;
        let k = flexible.stiffness();
        for i in 0..b.tau.nrows() {
            b.tau[i] += k[i] * (theta[i] - q_bar[i]);
        }
        Ok(status)
    }

    /// `τ = J(q)ᵀ(F_K + F_D)` with critical damping, into `ws.tau`.
    fn cartesian_part<D: Dim>(
        &self,
        model: &RobotModel<D>,
        ws: &mut Buffers<D>,
        q: &OVector<f64, D>,
        qd: &OVector<f64, D>,
    ) -> Result<DampingStatus, DynamicsError>
    where
        DefaultAllocator: TickAllocator<D>,
    {
        use algorithms::ReferenceFrame::WorldAligned;
        let j = algorithms::frame_jacobian(model, &mut ws.data, q, self.frame, WorldAligned)?;
        ws.jacobian.copy_from(j);
        let pose = isometry(ws.data.frame_placement(self.frame));
        let mut twist = Vector6::zeros();
        ws.jacobian.mul_to(qd, &mut twist);
        let mass = algorithms::crba(model, &mut ws.data, q)?;
        let status = self.design.design_into(
            &self.stiffness,
            &ws.jacobian,
            mass,
            &mut ws.scratch,
            &mut ws.damping,
        );
        let wrench = self.law.wrench(&pose, &self.setpoint, &twist, &ws.damping);
        ws.jacobian.tr_mul_to(&wrench.total(), &mut ws.tau);
        Ok(status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Inputs, Robot, SEED};
    use nalgebra::{Const, Dyn};

    fn lambda_reference<D: Dim>(
        model: &RobotModel<D>,
        q: &OVector<f64, D>,
        f: FrameId,
    ) -> Matrix6<f64>
    where
        DefaultAllocator: TickAllocator<D>,
    {
        let mut data = RobotData::new(model);
        let j = algorithms::frame_jacobian(
            model,
            &mut data,
            q,
            f,
            algorithms::ReferenceFrame::WorldAligned,
        )
        .unwrap()
        .clone();
        let m = algorithms::crba(model, &mut data, q).unwrap().clone();
        let m_dyn = nalgebra::DMatrix::from_iterator(7, 7, m.iter().copied());
        let j_dyn = nalgebra::DMatrix::from_iterator(6, 7, j.iter().copied());
        let a = &j_dyn * m_dyn.try_inverse().unwrap() * j_dyn.transpose();
        Matrix6::from_iterator(a.try_inverse().unwrap().iter().copied())
    }

    #[test]
    fn impedance_tick_gives_the_cartesian_inertia() {
        for robot in Robot::ALL {
            let model = robot.model::<Const<7>>();
            let frame = model.frame_id(robot.ee_frame()).unwrap();
            let inputs = Inputs::new(&model, SEED);
            let mut data = RobotData::new(&model);
            let mut ws = TickWorkspace::<Const<7>>::new(&model);
            let q = &inputs.q[3];
            impedance_tick(&model, &mut data, frame, q, &mut ws).unwrap();
            let want = lambda_reference(&model, q, frame);
            assert!((ws.lambda - want).norm() <= 1e-8 * want.norm(), "{robot:?}");
        }
    }

    #[test]
    fn flexible_tick_gravity_shortcut_matches_gravity() {
        let flex = Robot::Lwr3.flexible_model::<Dyn>();
        let model = flex.rigid();
        let frame = model.frame_id("lwr3_ee").unwrap();
        let inputs = Inputs::new(model, SEED);
        let ctl = ImpedanceController::new(model, frame, &inputs.q[0]);
        let mut ws = ctl.workspace(model);
        let (theta, theta_d) = (&inputs.q[7], &inputs.v[7]);
        ctl.flexible_tick(&flex, &mut ws, theta, theta_d).unwrap();
        let shortcut = ws.tau().clone();
        // The same tick with g(q̄) computed explicitly.
        let q_bar = ws.q_bar.clone();
        ctl.rigid_tick(model, &mut ws, &q_bar, theta_d).unwrap();
        assert!((shortcut - ws.tau()).norm() < 1e-8, "{}", ws.tau());
    }
}
