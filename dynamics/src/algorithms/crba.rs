//! Composite-rigid-body algorithm for the joint-space mass matrix.

use super::kinematics::placements;
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::{Joint, JointKind, RobotModel};
use crate::spatial::{Motion, OriginInertia, Se3};
use nalgebra::{DefaultAllocator, Dim, OMatrix, Storage, Vector};

/// The joint-space mass matrix `M(q)` by the composite-rigid-body algorithm (Featherstone
/// 2008, table 6.2), written into [`RobotData::mass_matrix`] (both triangles) and returned.
///
/// # Math
///
/// Composite inertias `I^c_i = Σ_{k ∈ subtree(i)} I_k` accumulated from the leaves to the
/// root, then `M_ij = S_jᵀ I^c_i S_i` for `j` an ancestor of (or equal to) `i`, zero for joints
/// on different branches. Everything is expressed in the world frame (as in Pinocchio's
/// world-frame CRBA), where the composite sums need no transforms, with inertias in origin form
/// (mass, first moment, inertia about the origin) so that the sums are plain additions.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`.
///
/// # Allocation
///
/// None.
pub fn crba<'d, D, S>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, S>,
) -> Result<&'d OMatrix<f64, D, D>, DynamicsError>
where
    D: Dim,
    S: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    placements(model, data, q);
    let nb = model.bodies.len();
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &data.o_m_i[i];
        data.ycrb[i] = OriginInertia::from_inertia(&body.inertia, x);
        data.o_s[i] = world_motion_subspace(&body.joint, x);
    }
    for i in (0..nb).rev() {
        if let Some(p) = model.bodies[i].parent {
            let child = data.ycrb[i];
            data.ycrb[p].add(&child);
        }
    }
    if !model.is_chain {
        data.mass.fill(0.0);
    }
    for i in 0..nb {
        let f = data.ycrb[i].act(&data.o_s[i]);
        let ki = model.bodies[i].joint.idx_v;
        data.mass[(ki, ki)] = data.o_s[i].dot(&f);
        let mut a = model.bodies[i].parent;
        while let Some(j) = a {
            let kj = model.bodies[j].joint.idx_v;
            let mij = data.o_s[j].dot(&f);
            data.mass[(ki, kj)] = mij;
            data.mass[(kj, ki)] = mij;
            a = model.bodies[j].parent;
        }
    }
    Ok(&data.mass)
}

/// `X_0i S_i`: the joint's motion subspace in world coordinates, `(o × a, a)` for a revolute
/// joint with world axis `a = R a_i` through `o`, `(a, 0)` for a prismatic one. The same value
/// as `x.act_motion(&joint.motion_subspace())` without multiplying the zero half.
#[inline]
pub(crate) fn world_motion_subspace(joint: &Joint, x: &Se3) -> Motion {
    let a = x.rotation * joint.axis;
    match joint.kind {
        JointKind::Revolute => Motion::new(x.translation.cross(&a), a),
        JointKind::Prismatic => Motion::new(a, nalgebra::Vector3::zeros()),
    }
}
