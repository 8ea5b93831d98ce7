//! The links' energies read in the robot's workspace (`link_energies_in`, and the block's
//! storage through it): bit for bit the energies of the algorithms without a workspace, at a
//! configuration whose placements the workspace holds (after a Jacobian or a derivative
//! there) and at one whose it does not; with an armature, the storage adds the rotors.

use nalgebra::{DVector, Dyn};
use phorce_core::block::Block;
use phorce_core::diagram::DiagramBuilder;
use phorce_dynamics::algorithms::{
    forward_kinematics, kinetic_energy, kinetic_energy_from_placements, potential_energy,
    potential_energy_from_placements,
};
use phorce_dynamics::blocks::{RigidBodyBlock, frame_jacobian_in, link_energies_in};
use phorce_dynamics::{RobotData, RobotModel, urdf};

fn lwr3() -> RobotModel<Dyn> {
    urdf::load_file(format!(
        "{}/../models/lwr3.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// A configuration and velocity of the LWR-III, `s` apart.
fn state(s: f64) -> Vec<f64> {
    let q0 = [0.0, 0.0, 0.0, -90.0, 0.0, 90.0, 0.0].map(f64::to_radians);
    let v0 = [0.4, -0.3, 0.5, 0.6, -0.8, 0.7, 1.0];
    let mut x = vec![0.0; 14];
    for i in 0..7 {
        x[i] = q0[i] + s * 0.03 * (i as f64 - 3.0);
        x[7 + i] = v0[i] * (1.0 + s);
    }
    x
}

/// `(T, V)` by the algorithms, in a fresh data.
fn fresh(model: &RobotModel<Dyn>, x: &[f64]) -> (f64, f64) {
    let mut data = RobotData::new(model);
    let (q, v) = (
        DVector::from_row_slice(&x[..7]),
        DVector::from_row_slice(&x[7..]),
    );
    (
        kinetic_energy(model, &mut data, &q, &v).unwrap(),
        potential_energy(model, &mut data, &q).unwrap(),
    )
}

#[test]
fn the_energies_in_the_workspace_are_the_fresh_ones() {
    let model = lwr3();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let mut b = DiagramBuilder::new();
    let robot = b.add("robot", RigidBodyBlock::new(model.clone()));
    b.export("tau", robot.port(RigidBodyBlock::JOINT));
    let d = b.build().unwrap();
    let mut ws = d.workspace();
    let mut scratch = vec![0.0; d.scratch_len()];
    let mut jac = nalgebra::OMatrix::<f64, nalgebra::U6, Dyn>::zeros(7);
    // Nothing held; the Jacobian's placements at this configuration; a derivative's at
    // another (the memo dropped); a derivative's here.
    for (s, jacobian_at, derive_at) in [
        (0.0, None, None),
        (0.0, Some(0.0), None),
        (1.0, None, Some(0.0)),
        (1.0, None, Some(1.0)),
    ] {
        let x = state(s);
        if let Some(sj) = jacobian_at {
            let wp = d.part_workspace(robot, &mut ws).unwrap();
            frame_jacobian_in(&model, &state(sj)[..7], ee, wp, &mut jac).unwrap();
        }
        if let Some(sd) = derive_at {
            let mut dx = vec![0.0; 14];
            d.derivative_in(0.0, &state(sd), &[0.0; 7], &mut dx, &mut scratch, &mut ws);
        }
        let want = fresh(&model, &x);
        let wp = d.part_workspace(robot, &mut ws).unwrap();
        let got = link_energies_in(&model, &x[..7], &x[7..], wp).unwrap();
        assert_eq!(
            (got.0.to_bits(), got.1.to_bits()),
            (want.0.to_bits(), want.1.to_bits()),
            "s = {s}, Jacobian at {jacobian_at:?}, derivative at {derive_at:?}"
        );
        // The block's storage, in the workspace and without one: T + V.
        let stored = d.storage_in(&x, &mut ws);
        assert_eq!(stored.to_bits(), (want.0 + want.1).to_bits(), "s = {s}");
        assert_eq!(stored.to_bits(), d.storage(&x).to_bits(), "s = {s}");
    }
    // Without the robot's workspace (a temporary one), and bad input.
    let x = state(0.5);
    let got = link_energies_in(
        &model,
        &x[..7],
        &x[7..],
        &mut phorce_core::block::Workspace::none(),
    )
    .unwrap();
    assert_eq!(got, fresh(&model, &x));
    let wp = d.part_workspace(robot, &mut ws).unwrap();
    let err = link_energies_in(&model, &x[..6], &x[7..], wp).unwrap_err();
    assert!(err.to_string().contains("nq = 7"), "{err}");
    let err = link_energies_in(&model, &x[..7], &x[7..13], wp).unwrap_err();
    assert!(err.to_string().contains("nv = 7"), "{err}");
}

/// The energies from a kinematics pass are the algorithms' bit for bit, and `½vᵀMv` and
/// a potential whose gradient is `g(q)`.
#[test]
fn the_energies_from_placements_are_the_algorithms() {
    let model = lwr3();
    let mut data = RobotData::new(&model);
    for s in [0.0, 0.7, -1.3] {
        let x = state(s);
        let (q, v) = (
            DVector::from_row_slice(&x[..7]),
            DVector::from_row_slice(&x[7..]),
        );
        forward_kinematics(&model, &mut data, &q).unwrap();
        let t = kinetic_energy_from_placements(&model, &mut data, &v);
        let g = potential_energy_from_placements(&model, &data);
        let want = fresh(&model, &x);
        assert_eq!(
            (t.to_bits(), g.to_bits()),
            (want.0.to_bits(), want.1.to_bits())
        );
        // Against independent values: ½ vᵀ M(q) v by the CRBA, and V's gradient by central
        // differences against the gravity torques (neither algorithm shares code with the
        // energies; the difference's error, ε² V'''/6 + round-off · V / ε, is a few 1e-9 at
        // ε = 1e-5 for energies of tens of joules).
        let m = phorce_dynamics::algorithms::crba(&model, &mut data, &q)
            .unwrap()
            .clone();
        let half_vmv = 0.5 * v.dot(&(&m * &v));
        assert!(
            (t - half_vmv).abs() <= 1e-12 * half_vmv.abs(),
            "{t} vs {half_vmv}"
        );
        let grav = phorce_dynamics::algorithms::gravity(&model, &mut data, &q)
            .unwrap()
            .clone_owned();
        let eps = 1e-5;
        for i in 0..7 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += eps;
            qm[i] -= eps;
            forward_kinematics(&model, &mut data, &qp).unwrap();
            let vp = potential_energy_from_placements(&model, &data);
            forward_kinematics(&model, &mut data, &qm).unwrap();
            let vm = potential_energy_from_placements(&model, &data);
            let d = (vp - vm) / (2.0 * eps);
            assert!(
                (d - grav[i]).abs() <= 1e-7 * (1.0 + grav[i].abs()),
                "{i}: {d} vs {}",
                grav[i]
            );
        }
    }
}

/// With an armature, the storage in the workspace is `T + ½ Σ aᵢ q̇ᵢ² + V` of the fresh
/// energies, after a Jacobian at that configuration as without.
#[test]
fn an_armature_s_rotors_are_in_the_storage() {
    let model = lwr3();
    let ee = model.frame_id("lwr3_ee").unwrap();
    let a = [0.2, 0.2, 0.1, 0.1, 0.05, 0.05, 0.02];
    let block = RigidBodyBlock::new(model.clone())
        .with_armature(&a)
        .unwrap();
    let mut ws = block.workspace();
    let mut jac = nalgebra::OMatrix::<f64, nalgebra::U6, Dyn>::zeros(7);
    let x = state(0.4);
    let (t, g) = fresh(&model, &x);
    let rotors: f64 = a.iter().zip(&x[7..]).map(|(a, v)| a * v * v).sum();
    let want = t + 0.5 * rotors + g;
    assert_eq!(block.storage_in(&x, &mut ws).to_bits(), want.to_bits());
    frame_jacobian_in(&model, &x[..7], ee, &mut ws, &mut jac).unwrap();
    assert_eq!(block.storage_in(&x, &mut ws).to_bits(), want.to_bits());
}
