//! The plants of the closed loop, built from the dynamics algorithms: the rigid robot
//! (paper eq. (1)) and the flexible-joint robot (eqs. (2)-(4)), each with its state derivative
//! and one classical RK4 step.
//!
//! phorce has no robot plant block or scenario runner yet; these are the benches' own, written
//! as the runner's inner step will be (ABA for the link side, no matrix inversion), so that
//! "one plant step" has a figure now.
//!
//! # Allocation
//!
//! None per step: every stage buffer is in the plant's workspace, allocated once.

use nalgebra::{DefaultAllocator, Dim, OVector, U1};
use phorce_dynamics::{
    DynamicsError, FlexibleJointModel, JointAllocator, RobotData, RobotModel, algorithms,
};

/// The state of the flexible-joint plant: link positions and velocities, motor positions and
/// velocities (all `nv` long).
#[derive(Debug, Clone, PartialEq)]
pub struct FlexibleState<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// Link positions `q`.
    pub q: OVector<f64, D>,
    /// Link velocities `q̇`.
    pub qd: OVector<f64, D>,
    /// Motor positions `θ`.
    pub theta: OVector<f64, D>,
    /// Motor velocities `θ̇`.
    pub theta_d: OVector<f64, D>,
}

impl<D: Dim> FlexibleState<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// All zeros, `n` joints.
    pub fn zeros(n: D) -> Self {
        Self {
            q: OVector::zeros_generic(n, U1),
            qd: OVector::zeros_generic(n, U1),
            theta: OVector::zeros_generic(n, U1),
            theta_d: OVector::zeros_generic(n, U1),
        }
    }

    /// `self = x + a k`, without allocating.
    fn set_axpy(&mut self, x: &Self, a: f64, k: &Self) {
        for (dst, (src, dk)) in [
            (&mut self.q, (&x.q, &k.q)),
            (&mut self.qd, (&x.qd, &k.qd)),
            (&mut self.theta, (&x.theta, &k.theta)),
            (&mut self.theta_d, (&x.theta_d, &k.theta_d)),
        ] {
            dst.copy_from(src);
            dst.axpy(a, dk, 1.0);
        }
    }

    /// `self += a k`.
    fn add_scaled(&mut self, a: f64, k: &Self) {
        self.q.axpy(a, &k.q, 1.0);
        self.qd.axpy(a, &k.qd, 1.0);
        self.theta.axpy(a, &k.theta, 1.0);
        self.theta_d.axpy(a, &k.theta_d, 1.0);
    }
}

/// The flexible-joint robot of eqs. (2)-(4) as a plant driven by the motor torque `τ_m`
/// (no external wrench), with its RK4 workspace.
#[derive(Debug, Clone)]
pub struct FlexiblePlant<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    model: FlexibleJointModel<D>,
    data: RobotData<D>,
    tau_j: OVector<f64, D>,
    k: [FlexibleState<D>; 4],
    stage: FlexibleState<D>,
}

impl<D: Dim> FlexiblePlant<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The plant of `model` (allocates its workspace once).
    pub fn new(model: FlexibleJointModel<D>) -> Self {
        let n = model.rigid().dim();
        let data = RobotData::new(model.rigid());
        Self {
            model,
            data,
            tau_j: OVector::zeros_generic(n, U1),
            k: std::array::from_fn(|_| FlexibleState::zeros(n)),
            stage: FlexibleState::zeros(n),
        }
    }

    /// The model.
    pub fn model(&self) -> &FlexibleJointModel<D> {
        &self.model
    }

    /// `ẋ = f(x, τ_m)`: `τ_J = K(θ − q) + D(θ̇ − q̇)`, `q̈ = ABA(q, q̇, τ_J)`,
    /// `θ̈ = B⁻¹(τ_m − τ_J)`.
    ///
    /// # Errors
    ///
    /// The dynamics' size errors (none for `Const<N>`).
    pub fn derivative_into(
        &mut self,
        x: &FlexibleState<D>,
        tau_m: &OVector<f64, D>,
        dx: &mut FlexibleState<D>,
    ) -> Result<(), DynamicsError> {
        derivative(&self.model, &mut self.data, &mut self.tau_j, x, tau_m, dx)
    }

    /// One classical RK4 step of length `h` with `τ_m` held (zero-order hold), in place.
    ///
    /// # Errors
    ///
    /// As [`Self::derivative_into`].
    pub fn step_rk4(
        &mut self,
        x: &mut FlexibleState<D>,
        tau_m: &OVector<f64, D>,
        h: f64,
    ) -> Result<(), DynamicsError> {
        let Self {
            model,
            data,
            tau_j,
            k,
            stage,
        } = self;
        let [k1, k2, k3, k4] = k;
        derivative(model, data, tau_j, x, tau_m, k1)?;
        stage.set_axpy(x, 0.5 * h, k1);
        derivative(model, data, tau_j, stage, tau_m, k2)?;
        stage.set_axpy(x, 0.5 * h, k2);
        derivative(model, data, tau_j, stage, tau_m, k3)?;
        stage.set_axpy(x, h, k3);
        derivative(model, data, tau_j, stage, tau_m, k4)?;
        x.add_scaled(h / 6.0, k1);
        x.add_scaled(h / 3.0, k2);
        x.add_scaled(h / 3.0, k3);
        x.add_scaled(h / 6.0, k4);
        Ok(())
    }
}

fn derivative<D: Dim>(
    model: &FlexibleJointModel<D>,
    data: &mut RobotData<D>,
    tau_j: &mut OVector<f64, D>,
    x: &FlexibleState<D>,
    tau_m: &OVector<f64, D>,
    dx: &mut FlexibleState<D>,
) -> Result<(), DynamicsError>
where
    DefaultAllocator: JointAllocator<D>,
{
    model.joint_torque_damped_into(&x.q, &x.qd, &x.theta, &x.theta_d, tau_j);
    let qdd = algorithms::aba(model.rigid(), data, &x.q, &x.qd, tau_j)?;
    dx.q.copy_from(&x.qd);
    dx.qd.copy_from(qdd);
    dx.theta.copy_from(&x.theta_d);
    let b = model.motor_inertia();
    for i in 0..b.nrows() {
        dx.theta_d[i] = (tau_m[i] - tau_j[i]) / b[i];
    }
    Ok(())
}

/// The rigid robot of eq. (1) as a plant driven by the joint torque (no external wrench),
/// with its RK4 workspace. The state is `(q, q̇)`.
#[derive(Debug, Clone)]
pub struct RigidPlant<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    model: RobotModel<D>,
    data: RobotData<D>,
    k: [[OVector<f64, D>; 2]; 4],
    stage: [OVector<f64, D>; 2],
}

impl<D: Dim> RigidPlant<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The plant of `model` (allocates its workspace once).
    pub fn new(model: RobotModel<D>) -> Self {
        let n = model.dim();
        let z = || OVector::zeros_generic(n, U1);
        Self {
            data: RobotData::new(&model),
            model,
            k: std::array::from_fn(|_| [z(), z()]),
            stage: [z(), z()],
        }
    }

    /// One classical RK4 step of length `h` of `q̈ = ABA(q, q̇, τ)` with `τ` held, in place.
    ///
    /// # Errors
    ///
    /// The dynamics' size errors (none for `Const<N>`).
    pub fn step_rk4(
        &mut self,
        q: &mut OVector<f64, D>,
        qd: &mut OVector<f64, D>,
        tau: &OVector<f64, D>,
        h: f64,
    ) -> Result<(), DynamicsError> {
        let Self {
            model,
            data,
            k,
            stage,
        } = self;
        let [s_q, s_qd] = stage;
        let mut eval = |q: &OVector<f64, D>,
                        qd: &OVector<f64, D>,
                        out: &mut [OVector<f64, D>; 2]|
         -> Result<(), DynamicsError> {
            let qdd = algorithms::aba(model, data, q, qd, tau)?;
            out[0].copy_from(qd);
            out[1].copy_from(qdd);
            Ok(())
        };
        let [k1, k2, k3, k4] = k;
        eval(q, qd, k1)?;
        s_q.copy_from(q);
        s_q.axpy(0.5 * h, &k1[0], 1.0);
        s_qd.copy_from(qd);
        s_qd.axpy(0.5 * h, &k1[1], 1.0);
        eval(s_q, s_qd, k2)?;
        s_q.copy_from(q);
        s_q.axpy(0.5 * h, &k2[0], 1.0);
        s_qd.copy_from(qd);
        s_qd.axpy(0.5 * h, &k2[1], 1.0);
        eval(s_q, s_qd, k3)?;
        s_q.copy_from(q);
        s_q.axpy(h, &k3[0], 1.0);
        s_qd.copy_from(qd);
        s_qd.axpy(h, &k3[1], 1.0);
        eval(s_q, s_qd, k4)?;
        for (w, kk) in [
            (h / 6.0, &*k1),
            (h / 3.0, &*k2),
            (h / 3.0, &*k3),
            (h / 6.0, &*k4),
        ] {
            q.axpy(w, &kk[0], 1.0);
            qd.axpy(w, &kk[1], 1.0);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Robot;
    use nalgebra::{Const, Dyn};

    /// A static equilibrium stays put (motors holding the links with `τ_m = g(q)`), and the
    /// `Const` and `Dyn` plants take the same step.
    #[test]
    fn equilibrium_is_kept_and_dimensions_agree() {
        let flex7 = Robot::Lwr3.flexible_model::<Const<7>>();
        let mut data = RobotData::new(flex7.rigid());
        let q = nalgebra::SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64 - 0.3);
        let g = algorithms::gravity(flex7.rigid(), &mut data, &q)
            .unwrap()
            .clone_owned();
        // Motors hold the links at q: θ = q + K⁻¹g, τ_m = g.
        let theta = q + g.component_div(flex7.stiffness());
        let mut x = FlexibleState::zeros(Const::<7>);
        x.q = q;
        x.theta = theta;
        let mut plant = FlexiblePlant::new(flex7);
        let mut x2 = x.clone();
        plant.step_rk4(&mut x2, &g, 1e-3).unwrap();
        assert!(
            (x2.q - x.q).norm() < 1e-12 && (x2.qd).norm() < 1e-10,
            "{:?}",
            x2.qd
        );

        let flexd = Robot::Lwr3.flexible_model::<Dyn>();
        let mut plant_d = FlexiblePlant::new(flexd);
        let mut xd = FlexibleState::zeros(Dyn(7));
        xd.q.copy_from_slice(x.q.as_slice());
        xd.theta.copy_from_slice(x.theta.as_slice());
        xd.qd.fill(0.3);
        let mut xs = x.clone();
        xs.qd.fill(0.3);
        let tau = nalgebra::DVector::from_element(7, 1.0);
        plant_d.step_rk4(&mut xd, &tau, 1e-3).unwrap();
        plant
            .step_rk4(&mut xs, &nalgebra::SVector::repeat(1.0), 1e-3)
            .unwrap();
        assert!((xd.qd.as_slice().iter().zip(xs.qd.iter())).all(|(a, b)| (a - b).abs() < 1e-12));

        let mut rigid = RigidPlant::new(Robot::Lwr3.model::<Const<7>>());
        let (mut qr, mut qdr) = (q, nalgebra::SVector::<f64, 7>::zeros());
        rigid.step_rk4(&mut qr, &mut qdr, &g, 1e-3).unwrap();
        assert!((qr - q).norm() < 1e-12 && qdr.norm() < 1e-10);
    }
}
