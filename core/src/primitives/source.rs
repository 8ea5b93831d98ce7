//! Effort and flow sources: the active elements that drive a diagram.

use core::marker::PhantomData;

use crate::block::Block;
use crate::port::{Causality, PortDef, PortSpace, PortSpec};

/// An effort source: imposes the effort `F(t)` on whatever it is connected to.
///
/// # Math
/// No state. It returns the effort `y = −F(t)` (the reaction it bears), so that on a
/// 1-junction or through [`crate::dirac::Feedback`] its neighbour receives `+F(t)`; the power
/// entering the source is `yᵀu = −F(t)ᵀv`, i.e. it *delivers* `F(t)ᵀv`. A source is not
/// passive: its "dissipation" `d = yᵀu` is negative whenever it delivers energy, which the
/// ledger shows.
///
/// # Ports
/// `out` (#0): flow-in — receives the flow at the point of application, returns `−F(t)`.
pub struct EffortSource<S: PortSpace, F> {
    f: F,
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace, F: Fn(f64, &mut [f64]) + Send + Sync> EffortSource<S, F> {
    /// The source's only port.
    pub const PORT: PortDef<EffortSource<S, F>, S> = PortDef::new(0);

    /// A source of `n` components whose effort at time `t` the closure writes into its slice.
    pub fn new(n: usize, f: F) -> Self {
        Self {
            f,
            ports: vec![PortSpec::of::<S>("out", n, Causality::FlowIn)],
            _space: PhantomData,
        }
    }
}

impl<S: PortSpace, F: Fn(f64, &mut [f64]) + Send + Sync> Block for EffortSource<S, F> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        0
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        (self.f)(t, y);
        for v in y.iter_mut() {
            *v = -*v;
        }
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64], _s: &mut [f64]) {}
    fn scratch_len(&self) -> usize {
        self.ports[0].dim
    }
    fn dissipation(&self, t: f64, _x: &[f64], u: &[f64], scratch: &mut [f64]) -> f64 {
        let n = self.ports[0].dim;
        let e = &mut scratch[..n];
        (self.f)(t, e);
        -e.iter().zip(u).map(|(a, b)| a * b).sum::<f64>()
    }
}

/// A flow source: imposes the flow `v(t)` on whatever it is connected to.
///
/// # Math
/// No state. It returns the flow `y = v(t)`; the power entering the source is `yᵀu = v(t)ᵀe`
/// where `e` is the effort it receives (minus the effort its neighbour returns through
/// [`crate::dirac::Feedback`]), so it delivers `−v(t)ᵀe`. Not passive (see
/// [`EffortSource`]).
///
/// # Ports
/// `out` (#0): effort-in — receives the effort at the point of application, returns `v(t)`.
pub struct FlowSource<S: PortSpace, F> {
    f: F,
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace, F: Fn(f64, &mut [f64]) + Send + Sync> FlowSource<S, F> {
    /// The source's only port.
    pub const PORT: PortDef<FlowSource<S, F>, S> = PortDef::new(0);

    /// A source of `n` components whose flow at time `t` the closure writes into its slice.
    pub fn new(n: usize, f: F) -> Self {
        Self {
            f,
            ports: vec![PortSpec::of::<S>("out", n, Causality::EffortIn)],
            _space: PhantomData,
        }
    }
}

impl<S: PortSpace, F: Fn(f64, &mut [f64]) + Send + Sync> Block for FlowSource<S, F> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        0
    }
    fn storage(&self, _x: &[f64]) -> f64 {
        0.0
    }
    fn output(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        (self.f)(t, y);
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64], _s: &mut [f64]) {}
    fn scratch_len(&self) -> usize {
        self.ports[0].dim
    }
    fn dissipation(&self, t: f64, _x: &[f64], u: &[f64], scratch: &mut [f64]) -> f64 {
        let n = self.ports[0].dim;
        let v = &mut scratch[..n];
        (self.f)(t, v);
        v.iter().zip(u).map(|(a, b)| a * b).sum::<f64>()
    }
}
