//! No heap allocation in any algorithm after `RobotData` is built, for `Const` and `Dyn`.
//!
//! phorce-core's counting global allocator counts allocations of the current thread only
//! while `allocations` runs, so tests running in parallel do not disturb each other.

use nalgebra::{Const, DMatrix, DVector, DefaultAllocator, Dim, Dyn, OMatrix, OVector, U1, U6};
use phorce_core::testing::{CountingAllocator, allocations};
use phorce_dynamics::{
    FixedPointOptions, FlexibleJointModel, JointAllocator, RobotData, RobotModel,
    algorithms as alg, algorithms::ReferenceFrame, urdf,
};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn the_counter_sees_allocations() {
    let n = allocations(|| {
        let v = std::hint::black_box(vec![1u8; 16]);
        drop(v);
    });
    assert_eq!(n, 1);
}

fn every_algorithm_allocation_free<D: Dim>(
    model: &RobotModel<D>,
    frame: &str,
    flexible: Option<&FlexibleJointModel<D>>,
) where
    DefaultAllocator: JointAllocator<D>,
{
    let dim = model.dim();
    let frame = model.frame_id(frame).unwrap();
    let mut data = RobotData::new(model);
    let q = OVector::<f64, D>::from_fn_generic(dim, U1, |i, _| 0.3 * i as f64 - 0.8);
    let v = OVector::<f64, D>::from_fn_generic(dim, U1, |i, _| 0.5 - 0.2 * i as f64);
    let a = OVector::<f64, D>::from_fn_generic(dim, U1, |i, _| 0.1 * i as f64);
    let mut jac = OMatrix::<f64, U6, D>::zeros_generic(U6, dim);
    let mut out = OVector::<f64, D>::zeros_generic(dim, U1);
    let mut out2 = OVector::<f64, D>::zeros_generic(dim, U1);
    let mut dq = OMatrix::<f64, D, D>::zeros_generic(dim, dim);
    let n = allocations(|| {
        for _ in 0..3 {
            alg::forward_kinematics(model, &mut data, &q).unwrap();
            alg::forward_kinematics_joints(model, &mut data, &q).unwrap();
            alg::update_frame_placements(model, &mut data);
            alg::forward_kinematics_velocity(model, &mut data, &q, &v).unwrap();
            alg::frame_jacobian(model, &mut data, &q, frame, ReferenceFrame::WorldAligned).unwrap();
            alg::frame_jacobian_into(model, &data, frame, ReferenceFrame::Local, &mut jac).unwrap();
            alg::frame_jacobian_time_variation(
                model,
                &mut data,
                &q,
                &v,
                frame,
                ReferenceFrame::WorldAligned,
            )
            .unwrap();
            alg::rnea(model, &mut data, &q, &v, &a).unwrap();
            alg::gravity(model, &mut data, &q).unwrap();
            alg::nonlinear_effects(model, &mut data, &q, &v).unwrap();
            alg::crba(model, &mut data, &q).unwrap();
            alg::coriolis_matrix(model, &mut data, &q, &v).unwrap();
            alg::aba(model, &mut data, &q, &v, &a).unwrap();
            alg::kinetic_energy(model, &mut data, &q, &v).unwrap();
            alg::potential_energy(model, &mut data, &q).unwrap();
            alg::gravity_derivative(model, &mut data, &q).unwrap();
            if let Some(flex) = flexible {
                flex.static_equivalent(&mut data, &q, &mut out, FixedPointOptions::default())
                    .unwrap();
                flex.static_equivalent_jacobian_into(&mut data, &out, &mut dq)
                    .unwrap();
                flex.zeta_into(&mut data, &out, &mut out2).unwrap();
                flex.joint_torque_into(&out, &q, &mut out2);
                flex.joint_torque_damped_into(&out, &v, &q, &v, &mut out2);
                std::hint::black_box(flex.spring_energy(&out, &q));
            }
        }
    });
    assert_eq!(n, 0, "{n} allocations in the algorithms");
}

fn lwr3_path() -> String {
    format!("{}/../models/lwr3.urdf", env!("CARGO_MANIFEST_DIR"))
}

fn flexible<D: Dim>(model: RobotModel<D>) -> FlexibleJointModel<D>
where
    DefaultAllocator: JointAllocator<D>,
{
    let json = std::fs::read_to_string(format!(
        "{}/../models/lwr3_flexible.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    FlexibleJointModel::from_json_str(model, &json).unwrap()
}

#[test]
fn no_allocation_const_lwr3_with_flexible_joints() {
    let model = urdf::load_file::<Const<7>>(lwr3_path()).unwrap();
    let flex = flexible(model.clone());
    every_algorithm_allocation_free(&model, "lwr3_ee", Some(&flex));
}

#[test]
fn no_allocation_dyn_lwr3_with_flexible_joints() {
    let model = urdf::load_file::<Dyn>(lwr3_path()).unwrap();
    let flex = flexible(model.clone());
    every_algorithm_allocation_free(&model, "lwr3_ee", Some(&flex));
    // Size errors are reported without allocating, too.
    let mut data = RobotData::new(&model);
    let (q, short) = (DVector::zeros(7), DVector::zeros(6));
    let mut m = DMatrix::zeros(7, 7);
    let n = allocations(|| {
        assert!(alg::rnea(&model, &mut data, &q, &short, &q).is_err());
        assert!(
            flex.static_equivalent_jacobian_into(&mut data, &short, &mut m)
                .is_err()
        );
    });
    assert_eq!(n, 0);
}

#[test]
fn no_allocation_dyn_branching_tree() {
    let path = format!(
        "{}/tests/fixtures/urdf/branching.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let model = urdf::load_file::<Dyn>(path).unwrap();
    every_algorithm_allocation_free(&model, "tcp", None);
}
