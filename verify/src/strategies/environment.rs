//! Passive environments with random parameters, built from phorce-core primitives.

use phorce_core::diagram::{Diagram, DiagramBuilder};
use phorce_core::port::PortSpace;
use phorce_core::primitives::{Bond, Damper, Mass, Spring};
use proptest::prelude::*;

use super::{check_range, log_uniform};
use crate::error::VerifyError;

/// The parameters of a mass-spring-damper environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentParams {
    /// The moving mass \[kg\].
    pub mass: f64,
    /// The stiffness towards its rest position \[N/m\].
    pub stiffness: f64,
    /// The viscous damping \[N·s/m\].
    pub damping: f64,
}

impl EnvironmentParams {
    /// The environment as a diagram with one exported port `contact` in the space `S` of
    /// dimension `n`: the mass, the spring and the damper share one velocity (a 1-junction),
    /// and a [`Bond`] exports it.
    ///
    /// # Math
    /// State `(p, q)` (momentum of the mass, elongation of the spring), storage
    /// `H = |p|²/2m + k|q|²/2`; `ṗ = F − kq − c p/m`, `q̇ = p/m`; dissipation `c|p/m|²`. It is
    /// passive for `m, k > 0`, `c ≥ 0`.
    ///
    /// # Ports
    /// `contact` (#0): effort-in — receives the force the robot applies \[N\], returns the
    /// velocity of the environment \[m/s\].
    ///
    /// # Errors
    /// [`phorce_core::CoreError::InvalidParameter`] (wrapped) for a non-positive mass or
    /// stiffness or a negative damping.
    pub fn build<S: PortSpace>(&self, n: usize) -> Result<Diagram, VerifyError> {
        let mut b = DiagramBuilder::new();
        let m = b.add("mass", Mass::<S>::try_with_dim(self.mass, n)?);
        let k = b.add("spring", Spring::<S>::try_with_dim(self.stiffness, n)?);
        let c = b.add(
            "damper",
            Damper::<S>::try_with_matrix(&(nalgebra::DMatrix::identity(n, n) * self.damping))?,
        );
        let bond = b.add("contact", Bond::<S>::with_dim(n));
        b.one_junction(
            "velocity",
            &[
                m.port(Mass::PORT),
                k.port(Spring::PORT),
                c.port(Damper::PORT),
                bond.port(Bond::A),
            ],
        );
        b.export("contact", bond.port(Bond::B));
        Ok(b.build()?)
    }
}

/// Ranges of the environment parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvironmentRanges {
    /// Mass range \[kg\] (log-uniform).
    pub mass: (f64, f64),
    /// Stiffness range \[N/m\] (log-uniform).
    pub stiffness: (f64, f64),
    /// Damping range \[N·s/m\] (uniform; the lower end may be 0).
    pub damping: (f64, f64),
}

impl Default for EnvironmentRanges {
    /// 0.1-10 kg, 10²-10⁵ N/m (soft foam to a stiff table), 0-100 N·s/m.
    fn default() -> Self {
        Self {
            mass: (0.1, 10.0),
            stiffness: (1e2, 1e5),
            damping: (0.0, 100.0),
        }
    }
}

/// Random passive environment parameters within `ranges`; build the block with
/// [`EnvironmentParams::build`].
///
/// # Errors
/// [`VerifyError::InvalidParameter`] for an empty or non-positive range (damping may start at
/// 0).
pub fn passive_environment(
    ranges: EnvironmentRanges,
) -> Result<impl Strategy<Value = EnvironmentParams> + Clone, VerifyError> {
    check_range("environment mass", ranges.mass.0, ranges.mass.1, false)?;
    check_range(
        "environment stiffness",
        ranges.stiffness.0,
        ranges.stiffness.1,
        false,
    )?;
    check_range(
        "environment damping",
        ranges.damping.0,
        ranges.damping.1,
        true,
    )?;
    let r = ranges;
    Ok(
        (0.0..=1.0f64, 0.0..=1.0f64, r.damping.0..=r.damping.1).prop_map(move |(a, b, c)| {
            EnvironmentParams {
                mass: log_uniform(r.mass.0, r.mass.1, a),
                stiffness: log_uniform(r.stiffness.0, r.stiffness.1, b),
                damping: c,
            }
        }),
    )
}
