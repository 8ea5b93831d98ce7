//! PID force tracking, eq. (8): a pure law [`ForcePid`] and its state [`ForcePidState`].
//!
//! # Sign conventions (eqs. (8), (9), (14))
//!
//! `F_ext` is the wrench the environment exerts on the robot and `F_d` its desired value
//! (crate docs). The law returns the three terms **as they appear inside the bracket of
//! eq. (9)**:
//!
//! ```text
//! p = K_p (F_d − F_ext)          proportional
//! d = K_d (Ḟ_d − Ḟ_ext)          derivative (Ḟ_ext filtered, see below)
//! i = K_i h_i,  h_i = ∫ (F_d − F_ext) dt     integral (the paper's h_i, Sec. III-B)
//! ```
//!
//! so that the wrench the force part applies to the robot is `F_f = −(p + d + i)` (the
//! bracket of eq. (8): `K_p(F_ext − F_d) + K_d(Ḟ_ext − Ḟ_d) + K_i∫(F_ext − F_d)`), and
//! `τ_mf = J(q̄)ᵀ F_f` (eq. (8)); eq. (9) is `τ_m = −Jᵀ[p + d + i + K_x x̃ + D_x ẋ]`. When
//! `F_ext` exceeds `F_d` (pushing too hard), `F_f` points along `F_ext`, i.e. away from the
//! environment.
//!
//! For the tank (eqs. (12), (14), (16), (17)): `ẋᵀ d` is the power compared with zero by γ
//! (eq. (16), [`ForcePidTerms::derivative_power`]); with γ = 1 the term `−d` is dissipative
//! and its power `ẋᵀd ≥ 0` is fed to the tank (eq. (12)). The part routed through the tank is
//! `ω x_t = −p − (1 − γ) d − i`, which is what makes eq. (17) equal to eq. (9) when α = 1.
//! (That is the continuous form; the sampled tick of the unified controller takes `γ_k = 0`,
//! the whole `d` through the tank, since a held `d` can do positive work within an interval
//! whatever the sign of `ẋᵀd` at the tick: `DerivativeSwitch::sampled_gamma`.)
//! Note that eq. (14) as printed has `+(1 − γ) K_d (Ḟ_d − Ḟ_ext)`, i.e. `+(1 − γ) d`: with
//! that sign (17) would not reduce to (9) for γ = 0; we read it as a sign slip.
//!
//! # Discretisation (controller period `h`)
//!
//! - Derivative: first-order filtered differentiator `G(s) = s / (τ s + 1)`,
//!   `τ = 1 / (2π f_c)`, discretised by backward Euler:
//!   `y_k = a y_{k−1} + b (u_k − u_{k−1})`, `a = τ/(τ + h)`, `b = 1/(τ + h)`. The pole
//!   `a ∈ [0, 1)` never rings; `f_c = ∞` gives the raw backward difference. The first sample
//!   (and the first good sample after a fault) only primes the filter: `Ḟ_ext = 0`, no kick.
//! - Integral: `h_i,k = clamp(h_i,k−1 + h (F_d,k − F_ext,k), −h_max, h_max)` per component
//!   (backward rectangle, so the current error acts at once; clamping anti-windup).

use nalgebra::Vector6;

use crate::error::ControlError;
use crate::faults::{Fault, FaultCounters, all_finite};
use crate::validate;

/// Parameters of [`ForcePid`]. Diagonal gains are stored as the vector of their diagonal.
///
/// # Default
///
/// Table I (simulation): `K_p = 10 I`, `K_d = 1 I` \[s\], `K_i = 40 I` [1/s], at `h = 1 ms`;
/// `f_c = 50 Hz`; `h_max = 10` [N·s, N·m·s] (the simulation's steady state needs
/// `|h_i,z| = 190 N / 40 s⁻¹ = 4.75 N·s`: the impedance pulls with 1500 N/m · 0.13 m = 195 N
/// when the wall (250 N/m at z = 0.65 m) is pushed with 5 N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePidParams {
    /// Diagonal of `K_p ⪰ 0` [-].
    pub proportional: Vector6<f64>,
    /// Diagonal of `K_d ⪰ 0` \[s\].
    pub derivative: Vector6<f64>,
    /// Diagonal of `K_i ⪰ 0` [1/s].
    pub integral: Vector6<f64>,
    /// Anti-windup limit `h_max > 0` on `|h_i|`, per component [N·s, N·m·s]; `+inf` disables
    /// anti-windup for that component.
    pub integral_limit: Vector6<f64>,
    /// Cut-off frequency `f_c > 0` of the derivative filter \[Hz\]; `+inf` for none.
    pub derivative_cutoff_hz: f64,
    /// Controller period `h > 0` \[s\].
    pub period: f64,
}

impl Default for ForcePidParams {
    fn default() -> Self {
        Self {
            proportional: Vector6::repeat(10.0),
            derivative: Vector6::repeat(1.0),
            integral: Vector6::repeat(40.0),
            integral_limit: Vector6::repeat(10.0),
            derivative_cutoff_hz: 50.0,
            period: 1e-3,
        }
    }
}

/// The three terms of the force PID for one tick (signs: module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePidTerms {
    /// `p = K_p (F_d − F_ext)` [N, N·m].
    pub proportional: Vector6<f64>,
    /// `d = K_d (Ḟ_d − Ḟ_ext)` [N, N·m].
    pub derivative: Vector6<f64>,
    /// `i = K_i h_i` [N, N·m].
    pub integral: Vector6<f64>,
    /// `true` when some component of `h_i` sits at its anti-windup limit.
    pub integral_saturated: bool,
    /// `Some` when bad data disabled the force part for this tick (all terms are zero).
    pub fault: Option<Fault>,
}

impl ForcePidTerms {
    /// All terms zero, with the reason.
    fn disabled(fault: Fault) -> Self {
        Self {
            proportional: Vector6::zeros(),
            derivative: Vector6::zeros(),
            integral: Vector6::zeros(),
            integral_saturated: false,
            fault: Some(fault),
        }
    }

    /// `p + d + i`: the force terms inside the bracket of eq. (9).
    #[must_use]
    pub fn sum(&self) -> Vector6<f64> {
        self.proportional + self.derivative + self.integral
    }

    /// `F_f = −(p + d + i)`: the wrench the force part applies to the robot (eq. (8));
    /// `τ_mf = Jᵀ F_f`.
    #[must_use]
    pub fn wrench(&self) -> Vector6<f64> {
        -self.sum()
    }

    /// `ẋᵀ d = ẋᵀ K_d (Ḟ_d − Ḟ_ext)` \[W\]: γ = 1 in eq. (16) iff this is `≥ 0`.
    #[must_use]
    pub fn derivative_power(&self, twist: &Vector6<f64>) -> f64 {
        twist.dot(&self.derivative)
    }

    /// `true` when the force part is active this tick (no fault).
    #[must_use]
    pub fn is_active(&self) -> bool {
        self.fault.is_none()
    }
}

/// State of the force PID: the integral `h_i`, the derivative filter, and the fault counters.
///
/// One state per controller instance; [`ForcePid::update`] advances it by one period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForcePidState {
    integral: Vector6<f64>,
    last_measured: Vector6<f64>,
    measured_rate: Vector6<f64>,
    primed: bool,
    faults: FaultCounters,
}

impl ForcePidState {
    /// Zero integral, unprimed derivative filter, zero fault counts.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// A state with a given initial integral `h_i` (e.g. for bumpless transfer). Not clamped
    /// here; the next update clamps it.
    #[must_use]
    pub fn with_integral(integral: Vector6<f64>) -> Self {
        Self {
            integral,
            ..Self::default()
        }
    }

    /// The integral `h_i = ∫(F_d − F_ext) dt` [N·s, N·m·s].
    #[must_use]
    pub fn integral(&self) -> &Vector6<f64> {
        &self.integral
    }

    /// The filtered rate of the measured wrench, `Ḟ_ext` [N/s, N·m/s].
    #[must_use]
    pub fn measured_rate(&self) -> &Vector6<f64> {
        &self.measured_rate
    }

    /// How many ticks took the safe path, by kind.
    #[must_use]
    pub fn faults(&self) -> &FaultCounters {
        &self.faults
    }

    /// Clears the integral and the derivative filter (the fault counters are kept).
    pub fn reset(&mut self) {
        let faults = self.faults;
        *self = Self {
            faults,
            ..Self::default()
        };
    }

    fn is_finite(&self) -> bool {
        all_finite(self.integral.as_slice())
            && all_finite(self.last_measured.as_slice())
            && all_finite(self.measured_rate.as_slice())
    }
}

/// PID force tracking law, eq. (8) (immutable; its state is a [`ForcePidState`]).
///
/// # Math
///
/// See the module docs for the terms, their signs and the discretisation.
///
/// # Ports
///
/// Input: the measured wrench `F_ext` and the reference `(F_d, Ḟ_d)`; output: the three terms
/// (the force part of eq. (9)). The terms are returned separately because the tank treats the
/// derivative term through γ (eqs. (12), (14), (16)).
///
/// # Bad data
///
/// A NaN/Inf in `F_ext`, in `(F_d, Ḟ_d)` or in the state disables the force part for that
/// tick: all terms are zero, the fault is counted in the state and reported in the terms. The
/// integral is frozen during the tick (not updated); the derivative filter is re-primed by the
/// next good sample; a non-finite state is reset. Finite inputs that overflow are treated the
/// same way (`NonFiniteOutput`, state not updated). The terms are always finite.
///
/// # Allocation
///
/// None.
///
/// # Example
///
/// ```
/// use nalgebra::Vector6;
/// use phorce_control::{ForcePid, ForcePidParams, ForcePidState};
///
/// let pid = ForcePid::try_new(ForcePidParams::default()).unwrap();
/// let mut state = ForcePidState::new();
/// let f_d = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0); // desired F_ext: 5 N upwards
/// let f_ext = Vector6::new(0.0, 0.0, 32.0, 0.0, 0.0, 0.0); // pushing too hard
/// let terms = pid.update(&mut state, &f_ext, &f_d, &Vector6::zeros());
/// assert!(terms.wrench().z > 0.0); // the force part lifts the end effector
/// assert!((state.integral().z - 1e-3 * (5.0 - 32.0)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcePid {
    kp: Vector6<f64>,
    kd: Vector6<f64>,
    ki: Vector6<f64>,
    limit: Vector6<f64>,
    period: f64,
    filter_pole: f64,
    filter_gain: f64,
}

impl ForcePid {
    /// Validates the parameters and precomputes the filter coefficients.
    ///
    /// # Errors
    ///
    /// [`ControlError::NonFinite`] / [`ControlError::Negative`] naming `force_pid.proportional`,
    /// `force_pid.derivative` or `force_pid.integral`; [`ControlError::OutOfRange`] naming
    /// `force_pid.integral_limit` (each component in `(0, inf]`),
    /// `force_pid.derivative_cutoff_hz` (`(0, inf]`) or `force_pid.period` (`(0, inf)`).
    pub fn try_new(params: ForcePidParams) -> Result<Self, ControlError> {
        validate::non_negative("force_pid.proportional", &params.proportional)?;
        validate::non_negative("force_pid.derivative", &params.derivative)?;
        validate::non_negative("force_pid.integral", &params.integral)?;
        for &l in params.integral_limit.iter() {
            validate::in_half_open(
                "force_pid.integral_limit",
                l,
                0.0,
                f64::INFINITY,
                "(0, inf]",
            )?;
        }
        validate::in_half_open(
            "force_pid.derivative_cutoff_hz",
            params.derivative_cutoff_hz,
            0.0,
            f64::INFINITY,
            "(0, inf]",
        )?;
        validate::positive_finite("force_pid.period", params.period)?;
        let tau = 1.0 / (2.0 * std::f64::consts::PI * params.derivative_cutoff_hz);
        let h = params.period;
        Ok(Self {
            kp: params.proportional,
            kd: params.derivative,
            ki: params.integral,
            limit: params.integral_limit,
            period: h,
            filter_pole: tau / (tau + h),
            filter_gain: 1.0 / (tau + h),
        })
    }

    /// The controller period `h` \[s\].
    #[must_use]
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Advances `state` by one period and returns the three terms for this tick.
    ///
    /// `measured` is `F_ext`, `desired` is `F_d`, `desired_rate` is `Ḟ_d` (zero for a constant
    /// reference). See the type docs for the bad-data path.
    pub fn update(
        &self,
        state: &mut ForcePidState,
        measured: &Vector6<f64>,
        desired: &Vector6<f64>,
        desired_rate: &Vector6<f64>,
    ) -> ForcePidTerms {
        if !state.is_finite() {
            state.reset();
            return self.fault(state, Fault::NonFiniteState);
        }
        if !all_finite(measured.as_slice()) {
            state.primed = false;
            return self.fault(state, Fault::NonFiniteMeasurement);
        }
        if !all_finite(desired.as_slice()) || !all_finite(desired_rate.as_slice()) {
            return self.fault(state, Fault::NonFiniteReference);
        }

        // Candidate next state; committed only if everything is finite.
        let rate = if state.primed {
            state.measured_rate * self.filter_pole
                + (measured - state.last_measured) * self.filter_gain
        } else {
            Vector6::zeros()
        };
        let error = desired - measured;
        let mut integral = state.integral + error * self.period;
        let mut saturated = false;
        for k in 0..6 {
            let l = self.limit[k];
            if integral[k] >= l {
                integral[k] = l;
                saturated = true;
            } else if integral[k] <= -l {
                integral[k] = -l;
                saturated = true;
            }
        }
        let terms = ForcePidTerms {
            proportional: self.kp.component_mul(&error),
            derivative: self.kd.component_mul(&(desired_rate - rate)),
            integral: self.ki.component_mul(&integral),
            integral_saturated: saturated,
            fault: None,
        };
        if !(all_finite(rate.as_slice())
            && all_finite(integral.as_slice())
            && all_finite(terms.sum().as_slice())
            && all_finite(terms.proportional.as_slice())
            && all_finite(terms.derivative.as_slice())
            && all_finite(terms.integral.as_slice()))
        {
            state.primed = false;
            return self.fault(state, Fault::NonFiniteOutput);
        }
        state.measured_rate = rate;
        state.last_measured = *measured;
        state.primed = true;
        state.integral = integral;
        terms
    }

    fn fault(&self, state: &mut ForcePidState, fault: Fault) -> ForcePidTerms {
        state.faults.record(fault);
        ForcePidTerms::disabled(fault)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn e(k: usize, v: f64) -> Vector6<f64> {
        let mut x = Vector6::zeros();
        x[k] = v;
        x
    }

    fn pid(params: ForcePidParams) -> ForcePid {
        ForcePid::try_new(params).unwrap()
    }

    #[test]
    fn validation_names_fields() {
        let mut p = ForcePidParams::default();
        p.integral[3] = -1.0;
        assert_eq!(
            ForcePid::try_new(p).unwrap_err().to_string(),
            "force_pid.integral must be non-negative (component 3 is -1)"
        );
        let mut p = ForcePidParams::default();
        p.integral_limit[0] = 0.0;
        assert_eq!(
            ForcePid::try_new(p).unwrap_err().to_string(),
            "force_pid.integral_limit must be in (0, inf] (got 0)"
        );
        let p = ForcePidParams {
            derivative_cutoff_hz: f64::NAN,
            ..Default::default()
        };
        assert!(matches!(
            ForcePid::try_new(p),
            Err(ControlError::OutOfRange {
                field: "force_pid.derivative_cutoff_hz",
                ..
            })
        ));
        let p = ForcePidParams {
            period: 0.0,
            ..Default::default()
        };
        assert!(ForcePid::try_new(p).is_err());
        let p = ForcePidParams {
            integral_limit: Vector6::repeat(f64::INFINITY),
            derivative_cutoff_hz: f64::INFINITY,
            ..Default::default()
        };
        assert!(ForcePid::try_new(p).is_ok());
    }

    /// Each term has the sign of eqs. (8)/(9): p = K_p(F_d − F_ext), i = K_i h_i with
    /// h_i = Σ h (F_d − F_ext), d = K_d(Ḟ_d − Ḟ_ext); F_f = −(p + d + i).
    #[test]
    fn signs_and_values_of_each_term() {
        let law = pid(ForcePidParams {
            proportional: Vector6::repeat(2.0),
            derivative: Vector6::repeat(0.5),
            integral: Vector6::repeat(3.0),
            derivative_cutoff_hz: f64::INFINITY,
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let f_d = e(2, 5.0);
        let t0 = law.update(&mut s, &e(2, 1.0), &f_d, &e(2, 0.0));
        assert_eq!(t0.derivative, Vector6::zeros()); // priming sample: no derivative kick
        assert_relative_eq!(t0.proportional, e(2, 8.0));
        assert_relative_eq!(t0.integral, e(2, 3.0 * 4.0e-3));
        // F_ext rises by 1 N in 1 ms → Ḟ_ext = 1000 N/s (raw difference); Ḟ_d = 10 N/s.
        let t1 = law.update(&mut s, &e(2, 2.0), &f_d, &e(2, 10.0));
        assert_relative_eq!(state_rate(&s), e(2, 1000.0), epsilon = 1e-9);
        assert_relative_eq!(t1.derivative, e(2, 0.5 * (10.0 - 1000.0)), epsilon = 1e-9);
        assert_relative_eq!(t1.integral, e(2, 3.0 * (4.0e-3 + 3.0e-3)), epsilon = 1e-15);
        assert_relative_eq!(
            t1.wrench(),
            -(t1.proportional + t1.derivative + t1.integral)
        );
        assert!(t1.derivative_power(&e(2, -0.1)) > 0.0);
    }

    fn state_rate(s: &ForcePidState) -> Vector6<f64> {
        *s.measured_rate()
    }

    /// The filtered derivative of a ramp u = c t converges to c (DC gain of s/(τs+1) times
    /// the ramp's slope), with the backward-Euler step response y_k = c (1 − a^k).
    #[test]
    fn filtered_derivative_of_ramp() {
        let law = pid(ForcePidParams {
            derivative_cutoff_hz: 10.0,
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let c = 3.0;
        let tau = 1.0 / (2.0 * std::f64::consts::PI * 10.0);
        let a = tau / (tau + 1e-3);
        for k in 0..=200 {
            law.update(
                &mut s,
                &e(0, c * k as f64 * 1e-3),
                &Vector6::zeros(),
                &Vector6::zeros(),
            );
            let expected = c * (1.0 - a.powi(k));
            assert_relative_eq!(s.measured_rate()[0], expected, epsilon = 1e-9);
        }
        assert!(s.measured_rate()[0] > 0.99 * c);
    }

    #[test]
    fn anti_windup_clamps_and_recovers() {
        let law = pid(ForcePidParams {
            integral_limit: Vector6::repeat(0.01),
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let mut t = law.update(&mut s, &Vector6::zeros(), &e(2, 5.0), &Vector6::zeros());
        for _ in 0..100 {
            t = law.update(&mut s, &Vector6::zeros(), &e(2, 5.0), &Vector6::zeros());
        }
        assert_eq!(s.integral()[2], 0.01);
        assert!(t.integral_saturated);
        assert_relative_eq!(t.integral[2], 40.0 * 0.01);
        // The error reverses: the integral leaves the limit at once (no stored wind-up).
        let t = law.update(&mut s, &e(2, 10.0), &e(2, 5.0), &Vector6::zeros());
        assert_relative_eq!(s.integral()[2], 0.01 - 5e-3, epsilon = 1e-15);
        assert!(!t.integral_saturated);
    }

    #[test]
    fn bad_measurement_disables_force_part_for_the_tick() {
        let law = pid(ForcePidParams::default());
        let mut s = ForcePidState::new();
        law.update(&mut s, &e(2, 1.0), &e(2, 5.0), &Vector6::zeros());
        let before = *s.integral();
        let t = law.update(&mut s, &e(1, f64::NAN), &e(2, 5.0), &Vector6::zeros());
        assert_eq!(t.fault, Some(Fault::NonFiniteMeasurement));
        assert_eq!(t.wrench(), Vector6::zeros());
        assert_eq!(*s.integral(), before);
        assert_eq!(s.faults().measurement, 1);
        // Recovery: the first good sample re-primes the filter (no derivative spike).
        let t = law.update(&mut s, &e(2, 40.0), &e(2, 5.0), &Vector6::zeros());
        assert!(t.is_active());
        assert_eq!(t.derivative, Vector6::zeros());
        let t = law.update(&mut s, &e(2, f64::INFINITY), &e(2, 5.0), &Vector6::zeros());
        assert!(!t.is_active());
        let t = law.update(&mut s, &e(2, 1.0), &e(2, f64::NAN), &Vector6::zeros());
        assert_eq!(t.fault, Some(Fault::NonFiniteReference));
        assert_eq!(s.faults().total(), 3);
    }

    #[test]
    fn bad_state_is_reset_and_counted() {
        let law = pid(ForcePidParams::default());
        let mut s = ForcePidState::with_integral(e(4, f64::NAN));
        let t = law.update(&mut s, &e(2, 1.0), &e(2, 5.0), &Vector6::zeros());
        assert_eq!(t.fault, Some(Fault::NonFiniteState));
        assert_eq!(*s.integral(), Vector6::zeros());
        assert_eq!(s.faults().state, 1);
        assert!(
            law.update(&mut s, &e(2, 1.0), &e(2, 5.0), &Vector6::zeros())
                .is_active()
        );
    }

    #[test]
    fn overflow_is_caught() {
        let law = pid(ForcePidParams {
            integral_limit: Vector6::repeat(f64::INFINITY),
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let t = law.update(&mut s, &e(0, -f64::MAX), &e(0, f64::MAX), &Vector6::zeros());
        assert_eq!(t.fault, Some(Fault::NonFiniteOutput));
        assert_eq!(t.sum(), Vector6::zeros());
        assert!(s.is_finite());
        assert_eq!(s.faults().output, 1);
    }

    /// `ẋᵀd` term by term: (0.5, −1, 2, 0, 0.25, −0.5)·(1, 2, 3, 4, 5, 6)
    /// = 0.5 − 2 + 6 + 0 + 1.25 − 3 = 2.75 W (it decides γ in eq. (16)).
    #[test]
    fn derivative_power_is_the_twist_dot_the_derivative_term() {
        let t = ForcePidTerms {
            proportional: Vector6::repeat(7.0),
            derivative: Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0),
            integral: Vector6::repeat(-9.0),
            integral_saturated: false,
            fault: None,
        };
        let twist = Vector6::new(0.5, -1.0, 2.0, 0.0, 0.25, -0.5);
        assert_eq!(t.derivative_power(&twist), 2.75);
        assert_eq!(t.derivative_power(&-twist), -2.75);
        assert_eq!(t.sum(), Vector6::new(-1.0, 0.0, 1.0, 2.0, 3.0, 4.0));
        assert_eq!(t.wrench(), Vector6::new(1.0, 0.0, -1.0, -2.0, -3.0, -4.0));
    }

    /// Both anti-windup limits, with a period and errors whose sums are exact in binary
    /// (h = 0.25 s, |F_d − F_ext| = 1 N): h_i walks 0.25, 0.5 (= h_max, saturated), 0.5, then
    /// back down 0.25, 0, −0.25, −0.5 (= −h_max, saturated), −0.5, and up again at once.
    #[test]
    fn anti_windup_clamps_at_both_limits() {
        let law = pid(ForcePidParams {
            integral_limit: Vector6::repeat(0.5),
            derivative_cutoff_hz: f64::INFINITY,
            period: 0.25,
            ..Default::default()
        });
        assert_eq!(law.period(), 0.25);
        let mut s = ForcePidState::new();
        let up = e(2, 1.0); // F_d − F_ext = +1 N with F_ext = 0
        let down = e(2, -1.0);
        let z = Vector6::zeros();
        let steps = [
            (up, 0.25, false),
            (up, 0.5, true),
            (up, 0.5, true),
            (down, 0.25, false),
            (down, 0.0, false),
            (down, -0.25, false),
            (down, -0.5, true),
            (down, -0.5, true),
            (up, -0.25, false),
        ];
        for (k, (f_d, h_i, saturated)) in steps.into_iter().enumerate() {
            let t = law.update(&mut s, &z, &f_d, &z);
            assert_eq!(s.integral()[2], h_i, "step {k}");
            assert_eq!(t.integral, e(2, 40.0 * h_i), "step {k}");
            assert_eq!(t.integral_saturated, saturated, "step {k}");
        }
    }

    /// Each component has its own limit, and a state given beyond it (`with_integral`) is
    /// clamped by the next update, on either side.
    #[test]
    fn per_component_limits_and_with_integral() {
        let limits = Vector6::new(1.0, 2.0, 4.0, 8.0, 16.0, f64::INFINITY);
        let law = pid(ForcePidParams {
            integral_limit: limits,
            ..Default::default()
        });
        let start = Vector6::new(3.0, -3.0, 3.0, -3.0, 3.0, -1e6);
        let mut s = ForcePidState::with_integral(start);
        assert_eq!(*s.integral(), start);
        let z = Vector6::zeros();
        let t = law.update(&mut s, &z, &z, &z);
        assert_eq!(*s.integral(), Vector6::new(1.0, -2.0, 3.0, -3.0, 3.0, -1e6));
        assert!(t.integral_saturated);
        assert_eq!(t.integral, *s.integral() * 40.0);
        // Inside every limit: not saturated, and the integral is kept as given.
        let inside = Vector6::new(0.5, -1.5, 3.5, -7.5, 15.5, 1e9);
        let mut s = ForcePidState::with_integral(inside);
        let t = law.update(&mut s, &z, &z, &z);
        assert!(!t.integral_saturated);
        assert_eq!(*s.integral(), inside);
    }

    /// `reset` clears the integral and the filter (the next sample only primes it) but keeps
    /// the fault counts.
    #[test]
    fn reset_keeps_the_fault_counts() {
        let law = pid(ForcePidParams {
            derivative_cutoff_hz: f64::INFINITY,
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let z = Vector6::zeros();
        law.update(&mut s, &e(0, f64::NAN), &z, &z);
        law.update(&mut s, &e(0, 1.0), &e(0, 3.0), &z);
        law.update(&mut s, &e(0, 2.0), &e(0, 3.0), &z);
        assert_ne!(*s.integral(), z);
        assert_ne!(*s.measured_rate(), z);
        s.reset();
        assert_eq!(*s.integral(), z);
        assert_eq!(*s.measured_rate(), z);
        assert_eq!(s.faults().measurement, 1);
        // Unprimed after the reset: a jump of the measurement gives no derivative kick.
        let t = law.update(&mut s, &e(0, 50.0), &e(0, 3.0), &z);
        assert_eq!(t.derivative, z);
    }

    /// A non-finite entry anywhere in the state (integral, last sample, filtered rate) is
    /// found, counted and reset.
    #[test]
    fn every_part_of_the_state_is_checked() {
        let law = pid(ForcePidParams::default());
        let z = Vector6::zeros();
        let bad = e(3, f64::NAN);
        for s0 in [
            ForcePidState {
                integral: bad,
                ..ForcePidState::new()
            },
            ForcePidState {
                last_measured: bad,
                ..ForcePidState::new()
            },
            ForcePidState {
                measured_rate: bad,
                ..ForcePidState::new()
            },
        ] {
            let mut s = s0;
            let t = law.update(&mut s, &e(2, 1.0), &e(2, 5.0), &z);
            assert_eq!(t.fault, Some(Fault::NonFiniteState));
            assert!(s.is_finite());
            assert_eq!(s.faults().state, 1);
        }
    }

    /// A non-finite reference rate alone disables the tick, like a non-finite reference.
    #[test]
    fn non_finite_reference_rate_is_a_reference_fault() {
        let law = pid(ForcePidParams::default());
        let mut s = ForcePidState::new();
        let t = law.update(&mut s, &e(2, 1.0), &e(2, 5.0), &e(5, f64::INFINITY));
        assert_eq!(t.fault, Some(Fault::NonFiniteReference));
        assert_eq!(t.sum(), Vector6::zeros());
        assert_eq!(*s.integral(), Vector6::zeros());
        assert_eq!(s.faults().reference, 1);
    }

    /// Every term finite, their sum not: 0.9·MAX (proportional) + 0.9·MAX (integral,
    /// K_i h = 1) overflows. Caught as `NonFiniteOutput`, state untouched.
    #[test]
    fn overflow_of_the_sum_alone_is_caught() {
        let law = pid(ForcePidParams {
            proportional: Vector6::repeat(1.0),
            derivative: Vector6::zeros(),
            integral: Vector6::repeat(1000.0),
            integral_limit: Vector6::repeat(f64::INFINITY),
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let z = Vector6::zeros();
        let t = law.update(&mut s, &z, &e(1, 0.9 * f64::MAX), &z);
        assert_eq!(t.fault, Some(Fault::NonFiniteOutput));
        assert_eq!(t.sum(), z);
        assert_eq!(*s.integral(), z);
        assert_eq!(s.faults().output, 1);
    }

    /// Closed loop on a static spring environment F_ext = k_e (z − z_w) pushed by the
    /// force part alone (quasi-static: z = z_0 − c F_f): the integral drives F_ext to F_d.
    #[test]
    fn integral_action_removes_steady_state_error() {
        let law = pid(ForcePidParams {
            proportional: Vector6::repeat(0.5),
            derivative: Vector6::zeros(),
            integral: Vector6::repeat(20.0),
            integral_limit: Vector6::repeat(f64::INFINITY),
            ..Default::default()
        });
        let mut s = ForcePidState::new();
        let f_d = e(2, 5.0);
        let mut f_ext = e(2, 32.0);
        for _ in 0..5000 {
            let t = law.update(&mut s, &f_ext, &f_d, &Vector6::zeros());
            // Environment + impedance: F_ext = 32 N − 0.5·F_f,z (a unit-less compliance).
            f_ext = e(2, 32.0 - 0.5 * t.wrench()[2]);
        }
        assert_relative_eq!(f_ext[2], 5.0, epsilon = 1e-6);
    }
}
