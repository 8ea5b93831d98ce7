//! Every refusal of the diagram builder is a typed error whose message names the blocks and
//! ports.

use nalgebra::DMatrix;
use phorce_core::CoreError;
use phorce_core::diagram::{DiagramBuilder, Modulation};
use phorce_core::port::{Cartesian, Joint, PortDef, Scalar};
use phorce_core::primitives::{Damper, Mass, Spring};

fn err(b: DiagramBuilder) -> CoreError {
    b.build()
        .err()
        .expect("the builder must refuse this diagram")
}

#[test]
fn duplicate_block_names_are_refused() {
    let mut b = DiagramBuilder::new();
    let m = b.add("arm", Mass::scalar(1.0));
    let k = b.add("arm", Spring::scalar(1.0));
    b.feedback("bond", m.port(Mass::PORT), k.port(Spring::PORT));
    let e = err(b);
    assert!(matches!(e, CoreError::DuplicateBlock { .. }));
    assert_eq!(
        e.to_string(),
        "duplicate block name `arm`: every block of a diagram needs a unique name"
    );
}

#[test]
fn unwired_ports_are_refused_and_listed() {
    let mut b = DiagramBuilder::new();
    let _m = b.add("mass", Mass::scalar(1.0));
    let _k = b.add("spring", Spring::scalar(1.0));
    assert_eq!(
        err(b).to_string(),
        "port `mass.p` is not wired: connect it or export it (unwired ports of the diagram: mass.p, spring.q)"
    );
}

#[test]
fn a_port_wired_twice_is_refused() {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(1.0));
    let k = b.add("spring", Spring::scalar(1.0));
    b.feedback("first", m.port(Mass::PORT), k.port(Spring::PORT));
    b.export("again", m.port(Mass::PORT));
    assert_eq!(
        err(b).to_string(),
        "port `mass.p` is wired twice: by first and by export `again`"
    );
}

#[test]
fn dyn_ports_of_different_sizes_are_refused() {
    let mut b = DiagramBuilder::new();
    let m = b.add("arm", Mass::<Joint>::with_dim(1.0, 7));
    let k = b.add("spring", Spring::<Joint>::with_dim(1.0, 6));
    b.feedback("joint spring", m.port(Mass::PORT), k.port(Spring::PORT));
    let e = err(b);
    assert!(matches!(
        e,
        CoreError::DimensionMismatch {
            dim_a: 7,
            dim_b: 6,
            ..
        }
    ));
    assert_eq!(
        e.to_string(),
        "size mismatch in feedback `joint spring`: `arm.p` has 7 components, `spring.q` has 6"
    );
}

#[test]
fn a_modulus_of_the_wrong_size_is_refused() {
    let mut b = DiagramBuilder::new();
    let env = b.add("wall", Spring::<Cartesian>::new(100.0));
    let arm = b.add("arm", Mass::<Joint>::with_dim(1.0, 7));
    b.transformer(
        "jacobian",
        env.port(Spring::PORT),
        arm.port(Mass::PORT),
        Modulation::constant(&DMatrix::zeros(6, 6)),
    );
    assert_eq!(
        err(b).to_string(),
        "size mismatch in modulus of transformer `jacobian`: `the 6×7 matrix needed` has 42 components, `the matrix given` has 36"
    );
}

#[test]
fn two_dampers_on_a_zero_junction_are_a_causality_conflict() {
    // Both dampers would set the common effort: nothing sets the flow they need.
    let mut b = DiagramBuilder::new();
    let c1 = b.add("d1", Damper::scalar(1.0));
    let c2 = b.add("d2", Damper::scalar(2.0));
    b.zero_junction("e", &[c1.port(Damper::PORT), c2.port(Damper::PORT)]);
    let e = err(b);
    assert!(matches!(e, CoreError::CausalityConflict { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        "causality conflict in 0-junction `e`: `d1.v`, `d2.v` all set the common effort: exactly one port may be `flow in, effort out`"
    );
}

/// An admittance with direct feedthrough: receives a force, returns the velocity `f/c`.
struct Conductance(Vec<phorce_core::port::PortSpec>);

impl Conductance {
    const PORT: PortDef<Conductance, Scalar> = PortDef::new(0);
    fn new() -> Self {
        Self(vec![phorce_core::port::PortSpec::of::<Scalar>(
            "f",
            1,
            phorce_core::port::Causality::EffortIn,
        )])
    }
}

impl phorce_core::block::Block for Conductance {
    fn ports(&self) -> &[phorce_core::port::PortSpec] {
        &self.0
    }
    fn state_dim(&self) -> usize {
        0
    }
    fn has_feedthrough(&self) -> bool {
        true
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y[0] = u[0] / 3.0;
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64], _s: &mut [f64]) {}
    fn dissipation(&self, _t: f64, _x: &[f64], u: &[f64], _s: &mut [f64]) -> f64 {
        u[0] * u[0] / 3.0
    }
}

#[test]
fn a_damper_facing_a_conductance_is_an_algebraic_loop() {
    let mut b = DiagramBuilder::new();
    let g = b.add("slider", Conductance::new());
    let c = b.add("damper", Damper::scalar(2.0));
    b.feedback("contact", g.port(Conductance::PORT), c.port(Damper::PORT));
    let e = err(b);
    assert!(matches!(e, CoreError::AlgebraicLoop { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with("algebraic loop through "), "{msg}");
    assert!(
        msg.contains("`slider` (output)") && msg.contains("`damper` (output)"),
        "{msg}"
    );
    assert!(msg.contains("`damper.v` (input, via `contact`)"), "{msg}");
}

#[test]
fn junction_causality_is_checked() {
    let mut b = DiagramBuilder::new();
    let m1 = b.add("m1", Mass::scalar(1.0));
    let m2 = b.add("m2", Mass::scalar(1.0));
    let k = b.add("k", Spring::scalar(1.0));
    b.one_junction(
        "v",
        &[
            m1.port(Mass::PORT),
            m2.port(Mass::PORT),
            k.port(Spring::PORT),
        ],
    );
    assert_eq!(
        err(b).to_string(),
        "causality conflict in 1-junction `v`: `m1.p`, `m2.p` all set the common flow: exactly one port may be `effort in, flow out`"
    );

    let mut b = DiagramBuilder::new();
    let k1 = b.add("k1", Spring::scalar(1.0));
    let k2 = b.add("k2", Spring::scalar(1.0));
    b.one_junction("v", &[k1.port(Spring::PORT), k2.port(Spring::PORT)]);
    assert_eq!(
        err(b).to_string(),
        "causality conflict in 1-junction `v`: no port sets the common flow: exactly one must be `effort in, flow out`"
    );

    let mut b = DiagramBuilder::new();
    let m1 = b.add("m1", Mass::scalar(1.0));
    let m2 = b.add("m2", Mass::scalar(1.0));
    b.feedback("bond", m1.port(Mass::PORT), m2.port(Mass::PORT));
    assert_eq!(
        err(b).to_string(),
        "causality conflict in feedback `bond`: `m1.p` and `m2.p` are both `effort in, flow out`; feedback needs one effort-in and one flow-in port"
    );
}

#[test]
fn transformer_and_gyrator_causality_is_checked() {
    let mut b = DiagramBuilder::new();
    let arm = b.add("arm", Mass::<Joint>::with_dim(1.0, 2));
    let env = b.add("env", Mass::<Cartesian>::new(1.0));
    b.transformer(
        "jacobian",
        env.port(Mass::PORT),
        arm.port(Mass::PORT),
        Modulation::constant(&DMatrix::zeros(6, 2)),
    );
    assert_eq!(
        err(b).to_string(),
        "port `env.p` of transformer `jacobian` must be `flow in, effort out`, but is `effort in, flow out`"
    );

    let mut b = DiagramBuilder::new();
    let tank = b.add("tank", Spring::scalar(1.0));
    let ctrl = b.add("ctrl", Mass::<Cartesian>::new(1.0));
    b.gyrator(
        "eq18",
        ctrl.port(Mass::PORT),
        tank.port(Spring::PORT),
        Modulation::constant(&DMatrix::zeros(6, 1)),
    );
    assert_eq!(
        err(b).to_string(),
        "port `tank.q` of gyrator `eq18` must be `effort in, flow out`, but is `flow in, effort out`"
    );
}

#[test]
fn a_typed_port_the_block_does_not_have_is_refused() {
    let mut b = DiagramBuilder::new();
    let m = b.add("mass", Mass::scalar(1.0));
    let k = b.add("spring", Spring::scalar(1.0));
    let bogus: PortDef<Mass<Scalar>, Scalar> = PortDef::new(3);
    b.feedback("bond", m.port(bogus), k.port(Spring::PORT));
    assert_eq!(
        err(b).to_string(),
        "block `mass` has no scalar port number 3 (its ports: #0 `p` (scalar, 1, effort in))"
    );
}
