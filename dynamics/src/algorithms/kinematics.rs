//! Forward kinematics: world poses of all bodies and frames, and body velocities.

use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::RobotModel;
use nalgebra::{DefaultAllocator, Dim, Storage, Vector};

/// Forward kinematics (Featherstone 2008, sec. 4.1): the pose of every body and every frame in
/// the world frame at configuration `q`. Read them with [`RobotData::frame_placement`] and
/// [`RobotData::body_placement`].
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] if `q` does not have `nq` entries.
///
/// # Allocation
///
/// None.
pub fn forward_kinematics<D, S>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, S>,
) -> Result<(), DynamicsError>
where
    D: Dim,
    S: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    placements(model, data, q);
    frame_placements(model, data);
    Ok(())
}

/// Forward kinematics with velocities: poses as [`forward_kinematics`], and the spatial
/// velocity of each body in its own frame, `v_i = X_iλ v_λ + S_i q̇_i` (Featherstone 2008,
/// eq. 5.7), read with [`RobotData::body_velocity`].
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] if `q` does not have `nq` or `v` `nv` entries.
///
/// # Allocation
///
/// None.
pub fn forward_kinematics_velocity<D, SQ, SV>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
) -> Result<(), DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.check("v", "nv", v.nrows())?;
    placements(model, data, q);
    velocities(model, data, v);
    frame_placements(model, data);
    Ok(())
}

/// Body placements `X_λi(q)` and `X_0i(q)`; sizes already checked.
#[inline]
pub(crate) fn placements<D, S>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, S>,
) where
    D: Dim,
    S: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    for (i, body) in model.bodies.iter().enumerate() {
        let j = &body.joint;
        let x = j.parent_to_child(q[j.idx_q]);
        data.li_m_i[i] = x;
        data.o_m_i[i] = match body.parent {
            Some(p) => data.o_m_i[p] * x,
            None => x,
        };
    }
}

/// Body velocities in body frames; placements already computed.
#[inline]
pub(crate) fn velocities<D, S>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    v: &Vector<f64, D, S>,
) where
    D: Dim,
    S: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    for (i, body) in model.bodies.iter().enumerate() {
        let vj = body.joint.motion_subspace() * v[body.joint.idx_v];
        data.v[i] = match body.parent {
            Some(p) => data.li_m_i[i].act_inv_motion(&data.v[p]) + vj,
            None => vj,
        };
    }
}

/// Frame placements from body placements.
#[inline]
pub(crate) fn frame_placements<D: Dim>(model: &RobotModel<D>, data: &mut RobotData<D>)
where
    DefaultAllocator: JointAllocator<D>,
{
    for (k, frame) in model.frames.iter().enumerate() {
        data.o_m_f[k] = match (frame.body, model.frame_alias[k]) {
            (Some(b), _) if model.frame_is_body[k] => data.o_m_i[b],
            // The same body and placement as the earlier frame j (already updated).
            (Some(_), Some(j)) => data.o_m_f[j],
            (Some(b), None) => data.o_m_i[b] * frame.placement,
            (None, _) => frame.placement,
        };
    }
}

/// The placement of one frame from body placements.
#[inline]
pub(crate) fn frame_placement<D: Dim>(model: &RobotModel<D>, data: &mut RobotData<D>, k: usize)
where
    DefaultAllocator: JointAllocator<D>,
{
    let frame = &model.frames[k];
    data.o_m_f[k] = match frame.body {
        Some(b) if model.frame_is_body[k] => data.o_m_i[b],
        Some(b) => data.o_m_i[b] * frame.placement,
        None => frame.placement,
    };
}
