//! Forward kinematics: world poses of all bodies and frames, and body velocities.

use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::{FrameId, RobotModel};
use crate::spatial::Se3;
use nalgebra::{DefaultAllocator, Dim, Storage, Vector};

/// Forward kinematics (Featherstone 2008, sec. 4.1): the pose of every body and every frame in
/// the world frame at configuration `q`. Read them with [`RobotData::frame_placement`] and
/// [`RobotData::body_placement`]. The same as [`forward_kinematics_joints`] followed by
/// [`update_frame_placements`].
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

/// Forward kinematics of the joints only (Pinocchio's `forwardKinematics`, Featherstone 2008,
/// sec. 4.1): the world pose `X_0i = X_0λ X_λi(q_i)` of every body, read with
/// [`RobotData::body_placement`]. The frames are not updated (their
/// [`RobotData::frame_placement`] keep their previous values) until
/// [`update_frame_placements`].
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] if `q` does not have `nq` entries.
///
/// # Allocation
///
/// None.
pub fn forward_kinematics_joints<D, S>(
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
    Ok(())
}

/// The world pose of every frame from the body poses of the last
/// [`forward_kinematics_joints`] (Pinocchio's `updateFramePlacements`): `X_0f = X_0b X_bf` for
/// a frame `f` on body `b`, read with [`RobotData::frame_placement`].
///
/// # Allocation
///
/// None.
pub fn update_frame_placements<D: Dim>(model: &RobotModel<D>, data: &mut RobotData<D>)
where
    DefaultAllocator: JointAllocator<D>,
{
    frame_placements(model, data);
}

/// The world pose of one frame from the body poses of the last
/// [`forward_kinematics_joints`] (or any algorithm that computed them), as Pinocchio's
/// `updateFramePlacement`: the hot path's alternative to [`update_frame_placements`] when one
/// frame is needed (the Panda has 25). Returns the pose, also stored for
/// [`RobotData::frame_placement`].
///
/// # Errors
///
/// [`DynamicsError::InvalidFrameId`] for a frame of another model.
///
/// # Allocation
///
/// None.
pub fn update_frame_placement<'d, D: Dim>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    frame: FrameId,
) -> Result<&'d Se3, DynamicsError>
where
    DefaultAllocator: JointAllocator<D>,
{
    model.frame(frame)?;
    frame_placement(model, data, frame.0);
    Ok(&data.o_m_f[frame.0])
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
    // X_0,i−1, kept in registers for the common case of a parent just computed (a chain).
    let mut last = Se3::identity();
    for (i, body) in model.bodies.iter().enumerate() {
        let j = &body.joint;
        let x = j.parent_to_child(q[j.idx_q]);
        data.li_m_i[i] = x;
        last = match body.parent {
            Some(p) if p + 1 == i => last * x,
            Some(p) => data.o_m_i[p] * x,
            None => x,
        };
        data.o_m_i[i] = last;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf;
    use nalgebra::{Const, Dyn, OVector, U1};

    fn check<D: Dim>(file: &str)
    where
        DefaultAllocator: JointAllocator<D>,
    {
        let path = format!("{}/tests/fixtures/urdf/{file}", env!("CARGO_MANIFEST_DIR"));
        let model = urdf::load_file::<D>(&path).unwrap();
        let (mut full, mut split) = (RobotData::new(&model), RobotData::new(&model));
        let at =
            |x: f64| OVector::<f64, D>::from_fn_generic(model.dim(), U1, |i, _| x - 0.4 * i as f64);
        forward_kinematics(&model, &mut split, &at(2.0)).unwrap();
        for x in [0.3, -1.7, 2.9] {
            let q = at(x);
            forward_kinematics(&model, &mut full, &q).unwrap();
            let before = split.o_m_f.clone();
            forward_kinematics_joints(&model, &mut split, &q).unwrap();
            assert_eq!(split.o_m_i, full.o_m_i, "{file}: body placements");
            assert_eq!(split.li_m_i, full.li_m_i, "{file}: parent-child placements");
            assert_eq!(
                split.o_m_f, before,
                "{file}: the joints-only pass moved a frame"
            );
            // One frame at a time equals all at once, and touches no other frame.
            let mut single = split.clone();
            for k in 0..model.frames.len() {
                let before = single.o_m_f.clone();
                let pose = *update_frame_placement(&model, &mut single, FrameId(k)).unwrap();
                assert_eq!(pose, full.o_m_f[k], "{file}: frame {k}");
                for (j, (a, b)) in single.o_m_f.iter().zip(&before).enumerate() {
                    if j != k {
                        assert_eq!(a, b, "{file}: updating frame {k} moved frame {j}");
                    }
                }
            }
            update_frame_placements(&model, &mut split);
            assert_eq!(split.o_m_f, full.o_m_f, "{file}: frame placements");
            assert_eq!(single.o_m_f, full.o_m_f, "{file}: frames one at a time");
        }
        // At least one frame that is not a body frame moved, so the check above can fail.
        assert!(model.frame_is_body.iter().any(|b| !b));
    }

    #[test]
    fn a_frame_of_another_model_is_refused() {
        let path = format!(
            "{}/tests/fixtures/urdf/ur5_robot.urdf",
            env!("CARGO_MANIFEST_DIR")
        );
        let model = urdf::load_file::<Dyn>(&path).unwrap();
        let mut data = RobotData::new(&model);
        let bad = FrameId(model.frames.len());
        assert!(matches!(
            update_frame_placement(&model, &mut data, bad),
            Err(DynamicsError::InvalidFrameId { .. })
        ));
    }

    #[test]
    fn joints_then_frames_is_forward_kinematics() {
        check::<Const<7>>("panda_arm_fingers_fixed.urdf");
        check::<Dyn>("branching.urdf");
        check::<Dyn>("ur5_robot.urdf");
    }
}
