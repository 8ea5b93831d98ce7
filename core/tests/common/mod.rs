//! Shared test blocks.
#![allow(dead_code)]

use nalgebra::{DMatrix, DMatrixViewMut, DVectorViewMut};
use phorce_core::block::PortHamiltonian;
use phorce_core::port::{Causality, PortSpec, Scalar};

/// A random linear port-Hamiltonian block: `H = ½xᵀQx`, constant `J`, `R`, `G`.
#[derive(Clone, Debug)]
pub struct LinearPh {
    pub q: DMatrix<f64>,
    pub j: DMatrix<f64>,
    pub r: DMatrix<f64>,
    pub g: DMatrix<f64>,
    pub ports: Vec<PortSpec>,
}

impl LinearPh {
    /// From raw matrices: `J = A − Aᵀ`, `R = BBᵀ`, `Q = CCᵀ + I/10`; `m` scalar effort-in ports.
    pub fn from_raw(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, g: DMatrix<f64>) -> Self {
        let n = a.nrows();
        let ports = (0..g.ncols())
            .map(|i| PortSpec::of::<Scalar>(format!("u{i}"), 1, Causality::EffortIn))
            .collect();
        Self {
            q: c * c.transpose() + DMatrix::identity(n, n) * 0.1,
            j: a - a.transpose(),
            r: b * b.transpose(),
            g,
            ports,
        }
    }
}

impl PortHamiltonian for LinearPh {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        self.q.nrows()
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        let x = nalgebra::DVector::from_column_slice(x);
        0.5 * x.dot(&(&self.q * &x))
    }
    fn gradient(&self, x: &[f64], mut dh: DVectorViewMut<'_, f64>) {
        let x = nalgebra::DVector::from_column_slice(x);
        dh.copy_from(&(&self.q * x));
    }
    fn structure(&self, _x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
        j.copy_from(&self.j);
    }
    fn dissipation_matrix(&self, _x: &[f64], mut r: DMatrixViewMut<'_, f64>) {
        r.copy_from(&self.r);
    }
    fn input_matrix(&self, _x: &[f64], mut g: DMatrixViewMut<'_, f64>) {
        g.copy_from(&self.g);
    }
}

/// A mass on a line whose inertia grows with its position, as a rigid body's `M(q)`: state
/// `(p, v)`, `ṗ = v`, `v̇ = u / μ(p)` with `μ(p) = m (1 + p²)`, `y = v` (effort in, flow out).
/// Its declared linear part has constant outputs (`C = [0, 1]`,
/// [`phorce_core::block::Block::linear_output_is_constant`]) and a zero column for `p` in `A`
/// and `C` (the position moves only with the velocity), the changing `B = [0; 1/μ(p)]` and
/// `Q = diag(0, μ(p))`; `p` is an exact row (`ṗ = v`). `formed` counts the evaluations of its
/// linear part.
pub struct PositionMass {
    pub m: f64,
    pub formed: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl PositionMass {
    pub fn new(m: f64) -> Self {
        Self {
            m,
            formed: Default::default(),
        }
    }

    pub fn mu(&self, p: f64) -> f64 {
        self.m * (1.0 + p * p)
    }
}

impl phorce_core::block::Block for PositionMass {
    fn ports(&self) -> &[PortSpec] {
        use std::sync::OnceLock;
        static PORTS: OnceLock<Vec<PortSpec>> = OnceLock::new();
        PORTS.get_or_init(|| vec![PortSpec::of::<Scalar>("p", 1, Causality::EffortIn)])
    }
    fn state_dim(&self) -> usize {
        2
    }
    fn storage(&self, x: &[f64]) -> f64 {
        0.5 * self.mu(x[0]) * x[1] * x[1]
    }
    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _s: &mut [f64]) {
        y[0] = x[1];
    }
    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], _s: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = u[0] / self.mu(x[0]);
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
        p: phorce_core::block::LinearPart<'_>,
        _s: &mut [f64],
        _w: &mut phorce_core::block::Workspace,
    ) {
        self.formed
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // Column-major 2 × 2 A, 2 × 1 B, 1 × 2 C, 2 × 2 Q.
        p.a[2] = 1.0;
        p.b[1] = 1.0 / self.mu(x[0]);
        p.c[1] = 1.0;
        p.q[3] = self.mu(x[0]);
    }
    fn linear_output_is_constant(&self) -> bool {
        true
    }
    fn exact_linear_rows(&self, rows: &mut [bool]) {
        rows[0] = true;
    }
}

/// A [`PositionMass`] of `m = 1` (`μ(x) = 1 + x²`: its declared `B = 1/μ(x)` changes with the
/// state, so a reused one is lagged) on a 1-junction with a spring `k`, a damper `c` and a
/// force `f(t)`; the counter of its linear part's evaluations. State: the mass's position and
/// velocity, the spring's deflection.
pub fn position_mass_on_spring(
    k: f64,
    c: f64,
    f: fn(f64) -> f64,
) -> (
    phorce_core::diagram::Diagram,
    std::sync::Arc<std::sync::atomic::AtomicUsize>,
) {
    use phorce_core::diagram::DiagramBuilder;
    use phorce_core::port::PortDef;
    use phorce_core::primitives::{Damper, EffortSource, Spring};
    let mass = PositionMass::new(1.0);
    let formed = std::sync::Arc::clone(&mass.formed);
    let mut b = DiagramBuilder::new();
    let mass = b.add("mass", mass);
    let spring = b.add("spring", Spring::scalar(k));
    let damper = b.add("damper", Damper::scalar(c));
    let force = b.add(
        "force",
        EffortSource::<Scalar, _>::new(1, move |t, y: &mut [f64]| y[0] = f(t)),
    );
    b.one_junction(
        "j",
        &[
            mass.port(PortDef::<_, Scalar>::new(0)),
            spring.port(Spring::PORT),
            damper.port(Damper::PORT),
            force.port(PortDef::<_, Scalar>::new(0)),
        ],
    );
    (b.build().expect("the diagram builds"), formed)
}

/// `max_i |a_i − b_i|` over the common length of `a` and `b`.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
