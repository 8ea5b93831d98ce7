//! The per-tick path allocates nothing: a counting global allocator around `SampledTank::tick`
//! and `ContinuousTank::evaluate_into`, for fixed (`U6`) and dynamic (`Dyn`) ports.
// A global allocator needs `unsafe impl GlobalAlloc`; this test binary is the only place in
// the crate that does so, and it only forwards to the system allocator.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::{DVector, Dyn, U6, Vector6};
use phorce_tanks::{
    ContinuousInput, ContinuousTank, DisplacementBound, SampledInput, SampledTank, TankConfig,
};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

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
