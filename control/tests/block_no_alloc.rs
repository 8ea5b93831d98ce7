//! Evaluating the unified controller as a core block (`ControllerBlock`: output, derivative,
//! dissipation, storage) in its caller-owned workspace (`Block::workspace`, the `*_in`
//! methods) allocates nothing, for `Const<7>` and `Dyn`, rigid and flexible joint, motors
//! external and included.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, Dim, Dyn, Isometry3, Vector6};
use phorce_control::unified::UnifiedAllocator;
use phorce_control::{
    ControlledRobot, ControllerBlock, MotorSide, Reference, UnifiedController, UnifiedParams,
};
use phorce_core::block::{Block, port_values_len};
use phorce_core::testing::{CountingAllocator, allocations};
use phorce_dynamics::{FlexibleJointModel, RobotModel, urdf};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn lwr3<D: Dim>() -> RobotModel<D>
where
    nalgebra::DefaultAllocator: UnifiedAllocator<D>,
{
    urdf::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf")).unwrap()
}

fn run<D: Dim>(robot: ControlledRobot<D>, motor: MotorSide) -> usize
where
    nalgebra::DefaultAllocator: UnifiedAllocator<D>,
{
    let ctrl = UnifiedController::try_new(robot, "lwr3_ee", UnifiedParams::default()).unwrap();
    let reference = Reference::constant(
        Isometry3::translation(-0.4, 0.0, 0.5),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    );
    let block = ControllerBlock::try_new(ctrl, reference, motor).unwrap();
    let q0 = [0.0, 0.3, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];
    let mut x = vec![0.0; block.state_dim()];
    block.state_into(&q0, &[0.1; 7], &Vector6::repeat(0.1), 2.0, &mut x);
    let mut u = vec![0.3; port_values_len(block.ports())];
    let mut y = vec![0.0; u.len()];
    let mut dx = vec![0.0; x.len()];
    let mut scratch = vec![0.0; block.scratch_len()];
    let mut ws = block.workspace();
    block.derivative_in(0.0, &x, &u, &mut dx, &mut scratch, &mut ws);
    allocations(|| {
        for k in 0..20 {
            u[k % 7] += 0.01;
            x[k % 7] -= 0.01;
            block.output_in(0.0, &x, &u, &mut y, &mut scratch, &mut ws);
            block.derivative_in(0.0, &x, &u, &mut dx, &mut scratch, &mut ws);
            let d = block.dissipation_in(0.0, &x, &u, &mut scratch, &mut ws);
            let s = block.storage_in(&x, &mut ws);
            assert!(d.is_finite() && s.is_finite());
        }
    })
}

fn flexible<D: Dim>() -> FlexibleJointModel<D>
where
    nalgebra::DefaultAllocator: UnifiedAllocator<D>,
{
    let json = include_str!("../../models/lwr3_flexible.json");
    FlexibleJointModel::from_json_str(lwr3::<D>(), json).unwrap()
}

#[test]
fn evaluating_the_controller_block_allocates_nothing() {
    assert_eq!(
        run(
            ControlledRobot::Rigid(lwr3::<Const<7>>()),
            MotorSide::External
        ),
        0
    );
    assert_eq!(
        run(
            ControlledRobot::Flexible(flexible::<Const<7>>()),
            MotorSide::External
        ),
        0
    );
    assert_eq!(
        run(
            ControlledRobot::Flexible(flexible::<Const<7>>()),
            MotorSide::Included
        ),
        0
    );
    assert_eq!(
        run(
            ControlledRobot::Flexible(flexible::<Dyn>()),
            MotorSide::External
        ),
        0
    );
}
