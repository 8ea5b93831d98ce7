//! The `imex` plant (what is left of the hand-written plant; the runner's RK4 path is the
//! diagram of [`super::diagram`]). Until the Strang splitting below becomes an integrator of
//! `phorce-core` that a diagram's blocks can declare their stiff part to, the runner takes
//! `simulation.integrator = "imex"` through [`ImexPlant`], everything else through
//! [`super::diagram::PlantDiagram`].
//!
//! The closed-loop plant: the LWR-III as a flexible-joint robot (eqs. (2)-(4), with joint
//! damping) or a rigid robot (eq. (1)), in contact with an [`Environment`], integrated by classical
//! RK4 at a fixed physics step ([`Plant::step`]) or, with `simulation.integrator = "imex"`, by a
//! Strang splitting whose stiff joint springs and dampers are implicit ([`Plant::step_imex`]),
//! with its energy books.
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
//! work `τ_mᵀΔθ` is exact under zero-order hold). Under `imex` the joint dissipation is booked
//! by the implicit substeps exactly and the residual is the splitting error.
//!
//! # Allocation
//! None per step (`Const<7>` stack storage).

use nalgebra::{Isometry3, Matrix6x1, SMatrix, Vector3, Vector6};
use phorce_dynamics::algorithms::{
    ReferenceFrame, aba, crba_from_placements, frame_jacobian, kinetic_energy,
    nonlinear_effects_from_placements, potential_energy,
};
use phorce_dynamics::{
    FlexibleJointModel, FrameId, RobotData, RobotModel, cholesky_in_place, cholesky_solve_in_place,
};

use phorce_dynamics::environment::{Contact, Environment};

pub use crate::scenario::schema::Integrator;

pub use super::diagram::{ContactView, Dof, PlantEnergy, V7};
/// A joint-space matrix.
type M7 = SMatrix<f64, 7, 7>;

/// `γ = 1 − 1/√2` of the two-stage L-stable SDIRK (Alexander 1977).
const SDIRK_GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// The plant's state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// Link positions `q` \[rad\].
    pub q: V7,
    /// Link velocities [rad/s].
    pub qd: V7,
    /// Motor positions `θ` \[rad\] (`= q` for a rigid robot).
    pub theta: V7,
    /// Motor velocities [rad/s].
    pub theta_d: V7,
    /// Energy dissipated by the joint dampers \[J\].
    pub joint_dissipation: f64,
    /// Energy dissipated by the environment \[J\].
    pub environment_dissipation: f64,
    /// Work done on the robot by the scheduled pushes \[J\].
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

impl From<super::diagram::JointState> for PlantState {
    /// The plant state at the joint state `j`, with nothing booked yet.
    fn from(j: super::diagram::JointState) -> Self {
        Self {
            q: j.q,
            qd: j.qd,
            theta: j.theta,
            theta_d: j.theta_d,
            ..Self::default()
        }
    }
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

    /// One step of length `h` of `integrator` with `tau_m` and `push` held: [`Self::step`]
    /// (`rk4`) or [`Self::step_imex`] (`imex`).
    pub fn advance(
        &mut self,
        integrator: Integrator,
        x: &mut PlantState,
        tau_m: &V7,
        push: &Vector3<f64>,
        h: f64,
    ) {
        match integrator {
            Integrator::Rk4 => self.step(x, tau_m, push, h),
            Integrator::Imex => self.step_imex(x, tau_m, push, h),
        }
    }

    /// One Strang-splitting step `A(h/2) B(h) A(h/2)` of length `h` with `tau_m` and `push`
    /// held (the rigid robot has no stiff part: one RK4 step).
    ///
    /// # Math
    /// `A` (`joint_substep`) is the joint subsystem, linear and stiff, solved by the
    /// L-stable SDIRK2; `B` (`kick`) is the rest, an RK4 kick of the velocities at
    /// frozen positions. For any torque `τ̃` held over the step the vector field is split
    /// exactly, `f = f_A + f_B`:
    ///
    /// ```text
    /// A:  q̇ = v,  θ̇ = w,  M(q_a) v̇ = τ_J − τ̃,  B ẇ = τ̃ − τ_J,      τ_J = K(θ−q) + D(w−v)
    /// B:  q̇ = 0,  θ̇ = 0,  M(q) v̇ = τ̃ + J(q)ᵀF − c(q, v) − g(q),   B ẇ = τ_m − τ̃
    /// ```
    ///
    /// with `M(q_a)` frozen at the start of each `A` substep (`A` conserves the momentum
    /// `Mv + Bw`; the freeze perturbs `A` by `O(h|q̇|)` relative to `σ = τ_J − τ̃`, which is
    /// small near the slow manifold `τ_J ≈ τ̃`). `τ̃ = τ_m − B a`, with `a = (M + B)⁻¹(τ_m + JᵀF − c − g)` the acceleration
    /// of links and motors moving together at the step's start: `B` then accelerates links and
    /// motors alike instead of kicking the light links against the stiff joints, and a static
    /// equilibrium `τ_J = τ_m = g − JᵀF` is a fixed point of each half and of the step. Strang
    /// splitting is second order (Strang 1968; Hairer, Lubich & Wanner, *Geometric Numerical
    /// Integration*, sec. II.5); `A` by SDIRK2 and `B` by RK4 are at least second order.
    ///
    /// Books: `A`'s joint dissipation is booked as the drop of its storage
    /// `½vᵀM(q_a)v + ½wᵀBw + ½eᵀKe` less the work `τ̃ᵀΔe` of the held torque, exact to
    /// round-off; `B` integrates the environment's dissipation and the pushes' work with its
    /// RK4 stages. What is left in the plant's residual is the splitting error (gravity,
    /// contact and `τ̃` do work in `B` at frozen positions, the positions move in `A`):
    /// bounded in smooth motion, and set by contact onsets inside a step, which are not
    /// located (paper-sim-a at 1 ms: 2.1e-4 J of 132 J, nearly all at the impact).
    pub fn step_imex(&mut self, x: &mut PlantState, tau_m: &V7, push: &Vector3<f64>, h: f64) {
        if self.flexible.is_none() {
            self.step(x, tau_m, push, h);
            return;
        }
        // One placement pass per configuration: the Jacobian's, shared by M(q) and the
        // nonlinear effects (bit-identical to computing each from q).
        let Some(jac) = self.jacobian(x) else {
            return poison(x);
        };
        let m = *crba_from_placements(&self.rigid, &mut self.data);
        // The common acceleration of links and motors at the step's start, and τ̃.
        let (tau_ext, _, _) = self.external(&jac, &x.qd, push);
        let nle = match nonlinear_effects_from_placements(&self.rigid, &mut self.data, &x.qd) {
            Ok(n) => *n,
            Err(_) => return poison(x),
        };
        let mut mb = m;
        for i in 0..7 {
            mb[(i, i)] += self.inertia[i];
        }
        let mut common = tau_m + tau_ext - nle;
        if cholesky_in_place(&mut mb).is_err() {
            return poison(x);
        }
        cholesky_solve_in_place(&mb, &mut common);
        let tilde = tau_m - self.inertia.component_mul(&common);
        self.joint_substep(x, &m, &tilde, 0.5 * h);
        let Some(jac) = self.jacobian(x) else {
            return poison(x);
        };
        let m = *crba_from_placements(&self.rigid, &mut self.data);
        self.kick(x, &m, &jac, tau_m, &tilde, push, h);
        self.joint_substep(x, &m, &tilde, 0.5 * h);
    }

    /// The contact frame's world-aligned Jacobian and its position (as a pose) at `x`.
    fn jacobian(&mut self, x: &PlantState) -> Option<(SMatrix<f64, 6, 7>, Isometry3<f64>)> {
        let jac = *frame_jacobian(
            &self.rigid,
            &mut self.data,
            &x.q,
            self.frame,
            ReferenceFrame::WorldAligned,
        )
        .ok()?;
        let p = self.data.frame_placement(self.frame).translation;
        Some((jac, Isometry3::translation(p.x, p.y, p.z)))
    }

    /// `J(q)ᵀF` of the environment and the push at the frame's `pose` with link velocities
    /// `v`, the environment's dissipation and the push's power.
    fn external(
        &self,
        (jac, pose): &(SMatrix<f64, 6, 7>, Isometry3<f64>),
        v: &V7,
        push: &Vector3<f64>,
    ) -> (V7, f64, f64) {
        let twist: Vector6<f64> = jac * v;
        let contact = self.contact(pose, &twist);
        let mut wrench = contact.wrench;
        wrench[0] += push.x;
        wrench[1] += push.y;
        wrench[2] += push.z;
        let power = push.dot(&twist.fixed_rows::<3>(0));
        (jac.transpose() * wrench, contact.dissipation, power)
    }

    /// Subsystem `A` over `dt` with the mass matrix `m` and the held torque `tilde`, by the
    /// two-stage L-stable SDIRK of order 2 (Alexander 1977; Hairer & Wanner, *Solving ODEs
    /// II*, sec. IV.6), `γ = 1 − 1/√2`, stiffly accurate.
    ///
    /// # Math
    /// A stage `Y = Z + hγ f_A(Y)` is linear: with `e = θ − q`, `σ = τ_J(Y) − τ̃`,
    /// `S = hγK + D` (diagonal, positive) and `G = B⁻¹ + M⁻¹`,
    ///
    /// ```text
    /// (S⁻¹ + hγ G) σ = S⁻¹(K e_Z − τ̃) + ė_Z,
    /// v = v_Z + hγ M⁻¹σ,  w = w_Z − hγ B⁻¹σ,  q = q_Z + hγ v,  θ = θ_Z + hγ w
    /// ```
    ///
    /// (solved by the Woodbury identity with one Cholesky factorisation of the symmetric
    /// positive definite `M/(hγ) + (S⁻¹ + hγB⁻¹)⁻¹` per substep, no `M⁻¹`).
    /// Stage 2 starts from `Z₂ = x + (1−γ)/γ (Y₁ − x)` and `x ← Y₂`.
    ///
    /// `A` is linear with a constant forcing and dissipative in the storage
    /// `½vᵀMv + ½wᵀBw + ½(e−e*)ᵀK(e−e*)`, `Ke* = τ̃`; an A-stable method is a contraction in
    /// that norm (von Neumann's theorem, Hairer & Wanner II, sec. IV.11), so the booked
    /// dissipation is not negative.
    fn joint_substep(&mut self, x: &mut PlantState, m: &M7, tilde: &V7, dt: f64) {
        let hg = SDIRK_GAMMA * dt;
        let (k, b) = (self.stiffness, self.inertia);
        let s = k * hg + self.damping;
        // (Δ + hγM⁻¹)σ = r with Δ = S⁻¹ + hγB⁻¹ diagonal, by Woodbury without M⁻¹:
        // σ = Δ⁻¹(r − P⁻¹Δ⁻¹r), P = M/(hγ) + Δ⁻¹ (symmetric positive definite), and then
        // hγM⁻¹σ = r − Δσ.
        let delta = s.map(|v| 1.0 / v) + b.map(|v| hg / v);
        let delta_inv = delta.map(|v| 1.0 / v);
        let mut p = m / hg;
        for i in 0..7 {
            p[(i, i)] += delta_inv[i];
        }
        // p becomes its Cholesky factor.
        if cholesky_in_place(&mut p).is_err() {
            return poison(x);
        }
        let storage = |x: &PlantState| {
            let e = x.theta - x.q;
            0.5 * (x.qd.dot(&(m * x.qd))
                + x.theta_d.dot(&b.component_mul(&x.theta_d))
                + e.dot(&k.component_mul(&e)))
        };
        let stage = |z: &PlantState, y: &mut PlantState| {
            let r =
                (k.component_mul(&(z.theta - z.q)) - tilde).component_div(&s) + z.theta_d - z.qd;
            let dr = delta_inv.component_mul(&r);
            let mut pdr = dr;
            cholesky_solve_in_place(&p, &mut pdr);
            let sigma = delta_inv.component_mul(&(r - pdr));
            y.qd = z.qd + r - delta.component_mul(&sigma);
            y.theta_d = z.theta_d - sigma.component_div(&b) * hg;
            y.q = z.q + y.qd * hg;
            y.theta = z.theta + y.theta_d * hg;
        };
        let before = storage(x);
        let e0 = x.theta - x.q;
        let mut y = *x;
        stage(x, &mut y);
        let c = (1.0 - SDIRK_GAMMA) / SDIRK_GAMMA;
        let mut z = *x;
        z.q += (y.q - x.q) * c;
        z.qd += (y.qd - x.qd) * c;
        z.theta += (y.theta - x.theta) * c;
        z.theta_d += (y.theta_d - x.theta_d) * c;
        stage(&z, x);
        let after = storage(x);
        x.joint_dissipation += tilde.dot(&(x.theta - x.q - e0)) - (after - before);
    }

    /// Subsystem `B` over `h` at frozen positions with `m = M(q)` and the contact Jacobian
    /// `jac` at `q` (whose placement pass is still in the data): the link velocities by RK4
    /// (each stage `M⁻¹(τ̃ + JᵀF − c − g)` by the nonlinear effects from those placements and
    /// one Cholesky factorisation), the motor velocities by the constant `B⁻¹(τ_m − τ̃)`
    /// (exact), the environment's dissipation and the pushes' work with the same stages.
    #[allow(clippy::too_many_arguments)]
    fn kick(
        &mut self,
        x: &mut PlantState,
        m: &M7,
        jac: &(SMatrix<f64, 6, 7>, Isometry3<f64>),
        tau_m: &V7,
        tilde: &V7,
        push: &Vector3<f64>,
        h: f64,
    ) {
        let mut chol = *m;
        if cholesky_in_place(&mut chol).is_err() {
            return poison(x);
        }
        let rate = |plant: &mut Self, v: &V7| -> (V7, f64, f64) {
            let (tau_ext, dissipation, power) = plant.external(jac, v, push);
            let a = match nonlinear_effects_from_placements(&plant.rigid, &mut plant.data, v) {
                Ok(n) => {
                    let mut a = tilde + tau_ext - n;
                    cholesky_solve_in_place(&chol, &mut a);
                    a
                }
                Err(_) => V7::from_element(f64::NAN),
            };
            (a, dissipation, power)
        };
        let v0 = x.qd;
        let (a1, d1, p1) = rate(self, &v0);
        let (a2, d2, p2) = rate(self, &(v0 + a1 * (0.5 * h)));
        let (a3, d3, p3) = rate(self, &(v0 + a2 * (0.5 * h)));
        let (a4, d4, p4) = rate(self, &(v0 + a3 * h));
        x.qd = v0 + (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0);
        x.theta_d += (tau_m - tilde).component_div(&self.inertia) * h;
        x.environment_dissipation += h / 6.0 * (d1 + 2.0 * (d2 + d3) + d4);
        x.push_work += h / 6.0 * (p1 + 2.0 * (p2 + p3) + p4);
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

/// [`Plant`] with its state, behind the interface of [`super::diagram::PlantDiagram`], for the
/// runner's `imex` path.
pub struct ImexPlant {
    plant: Plant,
    x: PlantState,
}

impl ImexPlant {
    /// The `imex` plant of `rigid` (flexible joints if given) at `frame` from `x0`.
    pub fn new(
        rigid: RobotModel<Dof>,
        flexible: Option<&FlexibleJointModel<Dof>>,
        frame: FrameId,
        environment: Box<dyn Environment>,
        x0: &super::diagram::JointState,
    ) -> Self {
        Self {
            plant: Plant::new(rigid, flexible.cloned(), frame, environment),
            x: PlantState::from(*x0),
        }
    }
}

impl super::diagram::RunPlant for ImexPlant {
    fn joints_into(&self, out: &mut super::diagram::JointState) {
        *out = super::diagram::JointState {
            q: self.x.q,
            qd: self.x.qd,
            theta: self.x.theta,
            theta_d: self.x.theta_d,
        };
    }
    fn set_environment_active(&mut self, active: bool) {
        self.plant.set_environment_active(active, &mut self.x);
    }
    fn view(&mut self) -> ContactView {
        self.plant.view(&self.x)
    }
    fn step(&mut self, tau_m: &V7, push: &Vector3<f64>, h: f64) -> bool {
        self.plant.step_imex(&mut self.x, tau_m, push, h);
        self.x.is_finite()
    }
    fn energy(&mut self) -> PlantEnergy {
        let storage = self.plant.view(&self.x).contact.storage;
        self.plant.energy(&self.x, storage)
    }
    fn joint_dissipation(&self) -> f64 {
        self.x.joint_dissipation
    }
    fn environment_dissipation(&self) -> f64 {
        self.x.environment_dissipation
    }
    fn push_work(&self) -> f64 {
        self.x.push_work
    }
}

/// Marks a state whose step failed (non-finite model data): the runner stops it as diverged.
fn poison(x: &mut PlantState) {
    x.q = V7::from_element(f64::NAN);
    x.qd = x.q;
    x.theta = x.q;
    x.theta_d = x.q;
}

#[cfg(test)]
mod tests {
    use super::*;
    use phorce_dynamics::environment::FreeSpace;

    fn plant() -> (Plant, PlantState) {
        let (rigid, flexible) = super::super::setup::lwr3().unwrap();
        let frame = rigid.frame_id("lwr3_ee").unwrap();
        let q = V7::from_column_slice(&[0.1, 0.4, -0.2, -1.4, 0.3, 1.2, -0.5]);
        let x = PlantState {
            q,
            qd: V7::from_column_slice(&[0.2, -0.1, 0.3, 0.1, -0.4, 0.5, 0.6]),
            theta: q + V7::from_column_slice(&[1e-3, -2e-3, 5e-4, 1e-3, -1e-3, 2e-3, 3e-3]),
            theta_d: V7::from_column_slice(&[-0.1, 0.2, 0.1, -0.3, 0.2, 0.1, -0.6]),
            ..PlantState::default()
        };
        let p = Plant::new(rigid, Some(flexible), frame, Box::new(FreeSpace));
        (p, x)
    }

    /// The joint substep conserves `M(q_a)v + Bw`, dissipates (von Neumann), and, being
    /// L-stable and stiffly accurate (`R(z) = O(1/z)`), lands on the subsystem's equilibrium
    /// `Ke = τ̃`, `ė = 0` for a step far beyond its time constants.
    #[test]
    fn the_joint_substep_conserves_momentum_dissipates_and_is_l_stable() {
        let (mut p, x0) = plant();
        let m = *phorce_dynamics::algorithms::crba(&p.rigid, &mut p.data, &x0.q).unwrap();
        let tilde = V7::from_column_slice(&[3.0, -20.0, 1.0, 8.0, -0.5, 0.7, 0.05]);
        let b = p.inertia;
        let momentum = |x: &PlantState| m * x.qd + b.component_mul(&x.theta_d);
        let mut deviations = Vec::new();
        for dt in [5e-4, 1e-3, 1e3, 1e5] {
            let mut x = x0;
            p.joint_substep(&mut x, &m, &tilde, dt);
            let dp = (momentum(&x) - momentum(&x0)).amax();
            assert!(dp < 1e-12 * momentum(&x0).amax().max(1.0), "Δp = {dp}");
            assert!(x.joint_dissipation >= 0.0, "{}", x.joint_dissipation);
            let e = x.theta - x.q;
            let de = (p.stiffness.component_mul(&e) - tilde).amax();
            deviations.push((de, (x.theta_d - x.qd).amax()));
        }
        // R(z) = O(1/z): a hundred times the step, a hundredth of the distance left.
        let ((e3, v3), (e5, v5)) = (deviations[2], deviations[3]);
        assert!(e5 < 2e-2 * e3 && v5 < 2e-2 * v3 && e5 < 1e-5 && v5 < 1e-6);
    }
}
