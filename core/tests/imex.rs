//! The IMEX splitting ([`Imex`]) against closed forms: the stability function of SDIRK2,
//! L-stability, exact booking of the implicit part's dissipation, second order on a smooth
//! forced oscillator, a static equilibrium as a bit-exact fixed point, and the diagram's
//! composed linear part against a finite-difference Jacobian.

mod common;

use common::PositionMass;
use phorce_core::block::{Block, LinearPart, Workspace};
use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_core::integrators::{Imex, Integrator, Kick};
use phorce_core::port::Scalar;
use phorce_core::primitives::{Damper, EffortSource, Mass, Spring};
use phorce_core::simulation::Simulation;

const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// The stability function of Alexander's two-stage SDIRK (stiffly accurate, so `R = s₂`):
/// `R(z) = (1 + (1 − 2γ)z) / (1 − γz)²`, derived from its tableau
/// `A = [[γ, 0], [1 − γ, γ]]`, `b = (1 − γ, γ)`.
fn sdirk2(z: f64) -> f64 {
    (1.0 + (1.0 - 2.0 * GAMMA) * z) / (1.0 - GAMMA * z).powi(2)
}

/// A mass `m` on a 1-junction with a spring `k` (when given), a damper `c` (when given) and
/// a force `force(t)` (when given).
fn oscillator(m: f64, k: Option<f64>, c: Option<f64>, force: Option<fn(f64) -> f64>) -> Diagram {
    let mut b = DiagramBuilder::new();
    let mass = b.add("mass", Mass::scalar(m));
    let mut ports = vec![mass.port(Mass::PORT)];
    if let Some(k) = k {
        ports.push(b.add("spring", Spring::scalar(k)).port(Spring::PORT));
    }
    if let Some(c) = c {
        ports.push(b.add("damper", Damper::scalar(c)).port(Damper::PORT));
    }
    if let Some(f) = force {
        let s = b.add(
            "force",
            EffortSource::<Scalar, _>::new(1, move |t, y: &mut [f64]| y[0] = f(t)),
        );
        ports.push(s.port(phorce_core::port::PortDef::<_, Scalar>::new(0)));
    }
    b.one_junction("j", &ports);
    b.build().unwrap()
}

/// A mass on a damper, `ṗ = −(c/m) p`, fully declared: one step is two SDIRK2 steps of
/// `h/2`, `p₁ = R(λh/2)² p₀` with `λ = −c/m`, for `|λh|` from 10⁻² to 10¹²; `R → 0` as
/// `λh → −∞` (L-stability) so the stiff limit lands on the equilibrium.
#[test]
fn one_step_is_the_sdirk2_stability_function_and_l_stable() {
    for lh in [1e-2, 1.0, 1e2, 1e4, 1e8, 1e12] {
        let (m, c) = (2.0, 3.0);
        let h = lh * m / c;
        let mut sim = Simulation::new(
            oscillator(m, None, Some(c), None),
            Imex::default(),
            h,
            &[1.5],
        )
        .unwrap();
        sim.step().unwrap();
        let expected = 1.5 * sdirk2(-0.5 * lh).powi(2);
        let got = sim.state()[0];
        // Two linear solves of a 1×1 system whose right-hand sides are of the size of p₀:
        // a few ulps of p₀ (the result itself is far smaller for a stiff step).
        assert!(
            (got - expected).abs() <= 8.0 * f64::EPSILON * (expected.abs() + 1.5),
            "λh = {lh}: {got} vs {expected}"
        );
    }
    // R(z) ~ (1 − 2γ)/(γ²z): a million times the step, a million times less left.
    let r = |lh: f64| sdirk2(-0.5 * lh).powi(2);
    assert!(r(1e12) / r(1e6) < 1e-11);
}

/// A stiff mass-spring-damper (`ω = 10⁴ rad/s`, `ζ = 0.05`) at steps from `ωh = 0.1` to
/// `ωh = 10⁴`: the ledger's dissipation equals the storage the state lost, recomputed in
/// closed form `p²/2m + kx²/2` from the state (an independent value), to round-off, and it
/// never goes negative.
#[test]
fn the_implicit_dissipation_is_booked_exactly() {
    let (m, k): (f64, f64) = (1.0, 1e8);
    let c = 2.0 * 0.05 * (k * m).sqrt();
    let energy = |x: &[f64]| x[0] * x[0] / (2.0 * m) + 0.5 * k * x[1] * x[1];
    for wh in [0.1, 1.0, 10.0, 1e4] {
        let h = wh / (k / m).sqrt();
        let x0 = [3.0, 2e-4];
        let mut sim = Simulation::new(
            oscillator(m, Some(k), Some(c), None),
            Imex::default(),
            h,
            &x0,
        )
        .unwrap();
        let mut last = 0.0;
        for _ in 0..50 {
            sim.step().unwrap();
            let d = sim.ledger().row("damper").unwrap().dissipated;
            assert!(
                d >= last - 1e-15 * energy(&x0),
                "ωh = {wh}: dissipation fell"
            );
            last = d;
        }
        let lost = energy(&x0) - energy(sim.state());
        let booked = sim.ledger().dissipated();
        assert!(
            (booked - lost).abs() < 1e-13 * energy(&x0),
            "ωh = {wh}: booked {booked} vs lost {lost}"
        );
        // Only the damper dissipates; mass and spring book none.
        assert_eq!(sim.ledger().row("mass").unwrap().dissipated, 0.0);
        assert_eq!(sim.ledger().row("spring").unwrap().dissipated, 0.0);
    }
}

/// A mass-spring-damper pushed by a constant force `F` (`ω = 10 rad/s`, `ζ = 0.05`, 1 ms
/// steps, from rest towards the static deflection `F/k`): the force is in the implicit
/// part's constant forcing `c = f₀ − Lx₀`, whose work the implicit books count (`W` in
/// [`Imex`]'s `# Books`). The ledger closes to the splitting's quadrature error, which is of
/// second order (halving the step divides the residual by 3.5-4.5) and of the size
/// `(ωh)² = 1e-4` of the force's work or less (bound 1e-5; 5e-6 measured); the booked
/// dissipation is positive. Without the forcing's work in the books the residual is the
/// force's whole work through the implicit part.
#[test]
fn a_constant_force_s_work_is_in_the_implicit_books() {
    let (m, k, f): (f64, f64, f64) = (1.0, 100.0, 2.0);
    let c = 2.0 * 0.05 * (k * m).sqrt();
    let run = |h: f64| {
        let mut sim = Simulation::new(
            oscillator(m, Some(k), Some(c), Some(|_| 2.0)),
            Imex::default(),
            h,
            &[0.0, 0.0],
        )
        .unwrap();
        sim.run_for(1.0).unwrap();
        let work = f * sim.state()[1].abs();
        assert!(sim.ledger().row("damper").unwrap().dissipated > 0.0);
        (sim.ledger().residual(), work)
    };
    let (r1, work) = run(1e-3);
    let (r2, _) = run(0.5e-3);
    assert!(work > 0.5 * f * f / k, "the mass moved: {work}");
    assert!(r1.abs() < 1e-5 * work, "residual {r1} of {work}");
    let ratio = r1 / r2;
    assert!(
        (3.5..=4.5).contains(&ratio),
        "residual {r1} then {r2}: ratio {ratio}"
    );
}

/// A forced oscillator `m ẍ + k x = F sin(Ωt)` (smooth, not stiff) against its closed form:
/// the force is not declared (it is in the explicit kick), so the splitting is exercised;
/// halving the step divides the error at `t = 5 s` by about four (second order: at least
/// 3.5, and at most 4.5 so that a higher-order accident would fail too).
#[test]
fn second_order_on_a_smooth_forced_oscillator() {
    let (m, k, f, om): (f64, f64, f64, f64) = (1.0, 4.0, 1.0, 1.3);
    let w0 = (k / m).sqrt();
    let (x0, v0) = (0.2, -0.1);
    // x = A cos ω₀t + B sin ω₀t + X sin Ωt, X = F/(k − mΩ²).
    let amp = f / (k - m * om * om);
    let (a, b) = (x0, (v0 - amp * om) / w0);
    let exact = |t: f64| {
        let x = a * (w0 * t).cos() + b * (w0 * t).sin() + amp * (om * t).sin();
        let v = w0 * (-a * (w0 * t).sin() + b * (w0 * t).cos()) + amp * om * (om * t).cos();
        [m * v, x]
    };
    let error = |h: f64| {
        let d = oscillator(m, Some(k), None, Some(|t| (1.3 * t).sin()));
        let mut sim = Simulation::new(d, Imex::default(), h, &[m * v0, x0]).unwrap();
        sim.run_for(5.0).unwrap();
        let e = exact(sim.time());
        (sim.state()[0] - e[0])
            .abs()
            .max((sim.state()[1] - e[1]).abs())
    };
    let (e1, e2, e3) = (error(0.02), error(0.01), error(0.005));
    for ratio in [e1 / e2, e2 / e3] {
        assert!((3.5..4.5).contains(&ratio), "{e1:e} {e2:e} {e3:e}");
    }
}

/// A mass hanging on a spring under a constant force, at rest where `kx = F` holds exactly
/// in floating point (`F = 2`, `k = 4`, `x = 0.5`): a thousand stiff steps leave the state
/// bit for bit where it was.
#[test]
fn a_static_equilibrium_stays_put_bit_exactly() {
    let d = oscillator(1.0, Some(4.0), Some(0.5), Some(|_| 2.0));
    let x0 = [0.0, 0.5];
    let mut sim = Simulation::new(d, Imex::default(), 10.0, &x0).unwrap();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    assert_eq!(sim.state(), &x0);
}

/// The diagram's composed linear part of a fully linear diagram (mass, spring, damper with
/// feedthrough on a 1-junction, and a second damper on an exported port) equals its Jacobians by central differences of
/// the diagram's own derivative and output (exact for a linear system up to round-off).
#[test]
fn the_diagram_linear_part_is_its_jacobian() {
    let mut b = DiagramBuilder::new();
    let mass = b.add("mass", Mass::scalar(2.0));
    let spring = b.add("spring", Spring::scalar(30.0));
    let damper = b.add("damper", Damper::scalar(0.7));
    b.one_junction(
        "j",
        &[
            mass.port(Mass::PORT),
            spring.port(Spring::PORT),
            damper.port(Damper::PORT),
        ],
    );
    // An exported port with feedthrough: a second damper, flow in, force out.
    let free = b.add("free-damper", Damper::scalar(1.9));
    b.export("v", free.port(Damper::PORT));
    let d = b.build().unwrap();
    assert!(d.has_linear_part(), "every part declares");
    let (n, nu) = (d.state_dim(), 1);
    let mut buf = vec![0.0; LinearPart::len(n, nu)];
    let mut scratch = vec![0.0; d.linear_scratch_len().max(d.scratch_len())];
    d.linear_part(
        0.0,
        &[0.3, -0.1],
        LinearPart::split(&mut buf, n, nu),
        &mut scratch,
        &mut Workspace::none(),
    );
    let lp = LinearPart::split(&mut buf, n, nu);
    let x = [0.3, -0.1];
    let u = [0.4];
    let mut sc = vec![0.0; d.scratch_len()];
    let eps = 1e-6;
    for j in 0..n + nu {
        let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
        if j < n {
            xp[j] += eps;
            xm[j] -= eps;
        } else {
            up[0] += eps;
            um[0] -= eps;
        }
        let (mut fp, mut fm, mut yp, mut ym) = ([0.0; 2], [0.0; 2], [0.0], [0.0]);
        d.derivative(0.0, &xp, &up, &mut fp, &mut sc);
        d.derivative(0.0, &xm, &um, &mut fm, &mut sc);
        d.output(0.0, &xp, &up, &mut yp, &mut sc);
        d.output(0.0, &xm, &um, &mut ym, &mut sc);
        for i in 0..n {
            let fd = (fp[i] - fm[i]) / (2.0 * eps);
            let got = if j < n { lp.a[j * n + i] } else { lp.b[i] };
            assert!((fd - got).abs() < 1e-7 * fd.abs().max(1.0), "A/B[{i},{j}]");
        }
        let fd = (yp[0] - ym[0]) / (2.0 * eps);
        let got = if j < n { lp.c[j] } else { lp.d[0] };
        assert!((fd - got).abs() < 1e-7 * fd.abs().max(1.0), "C/D[{j}]");
    }
    // Q = diag(1/m, k): the storage p²/2m + kx²/2.
    assert_eq!(lp.q, &[0.5, 0.0, 0.0, 30.0]);
}

/// `ẋ = −x³`, a block that declares no linear part.
struct Cubic;

impl Block for Cubic {
    fn ports(&self) -> &[phorce_core::port::PortSpec] {
        &[]
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * x[0] * x[0]
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64], _s: &mut [f64]) {}
    fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = -x[0] * x[0] * x[0];
    }
    fn dissipation(&self, _t: f64, x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        x[0].powi(4)
    }
}

/// A system without a declared linear part is integrated by RK4: the same states bit for
/// bit, and the same books.
#[test]
fn without_a_linear_part_imex_is_rk4() {
    use phorce_core::integrators::Rk4;
    let mut a = Simulation::new(Cubic, Imex::default(), 0.1, &[0.9]).unwrap();
    let mut b = Simulation::new(Cubic, Rk4::default(), 0.1, &[0.9]).unwrap();
    a.run_for(3.0).unwrap();
    b.run_for(3.0).unwrap();
    assert_eq!(a.state(), b.state());
    assert_eq!(a.ledger().dissipated(), b.ledger().dissipated());
    assert_eq!(a.integrator().name(), "imex");
}

/// `linear_state_part` (what `Imex` reads) is `linear_part`'s `A` and `Q`, verified against
/// the finite-difference Jacobian above, with `B`, `C`, `D` left zero; the state of a part
/// that declares no linear part (`Cubic`, beside the oscillator of the test above) gives a
/// zero row and column, although its own field `−x³` has the slope `−3x² ≠ 0` there.
#[test]
fn the_state_part_is_the_linear_part_without_the_input_columns() {
    let mut b = DiagramBuilder::new();
    let cubic = b.add("cubic", Cubic);
    let mass = b.add("mass", Mass::scalar(2.0));
    let spring = b.add("spring", Spring::scalar(30.0));
    let damper = b.add("damper", Damper::scalar(0.7));
    b.one_junction(
        "j",
        &[
            mass.port(Mass::PORT),
            spring.port(Spring::PORT),
            damper.port(Damper::PORT),
        ],
    );
    let free = b.add("free-damper", Damper::scalar(1.9));
    b.export("v", free.port(Damper::PORT));
    let d = b.build().unwrap();
    let (n, nu) = (d.state_dim(), 1);
    assert_eq!(n, 3);
    let x = [0.8, 0.3, -0.1];
    // NaN: a composition that read scratch it did not write would show it.
    let mut scratch = vec![f64::NAN; d.linear_scratch_len()];
    let mut full = vec![0.0; LinearPart::len(n, nu)];
    let ws = &mut Workspace::none();
    d.linear_part(
        0.0,
        &x,
        LinearPart::split(&mut full, n, nu),
        &mut scratch,
        ws,
    );
    let mut state = vec![0.0; LinearPart::len(n, nu)];
    d.linear_state_part(
        0.0,
        &x,
        LinearPart::split(&mut state, n, nu),
        &mut scratch,
        ws,
    );
    let (f, s) = (
        LinearPart::split(&mut full, n, nu),
        LinearPart::split(&mut state, n, nu),
    );
    assert_eq!(f.a, s.a);
    assert_eq!(f.q, s.q);
    assert!(
        s.b.iter()
            .chain(s.c.iter())
            .chain(s.d.iter())
            .all(|v| *v == 0.0)
    );
    // The full part does have the input columns (the exported damper's feedthrough).
    assert_eq!(f.d, &[1.9]);
    // The cubic's state (index 0) is not in the declared part.
    let r = d.state_range(cubic);
    assert_eq!(r, 0..1);
    for k in 0..n {
        assert_eq!(s.a[k], 0.0, "column 0, row {k}");
        assert_eq!(s.a[k * n], 0.0, "row 0, column {k}");
    }
    // The oscillator's block is the one of the test above: A = [[−c/m, −k], [1/m, 0]] in
    // (p, x), here at rows and columns 1, 2.
    assert_eq!(s.a[n + 1], -0.7 / 2.0);
    assert_eq!(s.a[n + 2], 0.5);
    assert_eq!(s.a[2 * n + 1], -30.0);
}

/// A structure that grows between steps (a transformer whose modulus is the time, so the
/// coupling of `m2` and `k2` in `L` is zero at `t = 0`) gives the same step as an integrator
/// that sees the whole structure at its first step; without the new analysis the coupling
/// would leave the implicit solve for the explicit kick (a change of order `h²k₂/m₂ = 1e-2`
/// relative here). Both analyse the same structure, so they agree to round-off (1e-14 of the
/// state's scale, ~0.3).
#[test]
fn a_grown_structure_steps_as_a_fresh_one() {
    use phorce_core::block::observe_scratch_len;
    use phorce_core::diagram::Modulation;
    let mut b = DiagramBuilder::new();
    let m = b.add("m", Mass::scalar(2.0));
    let k = b.add("k", Spring::scalar(1e4));
    let c = b.add("c", Damper::scalar(3.0));
    b.one_junction(
        "v",
        &[
            m.port(Mass::PORT),
            k.port(Spring::PORT),
            c.port(Damper::PORT),
        ],
    );
    let m2 = b.add("m2", Mass::scalar(0.5));
    let k2 = b.add("k2", Spring::scalar(5e3));
    b.transformer(
        "t",
        k2.port(Spring::PORT),
        m2.port(Mass::PORT),
        Modulation::modulated(|ctx, mut t| t[(0, 0)] = 1e3 * ctx.t),
    );
    let d = b.build().unwrap();
    let h = 1e-3;
    let mut scratch = vec![0.0; observe_scratch_len(&d)];
    let x0 = [0.3, 0.01, -0.2, 0.02];
    let (mut grown, mut fresh) = (Imex::default(), Imex::default());
    grown.prepare(&d);
    fresh.prepare(&d);
    let mut x1 = x0;
    grown
        .step(
            &d,
            0.0,
            h,
            &mut x1,
            &[],
            &mut scratch,
            None,
            &mut Workspace::none(),
        )
        .unwrap();
    let (mut xa, mut xb) = (x1, x1);
    grown
        .step(
            &d,
            h,
            h,
            &mut xa,
            &[],
            &mut scratch,
            None,
            &mut Workspace::none(),
        )
        .unwrap();
    fresh
        .step(
            &d,
            h,
            h,
            &mut xb,
            &[],
            &mut scratch,
            None,
            &mut Workspace::none(),
        )
        .unwrap();
    for i in 0..4 {
        assert!(
            (xa[i] - xb[i]).abs() < 1e-14,
            "x[{i}]: {} vs {}",
            xa[i],
            xb[i]
        );
    }
    // The coupling acts at the second step: the transformer moves the second pair.
    assert!((xa[2] - x1[2]).abs() > 1e-6 || (xa[3] - x1[3]).abs() > 1e-6);
}

/// A damped pendulum `θ̇ = ω`, `ω̇ = −(g/l) sin θ − cω` that declares its damping as the
/// stiff linear part (`A = [[0, 1], [0, −c]]`, `Q = diag(0, 1)`) and, when `exact`, its first
/// row as exact (`θ̇ = ω` is `A`'s row and reads no input). It records the angle of every
/// derivative evaluation.
struct Pendulum {
    exact: bool,
    seen: std::sync::Arc<std::sync::Mutex<Vec<f64>>>,
}

impl Pendulum {
    const G_L: f64 = 9.81;
    const C: f64 = 2.0;

    fn new(exact: bool) -> Self {
        Self {
            exact,
            seen: std::sync::Arc::default(),
        }
    }
}

impl Block for Pendulum {
    fn ports(&self) -> &[phorce_core::port::PortSpec] {
        &[]
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * x[1] * x[1] + Self::G_L * (1.0 - x[0].cos())
    }
    fn output(&self, _t: f64, _x: &[f64], _u: &[f64], _y: &mut [f64], _s: &mut [f64]) {}
    fn derivative(&self, _t: f64, x: &[f64], _u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        self.seen.lock().unwrap().push(x[0]);
        dx[0] = x[1];
        dx[1] = -Self::G_L * x[0].sin() - Self::C * x[1];
    }
    fn dissipation(&self, _t: f64, x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        Self::C * x[1] * x[1]
    }
    fn has_linear_part(&self) -> bool {
        true
    }
    fn linear_part(
        &self,
        _t: f64,
        _x: &[f64],
        part: LinearPart<'_>,
        _s: &mut [f64],
        _ws: &mut Workspace,
    ) {
        part.a[2] = 1.0; // (0, 1), column-major
        part.a[3] = -Self::C;
        part.q[3] = 1.0;
    }
    fn exact_linear_rows(&self, rows: &mut [bool]) {
        if self.exact {
            rows[0] = true;
        }
    }
}

/// A row declared exact is held over the kick: its stages see one angle, bit for bit, at
/// every step, with either kick; and the declaration changes the result by round-off only
/// (`f_B` is zero there in exact arithmetic): after 200 steps both runs agree to 1e-13
/// relative, while the pendulum has moved (its damping is stiff, `c h = 100`).
#[test]
fn an_exact_row_is_held_over_the_kick() {
    let x0 = [0.0, 3.0];
    let h = 1e-2;
    for kick in [Kick::Heun, Kick::Rk4] {
        let imex = Imex::default().with_kick(kick);
        let mut sim = Simulation::new(Pendulum::new(true), imex, h, &x0).unwrap();
        let n = kick.stages();
        for step in 0..20 {
            sim.system().seen.lock().unwrap().clear();
            sim.step().unwrap();
            let seen = sim.system().seen.lock().unwrap().clone();
            // The first step evaluates f(x₀), then the kick's stages; the later ones start
            // where the last ended and carry f₀ from its kick.
            assert_eq!(
                seen.len(),
                n + usize::from(step == 0),
                "{kick:?}, step {step}"
            );
            let stages = &seen[seen.len() - n..];
            assert!(
                stages.iter().all(|t| t.to_bits() == stages[0].to_bits()),
                "{kick:?}, step {step}: kick angles {stages:?}"
            );
        }
    }
    let mut held = Simulation::new(Pendulum::new(true), Imex::default(), h, &x0).unwrap();
    let mut swing = 0.0_f64;
    for _ in 0..200 {
        held.step().unwrap();
        swing = swing.max(held.state()[0].abs());
    }
    let mut free = Simulation::new(Pendulum::new(false), Imex::default(), h, &x0).unwrap();
    for _ in 0..200 {
        free.step().unwrap();
    }
    let (a, b) = (held.state(), free.state());
    assert!(swing > 0.5, "the pendulum swung to {swing} rad");
    for i in 0..2 {
        assert!(
            (a[i] - b[i]).abs() <= 1e-13 * a[i].abs().max(1.0),
            "x[{i}]: {} vs {}",
            a[i],
            b[i]
        );
    }
}

/// One scalar port `p` of the causality `c` (the test blocks below).
fn scalar_port(c: phorce_core::port::Causality) -> &'static [phorce_core::port::PortSpec] {
    use phorce_core::port::{Causality, PortSpec};
    use std::sync::OnceLock;
    static FLOW_IN: OnceLock<Vec<PortSpec>> = OnceLock::new();
    static EFFORT_IN: OnceLock<Vec<PortSpec>> = OnceLock::new();
    let cell = match c {
        Causality::FlowIn => &FLOW_IN,
        _ => &EFFORT_IN,
    };
    cell.get_or_init(|| vec![PortSpec::of::<Scalar>("p", 1, c)])
}

/// A spring `ẋ = u` (flow in), `y = k x` (effort out) that declares its linear part
/// constant ([`Block::linear_part_is_constant`]); or, not `constant`, the stiffening spring
/// `y = k x (1 + x²)`, whose declared `C = k (1 + 3x²)` changes with `x`.
struct ConstSpring {
    k: f64,
    constant: bool,
}

impl Block for ConstSpring {
    fn ports(&self) -> &[phorce_core::port::PortSpec] {
        scalar_port(phorce_core::port::Causality::FlowIn)
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        let x2 = x[0] * x[0];
        if self.constant {
            0.5 * self.k * x2
        } else {
            self.k * (0.5 * x2 + 0.25 * x2 * x2)
        }
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y[0] = if self.constant {
            self.k * x[0]
        } else {
            self.k * x[0] * (1.0 + x[0] * x[0])
        };
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = u[0];
    }
    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        0.0
    }
    fn has_linear_part(&self) -> bool {
        true
    }
    fn linear_part(
        &self,
        _t: f64,
        x: &[f64],
        p: LinearPart<'_>,
        _s: &mut [f64],
        _w: &mut Workspace,
    ) {
        let c = if self.constant {
            self.k
        } else {
            self.k * (1.0 + 3.0 * x[0] * x[0])
        };
        p.b[0] = 1.0;
        p.c[0] = c;
        p.q[0] = c;
    }
    fn linear_part_is_constant(&self) -> bool {
        self.constant
    }
}

/// A spring whose rate gain is a function of its state, `ẋ = (1 + x²) u`, `y = k x`: its
/// declared linear part has the constant outputs `C = k` (and `D = 0`) of
/// [`Block::linear_output_is_constant`] and the changing `B = 1 + x²`.
struct GainSpring {
    k: f64,
}

impl Block for GainSpring {
    fn ports(&self) -> &[phorce_core::port::PortSpec] {
        scalar_port(phorce_core::port::Causality::FlowIn)
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * self.k * x[0] * x[0]
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y[0] = self.k * x[0];
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = (1.0 + x[0] * x[0]) * u[0];
    }
    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        0.0
    }
    fn has_linear_part(&self) -> bool {
        true
    }
    fn linear_part(
        &self,
        _t: f64,
        x: &[f64],
        p: LinearPart<'_>,
        _s: &mut [f64],
        _w: &mut Workspace,
    ) {
        p.b[0] = 1.0 + x[0] * x[0];
        p.c[0] = self.k;
        p.q[0] = self.k;
    }
    fn linear_output_is_constant(&self) -> bool {
        true
    }
}

/// A conductance `y = u / (c (1 + z²))` (effort in, flow out, feedthrough) whose coefficient
/// is its own state `z` (`ż = 0`), so its declared linear part (`D`) is not constant; with
/// `constant`, `z` is ignored (`y = u / c`) and the part declares itself constant.
struct Conductance {
    c: f64,
    constant: bool,
}

impl Conductance {
    fn gain(&self, z: f64) -> f64 {
        if self.constant {
            1.0 / self.c
        } else {
            1.0 / (self.c * (1.0 + z * z))
        }
    }
}

impl Block for Conductance {
    fn ports(&self) -> &[phorce_core::port::PortSpec] {
        scalar_port(phorce_core::port::Causality::EffortIn)
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn has_feedthrough(&self) -> bool {
        true
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y[0] = self.gain(x[0]) * u[0];
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = 0.0;
    }
    fn dissipation(&self, _t: f64, x: &[f64], u: &[f64], _s: &mut [f64]) -> f64 {
        self.gain(x[0]) * u[0] * u[0]
    }
    fn has_linear_part(&self) -> bool {
        true
    }
    fn linear_part(
        &self,
        _t: f64,
        x: &[f64],
        p: LinearPart<'_>,
        _s: &mut [f64],
        _w: &mut Workspace,
    ) {
        p.d[0] = self.gain(x[0]);
    }
    fn linear_part_is_constant(&self) -> bool {
        self.constant
    }
}

/// Adds `spring` as `spring-{name}` and a constant [`Conductance`] `c` as
/// `conductance-{name}` (in that order: their states follow each other), closed by the
/// feedback loop `loop-{name}`.
fn spring_loop<S: Block + 'static>(b: &mut DiagramBuilder, name: &str, spring: S, c: f64) {
    use phorce_core::port::PortDef;
    let s = b.add(format!("spring-{name}"), spring);
    let g = b.add(
        format!("conductance-{name}"),
        Conductance { c, constant: true },
    );
    b.feedback(
        format!("loop-{name}"),
        s.port(PortDef::<_, Scalar>::new(0)),
        g.port(PortDef::<_, Scalar>::new(0)),
    );
}

/// `A` then `Q` of `d`'s linear part at `x` (its state columns, [`Block::linear_state_part`],
/// whose `B`, `C` and `D` are scratch), composed with `ws` from scratch filled with NaN: a
/// composition that read scratch it did not write would show it.
fn state_part(d: &Diagram, x: &[f64], ws: &mut Workspace) -> Vec<f64> {
    let nx = d.state_dim();
    let mut part = vec![0.0; LinearPart::len(nx, 0)];
    let mut scratch = vec![f64::NAN; d.linear_scratch_len()];
    d.linear_state_part(
        0.0,
        x,
        LinearPart::split(&mut part, nx, 0),
        &mut scratch,
        ws,
    );
    let q = part.split_off(part.len() - nx * nx);
    part.truncate(nx * nx);
    part.extend(q);
    part
}

/// The unit columns a diagram's workspace keeps from one composition of the linear part to
/// the next give, at every state, the composition of a fresh workspace bit for bit, and the
/// closed forms: spring 1 on a conductance whose coefficient is a state (`ẋ₁ = −k₁x₁/(c₁(1 +
/// z²))`: its column meets a part that is not constant, so it is not kept), spring 2 through
/// a transformer modulated by `z` onto a constant conductance (`ẋ₂ = −m²k₂x₂/c₂`, `m = 1 + z`:
/// its column meets a two-port element, so it is not kept either), and a stiffening spring 3
/// on a constant conductance (`ẋ₃ = −k₃(1 + 3x₃²)x₃/c₃` linearised: its own `C` changes); and
/// spring 4 on a constant conductance (`ẋ₄ = −k₄x₄/c₄`: constant all the way, kept); and
/// spring 5 with the rate gain `1 + x₅²` on a constant conductance (`ẋ₅ = −(1 + x₅²)k₅x₅/c₅`:
/// its outputs are constant, so its column is kept, and its own row, `B = 1 + x₅²`, is
/// recomputed).
#[test]
fn the_kept_columns_of_the_linear_part_are_those_of_a_fresh_composition() {
    use phorce_core::diagram::Modulation;
    use phorce_core::port::PortDef;
    let (k1, c1, k2, c2) = (3.0, 2.0, 5.0, 4.0);
    let mut b = DiagramBuilder::new();
    let spring = |k: f64, constant: bool| ConstSpring { k, constant };
    let s1 = b.add("spring-1", spring(k1, true));
    let g1 = b.add(
        "conductance-1",
        Conductance {
            c: c1,
            constant: false,
        },
    );
    let s2 = b.add("spring-2", spring(k2, true));
    let (k3, c3) = (7.0, 0.5);
    spring_loop(&mut b, "3", spring(k3, false), c3);
    let (k4, c4) = (2.0, 8.0);
    spring_loop(&mut b, "4", spring(k4, true), c4);
    let g2 = b.add(
        "conductance-2",
        Conductance {
            c: c2,
            constant: true,
        },
    );
    b.feedback(
        "loop-1",
        s1.port(PortDef::<_, Scalar>::new(0)),
        g1.port(PortDef::<_, Scalar>::new(0)),
    );
    b.transformer(
        "lever",
        s2.port(PortDef::<_, Scalar>::new(0)),
        g2.port(PortDef::<_, Scalar>::new(0)),
        Modulation::modulated(move |ctx, mut out| out[(0, 0)] = 1.0 + ctx.state(g1)[0]),
    );
    let (k5, c5) = (3.0, 6.0);
    spring_loop(&mut b, "5", GainSpring { k: k5 }, c5);
    let d = b.build().unwrap();
    assert!(
        !d.workspace().is_none(),
        "a constant part: the diagram keeps columns"
    );
    let nx = d.state_dim();
    let compose = |x: &[f64], ws: &mut Workspace| state_part(&d, x, ws);
    let mut kept = d.workspace();
    for z in [0.0, 0.5, -1.5, 2.0] {
        // State (x₁, z, x₂, x₃, ·, x₄, ·, ·) in the order the parts were added (springs 3 and
        // 4 and their conductances before conductance 2); the conductances' states are their
        // coefficients.
        let x3 = 0.2 * z;
        let x5 = 0.4 * z - 0.1;
        let x = [0.3, z, -0.7, x3, 0.0, 0.1 * z, 0.0, 0.0, x5, 0.0];
        let a = compose(&x, &mut kept);
        assert_eq!(
            a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            compose(&x, &mut d.workspace())
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            "z = {z}"
        );
        let m = 1.0 + z;
        let want1 = -k1 / (c1 * (1.0 + z * z));
        let want2 = -m * m * k2 / c2;
        assert!(
            (a[0] - want1).abs() <= 1e-15 * want1.abs(),
            "z = {z}: {} vs {want1}",
            a[0]
        );
        assert!(
            (a[2 * nx + 2] - want2).abs() <= 1e-15 * want2.abs().max(1.0),
            "z = {z}: {} vs {want2}",
            a[2 * nx + 2]
        );
        let want3 = -k3 * (1.0 + 3.0 * x3 * x3) / c3;
        assert!(
            (a[3 * nx + 3] - want3).abs() <= 1e-15 * want3.abs(),
            "z = {z}: {} vs {want3}",
            a[3 * nx + 3]
        );
        assert_eq!(a[5 * nx + 5], -k4 / c4, "z = {z}");
        let want5 = -(1.0 + x5 * x5) * k5 / c5;
        assert!(
            (a[8 * nx + 8] - want5).abs() <= 1e-15 * want5.abs(),
            "z = {z}: {} vs {want5}",
            a[8 * nx + 8]
        );
    }
}

/// The same through a diagram of two such pendulums: the diagram marks each part's exact row
/// at its offset, and the kick holds both angles, bit for bit.
#[test]
fn a_diagram_declares_its_parts_exact_rows() {
    let (a, b) = (Pendulum::new(true), Pendulum::new(true));
    let (seen_a, seen_b) = (a.seen.clone(), b.seen.clone());
    let mut builder = DiagramBuilder::new();
    builder.add("a", a);
    builder.add("b", b);
    let d = builder.build().unwrap();
    let mut rows = vec![false; 4];
    d.exact_linear_rows(&mut rows);
    assert_eq!(rows, [true, false, true, false]);
    let mut sim = Simulation::new(d, Imex::default(), 1e-2, &[0.0, 3.0, 0.0, -2.0]).unwrap();
    for step in 0..100 {
        seen_a.lock().unwrap().clear();
        seen_b.lock().unwrap().clear();
        sim.step().unwrap();
        for seen in [&seen_a, &seen_b] {
            let seen = seen.lock().unwrap();
            let n = Imex::default().kick().stages();
            assert_eq!(seen.len(), n + usize::from(step == 0), "step {step}");
            let kick = &seen[seen.len() - n..];
            assert!(
                kick.iter().all(|t| t.to_bits() == kick[0].to_bits()),
                "step {step}: kick angles {kick:?}"
            );
        }
    }
}

/// When every column of the parts with a constant linear part is kept (or zero), a
/// composition does not re-evaluate those parts' matrices: a stiffening spring (its own `C`
/// changes, so its column is not kept) on a constant conductance beside a constant spring on
/// a constant conductance (kept). Composed again and again with one workspace, each time from
/// scratch filled with NaN (so that a matrix read without being written shows), the part is
/// the fresh composition's bit for bit and the closed forms `−k₃(1 + 3x₃²)/c₃` and
/// `−k₄/c₄`.
#[test]
fn a_composition_with_every_constant_column_kept_skips_the_constant_parts() {
    let (k3, c3, k4, c4) = (7.0, 0.5, 2.0, 8.0);
    let mut b = DiagramBuilder::new();
    spring_loop(
        &mut b,
        "3",
        ConstSpring {
            k: k3,
            constant: false,
        },
        c3,
    );
    spring_loop(
        &mut b,
        "4",
        ConstSpring {
            k: k4,
            constant: true,
        },
        c4,
    );
    let d = b.build().unwrap();
    let nx = d.state_dim();
    assert_eq!(
        nx, 4,
        "the springs' elongations and the conductances' coefficients"
    );
    let compose = |x: &[f64], ws: &mut Workspace| state_part(&d, x, ws);
    let mut kept = d.workspace();
    for x3 in [0.1, -0.4, 0.7, 0.2] {
        let x = [x3, 0.0, 0.3, 0.0];
        let a = compose(&x, &mut kept);
        let bits = |v: &[f64]| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&a),
            bits(&compose(&x, &mut d.workspace())),
            "x₃ = {x3}"
        );
        let want3 = -k3 * (1.0 + 3.0 * x3 * x3) / c3;
        assert!(
            (a[0] - want3).abs() <= 1e-15 * want3.abs(),
            "x₃ = {x3}: {} vs {want3}",
            a[0]
        );
        assert_eq!(a[2 * nx + 2], -k4 / c4, "x₃ = {x3}");
    }
}

/// A diagram's linear part is constant when every declaring part's is and no element is a
/// two-port (even a constant transformer counts, conservatively): constant springs on constant conductances (with a part that declares none
/// beside them) are; a stiffening spring, or a transformer, makes it not.
#[test]
fn a_diagram_is_constant_when_its_parts_are_and_nothing_is_modulated() {
    use phorce_core::diagram::Modulation;
    use phorce_core::port::PortDef;
    let p = PortDef::<_, Scalar>::new(0);
    let build = |stiffening: bool, lever: bool| {
        let mut b = DiagramBuilder::new();
        let s = b.add(
            "spring",
            ConstSpring {
                k: 2.0,
                constant: !stiffening,
            },
        );
        let g = b.add(
            "conductance",
            Conductance {
                c: 1.0,
                constant: true,
            },
        );
        b.add("cubic", Cubic);
        if lever {
            b.transformer(
                "lever",
                s.port(p),
                g.port(PortDef::<_, Scalar>::new(0)),
                Modulation::constant(&nalgebra::DMatrix::from_element(1, 1, 2.0)),
            );
        } else {
            b.feedback("loop", s.port(p), g.port(PortDef::<_, Scalar>::new(0)));
        }
        b.build().unwrap()
    };
    assert!(build(false, false).linear_part_is_constant());
    assert!(!build(true, false).linear_part_is_constant());
    assert!(!build(false, true).linear_part_is_constant());
    assert!(
        !Pendulum::new(true).linear_part_is_constant(),
        "the default"
    );
}

/// A workspace keeps the columns of the diagram it was used with: used with another diagram of
/// the same shape (here constant springs of other stiffnesses: every column is kept) it
/// composes that diagram's linear part, not the first one's.
#[test]
fn a_workspace_used_with_another_diagram_keeps_none_of_the_first_one_s_columns() {
    use phorce_core::port::PortDef;
    let build = |k: f64| {
        let mut b = DiagramBuilder::new();
        let s = b.add("spring", ConstSpring { k, constant: true });
        let g = b.add(
            "conductance",
            Conductance {
                c: 2.0,
                constant: true,
            },
        );
        b.feedback(
            "loop",
            s.port(PortDef::<_, Scalar>::new(0)),
            g.port(PortDef::<_, Scalar>::new(0)),
        );
        b.build().unwrap()
    };
    let compose = |d: &Diagram, ws: &mut Workspace| {
        let nx = d.state_dim();
        let mut part = vec![0.0; LinearPart::len(nx, 0)];
        // NaN: a composition that read scratch it did not write would show it.
        let mut scratch = vec![f64::NAN; d.linear_scratch_len()];
        d.linear_state_part(
            0.0,
            &[0.1, 0.0],
            LinearPart::split(&mut part, nx, 0),
            &mut scratch,
            ws,
        );
        part[0]
    };
    let (a, b) = (build(3.0), build(5.0));
    let mut ws = a.workspace();
    assert_eq!(compose(&a, &mut ws), -1.5);
    assert_eq!(compose(&b, &mut ws), -2.5, "b with a's workspace");
    assert_eq!(compose(&a, &mut ws), -1.5, "and a again");
}

/// A diagram all of whose columns a workspace keeps (spring 5 with the rate gain `1 + x₅²`
/// and a constant spring 4, each on a constant conductance, and a constant spring 6 on a
/// mass whose inertia `μ(p) = m(1 + p²)` depends on its position): from the second
/// composition on, the constant parts' rows and `Q` blocks come from the workspace and only
/// spring 5's and the mass's rows are recomputed. `A` and `Q` are those of a fresh workspace
/// bit for bit and the closed forms `ẋ₅ = −(1 + x₅²)k₅x₅/c₅`, `ẋ₄ = −k₄x₄/c₄`, the
/// oscillator `ṗ = v`, `v̇ = −k₆x₆/μ(p)`, `ẋ₆ = v` (the position's column zero, as a rigid
/// body's), `Q = diag(k₅, 0, k₄, 0, k₆, 0, μ(p))`, at states where the gain and `p` change.
#[test]
fn a_workspace_that_keeps_every_column_composes_the_fresh_linear_part() {
    use phorce_core::port::PortDef;
    let (k5, c5, k4, c4, k6, m) = (3.0, 6.0, 2.0, 8.0, 5.0, 0.5);
    let mut b = DiagramBuilder::new();
    spring_loop(&mut b, "5", GainSpring { k: k5 }, c5);
    spring_loop(
        &mut b,
        "4",
        ConstSpring {
            k: k4,
            constant: true,
        },
        c4,
    );
    let s6 = b.add(
        "spring-6",
        ConstSpring {
            k: k6,
            constant: true,
        },
    );
    let mass = b.add("mass", PositionMass::new(m));
    b.feedback(
        "loop-6",
        s6.port(PortDef::<_, Scalar>::new(0)),
        mass.port(PortDef::<_, Scalar>::new(0)),
    );
    let d = b.build().unwrap();
    let nx = d.state_dim();
    assert_eq!(nx, 7);
    // `A` and `Q` apart, from scratch filled with NaN (`state_part`).
    let compose = |x: &[f64], ws: &mut Workspace| {
        let mut a = state_part(&d, x, ws);
        let q = a.split_off(nx * nx);
        (a, q)
    };
    let mut kept = d.workspace();
    for x5 in [0.0, 0.5, -1.5, 2.0] {
        // (x₅, ·, x₄, ·, x₆, p, v).
        let p = 0.7 * x5 - 0.2;
        let x = [x5, 0.0, 0.3, 0.0, -0.1, p, 0.4];
        let (a, q) = compose(&x, &mut kept);
        let fresh = compose(&x, &mut d.workspace());
        let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            (bits(&a), bits(&q)),
            (bits(&fresh.0), bits(&fresh.1)),
            "x₅ = {x5}"
        );
        let want5 = -(1.0 + x5 * x5) * k5 / c5;
        assert!(
            (a[0] - want5).abs() <= 1e-15 * want5.abs(),
            "x₅ = {x5}: {} vs {want5}",
            a[0]
        );
        assert_eq!(a[2 * nx + 2], -k4 / c4, "x₅ = {x5}");
        let mu = m * (1.0 + p * p);
        // Column-major: entry (i, j) at j nx + i; x₆ is state 4, p state 5, v state 6.
        assert_eq!(a[6 * nx + 5], 1.0, "x₅ = {x5}: ṗ = v");
        assert_eq!(a[6 * nx + 4], 1.0, "x₅ = {x5}: ẋ₆ = v");
        let want_v = -k6 / mu;
        assert!(
            (a[4 * nx + 6] - want_v).abs() <= 1e-15 * want_v.abs(),
            "x₅ = {x5}: {} vs {want_v}",
            a[4 * nx + 6]
        );
        let mut want_q = vec![0.0; nx * nx];
        want_q[0] = k5;
        want_q[2 * nx + 2] = k4;
        want_q[4 * nx + 4] = k6;
        want_q[6 * nx + 6] = mu;
        assert_eq!(q, want_q, "x₅ = {x5}");
        assert_eq!(
            a.iter().filter(|v| **v != 0.0).count(),
            5,
            "x₅ = {x5}: the springs' own rates and the oscillator's three entries"
        );
    }
}

/// A spring through a lever modulated by the time (`m = 1 + t`) onto a constant conductance:
/// the spring's column is not kept (the two-port joins two declaring parts) and is not zero,
/// so each composition evaluates the modulus anew, `ẋ = −m²k x/c` at every `t` with one
/// workspace and one scratch (the scratch NaN at first: a modulus left unevaluated would
/// show). The conductance's own column is zero (its state is not read when `constant`).
#[test]
fn a_column_that_is_not_kept_is_composed_with_this_state_s_modulus() {
    use phorce_core::diagram::Modulation;
    use phorce_core::port::PortDef;
    let (k, c) = (3.0, 2.0);
    let mut b = DiagramBuilder::new();
    let s = b.add("spring", ConstSpring { k, constant: true });
    let r = b.add("conductance", Conductance { c, constant: true });
    b.transformer(
        "lever",
        s.port(PortDef::<_, Scalar>::new(0)),
        r.port(PortDef::<_, Scalar>::new(0)),
        Modulation::modulated(|ctx, mut out| out[(0, 0)] = 1.0 + ctx.t),
    );
    let d = b.build().unwrap();
    // The spring's deflection, then the conductance's (unread) state.
    assert_eq!(d.state_dim(), 2);
    let mut ws = d.workspace();
    let mut scratch = vec![f64::NAN; d.linear_scratch_len()];
    for t in [0.0, 0.5, 2.0, 0.5] {
        let mut part = vec![0.0; LinearPart::len(2, 0)];
        d.linear_state_part(
            t,
            &[0.3, 0.7],
            LinearPart::split(&mut part, 2, 0),
            &mut scratch,
            &mut ws,
        );
        let m = 1.0 + t;
        let want = -m * m * k / c;
        assert!(
            (part[0] - want).abs() <= 1e-15 * want.abs(),
            "t = {t}: {} vs {want}",
            part[0]
        );
        assert_eq!(&part[1..4], &[0.0; 3], "t = {t}: the rest of A");
    }
}
