//! The tank coupling of eq. (18): the force part's port and the tank's scalar port, joined by
//! the modulated gyrator of `phorce-core` with modulus `Ω = ω` (eq. (14)).
//!
//! # Math
//!
//! ```text
//! ( u_fi )   [ 0    ω ] ( y_fi )        u_fi = ω x_t    (the force part's effort, eq. (17))
//! ( u_t  ) = [ −ωᵀ  0 ] ( y_t  ),       u_t  = −ωᵀ ẋ    (the tank's input, eq. (12))       (18)
//! ```
//!
//! with `y_fi = ẋ` (the force part's port flow) and `y_t = x_t` (the tank's). The structure is
//! skew-symmetric, so `u_fiᵀ y_fi + u_t y_t = x_t ωᵀẋ − x_t ωᵀẋ = 0`: every joule the force
//! part delivers leaves the tank, and the force part has no other source of energy.
//!
//! **Sampled form: the modulus from the power the gyrator must carry.** Over a zero-order-hold
//! interval the force part asks for the effort `w_req` (its request, eq. (14) with `α = 1`),
//! and the [`SampledTank`](crate::SampledTank) grants the share `s_k ∈ [0, 1]` of it that its
//! energy can pay for under the worst-case displacement (its reservation; `s_k = 0` is `α = 0`
//! of eq. (15)). The gyrator's modulus of the interval is computed from that granted power,
//!
//! ```text
//! ω_k = s_k w_req / x_t,k,      x_t,k = √(2T_k)          ([`TankCoupling::granted_modulus_into`])
//! ```
//!
//! and with `ω_k`, `x_t,k` held the energies through the two ports over the interval are
//! `E_fi = (ω_k x_t,k)ᵀ Δx = s_k w_reqᵀΔx` and `E_t = −(ω_kᵀ Δx) x_t,k`: their sum is zero,
//! and `E_t` is what the tank books for the force part (module `sampled`, where the held
//! output is `w_k = s_k w_req`), to round-off.
//!
//! # Ports
//!
//! - `a`, the force part's (space `S`: [`Cartesian`] by default, linear part first; or
//!   `Joint<D>`), effort-in: receives `u_fi`, returns `y_fi = ẋ`. Power `u_fiᵀẋ` enters the
//!   force part (which applies it to the robot).
//! - `b`, the tank's ([`Scalar`]), effort-in: receives `u_t`, returns `y_t = x_t`. Power
//!   `u_t x_t = Ṫ` (of the `u_t` channel) enters the tank.
//!
//! A port of the wrong space does not compile:
//!
//! ```compile_fail
//! use nalgebra::{U7, Vector6};
//! use phorce_core::port::{Flow, Joint};
//! use phorce_tanks::TankCoupling;
//! let c = TankCoupling::<phorce_core::port::Cartesian>::new();
//! // A joint-space flow cannot be wired to the Cartesian force port.
//! let _ = c.efforts(&Vector6::zeros(), &Flow::<Joint<U7>>::zeros(), 1.0);
//! ```
//!
//! # Allocation
//!
//! None for fixed-size spaces (`Cartesian`, `Joint<Const<N>>`); the efforts of a `Dyn` space
//! are new vectors (core's [`Gyrator::efforts`] returns owned efforts).

use core::marker::PhantomData;

use nalgebra::{DefaultAllocator, OVector, allocator::Allocator};
use phorce_core::dirac::Gyrator;
use phorce_core::port::{Cartesian, Effort, Flow, PortSpace, Scalar};

/// The power-preserving coupling (18) between the force part's port (space `S`) and the tank.
///
/// A zero-sized, immutable description; the modulus `ω` is computed from the power the
/// coupling must carry (continuous:
/// [`ContinuousTank::evaluate_into`](crate::ContinuousTank::evaluate_into); sampled:
/// [`TankCoupling::granted_modulus_into`]) and passed in.
///
/// # Example
///
/// ```
/// use nalgebra::Vector6;
/// use phorce_core::port::{power, Cartesian, Flow};
/// use phorce_tanks::TankCoupling;
///
/// let coupling = TankCoupling::<Cartesian>::new();
/// let omega = Vector6::new(0.0, 0.0, 1.5, 0.0, 0.0, 0.0);
/// let twist = Flow::<Cartesian>::new(Vector6::new(0.0, 0.0, -0.01, 0.0, 0.0, 0.0));
/// let (u_fi, u_t) = coupling.efforts(&omega, &twist, 2.0);
/// assert_eq!(u_fi.as_vector()[2], 3.0); // ω x_t
/// let tank_flow = TankCoupling::<Cartesian>::tank_flow(2.0);
/// assert!((power(&u_fi, &twist) + power(&u_t, &tank_flow)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TankCoupling<S: PortSpace = Cartesian>(PhantomData<S>);

impl<S: PortSpace> TankCoupling<S>
where
    DefaultAllocator: Allocator<S::Dim>,
{
    /// The coupling for port space `S`.
    pub fn new() -> Self {
        Self(PhantomData)
    }

    /// The tank's port flow `y_t = x_t`.
    pub fn tank_flow(x_t: f64) -> Flow<Scalar> {
        Flow::<Scalar>::scalar(x_t)
    }

    /// The efforts of eq. (18) through core's gyrator: `(u_fi, u_t) = (ω x_t, −ωᵀẋ)`.
    ///
    /// `force_flow` is `y_fi = ẋ` (a twist for `Cartesian`), `x_t` the tank state.
    pub fn efforts(
        &self,
        omega: &OVector<f64, S::Dim>,
        force_flow: &Flow<S>,
        x_t: f64,
    ) -> (Effort<S>, Effort<Scalar>) {
        Gyrator::efforts::<S, Scalar>(omega, force_flow, &Self::tank_flow(x_t))
    }

    /// As [`TankCoupling::efforts`], writing into caller-owned efforts (no allocation, also
    /// for `Dyn` joint spaces).
    pub fn efforts_into(
        &self,
        omega: &OVector<f64, S::Dim>,
        force_flow: &Flow<S>,
        x_t: f64,
        u_fi: &mut Effort<S>,
        u_t: &mut Effort<Scalar>,
    ) {
        Gyrator::efforts_into::<S, Scalar>(omega, force_flow, &Self::tank_flow(x_t), u_fi, u_t);
    }

    /// The modulus of a zero-order-hold interval from the power it must carry (see the module
    /// docs): `ω = s w_req / x_t` for the force part's request `request = w_req`, the share
    /// `scale = s ∈ [0, 1]` the tank grants, and the tank state `x_t`. Then the gyrator's
    /// effort on the force part is `ω x_t = s w_req`.
    ///
    /// When `s = 0` or `x_t ≤ 0` (the tank grants nothing: it releases only while
    /// `T > T_l > 0`), or `x_t` is not finite, the modulus is zero: no power flows.
    ///
    /// # Allocation
    ///
    /// None.
    pub fn granted_modulus_into(
        &self,
        request: &OVector<f64, S::Dim>,
        scale: f64,
        x_t: f64,
        omega: &mut OVector<f64, S::Dim>,
    ) {
        if scale > 0.0 && x_t > 0.0 && x_t.is_finite() {
            omega.copy_from(request);
            *omega *= scale;
            *omega /= x_t;
        } else {
            omega.fill(0.0);
        }
    }

    /// The energies through the two ports over a zero-order-hold interval on which `ω` and
    /// `x_t` are held and the force part's port moves by `Δx`: `(E_fi, E_t) =
    /// ((ω x_t)ᵀΔx, −(ωᵀΔx) x_t)`. Their sum is zero up to round-off.
    pub fn interval_energies(
        &self,
        omega: &OVector<f64, S::Dim>,
        displacement: &OVector<f64, S::Dim>,
        x_t: f64,
    ) -> (f64, f64) {
        let e_fi = (omega * x_t).dot(displacement);
        let e_t = -omega.dot(displacement) * x_t;
        (e_fi, e_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Dyn, U7, Vector6};
    use phorce_core::port::{Joint, power};

    #[test]
    fn gyrator_efforts_are_eq_18() {
        let c = TankCoupling::<Cartesian>::new();
        let omega = Vector6::new(0.3, -1.2, 2.0, 0.1, 0.0, -0.4);
        let v = Vector6::new(0.01, 0.02, -0.03, 0.1, -0.2, 0.3);
        let x_t = 1.7;
        let (u_fi, u_t) = c.efforts(&omega, &Flow::new(v), x_t);
        assert_relative_eq!(*u_fi.as_vector(), omega * x_t, epsilon = 1e-15);
        assert_relative_eq!(u_t.value(), -omega.dot(&v), epsilon = 1e-15);
    }

    #[test]
    fn the_granted_modulus_carries_the_granted_share_of_the_request() {
        let c = TankCoupling::<Joint<U7>>::new();
        let req = nalgebra::SVector::<f64, 7>::from_fn(|i, _| i as f64 - 3.0);
        let mut omega = nalgebra::SVector::<f64, 7>::zeros();
        c.granted_modulus_into(&req, 0.25, 2.0, &mut omega);
        // u_fi = ω x_t = s w_req; by hand for one component: 0.25 · (6 − 3) = 0.75.
        let v = Flow::<Joint<U7>>::new(nalgebra::SVector::<f64, 7>::repeat(0.1));
        let (u_fi, u_t) = c.efforts(&omega, &v, 2.0);
        assert_relative_eq!(u_fi.as_vector()[6], 0.75, epsilon = 1e-15);
        assert_relative_eq!(*u_fi.as_vector(), req * 0.25, epsilon = 1e-15);
        // The tank's port carries minus the force part's power.
        let y_t = TankCoupling::<Joint<U7>>::tank_flow(2.0);
        assert_relative_eq!(power(&u_t, &y_t), -0.25 * req.sum() * 0.1, epsilon = 1e-15);
        // Nothing granted, or an empty tank: no power.
        c.granted_modulus_into(&req, 0.0, 2.0, &mut omega);
        assert_eq!(omega, nalgebra::SVector::<f64, 7>::zeros());
        c.granted_modulus_into(&req, 1.0, 0.0, &mut omega);
        assert_eq!(omega, nalgebra::SVector::<f64, 7>::zeros());
    }

    #[test]
    fn joint_space_coupling_works_for_const_and_dyn() {
        let c = TankCoupling::<Joint<U7>>::new();
        let omega = nalgebra::SVector::<f64, 7>::repeat(0.5);
        let v = Flow::<Joint<U7>>::new(nalgebra::SVector::<f64, 7>::repeat(0.1));
        let (u_fi, u_t) = c.efforts(&omega, &v, 2.0);
        let y_t = TankCoupling::<Joint<U7>>::tank_flow(2.0);
        assert!((power(&u_fi, &v) + power(&u_t, &y_t)).abs() < 1e-15);

        let c = TankCoupling::<Joint<Dyn>>::new();
        let omega = nalgebra::DVector::from_element(3, -0.5);
        let v = Flow::<Joint<Dyn>>::new(nalgebra::DVector::from_element(3, 0.2));
        let (u_fi, u_t) = c.efforts(&omega, &v, 3.0);
        let y_t = TankCoupling::<Joint<Dyn>>::tank_flow(3.0);
        assert!((power(&u_fi, &v) + power(&u_t, &y_t)).abs() < 1e-15);
    }
}
