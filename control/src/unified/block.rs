//! The continuous form of the unified controller as a `phorce_core` block: the controller side
//! of the paper's passivity argument (block IV of Fig. 4, Sec. III-E), audited like any other
//! block.

use nalgebra::{DefaultAllocator, Dim, OVector, Vector6};
use phorce_core::block::{Block, StateKind, Workspace};
use phorce_core::port::{Cartesian, Causality, Joint, PortDef, PortSpec};
use phorce_dynamics::algorithms::potential_energy;
use phorce_dynamics::blocks::frame_pose;

use super::continuous::ContinuousInput;
use super::state::{Reference, UnifiedState};
use super::{ControlledRobot, UnifiedAllocator, UnifiedController};
use crate::ControlError;

/// Where the motor inertia `B` sits relative to the [`ControllerBlock`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MotorSide {
    /// The block is the controller and the tank only; the motors are a separate block
    /// (`phorce_dynamics::blocks::MotorBlock`, wired to [`ControllerBlock::JOINT`] by a
    /// feedback bond). The joint port is flow-in: it receives `θ̇` and returns `−τ_m`.
    /// For a rigid robot this is the only form (`θ ≡ q`).
    #[default]
    External,
    /// The block is the paper's block IV exactly: motor dynamics `Bθ̈ = τ_m − τ_J` (eq. (3))
    /// plus controller plus tank. The joint port is effort-in: it receives the torque the
    /// joint springs exert on the rotors, `−τ_J`, and returns `θ̇` (like
    /// `phorce_dynamics::blocks::MotorBlock::SPRING`). Flexible-joint robots only.
    Included,
}

/// The caller-owned workspace of a [`ControllerBlock`] (see
/// `phorce_core::block::Workspace`): the controller's [`UnifiedState`] (its robot context)
/// used as scratch, the joint vectors of one evaluation, and the last evaluation of the law
/// with the `(x, u)` it was made at. Created by [`Block::workspace`]; holds no result from
/// one evaluation to the next that changes the next one's value beyond the warm starts of
/// `q̄(θ)` and of the damping design (both converged to their tolerances).
///
/// **The last evaluation.** `output_in`, `derivative_in` and `dissipation_in` at the same
/// `(x, u)` (bit for bit) share one evaluation of the law, as Drake's cache entries share a
/// computation between output ports of one context: a diagram's `derivative_in` resolves the
/// controller's output and then takes its derivative at the same point, and an audit asks
/// for all three. Any other `(x, u)` evaluates anew.
pub struct ControllerWorkspace<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    state: UnifiedState<D>,
    theta: OVector<f64, D>,
    theta_dot: OVector<f64, D>,
    tau: OVector<f64, D>,
    q_bar: OVector<f64, D>,
    /// `(x, u)` of the evaluation whose results `tau`, `theta_dot` and `last` hold.
    last_x: Vec<f64>,
    last_u: Vec<f64>,
    last: Option<Evaluation>,
}

impl<D: Dim> ControllerWorkspace<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    fn new(controller: &UnifiedController<D>) -> Self {
        let model = controller.robot().rigid();
        let zeros = || OVector::<f64, D>::zeros_generic(model.dim(), nalgebra::U1);
        Self {
            state: UnifiedState::new(controller),
            theta: zeros(),
            theta_dot: zeros(),
            tau: zeros(),
            q_bar: zeros(),
            last_x: Vec::new(),
            last_u: Vec::new(),
            last: None,
        }
    }

    /// True when `tau`, `theta_dot` and `last` are the law's at `(x, u)`, bit for bit.
    fn holds(&self, x: &[f64], u: &[f64]) -> bool {
        let same = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits())
        };
        self.last.is_some() && same(&self.last_x, x) && same(&self.last_u, u)
    }

    /// Records that `e` (with `tau`, `theta_dot`) is the law's at `(x, u)` (no allocation in
    /// a workspace from [`Block::workspace`], which reserves the sizes).
    fn remember(&mut self, x: &[f64], u: &[f64], e: Evaluation) {
        self.last_x.clear();
        self.last_x.extend_from_slice(x);
        self.last_u.clear();
        self.last_u.extend_from_slice(u);
        self.last = Some(e);
    }
}

/// What one evaluation gives the [`Block`] methods.
#[derive(Clone, Copy)]
struct Evaluation {
    /// `ẋ_t` (eq. (12)).
    tank_rate: f64,
    /// The dissipation `d = −θ̇ᵀ(τ_m − g(q̄)) + ẋᵀF_K − x_t ẋ_t` \[W\].
    dissipation: f64,
}

/// The continuous form of a [`UnifiedController`]
/// ([`UnifiedController::evaluate_continuous`]) as a [`Block`], for the passivity audits
/// and closed-loop diagrams.
///
/// # Math
/// With a constant [`Reference`] and the state `(θ, [θ̇,] h_i, x_t)`:
///
/// ```text
/// θ̇ = u_joint (External) | θ̈ = B⁻¹(τ_m + u_joint) (Included)       (eq. (3))
/// ḣ_i = F_d − F_ext                                                 (eq. (8))
/// ẋ_t = β/x_t (ẋᵀD_xẋ + γ ẋᵀK_d(Ḟ_d − Ḟ_ext)) − ω_ρᵀẋ               (eqs. (12), (14), (23))
/// S = [½θ̇ᵀBθ̇] + S_I(x(q̄(θ))) + ½x_t² − U(θ)                       (eq. (19))
/// U(θ) = V_g(q̄) + ½(θ − q̄)ᵀK(θ − q̄)   (rigid: U = V_g(q), q̄ = q)
/// ```
///
/// `S` is eq. (19) plus the potential `−U` of the gravity compensation: since `q̄` is the
/// stationary point of `V_g(q) + ½(θ − q)ᵀK(θ − q)` (`g(q̄) = K(θ − q̄)`, the definition of
/// the static equivalent, Sec. III-A), the envelope theorem gives `∇_θ U = K(θ − q̄) = g(q̄)`,
/// the compensation torque (Ott, *Cartesian Impedance Control of Redundant and Flexible-Joint
/// Robots*, Springer 2008, sec. 4.2; a unit test checks it by finite differences). `−U` is
/// bounded below on a bounded workspace and cancels against the plant's gravity and spring
/// potentials in the closed loop. Along the block, with `ẋ = J_θθ̇` exact
/// ([`super::VelocityMode::Exact`]),
///
/// ```text
/// Ṡ = y_jointᵀu_joint − d,    d = (1 − β)(ẋᵀD_xẋ + γ ẋᵀK_d(Ḟ_d − Ḟ_ext)) ≥ 0     (eq. (20))
/// ```
///
/// for the controller with tank: `Ṡ ≤ −θ̇ᵀτ_m` (External) or `Ṡ ≤ −θ̇ᵀτ_J` (Included, the
/// paper's statement). [`Block::dissipation`] returns `d = yᵀu − Ṡ` computed from the law's
/// own terms (`−θ̇ᵀ(τ_m − g) + ẋᵀF_K − x_t ẋ_t`), which is not sign-definite for the variants
/// without tank: that is the point of Sec. III-C.
///
/// # Ports
/// - `joint` (#0, [`Joint<D>`], `n`): External: flow-in, `θ̇` → `−τ_m`; Included: effort-in,
///   `−τ_J` → `θ̇` (see [`MotorSide`]).
/// - `wrench` (#1, [`Cartesian`], 6): effort-in, the measured `F_ext` (the wrench the
///   environment exerts on the robot) → a zero flow.
/// - `wrench_rate` (#2, [`Cartesian`], 6): effort-in, `Ḟ_ext` → a zero flow.
///
/// **How `F_ext` is treated.** The paper's argument treats `F_ext` and `Ḟ_ext` as *signals*
/// (measurements), not as power ports: block IV is passive for **every** signal `F_ext(t)`.
/// Core blocks have only power ports, so the signals enter through ports whose conjugate
/// output is identically zero: they carry no power, `yᵀu` counts the joint port only, and the
/// instantaneous audit checks exactly `Ṡ ≤ y_jointᵀu_joint` for arbitrary (random) `F_ext`,
/// `Ḟ_ext`. In a diagram, export them and feed the measurement with
/// `phorce_core::simulation::Simulation::set_input`; the environment's power reaches the
/// robot through its own port (`phorce_dynamics::blocks::wire_environment`).
///
/// # Frames
/// State layout: `θ` (`n`), `θ̇` (`n`, Included only), `h_i` (6, base frame, linear first),
/// `x_t` (1); see [`ControllerBlock::state_into`].
///
/// # Units
/// rad, rad/s, N·s and N·m·s (`h_i`), √J (`x_t`); the storage in J.
///
/// # Workspace
/// The block holds parameters only (it is `Clone`, evaluated through `&self`, with no lock
/// and no cache): what one evaluation needs (the robot context, the joint vectors) is a
/// [`ControllerWorkspace`] the caller owns, created once by [`Block::workspace`] and passed
/// to the `*_in` methods (`Block::output_in`, `Block::derivative_in`, …; a
/// `phorce_core::diagram::Diagram` hands each part its own). Methods called at the same
/// `(x, u)` share one evaluation of the law, which the workspace remembers with its `(x, u)`
/// ([`ControllerWorkspace`]); the block itself remembers nothing.
///
/// # Allocation
/// The `*_in` methods with the block's own workspace allocate nothing. The plain methods
/// (`Block::output`, …) and the `*_in` methods given a workspace that is not a
/// [`ControllerWorkspace`] evaluate in a temporary workspace, which allocates: keep those for
/// one-off evaluations.
#[derive(Clone)]
pub struct ControllerBlock<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    controller: UnifiedController<D>,
    reference: Reference,
    motor: Option<OVector<f64, D>>,
    ports: Vec<PortSpec>,
    n: usize,
}

impl<D: Dim> ControllerBlock<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// The joint port.
    pub const JOINT: PortDef<ControllerBlock<D>, Joint<D>> = PortDef::new(0);
    /// The measured-wrench signal port (`F_ext`; no power).
    pub const WRENCH: PortDef<ControllerBlock<D>, Cartesian> = PortDef::new(1);
    /// The measured-wrench-rate signal port (`Ḟ_ext`; no power).
    pub const WRENCH_RATE: PortDef<ControllerBlock<D>, Cartesian> = PortDef::new(2);

    /// The block of `controller` tracking the constant `reference`, with the motors on
    /// `motor` side.
    ///
    /// # Errors
    /// [`ControlError::NotFlexible`] for [`MotorSide::Included`] with a rigid robot.
    pub fn try_new(
        controller: UnifiedController<D>,
        reference: Reference,
        motor: MotorSide,
    ) -> Result<Self, ControlError> {
        let motor = match (motor, controller.robot()) {
            (MotorSide::External, _) => None,
            (MotorSide::Included, ControlledRobot::Flexible(f)) => Some(f.motor_inertia().clone()),
            (
                MotorSide::Included,
                ControlledRobot::Rigid(_) | ControlledRobot::RigidWithArmature(_),
            ) => {
                return Err(ControlError::NotFlexible {
                    what: "a controller block with the motor inertia included",
                });
            }
        };
        let n = controller.robot().rigid().nv();
        let causality = if motor.is_some() {
            Causality::EffortIn
        } else {
            Causality::FlowIn
        };
        let ports = vec![
            PortSpec::of::<Joint<D>>("joint", n, causality),
            PortSpec::of::<Cartesian>("wrench", 6, Causality::EffortIn),
            PortSpec::of::<Cartesian>("wrench_rate", 6, Causality::EffortIn),
        ];
        Ok(Self {
            controller,
            reference,
            motor,
            ports,
            n,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &UnifiedController<D> {
        &self.controller
    }

    /// The reference.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Whether the motor inertia is part of the block ([`MotorSide::Included`]).
    pub fn motor_side(&self) -> MotorSide {
        if self.motor.is_some() {
            MotorSide::Included
        } else {
            MotorSide::External
        }
    }

    /// Where `θ̇` sits in the state (`None` for [`MotorSide::External`]).
    fn velocity_offset(&self) -> Option<usize> {
        self.motor.as_ref().map(|_| self.n)
    }

    fn integral_offset(&self) -> usize {
        if self.motor.is_some() {
            2 * self.n
        } else {
            self.n
        }
    }

    /// Writes the block state for `θ`, `θ̇` (ignored for [`MotorSide::External`]), `h_i` and
    /// `x_t` into `x`.
    ///
    /// # Panics
    /// When a length does not fit (`x` must have [`Block::state_dim`] values).
    pub fn state_into(
        &self,
        theta: &[f64],
        theta_dot: &[f64],
        integral: &Vector6<f64>,
        x_t: f64,
        x: &mut [f64],
    ) {
        let n = self.n;
        assert!(
            theta.len() == n && x.len() == self.integral_offset() + 7,
            "wrong sizes for the controller block's state: n = {n}, x must have {} values, got θ {} and x {}",
            self.integral_offset() + 7,
            theta.len(),
            x.len()
        );
        x[..n].copy_from_slice(theta);
        if let Some(v) = self.velocity_offset() {
            x[v..v + n].copy_from_slice(theta_dot);
        }
        let i = self.integral_offset();
        x[i..i + 6].copy_from_slice(integral.as_slice());
        x[i + 6] = x_t;
    }

    /// The gravity-compensation potential `U(θ) = V_g(q̄) + ½(θ − q̄)ᵀK(θ − q̄)` (rigid:
    /// `V_g(q)`) and the impedance storage `S_I(x(q̄(θ)))` (see the [type docs](Self)), or NaN
    /// where the static equivalent or the kinematics fail.
    ///
    /// # Panics
    /// When `theta` has the wrong size.
    ///
    /// # Allocation
    /// Allocates a temporary workspace (see
    /// [`ControllerBlock::potential_and_impedance_storage_in`]).
    pub fn potential_and_impedance_storage(&self, theta: &[f64]) -> (f64, f64) {
        self.potential_and_impedance_storage_in(
            theta,
            &mut ControllerWorkspace::new(&self.controller),
        )
    }

    /// [`ControllerBlock::potential_and_impedance_storage`] in the caller's workspace.
    ///
    /// # Panics
    /// When `theta` has the wrong size.
    ///
    /// # Allocation
    /// None.
    pub fn potential_and_impedance_storage_in(
        &self,
        theta: &[f64],
        w: &mut ControllerWorkspace<D>,
    ) -> (f64, f64) {
        w.theta.as_mut_slice().copy_from_slice(theta);
        self.potentials_in(w)
    }

    /// The block's own workspace inside `ws`, or `None` for another block's (or none).
    fn own(ws: &mut Workspace) -> Option<&mut ControllerWorkspace<D>> {
        ws.get_mut::<ControllerWorkspace<D>>()
    }

    /// Runs `f` in the block's workspace inside `ws`, or in a temporary one (which allocates)
    /// when `ws` holds none.
    fn with_work<R>(
        &self,
        ws: &mut Workspace,
        f: impl FnOnce(&mut ControllerWorkspace<D>) -> R,
    ) -> R {
        match Self::own(ws) {
            Some(w) => f(w),
            None => f(&mut ControllerWorkspace::new(&self.controller)),
        }
    }

    fn potentials_in(&self, w: &mut ControllerWorkspace<D>) -> (f64, f64) {
        let c = &self.controller;
        let model = c.robot().rigid();
        let data = &mut w.state.context.data;
        let spring = match c.robot() {
            ControlledRobot::Rigid(_) | ControlledRobot::RigidWithArmature(_) => {
                w.q_bar.copy_from(&w.theta);
                0.0
            }
            ControlledRobot::Flexible(f) => {
                // A cold start from θ: the storage must be a function of θ alone, not of the
                // previous evaluation (a warm start changes q̄ by up to the tolerance).
                let options = phorce_dynamics::FixedPointOptions {
                    warm_start: false,
                    ..c.params().static_equivalent
                };
                if f.static_equivalent(data, &w.theta, &mut w.q_bar, options)
                    .is_err()
                {
                    return (f64::NAN, f64::NAN);
                }
                let k = f.stiffness();
                (0..self.n)
                    .map(|i| {
                        let phi = w.theta[i] - w.q_bar[i];
                        0.5 * k[i] * phi * phi
                    })
                    .sum()
            }
        };
        let Ok(pose) = frame_pose(model, data, &w.q_bar, c.frame()) else {
            return (f64::NAN, f64::NAN);
        };
        let Ok(v_g) = potential_energy(model, data, &w.q_bar) else {
            return (f64::NAN, f64::NAN);
        };
        let s_i = if c.variant().has_stiffness() {
            c.impedance().storage(&pose, &self.reference.setpoint)
        } else {
            0.0
        };
        (v_g + spring, s_i)
    }

    /// Evaluates the law at `(x, u)`: `τ_m` into `w.tau`, `θ̇` into `w.theta_dot`; at the
    /// `(x, u)` of the workspace's last evaluation, returns that one.
    fn evaluate_in(&self, x: &[f64], u: &[f64], w: &mut ControllerWorkspace<D>) -> Evaluation {
        if let Some(e) = w.last.filter(|_| w.holds(x, u)) {
            return e;
        }
        let e = self.evaluate_anew(x, u, w);
        w.remember(x, u, e);
        e
    }

    /// Evaluates the law at `(x, u)`: `τ_m` into `w.tau`, `θ̇` into `w.theta_dot`.
    fn evaluate_anew(&self, x: &[f64], u: &[f64], w: &mut ControllerWorkspace<D>) -> Evaluation {
        let n = self.n;
        w.theta.as_mut_slice().copy_from_slice(&x[..n]);
        match self.velocity_offset() {
            Some(v) => w.theta_dot.as_mut_slice().copy_from_slice(&x[v..v + n]),
            None => w.theta_dot.as_mut_slice().copy_from_slice(&u[..n]),
        }
        let i = self.integral_offset();
        let x_t = x[i + 6];
        let wrench = Vector6::from_column_slice(&u[n..n + 6]);
        let wrench_rate = Vector6::from_column_slice(&u[n + 6..n + 12]);
        let input = ContinuousInput {
            position: &w.theta,
            velocity: &w.theta_dot,
            wrench,
            wrench_rate,
            integral: Vector6::from_column_slice(&x[i..i + 6]),
            tank_state: x_t,
            reference: self.reference,
        };
        let c = &self.controller;
        let out = c.evaluate_continuous(&mut w.state, &input, &mut w.tau);
        if out.fault.is_some() {
            return Evaluation {
                tank_rate: f64::NAN,
                dissipation: f64::NAN,
            };
        }
        // ẋᵀF_K = −dS_I/dt, with F_K the elastic wrench at the same pose.
        let elastic_power = if c.variant().has_stiffness() {
            let iw = c.impedance().wrench(
                &out.pose,
                &self.reference.setpoint,
                &out.twist,
                &w.state.d_x,
            );
            out.twist.dot(&iw.elastic)
        } else {
            0.0
        };
        // τ_m − g(q̄) = J_θᵀ w, with g(q̄) left in the workspace by the kinematics.
        let mut motor_power = 0.0;
        for k in 0..n {
            motor_power += w.theta_dot[k] * (w.tau[k] - w.state.context.gravity[k]);
        }
        Evaluation {
            tank_rate: out.tank_rate,
            dissipation: -motor_power + elastic_power - x_t * out.tank_rate,
        }
    }
}

impl<D: Dim> Block for ControllerBlock<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }

    fn state_dim(&self) -> usize {
        self.integral_offset() + 7
    }

    /// With the motors external the output `−τ_m` depends on the input `θ̇` (damping) and on
    /// the signals; with the motor included it is the state `θ̇`.
    fn has_feedthrough(&self) -> bool {
        self.motor.is_none()
    }

    fn storage(&self, x: &[f64]) -> f64 {
        self.storage_in(x, &mut Workspace::none())
    }

    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64], scratch: &mut [f64]) {
        self.output_in(t, x, u, y, scratch, &mut Workspace::none());
    }

    fn derivative(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64], scratch: &mut [f64]) {
        self.derivative_in(t, x, u, dx, scratch, &mut Workspace::none());
    }

    fn dissipation(&self, t: f64, x: &[f64], u: &[f64], scratch: &mut [f64]) -> f64 {
        self.dissipation_in(t, x, u, scratch, &mut Workspace::none())
    }

    /// A [`ControllerWorkspace`].
    fn workspace(&self) -> Workspace {
        let mut w = ControllerWorkspace::new(&self.controller);
        w.last_x.reserve_exact(self.state_dim());
        w.last_u
            .reserve_exact(self.ports.iter().map(|p| p.dim).sum());
        Workspace::new(w)
    }

    fn storage_in(&self, x: &[f64], ws: &mut Workspace) -> f64 {
        let n = self.n;
        let (u, s_i) = self.with_work(ws, |w| {
            w.theta.as_mut_slice().copy_from_slice(&x[..n]);
            self.potentials_in(w)
        });
        let x_t = x[self.integral_offset() + 6];
        let kinetic = match (&self.motor, self.velocity_offset()) {
            (Some(b), Some(v)) => (0..n).map(|k| 0.5 * b[k] * x[v + k] * x[v + k]).sum(),
            _ => 0.0,
        };
        kinetic + s_i + 0.5 * x_t * x_t - u
    }

    fn output_in(
        &self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        y: &mut [f64],
        _scratch: &mut [f64],
        ws: &mut Workspace,
    ) {
        let n = self.n;
        y[n..n + 12].fill(0.0);
        match self.velocity_offset() {
            Some(v) => y[..n].copy_from_slice(&x[v..v + n]),
            None => self.with_work(ws, |w| {
                self.evaluate_in(x, u, w);
                for k in 0..n {
                    y[k] = -w.tau[k];
                }
            }),
        }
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
        let n = self.n;
        let tank_rate = self.with_work(ws, |w| {
            let e = self.evaluate_in(x, u, w);
            dx[..n].copy_from_slice(w.theta_dot.as_slice());
            if let (Some(b), Some(v)) = (&self.motor, self.velocity_offset()) {
                for k in 0..n {
                    dx[v + k] = (w.tau[k] + u[k]) / b[k];
                }
            }
            e.tank_rate
        });
        let i = self.integral_offset();
        for k in 0..6 {
            dx[i + k] = self.reference.wrench[k] - u[n + k];
        }
        dx[i + 6] = tank_rate;
    }

    fn dissipation_in(
        &self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        _scratch: &mut [f64],
        ws: &mut Workspace,
    ) -> f64 {
        self.with_work(ws, |w| self.evaluate_in(x, u, w).dissipation)
    }

    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Displacement);
        if let Some(v) = self.velocity_offset() {
            kinds[v..v + self.n].fill(StateKind::Momentum);
        }
    }

    fn state_label(&self, index: usize) -> String {
        let n = self.n;
        let i = self.integral_offset();
        match (index, self.velocity_offset()) {
            (k, _) if k < n => format!("theta[{k}]"),
            (k, Some(v)) if k < v + n => format!("theta_dot[{}]", k - v),
            // The PID's integral `h_i` by wrench component, the tank's state `x_t`.
            (k, _) if k < i + 6 => {
                format!("pid.integral.{}", ["x", "y", "z", "rx", "ry", "rz"][k - i])
            }
            _ => "tank.x".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{UnifiedParams, Variant};
    use nalgebra::{Const, Isometry3, SVector};
    use phorce_dynamics::{FlexibleJointModel, RobotData, algorithms::gravity, urdf};

    fn flexible() -> FlexibleJointModel<Const<7>> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf");
        let rigid = urdf::load_file::<Const<7>>(path).unwrap();
        let json = include_str!("../../../models/lwr3_flexible.json");
        FlexibleJointModel::from_json_str(rigid, json).unwrap()
    }

    #[test]
    fn the_gradient_of_the_compensation_potential_is_the_gravity_at_the_static_equivalent() {
        let f = flexible();
        let ctrl = UnifiedController::try_new(
            ControlledRobot::Flexible(f.clone()),
            "lwr3_ee",
            UnifiedParams {
                variant: Variant::ImpedanceOnly,
                ..UnifiedParams::default()
            },
        )
        .unwrap();
        let reference = Reference::constant(Isometry3::identity(), Vector6::zeros());
        let block = ControllerBlock::try_new(ctrl, reference, MotorSide::External).unwrap();
        let theta = SVector::<f64, 7>::from([0.3, -0.4, 0.2, -1.5, 0.1, 1.2, -0.3]);
        let mut data = RobotData::new(f.rigid());
        let mut q_bar = theta;
        f.static_equivalent(&mut data, &theta, &mut q_bar, Default::default())
            .unwrap();
        let g = *gravity(f.rigid(), &mut data, &q_bar).unwrap();
        // Central differences of U, step 1e-5 rad: truncation ≈ h²|∂³U|/6 < 1e-9 N·m,
        // round-off ≈ ε|U|/h < 1e-9 N·m for |U| < 50 J.
        let h = 1e-5;
        for i in 0..7 {
            let (mut p, mut m) = (theta, theta);
            p[i] += h;
            m[i] -= h;
            let du = (block.potential_and_impedance_storage(p.as_slice()).0
                - block.potential_and_impedance_storage(m.as_slice()).0)
                / (2.0 * h);
            assert!(
                (du - g[i]).abs() < 1e-6 * (1.0 + g[i].abs()),
                "{i}: ∂U = {du}, g = {}",
                g[i]
            );
        }
        let mut x = vec![0.0; block.state_dim()];
        block.state_into(theta.as_slice(), &[], &Vector6::zeros(), 1.0, &mut x);
        assert_eq!(block.state_label(6), "theta[6]");
        assert_eq!(block.state_label(7), "pid.integral.x");
        assert_eq!(block.state_label(9), "pid.integral.z");
        assert_eq!(block.state_label(12), "pid.integral.rz");
        assert_eq!(block.state_label(13), "tank.x");
    }

    /// The flexible LWR-III's unified controller as a block (motors external), with a state
    /// `x` (a non-nominal posture, integral 0.2, `x_t = 1.5`) and an input `u`.
    fn block_at_a_point() -> (ControllerBlock<Const<7>>, Vec<f64>, Vec<f64>) {
        let ctrl = UnifiedController::try_new(
            ControlledRobot::Flexible(flexible()),
            "lwr3_ee",
            UnifiedParams::default(),
        )
        .unwrap();
        let reference = Reference::constant(
            Isometry3::translation(-0.4, 0.0, 0.5),
            Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
        );
        let block = ControllerBlock::try_new(ctrl, reference, MotorSide::External).unwrap();
        let theta = [0.1, 0.4, -0.2, -1.4, 0.1, 1.3, 0.2];
        let mut x = vec![0.0; block.state_dim()];
        block.state_into(&theta, &[], &Vector6::repeat(0.2), 1.5, &mut x);
        let nu = block.ports().iter().map(|p| p.dim).sum::<usize>();
        let u = (0..nu).map(|i| 0.05 * (i as f64 - 9.0)).collect();
        (block, x, u)
    }

    #[test]
    fn the_block_is_a_shareable_description_and_its_workspace_changes_no_value() {
        fn shareable<T: Clone + Send + Sync>(_: &T) {}
        let (block, x, u) = block_at_a_point();
        shareable(&block);
        let copy = block.clone();
        let (mut y1, mut y2) = (vec![0.0; u.len()], vec![0.0; u.len()]);
        let (mut d1, mut d2) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        let mut scratch = vec![0.0; block.scratch_len()];
        // The clone, each call in a fresh temporary workspace (cold start of q̄(θ) and the
        // damping design), against the block in one workspace used again and again (warm
        // starts): the same values to the solvers' convergence (1e-12 relative).
        let mut ws = block.workspace();
        for _ in 0..3 {
            block.output_in(0.0, &x, &u, &mut y1, &mut scratch, &mut ws);
            block.derivative_in(0.0, &x, &u, &mut d1, &mut scratch, &mut ws);
        }
        copy.output(0.0, &x, &u, &mut y2, &mut scratch);
        copy.derivative(0.0, &x, &u, &mut d2, &mut scratch);
        let close = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .all(|(p, q)| (p - q).abs() <= 1e-12 * (1.0 + p.abs().max(q.abs())))
        };
        assert!(close(&y1, &y2), "{y1:?} vs {y2:?}");
        assert!(close(&d1, &d2), "{d1:?} vs {d2:?}");
        assert!(
            y1[..7].iter().any(|v| v.abs() > 1e-3),
            "a torque is produced"
        );
        let s1 = block.storage_in(&x, &mut ws);
        assert_eq!(
            s1,
            copy.storage(&x),
            "the storage is a cold solve either way"
        );
        let e1 = block.dissipation_in(0.0, &x, &u, &mut scratch, &mut ws);
        let e2 = copy.dissipation(0.0, &x, &u, &mut scratch);
        assert!((e1 - e2).abs() <= 1e-12 * (1.0 + e1.abs()), "{e1} vs {e2}");
    }

    #[test]
    fn the_workspace_shares_an_evaluation_only_at_the_same_point() {
        // Output, derivative and dissipation at one (x, u) share one evaluation; at any other
        // point (one input or one state component moved) the law is evaluated anew: each value
        // against the block evaluated in a fresh temporary workspace (the plain methods).
        let (block, x, u) = block_at_a_point();
        let nu = u.len();
        let mut scratch = vec![0.0; block.scratch_len()];
        let mut ws = block.workspace();
        let close = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .all(|(p, q)| (p - q).abs() <= 1e-12 * (1.0 + p.abs().max(q.abs())))
        };
        // The sensed wrench's z moved by 1 N (a different torque), a joint velocity moved,
        // the PID integral moved (a state component), and back to the first point.
        let mut u_f = u.clone();
        u_f[7 + 2] += 1.0;
        let mut u_v = u.clone();
        u_v[3] += 0.1;
        let mut x_i = x.clone();
        x_i[7] += 0.3;
        let points = [(&x, &u), (&x, &u_f), (&x, &u_v), (&x_i, &u), (&x, &u)];
        let mut outputs = Vec::new();
        for (xp, up) in points {
            let (mut y1, mut y2) = (vec![0.0; nu], vec![0.0; nu]);
            let (mut d1, mut d2) = (vec![0.0; x.len()], vec![0.0; x.len()]);
            block.output_in(0.0, xp, up, &mut y1, &mut scratch, &mut ws);
            block.derivative_in(0.0, xp, up, &mut d1, &mut scratch, &mut ws);
            let e1 = block.dissipation_in(0.0, xp, up, &mut scratch, &mut ws);
            block.output(0.0, xp, up, &mut y2, &mut scratch);
            block.derivative(0.0, xp, up, &mut d2, &mut scratch);
            let e2 = block.dissipation(0.0, xp, up, &mut scratch);
            assert!(close(&y1, &y2), "{y1:?} vs {y2:?}");
            assert!(close(&d1, &d2), "{d1:?} vs {d2:?}");
            assert!((e1 - e2).abs() <= 1e-12 * (1.0 + e1.abs()), "{e1} vs {e2}");
            outputs.push(y1);
        }
        // The moved points give other torques (so a stale evaluation would have been seen).
        for k in 1..4 {
            assert!(
                !close(&outputs[0], &outputs[k]),
                "point {k} gives the first torque"
            );
        }
    }

    /// `(S(x + εẋ) − S(x − εẋ)) / 2ε` with `ẋ` the block's derivative: the storage's rate along
    /// the block by central differences, independent of the law's terms that `dissipation`
    /// sums.
    fn storage_rate_by_differences(
        block: &ControllerBlock<Const<7>>,
        x: &[f64],
        dx: &[f64],
    ) -> f64 {
        let eps = 1e-6;
        let at =
            |sign: f64| -> Vec<f64> { x.iter().zip(dx).map(|(a, b)| a + sign * eps * b).collect() };
        (block.storage(&at(1.0)) - block.storage(&at(-1.0))) / (2.0 * eps)
    }

    /// Checks `Ṡ = yᵀu − d` at `(x, u)` (the balance the block's docs state: `d` is defined as
    /// `yᵀu − Ṡ`), with `Ṡ` by central differences of the block's storage along its
    /// derivative, and the PID integral's rate `ḣ_i = F_d − F_ext` (eq. (8)) against the
    /// reference and the input by hand. Returns `(Ṡ, yᵀu, d)`.
    fn check_balance(block: &ControllerBlock<Const<7>>, x: &[f64], u: &[f64]) -> (f64, f64, f64) {
        let n = 7;
        let mut scratch = vec![0.0; block.scratch_len()];
        let (mut y, mut dx) = (vec![0.0; u.len()], vec![0.0; x.len()]);
        block.output(0.0, x, u, &mut y, &mut scratch);
        block.derivative(0.0, x, u, &mut dx, &mut scratch);
        let d = block.dissipation(0.0, x, u, &mut scratch);
        // The signal ports return zero flows.
        assert!(y[n..].iter().all(|&v| v == 0.0), "{y:?}");
        let power: f64 = y.iter().zip(u).map(|(a, b)| a * b).sum();
        let s_dot = storage_rate_by_differences(block, x, dx.as_slice());
        // Central differences with ε = 1e-6 along |ẋ| ~ 1: truncation ε²|∂³S| ≲ 1e-10 W,
        // round-off ε_mach|S|/ε ≲ 1e-9 W for |S| < 10 J (q̄ is solved to 1e-14); the terms
        // are ~1-100 W, so 1e-7 of their size is far below any term a mutant changes.
        let scale = 1.0 + power.abs() + s_dot.abs() + d.abs();
        assert!(
            (s_dot - (power - d)).abs() <= 1e-7 * scale,
            "Ṡ = {s_dot}, yᵀu − d = {} (yᵀu = {power}, d = {d})",
            power - d
        );
        let i = block.integral_offset();
        for k in 0..6 {
            assert_eq!(
                dx[i + k],
                block.reference().wrench[k] - u[n + k],
                "ḣ_i[{k}]"
            );
        }
        (s_dot, power, d)
    }

    #[test]
    fn the_storage_rate_is_the_port_power_less_the_dissipation_for_either_motor_side() {
        // Motors external: y = −τ_m on u = θ̇. x_t = 1.3 (T = 0.845 J, inside the limits).
        let (block, mut x, u) = block_at_a_point();
        x[13] = 1.3;
        let (s_dot, power, d) = check_balance(&block, &x, &u);
        assert!(power.abs() > 1e-2 && s_dot.abs() > 1e-2, "{power} {s_dot}");
        // The tank is charged by the damping: d = (1 − β)(…) = 0 inside the limits (eq. (20)).
        assert!(d.abs() <= 1e-9 * (1.0 + power.abs()), "{d}");
        // A full tank (x_t = 7, T = 24.5 J > T^u = 20 J, β = 0) refuses what the damper
        // offers: then d = ẋᵀD_xẋ + γẋᵀK_d(Ḟ_d − Ḟ_ext) > 0 leaves the block.
        let mut full = x.clone();
        full[13] = 7.0;
        let (_, _, d_full) = check_balance(&block, &full, &u);
        assert!(d_full > 1e-2, "{d_full}");
        // The tank's share of the storage, ½x_t² (eq. (12)), at the same θ and h_i.
        let ds = block.storage(&full) - block.storage(&x);
        assert!((ds - 0.5 * (49.0 - 1.69)).abs() <= 1e-12 * 25.0, "{ds}");
        assert!(block.has_feedthrough());
        assert_eq!(block.motor_side(), MotorSide::External);
        assert_eq!(block.state_dim(), 7 + 6 + 1);
        let mut kinds = vec![StateKind::Momentum; block.state_dim()];
        block.state_kinds(&mut kinds);
        assert!(
            kinds.iter().all(|k| *k == StateKind::Displacement),
            "{kinds:?}"
        );

        // Motor included: the state carries θ̇ (y = θ̇ on u = −τ_J), θ̈ = B⁻¹(τ_m + u) (eq. (3)).
        let f = flexible();
        let b = *f.motor_inertia();
        let ctrl = block.controller().clone();
        let included =
            ControllerBlock::try_new(ctrl, *block.reference(), MotorSide::Included).unwrap();
        assert!(!included.has_feedthrough());
        assert_eq!(included.motor_side(), MotorSide::Included);
        assert_eq!(included.state_dim(), 7 + 7 + 6 + 1);
        let theta_dot = [0.3, -0.2, 0.25, 0.1, -0.4, 0.2, 0.35];
        let mut xi = vec![0.0; included.state_dim()];
        included.state_into(&x[..7], &theta_dot, &Vector6::repeat(0.2), 1.3, &mut xi);
        assert_eq!(&xi[7..14], &theta_dot);
        assert_eq!(xi[20], 1.3);
        let (_, power_i, d_i) = check_balance(&included, &xi, &u);
        assert!(power_i.abs() > 1e-2, "{power_i}");
        assert!(d_i.abs() <= 1e-9 * (1.0 + power_i.abs()), "{d_i}");
        let mut scratch = vec![0.0; included.scratch_len()];
        let (mut y, mut dx) = (vec![0.0; u.len()], vec![0.0; xi.len()]);
        included.output(0.0, &xi, &u, &mut y, &mut scratch);
        assert_eq!(&y[..7], &theta_dot, "the output is the state's θ̇");
        included.derivative(0.0, &xi, &u, &mut dx, &mut scratch);
        assert_eq!(&dx[..7], &theta_dot, "θ' = θ̇");
        // τ_m from the external block at the same θ with u_joint = θ̇: its output is −τ_m.
        let mut ue = u.clone();
        ue[..7].copy_from_slice(&theta_dot);
        let mut ye = vec![0.0; u.len()];
        block.output(0.0, &x, &ue, &mut ye, &mut scratch);
        for k in 0..7 {
            let by_hand = (-ye[k] + u[k]) / b[k];
            assert!(
                (dx[7 + k] - by_hand).abs() <= 1e-12 * (1.0 + by_hand.abs()),
                "θ̈[{k}]: {} vs {by_hand}",
                dx[7 + k]
            );
        }
        // The kinetic energy ½θ̇ᵀBθ̇ is in the storage: S(θ̇) − S(0) at the same θ.
        let mut x0 = xi.clone();
        x0[7..14].fill(0.0);
        let kinetic: f64 = (0..7)
            .map(|k| 0.5 * b[k] * theta_dot[k] * theta_dot[k])
            .sum();
        let ds = included.storage(&xi) - included.storage(&x0);
        assert!(
            (ds - kinetic).abs() <= 1e-12 * (1.0 + included.storage(&xi).abs()),
            "{ds} vs {kinetic}"
        );
        let mut kinds = vec![StateKind::Displacement; included.state_dim()];
        included.state_kinds(&mut kinds);
        for (k, kind) in kinds.iter().enumerate() {
            let momentum = (7..14).contains(&k);
            assert_eq!(*kind == StateKind::Momentum, momentum, "{k}: {kind:?}");
        }
        assert_eq!(included.state_label(0), "theta[0]");
        assert_eq!(included.state_label(7), "theta_dot[0]");
        assert_eq!(included.state_label(13), "theta_dot[6]");
        assert_eq!(included.state_label(14), "pid.integral.x");
        assert_eq!(included.state_label(19), "pid.integral.rz");
        assert_eq!(included.state_label(20), "tank.x");
    }

    #[test]
    fn the_motor_can_only_be_included_for_a_flexible_robot() {
        let f = flexible();
        let ctrl = UnifiedController::try_new(
            ControlledRobot::Rigid(f.rigid().clone()),
            "lwr3_ee",
            UnifiedParams::default(),
        )
        .unwrap();
        let reference = Reference::constant(Isometry3::identity(), Vector6::zeros());
        let err = ControllerBlock::try_new(ctrl, reference, MotorSide::Included).err();
        assert!(
            err.unwrap()
                .to_string()
                .contains("needs a flexible-joint robot"),
            "wrong error"
        );
    }
}
