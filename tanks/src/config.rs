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

/// Which reading of the paper's tank law governs what happens below `T_l`.
///
/// # Math
///
/// Eq. (12) as printed charges the tank from the dissipative terms whenever `T ≤ T^u`
/// (eq. (13)), whatever `α` is: below `T_l` (eq. (15), `α = 0`) the force part is cut off but
/// the damping keeps filling the tank, which re-attaches the force part as soon as `T ≥ T_l`
/// again. The paper's text can also be read as detaching the *tank* as a whole:
///
/// - Sec. III-D: "α is responsible for detaching the energy tank from the force/impedance
///   controller if the lower limit of the energy tank `T_l` is reached";
/// - the Fig. 4 caption: "by detaching the controller if passivity is possibly violated
///   (`α = 0`, `γ = 0`) the feedback of external forces is canceled", so `γ = 0` as well: the
///   `K_d` term no longer counts as dissipation charged into the tank (eq. (16)) but travels
///   with the rest of the force part through `ω`, which is off;
/// - Sec. VI: "starting the task after the tank has reached the respective task energy level".
///
/// Read together ([`Detach::PaperFig4`]): once `T < T_l` the tank is disconnected from both
/// ports of eq. (12), the force part (`u_t = 0`) and the dissipative inflow (the `β` channel),
/// so `T` stays where it is. Since a detached tank cannot gain energy, nothing inside the task
/// can bring it back to `T_l`: it is re-attached only by re-initialising it before a new task
/// (Sec. VI), i.e. a fresh state with `T(0) ≥ T_l`. A tank initialised below `T_l` therefore
/// starts detached and stays at `T(0)` for the whole task; this is the one reading under which
/// Table I's `T_l = 1 J` with the same small `T(0)` as Fig. 7(a) fails to regulate, as
/// Fig. 7(b) shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Detach {
    /// Eq. (12) as printed: below `T_l` only the force part is cut off (`α = 0`); the
    /// dissipative inflow keeps charging the tank, which re-attaches at `T ≥ T_l`.
    /// `T(0) ≥ T_l` is required.
    #[default]
    Eq12,
    /// The detach reading of Sec. III-D, the Fig. 4 caption and Sec. VI (see the type's docs):
    /// below `T_l` the tank is detached from the force part and from the dissipative inflow,
    /// with `γ = 0`, until it is re-initialised for a new task. `T(0) < T_l` is allowed (the
    /// tank then starts detached).
    PaperFig4,
}

impl Detach {
    /// The name used in scenario files: `"eq12"` or `"paper-fig4"`.
    pub fn name(self) -> &'static str {
        match self {
            Detach::Eq12 => "eq12",
            Detach::PaperFig4 => "paper-fig4",
        }
    }

    /// The reading named `name` (`"eq12"` or `"paper-fig4"`), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "eq12" => Some(Detach::Eq12),
            "paper-fig4" => Some(Detach::PaperFig4),
            _ => None,
        }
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
/// `T^u <= T_l`, and an initial energy outside `[T_l, T^u]` ([`TankError::BelowLowerLimit`]
/// below `T_l`). [`TankConfig::try_with_detach`] with [`Detach::PaperFig4`] accepts
/// `0 < T(0) < T_l` (a tank that starts detached); `T(0) > 0` keeps the continuous form's
/// `x_t = √(2T)` away from its singularity.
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
    detach: Detach,
}

impl TankConfig {
    /// Validate `0 < T_l < T^u` and `T_l <= T_0 <= T^u` (all finite), under the eq. (12)
    /// reading ([`Detach::Eq12`]).
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    pub fn try_new(
        lower_limit: f64,
        upper_limit: f64,
        initial_energy: f64,
    ) -> Result<Self, TankError> {
        Self::try_with_detach(lower_limit, upper_limit, initial_energy, Detach::Eq12)
    }

    /// Validate `0 < T_l < T^u` and the initial energy under the reading `detach`:
    /// `T_l <= T_0 <= T^u` for [`Detach::Eq12`], `0 < T_0 <= T^u` for [`Detach::PaperFig4`]
    /// (all finite).
    ///
    /// # Errors
    ///
    /// See the type's `# Errors`.
    ///
    /// # Example
    ///
    /// ```
    /// use phorce_tanks::{Detach, TankConfig};
    /// // Fig. 7(b) under the detach reading: T_l = 1 J, the same T(0) = 1e-3 J as Fig. 7(a).
    /// let cfg = TankConfig::try_with_detach(1.0, 20.0, 1e-3, Detach::PaperFig4).unwrap();
    /// assert_eq!(cfg.detach(), Detach::PaperFig4);
    /// assert!(TankConfig::try_with_detach(1.0, 20.0, 1e-3, Detach::Eq12).is_err());
    /// ```
    pub fn try_with_detach(
        lower_limit: f64,
        upper_limit: f64,
        initial_energy: f64,
        detach: Detach,
    ) -> Result<Self, TankError> {
        let lower = positive("tank.lower_limit", lower_limit)?;
        let upper = finite("tank.upper_limit", upper_limit)?;
        if upper <= lower {
            return Err(TankError::LimitsNotOrdered { lower, upper });
        }
        let t0 = finite("tank.initial_energy", initial_energy)?;
        if t0 > upper || (detach == Detach::PaperFig4 && t0 <= 0.0) {
            return Err(TankError::InitialEnergyOutOfRange {
                field: "tank.initial_energy",
                value: t0,
                lower: if detach == Detach::PaperFig4 {
                    0.0
                } else {
                    lower
                },
                upper,
            });
        }
        if t0 < lower && detach == Detach::Eq12 {
            return Err(TankError::BelowLowerLimit {
                field: "tank.initial_energy",
                value: t0,
                lower,
            });
        }
        Ok(Self {
            lower_limit: lower,
            upper_limit: upper,
            initial_energy: t0,
            detach,
        })
    }

    /// The same limits and initial energy under the reading `detach`.
    ///
    /// # Errors
    ///
    /// As [`TankConfig::try_with_detach`] (switching to [`Detach::Eq12`] refuses a
    /// `T(0) < T_l`).
    pub fn with_detach(self, detach: Detach) -> Result<Self, TankError> {
        Self::try_with_detach(
            self.lower_limit,
            self.upper_limit,
            self.initial_energy,
            detach,
        )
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

    /// The reading of the tank law below `T_l`.
    pub fn detach(&self) -> Detach {
        self.detach
    }

    /// Whether the tank starts detached: `T_0 < T_l` (possible under [`Detach::PaperFig4`]
    /// only).
    pub fn starts_detached(&self) -> bool {
        self.initial_energy < self.lower_limit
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
            Err(TankError::BelowLowerLimit { value, .. }) if value == 0.5
        ));
        assert_eq!(
            msg(TankConfig::try_new(1.0, 2.0, 0.5)),
            "tank.initial_energy = 0.5 is below tank.lower_limit = 1: T(0) < T_l is allowed \
             only with tank.detach = \"paper-fig4\" (a tank that starts detached)"
        );
    }

    #[test]
    fn detach_reading_allows_a_start_below_the_lower_limit_only() {
        // Fig. 7(b) under the detach reading: T_l = 1 J, T(0) = 1e-3 J.
        let c = TankConfig::try_with_detach(1.0, 20.0, 1e-3, Detach::PaperFig4).unwrap();
        assert!(c.starts_detached());
        assert_eq!(c.detach().name(), "paper-fig4");
        // The same numbers under eq. (12) are refused, and switching reading re-validates.
        assert!(matches!(
            c.with_detach(Detach::Eq12),
            Err(TankError::BelowLowerLimit { .. })
        ));
        // T(0) must stay positive (x_t = sqrt(2T) of the continuous form) and <= T^u.
        for t0 in [0.0, -1.0, 20.5] {
            assert!(matches!(
                TankConfig::try_with_detach(1.0, 20.0, t0, Detach::PaperFig4),
                Err(TankError::InitialEnergyOutOfRange { .. })
            ));
        }
        // At or above T_l both readings agree on what is valid.
        for t0 in [1.0, 4.232, 20.0] {
            let a = TankConfig::try_with_detach(1.0, 20.0, t0, Detach::PaperFig4).unwrap();
            assert!(!a.starts_detached());
            assert!(a.with_detach(Detach::Eq12).is_ok());
        }
        assert_eq!(Detach::from_name("eq12"), Some(Detach::Eq12));
        assert_eq!(Detach::from_name("paper-fig4"), Some(Detach::PaperFig4));
        assert_eq!(Detach::from_name("fig4"), None);
        assert_eq!(
            TankConfig::try_new(1.0, 2.0, 1.5).unwrap().detach(),
            Detach::Eq12
        );
    }
}
