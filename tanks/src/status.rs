//! What a tank tick reports: a status and the amounts booked. Outcomes, never errors.

/// The state of a tank after a tick, most severe first when several apply.
///
/// A depleted, full or overdrawn tank is an outcome of running the controller, not an error:
/// the tick always succeeds, and this status (with the [`Ledger`](crate::Ledger) counters)
/// says what happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum TankStatus {
    /// Nothing limited the force part; inflow was stored in full.
    #[default]
    Nominal,
    /// Inflow was refused at the upper limit `T^u` (eq. (13): `β = 0`); the force part is
    /// unaffected.
    Full,
    /// The force part's output was scaled down (`0 < s < 1`) so that the worst-case energy of
    /// the next interval fits in `T − T_l`.
    Limited,
    /// The force part is disabled for the next interval (eq. (15): `α = 0`; zero output,
    /// which delivers zero energy).
    Depleted,
    /// The tank is detached ([`Detach::PaperFig4`](crate::Detach::PaperFig4), `T < T_l`):
    /// zero output and no inflow until it is re-initialised for a new task.
    Detached,
    /// The displacement over the interval just booked exceeded the caller's bound; the actual
    /// exchange was booked (possibly beyond the reservation, see `Ledger::overdraft`).
    Overdrawn,
    /// An input was non-finite or mis-sized; the safe path was taken (worst case charged, no
    /// inflow credited, force part disabled for the next interval).
    Fault,
}

/// What one tick of a [`SampledTank`](crate::SampledTank) booked and decided.
///
/// # Units
///
/// Joules, except `scale` (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickReport {
    /// The most severe status that applies (see [`TankStatus`]).
    pub status: TankStatus,
    /// Tank energy `T_k` after booking the interval that just ended.
    pub energy: f64,
    /// Energy the force part delivered over the interval that just ended, `w_{k−1}ᵀ Δx`
    /// (negative when it absorbed energy); `0` on a displacement fault.
    pub delivered: f64,
    /// Energy stored in the tank from dissipation and returns over that interval.
    pub stored: f64,
    /// Inflow refused at `T^u` over that interval.
    pub refused: f64,
    /// Worst-case energy charged instead of a measurement (displacement fault), else `0`.
    pub charged_on_fault: f64,
    /// Energy paid over that interval for what sampling created (the held spring's excess
    /// and the held damping's injection, `Ledger::charged_for_sampling`).
    pub charged_for_sampling: f64,
    /// What sampling created over that interval that the empty tank could not pay
    /// (`Ledger::unpaid_sampling`): generated energy, reported.
    pub unpaid_sampling: f64,
    /// The scale `s ∈ [0, 1]` applied to the force part's request for the next interval.
    pub scale: f64,
    /// Worst-case energy reserved for the next interval, `Σᵢ |wᵢ| δᵢ` of the released output.
    pub reserved: f64,
    /// Whether the displacement just booked violated the bound.
    pub bound_violated: bool,
    /// Whether inflow was refused at `T^u` (or `T` is at `T^u`).
    pub full: bool,
    /// Whether the tank is detached for the next interval (`Detach::PaperFig4`, `T < T_l`).
    pub detached: bool,
}
