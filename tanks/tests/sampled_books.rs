//! The sampled tank's books, tick by tick, against a hand-kept ledger.
//!
//! One scripted run of a one-axis tank visits every outcome (limited, nominal, energy returned,
//! refused at `T^u`, at `T^u` without refusal, limited while full, withheld at the lower limit,
//! a violated bound that overdraws, depleted, a fault, refilled), and every amount, flag and
//! counter is compared with the value worked out by hand from the module docs' booking rules
//! (`sampled.rs`): `E = w_{k−1}ᵀΔx`, `T' = T + in − out`, `refused = max(T' − T^u, 0)`,
//! `s = min(1, (T − T_l)/(κ Σ|w|δ))`, `withheld += w_reqᵀΔx − E` when `w ≠ w_req`.
//!
//! All numbers are dyadic fractions (T_l = 1/8, δ = 1/16, κ = 2, efforts and displacements
//! with short binary expansions), so every sum is exact in binary and the comparisons are exact
//! equalities: any change to a booking rule, a counter or a flag shows.

use nalgebra::{DVector, Dyn, U1, Vector1};
use phorce_tanks::{
    Detach, DisplacementBound, SampledInput, SampledTank, TankConfig, TankStatus, TickReport,
};

const T_L: f64 = 0.125;
const T_U: f64 = 2.0;
const T_0: f64 = 1.0;
const DELTA: f64 = 0.0625;
const KAPPA: f64 = 2.0;

fn tank() -> SampledTank<U1> {
    let cfg = TankConfig::try_new(T_L, T_U, T_0).unwrap();
    let bound = DisplacementBound::try_new(Vector1::new(DELTA)).unwrap();
    SampledTank::try_new(cfg, bound, KAPPA).unwrap()
}

/// What one tick should report and leave behind, worked out by hand.
struct Expected {
    status: TankStatus,
    energy: f64,
    delivered: f64,
    stored: f64,
    refused: f64,
    scale: f64,
    released: f64,
    full: bool,
    bound_violated: bool,
}

#[test]
fn the_initial_state_and_accessors() {
    let tank = tank();
    assert_eq!(tank.reserve_factor(), KAPPA);
    assert_eq!(tank.dim(), 1);
    assert_eq!(tank.bound().per_axis()[0], DELTA);
    assert_eq!(tank.config().initial_energy(), T_0);
    let s = tank.initial_state();
    assert_eq!(s.energy(), T_0);
    // x_t = √(2T) = √2 for T = 1.
    assert_eq!(s.x_t(), 2f64.sqrt());
    assert_eq!(s.output()[0], 0.0);
    assert_eq!(s.request()[0], 0.0);
    assert_eq!(s.reserved(), 0.0);
    assert_eq!(
        *s.last_report(),
        TickReport {
            energy: T_0,
            ..TickReport::default()
        }
    );
    assert_eq!(s.ledger().ticks, 0);
    assert_eq!(s.ledger().balance(T_0), T_0);
}

#[test]
fn a_tank_started_below_its_lower_limit_reports_itself_detached_from_the_start() {
    // Under Detach::PaperFig4 a tank with T(0) = T_l/2 < T_l starts detached (config docs,
    // `starts_detached`: T_0 < T_l); its initial report, before any tick, says so in both the
    // flag and the status, and carries T(0) (found by the mutation run of session 7: the
    // `detached` field of the initial report could be dropped and no test failed).
    let cfg = TankConfig::try_with_detach(T_L, T_U, T_L / 2.0, Detach::PaperFig4).unwrap();
    let bound = DisplacementBound::try_new(Vector1::new(DELTA)).unwrap();
    let tank = SampledTank::try_new(cfg, bound, KAPPA).unwrap();
    let s = tank.initial_state();
    assert_eq!(
        *s.last_report(),
        TickReport {
            energy: T_L / 2.0,
            detached: true,
            status: TankStatus::Detached,
            ..TickReport::default()
        }
    );
}

#[test]
fn every_booking_and_counter_of_a_scripted_run() {
    let tank = tank();
    let mut s = tank.initial_state();
    use TankStatus::*;
    // (Δx, dissipated, request) for the tick, and what it must give. Energies in J.
    #[rustfmt::skip]
    let script: [(f64, f64, f64, Expected); 12] = [
        // 1. Worst case 8·δ = 0.5 J, κ·0.5 = 1 > T − T_l = 0.875: s = 0.875, w = 7.
        (0.0, 0.0, 8.0, Expected { status: Limited, energy: 1.0, delivered: 0.0, stored: 0.0,
            refused: 0.0, scale: 0.875, released: 7.0, full: false, bound_violated: false }),
        // 2. E = 7·(1/32) = 0.21875, in 0.25: T = 1.03125; withheld 8/32 − 7/32 = 1/32.
        //    Request 1: κ·δ = 0.125 ≤ 0.90625, s = 1.
        (0.03125, 0.25, 1.0, Expected { status: Nominal, energy: 1.03125, delivered: 0.21875,
            stored: 0.25, refused: 0.0, scale: 1.0, released: 1.0, full: false,
            bound_violated: false }),
        // 3. Against the held force, at the bound (|Δx| = δ is admitted): E = −1/16 returned.
        (-0.0625, 0.0, 1.0, Expected { status: Nominal, energy: 1.09375, delivered: -0.0625,
            stored: 0.0625, refused: 0.0, scale: 1.0, released: 1.0, full: false,
            bound_violated: false }),
        // 4. In 1 J: T' = 2.09375, refused 0.09375, stored 0.90625, T = T^u. A zero request
        //    reserves nothing: s = 1.
        (0.0, 1.0, 0.0, Expected { status: Full, energy: 2.0, delivered: 0.0, stored: 0.90625,
            refused: 0.09375, scale: 1.0, released: 0.0, full: true, bound_violated: false }),
        // 5. At T^u with nothing to refuse: still full.
        (0.0, 0.0, 0.0, Expected { status: Full, energy: 2.0, delivered: 0.0, stored: 0.0,
            refused: 0.0, scale: 1.0, released: 0.0, full: true, bound_violated: false }),
        // 6. Full and limited at once (Limited is the more severe): κ·16·δ = 2 > 1.875,
        //    s = 15/16, w = 15, reserved 15/16.
        (0.0, 0.0, 16.0, Expected { status: Limited, energy: 2.0, delivered: 0.0, stored: 0.0,
            refused: 0.0, scale: 0.9375, released: 15.0, full: true, bound_violated: false }),
        // 7. E = 15/16: T = 1.0625; withheld 16/16 − 15/16 = 1/16 (total 3/32).
        (0.0625, 0.0, 0.0, Expected { status: Nominal, energy: 1.0625, delivered: 0.9375,
            stored: 0.0, refused: 0.0, scale: 1.0, released: 0.0, full: false,
            bound_violated: false }),
        // 8. κ·16·δ = 2 > 0.9375: s = 0.46875, w = 7.5, reserved 0.46875.
        (0.0, 0.0, 16.0, Expected { status: Limited, energy: 1.0625, delivered: 0.0,
            stored: 0.0, refused: 0.0, scale: 0.46875, released: 7.5, full: false,
            bound_violated: false }),
        // 9. Δx = 4δ violates the bound: E = 7.5/4 = 1.875 booked anyway, T = −0.8125,
        //    overdraft 1.875 − 0.46875 = 1.40625, withheld 16/4 − 1.875 = 2.125 (total
        //    2.21875). T − T_l < 0: depleted for the next interval, reported as Overdrawn.
        (0.25, 0.0, 16.0, Expected { status: Overdrawn, energy: -0.8125, delivered: 1.875,
            stored: 0.0, refused: 0.0, scale: 0.0, released: 0.0, full: false,
            bound_violated: true }),
        // 10. Nothing released: nothing delivered, nothing withheld (16·0 − 0).
        (0.0, 0.0, 16.0, Expected { status: Depleted, energy: -0.8125, delivered: 0.0,
            stored: 0.0, refused: 0.0, scale: 0.0, released: 0.0, full: false,
            bound_violated: false }),
        // 11. A fault: the (zero) reservation is charged, the force part stays off; not a
        //     depleted tick.
        (f64::NAN, 0.0, 16.0, Expected { status: Fault, energy: -0.8125, delivered: 0.0,
            stored: 0.0, refused: 0.0, scale: 0.0, released: 0.0, full: false,
            bound_violated: false }),
        // 12. Refilled by 1.5 J: T = 0.6875, κ·4·δ = 0.5 ≤ 0.5625, s = 1.
        (0.0, 1.5, 4.0, Expected { status: Nominal, energy: 0.6875, delivered: 0.0,
            stored: 1.5, refused: 0.0, scale: 1.0, released: 4.0, full: false,
            bound_violated: false }),
    ];
    for (k, (dx, q, w, e)) in script.into_iter().enumerate() {
        let tick = k + 1;
        let r = tank.tick(
            &mut s,
            &SampledInput {
                displacement: &Vector1::new(dx),
                dissipated: q,
                sampling: 0.0,
                request: &Vector1::new(w),
            },
        );
        assert_eq!(r.status, e.status, "tick {tick}");
        assert_eq!(r.energy, e.energy, "tick {tick}");
        assert_eq!(s.energy(), e.energy, "tick {tick}");
        assert_eq!(r.delivered, e.delivered, "tick {tick}");
        assert_eq!(r.stored, e.stored, "tick {tick}");
        assert_eq!(r.refused, e.refused, "tick {tick}");
        assert_eq!(r.scale, e.scale, "tick {tick}");
        assert_eq!(s.output()[0], e.released, "tick {tick}");
        assert_eq!(s.request()[0], w, "tick {tick}");
        assert_eq!(r.reserved, e.released.abs() * DELTA, "tick {tick}");
        assert_eq!(s.reserved(), r.reserved, "tick {tick}");
        assert_eq!(r.full, e.full, "tick {tick}");
        assert_eq!(r.bound_violated, e.bound_violated, "tick {tick}");
        assert_eq!(r.charged_on_fault, 0.0, "tick {tick}");
        assert_eq!(*s.last_report(), r, "tick {tick}");
        assert_eq!(s.ledger().ticks, tick as u64);
        // x_t is the state of energy T (½x_t² = T, to one rounding of the square root), and
        // 0 once an overdraw took T below zero.
        if e.energy >= 0.0 {
            assert!(
                (0.5 * s.x_t() * s.x_t() - e.energy).abs() <= 4e-16 * e.energy,
                "tick {tick}"
            );
            assert!(s.x_t() > 0.0);
        } else {
            assert_eq!(s.x_t(), 0.0, "tick {tick}");
        }
        assert_eq!(s.ledger().balance(T_0), s.energy(), "tick {tick}");
    }
    let l = s.ledger();
    assert_eq!(l.from_dissipation.value(), 0.25 + 1.0 + 1.5);
    assert_eq!(l.returned_by_force_part.value(), 0.0625);
    assert_eq!(l.to_force_part.value(), 0.21875 + 0.9375 + 1.875);
    assert_eq!(l.charged_on_fault.value(), 0.0);
    assert_eq!(l.refused_at_upper.value(), 0.09375);
    assert_eq!(l.withheld_at_lower.value(), 0.03125 + 0.0625 + 2.125);
    assert_eq!(l.overdraft.value(), 1.40625);
    assert_eq!(l.injected_by_dissipation.value(), 0.0);
    assert_eq!(l.ticks, 12);
    assert_eq!(l.limited_ticks, 3, "ticks 1, 6, 8 (not the depleted ones)");
    assert_eq!(l.depleted_ticks, 2, "ticks 9, 10 (not the fault)");
    assert_eq!(l.full_ticks, 3, "ticks 4, 5, 6");
    assert_eq!(l.faults, 1);
    assert_eq!(l.bound_violations, 1);
    assert_eq!(s.x_t(), 1.375f64.sqrt()); // √(2 · 0.6875)
}

/// A fault charges the reservation it had made (here 0.25 J for w = 4 over δ), credits
/// nothing (not even a finite dissipation: it was computed from the unknown displacement),
/// and counts as a fault, not as depleted; a negative dissipation is recorded as injected and
/// paid by the tank (what the held damping created by sampling).
#[test]
fn a_fault_charges_the_reservation_and_only_that() {
    let tank = tank();
    let mut s = tank.initial_state();
    let input = |dx: f64, q: f64, w: f64| (Vector1::new(dx), q, Vector1::new(w));
    let tick = |s: &mut _, (dx, q, w): (Vector1<f64>, f64, Vector1<f64>)| {
        tank.tick(
            s,
            &SampledInput {
                displacement: &dx,
                dissipated: q,
                sampling: 0.0,
                request: &w,
            },
        )
    };
    // The injected 0.25 J is paid: T = 0.75; T − T_l = 0.625 ≥ κ·4·δ = 0.5: w = 4 released
    // in full, 0.25 J reserved.
    let r = tick(&mut s, input(0.0, -0.25, 4.0));
    assert_eq!((r.status, r.reserved), (TankStatus::Nominal, 0.25));
    assert_eq!((r.charged_for_sampling, r.unpaid_sampling), (0.25, 0.0));
    assert_eq!(s.energy(), 0.75);
    assert_eq!(s.ledger().injected_by_dissipation.value(), 0.25);
    assert_eq!(s.ledger().charged_for_sampling.value(), 0.25);
    let r = tick(&mut s, input(f64::INFINITY, 0.5, 4.0));
    assert_eq!(r.status, TankStatus::Fault);
    assert_eq!(r.charged_on_fault, 0.25);
    assert_eq!((r.delivered, r.stored, r.scale), (0.0, 0.0, 0.0));
    // T = 0.75 − 0.25 (charged); the 0.5 J of dissipation is not credited.
    assert_eq!(s.energy(), 0.5);
    assert_eq!(s.ledger().from_dissipation.value(), 0.0);
    assert_eq!(s.output()[0], 0.0);
    assert_eq!(s.ledger().charged_on_fault.value(), 0.25);
    assert_eq!(s.ledger().to_force_part.value(), 0.0);
    assert_eq!(s.ledger().withheld_at_lower.value(), 0.0);
    assert_eq!((s.ledger().faults, s.ledger().depleted_ticks), (1, 0));
    assert_eq!(s.ledger().balance(T_0), s.energy());
    // A non-finite dissipation credits nothing; the displacement is still booked.
    let r = tick(&mut s, input(0.0, f64::NAN, 4.0));
    assert_eq!((r.status, r.stored), (TankStatus::Fault, 0.0));
    assert_eq!(s.energy(), 0.5);
    assert_eq!(s.ledger().faults, 2);
    // Back from the fault: T − T_l = 0.375 < κ·4·δ = 0.5, s = 0.75.
    let r = tick(&mut s, input(0.0, 0.0, 4.0));
    assert_eq!((r.status, s.output()[0]), (TankStatus::Limited, 3.0));
    assert_eq!(s.ledger().balance(T_0), s.energy());
}

/// The per-axis worst case of a `Dyn` tank: `Σ|wᵢ|δᵢ` with mixed signs, and a limited scale
/// from it; a mis-sized request releases and records zero.
#[test]
fn dyn_tank_reserves_the_sum_over_axes() {
    let cfg = TankConfig::try_new(T_L, T_U, T_0).unwrap();
    let bound =
        DisplacementBound::<Dyn>::try_new(DVector::from_vec(vec![0.0625, 0.125, 0.25])).unwrap();
    let tank = SampledTank::try_new(cfg, bound, KAPPA).unwrap();
    assert_eq!(tank.dim(), 3);
    let mut s = tank.initial_state();
    // |2|/16 + |−1|/8 + |1|/4 = 0.5 J; κ·0.5 = 1 > 0.875: s = 0.875.
    let r = tank.tick(
        &mut s,
        &SampledInput {
            displacement: &DVector::zeros(3),
            dissipated: 0.0,
            sampling: 0.0,
            request: &DVector::from_vec(vec![2.0, -1.0, 1.0]),
        },
    );
    assert_eq!(
        (r.status, r.scale, r.reserved),
        (TankStatus::Limited, 0.875, 0.4375)
    );
    assert_eq!(s.output().as_slice(), &[1.75, -0.875, 0.875]);
    // Moving (1/32, −1/16, 0): E = 1.75/32 + 0.875/16 = 0.109375.
    let r = tank.tick(
        &mut s,
        &SampledInput {
            displacement: &DVector::from_vec(vec![0.03125, -0.0625, 0.0]),
            dissipated: 0.0,
            sampling: 0.0,
            request: &DVector::from_element(2, 1.0),
        },
    );
    assert_eq!(r.delivered, 0.109375);
    assert_eq!(r.status, TankStatus::Fault);
    assert_eq!(s.energy(), T_0 - 0.109375);
    assert_eq!(s.request().as_slice(), &[0.0, 0.0, 0.0]);
    assert_eq!(s.output().as_slice(), &[0.0, 0.0, 0.0]);
    // Withheld: w_reqᵀΔx − E = (2/32 + 1/16) − 0.109375 = 0.015625.
    assert_eq!(s.ledger().withheld_at_lower.value(), 0.015625);
}

/// An inflow so large (1e17 J in one interval) that `T + inflow` rounds `T` away: the refusal
/// is still reported (`full`, `refused > 0`), `T` is `T^u` exactly (regression: it was
/// `(T + in) − refused` in f64, which is 0 here: beyond ~2⁵² T^u per interval the
/// subtraction rounds `T^u` away) and the books close to round-off of their magnitude.
#[test]
fn an_absurd_inflow_is_refused_and_reported() {
    let tank = tank();
    let mut s = tank.initial_state();
    let r = tank.tick(
        &mut s,
        &SampledInput {
            displacement: &Vector1::zeros(),
            dissipated: 1e17,
            sampling: 0.0,
            request: &Vector1::zeros(),
        },
    );
    assert!(r.full);
    assert!(r.refused > 0.0);
    assert_eq!(s.energy(), T_U);
    assert_eq!(s.ledger().full_ticks, 1);
    let l = s.ledger();
    assert!((l.balance(T_0) - s.energy()).abs() <= 1e-15 * l.magnitude(T_0));
}
