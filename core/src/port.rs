//! Ports: power-conjugate pairs of an effort and a flow, in typed port spaces.
//!
//! # Math
//! A port is a pair `(e, f)` of an effort `e` and a flow `f` in dual spaces; the power that
//! enters a block through the port is `P = eᵀf` \[W\]. Efforts and flows are distinct types
//! ([`Effort`], [`Flow`]): they cannot be added to each other, only paired by [`power`].
//!
//! The space a port lives in is a type parameter ([`Joint`], [`Cartesian`], [`Scalar`]), so
//! pairing or wiring ports of different spaces does not compile. Crossing spaces needs an
//! explicit power-preserving element (a transformer such as `J(q)ᵀ`, or a gyrator).
//!
//! ```compile_fail
//! use phorce_core::port::{power, Cartesian, Effort, Flow, Scalar};
//! // A wrench cannot be paired with a tank flow: the spaces differ.
//! let p = power(&Effort::<Cartesian>::zeros(), &Flow::<Scalar>::zeros());
//! ```
//!
//! ```compile_fail
//! use phorce_core::port::{Cartesian, Effort, Flow};
//! // A wrench cannot be added to a twist: efforts and flows are distinct types.
//! let s = Effort::<Cartesian>::zeros() + Flow::<Cartesian>::zeros();
//! ```
//!
//! ```
//! use nalgebra::Vector6;
//! use phorce_core::port::{power, Cartesian, Effort, Flow};
//! let wrench = Effort::<Cartesian>::new(Vector6::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0));
//! let twist = Flow::<Cartesian>::new(Vector6::new(0.0, 0.0, -0.1, 0.0, 0.0, 0.0));
//! assert_eq!(power(&wrench, &twist), 0.5);
//! ```

use core::fmt;
use core::marker::PhantomData;
use core::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimName, Dyn, OVector, U1, U6};

/// The kind of a port space, known at run time (for diagrams and error messages).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SpaceKind {
    /// Joint space: torque (effort) and joint velocity (flow).
    Joint,
    /// Cartesian space: wrench (force, moment) and twist (linear, angular velocity), both in
    /// the base frame, linear part first.
    Cartesian,
    /// A scalar port, e.g. the energy tank's (eq. (12)).
    Scalar,
}

impl fmt::Display for SpaceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SpaceKind::Joint => "joint",
            SpaceKind::Cartesian => "cartesian",
            SpaceKind::Scalar => "scalar",
        })
    }
}

/// A port space: a type that fixes the dimension and meaning of a port's effort and flow.
pub trait PortSpace: Copy + fmt::Debug + Send + Sync + 'static {
    /// The nalgebra dimension of efforts and flows in this space.
    type Dim: Dim;
    /// The run-time kind of this space.
    const KIND: SpaceKind;
}

/// Joint space of dimension `D` (`Const<7>` for a 7-DOF arm, `Dyn` for a URDF robot whose size
/// is known at run time): effort = joint torque [N·m or N], flow = joint velocity [rad/s or m/s].
pub struct Joint<D: Dim = Dyn>(PhantomData<D>);

impl<D: Dim> Clone for Joint<D> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<D: Dim> Copy for Joint<D> {}
impl<D: Dim> fmt::Debug for Joint<D> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Joint")
    }
}

impl<D: Dim + Send + Sync + 'static> PortSpace for Joint<D> {
    type Dim = D;
    const KIND: SpaceKind = SpaceKind::Joint;
}

/// Cartesian space: effort = wrench `(f, m)` [N, N·m], flow = twist `(v, ω)` [m/s, rad/s],
/// both expressed in the base frame, linear part first.
#[derive(Clone, Copy, Debug)]
pub struct Cartesian;

impl PortSpace for Cartesian {
    type Dim = U6;
    const KIND: SpaceKind = SpaceKind::Cartesian;
}

/// A scalar port (one effort, one flow), e.g. the energy tank of eq. (12).
#[derive(Clone, Copy, Debug)]
pub struct Scalar;

impl PortSpace for Scalar {
    type Dim = U1;
    const KIND: SpaceKind = SpaceKind::Scalar;
}

macro_rules! port_variable {
    ($(#[$doc:meta])* $name:ident, $what:literal) => {
        $(#[$doc])*
        pub struct $name<S: PortSpace>(OVector<f64, S::Dim>)
        where
            DefaultAllocator: Allocator<S::Dim>;

        impl<S: PortSpace> $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            #[doc = concat!("Wraps a vector as ", $what, ".")]
            pub fn new(v: OVector<f64, S::Dim>) -> Self {
                Self(v)
            }

            #[doc = concat!("The zero ", $what, " of a space whose dimension is `dim` (for `Dyn` spaces).")]
            pub fn zeros_generic(dim: S::Dim) -> Self {
                Self(OVector::<f64, S::Dim>::zeros_generic(dim, U1))
            }

            /// The underlying vector.
            pub fn as_vector(&self) -> &OVector<f64, S::Dim> {
                &self.0
            }

            /// The underlying vector, mutably.
            pub fn as_vector_mut(&mut self) -> &mut OVector<f64, S::Dim> {
                &mut self.0
            }

            /// Unwraps the underlying vector.
            pub fn into_vector(self) -> OVector<f64, S::Dim> {
                self.0
            }

            /// The number of components.
            pub fn len(&self) -> usize {
                self.0.len()
            }

            /// True when the value has no components (a `Dyn` space of dimension 0).
            pub fn is_empty(&self) -> bool {
                self.0.is_empty()
            }

            /// True when every component is finite.
            pub fn is_finite(&self) -> bool {
                self.0.iter().all(|v| v.is_finite())
            }
        }

        impl<S: PortSpace> $name<S>
        where
            S::Dim: DimName,
            DefaultAllocator: Allocator<S::Dim>,
        {
            #[doc = concat!("The zero ", $what, " of a fixed-size space.")]
            pub fn zeros() -> Self {
                Self(OVector::<f64, S::Dim>::zeros())
            }
        }

        impl $name<Scalar> {
            #[doc = concat!("A scalar ", $what, ".")]
            pub fn scalar(v: f64) -> Self {
                Self(nalgebra::Vector1::new(v))
            }

            #[doc = concat!("The value of a scalar ", $what, ".")]
            pub fn value(&self) -> f64 {
                self.0[0]
            }
        }

        impl<S: PortSpace> Clone for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            fn clone(&self) -> Self {
                Self(self.0.clone())
            }
        }

        impl<S: PortSpace> fmt::Debug for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}<{}>{:?}", stringify!($name), S::KIND, self.0.as_slice())
            }
        }

        impl<S: PortSpace> PartialEq for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            fn eq(&self, other: &Self) -> bool {
                self.0 == other.0
            }
        }

        impl<S: PortSpace> Add for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            type Output = Self;
            fn add(self, rhs: Self) -> Self {
                Self(self.0 + rhs.0)
            }
        }

        impl<S: PortSpace> AddAssign for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            fn add_assign(&mut self, rhs: Self) {
                self.0 += rhs.0;
            }
        }

        impl<S: PortSpace> Sub for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            type Output = Self;
            fn sub(self, rhs: Self) -> Self {
                Self(self.0 - rhs.0)
            }
        }

        impl<S: PortSpace> SubAssign for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            fn sub_assign(&mut self, rhs: Self) {
                self.0 -= rhs.0;
            }
        }

        impl<S: PortSpace> Neg for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            type Output = Self;
            fn neg(self) -> Self {
                Self(-self.0)
            }
        }

        impl<S: PortSpace> Mul<f64> for $name<S>
        where
            DefaultAllocator: Allocator<S::Dim>,
        {
            type Output = Self;
            fn mul(self, rhs: f64) -> Self {
                Self(self.0 * rhs)
            }
        }
    };
}

port_variable!(
    /// An effort (force, torque, wrench, tank effort) in the port space `S`.
    ///
    /// # Units
    /// N, N·m, or the tank's √J, by space.
    Effort,
    "effort"
);

port_variable!(
    /// A flow (velocity, angular velocity, twist, tank flow) in the port space `S`.
    ///
    /// # Units
    /// m/s, rad/s, or the tank's √J, by space.
    Flow,
    "flow"
);

/// The power `eᵀf` \[W\] that enters a block through a port with effort `e` and flow `f`.
///
/// # Panics
/// For `Dyn` spaces, when the lengths differ (a programmer error; use [`try_power`] for data
/// of unchecked size).
pub fn power<S: PortSpace>(e: &Effort<S>, f: &Flow<S>) -> f64
where
    DefaultAllocator: Allocator<S::Dim>,
{
    assert_eq!(
        e.len(),
        f.len(),
        "power: effort has {} components, flow has {}",
        e.len(),
        f.len()
    );
    e.as_vector().dot(f.as_vector())
}

/// The power `eᵀf` \[W\], or an error when the lengths of `Dyn` ports differ.
///
/// # Errors
/// [`crate::CoreError::PortSizeMismatch`] when `e` and `f` have different lengths.
pub fn try_power<S: PortSpace>(e: &Effort<S>, f: &Flow<S>) -> Result<f64, crate::CoreError>
where
    DefaultAllocator: Allocator<S::Dim>,
{
    if e.len() != f.len() {
        return Err(crate::CoreError::PortSizeMismatch {
            what: "power(effort, flow)".into(),
            expected: e.len(),
            found: f.len(),
        });
    }
    Ok(e.as_vector().dot(f.as_vector()))
}

/// Which of a port's two variables a block receives as its input.
///
/// A block's output at the port is the conjugate variable, so that `yᵀu` is the power
/// entering the block through the port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// The block receives an effort and returns a flow (an admittance: a mass, a robot's
    /// torque input, the tank's input `u_t` of eq. (12)).
    EffortIn,
    /// The block receives a flow and returns an effort (an impedance: a spring, a damper, an
    /// impedance controller, an environment).
    FlowIn,
}

impl Causality {
    /// The opposite causality.
    pub fn flipped(self) -> Causality {
        match self {
            Causality::EffortIn => Causality::FlowIn,
            Causality::FlowIn => Causality::EffortIn,
        }
    }
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Causality::EffortIn => "effort in, flow out",
            Causality::FlowIn => "flow in, effort out",
        })
    }
}

/// The run-time description of one port of a block.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PortSpec {
    /// The port's name, unique within its block.
    pub name: String,
    /// The port's space.
    pub space: SpaceKind,
    /// The number of components of its effort (and of its flow).
    pub dim: usize,
    /// Which variable the block receives.
    pub causality: Causality,
}

impl PortSpec {
    /// A port description.
    pub fn new(
        name: impl Into<String>,
        space: SpaceKind,
        dim: usize,
        causality: Causality,
    ) -> Self {
        Self {
            name: name.into(),
            space,
            dim,
            causality,
        }
    }

    /// A port of the typed space `S` with `dim` components.
    pub fn of<S: PortSpace>(name: impl Into<String>, dim: usize, causality: Causality) -> Self {
        Self::new(name, S::KIND, dim, causality)
    }
}

/// A typed reference to port number `index` of blocks of type `B`, in space `S`.
///
/// Blocks publish their ports as associated constants (e.g. `Mass::PORT`), so that a
/// diagram can only wire ports of the same space.
pub struct PortDef<B, S> {
    index: usize,
    _marker: PhantomData<fn() -> (B, S)>,
}

impl<B, S> PortDef<B, S> {
    /// Port number `index` of the block type `B`.
    pub const fn new(index: usize) -> Self {
        Self {
            index,
            _marker: PhantomData,
        }
    }

    /// The port's index among the block's ports.
    pub const fn index(&self) -> usize {
        self.index
    }
}

impl<B, S> Clone for PortDef<B, S> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<B, S> Copy for PortDef<B, S> {}
impl<B, S> fmt::Debug for PortDef<B, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PortDef({})", self.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Const, DVector, SVector, Vector6};

    #[test]
    fn power_is_the_dot_product() {
        let e = Effort::<Joint<Const<3>>>::new(SVector::<f64, 3>::new(1.0, 2.0, 3.0));
        let f = Flow::<Joint<Const<3>>>::new(SVector::<f64, 3>::new(-1.0, 0.5, 2.0));
        assert_eq!(power(&e, &f), 6.0);
    }

    #[test]
    fn dyn_sizes_are_checked() {
        let e = Effort::<Joint<Dyn>>::new(DVector::from_vec(vec![1.0, 2.0]));
        let f = Flow::<Joint<Dyn>>::new(DVector::from_vec(vec![1.0, 2.0, 3.0]));
        let err = try_power(&e, &f).unwrap_err();
        assert_eq!(
            err.to_string(),
            "wrong size for power(effort, flow): expected 2, got 3"
        );
    }

    #[test]
    fn efforts_add_within_their_type() {
        let a = Effort::<Cartesian>::new(Vector6::repeat(1.0));
        let b = Effort::<Cartesian>::new(Vector6::repeat(2.0));
        assert_eq!((a + b).as_vector(), &Vector6::repeat(3.0));
        assert_eq!(Flow::<Scalar>::scalar(2.5).value(), 2.5);
        assert!(!Effort::<Scalar>::scalar(f64::NAN).is_finite());
    }
}
