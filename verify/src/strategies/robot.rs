//! Joint states within the limits of a robot model.

use nalgebra::{DVector, Dim};
use phorce_dynamics::RobotModel;
use proptest::collection::vec as pvec;
use proptest::prelude::*;

use crate::error::{VerifyError, check_len};

/// Position and velocity limits of a robot, one entry per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limits \[rad or m\].
    pub lower: Vec<f64>,
    /// Upper position limits \[rad or m\].
    pub upper: Vec<f64>,
    /// Velocity bounds `|q̇ᵢ| ≤ velocityᵢ` \[rad/s or m/s\].
    pub velocity: Vec<f64>,
}

impl JointLimits {
    /// The position limits of `model` (URDF `<limit lower upper>`), with joints without limits
    /// (±∞, continuous joints) confined to `[−unlimited, unlimited]`, and the same velocity
    /// bound for every joint (the model stores no velocity limits).
    ///
    /// # Errors
    /// [`VerifyError::InvalidParameter`] unless `unlimited` and `velocity` are finite and
    /// positive.
    pub fn from_model<D: Dim>(
        model: &RobotModel<D>,
        unlimited: f64,
        velocity: f64,
    ) -> Result<Self, VerifyError> {
        super::check_range("unlimited joint range", unlimited, unlimited, false)?;
        super::check_range("velocity bound", velocity, velocity, false)?;
        let mut lower = Vec::with_capacity(model.nv());
        let mut upper = Vec::with_capacity(model.nv());
        let mut bodies: Vec<_> = model.bodies().iter().map(|b| &b.joint).collect();
        bodies.sort_by_key(|j| j.idx_q);
        for j in bodies {
            lower.push(if j.lower.is_finite() {
                j.lower
            } else {
                -unlimited
            });
            upper.push(if j.upper.is_finite() {
                j.upper
            } else {
                unlimited
            });
        }
        Ok(Self {
            velocity: vec![velocity; lower.len()],
            lower,
            upper,
        })
    }

    /// Explicit limits.
    ///
    /// # Errors
    /// [`VerifyError::WrongSize`] when the lengths differ, [`VerifyError::InvalidParameter`]
    /// unless every `lowerᵢ ≤ upperᵢ` is finite and every velocity bound finite and `≥ 0`.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>, velocity: Vec<f64>) -> Result<Self, VerifyError> {
        check_len("upper limits", lower.len(), upper.len())?;
        check_len("velocity limits", lower.len(), velocity.len())?;
        for i in 0..lower.len() {
            if !(lower[i].is_finite() && upper[i].is_finite() && lower[i] <= upper[i]) {
                return Err(VerifyError::InvalidParameter {
                    name: format!("joint {i} position limits"),
                    requirement: format!("need finite lower <= upper (upper = {})", upper[i]),
                    value: lower[i],
                });
            }
            super::check_range(&format!("joint {i} velocity bound"), 0.0, velocity[i], true)?;
        }
        Ok(Self {
            lower,
            upper,
            velocity,
        })
    }

    /// The number of joints.
    pub fn len(&self) -> usize {
        self.lower.len()
    }

    /// True for a robot without joints.
    pub fn is_empty(&self) -> bool {
        self.lower.is_empty()
    }

    /// True when `q` and `v` are within the limits.
    pub fn contains(&self, q: &[f64], v: &[f64]) -> bool {
        q.len() == self.len()
            && v.len() == self.len()
            && (0..self.len()).all(|i| {
                q[i] >= self.lower[i] && q[i] <= self.upper[i] && v[i].abs() <= self.velocity[i]
            })
    }
}

/// A joint configuration and velocity.
#[derive(Clone, Debug, PartialEq)]
pub struct JointState {
    /// Positions `q`.
    pub q: DVector<f64>,
    /// Velocities `q̇`.
    pub v: DVector<f64>,
}

impl JointState {
    /// `(q, q̇)` stacked into one vector, positions first.
    pub fn stacked(&self) -> Vec<f64> {
        self.q.iter().chain(self.v.iter()).copied().collect()
    }
}

/// Joint states uniform within `limits`, positions shrinking towards the middle of each range
/// and velocities towards zero.
pub fn joint_state(limits: &JointLimits) -> impl Strategy<Value = JointState> + Clone {
    let l = limits.clone();
    let n = l.len();
    (pvec(-1.0..=1.0f64, n), pvec(-1.0..=1.0f64, n)).prop_map(move |(a, b)| {
        let q = DVector::from_fn(n, |i, _| {
            let mid = 0.5 * (l.lower[i] + l.upper[i]);
            let half = 0.5 * (l.upper[i] - l.lower[i]);
            (mid + a[i] * half).clamp(l.lower[i], l.upper[i])
        });
        let v = DVector::from_fn(n, |i, _| b[i] * l.velocity[i]);
        JointState { q, v }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::test_runner::{Config, RngSeed, TestRunner};

    #[test]
    fn states_stay_within_limits() {
        let lim = JointLimits::new(vec![-1.0, 0.0], vec![2.0, 0.5], vec![3.0, 0.1]).unwrap();
        let mut r = TestRunner::new(Config {
            rng_seed: RngSeed::Fixed(3),
            failure_persistence: None,
            ..Config::default()
        });
        r.run(&joint_state(&lim), |s| {
            prop_assert!(lim.contains(s.q.as_slice(), s.v.as_slice()));
            Ok(())
        })
        .unwrap();
        assert!(JointLimits::new(vec![1.0], vec![0.0], vec![1.0]).is_err());
        assert!(JointLimits::new(vec![1.0], vec![2.0], vec![]).is_err());
    }
}
