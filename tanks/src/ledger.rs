//! The tank's ledger: every joule in, out and refused, with compensated sums.

/// A running sum with Neumaier's compensation, so that a ledger of 10⁶ ticks stays exact to a
/// few ulps of its largest term instead of drifting by `n · ε`.
///
/// # Allocation
///
/// None; `Copy`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CompensatedSum {
    sum: f64,
    compensation: f64,
}

impl CompensatedSum {
    /// The empty sum.
    pub const ZERO: Self = Self {
        sum: 0.0,
        compensation: 0.0,
    };

    /// Add `x` (Neumaier's variant of Kahan summation).
    #[inline]
    pub fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.compensation += (self.sum - t) + x;
        } else {
            self.compensation += (x - t) + self.sum;
        }
        self.sum = t;
    }

    /// The compensated value of the sum.
    #[inline]
    pub fn value(&self) -> f64 {
        self.sum + self.compensation
    }
}

/// Where the tank's energy came from and went, accumulated over a run.
///
/// # Math
///
/// The ledger identity, checked by the tests after every tick,
///
/// ```text
/// T_k = T_0 + total_in − total_out − total_refused
/// total_refused = refused_at_upper + refused_detached
/// total_in  = from_dissipation + returned_by_force_part
/// total_out = to_force_part + charged_on_fault + charged_for_sampling
/// ```
///
/// holds to round-off because the tank updates `T` with exactly the amounts it books here.
/// The remaining entries are informational (they are not energy that entered or left the
/// tank): `withheld_at_lower` is the energy the force part *asked* for but was not released at
/// the lower limit (eq. (15) and the reservation of the sampled tank), `injected_by_dissipation`
/// the energy that a held (zero-order-hold) dissipative effort put *into* the robot over an
/// interval (a negative dissipation; the tank pays it, within `charged_for_sampling`, see
/// [`SampledTank`](crate::SampledTank)), `unpaid_sampling` the part of what sampling created
/// that the tank could not pay (it was empty), and `overdraft` the part of the force part's
/// delivery that exceeded the reservation because the caller's displacement bound was violated.
///
/// # Units
///
/// Joules; counters are tick counts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Ledger {
    /// Energy offered by the dissipative terms (β channel of eq. (12)), before refusal.
    pub from_dissipation: CompensatedSum,
    /// Energy the force part absorbed from the robot and returned to the tank, before refusal.
    pub returned_by_force_part: CompensatedSum,
    /// Energy delivered to the robot by the force part (the `u_t` channel of eq. (12)).
    pub to_force_part: CompensatedSum,
    /// Worst-case energy charged for intervals whose exchange could not be measured (a
    /// non-finite or mis-sized displacement): the tank never over-states what it holds.
    pub charged_on_fault: CompensatedSum,
    /// Energy paid for what sampling created (see [`SampledTank`](crate::SampledTank)): the
    /// held impedance spring's excess over its port work (`SampledInput::sampling`) and the
    /// energy held dissipative efforts injected (`injected_by_dissipation`), so that the held
    /// efforts and the tank together are passive at the sample level.
    pub charged_for_sampling: CompensatedSum,
    /// Inflow refused at the upper limit `T^u` (eq. (13), `β = 0`).
    pub refused_at_upper: CompensatedSum,
    /// Inflow refused because the tank was detached ([`Detach::PaperFig4`](crate::Detach)
    /// below `T_l`): the dissipative terms still dissipate in the robot, the tank does not
    /// store it.
    pub refused_detached: CompensatedSum,
    /// The work the force part's withheld share would have done (informational):
    /// `Σ (request_k − released_k)ᵀΔθ_k` over the ticks the tank rationed. Negative when the
    /// withheld share would have returned energy (a damping-like term in the request).
    pub withheld_at_lower: CompensatedSum,
    /// Energy injected into the robot by held dissipative efforts (informational: it is paid
    /// within `charged_for_sampling`).
    pub injected_by_dissipation: CompensatedSum,
    /// What sampling created that the tank could not pay, its energy being exhausted
    /// (informational: energy the held efforts generated, which a trajectory audit counts as
    /// such).
    pub unpaid_sampling: CompensatedSum,
    /// Ticks on which part of what sampling created went unpaid.
    pub unpaid_ticks: u64,
    /// Delivery in excess of the reservation, booked when the displacement bound was violated
    /// (already included in `to_force_part`; informational).
    pub overdraft: CompensatedSum,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks on which the force part was disabled (`α = 0`).
    pub depleted_ticks: u64,
    /// Ticks on which the output was scaled down by the reservation (`0 < s < 1`).
    pub limited_ticks: u64,
    /// Ticks on which inflow was refused at `T^u`.
    pub full_ticks: u64,
    /// Intervals whose displacement exceeded the caller's bound.
    pub bound_violations: u64,
    /// The largest `|Δxᵢ| / δᵢ` booked so far (`> 1` exactly when a bound was violated; an
    /// axis with `δᵢ = 0` and `Δxᵢ ≠ 0` counts as `∞`): how far the worst excess went.
    pub max_bound_ratio: f64,
    /// Ticks on which the tank was detached (`Detach::PaperFig4` below `T_l`).
    pub detached_ticks: u64,
    /// Ticks on which the force part was switched on or off (the scale went from `0` to
    /// `> 0` or back): the chattering of [`Release::HardSwitch`](crate::Release) near `T_l`.
    pub switches: u64,
    /// Ticks whose input was non-finite or mis-sized (handled by the safe path).
    pub faults: u64,
}

impl Ledger {
    /// Total energy booked in: `from_dissipation + returned_by_force_part` \[J\].
    pub fn total_in(&self) -> f64 {
        self.from_dissipation.value() + self.returned_by_force_part.value()
    }

    /// Total energy booked out: `to_force_part + charged_on_fault + charged_for_sampling` \[J\].
    pub fn total_out(&self) -> f64 {
        self.to_force_part.value()
            + self.charged_on_fault.value()
            + self.charged_for_sampling.value()
    }

    /// Total inflow refused, at `T^u` and while detached \[J\].
    pub fn total_refused(&self) -> f64 {
        self.refused_at_upper.value() + self.refused_detached.value()
    }

    /// The energy the ledger says the tank holds: `T_0 + in − out − refused` \[J\].
    pub fn balance(&self, initial_energy: f64) -> f64 {
        initial_energy + self.total_in() - self.total_out() - self.total_refused()
    }

    /// The scale of the booked amounts, `T_0 + in + out + refused` \[J\], against which the
    /// round-off of the identity is measured.
    pub fn magnitude(&self, initial_energy: f64) -> f64 {
        initial_energy.abs() + self.total_in().abs() + self.total_out().abs() + self.total_refused()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_beats_naive_summation() {
        let mut c = CompensatedSum::ZERO;
        let mut naive = 0.0_f64;
        c.add(1.0);
        naive += 1.0;
        for _ in 0..1_000_000 {
            c.add(1e-16);
            naive += 1e-16;
        }
        // Naive summation loses every 1e-16 against 1.0; the compensated sum keeps them.
        assert_eq!(naive, 1.0);
        assert!((c.value() - (1.0 + 1e-10)).abs() < 1e-20);
    }

    #[test]
    fn balance_is_the_identity() {
        let mut l = Ledger::default();
        l.from_dissipation.add(2.0);
        l.returned_by_force_part.add(0.5);
        l.to_force_part.add(1.0);
        l.charged_on_fault.add(0.25);
        l.charged_for_sampling.add(0.5);
        l.refused_at_upper.add(0.125);
        l.refused_detached.add(0.0625);
        // Informational entries do not enter the identity.
        l.injected_by_dissipation.add(8.0);
        l.unpaid_sampling.add(16.0);
        assert_eq!(l.total_in(), 2.5);
        assert_eq!(l.total_out(), 1.75);
        assert_eq!(l.total_refused(), 0.1875);
        assert_eq!(l.balance(1.0), 1.0 + 2.5 - 1.75 - 0.1875);
        assert_eq!(l.magnitude(1.0), 1.0 + 2.5 + 1.75 + 0.1875);
    }
}
