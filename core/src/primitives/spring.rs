//! Linear springs: potential storage with a flow-in port.

use core::marker::PhantomData;

use nalgebra::{DMatrix, DMatrixViewMut, DVectorViewMut, DimName};

use crate::block::{PortHamiltonian, StateKind};
use crate::error::CoreError;
use crate::port::{Causality, PortDef, PortSpace, PortSpec};

use super::{check_spd, positive, quadratic_gradient, quadratic_storage};

/// A linear spring with stiffness matrix `K` (symmetric positive definite).
///
/// # Math
/// State: the elongation `q`; `H = ½ qᵀKq`; `q̇ = u` (the velocity), `y = Kq` (the force the
/// spring returns). In port-Hamiltonian form `J = 0`, `R = 0`, `G = I`.
///
/// # Ports
/// `q` (#0): flow-in — receives the elongation rate [m/s], returns the spring force \[N\].
#[derive(Clone, Debug)]
pub struct Spring<S: PortSpace> {
    k: DMatrix<f64>,
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace> Spring<S> {
    /// The spring's only port.
    pub const PORT: PortDef<Spring<S>, S> = PortDef::new(0);

    /// A spring with stiffness matrix `k`.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] unless `k` is symmetric positive definite.
    pub fn try_with_matrix(k: &DMatrix<f64>) -> Result<Self, CoreError> {
        check_spd("spring.stiffness", k, true)?;
        Ok(Self {
            ports: vec![PortSpec::of::<S>("q", k.nrows(), Causality::FlowIn)],
            k: k.clone(),
            _space: PhantomData,
        })
    }

    /// An isotropic spring `k·I` in `n` dimensions.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] unless `k` is finite and positive.
    pub fn try_with_dim(k: f64, n: usize) -> Result<Self, CoreError> {
        positive("spring.stiffness", k)?;
        Self::try_with_matrix(&(DMatrix::identity(n, n) * k))
    }

    /// An isotropic spring `k·I` in `n` dimensions.
    ///
    /// # Panics
    /// Unless `k` is finite and positive.
    pub fn with_dim(k: f64, n: usize) -> Self {
        Self::try_with_dim(k, n).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The stiffness matrix.
    pub fn stiffness(&self) -> &DMatrix<f64> {
        &self.k
    }
}

impl<S: PortSpace> Spring<S>
where
    S::Dim: DimName,
{
    /// An isotropic spring `k·I` [N/m] in the fixed-size space `S`.
    ///
    /// # Panics
    /// Unless `k` is finite and positive.
    pub fn new(k: f64) -> Self {
        Self::with_dim(k, S::Dim::DIM)
    }
}

impl Spring<crate::port::Scalar> {
    /// A spring `k` [N/m] on a line.
    ///
    /// # Panics
    /// Unless `k` is finite and positive.
    pub fn scalar(k: f64) -> Self {
        Self::new(k)
    }
}

impl<S: PortSpace> PortHamiltonian for Spring<S> {
    fn ports(&self) -> &[PortSpec] {
        &self.ports
    }
    fn state_dim(&self) -> usize {
        self.k.nrows()
    }
    fn hamiltonian(&self, x: &[f64]) -> f64 {
        quadratic_storage(&self.k, x)
    }
    fn gradient(&self, x: &[f64], dh: DVectorViewMut<'_, f64>) {
        quadratic_gradient(&self.k, x, dh);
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
        kinds.fill(StateKind::Displacement);
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn hessian(&self, _x: &[f64], mut q: DMatrixViewMut<'_, f64>) {
        q.copy_from(&self.k);
    }
}
