//! Spatial (6D) algebra: motion and force vectors, spatial inertia and SE(3) transforms.
//!
//! # Math
//!
//! Spatial vectors follow Featherstone, *Rigid Body Dynamics Algorithms* (2008), ch. 2, but are
//! ordered **linear part first** (as in Pinocchio and in phorce's `Cartesian` port space):
//! a motion vector is `(v, ω)` (linear velocity of the frame origin, angular velocity), a force
//! vector is `(f, n)` (force, moment about the frame origin). The pairing `f·v + n·ω` is power.
//!
//! Cross products (Featherstone 2008, eqs. 2.31-2.32 reordered):
//! `m₁ × m₂ = (ω₁×v₂ + v₁×ω₂, ω₁×ω₂)` and `m ×* f = (ω×f, ω×n + v×f)`.
//!
//! All types are fixed-size and `Copy`; nothing here allocates.

mod force;
mod inertia;
mod motion;
mod transform;

pub use force::Force;
pub use inertia::Inertia;
pub(crate) use inertia::OriginInertia;
pub use motion::Motion;
pub use transform::{Se3, skew};
