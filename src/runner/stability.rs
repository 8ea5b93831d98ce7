//! Is the physics step small enough? The plant's fastest modes against RK4's stability region,
//! and the sampled controller's loop against the unit circle.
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
//! (the rigid robot: `M q̈ = −K_e q − D_e q̇`). Its state matrix `A` (`4n×4n`, or `2n×2n` for the rigid robot; `n` joints) has
//! eigenvalues `λ`; RK4 is stable for a mode when `|R(hλ)| ≤ 1`, with its stability function
//! `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24` (Hairer & Wanner, *Solving ODEs II*, sec. IV.2).
//! The limit `h_max` is the largest `h` with `|R(m h λ)| ≤ 1` for every `λ`, found by
//! bisection, with a margin `m` ([`MARGIN`]) for the configuration dependence of `M(q)` along
//! the run. A step beyond `h_max` is refused or subdivided to `period / ⌈period / h_max⌉`.
//!
//! With `simulation.integrator = "imex"` (core's Strang splitting [`phorce_core::integrators::Imex`]
//! on the same diagram) the joint springs and dampers, the rotors and the links' inertia
//! (the blocks' declared linear parts) are integrated by an L-stable implicit method and set
//! no limit: the limit comes from the explicit part alone, the contact, the linearisation
//! above with `K = D = 0` (the motors are then free, `λ = 0`). `K_e, D_e` have rank one, so
//! that part has one mode, `ẍ = −ω²x − c ẋ` with `ω² = k_e J_n M⁻¹J_nᵀ`,
//! `c = d_e J_n M⁻¹J_nᵀ`. The splitting holds the step-start acceleration
//! `a₀ = −ω²x₀ − cẋ₀` in `A(h/2)`, which moves the position with the current velocity
//! (`x += τẋ + τ²a₀/2`, `ẋ += τa₀`, exact for SDIRK2 of order 2), and gives the kick
//! `B(h)` at frozen position the change `−ω²(x − x₀) − c(ẋ − ẋ₀)`: with `w = ẋ − ẋ₀`,
//! `w ← R(−ch) w − hφ(−ch) ω²(x − x₀)`, with the kick's stability function `R` and weight
//! on a constant forcing `φ` (`phorce_core::integrators::Kick::amplification`; Heun's
//! method, `R(z) = 1 + z + z²/2`, `φ(z) = 1 + z/2`, unless its damping of this mode would be
//! off by more than [`KICK_DAMPING_TOLERANCE`], then RK4's: [`imex_kick`]).
//! One step is a linear map `S(h)` of `(x₀, ẋ₀)` (`split_radius`
//! composes it), and the limit is the largest `h` with spectral radius `ρ(S(m h)) ≤ 1`
//! (undamped: `hω ≤ 2`, the Störmer–Verlet bound; without stiffness: `ch(1 + R(−ch)) ≤ 4`,
//! `ch ≤ 2` with Heun's kick, 2.47 with RK4's). Why the explicit part alone: the joint springs and
//! dampers are integrated by an A-stable method, and no mode of the coupled plant sees more
//! explicit stiffness than this one (with mass-normalised modes `φ_i`,
//! `Σ_i (J_nφ_i)² = J_n M⁻¹J_nᵀ`); the joint springs attach the heavier motors to the links,
//! which slows the contact mode, so the bound is conservative. `tests/imex.rs` checks it on
//! a 1e7 N/m wall: stable below the limit and at 1.5 times it (and up to 24 times),
//! diverging at 48 times.
//!
//! The sampled controller adds a second limit that no physics step can lift: its impedance
//! acts on the state sampled at the controller rate and holds its force over the period, so
//! the discrete damping `D h/m` of the fastest task-space mode must stay below 2 (see
//! [`sampled_loop`]); the runner refuses a scenario whose loop is unstable at `q0`.
//!
//! # Allocation
//! Setup only (a dense eigenvalue problem).

use nalgebra::{Complex, DMatrix, DVector, DefaultAllocator, Dim, Matrix6, OVector, Vector3};
use phorce_dynamics::algorithms::{ReferenceFrame, crba, frame_jacobian};
use phorce_dynamics::{FlexibleJointModel, FrameId, JointAllocator, RobotData, RobotModel};

use phorce_core::integrators::Kick;

use super::diagram::Integrator;

/// Safety factor on the eigenvalues: `M(q)` changes along a run, so the step must be stable
/// for modes up to 10 % faster than those at `q0`.
pub const MARGIN: f64 = 1.1;

/// The fastest modes of the plant at `q0` and the RK4 step limit they imply.
#[derive(Clone, Debug, PartialEq)]
pub struct StepLimit {
    /// The largest stable RK4 step, with [`MARGIN`] \[s\].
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

/// The step limit of the plant (flexible when `flexible` is given; rigid with `M(q0) + B`
/// for an `armature` `B`) at `q0`, with a contact of stiffness `k_e` and damping `d_e` along
/// `normal` at `frame`, for any number of joints.
///
/// `None` when the mass matrix or the eigenvalues cannot be computed (non-finite data).
pub fn step_limit<D: Dim>(
    rigid: &RobotModel<D>,
    flexible: Option<&FlexibleJointModel<D>>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    contact: (f64, f64),
    normal: Vector3<f64>,
) -> Option<StepLimit>
where
    DefaultAllocator: JointAllocator<D>,
{
    rk4_limit(rigid, flexible, None, frame, q0, contact, normal)
}

/// [`step_limit`] with the rigid joints' `armature` on `M(q0)`'s diagonal.
///
/// `None` also when the eigenvalue iteration does not converge (faer's `EvdError`).
fn rk4_limit<D: Dim>(
    rigid: &RobotModel<D>,
    flexible: Option<&FlexibleJointModel<D>>,
    armature: Option<&[f64]>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    contact: (f64, f64),
    normal: Vector3<f64>,
) -> Option<StepLimit>
where
    DefaultAllocator: JointAllocator<D>,
{
    let (m, jn) = mass_and_normal_jacobian(rigid, armature, frame, q0, normal)?;
    let jtj = &jn * jn.transpose();
    let (k_e, d_e) = (contact.0 * &jtj, contact.1 * &jtj);
    let m_inv = m.try_inverse()?;
    let n = q0.len();
    let a = match flexible {
        Some(f) => {
            let k = diagonal(f.stiffness().iter().copied());
            let d = f
                .damping()
                .map_or_else(|| DMatrix::zeros(n, n), |d| diagonal(d.iter().copied()));
            let b_inv = diagonal(f.motor_inertia().iter().map(|b| 1.0 / b));
            // State (q, θ, q̇, θ̇).
            let mut a = DMatrix::<f64>::zeros(4 * n, 4 * n);
            a.view_mut((0, 2 * n), (2 * n, 2 * n))
                .copy_from(&DMatrix::<f64>::identity(2 * n, 2 * n));
            a.view_mut((2 * n, 0), (n, n))
                .copy_from(&(-&m_inv * (&k + &k_e)));
            a.view_mut((2 * n, n), (n, n)).copy_from(&(&m_inv * &k));
            a.view_mut((2 * n, 2 * n), (n, n))
                .copy_from(&(-&m_inv * (&d + &d_e)));
            a.view_mut((2 * n, 3 * n), (n, n)).copy_from(&(&m_inv * &d));
            a.view_mut((3 * n, 0), (n, n)).copy_from(&(&b_inv * &k));
            a.view_mut((3 * n, n), (n, n)).copy_from(&(-&b_inv * &k));
            a.view_mut((3 * n, 2 * n), (n, n)).copy_from(&(&b_inv * &d));
            a.view_mut((3 * n, 3 * n), (n, n))
                .copy_from(&(-&b_inv * &d));
            a
        }
        None => {
            let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
            a.view_mut((0, n), (n, n))
                .copy_from(&DMatrix::<f64>::identity(n, n));
            a.view_mut((n, 0), (n, n)).copy_from(&(-&m_inv * &k_e));
            a.view_mut((n, n), (n, n)).copy_from(&(-&m_inv * &d_e));
            a
        }
    };
    if !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    // faer's Schur (QR) iteration returns `EvdError::NoConvergence` at its iteration limit;
    // nalgebra's `complex_eigenvalues` has no limit and can loop on a matrix it cannot reduce
    // (one such QR hung the sampled loop's check, which now uses no eigensolver).
    let eigs: Vec<Complex<f64>> = faer::Mat::<f64>::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
        .eigenvalues()
        .ok()?;
    let fastest = eigs
        .iter()
        .copied()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))?;
    Some(largest_stable_step(fastest, |h| stable(&eigs, h)))
}

/// The diagonal matrix of `entries` (outside the generic functions: their allocator bounds
/// would shadow `DMatrix`'s own).
fn diagonal(entries: impl ExactSizeIterator<Item = f64>) -> DMatrix<f64> {
    DMatrix::from_diagonal(&DVector::from_iterator(entries.len(), entries))
}

/// `M(q0) + diag(armature)` and the normal row `J_n = nᵀJ_v(q0)` of the contact frame, as a
/// column.
fn mass_and_normal_jacobian<D: Dim>(
    rigid: &RobotModel<D>,
    armature: Option<&[f64]>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    normal: Vector3<f64>,
) -> Option<(DMatrix<f64>, DVector<f64>)>
where
    DefaultAllocator: JointAllocator<D>,
{
    let n = q0.len();
    let mut data = RobotData::new(rigid);
    let mut m = DMatrix::from_column_slice(n, n, crba(rigid, &mut data, q0).ok()?.as_slice());
    // The rigid drives' armature is link inertia too (`M(q0) + diag(a)`).
    for (i, a) in armature.unwrap_or(&[]).iter().enumerate() {
        m[(i, i)] += a;
    }
    let jac = frame_jacobian(rigid, &mut data, q0, frame, ReferenceFrame::WorldAligned).ok()?;
    let jv = DMatrix::from_fn(3, n, |r, c| jac[(r, c)]);
    Some((m, (normal.transpose() * jv).transpose()))
}

/// The largest `h` with `stable(h)`, by bisection from `3 / (MARGIN |λ|)` (beyond RK4's
/// region, which reaches `|z| ≈ 2.83`; doubled while still stable, as the splitting's region
/// can be larger); no limit when the fastest mode is `λ = 0`.
fn largest_stable_step(fastest: Complex<f64>, stable: impl Fn(f64) -> bool) -> StepLimit {
    if fastest.norm() == 0.0 {
        return StepLimit {
            h_max: f64::INFINITY,
            fastest,
        };
    }
    let (mut lo, mut hi) = (0.0, 3.0 / (MARGIN * fastest.norm()));
    while stable(hi) && hi < 1e3 {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    StepLimit { h_max: lo, fastest }
}

/// The spectral radius of the splitting's step map `S(h)` on the contact mode `(ω², c)`
/// with the kick `kick`.
fn split_radius_with(kick: Kick, omega2: f64, c: f64, h: f64) -> f64 {
    let (r, phi) = kick.amplification(-c * h);
    // One split step of (x₀, ẋ₀), column by column (see the module's documentation).
    let step = |x0: f64, v0: f64| {
        let a0 = -omega2 * x0 - c * v0;
        let (x1, v1) = (x0 + 0.5 * h * v0 + 0.125 * h * h * a0, v0 + 0.5 * h * a0);
        let v2 = v0 + r * (v1 - v0) - h * phi * omega2 * (x1 - x0);
        (x1 + 0.5 * h * v2 + 0.125 * h * h * a0, v2 + 0.5 * h * a0)
    };
    let ((a, c1), (b, d)) = (step(1.0, 0.0), step(0.0, 1.0));
    let s = nalgebra::Matrix2::new(a, b, c1, d);
    let (tr, det) = (s.trace(), s.determinant());
    let disc = tr * tr - 4.0 * det;
    if disc >= 0.0 {
        0.5 * (tr.abs() + disc.sqrt())
    } else {
        det.abs().sqrt()
    }
}

/// The step limit of the plant integrated by `integrator` (for [`Integrator::Rk4`]:
/// [`step_limit`]; for [`Integrator::Imex`], rigid or flexible: the explicit part's contact
/// mode, see the module's documentation, with Heun's kick, the default; the runner takes
/// [`imex_limit`] with the kick [`imex_kick`] chooses; the links' inertia is declared
/// implicit in both).
///
/// `None` when the mass matrix or the eigenvalues cannot be computed (non-finite data).
pub fn step_limit_for<D: Dim>(
    integrator: Integrator,
    rigid: &RobotModel<D>,
    flexible: Option<&FlexibleJointModel<D>>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    contact: (f64, f64),
    normal: Vector3<f64>,
) -> Option<StepLimit>
where
    DefaultAllocator: JointAllocator<D>,
{
    step_limit_of_robot(
        integrator, rigid, flexible, None, frame, q0, contact, normal,
    )
}

/// [`step_limit_for`] with the rigid joints' `armature` (the drives' reflected rotor
/// inertia, on `M(q0)`'s diagonal).
///
/// `None` when the mass matrix or the eigenvalues cannot be computed (non-finite data).
#[allow(clippy::too_many_arguments)]
pub fn step_limit_of_robot<D: Dim>(
    integrator: Integrator,
    rigid: &RobotModel<D>,
    flexible: Option<&FlexibleJointModel<D>>,
    armature: Option<&[f64]>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    contact: (f64, f64),
    normal: Vector3<f64>,
) -> Option<StepLimit>
where
    DefaultAllocator: JointAllocator<D>,
{
    if integrator == Integrator::Rk4 {
        return rk4_limit(rigid, flexible, armature, frame, q0, contact, normal);
    }
    let mode = contact_mode(rigid, armature, frame, q0, contact, normal)?;
    Some(imex_limit(mode, Kick::default()))
}

/// The explicit part's contact mode under `imex` at `q0`: `(ω², c)` with
/// `ω² = k_e J_n M⁻¹J_nᵀ`, `c = d_e J_n M⁻¹J_nᵀ` (the module's documentation); `None` for
/// non-finite data.
#[allow(clippy::too_many_arguments)]
pub fn contact_mode<D: Dim>(
    rigid: &RobotModel<D>,
    armature: Option<&[f64]>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    contact: (f64, f64),
    normal: Vector3<f64>,
) -> Option<(f64, f64)>
where
    DefaultAllocator: JointAllocator<D>,
{
    let (m, jn) = mass_and_normal_jacobian(rigid, armature, frame, q0, normal)?;
    let inv_mass = jn.dot(&m.cholesky()?.solve(&jn));
    let (omega2, c) = (contact.0 * inv_mass, contact.1 * inv_mass);
    (omega2.is_finite() && c.is_finite()).then_some((omega2, c))
}

/// The largest relative error per step of the kick's damping of the contact mode that lets
/// the runner take Heun's kick: the kick multiplies the contact velocity by `R(−ch)` where
/// the exact flow gives `e^{−ch}` (the module's documentation).
pub const KICK_DAMPING_TOLERANCE: f64 = 1e-4;

/// The kick the runner gives `imex` for the contact mode `(ω², c)` at the step `h`: Heun's
/// (two field evaluations) when its damping factor `R(−ch)` is within
/// [`KICK_DAMPING_TOLERANCE`] of `e^{−ch}` relative (Heun's error is `(ch)³/6` to leading
/// order: `ch ≤ 0.084`; an undamped contact, `c = 0`, has none), else RK4's, whose error
/// there is `(ch)⁵/120` (on a stiff damped wall at 1 ms, Heun's kick put the impact's peak
/// force 7 % below RK4 at 50 µs, RK4's 0.4 % above: `tests/imex.rs`).
pub fn imex_kick((_, c): (f64, f64), h: f64) -> Kick {
    let z = -c * h;
    let exact = z.exp();
    let (r, _) = Kick::Heun.amplification(z);
    if (r - exact).abs() <= KICK_DAMPING_TOLERANCE * exact {
        Kick::Heun
    } else {
        Kick::Rk4
    }
}

/// The `imex` step limit of the contact mode `(ω², c)` with the kick `kick`.
pub fn imex_limit((omega2, c): (f64, f64), kick: Kick) -> StepLimit {
    // The roots of λ² + cλ + ω² = 0; the faster one.
    let disc = c * c - 4.0 * omega2;
    let fastest = if disc >= 0.0 {
        Complex::new(-0.5 * (c + disc.sqrt()), 0.0)
    } else {
        Complex::new(-0.5 * c, 0.5 * (-disc).sqrt())
    };
    largest_stable_step(fastest, |h| {
        split_radius_with(kick, omega2, c, MARGIN * h) <= 1.0 + 1e-9
    })
}

/// The sampled controller's impedance loop at `q0`: the spectral radius of one controller
/// period of the plant under the held task-space force `F = −K_x Δx − D_x ẋ`.
///
/// # Math
/// Over a period `h` the controller holds `F_k = −K_x e_k − D_x ė_k` (zero-order hold) and
/// the end effector, with the plant's task-space inverse inertia `A = J M_p⁻¹ Jᵀ` at `q0`
/// (`M_p = M(q0) + B`: the armature of rigid drives, or the rotors of flexible joints, which
/// move with the links below the joint resonance), moves exactly as a mass under a constant
/// force:
///
/// ```text
/// e_{k+1} = e_k + h ė_k + ½h² A F_k,   ė_{k+1} = ė_k + h A F_k,
/// Φ = [I − ½h²AK_x   hI − ½h²AD_x;  −hAK_x   I − hAD_x]
/// ```
///
/// (12×12). The loop is stable when the spectral radius `ρ(Φ) ≤ 1`. For one mode of mass
/// `m`, stiffness `K` and damping `D` (`a = h²K/m`, `b = hD/m`) the 2×2 block has trace
/// `2 − a/2 − b` and determinant `1 − b + a/2`, and Jury's conditions reduce to
/// `b < 2` and `a < 2b`: the discrete damping `D h/m` must stay below 2 (without a spring,
/// `ė_{k+1} = (1 − D h/m) ė_k`); a critically damped spring (`D = 2√(Km)`) needs `ω h < 1`
/// (`ω² = K/m`). `D_x` is the one the controller designs at
/// `q0` (critical damping from its own inertia model, which the runner gives the plant's:
/// `M(q0) + B` with the rotors or the armature, `phorce_control::ControlledRobot`).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledLoop {
    /// `ρ(Φ)`.
    pub spectral_radius: f64,
    /// The largest eigenvalue of `h A D_x` (the discrete damping `D h / m` of the fastest
    /// mode; `< 2` is necessary).
    pub discrete_damping: f64,
}

/// The sampled loop of [`SampledLoop`] for the plant's task-space inverse inertia
/// `inverse_inertia` (`A`), the stiffness `stiffness` (`K_x`), the damping `damping` (`D_x`)
/// and the controller period `h` \[s\]; `None` for non-finite data.
pub fn sampled_loop(
    inverse_inertia: &Matrix6<f64>,
    stiffness: &Matrix6<f64>,
    damping: &Matrix6<f64>,
    h: f64,
) -> Option<SampledLoop> {
    let ak = inverse_inertia * stiffness;
    let ad = inverse_inertia * damping;
    let i = Matrix6::<f64>::identity();
    let mut phi = DMatrix::<f64>::zeros(12, 12);
    phi.view_mut((0, 0), (6, 6))
        .copy_from(&(i - ak * (0.5 * h * h)));
    phi.view_mut((0, 6), (6, 6))
        .copy_from(&(i * h - ad * (0.5 * h * h)));
    phi.view_mut((6, 0), (6, 6)).copy_from(&(-ak * h));
    phi.view_mut((6, 6), (6, 6)).copy_from(&(i - ad * h));
    if !phi.iter().all(|v| v.is_finite()) {
        return None;
    }
    let spectral_radius = gelfand_radius(phi);
    // The eigenvalues of `h Λ⁻¹ D` are real and non-negative (a product of a positive
    // definite and a positive semi-definite matrix), so the largest is its spectral radius.
    let discrete_damping = gelfand_radius(DMatrix::from_column_slice(6, 6, (ad * h).as_slice()));
    Some(SampledLoop {
        spectral_radius,
        discrete_damping,
    })
}

/// The spectral radius `ρ(A) = lim ‖Aᵏ‖^(1/k)` (Gelfand's formula), from `k = 2⁶⁴` by repeated
/// squaring with the scale kept apart in a logarithm (`A^(2ʲ) = e^(c_j) A_j`, `A_j` normalised
/// before each squaring, so nothing overflows). No eigensolver: nalgebra's QR iteration does
/// not terminate on some defective matrices of this loop (the one-period map without a
/// spring has a Jordan block at 1), and a step check must never hang. The estimate
/// approaches `ρ` from above; its error is `ln(κ)/2⁶⁴` for a matrix whose powers grow like
/// `κ ρᵏ` (polynomially in `k` for Jordan blocks), far below round-off.
fn gelfand_radius(mut a: DMatrix<f64>) -> f64 {
    let mut log_scale = 0.0;
    for _ in 0..64 {
        let s = a.norm();
        if s == 0.0 {
            return 0.0;
        }
        a /= s;
        a = &a * &a;
        log_scale = 2.0 * (log_scale + s.ln());
    }
    let s = a.norm();
    if s == 0.0 {
        return 0.0;
    }
    ((log_scale + s.ln()) / 2f64.powi(64)).exp()
}

/// The task-space inverse inertia `J M⁻¹ Jᵀ` of `frame` at `q0` (world-aligned Jacobian),
/// with `extra` added to `M(q0)`'s diagonal (an armature, or the rotors of flexible joints);
/// `None` when `M` is not positive definite or the data are not finite.
pub fn task_inverse_inertia<D: Dim>(
    rigid: &RobotModel<D>,
    frame: FrameId,
    q0: &OVector<f64, D>,
    extra: Option<&[f64]>,
) -> Option<Matrix6<f64>>
where
    DefaultAllocator: JointAllocator<D>,
{
    let n = q0.len();
    let mut data = RobotData::new(rigid);
    let mut m = DMatrix::from_column_slice(n, n, crba(rigid, &mut data, q0).ok()?.as_slice());
    for (i, a) in extra.unwrap_or(&[]).iter().enumerate() {
        m[(i, i)] += a;
    }
    let jac = frame_jacobian(rigid, &mut data, q0, frame, ReferenceFrame::WorldAligned).ok()?;
    let j = DMatrix::from_fn(6, n, |r, c| jac[(r, c)]);
    let m_inv_jt = m.cholesky()?.solve(&j.transpose());
    let a = &j * m_inv_jt;
    let out = Matrix6::from_fn(|r, c| 0.5 * (a[(r, c)] + a[(c, r)]));
    out.iter().all(|v| v.is_finite()).then_some(out)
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

    /// One mode of mass `m`, stiffness `K`, damping `D`: Jury's conditions give stability
    /// exactly for `D h/m < 2` (and `h²K/m < 2 D h/m`), the closed form of the module docs.
    #[test]
    fn the_sampled_loop_is_stable_exactly_below_the_discrete_damping_bound() {
        let (m, h) = (2e-4, 1e-3);
        let diag = |v: f64| Matrix6::from_diagonal_element(v);
        for (b, stable) in [(1.9, true), (1.99, true), (2.01, false), (2.2, false)] {
            // Critically damped: b = hD/m = 2ωh, a = h²K/m = (ωh)² < 2b.
            let omega = b / (2.0 * h);
            let (k, d) = (omega * omega * m, b * m / h);
            let l = sampled_loop(&diag(1.0 / m), &diag(k), &diag(d), h).unwrap();
            assert!((l.discrete_damping - b).abs() < 1e-9, "{l:?}");
            assert_eq!(l.spectral_radius < 1.0, stable, "b = {b}: {l:?}");
        }
        // No spring: the velocity contracts by |1 − Dh/m|, the position is marginal (ρ = 1).
        let l = sampled_loop(&diag(1.0 / m), &diag(0.0), &diag(2.5 * m / h), h).unwrap();
        assert!((l.spectral_radius - 1.5).abs() < 1e-9, "{l:?}");
        let l = sampled_loop(&diag(1.0 / m), &diag(0.0), &diag(0.5 * m / h), h).unwrap();
        assert!((l.spectral_radius - 1.0).abs() < 1e-9, "{l:?}");
    }

    /// The runner's kick: Heun's for an undamped contact and for a damping rate whose
    /// `(ch)³/6` is below the tolerance (`ch = 0.05`: 2.1e-5), RK4's above it (`ch = 0.2`:
    /// Heun's factor 0.82 against `e^{−0.2}` = 0.8187, 1.6e-3 off).
    #[test]
    fn the_kick_is_heun_s_unless_its_contact_damping_would_be_off() {
        assert_eq!(imex_kick((1e4, 0.0), 1e-3), Kick::Heun);
        assert_eq!(imex_kick((1e4, 50.0), 1e-3), Kick::Heun);
        assert_eq!(imex_kick((1e4, 200.0), 1e-3), Kick::Rk4);
        assert_eq!(imex_kick((0.0, 200.0), 1e-4), Kick::Heun, "a smaller step");
    }

    #[test]
    fn the_split_region_has_its_known_edges() {
        // Undamped: the Störmer–Verlet bound hω = 2, whatever the kick (it sees no damping).
        for kick in [Kick::Heun, Kick::Rk4] {
            assert!(split_radius_with(kick, 1.0, 0.0, 1.99) <= 1.0 + 1e-12);
            assert!(split_radius_with(kick, 1.0, 0.0, 2.01) > 1.0);
        }
        // Without stiffness the velocity's factor is 1 − (z/2)(1 + R(−z)), z = ch, which
        // reaches −1 at z(1 + R(−z)) = 4: for Heun's R(−z) = 1 − z + z²/2 at z = 2 exactly
        // (z(1 + R) − 4 = (z − 2)(z²/2 + 2)); for RK4's between 2.46 (3.96) and 2.48 (4.04).
        assert!(split_radius_with(Kick::Heun, 0.0, 1.0, 1.99) <= 1.0 + 1e-12);
        assert!(split_radius_with(Kick::Heun, 0.0, 1.0, 2.01) > 1.0);
        assert!(split_radius_with(Kick::Rk4, 0.0, 1.0, 2.46) <= 1.0 + 1e-12);
        assert!(split_radius_with(Kick::Rk4, 0.0, 1.0, 2.48) > 1.0);
    }
}
