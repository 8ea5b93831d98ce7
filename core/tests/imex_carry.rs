//! [`Imex`]'s carried `f₀`: a step that starts where the last one ended takes `f₀` from that
//! step's kick (`f(x_lin, u') + L(x₀ − x_lin) + B(u − u')`) instead of evaluating the field
//! at `x₀`. When it does, that it is `f(x₀, u)` to round-off for a linear system whose inputs
//! change at every step (the `B` term), and that on a nonlinear one it moves the result by
//! much less than the method's own error, at second order.

mod common;

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use phorce_core::block::{Block, LinearPart, Workspace, observe_scratch_len};
use phorce_core::diagram::Diagram;
use phorce_core::integrators::{Imex, Integrator, Kick, Rk4};
use phorce_core::port::{Causality, PortSpec, Scalar};
use phorce_core::simulation::Simulation;

/// A unit mass on a spring `k` and a damper `c`, pushed by the force at its port: state
/// `(p, v)`, `ṗ = v`, `v̇ = −k p − c v + u`, `y = v`. Its declared linear part is the whole
/// field (`A`, `B = [0; 1]`, `C = [0, 1]`, `Q = diag(k, 1)`); `evaluated` counts the
/// evaluations of its field.
struct Oscillator {
    k: f64,
    c: f64,
    evaluated: Arc<AtomicUsize>,
}

impl Block for Oscillator {
    fn ports(&self) -> &[PortSpec] {
        static PORTS: OnceLock<Vec<PortSpec>> = OnceLock::new();
        PORTS.get_or_init(|| vec![PortSpec::of::<Scalar>("f", 1, Causality::EffortIn)])
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * (self.k * x[0] * x[0] + x[1] * x[1])
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y[0] = x[1];
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        self.evaluated.fetch_add(1, Ordering::Relaxed);
        dx[0] = x[1];
        dx[1] = -self.k * x[0] - self.c * x[1] + u[0];
    }
    fn dissipation(&self, _t: f64, x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        self.c * x[1] * x[1]
    }
    fn has_linear_part(&self) -> bool {
        true
    }
    fn linear_part(
        &self,
        _t: f64,
        _x: &[f64],
        p: LinearPart<'_>,
        _s: &mut [f64],
        _w: &mut Workspace,
    ) {
        // Column-major 2 × 2 A, 2 × 1 B, 1 × 2 C, 2 × 2 Q.
        p.a[1] = -self.k;
        p.a[2] = 1.0;
        p.a[3] = -self.c;
        p.b[1] = 1.0;
        p.c[1] = 1.0;
        p.q[0] = self.k;
        p.q[3] = 1.0;
    }
    fn linear_part_is_constant(&self) -> bool {
        true
    }
    fn exact_linear_rows(&self, rows: &mut [bool]) {
        rows[0] = true;
    }
}

fn oscillator() -> (Oscillator, Arc<AtomicUsize>) {
    let evaluated = Arc::new(AtomicUsize::new(0));
    let block = Oscillator {
        k: 40.0,
        c: 0.5,
        evaluated: Arc::clone(&evaluated),
    };
    (block, evaluated)
}

/// The first step evaluates `f(x₀)` and the kick's stages (two, Heun's); each later step
/// that starts where the last ended carries `f₀` (the kick's evaluations only), also when its
/// input changed; a state moved between steps is evaluated afresh, and so is the step after
/// [`Imex::field_changed`].
#[test]
fn a_step_that_starts_where_the_last_ended_carries_f0() {
    let (block, evaluated) = oscillator();
    let mut sim = Simulation::new(block, Imex::default(), 1e-2, &[0.1, 0.0]).unwrap();
    let count = |sim: &mut Simulation<Oscillator, Imex>| {
        let before = evaluated.load(Ordering::Relaxed);
        sim.step().unwrap();
        evaluated.load(Ordering::Relaxed) - before
    };
    let n = Kick::Heun.stages();
    assert_eq!(n, 2);
    assert_eq!(count(&mut sim), n + 1, "the first step");
    for s in 0..5 {
        sim.set_input(&[0.3 * s as f64]).unwrap();
        assert_eq!(count(&mut sim), n, "step {s}: carried, with a new input");
    }
    sim.state_mut()[1] += 0.25;
    assert_eq!(count(&mut sim), n + 1, "the state was moved");
    assert_eq!(count(&mut sim), n, "carried again");
    sim.integrator_mut().field_changed();
    assert_eq!(count(&mut sim), n + 1, "the field changed");
    assert_eq!(count(&mut sim), n, "carried again");
}

/// For a linear system (the field is its declared linear part) the carried
/// `f₀ = f(x_lin, u') + L(x₀ − x_lin) + B(u − u')` is `f(x₀, u)`: 300 steps with the input
/// changed at every step (`u = sin 3t`, held over each step) give the states of the same
/// steps with `f₀` evaluated at every step (a `prepare` before each) to round-off: 1e-13
/// relative to the state's scale (measured: 7.5e-16 of 0.24). With the `B` term removed
/// they differ by 2.7e-7 (the kick makes up for the stale input, to the splitting's
/// accuracy), which the bound refuses.
#[test]
fn the_carried_f0_of_a_linear_system_is_f_of_x0() {
    let h = 1e-2;
    let run = |fresh: bool| {
        let (block, evaluated) = oscillator();
        let mut imex = Imex::default();
        imex.prepare(&block);
        let mut ws = block.workspace();
        let mut scratch = vec![0.0; observe_scratch_len(&block)];
        let mut x = [0.2, -0.1];
        for s in 0..300 {
            if fresh {
                imex.prepare(&block);
            }
            let t = s as f64 * h;
            let u = [(3.0 * t).sin()];
            imex.step(&block, t, h, &mut x, &u, &mut scratch, None, &mut ws)
                .unwrap();
        }
        (x, evaluated.load(Ordering::Relaxed))
    };
    let ((carried, n_carried), (fresh, n_fresh)) = (run(false), run(true));
    let n = Kick::Heun.stages();
    assert_eq!(n_fresh, (n + 1) * 300);
    assert_eq!(n_carried, n + 1 + n * 299);
    let scale = fresh.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(scale > 1e-3, "the oscillator is driven: {fresh:?}");
    let moved = common::max_abs_diff(&carried, &fresh);
    println!("carried against fresh: {moved:.3e} of {scale:.3e}");
    assert!(moved < 1e-13 * scale, "{carried:?} vs {fresh:?}");
}

/// The position mass (`common::PositionMass`, `μ(p) = 1 + p²`) on a spring and a damper,
/// driven by `sin t` (the diagram of `imex_reuse.rs`), at `t = 4 s` against RK4 at a step 64
/// times smaller (whose own error is some 1e-10 here): with `f₀` carried, `imex` stays second
/// order (halving the step divides the error by 3.5 to 4.5), and it differs from the same
/// steps with `f₀` evaluated at every step by less than a hundredth of that error (measured:
/// 0.21 %, 0.13 %, 0.07 %: the expansion's remainder is of higher order), and not by nothing
/// (the carry is exercised).
#[test]
fn carrying_f0_keeps_second_order_on_a_nonlinear_system() {
    let nonlinear = || common::position_mass_on_spring(9.0, 0.4, f64::sin).0;
    let x0 = [0.6, 0.0, 0.2];
    let reference = {
        let mut sim = Simulation::new(nonlinear(), Rk4::default(), 0.05 / 64.0, &x0).unwrap();
        sim.run_for(4.0).unwrap();
        sim.state().to_vec()
    };
    let error = |x: &[f64]| common::max_abs_diff(x, &reference);
    let run = |h: f64, fresh: bool| {
        let d: Diagram = nonlinear();
        let mut imex = Imex::default();
        imex.prepare(&d);
        let mut ws = d.workspace();
        let mut scratch = vec![0.0; observe_scratch_len(&d)];
        let mut x = x0;
        let steps = (4.0 / h).round() as usize;
        for s in 0..steps {
            if fresh {
                imex.prepare(&d);
            }
            imex.step(
                &d,
                s as f64 * h,
                h,
                &mut x,
                &[],
                &mut scratch,
                None,
                &mut ws,
            )
            .unwrap();
        }
        x
    };
    let hs = [0.05, 0.025, 0.0125];
    let carried: Vec<f64> = hs.iter().map(|&h| error(&run(h, false))).collect();
    for w in carried.windows(2) {
        let ratio = w[0] / w[1];
        assert!((3.5..4.5).contains(&ratio), "errors {carried:?}");
    }
    for (&h, &e) in hs.iter().zip(&carried) {
        let (c, fresh) = (run(h, false), run(h, true));
        let moved = common::max_abs_diff(&c, &fresh);
        println!("h = {h}: error {e:.3e}, carried against fresh {moved:.3e}");
        assert!(
            moved > 0.0 && moved < 0.01 * e,
            "h = {h}: {moved:e} of {e:e}"
        );
    }
}
