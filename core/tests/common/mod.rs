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
