//! Wiring an environment to a robot: the frame Jacobian as a modulated transformer.

use super::rigid_body::{Memo, RigidBodyBlock, RobotWork};
use crate::algorithms::{ReferenceFrame, forward_kinematics, frame_jacobian};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::environment::{Environment, EnvironmentBlock};
use crate::error::DynamicsError;
use crate::model::{FrameId, RobotModel};
use crate::spatial::Se3;
use nalgebra::{
    DefaultAllocator, Dim, Isometry3, OMatrix, Rotation3, Storage, Translation3, U6,
    UnitQuaternion, Vector,
};
use phorce_core::block::Workspace;
use phorce_core::diagram::{DiagramBuilder, Handle, Modulation};
use phorce_core::port::{Joint, PortDef};

/// The world-aligned Jacobian `J(q)` of `frame` (`ẋ = J(q)q̇` with `ẋ` the frame origin's
/// velocity and the angular velocity, base frame, linear first) as the modulus of a
/// transformer, reading `q` from the first `nq` state values of the block `robot`.
///
/// # Math
/// With the transformer's `a` port on an environment (flow-in, Cartesian) and `b` on the
/// robot (effort-in, joint): `ẋ = J(q)q̇` reaches the environment and `τ = −J(q)ᵀy_env` the
/// robot, where `y_env` is the wrench the robot exerts on the environment, so `τ = J(q)ᵀw`
/// with `w` the wrench on the robot (the paper's `τ_ext = Jᵀ F_ext`). Power-conserving for
/// every `q` ([`phorce_core::dirac::Transformer`]).
///
/// # Errors
/// [`DynamicsError::InvalidFrameId`] when `frame` is not a frame of `model`.
///
/// # Allocation
/// The closure owns a copy of the model (parameters only); it computes `J(q)` in the
/// workspace of the robot block `robot` ([`Modulation::modulated_in_part`]), which the
/// diagram's workspace holds: the Jacobian's placements then serve the links' dynamics at the
/// same configuration (and a Jacobian at an unchanged `q` is returned as it is), and
/// evaluating it with the diagram's workspace allocates nothing. Evaluated without one (a
/// diagram's plain methods) it computes `J(q)` in a temporary workspace, which allocates (a
/// [`RobotData`] and the joint vectors, every call). A failure inside (impossible after the
/// checks here) writes NaN.
pub fn frame_jacobian_modulation<D>(
    model: &RobotModel<D>,
    frame: FrameId,
    robot: Handle<RigidBodyBlock<D>>,
) -> Result<Modulation, DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    model.frame(frame)?;
    let model = model.clone();
    Ok(Modulation::modulated_in_part(
        robot,
        move |ctx, ws: &mut Workspace, mut out| {
            let nq = model.nq();
            RobotWork::with(&model, ws, |w| {
                w.q.as_mut_slice().copy_from_slice(&ctx.state(robot)[..nq]);
                if hold_frame_jacobian(&model, w, frame).is_err() {
                    out.fill(f64::NAN);
                    return;
                }
                // `out` is `6 × nv` (the transformer's shape, checked at build); by columns,
                // without a bounds check per entry.
                for (mut o, c) in out.column_iter_mut().zip(w.data.jacobian.column_iter()) {
                    o.copy_from(&c);
                }
            })
        },
    ))
}

/// The world placement `X_WF` of `frame` and its world-aligned Jacobian (into `jacobian`) at
/// `q`, in a
/// [`RigidBodyBlock`]'s workspace `ws` (the robot's part of a diagram's workspace,
/// [`phorce_core::diagram::Diagram::part_workspace`]).
///
/// The workspace's memo is shared with the block's own evaluations and with
/// [`frame_jacobian_modulation`]: at the configuration they last saw, bit for bit, nothing is
/// recomputed; else the Jacobian's pass writes this configuration's placements, which the
/// links' dynamics at `q` then reuse (a caller that reads the contact frame before a step
/// saves the step's first kinematics pass). The result is that of
/// [`crate::algorithms::frame_jacobian`] with [`ReferenceFrame::WorldAligned`] bit for bit.
///
/// # Errors
/// [`DynamicsError::WrongSize`] for `q`, [`DynamicsError::InvalidFrameId`] for `frame`.
///
/// # Allocation
/// None with the robot's workspace; a temporary one otherwise.
pub fn frame_jacobian_in<D>(
    model: &RobotModel<D>,
    q: &[f64],
    frame: FrameId,
    ws: &mut Workspace,
    jacobian: &mut OMatrix<f64, U6, D>,
) -> Result<Se3, DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.len())?;
    model.frame(frame)?;
    RobotWork::with(model, ws, |w| {
        w.q.as_mut_slice().copy_from_slice(q);
        hold_frame_jacobian(model, w, frame)?;
        jacobian.copy_from(&w.data.jacobian);
        Ok(*w.data.frame_placement(frame))
    })
}

/// Makes `w.data` hold the world-aligned Jacobian and the placement of `frame` at `w.q`:
/// at the configuration of the last evaluation (an integrator's stages at frozen positions,
/// or a read before a step) they are there already; else the Jacobian's pass writes this
/// configuration's placements (the same ones if the links' dynamics were evaluated here
/// first, so what the data holds at this `q` stays held), and `remember` drops what it held
/// at another. On an error the memo is dropped.
fn hold_frame_jacobian<D>(
    model: &RobotModel<D>,
    w: &mut RobotWork<D>,
    frame: FrameId,
) -> Result<(), DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    if !w.holds(Memo::Jacobian(frame)) {
        if let Err(e) = frame_jacobian(
            model,
            &mut w.data,
            &w.q,
            frame,
            ReferenceFrame::WorldAligned,
        ) {
            w.forget();
            return Err(e);
        }
        w.remember(Memo::Jacobian(frame));
    }
    Ok(())
}

/// The pose of `frame` at `q` (world frame), for the initial state of an
/// [`EnvironmentBlock`] ([`EnvironmentBlock::state_from_pose`]).
///
/// # Errors
/// [`DynamicsError::WrongSize`] for `q`, [`DynamicsError::InvalidFrameId`] for `frame`.
pub fn frame_pose<D, S>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, S>,
    frame: FrameId,
) -> Result<Isometry3<f64>, DynamicsError>
where
    D: Dim,
    S: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.frame(frame)?;
    forward_kinematics(model, data, q)?;
    let x = data.frame_placement(frame);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(x.rotation));
    Ok(Isometry3::from_parts(
        Translation3::from(x.translation),
        rot,
    ))
}

/// Adds `env` to the builder under `name` and wires it to the port `robot_port` of the robot
/// block `robot` through the modulated transformer `J(q)` of `frame`
/// ([`frame_jacobian_modulation`]), named `"{name}-jacobian"`. Returns the environment's
/// handle.
///
/// The environment's state (the contact frame's pose) is integrated from the twist; start it
/// at [`frame_pose`] of the robot's initial `q`. Use the robot's `external` port
/// ([`RigidBodyBlock::with_external_port`]) when its `joint` port is taken (e.g. by the joint
/// spring of a flexible-joint robot).
///
/// # Errors
/// [`DynamicsError::InvalidFrameId`] when `frame` is not a frame of `model`.
pub fn wire_environment<D, E>(
    b: &mut DiagramBuilder,
    name: &str,
    env: EnvironmentBlock<E>,
    robot: Handle<RigidBodyBlock<D>>,
    robot_port: PortDef<RigidBodyBlock<D>, Joint<D>>,
    model: &RobotModel<D>,
    frame: FrameId,
) -> Result<Handle<EnvironmentBlock<E>>, DynamicsError>
where
    D: Dim,
    E: Environment + 'static,
    DefaultAllocator: JointAllocator<D>,
{
    let modulus = frame_jacobian_modulation(model, frame, robot)?;
    let h = b.add(name, env);
    b.transformer(
        format!("{name}-jacobian"),
        h.port(EnvironmentBlock::<E>::PORT),
        robot.port(robot_port),
        modulus,
    );
    Ok(h)
}
