//! The continuous energy tank of eqs. (12)-(16): state `x_t`, energy `T = ½ x_t²`.
//!
//! # Math
//!
//! ```text
//! ẋ_t = (β / x_t) (ẋᵀ D_x ẋ + γ ẋᵀ K_d (Ḟ_d − Ḟ_ext)) + u_t,   u_t = −ωᵀ ẋ        (12)
//! β   = 1 if T ≤ T^u, else 0                                                      (13)
//! ω   = (α / x_t) (K_p (F_ext − F_d) − (1 − γ) K_d (Ḟ_d − Ḟ_ext) − K_i h_i)        (14)
//! α   = 1 if T ≥ T_l, else 0                                                      (15)
//! γ   = 1 if ẋᵀ K_d (Ḟ_d − Ḟ_ext) ≥ 0, else 0                                     (16)
//! ```
//!
//! so that `Ṫ = x_t ẋ_t = β (ẋᵀD_xẋ + γ ẋᵀK_d(Ḟ_d − Ḟ_ext)) − x_t ωᵀẋ`: the tank is filled by
//! what the damping and the dissipative half of the derivative term absorb, and drained by
//! the power `ẋᵀ(ω x_t)` that the force part, whose wrench on the robot is `ω x_t` (eq. (17),
//! coupled through the gyrator of eq. (18)), delivers.
//!
//! **Sign of the derivative term in eq. (14).** The paper prints `+ (1 − γ) K_d (Ḟ_d − Ḟ_ext)`.
//! The unified law (9) applies `−K_d(Ḟ_d − Ḟ_ext)` to the robot, and (17) moves `γ` of it into
//! the dissipative channel (`+γK_d(…)` inside the bracket of `−τ'_m`); for (17) to reproduce (9)
//! when `γ = 0` the force part must carry `−(1 − γ) K_d(Ḟ_d − Ḟ_ext)`. We implement that sign
//! (the passivity argument (20) does not depend on it) and test that `ω x_t` plus the
//! dissipative part equals the force part of (9) for both values of `γ`.
//!
//! `T_l > 0` is required (validated by [`TankConfig`]) because of the `1/x_t` in (12) and (14).
//! For `x_t ≤ 0` or non-finite, outside the form's domain, the evaluation takes a documented
//! safe path: `α = 0`, `ω = 0`, `ẋ_t = 0`, and [`ContinuousEval::in_domain`] is `false`.
//!
//! # Ports
//!
//! The force part's port (dimension `D`, 6 in the paper: wrench / twist, linear part first) and
//! the tank's scalar port (effort `u_t`, flow `y_t = x_t`), joined by the modulated gyrator of
//! eq. (18) with modulus `ω`.
//!
//! # Allocation
//!
//! [`ContinuousTank::evaluate_into`] writes `ω` into a caller-owned vector; it never allocates.

use nalgebra::{DefaultAllocator, Dim, OVector, allocator::Allocator};

use crate::config::TankConfig;

/// `T = ½ x_t²` \[J\].
pub fn energy_of_state(x_t: f64) -> f64 {
    0.5 * x_t * x_t
}

/// `x_t = √(2T)`, the positive root (the tank state of a given energy).
pub fn state_of_energy(energy: f64) -> f64 {
    (2.0 * energy.max(0.0)).sqrt()
}

/// Eq. (16): `γ = 1` if `ẋᵀ K_d (Ḟ_d − Ḟ_ext) ≥ 0`, else `0`.
///
/// `kd_power` is `ẋᵀ K_d (Ḟ_d − Ḟ_ext)` \[W\]. A NaN gives `0` (the force part then carries the
/// term, through the tank).
pub fn gamma(kd_power: f64) -> f64 {
    if kd_power >= 0.0 { 1.0 } else { 0.0 }
}

/// The continuous tank law (eqs. (12)-(16)): an immutable description of the limits.
///
/// # Example
///
/// ```
/// use phorce_tanks::{ContinuousTank, TankConfig};
/// let tank = ContinuousTank::new(TankConfig::try_new(1e-3, 20.0, 4.232).unwrap());
/// assert_eq!(tank.alpha(1e-3), 1.0); // eq. (15): T ≥ T_l
/// assert_eq!(tank.alpha(5e-4), 0.0);
/// assert_eq!(tank.beta(20.0), 1.0); // eq. (13): T ≤ T^u
/// assert_eq!(tank.beta(20.1), 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousTank {
    config: TankConfig,
}

/// The state of a [`ContinuousTank`]: `x_t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousTankState {
    /// The tank state `x_t` \[√J\]; `T = ½ x_t²`.
    pub x_t: f64,
}

impl ContinuousTankState {
    /// `T = ½ x_t²` \[J\].
    pub fn energy(&self) -> f64 {
        energy_of_state(self.x_t)
    }
}

/// The signals eqs. (12)-(16) need, as effort-space vectors of the force part's port.
#[derive(Debug, Clone, Copy)]
pub struct ContinuousInput<'a, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// The port flow `ẋ` (twist) \[m/s, rad/s\].
    pub velocity: &'a OVector<f64, D>,
    /// `ẋᵀ D_x ẋ` \[W\], the damping power (≥ 0 for `D_x ⪰ 0`).
    pub damping_power: f64,
    /// `K_p (F_ext − F_d)` \[N, Nm\].
    pub proportional: &'a OVector<f64, D>,
    /// `K_d (Ḟ_d − Ḟ_ext)` \[N, Nm\].
    pub derivative: &'a OVector<f64, D>,
    /// `K_i h_i` with `h_i = ∫(F_d − F_ext)` \[N, Nm\].
    pub integral: &'a OVector<f64, D>,
}

/// The value of eqs. (12)-(16) at one state and input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousEval {
    /// `α` of eq. (15).
    pub alpha: f64,
    /// `β` of eq. (13).
    pub beta: f64,
    /// `γ` of eq. (16).
    pub gamma: f64,
    /// The power the dissipative terms offer the tank, `ẋᵀD_xẋ + γ ẋᵀK_d(Ḟ_d − Ḟ_ext)` \[W\].
    pub dissipation_power: f64,
    /// The tank input `u_t = −ωᵀẋ` of eq. (12).
    pub u_t: f64,
    /// `ẋ_t` of eq. (12).
    pub x_t_dot: f64,
    /// `Ṫ = x_t ẋ_t = β · dissipation_power + x_t u_t` \[W\].
    pub energy_rate: f64,
    /// Whether `x_t > 0` and finite (inside the form's domain); if not, everything above is
    /// the safe path (`α = 0`, rates zero).
    pub in_domain: bool,
}

impl ContinuousTank {
    /// A continuous tank with the validated limits of `config` (`T_l > 0` is guaranteed).
    pub fn new(config: TankConfig) -> Self {
        Self { config }
    }

    /// The limits and initial energy.
    pub fn config(&self) -> &TankConfig {
        &self.config
    }

    /// The initial state `x_t(0) = √(2 T_0)`.
    pub fn initial_state(&self) -> ContinuousTankState {
        ContinuousTankState {
            x_t: state_of_energy(self.config.initial_energy()),
        }
    }

    /// Eq. (13): `β = 1` if `T ≤ T^u`, else `0` (NaN gives `0`).
    pub fn beta(&self, energy: f64) -> f64 {
        if energy <= self.config.upper_limit() {
            1.0
        } else {
            0.0
        }
    }

    /// Eq. (15): `α = 1` if `T ≥ T_l`, else `0` (NaN gives `0`).
    pub fn alpha(&self, energy: f64) -> f64 {
        if energy >= self.config.lower_limit() {
            1.0
        } else {
            0.0
        }
    }

    /// Eqs. (12)-(16) at `x_t`: writes the modulus `ω` (eq. (14)) into `omega` and returns the
    /// gates and rates.
    ///
    /// # Math
    ///
    /// See the module docs (and its note on the sign of the derivative term of (14)).
    ///
    /// # Allocation
    ///
    /// None. No panic for finite or non-finite data; vector sizes must agree (checked by the
    /// type for fixed `D`, a programmer error for `Dyn`).
    pub fn evaluate_into<D: Dim>(
        &self,
        x_t: f64,
        input: &ContinuousInput<'_, D>,
        omega: &mut OVector<f64, D>,
    ) -> ContinuousEval
    where
        DefaultAllocator: Allocator<D>,
    {
        let in_domain = x_t.is_finite() && x_t > 0.0;
        if !in_domain {
            omega.fill(0.0);
            return ContinuousEval {
                alpha: 0.0,
                beta: 0.0,
                gamma: 0.0,
                dissipation_power: 0.0,
                u_t: 0.0,
                x_t_dot: 0.0,
                energy_rate: 0.0,
                in_domain,
            };
        }
        let energy = energy_of_state(x_t);
        let alpha = self.alpha(energy);
        let beta = self.beta(energy);
        let kd_power = input.velocity.dot(input.derivative);
        let g = gamma(kd_power);
        let dissipation_power = input.damping_power + g * kd_power;
        // eq. (14), with the derivative sign consistent with (9) and (17).
        let k = alpha / x_t;
        for i in 0..omega.len() {
            omega[i] =
                k * (input.proportional[i] - (1.0 - g) * input.derivative[i] - input.integral[i]);
        }
        let u_t = -omega.dot(input.velocity);
        let x_t_dot = beta / x_t * dissipation_power + u_t;
        ContinuousEval {
            alpha,
            beta,
            gamma: g,
            dissipation_power,
            u_t,
            x_t_dot,
            energy_rate: x_t * x_t_dot,
            in_domain,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector6;

    fn tank() -> ContinuousTank {
        ContinuousTank::new(TankConfig::try_new(1e-3, 20.0, 4.232).unwrap())
    }

    #[test]
    fn energy_and_state_are_inverse() {
        assert_eq!(energy_of_state(2.0), 2.0);
        assert_relative_eq!(state_of_energy(energy_of_state(3.7)), 3.7, epsilon = 1e-15);
        assert_relative_eq!(tank().initial_state().energy(), 4.232, epsilon = 1e-14);
    }

    #[test]
    fn gates_follow_eqs_13_15_16() {
        let t = tank();
        assert_eq!(t.beta(f64::NAN), 0.0);
        assert_eq!(t.alpha(f64::NAN), 0.0);
        assert_eq!(gamma(0.0), 1.0);
        assert_eq!(gamma(-1e-12), 0.0);
        assert_eq!(gamma(f64::NAN), 0.0);
    }

    fn input<'a>(
        v: &'a Vector6<f64>,
        p: &'a Vector6<f64>,
        d: &'a Vector6<f64>,
        i: &'a Vector6<f64>,
    ) -> ContinuousInput<'a, nalgebra::U6> {
        ContinuousInput {
            velocity: v,
            damping_power: 0.3,
            proportional: p,
            derivative: d,
            integral: i,
        }
    }

    #[test]
    fn force_part_plus_dissipative_part_is_eq_9() {
        let t = tank();
        let v = Vector6::new(0.1, -0.2, 0.3, 0.0, 0.05, -0.1);
        let p = Vector6::new(1.0, 2.0, -3.0, 0.1, 0.2, 0.3);
        let i = Vector6::new(-0.5, 0.4, 0.3, 0.2, -0.1, 0.0);
        let x_t = 2.0;
        for d in [v * 3.0, v * -3.0] {
            let mut omega = Vector6::zeros();
            let e = t.evaluate_into(x_t, &input(&v, &p, &d, &i), &mut omega);
            // Force part on the robot (eq. 17): ω x_t; dissipative part: −γ K_d(Ḟ_d − Ḟ_ext).
            let total = omega * x_t - d * e.gamma;
            // Eq. (9)'s force part: −K_p(F_d − F_ext) − K_d(Ḟ_d − Ḟ_ext) − K_i h_i.
            let eq9 = p - d - i;
            assert_relative_eq!(total, eq9, epsilon = 1e-14);
        }
    }

    #[test]
    fn energy_rate_is_power_balance_of_eq_20() {
        // Ṫ = β(ẋᵀD_xẋ + γ ẋᵀK_d(…)) − ẋᵀ(ω x_t): what the tank gains is what the dissipative
        // part absorbed minus what the force part delivered.
        let t = tank();
        let v = Vector6::new(0.1, -0.2, 0.3, 0.0, 0.05, -0.1);
        let p = Vector6::new(1.0, 2.0, -3.0, 0.1, 0.2, 0.3);
        let d = v * 2.0;
        let i = Vector6::repeat(0.1);
        let x_t = 1.5;
        let mut omega = Vector6::zeros();
        let e = t.evaluate_into(x_t, &input(&v, &p, &d, &i), &mut omega);
        assert_eq!(e.gamma, 1.0);
        let delivered = (omega * x_t).dot(&v);
        assert_relative_eq!(e.energy_rate, 0.3 + v.dot(&d) - delivered, epsilon = 1e-14);
        assert_relative_eq!(e.x_t_dot, e.energy_rate / x_t, epsilon = 1e-14);
    }

    #[test]
    fn alpha_detaches_and_beta_stops_loading() {
        let t = tank();
        let v = Vector6::repeat(0.1);
        let p = Vector6::repeat(1.0);
        let d = Vector6::zeros();
        let i = Vector6::zeros();
        let mut omega = Vector6::zeros();
        // T = ½ (0.04)² = 8e-4 < T_l: α = 0, ω = 0.
        let e = t.evaluate_into(0.04, &input(&v, &p, &d, &i), &mut omega);
        assert_eq!(e.alpha, 0.0);
        assert_eq!(omega, Vector6::zeros());
        assert_relative_eq!(e.energy_rate, 0.3, epsilon = 1e-15);
        // T = ½ 7² = 24.5 > T^u: β = 0, no loading.
        let e = t.evaluate_into(7.0, &input(&v, &p, &d, &i), &mut omega);
        assert_eq!(e.beta, 0.0);
        assert_relative_eq!(e.energy_rate, -(omega * 7.0).dot(&v), epsilon = 1e-14);
    }

    #[test]
    fn outside_the_domain_is_the_safe_path() {
        let t = tank();
        let v = Vector6::repeat(0.1);
        let z = Vector6::zeros();
        let mut omega = Vector6::repeat(9.0);
        for x in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = t.evaluate_into(x, &input(&v, &v, &z, &z), &mut omega);
            assert!(!e.in_domain);
            assert_eq!(e.alpha, 0.0);
            assert_eq!(e.x_t_dot, 0.0);
            assert_eq!(omega, Vector6::zeros());
        }
    }

    /// The tank ODE ẋ_t of eq. (12), integrated by RK4 in `x_t` along known signals, against
    /// the closed-form integral of the power balance of eq. (20).
    ///
    /// Along `ẋ(s) = (sin s, ½cos s, 0.2, 0, 0, 0.1)`, `K_p(F_ext − F_d) = p = (3, −2, 1, 0, ½, 0)`,
    /// `K_i h_i = 0.2 s·1`, `ẋᵀD_xẋ = ½|ẋ|²` and `K_d(Ḟ_d − Ḟ_ext) = c ẋ` (so γ = 1 for
    /// c = 2, γ = 0 for c = −2, constant), with α = β = 1 throughout (T stays in [2.8, 4.9] J),
    /// eq. (12) with (14) gives `Ṫ = a|ẋ|² − ẋᵀp + ẋᵀ(K_i h_i)` with `a = ½ + c` in both cases
    /// (γ = 1: the tank receives `γ ẋᵀ c ẋ`; γ = 0: the force part's `−(1 − γ) c ẋ` in `ω x_t`
    /// delivers `−c|ẋ|²`), i.e. a = 2.5 and a = −1.5. On [0, 1]:
    ///
    /// ```text
    /// ∫|ẋ|²  = 0.675 − (3/16) sin 2
    /// ∫ẋᵀp   = 3(1 − cos 1) − sin 1 + 0.2
    /// ∫ẋᵀK_ih_i = 0.2(sin 1 − cos 1) + 0.1(cos 1 + sin 1 − 1) + 0.03
    /// ```
    ///
    /// (∫ s sin s = sin s − s cos s, ∫ s cos s = cos s + s sin s). Tolerance: RK4 with
    /// h = 1e-3 on a smooth right-hand side has a global error ~h⁴ ≈ 1e-12; 1e-10 leaves room for
    /// the round-off of 1000 steps.
    #[test]
    fn tank_energy_follows_the_closed_form_power_integral() {
        let t = tank();
        let signals = |s: f64, c: f64| {
            let v = Vector6::new(s.sin(), 0.5 * s.cos(), 0.2, 0.0, 0.0, 0.1);
            let p = Vector6::new(3.0, -2.0, 1.0, 0.0, 0.5, 0.0);
            (v, p, v * c, Vector6::repeat(0.2 * s))
        };
        let rate = |s: f64, x: f64, c: f64| {
            let (v, p, d, i) = signals(s, c);
            let inp = ContinuousInput {
                velocity: &v,
                damping_power: 0.5 * v.norm_squared(),
                proportional: &p,
                derivative: &d,
                integral: &i,
            };
            let mut omega = Vector6::zeros();
            let e = t.evaluate_into(x, &inp, &mut omega);
            assert_eq!(
                (e.alpha, e.beta, e.gamma),
                (1.0, 1.0, if c > 0.0 { 1.0 } else { 0.0 })
            );
            e.x_t_dot
        };
        let (s1, c1) = (1f64.sin(), 1f64.cos());
        let kinetic = 0.675 - 3.0 / 16.0 * 2f64.sin();
        let proportional = 3.0 * (1.0 - c1) - s1 + 0.2;
        let integral = 0.2 * (s1 - c1) + 0.1 * (c1 + s1 - 1.0) + 0.03;
        for (c, a) in [(2.0, 2.5), (-2.0, -1.5)] {
            let h = 1e-3;
            let mut x = t.initial_state().x_t;
            for k in 0..1000 {
                let s = k as f64 * h;
                let k1 = rate(s, x, c);
                let k2 = rate(s + h / 2.0, x + h / 2.0 * k1, c);
                let k3 = rate(s + h / 2.0, x + h / 2.0 * k2, c);
                let k4 = rate(s + h, x + h * k3, c);
                x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            let expected = 4.232 + a * kinetic - proportional + integral;
            assert_relative_eq!(energy_of_state(x), expected, epsilon = 1e-10);
        }
    }
}
