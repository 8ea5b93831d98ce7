//! Frame Jacobians and their time variation.

use super::kinematics::{frame_placement, placements, velocities};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::{FrameId, JointKind, RobotModel};
use crate::spatial::{Motion, Se3};
use nalgebra::{DefaultAllocator, Dim, OMatrix, Storage, U6, Vector, Vector6};

/// In which coordinates a frame Jacobian maps joint velocities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceFrame {
    /// `J q̇ = (ṗ, ω)`: velocity of the frame origin and angular velocity, both in world
    /// coordinates (Pinocchio's `LOCAL_WORLD_ALIGNED`). The Jacobian of the paper's eq. (7).
    #[default]
    WorldAligned,
    /// `J q̇ = (Rᵀṗ, Rᵀω)`: the frame's own twist in its own coordinates (`LOCAL`).
    Local,
}

/// The 6×n Jacobian of a frame (linear rows first) at configuration `q`, written into
/// [`RobotData::jacobian`] and returned. Updates the body placements and the placement of
/// this frame (not of the other frames) first.
///
/// # Math
///
/// Column `j` of a joint on the path from the root to the frame is, in world coordinates,
/// `(a_j × (p − o_j), a_j)` for a revolute joint with world axis `a_j` through `o_j`, and
/// `(a_j, 0)` for a prismatic one (Featherstone 2008, sec. 4.2); other columns are zero.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`, [`DynamicsError::InvalidFrameId`] for `frame`.
///
/// # Allocation
///
/// None.
pub fn frame_jacobian<'d, D, S>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, S>,
    frame: FrameId,
    reference: ReferenceFrame,
) -> Result<&'d OMatrix<f64, U6, D>, DynamicsError>
where
    D: Dim,
    S: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.frame(frame)?;
    placements(model, data, q);
    frame_placement(model, data, frame.0);
    fill_jacobian(
        model,
        &data.o_m_i,
        &data.o_m_f[frame.0],
        frame,
        reference,
        &mut data.jacobian,
    );
    Ok(&data.jacobian)
}

/// The frame Jacobian from the placements of the last forward kinematics, written into a
/// caller buffer (no second kinematics pass when the caller already ran
/// [`super::forward_kinematics`] at the same `q`).
///
/// # Errors
///
/// [`DynamicsError::InvalidFrameId`] for `frame`; [`DynamicsError::WrongSize`] if `out` does
/// not have `nv` columns.
///
/// # Allocation
///
/// None.
pub fn frame_jacobian_into<D>(
    model: &RobotModel<D>,
    data: &RobotData<D>,
    frame: FrameId,
    reference: ReferenceFrame,
    out: &mut OMatrix<f64, U6, D>,
) -> Result<(), DynamicsError>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    model.frame(frame)?;
    model.check("jacobian columns", "nv", out.ncols())?;
    fill_jacobian(
        model,
        &data.o_m_i,
        &data.o_m_f[frame.0],
        frame,
        reference,
        out,
    );
    Ok(())
}

fn fill_jacobian<D>(
    model: &RobotModel<D>,
    o_m_i: &[Se3],
    o_m_f: &Se3,
    frame: FrameId,
    reference: ReferenceFrame,
    out: &mut OMatrix<f64, U6, D>,
) where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    out.fill(0.0);
    let p = o_m_f.translation;
    let rt = o_m_f.rotation.transpose();
    let mut body = model.frames[frame.0].body;
    while let Some(b) = body {
        let joint = &model.bodies[b].joint;
        let x = &o_m_i[b];
        let axis = x.rotation * joint.axis;
        let (mut lin, mut ang) = match joint.kind {
            JointKind::Revolute => (axis.cross(&(p - x.translation)), axis),
            JointKind::Prismatic => (axis, nalgebra::Vector3::zeros()),
        };
        if reference == ReferenceFrame::Local {
            lin = rt * lin;
            ang = rt * ang;
        }
        let c = joint.idx_v;
        for r in 0..3 {
            out[(r, c)] = lin[r];
            out[(r + 3, c)] = ang[r];
        }
        body = model.bodies[b].parent;
    }
}

/// `J̇(q, q̇) q̇` of a frame: the frame's acceleration at `q̈ = 0` without gravity, in the
/// same coordinates as the Jacobian of `reference` (so that `d/dt (J q̇) = J q̈ + J̇ q̇`).
///
/// # Math
///
/// Body bias accelerations `a_i = X_iλ a_λ + v_i × S_i q̇_i` (Featherstone 2008, eq. 5.8 with
/// `q̈ = 0`) moved to the frame; for [`ReferenceFrame::WorldAligned`] the linear part is the
/// classical acceleration of the origin `R (a + ω × v)`, for [`ReferenceFrame::Local`] the
/// spatial acceleration in the frame.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`, `v`; [`DynamicsError::InvalidFrameId`].
///
/// # Allocation
///
/// None.
pub fn frame_jacobian_time_variation<D, SQ, SV>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
    frame: FrameId,
    reference: ReferenceFrame,
) -> Result<Vector6<f64>, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.check("v", "nv", v.nrows())?;
    let f = model.frame(frame)?;
    placements(model, data, q);
    velocities(model, data, v);
    frame_placement(model, data, frame.0);
    for (i, body) in model.bodies.iter().enumerate() {
        let vj = body.joint.motion_subspace() * v[body.joint.idx_v];
        let bias = data.v[i].cross(&vj);
        data.a[i] = match body.parent {
            Some(p) => data.li_m_i[i].act_inv_motion(&data.a[p]) + bias,
            None => bias,
        };
    }
    let Some(b) = f.body else {
        return Ok(Vector6::zeros());
    };
    let v_f = f.placement.act_inv_motion(&data.v[b]);
    let a_f = f.placement.act_inv_motion(&data.a[b]);
    let out = match reference {
        ReferenceFrame::Local => a_f,
        ReferenceFrame::WorldAligned => {
            let r = data.o_m_f[frame.0].rotation;
            Motion::new(
                r * (a_f.linear + v_f.angular.cross(&v_f.linear)),
                r * a_f.angular,
            )
        }
    };
    Ok(out.to_vector())
}
