//! Masses and inertias: kinetic storage with an effort-in port.

use core::marker::PhantomData;

use nalgebra::{DMatrix, DMatrixViewMut, DVectorViewMut, DimName};

use crate::block::{PortHamiltonian, StateKind};
use crate::error::CoreError;
use crate::port::{Causality, PortDef, PortSpace, PortSpec};

use super::{check_spd, positive, quadratic_gradient, quadratic_storage};

/// A point mass `m` in an `n`-dimensional port space.
///
/// # Math
/// State: the momentum `p`; `H = pᵀp / 2m`; `ṗ = u` (the force), `y = p/m` (the velocity).
/// In port-Hamiltonian form `J = 0`, `R = 0`, `G = I`.
///
/// # Ports
/// `p` (#0): effort-in — receives the net force \[N\], returns the velocity [m/s].
#[derive(Clone, Debug)]
pub struct Mass<S: PortSpace> {
    m: f64,
    n: usize,
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace> Mass<S> {
    /// The mass's only port.
    pub const PORT: PortDef<Mass<S>, S> = PortDef::new(0);

    /// A mass `m` \[kg\] in a space of `n` dimensions.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] unless `m` is finite and positive.
    pub fn try_with_dim(m: f64, n: usize) -> Result<Self, CoreError> {
        Ok(Self {
            m: positive("mass", m)?,
            n,
            ports: vec![PortSpec::of::<S>("p", n, Causality::EffortIn)],
            _space: PhantomData,
        })
    }

    /// A mass `m` \[kg\] in a space of `n` dimensions.
    ///
    /// # Panics
    /// Unless `m` is finite and positive.
    pub fn with_dim(m: f64, n: usize) -> Self {
        Self::try_with_dim(m, n).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The mass \[kg\].
    pub fn mass(&self) -> f64 {
        self.m
    }
}

impl<S: PortSpace> Mass<S>
where
    S::Dim: DimName,
{
    /// A mass `m` \[kg\] in the fixed-size space `S`.
    ///
    /// # Panics
    /// Unless `m` is finite and positive.
    pub fn new(m: f64) -> Self {
        Self::with_dim(m, S::Dim::DIM)
    }

    /// A mass `m` \[kg\] in the fixed-size space `S`.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] unless `m` is finite and positive.
    pub fn try_new(m: f64) -> Result<Self, CoreError> {
        Self::try_with_dim(m, S::Dim::DIM)
    }
}

impl Mass<crate::port::Scalar> {
    /// A mass `m` \[kg\] on a line (a scalar port).
    ///
    /// # Panics
    /// Unless `m` is finite and positive.
    pub fn scalar(m: f64) -> Self {
        Self::new(m)
    }
}

impl<S: PortSpace> PortHamiltonian for Mass<S> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        self.n
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        x.iter().map(|p| p * p).sum::<f64>() / (2.0 * self.m)
    }
    fn gradient(&self, x: &[f64], mut dh: DVectorViewMut<'_, f64>) {
        for (d, p) in dh.iter_mut().zip(x) {
            *d = p / self.m;
        }
    }
    fn structure(&self, _x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
        j.fill(0.0);
    }
    fn dissipation_matrix(&self, _x: &[f64], mut r: DMatrixViewMut<'_, f64>) {
        r.fill(0.0);
    }
    fn input_matrix(&self, _x: &[f64], mut g: DMatrixViewMut<'_, f64>) {
        g.fill_with_identity();
    }
    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Momentum);
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn hessian(&self, _x: &[f64], mut q: DMatrixViewMut<'_, f64>) {
        q.fill_with_identity();
        q /= self.m;
    }
}

/// A general inertia: a symmetric positive definite inertia matrix `M` (e.g. a rigid body's
/// rotational inertia, or a robot's mass matrix frozen at a configuration).
///
/// # Math
/// State: the momentum `p`; `H = ½ pᵀM⁻¹p`; `ṗ = u`, `y = M⁻¹p`.
///
/// # Ports
/// `p` (#0): effort-in — receives the net effort, returns the flow `M⁻¹p`.
#[derive(Clone, Debug)]
pub struct Inertia<S: PortSpace> {
    inv: DMatrix<f64>,
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace> Inertia<S> {
    /// The inertia's only port.
    pub const PORT: PortDef<Inertia<S>, S> = PortDef::new(0);

    /// An inertia with matrix `m` (symmetric positive definite).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] when `m` is not square, symmetric, positive definite.
    pub fn try_new(m: &DMatrix<f64>) -> Result<Self, CoreError> {
        check_spd("inertia", m, true)?;
        let inv = m.clone().cholesky().map(|c| c.inverse()).ok_or_else(|| {
            CoreError::InvalidParameter {
                name: "inertia".into(),
                requirement: "must be positive definite (Cholesky failed); size".into(),
                value: m.nrows() as f64,
            }
        })?;
        Ok(Self {
            ports: vec![PortSpec::of::<S>("p", m.nrows(), Causality::EffortIn)],
            inv,
            _space: PhantomData,
        })
    }

    /// An inertia with matrix `m`.
    ///
    /// # Panics
    /// When `m` is not symmetric positive definite.
    pub fn new(m: &DMatrix<f64>) -> Self {
        Self::try_new(m).unwrap_or_else(|e| panic!("{e}"))
    }
}

impl<S: PortSpace> PortHamiltonian for Inertia<S> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        self.inv.nrows()
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        quadratic_storage(&self.inv, x)
    }
    fn gradient(&self, x: &[f64], dh: DVectorViewMut<'_, f64>) {
        quadratic_gradient(&self.inv, x, dh);
    }
    fn structure(&self, _x: &[f64], mut j: DMatrixViewMut<'_, f64>) {
        j.fill(0.0);
    }
    fn dissipation_matrix(&self, _x: &[f64], mut r: DMatrixViewMut<'_, f64>) {
        r.fill(0.0);
    }
    fn input_matrix(&self, _x: &[f64], mut g: DMatrixViewMut<'_, f64>) {
        g.fill_with_identity();
    }
    fn state_kinds(&self, kinds: &mut [StateKind]) {
        kinds.fill(StateKind::Momentum);
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn hessian(&self, _x: &[f64], mut q: DMatrixViewMut<'_, f64>) {
        q.copy_from(&self.inv);
    }
}
