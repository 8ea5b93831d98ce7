//! Negative feedback: the interconnection of Fig. 3 of the paper.

use nalgebra::DefaultAllocator;
use nalgebra::allocator::Allocator;

use crate::port::{Effort, Flow, PortSpace};

/// Negative feedback between an effort-in port `a` and a flow-in port `b` of the same space.
///
/// # Math
/// `u_a = −y_b` (the effort `a` receives is minus the effort `b` returns) and `u_b = y_a` (`b`
/// receives the flow `a` returns). Power: `u_aᵀy_a + u_bᵀy_b = −y_bᵀy_a + y_aᵀy_b = 0`.
///
/// # Example
/// ```
/// use phorce_core::dirac::Feedback;
/// use phorce_core::port::{power, Effort, Flow, Scalar};
/// // A mass moving at 2 m/s against a spring pushing back with 3 N.
/// let (e_mass, f_spring) = Feedback::resolve(&Flow::<Scalar>::scalar(2.0), &Effort::scalar(3.0));
/// assert_eq!(e_mass.value(), -3.0);
/// assert_eq!(f_spring.value(), 2.0);
/// let p = power(&e_mass, &Flow::scalar(2.0)) + power(&Effort::scalar(3.0), &f_spring);
/// assert_eq!(p, 0.0);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct Feedback;

impl Feedback {
    /// Given the flow returned by `a` and the effort returned by `b`, the effort `a`
    /// receives and the flow `b` receives.
    pub fn resolve<S: PortSpace>(flow_a: &Flow<S>, effort_b: &Effort<S>) -> (Effort<S>, Flow<S>)
    where
        DefaultAllocator: Allocator<S::Dim>,
    {
        (
            Effort::new(-effort_b.as_vector()),
            Flow::new(flow_a.as_vector().clone()),
        )
    }
}
