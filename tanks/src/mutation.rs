//! Deliberately broken behaviours of the sampled tank, for the audits of `phorce-verify`.
//!
//! An audit that cannot fail is worthless (DESIGN.md, "Verification"): `phorce-verify` proves
//! that its audits catch real bugs by running them on controllers with one known defect each
//! and asserting a violation with a counterexample. The defects must sit in the production
//! code path (a copy of the law with the bug would prove nothing about the law), so the tank
//! carries a [`TankMutation`] that it checks with one `match` per tick. The only way to select
//! anything but [`TankMutation::None`] is `SampledTank::with_mutation`, which exists only with
//! the cargo feature `mutants` (off by default, enabled by `phorce-verify`'s
//! dev-dependencies). With [`TankMutation::None`] the behaviour is exactly the documented one.

/// A deliberate defect of the sampled tank (see the [module docs](self)). Not part of the
/// supported API.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TankMutation {
    /// No defect: the documented tank.
    #[default]
    None,
    /// Books the force part's delivered energy one sample late and with the wrong sign: at
    /// tick `k + 1` it books `−E_{k−1}` instead of `E_k = w_kᵀΔx_k`, so a force part that
    /// drains the tank fills it instead.
    LateReversedBooking,
}

impl<D: nalgebra::Dim> crate::SampledTank<D>
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<D>,
{
    /// The tank with a deliberate defect, for the audits (feature `mutants`, see the
    /// [module docs](self)).
    #[cfg(feature = "mutants")]
    #[doc(hidden)]
    pub fn with_mutation(mut self, mutation: TankMutation) -> Self {
        self.mutation = mutation;
        self
    }

    /// The deliberate defect (always [`TankMutation::None`] without the feature `mutants`).
    #[doc(hidden)]
    pub fn mutation(&self) -> TankMutation {
        self.mutation
    }
}
