//! The two readings of the tank law below `T_l` and the reserve derived from measured speeds,
//! over random runs with fixed seeds:
//!
//! (a) under `Detach::PaperFig4`, once the tank is detached (at the start, `T(0) < T_l`, or
//!     after an overdraw) its energy never changes again and it releases nothing, whatever
//!     the damping offers; the ledger identity holds at every tick under both readings;
//! (b) with the reservation derived from the measured flow (`AccelerationBound`) and motions
//!     whose acceleration respects the bound (any speed), the graded release keeps
//!     `T_k ≥ T_l` at every tick and no interval is counted as a violation.

use nalgebra::{U6, Vector6};
use phorce_core::rng::SplitMix64;
use phorce_tanks::{
    AccelerationBound, Detach, DisplacementBound, Release, SampledInput, SampledTank, TankConfig,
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

/// The per-tick signals of one case: core's seeded generator, uniform in `[-1, 1)`.
struct Stream(SplitMix64);

impl Stream {
    fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }

    fn unit(&mut self) -> f64 {
        self.0.uniform(-1.0, 1.0)
    }
}

#[test]
fn a_detached_tank_never_changes_and_the_books_close() {
    let strategy = (
        0.1f64..5.0,
        0.01f64..1.0,
        any::<bool>(),
        any::<bool>(),
        any::<u64>(),
    );
    runner(0x15_0001, 64)
        .run(&strategy, |(t_l, t0_frac, paper, hard, seed)| {
            let detach = if paper {
                Detach::PaperFig4
            } else {
                Detach::Eq12
            };
            // Under the detach reading start below T_l half of the time.
            let t0 = if paper && t0_frac < 0.5 {
                t_l * t0_frac
            } else {
                t_l * (1.0 + 3.0 * t0_frac)
            };
            let cfg = TankConfig::try_with_detach(t_l, 20.0, t0, detach).unwrap();
            let bound = DisplacementBound::<U6>::try_new(Vector6::repeat(1e-3)).unwrap();
            let release = if hard {
                Release::HardSwitch
            } else {
                Release::Graded
            };
            let tank = SampledTank::try_new(cfg, bound, 2.0)
                .unwrap()
                .with_release(release);
            let mut s = tank.initial_state();
            let mut rng = Stream::new(seed);
            let mut frozen: Option<f64> = s.detached().then(|| s.energy());
            for _ in 0..2000 {
                // Motions up to 3x the bound (violations happen), forces up to 200 N.
                let dx = Vector6::from_fn(|_, _| 3e-3 * rng.unit());
                let w = Vector6::from_fn(|_, _| 200.0 * rng.unit());
                let q = 0.05 * (rng.unit() + 1.0);
                tank.tick(
                    &mut s,
                    &SampledInput {
                        displacement: &dx,
                        dissipated: q,
                        sampling: 0.0,
                        request: &w,
                    },
                );
                let l = s.ledger();
                let m = l.magnitude(t0);
                prop_assert!((l.balance(t0) - s.energy()).abs() <= 1e-12 * m.max(1.0));
                if let Some(e) = frozen {
                    prop_assert_eq!(s.energy(), e);
                    prop_assert!(s.output().iter().all(|v| *v == 0.0));
                    prop_assert!(s.detached());
                } else if s.detached() {
                    prop_assert!(paper && s.energy() < t_l);
                    // Detached at this tick: released nothing for the next interval.
                    prop_assert!(s.output().iter().all(|v| *v == 0.0));
                    frozen = Some(s.energy());
                }
                if !paper {
                    prop_assert!(!s.detached());
                }
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn the_measured_reserve_holds_the_lower_limit_at_any_speed() {
    let strategy = (0.05f64..2.0, 1.0f64..4.0, 10.0f64..2000.0, any::<u64>());
    runner(0x15_0002, 64)
        .run(&strategy, |(t_l, kappa, a_max, seed)| {
            let h = 1e-3;
            let cfg = TankConfig::try_new(t_l, 20.0, 2.0 * t_l).unwrap();
            // The fixed bound (0.1 rad/s) is far below the speeds of the run: it would be
            // violated all the time; the measured one never is.
            let fixed = DisplacementBound::<U6>::from_flow_limits(Vector6::repeat(0.1), h).unwrap();
            let acc = AccelerationBound::try_new(Vector6::repeat(a_max), h).unwrap();
            let tank = SampledTank::try_new(cfg, fixed, kappa)
                .unwrap()
                .with_measured_reserve(acc)
                .unwrap();
            let mut s = tank.initial_state();
            let mut rng = Stream::new(seed);
            let mut v = Vector6::from_fn(|_, _| 5.0 * rng.unit());
            let mut dx = Vector6::zeros();
            for _ in 0..3000 {
                let w = Vector6::from_fn(|_, _| 100.0 * rng.unit());
                let q = 0.01 * (rng.unit() + 1.0);
                let r = tank.tick_with_flow(
                    &mut s,
                    &SampledInput {
                        displacement: &dx,
                        dissipated: q,
                        sampling: 0.0,
                        request: &w,
                    },
                    &v,
                );
                prop_assert!(!r.bound_violated);
                prop_assert!(
                    s.energy() >= t_l - 1e-12 * 20.0,
                    "T = {} < T_l = {t_l}",
                    s.energy()
                );
                // The next interval: a constant acceleration within the bound (the exact
                // displacement v h + ½ u h², the speed v + u h), speeds up to ~10 rad/s.
                let u = Vector6::from_fn(|_, _| a_max * rng.unit() * (1.0 - 1e-9));
                dx = v * h + u * (0.5 * h * h);
                v += u * h;
                v = v.map(|x| x.clamp(-10.0, 10.0));
            }
            prop_assert_eq!(s.ledger().bound_violations, 0);
            Ok(())
        })
        .unwrap();
}

#[test]
fn the_releases_are_named_as_the_scenario_files_spell_them() {
    // The names of Release::name's docs, both ways, and an unknown name refused.
    use phorce_tanks::Release;
    for (release, name) in [
        (Release::Graded, "graded"),
        (Release::HardSwitch, "hard-switch"),
    ] {
        assert_eq!(release.name(), name);
        assert_eq!(Release::from_name(name), Some(release));
    }
    assert_eq!(Release::from_name("hard"), None);
}

/// A tank keeps the release and the measured reserve it was built with: the default is the
/// graded release without a measured reserve; `with_release` and `with_measured_reserve`
/// give back what they were handed (the bound's own values, `a · h²/2` at rest: 0.3 m/s² at
/// 1 ms gives 1.5e-7 m per axis).
#[test]
fn a_tank_reports_the_release_and_the_reserve_it_was_built_with() {
    let cfg = TankConfig::try_new(0.5, 10.0, 2.0).unwrap();
    let bound = DisplacementBound::try_new(Vector6::repeat(1e-4)).unwrap();
    let plain = SampledTank::<U6>::try_new(cfg, bound.clone(), 2.0).unwrap();
    assert_eq!(plain.release(), Release::Graded);
    assert!(plain.measured_reserve().is_none());
    let acceleration = AccelerationBound::try_new(Vector6::repeat(0.3), 1e-3).unwrap();
    let built = SampledTank::<U6>::try_new(cfg, bound, 2.0)
        .unwrap()
        .with_release(Release::HardSwitch)
        .with_measured_reserve(acceleration)
        .unwrap();
    assert_eq!(built.release(), Release::HardSwitch);
    let reserve = built.measured_reserve().expect("the measured reserve");
    assert_eq!(reserve.period(), 1e-3);
    for v in reserve.at_rest().iter() {
        assert!((v - 0.5 * 0.3 * 1e-6).abs() <= 1e-22, "at rest {v}");
    }
}

/// A tank started below `T_l` (the detach reading, `T(0) < T_l`) owes nothing for sampling
/// before its first tick: the sampling debt is `T_l − T` only "while sampling charges keep `T`
/// below `T_l`" (its docs), and none has been made. (What the debt reads after the first
/// tick of such a tank, when the floor follows `T` below `T_l` without any charge, is a
/// question for the tank's owner, so not pinned here.)
#[test]
fn a_tank_started_below_its_lower_limit_owes_no_sampling_debt_before_its_first_tick() {
    let cfg = TankConfig::try_with_detach(0.5, 10.0, 0.2, Detach::PaperFig4).unwrap();
    let bound = DisplacementBound::try_new(Vector6::repeat(1e-4)).unwrap();
    let tank = SampledTank::<U6>::try_new(cfg, bound, 2.0).unwrap();
    let state = tank.initial_state();
    assert_eq!(state.energy(), 0.2);
    assert_eq!(state.sampling_debt(), 0.0);
}
