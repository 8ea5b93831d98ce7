//! Dirac structures: power-conserving interconnections of ports.
//!
//! # Math
//! A Dirac structure relates the efforts and flows of its ports so that the total power
//! `Σᵢ eᵢᵀfᵢ` is zero (van der Schaft & Jeltsema 2014, §2.2). Once the causality of every
//! port is fixed, each structure here is written in explicit form: the inputs `u` of the
//! connected block ports are a linear function of their outputs `y`,
//!
//! ```text
//! u = W(x) y,    W(x) = −W(x)ᵀ,
//! ```
//!
//! and skew-symmetry of `W` is exactly power conservation: `Σᵢ uᵢᵀyᵢ = yᵀWᵀy = 0`.
//!
//! | element | relation | causality |
//! |---|---|---|
//! | [`Feedback`] | `u_a = −y_b`, `u_b = y_a` (negative feedback, Fig. 3 of the paper) | one port effort-in, one flow-in |
//! | [`OneJunction`] | common flow `fᵢ = sᵢ f`, `Σ sᵢ eᵢ = 0` | exactly one port effort-in (it sets the flow) |
//! | [`ZeroJunction`] | common effort `eᵢ = sᵢ e`, `Σ sᵢ fᵢ = 0` | exactly one port flow-in (it sets the effort) |
//! | [`Transformer`] | `f_a = T f_b`, `e_b = −Tᵀ e_a` (e.g. `ẋ = J(q) q̇`, `τ = −J(q)ᵀ F`) | `a` flow-in, `b` effort-in |
//! | [`Gyrator`] | `e_a = Ω f_b`, `e_b = −Ωᵀ f_a` (the tank coupling, eq. (18)) | `a` and `b` effort-in |
//!
//! Here `sᵢ ∈ {+1, −1}` are the junction signs ([`Sign`]). The typed functions on each element
//! ([`Transformer::apply`], [`Gyrator::efforts`], ...) compute the relation on typed port
//! values without allocation; [`crate::diagram::DiagramBuilder`] uses the same relations to
//! wire blocks.

mod feedback;
mod gyrator;
mod junction;
mod transformer;

pub use feedback::Feedback;
pub use gyrator::Gyrator;
pub use junction::{OneJunction, ZeroJunction};
pub use transformer::Transformer;
pub(crate) use transformer::resolve_two_port;

/// The orientation of a port on a junction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sign {
    /// `+1`.
    Plus,
    /// `−1`.
    Minus,
}

impl Sign {
    /// `+1.0` or `−1.0`.
    pub fn value(self) -> f64 {
        match self {
            Sign::Plus => 1.0,
            Sign::Minus => -1.0,
        }
    }
}

/// The total power `Σᵢ uᵢ yᵢ` \[W\] of stacked inputs and outputs: zero for a Dirac structure.
pub fn total_power(u: &[f64], y: &[f64]) -> f64 {
    u.iter().zip(y).map(|(a, b)| a * b).sum()
}
