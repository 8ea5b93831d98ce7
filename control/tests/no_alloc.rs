//! The control path allocates nothing: a counting global allocator, armed per thread, around
//! one tick of every law (damping design with `J: 6×7` as `Const<7>`, impedance, PID, ρ), for
//! good data and for the bad-data safe paths.
//!
//! The counting allocator is phorce-core's (`phorce_core::testing`).

use std::hint::black_box;

use nalgebra::{
    Cholesky, DMatrix, Dyn, Isometry3, Matrix6, OMatrix, SMatrix, SVector, Translation3, U6, U7,
    UnitQuaternion, Vector3, Vector6,
};
use phorce_control::{
    CartesianImpedance, CartesianImpedanceParams, ContactShaping, ContactShapingParams,
    CriticalDamping, CriticalDampingParams, DampingScratch, ForcePid, ForcePidParams,
    ForcePidState, jacobian_transpose_into,
};
use phorce_core::testing::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Runs `f` with counting armed on this thread; returns its result and the allocation count.
fn allocations<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let mut out = None;
    let n = phorce_core::testing::allocations(|| out = Some(f()));
    (out.expect("the closure ran"), n)
}

#[test]
fn the_counter_counts() {
    let (_, n) = allocations(|| black_box(vec![1.0f64; 8]));
    assert!(n >= 1, "the counting allocator must see a Vec allocation");
}

type Jacobian7 = SMatrix<f64, 6, 7>;

fn fixture() -> (Jacobian7, SMatrix<f64, 7, 7>) {
    let j = Jacobian7::from_fn(|r, c| ((r * 7 + c) as f64 * 0.61).sin());
    let l = SMatrix::<f64, 7, 7>::from_fn(|r, c| {
        if r >= c {
            0.3 + ((r + 3 * c) as f64).cos().abs()
        } else {
            0.0
        }
    });
    (j, l * l.transpose())
}

fn pose(p: [f64; 3], r: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_scaled_axis(Vector3::from(r)),
    )
}

#[test]
fn one_tick_of_every_law_allocates_nothing_const7() {
    let impedance = CartesianImpedance::try_new(CartesianImpedanceParams::default()).unwrap();
    let damping = CriticalDamping::try_new(CriticalDampingParams::default()).unwrap();
    let pid = ForcePid::try_new(ForcePidParams::default()).unwrap();
    let rho = ContactShaping::try_new(ContactShapingParams::default()).unwrap();
    let (j, m) = fixture();
    let k = impedance.stiffness();
    let mut scratch = DampingScratch::new(U7);
    let mut state = ForcePidState::new();
    let mut d = Matrix6::zeros();
    let mut tau = SVector::<f64, 7>::zeros();
    let x = pose([-0.39, 0.0, 0.55], [0.1, -0.2, 0.05]);
    let xs = pose([-0.39, 0.0, 0.5], [0.0, 0.0, 0.0]);
    let twist = Vector6::new(0.01, 0.0, -0.02, 0.1, 0.0, 0.0);
    let f_d = Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
    let chol = Cholesky::new(m).unwrap();
    let mut bad_f = Vector6::new(0.0, 0.0, 9.0, 0.0, 0.0, 0.0);
    bad_f[1] = f64::NAN;
    let mut bad_j = j;
    bad_j[(3, 3)] = f64::INFINITY;
    let singular = Jacobian7::zeros();

    for tick in 0..3 {
        let (_, n) = allocations(|| {
            let s1 = damping.design_into(&k, &j, &m, &mut scratch, &mut d);
            let s2 = damping.design_with_cholesky_into(&k, &j, &chol, &mut scratch, &mut d);
            let s3 = damping.design_into(&k, &singular, &m, &mut scratch, &mut d);
            let s4 = damping.design_into(&k, &bad_j, &m, &mut scratch, &mut d);
            let w = impedance.wrench(&x, &xs, &twist, &d);
            let storage = impedance.storage(&x, &xs);
            let t_good = pid.update(
                &mut state,
                &Vector6::new(0.0, 0.0, 20.0, 0.0, 0.0, 0.0),
                &f_d,
                &Vector6::zeros(),
            );
            let t_bad = pid.update(&mut state, &bad_f, &f_d, &Vector6::zeros());
            let shaping = rho.shaping(&x, &xs, &f_d);
            let omega = shaping.apply(&t_good.wrench());
            jacobian_transpose_into(&j, &(w.total() + omega + t_bad.wrench()), &mut tau);
            black_box((s1, s2, s3, s4, storage, tau));
        });
        assert_eq!(
            n, 0,
            "tick {tick}: {n} heap allocations on the control path (Const<7>)"
        );
    }
    assert!(d.iter().all(|v| v.is_finite()));
    assert_eq!(state.faults().measurement, 3);
}

/// `Dyn` joints with buffers preallocated once: the design and the torque map allocate
/// nothing either.
#[test]
fn damping_design_allocates_nothing_dyn_with_scratch() {
    let (j, m) = fixture();
    let jd = OMatrix::<f64, U6, Dyn>::from_column_slice_generic(U6, Dyn(7), j.as_slice());
    let md = DMatrix::from_column_slice(7, 7, m.as_slice());
    let damping = CriticalDamping::try_new(CriticalDampingParams::default()).unwrap();
    let k = Matrix6::from_diagonal_element(1000.0);
    let mut scratch = DampingScratch::new(Dyn(7));
    let mut d = Matrix6::zeros();
    let mut tau = nalgebra::DVector::zeros(7);
    let (_, n) = allocations(|| {
        let s = damping.design_into(&k, &jd, &md, &mut scratch, &mut d);
        jacobian_transpose_into(&jd, &Vector6::repeat(1.0), &mut tau);
        black_box(s);
    });
    assert_eq!(
        n, 0,
        "{n} heap allocations in the Dyn design with preallocated scratch"
    );
}
