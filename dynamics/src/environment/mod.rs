//! Passive environments with a Cartesian port: what the world does to the robot at its contact
//! frame.
//!
//! # Math
//! An environment is a static map from the contact frame's pose `X` and twist `ẋ` to a
//! [`Contact`]: the wrench `w` it exerts on the robot, its stored energy `S(X)` and its
//! dissipation rate `d(X, ẋ) ≥ 0`. The power entering the environment is `−wᵀẋ`, and every
//! environment here satisfies the power balance exactly (wherever `S` is differentiable along
//! the motion):
//!
//! ```text
//! dS/dt = −wᵀẋ − d,     d ≥ 0,     S ≥ 0,
//! ```
//!
//! so it is passive with respect to the port `(−w, ẋ)`. The storage depends on the pose only
//! (never on the twist); [`EnvironmentBlock`] relies on that.
//!
//! | type | model |
//! |---|---|
//! | [`Wall`] | one-sided spring-damper half-space (never pulls) |
//! | [`Table`] | horizontal table top with a rounded straight edge (contact lost beyond it) |
//! | [`TangentialFriction`] | smooth Coulomb + viscous friction on top of a normal contact |
//! | [`SpringDamper`] | bilateral translational + rotational (quaternion) spring-damper |
//! | [`EnvironmentSum`] | several environments acting together |
//! | [`FreeSpace`] | no contact |
//!
//! [`EnvironmentBlock`] wraps any environment as a `phorce_core` [`Block`](phorce_core::block::Block)
//! with a Cartesian flow-in port, so environments can be wired into diagrams and audited.
//!
//! # Frames
//! Everything is in the base (world) frame, linear part first: twist `(v, ω)` = linear velocity
//! of the contact frame's origin and angular velocity; wrench `(f, m)` = force and moment about
//! the contact frame's origin.
//!
//! # Units
//! SI: N, N·m, m/s, rad/s, J, W.

mod block;
mod free;
mod friction;
mod penalty;
mod spring_damper;
mod sum;
mod table;
mod validate;
mod wall;

pub use block::{ENVIRONMENT_STATE_DIM, EnvironmentBlock};
pub use free::FreeSpace;
pub use friction::TangentialFriction;
pub use spring_damper::SpringDamper;
pub use sum::EnvironmentSum;
pub use table::{Table, TableParams};
pub use wall::Wall;

use nalgebra::{Isometry3, Vector3, Vector6};

/// What an environment does to the robot at the contact frame, at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Wrench the environment exerts ON the robot, base frame, at the contact frame's origin,
    /// linear part first \[N, N·m\].
    pub wrench: Vector6<f64>,
    /// Energy stored in the environment \[J\] (e.g. ½ k δ²).
    pub storage: f64,
    /// Power the environment dissipates \[W\], ≥ 0.
    pub dissipation: f64,
    /// Whether the robot touches the environment.
    pub in_contact: bool,
}

impl Contact {
    /// No contact: zero wrench, storage and dissipation.
    pub const NONE: Contact = Contact {
        wrench: Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        storage: 0.0,
        dissipation: 0.0,
        in_contact: false,
    };

    /// The force part of the wrench \[N\].
    pub fn force(&self) -> Vector3<f64> {
        self.wrench.fixed_rows::<3>(0).into_owned()
    }

    /// The moment part of the wrench \[N·m\].
    pub fn moment(&self) -> Vector3<f64> {
        self.wrench.fixed_rows::<3>(3).into_owned()
    }

    /// The power entering the environment, `−wrenchᵀ·twist` \[W\].
    pub fn power_in(&self, twist: &Vector6<f64>) -> f64 {
        -self.wrench.dot(twist)
    }
}

/// A passive environment with a Cartesian port (the robot's contact frame).
///
/// Passivity: with the robot's twist ẋ, d/dt storage = −wrenchᵀẋ − dissipation, dissipation ≥ 0
/// (the power entering the environment is −wrenchᵀẋ).
///
/// Implementations must make `storage` a function of the pose only, and must not allocate or
/// panic in [`Environment::contact`], whatever the input (NaN or Inf included).
pub trait Environment: Send + Sync + core::fmt::Debug {
    /// The contact at the frame's pose and twist (twist: linear velocity of the frame origin and
    /// angular velocity, base frame, linear first).
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact;

    /// The outward unit normal of the surface the frame touches at `pose`, base frame, when the
    /// environment is a normal contact and the frame is in contact (`None` otherwise, the
    /// default). [`TangentialFriction`] uses it to split the velocity into its normal and
    /// tangential parts.
    fn surface_normal(&self, _pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        None
    }
}

impl<E: Environment + ?Sized> Environment for Box<E> {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        (**self).contact(pose, twist)
    }
    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        (**self).surface_normal(pose)
    }
}

impl<E: Environment + ?Sized> Environment for std::sync::Arc<E> {
    fn contact(&self, pose: &Isometry3<f64>, twist: &Vector6<f64>) -> Contact {
        (**self).contact(pose, twist)
    }
    fn surface_normal(&self, pose: &Isometry3<f64>) -> Option<Vector3<f64>> {
        (**self).surface_normal(pose)
    }
}

#[cfg(test)]
pub(crate) mod testing;
