//! A rigid robot's drives' armature in the controller ([`ControlledRobot::RigidWithArmature`]):
//! the critical damping is designed from the plant's inertia `M(q) + diag(a)`, checked against
//! a design computed by hand from that inertia (the closed form of the double
//! diagonalisation), and the armature is validated.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Const, Matrix6, SMatrix, SVector, Vector6};
use phorce_control::{
    ControlError, ControlledRobot, CriticalDampingParams, DampingParams, Measurement, Reference,
    UnifiedController, UnifiedParams, UnifiedState, Variant,
};
use phorce_dynamics::algorithms::{ReferenceFrame, crba, frame_jacobian};
use phorce_dynamics::{DynamicsError, RobotData, RobotModel, urdf};

type V7 = SVector<f64, 7>;
type M7 = SMatrix<f64, 7, 7>;
const Q0: [f64; 7] = [0.1, 0.4, -0.2, -FRAC_PI_2, 0.3, FRAC_PI_2, 0.2];
/// `models/lwr3_armature.json` (the flexible model's rotor inertias B) \[kg·m²\].
const ARMATURE: [f64; 7] = [0.40, 0.40, 0.30, 0.30, 0.20, 0.20, 0.20];
const ZETA: f64 = 1.0;

fn lwr3() -> RobotModel<Const<7>> {
    urdf::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../models/lwr3.urdf")).unwrap()
}

fn stiffness() -> Matrix6<f64> {
    Matrix6::from_diagonal(&Vector6::new(1500.0, 1500.0, 1500.0, 200.0, 200.0, 200.0))
}

/// The `D_x` the controller designs on its first tick at rest at `Q0`.
fn designed(robot: ControlledRobot<Const<7>>) -> Matrix6<f64> {
    let params = UnifiedParams {
        variant: Variant::ImpedanceOnly,
        impedance: phorce_control::CartesianImpedanceParams {
            translational_stiffness: stiffness().fixed_view::<3, 3>(0, 0).into(),
            rotational_stiffness: stiffness().fixed_view::<3, 3>(3, 3).into(),
        },
        damping: DampingParams::Critical(CriticalDampingParams {
            damping_ratio: ZETA,
            ..CriticalDampingParams::default()
        }),
        ..UnifiedParams::default()
    };
    let ctrl = UnifiedController::try_new(robot, "lwr3_ee", params).unwrap();
    let mut state = UnifiedState::new(&ctrl);
    let q = V7::from(Q0);
    let v = V7::zeros();
    let w = Vector6::zeros();
    let m = Measurement {
        position: &q,
        velocity: &v,
        wrench: &w,
    };
    let pose = phorce_dynamics::blocks::frame_pose(
        ctrl.robot().rigid(),
        &mut RobotData::new(ctrl.robot().rigid()),
        &q,
        ctrl.frame(),
    )
    .unwrap();
    let r = Reference::constant(pose, Vector6::zeros());
    let mut tau = V7::zeros();
    let report = ctrl.tick(&mut state, &m, &r, &mut tau);
    assert!(report.fault.is_none(), "{report:?}");
    *state.damping()
}

/// `√S` of a symmetric positive definite `S` by its eigendecomposition.
fn sqrt_spd(s: &Matrix6<f64>) -> Matrix6<f64> {
    let e = s.symmetric_eigen();
    assert!(e.eigenvalues.min() > 0.0, "{}", e.eigenvalues);
    e.eigenvectors
        * Matrix6::from_diagonal(&e.eigenvalues.map(f64::sqrt))
        * e.eigenvectors.transpose()
}

/// Critical damping by hand from the joint inertia `m` at `Q0`: `Λ = (J m⁻¹ Jᵀ)⁻¹`, and with
/// `S = Λ^{1/2}`, `A = S⁻¹ K S⁻¹`: `D = 2ζ S A^{1/2} S`. This is the double diagonalisation
/// (Albu-Schäffer et al., ICRA 2003; the paper's Sec. IV): with `A = U Σ Uᵀ` and `Q = S U`,
/// `Λ = Q Qᵀ`, `K = Q Σ Qᵀ` and `D = 2ζ Q Σ^{1/2} Qᵀ`; computed here by symmetric square
/// roots, not by the controller's Cholesky-based generalised eigenproblem.
fn by_hand(model: &RobotModel<Const<7>>, m: &M7) -> Matrix6<f64> {
    let mut data = RobotData::new(model);
    let frame = model.frame_id("lwr3_ee").unwrap();
    let j = *frame_jacobian(
        model,
        &mut data,
        &V7::from(Q0),
        frame,
        ReferenceFrame::WorldAligned,
    )
    .unwrap();
    let inverse_inertia = j * m.try_inverse().unwrap() * j.transpose();
    // Away from a singularity: the controller's floor on Λ⁻¹'s eigenvalues (1e-4) is inactive.
    assert!(inverse_inertia.symmetric_eigen().eigenvalues.min() > 1e-3);
    let lambda = inverse_inertia.try_inverse().unwrap();
    let lambda = (lambda + lambda.transpose()) * 0.5;
    let s = sqrt_spd(&lambda);
    let s_inv = s.try_inverse().unwrap();
    let a = s_inv * stiffness() * s_inv;
    let a = (a + a.transpose()) * 0.5;
    s * sqrt_spd(&a) * s * (2.0 * ZETA)
}

fn links_inertia(model: &RobotModel<Const<7>>) -> M7 {
    *crba(model, &mut RobotData::new(model), &V7::from(Q0)).unwrap()
}

fn relative(a: &Matrix6<f64>, b: &Matrix6<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// Tolerance of the comparison: both sides factor 6×6 and 7×7 matrices whose condition
/// numbers are below ~1e4 here (inertias from 1e-2 to a few kg·m²), so the round-off of
/// either is ~1e4 · 1e-16 · a few; 1e-9 relative leaves three orders of margin and is five
/// orders below the armature's effect (the last assertion).
const TOL: f64 = 1e-9;

#[test]
fn the_critical_damping_of_a_rigid_robot_with_armature_uses_m_plus_diag_a() {
    let model = lwr3();
    let m = links_inertia(&model);
    let with = m + M7::from_diagonal(&V7::from(ARMATURE));
    let hand_with = by_hand(&model, &with);
    let hand_without = by_hand(&model, &m);

    let robot = ControlledRobot::rigid_with_armature(model.clone(), &ARMATURE).unwrap();
    let d = designed(robot);
    assert!(
        relative(&d, &hand_with) <= TOL,
        "design {d} against M + diag(a) by hand {hand_with}: {:.3e}",
        relative(&d, &hand_with)
    );
    // The bare links' design is M(q)'s, as before.
    let d_bare = designed(ControlledRobot::Rigid(model));
    assert!(
        relative(&d_bare, &hand_without) <= TOL,
        "{:.3e}",
        relative(&d_bare, &hand_without)
    );
    // The test tells them apart: the armature changes the design by far more than TOL.
    assert!(
        relative(&hand_without, &hand_with) > 1e-2,
        "{:.3e}",
        relative(&hand_without, &hand_with)
    );
}

#[test]
fn an_armature_of_the_wrong_length_or_value_is_refused() {
    let err = ControlledRobot::rigid_with_armature(lwr3(), &[0.1; 6]).unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::Robot(DynamicsError::WrongSize {
                argument: "armature",
                expected: 7,
                found: 6,
                ..
            })
        ),
        "{err}"
    );
    let mut a = ARMATURE;
    a[3] = -0.1;
    let err = ControlledRobot::rigid_with_armature(lwr3(), &a).unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::Negative {
                field: "robot.armature",
                index: 3,
                ..
            }
        ),
        "{err}"
    );
    a[3] = f64::NAN;
    let err = ControlledRobot::rigid_with_armature(lwr3(), &a).unwrap_err();
    assert!(
        matches!(
            err,
            ControlError::NonFinite {
                field: "robot.armature",
                index: 3,
                ..
            }
        ),
        "{err}"
    );
    // Zero is not negative: a joint without a rotor's inertia is accepted.
    a[3] = 0.0;
    let r = ControlledRobot::rigid_with_armature(lwr3(), &a).unwrap();
    assert_eq!(r.added_inertia().unwrap()[3], 0.0);
    // A valid one keeps its values and the links.
    let r = ControlledRobot::rigid_with_armature(lwr3(), &ARMATURE).unwrap();
    assert_eq!(r.added_inertia().unwrap(), &V7::from(ARMATURE));
    assert!(!r.is_flexible());
    assert_eq!(r.rigid().nv(), 7);
}
