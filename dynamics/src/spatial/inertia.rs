//! Spatial inertia of a rigid body.

use super::{Force, Motion, Se3, skew};
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The spatial inertia of a rigid body, expressed in some frame `B`: its mass, the position
/// of its centre of mass in `B`, and its rotational inertia about the centre of mass in `B`'s
/// orientation (Featherstone 2008, sec. 2.13).
///
/// # Units
///
/// kg, m, kg·m².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass `m`.
    pub mass: f64,
    /// Centre of mass `c` in the frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass `I_c` (symmetric).
    pub inertia_com: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The inertia of nothing (zero mass).
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// An inertia from mass, centre of mass and rotational inertia about the centre of mass.
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia_com,
        }
    }

    /// The momentum `h = I m` of the body moving with `m`: `f = m (v − c × ω)`,
    /// `n = I_c ω + c × f`.
    #[inline]
    pub fn act(&self, m: &Motion) -> Force {
        let linear = (m.linear - self.com.cross(&m.angular)) * self.mass;
        Force::new(
            linear,
            self.inertia_com * m.angular + self.com.cross(&linear),
        )
    }

    /// The same inertia expressed in frame `A`, given the pose `X_AB` of its current frame `B`.
    #[inline]
    pub fn transformed(&self, x_ab: &Se3) -> Inertia {
        let r = &x_ab.rotation;
        Inertia {
            mass: self.mass,
            com: x_ab.transform_point(&self.com),
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }

    /// The inertia of the rigid union of two bodies expressed in the same frame
    /// (parallel-axis theorem).
    pub fn combined(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia::new(0.0, Vector3::zeros(), self.inertia_com + other.inertia_com);
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |m: f64, d: Vector3<f64>| -> Matrix3<f64> {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
        };
        let inertia_com = self.inertia_com
            + other.inertia_com
            + shift(self.mass, self.com - com)
            + shift(other.mass, other.com - com);
        Inertia {
            mass,
            com,
            inertia_com,
        }
    }

    /// The rotational inertia about the frame origin: `I_c + m [c]×[c]×ᵀ`.
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let cx = skew(&self.com);
        self.inertia_com - cx * cx * self.mass
    }

    /// The 6×6 matrix (linear rows first): `[m 1, −m[c]×; m[c]×, I_c − m[c]×[c]×]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let mcx = skew(&self.com) * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-mcx));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&mcx);
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.inertia_origin());
        out
    }

    /// Kinetic energy `½ mᵀ I m` of the body moving with `m`.
    #[inline]
    pub fn kinetic_energy(&self, m: &Motion) -> f64 {
        0.5 * m.dot(&self.act(m))
    }
}

/// A spatial inertia in "origin form": mass, first mass moment `h = m c` and rotational inertia
/// about the frame origin. Addition is linear in this form, which makes it the cheap
/// representation for composite inertias expressed in one common frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct OriginInertia {
    pub(crate) mass: f64,
    pub(crate) first_moment: Vector3<f64>,
    pub(crate) inertia_origin: Matrix3<f64>,
}

impl OriginInertia {
    /// The inertia `i`, given in frame `B`, in the coordinates of frame `A` (pose `X_AB`).
    #[inline]
    pub(crate) fn from_inertia(i: &Inertia, x_ab: &Se3) -> Self {
        let r = &x_ab.rotation;
        let c = x_ab.transform_point(&i.com);
        let m = i.mass;
        // I_o = R I_c Rᵀ − m [c]×[c]× with [c]×[c]× = c cᵀ − |c|² 1: only the six entries of
        // the symmetric result are computed (the sandwich as (R I_c) Rᵀ, upper triangle).
        let ri = r * i.inertia_com;
        let cc = c.norm_squared();
        let mut io = Matrix3::zeros();
        for a in 0..3 {
            for b in a..3 {
                let rot = ri[(a, 0)] * r[(b, 0)] + ri[(a, 1)] * r[(b, 1)] + ri[(a, 2)] * r[(b, 2)];
                let shift = if a == b {
                    cc - c[a] * c[b]
                } else {
                    -c[a] * c[b]
                };
                let v = rot + m * shift;
                io[(a, b)] = v;
                io[(b, a)] = v;
            }
        }
        OriginInertia {
            mass: m,
            first_moment: c * m,
            inertia_origin: io,
        }
    }

    /// Adds another inertia expressed in the same frame.
    #[inline]
    pub(crate) fn add(&mut self, o: &OriginInertia) {
        self.mass += o.mass;
        self.first_moment += o.first_moment;
        self.inertia_origin += o.inertia_origin;
    }

    /// The same inertia, given in the coordinates of a frame `B`, in those of a frame `A`, with
    /// `X_AB` the pose of `B` in `A`: `X*_AB I X_BA` (Featherstone 2008, eq. 2.66), the
    /// composite-inertia update of the local-frame CRBA (table 6.2).
    ///
    /// # Math
    ///
    /// With `u = R h` (the first moment rotated into `A`'s orientation) and `t = p_AB`, a point
    /// `r` of the body maps to `R r + t`, so that `m' = m`, `h' = u + m t` and
    /// `I_o' = R I_o Rᵀ − [t]×[u]× − [u]×[t]× − m [t]×[t]×
    ///       = R I_o Rᵀ + (2 t·u + m |t|²) 1 − w tᵀ − t wᵀ` with `w = u + ½ m t`.
    /// Only the six entries of the symmetric result are computed.
    // `inline(always)`: returned by value into the CRBA's registers, not through memory
    // (measured: the call alone cost a quarter of the CRBA in the bench binary).
    #[inline(always)]
    pub(crate) fn transformed(&self, x_ab: &Se3) -> OriginInertia {
        let (r, t) = (&x_ab.rotation, &x_ab.translation);
        let m = self.mass;
        let u = r * self.first_moment;
        let ri = r * self.inertia_origin;
        let d = 2.0 * t.dot(&u) + m * t.norm_squared();
        let w = u + t * (0.5 * m);
        let e = |a: usize, b: usize| {
            let rot = ri[(a, 0)] * r[(b, 0)] + ri[(a, 1)] * r[(b, 1)] + ri[(a, 2)] * r[(b, 2)];
            rot - (w[a] * t[b] + t[a] * w[b])
        };
        let (xy, xz, yz) = (e(0, 1), e(0, 2), e(1, 2));
        OriginInertia {
            mass: m,
            first_moment: u + t * m,
            inertia_origin: Matrix3::new(
                e(0, 0) + d,
                xy,
                xz,
                xy,
                e(1, 1) + d,
                yz,
                xz,
                yz,
                e(2, 2) + d,
            ),
        }
    }

    /// The momentum `(m v − h × ω, I_o ω + h × v)`.
    /// (Used by the tests' reference world-frame CRBA; the algorithms use the joint-subspace
    /// special cases.)
    #[cfg(test)]
    pub(crate) fn act(&self, m: &Motion) -> Force {
        Force::new(
            m.linear * self.mass - self.first_moment.cross(&m.angular),
            self.inertia_origin * m.angular + self.first_moment.cross(&m.linear),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> Inertia {
        Inertia::new(
            2.5,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.04, 0.003, -0.002, 0.003, 0.02),
        )
    }

    #[test]
    fn matrix_matches_action_and_transform_is_covariant() {
        let i = body();
        let m = Motion::new(Vector3::new(0.4, -0.2, 1.0), Vector3::new(0.3, 0.8, -0.5));
        assert!((i.to_matrix() * m.to_vector() - i.act(&m).to_vector()).norm() < 1e-14);
        let x = Se3::from_xyz_rpy([0.3, 0.1, -0.4], [0.2, 0.5, -1.0]);
        let lhs = i.transformed(&x).act(&x.act_motion(&m));
        let rhs = x.act_force(&i.act(&m));
        assert!((lhs.to_vector() - rhs.to_vector()).norm() < 1e-13);
    }

    #[test]
    fn origin_form_matches() {
        let i = body();
        let x = Se3::from_xyz_rpy([0.3, 0.1, -0.4], [0.2, 0.5, -1.0]);
        let o = OriginInertia::from_inertia(&i, &x);
        let m = Motion::new(Vector3::new(0.4, -0.2, 1.0), Vector3::new(0.3, 0.8, -0.5));
        let want = i.transformed(&x).act(&m);
        assert!((o.act(&m).to_vector() - want.to_vector()).norm() < 1e-13);
    }

    #[test]
    fn transformed_matches_inertia_transform() {
        let (i, j) = (
            body(),
            body().transformed(&Se3::from_xyz_rpy([0.0; 3], [0.3, 0.0, 1.2])),
        );
        let x = Se3::from_xyz_rpy([0.3, 0.1, -0.4], [0.2, 0.5, -1.0]);
        let mut got = OriginInertia::from_inertia(&j, &Se3::identity());
        got.add(&OriginInertia::from_inertia(&i, &Se3::identity()).transformed(&x));
        let want = j.to_matrix() + i.transformed(&x).to_matrix();
        for k in 0..6 {
            let e_k = Motion::from_vector(&nalgebra::Vector6::ith(k, 1.0));
            let err = (got.act(&e_k).to_vector() - want.column(k)).norm();
            assert!(err < 1e-13, "column {k}: {err:e}");
        }
        assert_eq!(got.inertia_origin, got.inertia_origin.transpose());
    }

    #[test]
    fn combined_matches_matrix_sum() {
        let a = body();
        let b = body().transformed(&Se3::from_xyz_rpy([0.5, 0.0, 0.1], [1.0, 0.0, 0.3]));
        let sum = a.combined(&b).to_matrix();
        assert!((sum - a.to_matrix() - b.to_matrix()).norm() < 1e-13);
    }
}
