//! A bond: the lossless two-port that joins two junctions.

use core::marker::PhantomData;

use nalgebra::DimName;

use crate::block::Block;
use crate::port::{Causality, PortDef, PortSpace, PortSpec};

/// A bond between two Dirac structures (e.g. a 1-junction and a 0-junction), so that a
/// diagram can have junctions connected to junctions, as in a bond graph.
///
/// # Math
/// No state. Port `a` receives a flow `f` and port `b` an effort `e`; it returns `y_a = −e`
/// at `a` and `y_b = f` at `b`: the same power-conjugate pair seen from both sides, with the
/// power `u_aᵀy_a + u_bᵀy_b = −fᵀe + eᵀf = 0` passing through unchanged. Its outputs depend
/// on its inputs (direct feedthrough), but only on what the two junctions compute from their
/// other members, so a bond creates no algebraic loop unless the junctions around it do.
///
/// # Ports
/// `a` (#0): flow-in — a non-determining member of a 1-junction (it receives the common
/// flow). `b` (#1): effort-in — a non-determining member of a 0-junction (it receives the
/// common effort).
///
/// # Example
/// Two masses joined by a spring: the spring stretches at `v₁ − v₂`.
/// ```
/// use phorce_core::diagram::DiagramBuilder;
/// use phorce_core::dirac::Sign;
/// use phorce_core::primitives::{Bond, Mass, Spring};
/// let mut b = DiagramBuilder::new();
/// let (m1, m2) = (b.add("m1", Mass::scalar(1.0)), b.add("m2", Mass::scalar(2.0)));
/// let wall = b.add("wall", Spring::scalar(10.0));
/// let k = b.add("coupling", Spring::scalar(5.0));
/// let bond = b.add("bond", Bond::scalar());
/// b.one_junction("v1", &[m1.port(Mass::PORT), wall.port(Spring::PORT), bond.port(Bond::A)]);
/// b.zero_junction_signed("f", &[
///     (Sign::Minus, k.port(Spring::PORT)),
///     (Sign::Plus, bond.port(Bond::B)),
///     (Sign::Minus, m2.port(Mass::PORT)),
/// ]);
/// assert!(b.build().is_ok());
/// ```
#[derive(Clone, Debug)]
pub struct Bond<S: PortSpace> {
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace> Bond<S> {
    /// The flow-in side, for a 1-junction.
    pub const A: PortDef<Bond<S>, S> = PortDef::new(0);
    /// The effort-in side, for a 0-junction.
    pub const B: PortDef<Bond<S>, S> = PortDef::new(1);

    /// A bond of `n` components.
    pub fn with_dim(n: usize) -> Self {
        Self {
            ports: vec![
                PortSpec::of::<S>("a", n, Causality::FlowIn),
                PortSpec::of::<S>("b", n, Causality::EffortIn),
            ],
            _space: PhantomData,
        }
    }
}

impl<S: PortSpace> Bond<S>
where
    S::Dim: DimName,
{
    /// A bond in the fixed-size space `S`.
    pub fn new() -> Self {
        Self::with_dim(S::Dim::DIM)
    }
}

impl<S: PortSpace> Default for Bond<S>
where
    S::Dim: DimName,
{
    fn default() -> Self {
        Self::new()
    }
}

impl Bond<crate::port::Scalar> {
    /// A bond on a line.
    pub fn scalar() -> Self {
        Self::new()
    }
}

impl<S: PortSpace> Block for Bond<S> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        0
    }
    fn has_feedthrough(&self) -> bool {
        true
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        let n = self.ports[0].dim;
        for i in 0..n {
            y[i] = -u[n + i];
            y[n + i] = u[i];
        }
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64], _s: &mut [f64]) {}
    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _scratch: &mut [f64]) -> f64 {
        0.0
    }
}
