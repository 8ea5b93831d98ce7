//! The closed-loop plant: the LWR-III as a flexible-joint robot (eqs. (2)-(4), with joint
//! damping) or a rigid robot (eq. (1)), in contact with an [`Environment`], integrated by classical
//! RK4 at a fixed physics step, with its energy books.
//!
//! # Math
//! Flexible joints (paper eqs. (2)-(4), joint damping added as the paper allows):
//!
//! ```text
//! M(q)q̈ + C(q,q̇)q̇ + g(q) = τ_J + J(q)ᵀF_ext,   Bθ̈ + τ_J = τ_m,
//! τ_J = K(θ − q) + D_j(θ̇ − q̇)
//! ```
//!
//! The link acceleration comes from the articulated-body algorithm (Featherstone 2008, table
//! 7.1) on `τ_J + J(q)ᵀF_ext`: no mass matrix is formed or inverted. `F_ext` is the
//! environment's wrench at `x = f(q)`, `ẋ = J(q)q̇`, evaluated at every RK4 stage, plus any
//! scheduled push. Rigid: `M q̈ + C q̇ + g = τ_m + JᵀF_ext`.
//!
//! Energy: `H = ½q̇ᵀMq̇ + V_g(q) + ½(θ−q)ᵀK(θ−q) + ½θ̇ᵀBθ̇ + S_env`. Three extra RK4
//! states integrate the joint-damping dissipation `(θ̇−q̇)ᵀD_j(θ̇−q̇)`, the environment's
//! dissipation and the work of the pushes, so that the books
//! `ΔH = W_motor + W_push − E_joint − E_env` close to the integrator's accuracy (the motor
//! work `τ_mᵀΔθ` is exact under zero-order hold).
//!
//! # Allocation
//! None per step (`Const<7>` stack storage).

use nalgebra::{Const, Isometry3, Matrix6x1, SMatrix, SVector, Vector3, Vector6};
use phorce_dynamics::algorithms::{
    ReferenceFrame, aba, frame_jacobian, kinetic_energy, potential_energy,
};
use phorce_dynamics::{FlexibleJointModel, FrameId, RobotData, RobotModel};

use phorce_dynamics::environment::{Contact, Environment};

/// The robot's dimension (the LWR-III has seven joints).
pub type Dof = Const<7>;
/// A joint-space vector.
pub type V7 = SVector<f64, 7>;

/// The plant's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// Link positions `q` [rad].
    pub q: V7,
    /// Link velocities [rad/s].
    pub qd: V7,
    /// Motor positions `θ` [rad] (`= q` for a rigid robot).
    pub theta: V7,
    /// Motor velocities [rad/s].
    pub theta_d: V7,
    /// Energy dissipated by the joint dampers [J].
    pub joint_dissipation: f64,
    /// Energy dissipated by the environment [J].
    pub environment_dissipation: f64,
    /// Work done on the robot by the scheduled pushes [J].
    pub push_work: f64,
}

impl PlantState {
    fn axpy_from(&mut self, x: &Self, a: f64, k: &Self) {
        self.q = x.q + k.q * a;
        self.qd = x.qd + k.qd * a;
        self.theta = x.theta + k.theta * a;
        self.theta_d = x.theta_d + k.theta_d * a;
        self.joint_dissipation = x.joint_dissipation + a * k.joint_dissipation;
        self.environment_dissipation = x.environment_dissipation + a * k.environment_dissipation;
        self.push_work = x.push_work + a * k.push_work;
    }

    fn add_scaled(&mut self, a: f64, k: &Self) {
        let x = *self;
        self.axpy_from(&x, a, k);
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.q
            .iter()
            .chain(self.qd.iter())
            .chain(self.theta.iter())
            .chain(self.theta_d.iter())
            .all(|v| v.is_finite())
    }
}

/// The energies of the plant's blocks at one instant [J].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantEnergy {
    /// Link kinetic energy `½q̇ᵀMq̇`.
    pub link_kinetic: f64,
    /// Gravity potential `V_g(q)`.
    pub gravity: f64,
    /// Joint springs `½(θ−q)ᵀK(θ−q)`.
    pub joint_spring: f64,
    /// Motor kinetic energy `½θ̇ᵀBθ̇`.
    pub motor_kinetic: f64,
    /// Environment storage.
    pub environment: f64,
}

impl PlantEnergy {
    /// The plant's total storage.
    pub fn total(&self) -> f64 {
        self.link_kinetic + self.gravity + self.joint_spring + self.motor_kinetic + self.environment
    }
}

/// What the plant looks like at the contact frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactView {
    /// Position of the contact frame [m].
    pub position: Vector3<f64>,
    /// Its twist (world-aligned) [m/s, rad/s].
    pub twist: Vector6<f64>,
    /// The environment's contact (push not included).
    pub contact: Contact,
}

/// The plant with its preallocated workspace.
pub struct Plant {
    rigid: RobotModel<Dof>,
    flexible: Option<FlexibleJointModel<Dof>>,
    stiffness: V7,
    inertia: V7,
    damping: V7,
    frame: FrameId,
    environment: Box<dyn Environment>,
    environment_active: bool,
    data: RobotData<Dof>,
    k: [PlantState; 4],
    tmp: PlantState,
}

impl Plant {
    /// A plant for `rigid` (with `flexible` joints if given) touching `environment` at `frame`.
    pub fn new(
        rigid: RobotModel<Dof>,
        flexible: Option<FlexibleJointModel<Dof>>,
        frame: FrameId,
        environment: Box<dyn Environment>,
    ) -> Self {
        let (stiffness, inertia, damping) = match &flexible {
            Some(f) => (
                *f.stiffness(),
                *f.motor_inertia(),
                f.damping().copied().unwrap_or_else(V7::zeros),
            ),
            None => (V7::zeros(), V7::zeros(), V7::zeros()),
        };
        let data = RobotData::new(&rigid);
        Self {
            rigid,
            flexible,
            stiffness,
            inertia,
            damping,
            frame,
            environment,
            environment_active: true,
            data,
            k: [PlantState::default(); 4],
            tmp: PlantState::default(),
        }
    }

    /// Removes the environment (`active = false`: the surface is taken away) or puts it back.
    ///
    /// The environment's storage jumps when it appears or disappears under a penetrating end
    /// effector; that jump is work done by whoever moves the surface, so it is booked in
    /// `x.push_work` (the work of external agents) and the plant's books still close.
    pub fn set_environment_active(&mut self, active: bool, x: &mut PlantState) {
        if active == self.environment_active {
            return;
        }
        let before = self.view(x).contact.storage;
        self.environment_active = active;
        let after = self.view(x).contact.storage;
        x.push_work += after - before;
    }

    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        if self.environment_active {
            self.environment.contact(pose, twist)
        } else {
            Contact::NONE
        }
    }

    /// Whether the joints are flexible.
    pub fn is_flexible(&self) -> bool {
        self.flexible.is_some()
    }

    /// The contact frame's position, twist and contact at `x` (no allocation).
    pub fn view(&mut self, x: &PlantState) -> ContactView {
        let jac: SMatrix<f64, 6, 7> = match frame_jacobian(
            &self.rigid,
            &mut self.data,
            &x.q,
            self.frame,
            ReferenceFrame::WorldAligned,
        ) {
            Ok(j) => *j,
            Err(_) => SMatrix::zeros(),
        };
        let position = self.data.frame_placement(self.frame).translation;
        let twist: Vector6<f64> = jac * x.qd;
        let pose = Isometry3::translation(position.x, position.y, position.z);
        ContactView {
            position,
            twist,
            contact: self.contact(&pose, &twist),
        }
    }

    /// The state derivative for the held motor torque `tau_m` and push `push` into `out`.
    fn derivative(
        &mut self,
        x: &PlantState,
        tau_m: &V7,
        push: &Vector3<f64>,
        out: &mut PlantState,
    ) {
        let jac: SMatrix<f64, 6, 7> = match frame_jacobian(
            &self.rigid,
            &mut self.data,
            &x.q,
            self.frame,
            ReferenceFrame::WorldAligned,
        ) {
            Ok(j) => *j,
            Err(_) => SMatrix::from_element(f64::NAN),
        };
        let position = self.data.frame_placement(self.frame).translation;
        let twist: Vector6<f64> = jac * x.qd;
        let pose = Isometry3::translation(position.x, position.y, position.z);
        let contact = self.contact(&pose, &twist);
        let mut wrench = contact.wrench;
        wrench[0] += push.x;
        wrench[1] += push.y;
        wrench[2] += push.z;
        let tau_ext: V7 = jac.transpose() * wrench;
        let w: Matrix6x1<f64> = Vector6::new(push.x, push.y, push.z, 0.0, 0.0, 0.0);
        out.push_work = w.dot(&twist);
        out.environment_dissipation = contact.dissipation;
        out.q = x.qd;
        if self.flexible.is_some() {
            let rel = x.theta_d - x.qd;
            let tau_j: V7 =
                self.stiffness.component_mul(&(x.theta - x.q)) + self.damping.component_mul(&rel);
            out.joint_dissipation = rel.dot(&self.damping.component_mul(&rel));
            out.qd = match aba(&self.rigid, &mut self.data, &x.q, &x.qd, &(tau_j + tau_ext)) {
                Ok(a) => *a,
                Err(_) => V7::from_element(f64::NAN),
            };
            out.theta = x.theta_d;
            out.theta_d = (tau_m - tau_j).component_div(&self.inertia);
        } else {
            out.joint_dissipation = 0.0;
            out.qd = match aba(&self.rigid, &mut self.data, &x.q, &x.qd, &(tau_m + tau_ext)) {
                Ok(a) => *a,
                Err(_) => V7::from_element(f64::NAN),
            };
            out.theta = x.qd;
            out.theta_d = out.qd;
        }
    }

    /// One classical RK4 step of length `h` with `tau_m` and `push` held.
    pub fn step(&mut self, x: &mut PlantState, tau_m: &V7, push: &Vector3<f64>, h: f64) {
        let mut k = self.k;
        let mut tmp = self.tmp;
        self.derivative(x, tau_m, push, &mut k[0]);
        tmp.axpy_from(x, 0.5 * h, &k[0]);
        self.derivative(&tmp, tau_m, push, &mut k[1]);
        tmp.axpy_from(x, 0.5 * h, &k[1]);
        self.derivative(&tmp, tau_m, push, &mut k[2]);
        tmp.axpy_from(x, h, &k[2]);
        self.derivative(&tmp, tau_m, push, &mut k[3]);
        x.add_scaled(h / 6.0, &k[0]);
        x.add_scaled(h / 3.0, &k[1]);
        x.add_scaled(h / 3.0, &k[2]);
        x.add_scaled(h / 6.0, &k[3]);
        self.k = k;
        self.tmp = tmp;
    }

    /// The storages of the plant's blocks at `x` (environment storage from `view`).
    pub fn energy(&mut self, x: &PlantState, environment_storage: f64) -> PlantEnergy {
        let link_kinetic =
            kinetic_energy(&self.rigid, &mut self.data, &x.q, &x.qd).unwrap_or(f64::NAN);
        let gravity = potential_energy(&self.rigid, &mut self.data, &x.q).unwrap_or(f64::NAN);
        let (joint_spring, motor_kinetic) = match &self.flexible {
            Some(f) => (
                f.spring_energy(&x.q, &x.theta),
                f.motor_kinetic_energy(&x.theta_d),
            ),
            None => (0.0, 0.0),
        };
        PlantEnergy {
            link_kinetic,
            gravity,
            joint_spring,
            motor_kinetic,
            environment: environment_storage,
        }
    }
}
