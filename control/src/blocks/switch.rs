//! The switch `γ` of eq. (16): where the derivative term `K_d(Ḟ_d − Ḟ_ext)` goes.

use core::fmt::Debug;

/// The derivative-switch role: `γ ∈ [0, 1]` for the derivative power `ẋᵀK_d(Ḟ_d − Ḟ_ext)`.
/// The share `γ` of the derivative term acts directly on the robot and its power is offered to
/// the tank as dissipated; the share `1 − γ` goes through the tank (eqs. (14), (17)).
pub trait DerivativeSwitch: Debug + Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// `γ` for the derivative power `derivative_power` \[W\].
    fn gamma(&self, derivative_power: f64) -> f64;
}

/// The paper's switch, eq. (16): `γ = 1` when `ẋᵀK_d(Ḟ_d − Ḟ_ext) ≥ 0` (the term dissipates),
/// else `0` ([`phorce_tanks::gamma`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassivitySwitch;

impl DerivativeSwitch for PassivitySwitch {
    fn name(&self) -> &'static str {
        "eq16"
    }

    fn gamma(&self, derivative_power: f64) -> f64 {
        phorce_tanks::gamma(derivative_power)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_switch_passes_only_dissipating_derivative_power() {
        assert_eq!(PassivitySwitch.gamma(0.5), 1.0);
        assert_eq!(PassivitySwitch.gamma(-0.5), 0.0);
    }
}
