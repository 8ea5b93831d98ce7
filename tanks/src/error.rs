//! The crate's one recoverable error type.
//!
//! Configuration (tank limits, displacement bounds, task-energy inputs) is validated once, at
//! construction, and refused with a [`TankError`] that names the offending field. Outcomes of
//! running a tank (depleted, full, overdrawn, a fault on a tick) are never errors: they are
//! [`TankStatus`](crate::TankStatus) values and ledger entries.

use thiserror::Error;

/// Why a tank or task-energy configuration was refused.
///
/// Every variant names the field (`field`, e.g. `"tank.lower_limit"`) so that a message read in
/// a log points at the configuration entry to fix.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TankError {
    /// A value that must be finite was NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NonFinite {
        /// The configuration field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value that must be strictly positive was not.
    #[error("{field} must be > 0, got {value}")]
    NotPositive {
        /// The configuration field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value that must be non-negative was negative.
    #[error("{field} must be >= 0, got {value}")]
    Negative {
        /// The configuration field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value was below its allowed minimum.
    #[error("{field} must be >= {min}, got {value}")]
    BelowMinimum {
        /// The configuration field.
        field: &'static str,
        /// The smallest allowed value.
        min: f64,
        /// The value given.
        value: f64,
    },
    /// The tank limits are not ordered `0 < T_l < T^u`.
    #[error(
        "tank.upper_limit must be > tank.lower_limit, got upper_limit = {upper} <= lower_limit = {lower}"
    )]
    LimitsNotOrdered {
        /// `T_l` \[J\].
        lower: f64,
        /// `T^u` \[J\].
        upper: f64,
    },
    /// The initial tank energy is outside `[T_l, T^u]`.
    #[error(
        "{field} must be in [tank.lower_limit, tank.upper_limit] = [{lower}, {upper}], got {value}"
    )]
    InitialEnergyOutOfRange {
        /// The configuration field (`"tank.initial_energy"`, or the task-energy initialisation).
        field: &'static str,
        /// The initial energy asked for \[J\].
        value: f64,
        /// `T_l` \[J\].
        lower: f64,
        /// `T^u` \[J\].
        upper: f64,
    },
    /// The initial tank energy is below `T_l` under the eq. (12) reading, whose sampled
    /// guarantee `T_k ≥ T_l` starts from `T_0 ≥ T_l`; only
    /// [`Detach::PaperFig4`](crate::Detach::PaperFig4) allows `T(0) < T_l` (a tank that starts
    /// detached and stays at `T(0)`).
    #[error(
        "{field} = {value} is below tank.lower_limit = {lower}: T(0) < T_l is allowed only \
         with tank.detach = \"paper-fig4\" (a tank that starts detached)"
    )]
    BelowLowerLimit {
        /// The configuration field (`"tank.initial_energy"`).
        field: &'static str,
        /// The initial energy asked for \[J\].
        value: f64,
        /// `T_l` \[J\].
        lower: f64,
    },
    /// A matrix that must be symmetric positive definite (or semidefinite) is not.
    #[error("{field} must be symmetric positive {kind}: {reason}")]
    NotPositiveDefinite {
        /// The configuration field.
        field: &'static str,
        /// `"definite"` or `"semidefinite"`.
        kind: &'static str,
        /// What failed (asymmetry, a non-positive pivot, ...).
        reason: &'static str,
    },
    /// A linear system of the statics has no unique solution.
    #[error("{field} is singular: {reason}")]
    Singular {
        /// The matrix (or combination) that is singular.
        field: &'static str,
        /// Why it matters.
        reason: &'static str,
    },
    /// A vector has the wrong length.
    #[error("wrong size for {field}: expected {expected}, got {got}")]
    WrongSize {
        /// The configuration field.
        field: &'static str,
        /// The expected length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// The impedance-only equilibrium is not in contact with the environment, so the
    /// quasi-static contact estimate does not apply.
    #[error(
        "task_energy: the impedance-only equilibrium is not in contact (normal contact force = {normal_force} N <= 0)"
    )]
    NoImpedanceContact {
        /// The normal contact force at the impedance-only equilibrium \[N\].
        normal_force: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field() {
        let e = TankError::NotPositive {
            field: "tank.lower_limit",
            value: -1.0,
        };
        assert_eq!(e.to_string(), "tank.lower_limit must be > 0, got -1");
        let e = TankError::LimitsNotOrdered {
            lower: 2.0,
            upper: 1.0,
        };
        assert!(e.to_string().contains("tank.upper_limit"));
    }
}
