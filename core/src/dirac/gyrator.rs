//! The (modulated) gyrator: `e_a = Ω f_b`, `e_b = −Ωᵀ f_a` — the tank coupling of eq. (18).

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, OMatrix};

use crate::port::{Effort, Flow, PortSpace};

/// A modulated gyrator between port `a` (space `A`) and port `b` (space `B`).
///
/// # Math
/// `e_a = Ω(x) f_b` and `e_b = −Ω(x)ᵀ f_a`, so `e_aᵀf_a + e_bᵀf_b = f_bᵀΩᵀf_a − f_aᵀΩ f_b = 0`.
/// This is the power-preserving Dirac structure (18) of Schindlbeck & Haddadin (ICRA 2015)
/// between the force/impedance controller (`a`: input `u_fi = ω x_t`, output `y_fi = ẋ`) and
/// the energy tank (`b`: input `u_t = −ωᵀẋ`, output `y_t = x_t`), with `Ω = ω` (6 × 1).
///
/// # Ports
/// `a` and `b` are both effort-in (each receives an effort and returns a flow).
///
/// # Example
/// ```
/// use nalgebra::{Vector1, Vector6};
/// use phorce_core::dirac::Gyrator;
/// use phorce_core::port::{power, Cartesian, Effort, Flow, Scalar};
/// let omega = Vector6::new(0.0, 0.0, 1.5, 0.0, 0.0, 0.0); // ω of eq. (14)
/// let xdot = Flow::<Cartesian>::new(Vector6::new(0.0, 0.0, -0.01, 0.0, 0.0, 0.0));
/// let x_t = Flow::<Scalar>::scalar(2.0); // tank state, T = ½ x_t²
/// let (u_fi, u_t) = Gyrator::efforts(&omega, &xdot, &x_t);
/// assert_eq!(u_fi.as_vector()[2], 3.0);              // ω x_t
/// assert!((u_t.value() - 0.015).abs() < 1e-15);        // −ωᵀ ẋ
/// assert!((power(&u_fi, &xdot) + power(&u_t, &x_t)).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct Gyrator;

impl Gyrator {
    /// Given the flows returned by `a` and `b`: the efforts `e_a = Ω f_b` and
    /// `e_b = −Ωᵀ f_a` they receive.
    ///
    /// # Allocation
    /// None for fixed-size spaces.
    pub fn efforts<A: PortSpace, B: PortSpace>(
        omega: &OMatrix<f64, A::Dim, B::Dim>,
        flow_a: &Flow<A>,
        flow_b: &Flow<B>,
    ) -> (Effort<A>, Effort<B>)
    where
        DefaultAllocator: Allocator<A::Dim> + Allocator<B::Dim> + Allocator<A::Dim, B::Dim>,
    {
        let ea = omega * flow_b.as_vector();
        let eb = -(omega.tr_mul(flow_a.as_vector()));
        (Effort::new(ea), Effort::new(eb))
    }

    /// As [`Gyrator::efforts`], writing into caller-owned efforts.
    ///
    /// # Allocation
    /// None, also for `Dyn` spaces.
    ///
    /// # Panics
    /// For `Dyn` spaces, when the sizes of `omega` and the ports disagree.
    pub fn efforts_into<A: PortSpace, B: PortSpace>(
        omega: &OMatrix<f64, A::Dim, B::Dim>,
        flow_a: &Flow<A>,
        flow_b: &Flow<B>,
        effort_a: &mut Effort<A>,
        effort_b: &mut Effort<B>,
    ) where
        DefaultAllocator: Allocator<A::Dim> + Allocator<B::Dim> + Allocator<A::Dim, B::Dim>,
    {
        omega.mul_to(flow_b.as_vector(), effort_a.as_vector_mut());
        omega.tr_mul_to(flow_a.as_vector(), effort_b.as_vector_mut());
        effort_b.as_vector_mut().neg_mut();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::port::{Cartesian, Scalar};
    use nalgebra::Vector6;

    #[test]
    fn efforts_into_agrees_with_efforts() {
        let omega = Vector6::new(0.1, -0.2, 1.5, 0.0, 0.3, -0.7);
        let fa = Flow::<Cartesian>::new(Vector6::new(0.3, 0.1, -0.2, 0.05, -0.4, 0.2));
        let fb = Flow::<Scalar>::scalar(1.3);
        let (ea, eb) = Gyrator::efforts(&omega, &fa, &fb);
        let (mut ea2, mut eb2) = (Effort::<Cartesian>::zeros(), Effort::<Scalar>::zeros());
        Gyrator::efforts_into(&omega, &fa, &fb, &mut ea2, &mut eb2);
        assert_eq!(ea, ea2);
        assert_eq!(eb, eb2);
    }
}
