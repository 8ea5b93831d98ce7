//! Sampled blocks: a discrete-time law behind a zero-order hold, inside a continuous plant.
//!
//! # Math
//! A [`DiscreteBlock`] is updated at the instants `t_k = k T_s`; between them its output is
//! held (zero-order hold). [`Sampled`] makes it a continuous [`Block`] whose state is
//! `(x_c, y_held, E)`, where `E` integrates the power that enters through the ports,
//! `Ė = y_heldᵀu`. Its storage is `S(x_c) + E`, so between samples `Ḣ = yᵀu` exactly (the
//! hold stores what enters). At `t_k` the law receives the exchanged energy `E_k` of the
//! interval that just ended — under zero-order hold this is exactly the energy delivered
//! through the ports, not an approximation — updates `x_c`, and `E` restarts at 0. The
//! storage jump `S(x_c⁺) − S(x_c) − E_k` at the event is booked as (minus) dissipation, so a
//! law whose update satisfies `S(x_c⁺) − S(x_c) ≤ E_k` is passive exactly, at any sampling
//! period: this is how the sampled energy tank of `phorce-tanks` books its port.

use crate::block::{Block, port_values_len};
use crate::error::CoreError;
use crate::port::PortSpec;

/// A discrete-time block, updated at its sampling instants.
pub trait DiscreteBlock: Send + Sync {
    /// The block's ports (see [`Block::ports`]).
    fn ports(&self) -> &[PortSpec];

    /// The dimension of the discrete state.
    fn state_dim(&self) -> usize;

    /// The storage `S(x)` \[J\].
    fn storage(&self, x: &[f64]) -> f64;

    /// The update at a sampling instant `t`: the input `u` now and the energy `exchanged`
    /// \[J\] that entered through the ports over the last period; updates `x` and writes the
    /// output `y` held until the next instant.
    fn update(&self, t: f64, x: &mut [f64], u: &[f64], exchanged: f64, y: &mut [f64]);
}

/// A [`DiscreteBlock`] with a zero-order hold, as a continuous [`Block`].
///
/// # Ports
/// Those of the discrete block.
#[derive(Clone, Debug)]
pub struct Sampled<C> {
    law: C,
    period: f64,
    nc: usize,
    ny: usize,
}

impl<C: DiscreteBlock> Sampled<C> {
    /// `law` sampled every `period` seconds.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] unless `period` is finite and positive.
    pub fn try_new(law: C, period: f64) -> Result<Self, CoreError> {
        crate::primitives::positive("sample period", period)?;
        let nc = law.state_dim();
        let ny = port_values_len(law.ports());
        Ok(Self {
            law,
            period,
            nc,
            ny,
        })
    }

    /// The discrete law.
    pub fn law(&self) -> &C {
        &self.law
    }

    /// The sampling period \[s\].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Builds the continuous state `(x_c, y_held = 0, E = 0)` from a discrete state.
    pub fn initial_state(&self, xc: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.nc + self.ny + 1];
        x[..self.nc].copy_from_slice(xc);
        x
    }

    /// The discrete state within the continuous one.
    pub fn discrete_state<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[..self.nc]
    }

    /// The held output within the continuous state.
    pub fn held_output<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[self.nc..self.nc + self.ny]
    }
}

impl<C: DiscreteBlock> Block for Sampled<C> {
    fn ports(&self) -> &[PortSpec] {
        self.law.ports()
    }

    fn state_dim(&self) -> usize {
        self.nc + self.ny + 1
    }

    fn storage(&self, x: &[f64]) -> f64 {
        self.law.storage(&x[..self.nc]) + x[self.nc + self.ny]
    }

    fn output(&self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64], _scratch: &mut [f64]) {
        y[..self.ny].copy_from_slice(&x[self.nc..self.nc + self.ny]);
    }

    fn derivative(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64], _scratch: &mut [f64]) {
        dx.fill(0.0);
        let held = &x[self.nc..self.nc + self.ny];
        dx[self.nc + self.ny] = held.iter().zip(u).map(|(a, b)| a * b).sum();
    }

    fn dissipation(&self, _t: f64, _x: &[f64], _u: &[f64], _scratch: &mut [f64]) -> f64 {
        0.0
    }

    fn sample(&self, step: u64, h: f64, x: &mut [f64], u: &[f64], _scratch: &mut [f64]) {
        let ratio = (self.period / h).round() as u64;
        if ratio == 0 || !step.is_multiple_of(ratio) {
            return;
        }
        let (xc, rest) = x.split_at_mut(self.nc);
        let (y, e) = rest.split_at_mut(self.ny);
        self.law.update(step as f64 * h, xc, u, e[0], y);
        e[0] = 0.0;
    }

    fn sample_periods(&self, periods: &mut Vec<(String, f64)>) {
        periods.push((String::new(), self.period));
    }

    fn state_label(&self, index: usize) -> String {
        if index < self.nc {
            format!("x[{index}]")
        } else if index < self.nc + self.ny {
            format!("held[{}]", index - self.nc)
        } else {
            "exchanged".into()
        }
    }
}
