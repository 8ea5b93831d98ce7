//! Articulated-body algorithm for forward dynamics.

use super::kinematics::placements;
use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::RobotModel;
use crate::spatial::{Force, Motion};
use nalgebra::{DefaultAllocator, Dim, Matrix6, OVector, Storage, Vector, Vector3, Vector6};

/// Forward dynamics `q̈ = M(q)⁻¹ (τ − C(q, q̇)q̇ − g(q))` by the articulated-body algorithm
/// (Featherstone 2008, table 7.1) with every spatial quantity in the world frame, written
/// into [`RobotData::ddq`] and returned.
///
/// # Math
///
/// In one fixed frame the articulated inertias add without a change of coordinates (the
/// spatial equations of motion hold in any fixed coordinates, Featherstone 2008, ch. 2 and sec. 7.3;
/// Pinocchio's ABA works in the world frame, Carpentier et al., "The Pinocchio C++ library",
/// IEEE/SICE SII 2019): with the world placements `X_0i`, the joint axes `S_i = X_0i S` and
/// the body inertias `I_i = X_0i* I X_0i⁻¹` in the world frame,
///
/// Pass 1: velocities `v_i = v_λ + S_i q̇_i`, bias `c_i = v_i × S_i q̇_i` (`Ṡ_i = v_i × S_i`),
/// `I^A_i = I_i`, `p^A_i = v_i ×* I_i v_i`.
/// Pass 2 (leaves to root): `U = I^A S`, `D = SᵀU`, `u = τ − Sᵀp^A`,
/// `I^a = I^A − U Uᵀ/D`, `p^a = p^A + I^a c + U u/D`, added to the parent's.
/// Pass 3: `a_i = a_λ + c_i` (with `a_0 = −g`), `q̈_i = (u − Uᵀa_i)/D`, `a_i += S q̈_i`.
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
    articulated_inertias(model, data);
    aba_from_inertias(model, data, v, tau);
    Ok(&data.ddq)
}

/// The part of [`aba`] that depends on the configuration only: from the placements in
/// `data`, the joint axes and body inertias in the world frame, the articulated-body
/// inertias `I^A_i`, `U_i = I^A_i S_i`, `D_i⁻¹` and the inertias `I^a_i = I^A_i − U_i
/// U_iᵀ/D_i` that pass 2 adds to the parents (Featherstone 2008, table 7.1: the terms of
/// pass 2 without `p^A` and `u`).
///
/// Several velocities and torques at one configuration (an integrator's stages at frozen
/// positions) then need only [`aba_from_inertias`] each. The operations are those of
/// [`aba`], in its order, so the pair gives its result bit for bit.
pub(crate) fn articulated_inertias<D>(model: &RobotModel<D>, data: &mut RobotData<D>)
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &data.o_m_i[i];
        data.aba_s[i] = x.act_motion(&body.joint.motion_subspace());
        let inertia = body.inertia.transformed(x);
        data.aba_inertia[i] = inertia;
        data.ia[i] = inertia.to_matrix();
    }
    for i in (0..model.bodies.len()).rev() {
        let s = data.aba_s[i].to_vector();
        let u_vec = mul_vec(&data.ia[i], &s);
        let d = s.dot(&u_vec);
        data.u_vec[i] = u_vec;
        data.d_inv[i] = 1.0 / d;
        if let Some(p) = model.bodies[i].parent {
            let ia = data.ia[i] - u_vec * u_vec.transpose() * data.d_inv[i];
            data.ia_art[i] = ia;
            data.ia[p] += ia;
        }
    }
}

/// The velocity- and torque-dependent passes of [`aba`] from the articulated inertias in
/// `data` ([`articulated_inertias`] at the same configuration, with no placement written
/// since): world velocities, bias `c_i`, `p^A`, `u`, and pass 3. Writes
/// [`RobotData::ddq`]; the sizes of `v` and `tau` are the caller's to check.
pub(crate) fn aba_from_inertias<D, SV, ST>(
    model: &RobotModel<D>,
    data: &mut RobotData<D>,
    v: &Vector<f64, D, SV>,
    tau: &Vector<f64, D, ST>,
) where
    D: Dim,
    SV: Storage<f64, D>,
    ST: Storage<f64, D>,
    DefaultAllocator: JointAllocator<D>,
{
    for (i, body) in model.bodies.iter().enumerate() {
        let vj = data.aba_s[i] * v[body.joint.idx_v];
        let vi = match body.parent {
            Some(p) => data.aba_v[p] + vj,
            None => vj,
        };
        data.aba_v[i] = vi;
        data.c_bias[i] = vi.cross(&vj);
        data.pa[i] = vi.cross_force(&data.aba_inertia[i].act(&vi));
    }
    for i in (0..model.bodies.len()).rev() {
        let body = &model.bodies[i];
        let u = tau[body.joint.idx_v] - data.aba_s[i].dot(&data.pa[i]);
        data.u_scalar[i] = u;
        if let Some(p) = body.parent {
            let pa = data.pa[i].to_vector()
                + mul_vec(&data.ia_art[i], &data.c_bias[i].to_vector())
                + data.u_vec[i] * (u * data.d_inv[i]);
            data.pa[p] += Force::from_vector(&pa);
        }
    }
    let a0 = Motion::new(-model.gravity, Vector3::zeros());
    for (i, body) in model.bodies.iter().enumerate() {
        let a_parent = match body.parent {
            Some(p) => data.aba_a[p],
            None => a0,
        };
        let ai = a_parent + data.c_bias[i];
        let ddq = (data.u_scalar[i] - data.u_vec[i].dot(&ai.to_vector())) * data.d_inv[i];
        data.ddq[body.joint.idx_v] = ddq;
        data.aba_a[i] = ai + data.aba_s[i] * ddq;
    }
}

/// `A x` for 6 × 6 `A`, with the operations of nalgebra's product in their order (`y =
/// A[:, 0] x₀`, then `y = A[:, j] x_j + y` for `j = 1..6`, a sum that commutes bit for bit:
/// its `gemv` for a static size), so
/// bit for bit the same value, in straight-line code the compiler keeps in registers.
#[inline(always)]
fn mul_vec(a: &Matrix6<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    let a = a.as_slice();
    let mut y = [0.0; 6];
    for (yi, ai) in y.iter_mut().zip(&a[..6]) {
        *yi = ai * x[0];
    }
    for j in 1..6 {
        let (col, xj) = (&a[6 * j..6 * j + 6], x[j]);
        for (yi, ai) in y.iter_mut().zip(col) {
            *yi += ai * xj;
        }
    }
    Vector6::from(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf;
    use nalgebra::{DVector, Dyn};

    fn fixture(name: &str) -> String {
        format!("{}/tests/fixtures/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
    }

    /// Seeded values in `[-2, 2)` (SplitMix64).
    fn values(seed: u64, n: usize) -> DVector<f64> {
        let mut s = seed;
        DVector::from_iterator(
            n,
            (0..n).map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                z ^= z >> 31;
                4.0 * (z >> 11) as f64 / (1u64 << 53) as f64 - 2.0
            }),
        )
    }

    /// The split that the robot block's workspace reuses at a repeated configuration: the
    /// velocity passes from the inertias of one configuration give, for every velocity and
    /// torque, the accelerations of a fresh `aba` in another data, bit for bit (on a chain
    /// and on a branching tree, with other velocities evaluated in between).
    #[test]
    fn the_velocity_passes_from_stored_inertias_give_aba_bit_for_bit() {
        for name in [
            "lwr3.urdf",
            "branching.urdf",
            "panda_arm_fingers_fixed.urdf",
        ] {
            let model = urdf::load_file::<Dyn>(fixture(name)).unwrap();
            let n = model.nv();
            let (mut kept, mut fresh) = (RobotData::new(&model), RobotData::new(&model));
            for seed in 0..5 {
                let q = values(100 + seed, n);
                aba(&model, &mut kept, &q, &values(1, n), &values(2, n)).unwrap();
                for k in 0..4 {
                    let (v, tau) = (values(10 * seed + k, n), values(500 + k, n));
                    aba_from_inertias(&model, &mut kept, &v, &tau);
                    let want = aba(&model, &mut fresh, &q, &v, &tau).unwrap();
                    for (i, (a, b)) in kept.ddq.iter().zip(want.iter()).enumerate() {
                        assert_eq!(a.to_bits(), b.to_bits(), "{name}: q̈[{i}] {a} vs {b}");
                    }
                }
            }
        }
    }

    /// The kernel gives nalgebra's product bit for bit (its operations, in its order), on
    /// seeded values spanning sixteen orders of magnitude and both signs.
    #[test]
    fn the_six_by_six_kernel_is_nalgebra_s_product_bit_for_bit() {
        for seed in 0..200 {
            let m = |k: u64| {
                let v = values(1000 * seed + k, 36);
                Matrix6::from_iterator(
                    v.iter()
                        .enumerate()
                        .map(|(i, x)| x * 10f64.powi(((i as i32 * 7 + seed as i32) % 17) - 8)),
                )
            };
            let a = m(1);
            let x = Vector6::from_iterator(values(7 + seed, 6).iter().copied());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(mul_vec(&a, &x).as_slice()), bits((a * x).as_slice()));
        }
    }
}
