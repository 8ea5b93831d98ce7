//! One tick of the unified controller allocates nothing, for `Const<7>` and `Dyn`, rigid and
//! flexible joint, with the tank, ρ and critical damping designed each tick, and on the
//! bad-data paths, and with the null-space posture block.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{
    Const, DVector, Dim, Dyn, Isometry3, OVector, Translation3, UnitQuaternion, Vector6,
};
use phorce_control::blocks::NullSpaceParams;
use phorce_control::unified::UnifiedAllocator;
use phorce_control::{
    ControlledRobot, Measurement, Reference, UnifiedController, UnifiedParams, UnifiedState,
};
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

fn run<D: Dim>(robot: ControlledRobot<D>, position: OVector<f64, D>) -> usize
where
    nalgebra::DefaultAllocator: UnifiedAllocator<D>,
{
    // With the null-space posture block wired: its Cholesky of M + B and its projection too.
    let params = UnifiedParams {
        null_space: Some(NullSpaceParams::default()),
        ..UnifiedParams::default()
    };
    let ctrl = UnifiedController::try_new(robot, "lwr3_ee", params).unwrap();
    let mut s = UnifiedState::new(&ctrl);
    let velocity = position.map(|_| 0.05);
    let mut tau = position.clone();
    let reference = Reference::constant(
        Isometry3::from_parts(
            Translation3::new(-0.39, 0.0, 0.5),
            UnitQuaternion::from_euler_angles(PI, 0.0, 0.0),
        ),
        Vector6::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0),
    );
    let good = Vector6::new(0.0, 0.0, 3.0, 0.0, 0.0, 0.0);
    let mut bad = good;
    bad[0] = f64::NAN;
    let mut bad_position = position.clone();
    bad_position[2] = f64::INFINITY;
    // A smooth 1 kHz path around the start (0.6 rad/s), long enough for the warm-started
    // paths of every tick: the chord step of q̄, the Jacobi sweeps of the damping design and
    // its periodic re-orthonormalisation (every 256 designs). Built outside the count.
    let path: Vec<OVector<f64, D>> = (0..TICKS)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let mut p = position.clone();
            for (i, x) in p.iter_mut().enumerate() {
                *x += 0.1 * (6.0 * t + i as f64).sin();
            }
            p
        })
        .collect();
    // A first tick outside the count (nothing is lazily allocated, but be fair).
    ctrl.tick(
        &mut s,
        &Measurement {
            position: &position,
            velocity: &velocity,
            wrench: &good,
        },
        &reference,
        &mut tau,
    );
    allocations(|| {
        for (k, along) in path.iter().enumerate() {
            let (p, w) = match k % 100 {
                3 => (along, &bad),
                7 => (&bad_position, &good),
                _ => (along, &good),
            };
            ctrl.tick(
                &mut s,
                &Measurement {
                    position: p,
                    velocity: &velocity,
                    wrench: w,
                },
                &reference,
                &mut tau,
            );
        }
    })
}

/// Ticks counted: past two re-orthonormalisations of the damping design's carried bases.
const TICKS: usize = 600;

const Q0: [f64; 7] = [0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];

#[test]
fn the_unified_tick_allocates_nothing() {
    let json = include_str!("../../models/lwr3_flexible.json");
    let q0 = OVector::<f64, Const<7>>::from_column_slice(&Q0);
    let flex = FlexibleJointModel::from_json_str(lwr3::<Const<7>>(), json).unwrap();
    assert_eq!(
        run(ControlledRobot::Flexible(flex), q0),
        0,
        "flexible, Const<7>"
    );
    assert_eq!(
        run(ControlledRobot::Rigid(lwr3::<Const<7>>()), q0),
        0,
        "rigid, Const<7>"
    );
    let qd = DVector::from_column_slice(&Q0);
    let flex = FlexibleJointModel::from_json_str(lwr3::<Dyn>(), json).unwrap();
    assert_eq!(
        run(ControlledRobot::Flexible(flex), qd.clone()),
        0,
        "flexible, Dyn"
    );
    assert_eq!(
        run(ControlledRobot::Rigid(lwr3::<Dyn>()), qd),
        0,
        "rigid, Dyn"
    );
}

#[test]
fn the_counter_counts() {
    assert!(allocations(|| drop(std::hint::black_box(vec![0u8; 32]))) >= 1);
}
