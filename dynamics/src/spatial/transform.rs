//! Rigid transforms in SE(3), stored as a rotation matrix and a translation.

use super::{Force, Motion};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::ops::Mul;

/// The skew-symmetric matrix `[a]×` with `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The pose `X_AB` of a frame `B` in a frame `A`: `p_A = R p_B + t`.
///
/// `rotation` is `R_AB` (columns: the axes of `B` in `A`), `translation` is `p_AB` (origin of
/// `B` in `A`). [`Se3::act_motion`] and [`Se3::act_force`] change the coordinates of a spatial
/// vector from `B` to `A` (Featherstone 2008, eq. 2.24 with linear part first); the `_inv`
/// variants go from `A` to `B`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    /// Rotation `R_AB`.
    pub rotation: Matrix3<f64>,
    /// Translation `p_AB` in m.
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A transform from a rotation matrix and a translation.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// The URDF `<origin xyz rpy>` transform: `R = Rz(yaw) Ry(pitch) Rx(roll)` (fixed-axis
    /// roll, pitch, yaw as in the URDF specification), translation `xyz`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        let rotation = Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        );
        Self::new(rotation, Vector3::new(xyz[0], xyz[1], xyz[2]))
    }

    /// The rotation by `angle` (rad) about the unit vector `axis` (Rodrigues' formula).
    #[inline]
    pub fn rotation_about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
        let (s, c) = angle.sin_cos();
        // R = c 1 + s [a]× + (1 − c) a aᵀ
        let (x, y, z) = (axis.x, axis.y, axis.z);
        let t = 1.0 - c;
        Matrix3::new(
            c + t * x * x,
            t * x * y - s * z,
            t * x * z + s * y,
            t * x * y + s * z,
            c + t * y * y,
            t * y * z - s * x,
            t * x * z - s * y,
            t * y * z + s * x,
            c + t * z * z,
        )
    }

    /// The inverse transform `X_BA`.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3::new(rt, -(rt * self.translation))
    }

    /// Maps a point from `B` to `A` coordinates: `R p + t`.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Motion vector from `B` to `A` coordinates: `ω_A = R ω_B`, `v_A = R v_B + t × ω_A`.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        Motion::new(
            self.rotation * m.linear + self.translation.cross(&angular),
            angular,
        )
    }

    /// Motion vector from `A` to `B` coordinates (inverse of [`Se3::act_motion`]).
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion::new(
            rt * (m.linear - self.translation.cross(&m.angular)),
            rt * m.angular,
        )
    }

    /// Force vector from `B` to `A` coordinates: `f_A = R f_B`, `n_A = R n_B + t × f_A`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force::new(
            linear,
            self.rotation * f.angular + self.translation.cross(&linear),
        )
    }

    /// Force vector from `A` to `B` coordinates (inverse of [`Se3::act_force`]).
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        let rt = self.rotation.transpose();
        Force::new(
            rt * f.linear,
            rt * (f.angular - self.translation.cross(&f.linear)),
        )
    }

    /// The 6×6 matrix of [`Se3::act_motion`] (linear rows first): `[R, [t]×R; 0, R]`.
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let r = &self.rotation;
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
        x.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(skew(&self.translation) * r));
        x
    }

    /// The 6×6 matrix of [`Se3::act_force`] (linear rows first): `[R, 0; [t]×R, R]`.
    pub fn force_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let r = &self.rotation;
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(skew(&self.translation) * r));
        x
    }
}

impl Mul for Se3 {
    type Output = Se3;
    /// Composition `X_AB * X_BC = X_AC`.
    #[inline]
    fn mul(self, o: Se3) -> Se3 {
        Se3::new(
            self.rotation * o.rotation,
            self.rotation * o.translation + self.translation,
        )
    }
}

impl Mul<&Se3> for &Se3 {
    type Output = Se3;
    /// Composition `X_AB * X_BC = X_AC`.
    #[inline]
    fn mul(self, o: &Se3) -> Se3 {
        Se3::new(
            self.rotation * o.rotation,
            self.rotation * o.translation + self.translation,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Se3 {
        Se3::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -1.1, 2.5])
    }

    #[test]
    fn rpy_is_orthonormal_and_matches_rotations() {
        let x = sample();
        assert!((x.rotation * x.rotation.transpose() - Matrix3::identity()).norm() < 1e-14);
        let rz = Se3::rotation_about(&Vector3::z(), 2.5);
        let ry = Se3::rotation_about(&Vector3::y(), -1.1);
        let rx = Se3::rotation_about(&Vector3::x(), 0.4);
        assert!((x.rotation - rz * ry * rx).norm() < 1e-14);
    }

    #[test]
    fn matrices_match_actions_and_inverse() {
        let x = sample();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.1, 0.7));
        let f = Force::new(Vector3::new(0.3, -1.0, 0.2), Vector3::new(2.0, 0.4, -0.9));
        assert!((x.motion_matrix() * m.to_vector() - x.act_motion(&m).to_vector()).norm() < 1e-14);
        assert!((x.force_matrix() * f.to_vector() - x.act_force(&f).to_vector()).norm() < 1e-14);
        assert!((x.act_inv_motion(&x.act_motion(&m)).to_vector() - m.to_vector()).norm() < 1e-14);
        assert!((x.act_inv_force(&x.act_force(&f)).to_vector() - f.to_vector()).norm() < 1e-14);
        let xi = x.inverse();
        assert!((xi.act_motion(&m).to_vector() - x.act_inv_motion(&m).to_vector()).norm() < 1e-14);
        // power is frame invariant
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-13);
    }
}
