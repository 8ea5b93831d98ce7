//! Running a block: fixed physics step, sampled parts, energy ledger, finite-state check.

use crate::block::{Block, Workspace, observe_scratch_len, port_values_len};
use crate::error::CoreError;
use crate::integrators::Integrator;
use crate::ledger::EnergyLedger;

/// A fixed-step simulation of a block, with its energy ledger.
///
/// Each [`step`](Self::step): (1) the sampled parts of the block update at their instants
/// (the storage they remove or add at the event is booked as dissipated or generated; a
/// system without sampled parts skips this), (2) the integrator advances the state by `h`
/// with the external input held, booking the supplied and dissipated energies, (3) the state
/// is checked to be finite and the ledger's storages are brought up to date (unless storage
/// tracking is off, see [`set_storage_tracking`](Self::set_storage_tracking)).
///
/// # Workspace
/// The simulation owns the system's workspace ([`Block::workspace`], created once by
/// [`new`](Self::new)) and passes it to every evaluation: the integrator's steps, the
/// sampled parts' events, the ledger's storages and [`outputs`](Self::outputs). So the
/// system's blocks hold parameters only; two simulations of one (cloned) system have a
/// workspace each.
///
/// # Allocation
/// Everything is allocated by [`new`](Self::new); a step allocates nothing.
///
/// # Example
/// ```
/// use phorce_core::diagram::DiagramBuilder;
/// use phorce_core::integrators::ImplicitMidpoint;
/// use phorce_core::primitives::{Mass, Spring};
/// use phorce_core::simulation::Simulation;
///
/// let mut b = DiagramBuilder::new();
/// let m = b.add("mass", Mass::scalar(1.0));
/// let k = b.add("spring", Spring::scalar(4.0));
/// b.feedback("bond", m.port(Mass::PORT), k.port(Spring::PORT));
/// let mut sim = Simulation::new(b.build()?, ImplicitMidpoint::default(), 1e-2, &[0.0, 0.5])?;
/// sim.run_for(10.0)?;
/// assert!(sim.ledger().residual().abs() < 1e-12);
/// # Ok::<(), phorce_core::CoreError>(())
/// ```
pub struct Simulation<B, I> {
    system: B,
    integrator: I,
    h: f64,
    steps: u64,
    x: Vec<f64>,
    u: Vec<f64>,
    scratch: Vec<f64>,
    ledger: EnergyLedger,
    storages: Vec<f64>,
    sampled: bool,
    track_storages: bool,
    ws: Workspace,
}

impl<B: Block, I: Integrator> Simulation<B, I> {
    /// A simulation of `system` from `x0` with physics step `h` \[s\]; the external input
    /// starts at zero.
    ///
    /// # Errors
    /// [`CoreError::PortSizeMismatch`] for a wrong `x0`, [`CoreError::InvalidParameter`] for
    /// a step that is not positive, [`CoreError::NonFiniteState`] for a non-finite `x0`,
    /// [`CoreError::SamplePeriodMismatch`] when a sampled part's period is not an integer
    /// multiple of `h`.
    pub fn new(system: B, mut integrator: I, h: f64, x0: &[f64]) -> Result<Self, CoreError> {
        crate::primitives::positive("physics step", h)?;
        if x0.len() != system.state_dim() {
            return Err(CoreError::PortSizeMismatch {
                what: "the initial state".into(),
                expected: system.state_dim(),
                found: x0.len(),
            });
        }
        if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CoreError::NonFiniteState {
                time: 0.0,
                index,
                label: system.state_label(index),
                value,
            });
        }
        let mut periods = Vec::new();
        system.sample_periods(&mut periods);
        let sampled = !periods.is_empty();
        for (block, period) in periods {
            let ratio = period / h;
            if ratio.round() < 1.0 || (ratio - ratio.round()).abs() > 1e-9 * ratio {
                return Err(CoreError::SamplePeriodMismatch {
                    block: if block.is_empty() {
                        "the system".into()
                    } else {
                        block
                    },
                    period,
                    step: h,
                });
            }
        }
        integrator.prepare(&system);
        let mut specs = Vec::new();
        system.ledger_rows("", &mut specs);
        if specs.len() == 1 && specs[0].name.is_empty() {
            specs[0].name = "system".into();
        }
        let mut ledger = EnergyLedger::new(&specs);
        let mut storages = vec![0.0; specs.len()];
        let mut ws = system.workspace();
        system.storages_in(x0, &mut storages, &mut ws);
        for (row, s) in ledger.rows_mut().iter_mut().zip(&storages) {
            row.storage = *s;
            row.storage_initial = *s;
        }
        Ok(Self {
            u: vec![0.0; port_values_len(system.ports())],
            scratch: vec![0.0; observe_scratch_len(&system)],
            x: x0.to_vec(),
            system,
            integrator,
            h,
            steps: 0,
            ledger,
            storages,
            sampled,
            track_storages: true,
            ws,
        })
    }

    /// Whether each step brings the ledger's storages up to date (the default, `true`).
    ///
    /// A storage can cost as much as a derivative (a robot's `½q̇ᵀMq̇ + V_g`), so a caller
    /// that reads the ledger only now and then turns tracking off and calls
    /// [`refresh_storages`](Self::refresh_storages) before reading it. The supplied and
    /// dissipated energies are booked at every step either way; events of sampled parts still
    /// book their storage jumps exactly (the storages around an event are evaluated then).
    pub fn set_storage_tracking(&mut self, on: bool) {
        self.track_storages = on;
        if on {
            self.refresh_storages();
        }
    }

    /// Brings the ledger's storages up to date with the current state.
    pub fn refresh_storages(&mut self) {
        self.system
            .storages_in(&self.x, &mut self.storages, &mut self.ws);
        for (row, s) in self.ledger.rows_mut().iter_mut().zip(&self.storages) {
            row.storage = *s;
        }
    }

    /// Sets the external input (the stacked values of the system's ports), held over the
    /// following steps.
    ///
    /// # Errors
    /// [`CoreError::PortSizeMismatch`] for a wrong length.
    pub fn set_input(&mut self, u: &[f64]) -> Result<(), CoreError> {
        if u.len() != self.u.len() {
            return Err(CoreError::PortSizeMismatch {
                what: "the external input".into(),
                expected: self.u.len(),
                found: u.len(),
            });
        }
        self.u.copy_from_slice(u);
        Ok(())
    }

    /// Advances the simulation by one physics step.
    ///
    /// # Errors
    /// [`CoreError::NonFiniteState`] when the state becomes non-finite (the state is left as
    /// it was before the step), and the integrator's errors.
    pub fn step(&mut self) -> Result<(), CoreError> {
        let t = self.time();
        // (1) Discrete events: book the storage they change as dissipation.
        if self.sampled {
            if !self.track_storages {
                self.refresh_storages();
            }
            self.system.sample_in(
                self.steps,
                self.h,
                &mut self.x,
                &self.u,
                &mut self.scratch,
                &mut self.ws,
            );
            self.system
                .storages_in(&self.x, &mut self.storages, &mut self.ws);
            for (row, s) in self.ledger.rows_mut().iter_mut().zip(&self.storages) {
                row.dissipated += row.storage - *s;
                row.storage = *s;
            }
        }
        // (2) Integrate.
        self.integrator.step(
            &self.system,
            t,
            self.h,
            &mut self.x,
            &self.u,
            &mut self.scratch,
            Some(self.ledger.rows_mut()),
            &mut self.ws,
        )?;
        self.steps += 1;
        // (3) Check and book storages.
        if let Some((index, &value)) = self.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CoreError::NonFiniteState {
                time: self.time(),
                index,
                label: self.system.state_label(index),
                value,
            });
        }
        if self.track_storages {
            self.refresh_storages();
        }
        Ok(())
    }

    /// Runs for `duration` seconds (rounded to whole steps).
    ///
    /// # Errors
    /// As [`step`](Self::step).
    pub fn run_for(&mut self, duration: f64) -> Result<(), CoreError> {
        let n = (duration / self.h).round() as u64;
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The simulated time \[s\].
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// The number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The physics step \[s\].
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// The state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The state, mutably, e.g. to apply an impulsive disturbance. The ledger does not book
    /// such a change: its residual then shows the energy the caller put in or took out.
    pub fn state_mut(&mut self) -> &mut [f64] {
        &mut self.x
    }

    /// Writes the system's outputs at the current state and input into `y`.
    ///
    /// # Errors
    /// [`CoreError::PortSizeMismatch`] for a wrong length of `y`.
    pub fn outputs(&mut self, y: &mut [f64]) -> Result<(), CoreError> {
        if y.len() != self.u.len() {
            return Err(CoreError::PortSizeMismatch {
                what: "the output buffer".into(),
                expected: self.u.len(),
                found: y.len(),
            });
        }
        self.system.output_in(
            self.time(),
            &self.x,
            &self.u,
            y,
            &mut self.scratch,
            &mut self.ws,
        );
        Ok(())
    }

    /// The energy ledger (its storages as of the last step, or of the last
    /// [`refresh_storages`](Self::refresh_storages) when storage tracking is off).
    pub fn ledger(&self) -> &EnergyLedger {
        &self.ledger
    }

    /// The simulated system. Its plain methods evaluate without the simulation's workspace
    /// (a block that needs one then builds a temporary one, see [`Block::workspace`]); to
    /// evaluate it in the simulation's, use
    /// [`system_with_workspace`](Self::system_with_workspace).
    pub fn system(&self) -> &B {
        &self.system
    }

    /// The simulated system with the simulation's workspace, for evaluating it through the
    /// `*_in` methods (e.g. [`Block::storage_in`]) without allocating. What an evaluation
    /// leaves in the workspace does not matter to the simulation: it holds buffers, no state.
    pub fn system_with_workspace(&mut self) -> (&B, &mut Workspace) {
        (&self.system, &mut self.ws)
    }

    /// The integrator.
    pub fn integrator(&self) -> &I {
        &self.integrator
    }

    /// The integrator, to change its settings between steps (e.g.
    /// [`crate::integrators::Imex::with_reuse`]); its buffers stay prepared for the system.
    pub fn integrator_mut(&mut self) -> &mut I {
        &mut self.integrator
    }
}
