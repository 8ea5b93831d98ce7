//! Recursive Newton-Euler inverse dynamics, gravity torques and nonlinear effects.

use super::kinematics::placements;
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::{JointKind, RobotModel};
use crate::spatial::Motion;
use nalgebra::{DefaultAllocator, Dim, OVector, Storage, Vector, Vector3};

#[derive(Clone, Copy, PartialEq, Eq)]
enum Output {
    Tau,
    Nle,
}

/// Inverse dynamics `τ = M(q)q̈ + C(q, q̇)q̇ + g(q)` by the recursive Newton-Euler algorithm
/// (Featherstone 2008, table 5.1), written into [`RobotData::tau`] and returned.
///
/// # Math
///
/// Forward: `v_i = X_iλ v_λ + S_i q̇_i`, `a_i = X_iλ a_λ + S_i q̈_i + v_i × S_i q̇_i` with the
/// base acceleration `a_0 = −g` (gravity as a fictitious upward acceleration),
/// `f_i = I_i a_i + v_i ×* I_i v_i`. Backward: `τ_i = S_iᵀ f_i`, `f_λ += X_λi* f_i`.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] if `q` is not `nq` long or `v`, `a` are not `nv` long.
///
/// # Allocation
///
/// None.
pub fn rnea<'d, D, SQ, SV, SA>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
    a: &Vector<f64, D, SA>,
) -> Result<&'d OVector<f64, D>, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    SA: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.check("v", "nv", v.nrows())?;
    model.check("a", "nv", a.nrows())?;
    run(model, data, q, Some(v), Some(a), Output::Tau);
    Ok(&data.tau)
}

/// Nonlinear effects `C(q, q̇)q̇ + g(q)` (RNEA with `q̈ = 0`), written into
/// [`RobotData::nonlinear_effects`] and returned.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q` or `v`.
///
/// # Allocation
///
/// None.
pub fn nonlinear_effects<'d, D, SQ, SV>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: &Vector<f64, D, SV>,
) -> Result<&'d OVector<f64, D>, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    model.check("v", "nv", v.nrows())?;
    run(
        model,
        data,
        q,
        Some(v),
        None::<&Vector<f64, D, SV>>,
        Output::Nle,
    );
    Ok(&data.nle)
}

/// [`nonlinear_effects`] from the body placements already in `data`: those of the last
/// algorithm that computed them all at `q` ([`super::forward_kinematics_joints`],
/// [`super::frame_jacobian`], [`gravity`], [`rnea`], ...; not [`super::crba`], which leaves
/// the placements of the root bodies as they were), as [`super::crba_from_placements`]. For several velocities at one configuration, e.g. the
/// stages of an integrator at frozen positions, it saves the placements (one sine and cosine
/// per revolute joint) of all but the first. The result is that of
/// `nonlinear_effects(q, v)` bit for bit.
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] if `v` is not `nv` long.
///
/// # Allocation
///
/// None.
pub fn nonlinear_effects_from_placements<'d, D, SV>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    v: &Vector<f64, D, SV>,
) -> Result<&'d OVector<f64, D>, DynamicsError>
where
    D: Dim,
    SV: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("v", "nv", v.nrows())?;
    newton_euler(
        model,
        data,
        Some(v),
        None::<&Vector<f64, D, SV>>,
        Output::Nle,
    );
    Ok(&data.nle)
}

/// Gravity torques `g(q) = ∂V/∂q` (the RNEA torques at `q̇ = q̈ = 0`, computed from subtree
/// mass moments, see `gravity_from_placements`), written into
/// [`RobotData::gravity_torques`] and returned. The torque the motors must apply to hold the
/// robot still (paper eq. (1)).
///
/// # Errors
///
/// [`DynamicsError::WrongSize`] for `q`.
///
/// # Allocation
///
/// None.
pub fn gravity<'d, D, SQ>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
) -> Result<&'d OVector<f64, D>, DynamicsError>
where
    D: Dim,
    SQ: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    model.check("q", "nq", q.nrows())?;
    placements(model, data, q);
    gravity_from_placements(model, data);
    Ok(&data.g)
}

/// `g(q)` from the body placements, by subtree mass moments instead of a Newton-Euler pass:
/// with world axis `a_i` through `o_i`, subtree mass `M_i`, subtree first mass moment
/// `s_i = Σ m_k c_k` and `d_i = s_i − M_i o_i`, `g_i = −γ·(a_i × d_i)` (revolute) and
/// `−M_i γ·a_i` (prismatic), since `∂c_k/∂q_i = a_i × (c_k − o_i)` (resp. `a_i`) for every body
/// `k` beyond joint `i` and `V = −Σ m_k γ·c_k`. The same quantities as
/// [`super::gravity_derivative`]; about a third of the arithmetic of RNEA with `q̇ = q̈ = 0`.
fn gravity_from_placements<D: Dim>(model: &RobotModel<D>, data: &mut RobotData<D>)
where
    DefaultAllocator: JointAllocator<D>,
{
    subtree_mass_moments(model, data);
    let gamma = model.gravity;
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &data.o_m_i[i];
        let a = x.rotation * body.joint.axis;
        let mi = data.subtree_mass[i];
        data.g[body.joint.idx_v] = match body.joint.kind {
            JointKind::Revolute => {
                let d = data.subtree_moment[i] - x.translation * mi;
                -gamma.dot(&a.cross(&d))
            }
            JointKind::Prismatic => -mi * gamma.dot(&a),
        };
    }
}

/// The mass `M_i = Σ_k m_k` and first moment `s_i = Σ_k m_k c_k` (world frame) of the subtree
/// rooted at each body `i`, from the body placements, into `data.subtree_mass` and
/// `data.subtree_moment`: one pass over the bodies, one leaves-to-root accumulation
/// (the composite-body recursion of Featherstone 2008, sec. 6.2, for zeroth and first
/// moments only). Shared by [`gravity`] and [`super::gravity_derivative`].
pub(crate) fn subtree_mass_moments<D: Dim>(model: &RobotModel<D>, data: &mut RobotData<D>)
where
    DefaultAllocator: JointAllocator<D>,
{
    for (i, body) in model.bodies.iter().enumerate() {
        let m = body.inertia.mass;
        data.subtree_mass[i] = m;
        data.subtree_moment[i] = data.o_m_i[i].transform_point(&body.inertia.com) * m;
    }
    for i in (0..model.bodies.len()).rev() {
        if let Some(p) = model.bodies[i].parent {
            let (m, s) = (data.subtree_mass[i], data.subtree_moment[i]);
            data.subtree_mass[p] += m;
            data.subtree_moment[p] += s;
        }
    }
}

fn run<D, SQ, SV, SA>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    q: &Vector<f64, D, SQ>,
    v: Option<&Vector<f64, D, SV>>,
    a: Option<&Vector<f64, D, SA>>,
    output: Output,
) where
    D: Dim,
    SQ: Storage<f64, D>,
    SV: Storage<f64, D>,
    SA: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    placements(model, data, q);
    newton_euler(model, data, v, a, output);
}

/// The forward and backward Newton-Euler passes of [`rnea`] from the placements in `data`.
fn newton_euler<D, SV, SA>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    v: Option<&Vector<f64, D, SV>>,
    a: Option<&Vector<f64, D, SA>>,
    output: Output,
) where
    D: Dim,
    SV: Storage<f64, D>,
    SA: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    let a0 = Motion::new(-model.gravity, Vector3::zeros());
    for (i, body) in model.bodies.iter().enumerate() {
        let s = body.joint.motion_subspace();
        let k = body.joint.idx_v;
        let x = &data.li_m_i[i];
        let (v_parent, a_parent) = match body.parent {
            Some(p) => (x.act_inv_motion(&data.v[p]), x.act_inv_motion(&data.a[p])),
            None => (Motion::zero(), x.act_inv_motion(&a0)),
        };
        let inertia = &body.inertia;
        match v {
            Some(v) => {
                let vj = s * v[k];
                let vi = v_parent + vj;
                let mut ai = a_parent + vi.cross(&vj);
                if let Some(a) = a {
                    ai += s * a[k];
                }
                data.v[i] = vi;
                data.a[i] = ai;
                data.f[i] = inertia.act(&ai) + vi.cross_force(&inertia.act(&vi));
            }
            None => {
                let mut ai = a_parent;
                if let Some(a) = a {
                    ai += s * a[k];
                }
                data.v[i] = Motion::zero();
                data.a[i] = ai;
                data.f[i] = inertia.act(&ai);
            }
        }
    }
    for i in (0..model.bodies.len()).rev() {
        let body = &model.bodies[i];
        let tau_i = body.joint.motion_subspace().dot(&data.f[i]);
        let k = body.joint.idx_v;
        match output {
            Output::Tau => data.tau[k] = tau_i,
            Output::Nle => data.nle[k] = tau_i,
        }
        if let Some(p) = body.parent {
            let fp = data.li_m_i[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf;
    use nalgebra::DVector;

    /// After a placement pass at `q`, `nonlinear_effects_from_placements(v)` is
    /// `nonlinear_effects(q, v)` bit for bit, for several `v` at one `q`, on a chain and a
    /// tree; a wrong size is refused.
    #[test]
    fn nonlinear_effects_from_placements_is_bit_identical() {
        for file in ["panda_arm_fingers_fixed.urdf", "branching.urdf"] {
            let path = format!("{}/tests/fixtures/urdf/{file}", env!("CARGO_MANIFEST_DIR"));
            let model = urdf::load_file::<nalgebra::Dyn>(&path).unwrap();
            let n = model.nv();
            let mut data = RobotData::new(&model);
            let mut reference = RobotData::new(&model);
            for seed in 0..4 {
                let q = DVector::from_fn(n, |i, _| (0.7 * (i + seed) as f64).sin());
                super::super::forward_kinematics_joints(&model, &mut data, &q).unwrap();
                for stage in 0..4 {
                    let v = DVector::from_fn(n, |i, _| (0.3 * (i * 5 + stage + seed) as f64).cos());
                    let expected = nonlinear_effects(&model, &mut reference, &q, &v)
                        .unwrap()
                        .clone();
                    let got = nonlinear_effects_from_placements(&model, &mut data, &v).unwrap();
                    assert_eq!(got, &expected, "{file}, seed {seed}, stage {stage}");
                }
            }
            assert!(matches!(
                nonlinear_effects_from_placements(&model, &mut data, &DVector::zeros(n + 1)),
                Err(DynamicsError::WrongSize { .. })
            ));
        }
    }
}
