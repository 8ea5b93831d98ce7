//! Which blocks a unified controller has: Table II's variants as wirings, in one place.

use super::Variant;

/// Where the force part's PID wrench goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceRoute {
    /// Straight to the robot, eq. (9): not passive in general (Sec. III-C).
    Direct,
    /// Through the energy tank and the gyrator of eq. (18), split by the derivative switch `γ`
    /// of eq. (16): eq. (17).
    ThroughTank,
}

/// The wiring of a unified controller: the gravity compensation, the damping design and the
/// damper are always there; the impedance spring and the force part (with its route) are
/// wired or not.
///
/// ```text
///  θ, θ̇ ──► RobotContext ──► J_θ (TaskTransformer) ◄──────────────────────────┐
///                 │ g(q̄)          ▲ F_K (spring)   ▲ −D_x ẋ (damper)         │
///                 ▼               │                 │                          │
///  τ_m = g(q̄) + J_θᵀ[ F_K − D_x ẋ − γ K_d(Ḟ_d−Ḟ_ext) ] + τ_f                    │
///  τ_f: Direct: J_θᵀ(−ρ ⊙ PID);  ThroughTank: gyrator(ω, x_t), ω = s_k J_θᵀ(−ρ ⊙ PID_{1−γ}) / x_t
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wiring {
    /// The impedance spring `F_K` (eq. (5)).
    pub stiffness: bool,
    /// The force part of eq. (8) and its route, or `None`.
    pub force: Option<ForceRoute>,
}

impl Variant {
    /// The variant's wiring (Table II): the one place where a variant becomes blocks.
    pub fn wiring(self) -> Wiring {
        match self {
            Variant::ImpedanceOnly => Wiring {
                stiffness: true,
                force: None,
            },
            Variant::ForceOnly => Wiring {
                stiffness: false,
                force: Some(ForceRoute::Direct),
            },
            Variant::UnifiedWithoutTank => Wiring {
                stiffness: true,
                force: Some(ForceRoute::Direct),
            },
            Variant::UnifiedWithTank => Wiring {
                stiffness: true,
                force: Some(ForceRoute::ThroughTank),
            },
        }
    }
}
