//! Shared test blocks: a damper with configurable (and possibly wrong) signs, and
//! mass-spring-damper environments built with it.

#![allow(dead_code)]

use phorce_core::block::Block;
use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_core::port::{Causality, PortDef, PortSpec, Scalar};
use phorce_core::primitives::{Bond, Mass, Spring};
use proptest::prelude::*;

/// A scalar damper written by hand, as a user would: `y = output_gain · v`, declared
/// dissipation `declared_gain · v²`. Correct: both equal to `c ≥ 0`.
#[derive(Clone, Debug)]
pub struct HandDamper {
    pub output_gain: f64,
    pub declared_gain: f64,
    ports: Vec<PortSpec>,
}

impl HandDamper {
    pub const PORT: PortDef<HandDamper, Scalar> = PortDef::new(0);

    pub fn new(output_gain: f64, declared_gain: f64) -> Self {
        Self {
            output_gain,
            declared_gain,
            ports: vec![PortSpec::of::<Scalar>("v", 1, Causality::FlowIn)],
        }
    }

    /// A correct damper `c`.
    pub fn correct(c: f64) -> Self {
        Self::new(c, c)
    }
}

impl Block for HandDamper {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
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
        y[0] = self.output_gain * u[0];
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64], _s: &mut [f64]) {}
    fn dissipation(&self, _t: f64, _x: &[f64], u: &[f64], _s: &mut [f64]) -> f64 {
        self.declared_gain * u[0] * u[0]
    }
}

/// Mass `m`, spring `k` and `damper` on one velocity, pushed through an exported
/// effort-in port `contact` (force in, velocity out). State `(p, q)`.
pub fn environment(m: f64, k: f64, damper: HandDamper) -> Diagram {
    let mut b = DiagramBuilder::new();
    let mass = b.add("mass", Mass::scalar(m));
    let spring = b.add("spring", Spring::scalar(k));
    let d = b.add("damper", damper);
    let bond = b.add("contact", Bond::scalar());
    b.one_junction(
        "velocity",
        &[
            mass.port(Mass::PORT),
            spring.port(Spring::PORT),
            d.port(HandDamper::PORT),
            bond.port(Bond::A),
        ],
    );
    b.export("contact", bond.port(Bond::B));
    b.build().expect("a valid environment diagram")
}

/// States `(p, q)` and inputs `F` of the environment.
pub fn environment_cases() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-10.0..10.0f64, 2),
        prop::collection::vec(-50.0..50.0f64, 1),
    )
}
