//! The sampled tank is the zero-order-hold discretisation of the continuous one: driven by the
//! same smooth signals (far from the limits), the two energies agree to O(h).

use nalgebra::{U6, Vector6};
use phorce_tanks::{
    ContinuousInput, ContinuousTank, DisplacementBound, SampledInput, SampledTank, TankConfig,
    energy_of_state, held_work,
};

const D: f64 = 3.0;

fn position(t: f64) -> Vector6<f64> {
    Vector6::new(
        0.1 * (2.0 * t).sin(),
        0.05 * (3.0 * t).cos(),
        0.02 * t * t,
        0.1 * t.sin(),
        0.0,
        -0.05 * (5.0 * t).sin(),
    )
}

fn velocity(t: f64) -> Vector6<f64> {
    Vector6::new(
        0.2 * (2.0 * t).cos(),
        -0.15 * (3.0 * t).sin(),
        0.04 * t,
        0.1 * t.cos(),
        0.0,
        -0.25 * (5.0 * t).cos(),
    )
}

/// The force part's wrench `ω x_t` with `α = 1` (the PID terms of eq. (14), here a smooth
/// signal): independent of the tank state.
fn force(t: f64) -> Vector6<f64> {
    Vector6::new(
        3.0 * t.cos(),
        2.0,
        -4.0 * (1.5 * t).sin(),
        0.5,
        0.2 * t,
        -0.3,
    )
}

fn continuous_energy(t_end: f64, steps: usize) -> f64 {
    let tank = ContinuousTank::new(TankConfig::try_new(1e-3, 100.0, 5.0).unwrap());
    let mut x_t = tank.initial_state().x_t;
    let h = t_end / steps as f64;
    let z = Vector6::zeros();
    let mut omega = Vector6::zeros();
    let rate = |t: f64, x_t: f64, omega: &mut Vector6<f64>| {
        let v = velocity(t);
        let p = force(t);
        tank.evaluate_into(
            x_t,
            &ContinuousInput {
                velocity: &v,
                damping_power: D * v.norm_squared(),
                proportional: &p,
                derivative: &z,
                integral: &z,
            },
            omega,
        )
        .x_t_dot
    };
    // RK4 on x_t.
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = rate(t, x_t, &mut omega);
        let k2 = rate(t + 0.5 * h, x_t + 0.5 * h * k1, &mut omega);
        let k3 = rate(t + 0.5 * h, x_t + 0.5 * h * k2, &mut omega);
        let k4 = rate(t + h, x_t + h * k3, &mut omega);
        x_t += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    energy_of_state(x_t)
}

fn sampled_energy(t_end: f64, period: f64) -> f64 {
    let cfg = TankConfig::try_new(1e-3, 100.0, 5.0).unwrap();
    let bound = DisplacementBound::<U6>::from_flow_limits(Vector6::repeat(1.0), period).unwrap();
    let tank = SampledTank::try_new(cfg, bound, 1.0).unwrap();
    let mut s = tank.initial_state();
    let n = (t_end / period).round() as usize;
    let mut damping = Vector6::zeros();
    let mut x_prev = position(0.0);
    for k in 0..=n {
        let t = k as f64 * period;
        let x = position(t);
        let dx = x - x_prev;
        let dissipated = -held_work(&damping, &dx);
        tank.tick(
            &mut s,
            &SampledInput {
                displacement: &dx,
                dissipated,
                sampling: 0.0,
                request: &force(t),
            },
        );
        assert_eq!(s.ledger().limited_ticks + s.ledger().bound_violations, 0);
        damping = -velocity(t) * D;
        x_prev = x;
    }
    s.energy()
}

#[test]
fn sampled_converges_to_continuous_at_first_order() {
    let t_end = 2.0;
    let reference = continuous_energy(t_end, 20_000);
    assert!((reference - continuous_energy(t_end, 10_000)).abs() < 1e-10);
    let errors: Vec<f64> = [1e-2, 1e-3, 1e-4]
        .iter()
        .map(|&h| (sampled_energy(t_end, h) - reference).abs())
        .collect();
    eprintln!("|T_sampled - T_continuous| at h = 1e-2, 1e-3, 1e-4: {errors:?}");
    assert!(
        errors[0] > 1e-4,
        "the ZOH error should be visible at 100 Hz: {errors:?}"
    );
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((5.0..20.0).contains(&ratio), "not first order: {errors:?}");
    }
}
