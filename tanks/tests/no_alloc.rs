//! The per-tick path allocates nothing: a counting global allocator around `SampledTank::tick`
//! and `ContinuousTank::evaluate_into`, for fixed (`U6`) and dynamic (`Dyn`) ports.
// The counting allocator is phorce-core's (`phorce_core::testing`).

use nalgebra::{DVector, Dyn, U6, Vector6};
use phorce_core::testing::{CountingAllocator, allocations as allocations_in};
use phorce_tanks::{
    ContinuousInput, ContinuousTank, DisplacementBound, SampledInput, SampledTank, TankConfig,
};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn ticks_do_not_allocate() {
    let cfg = TankConfig::try_new(1e-3, 20.0, 1.0).unwrap();

    let tank = SampledTank::try_new(
        cfg,
        DisplacementBound::<U6>::try_new(Vector6::repeat(1e-3)).unwrap(),
        2.0,
    )
    .unwrap();
    let mut state = tank.initial_state();
    let dx = Vector6::repeat(5e-4);
    let req = Vector6::repeat(30.0);
    let bad = Vector6::repeat(f64::NAN);
    let n = allocations_in(|| {
        for k in 0..1000 {
            let displacement = if k % 100 == 7 { &bad } else { &dx };
            tank.tick(
                &mut state,
                &SampledInput {
                    displacement,
                    dissipated: 1e-4,
                    sampling: 0.0,
                    request: &req,
                },
            );
        }
    });
    assert_eq!(n, 0, "SampledTank<U6>::tick allocated");

    let tank = SampledTank::try_new(
        cfg,
        DisplacementBound::<Dyn>::try_new(DVector::from_element(7, 1e-3)).unwrap(),
        2.0,
    )
    .unwrap();
    let mut state = tank.initial_state();
    let dx = DVector::from_element(7, 5e-4);
    let req = DVector::from_element(7, 30.0);
    let short = DVector::from_element(3, 30.0);
    let n = allocations_in(|| {
        for k in 0..1000 {
            let request = if k % 100 == 7 { &short } else { &req };
            tank.tick(
                &mut state,
                &SampledInput {
                    displacement: &dx,
                    dissipated: 1e-4,
                    sampling: 0.0,
                    request,
                },
            );
        }
    });
    assert_eq!(n, 0, "SampledTank<Dyn>::tick allocated");

    let tank = ContinuousTank::new(cfg);
    let v = Vector6::repeat(0.1);
    let p = Vector6::repeat(1.0);
    let mut omega = Vector6::zeros();
    let n = allocations_in(|| {
        for _ in 0..1000 {
            tank.evaluate_into(
                1.2,
                &ContinuousInput {
                    velocity: &v,
                    damping_power: 0.1,
                    proportional: &p,
                    derivative: &v,
                    integral: &p,
                },
                &mut omega,
            );
        }
    });
    assert_eq!(n, 0, "ContinuousTank::evaluate_into allocated");
}
