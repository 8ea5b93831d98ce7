//! Several environments acting together.

use super::{Contact, Environment};
use nalgebra::{Isometry3, Vector3, Vector6};

/// Several environments acting on the same contact frame at once (a table and a wall, a
/// floor with friction and a hand-guiding spring): wrenches, storages and dissipations add,
/// so the power balance of the sum is the sum of the balances.
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Vector3, Vector6};
/// use phorce_dynamics::environment::{Environment, EnvironmentSum, Wall};
///
/// let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 0.0).unwrap();
/// let wall = Wall::try_new(Vector3::new(1.0, 0.0, 0.0), -Vector3::x(), 1e4, 0.0).unwrap();
/// let corner = EnvironmentSum::new().with(floor).with(wall);
/// let c = corner.contact(&Isometry3::translation(1.001, 0.0, -0.001), &Vector6::zeros());
/// assert!((c.force() - Vector3::new(-10.0, 0.0, 10.0)).norm() < 1e-9);
/// ```
#[derive(Debug, Default)]
pub struct EnvironmentSum {
    /// The environments, in the order they were added.
    pub parts: Vec<Box<dyn Environment>>,
}

impl EnvironmentSum {
    /// No environment (acts like [`super::FreeSpace`]).
    pub fn new() -> Self {
        Self { parts: Vec::new() }
    }

    /// The sum of `parts`.
    pub fn from_parts(parts: Vec<Box<dyn Environment>>) -> Self {
        Self { parts }
    }

    /// Adds an environment (builder style).
    pub fn with(mut self, env: impl Environment + 'static) -> Self {
        self.parts.push(Box::new(env));
        self
    }

    /// Adds an environment.
    pub fn push(&mut self, env: Box<dyn Environment>) {
        self.parts.push(env);
    }
}

impl Environment for EnvironmentSum {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        let mut total = Contact::NONE;
        for part in &self.parts {
            let c = part.contact(pose, twist);
            total.wrench += c.wrench;
            total.storage += c.storage;
            total.dissipation += c.dissipation;
            total.in_contact |= c.in_contact;
        }
        total
    }

    /// The normal of the only part in contact that has one; `None` when several have.
    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        let mut found = None;
        for part in &self.parts {
            if let Some(n) = part.surface_normal(pose) {
                if found.is_some() {
                    return None;
                }
                found = Some(n);
            }
        }
        found
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{arb_motion, check_balance};
    use super::super::{SpringDamper, TangentialFriction, Wall};
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, rng_seed: proptest::test_runner::RngSeed::Fixed(0x5e), ..ProptestConfig::default() })]

        #[test]
        fn balance_of_the_sum((pose, twist) in arb_motion(Vector3::zeros(), 0.01)) {
            let floor = Wall::try_new(Vector3::zeros(), Vector3::z(), 1e4, 20.0).unwrap();
            let env = EnvironmentSum::new()
                .with(TangentialFriction::try_new(floor, 0.5, 1e-3, 1.0).unwrap())
                .with(Wall::try_new(Vector3::new(0.005, 0.0, 0.0), -Vector3::x(), 3e3, 5.0).unwrap())
                .with(SpringDamper::isotropic(Isometry3::identity(), 100.0, 5.0, 3.0, 0.2).unwrap());
            let c = env.contact(&pose, &twist);
            let parts: f64 = env.parts.iter().map(|p| p.contact(&pose, &twist).storage).sum();
            prop_assert!((c.storage - parts).abs() <= 1e-15 * (1.0 + parts));
            let speed = twist.norm() + 0.05;
            check_balance(&env, &pose, &twist, (1e4 + 3e3 + 100.0 + 40.0) * speed * speed)?;
        }
    }
}
