//! Linear dampers: resistive elements with direct feedthrough.

use core::marker::PhantomData;

use nalgebra::{DMatrix, DimName};

use crate::block::{Block, LinearPart, Workspace};
use crate::error::CoreError;
use crate::port::{Causality, PortDef, PortSpace, PortSpec};

use super::{check_spd, non_negative};

/// A linear damper with damping matrix `D` (symmetric positive semi-definite).
///
/// # Math
/// No state; `y = D u`: it receives a velocity and returns the force `D v`. It dissipates
/// `d = uᵀDu ≥ 0`, all the power it receives (`Ḣ = 0 = yᵀu − d`). It has direct feedthrough,
/// so two dampers must not face each other without a storage between them (a diagram refuses
/// the algebraic loop).
///
/// # Ports
/// `v` (#0): flow-in — receives the velocity [m/s], returns the damping force \[N\].
#[derive(Clone, Debug)]
pub struct Damper<S: PortSpace> {
    d: DMatrix<f64>,
    ports: Vec<PortSpec>,
    _space: PhantomData<S>,
}

impl<S: PortSpace> Damper<S> {
    /// The damper's only port.
    pub const PORT: PortDef<Damper<S>, S> = PortDef::new(0);

    /// A damper with damping matrix `d`.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] unless `d` is symmetric positive semi-definite.
    pub fn try_with_matrix(d: &DMatrix<f64>) -> Result<Self, CoreError> {
        check_spd("damper.damping", d, false)?;
        Ok(Self {
            ports: vec![PortSpec::of::<S>("v", d.nrows(), Causality::FlowIn)],
            d: d.clone(),
            _space: PhantomData,
        })
    }

    /// An isotropic damper `c·I` in `n` dimensions.
    ///
    /// # Panics
    /// Unless `c` is finite and `≥ 0`.
    pub fn with_dim(c: f64, n: usize) -> Self {
        non_negative("damper.damping", c)
            .and_then(|c| Self::try_with_matrix(&(DMatrix::identity(n, n) * c)))
            .unwrap_or_else(|e| panic!("{e}"))
    }
}

impl<S: PortSpace> Damper<S>
where
    S::Dim: DimName,
{
    /// An isotropic damper `c·I` [N·s/m] in the fixed-size space `S`.
    ///
    /// # Panics
    /// Unless `c` is finite and `≥ 0`.
    pub fn new(c: f64) -> Self {
        Self::with_dim(c, S::Dim::DIM)
    }
}

impl Damper<crate::port::Scalar> {
    /// A damper `c` [N·s/m] on a line.
    ///
    /// # Panics
    /// Unless `c` is finite and `≥ 0`.
    pub fn scalar(c: f64) -> Self {
        Self::new(c)
    }
}

impl<S: PortSpace> Block for Damper<S> {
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
    fn output(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        let n = self.d.nrows();
        for (i, yi) in y.iter_mut().enumerate().take(n) {
            *yi = (0..n).map(|j| self.d[(i, j)] * u[j]).sum();
        }
    }
    fn derivative(&self, _t: f64, _x: &[f64], _u: &[f64], _dx: &mut [f64], _s: &mut [f64]) {}
    fn has_linear_part(&self) -> bool {
        true
    }
    fn linear_part(
        &self,
        _t: f64,
        _x: &[f64],
        part: LinearPart<'_>,
        _scratch: &mut [f64],
        _ws: &mut Workspace,
    ) {
        // y = D u: no state, only the feedthrough.
        part.d.copy_from_slice(self.d.as_slice());
    }
    fn linear_part_is_constant(&self) -> bool {
        true
    }
    fn dissipation(&self, _t: f64, _x: &[f64], u: &[f64], _scratch: &mut [f64]) -> f64 {
        let n = self.d.nrows();
        let mut d = 0.0;
        for i in 0..n {
            for j in 0..n {
                d += u[i] * self.d[(i, j)] * u[j];
            }
        }
        d
    }
}
