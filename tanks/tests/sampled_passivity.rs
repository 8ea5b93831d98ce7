//! The sampled tank's guarantees over long random runs of a 1 kHz zero-order-hold controller:
//!
//! (a) the ledger identity `T_k = T_0 + in − out − refused` holds to round-off at every tick;
//! (b) with displacements that respect the bound, `T_k ≥ T_l − d_k` (to round-off; `d_k`
//!     the sampling debt: what the tank paid below `T_l` for the held damping's injections,
//!     the negative dissipations, not yet refilled), `T_k ≥ 0`, `Σ out ≤ T_0 + Σ in`, and the
//!     force part's delivery `≤ T_0 − T_l + Σ in − Σ refused` at every tick;
//! (c) a displacement that violates the bound is detected, booked and reported.
//!
//! Two kinds of run: an adversarial one (displacements drawn anywhere inside the bound, requests
//! and dissipation arbitrary) and a physical one (a mass against a wall, sub-stepped exactly,
//! driven by a held PI force law through the tank).

use nalgebra::{U1, U6, Vector1, Vector6};
use phorce_tanks::{
    DisplacementBound, Ledger, SampledInput, SampledTank, TankConfig, TankStatus, held_work,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

/// A fixed-seed runner: the same cases on every machine and every run.
fn runner(seed: u64, cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    })
}

/// Round-off allowance for an identity between sums of magnitude `m`.
fn tol(m: f64) -> f64 {
    1e-12 * m.max(1.0)
}

/// SplitMix64: a tiny deterministic stream for the per-tick signals of one case, seeded by
/// the case (so that a case is a few numbers proptest can shrink, not 30 000 of them).
struct Stream(u64);

impl Stream {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[-1, 1)`.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

#[derive(Debug, Clone)]
struct Adversary {
    t_l: f64,
    t_u: f64,
    t0_frac: f64,
    kappa: f64,
    delta: [f64; 6],
    force_scale: f64,
    diss_scale: f64,
    seed: u64,
}

fn adversary() -> impl Strategy<Value = Adversary> {
    (
        1e-4..1.0f64,
        1.5..50.0f64,
        0.0..1.0f64,
        1.0..4.0f64,
        proptest::array::uniform6(0.0..2e-3f64),
        0.1..500.0f64,
        0.0..0.05f64,
        any::<u64>(),
    )
        .prop_map(
            |(t_l, tu_mult, t0_frac, kappa, delta, force_scale, diss_scale, seed)| Adversary {
                t_l,
                t_u: t_l * (1.0 + tu_mult),
                t0_frac,
                kappa,
                delta,
                force_scale,
                diss_scale,
                seed,
            },
        )
}

/// Run `ticks` ticks of an adversarial 6-D controller, checking (a) and (b) at every tick;
/// `violate_every` > 0 makes every n-th displacement leave the bound on one axis. Returns
/// (violations injected, `Overdrawn` statuses seen).
fn run_adversary(a: &Adversary, ticks: usize, violate_every: usize) -> (u64, u64, Ledger) {
    let t0 = a.t_l + a.t0_frac * (a.t_u - a.t_l);
    let cfg = TankConfig::try_new(a.t_l, a.t_u, t0).unwrap();
    let delta = Vector6::from_column_slice(&a.delta);
    let bound = DisplacementBound::<U6>::try_new(delta).unwrap();
    let tank = SampledTank::try_new(cfg, bound, a.kappa).unwrap();
    let mut state = tank.initial_state();
    let mut rng = Stream(a.seed);
    let mut injected = 0;
    let mut overdrawn = 0;
    let mut dx = Vector6::zeros();
    let mut request = Vector6::zeros();
    for k in 0..ticks {
        // Dissipation: mostly positive (damping), sometimes negative (ZOH artefact).
        let q = a.diss_scale * (rng.unit() + 0.7);
        for i in 0..6 {
            request[i] = a.force_scale * rng.unit();
        }
        let r = tank.tick(
            &mut state,
            &SampledInput {
                displacement: &dx,
                dissipated: q,
                sampling: 0.0,
                request: &request,
            },
        );
        if r.status == TankStatus::Overdrawn {
            overdrawn += 1;
        }
        let l = state.ledger();
        // (a) the ledger identity, at every tick.
        let m = l.magnitude(t0);
        assert!(
            (state.energy() - l.balance(t0)).abs() <= tol(m),
            "identity broken at tick {k}: T = {}, ledger = {}",
            state.energy(),
            l.balance(t0)
        );
        assert!(state.energy() <= a.t_u + tol(a.t_u));
        if injected == 0 {
            // (b) before any violation: T ≥ T_l − debt, T ≥ 0, Σ out ≤ T_0 + Σ in, and the
            // force part never delivers more than T_0 − T_l + Σ in − Σ refused.
            let debt = state.sampling_debt();
            assert!(debt <= l.charged_for_sampling.value() + tol(m));
            assert!(
                state.energy() >= a.t_l - debt - tol(m) && state.energy() >= -tol(m),
                "T = {} < T_l − debt = {} at tick {k}",
                state.energy(),
                a.t_l - debt
            );
            assert!(l.total_out() <= t0 + l.total_in() + tol(m));
            let force_part = l.to_force_part.value() + l.charged_on_fault.value();
            assert!(force_part <= t0 - a.t_l + l.total_in() - l.total_refused() + tol(m));
        }
        // The next interval's motion: anywhere inside the bound, adversarially aligned with
        // the released output half of the time (the worst case for the tank).
        let w = *state.output();
        let worst = k % 2 == 0;
        for i in 0..6 {
            let mag = if worst { 1.0 } else { rng.unit().abs() };
            let sign = if worst {
                w[i].signum()
            } else {
                rng.unit().signum()
            };
            dx[i] = sign * mag * a.delta[i];
        }
        if violate_every > 0 && k % violate_every == violate_every - 1 {
            let axis = k % 6;
            dx[axis] = if w[axis] < 0.0 { -1.0 } else { 1.0 } * (3.0 * a.delta[axis] + 1e-3);
            injected += 1;
        }
    }
    (injected, overdrawn, *state.ledger())
}

#[test]
fn adversarial_runs_respecting_the_bound_never_overdraw() {
    let limited_runs = std::cell::Cell::new(0);
    let mut r = runner(0x5EED_0001, 64);
    r.run(&adversary(), |a| {
        let (injected, overdrawn, ledger) = run_adversary(&a, 5_000, 0);
        prop_assert_eq!(injected, 0);
        prop_assert_eq!(overdrawn, 0);
        if ledger.limited_ticks > 0 {
            limited_runs.set(limited_runs.get() + 1);
        }
        Ok(())
    })
    .unwrap();
    // The runs must actually reach the lower limit, or (b) would be checked on nothing.
    assert!(
        limited_runs.get() >= 16,
        "only {} runs reached the limit",
        limited_runs.get()
    );
}

#[test]
fn violations_are_detected_booked_and_reported() {
    let mut r = runner(0x5EED_0002, 32);
    r.run(&adversary(), |a| {
        let ticks = 2_000;
        let every = 37;
        let (injected, overdrawn, ledger) = run_adversary(&a, ticks, every);
        prop_assert_eq!(ledger.bound_violations, overdrawn);
        // A violation injected after tick k is booked at tick k + 1; the last one may fall
        // after the run.
        prop_assert!(overdrawn == injected || overdrawn + 1 == injected);
        prop_assert!(overdrawn > 0);
        Ok(())
    })
    .unwrap();
}

#[derive(Debug, Clone)]
struct Contact {
    mass: f64,
    k_wall: f64,
    f_d: f64,
    kp: f64,
    ki: f64,
    t0: f64,
    v0: f64,
    kappa: f64,
}

fn contact() -> impl Strategy<Value = Contact> {
    (
        0.5..5.0f64,
        100.0..2000.0f64,
        1.0..40.0f64,
        0.0..2.0f64,
        0.0..50.0f64,
        0.0011..2.0f64,
        -0.5..0.5f64,
        1.0..3.0f64,
    )
        .prop_map(|(mass, k_wall, f_d, kp, ki, t0, v0, kappa)| Contact {
            mass,
            k_wall,
            f_d,
            kp,
            ki,
            t0,
            v0,
            kappa,
        })
}

/// A 1-DOF mass (position `x`, positive into a one-sided wall at `x = 0`) under a held
/// impedance spring-damper (set-point inside the wall) and a held PI force law routed
/// through the tank; 1 kHz, 20 exact-displacement physics sub-steps per tick.
fn run_contact(c: &Contact, ticks: usize) -> (Ledger, f64, u64) {
    let h = 1e-3;
    let sub = 20;
    let dt = h / sub as f64;
    let (k_imp, d_imp, x_s) = (1500.0, 60.0, 0.05);
    let t_l = 1e-3;
    let cfg = TankConfig::try_new(t_l, 20.0, c.t0).unwrap();
    let bound = DisplacementBound::<U1>::from_flow_limits(Vector1::new(3.0), h).unwrap();
    let tank = SampledTank::try_new(cfg, bound, c.kappa).unwrap();
    let mut state = tank.initial_state();
    let (mut x, mut v) = (-0.01, c.v0);
    let mut x_prev = x;
    let mut damping_held = Vector1::zeros();
    let mut integral = 0.0;
    let mut delivered_by_physics = 0.0;
    let mut max_speed: f64 = 0.0;
    // The last pass only books the final interval.
    for k in 0..=ticks {
        let dx = Vector1::new(x - x_prev);
        let dissipated = -held_work(&damping_held, &dx);
        // The force law: PI on the contact-force error (measured ideally).
        let f_contact = c.k_wall * x.max(0.0);
        let err = c.f_d - f_contact;
        integral += err * h;
        let request = Vector1::new(c.kp * err + c.ki * integral);
        let r = tank.tick(
            &mut state,
            &SampledInput {
                displacement: &dx,
                dissipated,
                sampling: 0.0,
                request: &request,
            },
        );
        assert_ne!(r.status, TankStatus::Fault);
        let l = state.ledger();
        let m = l.magnitude(c.t0);
        assert!(
            (state.energy() - l.balance(c.t0)).abs() <= tol(m),
            "tick {k}"
        );
        assert!(
            state.energy() >= t_l - tol(m),
            "tick {k}: T = {}",
            state.energy()
        );
        assert!(
            delivered_by_physics <= c.t0 + l.total_in() + tol(m),
            "tick {k}"
        );
        if k == ticks {
            break;
        }
        // Hold the efforts over the interval and integrate the plant.
        let w = state.output()[0];
        let spring = -k_imp * (x - x_s);
        damping_held[0] = -d_imp * v;
        x_prev = x;
        for _ in 0..sub {
            let wall = if x > 0.0 { -c.k_wall * x } else { 0.0 };
            v += dt * (spring + damping_held[0] + w + wall) / c.mass;
            let x_new = x + dt * v;
            // The force part's work over the sub-step, summed independently of the tank.
            delivered_by_physics += w * (x_new - x);
            x = x_new;
            max_speed = max_speed.max(v.abs());
        }
    }
    (*state.ledger(), delivered_by_physics, {
        assert!(max_speed < 3.0, "the test's own bound assumption failed");
        state.ledger().bound_violations
    })
}

#[test]
fn physical_contact_runs_are_passive_exactly() {
    let mut r = runner(0x5EED_0003, 48);
    r.run(&contact(), |c| {
        let (ledger, by_physics, violations) = run_contact(&c, 3_000);
        prop_assert_eq!(violations, 0);
        // The tank's booked delivery is the physics' delivery (same held effort, same motion,
        // summed per sub-step instead of per interval).
        let out = ledger.to_force_part.value() - ledger.returned_by_force_part.value();
        prop_assert!((out - by_physics).abs() <= 1e-9 * (1.0 + ledger.total_out()));
        Ok(())
    })
    .unwrap();
}

#[test]
fn a_drained_tank_limits_then_depletes_without_overdraw() {
    // A small tank, a large demand: the force part must be limited, then disabled, and the
    // tank must stop at T_l, not below it.
    let c = Contact {
        mass: 1.0,
        k_wall: 1000.0,
        f_d: 40.0,
        kp: 1.0,
        ki: 50.0,
        t0: 0.05,
        v0: 0.0,
        kappa: 2.0,
    };
    let (ledger, _, violations) = run_contact(&c, 5_000);
    assert_eq!(violations, 0);
    assert!(ledger.limited_ticks > 0);
    assert!(ledger.withheld_at_lower.value() > 0.0);
    assert!(ledger.to_force_part.value() > 0.0);
}

#[test]
fn the_alpha_gate_alone_overdraws_and_the_reservation_does_not() {
    // Negative control. With a zero bound (δ = 0) the reservation is empty and the tank is the
    // plain α gate of eq. (15) on T_k: the last interval before depletion overdraws. The same
    // motion with the true bound never does.
    let (t_l, t0, w, step) = (0.1, 1.0, 170.0, 1e-3);
    let run = |delta: f64| {
        let cfg = TankConfig::try_new(t_l, 2.0, t0).unwrap();
        let b = DisplacementBound::<U1>::try_new(Vector1::new(delta)).unwrap();
        let tank = SampledTank::try_new(cfg, b, 1.0).unwrap();
        let mut s = tank.initial_state();
        let mut min_t = f64::INFINITY;
        let mut dx = Vector1::zeros();
        for _ in 0..2_000 {
            tank.tick(
                &mut s,
                &SampledInput {
                    displacement: &dx,
                    dissipated: 0.0,
                    sampling: 0.0,
                    request: &Vector1::new(w),
                },
            );
            min_t = min_t.min(s.energy());
            // Always move 1 mm along the released force: 0.17 J per interval at full output.
            dx[0] = step;
        }
        (min_t, *s.ledger())
    };
    let (min_naive, l_naive) = run(0.0);
    assert!(min_naive < t_l - 0.05, "naive α gate stayed at {min_naive}");
    assert!(l_naive.bound_violations > 0);
    assert!(l_naive.overdraft.value() > 0.0);
    let (min_reserved, l_reserved) = run(step);
    assert!(
        min_reserved >= t_l - 1e-12,
        "reserved tank fell to {min_reserved}"
    );
    assert_eq!(l_reserved.bound_violations, 0);
    assert!(l_reserved.to_force_part.value() <= t0 - t_l + 1e-12);
    // It still delivers (almost) all it has: the reservation is not a waste of energy.
    assert!(l_reserved.to_force_part.value() > 0.99 * (t0 - t_l));
}
