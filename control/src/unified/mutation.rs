//! Deliberately broken variants of the unified controller, for the audits of `phorce-verify`.
//!
//! An audit that cannot fail is worthless (DESIGN.md, "Verification"). `phorce-verify` shows
//! that its audits catch real defects by running them on controllers with one known bug each
//! and asserting a violation with a counterexample, next to the unbroken controller passing
//! the same audit. The bugs must live in the production code path — a copy of the law with
//! the bug would prove nothing about the law that ships — so the controller carries a
//! [`Mutation`], checked with one cheap `match` where each bug would sit. Anything but
//! [`Mutation::None`] can only be selected with `UnifiedController::with_mutation`, which
//! exists only with the cargo feature `mutants` (off by default; enabled only by
//! `phorce-verify`'s dev-dependencies, so it is on in workspace test builds, where every
//! controller still starts with [`Mutation::None`] and behaves exactly as documented).
//!
//! The fourth defect of the issue, "tank removed", needs no mutation: it is
//! [`super::Variant::UnifiedWithoutTank`] (eq. (9)).

/// A deliberate defect of the unified controller (see the [module docs](self)). Not part of
/// the supported API.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mutation {
    /// No defect.
    #[default]
    None,
    /// A sign error in the damping: `+D_x ẋ` instead of `−D_x ẋ` (eq. (5)), while the tank
    /// still books `ẋᵀD_xẋ` as dissipated (eq. (12)).
    DampingSignFlipped,
    /// The `γ` switch of eq. (16) removed as `γ ≡ 1`: the derivative term `K_d(Ḟ_d − Ḟ_ext)`
    /// always bypasses the tank and its power is always offered to the tank as if dissipated,
    /// whatever its sign. While the tank accepts (`β = 1`) the tank pays for a negative
    /// offer and the block stays passive; when it is full (`β = 0`, eq. (13)) a negative
    /// `ẋᵀK_d(Ḟ_d − Ḟ_ext)` is energy created. (`γ ≡ 0` would route the whole derivative
    /// term through the tank — more conservative, still passive — so it is not a defect.)
    GammaAlwaysOne,
    /// The sampled tank books the force part's delivered energy one sample late and with the
    /// wrong sign (`phorce_tanks::TankMutation::LateReversedBooking`).
    LateReversedBooking,
}
