//! Articulated-body algorithm for forward dynamics.

use super::kinematics::{placements, velocities};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::RobotModel;
use crate::spatial::{Force, Motion};
use nalgebra::{DefaultAllocator, Dim, OVector, Storage, Vector, Vector3};

/// Forward dynamics `q̈ = M(q)⁻¹ (τ − C(q, q̇)q̇ − g(q))` by the articulated-body algorithm
/// (Featherstone 2008, table 7.1), written into [`RobotData::ddq`] and returned.
///
/// # Math
///
/// Pass 1: velocities, bias `c_i = v_i × S_i q̇_i`, `I^A_i = I_i`, `p^A_i = v_i ×* I_i v_i`.
/// Pass 2 (leaves to root): `U = I^A S`, `D = SᵀU`, `u = τ − Sᵀp^A`,
/// `I^a = I^A − U Uᵀ/D`, `p^a = p^A + I^a c + U u/D`, accumulated into the parent.
/// Pass 3: `a_i = X_iλ a_λ + c_i` (with `a_0 = −g`), `q̈_i = (u − Uᵀa_i)/D`, `a_i += S q̈_i`.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`, `v` or `tau`.
///
/// # Allocation
///
/// None.
///
/// A body whose subtree has no inertia about its joint axis (`D = 0`) gives non-finite
/// accelerations: the model has no unique forward dynamics.
pub fn aba<'d, D, SQ, SV, ST>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
    tau: &Vector<f64, D, ST>,
) -> Result<&'d OVector<f64, D>, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    ST: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.check("v", "nv", v.nrows())?;
    model.check("tau", "nv", tau.nrows())?;
    placements(model, data, q);
    velocities(model, data, v);
    for (i, body) in model.bodies.iter().enumerate() {
        let vi = data.v[i];
        let vj = body.joint.motion_subspace() * v[body.joint.idx_v];
        data.c_bias[i] = vi.cross(&vj);
        data.ia[i] = body.inertia.to_matrix();
        data.pa[i] = vi.cross_force(&body.inertia.act(&vi));
    }
    for i in (0..model.bodies.len()).rev() {
        let body = &model.bodies[i];
        let s = body.joint.motion_subspace().to_vector();
        let u_vec = data.ia[i] * s;
        let d = s.dot(&u_vec);
        let d_inv = 1.0 / d;
        let u = tau[body.joint.idx_v] - s.dot(&data.pa[i].to_vector());
        data.u_vec[i] = u_vec;
        data.d_inv[i] = d_inv;
        data.u_scalar[i] = u;
        if let Some(p) = body.parent {
            let ia = data.ia[i] - u_vec * u_vec.transpose() * d_inv;
            let pa = data.pa[i].to_vector() + ia * data.c_bias[i].to_vector() + u_vec * (u * d_inv);
            let xf = data.li_m_i[i].force_matrix();
            let ia_parent = xf * ia * xf.transpose();
            data.ia[p] += ia_parent;
            let pa_parent = data.li_m_i[i].act_force(&Force::from_vector(&pa));
            data.pa[p] += pa_parent;
        }
    }
    let a0 = Motion::new(-model.gravity, Vector3::zeros());
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &data.li_m_i[i];
        let a_parent = match body.parent {
            Some(p) => x.act_inv_motion(&data.a[p]),
            None => x.act_inv_motion(&a0),
        };
        let ai = a_parent + data.c_bias[i];
        let ddq = (data.u_scalar[i] - data.u_vec[i].dot(&ai.to_vector())) * data.d_inv[i];
        data.ddq[body.joint.idx_v] = ddq;
        data.a[i] = ai + body.joint.motion_subspace() * ddq;
    }
    Ok(&data.ddq)
}
