//! The energy-tank role of the unified controller.

use core::fmt::Debug;

use nalgebra::{DefaultAllocator, Dim, OVector};
use phorce_tanks::{SampledInput, SampledTank, SampledTankState, TankConfig};

use crate::unified::UnifiedAllocator;

/// The tank role: a sampled energy tank in joint space (eqs. (12)-(15)) that books, each tick,
/// the interval that just ended and grants the force part a share `s_k ∈ [0, 1]` of its request
/// for the next one; the gyrator of eq. (18) ([`phorce_tanks::TankCoupling`]) then carries the
/// granted power.
///
/// A block in this role must be `Send + Sync` to be wired
/// ([`crate::UnifiedController::with_tank`]).
///
/// # Ports
/// A [`Scalar`](phorce_core::port::Scalar) port toward the gyrator (`x_t = √(2T)`); the joint
/// displacement `Δθ` and the held dissipative work arrive in [`SampledInput`].
pub trait TankBlock<D: Dim>: Debug
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// The limits and initial energy.
    fn config(&self) -> &TankConfig;

    /// A fresh state.
    fn initial_state(&self) -> SampledTankState<D>;

    /// One tick: book the interval that just ended, grant the next request
    /// ([`SampledTank::tick_with_flow`]'s contract); `flow` is the port flow `ẋ(t_k)` measured
    /// at this tick (it sets the next interval's displacement bound when the tank derives its
    /// reserve from the measured flow, [`SampledTank::with_measured_reserve`]), `None` on the
    /// safe path of a tick without usable measurements (the fixed bound applies).
    fn tick(
        &self,
        state: &mut SampledTankState<D>,
        input: &SampledInput<'_, D>,
        flow: Option<&OVector<f64, D>>,
    ) -> phorce_tanks::TickReport;
}

impl<D: Dim> TankBlock<D> for SampledTank<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    fn name(&self) -> &'static str {
        "sampled"
    }

    fn config(&self) -> &TankConfig {
        SampledTank::config(self)
    }

    fn initial_state(&self) -> SampledTankState<D> {
        SampledTank::initial_state(self)
    }

    fn tick(
        &self,
        state: &mut SampledTankState<D>,
        input: &SampledInput<'_, D>,
        flow: Option<&OVector<f64, D>>,
    ) -> phorce_tanks::TickReport {
        match flow {
            Some(f) => SampledTank::tick_with_flow(self, state, input, f),
            None => SampledTank::tick(self, state, input),
        }
    }
}

/// The tank in a controller's wiring: the paper's sampled tank, or another block in its role.
#[derive(Clone, Debug)]
pub(crate) enum TankSlot<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// [`SampledTank`] (held by value: its generic buffers need no `Send` proof).
    Sampled(SampledTank<D>),
    /// Another tank block.
    Other(std::sync::Arc<dyn TankBlock<D> + Send + Sync>),
}

impl<D: Dim> TankSlot<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    fn block(&self) -> &dyn TankBlock<D> {
        match self {
            TankSlot::Sampled(t) => t,
            TankSlot::Other(t) => t.as_ref(),
        }
    }
}

impl<D: Dim> TankBlock<D> for TankSlot<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    fn name(&self) -> &'static str {
        self.block().name()
    }

    fn config(&self) -> &TankConfig {
        self.block().config()
    }

    fn initial_state(&self) -> SampledTankState<D> {
        self.block().initial_state()
    }

    fn tick(
        &self,
        state: &mut SampledTankState<D>,
        input: &SampledInput<'_, D>,
        flow: Option<&OVector<f64, D>>,
    ) -> phorce_tanks::TickReport {
        self.block().tick(state, input, flow)
    }
}
