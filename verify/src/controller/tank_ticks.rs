//! The exact per-tick balance of a sampled unified controller's tank, recorded along a run.

use nalgebra::{DefaultAllocator, Dim, OVector};
use phorce_control::UnifiedState;
use phorce_control::unified::UnifiedAllocator;

use crate::error::VerifyError;
use crate::trajectory::{
    DEFAULT_DISCRETE_TOLERANCE, DiscreteSample, TrajectoryReport, audit_discrete,
};

/// Records, after every tick of a sampled [`phorce_control::UnifiedController`], the tank
/// energy `T_k` and — from the torques the controller held and the motion the plant really
/// made — the energy `E_k` that entered the tank-side of the controller over each interval,
/// for [`audit_tank_ticks`].
///
/// # Math
/// Under zero-order hold the force part's held torque `τ_f,k` delivers exactly
/// `τ_f,kᵀΔθ_k` to the plant over `[t_k, t_{k+1})`, and the held dissipative torque `d_k`
/// (`J_θᵀ(−D_xẋ − γK_d(Ḟ_d − Ḟ_ext))`) absorbs `Q_k = −d_kᵀΔθ_k` (eq. (12) in sampled form;
/// `phorce_tanks::SampledTank`). The tank with the force part is passive with storage `T`
/// when
///
/// ```text
/// T_{k+1} − T_k ≤ E_k := −τ_f,kᵀΔθ_k + max(Q_k, 0)
/// ```
///
/// (a negative `Q_k`, energy the held damping injected, and what the held spring created by
/// sampling are paid by the tank besides, which only lowers `T_{k+1}`: see the `phorce-tanks`
/// docs, "What sampling creates"). `E_k` is
/// recomputed here from the recorded torques and positions, independently of the tank's
/// own booking, so a tank that books the wrong energy fails.
///
/// # Allocation
/// The samples are preallocated for `capacity` ticks; recording allocates nothing until then.
pub struct TankTickRecorder<D: Dim>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    samples: Vec<DiscreteSample>,
    position: OVector<f64, D>,
    force: OVector<f64, D>,
    dissipative: OVector<f64, D>,
}

impl<D: Dim> TankTickRecorder<D>
where
    DefaultAllocator: UnifiedAllocator<D>,
{
    /// A recorder for a robot with `n` joints and room for `capacity` ticks.
    pub fn new(n: usize, capacity: usize) -> Self {
        let zeros = || OVector::<f64, D>::zeros_generic(D::from_usize(n), nalgebra::U1);
        Self {
            samples: Vec::with_capacity(capacity),
            position: zeros(),
            force: zeros(),
            dissipative: zeros(),
        }
    }

    /// Records the tick at time `t` that has just run on the measured `position` and left
    /// `state`.
    ///
    /// # Errors
    /// [`VerifyError::InvalidRecord`] for a controller without tank.
    pub fn record(
        &mut self,
        t: f64,
        state: &UnifiedState<D>,
        position: &OVector<f64, D>,
    ) -> Result<(), VerifyError> {
        let Some(tank) = state.tank() else {
            return Err(VerifyError::InvalidRecord {
                what: "tank ticks".into(),
                reason: "the controller has no tank".into(),
            });
        };
        if let Some(last) = self.samples.last_mut() {
            let mut delivered = 0.0;
            let mut absorbed = 0.0;
            for i in 0..position.len() {
                let d = position[i] - self.position[i];
                delivered += self.force[i] * d;
                absorbed -= self.dissipative[i] * d;
            }
            last.exchanged = -delivered + absorbed.max(0.0);
        }
        self.samples.push(DiscreteSample {
            t,
            storage: tank.energy(),
            exchanged: 0.0,
        });
        self.position.copy_from(position);
        self.force.copy_from(state.held_force_torque());
        self.dissipative.copy_from(state.held_dissipative_torque());
        Ok(())
    }

    /// The samples so far (the last one's `exchanged` is not known yet).
    pub fn samples(&self) -> &[DiscreteSample] {
        &self.samples
    }
}

/// Audits `T_{k+1} − T_k ≤ E_k` on recorded tank samples ([`TankTickRecorder::samples`], or
/// per-tick storages and exchanged energies from any runner) with the default discrete
/// tolerance `1e-12 · (|T_{k+1}| + |T_k| + |E_k|) + 1e-15 J` (the booking is a few additions
/// per tick, exact to round-off).
///
/// # Errors
/// As [`audit_discrete`].
pub fn audit_tank_ticks(
    name: &str,
    samples: &[DiscreteSample],
) -> Result<TrajectoryReport, VerifyError> {
    audit_discrete(name, samples, DEFAULT_DISCRETE_TOLERANCE)
}
