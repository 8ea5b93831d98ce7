//! Tank limits and initial energy, validated once.

use crate::error::TankError;
use crate::task_energy::TaskEnergy;

/// Refuse a non-finite value.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, TankError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(TankError::NonFinite { field, value })
    }
}

/// Refuse a non-finite or non-positive value.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, TankError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(TankError::NotPositive { field, value })
    }
}

/// Refuse a non-finite or negative value.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, TankError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(TankError::Negative { field, value })
    }
}

/// The limits and the initial energy of a tank (continuous or sampled).
///
/// # Math
///
/// `T_l` is the lower limit of eq. (15) (below it the force part is detached, `α = 0`), `T^u`
/// the upper limit of eq. (13) (above it dissipated energy is no longer stored, `β = 0`).
/// `T_l > 0` is required because the continuous form divides by `x_t = √(2T)` in eqs. (12) and
/// (14); the sampled form does not divide, but keeps the same limits so that the two forms are
/// interchangeable.
///
/// # Units
///
/// Joules.
///
/// # Errors
///
/// [`TankConfig::try_new`] refuses, naming the field: a non-finite value, `T_l <= 0`,
/// `T^u <= T_l`, and an initial energy outside `[T_l, T^u]`.
///
/// # Example
///
/// ```
/// use phorce_tanks::TankConfig;
/// // Table I, simulation: T_l = 1e-3 J, T^u = 20 J, initialised with E_T = 4.232 J.
/// let cfg = TankConfig::try_new(1e-3, 20.0, 4.232).unwrap();
/// assert_eq!(cfg.initial_energy(), 4.232);
/// let err = TankConfig::try_new(-1.0, 20.0, 4.0).unwrap_err();
/// assert_eq!(err.to_string(), "tank.lower_limit must be > 0, got -1");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TankConfig {
    lower_limit: f64,
    upper_limit: f64,
    initial_energy: f64,
}

impl TankConfig {
    /// Validate `0 < T_l < T^u` and `T_l <= T_0 <= T^u` (all finite).
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    pub fn try_new(
        lower_limit: f64,
        upper_limit: f64,
        initial_energy: f64,
    ) -> Result<Self, TankError> {
        let lower = positive("tank.lower_limit", lower_limit)?;
        let upper = finite("tank.upper_limit", upper_limit)?;
        if upper <= lower {
            return Err(TankError::LimitsNotOrdered { lower, upper });
        }
        let t0 = finite("tank.initial_energy", initial_energy)?;
        if !(lower..=upper).contains(&t0) {
            return Err(TankError::InitialEnergyOutOfRange {
                field: "tank.initial_energy",
                value: t0,
                lower,
                upper,
            });
        }
        Ok(Self {
            lower_limit: lower,
            upper_limit: upper,
            initial_energy: t0,
        })
    }

    /// Limits `T_l`, `T^u` and an initial energy from a task-energy estimate:
    /// `T_0 = T_l + margin · E_T`.
    ///
    /// # Math
    ///
    /// The task energy `E_T` (section III-G) is what the force part must *spend*; the tank can
    /// only spend down to `T_l` (eq. (15)), so the usable energy `T_0 − T_l` must be at least
    /// `E_T`. `margin >= 1` covers what the estimate leaves out (damping in the environment,
    /// transients, overshoot of the force PID). The paper initialises `T_0 = E_T` with
    /// `T_l = 10⁻³ J`, which is `margin = 1` up to `T_l`.
    ///
    /// # Errors
    ///
    /// `tank.task_energy_margin` non-finite or `< 1`; then as [`TankConfig::try_new`], with the
    /// initial-energy field named `"tank.initial_energy (T_l + margin * E_T)"` when
    /// `T_l + margin · E_T > T^u`.
    ///
    /// # Example
    ///
    /// ```
    /// use nalgebra::{Matrix3, Vector3};
    /// use phorce_tanks::{ContactStatics, TankConfig, TaskEnergy};
    /// let statics = ContactStatics::try_new(
    ///     Matrix3::from_diagonal_element(1500.0),
    ///     Matrix3::from_diagonal_element(250.0),
    ///     Vector3::new(-0.39, 0.0, 0.5),
    ///     Vector3::new(0.0, 0.0, 0.65),
    /// )
    /// .unwrap();
    /// let task = TaskEnergy::physical_estimate(&statics, &Vector3::new(0.0, 0.0, 5.0)).unwrap();
    /// let cfg = TankConfig::from_task_energy(1e-3, 20.0, &task, 1.5).unwrap();
    /// assert!((cfg.initial_energy() - (1e-3 + 1.5 * task.energy())).abs() < 1e-12);
    /// ```
    pub fn from_task_energy(
        lower_limit: f64,
        upper_limit: f64,
        task: &TaskEnergy,
        margin: f64,
    ) -> Result<Self, TankError> {
        let margin = finite("tank.task_energy_margin", margin)?;
        if margin < 1.0 {
            return Err(TankError::BelowMinimum {
                field: "tank.task_energy_margin",
                min: 1.0,
                value: margin,
            });
        }
        let lower = positive("tank.lower_limit", lower_limit)?;
        let t0 = lower + margin * task.energy();
        match Self::try_new(lower, upper_limit, t0) {
            Err(TankError::InitialEnergyOutOfRange {
                value,
                lower,
                upper,
                ..
            }) => Err(TankError::InitialEnergyOutOfRange {
                field: "tank.initial_energy (T_l + margin * E_T)",
                value,
                lower,
                upper,
            }),
            other => other,
        }
    }

    /// `T_l` \[J\], the lower limit of eq. (15).
    pub fn lower_limit(&self) -> f64 {
        self.lower_limit
    }

    /// `T^u` \[J\], the upper limit of eq. (13).
    pub fn upper_limit(&self) -> f64 {
        self.upper_limit
    }

    /// `T_0` \[J\], the initial tank energy.
    pub fn initial_energy(&self) -> f64 {
        self.initial_energy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_table_one() {
        let c = TankConfig::try_new(1e-3, 20.0, 4.232).unwrap();
        assert_eq!(c.lower_limit(), 1e-3);
        assert_eq!(c.upper_limit(), 20.0);
        assert_eq!(c.initial_energy(), 4.232);
        // The boundaries of the initial range are allowed.
        assert!(TankConfig::try_new(1.0, 2.0, 1.0).is_ok());
        assert!(TankConfig::try_new(1.0, 2.0, 2.0).is_ok());
    }

    #[test]
    fn refuses_with_field_names() {
        let msg = |r: Result<TankConfig, TankError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(TankConfig::try_new(-1.0, 20.0, 4.0)),
            "tank.lower_limit must be > 0, got -1"
        );
        assert_eq!(
            msg(TankConfig::try_new(0.0, 20.0, 4.0)),
            "tank.lower_limit must be > 0, got 0"
        );
        assert_eq!(
            msg(TankConfig::try_new(f64::NAN, 20.0, 4.0)),
            "tank.lower_limit must be finite, got NaN"
        );
        assert_eq!(
            msg(TankConfig::try_new(1.0, f64::INFINITY, 4.0)),
            "tank.upper_limit must be finite, got inf"
        );
        assert_eq!(
            TankConfig::try_new(2.0, 1.0, 1.5),
            Err(TankError::LimitsNotOrdered {
                lower: 2.0,
                upper: 1.0
            })
        );
        assert!(TankConfig::try_new(1.0, 1.0, 1.0).is_err());
        assert_eq!(
            msg(TankConfig::try_new(1.0, 2.0, 3.0)),
            "tank.initial_energy must be in [tank.lower_limit, tank.upper_limit] = [1, 2], got 3"
        );
        assert!(matches!(
            TankConfig::try_new(1.0, 2.0, 0.5),
            Err(TankError::InitialEnergyOutOfRange { value, .. }) if value == 0.5
        ));
    }
}
