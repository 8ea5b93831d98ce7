//! Is the physics step small enough? The plant's fastest modes against RK4's stability region.
//!
//! # Math
//! Linearised about the initial configuration `q0` at rest, without gravity and controller
//! (both are slow next to the joint springs), the flexible-joint plant of eqs. (2)-(4) with
//! joint damping and a contact spring-damper `k_e, d_e` along the surface normal `n` is
//!
//! ```text
//! M q̈ = K(θ − q) + D(θ̇ − q̇) − K_e q − D_e q̇,    B θ̈ = −K(θ − q) − D(θ̇ − q̇),
//! K_e = k_e J_nᵀJ_n,  D_e = d_e J_nᵀJ_n,  J_n = nᵀJ_v(q0)
//! ```
//!
//! (the rigid robot: `M q̈ = −K_e q − D_e q̇`). Its state matrix `A` (28×28, or 14×14) has
//! eigenvalues `λ`; RK4 is stable for a mode when `|R(hλ)| ≤ 1`, with its stability function
//! `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24` (Hairer & Wanner, *Solving ODEs II*, sec. IV.2).
//! The limit `h_max` is the largest `h` with `|R(m h λ)| ≤ 1` for every `λ`, found by
//! bisection, with a margin `m` ([`MARGIN`]) for the configuration dependence of `M(q)` along
//! the run. A step beyond `h_max` is refused or subdivided to `period / ⌈period / h_max⌉`.
//!
//! # Allocation
//! Setup only (a dense eigenvalue problem).

use nalgebra::{Complex, DMatrix, SMatrix};
use phorce_dynamics::algorithms::{ReferenceFrame, crba, frame_jacobian};
use phorce_dynamics::{FlexibleJointModel, FrameId, RobotData, RobotModel};

use super::plant::{Dof, V7};

/// Safety factor on the eigenvalues: `M(q)` changes along a run, so the step must be stable
/// for modes up to 10 % faster than those at `q0`.
pub const MARGIN: f64 = 1.1;

/// The fastest modes of the plant at `q0` and the RK4 step limit they imply.
#[derive(Clone, Debug, PartialEq)]
pub struct StepLimit {
    /// The largest stable RK4 step, with [`MARGIN`] [s].
    pub h_max: f64,
    /// The eigenvalue of largest modulus [1/s].
    pub fastest: Complex<f64>,
}

/// The RK4 stability function `R(z)`.
fn rk4_amplification(z: Complex<f64>) -> f64 {
    let z2 = z * z;
    let r = Complex::new(1.0, 0.0) + z + z2 / 2.0 + z2 * z / 6.0 + z2 * z2 / 24.0;
    r.norm()
}

fn stable(eigs: &[Complex<f64>], h: f64) -> bool {
    // The rigid-body modes have λ ≈ 0 (|R| = 1 up to round-off).
    eigs.iter()
        .all(|l| rk4_amplification(*l * (MARGIN * h)) <= 1.0 + 1e-9)
}

/// The step limit of the plant (flexible when `flexible` is given) at `q0`, with a contact of
/// stiffness `k_e` and damping `d_e` along `normal` at `frame`.
///
/// `None` when the mass matrix or the eigenvalues cannot be computed (non-finite data).
pub fn step_limit(
    rigid: &RobotModel<Dof>,
    flexible: Option<&FlexibleJointModel<Dof>>,
    frame: FrameId,
    q0: &V7,
    contact: (f64, f64),
    normal: nalgebra::Vector3<f64>,
) -> Option<StepLimit> {
    let mut data = RobotData::new(rigid);
    let m: SMatrix<f64, 7, 7> = *crba(rigid, &mut data, q0).ok()?;
    let jac: SMatrix<f64, 6, 7> =
        *frame_jacobian(rigid, &mut data, q0, frame, ReferenceFrame::WorldAligned).ok()?;
    let jn = normal.transpose() * jac.fixed_rows::<3>(0);
    let jtj = jn.transpose() * jn;
    let (k_e, d_e) = (contact.0 * jtj, contact.1 * jtj);
    let m_inv = m.try_inverse()?;
    let n = 7;
    let a = match flexible {
        Some(f) => {
            let k = SMatrix::<f64, 7, 7>::from_diagonal(f.stiffness());
            let d = SMatrix::<f64, 7, 7>::from_diagonal(
                &f.damping().copied().unwrap_or_else(V7::zeros),
            );
            let b_inv = SMatrix::<f64, 7, 7>::from_diagonal(&f.motor_inertia().map(|b| 1.0 / b));
            // State (q, θ, q̇, θ̇).
            let mut a = DMatrix::<f64>::zeros(4 * n, 4 * n);
            a.view_mut((0, 2 * n), (2 * n, 2 * n))
                .copy_from(&DMatrix::<f64>::identity(2 * n, 2 * n));
            a.view_mut((2 * n, 0), (n, n))
                .copy_from(&(-m_inv * (k + k_e)));
            a.view_mut((2 * n, n), (n, n)).copy_from(&(m_inv * k));
            a.view_mut((2 * n, 2 * n), (n, n))
                .copy_from(&(-m_inv * (d + d_e)));
            a.view_mut((2 * n, 3 * n), (n, n)).copy_from(&(m_inv * d));
            a.view_mut((3 * n, 0), (n, n)).copy_from(&(b_inv * k));
            a.view_mut((3 * n, n), (n, n)).copy_from(&(-b_inv * k));
            a.view_mut((3 * n, 2 * n), (n, n)).copy_from(&(b_inv * d));
            a.view_mut((3 * n, 3 * n), (n, n)).copy_from(&(-b_inv * d));
            a
        }
        None => {
            let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
            a.view_mut((0, n), (n, n))
                .copy_from(&DMatrix::<f64>::identity(n, n));
            a.view_mut((n, 0), (n, n)).copy_from(&(-m_inv * k_e));
            a.view_mut((n, n), (n, n)).copy_from(&(-m_inv * d_e));
            a
        }
    };
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    let eigs: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    let fastest = eigs
        .iter()
        .copied()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))?;
    if fastest.norm() == 0.0 {
        return Some(StepLimit {
            h_max: f64::INFINITY,
            fastest,
        });
    }
    // RK4's stability region reaches |z| ≈ 2.83 at most: bracket and bisect.
    let (mut lo, mut hi) = (0.0, 3.0 / (MARGIN * fastest.norm()));
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if stable(&eigs, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(StepLimit { h_max: lo, fastest })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_region_matches_its_known_boundary() {
        // Real axis: |R(−2.785…)| = 1; imaginary axis: |R(±2√2 i)| = 1.
        assert!(rk4_amplification(Complex::new(-2.78, 0.0)) < 1.0);
        assert!(rk4_amplification(Complex::new(-2.80, 0.0)) > 1.0);
        assert!(rk4_amplification(Complex::new(0.0, 2.8)) < 1.0);
        assert!(rk4_amplification(Complex::new(0.0, 2.9)) > 1.0);
    }
}
