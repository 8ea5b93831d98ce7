//! Recording a simulation's energy ledger for the trajectory audits.

use phorce_core::block::Block;
use phorce_core::integrators::Integrator;
use phorce_core::simulation::Simulation;

use crate::error::VerifyError;
use crate::trajectory::{EnergySample, EnergySeries, TrajectoryReport, audit_series};
use crate::verdict::{Tolerance, Verdict};

/// Wraps a [`Simulation`] and records, after every step, each ledger row's storage and
/// cumulative supplied and dissipated energies.
///
/// # Allocation
/// All buffers are allocated by [`new`](Self::new) for `capacity` samples (the initial
/// sample included); recording allocates nothing. Stepping past the capacity returns
/// [`VerifyError::RecorderFull`].
///
/// # Example
/// ```
/// use phorce_core::diagram::DiagramBuilder;
/// use phorce_core::integrators::ImplicitMidpoint;
/// use phorce_core::primitives::{Damper, Mass, Spring};
/// use phorce_core::simulation::Simulation;
/// use phorce_verify::recorder::Recorder;
///
/// let mut b = DiagramBuilder::new();
/// let (m, k, c) = (b.add("m", Mass::scalar(1.0)), b.add("k", Spring::scalar(4.0)), b.add("c", Damper::scalar(0.3)));
/// b.one_junction("v", &[m.port(Mass::PORT), k.port(Spring::PORT), c.port(Damper::PORT)]);
/// let sim = Simulation::new(b.build()?, ImplicitMidpoint::default(), 1e-2, &[1.0, 0.0])?;
/// let mut rec = Recorder::new(sim, 1001);
/// rec.run_for(10.0)?;
/// let report = rec.audit_group("oscillator", &["m", "k", "c"], phorce_verify::trajectory::DEFAULT_TOLERANCE)?;
/// assert!(report.verdict.is_pass(), "{report}");
/// # Ok::<(), phorce_verify::VerifyError>(())
/// ```
pub struct Recorder<B, I> {
    sim: Simulation<B, I>,
    names: Vec<String>,
    capacity: usize,
    len: usize,
    times: Vec<f64>,
    /// Row-major per sample: `rows` values per sample.
    storage: Vec<f64>,
    supplied: Vec<f64>,
    dissipated: Vec<f64>,
}

impl<B: Block, I: Integrator> Recorder<B, I> {
    /// A recorder for `sim` with room for `capacity` samples; records the current state as
    /// the first sample.
    pub fn new(sim: Simulation<B, I>, capacity: usize) -> Self {
        let names: Vec<String> = sim.ledger().rows().iter().map(|r| r.name.clone()).collect();
        let capacity = capacity.max(1);
        let n = names.len() * capacity;
        let mut r = Self {
            sim,
            capacity,
            len: 0,
            times: vec![0.0; capacity],
            storage: vec![0.0; n],
            supplied: vec![0.0; n],
            dissipated: vec![0.0; n],
            names,
        };
        r.record();
        r
    }

    fn record(&mut self) {
        let k = self.len;
        let nr = self.names.len();
        self.times[k] = self.sim.time();
        for (i, row) in self.sim.ledger().rows().iter().enumerate() {
            self.storage[k * nr + i] = row.storage;
            self.supplied[k * nr + i] = row.supplied_total();
            self.dissipated[k * nr + i] = row.dissipated;
        }
        self.len += 1;
    }

    /// Steps the simulation once and records the ledger.
    ///
    /// # Errors
    /// [`VerifyError::RecorderFull`] before stepping when the capacity is exhausted; the
    /// simulation's errors ([`VerifyError::Core`]).
    pub fn step(&mut self) -> Result<(), VerifyError> {
        if self.len >= self.capacity {
            return Err(VerifyError::RecorderFull {
                capacity: self.capacity,
            });
        }
        self.sim.step()?;
        self.record();
        Ok(())
    }

    /// Steps for `duration` seconds (rounded to whole steps), recording each step.
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn run_for(&mut self, duration: f64) -> Result<(), VerifyError> {
        let n = (duration / self.sim.step_size()).round() as u64;
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The simulation (to read its state).
    pub fn simulation(&self) -> &Simulation<B, I> {
        &self.sim
    }

    /// The simulation, mutably (to set its input between steps).
    pub fn simulation_mut(&mut self) -> &mut Simulation<B, I> {
        &mut self.sim
    }

    /// The ledger row names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of samples recorded.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing is recorded (never, after [`new`](Self::new)).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn index(&self, name: &str) -> Result<usize, VerifyError> {
        self.names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| VerifyError::UnknownBlock {
                name: name.into(),
                known: self.names.join(", "),
            })
    }

    /// The recorded series of the ledger row `name`.
    ///
    /// # Errors
    /// [`VerifyError::UnknownBlock`] for a name that is not a row.
    pub fn series(&self, name: &str) -> Result<EnergySeries, VerifyError> {
        let i = self.index(name)?;
        let nr = self.names.len();
        Ok(EnergySeries {
            name: name.into(),
            samples: (0..self.len)
                .map(|k| EnergySample {
                    t: self.times[k],
                    storage: self.storage[k * nr + i],
                    supplied: self.supplied[k * nr + i],
                    dissipated: self.dissipated[k * nr + i],
                })
                .collect(),
        })
    }

    /// The summed series of the rows in `members`, named `name`.
    ///
    /// # Errors
    /// [`VerifyError::UnknownBlock`] for a member that is not a row,
    /// [`VerifyError::InvalidRecord`] for an empty group.
    pub fn group(&self, name: &str, members: &[&str]) -> Result<EnergySeries, VerifyError> {
        let parts = members
            .iter()
            .map(|m| self.series(m))
            .collect::<Result<Vec<_>, _>>()?;
        EnergySeries::sum(name, &parts.iter().collect::<Vec<_>>())
    }

    /// Audits every ledger row.
    ///
    /// # Errors
    /// [`VerifyError::InvalidParameter`] for a bad tolerance.
    pub fn audit_blocks(&self, tolerance: Tolerance) -> Result<Vec<TrajectoryReport>, VerifyError> {
        self.names
            .iter()
            .map(|n| audit_series(&self.series(n)?, tolerance))
            .collect()
    }

    /// Audits the group `members` as one (e.g. the controller side).
    ///
    /// # Errors
    /// As [`group`](Self::group).
    pub fn audit_group(
        &self,
        name: &str,
        members: &[&str],
        tolerance: Tolerance,
    ) -> Result<TrajectoryReport, VerifyError> {
        audit_series(&self.group(name, members)?, tolerance)
    }

    /// True when every row and the given groups pass.
    ///
    /// # Errors
    /// As [`audit_group`](Self::audit_group).
    pub fn all_pass(
        &self,
        groups: &[(&str, &[&str])],
        tolerance: Tolerance,
    ) -> Result<bool, VerifyError> {
        let mut ok = self
            .audit_blocks(tolerance)?
            .iter()
            .all(|r| r.verdict == Verdict::Pass);
        for (name, members) in groups {
            ok &= self.audit_group(name, members, tolerance)?.verdict == Verdict::Pass;
        }
        Ok(ok)
    }
}
