//! The plant of a run as a diagram of phorce blocks: the robot (rigid, eq. (1), or flexible,
//! eqs. (2)-(4) with joint damping) from `phorce_dynamics::blocks`, the environment through
//! the frame Jacobian `J(q)`, and the scheduled pushes as an effort source through a second
//! `J(q)`, assembled with [`DiagramBuilder`] and integrated through [`Simulation`] by one of
//! core's integrators ([`PlantIntegrator`]: [`Rk4`] or the IMEX splitting [`Imex`], chosen by
//! `simulation.integrator`), whose energy ledger keeps the plant's books. One plant: the
//! same diagram runs under either integrator.
//!
//! # Math
//! The diagram (block names are the ledger's row names):
//!
//! ```text
//! flexible:  tau_m ── motor.drive    motor.spring ─fb─ spring.motor    spring.link ─fb─ link.joint
//! rigid:     tau_m ── link.joint
//! both:      environment.contact ──J(q)── link.external      push.out ──J(q)── link.external-2
//! ```
//!
//! Links `M(q)q̈ + C q̇ + g = Σ τ` (articulated-body algorithm, [`RigidBodyBlock`]), joint
//! springs `τ_J = K(θ − q) + D(θ̇ − q̇)` ([`JointSpringBlock`](phorce_dynamics::blocks::JointSpringBlock)),
//! rotors `Bθ̈ = τ_m − τ_J` ([`MotorBlock`]); the
//! environment block integrates the contact frame's pose from its twist `J(q)q̇` and returns
//! its wrench, `τ_ext = J(q)ᵀF` ([`wire_environment`]). The motor torque is the simulation's
//! external input, held over each physics step (zero-order hold); the push is held over each
//! physics step as well.
//!
//! Books (per block, from the ledger): storages `½q̇ᵀMq̇ + V_g` (link), `½φᵀKφ` (spring),
//! `½θ̇ᵀBθ̇` (motor), `S_env` (environment); dissipated `∫φ̇ᵀDφ̇` (spring), `∫d_env`
//! (environment); the push's work `−∫d_push` (a source's "dissipation" is minus the power it
//! delivers). Booked by RK4 at its stages, so the plant's residual
//! `ΔH − (W_motor + W_push − E_joint − E_env)` is RK4's error; under `imex` the joint
//! dissipation is booked exactly by the implicit substeps (links with `M(q₀)` frozen, joint
//! springs and dampers, rotors: the blocks' declared linear parts) and the residual is the
//! splitting error (see [`Imex`]).
//!
//! # Allocation
//! Building allocates; [`PlantDiagram::step`] and the reads allocate nothing.

use core::num::NonZeroUsize;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use nalgebra::{
    Const, DefaultAllocator, Dim, Isometry3, OMatrix, OVector, SVector, U1, U6, Vector3, Vector6,
};
use phorce_core::CoreError;
use phorce_core::block::Workspace;
use phorce_core::diagram::{Diagram, DiagramBuilder, Handle};
use phorce_core::integrators::{Imex, Integrator as CoreIntegrator, Rk4};
use phorce_core::ledger::LedgerRow;
use phorce_core::port::{Cartesian, PortDef};
use phorce_core::primitives::EffortSource;
use phorce_core::simulation::Simulation;
use phorce_dynamics::blocks::{
    MotorBlock, RigidBodyBlock, add_flexible_joint_robot_with_externals, frame_jacobian_in,
    frame_jacobian_modulation, frame_pose, link_energies_in, wire_environment,
};
use phorce_dynamics::environment::{Contact, Environment, EnvironmentBlock};
use phorce_dynamics::{FlexibleJointModel, FrameId, JointAllocator, RobotData, RobotModel};

use super::RunError;
use super::record::block;

pub use crate::scenario::schema::Integrator;

/// The robot's dimension (the LWR-III has seven joints).
pub type Dof = Const<7>;
/// A joint-space vector.
pub type V7 = SVector<f64, 7>;

/// The robot's joint state: links `(q, q̇)` and motors `(θ, θ̇)` (`θ = q` for a rigid robot),
/// for any number of joints (`Const<N>` or `Dyn`).
#[derive(Clone, Debug, PartialEq)]
pub struct JointState<D: Dim = Dof>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// Link positions `q` \[rad\].
    pub q: OVector<f64, D>,
    /// Link velocities [rad/s].
    pub qd: OVector<f64, D>,
    /// Motor positions `θ` \[rad\] (`= q` for a rigid robot).
    pub theta: OVector<f64, D>,
    /// Motor velocities [rad/s] (`= q̇` for a rigid robot).
    pub theta_d: OVector<f64, D>,
}

impl Copy for JointState<Dof> {}

impl Default for JointState<Dof> {
    fn default() -> Self {
        Self::zeros(Const::<7>)
    }
}

impl<D: Dim> JointState<D>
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

/// The energies of the plant's blocks at one instant \[J\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantEnergy {
    /// Link kinetic energy `½q̇ᵀ(M + B)q̇` (`B` the rigid joints' armature, if any).
    pub link_kinetic: f64,
    /// Gravity potential `V_g(q)`.
    pub gravity: f64,
    /// Joint springs `½φᵀKφ` (the `spring` block's storage).
    pub joint_spring: f64,
    /// Motor kinetic energy `½θ̇ᵀBθ̇` (the `motor` block's storage).
    pub motor_kinetic: f64,
    /// Environment storage (the `environment` block's).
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
    /// Position of the contact frame `f(q)` \[m\].
    pub position: Vector3<f64>,
    /// Its twist `J(q)q̇` (world-aligned) [m/s, rad/s].
    pub twist: Vector6<f64>,
    /// The environment's contact at the environment block's pose (push not included).
    pub contact: Contact,
}

/// An environment that can be taken away and put back (the `contact-loss` fault), shared
/// between the diagram's environment block and the runner.
#[derive(Debug)]
struct Switchable {
    inner: Box<dyn Environment>,
    active: Arc<AtomicBool>,
}

impl Environment for Switchable {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        if self.active.load(Ordering::Relaxed) {
            self.inner.contact(pose, twist)
        } else {
            Contact::NONE
        }
    }

    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        if self.active.load(Ordering::Relaxed) {
            self.inner.surface_normal(pose)
        } else {
            None
        }
    }
}

/// The push force held over a physics step, written by the runner, read by the push source.
#[derive(Debug, Default)]
struct PushCell([AtomicU64; 3]);

impl PushCell {
    fn set(&self, f: &Vector3<f64>) {
        for (c, v) in self.0.iter().zip(f.iter()) {
            c.store(v.to_bits(), Ordering::Relaxed);
        }
    }

    fn get(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| f64::from_bits(self.0[i].load(Ordering::Relaxed)))
    }

    fn write(&self, y: &mut [f64]) {
        for (yi, c) in y.iter_mut().zip(&self.0) {
            *yi = f64::from_bits(c.load(Ordering::Relaxed));
        }
        y[3..].fill(0.0);
    }
}

/// The indices of the plant's blocks in the ledger.
#[derive(Clone, Copy, Debug)]
struct Rows {
    link: usize,
    spring: Option<usize>,
    motor: Option<usize>,
    environment: usize,
    push: Option<usize>,
}

/// The integrators a plant runs under, one per `simulation.integrator` ([`Integrator`]).
#[derive(Clone, Debug)]
pub enum PlantIntegrator {
    /// Classical RK4 on the whole diagram.
    Rk4(Rk4),
    /// The Strang splitting with the declared stiff linear part (joint springs and dampers,
    /// rotors, links with `M(q₀)` frozen) implicit (boxed: its buffers' handles are larger
    /// than RK4's).
    Imex(Box<Imex>),
}

impl PlantIntegrator {
    /// The core integrator for a scenario's `integrator`.
    pub fn new(integrator: Integrator) -> Self {
        match integrator {
            Integrator::Rk4 => Self::Rk4(Rk4::default()),
            Integrator::Imex => Self::Imex(Box::default()),
        }
    }
}

impl CoreIntegrator for PlantIntegrator {
    fn prepare(&mut self, system: &dyn phorce_core::block::Block) {
        match self {
            Self::Rk4(i) => i.prepare(system),
            Self::Imex(i) => i.prepare(system),
        }
    }

    fn step(
        &mut self,
        system: &dyn phorce_core::block::Block,
        t: f64,
        h: f64,
        x: &mut [f64],
        u: &[f64],
        scratch: &mut [f64],
        rows: Option<&mut [LedgerRow]>,
        ws: &mut phorce_core::block::Workspace,
    ) -> Result<(), CoreError> {
        match self {
            Self::Rk4(i) => i.step(system, t, h, x, u, scratch, rows, ws),
            Self::Imex(i) => i.step(system, t, h, x, u, scratch, rows, ws),
        }
    }

    fn name(&self) -> &'static str {
        match self {
            Self::Rk4(i) => i.name(),
            Self::Imex(i) => i.name(),
        }
    }
}

/// The plant of a run: its diagram in a [`Simulation`] with a [`PlantIntegrator`], and what
/// the runner reads from it. Generic over the number of joints (`Const<N>` or `Dyn`, one
/// code path).
pub struct PlantDiagram<D: Dim = Dof>
where
    DefaultAllocator: JointAllocator<D>,
{
    sim: Simulation<Diagram, PlantIntegrator>,
    rigid: RobotModel<D>,
    data: RobotData<D>,
    frame: FrameId,
    /// The links' block, whose workspace in the simulation's the contact view shares.
    link_block: Handle<RigidBodyBlock<D>>,
    /// The contact frame's Jacobian of the last view.
    jacobian: OMatrix<f64, U6, D>,
    flexible: bool,
    link: core::ops::Range<usize>,
    motor: Option<core::ops::Range<usize>>,
    env: core::ops::Range<usize>,
    active: Arc<AtomicBool>,
    environment: Arc<Switchable>,
    push: Option<Arc<PushCell>>,
    rows: Rows,
    /// The rigid joints' armature (its kinetic energy is the link block's too).
    armature: Option<OVector<f64, D>>,
    /// Work of external agents besides the pushes: the storage the environment gains or
    /// loses when it is put back or taken away \[J\].
    external_work: f64,
    /// The link state copied out of the diagram state (no allocation per read).
    q: OVector<f64, D>,
    qd: OVector<f64, D>,
}

fn model_err(e: impl std::fmt::Display) -> RunError {
    RunError::Model(e.to_string())
}

impl<D> PlantDiagram<D>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    /// The plant of `rigid` (with `flexible` joints if given) touching `environment` at
    /// `frame`, with a push source when `pushes`, from `x0`, integrated by RK4 with step `h`
    /// \[s\] (see [`Self::with_integrator`]).
    ///
    /// # Errors
    /// [`RunError::Model`] when the diagram or the simulation refuses (a frame that does not
    /// exist, a non-finite initial state, a state of the wrong size).
    pub fn new(
        rigid: RobotModel<D>,
        flexible: Option<&FlexibleJointModel<D>>,
        frame: FrameId,
        environment: Box<dyn Environment>,
        pushes: bool,
        x0: &JointState<D>,
        h: f64,
    ) -> Result<Self, RunError> {
        Self::with_integrator(
            rigid,
            flexible,
            frame,
            environment,
            pushes,
            x0,
            h,
            Integrator::Rk4,
        )
    }

    /// As [`Self::new`], integrated by `integrator` (the same diagram either way). Under
    /// `imex` the linear part is formed at every step (`Imex`'s default) until
    /// [`Self::set_imex_reuse`] says otherwise, as the runner does with the scenario's
    /// `simulation.imex_reuse` (10 by default).
    ///
    /// # Errors
    /// As [`Self::new`].
    #[allow(clippy::too_many_arguments)]
    pub fn with_integrator(
        rigid: RobotModel<D>,
        flexible: Option<&FlexibleJointModel<D>>,
        frame: FrameId,
        environment: Box<dyn Environment>,
        pushes: bool,
        x0: &JointState<D>,
        h: f64,
        integrator: Integrator,
    ) -> Result<Self, RunError> {
        Self::build(
            rigid,
            flexible,
            None,
            frame,
            environment,
            pushes,
            x0,
            h,
            integrator,
        )
    }

    /// The plant of a scenario's `robot` (flexible joints, or rigid joints with the drives'
    /// armature added to `M(q)`'s diagonal), as [`Self::with_integrator`].
    ///
    /// # Errors
    /// As [`Self::new`], and for an armature the rigid-body block refuses.
    #[allow(clippy::too_many_arguments)]
    pub fn of_robot(
        robot: &super::setup::Robot<D>,
        frame: FrameId,
        environment: Box<dyn Environment>,
        pushes: bool,
        x0: &JointState<D>,
        h: f64,
        integrator: Integrator,
    ) -> Result<Self, RunError> {
        Self::build(
            robot.rigid.clone(),
            robot.flexible_joints(),
            robot.rigid_armature(),
            frame,
            environment,
            pushes,
            x0,
            h,
            integrator,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        rigid: RobotModel<D>,
        flexible: Option<&FlexibleJointModel<D>>,
        armature: Option<&[f64]>,
        frame: FrameId,
        environment: Box<dyn Environment>,
        pushes: bool,
        x0: &JointState<D>,
        h: f64,
        integrator: Integrator,
    ) -> Result<Self, RunError> {
        let n = rigid.nv();
        if rigid.nq() != n || x0.q.len() != n {
            return Err(model_err(format!(
                "wrong size for the initial state: the robot has nq = {}, nv = {n}, q0 has {}",
                rigid.nq(),
                x0.q.len()
            )));
        }
        let active = Arc::new(AtomicBool::new(true));
        let environment = Arc::new(Switchable {
            inner: environment,
            active: Arc::clone(&active),
        });
        let externals = 1 + usize::from(pushes);
        let mut b = DiagramBuilder::new();
        let (link, motor): (Handle<RigidBodyBlock<D>>, Option<Handle<MotorBlock<D>>>) =
            match flexible {
                Some(f) => {
                    let hs = add_flexible_joint_robot_with_externals(&mut b, "", f, externals)
                        .map_err(model_err)?;
                    b.export("tau_m", hs.motor.port(MotorBlock::DRIVE));
                    (hs.link, Some(hs.motor))
                }
                None => {
                    let mut body =
                        RigidBodyBlock::new(rigid.clone()).with_external_ports(externals);
                    if let Some(a) = armature {
                        body = body.with_armature(a).map_err(model_err)?;
                    }
                    let link = b.add(block::LINK, body);
                    b.export("tau_m", link.port(RigidBodyBlock::JOINT));
                    (link, None)
                }
            };
        let env = wire_environment(
            &mut b,
            block::ENVIRONMENT,
            EnvironmentBlock::new(Arc::clone(&environment)),
            link,
            RigidBodyBlock::EXTERNAL,
            &rigid,
            frame,
        )
        .map_err(model_err)?;
        let push = pushes.then(|| Arc::new(PushCell::default()));
        if let Some(cell) = &push {
            let cell = Arc::clone(cell);
            let source = b.add(
                block::PUSH,
                EffortSource::<Cartesian, _>::new(6, move |_t, y: &mut [f64]| cell.write(y)),
            );
            let modulus = frame_jacobian_modulation(&rigid, frame, link).map_err(model_err)?;
            b.transformer(
                "push-jacobian",
                source.port(PortDef::<_, Cartesian>::new(0)),
                link.port(RigidBodyBlock::external(1)),
                modulus,
            );
        }
        let diagram = b.build().map_err(model_err)?;
        let link_range = diagram.state_range(link);
        let motor_range = motor.map(|m| diagram.state_range(m));
        let env_range = diagram.state_range(env);
        let mut x = vec![0.0; phorce_core::block::Block::state_dim(&diagram)];
        let l0 = link_range.start;
        x[l0..l0 + n].copy_from_slice(x0.q.as_slice());
        x[l0 + n..link_range.end].copy_from_slice(x0.qd.as_slice());
        if let Some(m) = &motor_range {
            // The spring's deflection φ = θ − q sits between links and motors.
            for i in 0..n {
                x[link_range.end + i] = x0.theta[i] - x0.q[i];
            }
            x[m.start..m.start + n].copy_from_slice(x0.theta.as_slice());
            x[m.start + n..m.end].copy_from_slice(x0.theta_d.as_slice());
        }
        let mut data = RobotData::new(&rigid);
        let pose = frame_pose(&rigid, &mut data, &x0.q, frame).map_err(model_err)?;
        EnvironmentBlock::<Arc<Switchable>>::state_from_pose(&pose, &mut x[env_range.clone()]);
        let names: Vec<String> = {
            let mut specs = Vec::new();
            phorce_core::block::Block::ledger_rows(&diagram, "", &mut specs);
            specs.into_iter().map(|s| s.name).collect()
        };
        let row = |n: &str| names.iter().position(|m| m == n);
        let rows = Rows {
            link: row(block::LINK).ok_or_else(|| model_err("no link row"))?,
            spring: row(block::SPRING),
            motor: row(block::MOTOR),
            environment: row(block::ENVIRONMENT).ok_or_else(|| model_err("no environment row"))?,
            push: row(block::PUSH),
        };
        let mut sim =
            Simulation::new(diagram, PlantIntegrator::new(integrator), h, &x).map_err(model_err)?;
        // The runner reads the storages at its recording instants only.
        sim.set_storage_tracking(false);
        Ok(Self {
            sim,
            data,
            frame,
            link_block: link,
            jacobian: OMatrix::<f64, U6, D>::zeros_generic(U6, rigid.dim()),
            flexible: flexible.is_some(),
            link: link_range,
            motor: motor_range,
            env: env_range,
            active,
            environment,
            push,
            rows,
            armature: armature
                .map(|a| OVector::<f64, D>::from_column_slice_generic(rigid.dim(), U1, a)),
            external_work: 0.0,
            q: x0.q.clone(),
            qd: x0.qd.clone(),
            rigid,
        })
    }

    /// Under `imex`, forms the stiff linear part every `steps` plant steps and reuses it in
    /// between ([`Imex::with_reuse`]); under RK4 nothing changes.
    pub fn set_imex_reuse(&mut self, steps: NonZeroUsize) {
        if let PlantIntegrator::Imex(imex) = self.sim.integrator_mut() {
            imex.set_reuse(steps);
        }
    }

    /// Under `imex`, integrates the kick by `kick` ([`Imex::set_kick`]); under RK4 nothing
    /// changes.
    pub fn set_imex_kick(&mut self, kick: phorce_core::integrators::Kick) {
        if let PlantIntegrator::Imex(imex) = self.sim.integrator_mut() {
            imex.set_kick(kick);
        }
    }

    /// Whether the joints are flexible.
    pub fn is_flexible(&self) -> bool {
        self.flexible
    }

    /// The physics step \[s\].
    pub fn step_size(&self) -> f64 {
        self.sim.step_size()
    }

    /// The simulation (its diagram, state and ledger).
    pub fn simulation(&self) -> &Simulation<Diagram, PlantIntegrator> {
        &self.sim
    }

    /// Writes the joint state now into `out` (no allocation).
    ///
    /// # Panics
    /// When `out` has another number of joints than the robot.
    pub fn joints_into(&self, out: &mut JointState<D>) {
        let x = self.sim.state();
        let n = self.q.len();
        let l = &self.link;
        out.q
            .as_mut_slice()
            .copy_from_slice(&x[l.start..l.start + n]);
        out.qd
            .as_mut_slice()
            .copy_from_slice(&x[l.start + n..l.end]);
        match &self.motor {
            Some(m) => {
                out.theta
                    .as_mut_slice()
                    .copy_from_slice(&x[m.start..m.start + n]);
                out.theta_d
                    .as_mut_slice()
                    .copy_from_slice(&x[m.start + n..m.end]);
            }
            None => {
                out.theta.copy_from(&out.q);
                out.theta_d.copy_from(&out.qd);
            }
        }
    }

    /// Puts the plant at the joint state `x` (spring deflection `θ − q`, the environment's
    /// pose at `f(q)`), without allocating. The ledger does not book the jump (as
    /// [`Simulation::state_mut`]).
    ///
    /// # Panics
    /// When `x` has another number of joints than the robot.
    pub fn set_joints(&mut self, x: &JointState<D>) {
        let n = self.q.len();
        let pose = frame_pose(&self.rigid, &mut self.data, &x.q, self.frame)
            .unwrap_or_else(|_| Isometry3::identity());
        let (l, m, e) = (self.link.clone(), self.motor.clone(), self.env.clone());
        let s = self.sim.state_mut();
        s[l.start..l.start + n].copy_from_slice(x.q.as_slice());
        s[l.start + n..l.end].copy_from_slice(x.qd.as_slice());
        if let Some(m) = m {
            for i in 0..n {
                s[l.end + i] = x.theta[i] - x.q[i];
            }
            s[m.start..m.start + n].copy_from_slice(x.theta.as_slice());
            s[m.start + n..m.end].copy_from_slice(x.theta_d.as_slice());
        }
        EnvironmentBlock::<Arc<Switchable>>::state_from_pose(&pose, &mut s[e]);
    }

    /// The joint state now (allocates for `Dyn`; see [`Self::joints_into`]).
    pub fn joints(&self) -> JointState<D> {
        let mut out = JointState::zeros(self.q.shape_generic().0);
        self.joints_into(&mut out);
        out
    }

    /// Removes the environment (`active = false`: the surface is taken away) or puts it back.
    ///
    /// The environment's storage jumps when it appears or disappears under a penetrating end
    /// effector; that jump is work done by whoever moves the surface, so it is booked with
    /// the pushes' work ([`Self::push_work`]) and the plant's books still close.
    pub fn set_environment_active(&mut self, active: bool) {
        if active == self.active.load(Ordering::Relaxed) {
            return;
        }
        let before = self.environment_storage();
        self.active.store(active, Ordering::Relaxed);
        self.external_work += self.environment_storage() - before;
        self.field_changed();
    }

    /// Under `imex`, drops the field carried from the last step ([`Imex::field_changed`]):
    /// the environment or a push changed between steps.
    fn field_changed(&mut self) {
        if let PlantIntegrator::Imex(imex) = self.sim.integrator_mut() {
            imex.field_changed();
        }
    }

    fn environment_pose(&self) -> Isometry3<f64> {
        EnvironmentBlock::<Arc<Switchable>>::pose_from_state(&self.sim.state()[self.env.clone()])
    }

    fn environment_storage(&self) -> f64 {
        self.environment
            .contact(&self.environment_pose(), &Vector6::zeros())
            .storage
    }

    /// Copies the link state out of the diagram state into the workspace.
    fn load_links(&mut self) {
        let x = self.sim.state();
        let n = self.q.len();
        let l = &self.link;
        self.q
            .as_mut_slice()
            .copy_from_slice(&x[l.start..l.start + n]);
        self.qd
            .as_mut_slice()
            .copy_from_slice(&x[l.start + n..l.end]);
    }

    /// The contact frame's position and twist at the link state, and the environment's
    /// contact at its block's pose (no allocation). The frame's kinematics are computed in the
    /// links' workspace of the simulation ([`frame_jacobian_in`]), so what the next step
    /// evaluates at this state reuses them (RK4's first stage; `imex`'s formation of its
    /// linear part, and its `f(x₀)` when it does not carry it).
    pub fn view(&mut self) -> ContactView {
        self.load_links();
        let mut none = Workspace::none();
        let wp = links_workspace(&mut self.sim, self.link_block, &mut none);
        let (position, twist) = match frame_jacobian_in(
            &self.rigid,
            self.q.as_slice(),
            self.frame,
            wp,
            &mut self.jacobian,
        ) {
            Ok(x) => (x.translation, &self.jacobian * &self.qd),
            Err(_) => (Vector3::zeros(), Vector6::zeros()),
        };
        let contact = self.environment.contact(&self.environment_pose(), &twist);
        ContactView {
            position,
            twist,
            contact,
        }
    }

    /// One physics step with the motor torque `tau_m` and the push `push` held.
    ///
    /// # Errors
    /// [`CoreError::NonFiniteState`] when the state became non-finite (the state is left as it
    /// was before the step).
    pub fn step(&mut self, tau_m: &OVector<f64, D>, push: &Vector3<f64>) -> Result<(), CoreError> {
        if let Some(cell) = &self.push
            && cell.get() != *push
        {
            cell.set(push);
            self.field_changed();
        }
        self.sim.set_input(tau_m.as_slice())?;
        self.sim.step()
    }

    /// The storages of the plant's blocks now: the link's split into kinetic and gravity
    /// energy, the others the ledger's.
    pub fn energy(&mut self) -> PlantEnergy {
        self.sim.refresh_storages();
        self.load_links();
        // In the links' workspace, at the configuration the storages just saw.
        let mut none = Workspace::none();
        let wp = links_workspace(&mut self.sim, self.link_block, &mut none);
        let (mut link_kinetic, gravity) =
            link_energies_in(&self.rigid, self.q.as_slice(), self.qd.as_slice(), wp)
                .unwrap_or((f64::NAN, f64::NAN));
        if let Some(a) = &self.armature {
            // The rotors' ½q̇ᵀBq̇, which the link block stores with the links'.
            let rotors: f64 = a.iter().zip(self.qd.iter()).map(|(a, v)| a * v * v).sum();
            link_kinetic += 0.5 * rotors;
        }
        let rows = self.sim.ledger().rows();
        let storage = |r: Option<usize>| r.map_or(0.0, |i| rows[i].storage);
        PlantEnergy {
            link_kinetic,
            gravity,
            joint_spring: storage(self.rows.spring),
            motor_kinetic: storage(self.rows.motor),
            environment: rows[self.rows.environment].storage,
        }
    }

    /// Energy dissipated by the joint dampers so far (the `spring` block's ledger) \[J\].
    pub fn joint_dissipation(&self) -> f64 {
        self.rows
            .spring
            .map_or(0.0, |i| self.sim.ledger().rows()[i].dissipated)
    }

    /// Energy dissipated by the environment so far (its ledger row) \[J\].
    pub fn environment_dissipation(&self) -> f64 {
        self.sim.ledger().rows()[self.rows.environment].dissipated
    }

    /// Work done on the robot by external agents so far: the pushes (minus the push source's
    /// booked "dissipation") and the environment's storage jumps when it is taken away or put
    /// back \[J\].
    pub fn push_work(&self) -> f64 {
        let push = self
            .rows
            .push
            .map_or(0.0, |i| -self.sim.ledger().rows()[i].dissipated);
        push + self.external_work
    }

    /// The link block's ledger row index (for reports).
    pub fn link_row(&self) -> usize {
        self.rows.link
    }
}

/// The links' part of the simulation's workspace (where [`frame_jacobian_in`] and
/// [`link_energies_in`] find what the steps computed at this configuration). The simulation's
/// workspace is its diagram's, so the links' part is always there; were it not, `none` (a
/// temporary workspace) gives the same values and allocates.
fn links_workspace<'a, D: Dim + 'static>(
    sim: &'a mut Simulation<Diagram, PlantIntegrator>,
    links: Handle<RigidBodyBlock<D>>,
    none: &'a mut Workspace,
) -> &'a mut Workspace
where
    DefaultAllocator: JointAllocator<D>,
{
    let (diagram, ws) = sim.system_with_workspace();
    diagram.part_workspace(links, ws).unwrap_or(none)
}
