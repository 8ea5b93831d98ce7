//! The runner's controller interface, [`SampledController`]: what a controller gives the
//! scenario runner so that the runner can close the loop on its plant and keep the
//! controller side's books, for the built-in unified controller and for a user's
//! composition alike (one path: [`super::run`] runs [`UnifiedController`] through this
//! trait; [`super::run_with`] runs yours).
//!
//! # Math (the sampled books this interface feeds)
//! The controller ticks at `t_k = k h_c`, returns `τ_k`, and the runner holds `τ_k` over
//! `[t_k, t_{k+1})` (zero-order hold) while the plant moves the motor positions by `Δθ_k`.
//! The work of the held torque is exact: `τ_kᵀΔθ_k`. The runner splits it as
//!
//! ```text
//! τ_k = g_k + τ_el,k + τ_d,k + τ_f,k
//!       g_k      gravity compensation (g(q̄_k) = K(θ_k − q̄_k) for flexible joints, Sec. III-A;
//!                g(q_k) for rigid ones): excluded from the controller's port work,
//!       τ_el,k   the spring's torque J_θᵀF_K (what remains),
//!       τ_d,k    the held dissipative torque (`held_dissipative_torque`),
//!       τ_f,k    the held force-part torque (`held_force_torque`),
//! ```
//!
//! and books, over the run, the controller's port work besides gravity compensation
//! `W_c = Σ (τ_k − g_k)ᵀΔθ_k`, the set-point work `W_s = Σ S_I(x_k, s_{k+1}) − S_I(x_k, s_k)`
//! (the energy the moving set-point puts into the spring at the held pose), and the
//! controller's storage `S_I + T` (spring plus tank). The trajectory audit
//! (`books.controller_passive`) asks
//!
//! ```text
//! Δ(S_I + T) + W_c − W_s ≤ tol        (the sampled counterpart of eq. (20))
//! ```
//!
//! with no allowance for sampling: the energy the held spring creates between samples,
//! `e_k = S_I(x_{k+1}, s_k) − S_I(x_k, s_k) + τ_el,kᵀΔθ_k` (reported as "sampling creates"),
//! must be paid by the controller (its tank) or absorbed (its damping).
//!
//! # Contract (units SI; signs as in the paper: `τ` is the torque the controller applies,
//! positive work `τᵀΔθ` is energy delivered to the robot)
//! - [`SampledController::tick`] writes `τ_k` \[N·m\] and returns a [`TickReport`] whose
//!   `pose` is the regulated frame's pose `x_k` the spring acts on, `impedance_storage` is
//!   `S_I(x_k, s_k)` \[J\] with the spring law in force after the tick, `tank_energy` is `T`
//!   after the tick \[J\] (`NaN` without a tank), `alpha`, `tank_scale`, `rho`, `beta`,
//!   `gamma`, `damping`, `fault` as documented on [`TickReport`] (neutral values — its
//!   `Default` — when the controller has no such part).
//! - [`SampledController::gravity_compensation_into`] writes the `g_k` contained in the
//!   torque just returned (zero if the controller does not compensate gravity).
//! - [`SampledController::held_dissipative_torque`], [`SampledController::held_force_torque`]:
//!   `τ_d,k` and `τ_f,k` of the torque just returned, so that `τ_k − g_k − τ_d,k − τ_f,k` is
//!   the spring's torque (zero vectors when there is no such part).
//! - [`SampledController::spring_storage`]: `S_I(pose, setpoint)` \[J\] with the spring law
//!   held over the interval that starts at the last tick;
//!   [`SampledController::previous_spring_storage`]: with the law of the interval that ended at
//!   the last tick (the same for a constant spring, the default; a variable stiffness must
//!   return the stiffness before the last tick's change).
//! - [`SampledController::tank_ledger`]: the tank's ledger (its `total_in`, `total_out` are
//!   recorded; `balance(T_0)` must equal `tank_energy` for the tank ledger audit), `None`
//!   without one.
//! - [`SampledController::derivative_work`] (provided, `None`): the net work of a force
//!   part's derivative term so far, which the task-energy comparison separates from the
//!   proportional and integral parts' drain.
//!
//! # Allocation and cost
//! The runner calls the methods once per tick through a generic parameter (monomorphised, no
//! `dyn` on the tick); an implementation must not allocate in them (the runner's loop
//! allocates nothing).

use nalgebra::{DefaultAllocator, Dim, Isometry3, OVector};
use phorce_control::{
    ControlledRobot, Measurement, Reference, TickReport, UnifiedController, UnifiedState,
};
use phorce_tanks::Ledger;

use super::RunAllocator;

/// A sampled controller the scenario runner can run and book (see the
/// [module docs](self) for the contract and the books it feeds).
pub trait SampledController<D: Dim>
where
    DefaultAllocator: RunAllocator<D>,
{
    /// The controller's state (its memory between ticks and its workspaces), owned by the
    /// runner.
    type State;

    /// A short name for reports (`metrics.controller`, the summary's `controller`).
    fn name(&self) -> &str;

    /// Whether the controller has a spring whose storage `S_I` enters the books (else
    /// `S_I = 0` and no set-point work is booked).
    fn has_spring(&self) -> bool;

    /// Whether the controller has a tank whose energy `T` enters the books.
    fn has_tank(&self) -> bool;

    /// The state before the first tick (may allocate).
    fn new_state(&self) -> Self::State;

    /// One tick: writes the motor torque `τ_k` into `tau` (held for one period).
    fn tick(
        &self,
        state: &mut Self::State,
        measurement: &Measurement<'_, D>,
        reference: &Reference,
        tau: &mut OVector<f64, D>,
    ) -> TickReport;

    /// The gravity compensation `g_k` in the torque of the last tick, given that tick's
    /// measurement.
    fn gravity_compensation_into(
        &self,
        state: &Self::State,
        measurement: &Measurement<'_, D>,
        g: &mut OVector<f64, D>,
    );

    /// The dissipative torque `τ_d,k` held in the torque of the last tick.
    fn held_dissipative_torque<'s>(&self, state: &'s Self::State) -> &'s OVector<f64, D>;

    /// The force part's torque `τ_f,k` held in the torque of the last tick.
    fn held_force_torque<'s>(&self, state: &'s Self::State) -> &'s OVector<f64, D>;

    /// `S_I(pose, setpoint)` \[J\] with the spring law held from the last tick on.
    fn spring_storage(
        &self,
        state: &Self::State,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
    ) -> f64;

    /// `S_I(pose, setpoint)` \[J\] with the spring law held over the interval that ended at
    /// the last tick (default: [`SampledController::spring_storage`], right for a constant
    /// spring).
    fn previous_spring_storage(
        &self,
        state: &Self::State,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
    ) -> f64 {
        self.spring_storage(state, pose, setpoint)
    }

    /// The tank's ledger (`None` without a tank).
    fn tank_ledger<'s>(&self, state: &'s Self::State) -> Option<&'s Ledger>;

    /// The bad-data ticks handled so far.
    fn faults(&self, state: &Self::State) -> u64;

    /// The net work the force part's derivative term did on the robot so far \[J\], when the
    /// controller has such a term (the default: `None`). The summary's task-energy figures
    /// subtract it from the tank's net drain, so that the drain compared with eqs. (24)-(25)
    /// is that of the proportional and integral parts.
    fn derivative_work(&self, _state: &Self::State) -> Option<f64> {
        None
    }
}

/// The built-in unified controller (Table II's variants) as the runner runs it.
impl<D: Dim> SampledController<D> for UnifiedController<D>
where
    DefaultAllocator: RunAllocator<D>,
{
    type State = UnifiedState<D>;

    fn name(&self) -> &str {
        self.variant().name()
    }

    fn has_spring(&self) -> bool {
        self.variant().has_stiffness()
    }

    fn has_tank(&self) -> bool {
        self.variant().has_tank()
    }

    fn new_state(&self) -> UnifiedState<D> {
        UnifiedState::new(self)
    }

    #[inline]
    fn tick(
        &self,
        state: &mut UnifiedState<D>,
        measurement: &Measurement<'_, D>,
        reference: &Reference,
        tau: &mut OVector<f64, D>,
    ) -> TickReport {
        UnifiedController::tick(self, state, measurement, reference, tau)
    }

    /// Flexible joints: `g(q̄_k) = K(θ_k − q̄_k)` (Sec. III-A) from the measured `θ_k` and the
    /// tick's static equivalent; rigid: the context's `g(q_k)`.
    fn gravity_compensation_into(
        &self,
        state: &UnifiedState<D>,
        measurement: &Measurement<'_, D>,
        g: &mut OVector<f64, D>,
    ) {
        match self.robot() {
            ControlledRobot::Flexible(f) => {
                g.copy_from(measurement.position);
                *g -= state.static_equivalent();
                g.component_mul_assign(f.stiffness());
            }
            ControlledRobot::Rigid(_) | ControlledRobot::RigidWithArmature(_) => {
                g.copy_from(state.context().gravity());
            }
        }
    }

    fn held_dissipative_torque<'s>(&self, state: &'s UnifiedState<D>) -> &'s OVector<f64, D> {
        state.held_dissipative_torque()
    }

    fn held_force_torque<'s>(&self, state: &'s UnifiedState<D>) -> &'s OVector<f64, D> {
        state.held_force_torque()
    }

    fn spring_storage(
        &self,
        _: &UnifiedState<D>,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
    ) -> f64 {
        self.impedance().storage(pose, setpoint)
    }

    fn tank_ledger<'s>(&self, state: &'s UnifiedState<D>) -> Option<&'s Ledger> {
        state.tank().map(|t| t.ledger())
    }

    fn derivative_work(&self, state: &UnifiedState<D>) -> Option<f64> {
        self.wiring().force.map(|_| state.derivative_work())
    }

    fn faults(&self, state: &UnifiedState<D>) -> u64 {
        let f = state.faults();
        f.measurement + f.state + f.kinematics + f.output + f.reference
    }
}
