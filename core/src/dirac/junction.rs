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

/// Resolves the explicit junction relation for stacked member values.
///
/// `dims[i]` components per member, `signs[i] ∈ {±1}`, `d` the determining member; `y` the
/// stacked outputs; writes the stacked inputs `u`.
pub(crate) fn resolve_junction(d: usize, signs: &[f64], dims: usize, y: &[f64], u: &mut [f64]) {
    let n = signs.len();
    let sd = signs[d];
    let yd = d * dims;
    for i in 0..n {
        if i == d {
            continue;
        }
        for k in 0..dims {
            u[i * dims + k] = signs[i] * sd * y[yd + k];
        }
    }
    for k in 0..dims {
        let mut acc = 0.0;
        for i in 0..n {
            if i != d {
                acc += signs[i] * y[i * dims + k];
            }
        }
        u[yd + k] = -sd * acc;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dirac::total_power;

    #[test]
    fn junction_conserves_power() {
        let signs = [1.0, -1.0, 1.0, 1.0];
        let y: Vec<f64> = (0..8).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut u = vec![0.0; 8];
        for d in 0..4 {
            resolve_junction(d, &signs, 2, &y, &mut u);
            assert!(total_power(&u, &y).abs() < 1e-15);
        }
    }
}
