//! A diagram is `Clone`: clones share the (immutable) blocks, each simulation keeps its own
//! state and workspace, so two clones simulate independently and each equals the original.
//! And a diagram hands each part its own typed workspace (`Block::workspace`).

use phorce_core::block::{Block, Workspace};
use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_core::integrators::Rk4;
use phorce_core::port::{Causality, PortDef, PortSpec, Scalar};
use phorce_core::primitives::{Damper, Mass, Spring};
use phorce_core::simulation::Simulation;

/// A hardening spring `H = ½kx² + ¼cx⁴` (effort `kx + cx³` out for the flow in) that keeps
/// `x²` in a workspace of its own between the parts of one evaluation, and checks that the
/// workspace it is given is its own (the `id` it was created with) or none.
struct HardeningSpring {
    id: u32,
    k: f64,
    c: f64,
    ports: Vec<PortSpec>,
}

/// The spring's workspace: its owner and how often it was used.
struct SpringWork {
    owner: u32,
    uses: u64,
}

impl HardeningSpring {
    const PORT: PortDef<HardeningSpring, Scalar> = PortDef::new(0);

    fn new(id: u32, k: f64, c: f64) -> Self {
        Self {
            id,
            k,
            c,
            ports: vec![PortSpec::of::<Scalar>("end", 1, Causality::FlowIn)],
        }
    }

    /// The effort `kx + cx³`, counting a use of `ws` when it is the spring's own; panics on
    /// another spring's workspace (what the test checks the diagram never does).
    fn effort(&self, x: f64, ws: &mut Workspace) -> f64 {
        if let Some(w) = ws.get_mut::<SpringWork>() {
            assert_eq!(
                w.owner, self.id,
                "spring {} got another's workspace",
                self.id
            );
            w.uses += 1;
        }
        self.k * x + self.c * x * x * x
    }
}

impl Block for HardeningSpring {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        1
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * self.k * x[0] * x[0] + 0.25 * self.c * x[0].powi(4)
    }
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64], s: &mut [f64]) {
        self.output_in(t, x, u, y, s, &mut Workspace::none());
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = u[0];
    }
    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _s: &mut [f64]) -> f64 {
        0.0
    }
    fn workspace(&self) -> Workspace {
        Workspace::new(SpringWork {
            owner: self.id,
            uses: 0,
        })
    }
    fn output_in(
        &self,
        _t: f64,
        x: &[f64],
        _u: &[f64],
        y: &mut [f64],
        _s: &mut [f64],
        ws: &mut Workspace,
    ) {
        y[0] = self.effort(x[0], ws);
    }
}

/// Two masses on hardening springs to the ground, one damped, the other with a second,
/// linear spring in parallel.
fn diagram() -> Diagram {
    let mut b = DiagramBuilder::new();
    let m1 = b.add("m1", Mass::scalar(1.5));
    let m2 = b.add("m2", Mass::scalar(0.7));
    let s1 = b.add("s1", HardeningSpring::new(1, 40.0, 300.0));
    let s2 = b.add("s2", HardeningSpring::new(2, 25.0, 150.0));
    let s12 = b.add("s12", Spring::scalar(10.0));
    let d = b.add("d", Damper::scalar(0.4));
    b.one_junction(
        "v1",
        &[
            m1.port(Mass::PORT),
            s1.port(HardeningSpring::PORT),
            d.port(Damper::PORT),
        ],
    );
    b.one_junction(
        "v2",
        &[
            m2.port(Mass::PORT),
            s2.port(HardeningSpring::PORT),
            s12.port(Spring::PORT),
        ],
    );
    b.build().expect("a valid diagram")
}

/// The states of `sim` after each of `steps` steps, and the ledger's supplied/dissipated
/// energies at the end.
fn trajectory(d: Diagram, x0: &[f64], steps: usize) -> (Vec<Vec<f64>>, Vec<(f64, f64)>) {
    let mut sim = Simulation::new(d, Rk4::default(), 1e-3, x0).unwrap();
    let mut xs = Vec::with_capacity(steps);
    for _ in 0..steps {
        sim.step().unwrap();
        xs.push(sim.state().to_vec());
    }
    let books = sim
        .ledger()
        .rows()
        .iter()
        .map(|r| (r.supplied.iter().sum(), r.dissipated))
        .collect();
    (xs, books)
}

#[test]
fn two_clones_simulate_independently_and_equal_the_original() {
    let original = diagram();
    let (a, b) = (original.clone(), original.clone());
    // State: p1, p2, x_s1, x_s2, x_s12 (the damper has none).
    let xa = [0.3, -0.1, 0.05, -0.02, 0.01];
    let xb = [-0.2, 0.4, -0.08, 0.03, 0.0];
    // The clones run at the same time on two threads, the original after them on each state.
    let (ra, rb) = std::thread::scope(|s| {
        let ha = s.spawn(|| trajectory(a, &xa, 2000));
        let hb = s.spawn(|| trajectory(b, &xb, 2000));
        (ha.join().unwrap(), hb.join().unwrap())
    });
    let oa = trajectory(original.clone(), &xa, 2000);
    let ob = trajectory(original, &xb, 2000);
    assert_eq!(ra, oa, "clone a differs from the original");
    assert_eq!(rb, ob, "clone b differs from the original");
    // They moved, and differently (the comparison is not between two rest states).
    assert_ne!(ra.0.last(), rb.0.last());
    assert_ne!(ra.0[0], ra.0[1999]);
}

#[test]
fn a_diagram_hands_each_part_its_own_workspace() {
    let d = diagram();
    let mut ws = d.workspace();
    assert!(
        !ws.is_none(),
        "a part declares a workspace, so the diagram has one"
    );
    let x = [0.3, -0.1, 0.05, -0.02, 0.01];
    let mut dx = [0.0; 5];
    let mut scratch = vec![0.0; d.scratch_len()];
    // Each spring asserts that it is given its own workspace; the results equal the plain
    // evaluation (where each part gets none).
    d.derivative_in(0.0, &x, &[], &mut dx, &mut scratch, &mut ws);
    let mut plain = [0.0; 5];
    d.derivative(0.0, &x, &[], &mut plain, &mut scratch);
    assert_eq!(dx, plain);
    assert_eq!(d.storage_in(&x, &mut ws), d.storage(&x));
    // Without a part that declares one, a diagram needs no workspace.
    let mut b = DiagramBuilder::new();
    let m = b.add("m", Mass::scalar(1.0));
    let k = b.add("k", Spring::scalar(1.0));
    b.feedback("c", m.port(Mass::PORT), k.port(Spring::PORT));
    assert!(b.build().unwrap().workspace().is_none());
}

/// What the modulated transformer below counts: workspaces created, evaluations with its own
/// workspace and evaluations without one.
#[derive(Default)]
struct Counts {
    created: std::sync::atomic::AtomicUsize,
    own: std::sync::atomic::AtomicUsize,
    without: std::sync::atomic::AtomicUsize,
}

/// The modulation's workspace (a marker).
struct RatioWork;

/// A mass on a spring through a transformer whose ratio `2 + 0.5 x_spring` is a function of
/// the state; with `counts`, the ratio is [`Modulation::modulated_with`] and counts how it is
/// evaluated, without, plain [`Modulation::modulated`] with the same ratio.
fn levered(counts: Option<std::sync::Arc<Counts>>) -> Diagram {
    use phorce_core::diagram::Modulation;
    use std::sync::atomic::Ordering::Relaxed;
    let mut b = DiagramBuilder::new();
    let m = b.add("m", Mass::scalar(0.8));
    let k = b.add("k", Spring::scalar(30.0));
    let ratio = move |x: &[f64]| 2.0 + 0.5 * x[0];
    let modulus = match counts {
        Some(c) => {
            let made = c.clone();
            Modulation::modulated_with(
                move || {
                    made.created.fetch_add(1, Relaxed);
                    Workspace::new(RatioWork)
                },
                move |ctx, ws: &mut Workspace, mut t| {
                    let counter = if ws.get_mut::<RatioWork>().is_some() {
                        &c.own
                    } else {
                        &c.without
                    };
                    counter.fetch_add(1, Relaxed);
                    t[(0, 0)] = ratio(ctx.state(k));
                },
            )
        }
        None => Modulation::modulated(move |ctx, mut t| t[(0, 0)] = ratio(ctx.state(k))),
    };
    b.transformer("lever", k.port(Spring::PORT), m.port(Mass::PORT), modulus);
    b.build().expect("a valid diagram")
}

/// A simulation creates its system's workspace once and passes it to every evaluation, with
/// RK4 and with IMEX (whose linear part evaluates the moduli too): the modulation never runs
/// without its workspace, and the trajectory is the one of the same ratio without a
/// workspace. The plain methods give it none (the counter can fail).
#[test]
fn a_simulation_passes_its_workspace_to_every_evaluation() {
    use phorce_core::integrators::{Imex, Integrator};
    use std::sync::Arc;
    use std::sync::atomic::Ordering::Relaxed;
    fn run<I: Integrator>(d: Diagram, integrator: I) -> Vec<f64> {
        // State: the mass's momentum, the spring's elongation.
        let mut sim = Simulation::new(d, integrator, 1e-3, &[0.2, 0.05]).unwrap();
        sim.run_for(0.5).unwrap();
        sim.state().to_vec()
    }
    for imex in [false, true] {
        let counts = Arc::new(Counts::default());
        let d = levered(Some(counts.clone()));
        let (with, plain) = if imex {
            (run(d, Imex::default()), run(levered(None), Imex::default()))
        } else {
            (run(d, Rk4::default()), run(levered(None), Rk4::default()))
        };
        assert_eq!(
            with, plain,
            "imex {imex}: the workspace changed the trajectory"
        );
        assert_ne!(with, [0.2, 0.05], "imex {imex}: it moved");
        assert_eq!(
            counts.created.load(Relaxed),
            1,
            "imex {imex}: one workspace"
        );
        assert_eq!(
            counts.without.load(Relaxed),
            0,
            "imex {imex}: always passed"
        );
        // RK4's four stages per step; the kick's stages under imex (its f₀ is carried).
        let stages = if imex {
            Imex::default().kick().stages()
        } else {
            4
        };
        assert!(
            counts.own.load(Relaxed) >= 500 * stages,
            "imex {imex}: evaluated each stage"
        );
    }
    let counts = Arc::new(Counts::default());
    let d = levered(Some(counts.clone()));
    let (mut dx, mut scratch) = ([0.0; 2], vec![0.0; d.scratch_len()]);
    d.derivative(0.0, &[0.2, 0.05], &[], &mut dx, &mut scratch);
    assert_eq!(counts.without.load(Relaxed), 1);
}

/// A modulation computed in a part's workspace ([`Modulation::modulated_in_part`]) is given
/// that part's workspace at every evaluation through the diagram's workspace (the closure
/// finds the spring's `SpringWork`, with its owner), the derivative is the
/// one of the same ratio without a workspace, and a handle that is not one of the diagram's
/// blocks is refused at build, naming the element.
#[test]
fn a_modulation_in_a_part_s_workspace_shares_it() {
    use phorce_core::diagram::Modulation;
    let build = |shared: bool| {
        let mut b = DiagramBuilder::new();
        let m = b.add("m", Mass::scalar(0.8));
        let k = b.add("k", HardeningSpring::new(7, 30.0, 5.0));
        let ratio = move |x: &[f64]| 2.0 + 0.5 * x[0];
        let modulus = if shared {
            Modulation::modulated_in_part(k, move |ctx, ws: &mut Workspace, mut t| {
                let w = ws.get_mut::<SpringWork>().expect("the spring's workspace");
                assert_eq!(w.owner, 7, "the spring's, not another part's");
                t[(0, 0)] = ratio(ctx.state(k));
            })
        } else {
            Modulation::modulated(move |ctx, mut t| t[(0, 0)] = ratio(ctx.state(k)))
        };
        b.transformer(
            "lever",
            k.port(HardeningSpring::PORT),
            m.port(Mass::PORT),
            modulus,
        );
        b.build().expect("a valid diagram")
    };
    let (shared, plain) = (build(true), build(false));
    let x = [0.2, 0.05];
    let (mut dx, mut want) = ([0.0; 2], [0.0; 2]);
    let mut scratch = vec![0.0; shared.scratch_len()];
    let mut ws = shared.workspace();
    for _ in 0..3 {
        shared.derivative_in(0.0, &x, &[], &mut dx, &mut scratch, &mut ws);
    }
    plain.derivative(0.0, &x, &[], &mut want, &mut scratch);
    assert_eq!(dx, want);
    // A handle of another builder (its third block) is not a block of this diagram.
    let mut other = DiagramBuilder::new();
    let _ = other.add("a", Mass::scalar(1.0));
    let _ = other.add("b", Mass::scalar(1.0));
    let stray = other.add("c", Mass::scalar(1.0));
    let mut b = DiagramBuilder::new();
    let m = b.add("m", Mass::scalar(0.8));
    let k = b.add("k", Spring::scalar(30.0));
    b.transformer(
        "lever",
        k.port(Spring::PORT),
        m.port(Mass::PORT),
        Modulation::modulated_in_part(stray, |_ctx, _ws: &mut Workspace, mut t| t[(0, 0)] = 1.0),
    );
    let err = match b.build() {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a stray handle was accepted"),
    };
    assert!(err.contains("lever") && err.contains("2 blocks"), "{err}");
}

/// `Diagram::part_workspace`: the workspace the diagram hands a part (the one its own
/// evaluations used), for each part by its handle; none in a workspace that is not a
/// diagram's with as many parts.
#[test]
fn a_part_s_workspace_is_the_one_the_diagram_hands_it() {
    let mut b = DiagramBuilder::new();
    let m1 = b.add("m1", Mass::scalar(1.5));
    let m2 = b.add("m2", Mass::scalar(0.7));
    let s1 = b.add("s1", HardeningSpring::new(1, 40.0, 300.0));
    let s2 = b.add("s2", HardeningSpring::new(2, 25.0, 150.0));
    b.feedback("c1", m1.port(Mass::PORT), s1.port(HardeningSpring::PORT));
    b.feedback("c2", m2.port(Mass::PORT), s2.port(HardeningSpring::PORT));
    let d = b.build().unwrap();
    let mut ws = d.workspace();
    let x = [0.3, -0.1, 0.05, -0.02];
    let (mut dx, mut scratch) = ([0.0; 4], vec![0.0; d.scratch_len()]);
    d.derivative_in(0.0, &x, &[], &mut dx, &mut scratch, &mut ws);
    for (handle, id) in [(s1, 1), (s2, 2)] {
        let w = d
            .part_workspace(handle, &mut ws)
            .and_then(|w| w.get_mut::<SpringWork>())
            .expect("the spring's workspace");
        assert_eq!(w.owner, id);
        assert!(w.uses > 0, "spring {id}: the diagram's evaluation used it");
    }
    // A mass declares none: its part's workspace is empty.
    assert!(d.part_workspace(m1, &mut ws).expect("a part").is_none());
    assert!(d.part_workspace(s1, &mut Workspace::none()).is_none());
    assert!(d.part_workspace(s1, &mut diagram().workspace()).is_none());
}
