//! Composite-rigid-body algorithm for the joint-space mass matrix.

use super::kinematics::placements;
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::RobotModel;
use nalgebra::{DefaultAllocator, Dim, OMatrix, Storage, Vector};

/// The joint-space mass matrix `M(q)` by the composite-rigid-body algorithm (Featherstone
/// 2008, table 6.2), written into [`RobotData::mass_matrix`] (both triangles) and returned.
///
/// # Math
///
/// Composite inertias `I^c_λ += X_λi* I^c_i X_iλ` from the leaves to the root; for each body
/// `F = I^c_i S_i`, `M_ii = S_iᵀF`, then `F ← X_λj* F` up the chain, `M_ij = M_ji = S_jᵀF`.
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
    for (i, body) in model.bodies.iter().enumerate() {
        data.ycrb[i] = body.inertia;
    }
    for i in (0..model.bodies.len()).rev() {
        let body = &model.bodies[i];
        let s = body.joint.motion_subspace();
        let mut f = data.ycrb[i].act(&s);
        let ki = body.joint.idx_v;
        data.mass[(ki, ki)] = s.dot(&f);
        let mut j = i;
        while let Some(p) = model.bodies[j].parent {
            f = data.li_m_i[j].act_force(&f);
            j = p;
            let kj = model.bodies[j].joint.idx_v;
            let mij = model.bodies[j].joint.motion_subspace().dot(&f);
            data.mass[(ki, kj)] = mij;
            data.mass[(kj, ki)] = mij;
        }
        if let Some(p) = body.parent {
            let child = data.ycrb[i].transformed(&data.li_m_i[i]);
            data.ycrb[p] = data.ycrb[p].combined(&child);
        }
    }
    // Entries of joints on different branches are zero.
    let nb = model.bodies.len();
    for i in 0..nb {
        for j in (i + 1)..nb {
            if !model.is_ancestor_or_self(i, j) {
                let (ki, kj) = (model.bodies[i].joint.idx_v, model.bodies[j].joint.idx_v);
                data.mass[(ki, kj)] = 0.0;
                data.mass[(kj, ki)] = 0.0;
            }
        }
    }
    Ok(&data.mass)
}
