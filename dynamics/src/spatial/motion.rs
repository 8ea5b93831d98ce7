//! Spatial motion vectors (twists, spatial accelerations, joint motion subspaces).

use super::Force;
use nalgebra::{Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A spatial motion vector `(v, ω)`: linear part first, then angular part.
///
/// # Units
///
/// m/s and rad/s for a velocity; m/s² and rad/s² for an acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part `v` (velocity of the point at the frame origin).
    pub linear: Vector3<f64>,
    /// Angular part `ω`.
    pub angular: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self {
            linear: Vector3::zeros(),
            angular: Vector3::zeros(),
        }
    }

    /// A motion from its linear and angular parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// The motion as a 6-vector, linear part first.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        let (l, a) = (&self.linear, &self.angular);
        Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z)
    }

    /// A motion from a 6-vector, linear part first.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )
    }

    /// Motion cross product `self × other` (Featherstone 2008, eq. 2.31).
    #[inline]
    pub fn cross(&self, other: &Motion) -> Motion {
        Motion {
            linear: self.angular.cross(&other.linear) + self.linear.cross(&other.angular),
            angular: self.angular.cross(&other.angular),
        }
    }

    /// Force cross product `self ×* f` (Featherstone 2008, eq. 2.32).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            linear: self.angular.cross(&f.linear),
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        }
    }

    /// The power pairing `f·v + n·ω` with a force.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }
}

impl Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion::new(self.linear + o.linear, self.angular + o.angular)
    }
}

impl AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion::new(self.linear - o.linear, self.angular - o.angular)
    }
}

impl Neg for Motion {
    type Output = Motion;
    #[inline]
    fn neg(self) -> Motion {
        Motion::new(-self.linear, -self.angular)
    }
}

impl Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion::new(self.linear * s, self.angular * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_force_is_dual_of_cross() {
        // (m × a)·f = −a·(m ×* f)
        let m = Motion::new(Vector3::new(0.1, -0.4, 2.0), Vector3::new(1.0, 0.3, -0.7));
        let a = Motion::new(Vector3::new(-1.0, 0.5, 0.2), Vector3::new(0.2, 0.9, 0.4));
        let f = Force::new(Vector3::new(0.3, 0.1, -2.0), Vector3::new(-0.5, 1.5, 0.8));
        let lhs = m.cross(&a).dot(&f);
        let rhs = -a.dot(&m.cross_force(&f));
        assert!((lhs - rhs).abs() < 1e-12);
    }
}
