//! Linearisation of a block by central differences.

use faer::Mat;
use phorce_core::block::{Block, port_values_len};

use super::LinearSystem;
use crate::error::{VerifyError, check_len};

/// A linearisation and how far its operating point is from an equilibrium.
#[derive(Clone, Debug)]
pub struct Linearisation {
    /// `(A, B, C, D)` of the deviations `δx, δu, δy` about `(x₀, u₀)`.
    pub system: LinearSystem,
    /// `‖ẋ(x₀, u₀)‖∞`: zero at an equilibrium. The passivity of the linearisation speaks
    /// about the block near `(x₀, u₀)` only when this is (close to) zero.
    pub equilibrium_residual: f64,
}

/// Linearises `block` about `(x0, u0)` at time `t`:
/// `A = ∂ẋ/∂x`, `B = ∂ẋ/∂u`, `C = ∂y/∂x`, `D = ∂y/∂u`.
///
/// # Math
/// Each column by the fourth-order central difference
/// `f'(0) ≈ [f(−2h) − 8f(−h) + 8f(h) − f(2h)]/12h` with `h = 10⁻³ · max(|z_j|, 1)` for the
/// perturbed coordinate `z_j`: exact up to round-off `≈ ε|f|/h ≈ 10⁻¹³|f|` for the many blocks
/// that are linear in `(x, u)`, and with a truncation error `h⁴|f⁽⁵⁾|/30 ≈ 10⁻¹³` for
/// smooth nonlinear ones whose scale of nonlinearity is of order one (angles in radians).
///
/// # Errors
/// [`VerifyError::WrongSize`] for `x0` or `u0` of the wrong size.
///
/// # Example
/// ```
/// use phorce_core::primitives::Spring;
/// let k = Spring::scalar(5.0);
/// let lin = phorce_verify::lti::linearise(&k, &[0.0], &[0.0], 0.0).unwrap();
/// // q̇ = u, y = kq: A = 0, B = 1, C = 5, D = 0.
/// assert!((lin.system.c[(0, 0)] - 5.0).abs() < 1e-12 && (lin.system.b[(0, 0)] - 1.0).abs() < 1e-12);
/// ```
pub fn linearise(
    block: &dyn Block,
    x0: &[f64],
    u0: &[f64],
    t: f64,
) -> Result<Linearisation, VerifyError> {
    let n = block.state_dim();
    let m = port_values_len(block.ports());
    check_len("the state x0", n, x0.len())?;
    check_len("the input u0", m, u0.len())?;
    let mut scratch = vec![0.0; block.scratch_len()];
    let mut x = x0.to_vec();
    let mut u = u0.to_vec();
    let mut dx = vec![0.0; n];
    let mut y = vec![0.0; m];
    // The block's workspace, once for all evaluations.
    let mut ws = block.workspace();
    // f = (ẋ, y) stacked.
    let mut eval = |x: &[f64], u: &[f64], out: &mut [f64]| {
        block.derivative_in(t, x, u, &mut dx, &mut scratch, &mut ws);
        block.output_in(t, x, u, &mut y, &mut scratch, &mut ws);
        out[..n].copy_from_slice(&dx);
        out[n..].copy_from_slice(&y);
    };
    let mut f0 = vec![0.0; n + m];
    eval(x0, u0, &mut f0);
    let equilibrium_residual = f0[..n].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut jac = Mat::<f64>::zeros(n + m, n + m);
    let mut fs = [
        vec![0.0; n + m],
        vec![0.0; n + m],
        vec![0.0; n + m],
        vec![0.0; n + m],
    ];
    for j in 0..n + m {
        let z0 = if j < n { x0[j] } else { u0[j - n] };
        let h = 1e-3 * z0.abs().max(1.0);
        for (k, s) in [-2.0, -1.0, 1.0, 2.0].into_iter().enumerate() {
            if j < n {
                x[j] = z0 + s * h;
            } else {
                u[j - n] = z0 + s * h;
            }
            eval(&x, &u, &mut fs[k]);
        }
        if j < n {
            x[j] = z0;
        } else {
            u[j - n] = z0;
        }
        for i in 0..n + m {
            jac[(i, j)] = (fs[0][i] - 8.0 * fs[1][i] + 8.0 * fs[2][i] - fs[3][i]) / (12.0 * h);
        }
    }
    let system = LinearSystem::new(
        jac.submatrix(0, 0, n, n).to_owned(),
        jac.submatrix(0, n, n, m).to_owned(),
        jac.submatrix(n, 0, m, n).to_owned(),
        jac.submatrix(n, n, m, m).to_owned(),
    )?;
    Ok(Linearisation {
        system,
        equilibrium_residual,
    })
}

/// The Hessian `∇²H(x0)` of a block's storage by central differences
/// `[H(x + hᵢeᵢ + hⱼeⱼ) − H(x + hᵢeᵢ − hⱼeⱼ) − H(x − hᵢeᵢ + hⱼeⱼ) + H(x − hᵢeᵢ − hⱼeⱼ)]/4hᵢhⱼ`
/// with `hᵢ = 10⁻⁴ · max(|x0ᵢ|, 1)` (second order; exact up to round-off `≈ ε|H|/h²` for a
/// quadratic storage), symmetrised. It is the storage matrix `P` of the linearisation for
/// [`super::kyp_certificate`] (with `H(x) ≈ H(x0) + ½δxᵀPδx` at a minimum of `H`).
///
/// # Errors
/// [`VerifyError::WrongSize`] for `x0` of the wrong size.
pub fn storage_hessian(block: &dyn Block, x0: &[f64]) -> Result<Mat<f64>, VerifyError> {
    let n = block.state_dim();
    check_len("the state x0", n, x0.len())?;
    let mut x = x0.to_vec();
    let h: Vec<f64> = x0.iter().map(|v| 1e-4 * v.abs().max(1.0)).collect();
    let mut p = Mat::<f64>::zeros(n, n);
    let mut ws = block.workspace();
    for i in 0..n {
        for j in 0..=i {
            let mut acc = 0.0;
            for (si, sj, w) in [
                (1.0, 1.0, 1.0),
                (1.0, -1.0, -1.0),
                (-1.0, 1.0, -1.0),
                (-1.0, -1.0, 1.0),
            ] {
                x[i] += si * h[i];
                x[j] += sj * h[j];
                acc += w * block.storage_in(&x, &mut ws);
                x[i] = x0[i];
                x[j] = x0[j];
            }
            let v = acc / (4.0 * h[i] * h[j]);
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
    Ok(p)
}
