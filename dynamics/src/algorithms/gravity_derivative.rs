//! The derivative `∂g/∂q` of the gravity torques.

use super::kinematics::placements;
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::{JointKind, RobotModel};
use nalgebra::{DefaultAllocator, Dim, OMatrix, Storage, Vector, Vector3};

/// `∂g/∂q` (the Hessian of the potential energy, symmetric), written into
/// [`RobotData::gravity_derivative`] and returned. Needed for the flexible-joint static
/// equivalent `∂q̄/∂θ = (I + K⁻¹∂g/∂q)⁻¹` (paper sec. III-A; Ott 2008).
///
/// The gravity torques `g(q)` themselves come out of the same subtree sums for the price of a
/// dot product per joint, so they are written into [`RobotData::gravity_torques`] as well: a
/// Newton iteration for the static equivalent needs both at every iterate
/// ([`crate::FlexibleJointModel::static_equivalent_newton`]).
///
/// # Math
///
/// With world axis `a_i` through `o_i`, subtree mass `M_i`, subtree first mass moment
/// `s_i = Σ m_k c_k` and `d_i = s_i − M_i o_i`, gravity `γ`: `g_i = −γ·(a_i × d_i)` for a
/// revolute joint and `−M_i γ·a_i` for a prismatic one. Rotating joint `j` rotates everything
/// beyond it, so for `j` an ancestor of (or equal to) `i`, with `j` revolute:
/// `∂g_i/∂q_j = −γ·(a_j × (a_i × d_i))` (revolute `i`), `−M_i γ·(a_j × a_i)` (prismatic `i`);
/// a prismatic `j` ancestor gives 0. The lower triangle follows by symmetry; joints on
/// different branches give 0. With `w_i = a_i × d_i` (revolute) or `M_i a_i` (prismatic),
/// `g_i = −γ·w_i` and `∂g_i/∂q_j = −γ·(a_j × w_i)`.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`.
///
/// # Allocation
///
/// None.
pub fn gravity_derivative<'d, D, SQ>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
) -> Result<&'d OMatrix<f64, D, D>, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    placements(model, data, q);
    super::rnea::subtree_mass_moments(model, data);
    let nb = model.bodies.len();
    let gamma = model.gravity;
    data.gravity_derivative.fill(0.0);
    for i in 0..nb {
        let bi = &model.bodies[i];
        let xi = &data.o_m_i[i];
        let ai = xi.rotation * bi.joint.axis;
        let mi = data.subtree_mass[i];
        let di = data.subtree_moment[i] - xi.translation * mi;
        // w: the vector whose rotation by a revolute ancestor j gives ∂g_i/∂q_j = −γ·(a_j × w).
        let w: Vector3<f64> = match bi.joint.kind {
            JointKind::Revolute => ai.cross(&di),
            JointKind::Prismatic => ai * mi,
        };
        let ki = bi.joint.idx_v;
        data.g[ki] = -gamma.dot(&w);
        // −γ·(a_j × w) = a_j·(γ × w): one cross product per joint, a dot product per pair.
        let u = gamma.cross(&w);
        let mut j = Some(i);
        while let Some(jj) = j {
            let bj = &model.bodies[jj];
            if bj.joint.kind == JointKind::Revolute {
                let aj = if jj == i {
                    ai
                } else {
                    data.o_m_i[jj].rotation * bj.joint.axis
                };
                let h = aj.dot(&u);
                let kj = bj.joint.idx_v;
                data.gravity_derivative[(ki, kj)] = h;
                data.gravity_derivative[(kj, ki)] = h;
            }
            j = bj.parent;
        }
    }
    Ok(&data.gravity_derivative)
}
