//! The Coriolis matrix `C(q, q̇)` with `Ṁ = C + Cᵀ`.

use super::kinematics::{placements, velocities};
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::RobotModel;
use crate::spatial::{Force, Motion, skew};
use nalgebra::{DefaultAllocator, Dim, Matrix6, OMatrix, Storage, Vector};

/// The Coriolis matrix `C(q, q̇)`, written into [`RobotData::coriolis_matrix`] and returned.
///
/// It is the Christoffel-consistent factorisation: `C(q, q̇)q̇` is the Coriolis and centrifugal
/// torque of eq. (1), and `Ṁ = C + Cᵀ`, so `Ṁ − 2C` is skew-symmetric (the property the
/// passivity of the rigid robot rests on). It is the same matrix as Pinocchio's
/// `computeCoriolisMatrix`.
///
/// # Math
///
/// With every quantity in world coordinates, body `k`'s Jacobian `J_k` has the columns `S_j`
/// of its ancestors, `J̇_k` the columns `Ṡ_j = v_j × S_j`, and `M = Σ_k J_kᵀ I_k J_k`. Then
/// `C = Σ_k J_kᵀ (I_k J̇_k + B_k J_k)` with the body-level factor
/// `B(v) = ½[(v×*)I − I(v×) + (Iv)×̄*]`, where `(h×̄*)v := v ×* h`: `B v = v ×* I v` gives the
/// Coriolis vector and `B + Bᵀ = (v×*)I − I(v×) = İ` gives `Ṁ = C + Cᵀ` (see Echeandia &
/// Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel symbols for rigid-
/// body systems", J. Comput. Nonlinear Dyn. 2021). Summing `I_k`, `B_k` over subtrees gives
/// `C_ij = S_iᵀ(I^c_j Ṡ_j + B^c_j S_j)` for `i` an ancestor of (or equal to) `j`, and
/// `C_ij = (I^c_i S_i)ᵀṠ_j + (B^cᵀ_i S_i)ᵀS_j` for `j` a strict ancestor of `i`.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q` or `v`.
///
/// # Allocation
///
/// None.
pub fn coriolis_matrix<'d, D, SQ, SV>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
) -> Result<&'d OMatrix<f64, D, D>, DynamicsError>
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
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &data.o_m_i[i];
        let ov = x.act_motion(&data.v[i]);
        let os = super::crba::world_motion_subspace(&body.joint, x);
        data.o_s[i] = os;
        data.o_ds[i] = ov.cross(&os);
        let y = body.inertia.transformed(x).to_matrix();
        let h = Force::from_vector(&(y * ov.to_vector()));
        data.o_b[i] = body_factor(&y, &ov, &h);
        data.o_ycrb[i] = y;
    }
    for i in (0..model.bodies.len()).rev() {
        if let Some(p) = model.bodies[i].parent {
            let (y, b) = (data.o_ycrb[i], data.o_b[i]);
            data.o_ycrb[p] += y;
            data.o_b[p] += b;
        }
    }
    data.coriolis.fill(0.0);
    for j in 0..model.bodies.len() {
        let kj = model.bodies[j].joint.idx_v;
        let (sj, dsj) = (data.o_s[j].to_vector(), data.o_ds[j].to_vector());
        // Column j, rows of j and its ancestors.
        let fj = data.o_ycrb[j] * dsj + data.o_b[j] * sj;
        // Row j, columns of its strict ancestors.
        let pj = data.o_ycrb[j] * sj;
        let qj = data.o_b[j].transpose() * sj;
        data.coriolis[(kj, kj)] = sj.dot(&fj);
        let mut a = model.bodies[j].parent;
        while let Some(i) = a {
            let ki = model.bodies[i].joint.idx_v;
            let (si, dsi) = (data.o_s[i].to_vector(), data.o_ds[i].to_vector());
            data.coriolis[(ki, kj)] = si.dot(&fj);
            data.coriolis[(kj, ki)] = pj.dot(&dsi) + qj.dot(&si);
            a = model.bodies[i].parent;
        }
    }
    Ok(&data.coriolis)
}

/// `B(v) = ½[(v×*)I − I(v×) + (h×̄*)]` with `h = I v`, for a symmetric `I`.
///
/// With `A = (v×*)I`, formed column by column, `I(v×) = −Aᵀ` (as `v× = −(v×*)ᵀ` and
/// `I = Iᵀ`), so `B = ½(A + Aᵀ + (h×̄*))`: one structured product instead of two dense 6×6
/// ones.
#[inline]
fn body_factor(y: &Matrix6<f64>, v: &Motion, h: &Force) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for c in 0..6 {
        let col = v.cross_force(&Force::from_vector(&y.column(c).into_owned()));
        a.set_column(c, &col.to_vector());
    }
    (a + a.transpose() + bar_matrix(h)) * 0.5
}

/// `crm(m)`: the matrix of `m × ·` on motions (linear rows first).
#[cfg(test)]
fn cross_motion_matrix(m: &Motion) -> Matrix6<f64> {
    let (w, v) = (skew(&m.angular), skew(&m.linear));
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    x.fixed_view_mut::<3, 3>(0, 3).copy_from(&v);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    x
}

/// `crf(m) = −crm(m)ᵀ`: the matrix of `m ×* ·` on forces.
#[cfg(test)]
fn cross_force_matrix(m: &Motion) -> Matrix6<f64> {
    let (w, v) = (skew(&m.angular), skew(&m.linear));
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&v);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    x
}

/// `(h×̄*)`: the matrix of `v ↦ v ×* h` (skew-symmetric).
fn bar_matrix(h: &Force) -> Matrix6<f64> {
    let (f, n) = (skew(&h.linear), skew(&h.angular));
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-f));
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-f));
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-n));
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn operator_matrices_match_cross_products() {
        let m = Motion::new(Vector3::new(0.3, -1.2, 0.5), Vector3::new(0.7, 0.2, -0.4));
        let a = Motion::new(Vector3::new(-0.1, 0.4, 2.0), Vector3::new(1.1, -0.6, 0.3));
        let h = Force::new(Vector3::new(0.5, 0.9, -0.2), Vector3::new(-1.0, 0.1, 0.6));
        assert!((cross_motion_matrix(&m) * a.to_vector() - m.cross(&a).to_vector()).norm() < 1e-14);
        assert!(
            (cross_force_matrix(&m) * h.to_vector() - m.cross_force(&h).to_vector()).norm() < 1e-14
        );
        assert!((bar_matrix(&h) * m.to_vector() - m.cross_force(&h).to_vector()).norm() < 1e-14);
        let b = bar_matrix(&h);
        assert!((b + b.transpose()).norm() < 1e-15);
    }

    #[test]
    fn body_factor_matches_the_dense_formula() {
        let inertia = crate::spatial::Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            nalgebra::Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.04, 0.003, -0.002, 0.003, 0.02),
        );
        let y = inertia.to_matrix();
        let v = Motion::new(Vector3::new(0.3, -1.2, 0.5), Vector3::new(0.7, 0.2, -0.4));
        let h = Force::from_vector(&(y * v.to_vector()));
        let dense =
            (cross_force_matrix(&v) * y - y * cross_motion_matrix(&v) + bar_matrix(&h)) * 0.5;
        let err = (body_factor(&y, &v, &h) - dense).norm();
        assert!(err < 1e-14, "{err:e}");
    }
}
