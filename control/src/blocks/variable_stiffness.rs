//! A variable-stiffness Cartesian spring guarded by an energy tank (Ferraguti, Secchi &
//! Fantuzzi, *A tank-based approach to impedance control with variable stiffness*, ICRA 2013).

use nalgebra::{Isometry3, Matrix3, Vector6};
use phorce_tanks::{ContinuousTankState, TankConfig, state_of_energy};

use crate::{CartesianImpedance, CartesianImpedanceParams, ControlError};

/// An energy store a [`VariableStiffness`] pays its stiffness increases from and returns its
/// decreases to: the tank role seen from the spring.
pub trait TankEnergy {
    /// The stored energy `T` \[J\].
    fn energy(&self) -> f64;

    /// Takes `amount ≥ 0` \[J\] out if the store stays at or above its lower limit; returns
    /// whether it did (nothing is taken otherwise).
    fn try_withdraw(&mut self, amount: f64) -> bool;

    /// Puts up to `amount ≥ 0` \[J\] in, as far as the upper limit allows; returns what it
    /// accepted.
    fn deposit(&mut self, amount: f64) -> f64;
}

/// The continuous tank's state (`T = ½x_t²`) under the limits of a [`TankConfig`] as a
/// [`TankEnergy`]: a withdrawal is refused when it would leave `T < T_l` (eq. (15)'s `α`), a
/// deposit is accepted up to `T^u` (eq. (13)'s `β`).
#[derive(Debug)]
pub struct TankReserve<'a> {
    /// The limits.
    pub config: &'a TankConfig,
    /// The tank state.
    pub state: &'a mut ContinuousTankState,
}

impl TankEnergy for TankReserve<'_> {
    fn energy(&self) -> f64 {
        self.state.energy()
    }

    fn try_withdraw(&mut self, amount: f64) -> bool {
        let t = self.state.energy() - amount;
        if !(amount >= 0.0 && t >= self.config.lower_limit()) {
            return false;
        }
        self.state.x_t = state_of_energy(t);
        true
    }

    fn deposit(&mut self, amount: f64) -> f64 {
        let t = self.state.energy();
        let accepted = amount
            .max(0.0)
            .min((self.config.upper_limit() - t).max(0.0));
        if accepted > 0.0 {
            self.state.x_t = state_of_energy(t + accepted);
        }
        accepted
    }
}

/// The admissible stiffness of a [`VariableStiffness`]: diagonal `K = diag(K_t, K_r)` between
/// `min` and `max` per axis (translational N/m first, then rotational N·m/rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VariableStiffnessParams {
    /// The smallest stiffness per axis (> 0).
    pub min: Vector6<f64>,
    /// The largest stiffness per axis (≥ `min`, finite).
    pub max: Vector6<f64>,
}

impl Default for VariableStiffnessParams {
    /// From a tenth of Table I's `K_x` to Table I's `K_x`
    /// (`diag{1500, 1500, 1500, 200, 200, 200}`).
    fn default() -> Self {
        let k = Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0);
        Self {
            min: k * 0.1,
            max: k,
        }
    }
}

/// What one [`VariableStiffness::update`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StiffnessUpdate {
    /// The stiffness in force after the update (the diagonal of `K`).
    pub stiffness: Vector6<f64>,
    /// The change of the spring's storage the requested stiffness would make at the held pose,
    /// `ΔS_I = ½p̃ᵀΔK_t p̃ + 2εᵀΔK_r ε` \[J\] (positive for an increase).
    pub cost: f64,
    /// The energy taken from the tank \[J\] (`cost` when an increase was granted, else 0).
    pub drained: f64,
    /// The energy a decrease returned to the tank \[J\].
    pub returned: f64,
    /// The energy a decrease released that the tank, at its upper limit, did not take; it
    /// leaves the controller as dissipation \[J\].
    pub dissipated: f64,
    /// Whether the requested change was refused (the tank could not pay, or bad data): the
    /// stiffness did not change.
    pub refused: bool,
}

/// The state of a [`VariableStiffness`]: the stiffness in force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VariableStiffnessState {
    impedance: CartesianImpedance,
    k: Vector6<f64>,
}

impl VariableStiffnessState {
    /// The stiffness in force (the diagonal of `K`).
    pub fn stiffness(&self) -> &Vector6<f64> {
        &self.k
    }

    /// The spring law with the stiffness in force (eq. (5) with `K(t)`).
    pub fn impedance(&self) -> &CartesianImpedance {
        &self.impedance
    }
}

/// A Cartesian spring whose stiffness `K(t)` varies, with the energy each change puts into
/// the spring paid from a tank (Ferraguti et al. 2013).
///
/// # Math
/// The spring is eq. (5)'s with the SO(3) potential of [`CartesianImpedance`],
/// `S_I(x̃, K) = ½p̃ᵀK_t p̃ + 2εᵀK_r ε`, linear in `K`. Along a motion with `K(t)` varying,
///
/// ```text
/// Ṡ_I = −ẋᵀF_K + ½x̃ᵀK̇x̃        (Ferraguti et al. 2013, eq. (7); x̃ᵀK̇x̃ read with the SO(3) weights)
/// ```
///
/// the first term is the power at the spring's port, the second the power a stiffness change
/// injects: non-passive for `K̇ ≻ 0`. The tank pays it: at each update (a sample, the pose
/// held) the storage changes by exactly `ΔS_I = S_I(x̃, K_new) − S_I(x̃, K_old)`, and
///
/// - an increase (`ΔS_I > 0`) is taken from the tank, all of it, or — when the tank would fall
///   below its lower limit `T_l` — refused, and `K` stays;
/// - a decrease (`ΔS_I ≤ 0`) returns `−ΔS_I` to the tank up to its upper limit `T^u` (the
///   rest is dissipated), as in Ferraguti et al.'s tank, which stores what a softening spring
///   releases.
///
/// So `S_I + T` never grows through a stiffness change: the spring plus its tank is passive
/// at the port for every schedule `K(t)` (Ferraguti et al. 2013, Sec. IV).
///
/// # Ports
/// One [`Cartesian`](phorce_core::port::Cartesian) port toward the task transformer `J_θ`:
/// flow-in, the twist `ẋ`; effort out, the elastic wrench
/// ([`VariableStiffnessState::impedance`]'s `elastic_wrench`). The tank exchange is the
/// [`TankEnergy`] passed to [`VariableStiffness::update`].
///
/// # Errors (data)
/// A non-finite requested stiffness or pose refuses the update (the stiffness stays): a
/// documented safe path, no `Err`, no panic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VariableStiffness {
    params: VariableStiffnessParams,
}

impl VariableStiffness {
    /// Validates `params` (`0 < min ≤ max`, finite).
    ///
    /// # Errors
    /// [`ControlError::NonFinite`] naming `variable_stiffness.min`/`.max`,
    /// [`ControlError::OutOfRange`] for a non-positive `min` or a `max` below `min`.
    pub fn try_new(params: VariableStiffnessParams) -> Result<Self, ControlError> {
        for (field, v) in [
            ("variable_stiffness.min", &params.min),
            ("variable_stiffness.max", &params.max),
        ] {
            if let Some((index, value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(ControlError::NonFinite {
                    field,
                    index,
                    value: *value,
                });
            }
        }
        if let Some(&value) = params.min.iter().find(|&&m| m <= 0.0) {
            return Err(ControlError::OutOfRange {
                field: "variable_stiffness.min",
                expected: "(0, inf)",
                value,
            });
        }
        if let Some(i) = (0..6).find(|&i| params.max[i] < params.min[i]) {
            return Err(ControlError::OutOfRange {
                field: "variable_stiffness.max",
                expected: "[min, inf)",
                value: params.max[i],
            });
        }
        Ok(Self { params })
    }

    /// The admissible stiffness.
    pub fn params(&self) -> &VariableStiffnessParams {
        &self.params
    }

    /// The state with stiffness `k`, clamped into `[min, max]` (a non-finite component takes
    /// `min`).
    pub fn initial_state(&self, k: &Vector6<f64>) -> VariableStiffnessState {
        let k = self.clamp(k).unwrap_or(self.params.min);
        VariableStiffnessState {
            impedance: law(&k),
            k,
        }
    }

    /// `k` clamped into `[min, max]`, or `None` when a component is not finite.
    fn clamp(&self, k: &Vector6<f64>) -> Option<Vector6<f64>> {
        if !k.iter().all(|v| v.is_finite()) {
            return None;
        }
        Some(
            k.zip_zip_map(&self.params.min, &self.params.max, |v, lo, hi| {
                v.clamp(lo, hi)
            }),
        )
    }

    /// The storage change `ΔS_I` from `from` to `to` at the pose error of `pose` (see the
    /// [type docs](Self)): `½p̃ᵀΔK_t p̃ + 2εᵀΔK_r ε` with diagonal `ΔK`.
    pub fn storage_change(
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
        from: &Vector6<f64>,
        to: &Vector6<f64>,
    ) -> f64 {
        let e = CartesianImpedance::pose_error(pose, setpoint);
        let eps = e.rotation.imag();
        let mut cost = 0.0;
        for i in 0..3 {
            cost += 0.5 * e.position[i] * e.position[i] * (to[i] - from[i]);
            cost += 2.0 * eps[i] * eps[i] * (to[3 + i] - from[3 + i]);
        }
        cost
    }

    /// One sample: requests the stiffness `target` (clamped into `[min, max]`) at the held
    /// `pose`, paying an increase from `tank` or returning a decrease to it (see the
    /// [type docs](Self)).
    ///
    /// # Allocation
    /// None.
    pub fn update(
        &self,
        state: &mut VariableStiffnessState,
        target: &Vector6<f64>,
        pose: &Isometry3<f64>,
        setpoint: &Isometry3<f64>,
        tank: &mut impl TankEnergy,
    ) -> StiffnessUpdate {
        let mut out = StiffnessUpdate {
            stiffness: state.k,
            refused: true,
            ..StiffnessUpdate::default()
        };
        let Some(k_new) = self.clamp(target) else {
            return out;
        };
        let cost = Self::storage_change(pose, setpoint, &state.k, &k_new);
        if !cost.is_finite() {
            return out;
        }
        out.cost = cost;
        if cost > 0.0 {
            if !tank.try_withdraw(cost) {
                return out;
            }
            out.drained = cost;
        } else {
            out.returned = tank.deposit(-cost);
            out.dissipated = -cost - out.returned;
        }
        state.k = k_new;
        state.impedance = law(&k_new);
        out.stiffness = k_new;
        out.refused = false;
        out
    }
}

/// The spring law with diagonal stiffness `k` (positive and finite by construction).
fn law(k: &Vector6<f64>) -> CartesianImpedance {
    let params = CartesianImpedanceParams {
        translational_stiffness: Matrix3::from_diagonal(&k.fixed_rows::<3>(0).into_owned()),
        rotational_stiffness: Matrix3::from_diagonal(&k.fixed_rows::<3>(3).into_owned()),
    };
    // A positive finite diagonal (validated `min > 0`, finite `max`, clamped) is symmetric
    // positive definite: `try_new` cannot refuse it.
    CartesianImpedance::try_new(params)
        .expect("a positive finite diagonal stiffness is symmetric positive definite")
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};

    fn config() -> Config {
        Config {
            cases: 64,
            rng_seed: RngSeed::Fixed(0xf3_2013),
            failure_persistence: Some(Box::new(FileFailurePersistence::SourceParallel(
                "proptest-regressions",
            ))),
            ..Config::default()
        }
    }

    proptest! {
        #![proptest_config(config())]

        /// Along any schedule of requested stiffnesses, at poses that move between samples,
        /// a stiffness change never adds to `S_I + T`: each update changes the pair by exactly
        /// `−dissipated` (zero unless the tank was full), checked against `S_I` recomputed by
        /// the law at the old and the new stiffness (a second method), to
        /// `1e-12 · (S_I + T)` for the round-off of sums of a few terms of that size.
        #[test]
        fn a_stiffness_change_never_adds_energy_to_spring_plus_tank(
            steps in prop::collection::vec(
                (
                    prop::array::uniform6(0.0f64..3000.0),
                    prop::array::uniform3(-0.2f64..0.2),
                    prop::array::uniform3(-1.5f64..1.5),
                ),
                1..24,
            ),
            t0 in 0.1f64..20.0,
        ) {
            let vs = VariableStiffness::try_new(VariableStiffnessParams::default()).unwrap();
            let config = TankConfig::try_new(0.1, 20.0, t0).unwrap();
            let mut ts = ContinuousTankState { x_t: state_of_energy(t0) };
            let mut s = vs.initial_state(&Vector6::repeat(300.0));
            let setpoint = Isometry3::translation(0.1, -0.2, 0.5);
            for (k, p, r) in steps {
                let pose = Isometry3::from_parts(
                    Translation3::new(0.1 + p[0], -0.2 + p[1], 0.5 + p[2]),
                    UnitQuaternion::from_scaled_axis(Vector3::from(r)),
                );
                let before = s.impedance().storage(&pose, &setpoint) + ts.energy();
                let mut tank = TankReserve { config: &config, state: &mut ts };
                let u = vs.update(&mut s, &Vector6::from(k), &pose, &setpoint, &mut tank);
                let after = s.impedance().storage(&pose, &setpoint) + ts.energy();
                let tol = 1e-12 * (1.0 + before.abs());
                prop_assert!(after <= before + tol, "{before} -> {after}: {u:?}");
                prop_assert!((after - (before - u.dissipated)).abs() <= tol, "{u:?}");
                prop_assert!(ts.energy() >= config.lower_limit() - 1e-15);
            }
        }
    }

    fn tank(t0: f64) -> (TankConfig, ContinuousTankState) {
        let config = TankConfig::try_new(0.1, 20.0, t0).unwrap();
        (
            config,
            ContinuousTankState {
                x_t: state_of_energy(t0),
            },
        )
    }

    fn axis_x(k: f64) -> Vector6<f64> {
        Vector6::new(k, 100.0, 100.0, 10.0, 10.0, 10.0)
    }

    #[test]
    fn a_stiffness_ramp_at_a_held_error_drains_exactly_half_x_squared_delta_k() {
        let vs = VariableStiffness::try_new(VariableStiffnessParams {
            min: Vector6::repeat(1.0),
            max: Vector6::repeat(5000.0),
        })
        .unwrap();
        let setpoint = Isometry3::identity();
        let x = 0.03;
        let pose =
            Isometry3::from_parts(Translation3::new(x, 0.0, 0.0), UnitQuaternion::identity());
        let (config, mut ts) = tank(5.0);
        let mut s = vs.initial_state(&axis_x(500.0));
        let mut drained = 0.0;
        // 500 → 1500 N/m along x in 100 samples of 10 N/m.
        for k in 1..=100 {
            let mut r = TankReserve {
                config: &config,
                state: &mut ts,
            };
            let u = vs.update(
                &mut s,
                &axis_x(500.0 + 10.0 * k as f64),
                &pose,
                &setpoint,
                &mut r,
            );
            assert!(!u.refused);
            drained += u.drained;
        }
        // Closed form: ½ x̃² ΔK = ½ · 0.03² · 1000 = 0.45 J. 100 sums of terms ~4.5e-3 J:
        // round-off ≲ 100 ε · 0.45 J ≈ 1e-14 J.
        let expected = 0.5 * x * x * 1000.0;
        assert!(
            (drained - expected).abs() < 1e-13,
            "{drained} vs {expected}"
        );
        assert!(
            (5.0 - ts.energy() - expected).abs() < 1e-13,
            "{}",
            ts.energy()
        );
        assert_eq!(s.stiffness()[0], 1500.0);
    }

    #[test]
    fn a_decrease_drains_nothing_and_returns_the_released_energy() {
        let vs = VariableStiffness::try_new(VariableStiffnessParams::default()).unwrap();
        let setpoint = Isometry3::identity();
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, -0.02, 0.01),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.2),
        );
        let (config, mut ts) = tank(2.0);
        let mut s = vs.initial_state(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0));
        let before = s.impedance().storage(&pose, &setpoint);
        let target = Vector6::new(1500.0, 900.0, 600.0, 200.0, 200.0, 50.0);
        let mut r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        let u = vs.update(&mut s, &target, &pose, &setpoint, &mut r);
        assert!(!u.refused && u.drained == 0.0);
        // Closed form: ½(0.02²·600 + 0.01²·900) + 2 sin²(0.1)·150 [J] released.
        let released = 0.5 * (0.02f64.powi(2) * 600.0 + 0.01f64.powi(2) * 900.0)
            + 2.0 * 0.1f64.sin().powi(2) * 150.0;
        assert!((u.returned - released).abs() < 1e-14, "{u:?}");
        assert!((ts.energy() - 2.0 - released).abs() < 1e-14);
        // And the spring's storage fell by exactly that (a second method: S_I of the law).
        let after = s.impedance().storage(&pose, &setpoint);
        assert!((before - after - released).abs() < 1e-14);
    }

    #[test]
    fn an_increase_the_tank_cannot_pay_is_refused_and_the_stiffness_does_not_rise() {
        let vs = VariableStiffness::try_new(VariableStiffnessParams::default()).unwrap();
        let setpoint = Isometry3::identity();
        let pose =
            Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity());
        // 0.15 J above T_l = 0.1 J; raising K_x by 1000 N/m at 0.1 m costs 5 J.
        let (config, mut ts) = tank(0.25);
        let t0 = ts.energy();
        let mut s = vs.initial_state(&Vector6::new(500.0, 500.0, 500.0, 20.0, 20.0, 20.0));
        let mut r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        let target = Vector6::new(1500.0, 500.0, 500.0, 20.0, 20.0, 20.0);
        let u = vs.update(&mut s, &target, &pose, &setpoint, &mut r);
        assert!(u.refused && u.drained == 0.0);
        assert!((u.cost - 5.0).abs() < 1e-12);
        assert_eq!(s.stiffness()[0], 500.0);
        assert_eq!(ts.energy(), t0, "a refused change takes nothing");
        // A raise it can pay (0.1 J: 20 N/m at 0.1 m) goes through.
        let mut r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        let target = Vector6::new(520.0, 500.0, 500.0, 20.0, 20.0, 20.0);
        let u = vs.update(&mut s, &target, &pose, &setpoint, &mut r);
        assert!(!u.refused && (u.drained - 0.1).abs() < 1e-15);
        assert!((ts.energy() - 0.15).abs() < 1e-15);
    }

    #[test]
    fn the_tank_at_its_upper_limit_takes_what_fits_and_the_rest_is_dissipated() {
        let vs = VariableStiffness::try_new(VariableStiffnessParams::default()).unwrap();
        let setpoint = Isometry3::identity();
        let pose =
            Isometry3::from_parts(Translation3::new(0.1, 0.0, 0.0), UnitQuaternion::identity());
        let (config, mut ts) = tank(19.0);
        let mut s = vs.initial_state(&Vector6::new(1500.0, 500.0, 500.0, 20.0, 20.0, 20.0));
        let mut r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        // Releases ½ · 0.01 · 1350 = 6.75 J; 1 J fits under T^u = 20 J.
        let u = vs.update(&mut s, &Vector6::repeat(0.0), &pose, &setpoint, &mut r);
        assert!(!u.refused);
        assert!((u.returned - 1.0).abs() < 1e-12 && (u.dissipated - 5.75).abs() < 1e-12);
        assert_eq!(s.stiffness()[0], 150.0, "clamped to min");
    }

    #[test]
    fn the_reserve_reads_the_tank_energy_and_the_block_keeps_its_bounds() {
        // T = ½x_t² (eq. (12)) with x_t = 3: 4.5 J, by hand.
        let (config, mut ts) = tank(4.5);
        ts.x_t = 3.0;
        let r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        assert_eq!(r.energy(), 4.5);
        // min = max is admissible ("≥ min"): the stiffness is then fixed.
        let fixed = VariableStiffnessParams {
            min: Vector6::repeat(250.0),
            max: Vector6::repeat(250.0),
        };
        let vs = VariableStiffness::try_new(fixed).unwrap();
        assert_eq!(vs.params(), &fixed);
        assert_eq!(
            *vs.initial_state(&Vector6::repeat(900.0)).stiffness(),
            Vector6::repeat(250.0)
        );
        // At a zero pose error every change costs ΔS_I = 0, which the type docs class with the
        // decreases: it goes through and takes nothing even from a tank below T_l (0.05 J
        // under T_l = 0.1 J), where any withdrawal would be refused.
        let vs = VariableStiffness::try_new(VariableStiffnessParams::default()).unwrap();
        let (config, mut ts) = tank(1.0);
        ts.x_t = state_of_energy(0.05);
        let t0 = ts.energy();
        let mut s = vs.initial_state(&Vector6::repeat(300.0));
        let mut r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        let id = Isometry3::identity();
        let u = vs.update(&mut s, &Vector6::repeat(900.0), &id, &id, &mut r);
        assert!(!u.refused, "{u:?}");
        assert_eq!((u.cost, u.drained, u.returned), (0.0, 0.0, 0.0));
        // Clamped into [min, max]: the rotational max is 200 N·m/rad.
        assert_eq!(
            *s.stiffness(),
            Vector6::new(900.0, 900.0, 900.0, 200.0, 200.0, 200.0)
        );
        assert_eq!(ts.energy(), t0);
    }

    #[test]
    fn bad_data_refuses_the_change_and_bad_parameters_are_named() {
        let vs = VariableStiffness::try_new(VariableStiffnessParams::default()).unwrap();
        let (config, mut ts) = tank(5.0);
        let t0 = ts.energy();
        let mut s = vs.initial_state(&Vector6::repeat(400.0));
        let k0 = *s.stiffness();
        let mut r = TankReserve {
            config: &config,
            state: &mut ts,
        };
        let id = Isometry3::identity();
        let u = vs.update(&mut s, &Vector6::repeat(f64::NAN), &id, &id, &mut r);
        assert!(u.refused);
        assert_eq!(
            u.stiffness, k0,
            "a refused update reports the stiffness in force"
        );
        let bad = Isometry3::translation(f64::NAN, 0.0, 0.0);
        let u = vs.update(&mut s, &Vector6::repeat(900.0), &bad, &id, &mut r);
        assert!(u.refused);
        assert_eq!(*s.stiffness(), k0);
        assert_eq!(ts.energy(), t0);
        let e = VariableStiffness::try_new(VariableStiffnessParams {
            min: Vector6::repeat(0.0),
            max: Vector6::repeat(1.0),
        })
        .unwrap_err();
        assert!(e.to_string().contains("variable_stiffness.min"), "{e}");
        let e = VariableStiffness::try_new(VariableStiffnessParams {
            min: Vector6::repeat(2.0),
            max: Vector6::repeat(1.0),
        })
        .unwrap_err();
        assert!(e.to_string().contains("variable_stiffness.max"), "{e}");
    }
}
