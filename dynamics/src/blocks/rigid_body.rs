//! The rigid robot (links) as a block with effort-in joint ports.

use crate::algorithms::{
    aba, aba_from_inertias, articulated_inertias, crba, crba_from_placements,
    kinetic_energy_from_placements, placements, potential_energy_from_placements, rnea,
};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::model::{FrameId, RobotModel};
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, U1};
use phorce_core::block::{Block, LinearPart, StateKind, Workspace};
use phorce_core::port::{Causality, Joint, PortDef, PortSpec};

/// The workspace of a robot block, which the frame-Jacobian modulation
/// ([`super::frame_jacobian_modulation`]) shares: the algorithms' data and the joint vectors the
/// block copies its slices into, preallocated once by [`Block::workspace`] and owned by the
/// caller (a [`phorce_core::simulation::Simulation`], an audit), who passes it to every
/// evaluation.
#[derive(Debug)]
pub(crate) struct RobotWork<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    pub(crate) data: RobotData<D>,
    pub(crate) q: OVector<f64, D>,
    pub(crate) v: OVector<f64, D>,
    pub(crate) tau: OVector<f64, D>,
    /// `M(q) + diag(a)` and its Cholesky factor (blocks with an armature, and the declared
    /// linear part).
    pub(crate) mass: OMatrix<f64, D, D>,
    /// A zero joint vector (RNEA's acceleration for the bias `Cq̇ + g`).
    pub(crate) zero: OVector<f64, D>,
    /// What `data` holds that depends on the configuration only, at the configuration
    /// `memo_q` ([`RobotWork::holds`]): the cache of a Drake context or of Pinocchio's
    /// `Data`, in the caller's workspace, never in a block.
    placements: bool,
    articulated: bool,
    jacobian: Option<FrameId>,
    memo_q: OVector<f64, D>,
}

/// The configuration-only results a [`RobotWork`]'s data holds at its `memo_q`.
///
/// An evaluation at the same `q` (bit for bit) reuses them and gives the result of a fresh
/// computation bit for bit; any algorithm that writes the placements of another
/// configuration into the data drops them ([`RobotWork::forget`]). An integrator's stages at
/// frozen positions (the IMEX kick, [`phorce_core::integrators::Imex`]) evaluate the robot
/// at one `q` with several velocities, and the contact Jacobian's modulation
/// ([`super::frame_jacobian_modulation`]) and the links' dynamics share one configuration's
/// placements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Memo {
    /// The placements `X_λi(q)`, `X_0i(q)`.
    Placements,
    /// The placements and the articulated-body inertias of [`aba`]
    /// (its configuration-only half, `articulated_inertias` in `algorithms/aba.rs`).
    Articulated,
    /// The world-aligned Jacobian of a frame in `data.jacobian`, and the placements.
    Jacobian(FrameId),
}

impl<D: Dim> RobotWork<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    pub(crate) fn new(model: &RobotModel<D>) -> Self {
        let d = model.dim();
        Self {
            data: RobotData::new(model),
            q: OVector::<f64, D>::zeros_generic(d, U1),
            v: OVector::<f64, D>::zeros_generic(d, U1),
            tau: OVector::<f64, D>::zeros_generic(d, U1),
            mass: OMatrix::<f64, D, D>::zeros_generic(d, d),
            zero: OVector::<f64, D>::zeros_generic(d, U1),
            placements: false,
            articulated: false,
            jacobian: None,
            memo_q: OVector::<f64, D>::zeros_generic(d, U1),
        }
    }

    /// Whether `memo_q` is the configuration in `self.q` bit for bit (`0.0` and `-0.0`
    /// differ, a NaN matches nothing but its own bits).
    fn at_memo_q(&self) -> bool {
        self.memo_q
            .iter()
            .zip(self.q.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// Whether the data holds `what` at the configuration in `self.q`.
    pub(crate) fn holds(&self, what: Memo) -> bool {
        let held = match what {
            Memo::Placements => self.placements,
            Memo::Articulated => self.articulated,
            Memo::Jacobian(f) => self.jacobian == Some(f),
        };
        held && self.at_memo_q()
    }

    /// Records that the data now holds `what` (and the placements) at the configuration in
    /// `self.q`; what it held at that same configuration stays held, what it held at
    /// another is dropped.
    pub(crate) fn remember(&mut self, what: Memo) {
        if !self.at_memo_q() {
            self.forget();
            self.memo_q.copy_from(&self.q);
        }
        self.placements = true;
        match what {
            Memo::Placements => {}
            Memo::Articulated => self.articulated = true,
            Memo::Jacobian(f) => self.jacobian = Some(f),
        }
    }

    /// Drops what [`Self::remember`] recorded (before an algorithm writes placements of
    /// another configuration, or other values into what is remembered).
    pub(crate) fn forget(&mut self) {
        self.placements = false;
        self.articulated = false;
        self.jacobian = None;
    }
}

impl<D: Dim + 'static> RobotWork<D>
where
    DefaultAllocator: JointAllocator<D>,
    RobotWork<D>: Send,
{
    /// Runs `f` with the robot workspace in `ws` when it is one ([`Block::workspace`] of a
    /// block of this model's sizes), else with a temporary one (which allocates: a
    /// [`RobotData`], about thirty buffers, and the joint vectors).
    pub(crate) fn with<R>(
        model: &RobotModel<D>,
        ws: &mut Workspace,
        f: impl FnOnce(&mut RobotWork<D>) -> R,
    ) -> R {
        match ws.get_mut::<RobotWork<D>>() {
            Some(w) if w.data.fits(model) && w.q.len() == model.nq() => f(w),
            _ => f(&mut RobotWork::new(model)),
        }
    }
}

/// The rigid robot `M(q)q̈ + C(q, q̇)q̇ + g(q) = τ` (the paper's eq. (1); the link side (2) of
/// the flexible-joint robot) as a block.
///
/// # Math
/// State `x = (q, q̇)` (`nq + nv` values). Storage, the robot's total energy,
///
/// ```text
/// H(q, q̇) = ½ q̇ᵀM(q)q̇ + V_g(q),
/// ```
///
/// dynamics `q̇ = q̇`, `q̈ = M⁻¹(τ − Cq̇ − g)` by the articulated-body algorithm with `τ` the
/// sum of the port inputs, outputs `y_k = q̇` at every port, no dissipation. With
/// `g = ∂V_g/∂q` and `Ṁ − 2C` skew, `Ḣ = q̇ᵀτ = Σ_k y_kᵀu_k` exactly (Spong, Hutchinson &
/// Vidyasagar, *Robot Modeling and Control*, 2006, sec. 6.5). The block is not written in
/// explicit port-Hamiltonian form (its co-energy variables are `(∂H/∂q, q̇)`, not the
/// canonical momentum), but it satisfies the balance of [`Block`] with `d = 0`.
///
/// # Ports
/// - `joint` (#0, [`Joint<D>`]): effort-in — receives a joint torque \[N·m\], returns `q̇`
///   \[rad/s\].
/// - `external` (#1, only with [`RigidBodyBlock::with_external_port`]): effort-in — receives
///   a second torque acting on the same links (e.g. `J(q)ᵀF` from an environment through a
///   [`phorce_core::dirac::Transformer`]), returns `q̇`. Both ports share the flow `q̇`: the
///   block is an inertia with a built-in 1-junction.
///
/// # Workspace
/// The block holds parameters only (the model, its ports, the armature). What an evaluation
/// needs beyond them (a [`RobotData`], the joint vectors, `M(q) + diag(a)` and its factor)
/// is its workspace ([`Block::workspace`]), created once and owned by the caller, who
/// passes it to the `*_in` methods and to [`Block::linear_part`]: a
/// [`phorce_core::simulation::Simulation`] and the integrators do, and a
/// [`phorce_core::diagram::Diagram`] hands each part its own. One block (shared by clones
/// of a diagram) can be evaluated from several threads at once, each with its workspace.
///
/// # Allocation
/// None per evaluation with the block's workspace. Without it (the plain
/// [`Block::storage`] and [`Block::derivative`], a diagram's plain methods, or a workspace
/// that is not this block's) the evaluation builds a temporary workspace, which allocates
/// (a [`RobotData`], about thirty buffers, and the joint vectors, every call): correct, but
/// for one-off evaluations, not for a loop. [`Block::output`] and [`Block::dissipation`]
/// need no workspace.
#[derive(Clone, Debug)]
pub struct RigidBodyBlock<D: Dim>
where
    DefaultAllocator: JointAllocator<D>,
{
    model: RobotModel<D>,
    ports: Vec<PortSpec>,
    armature: Option<OVector<f64, D>>,
}

impl<D: Dim> RigidBodyBlock<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// The joint-torque port.
    pub const JOINT: PortDef<RigidBodyBlock<D>, Joint<D>> = PortDef::new(0);
    /// The external-torque port (see [`RigidBodyBlock::with_external_port`]).
    pub const EXTERNAL: PortDef<RigidBodyBlock<D>, Joint<D>> = PortDef::new(1);

    /// The robot `model` as a block with the `joint` port.
    pub fn new(model: RobotModel<D>) -> Self {
        let nv = model.nv();
        Self {
            model,
            ports: vec![PortSpec::of::<Joint<D>>("joint", nv, Causality::EffortIn)],
            armature: None,
        }
    }

    /// Adds the drives' reflected rotor inertia `armature` \[kg·m²\] per joint to `M(q)`'s
    /// diagonal (see the type's `# Math`).
    ///
    /// # Errors
    /// [`DynamicsError::WrongSize`] when `armature` does not have `nv` entries;
    /// [`DynamicsError::InvalidParameter`] for an entry that is negative or not finite.
    pub fn with_armature(mut self, armature: &[f64]) -> Result<Self, DynamicsError> {
        self.model.check("armature", "nv", armature.len())?;
        if let Some((index, &value)) = armature
            .iter()
            .enumerate()
            .find(|(_, a)| !(a.is_finite() && **a >= 0.0))
        {
            return Err(DynamicsError::InvalidParameter {
                name: "armature",
                index,
                value,
                reason: "must be finite and >= 0",
            });
        }
        self.armature = Some(OVector::<f64, D>::from_column_slice_generic(
            self.model.dim(),
            U1,
            armature,
        ));
        Ok(self)
    }

    /// The armature per joint (`None` without one) \[kg·m²\].
    pub fn armature(&self) -> Option<&OVector<f64, D>> {
        self.armature.as_ref()
    }

    /// Adds the `external` port (#1).
    pub fn with_external_port(self) -> Self {
        if self.ports.len() == 1 {
            self.with_external_ports(1)
        } else {
            self
        }
    }

    /// Adds `count` more external ports: `external` (#1), `external-2` (#2), … Each is
    /// effort-in with the flow `q̇` (the block's built-in 1-junction sums their torques), so
    /// several Cartesian sources (an environment, a push) reach the same links through their
    /// own `J(q)` transformers. Reach port `k` (counted from 0) with
    /// [`RigidBodyBlock::external`].
    pub fn with_external_ports(mut self, count: usize) -> Self {
        let nv = self.model.nv();
        for _ in 0..count {
            let k = self.ports.len();
            let name = if k == 1 {
                "external".to_string()
            } else {
                format!("external-{k}")
            };
            self.ports
                .push(PortSpec::of::<Joint<D>>(name, nv, Causality::EffortIn));
        }
        self
    }

    /// The `k`-th external port (counted from 0; `external(0)` is [`Self::EXTERNAL`]), see
    /// [`RigidBodyBlock::with_external_ports`].
    pub const fn external(k: usize) -> PortDef<RigidBodyBlock<D>, Joint<D>> {
        PortDef::new(1 + k)
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel<D> {
        &self.model
    }

    /// The state `(q, q̇)` written into `x` from the slices `q` and `qd`.
    ///
    /// # Panics
    /// When the lengths do not match the model (`x`: `nq + nv`).
    pub fn state_into(&self, q: &[f64], qd: &[f64], x: &mut [f64]) {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        assert!(
            q.len() == nq && qd.len() == nv && x.len() == nq + nv,
            "wrong sizes for the rigid-body state: q {} (nq = {nq}), qd {} (nv = {nv}), x {} (expected {})",
            q.len(),
            qd.len(),
            x.len(),
            nq + nv
        );
        x[..nq].copy_from_slice(q);
        x[nq..].copy_from_slice(qd);
    }
}

/// The links' kinetic and gravitational energies `(T, V)` at `w.q`, `w.v`: one placement pass
/// shared by both, none when the workspace holds this configuration's (bit for bit
/// [`crate::algorithms::kinetic_energy`] and [`crate::algorithms::potential_energy`]); the
/// pass's placements are remembered.
fn link_energies<D>(model: &RobotModel<D>, w: &mut RobotWork<D>) -> (f64, f64)
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    if !w.holds(Memo::Placements) {
        placements(model, &mut w.data, &w.q);
        w.remember(Memo::Placements);
    }
    (
        kinetic_energy_from_placements(model, &mut w.data, &w.v),
        potential_energy_from_placements(model, &w.data),
    )
}

/// The links' kinetic and gravitational energies `(T, V)` \[J\] at `q`, `v` in a
/// [`RigidBodyBlock`]'s workspace `ws` (the robot's part of a diagram's workspace,
/// [`phorce_core::diagram::Diagram::part_workspace`]): at the configuration the workspace
/// last saw (a step's last evaluation, [`crate::blocks::frame_jacobian_in`]) without a
/// kinematics pass. The values are [`crate::algorithms::kinetic_energy`]'s and
/// [`crate::algorithms::potential_energy`]'s bit for bit (the rotors of an armature are not
/// in `T`).
///
/// # Errors
/// [`DynamicsError::WrongSize`] for `q` or `v`.
///
/// # Allocation
/// None with the robot's workspace; a temporary one otherwise.
pub fn link_energies_in<D>(
    model: &RobotModel<D>,
    q: &[f64],
    v: &[f64],
    ws: &mut Workspace,
) -> Result<(f64, f64), DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.len())?;
    model.check("v", "nv", v.len())?;
    Ok(RobotWork::with(model, ws, |w| {
        w.q.as_mut_slice().copy_from_slice(q);
        w.v.as_mut_slice().copy_from_slice(v);
        link_energies(model, w)
    }))
}

impl<D: Dim> RigidBodyBlock<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    /// [`Block::storage`] in the workspace `w`.
    fn storage_with(&self, x: &[f64], w: &mut RobotWork<D>) -> f64 {
        let nq = self.model.nq();
        w.q.as_mut_slice().copy_from_slice(&x[..nq]);
        w.v.as_mut_slice().copy_from_slice(&x[nq..]);
        let (t, v) = link_energies(&self.model, w);
        match &self.armature {
            None => t + v,
            Some(a) => {
                let rotors: f64 = a.iter().zip(w.v.iter()).map(|(a, v)| a * v * v).sum();
                t + 0.5 * rotors + v
            }
        }
    }

    /// [`Block::derivative`] in the workspace `w`.
    fn derivative_with(&self, x: &[f64], u: &[f64], dx: &mut [f64], w: &mut RobotWork<D>) {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        w.q.as_mut_slice().copy_from_slice(&x[..nq]);
        w.v.as_mut_slice().copy_from_slice(&x[nq..]);
        w.tau.fill(0.0);
        for chunk in u.chunks_exact(nv) {
            for (t, c) in w.tau.iter_mut().zip(chunk) {
                *t += c;
            }
        }
        dx[..nq].copy_from_slice(&x[nq..]);
        let Some(a) = &self.armature else {
            // ABA; its configuration-only half is reused at a configuration seen last
            // (bit for bit the same result).
            if w.holds(Memo::Articulated) {
                aba_from_inertias(&self.model, &mut w.data, &w.v, &w.tau);
                dx[nq..].copy_from_slice(w.data.ddq.as_slice());
                return;
            }
            // The placements of this configuration (the contact Jacobian's, computed just
            // before in the same workspace) serve: ABA's own pass would write the same.
            if w.holds(Memo::Placements) {
                articulated_inertias(&self.model, &mut w.data);
                aba_from_inertias(&self.model, &mut w.data, &w.v, &w.tau);
                dx[nq..].copy_from_slice(w.data.ddq.as_slice());
                w.remember(Memo::Articulated);
                return;
            }
            w.forget();
            match aba(&self.model, &mut w.data, &w.q, &w.v, &w.tau) {
                Ok(ddq) => {
                    dx[nq..].copy_from_slice(ddq.as_slice());
                    w.remember(Memo::Articulated);
                }
                Err(_) => dx[nq..].fill(f64::NAN),
            }
            return;
        };
        w.forget();
        // (M(q) + B) q̈ = τ − (Cq̇ + g).
        let ok = match rnea(&self.model, &mut w.data, &w.q, &w.v, &w.zero) {
            Ok(bias) => {
                w.tau -= bias;
                true
            }
            Err(_) => false,
        };
        let ok = ok
            && match crba(&self.model, &mut w.data, &w.q) {
                Ok(m) => {
                    w.mass.copy_from(m);
                    for (i, ai) in a.iter().enumerate() {
                        w.mass[(i, i)] += ai;
                    }
                    cholesky_in_place(&mut w.mass).is_ok()
                }
                Err(_) => false,
            };
        if ok {
            cholesky_solve_in_place(&w.mass, &mut w.tau);
            dx[nq..].copy_from_slice(w.tau.as_slice());
        } else {
            dx[nq..].fill(f64::NAN);
        }
    }

    /// [`Block::linear_part`] in the workspace `w`.
    fn linear_part_with(&self, x: &[f64], part: LinearPart<'_>, w: &mut RobotWork<D>) {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        let (nx, nu) = (nq + nv, nv * self.ports.len());
        w.q.as_mut_slice().copy_from_slice(&x[..nq]);
        // The placements of this `q` in the data (the last derivative's or the contact
        // Jacobian's) serve: bit for bit the same `M`, and the CRBA from them writes no
        // placement, so what the data holds stays valid; else the CRBA's own pass.
        let ok = if w.holds(Memo::Placements) {
            w.mass
                .copy_from(crba_from_placements(&self.model, &mut w.data));
            true
        } else {
            w.forget();
            match crba(&self.model, &mut w.data, &w.q) {
                Ok(m) => {
                    w.mass.copy_from(m);
                    true
                }
                Err(_) => false,
            }
        };
        // The drives' reflected rotor inertia belongs to the link inertia (`M(q) + diag(a)`,
        // as the dynamics this block integrates).
        if let Some(a) = &self.armature {
            for (i, &ai) in a.iter().enumerate() {
                w.mass[(i, i)] += ai;
            }
        }
        for j in 0..nv {
            part.a[(nq + j) * nx + j] = 1.0;
            for i in 0..nv {
                part.q[(nq + j) * nx + nq + i] = w.mass[(i, j)];
            }
            for k in 0..self.ports.len() {
                part.c[(nq + j) * nu + k * nv + j] = 1.0;
            }
        }
        // A mass matrix that is not positive definite is a bug or bad data: NaN in B makes
        // the integrator refuse the step rather than panic.
        let ok = ok && cholesky_in_place(&mut w.mass).is_ok();
        for j in 0..nv {
            w.tau.fill(0.0);
            w.tau[j] = 1.0;
            if ok {
                cholesky_solve_in_place(&w.mass, &mut w.tau);
            } else {
                w.tau.fill(f64::NAN);
            }
            for k in 0..self.ports.len() {
                let col = &mut part.b[(k * nv + j) * nx..(k * nv + j + 1) * nx];
                col[nq..].copy_from_slice(w.tau.as_slice());
            }
        }
    }
}

impl<D: Dim> Block for RigidBodyBlock<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }

    fn state_dim(&self) -> usize {
        self.model.nq() + self.model.nv()
    }

    fn storage(&self, x: &[f64]) -> f64 {
        self.storage_in(x, &mut Workspace::none())
    }

    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        let (nq, nv) = (self.model.nq(), self.model.nv());
        for chunk in y.chunks_exact_mut(nv) {
            chunk.copy_from_slice(&x[nq..nq + nv]);
        }
    }

    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64], scratch: &mut [f64]) {
        self.derivative_in(t, x, u, dx, scratch, &mut Workspace::none());
    }

    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _scratch: &mut [f64]) -> f64 {
        0.0
    }

    /// A robot workspace (see the type's `# Workspace`).
    fn workspace(&self) -> Workspace {
        Workspace::new(RobotWork::new(&self.model))
    }

    fn storage_in(&self, x: &[f64], ws: &mut Workspace) -> f64 {
        RobotWork::with(&self.model, ws, |w| self.storage_with(x, w))
    }

    fn derivative_in(
        &self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
        _scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        RobotWork::with(&self.model, ws, |w| self.derivative_with(x, u, dx, w));
    }
    fn state_kinds(&self, kinds: &mut [StateKind]) {
        let nq = self.model.nq();
        kinds[..nq].fill(StateKind::Displacement);
        kinds[nq..].fill(StateKind::Momentum);
    }

    /// The links' inertia with `M(q₀)` frozen: `q̇ = q̇` (`A`), `q̈ = M(q₀)⁻¹ Σₖ uₖ` (`B`,
    /// the same `M⁻¹` for every port), `yₖ = q̇` (`C`), storage Hessian `Q = diag(0, M(q₀))`.
    /// Gravity and the Coriolis and centrifugal terms are left to the explicit part. Declared
    /// when `nq = nv` (no quaternion joints).
    ///
    /// # Allocation
    /// None with the block's workspace (`M` and its factor live there); a temporary one
    /// without it (see the type's `# Allocation`).
    fn has_linear_part(&self) -> bool {
        self.model.nq() == self.model.nv()
    }

    fn linear_part(
        &self,
        _t: f64,
        x: &[f64],
        part: LinearPart<'_>,
        _scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        RobotWork::with(&self.model, ws, |w| self.linear_part_with(x, part, w));
    }

    /// Constant outputs: `δy = δq̇` at every port, with no feedthrough, at every `q` (only
    /// `B = M(q)⁻¹` and `Q = M(q)` change).
    fn linear_output_is_constant(&self) -> bool {
        true
    }

    /// The positions: `q̇ = q̇` is the declared `A`'s row, and reads no input.
    fn exact_linear_rows(&self, rows: &mut [bool]) {
        if self.has_linear_part() {
            rows[..self.model.nq()].fill(true);
        }
    }

    fn state_label(&self, index: usize) -> String {
        let nq = self.model.nq();
        let (what, i) = if index < nq {
            ("q", index)
        } else {
            ("qd", index - nq)
        };
        match self.model.joint_names().nth(i) {
            Some(name) => format!("{what}[{name}]"),
            None => format!("x[{index}]"),
        }
    }
}
