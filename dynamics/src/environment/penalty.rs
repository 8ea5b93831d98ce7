//! The one-sided (unilateral) spring-damper contact law shared by [`super::Wall`] and
//! [`super::Table`].
//!
//! # Math
//! With penetration `δ ≥ 0`, its rate `δ̇ = −nᵀv` (outward unit normal `n`, velocity `v` of the
//! contact point), stiffness `k` and damping `d`, the normal force on the robot is
//!
//! ```text
//! λ = max(0, kδ + dδ̇),   f = λ n   (while δ > 0; zero otherwise),   S = ½kδ².
//! ```
//!
//! The clip `max(0, ·)` keeps the surface from pulling (Hunt & Crossley, *Coefficient of
//! restitution interpreted as damping in vibroimpact*, 1975, discuss why a linear damper pulls
//! at the end of an impact). The power entering the environment is `−fᵀv = λδ̇` and
//! `Ṡ = kδδ̇`, so the balance `Ṡ = λδ̇ − diss` fixes
//!
//! ```text
//! diss = λδ̇ − kδδ̇ = dδ̇²          (clip inactive)
//! diss = −kδδ̇ > 0                 (clip active: kδ + dδ̇ < 0 with δ > 0 forces δ̇ < 0)
//! ```
//!
//! so in the clipped phase the stored energy that vanishes as the surface springs back faster
//! than it can push is booked as dissipated: the balance holds exactly and `diss ≥ 0` always.

use super::Contact;
use nalgebra::{Vector3, Vector6};

/// The contact of a one-sided spring-damper with penetration `delta` along the outward unit
/// normal `normal`, for the contact-point velocity `velocity` (see the [module docs](self)).
pub(crate) fn one_sided(
    delta: f64,
    normal: &Vector3<f64>,
    velocity: &Vector3<f64>,
    stiffness: f64,
    damping: f64,
) -> Contact {
    if delta.is_nan() || delta <= 0.0 {
        return Contact::NONE;
    }
    let rate = -normal.dot(velocity);
    let lambda = (stiffness * delta + damping * rate).max(0.0);
    let f = lambda * normal;
    let dissipation = (lambda - stiffness * delta) * rate;
    Contact {
        wrench: Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0),
        storage: 0.5 * stiffness * delta * delta,
        // `(λ − kδ)δ̇` is `dδ̇²` or `−kδδ̇`, both ≥ 0; the max only removes a rounding sign.
        dissipation: dissipation.max(0.0),
        in_contact: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_phase_books_the_vanishing_energy_as_dissipation() {
        let n = Vector3::z();
        // Separating fast: kδ + dδ̇ = 1000·0.01 + 100·(−0.5) < 0.
        let c = one_sided(0.01, &n, &Vector3::new(0.0, 0.0, 0.5), 1000.0, 100.0);
        assert_eq!(c.force(), Vector3::zeros());
        assert!((c.dissipation - 1000.0 * 0.01 * 0.5).abs() < 1e-12);
        // Balance: Ṡ = kδδ̇ = −5 W; power in = 0; so diss = 5 W.
        assert!((c.power_in(&Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0))).abs() < 1e-15);
    }

    #[test]
    fn no_penetration_no_contact() {
        let c = one_sided(0.0, &Vector3::z(), &Vector3::zeros(), 1.0, 1.0);
        assert_eq!(c, Contact::NONE);
        let c = one_sided(f64::NAN, &Vector3::z(), &Vector3::zeros(), 1.0, 1.0);
        assert_eq!(c, Contact::NONE);
    }
}
