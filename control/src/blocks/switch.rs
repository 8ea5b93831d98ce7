//! The switch `γ` of eq. (16): where the derivative term `K_d(Ḟ_d − Ḟ_ext)` goes.

use core::fmt::Debug;

/// The derivative-switch role: `γ ∈ [0, 1]` for the derivative power `ẋᵀK_d(Ḟ_d − Ḟ_ext)`.
/// The share `γ` of the derivative term acts directly on the robot and its power is offered to
/// the tank as dissipated; the share `1 − γ` goes through the tank (eqs. (14), (17)).
pub trait DerivativeSwitch: Debug + Send + Sync {
    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// `γ` for the derivative power `derivative_power` \[W\], in the continuous form
    /// ([`UnifiedController::evaluate_continuous`](crate::UnifiedController::evaluate_continuous)).
    fn gamma(&self, derivative_power: f64) -> f64;

    /// `γ_k` for the sampled tick ([`UnifiedController::tick`](crate::UnifiedController::tick),
    /// zero-order hold), given the derivative power `ẋ_kᵀK_d(Ḟ_d − Ḟ_ext)_k` at the tick
    /// \[W\]. By default `0`: the whole derivative term goes through the tank.
    ///
    /// # Math
    ///
    /// Eq. (16) is a continuous-time test: `γ = 1` routes the derivative term around the tank
    /// because its power is then dissipative at every instant. Under zero-order hold the term
    /// `d_k` is held over `[t_k, t_{k+1})` and its work there, `−d_kᵀΔx_k`, has no sign that
    /// the power at `t_k` fixes: a large held term reverses the motion within the interval and
    /// then injects energy (Table II's free motion: the sensed 10 N push released at 2.5 s
    /// gives, through the 50 Hz filtered difference, `K_d Ḟ_ext` up to 2.4 kN, decaying over a
    /// few ticks, with `γ = 1` by eq. (16); the held terms injected 1.11 J, which the tank, at
    /// 15 mJ, could not pay). Around the tank
    /// nothing reserves that injection; through the tank (`γ_k = 0`) its worst case is
    /// reserved like the rest of the force part's request (`phorce_tanks::SampledTank`), and
    /// what it dissipates is still credited to the tank exactly, as energy the force part
    /// returned. So the sampled tick loses no tank inflow by `γ_k = 0`; it loses only the
    /// derivative's action while the tank cannot pay for it, which is the action that created
    /// energy. A block that returns more than 0 here routes that share around the tank's
    /// reservation; the trajectory audit books what it injects as sampling energy.
    fn sampled_gamma(&self, derivative_power: f64) -> f64 {
        let _ = derivative_power;
        0.0
    }
}

/// The paper's switch, eq. (16): `γ = 1` when `ẋᵀK_d(Ḟ_d − Ḟ_ext) ≥ 0` (the term dissipates),
/// else `0` ([`phorce_tanks::gamma`]), in the continuous form; in the sampled tick `γ_k = 0`
/// ([`DerivativeSwitch::sampled_gamma`]'s default and its reason).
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
        // Under zero-order hold the derivative goes through the tank, whatever its power.
        assert_eq!(PassivitySwitch.sampled_gamma(0.5), 0.0);
        assert_eq!(PassivitySwitch.sampled_gamma(-0.5), 0.0);
    }
}
