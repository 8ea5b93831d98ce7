//! Throughput of `phorce-verify`'s instantaneous audit on the paper's closed loop:
//!
//! - `verify/instantaneous/lwr3/flexible-closed-loop`: audit cases per second (criterion's
//!   `elem/s`) for the 7-DOF flexible-joint lwr3 (links, joint springs, motors; 35 states) with
//!   a wall at the end effector (7 states) and the unified controller with tank as a
//!   `phorce_control::ControllerBlock` (14 states), `Const<7>`. One case = generating a random
//!   state and random `F_ext`, `Ḟ_ext` (forward kinematics for the contact frame's pose),
//!   evaluating `ẋ`, `y`, `d` of the 56-state diagram, and `Ḣ` by the sixth-order
//!   finite-difference of the storage (six or eight storage evaluations, each with the static
//!   equivalent `q̄(θ)` of the controller), with the balance `Ḣ = yᵀu − d` checked. The
//!   audit's own setup (a proptest runner, a few allocations) is amortised over 256 cases per
//!   iteration. Goal of issue 6: ≥ 10⁴ cases/s on one core.
//! - `verify/instantaneous/leaf/{spring-ph,mass-fd}`: the same for leaf blocks (see
//!   [`leaf_audits`]); goal of issue 16: ≥ 10⁵ cases/s.

mod common;

use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{Const, SVector, Vector3, Vector6};
use phorce_benches::Robot;
use phorce_control::{ControlledRobot, UnifiedController, UnifiedParams};
use phorce_dynamics::environment::Wall;
use phorce_verify::controller::closed_loop::flexible_closed_loop;
use phorce_verify::controller::{ControllerCaseRanges, reference_near};
use phorce_verify::instantaneous::InstantaneousAudit;

/// Cases per timed iteration.
const CASES: u32 = 256;

/// Cases per timed iteration of the leaf audits.
const LEAF_CASES: u32 = 4096;

fn flexible_closed_loop_audit(c: &mut Criterion) {
    let model = Robot::Lwr3.flexible_model::<Const<7>>();
    let q0 = [0.0, 0.3, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];
    let ctrl = UnifiedController::try_new(
        ControlledRobot::Flexible(model.clone()),
        Robot::Lwr3.ee_frame(),
        UnifiedParams::default(),
    )
    .expect("default parameters are valid");
    let reference = reference_near(
        &ctrl,
        &SVector::<f64, 7>::from(q0),
        Vector3::new(0.0, 0.0, -0.15),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    )
    .expect("a reference at q0");
    let ranges = ControllerCaseRanges::around(&q0, &ctrl);
    let frame = ctrl.frame();
    // The wall through the end effector at q0, facing up: about half the cases touch it.
    let p = reference.setpoint.translation.vector + Vector3::new(0.0, 0.0, 0.15);
    let wall = Wall::try_new(p, Vector3::z(), 2.5e3, 20.0).expect("a valid wall");
    let cl = flexible_closed_loop(&model, ctrl, reference, wall).expect("the closed loop");
    let cases = cl
        .cases(&model, frame, &ranges, 0.02)
        .expect("the case strategy");
    let mut g = c.benchmark_group("verify");
    g.throughput(Throughput::Elements(u64::from(CASES)));
    let mut seed = phorce_benches::SEED;
    g.bench_function("instantaneous/lwr3/flexible-closed-loop", |b| {
        b.iter(|| {
            seed = seed.wrapping_add(1);
            let r = InstantaneousAudit::new(&cl.diagram)
                .with_cases(CASES)
                .with_seed(seed)
                .with_balance(true)
                .run(cases.clone())
                .expect("a well-formed audit");
            assert!(r.verdict.is_pass(), "{r}");
            black_box(r.min_margin)
        })
    });
    g.finish();
}

/// `verify/instantaneous/leaf/{spring-ph,mass-fd}`: audit cases per second of leaf blocks
/// of phorce-core — a port-Hamiltonian spring (exact gradient, checked against the
/// differenced storage, and its `J`, `R` on the first cases) and a mass (finite-difference
/// rate of its storage), each on the default mixed strategy, balance checked. Goal of issue
/// 16: ≥ 10⁵ cases/s.
fn leaf_audits(c: &mut Criterion) {
    use phorce_core::port::Cartesian;
    use phorce_core::primitives::{Mass, Spring};
    use phorce_verify::strategies::mixed;
    let spring = Spring::<Cartesian>::new(300.0);
    let mass = Mass::<Cartesian>::new(2.0);
    let cases = (mixed(6, 0.1), mixed(6, 1.0));
    let mut g = c.benchmark_group("verify");
    g.throughput(Throughput::Elements(u64::from(LEAF_CASES)));
    let mut seed = phorce_benches::SEED;
    g.bench_function("instantaneous/leaf/spring-ph", |b| {
        b.iter(|| {
            seed = seed.wrapping_add(1);
            let r = InstantaneousAudit::for_port_hamiltonian(&spring)
                .with_cases(LEAF_CASES)
                .with_seed(seed)
                .with_balance(true)
                .run(cases.clone())
                .expect("a well-formed audit");
            assert!(r.verdict.is_pass(), "{r}");
            black_box(r.min_margin)
        })
    });
    g.bench_function("instantaneous/leaf/mass-fd", |b| {
        b.iter(|| {
            seed = seed.wrapping_add(1);
            let r = InstantaneousAudit::new(&mass)
                .with_cases(LEAF_CASES)
                .with_seed(seed)
                .with_balance(true)
                .run(cases.clone())
                .expect("a well-formed audit");
            assert!(r.verdict.is_pass(), "{r}");
            black_box(r.min_margin)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = flexible_closed_loop_audit, leaf_audits
}
criterion_main!(benches);
