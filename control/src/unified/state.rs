//! The unified controller's state, its inputs and its per-tick report.

use nalgebra::{DefaultAllocator, Dim, Isometry3, Matrix6, OVector, Vector6};
use phorce_core::port::{Effort, Flow, Joint, Scalar};
use phorce_tanks::{CompensatedSum, SampledTankState, TankStatus};

use super::{UnifiedAllocator, UnifiedController};
use crate::blocks::{NullSpaceScratch, TankBlock};
use crate::context::RobotContext;
use crate::{DampingScratch, DampingStatus, Fault, FaultCounters, ForcePidState};

/// One tick's measurement.
#[derive(Clone, Copy, Debug)]
pub struct Measurement<'a, D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// Motor positions `θ` (flexible joints) or joint positions `q` (rigid) \[rad\].
    pub position: &'a OVector<f64, D>,
    /// Their velocities [rad/s].
    pub velocity: &'a OVector<f64, D>,
    /// The measured wrench `F_ext` the environment exerts on the robot at the regulated
    /// frame's origin, base frame, linear part first [N, N·m].
    pub wrench: &'a Vector6<f64>,
}

/// One tick's reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// The impedance set-point `x_s` (eq. (6)).
    pub setpoint: Isometry3<f64>,
    /// The desired wrench `F_d` (the desired value of `F_ext`, eq. (8)).
    pub wrench: Vector6<f64>,
    /// Its rate `Ḟ_d`.
    pub wrench_rate: Vector6<f64>,
}

impl Reference {
    /// A constant reference: set-point `setpoint`, desired wrench `wrench`, `Ḟ_d = 0`.
    pub fn constant(setpoint: Isometry3<f64>, wrench: Vector6<f64>) -> Self {
        Self {
            setpoint,
            wrench,
            wrench_rate: Vector6::zeros(),
        }
    }
}

/// What one tick did, for recording and plotting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// The pose of the regulated frame, `x(θ)`.
    pub pose: Isometry3<f64>,
    /// Its twist `ẋ = J_θ θ̇`.
    pub twist: Vector6<f64>,
    /// `F_ext − F_d` (the paper's force error).
    pub force_error: Vector6<f64>,
    /// The impedance storage `S_I` \[J\].
    pub impedance_storage: f64,
    /// The tank energy `T` \[J\] after the tick (`NaN` without a tank).
    pub tank_energy: f64,
    /// The tank's status (`None` without a tank).
    pub tank_status: Option<TankStatus>,
    /// The scale the tank applied to the force part's request (1 without a tank).
    pub tank_scale: f64,
    /// `ρ_t`, `ρ_r` (1 when shaping is off).
    pub rho: (f64, f64),
    /// `α` of eq. (15): whether the tank allows the force part (1 without a tank).
    pub alpha: f64,
    /// `β` of eq. (13): whether the tank accepts dissipated energy.
    pub beta: f64,
    /// `γ` of eq. (16) in the continuous form; in the sampled tick the switch's
    /// `sampled_gamma` (`0` for the paper's switch: the derivative goes through the tank).
    pub gamma: f64,
    /// How `D_x` was obtained this tick.
    pub damping: DampingStatus,
    /// Gravity passes of the static-equivalent solve (Newton's, plus the contraction's if it
    /// fell back; 0 for a rigid robot).
    pub static_equivalent_iterations: usize,
    /// The fault handled this tick, if any.
    pub fault: Option<Fault>,
    /// The null-space posture block's storage `½K_n‖θ − θ₀‖²` \[J\] (0 without it).
    pub null_space_storage: f64,
}

impl Default for TickReport {
    fn default() -> Self {
        Self {
            pose: Isometry3::identity(),
            twist: Vector6::zeros(),
            force_error: Vector6::zeros(),
            impedance_storage: 0.0,
            tank_energy: f64::NAN,
            tank_status: None,
            tank_scale: 1.0,
            rho: (1.0, 1.0),
            alpha: 1.0,
            beta: 1.0,
            gamma: 0.0,
            damping: DampingStatus::Exact,
            static_equivalent_iterations: 0,
            fault: None,
            null_space_storage: 0.0,
        }
    }
}

/// The state and workspace of a [`UnifiedController`]: the PID's integral and filter, the
/// tank, the held outputs of the last interval, and preallocated buffers for the dynamics.
pub struct UnifiedState<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// The shared robot context of the tick (see [`RobotContext`]).
    pub(crate) context: RobotContext<D>,
    pub(crate) damping_scratch: DampingScratch<D>,
    pub(crate) pid: ForcePidState,
    pub(crate) tank: Option<SampledTankState<D>>,
    pub(crate) d_x: Matrix6<f64>,
    pub(crate) null_space: NullSpaceScratch<D>,
    /// The null-space block's posture `θ₀` (the first good tick's position).
    pub(crate) posture: Option<OVector<f64, D>>,
    pub(crate) tau_null: OVector<f64, D>,
    pub(crate) prev_position: OVector<f64, D>,
    pub(crate) displacement: OVector<f64, D>,
    pub(crate) held_dissipative: OVector<f64, D>,
    /// The impedance spring's torque `J_θᵀF_K` and set-point held over the current interval
    /// (for the sampling charge of the next tick).
    pub(crate) held_elastic: OVector<f64, D>,
    pub(crate) held_setpoint: Isometry3<f64>,
    /// The derivative term's share of the force part's torque held over the current
    /// interval, as released (`s_k J_θᵀ(−(1 − γ_k) ρ ⊙ K_d(Ḟ_d − Ḟ_ext))` through the tank).
    pub(crate) held_derivative: OVector<f64, D>,
    /// The work of the held derivative shares so far, `Σ τ_D,kᵀΔθ_k` \[J\].
    pub(crate) derivative_work: CompensatedSum,
    pub(crate) tau_request: OVector<f64, D>,
    pub(crate) last_safe: OVector<f64, D>,
    pub(crate) omega: OVector<f64, D>,
    pub(crate) flow: Flow<Joint<D>>,
    pub(crate) u_fi: Effort<Joint<D>>,
    pub(crate) u_t: Effort<Scalar>,
    pub(crate) primed: bool,
    pub(crate) skip_booking: bool,
    pub(crate) faults: FaultCounters,
    pub(crate) ticks: u64,
    pub(crate) report: TickReport,
}

impl<D: Dim> UnifiedState<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// The state of `controller` before its first tick (allocates its buffers once).
    pub fn new(controller: &UnifiedController<D>) -> Self {
        let n = controller.robot.rigid().dim();
        let zeros = || OVector::<f64, D>::zeros_generic(n, nalgebra::U1);
        Self {
            context: RobotContext::new(&controller.robot),
            damping_scratch: DampingScratch::new(n),
            pid: ForcePidState::new(),
            tank: controller.tank.as_ref().map(|t| t.initial_state()),
            d_x: controller.design.initial(),
            null_space: NullSpaceScratch::new(n),
            posture: controller.null_space.map(|_| zeros()),
            tau_null: zeros(),
            prev_position: zeros(),
            displacement: zeros(),
            held_dissipative: zeros(),
            held_elastic: zeros(),
            held_setpoint: Isometry3::identity(),
            held_derivative: zeros(),
            derivative_work: CompensatedSum::default(),
            tau_request: zeros(),
            last_safe: zeros(),
            omega: zeros(),
            flow: Flow::new(zeros()),
            u_fi: Effort::new(zeros()),
            u_t: Effort::<Scalar>::scalar(0.0),
            primed: false,
            skip_booking: false,
            faults: FaultCounters::default(),
            ticks: 0,
            report: TickReport::default(),
        }
    }
}

impl<D: Dim> UnifiedState<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// The bad-data events handled so far (the PID's own counts included).
    pub fn faults(&self) -> FaultCounters {
        let mut f = self.faults;
        let p = self.pid.faults();
        f.measurement += p.measurement;
        f.reference += p.reference;
        f.state += p.state;
        f.kinematics += p.kinematics;
        f.output += p.output;
        f
    }

    /// The PID's state (integral `h_i`, filtered derivative).
    pub fn pid(&self) -> &ForcePidState {
        &self.pid
    }

    /// The sampled tank's state, with its ledger (`None` without a tank).
    pub fn tank(&self) -> Option<&SampledTankState<D>> {
        self.tank.as_ref()
    }

    /// The static equivalent `q̄(θ)` of the last tick (the measured `q` for a rigid robot).
    pub fn static_equivalent(&self) -> &OVector<f64, D> {
        self.context.static_equivalent()
    }

    /// The shared robot context of the last tick.
    pub fn context(&self) -> &RobotContext<D> {
        &self.context
    }

    /// The damping `D_x` of the last tick.
    pub fn damping(&self) -> &Matrix6<f64> {
        &self.d_x
    }

    /// The number of ticks so far.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The last tick's report.
    pub fn last_report(&self) -> &TickReport {
        &self.report
    }

    /// The force part's joint torque held over the current interval (`τ_f = J_θᵀ(ρ ⊙ ω x_t)`
    /// as released by the tank through the gyrator of eq. (18); without tank the force part's
    /// torque of eq. (9)). Part of the tick's output `τ_m` unless the tick took a safe path.
    pub fn held_force_torque(&self) -> &OVector<f64, D> {
        &self.tau_request
    }

    /// The work the force part's derivative term `K_d(Ḟ_d − Ḟ_ext)` (eq. (8)) did on the robot
    /// so far through the force part's port \[J\]: `Σ_k τ_D,kᵀΔθ_k` over the intervals booked,
    /// with `τ_D,k` the derivative's share of the held, released force torque. It is part of
    /// what the tank books as delivered to or returned by the force part (the force torque is
    /// linear in the PID's terms, so the split is exact); negative when the derivative
    /// absorbed energy, which then returned to the tank. The proportional, integral (and
    /// null-space) parts did the rest. What eq. (16) routes around the tank (`γ_k > 0`, not
    /// the paper switch's sampled default) is not in it.
    pub fn derivative_work(&self) -> f64 {
        self.derivative_work.value()
    }

    /// The null-space posture block's posture `θ₀` (set on the first good tick; `None` without
    /// the block).
    pub fn posture(&self) -> Option<&OVector<f64, D>> {
        self.posture.as_ref()
    }

    /// The dissipative joint torque held over the current interval,
    /// `J_θᵀ(−D_x ẋ − γ K_d(Ḟ_d − Ḟ_ext))`, whose work the tank books as dissipated.
    pub fn held_dissipative_torque(&self) -> &OVector<f64, D> {
        &self.held_dissipative
    }
}
