//! 0- and 1-junctions: common effort or common flow.

/// A 1-junction: all ports share one flow (up to sign); the signed efforts sum to zero.
///
/// # Math
/// `fᵢ = sᵢ f` for every port and `Σᵢ sᵢ eᵢ = 0`, so `Σᵢ eᵢᵀfᵢ = fᵀ Σᵢ sᵢ eᵢ = 0`. In explicit
/// form, the one effort-in port `d` sets the common flow `f = s_d y_d`; every other port `i`
/// receives `uᵢ = sᵢ s_d y_d` and `d` receives `u_d = −s_d Σ_{i≠d} sᵢ yᵢ`.
///
/// Typical use: a mass, a spring, a damper and a force source sharing one velocity.
#[derive(Clone, Copy, Debug, Default)]
pub struct OneJunction;

/// A 0-junction: all ports share one effort (up to sign); the signed flows sum to zero.
///
/// # Math
/// `eᵢ = sᵢ e` and `Σᵢ sᵢ fᵢ = 0`. In explicit form the one flow-in port `d` sets the common
/// effort `e = s_d y_d`; every other port receives `uᵢ = sᵢ s_d y_d` and `d` receives
/// `u_d = −s_d Σ_{i≠d} sᵢ yᵢ` — the same algebra as the 1-junction with efforts and flows
/// exchanged.
///
/// Typical use: a spring between two masses (its elongation rate is the difference of their
/// velocities).
#[derive(Clone, Copy, Debug, Default)]
pub struct ZeroJunction;
