//! The coupling of eq. (18) is power-conserving, and the force part receives energy only
//! through it: over sampled runs, the energy the force part delivers through the gyrator is
//! exactly the energy the tank booked out to it, and a depleted tank gives it nothing.

use approx::assert_relative_eq;
use nalgebra::{U6, Vector6};
use phorce_core::port::{Cartesian, Flow, power};
use phorce_tanks::{
    ContinuousInput, ContinuousTank, DisplacementBound, SampledInput, SampledTank, TankConfig,
    TankCoupling, TankStatus,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

fn runner(seed: u64, cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    })
}

fn vec6(range: f64) -> impl Strategy<Value = Vector6<f64>> {
    proptest::array::uniform6(-range..range).prop_map(Vector6::from)
}

#[test]
fn the_gyrator_conserves_power() {
    let c = TankCoupling::<Cartesian>::new();
    runner(0xC0_0001, 512)
        .run(
            &(vec6(100.0), vec6(2.0), 1e-3..10.0f64),
            |(omega, v, x_t)| {
                let twist = Flow::<Cartesian>::new(v);
                let (u_fi, u_t) = c.efforts(&omega, &twist, x_t);
                let p_fi = power(&u_fi, &twist);
                let p_t = power(&u_t, &TankCoupling::<Cartesian>::tank_flow(x_t));
                prop_assert!((p_fi + p_t).abs() <= 1e-13 * (1.0 + p_fi.abs()));
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn continuous_tank_through_the_gyrator_is_eq_12() {
    // u_t from the gyrator is the u_t of eq. (12), and the tank's energy rate splits into
    // the β channel and the gyrator's port power.
    let tank = ContinuousTank::new(TankConfig::try_new(1e-3, 20.0, 4.232).unwrap());
    let c = TankCoupling::<Cartesian>::new();
    runner(0xC0_0002, 256)
        .run(
            &(vec6(2.0), vec6(50.0), vec6(50.0), vec6(50.0), 0.05..6.0f64),
            |(v, p, d, i, x_t)| {
                let mut omega = Vector6::zeros();
                let e = tank.evaluate_into(
                    x_t,
                    &ContinuousInput {
                        velocity: &v,
                        damping_power: 0.5 * v.norm_squared(),
                        proportional: &p,
                        derivative: &d,
                        integral: &i,
                    },
                    &mut omega,
                );
                let twist = Flow::<Cartesian>::new(v);
                let (u_fi, u_t) = c.efforts(&omega, &twist, x_t);
                prop_assert!((u_t.value() - e.u_t).abs() <= 1e-12 * (1.0 + e.u_t.abs()));
                let tank_port = u_t.value() * x_t;
                let rate = e.beta * e.dissipation_power + tank_port;
                prop_assert!((e.energy_rate - rate).abs() <= 1e-12 * (1.0 + rate.abs()));
                // What the force part receives is what the tank's port gives up.
                prop_assert!(
                    (power(&u_fi, &twist) + tank_port).abs() <= 1e-11 * (1.0 + tank_port.abs())
                );
                Ok(())
            },
        )
        .unwrap();
}

#[test]
fn sampled_force_part_is_fed_only_through_the_gyrator() {
    let c = TankCoupling::<Cartesian>::new();
    let strategy = (
        proptest::collection::vec((vec6(300.0), vec6(1.0), 0.0..0.02f64), 400),
        0.01..3.0f64,
    );
    runner(0xC0_0003, 64)
        .run(&strategy, |(steps, t0)| {
            let cfg = TankConfig::try_new(1e-3, 5.0, t0.max(1e-3)).unwrap();
            let delta = Vector6::new(1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 2e-3);
            let bound = DisplacementBound::<U6>::try_new(delta).unwrap();
            let tank = SampledTank::try_new(cfg, bound, 2.0).unwrap();
            let mut s = tank.initial_state();
            let mut dx = Vector6::zeros();
            let mut omega = Vector6::zeros();
            // Energy the force part received through the gyrator's port a, and the energy the
            // tank's port b gave, interval by interval, with ω and x_t held.
            let (mut through_a, mut through_b) = (0.0, 0.0);
            for (request, unit_dx, q) in &steps {
                let report = tank.tick(
                    &mut s,
                    &SampledInput {
                        displacement: &dx,
                        dissipated: *q,
                        sampling: 0.0,
                        request,
                    },
                );
                let x_t = s.x_t();
                // The modulus from the power the gyrator must carry: the granted share of the
                // request. The force part's effort u_fi = ω x_t is then what the tank released
                // (and books), computed by the tank on its own.
                c.granted_modulus_into(request, report.scale, x_t, &mut omega);
                let (u_fi, _) = c.efforts(&omega, &Flow::new(Vector6::zeros()), x_t);
                prop_assert!(
                    (u_fi.as_vector() - s.output()).norm() <= 1e-12 * (1.0 + s.output().norm())
                );
                if s.last_report().status == TankStatus::Depleted {
                    prop_assert_eq!(u_fi.as_vector().norm(), 0.0);
                }
                dx = unit_dx.component_mul(&delta);
                let (e_a, e_b) = c.interval_energies(&omega, &dx, x_t);
                prop_assert!((e_a + e_b).abs() <= 1e-13 * (1.0 + e_a.abs()));
                through_a += e_a;
                through_b += e_b;
            }
            // Book the last interval.
            tank.tick(
                &mut s,
                &SampledInput {
                    displacement: &dx,
                    dissipated: 0.0,
                    sampling: 0.0,
                    request: &Vector6::zeros(),
                },
            );
            let l = s.ledger();
            let net_out = l.to_force_part.value() - l.returned_by_force_part.value();
            let scale = 1e-11 * (1.0 + l.to_force_part.value() + l.returned_by_force_part.value());
            prop_assert!(
                (through_a - net_out).abs() <= scale,
                "{} vs {}",
                through_a,
                net_out
            );
            prop_assert!((through_b + net_out).abs() <= scale);
            Ok(())
        })
        .unwrap();
}

#[test]
fn depleted_tank_gives_the_force_part_nothing() {
    let cfg = TankConfig::try_new(0.1, 1.0, 0.1).unwrap();
    let bound = DisplacementBound::<U6>::try_new(Vector6::repeat(1e-3)).unwrap();
    let tank = SampledTank::try_new(cfg, bound, 1.0).unwrap();
    let mut s = tank.initial_state();
    let r = tank.tick(
        &mut s,
        &SampledInput {
            displacement: &Vector6::zeros(),
            dissipated: 0.0,
            sampling: 0.0,
            request: &Vector6::repeat(1e3),
        },
    );
    assert_eq!(r.status, TankStatus::Depleted);
    let c = TankCoupling::<Cartesian>::new();
    let mut omega = Vector6::repeat(7.0);
    c.granted_modulus_into(&Vector6::repeat(1e3), r.scale, s.x_t(), &mut omega);
    assert_eq!(omega, Vector6::zeros());
    let v = Flow::<Cartesian>::new(Vector6::repeat(0.5));
    let (u_fi, u_t) = c.efforts(&omega, &v, s.x_t());
    assert_eq!(power(&u_fi, &v), 0.0);
    assert_relative_eq!(u_t.value(), 0.0);
}
