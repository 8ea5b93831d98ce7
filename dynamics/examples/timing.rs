//! Rough per-call timings of the algorithms on the Panda (`Const<7>` and `Dyn`), to compare
//! with the Pinocchio anchor (`shared/anchors/pinocchio-bench`). The real benchmarks live in
//! `benches/`; this is a quick check: `cargo run --release -p phorce-dynamics --example timing`.

use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OVector, U1};
use phorce_dynamics::{
    JointAllocator, RobotData, RobotModel, algorithms as alg, algorithms::ReferenceFrame, urdf,
};
use std::hint::black_box;
use std::time::Instant;

fn time(name: &str, mut f: impl FnMut()) {
    for _ in 0..1000 {
        f();
    }
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let n = 20_000;
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        best = best.min(t.elapsed().as_nanos() as f64 / n as f64);
    }
    println!("  {name:<22} {best:>8.0} ns");
}

fn run<D: Dim>(label: &str, model: &RobotModel<D>)
where
    DefaultAllocator: JointAllocator<D>,
{
    println!("{label}");
    let dim = model.dim();
    let mut d = RobotData::new(model);
    let q = OVector::<f64, D>::from_fn_generic(dim, U1, |i, _| 0.3 * i as f64 - 0.8);
    let v = OVector::<f64, D>::from_fn_generic(dim, U1, |i, _| 0.5 - 0.2 * i as f64);
    let a = OVector::<f64, D>::from_fn_generic(dim, U1, |i, _| 0.1 * i as f64);
    let f = model.frame_id("panda_hand_tcp").unwrap();
    time("forward kinematics", || {
        alg::forward_kinematics(model, &mut d, black_box(&q)).unwrap()
    });
    time("frame jacobian", || {
        alg::frame_jacobian(
            model,
            &mut d,
            black_box(&q),
            f,
            ReferenceFrame::WorldAligned,
        )
        .unwrap();
    });
    time("rnea", || {
        alg::rnea(model, &mut d, black_box(&q), &v, &a).unwrap();
    });
    time("gravity", || {
        alg::gravity(model, &mut d, black_box(&q)).unwrap();
    });
    time("nonlinear effects", || {
        alg::nonlinear_effects(model, &mut d, black_box(&q), &v).unwrap();
    });
    time("crba", || {
        alg::crba(model, &mut d, black_box(&q)).unwrap();
    });
    time("coriolis matrix", || {
        alg::coriolis_matrix(model, &mut d, black_box(&q), &v).unwrap();
    });
    time("aba", || {
        alg::aba(model, &mut d, black_box(&q), &v, &a).unwrap();
    });
    time("gravity derivative", || {
        alg::gravity_derivative(model, &mut d, black_box(&q)).unwrap();
    });
}

fn main() {
    let path = format!(
        "{}/tests/fixtures/urdf/panda_arm_fingers_fixed.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let model = urdf::load_file::<Const<7>>(&path).unwrap();
    run("panda Const<7>", &model);
    run("panda Dyn", &urdf::load_file::<Dyn>(&path).unwrap());
}
