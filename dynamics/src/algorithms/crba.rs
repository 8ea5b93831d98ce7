//! Composite-rigid-body algorithm for the joint-space mass matrix.

use crate::data::RobotData;
use crate::dims::JointAllocator;
use crate::error::DynamicsError;
use crate::model::{Joint, JointKind, RobotModel};
use crate::spatial::{Force, Motion, OriginInertia, Se3};
use nalgebra::{DefaultAllocator, Dim, OMatrix, Storage, Vector};

/// The joint-space mass matrix `M(q)` by the composite-rigid-body algorithm, written into
/// [`RobotData::mass_matrix`] (both triangles) and returned.
///
/// # Math
///
/// Featherstone 2008, sec. 6.2 and table 6.2, in local coordinates (Pinocchio's default `LOCAL`
/// convention, Carpentier et al. 2019): the composite inertia of the subtree of body `i`,
/// `I^c_i = I_i + Σ_{children c} X*_ic I^c_c X_ci`, is accumulated from the leaves to the root
/// in each body's own frame, carried to the parent with the parent-child placement `X_λi(q)`
/// (in origin form, mass, first moment and inertia about the origin, where the sum is linear).
/// Then `F_i = I^c_i S_i`, `M_ii = S_iᵀ F_i`, and `F_i` is carried towards the root one joint
/// at a time (`F ← X*_{λ(k)k} F`), giving `M_ij = M_ji = S_jᵀ F_i` in the frame of each
/// ancestor `j`; entries for joints on different branches are zero. As in Pinocchio, the
/// forces of a whole subtree are carried to the parent together, right after the subtree is
/// complete: one pass from the leaves to the root, after the placements `X_λi(q_i)`.
///
/// No world placement is needed, and none is updated: [`RobotData::body_placement`] keeps the
/// values of the last [`super::forward_kinematics`].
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
    // The joint placements first, independent of each other (their sines and cosines overlap
    // in the pipeline); a root body's placement X_0i(q_i) is never needed: M does not depend
    // on q_i.
    for (i, body) in model.bodies.iter().enumerate() {
        if body.parent.is_some() {
            data.li_m_i[i] = body.joint.parent_to_child(q[body.joint.idx_q]);
        }
    }
    composite(model, data);
    Ok(&data.mass)
}

/// [`crba`] from the parent-child placements `X_λi(q)` already in `data`: those of the last
/// algorithm that computed the body placements at `q` ([`super::forward_kinematics`],
/// [`super::forward_kinematics_joints`], [`super::gravity`], [`super::gravity_derivative`],
/// [`super::rnea`], [`super::frame_jacobian`], [`super::aba`], [`crba`], ...), as Pinocchio's
/// algorithms that read the kinematics of an earlier pass. It saves the joint placements
/// (one sine and cosine per revolute joint) when the caller has just computed them, e.g. the
/// controller tick after the static-equivalent solve at `q̄`.
///
/// The result is that of [`crba`] at the `q` of those placements, bit for bit.
///
/// # Allocation
///
/// None.
pub fn crba_from_placements<'d, D>(
    model: &RobotModel<D>,
    data: &'d mut RobotData<D>,
) -> &'d OMatrix<f64, D, D>
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    composite(model, data);
    &data.mass
}

/// The composite-rigid-body pass of [`crba`] from the placements in `data.li_m_i`.
fn composite<D>(model: &RobotModel<D>, data: &mut RobotData<D>)
where
    D: Dim,
    DefaultAllocator: JointAllocator<D>,
{
    if !model.is_chain {
        data.mass.fill(0.0);
    }
    let nb = model.bodies.len();
    data.ycrb[..nb].copy_from_slice(&model.inertia_origin);
    // The composite of body i + 1 carried into frame i when i is its parent (always, in a
    // chain): kept in registers rather than stored and reloaded.
    let mut carry: Option<OriginInertia> = None;
    for i in (0..nb).rev() {
        let body = &model.bodies[i];
        let joint = &body.joint;
        let end = model.subtree_end[i];
        // I^c_i is complete (every child has a higher index), and fcrb[k] for k in the
        // subtree of i below i holds I^c_k S_k carried into frame i.
        let mut y = data.ycrb[i];
        if let Some(c) = carry.take() {
            y.add(&c);
        }
        data.fcrb[i] = subspace_momentum(&y, joint);
        let ki = joint.idx_v;
        for k in i..end {
            let kk = model.bodies[k].joint.idx_v;
            let m = joint.subspace_dot(&data.fcrb[k]);
            data.mass[(ki, kk)] = m;
            data.mass[(kk, ki)] = m;
        }
        if let Some(p) = body.parent {
            let x = data.li_m_i[i];
            for f in &mut data.fcrb[i..end] {
                *f = x.act_force(f);
            }
            let yp = y.transformed(&x);
            if p + 1 == i {
                carry = Some(yp);
            } else {
                data.ycrb[p].add(&yp);
            }
        }
    }
}

/// `I S`: the momentum of the inertia `y` moving with the joint's unit motion subspace `S`
/// (both in the child body frame), without multiplying the zero half of `S`: `(a × h, I_o a)`
/// for a revolute joint with axis `a`, `(m a, h × a)` for a prismatic one.
#[inline(always)]
fn subspace_momentum(y: &OriginInertia, joint: &Joint) -> Force {
    let a = &joint.axis;
    match joint.kind {
        JointKind::Revolute => Force::new(a.cross(&y.first_moment), y.inertia_origin * a),
        JointKind::Prismatic => Force::new(a * y.mass, y.first_moment.cross(a)),
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::kinematics::placements;
    use crate::urdf;
    use nalgebra::{Const, DVector, Dyn, SMatrix};

    /// The world-frame CRBA this crate used before the local one (Pinocchio's `WORLD`
    /// convention): composite inertias summed in world coordinates, `M_ij = (X_0j S_j)ᵀ
    /// I^c_i (X_0i S_i)`. Kept as an independent reference.
    fn crba_world<D: Dim>(model: &RobotModel<D>, data: &mut RobotData<D>, q: &[f64]) -> Vec<f64>
    where
        DefaultAllocator: JointAllocator<D>,
    {
        let q = nalgebra::OVector::<f64, D>::from_iterator_generic(
            model.dim,
            nalgebra::U1,
            q.iter().copied(),
        );
        placements(model, data, &q);
        let nb = model.bodies.len();
        let mut ycrb = vec![OriginInertia::default(); nb];
        let mut o_s = vec![Motion::zero(); nb];
        for (i, body) in model.bodies.iter().enumerate() {
            ycrb[i] = OriginInertia::from_inertia(&body.inertia, &data.o_m_i[i]);
            o_s[i] = world_motion_subspace(&body.joint, &data.o_m_i[i]);
        }
        for i in (0..nb).rev() {
            if let Some(p) = model.bodies[i].parent {
                let child = ycrb[i];
                ycrb[p].add(&child);
            }
        }
        let mut mass = vec![0.0; nb * nb];
        for i in 0..nb {
            let f = ycrb[i].act(&o_s[i]);
            for j in 0..=i {
                if model.is_ancestor_or_self(j, i) {
                    let ki = model.bodies[i].joint.idx_v;
                    let kj = model.bodies[j].joint.idx_v;
                    mass[ki * nb + kj] = o_s[j].dot(&f);
                    mass[kj * nb + ki] = o_s[j].dot(&f);
                }
            }
        }
        mass
    }

    fn fixture(name: &str) -> String {
        format!("{}/tests/fixtures/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
    }

    /// Seeded angles in `[-3, 3)` (SplitMix64).
    fn angles(seed: u64, n: usize) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                z ^= z >> 31;
                6.0 * (z >> 11) as f64 / (1u64 << 53) as f64 - 3.0
            })
            .collect()
    }

    #[test]
    fn local_crba_matches_world_crba_on_every_fixture_robot() {
        for file in std::fs::read_dir(fixture("")).unwrap() {
            let path = file.unwrap().path();
            if path.extension().is_none_or(|e| e != "urdf") {
                continue;
            }
            let model = urdf::load_file::<Dyn>(&path).unwrap();
            let mut data = RobotData::new(&model);
            let n = model.nv();
            for seed in 0..20 {
                let q = angles(seed, n);
                let want = crba_world(&model, &mut data, &q);
                let got = crba(&model, &mut data, &DVector::from_vec(q.clone())).unwrap();
                let scale = want.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
                for r in 0..n {
                    for c in 0..n {
                        let err = (got[(r, c)] - want[r * n + c]).abs() / scale;
                        assert!(
                            err < 1e-12,
                            "{}: M[{r},{c}] at {q:?}: {err:e}",
                            path.display()
                        );
                    }
                }
            }
        }
    }

    /// Local CRBA, world CRBA and Pinocchio (`fixtures/*.json`, `M` of each sample) agree to
    /// 1e-9 relative to the largest entry.
    #[test]
    fn local_and_world_crba_match_the_pinocchio_fixtures() {
        let dir = format!("{}/tests/fixtures", env!("CARGO_MANIFEST_DIR"));
        let mut checked = 0;
        for file in std::fs::read_dir(&dir).unwrap() {
            let path = file.unwrap().path();
            if path.extension().is_none_or(|e| e != "json") {
                continue;
            }
            let fx: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let model =
                urdf::load_file::<Dyn>(format!("{dir}/{}", fx["urdf"].as_str().unwrap())).unwrap();
            let mut data = RobotData::new(&model);
            let n = model.nv();
            // perm[k] = our index of the fixture's joint k.
            let perm: Vec<usize> = fx["joint_names"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| model.joint_index(j.as_str().unwrap()).unwrap())
                .collect();
            let num = |v: &serde_json::Value| v.as_f64().unwrap();
            for sample in fx["samples"].as_array().unwrap() {
                let mut q = vec![0.0; n];
                for (k, x) in sample["input"]["q"].as_array().unwrap().iter().enumerate() {
                    q[perm[k]] = num(x);
                }
                let world = crba_world(&model, &mut data, &q);
                let local = crba(&model, &mut data, &DVector::from_vec(q)).unwrap();
                let want = &sample["expected"]["M"];
                let scale = (0..n * n).fold(1.0_f64, |m, e| m.max(world[e].abs()));
                for r in 0..n {
                    for c in 0..n {
                        let pin = num(&want[r][c]);
                        let (l, w) = (local[(perm[r], perm[c])], world[perm[r] * n + perm[c]]);
                        let what = format!("{}: M[{r},{c}]", path.display());
                        assert!(
                            (l - pin).abs() <= 1e-9 * scale,
                            "{what}: local {l}, Pinocchio {pin}"
                        );
                        assert!(
                            (w - pin).abs() <= 1e-9 * scale,
                            "{what}: world {w}, Pinocchio {pin}"
                        );
                    }
                }
                checked += 1;
            }
        }
        assert!(checked > 0, "no fixture found in {dir}");
    }

    #[test]
    fn local_crba_is_identical_for_const_and_dyn() {
        let path = fixture("panda_arm_fingers_fixed.urdf");
        let mc = urdf::load_file::<Const<7>>(&path).unwrap();
        let md = mc.to_dyn();
        let (mut dc, mut dd) = (RobotData::new(&mc), RobotData::new(&md));
        for seed in 0..10 {
            let q = angles(100 + seed, 7);
            let got_c: SMatrix<f64, 7, 7> = *crba(
                &mc,
                &mut dc,
                &nalgebra::SVector::<f64, 7>::from_column_slice(&q),
            )
            .unwrap();
            let got_d = crba(&md, &mut dd, &DVector::from_vec(q)).unwrap();
            assert_eq!(got_c.as_slice(), got_d.as_slice());
        }
    }

    /// After any pass that computed the placements at `q` (forward kinematics, gravity and its
    /// derivative), `crba_from_placements` is `crba(q)` bit for bit, for a chain and a tree.
    #[test]
    fn crba_from_placements_is_crba_bit_for_bit() {
        for file in ["panda_arm_fingers_fixed.urdf", "branching.urdf"] {
            let model = urdf::load_file::<Dyn>(fixture(file)).unwrap();
            let n = model.nv();
            let mut data = RobotData::new(&model);
            for seed in 0..5 {
                let q = DVector::from_vec(angles(200 + seed, n));
                let reference = crba(&model, &mut data, &q).unwrap().clone();
                // Placements at another q first, so that stale ones would show.
                let other = DVector::from_vec(angles(300 + seed, n));
                crba(&model, &mut data, &other).unwrap();
                super::super::forward_kinematics_joints(&model, &mut data, &q).unwrap();
                assert_eq!(
                    crba_from_placements(&model, &mut data),
                    &reference,
                    "{file}"
                );
                super::super::gravity_derivative(&model, &mut data, &other).unwrap();
                super::super::gravity(&model, &mut data, &q).unwrap();
                assert_eq!(
                    crba_from_placements(&model, &mut data),
                    &reference,
                    "{file}"
                );
            }
        }
    }
}
